"""The one small interface every target implements, and the records that cross it.

A target is what the rig runs against: the simulator, a real board on a serial port, a
simulator behind a pty. The rig drives it in steps: it hands the target everything that
happens on the board's inputs during the step (`StepInputs`) and gets back what the board
did (`StepOutputs`). A simulator consumes every input in virtual time; a serial board takes
only the bytes and lets wall time pass. What a target can do is said by its capabilities; a
test asks for a capability, never for a class (labgrid's protocols).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import NamedTuple

NS_PER_MS = 1_000_000

# Capability names: the one vocabulary of every target, test mark and fault. A test marked
# `needs(...)` is skipped, and a fault that needs one is skipped, where the target lacks it.
SERIAL = "serial"  # a byte bus to the motor controller(s)
PINS = "pins"  # the harness drives chip select, TX enable and heartbeat
PIN_EVENTS = "pin_events"  # the harness observes LEDs, TX pin and H-bridge
PLANT = "plant"  # the harness owns the motor plant (encoder, current sense, load steps)
DEBUG_VARS = "debug_vars"  # firmware variables readable by name
UART_FAULTS = "uart_faults"  # framing/parity/break errors on single bytes at the UART model
IRQ_HOLD = "irq_hold"  # an interrupt held off for a window (a long critical section)
MAIN_STALL = "main_stall"  # the main loop starved for a window (ISRs still run)
ANALOG = "analog"  # the harness drives the analog inputs (the current sense AN1) itself
VIRTUAL_TIME = "virtual_time"  # deterministic time, inputs placed to the nanosecond
PWM = "pwm"  # PWM duty changes observed
BENCH = "bench"  # the target runs the bus, plant and heartbeat itself (the engine)

ALL_CAPABILITIES = (SERIAL, PINS, PIN_EVENTS, PLANT, DEBUG_VARS, UART_FAULTS, IRQ_HOLD,
                    MAIN_STALL, VIRTUAL_TIME, PWM)

CAPABILITY_HELP = {
    SERIAL: "a serial byte bus to the motor controller",
    PINS: "driving chip select, TX enable and heartbeat pins",
    PIN_EVENTS: "observing LED, TX-pin and H-bridge pin changes",
    PLANT: "a harness-owned motor plant (encoder, current sense, load steps)",
    DEBUG_VARS: "reading firmware variables by name",
    UART_FAULTS: "injecting framing/parity/break errors at the UART model",
    IRQ_HOLD: "holding an interrupt off for a window (the UART FIFO overruns)",
    MAIN_STALL: "starving the main loop for a window (the layer-2 queue overflows)",
    ANALOG: "driving the current-sense input AN1 directly",
    VIRTUAL_TIME: "deterministic virtual time",
    PWM: "observing the PWM duty",
    BENCH: "a bench that runs its bus, plants and heartbeat itself in virtual time",
}


class CapabilityMissing(RuntimeError):
    """The target cannot do what was asked; the message says what and which target."""


class TargetError(RuntimeError):
    """The target failed (process died, port vanished and did not come back, ...)."""


class WireBytes(NamedTuple):
    """Bytes the supervisor puts on the shared RX wire from t_ns (every controller gets them)."""

    t_ns: int
    data: bytes


class UartFault(NamedTuple):
    """Bytes with line faults ("framing", "parity", "break", "" per byte) at one controller's
    UART model, from t_ns."""

    mc: int
    t_ns: int
    data: bytes
    flags: tuple[str, ...]


class PinLevel(NamedTuple):
    """A pin of one controller at a level from t_ns (TX pin: 1 driven, 0 three-state)."""

    t_ns: int
    mc: int
    pin: str
    level: int


class EncoderMotion(NamedTuple):
    """Encoder counts spread evenly over [t_ns, t_ns + duration_ns); channels "AB" normal,
    "A" channel B lost, "" no edges."""

    mc: int
    t_ns: int
    counts: int
    duration_ns: int
    channels: str = "AB"


class AnalogLevel(NamedTuple):
    """Volts on an ADC input of one controller from t_ns."""

    mc: int
    t_ns: int
    channel: int
    volts: float


class IrqHold(NamedTuple):
    """An interrupt of one controller held off during [t0_ns, t1_ns)."""

    mc: int
    irq: str
    t0_ns: int
    t1_ns: int


class TxChunk(NamedTuple):
    """Bytes a target sent, the first at t_ns; mc -1 when the sender is not known (a port)."""

    t_ns: int
    mc: int
    data: bytes


class DutyChange(NamedTuple):
    """A controller's PWM duty (0..1 of the high side) from t_ns."""

    t_ns: int
    mc: int
    duty: float


class TargetNote(NamedTuple):
    """A reset, a trap, a reconnection: something the target says (mc -1: the target).
    `late_ns` > 0: the real-time simulator ran that far behind the wall clock, so the bytes
    it took meanwhile entered its UART at slice times, not at their own (a late-input note)."""

    t_ns: int
    mc: int
    text: str
    late_ns: int = 0


@dataclass(slots=True)
class StepInputs:
    """Everything the rig applies to the board's inputs during one step."""

    wire: list[WireBytes] = field(default_factory=list)
    uart_faults: list[UartFault] = field(default_factory=list)
    pins: list[PinLevel] = field(default_factory=list)
    encoder: list[EncoderMotion] = field(default_factory=list)
    adc: list[AnalogLevel] = field(default_factory=list)
    hold_irq: list[IrqHold] = field(default_factory=list)

    def clear(self) -> None:
        """Empty every list (the rig reuses one object per step)."""
        self.wire.clear()
        self.uart_faults.clear()
        self.pins.clear()
        self.encoder.clear()
        self.adc.clear()
        self.hold_irq.clear()


@dataclass(slots=True)
class StepOutputs:
    """What the board did during one step, each item time-stamped."""

    tx: list[TxChunk] = field(default_factory=list)
    pins: list[PinLevel] = field(default_factory=list)
    pwm: list[DutyChange] = field(default_factory=list)
    notes: list[TargetNote] = field(default_factory=list)

    def clear(self) -> None:
        """Empty every list."""
        self.tx.clear()
        self.pins.clear()
        self.pwm.clear()
        self.notes.clear()


class Target(ABC):
    """A board (or boards) the rig runs against; subclasses implement the _hooks only."""

    #: registry name ("sim", "serial", "pty-sim")
    kind: str = ""
    #: what this target can do (capability names above)
    capabilities: frozenset[str] = frozenset()
    #: how long the supervisor waits for a reply: line time plus the board's latency
    #: (in virtual time nothing else delays a reply; a host OS and a USB adapter do)
    reply_timeout_ms: int = 5
    #: the receive timeout of the supervisor's decoder of the controllers' replies (None: the
    #: protocol's 5 ticks); a target in wall time stamps bytes when the host reads them, so a
    #: reply the host reads in two parts may look cut although the wire was not
    rx_timeout_ms: int | None = None

    def __init__(self) -> None:
        self._open = False
        self.mc_count = 1

    @property
    def description(self) -> str:
        """One line naming the target, for reports and skip reasons."""
        return self.kind

    @property
    def is_open(self) -> bool:
        """True between open() and close()."""
        return self._open

    def has(self, *caps: str) -> bool:
        """True when the target has every one of these capabilities."""
        return all(c in self.capabilities for c in caps)

    def require(self, *caps: str) -> None:
        """Raise CapabilityMissing naming the first capability this target lacks."""
        for c in caps:
            if c not in self.capabilities:
                raise CapabilityMissing(
                    f"target {self.description!r} lacks {c!r} ({CAPABILITY_HELP.get(c, c)})"
                )

    def open(self) -> None:
        """Start or connect the target (idempotent)."""
        if not self._open:
            self._open_target()
            self._open = True

    def close(self) -> None:
        """Stop or disconnect (idempotent; never raises for a target already gone)."""
        if self._open:
            self._open = False
            self._close_target()

    def __enter__(self) -> Target:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def now_ns(self) -> int:
        """The target's clock: virtual ns for a simulator, wall ns since open for a board."""
        return self._now_ns()

    def step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
        """Apply inputs, let time pass up to until_ns, append what happened to outputs."""
        if not self._open:
            raise TargetError(f"target {self.description!r} is not open")
        self._step(until_ns, inputs, outputs)

    def read_var(self, mc: int, name: str) -> int:
        """A firmware debug variable of one controller, by name."""
        self.require(DEBUG_VARS)
        return self._read_var(mc, name)

    # ------------------------------------------------------------ backend hooks

    @abstractmethod
    def _open_target(self) -> None: ...

    @abstractmethod
    def _close_target(self) -> None: ...

    @abstractmethod
    def _now_ns(self) -> int: ...

    @abstractmethod
    def _step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None: ...

    def _read_var(self, mc: int, name: str) -> int:
        raise CapabilityMissing(f"target {self.description!r} cannot read variables")
