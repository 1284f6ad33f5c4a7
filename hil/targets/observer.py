"""The hook through which everything the rig sees reaches a recorder, a plot or a report.

The rig calls each observer for every byte on a bus, pin event, PWM change, plant state
and verdict, with the target's clock (virtual ns on the simulator, wall ns on a board). An
observer implements only the methods it cares about; the base class ignores the rest.
hil/capture's Recorder is adapted to this interface by `CaptureObserver` (hil/targets/
capture_observer.py), so the rig never depends on how or whether a run is recorded.
"""

from __future__ import annotations


class RigObserver:
    """Receives the rig's events; every method is optional (the default does nothing)."""

    def on_bytes(self, t_ns: int, bus: str, direction: str, data: bytes) -> None:
        """Bytes on a bus; direction REQUEST (supervisor to controllers) or REPLY (the reverse):
        protocol/directions.py."""

    def on_pin(self, t_ns: int, node: str, pin: str, level: int) -> None:
        """A pin changed (driven by the harness or by the firmware)."""

    def on_pwm(self, t_ns: int, node: str, duty: float) -> None:
        """A controller's PWM duty changed (0..1 of the high side)."""

    def on_plant(self, t_ns: int, node: str, state: dict[str, float]) -> None:
        """The plant's state after a window: speed_mm_s, current_ma, position_counts, duty,
        hbridge (hil/targets/rig.py plant_state)."""

    def on_note(self, t_ns: int, node: str, text: str) -> None:
        """Something worth a line in the log: a reset, a trap, a contention, a lost reply."""

    def on_verdict(self, t_ns: int, name: str, passed: bool, details: dict) -> None:
        """A measurement or a test decided: its name, pass/fail and figures."""


class Observers(RigObserver):
    """Fans every event out to a list of observers."""

    def __init__(self, observers: list[RigObserver] | None = None) -> None:
        self.items: list[RigObserver] = list(observers or [])

    def add(self, observer: RigObserver) -> None:
        """Add an observer (it sees events from now on)."""
        self.items.append(observer)

    def __bool__(self) -> bool:
        return bool(self.items)

    def on_bytes(self, t_ns: int, bus: str, direction: str, data: bytes) -> None:
        for o in self.items:
            o.on_bytes(t_ns, bus, direction, data)

    def on_pin(self, t_ns: int, node: str, pin: str, level: int) -> None:
        for o in self.items:
            o.on_pin(t_ns, node, pin, level)

    def on_pwm(self, t_ns: int, node: str, duty: float) -> None:
        for o in self.items:
            o.on_pwm(t_ns, node, duty)

    def on_plant(self, t_ns: int, node: str, state: dict[str, float]) -> None:
        for o in self.items:
            o.on_plant(t_ns, node, state)

    def on_note(self, t_ns: int, node: str, text: str) -> None:
        for o in self.items:
            o.on_note(t_ns, node, text)

    def on_verdict(self, t_ns: int, name: str, passed: bool, details: dict) -> None:
        for o in self.items:
            o.on_verdict(t_ns, name, passed, details)
