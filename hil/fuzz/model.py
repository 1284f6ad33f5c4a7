"""What the motor controller must do with a case: the oracle's expectations.

The model runs a case's actions the way the board and the dsPID firmware handle them, from
the wire up: the UART's 4-deep FIFO and OERR while U1RX is held off, the layer-2 queue while
the main loop is starved, the receive state machine and layer 4 (protocol.ReferenceDecoder,
the specification in code), the latched status and `e`, the heartbeat watchdog and the
overload guard (docs/dspid.md). Its outputs are

* the replies the firmware must send, in order, with the time each must be on the wire by;
* the status every `e` must return;
* the LED2 and H-bridge levels that are certain, as transitions with a time window each
  (a level is checked only between the windows, so tick phases never make a false alarm).

Where an outcome would depend on something the model cannot know (the phase of the
firmware's 1 ms tick against a gap of 4-5 ms, say), the model raises `Ambiguous` instead of
guessing; the generators then choose other timing. The model is incremental: cases are
applied one after the other, in time order, and its state carries over like the firmware's.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass, field
from typing import NamedTuple

from hil.fuzz.case import (
    BREAK,
    FRAMING,
    INJECT,
    Action,
    CurrentSense,
    HeartbeatGap,
    HoldRx,
    Send,
    StallMain,
)
from hil.fuzz.line import LineTiming
from hil.targets.base import PINS, VIRTUAL_TIME
from protocol import PacketEvent, ReferenceDecoder, decode_payload
from protocol.catalog import default
from protocol.constants import MC_CURRENT_LIMIT_MA, MC_CURRENT_LIMIT_MS

MS = 1_000_000
US = 1_000

_CAT = default()
_C = _CAT.constants
TICK_NS = int(_C["tick_us"]) * US
TIMEOUT_TICKS = int(_C["rx_timeout_ticks"])
HEARTBEAT_PERIOD_NS = int(_C["heartbeat_period_us"]) * US
HEARTBEAT_LOST_MS = int(_C["heartbeat_lost_ms"])
# dsPID's layer-2 queue, the catalogue's size for the mc; one slot stays free (proto_queue.c)
QUEUE_ENTRIES = _CAT.nodes["mc"].rx_queue_size - 1
UART_FIFO = 4  # dsPIC30F UART receive FIFO depth
CODE = {s.name: s.code for s in _CAT.statuses}

# The dsPID board and firmware (docs/dspid.md): AN1 carries 1.000 V per A of motor current;
# the overload guard's limits and the reply buffer's size are the catalogue's constants,
# which the firmware's generated header (firmware/common/proto_catalog.h) holds too.
SENSE_V_PER_A = 1.0
OVERLOAD_LIMIT_MA = MC_CURRENT_LIMIT_MA
OVERLOAD_LIMIT_MS = MC_CURRENT_LIMIT_MS
# The reply buffer (uart1.c): a reply that does not fit whole is dropped (and counted in
# tx_dropped). One slot stays free; the UART itself holds 4 bytes in its FIFO + 1 shifting.
TX_BUFFER_ROOM = int(_C["mc_tx_buffer_size"]) - 1
UART_TX_HELD = 5
# The ADC's interrupt comes every 16 samples of 1376 Tcy (747 us): a new current is seen
# within two such periods.
ADC_LAG_NS = 1_500 * US

# Slack on every time window: the firmware's TMR1 period is 29491 Tcy (1 ms - 6.8 ppm), and
# its code takes time (as on a board, and in the vmcu's timed mode, docs/vmcu.md "Time"):
# from a request's last stop bit to its reply and LED2 about 15 us, more when a heartbeat's
# control pass, the ADC or the timebase interrupt come first.
SLACK_NS = 100 * US
# A main loop catching up after a stall handles one queued entry at most this late after the
# previous one (a packet's handler and its reply included; about 2.6 us on average in the
# vmcu's timed mode, 127 entries in 330 us).
CATCHUP_NS_PER_ENTRY = 6 * US
# dsPID's watchdog (firmware/dspid/config_bits.c: 2 ms x FWPSA 8 x FWPSB 2): a main loop
# stalled this long resets the chip, which no fault here means to do; tests/test_fuzz_model.py
# checks it against config_bits.c.
WATCHDOG_NS = 32 * MS
# A gap this close to a threshold of the 1 ms tick (timeout, heartbeat loss) is ambiguous.
PHASE_MARGIN_NS = 150 * US
# A stop bit this close to the edge of an interrupt hold-off is ambiguous (the sim is cycle
# exact; this covers the ns -> cycle rounding of both times).
HOLD_EDGE_NS = 2 * US

MC = _CAT.nodes["mc"].by_cmd()
READ_STATUS = ord("e")
SET_SPEED = ord("W")
SET_ID = ord("I")
ASSIGNABLE_IDS = frozenset(str(_C["assignable_ids"]).encode())
# Reply fields that are zero whatever the case does: the wheel never turns in a campaign.
AT_REST_FIELDS = {"counts": 0, "speed": 0}


class LayerInput(NamedTuple):
    """What reaches the firmware's layers 1-2 at t, in the model's time line.

    order 0: an entry of the layer-2 queue, kind 0 a byte (value), 1 a framing or break
    fault on a byte, 2 an overrun, 3 a queue overflow; order 1: "stall" (value: its end);
    order 2: "hb_lost", "hb_back", "overload" (value: the end of its latch window); order 3:
    "current" (value: volts on AN1). Items at one instant go in `order`."""

    t: int
    order: int
    kind: int | str
    value: int | float
    role: str = ""

    def entry(self) -> tuple[int, int]:
        """An order-0 item's (kind, value): a queue entry's kind and its byte."""
        if not (isinstance(self.kind, int) and isinstance(self.value, int)):
            raise TypeError(f"not a layer-2 queue entry: {self}")
        return self.kind, self.value

    def end_ns(self) -> int:
        """An order-1 or order-2 item's value: the end of its stall or latch window, ns."""
        if not isinstance(self.value, int):
            raise TypeError(f"no end time: {self}")
        return self.value


# A board on a wall-clock link (a serial port: a USB adapter, the real-time simulator's pty):
# how far the link may move a pause between two writes, either way, on its way to the
# firmware's UART. The harness times its writes from the host's clock (late by its scheduling,
# never early: hil/fuzz/drivers.py SerialDriver), a USB adapter sends in 1 ms frames, and the
# real-time simulator takes the pty's bytes at the start of its 1 ms slices, which can lag the
# wall clock on a loaded host (docs/fuzzing.md "A real board").
LINK_JITTER_NS = 4 * MS


@dataclass(frozen=True, slots=True)
class Conditions:
    """What the model may assume about the link and the board around the firmware.

    `link_jitter_ns`: how far a pause between two writes may move (0: inputs are placed to
    the nanosecond, virtual time). `set_id_honoured`: the chip select is asserted, so an `I`
    takes effect (the harness cannot lower it on a board: its CN5 is tied high). `at_rest`:
    the wheel never turns (no plant on the simulator's bench), so counts and speed read 0."""

    link_jitter_ns: int = 0
    set_id_honoured: bool = False
    at_rest: bool = True

    @classmethod
    def for_capabilities(cls, capabilities: frozenset[str]) -> Conditions:
        """The simulator's bench in virtual time, or a board on a wall-clock link."""
        if VIRTUAL_TIME in capabilities:
            return cls()
        return cls(LINK_JITTER_NS, PINS not in capabilities, False)


class StatusRead(NamedTuple):
    """The status read `e` completed at t_ns must return `status`."""

    t_ns: int
    status: int


class Ambiguous(ValueError):
    """The case's outcome depends on timing the model cannot pin down."""


class Unfollowable(Ambiguous):
    """The case would change the board in a way the campaign cannot follow on this target (an
    `I` honoured under an asserted chip select gives the board another ID): drawn again."""


@dataclass(slots=True)
class Latch:
    """A status code latched somewhere in [t_min, t_max]."""

    code: int
    t_min: int
    t_max: int
    seq: int


@dataclass(slots=True)
class Transition:
    """A pin (LED2, H-bridge) goes to `level` somewhere in [t_min, t_max]."""

    t_min: int
    t_max: int
    level: int


@dataclass(slots=True)
class ExpectedReply:
    """A reply the firmware must send: to the request completed at req_ns, on the wire by
    tx_end_ns. length None = any; data None = not checked beyond the length."""

    req_ns: int
    tx_end_ns: int
    cmd: int
    length: int | None
    data: bytes | None
    role: str
    fields: dict[str, int] = field(default_factory=dict)


@dataclass(slots=True)
class CaseExpectation:
    """The model's verdict on one case."""

    start_ns: int
    end_ns: int = 0
    quiet_ns: int = 0
    replies: list[ExpectedReply] = field(default_factory=list)
    latches: list[Latch] = field(default_factory=list)
    reads: list[StatusRead] = field(default_factory=list)


class FirmwareModel:
    """The dsPID's observable behaviour for a sequence of cases (see the module doc)."""

    def __init__(
        self,
        node_id: int,
        line: LineTiming | None = None,
        version: bytes | None = None,
        heartbeat_phase_ns: int = 0,
        conditions: Conditions | None = None,
    ) -> None:
        self.node_id = node_id
        self.cond = conditions or Conditions()
        self.line = line or LineTiming.from_catalog()
        self.version = version
        self.hb_phase = heartbeat_phase_ns
        self.dec = ReferenceDecoder(node="mc", node_id=node_id, catalog=_CAT)
        self._wire_free_cycle = 0
        self.status = 0
        self._latches: list[Latch] = []  # since the last read
        self._seq = 0
        self.led2: list[Transition] = []
        self.hbridge: list[Transition] = []
        self._led2_level = 0
        self._hbridge_on = 1
        self._hb_lost = False
        self._overload = False
        self._tx_free = 0
        self._byte_ns = self.line.byte_ns
        self._hist = bytearray()  # every byte delivered to layer 3, by decoder offset
        self._times = array("q")  # its delivery time
        self._open_last = 0  # delivery time of the open packet's latest byte
        self._windows_end = 0  # end of the latest latch or transition window
        self._fault_t = 0  # time of the line fault being delivered
        self._release_t: int | None = None  # set while a starved main loop catches up
        self._catchup_from: int | None = None  # the start of that catching up (its queue)
        self._pass_t = -1  # the main-loop pass (instant) of the latest reply
        self._pass_base = 0.0  # reply bytes waiting in the buffer before that pass
        self._pass_bytes = 0  # reply bytes queued in that pass

    # ------------------------------------------------------------------ undo

    _GROWING = ("_hist", "_times", "led2", "hbridge")

    def checkpoint(self) -> tuple:
        """The state before a case, so a case the model finds ambiguous can be undone."""
        mine = {k: v for k, v in self.__dict__.items() if k not in self._GROWING and k != "dec"}
        mine["_latches"] = list(self._latches)
        dec = dict(self.dec.__dict__)
        dec["_data"] = bytearray(self.dec._data)
        return mine, dec, tuple(len(getattr(self, k)) for k in self._GROWING)

    def restore(self, cp: tuple) -> None:
        """Go back to a checkpoint()."""
        mine, dec, lengths = cp
        self.__dict__.update(mine)
        self._latches = list(mine["_latches"])
        self.dec.__dict__.update(dec)
        self.dec._data = bytearray(dec["_data"])
        for k, n in zip(self._GROWING, lengths, strict=True):
            del getattr(self, k)[n:]

    # ------------------------------------------------------------------ helpers

    def _latch(self, code: int, t_min: int, t_max: int, out: CaseExpectation) -> None:
        self._seq += 1
        latch = Latch(code, t_min, t_max, self._seq)
        self._latches.append(latch)
        out.latches.append(latch)
        self.status = code
        self._windows_end = max(self._windows_end, t_max)
        if not self._led2_level:
            self._led2_level = 1
            self.led2.append(Transition(t_min, t_max, 1))

    def _status_at(self, t: int) -> int:
        """The latched status seen by a read at t; Ambiguous if a window covers t."""
        known = []
        for la in self._latches:
            if la.t_min <= t <= la.t_max and la.t_min != la.t_max:
                raise Ambiguous(f"a read at {t} ns falls in the window of status {la.code}")
            if la.t_max <= t:
                known.append(la)
        if not known:
            return 0
        last = max(known, key=lambda la: (la.t_max, la.seq))
        for la in known:
            if la is not last and la.code != last.code and la.t_max >= last.t_min and (
                la.t_min != la.t_max or last.t_min != last.t_max
            ):
                raise Ambiguous(f"statuses {la.code} and {last.code} latch in overlapping windows")
        return last.code

    def _hbridge(self, on: int, t_min: int, t_max: int) -> None:
        if on != self._hbridge_on:
            self._hbridge_on = on
            self.hbridge.append(Transition(t_min, t_max, on))
            self._windows_end = max(self._windows_end, t_max)

    def _reply(self, t_req: int, cmd: int, role: str, out: CaseExpectation) -> None:
        command = MC[chr(cmd)]
        if not command.has_reply:
            return
        data: bytes | None = None
        fields: dict[str, int] = {}
        length = command.reply_length
        if cmd == READ_STATUS:
            value = self._status_at(t_req)
            data = (value & 0xFFFF).to_bytes(2, "big")
            out.reads.append(StatusRead(t_req, value))
            self.status = 0
            self._latches.clear()
            if self._led2_level:
                self._led2_level = 0
                self.led2.append(Transition(t_req, t_req, 0))
        elif length is None and self.version is not None:
            data = self.version
            length = len(data)
        elif self.cond.at_rest:
            names = {f.name for f in command.reply}
            fields = {k: v for k, v in AT_REST_FIELDS.items() if k in names}
        n = 5 + (length if length is not None else 63)
        # Replies queued in one pass of the main loop (a starved loop catching up) wait in
        # the buffer; the TX ISR may move bytes to the UART meanwhile (it preempts the main
        # loop on a board and in the timed vmcu), at most one per byte time of the pass.
        key = self._catchup_from if self._catchup_from is not None else t_req
        if key != self._pass_t:
            self._pass_t = key
            self._pass_base = max(0.0, (self._tx_free - key) / self._byte_ns - UART_TX_HELD)
            self._pass_bytes = 0
        room = TX_BUFFER_ROOM - self._pass_base - self._pass_bytes
        drained = (t_req - key) / self._byte_ns + UART_FIFO if key != t_req else 0.0
        if abs(n - room) <= 2 or room < n <= room + drained + 2:
            raise Ambiguous("a reply meets a nearly full TX buffer")
        if n > room:
            return  # dropped by the firmware: no room in the reply buffer
        self._pass_bytes += n
        start = max(t_req, self._tx_free)
        end = int(start + n * self._byte_ns) + SLACK_NS
        self._tx_free = end - SLACK_NS
        out.replies.append(ExpectedReply(t_req, end, cmd, length, data, role, fields))

    # ------------------------------------------------------------------ layer 3 and 4

    def _events(self, events: list, role_at: dict[int, str], out: CaseExpectation) -> None:
        hist, times = self._hist, self._times
        for ev in events:
            if type(ev) is PacketEvent:
                last = ev.offset + 4 + len(ev.data)
                t = times[last]
                if (ev.cmd == SET_ID and self.cond.set_id_honoured
                        and ev.data[0] in ASSIGNABLE_IDS and ev.data[0] != self.node_id):
                    raise Unfollowable(f"an I would make the board {chr(ev.data[0])!r} (its "
                                       f"chip select is asserted)")
                if ev.cmd == SET_SPEED and self._overload:
                    self._overload = False
                    if not self._hb_lost:
                        self._hbridge(1, t, t + SLACK_NS)
                self._reply(t, ev.cmd, role_at.get(ev.offset, INJECT), out)
                continue
            code = ev.code
            if code == CODE["timeout"] and self._release_t is not None:
                self._latch(code, self._release_t, self._release_t, out)
                continue
            if code == CODE["timeout"]:
                t0 = self._open_last + (TIMEOUT_TICKS - 1) * TICK_NS
                self._latch(code, t0, t0 + TICK_NS + SLACK_NS, out)
                continue
            if code in (CODE["unknown_command"], CODE["parse_incomplete"]):
                decided = ev.offset + 3 + hist[ev.offset + 3]
            elif code in (CODE["overrun"], CODE["rx_queue_overflow"]):
                decided = -1
            else:
                decided = ev.offset
            t = self._fault_t if decided < 0 else times[decided]
            # while the loop catches up, an entry's time is the latest it can be handled
            self._latch(code, t if self._catchup_from is None else self._catchup_from, t, out)

    def _check_gap(self, t: int) -> None:
        """A byte or fault at t while a packet is open: no timeout, or a sure one."""
        if self.dec.is_open:
            gap = t - self._open_last
            # bytes back to back on the wire go in one write: no link moves them apart
            j = self.cond.link_jitter_ns if gap >= 2 * self._byte_ns else 0
            lo = (TIMEOUT_TICKS - 1) * TICK_NS - PHASE_MARGIN_NS - j
            hi = TIMEOUT_TICKS * TICK_NS + PHASE_MARGIN_NS + j
            if lo <= gap <= hi:
                raise Ambiguous(f"a gap of {gap} ns in an open packet is 4-5 ticks")

    def _deliver(self, t: int, kind: int, b: int, role: str, role_at: dict[int, str],
                 out: CaseExpectation, timed: bool = True) -> None:
        """One entry of the layer-2 queue reaches layer 3 at t (kind 0 byte, 1 framing,
        2 overrun, 3 queue overflow)."""
        dec = self.dec
        if timed:
            self._check_gap(t)
            pre = dec.advance(t // US)
            if pre:
                self._events(pre, role_at, out)
        if kind == 0:
            pos = dec.position
            if not dec.is_open and b == 0x40:
                role_at[pos] = role
            self._hist.append(b)
            self._times.append(t)
            evs = dec.feed(bytes((b,)))
            if dec.is_open:
                self._open_last = t
        else:
            self._fault_t = t
            name = ("framing", "overrun", "rx_queue_overflow")[kind - 1]
            if kind == 1:
                self._hist.append(b)
                self._times.append(t)
                evs = dec.fault(name, byte=b)
            else:
                evs = dec.fault(name)
        if evs:
            self._events(evs, role_at, out)

    # ------------------------------------------------------------------ a case

    def apply(self, start_ns: int, actions: list[Action],
              out: CaseExpectation | None = None) -> CaseExpectation:
        """Run a case's actions (times relative to start_ns); returns (or extends) its
        expectation. Cases must come in time order."""
        if out is None:
            out = CaseExpectation(start_ns)
        line = self.line
        holds = sorted((start_ns + a.t, start_ns + a.t1) for a in actions if type(a) is HoldRx)
        stalls = sorted(
            (start_ns + a.t, start_ns + a.t1) for a in actions if type(a) is StallMain
        )
        # What layers 1-2 hand on, before the queue.
        items: list[LayerInput] = []
        last_input = start_ns
        for snd in sorted((a for a in actions if type(a) is Send), key=lambda a: a.t):
            t0 = max(start_ns + snd.t, line.to_ns(self._wire_free_cycle))
            done, self._wire_free_cycle = line.frames(t0, len(snd.data))
            for i, t in enumerate(done):
                fl = snd.flag(i)
                b = 0 if fl & BREAK else snd.data[i]
                items.append(LayerInput(t, 0, 1 if fl & (FRAMING | BREAK) else 0, b, snd.role))
            if done:
                last_input = max(last_input, done[-1])
        items.sort(key=lambda it: it.t)
        items = self._through_fifo(items, holds)
        for _, h1 in holds:
            last_input = max(last_input, h1)
        for a in actions:
            if type(a) is HeartbeatGap:
                items.extend(self._heartbeat_gap(start_ns + a.t, start_ns + a.t1))
                last_input = max(last_input, start_ns + a.t1)
            elif type(a) is CurrentSense:
                items.append(LayerInput(start_ns + a.t, 3, "current", a.volts))
                last_input = max(last_input, start_ns + a.t)
        for s0, s1 in stalls:
            items.append(LayerInput(s0, 1, "stall", s1))
            last_input = max(last_input, s1)
        items.sort(key=lambda it: (it.t, it.order))
        self._run(items, out)
        quiet = max(last_input, self._windows_end)
        if self.dec.is_open:
            quiet = max(quiet, self._open_last + TIMEOUT_TICKS * TICK_NS + PHASE_MARGIN_NS
                        + self.cond.link_jitter_ns)
        out.quiet_ns = quiet
        out.end_ns = max(quiet, self._tx_free) + SLACK_NS
        return out

    def _through_fifo(self, items: list[LayerInput],
                      holds: list[tuple[int, int]]) -> list[LayerInput]:
        """Bytes while U1RX is held off wait in the 4-deep FIFO; the fifth sets OERR, and the
        ISR at the end of the hold clears it, which flushes the FIFO (uart1.c)."""
        if not holds:
            return items
        out = []
        hi = 0
        for h0, h1 in holds:
            fifo: list[LayerInput] = []
            oerr = False
            while hi < len(items) and items[hi].t < h1 + HOLD_EDGE_NS:
                it = items[hi]
                if abs(it.t - h0) < HOLD_EDGE_NS or abs(it.t - h1) < HOLD_EDGE_NS:
                    raise Ambiguous("a byte completes at the edge of an interrupt hold-off")
                if it.t >= h1:
                    break
                hi += 1
                if it.t < h0:
                    out.append(it)
                    continue
                if oerr:
                    continue
                if len(fifo) == UART_FIFO:
                    oerr = True
                    continue
                fifo.append(it)
            if oerr:
                out.append(LayerInput(h1, 0, 2, 0))
            else:
                out.extend(it._replace(t=h1) for it in fifo)
        out.extend(items[hi:])
        return out

    def _heartbeat_gap(self, g0: int, g1: int) -> list[LayerInput]:
        """The pulses missing in [g0, g1): loss and recovery as the TMR1 watchdog sees it."""
        period = HEARTBEAT_PERIOD_NS
        k_last = (g0 - 1 - self.hb_phase) // period
        tp = k_last * period + self.hb_phase  # the last pulse before the gap
        k_next = -((-(g1 - self.hb_phase)) // period)
        tr = k_next * period + self.hb_phase  # the first pulse after it
        gap = tr - tp
        # TMR1 resets the count at the first tick after a pulse, then counts whole ms.
        sure_loss = (HEARTBEAT_LOST_MS + 1) * TICK_NS + PHASE_MARGIN_NS
        sure_fine = HEARTBEAT_LOST_MS * TICK_NS - PHASE_MARGIN_NS
        if sure_fine < gap < sure_loss:
            raise Ambiguous(f"a heartbeat gap of {gap} ns is at the loss threshold")
        if gap <= sure_fine:
            return []
        lost0 = tp + HEARTBEAT_LOST_MS * TICK_NS
        return [LayerInput(lost0, 2, "hb_lost", lost0 + TICK_NS + SLACK_NS),
                LayerInput(tr, 2, "hb_back", tr + TICK_NS + SLACK_NS)]

    def _run(self, items: list[LayerInput], out: CaseExpectation) -> None:
        role_at: dict[int, str] = {}
        stall_end = -1
        queued: list[LayerInput] = []
        lost = False
        over_since: int | None = None
        ovl_items: list[LayerInput] = []
        i = 0
        while i < len(items) or ovl_items:
            if ovl_items and (i >= len(items) or ovl_items[0].t <= items[i].t):
                it = ovl_items.pop(0)
            else:
                it = items[i]
                i += 1
            t, order, kind, value = it.t, it.order, it.kind, it.value
            if stall_end >= 0 and t >= stall_end:
                self._release(stall_end, queued, lost, role_at, out)
                stall_end, queued, lost = -1, [], False
            if order == 0:  # an entry for layer 2
                if stall_end >= 0:
                    if len(queued) < QUEUE_ENTRIES:
                        queued.append(it)
                    else:
                        lost = True
                    continue
                self._deliver(t, *it.entry(), it.role, role_at, out)
            elif kind == "stall":
                if self.dec.is_open or stall_end >= 0:
                    raise Ambiguous("a stall starts while a packet is open")
                length = it.end_ns() - t
                if (TIMEOUT_TICKS - 1) * TICK_NS - PHASE_MARGIN_NS <= length <= (
                    TIMEOUT_TICKS + 1
                ) * TICK_NS + PHASE_MARGIN_NS:
                    raise Ambiguous(f"a stall of {length} ns counts 4-6 ticks")
                pre = self.dec.advance(t // US)
                if pre:
                    self._events(pre, role_at, out)
                stall_end = it.end_ns()
            elif kind == "hb_lost":
                self._hb_lost = True
                self._latch(CODE["heartbeat_lost"], t, it.end_ns(), out)
                self._hbridge(0, t, it.end_ns())
            elif kind == "hb_back":
                self._hb_lost = False
                if not self._overload:
                    self._hbridge(1, t, it.end_ns())
            elif kind == "current":
                ma = value / SENSE_V_PER_A * 1000
                if ma > OVERLOAD_LIMIT_MA and over_since is None:
                    over_since = t
                    trip = t + OVERLOAD_LIMIT_MS * MS
                    ovl_items.append(LayerInput(trip, 2, "overload",
                                                trip + ADC_LAG_NS + 2 * TICK_NS))
                elif ma <= OVERLOAD_LIMIT_MA and over_since is not None:
                    if ovl_items and t >= ovl_items[0].t - ADC_LAG_NS - PHASE_MARGIN_NS:
                        raise Ambiguous("the current drops at the overload trip time")
                    over_since = None
                    self._windows_end = max(self._windows_end, t + ADC_LAG_NS)
            elif kind == "overload":
                if over_since is not None and not self._overload:
                    self._overload = True
                    self._latch(CODE["current_overload"], t, it.end_ns(), out)
                    self._hbridge(0, t, it.end_ns())
        if stall_end >= 0:
            self._release(stall_end, queued, lost, role_at, out)

    def _release(self, t: int, queued: list[LayerInput], lost: bool, role_at: dict[int, str],
                 out: CaseExpectation) -> None:
        """The main loop polls again at t: the queue in order, then the overflow, then the
        ticks counted meanwhile (proto_port_poll). Handling the queue takes time: entry k is
        handled in [t, t + (k + 1) CATCHUP_NS_PER_ENTRY], and so is what it latches."""
        self._catchup_from = t
        for k, it in enumerate(queued):
            self._deliver(t + (k + 1) * CATCHUP_NS_PER_ENTRY, *it.entry(), it.role,
                          role_at, out, timed=False)
        if lost:
            self._deliver(t + (len(queued) + 1) * CATCHUP_NS_PER_ENTRY, 3, 0, "", role_at, out,
                          timed=False)
        self._catchup_from = None
        # The ticks counted meanwhile come after the queue: a timeout they cause is at t.
        self._release_t = t
        pre = self.dec.advance(t // US)
        if pre:
            self._events(pre, role_at, out)
        self._release_t = None


def check_reply_fields(node: str, cmd: int, data: bytes, want: dict[str, int]) -> str | None:
    """None if the reply's named fields have the wanted values, else what differs."""
    if not want:
        return None
    values = decode_payload(node, chr(cmd), data, "reply").values()
    bad = [f"{k}={values[k]} (want {v})" for k, v in want.items() if values.get(k) != v]
    return ", ".join(bad) or None
