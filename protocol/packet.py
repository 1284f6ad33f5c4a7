"""One packet of the dsNavCon protocol: '@' ID Cmd CmdLen Data Checksum (docs/protocol.md)."""

from __future__ import annotations

from dataclasses import dataclass

from .catalog import default

_CAT = default()
HEADER = _CAT.header
MAX_RX_BUFF = _CAT.max_rx_buff
# CmdLen counts the checksum too, so the data gets one byte less than the receive buffer.
MAX_DATA = MAX_RX_BUFF - 1
MIN_PACKET = 5
MAX_PACKET = MAX_RX_BUFF + 4


class ProtocolError(ValueError):
    """Bytes or values that break the protocol; `what` says what is wrong, `where` where."""

    def __init__(self, what: str, where: str | None = None):
        self.what = what
        self.where = where
        super().__init__(f"{where}: {what}" if where else what)


def to_byte(value: int | str | bytes, what: str = "value") -> int:
    """A byte value from an int 0..255, a one-character string ("1", "W") or a 1-byte bytes."""
    if isinstance(value, bool):
        raise ProtocolError(f"expected a byte, got the bool {value!r}", what)
    if isinstance(value, int):
        if 0 <= value <= 0xFF:
            return value
        raise ProtocolError(f"{value} is not a byte value (0..255)", what)
    if isinstance(value, str):
        if len(value) == 1 and ord(value) <= 0xFF:
            return ord(value)
        raise ProtocolError(f"{value!r} is not one Latin-1 character", what)
    if isinstance(value, bytes | bytearray) and len(value) == 1:
        return value[0]
    raise ProtocolError(f"{value!r} is not a byte (give 0..255 or one character)", what)


def byte_repr(b: int) -> str:
    """A byte as a readable literal: the character if printable ASCII, else its number."""
    return repr(chr(b)) if 0x20 <= b < 0x7F else f"0x{b:02x}"


def checksum_of(raw: bytes | bytearray | memoryview) -> int:
    """The 8-bit sum the protocol uses (every byte of the packet before the checksum)."""
    return sum(raw) & 0xFF


@dataclass(frozen=True)
class Packet:
    """A packet; id and cmd are byte values (one-character strings are accepted and converted)."""

    id: int
    cmd: int
    data: bytes = b""

    def __post_init__(self) -> None:
        object.__setattr__(self, "id", to_byte(self.id, "id"))
        object.__setattr__(self, "cmd", to_byte(self.cmd, "cmd"))
        if isinstance(self.data, str) or not isinstance(self.data, bytes | bytearray | memoryview):
            raise ProtocolError(f"data must be bytes, got {type(self.data).__name__}", "data")
        object.__setattr__(self, "data", bytes(self.data))
        if len(self.data) > MAX_DATA:
            raise ProtocolError(
                f"{len(self.data)} bytes is more than a packet carries "
                f"(max_rx_buff - 1 = {MAX_DATA})",
                "data",
            )

    @classmethod
    def trusted(cls, id: int, cmd: int, data: bytes = b"") -> Packet:
        """A packet from fields a receiver has already checked (byte values, at most MAX_DATA
        bytes of data): made without checking them again."""
        p = object.__new__(cls)
        object.__setattr__(p, "id", id)
        object.__setattr__(p, "cmd", cmd)
        object.__setattr__(p, "data", data)
        return p

    @property
    def id_char(self) -> str:
        """The ID as a one-character string."""
        return chr(self.id)

    @property
    def cmd_char(self) -> str:
        """The command letter as a one-character string."""
        return chr(self.cmd)

    @property
    def cmd_len(self) -> int:
        """The CmdLen byte: data length plus the checksum."""
        return len(self.data) + 1

    def checksum(self) -> int:
        """The checksum byte of this packet."""
        return (HEADER + self.id + self.cmd + self.cmd_len + sum(self.data)) & 0xFF

    def encode(self) -> bytes:
        """The packet's bytes on the wire."""
        head = bytes((HEADER, self.id, self.cmd, self.cmd_len)) + self.data
        return head + bytes((checksum_of(head),))

    @classmethod
    def parse(cls, raw: bytes | bytearray | memoryview) -> Packet:
        """Exactly one packet from raw bytes; ProtocolError says which byte is wrong and why."""
        raw = bytes(raw)
        n = len(raw)
        if n < MIN_PACKET:
            raise ProtocolError(
                f"{n} bytes is too short; a packet is at least {MIN_PACKET} "
                "('@' ID Cmd CmdLen Checksum)",
                "packet",
            )
        if raw[0] != HEADER:
            raise ProtocolError(
                f"expected the header {chr(HEADER)!r} (0x{HEADER:02x}), got 0x{raw[0]:02x}",
                "byte 0 (header)",
            )
        cmd_len = raw[3]
        if not 1 <= cmd_len <= MAX_RX_BUFF:
            raise ProtocolError(f"CmdLen {cmd_len} is outside 1..{MAX_RX_BUFF}", "byte 3 (CmdLen)")
        if n != 4 + cmd_len:
            raise ProtocolError(
                f"CmdLen {cmd_len} means a packet of {4 + cmd_len} bytes, got {n}", "packet"
            )
        want = checksum_of(raw[:-1])
        if raw[-1] != want:
            raise ProtocolError(
                f"expected 0x{want:02x} (sum of bytes 0..{n - 2} mod 256), got 0x{raw[-1]:02x}",
                f"byte {n - 1} (checksum)",
            )
        return cls(raw[1], raw[2], raw[4:-1])

    def __repr__(self) -> str:
        return (
            f"Packet(id={byte_repr(self.id)}, cmd={byte_repr(self.cmd)}, "
            f"data=bytes.fromhex({self.data.hex()!r}))"
        )
