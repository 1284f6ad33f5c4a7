"""The timing-point compiler: GCC's instrumented x86-64 assembly of a firmware file in, the
same code with the vmcu's points written inline out (docs/vmcu.md "Time", "Speed").

    python3 points.py --mode timed|zero [--costs COSTS.toml] IN.s OUT.s
    python3 points.py --c-defines [--costs COSTS.toml]   (the built-in costs, for timing.c)

A node's firmware is compiled to assembly with the compiler's own instrumentation:
SanitizerCoverage's trace-pc (a call at the start of every basic block) and ThreadSanitizer's
(a call before every load and store of memory that is not a local variable; volatile ones
apart). Every such call is a
place where every caller-saved register and the flags are dead, so it can be replaced by code
that uses them. This tool replaces each one:

  trace-pc                a *block point*: the block's cost (COSTS.toml: a cost per host
                          instruction of the block, by class, and library operations by their
                          XC16 cycle counts) is added to the cycle counter and compared with
                          the deadline; only when an event is due is the vmcu called
                          (vmcu_block_reached)
  plain load/store        a *data point*: the same with the cost of a data access; 4-byte
                          accesses go to vmcu_wide_read / vmcu_wide_write (two 16-bit halves,
                          tearable, as on the chip)
  volatile load/store     a register of the SFR file, where the code says which (the address
                          traced back through the instructions that set %rdi): vmcu_sfr_read
                          / vmcu_sfr_write with its word (refresh, commit, pop, strobe); a
                          variable the code names: a data point; else vmcu_vol_readN /
                          vmcu_vol_writeN, which decide by the address
  range access            vmcu_range_access (a struct copy)

In the zero-time build (--mode zero) block and data points are left out; only register
accesses reach the vmcu. The result is assembled as usual. Anything the tool does not
recognise is left as it is, and a call to an instrumentation entry it does not know is an
error, so the build fails rather than run with a point missing.
"""

from __future__ import annotations

import argparse
import re
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

CALL = re.compile(r"^(\s*)(call|jmp)\s+([A-Za-z_.$][\w.$]*)(@PLT)?\s*$")
LABEL = re.compile(r"^([A-Za-z_.$][\w.$]*):")
INSN = re.compile(r"^\s+([a-z][a-z0-9]*)\b(.*)$")
TSAN = re.compile(r"__tsan_(unaligned_|volatile_)?(read|write)(\d+)$")

DEFAULT_COSTS = Path(__file__).resolve().parent.parent / "costs.toml"
# The firmware's name for the SFR file (include/vmcu_sfr.h): word w is the register at 2w.
SFR_FILE = "vmcu_sfr_file"


@dataclass
class Costs:
    """What the points charge, in instruction cycles (COSTS.toml, docs/vmcu.md)."""

    block: int = 4            # every basic block
    per_insn: int = 0         # every host instruction of the block (0: the block cost only)
    mem: int = 1              # a data access of up to 16 bits
    wide_halves: bool = False  # accesses wider than 16 bits: two halves, tearable
    ops: dict[str, int] = field(default_factory=dict)    # host mnemonic -> extra cycles
    calls: dict[str, int] = field(default_factory=dict)  # library function -> cycles

    @classmethod
    def load(cls, path: Path) -> Costs:
        raw = tomllib.loads(path.read_text())
        pts = raw.get("points", {})
        return cls(block=int(pts.get("block", 4)), per_insn=int(pts.get("per_insn", 0)),
                   mem=int(pts.get("mem", 1)), wide_halves=bool(pts.get("wide_halves", False)),
                   ops={k: int(v) for k, v in raw.get("ops", {}).items()},
                   calls={k: int(v) for k, v in raw.get("calls", {}).items()})


class PointError(Exception):
    """The assembly holds an instrumentation call this tool cannot translate."""


# ------------------------------------------------------------------ where an access points

REGS = {
    "rax": ("rax", "eax", "ax", "al", "ah"), "rbx": ("rbx", "ebx", "bx", "bl", "bh"),
    "rcx": ("rcx", "ecx", "cx", "cl", "ch"), "rdx": ("rdx", "edx", "dx", "dl", "dh"),
    "rsi": ("rsi", "esi", "si", "sil"), "rdi": ("rdi", "edi", "di", "dil"),
    "rbp": ("rbp", "ebp", "bp", "bpl"), "rsp": ("rsp", "esp", "sp", "spl"),
    **{f"r{n}": (f"r{n}", f"r{n}d", f"r{n}w", f"r{n}b") for n in range(8, 16)},
}
FAMILY = {name: fam for fam, names in REGS.items() for name in names}
CALLEE_SAVED = {"rbx", "rbp", "r12", "r13", "r14", "r15"}
# Instructions that read, never write, their last operand.
READS_LAST = re.compile(r"^(cmp|test|bt|push|ucomis|comis|j|call|prefetch)")
# Instructions that write registers they do not name (the families they clobber).
IMPLICIT = [(re.compile(r"^(cltq|cwtl|cbtw)$"), {"rax"}),
            (re.compile(r"^(cqto|cltd|cwtd)$"), {"rdx"}),
            (re.compile(r"^(i?mul|i?div)[bwlq]?$"), {"rax", "rdx"}),
            (re.compile(r"^(rep|movs|stos|lods|scas|cmps)"), {"rcx", "rsi", "rdi", "rax"}),
            (re.compile(r"^(cpuid|rdtsc|rdtscp|syscall|lahf)$"), {"rax", "rbx", "rcx", "rdx"}),
            (re.compile(r"^cmpxchg"), {"rax", "rdx"})]
SYMREF = re.compile(r"^(?:(-?\d+)\+)?([A-Za-z_.$][\w.$]*)(?:\+(-?\d+))?(@GOTPCREL)?\(%rip\)$")
REGREF = re.compile(r"^(-?\d*)\(%(\w+)\)$")


def operands(text: str) -> list[str]:
    """AT&T operands, split at the commas outside parentheses."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip():
        out.append(cur.strip())
    return out


def _reg(op: str) -> str | None:
    return FAMILY.get(op[1:]) if op.startswith("%") else None


def writes(line: str) -> set[str]:
    """The register families an instruction may write (calls: every caller-saved one)."""
    m = INSN.match(line)
    if m is None:
        return set()
    op, ops = m.group(1), operands(m.group(2).split("#")[0])
    if op == "call":
        return set(REGS) - CALLEE_SAVED - {"rsp"}
    out = set()
    for pat, fams in IMPLICIT:
        if pat.match(op):
            out |= fams
    if op.startswith("xchg") or op.startswith("xadd"):
        out |= {r for r in map(_reg, ops) if r}
    elif ops and not READS_LAST.match(op):
        r = _reg(ops[-1])
        if r:
            out.add(r)
    return out


class Addresses:
    """What an instrumentation call's %rdi holds, where the function's code says so: a symbol
    and an offset (a global variable, or a register of the SFR file), else None."""

    def __init__(self, lines: list[str]) -> None:
        self.lines = lines
        # Per function: each callee-saved register's definitions (one: a value it keeps).
        self.defs: dict[int, dict[str, list[int]]] = {}
        fn_start = 0
        for i, line in enumerate(lines):
            if line.startswith("\t.cfi_startproc"):
                fn_start = i
                self.defs[fn_start] = {}
            for r in writes(line) & CALLEE_SAVED:
                self.defs.setdefault(fn_start, {}).setdefault(r, []).append(i)
        self.fn_at: list[int] = []
        fn_start = 0
        for i, line in enumerate(lines):
            if line.startswith("\t.cfi_startproc"):
                fn_start = i
            self.fn_at.append(fn_start)

    def value(self, reg: str, before: int, depth: int = 0) -> tuple[str, int] | None:
        """The (symbol, offset) in register family `reg` just before line `before`."""
        if depth > 8:
            return None
        for i in range(before - 1, -1, -1):
            line = self.lines[i]
            if LABEL.match(line) or line.startswith("\t.cfi_startproc"):
                break
            if reg in writes(line):
                return self._def_value(reg, i, depth)
        # Across a label: a callee-saved register defined once in the function keeps it.
        if reg in CALLEE_SAVED:
            defs = self.defs.get(self.fn_at[before], {}).get(reg, [])
            if len(defs) == 1 and defs[0] < before:
                return self._def_value(reg, defs[0], depth)
        return None

    def _def_value(self, reg: str, i: int, depth: int) -> tuple[str, int] | None:
        m = INSN.match(self.lines[i])
        if m is None:
            return None
        op, ops = m.group(1), operands(m.group(2).split("#")[0])
        if len(ops) != 2 or ops[1] != f"%{reg}":
            return None
        src = ops[0]
        if op == "leaq":
            s = SYMREF.match(src)
            if s and not s.group(4):
                return s.group(2), int(s.group(1) or 0) + int(s.group(3) or 0)
            r = REGREF.match(src)
            if r and FAMILY.get(r.group(2)) == r.group(2):
                v = self.value(r.group(2), i, depth + 1)
                return (v[0], v[1] + int(r.group(1) or 0)) if v else None
            return None
        if op == "movq":
            s = SYMREF.match(src)
            if s and s.group(4) and not s.group(1) and not s.group(3):
                return s.group(2), 0
            r = _reg(src)
            if r and src[1:] == r:
                return self.value(r, i, depth + 1)
        return None


def _is_directive(line: str) -> bool:
    s = line.lstrip()
    return s.startswith(".") and not LABEL.match(s)


class Rewriter:
    """One file's rewrite."""

    def __init__(self, mode: str, costs: Costs) -> None:
        self.mode = mode
        self.costs = costs
        self.n = 0
        self.out: list[str] = []

    # ------------------------------------------------------------------ block costs

    def block_costs(self, lines: list[str]) -> dict[int, int]:
        """The cost of the block each trace-pc site starts: the site's own cost plus that of
        the host instructions up to the next site, label, jump or return (the code a block
        point stands for), each by its class."""
        cost: dict[int, int] = {}
        site = None
        for i, line in enumerate(lines):
            m = CALL.match(line)
            if m and m.group(3) == "__sanitizer_cov_trace_pc":
                site = i
                cost[i] = self.costs.block
                if m.group(2) == "jmp":
                    site = None
                continue
            if LABEL.match(line):
                site = None
                continue
            if site is None or _is_directive(line) or not line.strip():
                continue
            mi = INSN.match(line)
            if mi is None:
                continue
            op = mi.group(1)
            if m and TSAN.match(m.group(3)):
                continue  # a point of its own
            extra = self.costs.per_insn
            if m and m.group(2) == "call":
                extra += self.costs.calls.get(m.group(3), 0)
            else:
                extra += self.costs.ops.get(op, 0)
            cost[site] += extra
            if op.startswith("j") or op in ("ret", "ud2"):
                site = None
        return cost

    # ------------------------------------------------------------------ emitted code

    def _label(self) -> str:
        self.n += 1
        return f".Lvmcu_pt{self.n}"

    def point(self, indent: str, cost: int, reached: str, arg: str = "%edi") -> list[str]:
        """Add cost to the cycle counter (%rax is free here); when the deadline is met call
        `reached` with the cost in `arg` (a data point keeps its address in %rdi)."""
        done = self._label()
        return [f"{indent}movq\tvmcu_now(%rip), %rax",
                f"{indent}addq\t${cost}, %rax",
                f"{indent}movq\t%rax, vmcu_now(%rip)",
                f"{indent}cmpq\tvmcu_deadline(%rip), %rax",
                f"{indent}jb\t{done}",
                f"{indent}movl\t${cost}, {arg}",
                f"{indent}call\t{reached}@PLT",
                f"{done}:"]

    @staticmethod
    def tail(indent: str, body: list[str]) -> list[str]:
        """A replaced tail call: the code, then the return it stood for (%rax kept, the
        stack aligned for the call inside)."""
        return ([f"{indent}pushq\t%rax", f"{indent}.cfi_adjust_cfa_offset 8"] + body +
                [f"{indent}popq\t%rax", f"{indent}.cfi_adjust_cfa_offset -8", f"{indent}ret"])

    def replace(self, indent: str, kind: str, sym: str, block_cost: int | None,
                where: tuple[str, int] | None = None) -> list[str]:
        """The code for one instrumentation call; `where` is what its address is known to be
        (a symbol and an offset), if the code says so."""
        timed = self.mode == "timed"
        if sym == "__sanitizer_cov_trace_pc":
            if not timed:
                return []
            return self.point(indent, block_cost or self.costs.block, "vmcu_block_reached")
        if sym in ("__tsan_init", "__tsan_func_entry", "__tsan_func_exit"):
            return []
        if sym in ("__tsan_read_range", "__tsan_write_range"):
            return [f"{indent}call\tvmcu_range_access@PLT"] if timed else []
        m = TSAN.match(sym)
        if m:
            prefix, rw, size = m.group(1) or "", m.group(2), int(m.group(3))
            if where is not None and where[0] == SFR_FILE:
                # A register, known here: straight to the SFR file, its word as the argument.
                return [f"{indent}movl\t${where[1] // 2}, %edi",
                        f"{indent}call\tvmcu_sfr_{rw}@PLT"]
            if timed and size == 4 and self.costs.wide_halves:
                # Two 16-bit halves on the dsPIC30F: tearable (points.c). 8-byte accesses are
                # pointers on the host, one word on the chip.
                return [f"{indent}movl\t${size}, %esi",
                        f"{indent}call\tvmcu_wide_{rw}@PLT"]
            if prefix == "volatile_" and where is None:
                return [f"{indent}call\tvmcu_vol_{rw}{size}@PLT"]  # decided by the address
            if not timed:
                return []
            return self.point(indent, self.costs.mem, "vmcu_mem_reached", "%esi")
        raise PointError(f"an instrumentation call this tool does not translate: {sym}")

    def rewrite(self, text: str) -> str:
        lines = text.splitlines()
        costs = self.block_costs(lines)
        addresses = Addresses(lines)
        out = []
        for i, line in enumerate(lines):
            m = CALL.match(line)
            if m is None:
                out.append(line)
                continue
            indent, kind, sym = m.group(1), m.group(2), m.group(3)
            if not (sym.startswith("__sanitizer_") or sym.startswith("__tsan_")
                    or sym.startswith("__asan_")):
                out.append(line)
                continue
            where = addresses.value("rdi", i) if TSAN.match(sym) else None
            body = self.replace(indent, kind, sym, costs.get(i), where)
            if kind == "jmp":
                out.extend(self.tail(indent, body) if any("call" in b for b in body)
                           else body + [f"{indent}ret"])
            else:
                out.extend(body)
        return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", choices=("timed", "zero"))
    ap.add_argument("--costs", type=Path, default=DEFAULT_COSTS)
    ap.add_argument("--c-defines", action="store_true",
                    help="print the built-in block and data costs as -D flags (timing.c)")
    ap.add_argument("src", type=Path, nargs="?")
    ap.add_argument("dst", type=Path, nargs="?")
    args = ap.parse_args(argv)
    costs = Costs.load(args.costs)
    if args.c_defines:
        print(f"-DVMCU_BUILT_BLOCK={costs.block} -DVMCU_BUILT_MEM={costs.mem}")
        return 0
    if args.mode is None or args.src is None or args.dst is None:
        ap.error("--mode, IN.s and OUT.s are needed")
    try:
        text = Rewriter(args.mode, costs).rewrite(args.src.read_text())
    except PointError as e:
        print(f"{args.src}: {e}", file=sys.stderr)
        return 1
    tmp = args.dst.with_name(args.dst.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.dst)
    return 0


if __name__ == "__main__":
    sys.exit(main())
