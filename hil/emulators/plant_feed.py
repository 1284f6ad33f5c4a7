"""The plant around one motor controller, fed and read once per 1 ms lock-step window.

Per window: the PWM duty and H-bridge state the firmware set drive the plant (hil/plant.py);
the shaft's motion goes through the encoder (with its faults) to the QEI/IC2 inputs, and the
mean motor current goes to the current-sense pin AN1 as volts. The duty the firmware sets at
the end of one window (its speed loop runs on the heartbeat) drives the next one, as on the
bench.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from hil.emulators.encoder import Encoder, Segment
from hil.plant import DcMotorPlant, PlantParams, PlantState

CURRENT_SENSE_CHANNEL = 1  # AN1 (docs/firmware-contract.md, board wiring)
NEUTRAL_DUTY = 0.5  # locked anti-phase: 50 % is 0 V


class PlantModel(Protocol):
    """What the readings need of a plant model: DcMotorPlant here, the engine's plant
    (hil/targets/engine_plant.py) on a simulated bench."""

    @property
    def state(self) -> PlantState: ...

    @property
    def wheel_speed_mm_s(self) -> float: ...


class PlantReadings:
    """What the rig reads of a plant, whoever steps it (this feed, or the engine's)."""

    plant: PlantModel

    @property
    def speed_mm_s(self) -> float:
        """The wheel's true rim speed."""
        return self.plant.wheel_speed_mm_s

    @property
    def current_ma(self) -> float:
        """The true motor current (signed), mA."""
        return self.plant.state.current_a * 1000.0


@dataclass
class PlantFeed(PlantReadings):
    """One controller's plant, encoder and current sense, stepped one window at a time."""

    plant: DcMotorPlant
    encoder: Encoder = field(default_factory=Encoder)
    duty: float = NEUTRAL_DUTY
    hbridge: bool = False
    _load_steps: dict[int, float | None] = field(default_factory=dict)
    window_s: float = 0.001

    @classmethod
    def from_params(cls, name_or_path: str) -> PlantFeed:
        """A feed around a plant parameter set (fixtures/plants/NAME.toml or a path)."""
        return cls(DcMotorPlant(PlantParams.load(name_or_path)))

    def load_step(self, window: int, ohms: float | None) -> None:
        """Change the bench's load resistor at the start of window number `window`."""
        self._load_steps[window] = ohms

    def window(self, n: int) -> tuple[Segment, float]:
        """Advance window n: the encoder segment of its motion and the AN1 volts."""
        if self._load_steps and n in self._load_steps:
            self.plant.set_load_resistance(self._load_steps.pop(n))
        counts = self.plant.step_exact(self.window_s, self.duty, self.hbridge)
        seg = self.encoder.segment(n, counts)
        p = self.plant.params
        volts = p.offset_v + abs(self.plant.state.mean_current_a) * p.volts_per_amp
        return seg, volts
