"""Wire codecs for the catalogue's field types: checking, packing and unpacking one field.

Types (protocol/catalog.toml): big-endian int8/uint8/int16/uint16/int32/uint32, `char` (one
ASCII byte given as a one-character string), `ascii` (text tail), `bytes` (tail, or fixed with
`length`).
"""

from __future__ import annotations

from .catalog import INT_RANGES, Field
from .packet import MAX_DATA, ProtocolError

INT_TYPES = frozenset(INT_RANGES)

# A field's value: an int for the integer types, a str for char and ascii, bytes for bytes.
Value = int | str | bytes


class PayloadError(ProtocolError):
    """A payload value or payload bytes that do not fit the catalogue."""


def describe(f: Field) -> str:
    """The field's type and limits in words, as error messages and the catalogue listing show."""
    parts = [f.type]
    if f.type == "bytes" and f.length is not None:
        parts[0] = f"bytes[{f.length}]"
    if f.unit:
        parts.append(f.unit)
    if f.scale != 1.0:
        parts.append(f"x{f.scale:g}")
    if f.allowed:
        parts.append(f"one of {f.allowed!r}")
    elif f.raw_range is not None:
        lo, hi = f.raw_range
        parts.append(f"{lo}..{hi}")
    return " ".join(parts)


def python_type(f: Field) -> type:
    """The Python type a field's value has."""
    if f.type in INT_TYPES:
        return int
    if f.type == "bytes":
        return bytes
    return str


def check(f: Field, value: object, where: str, room: int = MAX_DATA) -> Value:
    """The value, normalised (bytearray -> bytes), if it fits the field; else PayloadError.

    `room` is how many bytes a variable-length tail may use.
    """
    bad = f"field {f.name!r} = {value!r}"
    if f.type in INT_TYPES:
        if isinstance(value, bool) or not isinstance(value, int):
            raise PayloadError(f"{bad} is not an integer; expected {describe(f)}", where)
        lo, hi = f.raw_range or INT_RANGES[f.type]
        if not lo <= value <= hi:
            unit = f" {f.unit}" if f.unit else ""
            raise PayloadError(f"{bad} is out of range; allowed {lo}..{hi}{unit} ({f.type})", where)
        return value
    if f.type == "char":
        if not isinstance(value, str) or len(value) != 1:
            raise PayloadError(f"{bad} is not one character; expected {describe(f)}", where)
        if f.allowed is not None and value not in f.allowed:
            raise PayloadError(f"{bad} is not allowed; use one of {f.allowed!r}", where)
        if not value.isascii():
            raise PayloadError(f"{bad} is not an ASCII character", where)
        return value
    if f.type == "ascii":
        if not isinstance(value, str):
            raise PayloadError(f"{bad} is not text; expected ASCII text", where)
        if not value.isascii():
            pos = next(i for i, ch in enumerate(value) if not ch.isascii())
            raise PayloadError(f"{bad} has a non-ASCII character at index {pos}", where)
        if len(value) > room:
            raise PayloadError(f"{bad} is {len(value)} characters; at most {room} fit", where)
        return value
    if f.type == "bytes":
        if isinstance(value, str) or not isinstance(value, bytes | bytearray | memoryview):
            raise PayloadError(f"{bad} is not bytes; expected {describe(f)}", where)
        value = bytes(value)
        if f.length is not None and len(value) != f.length:
            raise PayloadError(
                f"field {f.name!r} is {len(value)} bytes; it must be exactly {f.length}", where
            )
        if len(value) > room:
            raise PayloadError(f"field {f.name!r} is {len(value)} bytes; at most {room} fit", where)
        return value
    raise PayloadError(f"field {f.name!r} has the unknown type {f.type!r}", where)


def pack(f: Field, value: Value) -> bytes:
    """The wire bytes of an already checked value (TypeError if its type is not the field's)."""
    if f.type in INT_TYPES and isinstance(value, int) and f.size is not None:
        return value.to_bytes(f.size, "big", signed=not f.type.startswith("u"))
    if f.type in ("char", "ascii") and isinstance(value, str):
        return value.encode("ascii")
    if f.type == "bytes" and isinstance(value, bytes):
        return value
    raise TypeError(f"field {f.name!r} ({f.type}) cannot hold {value!r}; check() it first")


def unpack(f: Field, data: bytes, pos: int) -> tuple[Value, int]:
    """The raw value of field f at data[pos:] and the position after it (bounds already checked)."""
    size = f.size
    end = len(data) if size is None else pos + size
    chunk = data[pos:end]
    if f.type in INT_TYPES:
        return int.from_bytes(chunk, "big", signed=not f.type.startswith("u")), end
    if f.type in ("char", "ascii"):
        # Latin-1 keeps every byte, so a non-ASCII byte reaches check() and is reported there.
        return chunk.decode("latin-1"), end
    return chunk, end


def parse_text(f: Field, text: str, where: str) -> Value:
    """A field value from command-line text: integers (decimal or 0x hex), one character,
    ASCII text, or hex for bytes."""
    if f.type in INT_TYPES:
        t = text.strip()
        try:
            neg = t.startswith("-")
            body = t[1:] if neg or t.startswith("+") else t
            v = int(body[2:], 16) if body.lower().startswith("0x") else int(body, 10)
        except ValueError:
            raise PayloadError(
                f"field {f.name!r}: {text!r} is not an integer (decimal, or hex as 0x..)", where
            ) from None
        return -v if neg else v
    if f.type == "bytes":
        try:
            return bytes.fromhex(text)
        except ValueError:
            raise PayloadError(
                f"field {f.name!r}: {text!r} is not hex; give bytes as pairs of 0-9a-f", where
            ) from None
    return text
