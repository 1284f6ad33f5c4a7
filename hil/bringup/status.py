"""What every slot of a bring-up station is doing, in one thread-safe place.

The station (the slots' OpenHTF tests) writes a `SlotView` each time a slot changes: a board
scanned, a phase started, a measurement taken, an outcome. Everything that shows the station
(the operator's page, the console) reads `StationStatus.snapshot()` or subscribes to changes;
none of them reaches into OpenHTF's own state, so a page works the same whatever runs the
slots (threads, processes, a farm rig).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

#: a slot's states, in the order a board goes through them
SLOT_STATES = ("idle", "running", "pass", "fail", "error", "aborted")
#: a measurement's outcomes (OpenHTF's names)
MEASUREMENT_OUTCOMES = ("PASS", "FAIL", "UNSET", "PARTIALLY_SET")


@dataclass(frozen=True, slots=True)
class MeasurementView:
    """One measurement as the operator sees it: value, unit, limits, outcome."""

    name: str
    value: float | int | str | None
    units: str = ""
    low: float | None = None
    high: float | None = None
    outcome: str = "UNSET"

    def __post_init__(self) -> None:
        if self.outcome not in MEASUREMENT_OUTCOMES:
            raise ValueError(f"measurement {self.name!r}: outcome {self.outcome!r} is not one "
                             f"of {', '.join(MEASUREMENT_OUTCOMES)}")


@dataclass(frozen=True, slots=True)
class SlotView:
    """One slot: the board in it, where its procedure is, what it measured, how it ended.

    `message` is the operator-facing line: the failing phase's "what to check on the board",
    or why the slot stopped (hung, target gone). Times are `time.time()` seconds."""

    slot: int
    state: str = "idle"
    serial: str | None = None
    phase: str | None = None
    started: float | None = None
    finished: float | None = None
    measurements: tuple[MeasurementView, ...] = ()
    message: str = ""
    updated: float = field(default_factory=time.time)

    def __post_init__(self) -> None:
        if self.state not in SLOT_STATES:
            raise ValueError(f"slot {self.slot}: state {self.state!r} is not one of "
                             f"{', '.join(SLOT_STATES)}")

    def to_json(self) -> dict:
        """A plain dict (JSON-ready) of the view."""
        return {
            "slot": self.slot, "state": self.state, "serial": self.serial,
            "phase": self.phase, "started": self.started, "finished": self.finished,
            "message": self.message, "updated": self.updated,
            "measurements": [
                {"name": m.name, "value": m.value, "units": m.units, "low": m.low,
                 "high": m.high, "outcome": m.outcome} for m in self.measurements
            ],
        }


Listener = Callable[[SlotView], None]


class StationStatus:
    """The slots of one station; `update` from any thread, `snapshot`/`subscribe` to show it.

    A listener is called (in the updating thread, outside the lock) with each new view; one
    that raises is dropped, so a broken page never stops a slot."""

    def __init__(self, slots: int, station: str = "station") -> None:
        if slots < 1:
            raise ValueError(f"a station needs at least one slot, not {slots}")
        self.station = station
        self._lock = threading.Lock()
        self._slots = [SlotView(slot=i) for i in range(slots)]
        self._listeners: list[Listener] = []
        self.version = 0  # bumped at every update: a poller can tell nothing changed

    @property
    def slots(self) -> int:
        """The number of slots."""
        return len(self._slots)

    def update(self, slot: int, **changes: object) -> SlotView:
        """Change fields of one slot's view (e.g. state="running", phase="LED1 alive")."""
        with self._lock:
            if not 0 <= slot < len(self._slots):
                raise IndexError(f"slot {slot} is not one of 0..{len(self._slots) - 1}")
            view = replace(self._slots[slot], updated=time.time(), **changes)  # type: ignore[arg-type]
            self._slots[slot] = view
            self.version += 1
            listeners = list(self._listeners)
        for fn in listeners:
            try:
                fn(view)
            except Exception:  # noqa: BLE001 - a display must never stop a slot
                with self._lock:
                    if fn in self._listeners:
                        self._listeners.remove(fn)
        return view

    def snapshot(self) -> list[SlotView]:
        """Every slot's current view, slot order."""
        with self._lock:
            return list(self._slots)

    def subscribe(self, fn: Listener) -> Callable[[], None]:
        """Call fn with every new view; returns the function that unsubscribes it."""
        with self._lock:
            self._listeners.append(fn)

        def unsubscribe() -> None:
            with self._lock:
                if fn in self._listeners:
                    self._listeners.remove(fn)

        return unsubscribe

    def to_json(self) -> dict:
        """The whole station as a plain dict (what the operator's page polls)."""
        with self._lock:
            views = list(self._slots)
            version = self.version
        return {"station": self.station, "version": version,
                "slots": [v.to_json() for v in views]}
