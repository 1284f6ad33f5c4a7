"""Static RAM and flash of one firmware from its avr-gcc objects, as dsPIC30F estimates
(budget_model says how each figure is adjusted for the chip)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import budget_model as model
from budget_elf import ObjectFile, Routine, Variable
from budget_layout import DspicLayout


@dataclass(frozen=True)
class Ram:
    """Statically allocated data: the AVR's bytes and the dsPIC's."""

    data: int
    bss: int
    noinit: int
    common: int
    aligned: int  # as XC16 lays the variables out on the dsPIC (budget_layout)
    variables: tuple[Variable, ...]  # with their dsPIC sizes, largest first
    objects: tuple[tuple[str, int], ...]  # (object, AVR bytes), largest first
    unlaid: tuple[str, ...] = ()  # variables whose type the debug information does not give
    #                               (counted with their AVR size rounded up to a word)

    @property
    def avr(self) -> int:
        """Bytes as the AVR objects allocate them."""
        return self.data + self.bss + self.noinit + self.common


def static_ram(objects: list[ObjectFile], layouts: dict[Path, DspicLayout] | None = None) -> Ram:
    """The firmware's .data, .bss, .noinit and COMMON, with its variables by size: each as the
    dsPIC lays it out (its type from the debug information), or its AVR size rounded up to a
    word when the debug information does not give it."""
    data = sum(o.section_sizes(".data") for o in objects)
    bss = sum(o.section_sizes(".bss") for o in objects)
    noinit = sum(o.section_sizes(".noinit") for o in objects)
    common = sum(o.common_bytes for o in objects)
    variables: list[Variable] = []
    unlaid: list[str] = []
    named = 0
    for o in objects:
        layout = layouts.get(o.path) if layouts else None
        for v in o.variables():
            named += v.size
            lay = layout.variable(v.name) if layout is not None else None
            if lay is None or lay.size < v.size:
                unlaid.append(f"{v.name} ({o.path})")
                size = _even(v.size)
            else:
                size = lay.size
            variables.append(Variable(v.name, v.where, size, v.section))
    # bytes no symbol names (none from gcc) are kept as they are
    aligned = sum(v.size for v in variables) + max(0, data + bss + noinit + common - named)
    per_object = sorted(((str(o.path), o.section_sizes(".data") + o.section_sizes(".bss")
                          + o.section_sizes(".noinit") + o.common_bytes) for o in objects),
                        key=lambda t: -t[1])
    return Ram(data, bss, noinit, common, aligned,
               tuple(sorted(variables, key=lambda v: (-v.size, v.name))),
               tuple(t for t in per_object if t[1]), tuple(unlaid))


def _even(n: int) -> int:
    return n if n < 2 else (n + 1) // 2 * 2


@dataclass(frozen=True)
class Flash:
    """Program memory in instruction words."""

    code: int  # AVR instructions of the firmware's objects, one dsPIC word each
    const_words: int  # .rodata and switch tables, 2 bytes per word through the PSV window
    data_init_words: int  # the initial values of .data, the same way
    vectors: int
    library: int  # AVR instructions of the libm/libgcc routines called (not in `words`)
    library_routines: tuple[str, ...]

    @property
    def words(self) -> int:
        """The estimate the chip's flash is checked against."""
        return self.code + self.const_words + self.data_init_words + self.vectors


def flash(objects: list[ObjectFile], library: list[Routine]) -> Flash:
    """The firmware's instructions, constants and initial data in dsPIC words."""
    const = sum(o.section_sizes(".rodata") + o.section_sizes(".progmem") for o in objects)
    data = sum(o.section_sizes(".data") for o in objects)
    per_word = model.CONST_BYTES_PER_WORD
    return Flash(
        code=sum(o.instructions() for o in objects),
        const_words=-(-const // per_word),
        data_init_words=-(-data // per_word),
        vectors=model.VECTOR_WORDS,
        library=len(frozenset().union(*(r.addresses for r in library))),
        library_routines=tuple(sorted(f.name for f in library)),
    )
