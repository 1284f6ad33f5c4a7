"""The size of each variable as XC16 lays it out on the dsPIC30F, from the types in the avr-gcc
objects' debug information (budget_types.DebugInfo), not from the AVR's sizes.

Both compilers give char, short, int, long, long long, float and double (32 bits without
-fno-short-double) and data pointers the same sizes, so the AVR's byte sizes of the base types
are the dsPIC's. They differ in alignment: the AVR aligns nothing, the dsPIC puts every object
of 2 bytes or more on an even address (a word access to an odd address traps). So a struct is
laid out again here member by member, each on a multiple of its alignment (1 for a byte, 2 for
anything larger), its size rounded up to its own alignment (the largest of its members'); an
array is its element's size times its length; a bit-field takes a unit of its declared type, as
the AVR objects place it. What the AVR adds nothing to (a uint8_t followed by an int16_t) costs
the dsPIC a byte of padding, and an array of such structs one per element.
"""

from __future__ import annotations

from dataclasses import dataclass

from budget_types import DebugInfo, Die

WORD_ALIGN = 2  # the dsPIC's alignment of anything wider than a byte


@dataclass(frozen=True)
class Layout:
    """Size and alignment of a type on the dsPIC."""

    size: int
    align: int


def _int(raw: str | None) -> int | None:
    if raw is None:
        return None
    tok = raw.split()[0] if raw.split() else ""
    try:
        return int(tok, 0)
    except ValueError:
        return None


def _scalar(size: int) -> Layout:
    return Layout(size, 1 if size <= 1 else WORD_ALIGN)


def _round(n: int, align: int) -> int:
    return -(-n // align) * align


class DspicLayout:
    """The dsPIC layout of the types of one object."""

    def __init__(self, info: DebugInfo) -> None:
        self.info = info
        self._cache: dict[int, Layout | None] = {}
        self._by_name: dict[str, Die] | None = None

    def of_type(self, offset: int | None, depth: int = 0) -> Layout | None:
        """The layout of the type at a DIE offset; None when the debug information cannot
        say (an incomplete type, an unknown tag)."""
        if offset is None or depth > 40:
            return None
        if offset in self._cache:
            return self._cache[offset]
        d = self.info.by_offset.get(offset)
        out = None if d is None else self._layout(d, depth)
        self._cache[offset] = out
        return out

    def _layout(self, d: Die, depth: int) -> Layout | None:
        tag = d.tag
        if tag in ("DW_TAG_typedef", "DW_TAG_const_type", "DW_TAG_volatile_type"):
            return self.of_type(d.ref(), depth + 1)
        if tag in ("DW_TAG_base_type", "DW_TAG_enumeration_type"):
            size = _int(d.attrs.get("DW_AT_byte_size"))
            return _scalar(size) if size else None
        if tag == "DW_TAG_pointer_type":
            return Layout(2, WORD_ALIGN)  # 16-bit data pointers on both
        if tag == "DW_TAG_array_type":
            elem = self.of_type(d.ref(), depth + 1)
            if elem is None:
                return None
            count = 1
            for c in d.children:
                if c.tag != "DW_TAG_subrange_type":
                    continue
                n = _int(c.attrs.get("DW_AT_count"))
                if n is None:
                    upper = _int(c.attrs.get("DW_AT_upper_bound"))
                    if upper is None:
                        return None  # a flexible array member: no storage of its own
                    n = upper + 1
                count *= n
            return Layout(elem.size * count, elem.align)
        if tag == "DW_TAG_structure_type":
            return self._struct(d, depth)
        if tag == "DW_TAG_union_type":
            members = [self.of_type(c.ref(), depth + 1) for c in d.children
                       if c.tag == "DW_TAG_member"]
            if not members or any(m is None for m in members):
                return None
            align = max(m.align for m in members if m is not None)
            return Layout(_round(max(m.size for m in members if m is not None), align), align)
        return None

    def _struct(self, d: Die, depth: int) -> Layout | None:
        if "DW_AT_declaration" in d.attrs:
            full = self.info.complete.get((d.tag, d.name)) if d.name else None
            if full is None or full is d:
                return None
            d = full
        offset = 0
        align = 1
        unit_at: int | None = None  # the AVR offset of the bit-field unit being filled
        for c in d.children:
            if c.tag != "DW_TAG_member":
                continue
            m = self.of_type(c.ref(), depth + 1)
            if m is None:
                return None
            if "DW_AT_bit_size" in c.attrs:
                # bit-fields sharing the AVR's storage unit share one on the dsPIC too
                at = _int(c.attrs.get("DW_AT_data_member_location"))
                if unit_at is not None and at == unit_at:
                    continue
                unit_at = at
            else:
                unit_at = None
            offset = _round(offset, m.align) + m.size
            align = max(align, m.align)
        return Layout(_round(offset, align), align)

    def variable(self, symbol: str) -> Layout | None:
        """The layout of a variable of this object by its symbol (a function's static has
        the compiler's suffix, "name.1234")."""
        if self._by_name is None:
            self._by_name = {}
            todo = list(self.info.top)
            while todo:
                die = todo.pop(0)
                if die.tag == "DW_TAG_variable" and die.name and die.ref() is not None:
                    self._by_name.setdefault(die.name, die)
                todo += die.children
        found = self._by_name.get(symbol) or self._by_name.get(symbol.split(".")[0])
        return None if found is None else self.of_type(found.ref())
