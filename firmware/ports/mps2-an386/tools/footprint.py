#!/usr/bin/env python3
"""Footprint of a Cortex-M firmware ELF (any board of firmware/ports): flash, static RAM, worst stack.

Flash is what a programmer writes (code, read-only data, the .data image);
static RAM is .data + .bss (the stack region is reported apart). The worst
stack is bounded statically over the call graph of the linked image:

* frame sizes from GCC's -fstack-usage (.su next to each object) for the
  code we compile, and from the prologue of the disassembled function
  (push / stmdb / vpush / sub sp) for library code (libm, libc, libgcc); where
  both exist the larger one is used;
* call edges from the disassembly (bl, tail-call b) merged with GCC's
  -fcallgraph-info (.ci); a call through a register (blx/bx) may reach any
  function whose address is stored somewhere outside the vector table: the
  words the linker relocated (R_ARM_ABS32, kept by -Wl,--emit-relocs), or
  without relocations the literal-pool words and data objects;
* roots: the reset handler (thread mode), plus one level of interrupt
  handlers (the UARTs and SysTick share one priority, so they do not nest),
  plus one more exception frame for the watchdog / fault entry, which then
  switches to its own fault stack. Each exception entry stacks up to 108
  bytes on the main stack (26 words with the FP context, plus alignment).

Recursion reachable from a root makes the bound unknown
and fails --max-stack, unless the function is cut with --exclude (the smoke
app's deliberate fault provocations, auvmpc_smoke_fault, are cut by default).

The memory map defaults to mps2-an386's; another board names its own
(--code-range LO:HI, --ram-range LO:HI, repeatable: the STM32F405's SRAM
and CCM). A board whose SysTick pre-empts its other handlers (stm32f405:
the poll watchdog runs there) names it with --preempting: its worst path and
one more exception frame are added on top of the other handlers'. A call
through a pointer that the board never makes (a host model's hook, NULL on
the part) is named with --no-indirect.

Usage:
  footprint.py --elf E [--objs O...] [--json OUT] [--max-flash N]
               [--max-ram N] [--max-stack N] [--forbid SYM...] [--exclude FN...]
               [--code-range LO:HI] [--ram-range LO:HI ...] [--preempting FN] [--no-indirect FN ...]
Prints a report; exits 1 when a limit is exceeded or a forbidden symbol is
linked in.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys

EXC_FRAME = 108
CODE_END = 0x003FE000
RAM_LO, RAM_HI = 0x20000000, 0x20400000
STACK_SECTION = ".auvmpc_stack"
STORAGE_SECTION = ".auvmpc_storage"
THREAD_ROOT = "auvmpc_isr_reset"
FATAL_STUB = "auvmpc_isr_fatal"
FATAL_C = "auvmpc_port_fatal"
FAULT_STACK_BYTES = 1024


def run(cmd: list[str]) -> str:
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def tool(objdump: str, name: str) -> str:
    return objdump[: -len("objdump")] + name if objdump.endswith("objdump") else name


def sections(readelf: str, elf: str) -> dict[str, tuple[int, int]]:
    """Name -> (size, address) of every allocated section."""
    out = {}
    pat = re.compile(r"^\s*\[\s*\d+\]\s+(\S+)\s+\S+\s+([0-9a-f]{8})\s+[0-9a-f]+\s+([0-9a-f]+)\s+[0-9a-f]+\s+(\S*)")
    for line in run([readelf, "-SW", elf]).splitlines():
        m = pat.match(line)
        if m and "A" in m.group(4):
            out[m.group(1)] = (int(m.group(3), 16), int(m.group(2), 16))
    return out


def func_symbols(readelf: str, elf: str) -> tuple[dict[int, str], dict[str, str]]:
    """Address (Thumb bit cleared) -> first name of every FUNC symbol, and
    alias name -> that first name (weak aliases share an address)."""
    funcs: dict[int, str] = {}
    aliases: dict[str, str] = {}
    for line in run([readelf, "-sW", elf]).splitlines():
        parts = line.split()
        if len(parts) >= 8 and parts[3] == "FUNC":
            addr = int(parts[1], 16) & ~1
            funcs.setdefault(addr, parts[7])
            aliases[parts[7]] = funcs[addr]
    return funcs, aliases


def all_symbol_names(readelf: str, elf: str) -> set[str]:
    names = set()
    for line in run([readelf, "-sW", elf]).splitlines():
        parts = line.split()
        if len(parts) >= 8 and parts[0].endswith(":"):
            names.add(parts[7])
    return names


REG_LIST = re.compile(r"\{([^}]*)\}")
SP_SUB = re.compile(r"^sub(?:w|\.w)?\s+sp,\s*(?:sp,\s*)?#(\d+)")
PRE_DEC = re.compile(r"\[sp,\s*#-(\d+)\]!")
CALL = re.compile(r"^bl\s+([0-9a-f]+)\s+<([^>]+)>")
BRANCH = re.compile(r"^b(?:\.w|\.n)?\s+([0-9a-f]+)\s+<([^>]+)>")
INDIRECT = re.compile(r"^(?:blx\s+(r\d+|ip|lr)|bx\s+(r\d+|ip))")


def count_regs(text: str) -> tuple[int, int]:
    """(number of core or single registers, number of double registers)."""
    m = REG_LIST.search(text)
    if not m:
        return 0, 0
    singles = doubles = 0
    for item in m.group(1).split(","):
        item = item.strip()
        rng = re.match(r"([sd])(\d+)-[sd](\d+)", item)
        if rng:
            n = int(rng.group(3)) - int(rng.group(2)) + 1
            if rng.group(1) == "d":
                doubles += n
            else:
                singles += n
        elif item.startswith("d"):
            doubles += 1
        elif item:
            singles += 1
    return singles, doubles


LITERAL = re.compile(r"^ldr(?:\.w)?\s+\w+,\s*\[pc,\s*#-?\d+\]\s*@\s*\(?([0-9a-f]+)")


def disassembly(objdump: str, elf: str, funcs: dict[int, str], literals: set[int] | None = None) -> dict[str, dict]:
    """Per function: frame bytes from its prologue, callees, indirect flag.
    Addresses of the literal-pool words the code loads go into `literals`."""
    info: dict[str, dict] = {}
    current = None
    head = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
    insn = re.compile(r"^\s+[0-9a-f]+:\s+(\S.*)$")
    for line in run([objdump, "-d", "--no-show-raw-insn", elf]).splitlines():
        h = head.match(line)
        if h:
            addr = int(h.group(1), 16)
            current = funcs.get(addr)
            if current is not None:
                info.setdefault(current, {"frame": 0, "calls": set(), "indirect": False, "dynamic": False})
            continue
        if current is None:
            continue
        m = insn.match(line)
        if not m:
            continue
        lit = LITERAL.match(m.group(1))
        if lit and literals is not None:
            literals.add(int(lit.group(1), 16))
        text = m.group(1).split("@")[0].strip()
        f = info[current]
        op = text.split()[0] if text else ""
        if op in ("push", "push.w") or (op.startswith("stmdb") and text.split()[1].startswith("sp!")):
            s, d = count_regs(text)
            f["frame"] += 4 * s + 8 * d
        elif op == "vpush":
            s, d = count_regs(text)
            f["frame"] += 4 * s + 8 * d
        elif SP_SUB.match(text):
            f["frame"] += int(SP_SUB.match(text).group(1))
        elif re.match(r"^sub(?:\.w)?\s+sp,\s*(?:sp,\s*)?r\d+", text):
            f["dynamic"] = True
        elif PRE_DEC.search(text) and op.startswith("str"):
            f["frame"] += int(PRE_DEC.search(text).group(1))
        # Targets are taken by address: objdump's <label> may name an
        # absolute symbol that happens to share the address.
        c = CALL.match(text)
        if c:
            target = funcs.get(int(c.group(1), 16))
            f["calls"].add(target if target is not None else c.group(2))
            continue
        b = BRANCH.match(text)
        if b:
            target = funcs.get(int(b.group(1), 16))
            if target is not None and target != current:
                f["calls"].add(target)  # tail call
            continue
        if INDIRECT.match(text):
            f["indirect"] = True
    return info


def gcc_stack_info(objs: list[str]) -> tuple[dict[str, tuple[int, str]], dict[str, set[str]]]:
    """Frames from .su files and edges from .ci files (names without file prefix)."""
    frames: dict[str, tuple[int, str]] = {}
    edges: dict[str, set[str]] = {}

    def short(title: str) -> str:
        return title.rsplit(":", 1)[-1]

    for obj in objs:
        base = os.path.splitext(obj)[0]
        su = base + ".su"
        if os.path.exists(su):
            for line in open(su, encoding="utf-8"):
                parts = line.rstrip("\n").split("\t")
                if len(parts) == 3:
                    name = parts[0].rsplit(":", 1)[-1]
                    size = int(parts[1])
                    old = frames.get(name, (0, "static"))
                    frames[name] = (max(size, old[0]), parts[2] if parts[2] != "static" else old[1])
        ci = base + ".ci"
        if os.path.exists(ci):
            text = open(ci, encoding="utf-8").read()
            for m in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
                edges.setdefault(short(m.group(1)), set()).add(short(m.group(2)))
    return frames, edges


def vector_targets(objdump: str, elf: str, funcs: dict[int, str], table_addr: int, words: int) -> list[str]:
    dump = run([objdump, "-s", "-j", ".text", f"--start-address={table_addr}",
                f"--stop-address={table_addr + 4 * words}", elf])
    data = bytearray()
    for line in dump.splitlines():
        m = re.match(r"^\s*([0-9a-f]+)\s+((?:[0-9a-f]{2,8}\s){1,4})", line)
        if m:
            for word in m.group(2).split():
                data += bytes.fromhex(word)
    out = []
    for i in range(1, min(words, len(data) // 4)):
        addr = int.from_bytes(data[4 * i:4 * i + 4], "little") & ~1
        if addr in funcs:
            out.append(funcs[addr])
    return out


def load_image(elf: str) -> list[tuple[int, bytes]]:
    """(address, bytes) of every PT_LOAD segment's file image (32-bit LE ELF)."""
    data = open(elf, "rb").read()
    if data[:4] != b"\x7fELF" or data[4] != 1 or data[5] != 1:
        raise SystemExit(f"footprint: {elf}: not a 32-bit little-endian ELF")
    phoff = int.from_bytes(data[0x1C:0x20], "little")
    phentsize = int.from_bytes(data[0x2A:0x2C], "little")
    phnum = int.from_bytes(data[0x2C:0x2E], "little")
    segs = []
    for i in range(phnum):
        ph = data[phoff + i * phentsize: phoff + (i + 1) * phentsize]
        p_type, p_offset, _vaddr, p_paddr, p_filesz = (int.from_bytes(ph[k:k + 4], "little") for k in range(0, 20, 4))
        if p_type == 1 and p_filesz:
            segs.append((p_paddr, data[p_offset:p_offset + p_filesz]))
    return segs


def address_taken(elf: str, funcs: dict[int, str], literals: set[int],
                  objects: list[tuple[int, int]]) -> set[str]:
    """Functions whose Thumb address (addr | 1) is a literal-pool word the code
    loads, or a word of a data object (the vector table left out): the only
    candidates of an indirect call, since GCC for Cortex-M materialises
    function addresses from literal pools or initialised data."""
    words = set(literals)
    for lo, hi in objects:
        words.update(range(lo & ~3, hi, 4))
    taken = set()
    for base, blob in load_image(elf):
        for off in range(0, len(blob) - 3, 4):
            if base + off not in words:
                continue
            word = int.from_bytes(blob[off:off + 4], "little")
            if word & 1 and (word & ~1) in funcs:
                taken.add(funcs[word & ~1])
    return taken


def relocated_words(readelf: str, elf: str) -> set[int] | None:
    """Addresses of the words that hold an absolute address (R_ARM_ABS32),
    kept in the ELF by the linker's --emit-relocs; None when absent."""
    text = run([readelf, "-rW", elf])
    if "R_ARM_" not in text:
        return None
    out = set()
    loaded = True
    for line in text.splitlines():
        if line.startswith("Relocation section "):
            # Debug sections are not loaded and have address 0: their offsets
            # are not addresses and may coincide with one in .text.
            loaded = not line.split("'")[1].startswith(".rel.debug")
            continue
        parts = line.split()
        if loaded and len(parts) >= 3 and parts[2] == "R_ARM_ABS32":
            out.add(int(parts[0], 16))
    return out


def data_objects(symtab: str, skip: str) -> list[tuple[int, int]]:
    """(start, end) of every OBJECT symbol but `skip`."""
    out = []
    for line in symtab.splitlines():
        parts = line.split()
        if len(parts) >= 8 and parts[3] == "OBJECT" and parts[7] != skip and parts[2].isdigit():
            start = int(parts[1], 16)
            out.append((start, start + int(parts[2])))
    return out


class Graph:
    def __init__(self, frames, calls, indirect, dynamic, exclude, indirect_targets=()):
        self.frames, self.calls, self.indirect, self.dynamic = frames, calls, indirect, dynamic
        self.exclude = set(exclude)
        self.indirect_targets = sorted(indirect_targets)
        self.memo: dict[str, tuple[int | None, list[str]]] = {}
        self.problems: set[str] = set()

    def worst(self, fn: str, path: tuple[str, ...] = ()) -> tuple[int | None, list[str]]:
        """Worst stack from entering fn, and the path that reaches it (None: unbounded)."""
        if fn in self.memo:
            return self.memo[fn]
        if fn in path:
            self.problems.add(f"recursion: {' -> '.join(path[path.index(fn):] + (fn,))}")
            return None, [fn]
        frame = self.frames.get(fn)
        if frame is None:
            self.problems.add(f"no frame size known for {fn}")
            frame = 0
        if self.dynamic.get(fn):
            self.problems.add(f"dynamic stack in {fn}")
        callees = set(self.calls.get(fn, ()))
        if self.indirect.get(fn):
            if not self.indirect_targets:
                self.problems.add(f"indirect call in {fn} and no address-taken function")
            callees |= set(self.indirect_targets)
        best, best_path, unbounded = 0, [], False
        for callee in sorted(callees):
            if callee in self.exclude:
                continue
            w, p = self.worst(callee, path + (fn,))
            if w is None:
                unbounded = True
                continue
            if w > best:
                best, best_path = w, p
        result = (None if unbounded else frame + best, [fn] + best_path)
        self.memo[fn] = result
        return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--objs", nargs="*", default=[])
    ap.add_argument("--json")
    ap.add_argument("--max-flash", type=int)
    ap.add_argument("--max-ram", type=int)
    ap.add_argument("--max-stack", type=int)
    ap.add_argument("--forbid", nargs="*", default=[])
    ap.add_argument("--exclude", nargs="*", default=["auvmpc_smoke_fault"],
                    help="functions cut from the call graph (deliberate fault tests)")
    ap.add_argument("--code-range", default=f"{0:#x}:{CODE_END:#x}", help="flash addresses LO:HI")
    ap.add_argument("--ram-range", action="append", default=None, help="RAM addresses LO:HI (repeatable)")
    ap.add_argument("--preempting", default=None, help="handler that pre-empts the others (one more level)")
    ap.add_argument("--no-indirect", nargs="+", action="extend", default=[],
                    help="functions whose call through a pointer reaches nothing in this image "
                         "(a host test hook that is NULL on the board)")
    args = ap.parse_args()

    def parse_range(text: str) -> tuple[int, int]:
        try:
            lo, hi = (int(x, 0) for x in text.split(":"))
        except ValueError:
            print(f"footprint: bad range {text!r} (expected LO:HI, e.g. 0x20000000:0x20020000)", file=sys.stderr)
            raise SystemExit(2)
        return lo, hi

    code_lo, code_hi = parse_range(args.code_range)
    ram_ranges = [parse_range(r) for r in (args.ram_range or [f"{RAM_LO:#x}:{RAM_HI:#x}"])]

    if not os.path.exists(args.elf):
        print(f"footprint: {args.elf}: no such file", file=sys.stderr)
        return 2
    readelf = tool(args.objdump, "readelf")
    secs = sections(readelf, args.elf)
    flash = sum(s for n, (s, a) in secs.items() if code_lo <= a < code_hi and n != STORAGE_SECTION)
    flash += secs.get(".data", (0, 0))[0]
    ram = sum(s for n, (s, a) in secs.items()
              if any(lo <= a < hi for lo, hi in ram_ranges) and n != STACK_SECTION)
    stack_reserved = secs.get(STACK_SECTION, (0, 0))[0]

    funcs, aliases = func_symbols(readelf, args.elf)
    literals: set[int] = set()
    dis = disassembly(args.objdump, args.elf, funcs, literals)
    for d in dis.values():
        d["calls"] = {aliases.get(c, c) for c in d["calls"]}
    su_frames, ci_edges = gcc_stack_info(args.objs)
    names_in_elf = set(dis)
    frames, calls, indirect, dynamic = {}, {}, {}, {}
    mismatches = []
    for name, d in dis.items():
        su = su_frames.get(name)
        frames[name] = max(d["frame"], su[0]) if su else d["frame"]
        if su and su[0] != d["frame"]:
            mismatches.append((name, su[0], d["frame"]))
        calls[name] = set(d["calls"]) | {c for c in ci_edges.get(name, ()) if c in names_in_elf}
        indirect[name] = d["indirect"]
        dynamic[name] = d["dynamic"] or (su is not None and su[1] != "static")
    for name in args.no_indirect:
        if name not in indirect:
            print(f"footprint: --no-indirect {name}: no such function in {args.elf}", file=sys.stderr)
            return 2
        indirect[name] = False
    # The naked fatal stub branches (not calls) to the C part on its own stack.
    calls.get(FATAL_STUB, set()).discard(FATAL_C)

    symtab = run([readelf, "-sW", args.elf])
    m = re.search(r"^\s*\d+:\s+([0-9a-f]+)\s+(\d+)\s+OBJECT\s+\S+\s+\S+\s+\S+\s+auvmpc_vector_table$", symtab, re.M)
    vectors = []
    table = (0, 0)
    if m:
        table = (int(m.group(1), 16), int(m.group(1), 16) + int(m.group(2)))
        vectors = vector_targets(args.objdump, args.elf, funcs, table[0], int(m.group(2)) // 4)
    relocs = relocated_words(readelf, args.elf)
    if relocs is not None:
        # Exact: the words the linker relocated to an address, vector table aside.
        taken = address_taken(args.elf, funcs, {a for a in relocs if not table[0] <= a < table[1]}, [])
    else:
        taken = address_taken(args.elf, funcs, literals, data_objects(symtab, "auvmpc_vector_table"))
    g = Graph(frames, calls, indirect, dynamic, args.exclude, taken)
    isrs = sorted({v for v in vectors if v not in (THREAD_ROOT, FATAL_STUB, args.preempting)})
    thread, thread_path = g.worst(THREAD_ROOT)
    isr_worst, isr_path = 0, []
    for isr in isrs:
        w, p = g.worst(isr)
        if w is None:
            isr_worst = None
            break
        if w > isr_worst:
            isr_worst, isr_path = w, p
    fatal, _ = g.worst(FATAL_C)
    stub = frames.get(FATAL_STUB, 0)
    pre_worst, pre_path = (0, [])
    if args.preempting:
        pre_worst, pre_path = g.worst(args.preempting)
    total = None
    if thread is not None and isr_worst is not None and pre_worst is not None:
        total = thread + EXC_FRAME + isr_worst + EXC_FRAME + stub
        if args.preempting:
            total += pre_worst + EXC_FRAME

    linked = all_symbol_names(readelf, args.elf)
    forbidden = sorted(s for s in args.forbid if s in linked)

    report = {
        "elf": args.elf,
        "flash_bytes": flash,
        "static_ram_bytes": ram,
        "stack_reserved_bytes": stack_reserved,
        "ram_with_stack_bytes": ram + stack_reserved,
        "stack_worst_bytes": total,
        "stack_thread_bytes": thread,
        "stack_thread_path": thread_path,
        "stack_isr_bytes": isr_worst,
        "stack_isr_path": isr_path,
        "stack_preempting_bytes": pre_worst if args.preempting else None,
        "stack_preempting_path": pre_path,
        "fault_stack_bytes": fatal,
        "interrupt_handlers": isrs,
        "sections": {n: {"size": s, "addr": a} for n, (s, a) in secs.items()},
        "excluded": sorted(args.exclude),
        "indirect_call_targets": sorted(taken),
        "problems": sorted(g.problems),
        "su_vs_disassembly_mismatches": [{"function": n, "su": a, "prologue": b} for n, a, b in sorted(mismatches)],
        "forbidden_symbols": forbidden,
    }
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report, fh, indent=2)

    def kib(n):
        return "unbounded" if n is None else f"{n} B ({n / 1024:.1f} KiB)"

    print(f"footprint of {args.elf}")
    print(f"  flash        {kib(flash)}")
    print(f"  static RAM   {kib(ram)}  (.data + .bss; with the {stack_reserved} B stack region: {kib(ram + stack_reserved)})")
    pre = f" + pre-empting {pre_worst} + exception {EXC_FRAME}" if args.preempting else ""
    print(f"  worst stack  {kib(total)}  = thread {thread} + exception {EXC_FRAME} + ISR {isr_worst} "
          f"+ exception {EXC_FRAME} + fault entry {stub}{pre}")
    print(f"  thread path  {' -> '.join(thread_path)}")
    if isr_path:
        print(f"  ISR path     {' -> '.join(isr_path)}")
    if args.preempting:
        print(f"  pre-empting  {pre_worst} + exception {EXC_FRAME}: {' -> '.join(pre_path)}")
    print(f"  fault stack  {fatal} of {FAULT_STACK_BYTES} B")
    if args.exclude:
        print(f"  excluded     {', '.join(sorted(args.exclude))}")
    if any(indirect.values()):
        print(f"  indirect     calls through pointers bounded over the address-taken functions: "
              f"{', '.join(sorted(taken))}")
    for p in sorted(g.problems):
        print(f"  problem      {p}")

    failures = []
    if args.max_flash is not None and flash >= args.max_flash:
        failures.append(f"flash {flash} B >= limit {args.max_flash} B")
    if args.max_ram is not None and ram >= args.max_ram:
        failures.append(f"static RAM {ram} B >= limit {args.max_ram} B")
    if args.max_stack is not None:
        if total is None or g.problems:
            failures.append("worst stack cannot be bounded: " + "; ".join(sorted(g.problems)))
        elif total >= args.max_stack:
            failures.append(f"worst stack {total} B >= limit {args.max_stack} B")
        if total is not None and total > stack_reserved:
            failures.append(f"worst stack {total} B exceeds the reserved {stack_reserved} B")
    if fatal is not None and fatal > FAULT_STACK_BYTES:
        failures.append(f"fault path needs {fatal} B > fault stack {FAULT_STACK_BYTES} B")
    if forbidden:
        failures.append(f"forbidden symbols linked in: {', '.join(forbidden)}")
    for f in failures:
        print(f"footprint: FAIL: {f}", file=sys.stderr)
    if failures:
        return 1
    if any(x is not None for x in (args.max_flash, args.max_ram, args.max_stack)):
        print(f"footprint: OK (limits flash {args.max_flash}, static RAM {args.max_ram}, stack {args.max_stack})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
