"""The supervisor's 1 ms heartbeat (TMR1 -> RB5 -> the motor controllers' INT0).

The pulse of period k rises at k ms minus a jitter drawn from a seeded generator, so it always
falls inside the lock-step window that ends at k ms and the firmware's speed loop runs at the
end of the window, on the encoder motion of the whole window. Missed beats are faults the test
asks for: a window of periods in which no pulse is sent.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from hil import pins
from hil.targets.base import NS_PER_MS

HEARTBEAT_PIN = pins.HEARTBEAT


@dataclass
class Heartbeat:
    """Decides, per 1 ms period, whether and when the heartbeat pulse rises."""

    pulse_ns: int = 20_000  # RB5 high time; only the rising edge matters to INT0
    jitter_ns: int = 0  # each edge is early by a uniform 0..jitter_ns
    seed: int = 0
    enabled: bool = True
    _missed: list[tuple[int, int]] = field(default_factory=list)  # [first, last) period numbers
    _rng: random.Random = field(init=False, repr=False)
    sent: int = 0
    missed: int = 0

    def __post_init__(self) -> None:
        if not 0 <= self.jitter_ns < NS_PER_MS - self.pulse_ns:
            raise ValueError(f"jitter_ns must be 0..{NS_PER_MS - self.pulse_ns - 1}")
        self._rng = random.Random(self.seed)

    def miss(self, first_period: int, count: int) -> None:
        """Send no pulse for `count` periods from period number `first_period` on."""
        if count < 1:
            raise ValueError("count must be >= 1")
        self._missed.append((first_period, first_period + count))

    def stop(self) -> None:
        """Stop beating until resume() (a supervisor that hangs)."""
        self.enabled = False

    def resume(self) -> None:
        """Beat again."""
        self.enabled = True

    def is_missed(self, period: int) -> bool:
        """True when period number `period` has no pulse."""
        if not self.enabled:
            return True
        return any(a <= period < b for a, b in self._missed)

    def steady_from(self, period: int) -> bool:
        """True when every pulse from `period` on is a plain 1 ms beat (no jitter, none missed)."""
        if not self.enabled or self.jitter_ns:
            return False
        return all(b <= period for _a, b in self._missed)

    def edge_ns(self, period: int) -> int | None:
        """Rising-edge time of the pulse that ends period `period` (at period ms), or None."""
        if self.is_missed(period):
            self.missed += 1
            return None
        self.sent += 1
        early = self._rng.randint(0, self.jitter_ns) if self.jitter_ns else 0
        return period * NS_PER_MS - early - self.pulse_ns
