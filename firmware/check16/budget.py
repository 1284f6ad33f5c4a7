"""Resource budgets of the firmwares against their chips (docs/xc16.md "Resource budgets").

    python3 check16/budget.py [--json OUT.json] [--build DIR] [--link-stack NAME BYTES]...
        --firmware NAME CHIP OBJECT... [--firmware NAME CHIP OBJECT...]
        [--ram-limit BYTES] [--flash-limit WORDS] [--cc avr-gcc] [--mcu atmega2560]

From the avr-gcc objects of `make -C firmware check16` (16-bit int and pointers, as XC16) and
the .su and .d files beside them (frames; the source and the headers it included), per
firmware: static RAM (.data + .bss + .noinit + COMMON, each variable laid out as XC16 lays it
out on the dsPIC, from the types in the debug information), a worst-case stack (main plus the
deepest ISR of each interrupt priority level, or of all of them when the sources turn nesting
off with NSTDIS; frames rebuilt for the dsPIC), and a flash figure (instructions as dsPIC
words, constants, vectors). The stack and flash are estimates made from AVR code by the rules
in budget_model.py; a quarter of the stack estimate is kept free as a margin. Exit status 0
when every firmware fits, 1 when a budget is exceeded (the message names the firmware, the
budget, by how much and the biggest contributors), 2 on bad input. Run it where the compiler
ran (firmware/): the .d files name the sources relative to there.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import budget_model as model
from budget_elf import (
    BudgetError,
    LinkedImage,
    ObjectFile,
    Routine,
    link_for_library,
    run_tool,
)
from budget_figures import Flash, Ram, flash, static_ram
from budget_layout import DspicLayout
from budget_priorities import Priority, device_file, nesting, priorities
from budget_stack import CallPath, StackEstimate, build, estimate
from budget_types import DebugInfo

FIRMWARE_DIR = Path(__file__).resolve().parent.parent
DEVICES = FIRMWARE_DIR / "vmcu" / "devices"
TOP = 10  # variables listed per firmware


@dataclass
class Result:
    """Everything the tool found about one firmware, and what does not fit."""

    name: str
    chip: model.Chip
    ram: Ram
    stack: StackEstimate
    priorities: dict[str, Priority]
    flash: Flash
    nesting_from: str = ""
    link_stack: int = model.LINK_MIN_STACK  # the XC16 link's --stack for this firmware
    failures: list[str] = field(default_factory=list)

    @property
    def margin(self) -> int:
        """RAM kept free for the stack estimate's errors."""
        return model.ram_margin(self.stack.worst)

    @property
    def stack_reserve(self) -> int:
        """The RAM the stack needs: the estimate and the margin, at least the link's --stack."""
        return max(self.stack.worst + self.margin, self.link_stack)

    @property
    def ram_need(self) -> int:
        """Static data plus the stack's reserve."""
        return self.ram.aligned + self.stack_reserve


def avr_return_bytes(cc: str, mcu: str) -> int:
    """Bytes of an AVR return address on the check's MCU (3 on parts with a 22-bit PC)."""
    macros = run_tool([cc, f"-mmcu={mcu}", "-dM", "-E", "-x", "c", "/dev/null"])
    return 3 if "__AVR_3_BYTE_PC__" in macros else 2


def library_routines(objects: list[ObjectFile], image: LinkedImage) -> list[Routine]:
    """The libm/libgcc routines the objects use, and the ones those call."""
    defined = {f.name for o in objects for f in o.functions if f.is_global}
    todo = sorted(n for o in objects for n in o.undefined()
                  if n in image.by_name and n not in defined)
    seen: dict[str, Routine] = {}
    while todo:
        name = todo.pop()
        if name not in seen:
            seen[name] = image.routine(name)
            todo += seen[name].calls
    return sorted(seen.values(), key=lambda r: r.name)


def analyse(name: str, chip: model.Chip, paths: list[Path], cc: str, mcu: str) -> Result:
    """Read one firmware's objects and compute its figures."""
    tools = cc.removesuffix("gcc")
    readelf, objdump = tools + "readelf", tools + "objdump"
    objects = [ObjectFile(p, readelf, objdump) for p in paths]
    avr_return = avr_return_bytes(cc, mcu)
    with tempfile.TemporaryDirectory() as tmp:
        elf = link_for_library(cc, mcu, [o.path for o in objects], Path(tmp) / f"{name}.elf")
        image = LinkedImage(elf, readelf, objdump, avr_return)
    infos = {o.path: DebugInfo(readelf, o.path) for o in objects}
    graph = build(objects, image, avr_return, readelf, infos)
    isrs = sorted(k for k in graph.entries if k != "main")
    headers = sorted({h for o in objects for h in o.headers})
    sources = [o.source for o in objects]
    prio = priorities(isrs, sources, headers, device_file(DEVICES, chip.name))
    nested, nesting_from = nesting(sources)
    layouts = {p: DspicLayout(i) for p, i in infos.items()}
    return Result(name, chip, static_ram(objects, layouts), estimate(graph, prio, nested), prio,
                  flash(objects, library_routines(objects, image)), nesting_from)


def _rel(path: str, build_dir: Path) -> str:
    try:
        return str(Path(path).relative_to(build_dir))
    except ValueError:
        return path


def check(r: Result, build_dir: Path) -> None:
    """Record every budget the firmware exceeds, with its biggest contributors."""
    biggest = ", ".join(f"{v.name} {v.size} B ({_rel(v.where, build_dir)})"
                        for v in r.ram.variables[:5])
    if r.ram_need > r.chip.ram_bytes:
        r.failures.append(
            f"{r.name} does not fit the {r.chip.name}'s RAM: needs {r.ram_need} B (static "
            f"{r.ram.aligned} + stack {r.stack.worst} + margin {r.margin}"
            + (f", raised to the link's --stack={r.link_stack}"
               if r.stack_reserve > r.stack.worst + r.margin else "")
            + f") of {r.chip.ram_bytes} B: over by {r.ram_need - r.chip.ram_bytes} B. "
            f"Biggest static data: {biggest}. Deepest stack: {r.stack.main.text()}"
        )
    if r.flash.words > r.chip.flash_words:
        r.failures.append(
            f"{r.name} does not fit the {r.chip.name}'s flash: {r.flash.words} instruction "
            f"words of {r.chip.flash_words}: over by {r.flash.words - r.chip.flash_words} "
            f"(code {r.flash.code}, constants {r.flash.const_words}, data "
            f"{r.flash.data_init_words}, vectors {r.flash.vectors})"
        )


def report(r: Result, build_dir: Path) -> str:
    """The human-readable figures of one firmware."""
    c, ram, st, fl = r.chip, r.ram, r.stack, r.flash
    out = [f"{r.name} on {c.name} ({c.ram_bytes} B RAM, {c.flash_words} instruction words = "
           f"{c.flash_bytes} B flash; data sheet {c.datasheet})"]
    out.append(f"  static RAM  {ram.avr} B in the AVR objects (.data {ram.data}, .bss {ram.bss}"
               + (f", .noinit {ram.noinit}" if ram.noinit else "")
               + f", COMMON {ram.common}); {ram.aligned} B as XC16 lays them out on the dsPIC "
               f"(+{ram.aligned - ram.avr} B of alignment)")
    if ram.unlaid:
        out.append("    no type in the debug information, counted word-aligned: "
                   + ", ".join(_rel(u, build_dir) for u in ram.unlaid))
    for i, v in enumerate(ram.variables[:TOP]):
        label = "largest" if i == 0 else ""
        out.append(f"    {label:8} {v.size:5} B  {v.name} ({_rel(v.where, build_dir)})")
    if st.nested:
        above = f"{len(st.levels)} nested interrupt level(s) {st.worst - st.main.bytes}"
    else:
        above = (f"the deepest interrupt {st.worst - st.main.bytes} (no nesting: NSTDIS = 1, "
                 f"{_rel(r.nesting_from, build_dir)})")
    out.append(f"  stack       {st.worst} B worst case = main {st.main.bytes} + {above} "
               "(dsPIC frames estimated from the AVR's)")
    out.append(f"    main     {st.main.bytes:5} B  {st.main.text()}")
    for lv in st.levels:
        out.append(f"    IPL {lv.ipl}    {lv.path.bytes:5} B  {lv.path.text()}  "
                   f"(+{model.ISR_ENTRY} entry +{model.ISR_PROLOGUE} prologue)")
    free = c.ram_bytes - r.ram_need
    out.append(f"  RAM         {ram.aligned} static + {st.worst} stack + {r.margin} margin "
               f"(a quarter of the stack)"
               + (f", the stack's share raised to the link's --stack={r.link_stack}"
                  if r.stack_reserve > st.worst + r.margin else "")
               + f" = {r.ram_need} B of {c.ram_bytes}: "
               + (f"{free} B to spare" if free >= 0 else f"OVER by {-free} B"))
    pct = 100.0 * fl.words / c.flash_words
    out.append(f"  flash       {fl.words} words = {fl.words * model.FLASH_BYTES_PER_WORD} B of "
               f"{c.flash_words} words ({pct:.1f} %): code {fl.code} (of {fl.code_avr} AVR "
               f"instructions, a 16-bit pair one word), constants {fl.const_words}, .data init "
               f"{fl.data_init_words}, vectors {fl.vectors}"
               + ("" if fl.words <= c.flash_words else "  OVER"))
    if fl.words <= c.flash_words and fl.words_upper > model.FLASH_WARN_FRACTION * c.flash_words:
        out.append(f"              {fl.words_upper} words ({100.0 * fl.words_upper / c.flash_words:.1f} %) "
                   "at one word per AVR instruction, the upper bound: confirm with a real build "
                   "(make xc16 / xc16-dsodo, --report-mem)")
    if fl.library:
        out.append(f"              not counted: {len(fl.library_routines)} libm/libgcc routines "
                   f"the code calls, {fl.library} AVR instructions (XC16 links its own)")
    return "\n".join(out)


def as_json(results: list[Result], build_dir: Path) -> dict[str, object]:
    """The figures for machines (build/check16/budget.json)."""
    def path(p: CallPath) -> dict[str, object]:
        return {"bytes": p.bytes, "functions": [k.split("@")[0] for k in p.keys],
                "through_pointer": sorted(p.pointer_calls)}

    return {
        "estimate": "avr-gcc objects of make check16, adjusted for the dsPIC30F "
                    "(docs/xc16.md \"Resource budgets\")",
        "model": {
            "dspic_return": model.DSPIC_RETURN, "dspic_lnk": model.DSPIC_LNK,
            "dspic_saved_max": model.DSPIC_SAVED_MAX, "isr_entry": model.ISR_ENTRY,
            "isr_prologue": model.ISR_PROLOGUE, "link_min_stack": model.LINK_MIN_STACK,
            "stack_margin_fraction": model.STACK_MARGIN_FRACTION,
            "min_margin": model.MIN_MARGIN,
            "vector_words": model.VECTOR_WORDS,
        },
        "firmwares": {
            r.name: {
                "chip": {"name": r.chip.name, "ram_bytes": r.chip.ram_bytes,
                         "flash_words": r.chip.flash_words},
                "ram": {"static_avr": r.ram.avr, "static": r.ram.aligned, "data": r.ram.data,
                        "bss": r.ram.bss, "noinit": r.ram.noinit, "common": r.ram.common,
                        "largest": [{"name": v.name, "object": _rel(v.where, build_dir),
                                     "bytes": v.size} for v in r.ram.variables[:TOP]],
                        "objects": [{"object": _rel(o, build_dir), "bytes": n}
                                    for o, n in r.ram.objects[:TOP]],
                        "margin": r.margin, "link_stack": r.link_stack,
                        "need": r.ram_need,
                        "free": r.chip.ram_bytes - r.ram_need},
                "stack": {"worst": r.stack.worst, "main": path(r.stack.main),
                          "nested": r.stack.nested, "nesting_from": r.nesting_from,
                          "levels": [{"ipl": lv.ipl, "isr": lv.isr, **path(lv.path)}
                                     for lv in r.stack.levels],
                          "isrs": {n: {"bytes": p.bytes, "ipl": list(r.priorities[n].levels),
                                       "priority_from": r.priorities[n].source}
                                   for n, p in sorted(r.stack.isrs.items())}},
                "flash": {"words": r.flash.words, "code": r.flash.code,
                          "words_upper": r.flash.words_upper, "code_avr": r.flash.code_avr,
                          "const_words": r.flash.const_words,
                          "data_init_words": r.flash.data_init_words,
                          "vectors": r.flash.vectors,
                          "library_avr_instructions": r.flash.library,
                          "library_routines": list(r.flash.library_routines)},
                "fits": not r.failures,
                "failures": r.failures,
            }
            for r in results
        },
    }


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line (see the module's docstring)."""
    ap = argparse.ArgumentParser(prog="budget.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", type=Path, default=Path("."),
                    help="object paths are shown relative to this directory")
    ap.add_argument("--firmware", nargs="+", action="append", required=True,
                    metavar="NAME CHIP OBJECT", help="a firmware, its chip and its objects")
    ap.add_argument("--json", type=Path, help="write the figures here as JSON")
    ap.add_argument("--cc", default="avr-gcc", help="the check's compiler (its binutils beside)")
    ap.add_argument("--mcu", default="atmega2560", help="the check's -mmcu")
    ap.add_argument("--link-stack", nargs=2, action="append", default=[],
                    metavar=("NAME", "BYTES"),
                    help="the firmware's XC16 link --stack (default "
                         f"{model.LINK_MIN_STACK})")
    ap.add_argument("--ram-limit", type=int, help="check against this RAM instead of the chip's")
    ap.add_argument("--flash-limit", type=int,
                    help="check against this many instruction words instead of the chip's")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Compute, print and check every firmware's budgets."""
    args = parse_args(argv)
    try:
        link_stack: dict[str, int] = {}
        for name, value in args.link_stack:
            if not value.isdigit() or int(value) <= 0:
                raise BudgetError(f"--link-stack {name} {value}: give a positive number of bytes")
            link_stack[name] = int(value)
        results = []
        for spec in args.firmware:
            if len(spec) < 3:
                raise BudgetError(f"--firmware {' '.join(spec)}: give NAME CHIP OBJECT...")
            name, chip_name, *objs = spec
            if chip_name not in model.CHIPS:
                raise BudgetError(f"{name}: unknown chip {chip_name!r}; known: "
                                  + ", ".join(model.CHIPS))
            chip = model.CHIPS[chip_name]
            for limit, what in ((args.ram_limit, "--ram-limit"), (args.flash_limit,
                                                                 "--flash-limit")):
                if limit is not None and limit <= 0:
                    raise BudgetError(f"{what} must be a positive number")
            chip = model.Chip(chip.name, args.flash_limit or chip.flash_words,
                              args.ram_limit or chip.ram_bytes, chip.datasheet)
            r = analyse(name, chip, [Path(o) for o in objs], args.cc, args.mcu)
            r.link_stack = link_stack.get(name, model.LINK_MIN_STACK)
            results.append(r)
        stray = sorted(set(link_stack) - {r.name for r in results})
        if stray:
            raise BudgetError(f"--link-stack for no --firmware: {', '.join(stray)}")
    except BudgetError as e:
        print(f"budget: {e}", file=sys.stderr)
        return 2
    print("budget: estimates from the avr-gcc objects of make check16, adjusted for the dsPIC30F"
          " (docs/xc16.md \"Resource budgets\"); not XC16's own figures")
    for r in results:
        check(r, args.build)
        print(report(r, args.build))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(as_json(results, args.build), indent=2) + "\n",
                             encoding="utf-8")
    failures = [f for r in results for f in r.failures]
    for f in failures:
        print(f"budget: FAIL: {f}", file=sys.stderr)
    if not failures:
        print("budget: every firmware fits its chip")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
