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

  trace-pc                a *block point*: the block's cost (COSTS.toml: the block, and the
                          library work the block stands for on the chip, see Library below)
                          is added to the cycle counter and compared with the deadline; only
                          when an event is due is the vmcu called (vmcu_block_reached)
  plain load/store        a *data point*: the same with the cost of a data access; 4-byte
                          accesses go to vmcu_wide_read / vmcu_wide_write (two 16-bit halves,
                          tearable, as on the chip)
  volatile load/store     a register of the SFR file, where the code says which (the address
                          traced back through the instructions that set %rdi): vmcu_sfr_read
                          / vmcu_sfr_write with its word (refresh, commit, pop, strobe); a
                          variable the code names: a data point; else vmcu_vol_readN /
                          vmcu_vol_writeN, which decide by the address
  range access            vmcu_range_access (a struct copy)

Library: one host instruction can be a library routine on the dsPIC30F, which has a 16-bit
ALU, a 17x17 multiplier and an iterative divide, and no floating point. A block is charged,
on top of its own cost, by the class of each such instruction in it (COSTS.toml [library],
docs/vmcu.md "Charged library time"): single-float arithmetic, comparison and conversion
(software float on the chip; double is float there, so the host's float<->double conversions
cost nothing); an integer divide, or the widening multiply a compiler divides by a constant
with, is the hardware divide (REPEAT + DIV, `div16`) when its operand was just extended from
16 bits, else the 32-bit library divide (`div32`); a two-operand multiply is the hardware's
(nothing extra) when its register operands were just extended from 16 bits, else a 32-bit
multiply (`mul32`); a call to a math function (sinf, cosf, sincosf = both, atan2f, sqrtf) is
charged by [calls]. An interrupt service routine (a function named _<source>Interrupt) is
charged XC16's context save at its entry block and its restore at each block that returns
([isr]: all of W0-W7 when it calls a function, a few registers when it is a leaf). Node
firmware is compiled without auto-vectorization, so one host instruction is one operation.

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
# The labels code can reach other than by falling through: a function and GCC's local jump
# targets (.L<n>). The debug information's own labels (.LVL, .LBB, .LFB, ...) are not.
TARGET = re.compile(r"^(\.L\d+|[A-Za-z_$][\w.$]*):")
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
    library: dict[str, int] = field(default_factory=dict)  # operation class -> cycles
    calls: dict[str, int] = field(default_factory=dict)    # math function -> cycles
    isr: dict[str, int] = field(default_factory=dict)      # context save/restore -> cycles

    @classmethod
    def load(cls, path: Path) -> Costs:
        raw = tomllib.loads(path.read_text())
        pts = raw.get("points", {})
        costs = cls(block=int(pts.get("block", 4)), per_insn=int(pts.get("per_insn", 0)),
                    mem=int(pts.get("mem", 1)),
                    wide_halves=bool(pts.get("wide_halves", False)),
                    library={k: int(v) for k, v in raw.get("library", {}).items()},
                    calls={k: int(v) for k, v in raw.get("calls", {}).items()},
                    isr={k: int(v) for k, v in raw.get("isr", {}).items()})
        for table, names in (("library", LIBRARY_CLASSES), ("isr", ISR_COSTS)):
            have = getattr(costs, table)
            if set(have) != set(names):
                raise PointError(
                    f"{path}: [{table}] must give exactly {sorted(names)}; missing "
                    f"{sorted(set(names) - set(have))}, unknown {sorted(set(have) - set(names))}")
        return costs


# ------------------------------------------------------------------ library work on the chip

# The classes of host instructions that are more than one instruction on the dsPIC30F.
LIBRARY_CLASSES = ("float_add", "float_mul", "float_div", "float_cmp", "float_from_int",
                   "float_to_int", "div16", "div32", "mul32")
ISR_COSTS = ("save_calls", "restore_calls", "save_leaf", "restore_leaf")
FLOAT_OPS = {
    **{f"{op}{t}": cls for t in ("ss", "sd") for op, cls in (
        ("add", "float_add"), ("sub", "float_add"), ("mul", "float_mul"),
        ("div", "float_div"), ("min", "float_cmp"), ("max", "float_cmp"),
        ("comi", "float_cmp"), ("ucomi", "float_cmp"))},
    **{f"cmp{p}{t}": "float_cmp" for t in ("ss", "sd")
       for p in ("eq", "lt", "le", "unord", "neq", "nlt", "nle", "ord")},
}
SQRT_OPS = ("sqrtss", "sqrtsd")  # charged as a call to sqrtf
DIVIDE = re.compile(r"^i?div[bwlq]$")
FLOAT_CONV = re.compile(r"^cvt(t?)(ss|sd|si)2(ss|sd|si)[lq]?$")
# Producers that leave a register holding a value extended from 16 bits or fewer.
NARROW = re.compile(r"^(movs|movz)(bw|bl|bq|wl|wq|x)$|^(cwtl|cbtw)$")
ISR_NAME = re.compile(r"^_[A-Za-z0-9]+Interrupt$")
# Math functions the host may call for what the firmware writes (sincosf: GCC's merge of a
# sinf and a cosf of one angle; the chip's library has none, so it costs both).
MERGED_CALLS = {"sincosf": ("sinf", "cosf")}


class PointError(Exception):
    """The assembly holds an instrumentation call this tool cannot translate, or the cost
    table is incomplete."""


# Math functions the firmware may call; each must be priced in costs.toml [calls].
MATH_FUNCTIONS = {f"{n}{s}" for n in ("sin", "cos", "tan", "asin", "acos", "atan", "atan2",
                                      "sqrt", "exp", "log", "log10", "pow", "fmod", "floor",
                                      "ceil", "round", "lround", "sincos", "hypot", "fabs")
                  for s in ("", "f")}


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
            if TARGET.match(line) or line.startswith("\t.cfi_startproc"):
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
        # In the function being read: None (not an ISR), else whether the ISR calls out.
        self.isr: bool | None = None

    @staticmethod
    def functions(lines: list[str]) -> dict[str, bool | None]:
        """Every function of the file: None for a plain one; for an interrupt service
        routine, whether it calls another function (XC16 then saves all of W0-W7)."""
        out: dict[str, bool | None] = {}
        name = None
        for line in lines:
            m = re.match(r"^\s*\.type\s+([\w.$]+),\s*@function", line)
            if m:
                name = m.group(1)
                out[name] = False if ISR_NAME.match(name) else None
                continue
            c = CALL.match(line)
            if c and name is not None and out[name] is not None and not (
                    c.group(3).startswith("__sanitizer_") or c.group(3).startswith("__tsan_")):
                out[name] = True
        return out

    # ------------------------------------------------------------------ block costs

    def block_costs(self, lines: list[str]) -> dict[int, int]:
        """The cost of the block each trace-pc site starts: the site's own cost plus that of
        the host instructions up to the next site, label, jump or return (the code a block
        point stands for), each by its class."""
        cost: dict[int, int] = {}
        site = None
        functions = self.functions(lines)
        entry = False
        for i, line in enumerate(lines):
            m = CALL.match(line)
            if m and m.group(3) == "__sanitizer_cov_trace_pc":
                site = i
                cost[i] = self.costs.block
                if entry and self.isr is not None:
                    cost[i] += self.costs.isr["save_calls" if self.isr else "save_leaf"]
                entry = False
                if m.group(2) == "jmp":  # the block point of a block that returns
                    if self.isr is not None:
                        cost[i] += self.costs.isr["restore_calls" if self.isr else
                                                  "restore_leaf"]
                    site = None
                continue
            lm = LABEL.match(line)
            if lm:
                if lm.group(1) in functions:
                    self.isr = functions[lm.group(1)]
                    entry = True
                if TARGET.match(line):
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
            if m:  # a call, or a tail call (jmp) of a function
                extra += self.call_cost(m.group(3))
                if m.group(2) == "jmp" and self.isr is not None:
                    # A tail call out of an ISR: its context restore, with the block.
                    extra += self.costs.isr["restore_calls" if self.isr else "restore_leaf"]
            else:
                extra += self.library_cost(lines, i, op, mi.group(2))
            cost[site] += extra
            if op.startswith("j") or op in ("ret", "ud2"):
                site = None
        return cost

    def call_cost(self, sym: str) -> int:
        """What a call costs beyond the block: a math function by [calls]; an unknown math
        function is an error (it would cost nothing)."""
        names = MERGED_CALLS.get(sym, (sym,))
        if all(n in self.costs.calls for n in names):
            return sum(self.costs.calls[n] for n in names)
        if sym in MATH_FUNCTIONS:
            raise PointError(f"a call to {sym}, which costs.toml [calls] does not price")
        return 0

    def library_cost(self, lines: list[str], i: int, op: str, args: str) -> int:
        """The extra cycles of the host instruction at line i: the library routine or
        multi-cycle instruction it stands for on the chip."""
        lib = self.costs.library
        if op in FLOAT_OPS:
            return lib[FLOAT_OPS[op]]
        if op in SQRT_OPS:
            return self.call_cost("sqrtf")
        conv = FLOAT_CONV.match(op)
        if conv:
            src, dst = conv.group(2), conv.group(3)
            if src == "si":
                return lib["float_from_int"]
            return lib["float_to_int"] if dst == "si" else 0
        ops = operands(args.split("#")[0])
        regs = [r for r in map(_reg, ops) if r]
        if DIVIDE.match(op):
            return lib["div16"] if op.endswith(("w", "b")) or self.narrow(lines, i, regs) \
                else lib["div32"]
        if re.match(r"^i?mul[bwlq]?$", op):
            if len(ops) == 1 or self.by_reciprocal(lines, i, ops):
                # A compiler's division by a constant: a product with its reciprocal, shifted.
                return lib["div16"] if self.narrow(lines, i, regs) else lib["div32"]
            return 0 if op.endswith(("w", "b")) or self.narrow(lines, i, regs) \
                else lib["mul32"]
        return 0

    @staticmethod
    def by_reciprocal(lines: list[str], i: int, ops: list[str]) -> bool:
        """Whether the multiply at line i is a division by a constant: a factor wider than
        16 bits whose product is then shifted right by 32 or more."""
        imm = [o for o in ops if o.startswith("$")]
        if not imm or abs(int(imm[0][1:], 0)) < 0x10000:
            return False
        for line in lines[i + 1:i + 4]:
            m = INSN.match(line)
            if m and re.match(r"^(shr|sar)[lq]$", m.group(1)):
                sh = operands(m.group(2))
                if not sh or not sh[0].startswith("$"):
                    return False
                return int(sh[0][1:], 0) >= (32 if m.group(1).endswith("q") else 16)
        return False

    @staticmethod
    def narrow(lines: list[str], i: int, regs: list[str]) -> bool:
        """Whether every register in `regs` was last written, on the straight-line code
        before line i (back to a jump target or the function's start), by an extension from
        16 bits or fewer: a 16-bit value in a host register."""
        if not regs:
            return False
        for reg in regs:
            for j in range(i - 1, -1, -1):
                line = lines[j]
                if TARGET.match(line) or line.startswith("\t.cfi_startproc"):
                    return False
                if reg in writes(line):
                    mj = INSN.match(line)
                    if mj is None or not NARROW.match(mj.group(1)):
                        return False
                    break
            else:
                return False
        return True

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

    def divide(self, line: str, op: str, args: str) -> list[str]:
        """A host divide with the divisor checked first: a zero divisor is the chip's math
        error trap (vmcu_math_error_trap, points.c), and the divide is skipped, instead of
        the host's SIGFPE. The trap keeps every register; the call steps over the red zone
        (a leaf function may keep data below %rsp)."""
        ops = operands(args.split("#")[0])
        if len(ops) != 1:
            raise PointError(f"a divide with operands this tool does not read: {line.strip()}")
        divisor = ops[0]
        width = op[-1]
        indent = re.match(r"^(\s*)", line).group(1)
        go, done = self._label(), self._label()
        check = (f"{indent}test{width}\t{divisor}, {divisor}" if divisor.startswith("%")
                 else f"{indent}cmp{width}\t$0, {divisor}")
        return [check, f"{indent}jne\t{go}",
                f"{indent}leaq\t-128(%rsp), %rsp",
                f"{indent}call\tvmcu_math_error_trap@PLT",
                f"{indent}leaq\t128(%rsp), %rsp",
                f"{indent}jmp\t{done}",
                f"{go}:", line, f"{done}:"]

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
                if prefix == "volatile_" and where is None:  # perhaps a register
                    return [f"{indent}movl\t${size}, %esi",
                            f"{indent}call\tvmcu_wide_{rw}@PLT"]
                # Firmware data: both halves' cost inline; only when an event is due in
                # those cycles may an interrupt fall between them (vmcu_wide_*_reached).
                return self.point(indent, 2 * self.costs.mem, f"vmcu_wide_{rw}_reached",
                                  "%esi")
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
        functions = self.functions(lines)
        isr: bool | None = None
        for i, line in enumerate(lines):
            lm = LABEL.match(line)
            if lm and lm.group(1) in functions:
                isr = functions[lm.group(1)]
            m = CALL.match(line)
            mi = INSN.match(line)
            if isr is not None and self.mode == "timed" and mi and mi.group(1) == "ret":
                # An ISR's return: XC16's context restore, a point of its own (an ISR
                # returns nothing, so %rax and %edi are free here, and the flags; a push
                # aligns the stack for the call, as at a function's entry it is not).
                indent = re.match(r"^(\s*)", line).group(1)
                out.extend([f"{indent}pushq\t%rax", f"{indent}.cfi_adjust_cfa_offset 8"] +
                           self.point(indent, self.costs.isr[
                               "restore_calls" if isr else "restore_leaf"],
                               "vmcu_cost_reached") +
                           [f"{indent}popq\t%rax", f"{indent}.cfi_adjust_cfa_offset -8"])
            if m is None:
                if mi and DIVIDE.match(mi.group(1)):
                    out.extend(self.divide(line, mi.group(1), mi.group(2)))
                else:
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
                    help="print the built-in block, data and ISR context costs as -D flags "
                    "(timing.c, the timed C tests)")
    ap.add_argument("src", type=Path, nargs="?")
    ap.add_argument("dst", type=Path, nargs="?")
    args = ap.parse_args(argv)
    try:
        costs = Costs.load(args.costs)
    except (PointError, OSError, tomllib.TOMLDecodeError, ValueError) as e:
        print(f"points.py: {e}", file=sys.stderr)
        return 1
    if args.c_defines:
        print(f"-DVMCU_BUILT_BLOCK={costs.block} -DVMCU_BUILT_MEM={costs.mem} "
              + " ".join(f"-DVMCU_BUILT_ISR_{k.upper()}={v}" for k, v in costs.isr.items()))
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
