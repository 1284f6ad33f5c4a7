"""Typed payloads: one request class (and one reply class) per command, built from the catalogue.

Nothing here is written per command: the classes are made at import from
protocol/catalog.toml, so a command added there is usable at once::

    from protocol import mc
    mc.SetSpeed(speed=300).encode(id="1")          # b'@1W\\x03\\x01,\\xf8'
    mc.ReadAllReply.from_packet(pkt).physical()    # {'speed': ..., 'current': ..., 'counts': ...}
"""

from __future__ import annotations

import keyword
from collections.abc import Iterator
from dataclasses import make_dataclass
from typing import ClassVar, Self

from . import fields as codec
from .catalog import Catalog, CatalogError, Command, Field, Node, default, payload_length
from .directions import DIRECTIONS, REPLY, REQUEST
from .fields import PayloadError
from .packet import MAX_DATA, Packet, to_byte


def camel(name: str) -> str:
    """CamelCase of a snake_case catalogue name (read_map_row -> ReadMapRow)."""
    return "".join(part[:1].upper() + part[1:] for part in name.split("_"))


def _value_repr(v: object) -> str:
    if isinstance(v, bytes):
        return f"bytes.fromhex({v.hex()!r})"
    return repr(v)


class Payload:
    """Base of every payload class: checking on construction, wire codec, physical values."""

    NODE: ClassVar[str]
    COMMAND: ClassVar[Command]
    DIRECTION: ClassVar[str]
    FIELDS: ClassVar[tuple[Field, ...]]
    UNITS: ClassVar[dict[str, str]]
    LENGTH: ClassVar[int | None]  # fixed data length, None when the payload ends in a tail

    @classmethod
    def where(cls) -> str:
        """How error messages name this payload: node, letter, command name and direction."""
        c = cls.COMMAND
        return f"{cls.NODE} {c.cmd!r} ({c.name}) {cls.DIRECTION}"

    @classmethod
    def room(cls) -> int:
        """Bytes left for a variable-length tail field after the fixed fields."""
        fixed = sum(f.size for f in cls.FIELDS if f.size is not None)
        return MAX_DATA - fixed

    def __post_init__(self) -> None:
        where, room = self.where(), self.room()
        for f in self.FIELDS:
            value = codec.check(f, getattr(self, f.name), where, room)
            object.__setattr__(self, f.name, value)

    def values(self) -> dict[str, object]:
        """The raw field values by name, in wire order."""
        return {f.name: getattr(self, f.name) for f in self.FIELDS}

    def physical(self) -> dict[str, object]:
        """Field values in physical units (raw x scale; see UNITS); text and bytes unchanged."""
        out: dict[str, object] = {}
        for f in self.FIELDS:
            v = getattr(self, f.name)
            out[f.name] = v * f.scale if f.scale != 1.0 and isinstance(v, int) else v
        return out

    def describe(self) -> str:
        """The fields as readable text, e.g. 'speed=300 mm/s' or 'theta=123 (12.3 deg)'."""
        parts = []
        for f in self.FIELDS:
            v = getattr(self, f.name)
            text = v.hex() if isinstance(v, bytes) else repr(v) if isinstance(v, str) else str(v)
            if f.scale != 1.0:
                text += f" ({v * f.scale:.6g}{' ' + f.unit if f.unit else ''})"
            elif f.unit:
                text += f" {f.unit}"
            parts.append(f"{f.name}={text}")
        return " ".join(parts)

    def to_data(self) -> bytes:
        """The Data bytes of the packet carrying this payload."""
        return b"".join(codec.pack(f, getattr(self, f.name)) for f in self.FIELDS)

    def packet(self, id: int | str) -> Packet:
        """A Packet with this payload, from or to node `id` ("1", "0" broadcast, ...)."""
        return Packet(to_byte(id, "id"), ord(self.COMMAND.cmd), self.to_data())

    def encode(self, id: int | str) -> bytes:
        """The wire bytes of this payload's packet."""
        return self.packet(id).encode()

    @classmethod
    def of(cls, payload: Payload) -> Self:
        """`payload` as this class (typed); PayloadError if it is another command's payload."""
        if not isinstance(payload, cls):
            raise PayloadError(f"expected this payload, got {payload!r}", cls.where())
        return payload

    @classmethod
    def from_values(cls, values: dict[str, object]) -> Self:
        """Build from a name -> value mapping; PayloadError names missing or unknown fields."""
        names = [f.name for f in cls.FIELDS]
        listing = ", ".join(f"{f.name} ({codec.describe(f)})" for f in cls.FIELDS) or "none"
        unknown = [k for k in values if k not in names]
        if unknown:
            raise PayloadError(
                f"unknown field {unknown[0]!r}; the fields are: {listing}", cls.where()
            )
        missing = [n for n in names if n not in values]
        if missing:
            raise PayloadError(
                f"missing field {missing[0]!r}; the fields are: {listing}", cls.where()
            )
        return cls(**values)

    @classmethod
    def from_data(cls, data: bytes | bytearray | memoryview) -> Self:
        """Decode Data bytes; PayloadError if their length or a value does not fit."""
        data = bytes(data)
        where = cls.where()
        if cls.LENGTH is not None and len(data) != cls.LENGTH:
            raise PayloadError(f"data is {len(data)} bytes; it must be exactly {cls.LENGTH}", where)
        fixed = sum(f.size for f in cls.FIELDS if f.size is not None)
        if len(data) < fixed:
            raise PayloadError(f"data is {len(data)} bytes; it must be at least {fixed}", where)
        values = {}
        pos = 0
        for f in cls.FIELDS:
            values[f.name], pos = codec.unpack(f, data, pos)
        return cls(**values)

    @classmethod
    def from_packet(cls, pkt: Packet) -> Self:
        """Decode a packet's payload; its Cmd must be this class's command."""
        if pkt.cmd != ord(cls.COMMAND.cmd):
            raise PayloadError(
                f"the packet's cmd is {chr(pkt.cmd)!r}, not {cls.COMMAND.cmd!r}", cls.where()
            )
        return cls.from_data(pkt.data)

    def __repr__(self) -> str:
        args = ", ".join(f"{f.name}={_value_repr(getattr(self, f.name))}" for f in self.FIELDS)
        return f"{self.NODE}.{type(self).__name__}({args})"


_RESERVED = frozenset(dir(Payload))


def _payload_class(node: str, command: Command, direction: str) -> type[Payload]:
    flds = command.request if direction == REQUEST else command.reply
    name = camel(command.name) + ("Reply" if direction == REPLY else "")
    for f in flds:
        if not f.name.isidentifier() or keyword.iskeyword(f.name) or f.name in _RESERVED:
            raise CatalogError(
                f"nodes.{node} {command.cmd!r}: field name {f.name!r} cannot be a Python attribute"
            )
    namespace = {
        "NODE": node,
        "COMMAND": command,
        "DIRECTION": direction,
        "FIELDS": flds,
        "UNITS": {f.name: f.unit for f in flds},
        "LENGTH": payload_length(flds),
        "__doc__": f"{node} {command.cmd!r} {command.name} {direction}: {command.doc}",
        "__module__": __name__,
        "__qualname__": f"{node}.{name}",
    }
    return make_dataclass(
        name,
        [(f.name, codec.python_type(f)) for f in flds],
        bases=(Payload,),
        namespace=namespace,
        frozen=True,
        repr=False,
    )


class NodeCommands:
    """One node's payload classes as attributes (`mc.SetSpeed`, `mc.ReadAllReply`)."""

    def __init__(self, node: Node):
        self.key = node.key
        self.node = node
        self.requests: dict[str, type[Payload]] = {}
        self.replies: dict[str, type[Payload]] = {}
        for c in node.commands:
            self.requests[c.cmd] = _payload_class(node.key, c, REQUEST)
            if c.has_reply:
                self.replies[c.cmd] = _payload_class(node.key, c, REPLY)
        for cls in self:
            if hasattr(self, cls.__name__):
                raise CatalogError(f"nodes.{node.key}: two payload classes named {cls.__name__}")
            setattr(self, cls.__name__, cls)

    def __iter__(self) -> Iterator[type[Payload]]:
        """Every payload class, requests first, in catalogue order."""
        yield from self.requests.values()
        yield from self.replies.values()

    def __repr__(self) -> str:
        return f"<payload classes of {self.key}: {', '.join(c.__name__ for c in self)}>"


def build(cat: Catalog) -> dict[str, NodeCommands]:
    """The payload classes of every node of a catalogue."""
    return {key: NodeCommands(node) for key, node in cat.nodes.items()}


NODES = build(default())
# The typed names of the two nodes are in protocol/nodes.py (`from protocol import mc`); these
# stay for code that imports them from here, but type checkers see their classes only there.
mc = NODES["mc"]
supervisor = NODES["supervisor"]


def node_commands(node: str) -> NodeCommands:
    """The payload classes of a node by key; PayloadError names the known nodes."""
    try:
        return NODES[node]
    except KeyError:
        raise PayloadError(f"unknown node {node!r}; nodes are {', '.join(NODES)}") from None


def command(node: str, cmd: int | str) -> Command:
    """A node's command by letter, byte value or catalogue name ("W", 0x57, "set_speed")."""
    nc = node_commands(node)
    if isinstance(cmd, str) and len(cmd) > 1:
        for c in nc.node.commands:
            if c.name == cmd:
                return c
    else:
        letter = chr(to_byte(cmd, "cmd"))
        for c in nc.node.commands:
            if c.cmd == letter:
                return c
    known = ", ".join(f"{c.cmd} ({c.name})" for c in nc.node.commands)
    raise PayloadError(f"{node} has no command {cmd!r}; its commands are: {known}")


def request_class(node: str, cmd: int | str) -> type[Payload]:
    """The request payload class of a node's command."""
    return node_commands(node).requests[command(node, cmd).cmd]


def reply_class(node: str, cmd: int | str) -> type[Payload]:
    """The reply payload class of a node's command; PayloadError if it has no reply."""
    c = command(node, cmd)
    try:
        return node_commands(node).replies[c.cmd]
    except KeyError:
        raise PayloadError(f"{node} {c.cmd!r} ({c.name}) has no reply") from None


def payload_class(node: str, cmd: int | str, direction: str = REQUEST) -> type[Payload]:
    """The request or reply class of a command."""
    if direction == REQUEST:
        return request_class(node, cmd)
    if direction == REPLY:
        return reply_class(node, cmd)
    raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")


def decode_payload(node: str, cmd: int | str, data: bytes, direction: str = REQUEST) -> Payload:
    """Decode Data bytes as a node command's request or reply."""
    return payload_class(node, cmd, direction).from_data(data)
