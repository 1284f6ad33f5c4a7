"""The supervisor bus of a simulated bench, seen from the harness.

On the simulator the supervisor's side of the bus runs inside the engine (firmware/engine/
host.c): it sends what the harness submits, polls `A` every 10 ms, raises the TX enable of
the controller that must answer, frames the replies and decides timeouts, all in virtual
time without Python. This class gives the rig and the tests the same view of it as
hil/emulators/supervisor_bus.py gives of a real board's bus: lines, transactions, polls, the
decoded traffic log, receive errors, contention. It is rebuilt from the engine's records
after each run; the traffic log is decoded only when someone reads it.
"""

from __future__ import annotations

import struct
from collections import deque

from hil.emulators.supervisor_bus import (
    BAUD,
    CHIP_SELECT_PIN,
    HISTORY_SIZE,
    POLL_PERIOD_MS,
    REPLY_TIMEOUT_MS,
    TX_ENABLE_PIN,
    McLine,
    PollRecord,
    RequestLog,
    TrafficRecord,
    Transaction,
    describe_packet,
)
from hil.engine import link
from hil.engine.link import BusByte, Outputs
from hil.targets.observer import Observers
from protocol.commands import reply_class
from protocol.decoder import Decoder, ErrorEvent, PacketEvent
from protocol.directions import REPLY, REQUEST
from protocol.packet import Packet

_A, _P = ord("A"), ord("P")
RAW_LIMIT = 200_000  # bytes of traffic kept undecoded before they are decoded anyway


def _fixed_struct(node: str, cmd: str) -> tuple[struct.Struct, tuple[str, ...]]:
    """A struct for a reply whose fields are all fixed-size integers (from the catalogue)."""
    cls = reply_class(node, cmd)
    fmt = ">"
    names = []
    codes = {"int8": "b", "uint8": "B", "int16": "h", "uint16": "H", "int32": "i",
             "uint32": "I"}
    for f in cls.FIELDS:
        code = codes.get(f.type)
        if code is None:
            raise ValueError(f"{cls.where()}: field {f.name} is not a plain integer")
        fmt += code
        names.append(f.name)
    return struct.Struct(fmt), tuple(names)


_READ_ALL, _READ_ALL_FIELDS = _fixed_struct("mc", "A")
_READ_COUNTS, _ = _fixed_struct("mc", "P")


class EngineBus:
    """The engine's supervisor emulator on bus 0 of a bench, as the rig sees it."""

    has_pins = True
    has_pin_events = True

    def __init__(self, target, count: int, *, observers: Observers | None = None,
                 bus_name: str = "uart1", reply_timeout_ms: int = REPLY_TIMEOUT_MS) -> None:
        self.target = target
        self.lines = [McLine(i) for i in range(count)]
        self.baud = BAUD
        self.bus_name = bus_name
        self.observers = observers if observers is not None else Observers()
        self.reply_timeout_ms = reply_timeout_ms
        self.poll_period_ms = POLL_PERIOD_MS
        self.history: deque[Transaction] = deque(maxlen=HISTORY_SIZE)
        self.requests = RequestLog()
        self.contentions: list[tuple[int, tuple[int, ...]]] = []
        self._seq = 0
        self._open: dict[int, Transaction] = {}
        self._polling = False
        self._line_free_ns = 0
        self._raw: list[bytes] = []
        self._raw_len = 0
        self._log: deque[TrafficRecord] = deque(maxlen=400)
        self._notes: list[TrafficRecord] = []
        self._run_notes: list[tuple[int, str]] = []
        self._rx_errors: list[ErrorEvent] = []
        self._unexpected: list[Packet] = []
        self._replies: set[tuple[int, int, int]] = set()  # (done ns, id, cmd) of matched ones
        self._tx_dec = Decoder()
        self._rx_dec = Decoder()
        self._dec_us = 0
        self.polls_skipped = 0

    # ------------------------------------------------------------------ requests

    def byte_ns(self, n: int = 1) -> int:
        """Line time of n bytes (8N1: 10 bits each)."""
        return n * 10 * 1_000_000_000 // self.baud

    def submit(self, packet: Packet, *, mc: int | None = None, reply: bool = False,
               timeout_ms: int | None = None, front: bool = False) -> Transaction:
        """Queue a request; with reply=True, mc is the controller whose TX gets enabled."""
        if reply and mc is None:
            raise ValueError("a request with a reply needs the controller whose TX to enable")
        tr = Transaction(packet, mc, reply, timeout_ms or self.reply_timeout_ms)
        self._submit(tr, packet.encode(), front)
        return tr

    def send_raw(self, data: bytes) -> Transaction:
        """Queue arbitrary bytes for the wire (a corrupt packet, noise); no reply expected."""
        tr = Transaction(Packet(0, 0), None, False, raw=bytes(data))
        self._submit(tr, bytes(data), False)
        return tr

    def _submit(self, tr: Transaction, data: bytes, front: bool) -> None:
        self.requests.add(tr)
        self._seq += 1
        self._open[self._seq] = tr
        tr.seq = self._seq
        self.target.queue(link.submit(self._seq, data, mc=tr.mc, reply=tr.reply, front=front,
                                      req_id=tr.packet.id, req_cmd=tr.packet.cmd,
                                      timeout_ms=tr.timeout_ms))

    def set_pin(self, t_ns: int, mc: int, pin: str, level: int) -> None:
        """Drive a chip select or TX enable of a controller from t_ns."""
        line = self.lines[mc]
        if pin == CHIP_SELECT_PIN:
            which = link.PIN_CS
            line.chip_select = level
        elif pin == TX_ENABLE_PIN:
            which = link.PIN_TXEN
            line.tx_enable = level
        else:
            raise ValueError(f"the supervisor drives {CHIP_SELECT_PIN} and {TX_ENABLE_PIN}")
        self.target.queue(link.host_pin(max(t_ns, self.target.now_ns), mc, which, level))

    @property
    def polling(self) -> bool:
        """The `A` poll of every assigned controller every 10 ms."""
        return self._polling

    @polling.setter
    def polling(self, on: bool) -> None:
        self._polling = bool(on)
        ids = [line.id if line.assigned else 0 for line in self.lines]
        self.target.queue(link.poll(self._polling, self.poll_period_ms, ids))

    @property
    def line_free_ns(self) -> int:
        """When the last byte the supervisor sent (as far as the harness knows) has left."""
        return self._line_free_ns

    def seq_of(self, tr: Transaction) -> int:
        """The number the engine knows a submitted transaction by."""
        return tr.seq

    @property
    def idle(self) -> bool:
        """True when nothing the harness submitted is queued or in flight."""
        return not self._open

    # ------------------------------------------------------------------ after a run

    def digest(self, out: Outputs) -> None:
        """Take in one run's records: finished transactions, pins, contention, traffic."""
        for txn in out.txns:
            self._done(txn)
        for t, _b, slaves in out.contentions:
            self.contentions.append((t, slaves))
            self._note(t, "bus contention: TX of " + " and ".join(self.lines[i].name
                                                                 for i in slaves)
                       + " driven at once")
        if out.count(link.UART):
            raw = out.raw(link.UART)
            self._raw.append(raw)
            self._raw_len += len(raw)
            if self._raw_len > RAW_LIMIT * link.UART_REC.size:
                self._decode_traffic()

    def on_host_pin(self, rec: link.HostPin) -> None:
        """A pin the emulator drove (its own TX-enable arbitration included)."""
        line = self.lines[rec.line]
        if rec.which == link.PIN_CS:
            line.chip_select = rec.level
        else:
            line.tx_enable = rec.level

    def on_tx_pin(self, mc: int, level: int) -> None:
        """A controller's TX pin became driven (1) or three-state (0)."""
        self.lines[mc].tx_driven = level

    def _done(self, t: link.TxnDone) -> None:
        tr: Transaction | None
        if t.poll:
            tr = Transaction(Packet.trusted(t.req_id, t.req_cmd), t.mc, True,
                             self.reply_timeout_ms)
            tr.poll = True
        else:
            tr = self._open.pop(t.seq, None)
            if tr is None:
                return
        tr.sent_ns, tr.end_ns = t.sent_ns, t.end_ns
        self._line_free_ns = max(self._line_free_ns, t.end_ns)
        tr.done = True
        if t.status == link.TXN_TIMEOUT:
            tr.error = f"no reply within {tr.timeout_ms} ms"
            self._note(t.done_ns, f"{describe_packet(tr.packet, REQUEST)}: {tr.error}")
        elif t.status == link.TXN_OK and t.reply_id is not None and t.reply_cmd is not None:
            tr.reply_packet = Packet.trusted(t.reply_id, t.reply_cmd, t.reply_data)
            tr.reply_ns = t.done_ns
            self._replies.add((t.done_ns, t.reply_id, t.reply_cmd))
            self._reply_values(tr, t)
        self.history.append(tr)

    def _reply_values(self, tr: Transaction, t: link.TxnDone) -> None:
        if tr.mc is None:  # a broadcast has no reply to count
            return
        line = self.lines[tr.mc]
        data = t.reply_data
        try:
            if t.reply_cmd == _A:
                speed, current, counts = _READ_ALL.unpack(data)
                line.counts_total += counts
                line.polls.append(PollRecord(t.done_ns, speed, current, counts))
            elif t.reply_cmd == _P:
                line.counts_total += _READ_COUNTS.unpack(data)[0]
        except struct.error as e:
            tr.error = f"malformed reply: {e}"

    def _note(self, t_ns: int, text: str) -> None:
        self._notes.append(TrafficRecord(t_ns, "!", text))
        self._run_notes.append((t_ns, text))

    def observed(self, out: Outputs) -> list[tuple[int, str, object]]:
        """What the observers get of one run, (t, kind, payload): "note" texts, and bus bytes
        in chunks (REQUEST at the start of the first byte, REPLY when the first byte of the
        chunk is complete)."""
        events: list[tuple[int, str, object]] = [(t, "note", text) for t, text in
                                                 self._run_notes]
        self._run_notes.clear()
        chunk: list[int] = []
        t0 = 0
        direction = ""
        for b in sorted(r for r in out.bytes if r.bus == 0):
            d = REQUEST if b.sender == link.SENDER_HOST else REPLY
            if chunk and d != direction:
                events.append((t0, direction, bytes(chunk)))
                chunk = []
            if not chunk:
                t0 = b.start_ns if d == REQUEST else b.done_ns
                direction = d
            chunk.append(b.byte)
        if chunk:
            events.append((t0, direction, bytes(chunk)))
        return events

    # ------------------------------------------------------------------ the decoded log

    def _decode_traffic(self) -> None:
        data = b"".join(self._raw)
        self._raw.clear()
        self._raw_len = 0
        recs = sorted((BusByte._make(r) for r in link.UART_REC.iter_unpack(data)),
                      key=lambda b: (b.done_ns, b.sender))
        for b in recs:
            if b.bus != 0:
                continue
            t_us = max(b.done_ns // 1000, self._dec_us)
            self._dec_us = t_us
            tx = b.sender == link.SENDER_HOST
            dec = self._tx_dec if tx else self._rx_dec
            for ev in dec.feed(bytes((b.byte,)), t_us):
                self._event(ev, b.done_ns, tx)
        for dec, tx in ((self._tx_dec, True), (self._rx_dec, False)):
            for ev in dec.advance(self._dec_us):
                self._event(ev, (ev.t_us or 0) * 1000, tx)
        for rec in self._notes:
            self._log.append(rec)
        self._notes.clear()

    def _event(self, ev, t_ns: int, tx: bool) -> None:
        if isinstance(ev, PacketEvent):
            pkt = Packet(ev.id, ev.cmd, ev.data)
            if tx:
                self._log.append(TrafficRecord(t_ns, REQUEST, describe_packet(pkt, REQUEST)))
                return
            self._log.append(TrafficRecord(t_ns, REPLY, describe_packet(pkt, REPLY)))
            key = (t_ns, ev.id, ev.cmd)
            if key in self._replies:
                self._replies.discard(key)
            else:
                self._unexpected.append(pkt)
        elif isinstance(ev, ErrorEvent) and not tx:
            self._rx_errors.append(ev)
            self._log.append(TrafficRecord(t_ns, REPLY, f"error {ev.code} ({ev.name})"))

    @property
    def log(self) -> deque[TrafficRecord]:
        """The decoded bus log (requests, replies, receive errors, notes)."""
        self._decode_traffic()
        return self._log

    @property
    def rx_errors(self) -> list[ErrorEvent]:
        """Receive errors on the return wire, as the supervisor's decoder saw them."""
        self._decode_traffic()
        return self._rx_errors

    @property
    def unexpected(self) -> list[Packet]:
        """Packets on the return wire that answered nothing asked."""
        self._decode_traffic()
        return self._unexpected

    def logged_at(self, tr: Transaction) -> int | None:
        """When the bus log has a sent request: here, when its last byte is complete (the log
        is decoded from the engine's byte records)."""
        return tr.end_ns

    def traffic(self, last: int = 60) -> str:
        """The last bus log lines, decoded, one per line."""
        rows = sorted(self.log, key=lambda r: r.t_ns)[-last:]
        return "\n".join(r.format() for r in rows)
