#!/usr/bin/env python3
"""One-way layers of the firmware's objects (core and application).

Reads the symbol tables of compiled objects (`nm`) and checks, against the
configuration in tools/layers.toml:

  pairs      no two objects use each other's symbols (A needs a symbol that B
             defines and B needs one that A defines); the shared context
             object(s) named in `shared` aside;
  order      every object is in one layer of the declared order (leaves
             first, the scheduler last) and uses symbols of its own layer or
             of lower ones only: a call up is an error;
  writes     every part of the application's context (`app.<part>`) is
             written only in the .c file of its owner, the owners read from
             the table in firmware/app/app_ctx.h (`app.<part>  <module>.h`):
             assignments, ++/--, memset/memcpy, non-const pointers taken to
             it, and calls that hand it to a pointer-to-non-const parameter
             of a function declared under --src-dir or --header-dir (a write
             through the core or a small state machine).

What is found and is listed under `expected` in the configuration is
reported as known and does not fail; anything else fails (exit 1), and an
`expected` entry that no longer occurs is reported as stale (fails too, so
the list only shrinks). Usage:

    check_layers.py [--config tools/layers.toml] [--nm nm] [--ctx app_ctx.h]
                    [--src-dir DIR ...] [--header-dir DIR ...] OBJ...
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field

# nm's symbol classes: defined (text, data, bss, read-only, common, weak) and undefined.
_DEFINED = set("TDBRCVWSG")
_UNDEFINED = set("Uvw")


@dataclass
class Obj:
    """One object: its name (the source's stem), what it defines and needs."""

    name: str
    defines: set[str] = field(default_factory=set)
    needs: set[str] = field(default_factory=set)


def read_objects(paths: list[str], nm: str) -> dict[str, Obj]:
    """The objects' global symbols by object name (file stem)."""
    objs: dict[str, Obj] = {}
    for path in paths:
        name = os.path.splitext(os.path.basename(path))[0]
        if name in objs:
            raise SystemExit(f"check_layers: {path}: a second object named {name!r}; expected one per source stem")
        out = subprocess.run([nm, "-g", path], check=True, capture_output=True, text=True).stdout
        o = Obj(name)
        for line in out.splitlines():
            f = line.split()
            if len(f) == 2 and f[0] in _UNDEFINED:
                o.needs.add(f[1])
            elif len(f) == 3 and f[1] in _DEFINED:
                o.defines.add(f[2])
        objs[name] = o
    return objs


def uses(objs: dict[str, Obj], shared: set[str]) -> dict[str, dict[str, set[str]]]:
    """uses[a][b]: the symbols of b that a needs (shared ones aside)."""
    owner: dict[str, str] = {}
    for o in objs.values():
        for s in o.defines:
            owner[s] = o.name
    res: dict[str, dict[str, set[str]]] = {a: {} for a in objs}
    for o in objs.values():
        for s in o.needs - shared:
            b = owner.get(s)
            if b is not None and b != o.name:
                res[o.name].setdefault(b, set()).add(s)
    return res


def mutual_pairs(u: dict[str, dict[str, set[str]]]) -> list[tuple[str, str]]:
    """Every pair (a, b), a < b, where a uses b and b uses a."""
    return sorted((a, b) for a in u for b in u[a] if a < b and a in u.get(b, {}))


def layer_of(cfg: dict, objs: dict[str, Obj]) -> tuple[dict[str, int], list[str]]:
    """Each object's layer index, and the objects in no layer."""
    idx: dict[str, int] = {}
    for i, layer in enumerate(cfg.get("layers", [])):
        for name in layer.get("objects", []):
            idx[name] = i
    return idx, sorted(n for n in objs if n not in idx)


def calls_up(u: dict[str, dict[str, set[str]]], idx: dict[str, int]) -> list[tuple[str, str]]:
    """Every (a, b) where a uses b of a higher layer."""
    return sorted((a, b) for a in u for b in u[a] if a in idx and b in idx and idx[b] > idx[a])


_OWNER_LINE = re.compile(r"^\s*\*\s+app\.([a-z_]+)\s+([A-Za-z_]+)\.h\b")
# A continuation line of the table naming a further writer: ' *   [app_store.c: why]'.
_ALSO_LINE = re.compile(r"^\s*\*\s+\[([A-Za-z_]+)\.c\b")
_ASSIGN = re.compile(
    r"\bapp\.([a-z_]+)\b(?:\s*(?:\.|->)\s*[A-Za-z_]\w*|\s*\[[^\]\n]*\])*\s*(?:[-+*/%&|^]|<<|>>)?=(?!=)"
    r"|(?:\+\+|--)\s*app\.([a-z_]+)\b"
    r"|\bapp\.([a-z_]+)\b(?:\s*(?:\.|->)\s*[A-Za-z_]\w*|\s*\[[^\]\n]*\])*\s*(?:\+\+|--)"
    r"|\b(?:memset|memcpy|memmove)\s*\(\s*&?\s*app\.([a-z_]+)\b"
)
# A pointer declared from a part's address: writable unless it is to const.
_POINTER = re.compile(r"(\bconst\s+)?\b[A-Za-z_]\w*\s*\*\s*[A-Za-z_]\w*\s*=\s*&\s*app\.([a-z_]+)\b")


def ctx_owners(ctx_path: str) -> dict[str, set[str]]:
    """part -> the modules (.c stems) that may write it, from app_ctx.h's
    table: the owner first, then the writers named in brackets below it."""
    owners: dict[str, set[str]] = {}
    last = None
    with open(ctx_path, encoding="utf-8") as f:
        for line in f:
            m = _OWNER_LINE.match(line)
            if m:
                last = m.group(1)
                owners[last] = {m.group(2)}
                continue
            m = _ALSO_LINE.match(line)
            if m and last is not None:
                owners[last].add(m.group(1))
    if not owners:
        raise SystemExit(f"check_layers: {ctx_path}: no ownership table; expected lines ' *   app.<part>  <module>.h ...'")
    return owners


def _strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group(0)), text, flags=re.DOTALL)
    return re.sub(r"//[^\n]*", "", text)


# A function's declaration or definition: its name and parameter list (one
# level of parentheses: a parameter that is itself a function pointer is not
# read, so such a function is unknown, see calls_writes).
# The name follows its return type (a word or '*'), which tells it from a call.
_PROTO = re.compile(r"(?:\b([A-Za-z_]\w*)\s+|\*\s*)([A-Za-z_]\w*)\s*\(([^()]*)\)\s*(?:;|\{|__attribute__)")
_KEYWORDS = {"if", "while", "for", "switch", "return", "sizeof", "defined", "else", "do", "case", "goto"}
# One parameter declaration: words, '*' and array bounds only (an argument of
# a call has operators, '&', '.', calls in it).
_PARAM = re.compile(r"\s*(?:[A-Za-z_]\w*|\*|\[\s*\w*\s*\])(?:\s*(?:[A-Za-z_]\w*|\*|\[\s*\w*\s*\]))*\s*|\s*\.\.\.\s*")
# An argument that designates (part of) the context: &app.<part>... or the
# bare lvalue path app.<part>... (an array member, which decays to a pointer).
_ARG_ADDR = re.compile(r"^&\s*app\.([a-z_]+)\b(?:\s*(?:\.|->)\s*[A-Za-z_]\w*|\s*\[[^\]]*\])*$")
_ARG_PATH = re.compile(r"^app\.([a-z_]+)\b(?:\s*\.\s*[A-Za-z_]\w*|\s*\[[^\]]*\])*$")
_CALL = re.compile(r"(?<![\w.>])([A-Za-z_]\w*)\s*\(")


def _writable_param(param: str) -> bool:
    """Whether a parameter declaration lets the callee write through it: a
    pointer or array whose pointee is not const ('T *p', 'T p[3]', 'void *ctx';
    not 'const T *p', 'T const *p', 'const T p[3]')."""
    p = param.strip()
    if p in ("", "void", "...") or ("*" not in p and "[" not in p):
        return False
    head = p.split("*", 1)[0] if "*" in p else p.split("[", 1)[0]
    return re.search(r"\bconst\b", head) is None


def prototypes(dirs: list[str]) -> dict[str, list[bool]]:
    """name -> for each parameter, whether it is a writable pointer; from every
    .h and .c under dirs (declarations and definitions; a name declared with
    different lists takes, per position, writable if any says so)."""
    protos: dict[str, list[bool]] = {}
    for d in dirs:
        for root, _, files in os.walk(d):
            for fn in sorted(files):
                if not fn.endswith((".c", ".h")):
                    continue
                with open(os.path.join(root, fn), encoding="utf-8") as f:
                    text = re.sub(r"^\s*#[^\n]*", "", _strip_comments(f.read()), flags=re.MULTILINE)
                for m in _PROTO.finditer(text):
                    name, params = m.group(2), m.group(3).split(",")
                    if name in _KEYWORDS or m.group(1) in _KEYWORDS or not all(_PARAM.fullmatch(q) for q in params):
                        continue
                    w = [_writable_param(q) for q in params]
                    old = protos.get(name)
                    protos[name] = w if old is None else [a or b for a, b in zip(old + [False] * len(w), w)]
    return protos


def _call_args(text: str, open_pos: int) -> list[str] | None:
    """The top-level arguments of the call whose '(' is at open_pos, or None when unbalanced."""
    depth, start, args = 0, open_pos + 1, []
    for i in range(open_pos, min(len(text), open_pos + 4000)):
        c = text[i]
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
            if depth == 0:
                args.append(text[start:i])
                return args
        elif c == "," and depth == 1:
            args.append(text[start:i])
            start = i + 1
    return None


def call_writes(text: str, protos: dict[str, list[bool]]) -> list[tuple[str, int]]:
    """(part, position) of every call that hands the callee a writable pointer
    into app.<part>: '&app.<part>...' or an array member 'app.<part>.a' as an
    argument whose parameter is a pointer to non-const. Calls of functions
    whose declaration is not under the scanned folders are not judged."""
    hits: list[tuple[str, int]] = []
    for m in _CALL.finditer(text):
        w = protos.get(m.group(1))
        if not w or not any(w):
            continue
        args = _call_args(text, m.end() - 1)
        if args is None:
            continue
        for i, arg in enumerate(args):
            if i >= len(w) or not w[i]:
                continue
            a = " ".join(arg.split())
            g = _ARG_ADDR.match(a) or _ARG_PATH.match(a)
            if g:
                hits.append((g.group(1), m.start()))
    return hits


def foreign_writes(src_dirs: list[str], owners: dict[str, set[str]], free: set[str],
                   header_dirs: list[str] | None = None) -> list[tuple[str, str, int]]:
    """(file stem, part, line) of every write to app.<part> outside its owner's
    .c file: an assignment, ++/--, memset/memcpy, a non-const pointer taken to
    it, or a call that passes it to a pointer-to-non-const parameter (a write
    through the core or a small state machine)."""
    protos = prototypes(list(src_dirs) + list(header_dirs or []))
    found: set[tuple[str, str, int]] = set()
    for d in src_dirs:
        for fn in sorted(os.listdir(d)):
            if not fn.endswith((".c", ".h")):
                continue
            stem = os.path.splitext(fn)[0]
            with open(os.path.join(d, fn), encoding="utf-8") as f:
                text = _strip_comments(f.read())
            hits = [(next(g for g in m.groups() if g), m.start()) for m in _ASSIGN.finditer(text)]
            hits += [(m.group(2), m.start()) for m in _POINTER.finditer(text) if not m.group(1)]
            hits += call_writes(text, protos)
            for part, pos in hits:
                if part in free or part not in owners:
                    continue
                if not (fn.endswith(".c") and stem in owners[part]):
                    found.add((stem, part, text.count("\n", 0, pos) + 1))
    return sorted(found)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="tools/layers.toml")
    ap.add_argument("--nm", default="nm")
    ap.add_argument("--ctx", help="app_ctx.h: check that each part of the context is written by its owner only")
    ap.add_argument("--src-dir", action="append", default=[], help="sources scanned for writes (with --ctx)")
    ap.add_argument("--header-dir", action="append", default=[],
                    help="further headers whose prototypes say which calls write through a pointer (with --ctx)")
    ap.add_argument("objects", nargs="+")
    a = ap.parse_args(argv)
    try:
        with open(a.config, "rb") as f:
            cfg = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        print(f"check_layers: {a.config}: {e}", file=sys.stderr)
        return 2
    shared = set(cfg.get("shared", []))
    exp = cfg.get("expected", {})
    objs = read_objects(a.objects, a.nm)
    u = uses(objs, shared)

    failed = False

    def judge(kind: str, found: list[str], expected: list[str], what) -> None:
        nonlocal failed
        known = set(expected)
        for item in found:
            tag = "known" if item in known else "ERROR"
            failed |= tag == "ERROR"
            print(f"check_layers: {tag} {kind}: {what(item)}")
        for item in sorted(known - set(found)):
            failed = True
            print(f"check_layers: STALE {kind}: {item} is listed under [expected] in {a.config} but no longer occurs; "
                  f"remove it")

    pairs = mutual_pairs(u)
    judge("pair", [f"{x} <-> {y}" for x, y in pairs], exp.get("pairs", []),
          lambda s: s + " (" + "; ".join(
              f"{p} uses {', '.join(sorted(u[p][q]))}" for p, q in [tuple(s.split(" <-> ")), tuple(s.split(" <-> "))[::-1]]
          ) + ")")

    idx, unplaced = layer_of(cfg, objs)
    for n in unplaced:
        failed = True
        print(f"check_layers: ERROR layer: object {n} is in no layer of {a.config}; expected it under one [[layers]]")
    names = [layer.get("name", str(i)) for i, layer in enumerate(cfg.get("layers", []))]
    ups = calls_up(u, idx)
    judge("call up", [f"{x} -> {y}" for x, y in ups], exp.get("calls_up", []),
          lambda s: f"{s} ({names[idx[s.split(' -> ')[0]]]} uses {names[idx[s.split(' -> ')[1]]]}: "
                    f"{', '.join(sorted(u[s.split(' -> ')[0]][s.split(' -> ')[1]]))})")

    n_writes = 0
    if a.ctx:
        owners = ctx_owners(a.ctx)
        w = foreign_writes(a.src_dir, owners, shared | set(cfg.get("free_parts", [])), a.header_dir)
        n_writes = len(w)
        lines: dict[str, list[int]] = {}
        for stem, part, line in w:
            lines.setdefault(f"{stem} writes app.{part}", []).append(line)
        judge("write", sorted(lines), exp.get("writes", []),
              lambda s: f"{s} (may write it: {', '.join(sorted(owners[s.split('app.')[1]]))}; lines {', '.join(map(str, lines[s]))})")

    print(f"check_layers: {len(objs)} objects, {len(pairs)} mutual pairs, {len(ups)} calls up"
          + (f", {n_writes} writes outside the owner" if a.ctx else "")
          + f": {'FAILED' if failed else 'ok'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
