"""Each interrupt service routine's priority, from the firmware's sources: the assignments
`IPCnbits.<source>IP = <value>` (values are IPL_* macros of the board header or numbers), and
the device file of the virtual dsPIC30F (firmware/vmcu/devices/p30fNNNN.sfr), which names the
priority field of each vector and the field's reset value.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from budget_elf import BudgetError

_IRQ = re.compile(r"^irq\s+\d+\s+(\w+)\s+\w+\s+\w+\s+(\w+)\s*$")
_SFR = re.compile(r"^sfr\s+0x[0-9A-Fa-f]+\s+(\w+)\s+(0x[0-9A-Fa-f]+)(?:\s+\w+)?\s*:(.*)$")
_ASSIGN = re.compile(r"\b(IPC\d+)bits\s*\.\s*(\w+IP)\s*=\s*([^;]+);")
_WHOLE = re.compile(r"\bIPC\d+\s*=[^=]")
_DEFINE = re.compile(r"^\s*#\s*define\s+(\w+)\s+\(?\s*(\d+)\s*\)?\s*(?:/[*/].*)?$", re.M)
_NSTDIS = re.compile(r"\bINTCON1bits\s*\.\s*NSTDIS\s*=\s*([^;]+);")


@dataclass(frozen=True)
class Priority:
    """Where an interrupt's priority comes from and its value(s)."""

    vector: str
    levels: tuple[int, ...]
    source: str  # "file:line" of the assignment, or "reset value"


def device_file(devices: Path, chip: str) -> Path:
    """The virtual dsPIC30F's device description of a chip (dsPIC30F4012 -> p30f4012.sfr)."""
    path = devices / f"p{chip.lower().removeprefix('dspic')}.sfr"
    if not path.is_file():
        raise BudgetError(f"{path}: no device file for {chip}")
    return path


def _fields(spec: str) -> dict[str, tuple[int, int]]:
    """Bit fields of a register line, NAME -> (lowest bit, width), from bit 0 upwards."""
    out, bit = {}, 0
    for tok in spec.split():
        name, _, width = tok.rstrip("!~").partition(":")
        w = int(width) if width else 1
        if name != "-":
            out[name] = (bit, w)
        bit += w
    return out


def reset_priorities(device: Path) -> dict[str, tuple[str, int]]:
    """Vector name -> (priority field, its reset value) for every interrupt of the device."""
    fields: dict[str, int] = {}
    irqs: dict[str, str] = {}
    for line in device.read_text(encoding="utf-8").splitlines():
        m = _SFR.match(line)
        if m and m.group(1).startswith("IPC"):
            reset = int(m.group(2), 16)
            for name, (low, width) in _fields(m.group(3)).items():
                fields[name] = (reset >> low) & ((1 << width) - 1)
        m = _IRQ.match(line)
        if m:
            irqs[f"_{m.group(1)}Interrupt"] = m.group(2)
    return {vec: (fld, fields.get(fld, 0)) for vec, fld in irqs.items()}


def macros(files: list[Path]) -> dict[str, int]:
    """Numeric #defines of the given sources and headers (the first definition wins)."""
    out: dict[str, int] = {}
    for path in files:
        for name, value in _DEFINE.findall(path.read_text(encoding="utf-8")):
            out.setdefault(name, int(value))
    return out


def _where(src: Path, text: str, pos: int) -> str:
    """file:line of a position in a source."""
    return f"{src}:{text.count(chr(10), 0, pos) + 1}"


def assigned(sources: list[Path], headers: list[Path]) -> dict[str, list[tuple[int, str]]]:
    """Priority field -> every (value, "file:line") the sources assign to it; macros come
    from the headers they include."""
    defs = macros(sources + headers)
    out: dict[str, list[tuple[int, str]]] = {}
    for src in sources:
        text = src.read_text(encoding="utf-8")
        m = _WHOLE.search(text)
        if m:
            raise BudgetError(f"{_where(src, text, m.start())}: a whole IPC register is "
                              "written; the budget tool reads priorities only from "
                              "IPCnbits.<source>IP = ... lines")
        for m in _ASSIGN.finditer(text):
            expr = m.group(3).strip().strip("()").strip()
            value = int(expr, 0) if re.fullmatch(r"\d+|0x[0-9A-Fa-f]+", expr) else defs.get(expr)
            if value is None or not 0 <= value <= 7:
                raise BudgetError(f"{_where(src, text, m.start())}: priority {expr!r} of "
                                  f"{m.group(2)} is not a number 0..7 or a #define of one in "
                                  "the firmware's headers")
            out.setdefault(m.group(2), []).append((value, _where(src, text, m.start())))
    return out


def nesting(sources: list[Path]) -> tuple[bool, str]:
    """Whether interrupts nest (INTCON1.NSTDIS, reset value 0: they do), and where the sources
    say so. Nesting is off only when every assignment to NSTDIS sets it to 1: an ISR then runs
    at priority 7 to its end, so at most one is on the stack at a time."""
    found: list[tuple[str, str]] = []
    for src in sources:
        text = src.read_text(encoding="utf-8")
        for m in _NSTDIS.finditer(text):
            found.append((m.group(1).strip().strip("()").strip(), _where(src, text, m.start())))
    if not found:
        return True, "reset value (INTCON1.NSTDIS = 0)"
    where = ", ".join(w for _, w in found)
    for value, w in found:
        if value not in ("0", "1"):
            raise BudgetError(f"{w}: NSTDIS = {value!r}: the budget tool reads only 0 or 1")
    return any(v == "0" for v, _ in found), where


def priorities(vectors: list[str], sources: list[Path], headers: list[Path],
               device: Path) -> dict[str, Priority]:
    """The priority levels of each ISR of the firmware (several if it is assigned several)."""
    resets = reset_priorities(device)
    given = assigned(sources, headers)
    out = {}
    for vec in vectors:
        if vec not in resets:
            raise BudgetError(f"{vec}: not an interrupt vector of {device.name}")
        fld, reset = resets[vec]
        if fld in given:
            levels = tuple(sorted({v for v, _ in given[fld]}))
            out[vec] = Priority(vec, levels, ", ".join(w for _, w in given[fld]))
        else:
            out[vec] = Priority(vec, (reset,), "reset value")
    return out
