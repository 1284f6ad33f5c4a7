"""The mutation operators: each one a function from a C source's text to the sites it finds.

A site is one way to change the source: where it is, the text it changes, what that becomes,
and the exact character ranges to replace. Operators work on tokens (hil/mutate/ctokens.py),
so comments, strings and the `<...>` of an `#include` are never mutated. The operators and
what each one does (docs/mutation.md, "Operators"):

    remove-critical-section  drop the interrupt masking around a critical section
    change-ipl               an interrupt priority one level up or down
    flip-comparison          < <=, > >=, == != exchanged
    off-by-one               an integer constant of a comparison or an array bound +-1
    swap-arguments           two neighbouring arguments of a call exchanged
    drop-volatile            a `volatile` qualifier removed
    widen-timeout            a timeout constant (*TIMEOUT*, *_MS, *_TICKS) doubled or +1
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from hil.mutate.ctokens import IDENT, NUMBER, Token, int_literal, int_value, matching, tokenize


@dataclass(frozen=True)
class Change:
    """Replace src[start:end] with `new`."""

    start: int
    end: int
    new: str


@dataclass(frozen=True)
class Site:
    """One mutation an operator found in one source file."""

    operator: str
    line: int  # of the first change, 1-based
    column: int
    function: str | None  # the function it is in, None at file scope
    original: str  # what is changed, as written (one line)
    replacement: str  # what it becomes ("" for a removal)
    changes: tuple[Change, ...]  # in this file; they do not overlap
    symbol: str | None = None  # drop-volatile of a file-scope declaration: the declared name
    extern: bool = False  # ... and that declaration is an `extern` one


def apply(src: str, changes: Sequence[Change]) -> str:
    """src with the changes made (they must not overlap)."""
    out = src
    for c in sorted(changes, key=lambda c: c.start, reverse=True):
        out = out[:c.start] + c.new + out[c.end:]
    return out


# ------------------------------------------------------------------ token helpers

_KEYWORDS = frozenset("""auto break case char const continue default do double else enum extern
float for goto if inline int long register restrict return short signed sizeof static struct
switch typedef union unsigned void volatile while _Alignas _Alignof _Atomic _Bool _Complex
_Generic _Noreturn _Static_assert _Thread_local __attribute__ __asm__ asm defined""".split())
# Words after which `name (` is still a call, not a declaration.
_BEFORE_CALL = frozenset({"return", "else", "case", "do"})
_CONSTANT_NAME = re.compile(r"[A-Z][A-Z0-9_]*[A-Z0-9]|[A-Z]")
_FLIPS = {"<": "<=", "<=": "<", ">": ">=", ">=": ">", "==": "!=", "!=": "=="}


def _code(src: str) -> tuple[Token, ...]:
    """The tokens outside preprocessor directives."""
    return tuple(t for t in tokenize(src) if t.directive is None)


def _directives(src: str) -> Iterator[tuple[Token, ...]]:
    """Each preprocessor directive's tokens, the `#` first."""
    current: list[Token] = []
    for t in tokenize(src):
        if t.directive_start or t.directive is None:
            if current:
                yield tuple(current)
            current = [t] if t.directive_start else []
        else:
            current.append(t)
    if current:
        yield tuple(current)


def _define_bodies(src: str) -> Iterator[tuple[str, tuple[Token, ...]]]:
    """(macro name, body tokens) of each `#define`; a function-like macro's parameters are
    not part of its body."""
    for d in _directives(src):
        if len(d) < 3 or d[1].text != "define" or d[2].kind != IDENT:
            continue
        body = d[3:]
        if body and body[0].text == "(" and body[0].start == d[2].end:
            body = body[matching(body, 0) + 1:]
        yield d[2].text, body


def _sequences(src: str) -> Iterator[tuple[Token, ...]]:
    """The token runs expressions live in: the code, then each `#define` body."""
    yield _code(src)
    for _, body in _define_bodies(src):
        yield body


def _single_int(body: tuple[Token, ...]) -> Token | None:
    """The literal of a body that is one integer literal, bare or in parentheses."""
    if len(body) == 3 and body[0].text == "(" and body[2].text == ")":
        body = body[1:2]
    if len(body) == 1 and body[0].kind == NUMBER and int_value(body[0].text) is not None:
        return body[0]
    return None


def _line_text(src: str, at: int) -> str:
    start = src.rfind("\n", 0, at) + 1
    end = src.find("\n", at)
    return src[start:end if end >= 0 else len(src)]


def _site(operator: str, tok: Token, original: str, replacement: str,
          changes: Sequence[Change], symbol: str | None = None, extern: bool = False) -> Site:
    return Site(operator, tok.line, tok.column, tok.function, original, replacement,
                tuple(changes), symbol, extern)


def _sorted(sites: list[Site]) -> list[Site]:
    """In source order; the variants of one place in the order the operator made them."""
    return sorted(sites, key=lambda s: s.changes[0].start)


def _is_constant(t: Token) -> bool:
    """An integer literal or a constant's name (upper case: a macro or an enumerator)."""
    if t.kind == NUMBER:
        return int_value(t.text) is not None
    return t.kind == IDENT and t.text not in _KEYWORDS and bool(_CONSTANT_NAME.fullmatch(t.text))


def _plus_minus(t: Token, deltas: Sequence[int]) -> list[str]:
    """The constant t changed by each delta: a literal rewritten in its own style, a name as
    `(NAME + 1)`; a literal that would go below zero is left out."""
    out = []
    parsed = int_value(t.text)
    for d in deltas:
        if parsed is not None:
            if parsed[0] + d >= 0:
                out.append(int_literal(parsed[0] + d, t.text))
        else:
            out.append(f"({t.text} {'+' if d > 0 else '-'} {abs(d)})")
    return out


# ------------------------------------------------------------------ remove-critical-section

_ENABLE_BIT = re.compile(r"\w+IE")  # IEC0bits.INT0IE, and XC16's _INT0IE


def _statements(code: tuple[Token, ...]) -> Iterator[tuple[int, int, str, str]]:
    """(first index, index of `;`, target, value text) of each `target = value;` whose target
    is a register bit (`REGbits.BIT`, `_BIT`)."""
    for k, t in enumerate(code):
        if t.kind != IDENT or (k and code[k - 1].text in (".", "->")):
            continue
        if (k + 4 < len(code) and code[k + 1].text == "." and code[k + 2].kind == IDENT
                and code[k + 3].text == "="):
            target, eq = f"{t.text}.{code[k + 2].text}", k + 3
        elif k + 2 < len(code) and t.text.startswith("_") and code[k + 1].text == "=":
            target, eq = t.text, k + 1
        else:
            continue
        end = eq + 1
        while end < len(code) and code[end].text not in (";", "{", "}"):
            end += 1
        if end < len(code) and code[end].text == ";" and end > eq + 1:
            yield k, end, target, " ".join(x.text for x in code[eq + 1:end])


def _removal(src: str, start: int, end: int) -> Change:
    """Remove the statement src[start:end]: its whole line when it is alone there, else the
    statement and the blanks after it (a comment after it stays)."""
    j = end
    while j < len(src) and src[j] in " \t":
        j += 1
    line_start = src.rfind("\n", 0, start) + 1
    if (j >= len(src) or src[j] == "\n") and not src[line_start:start].strip():
        return Change(line_start, min(j + 1, len(src)), "")
    return Change(start, j, "")


def _block_of(code: tuple[Token, ...], k: int) -> int:
    """The index of the `{` opening the innermost block around code[k] (-1: file scope)."""
    level = 0
    for j in range(k - 1, -1, -1):
        if code[j].text == "}":
            level += 1
        elif code[j].text == "{":
            if level == 0:
                return j
            level -= 1
    return -1


def remove_critical_section(src: str) -> list[Site]:
    """A critical section without its masking. `X.nIE = 0; ... X.nIE = 1;` in one block: both
    statements removed. `SRbits.IPL = v; ... SRbits.IPL = w;` in one block: the raise
    removed (the restore then writes the level that is already there)."""
    code = _code(src)
    stmts = list(_statements(code))
    sites = []
    closing: set[int] = set()  # statements that closed a section: they open none
    for i, (k, end, target, value) in enumerate(stmts):
        if k in closing:
            continue
        bit = target.rsplit(".", 1)[-1]
        is_mask = bool(_ENABLE_BIT.fullmatch(bit.lstrip("_"))) and value == "0"
        is_raise = target == "SRbits.IPL"
        if not (is_mask or is_raise) or code[k].depth == 0:
            continue
        block = _block_of(code, k)
        for k2, end2, target2, value2 in stmts[i + 1:]:
            if _block_of(code, k2) != block and code[k2].depth <= code[k].depth:
                break  # the block closed first
            if target2 != target or _block_of(code, k2) != block:
                continue
            if is_mask and value2 != "1":
                break  # masked again or otherwise: not a plain pair
            first = src[code[k].start:code[end].end]
            last = src[code[k2].start:code[end2].end]
            changes = [_removal(src, code[k].start, code[end].end)]
            if is_mask:
                changes.append(_removal(src, code[k2].start, code[end2].end))
            sites.append(_site("remove-critical-section", code[k], f"{first} ... {last}",
                               f"... {last}" if is_raise else "...", changes))
            closing.add(k2)
            break
    return _sorted(sites)


# ------------------------------------------------------------------ change-ipl

_PRIORITY_BIT = re.compile(r"_?\w+IP")  # IPC0bits.INT0IP, XC16's _INT0IP


def _levels(t: Token, low: int) -> list[str]:
    parsed = int_value(t.text)
    if parsed is None:
        return []
    return [int_literal(v, t.text) for v in (parsed[0] - 1, parsed[0] + 1) if low <= v <= 7]


def change_ipl(src: str) -> list[Site]:
    """An interrupt priority one level lower and one higher: a `#define IPL_* n`, an
    `IPCxbits.yyIP = n` (levels 1..7: 0 would switch the source off, another fault), an
    `SRbits.IPL = n` (0..7)."""
    sites = []
    for name, body in _define_bodies(src):
        lit = _single_int(body)
        if name.startswith("IPL_") and lit is not None:
            for new in _levels(lit, 1):
                sites.append(_site("change-ipl", lit, f"{name} {lit.text}", f"{name} {new}",
                                   [Change(lit.start, lit.end, new)]))
    code = _code(src)
    for k, _end, target, _value in _statements(code):
        bit = target.rsplit(".", 1)[-1]
        eq = k + (3 if "." in target else 1)
        if eq + 2 >= len(code) or code[eq + 2].text != ";":
            continue
        lit = code[eq + 1]
        if lit.kind != NUMBER or int_value(lit.text) is None:
            continue
        if target == "SRbits.IPL" or _PRIORITY_BIT.fullmatch(bit):
            for new in _levels(lit, 0 if target == "SRbits.IPL" else 1):
                sites.append(_site("change-ipl", lit, f"{target} = {lit.text}",
                                   f"{target} = {new}", [Change(lit.start, lit.end, new)]))
    return _sorted(sites)


# ------------------------------------------------------------------ flip-comparison


def flip_comparison(src: str) -> list[Site]:
    """`<` and `<=`, `>` and `>=`, `==` and `!=` exchanged, in code and `#define` bodies."""
    sites = []
    for seq in _sequences(src):
        for k, t in enumerate(seq):
            if t.text in _FLIPS:
                new = _FLIPS[t.text]
                left = seq[k - 1].text + " " if k else ""
                right = " " + seq[k + 1].text if k + 1 < len(seq) else ""
                sites.append(_site("flip-comparison", t, f"{left}{t.text}{right}",
                                   f"{left}{new}{right}", [Change(t.start, t.end, new)]))
    return _sorted(sites)


# ------------------------------------------------------------------ off-by-one

# Tokens that bind tighter than a comparison on the far side of its operand: with one of
# them next to it a constant is not the operand itself (`a * 5 < b`, `x < N[2]`).
_RIGHT_BINDS = frozenset({"*", "/", "%", "[", "(", ".", "->", "++", "--"})
_LEFT_BINDS = frozenset({"*", "/", "%", ".", "->", "#", "##", "~", "!", "++", "--"})
_AFTER_BOUND = frozenset({";", "=", "[", ",", ")"})


def off_by_one(src: str) -> list[Site]:
    """A constant one off: the operand of a comparison (a literal or an upper-case name,
    either side) +1 and -1; an array's declared size -1 (+1 only makes room)."""
    sites = []
    for seq in _sequences(src):
        for k, t in enumerate(seq):
            if t.text not in _FLIPS:
                continue
            operands = []  # (constant, the comparison as written)
            if k + 1 < len(seq) and _is_constant(seq[k + 1]) and (
                    k + 2 >= len(seq) or seq[k + 2].text not in _RIGHT_BINDS):
                operands.append((seq[k + 1], f"{t.text} {seq[k + 1].text}"))
            if k >= 1 and _is_constant(seq[k - 1]) and (
                    k < 2 or seq[k - 2].text not in _LEFT_BINDS):
                operands.append((seq[k - 1], f"{seq[k - 1].text} {t.text}"))
            for c, written in operands:
                for new in _plus_minus(c, (1, -1)):
                    sites.append(_site("off-by-one", c, written, written.replace(c.text, new),
                                       [Change(c.start, c.end, new)]))
    code = _code(src)
    for k in range(2, len(code) - 3):
        t = code[k]
        if not (t.text == "[" and _is_constant(code[k + 1]) and code[k + 2].text == "]"
                and code[k + 3].text in _AFTER_BOUND and code[k - 1].kind == IDENT):
            continue
        before = code[k - 2]
        if before.text == "*" or (before.kind == IDENT and before.text not in
                                  ("return", "case", "sizeof", "else", "goto")):
            size = code[k + 1]
            parsed = int_value(size.text)
            if parsed is not None and parsed[0] <= 1:
                continue  # an array of 0 would be no array, not one element short
            for new in _plus_minus(size, (-1,)):
                sites.append(_site("off-by-one", size, f"{code[k - 1].text}[{size.text}]",
                                   f"{code[k - 1].text}[{new}]",
                                   [Change(size.start, size.end, new)]))
    return _sorted(sites)


# ------------------------------------------------------------------ swap-arguments


def _arguments(code: tuple[Token, ...], open_: int, close: int) -> list[tuple[int, int]]:
    """(first, last) token indexes of each argument between code[open_] and code[close]."""
    args, start, level = [], open_ + 1, 0
    for j in range(open_ + 1, close):
        x = code[j].text
        if x in ("(", "[", "{"):
            level += 1
        elif x in (")", "]", "}"):
            level -= 1
        elif x == "," and level == 0:
            args.append((start, j - 1))
            start = j + 1
    if start <= close - 1:
        args.append((start, close - 1))
    return args


def swap_arguments(src: str) -> list[Site]:
    """Two neighbouring arguments of a call in a function body exchanged, when they differ
    and neither is an address (`&x`) the other is not: that swap would not compile."""
    code = _code(src)
    sites = []
    for k in range(1, len(code) - 1):
        t, prev = code[k], code[k - 1]
        if t.kind != IDENT or t.function is None or code[k + 1].text != "(":
            continue
        if t.text in _KEYWORDS or (prev.kind == IDENT and prev.text not in _BEFORE_CALL):
            continue
        args = _arguments(code, k + 1, matching(code, k + 1))
        for (a0, a1), (b0, b1) in zip(args, args[1:], strict=False):
            a = src[code[a0].start:code[a1].end]
            b = src[code[b0].start:code[b1].end]
            if a == b or (a.startswith("&") != b.startswith("&")):
                continue  # the same, or an address for a value: the compiler refuses that
            sites.append(_site("swap-arguments", code[a0], f"{t.text}({a}, {b})",
                               f"{t.text}({b}, {a})",
                               [Change(code[a0].start, code[a1].end, b),
                                Change(code[b0].start, code[b1].end, a)]))
    return _sorted(sites)


# ------------------------------------------------------------------ drop-volatile


def _declared(code: tuple[Token, ...], k: int) -> tuple[str | None, bool]:
    """(name, extern) of the file-scope declaration a `volatile` at code[k] qualifies; name
    None when it is not one (a parameter, a cast, a struct member)."""
    s = k
    while s > 0 and code[s - 1].text not in (";", "}", "{"):
        s -= 1
    opened = sum(x.text == "(" for x in code[s:k]) - sum(x.text == ")" for x in code[s:k])
    if code[k].depth != 0 or opened:
        return None, False
    extern = any(x.text == "extern" for x in code[s:k])
    j = k + 1
    while j < len(code) and code[j].text not in (";", "=", ",", "[", "(", ")"):
        j += 1
    if j < len(code) and code[j].text in (";", "=", ",", "[") and code[j - 1].kind == IDENT:
        return code[j - 1].text, extern
    return None, extern


def drop_volatile(src: str) -> list[Site]:
    """A `volatile` removed. A file-scope declaration names its variable (`symbol`), so that
    its `extern` declarations elsewhere lose it too (hil/mutate/sites.py)."""
    code = _code(src)
    sites = []
    for k, t in enumerate(code):
        if t.text != "volatile":
            continue
        end = t.end
        while end < len(src) and src[end] in " \t":
            end += 1
        symbol, extern = _declared(code, k)
        line = _line_text(src, t.start).strip()
        sites.append(_site("drop-volatile", t, line, line.replace("volatile ", "", 1),
                           [Change(t.start, end, "")], symbol=symbol, extern=extern))
    return _sorted(sites)


# ------------------------------------------------------------------ widen-timeout

_TIMEOUT_NAME = re.compile(r"[A-Z0-9_]*(TIMEOUT[A-Z0-9_]*|_MS|_TICKS)")


def _widened(lit: Token) -> list[str]:
    parsed = int_value(lit.text)
    if parsed is None or parsed[0] <= 0:
        return []
    values = dict.fromkeys((parsed[0] * 2, parsed[0] + 1))  # ordered, 1 -> 2 once
    return [int_literal(v, lit.text) for v in values]


def widen_timeout(src: str) -> list[Site]:
    """A timeout constant doubled and +1: a `#define`, a `const` or an enumerator whose
    upper-case name has TIMEOUT in it or ends in _MS or _TICKS, set to a positive literal."""
    found: list[tuple[str, Token]] = []
    for name, body in _define_bodies(src):
        lit = _single_int(body)
        if lit is not None and _TIMEOUT_NAME.fullmatch(name):
            found.append((name, lit))
    code = _code(src)
    for k in range(1, len(code) - 3):
        t = code[k]
        if (t.kind == IDENT and _TIMEOUT_NAME.fullmatch(t.text) and code[k + 1].text == "="
                and code[k + 2].kind == NUMBER and code[k + 3].text in (",", ";", "}")
                and (code[k - 1].text in ("{", ",") or code[k - 1].kind == IDENT)):
            found.append((t.text, code[k + 2]))
    sites = []
    for name, lit in found:
        for new in _widened(lit):
            sites.append(_site("widen-timeout", lit, f"{name} {lit.text}", f"{name} {new}",
                               [Change(lit.start, lit.end, new)]))
    return _sorted(sites)


# ------------------------------------------------------------------ the registry

Operator = Callable[[str], list[Site]]

OPERATORS: dict[str, Operator] = {
    "remove-critical-section": remove_critical_section,
    "change-ipl": change_ipl,
    "flip-comparison": flip_comparison,
    "off-by-one": off_by_one,
    "swap-arguments": swap_arguments,
    "drop-volatile": drop_volatile,
    "widen-timeout": widen_timeout,
}


def describe(name: str) -> str:
    """The first line of an operator's docstring."""
    doc = OPERATORS[name].__doc__ or ""
    return doc.strip().split("\n")[0]
