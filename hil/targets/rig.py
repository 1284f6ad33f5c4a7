"""The rig: a target with its emulators around it; the thing tests drive.

On the simulator (a target with the `bench` capability) the supervisor bus, the plants and
the heartbeat run inside the engine, in C and virtual time: the rig hands it requests, pins
and faults, runs it for a window or until a transaction is done, and digests what came back
in bulk (docs/engine.md). On a real board (or the pty-backed simulator) the rig runs the
Python emulators itself in 1 ms windows of wall time: per window it asks the supervisor bus
what it sends, the plant what the encoder and the current sense do, and the heartbeat
whether it beats, hands all of it to the target in one step, then feeds back what the
firmware did. The same test code runs on both.

Its start-up is an explicit state machine, as a labgrid strategy: off -> booted (firmware
running, waiting for its enable) -> assigned (IDs given under chip select, `A` polled every
10 ms).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

from hil import pins
from hil.emulators.heartbeat import HEARTBEAT_PIN, Heartbeat
from hil.emulators.plant_feed import CURRENT_SENSE_CHANNEL, NEUTRAL_DUTY, PlantFeed
from hil.emulators.supervisor_bus import CHIP_SELECT_PIN, TX_ENABLE_PIN, SupervisorBus
from hil.engine import link
from hil.sim import link as v1
from hil.targets.base import (
    BENCH,
    IRQ_HOLD,
    NS_PER_MS,
    PIN_EVENTS,
    PINS,
    PLANT,
    UART_FAULTS,
    AnalogLevel,
    EncoderMotion,
    IrqHold,
    PinLevel,
    StepInputs,
    StepOutputs,
    Target,
    TargetError,
    UartFault,
)
from hil.targets.engine_bus import EngineBus
from hil.targets.engine_plant import EnginePlant
from hil.targets.motor_controller import MotorController
from hil.targets.observer import Observers, RigObserver

if TYPE_CHECKING:
    from hil.targets.engine_plant import EngineHeartbeat
    from hil.targets.sim import SimTarget

HBRIDGE_PIN = pins.HBRIDGE
LOG_SIZE = 200_000
BOOT_MS = 5  # the firmware's initialisation runs in zero virtual time; 5 ms is margin
STATES = ("off", "booted", "assigned")


def plant_state(speed_mm_s: float, current_a: float, position_counts: float, duty: float,
                hbridge: bool | float) -> dict[str, float]:
    """The plant's state as observers get it after a window: the field names and units of the
    capture's `dsnavcon.PlantState` (hil/capture/schemas.py, docs/capture.md)."""
    return {
        "speed_mm_s": speed_mm_s,
        "current_ma": current_a * 1000.0,
        "position_counts": position_counts,
        "duty": duty,
        "hbridge": float(hbridge),
    }


class RigTimeout(AssertionError):
    """run_until() gave up: what the rig was waiting for did not happen in time."""


@dataclass
class Trace:
    """Per-window samples for plots and measurements (kept only when the rig is asked to)."""

    t_ms: list[float] = field(default_factory=list)
    speed: list[list[float]] = field(default_factory=list)  # per mc: true rim speed, mm/s
    current: list[list[float]] = field(default_factory=list)  # per mc: mA
    duty: list[list[float]] = field(default_factory=list)  # per mc: 0..1
    setpoint: list[list[float]] = field(default_factory=list)  # per mc: last W sent, mm/s

    def reset(self, count: int) -> None:
        """Empty, for `count` controllers."""
        self.t_ms.clear()
        self.speed[:] = [[] for _ in range(count)]
        self.current[:] = [[] for _ in range(count)]
        self.duty[:] = [[] for _ in range(count)]
        self.setpoint[:] = [[] for _ in range(count)]


class Rig:
    """A target with its supervisor bus, plants and heartbeat; the thing tests drive."""

    def __init__(
        self,
        target: Target,
        *,
        plant: str | None = "rino",
        heartbeat: Heartbeat | None = None,
        observers: list[RigObserver] | None = None,
        trace: bool = False,
    ) -> None:
        self.target = target
        self.engine = target.has(BENCH)
        self.observers = Observers(observers)
        n = target.mc_count
        # The bus, plants and heartbeat: the engine's on a simulated bench (BENCH), else the
        # Python emulators stepped window by window.
        self.bus: SupervisorBus | EngineBus
        self.feeds: list[PlantFeed] | list[EnginePlant]
        self.heartbeat: Heartbeat | EngineHeartbeat | None
        self._engine_plants: list[EnginePlant] = []
        self._plant_feeds: list[PlantFeed] = []
        if self.engine:
            sim = self._sim
            sim.prepare(plant=plant if target.has(PLANT) else None, heartbeat=heartbeat,
                        observe_plants=trace or bool(self.observers),
                        observers=self.observers)
            if sim.bus is None:
                raise TargetError(f"{target.description}: prepare() made no bus")
            self.bus = sim.bus
            self.feeds = self._engine_plants = list(sim.plants)
            self.heartbeat = sim.heartbeat
        else:
            self.bus = SupervisorBus(
                n,
                pins=target.has(PINS),
                pin_events=target.has(PIN_EVENTS),
                observers=self.observers,
                reply_timeout_ms=target.reply_timeout_ms,
                rx_timeout_ms=target.rx_timeout_ms,
            )
            self.feeds = self._plant_feeds = (
                [PlantFeed.from_params(plant) for _ in range(n)]
                if plant and target.has(PLANT) else []
            )
            self.heartbeat = (heartbeat or Heartbeat()) if target.has(PINS) else None
        self.mcs = [MotorController(self, i) for i in range(n)]
        self.window = 0  # number of the next window; it spans [window, window + 1) ms
        self.state = "off"
        self.pin_levels: dict[tuple[int, str], int] = {}
        # Bounded, so a run of hours keeps its memory: the last LOG_SIZE events of each kind.
        self.pin_log: deque[tuple[int, int, str, int]] = deque(maxlen=LOG_SIZE)
        self.duty = [NEUTRAL_DUTY] * n
        self._pwm_log: deque[tuple[int, int, float]] = deque(maxlen=LOG_SIZE)
        self._pwm_raw: list[bytes] = []  # PWM records of engine runs, not unpacked yet
        self._pwm_pending = 0
        self.notes: list[tuple[int, int, str]] = []
        self.setpoints = [0] * n
        self._setpoint_log: list[tuple[int, int, int]] = []  # (t ns, mc, mm/s)
        self.trace = Trace() if trace else None
        if self.trace is not None:
            self.trace.reset(n)
        # With a trace on a simulated bench: the plant steps the engine made (their inputs and
        # the state after them), the last LOG_SIZE, for the check against the Python model.
        self.plant_steps: deque = deque(maxlen=LOG_SIZE)
        self._in = StepInputs()
        self._out = StepOutputs()
        self._extra: list[Callable[[int, StepInputs], None]] = []
        self._faults: list[UartFault] = []
        self._holds: list[IrqHold] = []

    @property
    def _sim(self) -> SimTarget:
        """The target as the engine's: BENCH is the capability of the target that runs the
        bus, plants and heartbeat itself (hil/targets/sim.py), and only it has it."""
        return cast("SimTarget", self.target)

    @property
    def _engine_bus(self) -> EngineBus:
        bus = self.bus
        if not isinstance(bus, EngineBus):
            raise TargetError(f"{self.target.description}: not a simulated bench's bus")
        return bus

    @property
    def _window_bus(self) -> SupervisorBus:
        bus = self.bus
        if not isinstance(bus, SupervisorBus):
            raise TargetError(f"{self.target.description}: its bench runs the bus itself")
        return bus

    # ------------------------------------------------------------------ life cycle

    def start(self, *, assign_ids: str | None = "12", poll: bool = True) -> Rig:
        """Bring the rig up: off -> booted -> (assigned, when assign_ids is given)."""
        self.transition("booted")
        if assign_ids:
            self.assign_ids(assign_ids[: len(self.mcs)], poll=poll)
        return self

    def transition(self, to: str) -> None:
        """Move the start-up state machine forward to `to` (one of STATES)."""
        if to not in STATES:
            raise ValueError(f"rig states are {STATES}")
        if STATES.index(to) < STATES.index(self.state):
            raise ValueError(f"the rig is {self.state}; it cannot go back to {to}")
        if self.state == "off" and to != "off":
            self.target.open()
            self.run_ms(BOOT_MS)
            self.state = "booted"
        if to == "assigned" and self.state != "assigned":
            self.assign_ids("12"[: len(self.mcs)])

    def assign_ids(self, ids: str, *, poll: bool = True) -> None:
        """Give each controller its ID with `I` under its chip select, then start polling."""
        if self.state == "off":
            self.transition("booted")
        for mc, new_id in zip(self.mcs, ids, strict=True):
            self.bus.set_pin(self.now_ns, mc.index, CHIP_SELECT_PIN, 1)
            self.run_ms(2)
            mc.assign_id(new_id)
            self.bus.set_pin(self.now_ns, mc.index, CHIP_SELECT_PIN, 0)
            mc.line.id = ord(new_id)
            mc.line.assigned = True
            self.run_ms(1)
        self.state = "assigned"
        self.bus.polling = poll

    def close(self) -> None:
        """Stop the target (the rig cannot be restarted)."""
        self.target.close()

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ time

    @property
    def now_ns(self) -> int:
        """Start of the next window: the rig's time."""
        return self.window * NS_PER_MS

    @property
    def now_ms(self) -> int:
        """The rig's time in whole ms."""
        return self.window

    def run_ms(self, ms: int) -> None:
        """Let `ms` windows pass."""
        if not self.target.is_open:
            self.target.open()
        if self.engine and not self._extra:
            if ms > 0:
                self._engine_run((self.window + ms) * NS_PER_MS)
            return
        for _ in range(ms):
            self._step()

    def run_until(self, done: Callable[[], bool], *, timeout_ms: int, what: str = "") -> int:
        """Run windows until done() is true; returns the ms it took; RigTimeout if never."""
        start = self.window
        if not self.target.is_open:
            self.target.open()
        while not done():
            if self.window - start >= timeout_ms:
                raise RigTimeout(f"{what or 'condition'}: not done after {timeout_ms} ms")
            if self.engine and not self._extra:
                self._engine_run((self.window + 1) * NS_PER_MS)
            else:
                self._step()
        return self.window - start

    def run_until_condition(self, cond, *, timeout_ms: int, what: str = "") -> int:
        """Run until the engine finds `cond` true (hil/engine/conditions.py: PinState,
        VarIs, PacketSeen, TxnDone), looked at every 1 ms; returns the ms it took;
        RigTimeout if it does not hold within timeout_ms. Simulated benches only."""
        self.target.require(BENCH)
        start = self.window
        if not self.target.is_open:
            self.target.open()
        self._engine_run((start + timeout_ms) * NS_PER_MS, conds=[cond])
        sync = self._sim._live.last_sync
        if sync is None or not sync.met:
            raise RigTimeout(f"{what or cond}: not true after {timeout_ms} ms")
        return self.window - start

    def wait(self, tr, *, timeout_ms: int, what: str = "") -> int:
        """Run until transaction `tr` is done (the engine decides when, in virtual time);
        returns the ms it took; RigTimeout if it is not done in timeout_ms."""
        if not self.engine or self._extra or tr.done:
            return self.run_until(lambda: tr.done, timeout_ms=timeout_ms, what=what)
        start = self.window
        if not self.target.is_open:
            self.target.open()
        self._engine_run((start + timeout_ms) * NS_PER_MS, txn=self._engine_bus.seq_of(tr))
        if not tr.done:
            raise RigTimeout(f"{what or 'condition'}: not done after {timeout_ms} ms")
        return self.window - start

    def every_window(self, fn: Callable[[int, StepInputs], None]) -> None:
        """Call fn(window, inputs) in every window before the step (custom stimuli)."""
        self._extra.append(fn)

    # ------------------------------------------------------------------ commands for all

    def broadcast(self, payload) -> None:
        """Send a request to ID '0' (every controller acts on it)."""
        tr = self.bus.submit(payload.packet("0"))
        self.wait(tr, timeout_ms=100, what="broadcast")
        self.run_ms(1)

    def send_raw(self, data: bytes) -> None:
        """Put arbitrary bytes on the wire and wait until the firmware has had them."""
        tr = self.bus.send_raw(data)
        self.wait(tr, timeout_ms=100, what="raw bytes")
        self.run_ms(1)

    def inject_uart(self, mc: int, data: bytes, flags: tuple[str, ...]) -> None:
        """Bytes with line faults ("framing", "parity", "break", "") at one controller's UART
        model, in the next window (a pty or a board cannot carry these)."""
        self.target.require(UART_FAULTS)
        if len(flags) != len(data):
            raise ValueError("one flag per byte")
        t = max(self.now_ns, self.bus.line_free_ns)
        if self.engine:
            if not self.target.is_open:
                self.target.open()
            self._sim.node(mc).uart_send(bytes(data), [_flag_bits(f) for f in flags], at=t)
            return
        self._faults.append(UartFault(mc, t, bytes(data), tuple(flags)))

    def hold_irq(self, mc: int, irq: str, t0_ns: int, t1_ns: int) -> None:
        """Hold off a controller's interrupt (e.g. "U1RX") during [t0, t1): a long critical
        section, which lets the UART FIFO overrun."""
        self.target.require(IRQ_HOLD)
        if self.engine:
            if not self.target.is_open:
                self.target.open()
            self._sim.node(mc).hold_irq(irq, t0_ns, t1_ns)
            return
        self._holds.append(IrqHold(mc, irq, t0_ns, t1_ns))

    def set_speed(self, mc: MotorController, mm_s: int) -> None:
        """Send a setpoint and remember it (for the trace and the plots)."""
        mc.set_speed(mm_s)
        self.setpoints[mc.index] = mm_s
        self._setpoint_log.append((self.now_ns, mc.index, mm_s))

    # ------------------------------------------------------------------ the engine's runs

    def _engine_run(self, until_ns: int, txn: int | None = None, conds=None) -> None:
        try:
            out = self._sim.run(until_ns, txn=txn, conds=conds)
        finally:
            self.window = self.target.now_ns // NS_PER_MS
        self._digest_engine(out)

    def _digest_engine(self, out) -> None:
        """Take in one engine run: duty, pins, notes, the trace, and the observers (in time
        order)."""
        names = [mc.name for mc in self.mcs]
        last = out.last_pwm()
        for i, rec in last.items():
            if 0 <= i < len(self.duty):
                self.duty[i] = rec.duty
        if last:
            # Kept packed until someone reads pwm_log; unpacked into the bounded log anyway
            # once as many records as it holds are waiting, so a long run keeps its memory.
            self._pwm_raw.append(out.raw(link.PWM))
            self._pwm_pending += out.count(link.PWM)
            if self._pwm_pending > LOG_SIZE:
                self.pwm_log  # noqa: B018
        events: list[tuple[int, int, Callable, tuple]] = []
        obs = self.observers
        for p in out.pins:
            level = 1 if p.state in (1, 3) else 0
            self.pin_levels[(p.node, p.pin)] = level
            self.pin_log.append((p.t_ns, p.node, p.pin, level))
            if p.pin == pins.TX and p.node < len(self.mcs):
                self._engine_bus.on_tx_pin(p.node, level)
            if obs:
                events.append((p.t_ns, 1, obs.on_pin, (names[p.node], p.pin, level)))
        for h in out.host_pins:
            pin = CHIP_SELECT_PIN if h.which == 0 else TX_ENABLE_PIN
            if obs:
                events.append((h.t_ns, 0, obs.on_pin, (names[h.line], pin, h.level)))
        for n in out.notes:
            i = -1 if n.node is None else n.node
            self.notes.append((n.t_ns, i, n.text))
            if obs:
                events.append((n.t_ns, 3, obs.on_note,
                               (names[i] if 0 <= i < len(names) else "board", n.text)))
        if obs:
            for w in out.pwm:
                events.append((w.t_ns, 2, obs.on_pwm, (names[w.node], w.duty)))
        steps = out.plant if (self.trace is not None or obs) else ()
        if self.trace is not None:
            self.plant_steps.extend(steps)
        for st in steps:
            t1 = st.t_ns + NS_PER_MS  # the state at the end of the window stepped
            plants = self._engine_plants
            feed = plants[[f.index for f in plants].index(st.node)]
            speed = st.w / feed.plant.params.gear_ratio * feed.plant.params.wheel_diameter_mm / 2
            if self.trace is not None:
                self._trace_step(t1, st, speed)
            if obs:
                events.append((t1, 4, obs.on_plant,
                               (names[st.node], plant_state(speed, st.current_a,
                                                            st.position_counts, st.duty,
                                                            st.hbridge))))
        if obs:
            for t, kind, payload in self._engine_bus.observed(out):
                if kind == "note":
                    events.append((t, 3, obs.on_note, (self.bus.bus_name, payload)))
                else:
                    events.append((t, 5, obs.on_bytes, (self.bus.bus_name, kind, payload)))
            events.sort(key=lambda e: (e[0], e[1]))
            for t, _k, fn, args in events:
                fn(t, *args)

    def _trace_step(self, t1: int, st, speed: float) -> None:
        tr = self.trace
        if tr is None:
            return
        i = st.node
        if i == self._engine_plants[0].index:
            tr.t_ms.append(t1 / NS_PER_MS)
        tr.speed[i].append(speed)
        tr.current[i].append(st.current_a * 1000.0)
        tr.duty[i].append(st.duty)
        sp = 0
        for t, mc, v in self._setpoint_log:
            if mc == i and t <= t1:
                sp = v
        tr.setpoint[i].append(sp)

    @property
    def pwm_log(self) -> deque[tuple[int, int, float]]:
        """Every PWM duty change (time ns, controller, duty), the last LOG_SIZE of them."""
        for raw in self._pwm_raw:
            for rec in link.PWM_REC.iter_unpack(raw):
                w = link.PwmRecord._make(rec)
                self._pwm_log.append((w.t_ns, w.node, w.duty))
        self._pwm_raw.clear()
        self._pwm_pending = 0
        return self._pwm_log

    # ------------------------------------------------------------------ the window

    def _step(self) -> None:
        k = self.window
        t1 = (k + 1) * NS_PER_MS
        inp = self._inputs(k)
        out = self._out
        out.clear()
        try:
            self.target.step(t1, inp, out)
        except TargetError:
            self.window += 1
            raise
        # A wall-clock target may have fallen behind (the host was busy): the next window
        # starts now, so that timeouts stay real milliseconds.
        self.window = max(k + 1, self.target.now_ns // NS_PER_MS)
        self._digest(t1, out)

    def _inputs(self, k: int) -> StepInputs:
        t0 = k * NS_PER_MS
        inp = self._in
        inp.clear()
        self._window_bus.begin_window(t0, t0 + NS_PER_MS, inp)
        feeds = self._plant_feeds
        if feeds:
            for i, feed in enumerate(feeds):
                seg, volts = feed.window(k)
                inp.encoder.append(EncoderMotion(i, t0, seg.counts, NS_PER_MS, seg.channels))
                inp.adc.append(AnalogLevel(i, t0, CURRENT_SENSE_CHANNEL, volts))
        hb = self.heartbeat
        if isinstance(hb, Heartbeat):  # (on a bench the engine beats itself)
            self._heartbeat(hb, k, t0, inp)
        if self._faults:
            inp.uart_faults.extend(self._faults)
            self._faults.clear()
        if self._holds:
            inp.hold_irq.extend(self._holds)
            self._holds.clear()
        for fn in self._extra:
            fn(k, inp)
        return inp

    def _digest(self, t1: int, out: StepOutputs) -> None:
        feeds = self._plant_feeds
        if out.pwm:
            for t, i, duty in out.pwm:
                self.duty[i] = duty
                if feeds:
                    feeds[i].duty = duty
                self._pwm_log.append((t, i, duty))
                if self.observers:
                    self.observers.on_pwm(t, self.mcs[i].name, duty)
        if out.pins:
            for t, i, pin, level in out.pins:
                self.pin_levels[(i, pin)] = level
                self.pin_log.append((t, i, pin, level))
                if pin == HBRIDGE_PIN and feeds and 0 <= i < len(feeds):
                    feeds[i].hbridge = bool(level)
                if self.observers:
                    self.observers.on_pin(t, self.mcs[i].name if i >= 0 else "board", pin, level)
        if out.notes:
            for t, i, text, _late in out.notes:
                self.notes.append((t, i, text))
                if self.observers:
                    self.observers.on_note(t, self.mcs[i].name if i >= 0 else "board", text)
        self._window_bus.end_window(t1, out)
        if self.trace is not None and feeds:
            self._sample(t1)
        if self.observers and feeds:
            for i, feed in enumerate(feeds):
                st = feed.plant.state
                self.observers.on_plant(
                    t1,
                    self.mcs[i].name,
                    plant_state(feed.speed_mm_s, st.current_a, st.position_counts, feed.duty,
                                feed.hbridge),
                )

    def _heartbeat(self, hb: Heartbeat, k: int, t0: int, inp: StepInputs) -> None:
        edge = hb.edge_ns(k + 1)
        if edge is not None:
            fall = edge + hb.pulse_ns
            for i in range(len(self.mcs)):
                inp.pins.append(PinLevel(edge, i, HEARTBEAT_PIN, 1))
                inp.pins.append(PinLevel(fall, i, HEARTBEAT_PIN, 0))

    def _sample(self, t1: int) -> None:
        tr = self.trace
        if tr is None:
            return
        tr.t_ms.append(t1 / NS_PER_MS)
        for i, feed in enumerate(self._plant_feeds):
            tr.speed[i].append(feed.speed_mm_s)
            tr.current[i].append(feed.current_ma)
            tr.duty[i].append(feed.duty)
            tr.setpoint[i].append(self.setpoints[i])

    # ------------------------------------------------------------------ reports

    def describe(self) -> str:
        """One line: target, controllers, plant, time."""
        plant = self.feeds[0].plant.params.name if self.feeds else "none"
        return (
            f"{self.target.description}, {len(self.mcs)} controller(s), plant {plant}, "
            f"t = {self.now_ms} ms, state {self.state}"
        )


def _flag_bits(name: str) -> int:
    """A line-fault name ("framing", "parity", "break", "") as the vmcu's byte flag."""
    return {"": 0, "framing": v1.FRAMING, "parity": v1.PARITY, "break": v1.BREAK}[name]
