"""Static RAM and flash of one firmware from its avr-gcc objects, as dsPIC30F estimates
(budget_model says how each figure is adjusted for the chip)."""

from __future__ import annotations

import re

from dataclasses import dataclass
from pathlib import Path

import budget_model as model
from budget_elf import Insn, ObjectFile, Routine, Variable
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


# What an 8-bit AVR does in two instructions, one per byte, the 16-bit dsPIC does in one: an
# instruction and the one after it on the register (or the memory byte) next to it count as one
# word. The partner of each mnemonic: carries (add/adc, sub/sbc, cp/cpc, shifts through the
# carry), the same operation on both bytes (ldi, mov, and, or, eor, com, loads, stores, pushes).
_PAIRS: dict[str, frozenset[str]] = {
    "add": frozenset({"adc"}), "adc": frozenset({"adc"}),
    "sub": frozenset({"sbc"}), "sbc": frozenset({"sbc"}),
    "subi": frozenset({"sbci"}), "sbci": frozenset({"sbci"}),
    "cp": frozenset({"cpc"}), "cpi": frozenset({"cpc"}), "cpc": frozenset({"cpc"}),
    "lsl": frozenset({"rol"}), "lsr": frozenset({"ror"}), "asr": frozenset({"ror"}),
    "rol": frozenset({"rol"}), "ror": frozenset({"ror"}),
    "ldi": frozenset({"ldi"}), "mov": frozenset({"mov"}), "com": frozenset({"com"}),
    "and": frozenset({"and"}), "andi": frozenset({"andi"}), "or": frozenset({"or"}),
    "ori": frozenset({"ori"}), "eor": frozenset({"eor"}),
    "ld": frozenset({"ld", "ldd"}), "ldd": frozenset({"ld", "ldd"}), "lds": frozenset({"lds"}),
    "st": frozenset({"st", "std"}), "std": frozenset({"st", "std"}), "sts": frozenset({"sts"}),
    "push": frozenset({"push"}), "pop": frozenset({"pop"}),
}
# Stores name the register last ("std Y+1, r25"), everything else first.
_REG_LAST = frozenset({"st", "std", "sts"})
_REG = re.compile(r"^r(\d+)$")


def _byte_register(insn: Insn) -> int | None:
    ops = [o.strip() for o in insn.operands.split(",")] if insn.operands else []
    if not ops:
        return None
    m = _REG.match(ops[-1] if insn.mnemonic in _REG_LAST else ops[0])
    return int(m.group(1)) if m else None


def dspic_words(insns: list[Insn]) -> int:
    """dsPIC instruction words for this AVR code: each instruction one, a 16-bit pair
    (an instruction and its partner on the neighbouring register, either order) one together.
    Still an estimate from another compiler's code; the upper bound is len(insns)."""
    words = 0
    i = 0
    while i < len(insns):
        a = insns[i]
        words += 1
        if i + 1 < len(insns) and insns[i + 1].mnemonic in _PAIRS.get(a.mnemonic, ()):
            ra, rb = _byte_register(a), _byte_register(insns[i + 1])
            if ra is not None and rb is not None and abs(ra - rb) == 1:
                i += 2
                continue
        i += 1
    return words


def _even(n: int) -> int:
    return n if n < 2 else (n + 1) // 2 * 2


@dataclass(frozen=True)
class Flash:
    """Program memory in instruction words."""

    code: int  # dsPIC words of the firmware's code: AVR instructions, a 16-bit pair once
    code_avr: int  # AVR instructions of the firmware's objects (the upper bound: one word each)
    const_words: int  # .rodata and switch tables, 2 bytes per word through the PSV window
    data_init_words: int  # the initial values of .data, the same way
    vectors: int
    library: int  # AVR instructions of the libm/libgcc routines called (not in `words`)
    library_routines: tuple[str, ...]

    @property
    def words(self) -> int:
        """The estimate the chip's flash is checked against."""
        return self.code + self.const_words + self.data_init_words + self.vectors

    @property
    def words_upper(self) -> int:
        """The same with one dsPIC word per AVR instruction: what no XC16 build exceeds."""
        return self.code_avr + self.const_words + self.data_init_words + self.vectors


def flash(objects: list[ObjectFile], library: list[Routine]) -> Flash:
    """The firmware's instructions, constants and initial data in dsPIC words."""
    const = sum(o.section_sizes(".rodata") + o.section_sizes(".progmem") for o in objects)
    data = sum(o.section_sizes(".data") for o in objects)
    per_word = model.CONST_BYTES_PER_WORD
    return Flash(
        code=sum(dspic_words(o.all_insns()) for o in objects),
        code_avr=sum(o.instructions() for o in objects),
        const_words=-(-const // per_word),
        data_init_words=-(-data // per_word),
        vectors=model.VECTOR_WORDS,
        library=len(frozenset().union(*(r.addresses for r in library))),
        library_routines=tuple(sorted(f.name for f in library)),
    )
