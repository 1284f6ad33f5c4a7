"""A C tokenizer for the mutation operators: tokens with their places, no comments or strings.

The operators (hil/mutate/operators.py) work on tokens so that a `<` in a comment, a `==` in a
string or the `<...>` of an `#include` is never a mutation site. This is not a compiler's
lexer: it knows what the firmware's C needs — comments, string and character literals,
preprocessor lines (with backslash continuations and comments inside them), numbers as
pp-numbers, the punctuators — and for each token the brace depth, the function whose body it
is in, and the preprocessor directive it belongs to, if any.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

IDENT = "ident"
NUMBER = "number"
STRING = "string"
CHAR = "char"
PUNCT = "punct"

# Longest first: a `>>=` is one token, never `>` `>=`.
_PUNCTUATORS = ("...", "<<=", ">>=", "->", "++", "--", "<<", ">>", "<=", ">=", "==", "!=",
                "&&", "||", "*=", "/=", "%=", "+=", "-=", "&=", "^=", "|=", "##")
_IDENT_RE = re.compile(r"[A-Za-z_]\w*")
# A pp-number (C11 6.4.8): digits, letters, dots, and signs after an exponent letter.
_NUMBER_RE = re.compile(r"\.?\d(?:[eEpP][+-]|[\w.])*")
# An integer literal: hexadecimal, binary, octal or decimal digits and the u/l suffixes.
_INT_RE = re.compile(r"(0[xX][0-9a-fA-F]+|0[bB][01]+|0[0-7]*|[1-9]\d*)([uUlL]*)")


@dataclass(frozen=True)
class Token:
    """One token of a C source: its text and where it is."""

    kind: str  # IDENT, NUMBER, STRING, CHAR or PUNCT
    text: str
    start: int  # offset of its first character in the source
    line: int  # 1-based
    column: int  # 1-based
    depth: int  # braces open around it (outside any directive)
    function: str | None  # the function whose body it is in, None at file scope
    directive: str | None  # "define", "include", "if", ... on a preprocessor line, else None
    directive_start: bool = False  # the `#` that opens a directive

    @property
    def end(self) -> int:
        return self.start + len(self.text)


class CSyntaxError(ValueError):
    """The source cannot be tokenized (an unterminated comment, string or character)."""


def int_value(text: str) -> tuple[int, str, str] | None:
    """(value, digits, suffix) of an integer literal such as 0x7Fu, 010 or 64; else None."""
    m = _INT_RE.fullmatch(text)
    if not m:
        return None
    digits, suffix = m.group(1), m.group(2)
    low = digits.lower()
    if low.startswith("0x"):
        return int(digits[2:], 16), digits, suffix
    if low.startswith("0b"):
        return int(digits[2:], 2), digits, suffix
    if len(digits) > 1 and digits.startswith("0"):
        return int(digits[1:], 8), digits, suffix
    return int(digits), digits, suffix


def int_literal(value: int, like: str) -> str:
    """`value` written as the integer literal `like` is: same base, letter case, zero padding
    and suffix (0x7Fu and 128 give 0x80u)."""
    parsed = int_value(like)
    if parsed is None or value < 0:
        raise ValueError(f"cannot write {value} like {like!r}")
    _, digits, suffix = parsed
    low = digits.lower()
    if low.startswith("0x"):
        body = f"{value:x}"
        if any(c in "ABCDEF" for c in digits[2:]) or (
                not any(c in "abcdef" for c in digits[2:])):
            body = body.upper()
        return digits[:2] + body.zfill(len(digits) - 2) + suffix
    if low.startswith("0b"):
        return digits[:2] + f"{value:b}".zfill(len(digits) - 2) + suffix
    if len(digits) > 1 and digits.startswith("0"):
        return "0" + f"{value:o}" + suffix
    return f"{value}{suffix}"


def _skip_quoted(src: str, i: int, quote: str, line: int) -> int:
    """The offset after the literal that opens at src[i] (a `"` or `'`)."""
    j = i + 1
    while j < len(src):
        c = src[j]
        if c == "\\":
            j += 2
            continue
        if c == quote:
            return j + 1
        if c == "\n":
            break
        j += 1
    what = "string" if quote == '"' else "character constant"
    raise CSyntaxError(f"line {line}: unterminated {what}")


@functools.lru_cache(maxsize=256)
def tokenize(src: str) -> tuple[Token, ...]:
    """The tokens of a C source, comments and line continuations left out."""
    tokens: list[Token] = []
    i, n = 0, len(src)
    line, line_start = 1, 0
    depth = 0
    function: str | None = None
    directive: str | None = None  # while on a preprocessor line
    at_line_start = True  # only whitespace (and comments) so far on this logical line
    while i < n:
        c = src[i]
        if c == "\n":
            line, line_start = line + 1, i + 1
            i += 1
            directive = None
            at_line_start = True
            continue
        if c == "\\" and src.startswith("\n", i + 1):  # a continuation: the line goes on
            i += 2
            line, line_start = line + 1, i
            continue
        if c in " \t\r\f\v":
            i += 1
            continue
        if src.startswith("/*", i):
            j = src.find("*/", i + 2)
            if j < 0:
                raise CSyntaxError(f"line {line}: unterminated comment")
            line += src.count("\n", i, j)
            if "\n" in src[i:j]:
                line_start = src.rfind("\n", i, j) + 1
            i = j + 2
            continue
        if src.startswith("//", i):
            j = src.find("\n", i)
            i = n if j < 0 else j
            continue
        col = i - line_start + 1
        if c == "#" and at_line_start and directive is None:
            j = i + 1
            while j < n and src[j] in " \t":
                j += 1
            m = _IDENT_RE.match(src, j)
            directive = m.group(0) if m else ""
            tokens.append(Token(PUNCT, "#", i, line, col, depth, function, directive, True))
            at_line_start = False
            i += 1
            continue
        at_line_start = False
        if c in "\"'":
            j = _skip_quoted(src, i, c, line)
            kind = STRING if c == '"' else CHAR
            tokens.append(Token(kind, src[i:j], i, line, col, depth, function, directive))
            i = j
            continue
        m = _IDENT_RE.match(src, i)
        if m:
            text = m.group(0)
            if src.startswith(("'", '"'), m.end()) and text in ("L", "u", "U", "u8"):
                j = _skip_quoted(src, m.end(), src[m.end()], line)  # a prefixed literal
                kind = STRING if src[m.end()] == '"' else CHAR
                tokens.append(Token(kind, src[i:j], i, line, col, depth, function, directive))
                i = j
                continue
            tokens.append(Token(IDENT, text, i, line, col, depth, function, directive))
            i = m.end()
            continue
        m = _NUMBER_RE.match(src, i)
        if m:
            tokens.append(Token(NUMBER, m.group(0), i, line, col, depth, function, directive))
            i = m.end()
            continue
        text = next((p for p in _PUNCTUATORS if src.startswith(p, i)), c)
        if directive is None and text == "{":
            if depth == 0:
                function = _function_before(tokens)
            depth += 1
        tok = Token(PUNCT, text, i, line, col, depth, function, directive)
        if directive is None and text == "}":
            depth = max(0, depth - 1)
            tok = Token(PUNCT, text, i, line, col, depth, function, directive)
            if depth == 0:
                function = None
        tokens.append(tok)
        i += len(text)
    return tuple(tokens)


def _function_before(tokens: list[Token]) -> str | None:
    """The name of the function a file-scope `{` opens the body of: `name ( ... ) {`; None
    for the brace of an initializer, a struct or an enum."""
    k = len(tokens) - 1
    while k >= 0 and tokens[k].directive is not None:
        k -= 1
    if k < 0 or tokens[k].text != ")":
        return None
    level = 0
    while k >= 0:
        t = tokens[k]
        if t.directive is None and t.text == ")":
            level += 1
        elif t.directive is None and t.text == "(":
            level -= 1
            if level == 0:
                break
        k -= 1
    if k >= 1 and tokens[k - 1].kind == IDENT:
        name = tokens[k - 1].text
        inner = tokens[k + 1:len(tokens) - 1]
        # `ISR(_T1Interrupt) {`: a macro that declares the function names it
        if name.isupper() and len(inner) == 1 and inner[0].kind == IDENT:
            return inner[0].text
        return name
    return None


def matching(tokens: tuple[Token, ...], k: int) -> int:
    """The index of the bracket closing the one at tokens[k] (`(`, `[` or `{`)."""
    pairs = {"(": ")", "[": "]", "{": "}"}
    open_, close = tokens[k].text, pairs[tokens[k].text]
    level = 0
    for j in range(k, len(tokens)):
        if tokens[j].text == open_:
            level += 1
        elif tokens[j].text == close:
            level -= 1
            if level == 0:
                return j
    raise CSyntaxError(f"line {tokens[k].line}: {open_!r} is never closed")
