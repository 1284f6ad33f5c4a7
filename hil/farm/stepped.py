"""The simulator behind the step interface, so a farm can serve it like any other target.

The `sim` target of hil/targets runs its bench itself (bus, plants and heartbeat inside the
engine) and so has no `_step`: the rig drives it with run(). A rig served over the farm is
reached through the one step interface (StepInputs in, StepOutputs out), so the server runs a
simulated rig as this adapter: bare dsPID controllers on the engine, no supervisor, plant or
heartbeat inside, every board input coming from the step's inputs and placed to the
nanosecond, each step running the engine up to `until_ns` in virtual time. The remote client
runs the rig's Python emulators (hil/emulators) around it, as for a real board, and the same
seed and inputs give the same bytes at the same ns.
"""

from __future__ import annotations

from pathlib import Path

from hil import pins
from hil.engine.bench import Bench, NodeSpec
from hil.engine.process import SimCrashed, SimError, SimKilled, SimTimeout
from hil.engine.session import BenchSession
from hil.sim import link as v1
from hil.targets.base import (
    ANALOG,
    DEBUG_VARS,
    IRQ_HOLD,
    MAIN_STALL,
    PIN_EVENTS,
    PINS,
    PLANT,
    PWM,
    SERIAL,
    UART_FAULTS,
    VIRTUAL_TIME,
    CapabilityMissing,
    DutyChange,
    PinLevel,
    StepInputs,
    StepOutputs,
    Target,
    TargetError,
    TargetNote,
    TxChunk,
)

# The rig's pin names (hil/emulators) -> the engine node's input names.
INPUT_PINS = {pins.CHIP_SELECT: pins.CS, pins.TX_ENABLE: pins.TXEN, pins.HEARTBEAT: pins.HEARTBEAT}
FLAG_BITS = {"": 0, "framing": v1.FRAMING, "parity": v1.PARITY, "break": v1.BREAK}


def flag_bits(name: str) -> int:
    """A byte's line-fault name ("framing", "framing+break", "") as the vmcu's flag bits."""
    try:
        return sum(FLAG_BITS[n] for n in name.split("+") if n)
    except KeyError:
        raise ValueError(f"line fault {name!r}: use framing, parity, break or several joined "
                         "with '+'") from None


class SimDied(TargetError):
    """The firmware crashed or hung in a step: `died` is "crash", "hang" or "killed" (the
    engine killed from outside), `t_ns` when it is known."""

    def __init__(self, message: str, died: str, t_ns: int | None) -> None:
        super().__init__(message)
        self.died = died
        self.t_ns = t_ns


def classify(exc: SimError) -> SimDied:
    """A failed engine run as a SimDied (what the fuzz campaign's drivers tell apart)."""
    if isinstance(exc, SimKilled):
        return SimDied(str(exc).splitlines()[0], "killed", None)
    if isinstance(exc, SimTimeout):
        return SimDied(str(exc).splitlines()[0], "hang", None)
    if isinstance(exc, SimCrashed):
        last = exc.last
        kind = "hang" if isinstance(last, v1.Hang) or exc.status == 4 else "crash"
        tail = exc.stderr_tail.strip().splitlines()[-8:]
        return SimDied("; ".join([str(exc).splitlines()[0], *tail]), kind,
                       getattr(last, "t_ns", None))
    return SimDied(str(exc), "crash", None)


class SteppedSim(Target):
    """`mcs` bare dsPID controllers on the engine, driven window by window."""

    kind = "stepped-sim"
    capabilities = frozenset({SERIAL, PINS, PIN_EVENTS, PLANT, ANALOG, DEBUG_VARS, UART_FAULTS,
                              IRQ_HOLD, MAIN_STALL, VIRTUAL_TIME, PWM})

    def __init__(self, mcs: int = 1, *, firmware: str = "dspid", bench: str | Path | None = None,
                 timeout_s: float = 30.0, timing: str = "") -> None:
        super().__init__()
        if bench is not None:
            b = Bench.load(bench)
            if b.buses or b.host or b.heartbeat or b.plants:
                raise ValueError(
                    f"bench {b.name!r}: a served simulated rig takes its bus, heartbeat and "
                    "plant from the client's rig, so its bench file must list nodes only "
                    "(no [bus], [host], [heartbeat] or [plant] tables)")
            self.bench_file: Bench = b
            mcs = len(b.nodes)
        else:
            if not 1 <= mcs <= 4:
                raise ValueError(f"mcs = {mcs}: a simulated rig has 1 to 4 motor controllers")
            if timing not in ("", "zero", "timed"):
                raise ValueError(f"timing {timing!r}: use zero or timed (docs/vmcu.md)")
            self.bench_file = Bench(name=f"{mcs} x {firmware}", nodes=tuple(
                NodeSpec(f"mc{i + 1}", firmware, 0, {}, timing) if timing else
                NodeSpec(f"mc{i + 1}", firmware) for i in range(mcs)))
        if not 1 <= len(self.bench_file.nodes) <= 4:
            raise ValueError(f"bench {self.bench_file.name!r}: 1 to 4 nodes, not "
                             f"{len(self.bench_file.nodes)}")
        self.mc_count = len(self.bench_file.nodes)
        self.firmware = firmware
        self.timeout_s = timeout_s
        self.session: BenchSession | None = None

    @property
    def description(self) -> str:
        """'sim (2 x dspid, timed)'."""
        return f"sim ({self.bench_file.name}, {self.timing})"

    @property
    def timing(self) -> str:
        """The vmcu's time mode of the first node ("zero" or "timed")."""
        return self.bench_file.nodes[0].timing

    def _open_target(self) -> None:
        try:
            self.session = BenchSession.start(self.bench_file, timeout_s=self.timeout_s)
        except SimError as e:
            raise TargetError(f"{self.description}: {e}") from e

    def _close_target(self) -> None:
        if self.session is not None:
            self.session.close()
            self.session = None

    def _now_ns(self) -> int:
        return self.session.now_ns if self.session is not None else 0

    def _step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
        s = self.session
        assert s is not None
        nodes = s.nodes
        n = len(nodes)
        # Bytes on the RX wire go out back to back in the order they are queued, so plain
        # and faulted bytes are queued together in time order (a stable sort: equal times
        # keep plain before faulted).
        sends = sorted([(w.t_ns, -1, w.data, None) for w in inputs.wire]
                       + [(f.t_ns, f.mc, f.data, f.flags) for f in inputs.uart_faults],
                       key=lambda x: x[0])
        for t_ns, mc, data, flags in sends:
            if flags is None:  # the shared RX wire: every controller hears it
                for node in nodes:
                    node.uart_send(data, at=t_ns)
            else:
                _check_mc(mc, n, "uart fault")
                nodes[mc].uart_send(data, [flag_bits(x) for x in flags], at=t_ns)
        for p in inputs.pins:
            _check_mc(p.mc, n, f"pin {p.pin}")
            nodes[p.mc].set_pin(INPUT_PINS.get(p.pin, p.pin), p.level, at=p.t_ns)
        for e in inputs.encoder:
            _check_mc(e.mc, n, "encoder")
            if e.channels != "AB":
                raise CapabilityMissing(
                    f"{self.description}: encoder channels {e.channels!r}: a served "
                    "simulated rig moves both channels (AB) only")
            nodes[e.mc].encoder_segment(e.counts, e.duration_ns, at=e.t_ns)
        for a in inputs.adc:
            _check_mc(a.mc, n, "analog input")
            nodes[a.mc].adc_volts(a.channel, a.volts, at=a.t_ns)
        for h in inputs.hold_irq:
            _check_mc(h.mc, n, "interrupt hold")
            nodes[h.mc].hold_irq(h.irq, h.t0_ns, h.t1_ns)
        try:
            out = s.run_until(until_ns, None, 0, keep=False)
        except SimError as e:
            raise classify(e) from e
        # one chunk per byte, each at its own time (a fuzz oracle checks reply timing)
        outputs.tx.extend(TxChunk(b.done_ns, b.node, bytes((b.byte,))) for b in out.bytes
                          if 0 <= b.node < n)
        for rec in out.pins:
            outputs.pins.append(PinLevel(rec.t_ns, rec.node, rec.pin,
                                         1 if rec.state in (1, 3) else 0))
        for w in out.pwm:
            outputs.pwm.append(DutyChange(w.t_ns, w.node, w.duty))
        for note in out.notes:
            outputs.notes.append(TargetNote(note.t_ns, -1 if note.node is None else note.node,
                                            note.text))

    def hold_main(self, mc: int, t0_ns: int, t1_ns: int) -> None:
        """Starve a controller's main loop during [t0, t1) (applied with the next step)."""
        self._node(mc, "main stall").hold_main(t0_ns, t1_ns)

    def _node(self, mc: int, what: str):
        """Controller `mc`'s node of the open session (ValueError naming `what` if none)."""
        assert self.session is not None
        _check_mc(mc, self.mc_count, what)
        return self.session.nodes[mc]

    def _read_var(self, mc: int, name: str) -> int:
        try:
            return self._node(mc, "read_var").read_var(name)
        except SimCrashed as e:
            raise TargetError(str(e)) from e

    def read_sfr(self, mc: int, name: str) -> int:
        """A register (or REG.FIELD) of one controller, read without side effects (the
        bring-up's light sensor reads the LED latch LATE at power-on: docs/farm.md)."""
        try:
            return self._node(mc, "read_sfr").read_sfr(name)
        except SimCrashed as e:
            raise TargetError(str(e)) from e


def _check_mc(mc: int, n: int, what: str) -> None:
    if not 0 <= mc < n:
        raise ValueError(f"{what}: controller {mc} does not exist (the rig has {n})")
