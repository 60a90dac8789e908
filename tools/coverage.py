#!/usr/bin/env python3
"""Line coverage of the unit tests over a set of sources (gcov), with a floor.

    coverage.py --objdir DIR --floor PCT [--gcov gcov] SRC...

DIR holds the objects compiled with --coverage, at DIR/<source path>.o (and
their .gcda after the tests ran). Prints each source's lines executed and the
total; exits 1 when the total is below PCT (or a source has no coverage data:
it was not compiled or no test ran), 2 on bad arguments.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys

_LINES = re.compile(r"File '([^']+)'\s*\nLines executed:([0-9.]+)% of (\d+)")


def measure(src: str, objdir: str, gcov: str) -> tuple[int, int] | None:
    """(lines executed, lines) of src, or None without data."""
    obj_dir = os.path.join(objdir, os.path.dirname(src))
    gcda = os.path.join(objdir, os.path.splitext(src)[0] + ".gcda")
    if not os.path.isfile(gcda):
        return None
    out = subprocess.run([gcov, "-n", "-o", obj_dir, src], capture_output=True, text=True, check=False).stdout
    for m in _LINES.finditer(out):
        if os.path.normpath(m.group(1)) == os.path.normpath(src):
            total = int(m.group(3))
            return round(float(m.group(2)) * total / 100.0), total
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--objdir", required=True)
    ap.add_argument("--floor", type=float, required=True, help="the lowest total line coverage accepted, percent")
    ap.add_argument("--gcov", default="gcov")
    ap.add_argument("sources", nargs="+")
    a = ap.parse_args(argv)
    if not 0 <= a.floor <= 100:
        print(f"coverage: --floor {a.floor}: expected a percentage 0..100", file=sys.stderr)
        return 2
    done = total = 0
    missing = []
    for src in a.sources:
        r = measure(src, a.objdir, a.gcov)
        if r is None:
            missing.append(src)
            continue
        done += r[0]
        total += r[1]
        print(f"coverage: {src:40s} {r[0]:5d} / {r[1]:5d} lines  {100.0 * r[0] / max(r[1], 1):5.1f} %")
    pct = 100.0 * done / total if total else 0.0
    ok = pct >= a.floor and not missing
    for src in missing:
        print(f"coverage: {src}: no coverage data in {a.objdir} (not compiled with --coverage, or no test ran)")
    print(f"coverage: total {done} / {total} lines = {pct:.1f} % (floor {a.floor:g} %): {'ok' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
