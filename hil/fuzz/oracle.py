"""The oracle: what the target did in a segment, against the model, case by case.

Checks (each failure names one):

* `status`   the reply to the case's `e` carries the status the model latched;
* `recovery` the probe after it (a command that must be answered) gets a correct reply;
* `replies`  every other reply the model expects comes, right ID, Cmd, length, values at rest
             (no encoder motion: counts and speed 0), and nothing else is sent;
* `led2`     LED2 (RE4) is lit wherever the model is sure the status is negative and dark
             wherever it is sure it is 0 (windows around each change are not judged);
* `hbridge`  the same for the H-bridge enable (RE2): off after heartbeat loss or overload,
             on again after recovery, on otherwise;
* `alive`    LED1 (RE3) keeps blinking 200 ms on / 800 ms off (docs/dspid.md, "Status and
             LEDs") — a firmware that hangs or resets stops it. Crashes and hangs of the
             process are the campaign's.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field
from typing import NamedTuple

from hil import pins
from hil.fuzz.case import PROBE, READ, Case
from hil.fuzz.model import SLACK_NS, FirmwareModel, Transition, check_reply_fields
from hil.fuzz.schedule import Segment
from protocol import Decoder, PacketEvent

MS = 1_000_000
LED1_ON_NS = 200 * MS
LED1_OFF_NS = 800 * MS
LED1_TOLERANCE_NS = 3 * MS
LEVEL_SLACK_NS = SLACK_NS


@dataclass(slots=True)
class Failure:
    """One failed check of a case."""

    check: str
    detail: str
    t_ns: int

    def to_json(self) -> dict:
        """The failure as a JSON object."""
        return {"check": self.check, "detail": self.detail, "t_ns": self.t_ns}


@dataclass(slots=True)
class Verdict:
    """The oracle's judgement of one case."""

    case: Case
    failures: list[Failure] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when every check held."""
        return not self.failures

    @property
    def signature(self) -> str:
        """What failed, for grouping findings: 'fault:check'."""
        return f"{self.case.fault}:{self.failures[0].check}" if self.failures else ""


class TxByte(NamedTuple):
    """A byte the board sent, at the end of its stop bit."""

    t_ns: int
    byte: int


class PinEdge(NamedTuple):
    """An observed output pin of the board changed: "0", "1", "z" or "driven"."""

    t_ns: int
    pin: str
    value: str


@dataclass(slots=True)
class Observation:
    """What a target did during one segment, in time order."""

    tx: list[TxByte] = field(default_factory=list)
    pins: list[PinEdge] = field(default_factory=list)
    #: why this observation cannot be judged (the board's input was mistimed: a real-time
    #: simulator that fell behind the wall clock); empty when it can
    unjudged: str = ""


class _Pin:
    """Edges of one observed pin."""

    def __init__(self, level: int) -> None:
        self.times: list[int] = []
        self.levels: list[int] = []
        self.initial = level

    def add(self, t: int, level: int) -> None:
        if (self.levels[-1] if self.levels else self.initial) != level:
            self.times.append(t)
            self.levels.append(level)

    def level_at(self, t: int) -> int:
        i = bisect_right(self.times, t)
        return self.levels[i - 1] if i else self.initial


class Judge:
    """Judges the segments of one target session (one firmware process)."""

    def __init__(self, model: FirmwareModel, node: str = "mc", check_leds: bool = True,
                 check_alive: bool = True, check_timing: bool = True) -> None:
        self.model = model
        self.check_timing = check_timing
        self.node = node
        self.check_leds = check_leds
        self.check_alive = check_alive
        self._tx = Decoder()
        self._tx_times: list[int] = []
        self._pins = {pins.LED2: _Pin(0), pins.HBRIDGE: _Pin(1)}
        self._led1: tuple[int, int] | None = None  # (time, level) of the last LED1 edge
        self._led1_edges = 0

    def segment(self, seg: Segment, obs: Observation) -> list[Verdict]:
        """Verdicts of every case of the segment."""
        cases = [p.case for p in seg.cases]
        verdicts = [Verdict(c) for c in cases]
        starts = [c.start_ns for c in cases]

        def owner(t: int) -> Verdict:
            return verdicts[max(0, bisect_right(starts, t) - 1)]

        observed: list[list[tuple[int, PacketEvent]]] = [[] for _ in cases]
        for t, b in obs.tx:
            self._tx_times.append(t)
            for ev in self._tx.feed(bytes((b,))):
                if isinstance(ev, PacketEvent):
                    t_last = self._tx_times[ev.offset + 4 + len(ev.data)]
                    k = max(0, bisect_left(starts, t_last) - 1)
                    observed[k].append((t_last, ev))
                else:
                    owner(t).failures.append(
                        Failure("replies", f"malformed reply bytes ({ev.name})", t))
        for k, planned in enumerate(seg.cases):
            self._replies(verdicts[k], planned.exp.replies, observed[k])
        for t, name, value in obs.pins:
            if name in self._pins:
                self._pins[name].add(t, 1 if value == "1" else 0)
            elif name == pins.LED1 and self.check_alive:
                self._blink(t, 1 if value == "1" else 0, owner)
        if self.check_leds:
            self._levels(pins.LED2, self.model.led2, seg, owner)
            self._levels(pins.HBRIDGE, self.model.hbridge, seg, owner)
        if self.check_alive and self._led1 is not None:
            if seg.end_ns - self._led1[0] > LED1_OFF_NS + LED1_TOLERANCE_NS:
                owner(seg.end_ns).failures.append(
                    Failure("alive", "LED1 stopped blinking", seg.end_ns))
        return verdicts

    # ------------------------------------------------------------------ checks

    def _replies(self, v: Verdict, want: list, got: list[tuple[int, PacketEvent]]) -> None:
        node_id = self.model.node_id
        for i, w in enumerate(want):
            check = "status" if w.role == READ else "recovery" if w.role == PROBE else "replies"
            if i >= len(got):
                v.failures.append(Failure(check, f"no reply to {chr(w.cmd)!r}", w.tx_end_ns))
                continue
            t, ev = got[i]
            bad = None
            if ev.id != node_id or ev.cmd != w.cmd:
                bad = (f"reply {chr(ev.id)!r}{chr(ev.cmd)!r} where {chr(node_id)!r}"
                       f"{chr(w.cmd)!r} was due")
            elif w.length is not None and len(ev.data) != w.length:
                bad = f"{chr(w.cmd)!r} reply of {len(ev.data)} bytes, want {w.length}"
            elif w.data is not None and ev.data != w.data:
                if w.role == READ:
                    bad = (f"e returned {int.from_bytes(ev.data, 'big', signed=True)}, "
                           f"want {int.from_bytes(w.data, 'big', signed=True)}")
                else:
                    bad = f"{chr(w.cmd)!r} reply {ev.data.hex()}, want {w.data.hex()}"
            elif self.check_timing and t > w.tx_end_ns:
                bad = f"{chr(w.cmd)!r} reply {(t - w.tx_end_ns) / 1e3:.0f} us late"
            else:
                bad = check_reply_fields(self.node, w.cmd, ev.data, w.fields)
            if bad:
                v.failures.append(Failure(check, bad, t))
        for t, ev in got[len(want):]:
            v.failures.append(Failure("replies", f"unexpected reply {chr(ev.cmd)!r} "
                                      f"{ev.data.hex()}", t))

    def _levels(self, name: str, trans: list[Transition], seg: Segment, owner) -> None:
        """Every interval where the model is sure of the pin's level, inside the segment."""
        pin = self._pins[name]
        level = pin.initial if name != pins.HBRIDGE else 1
        lo = seg.start_ns
        # the known intervals: from the end of one transition window to the start of the next
        k = bisect_left([tr.t_max for tr in trans], lo)
        if k:
            level = trans[k - 1].level
            a = trans[k - 1].t_max + LEVEL_SLACK_NS
        else:
            a = 0
        for tr in [*trans[k:], None]:
            b = seg.end_ns if tr is None else min(tr.t_min, seg.end_ns)
            a = max(a, lo)
            if a < b:
                i = bisect_left(pin.times, a)
                j = bisect_left(pin.times, b)
                if pin.level_at(a) != level:
                    owner(a).failures.append(
                        Failure(name, f"{name} {'off' if level else 'on'}, want "
                                      f"{'on' if level else 'off'}", a))
                elif i < j:
                    t = pin.times[i]
                    owner(t).failures.append(
                        Failure(name, f"{name} went {'off' if level else 'on'} unexpectedly", t))
            if tr is None or tr.t_min >= seg.end_ns:
                break
            level = tr.level
            a = tr.t_max + LEVEL_SLACK_NS

    def _blink(self, t: int, level: int, owner) -> None:
        last = self._led1
        self._led1 = (t, level)
        self._led1_edges += 1
        if last is None or self._led1_edges <= 2:
            return  # the first edges after the enable are not whole phases
        want = LED1_ON_NS if last[1] == 1 else LED1_OFF_NS
        if abs((t - last[0]) - want) > LED1_TOLERANCE_NS:
            owner(t).failures.append(Failure(
                "alive", f"LED1 {'on' if last[1] else 'off'} for {(t - last[0]) / MS:.1f} ms, "
                         f"want {want / MS:.0f}", t))
