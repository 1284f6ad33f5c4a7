"""Interrupt-arrival fuzzing: asynchronous inputs landing inside dsPID's critical windows.

The virtual dsPIC30F's timed mode lets interrupts preempt firmware code at the compiler's
timing points (docs/vmcu.md "Time"). Whether a missing critical section shows depends on an
asynchronous input arriving inside a window a few cycles wide, so this campaign puts one
there on purpose and checks a quantity that no interleaving may change:

* **counts**: the 1 ms heartbeat (INT0, whose ISR adds the encoder's motion to the odometry
  accumulator) is swept, one cycle per trial, across the time dsPID takes to answer a `P`
  poll (whose handler reads and zeroes that accumulator); the cost table's `stretch` pauses
  the code at one data access in 64 (seeded), so the window between a read and its write is
  sometimes wide enough to land in. With the encoder turning at a steady rate, the counts
  the polls report must add up to the counts the encoder made, exactly.

Everything is seeded: a case (`ArrivalCase`) gives the same result on every run, so a
finding is minimised to the fewest trials that still show it and saved as a reproducer.

    hil arrival --seed 1 --trials 2000 [--stretch 2000] [--firmware PATH.so] [--json]
    hil arrival --replay fixtures/fuzz/arrival/int0_unmasked_take.json

Exit status: 0 nothing lost, 1 counts lost (a finding; a reproducer is written), 2 usage.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from hil import pins
from hil.sim import SimMcu
from hil.sim.link import Costs, UartTx
from protocol.catalog import default as default_catalog
from protocol.decoder import Decoder, PacketEvent
from protocol.packet import Packet

MS = 1_000_000
BAUD = int(default_catalog().constants["baud"])
FRAME_NS = 10 * 1_000_000_000 / BAUD  # one byte on the wire
STARTUP_ID = str(default_catalog().constants["startup_id"])
TRIAL_MS = 4  # a poll, its reply and some slack
WARMUP_MS = 50
KIND = "arrival-counts"


@dataclass(frozen=True)
class ArrivalCase:
    """One campaign: its seed, how many trials, the stretch, the encoder's rate."""

    seed: int = 1
    trials: int = 2000
    stretch: int = 2000  # cycles; 0: no stretching
    rate: int = 40  # encoder counts per ms
    firmware: str = "dspid"  # a firmware name or a node object's path


@dataclass(frozen=True)
class ArrivalResult:
    """What the polls reported against what the encoder made."""

    case: ArrivalCase
    reported: int
    truth: int
    replies: int
    window_ns: int  # the poll-to-reply time the sweep covered

    @property
    def lost(self) -> int:
        """Counts the firmware lost (0 when every interleaving kept them)."""
        return self.truth - self.reported

    @property
    def passed(self) -> bool:
        return self.lost == 0 and self.replies == self.case.trials + 2


def _reply_counts(raw: bytes) -> tuple[int, int]:
    total = n = 0
    for ev in Decoder().feed(raw):
        if isinstance(ev, PacketEvent) and chr(ev.cmd) == "P":
            total += int.from_bytes(ev.data[:4], "big", signed=True)
            n += 1
    return total, n


def run_counts(case: ArrivalCase) -> ArrivalResult:
    """Run one counts-conservation campaign on a dsPID node (timed mode, this stretch)."""
    poll = Packet(ord(STARTUP_ID), ord("P")).encode()
    poll_ns = round(len(poll) * FRAME_NS)
    with SimMcu.start(case.firmware, "--timing", "timed") as m:
        cycle_ns = 1e9 / m.hello.fcy_hz  # one instruction cycle of this node
        m.set_timing(True, Costs(stretch=case.stretch), case.seed)
        hb0 = MS
        m.heartbeat_every(MS, at=hb0)
        m.set_pin(pins.TXEN, 1)
        m.set_pin(pins.CS, 1)
        m.run_until(WARMUP_MS * MS)
        # How long the answer takes: a poll ending 300 us after a heartbeat, then its reply.
        t_end = WARMUP_MS * MS + hb0 + 300_000
        m.uart_send(poll, at=t_end - poll_ns)
        m.run_until(t_end + 5 * MS)
        first = min((e.t_ns for e in m.events if isinstance(e, UartTx) and e.t_ns > t_end),
                    default=None)
        if first is None:
            raise RuntimeError(f"{case.firmware}: no reply to a P poll (is it dsPID?)")
        window_ns = max(1, int(first - FRAME_NS - t_end))
        span = int(window_ns / cycle_ns) + 40
        base = (WARMUP_MS + 10) * MS + hb0  # a heartbeat instant
        motion_ms = case.trials * TRIAL_MS + 10
        m.encoder_segment(case.rate * motion_ms, motion_ms * MS, at=m.now_ns)
        for k in range(case.trials):
            hb = base + TRIAL_MS * k * MS  # this trial's heartbeat lands (k mod span) - 20
            end = hb - int(((k % span) - 20) * cycle_ns)  # cycles after the poll's end
            m.uart_send(poll, at=end - poll_ns)
        m.run_until(base + TRIAL_MS * case.trials * MS + 12 * MS)
        m.uart_send(poll)  # whatever is left since the last trial
        m.run_for(10 * MS)
        reported, replies = _reply_counts(m.uart_bytes())
    return ArrivalResult(case, reported, case.rate * motion_ms, replies, window_ns)


def minimise(case: ArrivalCase) -> ArrivalCase:
    """The fewest trials (same seed and stretch) that still lose counts; a case must fail."""
    if run_counts(case).passed:
        raise ValueError("minimise: the case passes, nothing to minimise")
    lo, hi = 0, case.trials  # lo passes (no trial passes vacuously), hi fails
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if run_counts(ArrivalCase(**{**asdict(case), "trials": mid})).passed:
            lo = mid
        else:
            hi = mid
    return ArrivalCase(**{**asdict(case), "trials": hi})


def save(result: ArrivalResult, path: Path, note: str = "") -> Path:
    """Write a reproducer (the case and what it gave)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"kind": KIND, "case": asdict(result.case), "lost": result.lost,
           "replies": result.replies, "note": note}
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    tmp.replace(path)
    return path


def load(path: Path) -> ArrivalCase:
    """A reproducer's case; ValueError naming the file if it is not one."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a readable arrival reproducer ({e})") from None
    if not isinstance(doc, dict) or doc.get("kind") != KIND or not isinstance(doc.get("case"),
                                                                               dict):
        raise ValueError(f"{path}: not an arrival reproducer (expected \"kind\": \"{KIND}\")")
    try:
        return ArrivalCase(**doc["case"])
    except TypeError as e:
        raise ValueError(f"{path}: bad case: {e}") from None


def speed_samples(firmware: str = "dspid", *, timing: str = "timed", ms: int = 600,
                  counts_per_ms: int = 97, stretch: int = 0, seed: int = 1) -> list[int]:
    """The speed dsPID measures, once a millisecond, with the encoder at a steady rate that
    is no divisor of the heartbeat: its edges drift across the 1 ms window, so the input
    capture ISR and the heartbeat's hand-over of the window meet at every phase. A window
    torn between the two (an ISR priority too low, docs/dspid.md) shows as an outlier."""
    with SimMcu.start(firmware, "--timing", timing) as m:
        if stretch:
            m.set_timing(True, Costs(stretch=stretch), seed)
        m.heartbeat_every(MS)
        m.set_pin(pins.TXEN, 1)
        m.set_pin(pins.CS, 1)
        m.run_for(WARMUP_MS * MS)
        out = []
        for i in range(ms):
            m.encoder_segment(counts_per_ms, MS)
            m.run_for(MS)
            if i >= 20:  # the meter has settled
                out.append(m.read_var("speed"))
        return out
