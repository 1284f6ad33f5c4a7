"""Which functions a call through a pointer can reach, from the objects' debug information
(avr-readelf --debug-dump=info; the check compiles with -gdwarf-4).

A C function calls through a pointer it reads from something it can name: a parameter, a local,
a variable it uses or a value a callee returns, or a member of what those point to. So the
pointer types a function can call through are the function-pointer types reachable from the
types of those, and the call can only go to an address-taken function of one of those types
(a call through a pointer of another type is undefined behaviour). Types are compared by
their C spelling with typedefs resolved, so two objects' debug information agree.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from budget_elf import run_tool

_DIE = re.compile(r"^\s*<(\d+)><([0-9a-f]+)>: Abbrev Number: (\d+)(?: \((DW_TAG_\w+)\))?")
_ATTR = re.compile(r"^\s*<[0-9a-f]+>\s+(DW_AT_\w+)\s*:\s*(.*)$")
_REF = re.compile(r"<0x([0-9a-f]+)>")
_QUALIFIERS = {"DW_TAG_const_type": "const", "DW_TAG_volatile_type": "volatile"}
_AGGREGATES = {"DW_TAG_structure_type": "struct", "DW_TAG_union_type": "union",
               "DW_TAG_enumeration_type": "enum"}


@dataclass
class Die:
    """One debugging information entry."""

    offset: int
    tag: str
    attrs: dict[str, str] = field(default_factory=dict)
    children: list[Die] = field(default_factory=list)

    @property
    def name(self) -> str | None:
        """DW_AT_name, without readelf's '(indirect string, ...)' prefix."""
        raw = self.attrs.get("DW_AT_name")
        return raw.rsplit("): ", 1)[-1].strip() if raw is not None else None

    def ref(self, attr: str = "DW_AT_type") -> int | None:
        """The offset an attribute refers to."""
        m = _REF.search(self.attrs.get(attr, ""))
        return int(m.group(1), 16) if m else None


class DebugInfo:
    """The DIEs of one object, with the C spelling of their types."""

    def __init__(self, readelf: str, path: Path) -> None:
        self.by_offset: dict[int, Die] = {}
        self.top: list[Die] = []
        stack: list[Die] = []
        text = run_tool([readelf, "--debug-dump=info", str(path)])
        for line in text.splitlines():
            m = _DIE.match(line)
            if m:
                depth = int(m.group(1))
                del stack[depth:]
                if m.group(3) == "0":  # the end of a list of children
                    continue
                die = Die(int(m.group(2), 16), m.group(4) or "")
                self.by_offset[die.offset] = die
                (stack[-1].children if stack else self.top).append(die)
                stack.append(die)
                continue
            m = _ATTR.match(line)
            if m and stack:
                stack[-1].attrs[m.group(1)] = m.group(2).strip()
        units = [d for d in self.top if d.tag == "DW_TAG_compile_unit"]
        self.globals: list[Die] = [c for u in units for c in u.children]
        self.complete: dict[tuple[str, str], Die] = {
            (d.tag, d.name): d for d in self.globals
            if d.tag in _AGGREGATES and d.name and "DW_AT_declaration" not in d.attrs}

    @property
    def present(self) -> bool:
        """The object has debug information."""
        return bool(self.globals)

    def spell(self, offset: int | None, depth: int = 0) -> str:
        """The C spelling of a type, typedefs resolved (anonymous aggregates keep theirs)."""
        if offset is None:
            return "void"
        if depth > 40:
            return "?"
        d = self.by_offset.get(offset)
        if d is None:
            return "?"
        if d.tag == "DW_TAG_base_type":
            return d.name or "?"
        if d.tag == "DW_TAG_typedef":
            base = self._strip(d.ref())
            if base is not None and base.tag in _AGGREGATES and base.name is None:
                return d.name or "?"
            return self.spell(d.ref(), depth + 1)
        if d.tag in _QUALIFIERS:
            under = self.spell(d.ref(), depth + 1)
            # a qualified pointer is `T* const`; anything else `const T`
            if under.endswith("*"):
                return f"{under} {_QUALIFIERS[d.tag]}"
            return f"{_QUALIFIERS[d.tag]} {under}"
        if d.tag == "DW_TAG_pointer_type":
            return f"{self.spell(d.ref(), depth + 1)}*"
        if d.tag in _AGGREGATES:
            return f"{_AGGREGATES[d.tag]} {d.name or '<anonymous>'}"
        if d.tag == "DW_TAG_array_type":
            return f"{self.spell(d.ref(), depth + 1)}[]"
        if d.tag in ("DW_TAG_subroutine_type", "DW_TAG_subprogram"):
            return self.signature(d)
        return "?"

    def signature(self, d: Die) -> str:
        """ret(param,...) of a function or function type; top-level qualifiers of the
        parameters dropped, as C's type compatibility does."""
        d = self.origin(d)
        params = []
        for c in d.children:
            if c.tag == "DW_TAG_formal_parameter":
                params.append(self.spell(self._unqualified(self.type_of(c))))
            elif c.tag == "DW_TAG_unspecified_parameters":
                params.append("...")
        return f"{self.spell(d.ref())}({','.join(params)})"

    def origin(self, d: Die) -> Die:
        """The abstract instance an out-of-line copy of an inlined function refers to."""
        seen = 0
        while "DW_AT_abstract_origin" in d.attrs and seen < 8:
            o = self.by_offset.get(d.ref("DW_AT_abstract_origin") or -1)
            if o is None:
                break
            d, seen = o, seen + 1
        return d

    def type_of(self, d: Die) -> int | None:
        """The type of a parameter or variable (through its abstract origin)."""
        return self.origin(d).ref()

    def _unqualified(self, offset: int | None) -> int | None:
        d = self.by_offset.get(offset) if offset is not None else None
        while d is not None and d.tag in _QUALIFIERS:
            offset = d.ref()
            d = self.by_offset.get(offset) if offset is not None else None
        return offset

    def _strip(self, offset: int | None) -> Die | None:
        """The type under qualifiers and typedefs."""
        d = self.by_offset.get(offset) if offset is not None else None
        while d is not None and (d.tag in _QUALIFIERS or d.tag == "DW_TAG_typedef"):
            ref = d.ref()
            d = self.by_offset.get(ref) if ref is not None else None
        return d

    def function(self, name: str) -> Die | None:
        """The definition of a function of this object (a compiler's clone by its name)."""
        base = name.split(".")[0]
        for d in self.globals:
            if (d.tag == "DW_TAG_subprogram" and "DW_AT_low_pc" in d.attrs
                    and self.origin(d).name == base):
                return d
        return None

    def declared(self, name: str, tag: str) -> Die | None:
        """A file-scope variable or function of that name, defined or declared."""
        for d in self.globals:
            if d.tag == tag and d.name == name:
                return d
        return None

    def pointer_types(self, fn: Die, variables: list[str], callees: list[str]) -> set[str]:
        """The function-pointer types reachable from a function's parameters and locals,
        the named file-scope variables it uses and the return types of its callees."""
        roots: list[int | None] = []
        todo = list(fn.children) + list(self.origin(fn).children)
        while todo:
            c = todo.pop()
            if c.tag in ("DW_TAG_formal_parameter", "DW_TAG_variable"):
                roots.append(self.type_of(c))
            elif c.tag == "DW_TAG_lexical_block":
                todo += c.children
        for v in variables:
            d = self.declared(v, "DW_TAG_variable")
            if d is not None:
                roots.append(self.type_of(d))
        for callee in callees:
            d = self.declared(callee.split(".")[0], "DW_TAG_subprogram")
            if d is not None:
                roots.append(d.ref())
        return self._reachable(roots)

    def _reachable(self, roots: list[int | None]) -> set[str]:
        found: set[str] = set()
        seen: set[int] = set()
        todo = [r for r in roots if r is not None]
        while todo:
            off = todo.pop()
            if off in seen:
                continue
            seen.add(off)
            d = self.by_offset.get(off)
            if d is None:
                continue
            if d.tag in _AGGREGATES and "DW_AT_declaration" in d.attrs and d.name:
                d = self.complete.get((d.tag, d.name), d)
            if d.tag == "DW_TAG_pointer_type":
                target = self._strip(d.ref())
                if target is not None and target.tag == "DW_TAG_subroutine_type":
                    found.add(self.signature(target))
            refs = [d.ref()] + [m.ref() for m in d.children if m.tag == "DW_TAG_member"]
            todo += [r for r in refs if r is not None]
        return found
