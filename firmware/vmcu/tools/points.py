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
  plain load/store        a *data point*: the same with the cost of a data access; accesses
                          wider than 16 bits go through vmcu_wide_access (two 16-bit halves)
  volatile load/store     vmcu_vol_readN / vmcu_vol_writeN: the vmcu decides by the address
                          whether it is a register (the SFR file: refresh, commit, pop,
                          strobe) or a shared variable (a data point)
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

    def point(self, indent: str, cost: int, reached: str) -> list[str]:
        """Add cost to the cycle counter; call `reached(cost)` when the deadline is met."""
        done = self._label()
        return [f"{indent}movq\tvmcu_now(%rip), %rdi",
                f"{indent}addq\t${cost}, %rdi",
                f"{indent}movq\t%rdi, vmcu_now(%rip)",
                f"{indent}cmpq\tvmcu_deadline(%rip), %rdi",
                f"{indent}jb\t{done}",
                f"{indent}movl\t${cost}, %edi",
                f"{indent}call\t{reached}@PLT",
                f"{done}:"]

    @staticmethod
    def tail(indent: str, body: list[str]) -> list[str]:
        """A replaced tail call: the code, then the return it stood for (%rax kept, the
        stack aligned for the call inside)."""
        return ([f"{indent}pushq\t%rax", f"{indent}.cfi_adjust_cfa_offset 8"] + body +
                [f"{indent}popq\t%rax", f"{indent}.cfi_adjust_cfa_offset -8", f"{indent}ret"])

    def replace(self, indent: str, kind: str, sym: str, block_cost: int | None) -> list[str]:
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
            if prefix == "volatile_":
                return [f"{indent}call\tvmcu_vol_{rw}{size}@PLT"]
            if not timed:
                return []
            if size > 2 and self.costs.wide_halves:
                return [f"{indent}movl\t${size}, %esi",
                        f"{indent}call\tvmcu_wide_{rw}@PLT"]
            return self.point(indent, self.costs.mem, "vmcu_mem_reached")
        raise PointError(f"an instrumentation call this tool does not translate: {sym}")

    def rewrite(self, text: str) -> str:
        lines = text.splitlines()
        costs = self.block_costs(lines)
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
            body = self.replace(indent, kind, sym, costs.get(i))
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
