"""The bring-up station's OpenHTF plugs: the board's target, the operator, the instruments.

A slot's test gets three plugs, each a subclass made for its slot (`for_slot`), sharing one
`SlotContext`:

    TargetPlug        opens the harness target of the slot (hil.targets.make_target: "sim",
                      a serial URL, ...) and the rig around it; tearDown closes both, which
                      also kills a simulator that hangs
    OperatorPlug      the serial number scanned (or given with --serial), prompts and the
                      slot's line on the station's status (hil/bringup/status.py)
    InstrumentsPlug   the bench supply and meters, the load resistor, the light sensor over
                      the LEDs, the fixture's reference encoder; SimInstruments reads them
                      from the simulated bench, so the same procedure runs in CI and on a
                      station. The supply and the load are shared by every slot: a phase
                      takes them with `instruments.shared(...)` (a FIFO lock), and the wait
                      is recorded as a measurement.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, ClassVar, TextIO

from openhtf.core.base_plugs import BasePlug

from hil import pins
from hil.bringup.faults import board_bench
from hil.bringup.status import MeasurementView, StationStatus
from hil.targets import make_target
from hil.targets.base import NS_PER_MS, PLANT, Target
from hil.targets.rig import Rig
from protocol import BAUD

#: the LEDs the light sensor sees, and their bits in LATE (firmware/dspid/board.h)
LED_BITS = {pins.LED1: 3, pins.LED2: 4}
#: a dsPID board's own supply current (MCU, oscillator, RS-485 driver, LEDs) as the simulated
#: bench supply models it; a real station measures it
SIM_BOARD_QUIESCENT_MA = 45.0


class InstrumentBusy(RuntimeError):
    """The shared instruments were not free within the time allowed."""


class FifoLock:
    """A lock handed out in arrival order (first come, first served), owned by a token.

    `acquire` returns a token; only that token releases it, so a slot whose phase was
    abandoned (a phase timeout) cannot release a lock another slot took since;
    `release_owner` frees whatever one owner holds or waits for (a plug's tearDown)."""

    def __init__(self, name: str = "instruments") -> None:
        self.name = name
        self._cond = threading.Condition()
        self._queue: deque[tuple[str, object]] = deque()
        self._owner: tuple[str, object] | None = None
        self.grants: list[str] = []  # owners in the order they got the lock

    @property
    def owner(self) -> str | None:
        """Who holds the lock now."""
        with self._cond:
            return self._owner[0] if self._owner else None

    def acquire(self, who: str, timeout_s: float) -> tuple[object, float]:
        """Wait for the lock (behind everyone who asked before); (token, seconds waited)."""
        token = object()
        t0 = time.monotonic()
        deadline = t0 + timeout_s
        with self._cond:
            self._queue.append((who, token))
            while self._owner is not None or self._queue[0][1] is not token:
                left = deadline - time.monotonic()
                if left <= 0:
                    self._queue.remove((who, token))
                    self._cond.notify_all()
                    holder = self._owner[0] if self._owner else "nobody"
                    raise InstrumentBusy(
                        f"{who}: the shared {self.name} were not free within {timeout_s:g} s "
                        f"(held by {holder}, {len(self._queue)} waiting)")
                self._cond.wait(left)
            self._queue.popleft()
            self._owner = (who, token)
            self.grants.append(who)
            self._cond.notify_all()
        return token, time.monotonic() - t0

    def release(self, token: object) -> bool:
        """Release the lock if `token` holds it; False (nothing done) otherwise."""
        with self._cond:
            if self._owner is None or self._owner[1] is not token:
                return False
            self._owner = None
            self._cond.notify_all()
            return True

    def release_owner(self, who: str) -> None:
        """Drop everything `who` holds or waits for."""
        with self._cond:
            if self._owner is not None and self._owner[0] == who:
                self._owner = None
            for entry in [e for e in self._queue if e[0] == who]:
                self._queue.remove(entry)
            self._cond.notify_all()


@dataclass(frozen=True)
class SlotConfig:
    """What one slot tests on: its target and, on the simulator, the board's fault."""

    slot: int
    target: str = "sim"
    fault: str | None = None
    baud: int = BAUD
    seed: int = 1
    pace: bool = False  # the simulator paced to wall time (as a real board runs)
    jitter_ns: int = 0  # sim: the heartbeat's seeded jitter (the supervisor's timer)
    # sim: the harness polls the engine's pipe for its answer before sleeping in the kernel
    # (fast for one board); with more slots than cores the polling threads only steal the
    # CPU (and the GIL) from the others, so a station turns it off (Station.run)
    spin: bool = True

    def describe(self) -> str:
        """'sim (good board)', 'sim (fault encoder_swapped)', '/dev/ttyUSB0 @ 57600'."""
        if self.target == "sim":
            return f"sim ({'fault ' + self.fault if self.fault else 'good board'})"
        return f"{self.target} @ {self.baud}"


@dataclass
class SlotContext:
    """What the plugs of one slot share: the config, the station's shared parts, the rig."""

    config: SlotConfig
    status: StationStatus
    lock: FifoLock
    serial: str
    lock_timeout_s: float = 120.0
    console: TextIO | None = None
    rig: Rig | None = None
    target: Target | None = None
    facts: dict[str, Any] = field(default_factory=dict)  # firmware version, ... (metadata)
    busy: bool = False  # a phase body is running (still True at tearDown: it was abandoned)

    @property
    def who(self) -> str:
        """'slot 2 (SN0042)'."""
        return f"slot {self.config.slot} ({self.serial})"


def _paced(target: Target) -> None:
    """Make a simulator keep to wall time: each run returns no earlier than its virtual
    time, counted from the first run (a real board's pace)."""
    run = target.run  # type: ignore[attr-defined]
    origin: list[float] = []

    def paced_run(until_ns: int, **kw: Any) -> Any:
        if not origin:
            origin.append(time.monotonic() - target.now_ns / 1e9)
        out = run(until_ns, **kw)
        ahead = origin[0] + target.now_ns / 1e9 - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)
        return out

    target.run = paced_run  # type: ignore[attr-defined]


class TargetPlug(BasePlug):
    """The slot's board as the harness reaches it: a target and the rig around it."""

    auto_placeholder = True  # a slot's subclass replaces it (for_slot)
    context: ClassVar[SlotContext]

    @classmethod
    def for_slot(cls, context: SlotContext) -> type[TargetPlug]:
        """The plug class of one slot."""
        return type(f"TargetPlug{context.config.slot}", (cls,), {"context": context})

    def __init__(self) -> None:
        self.rig: Rig | None = None

    def open(self) -> Rig:
        """Make the target and the rig and power the board up (rig state `booted`)."""
        cfg = self.context.config
        if cfg.target == "sim":
            target = make_target("sim", bench=board_bench(cfg.fault, seed=cfg.seed,
                                                          jitter_ns=cfg.jitter_ns))
            if cfg.pace:
                _paced(target)
        else:
            target = make_target(cfg.target, mcs=1, baud=cfg.baud)
        self.context.target = target
        rig = Rig(target, plant="bench" if target.has(PLANT) else None, trace=True)
        self.rig = self.context.rig = rig
        rig.transition("booted")
        session = getattr(target, "session", None)
        if not cfg.spin and session is not None:
            session.engine.spin_s = 0.0
        return rig

    @property
    def description(self) -> str:
        """The target's own description."""
        t = self.context.target
        return t.description if t is not None else self.context.config.describe()

    def tearDown(self) -> None:  # noqa: N802 - OpenHTF's name
        if self.rig is None:
            return
        if self.context.busy:
            # A phase was abandoned (its timeout): its thread may be blocked on the target.
            # Kill a simulator outright so that thread wakes up and nothing is left running.
            session = getattr(self.rig.target, "session", None)
            if session is not None:
                session.engine.kill()
        try:
            self.rig.close()
        except Exception:  # noqa: BLE001 - a dead target is closed already
            pass


class OperatorPlug(BasePlug):
    """The operator's side of a slot: the scanned serial number, prompts, the status line."""

    auto_placeholder = True  # a slot's subclass replaces it (for_slot)
    context: ClassVar[SlotContext]

    @classmethod
    def for_slot(cls, context: SlotContext) -> type[OperatorPlug]:
        """The plug class of one slot."""
        return type(f"OperatorPlug{context.config.slot}", (cls,), {"context": context})

    @property
    def serial(self) -> str:
        """The board's serial number, as scanned."""
        return self.context.serial

    def phase(self, name: str, title: str) -> None:
        """A phase starts: the page and the console show it."""
        self.context.status.update(self.context.config.slot, phase=title, message="")

    def measured(self, views: list[MeasurementView]) -> None:
        """Add a phase's measurements to the slot's view."""
        slot = self.context.config.slot
        old = self.context.status.snapshot()[slot].measurements
        names = {v.name for v in views}
        kept = tuple(m for m in old if m.name not in names)
        self.context.status.update(slot, measurements=kept + tuple(views))

    def prompt(self, message: str) -> None:
        """Tell the operator something about this board (console and status line)."""
        self.context.status.update(self.context.config.slot, message=message)
        out = self.context.console
        if out is not None:
            print(f"[{self.context.who}] {message}", file=out, flush=True)


class InstrumentsPlug(BasePlug):
    """The station's instruments as one slot sees them."""

    auto_placeholder = True  # a slot's subclass replaces it (for_slot)
    context: ClassVar[SlotContext]

    @classmethod
    def for_slot(cls, context: SlotContext) -> type[InstrumentsPlug]:
        """The plug class of one slot (SimInstruments on the simulator)."""
        target = context.config.target
        base = (SimInstruments if target == "sim" else
                FarmInstruments if target.startswith("zenoh://") else cls)
        return type(f"{base.__name__}{context.config.slot}", (base,), {"context": context})

    @contextmanager
    def shared(self) -> Iterator[float]:
        """Hold the shared supply meter and load (FIFO); yields the seconds waited."""
        token, waited = self.context.lock.acquire(self.context.who, self.context.lock_timeout_s)
        try:
            yield waited
        finally:
            self.context.lock.release(token)

    def tearDown(self) -> None:  # noqa: N802 - OpenHTF's name
        self.context.lock.release_owner(self.context.who)

    # The measurements; a station without such an instrument raises NotImplementedError
    # naming it, and the phase that needs it errors with that message.
    def _missing(self, what: str) -> NotImplementedError:
        return NotImplementedError(
            f"{self.context.config.describe()}: this station has no {what}; give the station "
            "an InstrumentsPlug implementation for it (docs/bringup.md, 'A real station')")

    def supply(self) -> tuple[float, float]:
        """The bench supply's (volts, mA) into the board."""
        raise self._missing("bench supply meter")

    def motor_current_ma(self) -> float:
        """The current probe on the motor lead, signed mean of the last ms, mA."""
        raise self._missing("motor current probe")

    def current_samples(self, since_ms: float) -> tuple[list[float], list[float]]:
        """The current probe's samples (t ms, mA) since a time of the rig."""
        raise self._missing("sampled motor current probe")

    def wheel_travel_mm(self) -> float:
        """The fixture's reference encoder: distance the wheel turned, mm (signed)."""
        raise self._missing("reference encoder")

    def wheel_speed_mm_s(self) -> float:
        """The fixture's reference encoder: rim speed now, mm/s (signed)."""
        raise self._missing("reference encoder")

    def set_load(self, ohms: float | None) -> None:
        """The load resistor on the coupled generator (None: the station's default)."""
        raise self._missing("switchable load")

    def led(self, name: str) -> int:
        """The light sensor over LED `name` ("led1", "led2"): 1 lit, 0 dark."""
        raise self._missing("LED light sensor")

    def led_edges(self, name: str, since_ms: float) -> list[tuple[float, int]]:
        """Changes the light sensor saw on LED `name` since a time of the rig: (t ms, level)."""
        raise self._missing("LED light sensor")


class SimInstruments(InstrumentsPlug):
    """The instruments of a simulated slot, read from the bench the engine runs: the plant's
    current and wheel, the LED pins, the load resistor of the Photo 1 bench."""

    @property
    def rig(self) -> Rig:
        rig = self.context.rig
        if rig is None:
            raise RuntimeError(f"{self.context.who}: the board is not powered (no rig)")
        return rig

    @property
    def _dead(self) -> set[str]:
        return {pins.LED1} if self.context.config.fault == "dead_led" else set()

    def supply(self) -> tuple[float, float]:
        feed = self.rig.feeds[0]
        st = feed.plant.state
        # The H-bridge draws the motor's current times its duty's share of the supply.
        bridge = abs(st.mean_current_a) * abs(2.0 * feed.duty - 1.0) if feed.hbridge else 0.0
        return feed.plant.params.supply_v, SIM_BOARD_QUIESCENT_MA + bridge * 1000.0

    def motor_current_ma(self) -> float:
        return self.rig.feeds[0].plant.state.mean_current_a * 1000.0

    def current_samples(self, since_ms: float) -> tuple[list[float], list[float]]:
        tr = self.rig.trace
        assert tr is not None
        pairs = [(t, c) for t, c in zip(tr.t_ms, tr.current[0], strict=True) if t > since_ms]
        return [p[0] for p in pairs], [p[1] for p in pairs]

    def wheel_travel_mm(self) -> float:
        feed = self.rig.feeds[0]
        p = feed.plant.params
        mm_per_count = math.pi * p.wheel_diameter_mm / (p.encoder_cpr * p.decoding
                                                        * p.gear_ratio)
        return feed.plant.state.position_counts * mm_per_count

    def wheel_speed_mm_s(self) -> float:
        return self.rig.feeds[0].speed_mm_s

    def set_load(self, ohms: float | None) -> None:
        feed = self.rig.feeds[0]
        if ohms is None:
            from hil.plant import PlantParams

            ohms = PlantParams.load(feed.plant.params.name).load_resistance_ohm
        feed.plant.set_load_resistance(ohms)

    def led(self, name: str) -> int:
        if name in self._dead:
            return 0
        level = self.rig.pin_levels.get((0, name))
        if level is None:  # no change seen since power-on: the latch as the firmware set it
            assert self.context.target is not None
            late = self.context.target.read_sfr(0, "LATE")  # type: ignore[attr-defined]
            level = (late >> LED_BITS[name]) & 1
        return int(level)

    def led_edges(self, name: str, since_ms: float) -> list[tuple[float, int]]:
        if name in self._dead:
            return []
        return [(t / NS_PER_MS, level) for t, node, pin, level in self.rig.pin_log
                if node == 0 and pin == name and t / NS_PER_MS > since_ms]


class FarmInstruments(SimInstruments):
    """The instruments of a slot on a simulated rig of the farm (`zenoh://RIG`): the rig's
    plant runs in this process (hil/targets/rig.py: the client's rig has the plant, the bus
    and the heartbeat), so the supply, the motor current, the reference encoder and the load
    are read and set here as on the local simulator; the LEDs are the rig's pin telemetry of
    every step, and before the first change the LED latch is read with the rig's `read_sfr`
    control query (docs/farm.md "Bring-up over the farm"). A rig that serves a real board
    has no simulated bench: its instruments are its station's, not the farm's."""

    @property
    def rig(self) -> Rig:
        rig = super().rig
        if not rig.target.has(PLANT):
            raise self._missing("simulated bench (the rig serves a board: its instruments "
                                "are its station's, not the farm's)")
        return rig


def scan_serials(stream: TextIO, slots: int, prompt: TextIO | None = None) -> list[str]:
    """The operator scans one board per slot: a barcode scanner in keyboard mode types the
    serial number and Enter, one line per slot on `stream` (`prompt`: where to ask, when a
    person is there). EOFError when the stream ends first."""
    got: list[str] = []
    for slot in range(slots):
        if prompt is not None:
            print(f"scan the board in slot {slot}: ", end="", file=prompt, flush=True)
        line = stream.readline()
        if not line:
            raise EOFError(f"stdin ended after {len(got)} serial number(s); {slots} slot(s) "
                           "need one each (or give --serial per slot)")
        got.append(line.strip())
    return got
