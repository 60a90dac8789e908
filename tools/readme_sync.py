#!/usr/bin/env python3
"""Keep the generated blocks of README.md true.

README.md holds blocks between ``<!-- BEGIN name -->`` and ``<!-- END name -->``
lines. Each block's text comes from a generator:

* ``params``: the firmware's parameter table, i.e. the table rows printed by
  ``build/fw/param_doc`` (the program that also writes docs/parameters.md from
  firmware/app/params.c and the core library's defaults).

    readme_sync.py --param-doc build/fw/param_doc [--check] [README.md]

``--check`` exits 1 naming the block that is out of date instead of rewriting
the file; ``make test`` runs it.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path


def params_block(param_doc: Path) -> str:
    """The table (header and rows) of the parameter generator's output."""
    out = subprocess.run([str(param_doc)], check=True, capture_output=True, text=True).stdout
    rows = [line for line in out.splitlines() if line.startswith("|")]
    if len(rows) < 3:
        raise SystemExit(f"readme_sync: {param_doc} printed no parameter table")
    return "\n".join(rows)


def replace_block(text: str, name: str, body: str, path: Path) -> str:
    pat = re.compile(rf"(<!-- BEGIN {name} -->\n)(.*?)(<!-- END {name} -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"readme_sync: {path}: no '<!-- BEGIN {name} -->' ... '<!-- END {name} -->' block")
    return pat.sub(lambda m: m.group(1) + body + "\n" + m.group(3), text, count=1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("readme", nargs="?", default="README.md", type=Path)
    ap.add_argument("--param-doc", required=True, type=Path, help="the built parameter table generator")
    ap.add_argument("--check", action="store_true", help="fail instead of rewriting when out of date")
    a = ap.parse_args(argv)
    text = a.readme.read_text(encoding="utf-8")
    new = replace_block(text, "params", params_block(a.param_doc), a.readme)
    if new == text:
        print(f"{a.readme}: generated blocks are up to date")
        return 0
    if a.check:
        print(f"{a.readme}: the 'params' block differs from {a.param_doc}'s table: run 'make readme'",
              file=sys.stderr)
        return 1
    a.readme.write_text(new, encoding="utf-8")
    print(f"{a.readme}: rewrote the 'params' block")
    return 0


if __name__ == "__main__":
    sys.exit(main())
