#!/usr/bin/env python3
"""Size limits of the C sources: no file above --file-max lines, no function above --func-max.

Usage: python3 tools/check_size.py [--file-max 700] [--func-max 100] [--top N] DIR_OR_FILE...

Every .c and .h file under the given directories (not recursive) is read. A
function's length is counted from the line of its name to its closing brace,
both included (the comment above it does not count). Functions are found by
brace matching on the text with comments, string and character literals and
preprocessor lines blanked out: a top-level '{' whose declarator ends in ')'
opens a function body (struct, union, enum and initializer braces do not).
Prints the longest files and functions, then every breach; exits 1 on a breach.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Function:
    path: str
    name: str
    line: int  # 1-based line of the name
    lines: int


def blank_noncode(text: str) -> str:
    """Comments, string and character literals and preprocessor lines as spaces (newlines kept)."""
    out = []
    i = 0
    n = len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c in " \t":
            out.append(c)
            i += 1
            continue
        if at_line_start and c == "#":
            # a preprocessor line, with its continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        at_line_start = False
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
            continue
        if text.startswith("//", i):
            end = text.find("\n", i)
            end = n if end < 0 else end
            out.append(" " * (end - i))
            i = end
            continue
        if c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            if j < n and text[j] == c:
                j += 1  # the closing quote (an unterminated literal stops before its newline)
            out.append(c + " " * (j - i - 1))
            i = j
            continue
        if c == "\n":
            at_line_start = True
        out.append(c)
        i += 1
    return "".join(out)


def functions(path: Path) -> list[Function]:
    """The function definitions of one C file with their lengths."""
    code = blank_noncode(path.read_text(encoding="utf-8"))
    found: list[Function] = []
    depth = 0
    item_start = 0  # where the current top-level item's text began
    open_at = -1
    is_func = False
    name = ""
    name_pos = 0
    for pos, c in enumerate(code):
        if c == "{":
            if depth == 0:
                head = code[item_start:pos]
                m = re.search(r"(\w+)\s*\([^;{}]*\)\s*$", head)
                is_func = bool(m) and not re.search(r"=\s*$|\b(struct|union|enum)\s+\w*\s*$", head)
                if m:
                    name = m.group(1)
                    name_pos = item_start + m.start(1)
                open_at = pos
            depth += 1
        elif c == "}":
            depth -= 1
            if depth == 0:
                if is_func and open_at >= 0:
                    first = code.count("\n", 0, name_pos) + 1
                    last = code.count("\n", 0, pos) + 1
                    found.append(Function(str(path), name, first, last - first + 1))
                is_func = False
                item_start = pos + 1
        elif c == ";" and depth == 0:
            item_start = pos + 1
    return found


def sources(targets: list[str]) -> list[Path]:
    """The .c and .h files of the targets (directories, not recursive, or files), sorted."""
    files: list[Path] = []
    for t in targets:
        p = Path(t)
        if p.is_dir():
            files += sorted(q for q in p.iterdir() if q.suffix in (".c", ".h") and q.is_file())
        elif p.is_file():
            files.append(p)
        else:
            raise SystemExit(f"check_size: {t}: no such file or directory")
    return files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file-max", type=int, default=700, help="most lines of a file (default 700)")
    ap.add_argument("--func-max", type=int, default=100, help="most lines of a function (default 100)")
    ap.add_argument("--top", type=int, default=5, help="longest files and functions to list (default 5)")
    ap.add_argument("targets", nargs="+", help="directories (their .c and .h files) or files")
    args = ap.parse_args(argv)
    files = sources(args.targets)
    sizes = [(len(f.read_text(encoding="utf-8").splitlines()), str(f)) for f in files]
    funcs = [fn for f in files for fn in functions(f)]
    breaches = [f"{p}: {n} lines (limit {args.file_max})" for n, p in sizes if n > args.file_max]
    breaches += [f"{fn.path}:{fn.line}: {fn.name} is {fn.lines} lines (limit {args.func_max})"
                 for fn in funcs if fn.lines > args.func_max]
    print(f"check_size: {len(files)} files, {len(funcs)} functions in {' '.join(args.targets)}")
    print("  longest files:     " + ", ".join(f"{Path(p).name} {n}" for n, p in sorted(sizes, reverse=True)[:args.top]))
    longest = sorted(funcs, key=lambda fn: -fn.lines)[:args.top]
    print("  longest functions: " + ", ".join(f"{fn.name} {fn.lines}" for fn in longest))
    for b in breaches:
        print(f"check_size: {b}", file=sys.stderr)
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main())
