"""Named, scaled payload fields of a packet, compiled from the catalogue once per command.

One `FieldLayout` per (node, command, direction) turns Data bytes into {field: value} with the
catalogue's names and scales (raw x scale; an integer stays an int when the scale is 1), so a
recording carries physical values next to the hex bytes. Nothing here names a command: every
layout is derived from protocol/catalog.toml.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import cache

from protocol.catalog import Command, Field, default
from protocol.directions import DIRECTIONS, REPLY, REQUEST

_STRUCT_CODES = {
    "int8": "b",
    "uint8": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
}


class LengthMismatch(ValueError):
    """The Data length does not match the catalogue's payload for this command."""


@dataclass(frozen=True)
class FieldLayout:
    """How to read one command's payload in one direction."""

    command: Command
    direction: str
    fields: tuple[Field, ...]
    fixed: struct.Struct  # the fixed-size leading fields (big-endian)
    tail: Field | None  # a variable-length last field, if any

    @property
    def schema_name(self) -> str:
        """The MCAP schema name of this layout, e.g. dsnavcon.mc.set_speed.request."""
        return f"dsnavcon.{self.command.node}.{self.command.name}.{self.direction}"

    def decode(self, data: bytes) -> dict:
        """{field name: physical value}; LengthMismatch when the length is not the catalogue's."""
        n = self.fixed.size
        if self.tail is None:
            if len(data) != n:
                raise LengthMismatch(f"{len(data)} data bytes, the catalogue says {n}")
        elif len(data) < n:
            raise LengthMismatch(f"{len(data)} data bytes, the catalogue says at least {n}")
        out: dict = {}
        values = self.fixed.unpack_from(data) if n else ()
        fixed_fields = self.fields[: len(self.fields) - (self.tail is not None)]
        for f, v in zip(fixed_fields, values, strict=True):
            out[f.name] = _physical(f, v)
        if self.tail is not None:
            rest = data[n:]
            if self.tail.type == "bytes" and self.tail.length is not None:
                if len(rest) != self.tail.length:
                    raise LengthMismatch(
                        f"{self.tail.name}: {len(rest)} bytes, expected {self.tail.length}"
                    )
            out[self.tail.name] = (
                rest.decode("latin-1") if self.tail.type == "ascii" else rest.hex()
            )
        return out


def _physical(f: Field, v):
    if f.type == "char":
        return v.decode("latin-1")
    if f.type == "bytes":
        return v.hex()
    if f.scale != 1.0:
        return v * f.scale
    return v


def _struct_code(f: Field) -> str:
    if f.type == "char":
        return "c"
    if f.type == "bytes":
        return f"{f.length}s"
    return _STRUCT_CODES[f.type]


def _compile(command: Command, direction: str) -> FieldLayout:
    fields = command.request if direction == REQUEST else command.reply
    tail = None
    codes = []
    for f in fields:
        if f.size is None:
            tail = f
        elif f.type == "bytes":
            # A fixed-length bytes field is rendered as hex like a variable one, so it is
            # handled as the tail when it is the last field.
            if f is fields[-1]:
                tail = f
            else:
                codes.append(_struct_code(f))
        else:
            codes.append(_struct_code(f))
    return FieldLayout(command, direction, fields, struct.Struct(">" + "".join(codes)), tail)


@cache
def layouts(node: str) -> dict[tuple[int, str], FieldLayout]:
    """Every layout of a node, keyed by (command byte, direction)."""
    out = {}
    for c in default().nodes[node].commands:
        for d in DIRECTIONS:
            if d == REPLY and not c.has_reply:
                continue
            out[(ord(c.cmd), d)] = _compile(c, d)
    return out


def layout(node: str, cmd: int, direction: str) -> FieldLayout | None:
    """The layout for a command byte in a direction, or None when the catalogue has none."""
    return layouts(node).get((cmd, direction))
