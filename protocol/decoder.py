"""The streaming receiver of docs/protocol.md: layer 3 (framing) and, in node mode, layer 4.

Inputs are bytes, 1 ms ticks and line faults; outputs are PacketEvent and ErrorEvent.
`ReferenceDecoder` is the specification in code, one byte at a time. `Decoder` gives the same
events (tests prove it) but skips stray bytes with bytes.find and takes whole packets by slice.
"""

from __future__ import annotations

import json
from typing import Literal, NamedTuple

from .catalog import Catalog, default
from .packet import Packet, to_byte

# Receiver states (docs/protocol.md, "Layer 3: the state machine").
IDLE, ID, CMD, LEN, DATA, CHECKSUM = range(6)
STATE_NAMES = ("IDLE", "ID", "CMD", "LEN", "DATA", "CHECKSUM")

# The line faults layers 1-2 report in order with the bytes.
FAULTS = ("framing", "overrun", "rx_queue_overflow")

# json.dumps of every one-character Latin-1 string, so to_json need not call json per event.
_JSON_CHAR = tuple(json.dumps(chr(b)) for b in range(256))


class PacketEvent(NamedTuple):
    """A verified packet (in node mode: one that passed layer 4); offset is its '@'."""

    offset: int
    id: int
    cmd: int
    data: bytes
    t_us: int | None = None

    @property
    def event(self) -> Literal["packet"]:
        """The kind of event, as `decode --json` names it."""
        return "packet"

    def packet(self) -> Packet:
        """The event's packet."""
        return Packet(self.id, self.cmd, self.data)

    def to_json(self) -> str:
        """The `decode --json` line of this event."""
        t = "" if self.t_us is None else f', "t_us": {self.t_us}'
        return (
            f'{{"event": "packet", "offset": {self.offset}{t}, "id": {_JSON_CHAR[self.id]}, '
            f'"cmd": {_JSON_CHAR[self.cmd]}, "data": "{self.data.hex()}"}}'
        )


class ErrorEvent(NamedTuple):
    """A status code raised by the receiver; offset as the table in docs/protocol.md says."""

    offset: int
    code: int
    name: str
    t_us: int | None = None

    @property
    def event(self) -> Literal["error"]:
        """The kind of event, as `decode --json` names it."""
        return "error"

    def to_json(self) -> str:
        """The `decode --json` line of this event."""
        t = "" if self.t_us is None else f', "t_us": {self.t_us}'
        return (
            f'{{"event": "error", "offset": {self.offset}{t}, "code": {self.code}, '
            f'"name": {json.dumps(self.name)}}}'
        )


Event = PacketEvent | ErrorEvent


def event_from_json(line: str) -> Event:
    """Parse one `decode --json` line back into an event (for comparing with other decoders)."""
    d = json.loads(line)
    t = d.get("t_us")
    if d["event"] == "packet":
        return PacketEvent(d["offset"], ord(d["id"]), ord(d["cmd"]), bytes.fromhex(d["data"]), t)
    if d["event"] == "error":
        return ErrorEvent(d["offset"], d["code"], d["name"], t)
    raise ValueError(f"unknown event {d['event']!r}")


class ReferenceDecoder:
    """The receive state machine, one byte at a time: the readable specification.

    Sniffer (node=None): every well-framed packet is a PacketEvent, whatever its ID.
    Node (node="mc", node_id="1"): packets for node_id or broadcast go through layer 4
    (unknown command -7, wrong request length -9, more request data than the node keeps -8:
    its rx_data_size); packets for other IDs give no event.

    Time: pass t_us to feed()/fault() (or call advance()) and the 1 ms ticks due by then are
    applied first, as in the `--timed` input; without t_us no tick ever happens unless tick()
    is called.
    """

    def __init__(
        self,
        node: str | None = None,
        node_id: int | str | None = None,
        catalog: Catalog | None = None,
        timeout_ticks: int | None = None,
    ):
        cat = catalog if catalog is not None else default()
        self._header = cat.header
        self._max_rx_buff = cat.max_rx_buff
        # The firmware's receive timeout; a listener whose clock is the host's (bytes stamped
        # when read) may need a longer one: the host delays reads, the wire did not.
        self._timeout_ticks = cat.rx_timeout_ticks if timeout_ticks is None else timeout_ticks
        if self._timeout_ticks < 1:
            raise ValueError(f"timeout_ticks = {self._timeout_ticks}: at least 1")
        self._tick_us = cat.tick_us
        self._broadcast = cat.broadcast_id
        self._names = {s.code: s.name for s in cat.statuses}
        self._codes = {s.name: s.code for s in cat.statuses}
        if (node is None) != (node_id is None):
            raise ValueError("node mode needs both node and node_id (or neither, to sniff)")
        self.node = node
        self.node_id = None if node_id is None else to_byte(node_id, "node_id")
        self._request_len: dict[int, int | None] = {}
        self._keep = cat.max_rx_buff - 1  # request data the node's receiver keeps
        if node is not None:
            if node not in cat.nodes:
                raise ValueError(f"unknown node {node!r}; nodes are {', '.join(cat.nodes)}")
            self._request_len = {ord(c.cmd): c.request_length for c in cat.nodes[node].commands}
            self._keep = cat.nodes[node].rx_data_size
        self._state = IDLE
        self._start = 0  # offset of the open packet's '@'
        self._id = 0
        self._cmd = 0
        self._len = 0  # CmdLen
        self._data = bytearray()
        self._sum = 0
        self._ticks = 0
        self._pos = 0  # offset of the next byte the line delivers
        self._next_tick_us = self._tick_us
        self._now_us: int | None = None

    # ------------------------------------------------------------------ state, for callers

    @property
    def position(self) -> int:
        """Bytes delivered so far: the offset the next byte will have."""
        return self._pos

    @property
    def is_open(self) -> bool:
        """True while a packet is being received (state other than IDLE)."""
        return self._state != IDLE

    @property
    def open_since(self) -> int | None:
        """Offset of the open packet's '@', or None in IDLE."""
        return None if self._state == IDLE else self._start

    @property
    def state(self) -> str:
        """The receiver state's name (IDLE, ID, CMD, LEN, DATA, CHECKSUM)."""
        return STATE_NAMES[self._state]

    # ------------------------------------------------------------------ inputs

    def feed(self, data: bytes | bytearray | memoryview, t_us: int | None = None) -> list[Event]:
        """Bytes arriving (at t_us, if given); returns the events they decide."""
        out = self.advance(t_us) if t_us is not None else []
        for b in bytes(data):
            self._byte(b, t_us, out)
        return out

    def tick(self, t_us: int | None = None) -> list[Event]:
        """One 1 ms tick now (t_us only labels the events)."""
        out: list[Event] = []
        self._tick(t_us, out)
        return out

    def advance(self, t_us: int) -> list[Event]:
        """Apply every tick at a multiple of tick_us in (0, t_us] not applied yet."""
        if self._now_us is not None and t_us < self._now_us:
            raise ValueError(f"time went back from {self._now_us} to {t_us} us")
        self._now_us = t_us
        out: list[Event] = []
        while self._next_tick_us <= t_us:
            if self._state == IDLE:
                # Ticks do nothing in IDLE, so skip them all (a long gap costs no loop).
                self._next_tick_us = (t_us // self._tick_us + 1) * self._tick_us
                break
            self._tick(self._next_tick_us, out)
            self._next_tick_us += self._tick_us
        return out

    def fault(self, name: str, t_us: int | None = None, byte: int | None = None) -> list[Event]:
        """A line fault: framing (one byte received with a framing error; it takes one offset,
        `byte` is its value if known), overrun or rx_queue_overflow."""
        if name not in FAULTS:
            raise ValueError(f"unknown fault {name!r}; faults are {', '.join(FAULTS)}")
        if byte is not None:
            if name != "framing":
                raise ValueError(f"only a framing error comes with a byte, not {name}")
            to_byte(byte, "byte")
        out = self.advance(t_us) if t_us is not None else []
        offset = self._pos
        if name == "framing":
            self._pos += 1  # the dropped byte was delivered by the line, so it counts
        self._state = IDLE
        out.append(ErrorEvent(offset, self._codes[name], name, t_us))
        return out

    # ------------------------------------------------------------------ the machine

    def _error(self, out: list[Event], offset: int, name: str, t_us: int | None) -> None:
        self._state = IDLE
        out.append(ErrorEvent(offset, self._codes[name], name, t_us))

    def _byte(self, b: int, t_us: int | None, out: list[Event]) -> None:
        pos = self._pos
        self._pos = pos + 1
        state = self._state
        if state == IDLE:
            if b == self._header:
                self._state = ID
                self._start = pos
                self._sum = b
                self._ticks = 0
            else:
                self._error(out, pos, "out_of_sequence", t_us)
            return
        self._ticks = 0
        if state == CHECKSUM:
            if b == self._sum:
                self._state = IDLE
                self._deliver(out, self._start, self._id, self._cmd, bytes(self._data), t_us)
            else:
                self._error(out, pos, "checksum", t_us)
            return
        self._sum = (self._sum + b) & 0xFF
        if state == ID:
            self._id = b
            self._state = CMD
        elif state == CMD:
            self._cmd = b
            self._state = LEN
        elif state == LEN:
            if b == 0 or b > self._max_rx_buff:
                self._error(out, pos, "buffer_overflow", t_us)
                return
            self._len = b
            self._data = bytearray()
            self._state = DATA if b > 1 else CHECKSUM
        else:  # DATA
            self._data.append(b)
            if len(self._data) == self._len - 1:
                self._state = CHECKSUM

    def _tick(self, t_us: int | None, out: list[Event]) -> None:
        if self._state == IDLE:
            return
        self._ticks += 1
        if self._ticks >= self._timeout_ticks:
            self._error(out, self._start, "timeout", t_us)

    def _deliver(
        self, out: list[Event], start: int, pid: int, cmd: int, data: bytes, t_us: int | None
    ) -> None:
        """A verified packet: the sniffer passes it on; a node applies layer 4."""
        if self.node_id is None:
            out.append(PacketEvent(start, pid, cmd, data, t_us))
            return
        if pid != self.node_id and pid != self._broadcast:
            return  # framed and verified, then dropped: not for this node
        if cmd not in self._request_len:
            out.append(ErrorEvent(start, self._codes["unknown_command"], "unknown_command", t_us))
            return
        want = self._request_len[cmd]
        if want is not None and want != len(data):
            out.append(ErrorEvent(start, self._codes["parse_incomplete"], "parse_incomplete", t_us))
            return
        if len(data) > self._keep:  # a command of any length, longer than the node keeps
            out.append(ErrorEvent(start, self._codes["buffer_overflow"], "buffer_overflow", t_us))
            return
        out.append(PacketEvent(start, pid, cmd, data, t_us))


class Decoder(ReferenceDecoder):
    """The same receiver, fast: whole packets inside one feed() are taken by slice, runs of
    stray bytes are found with bytes.find; a packet split across feeds goes byte by byte."""

    def feed(self, data: bytes | bytearray | memoryview, t_us: int | None = None) -> list[Event]:
        """Bytes arriving (at t_us, if given); returns the events they decide."""
        out = self.advance(t_us) if t_us is not None else []
        if type(data) is not bytes:
            data = bytes(data)
        n = len(data)
        i = 0
        step = self._byte
        while i < n and self._state != IDLE:  # finish a packet left open by the last feed
            step(data[i], t_us, out)
            i += 1
        if i < n:
            self._scan(data, i, t_us, out)
        return out

    def _scan(self, data: bytes, i: int, t_us: int | None, out: list[Event]) -> None:
        """Decode data[i:], the machine being IDLE at data[i]."""
        n = len(data)
        base = self._pos - i  # offset of data[0]
        header = self._header
        max_len = self._max_rx_buff
        find = data.find
        append = out.append
        sniffer = self.node_id is None
        deliver = self._deliver
        oos = self._codes["out_of_sequence"]
        bad_len = self._codes["buffer_overflow"]
        bad_sum = self._codes["checksum"]
        head = bytes((header,))
        packet_event, error_event, sum_ = PacketEvent, ErrorEvent, sum  # locals: hot loop
        # tuple.__new__ skips the NamedTuple's Python-level __new__: half the cost per event.
        new = tuple.__new__
        while i < n:
            if data[i] != header:
                j = find(head, i)
                if j < 0:
                    j = n
                out.extend(
                    [
                        new(error_event, (base + k, oos, "out_of_sequence", t_us))
                        for k in range(i, j)
                    ]
                )
                i = j
                continue
            if i + 3 >= n:
                break
            ln = data[i + 3]
            if ln == 0 or ln > max_len:
                append(error_event(base + i + 3, bad_len, "buffer_overflow", t_us))
                i += 4
                continue
            ck = i + 3 + ln
            if ck >= n:
                break
            if sum_(data[i:ck]) & 0xFF == data[ck]:
                if sniffer:
                    append(
                        new(
                            packet_event,
                            (base + i, data[i + 1], data[i + 2], data[i + 4 : ck], t_us),
                        )
                    )
                else:
                    deliver(out, base + i, data[i + 1], data[i + 2], data[i + 4 : ck], t_us)
            else:
                append(error_event(base + ck, bad_sum, "checksum", t_us))
            i = ck + 1
        self._pos = base + i
        step = self._byte
        while i < n:  # a packet that the next feed completes
            step(data[i], t_us, out)
            i += 1
