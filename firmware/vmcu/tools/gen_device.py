"""Generate a virtual dsPIC30F device from its register description.

    python firmware/vmcu/tools/gen_device.py firmware/vmcu/devices/p30f4012.sfr
    python firmware/vmcu/tools/gen_device.py --check firmware/vmcu/devices/p30f4012.sfr

From devices/<dev>.sfr it writes include/<dev>.h (what the firmware sees: XC16's SFR names,
bit-field structs and single-bit macros, ISR prototypes) and dev_<part>_regs.c (what the vmcu
core sees: addresses, reset values, write masks, FIFO/strobe kinds, field layouts for READ_SFR
and the interrupt vector table with weak references to the firmware's ISRs). One description,
two consumers, so the firmware's view and the models' view cannot drift apart.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

VMCU_DIR = Path(__file__).resolve().parent.parent


@dataclass
class Field:
    """One bit field: name (None for an unimplemented gap), position, width, access flag."""

    name: str | None
    lsb: int
    width: int
    flag: str = ""  # "" read/write, "!" hardware-owned, "~" clear-only

    @property
    def mask(self) -> int:
        """The field's bits within the 16-bit register."""
        return ((1 << self.width) - 1) << self.lsb


@dataclass
class Sfr:
    """One special function register with its main field layout and alternate views."""

    addr: int
    name: str
    reset: int
    kind: str
    fields: list[Field]
    alts: list[list[Field]] = field(default_factory=list)

    def named(self) -> list[Field]:
        """Fields that have a name, in the main view."""
        return [f for f in self.fields if f.name]

    def has_bits_struct(self) -> bool:
        """Whether XXXbits exists: not for a register that is just one number (TMR1, PR2)."""
        return any(f.name != self.name for view in [self.fields, *self.alts] for f in view
                   if f.name)


@dataclass
class Irq:
    """One interrupt source: natural-order number, name and the flag/enable/priority fields."""

    number: int
    name: str
    flag: str
    enable: str
    priority: str


@dataclass
class Device:
    """A parsed device description."""

    name: str = ""
    macro: str = ""
    sfrs: list[Sfr] = field(default_factory=list)
    irqs: list[Irq] = field(default_factory=list)


def parse_fields(text: str, where: str) -> list[Field]:
    """Parse 'A B:2 -:3 C!' into fields from bit 0 upwards."""
    out: list[Field] = []
    pos = 0
    for tok in text.split():
        flag = ""
        if tok[-1] in "!~":
            flag, tok = tok[-1], tok[:-1]
        name, _, width_s = tok.partition(":")
        width = int(width_s) if width_s else 1
        out.append(Field(None if name == "-" else name, pos, width, flag))
        pos += width
    if pos > 16:
        raise ValueError(f"{where}: fields cover {pos} bits")
    return out


def parse(path: Path) -> Device:
    """Read a .sfr description."""
    dev = Device()
    by_name: dict[str, Sfr] = {}
    for lineno, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{path.name}:{lineno}"
        head, _, tail = line.partition(":")
        words = head.split()
        if words[0] == "device":
            dev.name, dev.macro = words[1], words[2]
        elif words[0] == "sfr":
            kind = words[4] if len(words) > 4 else "plain"
            if kind not in ("plain", "pop", "strobe"):
                raise ValueError(f"{where}: unknown kind {kind}")
            sfr = Sfr(int(words[1], 0), words[2], int(words[3], 0), kind,
                      parse_fields(tail, where))
            if sfr.name in by_name:
                raise ValueError(f"{where}: {sfr.name} twice")
            by_name[sfr.name] = sfr
            dev.sfrs.append(sfr)
        elif words[0] == "alt":
            by_name[words[1]].alts.append(parse_fields(tail, where))
        elif words[0] == "irq":
            dev.irqs.append(Irq(int(words[1]), words[2], words[3], words[4], words[5]))
        else:
            raise ValueError(f"{where}: cannot read '{raw}'")
    return dev


def locate(dev: Device, field_name: str) -> tuple[Sfr, Field]:
    """The register and field of a uniquely named field."""
    hits = [(s, f) for s in dev.sfrs for f in s.named() if f.name == field_name]
    if len(hits) != 1:
        raise ValueError(f"field {field_name}: found {len(hits)} times")
    return hits[0]


def part_of(dev: Device) -> str:
    """'dsPIC30F4012' -> '30f4012'."""
    return dev.name.lower().removeprefix("dspic")


def struct_body(fields: list[Field], reg: str, indent: str) -> list[str]:
    """The members of one bit-field struct, gaps included up to the last named field.

    A field named like its register (PTMRbits.PTMR) becomes a gap: the register's name is a
    macro on the host, so such a member could never be named (docs/vmcu.md)."""
    def usable(f: Field) -> bool:
        return bool(f.name) and f.name != reg

    last = max((i for i, f in enumerate(fields) if usable(f)), default=-1)
    lines = []
    for f in fields[: last + 1]:
        member = f"uint16_t {f.name}:{f.width};" if usable(f) else f"uint16_t :{f.width};"
        lines.append(indent + member)
    return lines


def gen_header(dev: Device) -> str:
    """The firmware-facing device header."""
    part = part_of(dev)
    guard = f"VMCU_P{part.upper()}_H"
    out = [
        f"/* GENERATED from firmware/vmcu/devices/p{part}.sfr by firmware/vmcu/tools/"
        "gen_device.py: do not edit. */",
        "/*",
        f" * The {dev.name} as the firmware sees it on the virtual dsPIC30F: XC16's SFR names",
        " * and bit fields. Each name is a word of the SFR file, plain memory as on the chip;",
        " * the vmcu sees every access to it through the firmware's points",
        " * (firmware/vmcu/include/vmcu_sfr.h, docs/vmcu.md).",
        " */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        f"#ifndef {dev.macro}",
        f'#error "p{part}.h needs -D{dev.macro}"',
        "#endif",
        "",
        '#include "vmcu_sfr.h"',
        "",
    ]
    # All bit-field types first: a register macro must not be defined before a struct
    # whose members could be spelled like it.
    macros = ["/* The registers: each name is a word of the SFR file (include/vmcu_sfr.h). */"]
    for s in dev.sfrs:
        word = f"vmcu_sfr_file[0x{s.addr:04X}u >> 1]"
        out.append(f"/* {s.name} at 0x{s.addr:04X}, reset 0x{s.reset:04X} */")
        macros.append(f"#define {s.name} ({word})")
        if s.has_bits_struct():
            tname = f"{s.name}BITS"
            if s.alts:
                out.append(f"typedef struct tag{tname} {{")
                out.append("    union {")
                for view in [s.fields, *s.alts]:
                    out.append("        struct {")
                    out.extend(struct_body(view, s.name, "            "))
                    out.append("        };")
                out.append("    };")
                out.append(f"}} VMCU_MAY_ALIAS {tname};")
            else:
                out.append(f"typedef struct tag{tname} {{")
                out.extend(struct_body(s.fields, s.name, "    "))
                out.append(f"}} VMCU_MAY_ALIAS {tname};")
            if s.kind == "strobe":
                macros.append(f"/* no {s.name}bits: write {s.name} as a whole word */")
            else:
                macros.append(f"#define {s.name}bits (*(volatile {tname} *)&{word})")
        out.append("")
    out.extend(macros)
    out.append("")
    # Single-bit (and single-field) macros, as XC16 has them, for unambiguous names only.
    count: dict[str, int] = {}
    owner: dict[str, str] = {}
    for s in dev.sfrs:
        if not s.has_bits_struct() or s.kind == "strobe":
            continue
        names = {f.name for view in [s.fields, *s.alts] for f in view
                 if f.name and f.name != s.name}
        for n in names:
            count[n] = count.get(n, 0) + 1
            owner[n] = s.name
    out.append("/* Field shorthands (_U1RXIF = IFS0bits.U1RXIF); names used by two registers and")
    out.append(" * one- or two-letter names are left out. */")
    for n in sorted(count):
        if count[n] == 1 and len(n) > 2:
            out.append(f"#define _{n} {owner[n]}bits.{n}")
    out.append("")
    out.append("/* Interrupt service routines a firmware may define: ISR(_INT0Interrupt) {...} */")
    for irq in dev.irqs:
        out.append(f"void _{irq.name}Interrupt(void);")
    out.append("void _DefaultInterrupt(void);")
    out.append("/* Trap handlers (docs/vmcu.md \"Traps\"; the vmcu raises the math error trap). */")
    for trap in ("OscillatorFail", "AddressError", "StackError", "MathError"):
        out.append(f"void _{trap}(void);")
        out.append(f"void _Alt{trap}(void);")
    out.append("")
    out.append(f'#define VMCU_DEVICE_NAME "{dev.name}"')
    out.append("")
    out.append(f"#endif /* {guard} */")
    return "\n".join(out) + "\n"


def gen_tables(dev: Device) -> str:
    """The core-facing register, field and vector tables."""
    part = part_of(dev)
    sym = f"vmcu_p{part}"
    out = [
        f"/* GENERATED from firmware/vmcu/devices/p{part}.sfr by firmware/vmcu/tools/"
        "gen_device.py: do not edit. */",
        f"/* The {dev.name}'s registers, bit fields and interrupt vectors for the vmcu core. */",
        '#include "vmcu.h"',
        "",
        "/* The firmware's ISRs, weak: a vector without one is a trap (docs/vmcu.md). */",
    ]
    for irq in dev.irqs:
        out.append(f"extern void _{irq.name}Interrupt(void) __attribute__((weak));")
    out.append("")
    out.append(f"static const vmcu_reg_info_t {sym}_regs[] = {{")
    for s in dev.sfrs:
        wmask = cmask = 0
        for f in s.fields:
            if f.name and f.flag != "!":
                wmask |= f.mask
            if f.name and f.flag == "~":
                cmask |= f.mask
        kind = {"plain": "VMCU_REG_PLAIN", "pop": "VMCU_REG_POP", "strobe": "VMCU_REG_STROBE"}[
            s.kind
        ]
        out.append(
            f'    {{"{s.name}", 0x{s.addr:04X}u, 0x{s.reset:04X}u, 0x{wmask:04X}u, '
            f"0x{cmask:04X}u, {kind}}},"
        )
    out.append("};")
    out.append("")
    out.append(f"static const vmcu_field_info_t {sym}_fields[] = {{")
    for s in dev.sfrs:
        seen = set()
        for view in [s.fields, *s.alts]:
            for f in view:
                if f.name and f.name not in seen:
                    seen.add(f.name)
                    out.append(f'    {{"{s.name}", "{f.name}", {f.lsb}u, {f.width}u}},')
    out.append("};")
    out.append("")
    out.append(f"static const vmcu_irq_info_t {sym}_irqs[] = {{")
    for irq in dev.irqs:
        fs, ff = locate(dev, irq.flag)
        es, ef = locate(dev, irq.enable)
        ps, pf = locate(dev, irq.priority)
        out.append(
            f'    {{"{irq.name}", _{irq.name}Interrupt, {irq.number}u, '
            f"0x{fs.addr:04X}u, {ff.lsb}u, 0x{es.addr:04X}u, {ef.lsb}u, "
            f"0x{ps.addr:04X}u, {pf.lsb}u}},"
        )
    out.append("};")
    out.append("")
    out.append(f"const vmcu_device_tables_t {sym}_tables = {{")
    out.append(f'    "{dev.name}",')
    out.append(f"    {sym}_regs, sizeof {sym}_regs / sizeof {sym}_regs[0],")
    out.append(f"    {sym}_fields, sizeof {sym}_fields / sizeof {sym}_fields[0],")
    out.append(f"    {sym}_irqs, sizeof {sym}_irqs / sizeof {sym}_irqs[0],")
    out.append("};")
    return "\n".join(out) + "\n"


def outputs(spec: Path) -> dict[Path, str]:
    """Every file generated from one description, with its text."""
    dev = parse(spec)
    part = part_of(dev)
    return {
        VMCU_DIR / "include" / f"p{part}.h": gen_header(dev),
        VMCU_DIR / f"dev_{part}_regs.c": gen_tables(dev),
    }


def main(argv: list[str] | None = None) -> int:
    """Write (or, with --check, compare) the generated files."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", type=Path, nargs="+")
    ap.add_argument("--check", action="store_true", help="fail if a generated file is stale")
    args = ap.parse_args(argv)
    stale = []
    for spec in args.spec:
        for path, text in outputs(spec).items():
            if args.check:
                if not path.exists() or path.read_text() != text:
                    stale.append(path)
            else:
                path.write_text(text)
    for path in stale:
        print(f"stale: {path} (run firmware/vmcu/tools/gen_device.py)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
