"""Structure-aware packets for the motor controller, driven by the catalogue.

Every command of the `mc` node, with field values drawn towards the boundaries (the
catalogue's min and max and their neighbours, zero, the wire type's extremes, which the
firmware must survive even where the catalogue forbids them), as well as the broken forms the
faults need: a wrong checksum, a wrong CmdLen, a wrong data length, an unknown letter.
"""

from __future__ import annotations

import random

from protocol.catalog import INT_RANGES, Command, Field, default
from protocol.packet import HEADER, MAX_DATA, MAX_RX_BUFF, checksum_of

_CAT = default()


class PacketFactory:
    """Packets of one node's catalogue, for one node ID."""

    def __init__(self, node: str = "mc") -> None:
        self.node = node
        self.commands: tuple[Command, ...] = _CAT.nodes[node].commands
        self.letters = frozenset(ord(c.cmd) for c in self.commands)
        self.with_reply = tuple(c for c in self.commands if c.has_reply)
        self.fixed_request = tuple(c for c in self.commands if c.request_length is not None)
        self.unknown = tuple(b for b in range(256) if b not in self.letters)
        self.by_letter = {ord(c.cmd): c for c in self.commands}
        self.without_status_read = tuple(c for c in self.commands if c.name != "read_status")

    # ------------------------------------------------------------------ values

    @staticmethod
    def int_value(rng: random.Random, f: Field, wild: float = 0.1) -> int:
        """A raw value for an integer field: mostly at or near a boundary."""
        lo_t, hi_t = INT_RANGES[f.type]
        lo = lo_t if f.min is None else f.min
        hi = hi_t if f.max is None else f.max
        r = rng.random()
        if r < wild:
            below = lo - 1 if lo > lo_t else lo
            above = hi + 1 if hi < hi_t else hi
            return rng.choice((lo_t, hi_t, below, above))
        if r < 0.6:
            picks = [lo, hi, lo + 1, hi - 1]
            if lo <= 0 <= hi:
                picks += [0, 1, -1 if lo < 0 else 0]
            v = rng.choice(picks)
            return min(max(v, lo_t), hi_t)
        return rng.randint(lo, hi)

    def payload(self, rng: random.Random, command: Command, wild: float = 0.1) -> bytes:
        """Request data for a command, field by field (big-endian integers)."""
        out = bytearray()
        for f in command.request:
            if f.type in INT_RANGES:
                size = f.size
                assert size is not None  # the integer types have a fixed size
                v = self.int_value(rng, f, wild)
                out += v.to_bytes(size, "big", signed=f.type.startswith("int"))
            elif f.type == "char":
                if f.allowed and rng.random() > wild:
                    out.append(ord(rng.choice(f.allowed)))
                else:
                    out.append(rng.randrange(256))
            else:  # ascii / bytes tail
                room = MAX_DATA - len(out)
                n = f.length if f.length is not None else rng.choice(
                    (0, 1, room, rng.randint(0, room)))
                out += bytes(rng.randrange(256) for _ in range(n))
        return bytes(out)

    # ------------------------------------------------------------------ packets

    @staticmethod
    def raw(node_id: int, cmd: int, data: bytes, cmd_len: int | None = None,
            checksum_delta: int = 0) -> bytes:
        """'@' id cmd CmdLen data checksum, CmdLen and checksum as given (default: right)."""
        head = bytes((HEADER, node_id, cmd, len(data) + 1 if cmd_len is None else cmd_len)) + data
        return head + bytes(((checksum_of(head) + checksum_delta) & 0xFF,))

    def request(self, rng: random.Random, node_id: int, command: Command | None = None,
                wild: float = 0.1) -> bytes:
        """A well-formed request (a random command unless given)."""
        c = command if command is not None else rng.choice(self.commands)
        return self.raw(node_id, ord(c.cmd), self.payload(rng, c, wild))

    def read_request(self, rng: random.Random, node_id: int) -> tuple[bytes, Command]:
        """A request the node answers (for the recovery probe)."""
        c = rng.choice(self.with_reply)
        return self.raw(node_id, ord(c.cmd), b""), c

    def status_read(self, node_id: int) -> bytes:
        """The `e` request."""
        return self.raw(node_id, ord("e"), b"")

    def wrong_length(self, rng: random.Random, node_id: int) -> bytes:
        """A known fixed-length command with another data length (layer 4: -9)."""
        c = rng.choice(self.fixed_request)
        want = c.request_length
        assert want is not None  # fixed_request holds only fixed-length commands
        choices = [n for n in (want - 1, want + 1, 0, 1, MAX_DATA, rng.randint(0, MAX_DATA))
                   if 0 <= n <= MAX_DATA and n != want]
        n = rng.choice(choices)
        return self.raw(node_id, ord(c.cmd), bytes(rng.randrange(256) for _ in range(n)))

    def unknown_command(self, rng: random.Random, node_id: int) -> bytes:
        """A well-formed packet whose letter this node does not know (layer 4: -7)."""
        cmd = rng.choice(self.unknown)
        n = rng.choice((0, 0, 1, 2, rng.randint(0, MAX_DATA)))
        return self.raw(node_id, cmd, bytes(rng.randrange(256) for _ in range(n)))

    @staticmethod
    def bad_cmd_len(rng: random.Random) -> int:
        """A CmdLen the receiver must refuse (0 or above max_rx_buff)."""
        return rng.choice((0, MAX_RX_BUFF + 1, 0xFF, rng.randint(MAX_RX_BUFF + 1, 0xFF)))
