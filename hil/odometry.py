"""Encoder counts in millimetres, and the supervisor's odometry against the plant's encoder,
aligned in time (docs/user-guide.md, "Counts, millimetres and the odometry").

The firmware's counts are not the encoder's at the moment the supervisor reads them: dsPID
samples its QEI in the heartbeat interrupt (the INT0 edge, 20 µs before each millisecond) and a
`P` or `A` reply hands out what the samples summed up to the last edge before the firmware
took the request. The plant's encoder is kept per 1 ms window. `compare_odometry()` finds the
edge a reply's counts stop at and the encoder's count at that edge; comparing with the
encoder's count "now" instead is off by the counts of the few milliseconds since.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from hil.plant import PlantParams

if TYPE_CHECKING:
    from hil.emulators.supervisor_bus import Transaction
    from hil.targets.motor_controller import MotorController

NS_PER_MS = 1_000_000
# The shortest time from a request's last byte to its reply's first byte on the simulator
# (14-25 µs, up to 140 µs when the main loop is busy): the counts are taken at least this
# long before the reply starts.
FIRMWARE_TURNAROUND_NS = 14_000
_COUNT_READS = (ord("A"), ord("P"))


def mm_per_count(plant: str | Path | PlantParams = "rino") -> float:
    """Wheel travel per encoder count (after 4x decoding), mm, from a plant's parameters
    (fixtures/plants/NAME.toml, a path, or PlantParams): pi x wheel diameter / (encoder cpr x
    decoding x gear ratio). The Rino's: pi x 58 / (300 x 4 x 30) = 0.005061455 mm."""
    params = plant if isinstance(plant, PlantParams) else PlantParams.load(plant)
    return params.mm_per_count


def counts_to_mm(counts: float, plant: str | Path | PlantParams = "rino") -> float:
    """Encoder counts as wheel travel in mm (signed as the counts)."""
    return counts * mm_per_count(plant)


@dataclass(frozen=True)
class OdometryComparison:
    """The supervisor's odometry of one controller against its plant's encoder, both at the
    heartbeat sample the last counts read stops at."""

    odometry_counts: int  # the sum of every counts read (A and P): mc.line.counts_total
    encoder_counts: float  # the encoder's count at that sample (between two 1 ms windows)
    sample_ns: int  # the heartbeat edge of the sample
    read: Transaction  # the last `A` or `P` whose reply is in odometry_counts
    mm_per_count: float

    @property
    def error_counts(self) -> float:
        """Odometry minus encoder, counts."""
        return self.odometry_counts - self.encoder_counts

    @property
    def error_mm(self) -> float:
        """Odometry minus encoder, mm of wheel travel."""
        return self.error_counts * self.mm_per_count


def last_counts_read(mc: MotorController) -> Transaction | None:
    """The most recent `A` or `P` to `mc` with a well-formed reply (None before the first)."""
    for tr in reversed(mc.rig.bus.history):
        if (tr.mc == mc.index and tr.reply_packet is not None and tr.error is None
                and tr.reply_packet.cmd in _COUNT_READS):
            return tr
    return None


def sample_edge_ns(read: Transaction, reply_line_ns: int, lead_ns: int) -> int:
    """The heartbeat edge whose sample a counts reply stops at: the last edge (k ms - lead_ns)
    before the firmware took the request, which is after its last byte and at least
    FIRMWARE_TURNAROUND_NS before the reply's first byte (reply_line_ns: the reply's time on
    the line, so that its first byte is reply_ns - reply_line_ns)."""
    if read.end_ns is None or read.reply_ns is None:
        raise ValueError("the read has no reply: it holds no sample")
    reply_start = read.reply_ns - reply_line_ns
    taken = max(read.end_ns, reply_start - FIRMWARE_TURNAROUND_NS)
    k = (taken + lead_ns) // NS_PER_MS
    return k * NS_PER_MS - lead_ns


def compare_odometry(mc: MotorController) -> OdometryComparison:
    """mc's odometry against its plant's encoder at the sample of its last counts read; the
    encoder between two window ends is interpolated. Needs the `plant` capability (the
    simulator) and a read; assumes a beat every millisecond around that read (a missed or
    stopped heartbeat moves the sample earlier) and takes a jittered beat at its mean time."""
    feed = mc.plant  # CapabilityMissing where the harness owns no plant
    read = last_counts_read(mc)
    if read is None:
        raise ValueError(f"{mc.name} has not answered an A or P yet: there is no odometry to "
                         "compare (let the rig poll, or call read_counts())")
    hb = mc.rig.heartbeat
    lead = hb.pulse_ns + hb.jitter_ns // 2 if hb is not None else 0
    assert read.reply_packet is not None
    edge = sample_edge_ns(read, mc.rig.bus.byte_ns(len(read.reply_packet.encode())), lead)
    window = edge // NS_PER_MS  # the edge falls inside this window, `into` from its start
    into = edge - window * NS_PER_MS
    before = feed.encoder.out_after(window - 1)
    after = feed.encoder.out_after(window)
    encoder = before + (after - before) * into / NS_PER_MS
    return OdometryComparison(mc.line.counts_total, encoder, edge, read,
                              feed.plant.params.mm_per_count)
