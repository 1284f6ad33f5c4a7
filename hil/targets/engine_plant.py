"""The plants and the heartbeat of a simulated bench, seen from the harness.

On the simulator the plant of each controller (firmware/engine/plant.c, bit-exact with
hil/plant.py) and the heartbeat (firmware/engine/heartbeat.c) run inside the engine. These
proxies give the rig and the tests the interface of hil/emulators/plant_feed.py,
encoder.py and heartbeat.py: state after the last 1 ms step, load steps, encoder faults,
missed or stopped beats. Faults are decided by window: the engine applies them at the start
of the window they name, as the Python emulators do (docs/engine.md, "Emulators").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hil.emulators.heartbeat import Heartbeat
from hil.emulators.plant_feed import PlantReadings
from hil.engine import link
from hil.plant import PlantParams, PlantState
from hil.targets.base import CapabilityMissing


@dataclass
class EnginePlantModel:
    """What `feed.plant` offers: the parameters and the state after the last step."""

    params: PlantParams
    state: PlantState = field(default_factory=PlantState)
    _feed: EnginePlant | None = None

    def set_load_resistance(self, ohms: float | None) -> None:
        """Change the bench's load resistor from the next window on (None = open)."""
        assert self._feed is not None
        self._feed.load_step(self._feed.next_window(), ohms)

    @property
    def wheel_speed_mm_s(self) -> float:
        """Linear speed at the wheel rim."""
        p = self.params
        return self.state.w / p.gear_ratio * p.wheel_diameter_mm / 2.0


class EngineEncoder:
    """What `feed.encoder` offers: counts in and out, glitches, a lost channel A."""

    def __init__(self, feed: EnginePlant) -> None:
        self._feed = feed
        self.counts_in = 0
        self.counts_out = 0

    def glitch(self, window: int, counts: int) -> None:
        """Add `counts` spurious counts (signed) in window number `window`."""
        self._feed.fault(link.PLANT_GLITCH, window, 0, float(counts))

    def lose_channel(self, channel: str, first_window: int, windows: int | None = None) -> None:
        """Channel "A" carries no edges from first_window on (for `windows`, or ever)."""
        if channel not in ("A", "B"):
            raise ValueError(f"channel must be 'A' or 'B', not {channel!r}")
        if channel == "B":
            raise CapabilityMissing(
                "the vmcu's encoder input moves A and B together: a lost channel B (A edges "
                "with no net count) needs per-channel edges from the encoder model")
        self._feed.fault(link.PLANT_LOSE_A, first_window, windows or 0, 0.0)

    def swap_channels(self, first_window: int, windows: int | None = None) -> None:
        """Channels A and B swapped from first_window on (for `windows`, or ever): the
        firmware counts every motion the other way (a miswired encoder connector)."""
        self._feed.fault(link.PLANT_ENCODER_REVERSED, first_window, windows or 0, 0.0)

    def out_after(self, window: int) -> int:
        """counts_out as it was at the end of window number `window` (recent windows only)."""
        return self._feed.target.plant_counts_out_after(self._feed.index, window)


class EnginePlant(PlantReadings):
    """The plant of one controller of a simulated bench (PlantFeed's interface)."""

    plant: EnginePlantModel

    def __init__(self, target, index: int, params: PlantParams) -> None:
        self.target = target
        self.index = index
        self.plant = EnginePlantModel(params, _feed=self)
        self.encoder = EngineEncoder(self)
        self.duty = 0.5
        self.hbridge = False
        self._loads: dict[int, float | None] = {}

    def next_window(self) -> int:
        """The first window the engine has not stepped yet."""
        return self.target.now_ns // 1_000_000

    def fault(self, kind: int, window: int, windows: int, value: float) -> None:
        """Queue a plant or encoder fault for the engine."""
        self.target.queue(link.plant_fault(self.index, kind, window, windows, value))

    def load_step(self, window: int, ohms: float | None) -> None:
        """Change the bench's load resistor at the start of window number `window`."""
        self._loads[window] = ohms
        self.fault(link.PLANT_LOAD, window, 0, math.nan if ohms is None else float(ohms))

    def reverse_motor(self, window: int, windows: int | None = None) -> None:
        """The motor's leads swapped from window `window` on (for `windows`, or ever): a
        forward duty turns the motor backwards."""
        self.fault(link.PLANT_MOTOR_REVERSED, window, windows or 0, 0.0)

    def update(self, step: link.PlantStep) -> None:
        """Take the state after an engine step."""
        s = self.plant.state
        s.w = step.w
        s.position_counts = step.position_counts
        s.current_a = step.current_a
        s.voltage_v = step.voltage_v
        s.mean_current_a = step.mean_current_a
        self.duty = step.duty
        self.hbridge = bool(step.hbridge)
        self.encoder.counts_in = step.counts_in
        self.encoder.counts_out = step.counts_out
        self.plant.params.load_resistance_ohm = step.load_ohm if step.has_load else None


class EngineHeartbeat:
    """The bench's heartbeat (Heartbeat's interface): stop, resume, missed periods."""

    def __init__(self, target, like: Heartbeat) -> None:
        self.target = target
        self.pulse_ns = like.pulse_ns
        self.jitter_ns = like.jitter_ns
        self.seed = like.seed
        self.enabled = True

    def stop(self) -> None:
        """No beat from the next period on, until resume() (a supervisor that hangs)."""
        self.enabled = False
        self.target.queue(link.hb_stop())

    def resume(self) -> None:
        """Beat again from the next period on."""
        self.enabled = True
        self.target.queue(link.hb_resume())

    def miss(self, first_period: int, count: int) -> None:
        """Send no pulse for `count` periods from period number `first_period` on."""
        if count < 1:
            raise ValueError("count must be >= 1")
        self.target.queue(link.hb_gap(first_period, count))
