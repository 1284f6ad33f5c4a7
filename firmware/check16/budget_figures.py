"""Static RAM and flash of one firmware from its avr-gcc objects, as dsPIC30F estimates
(budget_model says how each figure is adjusted for the chip)."""

from __future__ import annotations

from dataclasses import dataclass

import budget_model as model
from budget_elf import ObjectFile, Routine, Variable


@dataclass(frozen=True)
class Ram:
    """Statically allocated data: the AVR's bytes and the dsPIC estimate."""

    data: int
    bss: int
    noinit: int
    common: int
    aligned: int  # every variable of 2 bytes or more rounded up to whole words
    variables: tuple[Variable, ...]  # largest first
    objects: tuple[tuple[str, int], ...]  # (object, bytes), largest first

    @property
    def avr(self) -> int:
        """Bytes as the AVR objects allocate them."""
        return self.data + self.bss + self.noinit + self.common


def static_ram(objects: list[ObjectFile]) -> Ram:
    """The firmware's .data, .bss, .noinit and COMMON, with its variables by size."""
    data = sum(o.section_sizes(".data") for o in objects)
    bss = sum(o.section_sizes(".bss") for o in objects)
    noinit = sum(o.section_sizes(".noinit") for o in objects)
    common = sum(o.common_bytes for o in objects)
    variables = [v for o in objects for v in o.variables()]
    named = sum(v.size for v in variables)
    # the dsPIC puts anything wider than a byte on an even address; bytes no symbol names
    # (none from gcc) are kept as they are
    aligned = sum(_even(v.size) for v in variables) + max(0, data + bss + noinit + common - named)
    per_object = sorted(((str(o.path), o.section_sizes(".data") + o.section_sizes(".bss")
                          + o.section_sizes(".noinit") + o.common_bytes) for o in objects),
                        key=lambda t: -t[1])
    return Ram(data, bss, noinit, common, aligned,
               tuple(sorted(variables, key=lambda v: (-v.size, v.name))),
               tuple(t for t in per_object if t[1]))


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
