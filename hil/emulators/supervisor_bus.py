"""The supervisor (dsODO) side of the motor-controller bus, emulated by the harness.

Two motor controllers share one UART wire (seed, Tables 1 and 2): every byte the supervisor
sends reaches both; both TX pins are tied onto one return wire, so the supervisor lets one
controller drive it at a time by raising that controller's INT1 ("TX enable"), and gives each
its ID at start-up through its chip select (CN5). This emulator does what dsODO does there:

* drives the chip selects and TX enables (on a target with the `pins` capability),
* assigns IDs: start-up ID '9' becomes '1' and '2' with `I` sent under chip select,
* polls `A` of every assigned controller every 10 ms, raising that controller's INT1,
* sends setpoints, gains and any other request, one transaction at a time,
* decodes the return wire with protocol's Decoder and matches replies to requests,
* flags bus contention whenever two TX drivers are driven at once.

It runs in the rig's 1 ms windows: begin_window() puts what the supervisor does in the window
into the step inputs, end_window() digests what the controllers did.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from hil import pins
from hil.targets.base import NS_PER_MS, PinLevel, StepInputs, StepOutputs, WireBytes
from hil.targets.observer import Observers
from protocol.catalog import default as default_catalog
from protocol.commands import decode_payload
from protocol.decoder import Decoder, ErrorEvent, PacketEvent
from protocol.directions import REPLY, REQUEST, SHORT
from protocol.nodes import mc as mc_payloads
from protocol.packet import Packet, byte_repr

_CAT = default_catalog()
STARTUP_ID = ord(_CAT.constants["startup_id"])
BROADCAST_ID = _CAT.broadcast_id
BAUD = int(_CAT.constants["baud"])

CHIP_SELECT_PIN = pins.CHIP_SELECT  # RB3/CN5 of the controller
TX_ENABLE_PIN = pins.TX_ENABLE  # RD0/INT1 of the controller
TX_PIN = pins.TX  # U1ATX: 1 driven, 0 three-state
# The supervisor writes LATB one bit at a time: the TX enable of one controller falls a few
# instruction cycles before the other's rises, never at the same instant.
ENABLE_GUARD_NS = 20_000
POLL_PERIOD_MS = 10
HISTORY_SIZE = 2000  # finished transactions kept (20 s of polls of two controllers)
REQUESTS_KEPT = 2000  # requests the harness submitted (not polls) kept for failure reports
REPLY_TIMEOUT_MS = 5
_A = ord("A")
_P = ord("P")


@dataclass(slots=True)
class PollRecord:
    """One `A` reply: when it was complete, and what it said."""

    t_ns: int
    speed: int
    current: int
    counts: int


@dataclass
class McLine:
    """The supervisor's wires to one controller, and what it has learnt about it."""

    index: int
    id: int = STARTUP_ID
    chip_select: int = 0
    tx_enable: int = 0
    tx_driven: int = 0  # the controller's TX pin as last observed
    assigned: bool = False
    counts_total: int = 0  # sum of every counts field read (A and P): the odometry
    polls: list[PollRecord] = field(default_factory=list)
    tx_dropped_bytes: int = 0  # bytes it sent while its TX pin was three-state

    @property
    def name(self) -> str:
        """How logs name it: mc1, mc2, ..."""
        return f"mc{self.index + 1}"


@dataclass
class Transaction:
    """One request on the bus and, if it has one, its reply."""

    packet: Packet
    mc: int | None  # the controller whose TX is enabled for the reply; None: nobody
    reply: bool
    timeout_ms: int = REPLY_TIMEOUT_MS
    poll: bool = False
    sent_ns: int | None = None  # start of the first byte
    end_ns: int | None = None  # end of the last byte
    reply_packet: Packet | None = None
    reply_ns: int | None = None
    error: str | None = None
    done: bool = False
    raw: bytes | None = None  # bytes sent instead of the packet (corrupt frames on purpose)
    seq: int = 0  # the engine's number for it (simulated benches)

    def payload(self):
        """The reply decoded with the catalogue (None without a reply)."""
        if self.reply_packet is None:
            return None
        return decode_payload("mc", self.reply_packet.cmd, self.reply_packet.data, REPLY)


@dataclass(slots=True)
class TrafficRecord:
    """One line of the bus log: a packet sent or received, or a receive error."""

    t_ns: int
    direction: str  # REQUEST supervisor -> controllers, REPLY the return wire, "!" a bus note
    text: str

    def format(self) -> str:
        """'  12.345 ms  tx  @1 W set_speed speed=300 mm/s' (tx: a request, rx: a reply)."""
        mark = SHORT.get(self.direction, self.direction)
        return f"{self.t_ns / 1e6:10.3f} ms  {mark:2}  {self.text}"


def describe_packet(pkt: Packet, direction: str) -> str:
    """A packet as a log line, its payload decoded with the catalogue where it fits."""
    head = f"@{byte_repr(pkt.id)} {byte_repr(pkt.cmd)}"
    try:
        payload = decode_payload("mc", pkt.cmd, pkt.data, direction)
        name = payload.COMMAND.name
        body = payload.describe()
        return f"{head} {name} {body}".rstrip()
    except Exception:  # noqa: BLE001 - an undecodable payload is shown raw, never fatal
        return f"{head} data={pkt.data.hex() or '-'}"


class RequestLog:
    """The requests the harness submitted (everything but the polls), oldest first: the last
    REQUESTS_KEPT of them, and how many there were in all. A transaction is the bus's own
    object, so a request's reply, times and error show here once the bus has them."""

    def __init__(self, size: int = REQUESTS_KEPT) -> None:
        self._kept: deque[Transaction] = deque(maxlen=size)
        self.total = 0

    def add(self, tr: Transaction) -> None:
        """A request was submitted."""
        self._kept.append(tr)
        self.total += 1

    def numbered(self, since: int = 0) -> list[tuple[int, Transaction]]:
        """The kept requests numbered from 0 (the first ever submitted), from number `since`
        on."""
        first = self.total - len(self._kept)
        return [(n, tr) for n, tr in enumerate(self._kept, first) if n >= since]

    def __len__(self) -> int:
        return len(self._kept)


class BusContention(RuntimeError):
    """Two controllers drove the return wire at once."""


class SupervisorBus:
    """The emulated supervisor on the shared UART1 wire of `count` motor controllers."""

    def __init__(
        self,
        count: int,
        *,
        pins: bool,
        pin_events: bool,
        baud: int = BAUD,
        log_size: int = 400,
        observers: Observers | None = None,
        bus_name: str = "uart1",
        reply_timeout_ms: int = REPLY_TIMEOUT_MS,
        rx_timeout_ms: int | None = None,
    ) -> None:
        self.lines = [McLine(i) for i in range(count)]
        self.has_pins = pins
        self.has_pin_events = pin_events
        self.baud = baud
        self.bus_name = bus_name
        self.observers = observers if observers is not None else Observers()
        self.decoder = Decoder(timeout_ticks=rx_timeout_ms)  # 1 ms ticks
        self.queue: deque[Transaction] = deque()
        self.current: Transaction | None = None
        self.history: deque[Transaction] = deque(maxlen=HISTORY_SIZE)
        self.requests = RequestLog()
        self.log: deque[TrafficRecord] = deque(maxlen=log_size)
        self.contentions: list[tuple[int, tuple[int, ...]]] = []
        self.rx_errors: list[ErrorEvent] = []
        self.unexpected: list[Packet] = []
        self.polling = False
        self.poll_period_ms = POLL_PERIOD_MS
        self.polls_skipped = 0
        self.reply_timeout_ms = reply_timeout_ms
        self._line_free_ns = 0
        self._wire_ns = 0  # time of the last byte fed to the decoder
        self._decoder_us = 0  # the decoder's clock (it must never go back)
        self._pending_pins: list[tuple[int, int, str, int]] = []
        self._next_poll_ms: int | None = None
        self._sending: list[Transaction] = []  # no-reply requests still on the line
        self._enable_free_ns = 0  # a TX enable may rise from here on (the last one fell)

    # ------------------------------------------------------------------ requests

    def byte_ns(self, n: int = 1) -> int:
        """Line time of n bytes (8N1: 10 bits each)."""
        return n * 10 * 1_000_000_000 // self.baud

    def submit(
        self,
        packet: Packet,
        *,
        mc: int | None = None,
        reply: bool = False,
        timeout_ms: int | None = None,
        front: bool = False,
    ) -> Transaction:
        """Queue a request; with reply=True, mc is the controller whose TX gets enabled."""
        if reply and mc is None:
            raise ValueError("a request with a reply needs the controller whose TX to enable")
        tr = Transaction(packet, mc, reply, timeout_ms or self.reply_timeout_ms)
        self.requests.add(tr)
        if front:
            self.queue.appendleft(tr)
        else:
            self.queue.append(tr)
        return tr

    def send_raw(self, data: bytes) -> Transaction:
        """Queue arbitrary bytes for the wire (a corrupt packet, noise); no reply expected."""
        tr = Transaction(Packet(0, 0), None, False, raw=bytes(data))
        self.requests.add(tr)
        self.queue.append(tr)
        return tr

    def set_pin(self, t_ns: int, mc: int, pin: str, level: int) -> None:
        """Drive a chip select or TX enable (applied in the next window)."""
        line = self.lines[mc]
        if pin == CHIP_SELECT_PIN:
            line.chip_select = level
        elif pin == TX_ENABLE_PIN:
            line.tx_enable = level
        else:
            raise ValueError(f"the supervisor drives {CHIP_SELECT_PIN} and {TX_ENABLE_PIN}")
        if self.has_pins:
            self._pending_pins.append((t_ns, mc, pin, level))
            self.observers.on_pin(t_ns, line.name, pin, level)

    @property
    def line_free_ns(self) -> int:
        """When the supervisor's last byte has left the line."""
        return self._line_free_ns

    @property
    def idle(self) -> bool:
        """True when nothing is queued or in flight."""
        return self.current is None and not self.queue and not self._sending

    # ------------------------------------------------------------------ the 1 ms window

    def begin_window(self, t0_ns: int, t1_ns: int, inputs: StepInputs) -> None:
        """Put what the supervisor does in [t0, t1) into the step's inputs."""
        self._flush_pins(t0_ns, inputs)
        if self.polling:
            ms = t0_ns // NS_PER_MS
            if self._next_poll_ms is None:
                self._next_poll_ms = -(-ms // self.poll_period_ms) * self.poll_period_ms
            if ms >= self._next_poll_ms:
                self._queue_polls()
                # Keep the 10 ms grid; after a stall (wall-clock target) restart it from now.
                grid = (ms // self.poll_period_ms + 1) * self.poll_period_ms
                self._next_poll_ms = grid
        else:
            self._next_poll_ms = None
        while self.current is None and self.queue:
            tr = self.queue.popleft()
            self._start(tr, t0_ns, inputs)
            if tr.reply:
                self.current = tr
            else:
                self._sending.append(tr)
        self._flush_pins(t0_ns, inputs)

    def _flush_pins(self, t0_ns: int, inputs: StepInputs) -> None:
        # A pin decided while digesting the last window takes effect in this one.
        for t, mc, pin, level in self._pending_pins:
            t = max(t, t0_ns)
            inputs.pins.append(PinLevel(t, mc, pin, level))
            if pin == TX_ENABLE_PIN and not level:
                self._enable_free_ns = max(self._enable_free_ns, t + ENABLE_GUARD_NS)
        self._pending_pins.clear()

    def end_window(self, t1_ns: int, outputs: StepOutputs) -> None:
        """Digest the controllers' TX bytes and pin changes of the window that ends at t1."""
        if outputs.tx or outputs.pins:
            self._return_wire(outputs)
        while self._sending:
            end = self._sending[0].end_ns  # set when the request went on the wire
            if end is None or end > t1_ns:
                break
            self._finish(self._sending.pop(0))
        self._decoder_us = max(t1_ns // 1000, self._decoder_us)
        ev = self.decoder.advance(self._decoder_us)
        if ev:
            self._events(ev)
        tr = self.current
        if tr is not None and not tr.done and tr.end_ns is not None:
            if t1_ns > tr.end_ns + tr.timeout_ms * NS_PER_MS:
                tr.error = f"no reply within {tr.timeout_ms} ms"
                self._note(t1_ns, f"{describe_packet(tr.packet, 'request')}: {tr.error}")
                self._complete(tr, t1_ns)

    # ------------------------------------------------------------------ internals

    def _queue_polls(self) -> None:
        pending = {tr.mc for tr in self.queue if tr.poll}
        if self.current is not None and self.current.poll:
            pending.add(self.current.mc)
        # Polls join the queue behind what is already waiting: a command is never starved by
        # the poll, and a poll still waiting from the last period is not doubled.
        for line in self.lines:
            if not line.assigned:
                continue
            if line.index in pending:
                self.polls_skipped += 1
                continue
            tr = Transaction(
                mc_payloads.ReadAll().packet(line.id), line.index, True, self.reply_timeout_ms
            )
            tr.poll = True
            self.queue.append(tr)

    def _start(self, tr: Transaction, t0_ns: int, inputs: StepInputs) -> None:
        t = max(t0_ns, self._line_free_ns)
        if self.has_pins and tr.reply and tr.mc is not None:
            for line in self.lines:
                if line.index != tr.mc and line.tx_enable:
                    self.set_pin(t, line.index, TX_ENABLE_PIN, 0)
            self._flush_pins(t0_ns, inputs)
            if not self.lines[tr.mc].tx_enable:
                t = max(t, self._enable_free_ns)
                self.set_pin(t, tr.mc, TX_ENABLE_PIN, 1)
        raw = tr.packet.encode() if tr.raw is None else tr.raw
        inputs.wire.append(WireBytes(t, raw))
        tr.sent_ns = t
        tr.end_ns = t + self.byte_ns(len(raw))
        self._line_free_ns = tr.end_ns
        text = describe_packet(tr.packet, REQUEST) if tr.raw is None else f"raw {raw.hex()}"
        self.log.append(TrafficRecord(t, REQUEST, text))
        if self.observers:
            self.observers.on_bytes(t, self.bus_name, REQUEST, raw)

    def _finish(self, tr: Transaction) -> None:
        tr.done = True
        self.history.append(tr)

    def _complete(self, tr: Transaction, t_ns: int) -> None:
        self._finish(tr)
        self.current = None
        if self.has_pins and tr.mc is not None and self.lines[tr.mc].tx_enable:
            self.set_pin(t_ns, tr.mc, TX_ENABLE_PIN, 0)

    def _return_wire(self, outputs: StepOutputs) -> None:
        """Merge the TX pins and bytes of every controller onto the one return wire."""
        if not self.has_pin_events:
            for t, _mc, data in outputs.tx:
                self._deliver(t, data)
            return
        for t, mc, data in outputs.tx:
            if mc < 0:
                # One wire already (a serial port): its chunks come in order, from nobody
                # known, and must not be re-sorted by their (arrival) times.
                self._deliver(t, data)
        # Time-ordered walk over pin changes and bytes, pins first at equal times.
        items: list[tuple[int, int, int, int]] = []
        for t, mc, pin, level in outputs.pins:
            if pin == TX_PIN:
                items.append((t, 0, mc, level))
        bt = self.byte_ns()
        for t, mc, data in outputs.tx:
            if mc >= 0:
                for k, b in enumerate(data):
                    items.append((t + k * bt, 1, mc, b))
        items.sort(key=lambda x: (x[0], x[1]))
        pending: list[tuple[int, int, int]] = []  # (t, mc, byte) not yet on the wire
        for t, kind, mc, value in items:
            line = self.lines[mc] if 0 <= mc < len(self.lines) else None
            if kind == 0:
                if line is not None:
                    line.tx_driven = int(value)
                driven = tuple(x.index for x in self.lines if x.tx_driven)
                if len(driven) > 1:
                    self.contentions.append((t, driven))
                    self._note(
                        t,
                        "bus contention: TX of "
                        + " and ".join(self.lines[i].name for i in driven)
                        + " driven at once",
                    )
                continue
            if line is not None and not line.tx_driven:
                line.tx_dropped_bytes += 1
                continue
            pending.append((t, mc, int(value)))
        # Bytes of two drivers that overlap in time collide: the wire carries their AND
        # (a low bit from either driver wins on an idle-high line).
        merged: list[list[int]] = []  # [t, mc (-2 after a collision), byte]
        for t, mc, b in pending:
            if merged and merged[-1][1] != mc and t - merged[-1][0] < bt:
                merged[-1][1] = -2
                merged[-1][2] &= b
                continue
            merged.append([t, mc, b])
        if merged and self.observers:
            # One chunk per window for recorders; the decoder still gets every byte's time.
            self.observers.on_bytes(merged[0][0] + bt, self.bus_name, REPLY,
                                    bytes(m[2] for m in merged))
        for t, _mc, b in merged:
            self._deliver(t + bt, bytes((b,)), observe=False)  # there once its stop bit is

    def _deliver(self, t_ns: int, data: bytes, observe: bool = True) -> None:
        if observe and self.observers:
            self.observers.on_bytes(t_ns, self.bus_name, REPLY, data)
        # The decoder's clock never goes back (a byte's time may precede the last window end).
        t_us = max(t_ns // 1000, self._decoder_us)
        self._decoder_us = t_us
        self._wire_ns = max(self._wire_ns, t_ns)
        ev = self.decoder.feed(data, t_us)
        if ev:
            self._events(ev, t_ns)

    def _events(self, events: list, t_ns: int | None = None) -> None:
        for ev in events:
            t = t_ns if t_ns is not None else (ev.t_us or 0) * 1000
            if isinstance(ev, PacketEvent):
                self._packet(Packet(ev.id, ev.cmd, ev.data), t)
            elif isinstance(ev, ErrorEvent):
                self.rx_errors.append(ev)
                self.log.append(TrafficRecord(t, REPLY, f"error {ev.code} ({ev.name})"))

    def _packet(self, pkt: Packet, t_ns: int) -> None:
        self.log.append(TrafficRecord(t_ns, REPLY, describe_packet(pkt, REPLY)))
        tr = self.current
        if tr is None or pkt.id != tr.packet.id or pkt.cmd != tr.packet.cmd:
            self.unexpected.append(pkt)
            return
        tr.reply_packet = pkt
        tr.reply_ns = t_ns
        line = self.lines[tr.mc] if tr.mc is not None else None
        if line is not None and pkt.cmd in (_A, _P):
            try:
                values = tr.payload().values()
            except Exception as e:  # noqa: BLE001 - a malformed reply is a finding, not a crash
                tr.error = f"malformed reply: {e}"
                values = None
            if values is not None:
                line.counts_total += values["counts"]
                if pkt.cmd == _A:
                    line.polls.append(
                        PollRecord(t_ns, values["speed"], values["current"], values["counts"])
                    )
        self._complete(tr, t_ns)

    def _note(self, t_ns: int, text: str) -> None:
        self.log.append(TrafficRecord(t_ns, "!", text))
        if self.observers:
            self.observers.on_note(t_ns, self.bus_name, text)

    # ------------------------------------------------------------------ reports

    def logged_at(self, tr: Transaction) -> int | None:
        """When the bus log has a sent request: here, at the start of its first byte."""
        return tr.sent_ns

    def traffic(self, last: int = 60) -> str:
        """The last bus log lines, decoded, one per line."""
        rows = list(self.log)[-last:]
        return "\n".join(r.format() for r in rows)
