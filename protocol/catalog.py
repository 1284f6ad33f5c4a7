"""Load and validate the command catalogue (protocol/catalog.toml), the single source of truth."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

CATALOG_PATH = Path(__file__).with_name("catalog.toml")

# Wire size of each fixed-size field type; None marks a variable-length (tail) type.
FIELD_SIZES: dict[str, int | None] = {
    "int8": 1,
    "uint8": 1,
    "char": 1,
    "int16": 2,
    "uint16": 2,
    "int32": 4,
    "uint32": 4,
    "ascii": None,
    "bytes": None,
}

INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
}

# The bits of the `state` byte in dsPID's `G` (read_all_state) reply ([protocol] constants).
MC_STATE_BITS = ("mc_state_error", "mc_state_hb_lost", "mc_state_overload", "mc_state_stopped")


class CatalogError(ValueError):
    """The catalogue file is inconsistent; the message says where and what."""


@dataclass(frozen=True)
class Field:
    """One payload field: its wire type, unit, scale and allowed values."""

    name: str
    type: str
    unit: str = ""
    scale: float = 1.0
    min: int | None = None
    max: int | None = None
    allowed: str | None = None  # for char fields: the characters accepted
    length: int | None = None  # for bytes fields: a fixed length

    @property
    def size(self) -> int | None:
        """Bytes on the wire, or None for a variable-length tail."""
        if self.type == "bytes" and self.length is not None:
            return self.length
        return FIELD_SIZES[self.type]

    @property
    def raw_range(self) -> tuple[int, int] | None:
        """Allowed raw integer range (type range narrowed by min/max), or None."""
        if self.type not in INT_RANGES:
            return None
        lo, hi = INT_RANGES[self.type]
        if self.min is not None:
            lo = max(lo, self.min)
        if self.max is not None:
            hi = min(hi, self.max)
        return lo, hi


def payload_length(fields: tuple[Field, ...]) -> int | None:
    """Total fixed length of a payload, or None when it ends in a variable-length field."""
    total = 0
    for f in fields:
        if f.size is None:
            return None
        total += f.size
    return total


@dataclass(frozen=True)
class Command:
    """One command of one node: letter, name, request and reply payloads."""

    node: str
    cmd: str
    name: str
    doc: str
    request: tuple[Field, ...] = ()
    reply: tuple[Field, ...] = ()

    @property
    def request_length(self) -> int | None:
        """Fixed request data length, or None if variable."""
        return payload_length(self.request)

    @property
    def reply_length(self) -> int | None:
        """Fixed reply data length, or None if variable."""
        return payload_length(self.reply)

    @property
    def has_reply(self) -> bool:
        """True when the node answers this command with a packet."""
        return bool(self.reply)


@dataclass(frozen=True)
class Status:
    """One status code."""

    code: int
    name: str
    doc: str


@dataclass(frozen=True)
class Node:
    """A kind of node (motor controller, supervisor) and the commands it accepts."""

    key: str
    title: str
    doc: str
    commands: tuple[Command, ...]
    rx_queue_size: int  # entries of the node's layer-2 RX queue (firmware/common/proto.h)
    rx_data_size: int  # request data bytes the node's receiver keeps (docs/protocol.md)

    def by_cmd(self) -> dict[str, Command]:
        """Commands keyed by their letter."""
        return {c.cmd: c for c in self.commands}


@dataclass(frozen=True)
class Catalog:
    """The whole catalogue: constants, status codes and nodes."""

    constants: dict[str, Any]  # the [protocol] table: ints and one-character strings
    statuses: tuple[Status, ...]
    nodes: dict[str, Node] = field(default_factory=dict)

    @property
    def max_rx_buff(self) -> int:
        return int(self.constants["max_rx_buff"])

    @property
    def rx_timeout_ticks(self) -> int:
        return int(self.constants["rx_timeout_ticks"])

    @property
    def tick_us(self) -> int:
        return int(self.constants["tick_us"])

    @property
    def header(self) -> int:
        return ord(self.constants["header"])

    @property
    def broadcast_id(self) -> int:
        return ord(self.constants["broadcast_id"])

    def status_name(self, code: int) -> str:
        """Name of a status code (KeyError if unknown)."""
        return self.status_by_code()[code].name

    def status_by_code(self) -> dict[int, Status]:
        return {s.code: s for s in self.statuses}

    def status_code(self, name: str) -> int:
        """Code of a status by name (KeyError if unknown)."""
        for s in self.statuses:
            if s.name == name:
                return s.code
        raise KeyError(name)


def _field(where: str, raw: dict[str, Any]) -> Field:
    known = {"name", "type", "unit", "scale", "min", "max", "allowed", "length"}
    extra = set(raw) - known
    if extra:
        raise CatalogError(f"{where}: unknown key(s) {sorted(extra)}")
    if "name" not in raw or "type" not in raw:
        raise CatalogError(f"{where}: a field needs 'name' and 'type'")
    if raw["type"] not in FIELD_SIZES:
        raise CatalogError(f"{where}: unknown type {raw['type']!r}; use one of {list(FIELD_SIZES)}")
    return Field(
        name=raw["name"],
        type=raw["type"],
        unit=raw.get("unit", ""),
        scale=float(raw.get("scale", 1.0)),
        min=raw.get("min"),
        max=raw.get("max"),
        allowed=raw.get("allowed"),
        length=raw.get("length"),
    )


def _fields(where: str, raws: list[dict[str, Any]], max_data: int) -> tuple[Field, ...]:
    fields = tuple(_field(f"{where}[{i}]", r) for i, r in enumerate(raws))
    names = [f.name for f in fields]
    if len(set(names)) != len(names):
        raise CatalogError(f"{where}: duplicate field names {names}")
    for i, f in enumerate(fields):
        if f.size is None and i != len(fields) - 1:
            raise CatalogError(f"{where}: variable-length field {f.name!r} must be last")
    n = payload_length(fields)
    if n is not None and n > max_data:
        raise CatalogError(f"{where}: payload of {n} bytes exceeds max_rx_buff-1 = {max_data}")
    return fields


def _power_of_two(where: str, value: Any, most: int = 32768) -> None:
    """A buffer size the firmware wraps its indices of with a mask (and keeps in 16 bits, or
    in 8 for most = 256)."""
    if not isinstance(value, int) or value & (value - 1) or not 2 <= value <= most:
        raise CatalogError(f"{where} must be a power of two 2..{most} (the firmware wraps its "
                           "indices with a mask)")


def load(path: Path | str = CATALOG_PATH) -> Catalog:
    """Parse and check a catalogue file."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise CatalogError(f"{path}: {e}") from e
    consts = dict(raw.get("protocol", {}))
    for key in ("max_rx_buff", "rx_timeout_ticks", "header", "broadcast_id", "startup_id",
                "supervisor_id"):
        if key not in consts:
            raise CatalogError(f"{path}: [protocol] lacks {key!r}")
    if not 1 <= consts["max_rx_buff"] <= 255:
        raise CatalogError(f"{path}: max_rx_buff must be 1..255 (it travels in one byte)")
    if "rx_queue_size" in consts:
        raise CatalogError(f"{path}: [protocol] rx_queue_size is a per-node setting now: put "
                           "it in each [nodes.<node>]")
    _power_of_two(f"{path}: [protocol] mc_tx_buffer_size", consts.get("mc_tx_buffer_size"))
    for key in ("mc_current_limit_ma", "mc_current_limit_ms"):
        v = consts.get(key)
        if not isinstance(v, int) or not 0 < v <= 32767:
            raise CatalogError(f"{path}: [protocol] {key} must be an integer 1..32767 (the "
                               "firmware keeps it in 16 bits)")
    for key, top in (("mc_kp_default", 32767), ("mc_ki_default", 32767),
                     ("mc_kd_default", 32767), ("mc_kvel_default", 2**31 - 1)):
        v = consts.get(key)
        low = 1 if key == "mc_kvel_default" else 0
        if not isinstance(v, int) or not low <= v <= top:
            raise CatalogError(f"{path}: [protocol] {key} must be an integer {low}..{top} (what "
                               "the 'K'/'L' commands carry)")
    bits = [consts.get(key) for key in MC_STATE_BITS]
    if not all(isinstance(b, int) and 0 < b < 256 and b & (b - 1) == 0 for b in bits) or \
            len(set(bits)) != len(bits):
        raise CatalogError(f"{path}: [protocol] {', '.join(MC_STATE_BITS)} must be distinct "
                           "single bits of one byte (the `state` of dsPID's `G` reply)")
    max_data = consts["max_rx_buff"] - 1

    statuses = tuple(
        Status(code=int(s["code"]), name=s["name"], doc=s.get("doc", "")) for s in raw["status"]
    )
    codes = [s.code for s in statuses]
    if len(set(codes)) != len(codes):
        raise CatalogError(f"{path}: duplicate status codes")

    nodes: dict[str, Node] = {}
    for key, nraw in raw.get("nodes", {}).items():
        cmds = []
        for i, c in enumerate(nraw.get("commands", [])):
            where = f"{path}: nodes.{key}.commands[{i}] ({c.get('cmd', '?')!r})"
            if len(c.get("cmd", "")) != 1 or ord(c["cmd"]) > 0x7F:
                raise CatalogError(f"{where}: cmd must be one ASCII character")
            cmds.append(
                Command(
                    node=key,
                    cmd=c["cmd"],
                    name=c["name"],
                    doc=c.get("doc", ""),
                    request=_fields(f"{where}.request", c.get("request", []), max_data),
                    reply=_fields(f"{where}.reply", c.get("reply", []), max_data),
                )
            )
        letters = [c.cmd for c in cmds]
        if len(set(letters)) != len(letters):
            raise CatalogError(f"{path}: nodes.{key}: a command letter is defined twice")
        names = [c.name for c in cmds]
        if len(set(names)) != len(names):
            raise CatalogError(f"{path}: nodes.{key}: a command name is defined twice")
        known = {"title", "doc", "commands", "rx_queue_size", "rx_data_size"}
        if set(nraw) - known:
            raise CatalogError(f"{path}: nodes.{key}: unknown key(s) {sorted(set(nraw) - known)}")
        queue = nraw.get("rx_queue_size")
        _power_of_two(f"{path}: nodes.{key}.rx_queue_size", queue, 256)  # 8-bit indices
        keep = nraw.get("rx_data_size")
        longest = max((c.request_length or 0 for c in cmds), default=0)
        if not isinstance(keep, int) or not longest <= keep <= max_data:
            raise CatalogError(
                f"{path}: nodes.{key}.rx_data_size must be {longest}..{max_data}: at least the "
                f"longest fixed-length request, at most max_rx_buff-1")
        nodes[key] = Node(
            key=key, title=nraw.get("title", key), doc=nraw.get("doc", ""), commands=tuple(cmds),
            rx_queue_size=int(queue), rx_data_size=keep,
        )
    return Catalog(constants=consts, statuses=statuses, nodes=nodes)


@cache
def default() -> Catalog:
    """The project's catalogue, loaded once."""
    return load(CATALOG_PATH)
