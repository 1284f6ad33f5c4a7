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

from hil.engine.bench import Bench, NodeSpec
from hil.engine.process import SimCrashed, SimError
from hil.engine.session import BenchSession
from hil.sim import link as v1
from hil.targets.base import (
    DEBUG_VARS,
    IRQ_HOLD,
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
INPUT_PINS = {"chip_select": "cs", "tx_enable": "txen", "heartbeat": "heartbeat"}
FLAG_BITS = {"": 0, "framing": v1.FRAMING, "parity": v1.PARITY, "break": v1.BREAK}


class SteppedSim(Target):
    """`mcs` bare dsPID controllers on the engine, driven window by window."""

    kind = "stepped-sim"
    capabilities = frozenset({SERIAL, PINS, PIN_EVENTS, PLANT, DEBUG_VARS, UART_FAULTS,
                              IRQ_HOLD, VIRTUAL_TIME, PWM})

    def __init__(self, mcs: int = 1, *, firmware: str = "dspid", bench: str | Path | None = None,
                 timeout_s: float = 30.0) -> None:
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
            self.bench_file = Bench(name=f"{mcs} x {firmware} (stepped)", nodes=tuple(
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
        """'sim (2 x dspid, stepped)'."""
        return f"sim ({self.bench_file.name})"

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
        for w in inputs.wire:  # the shared RX wire: every controller hears it
            for node in nodes:
                node.uart_send(w.data, at=w.t_ns)
        for f in inputs.uart_faults:
            _check_mc(f.mc, n, "uart fault")
            nodes[f.mc].uart_send(f.data, [FLAG_BITS[x] for x in f.flags], at=f.t_ns)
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
        except SimCrashed as e:
            raise TargetError(str(e)) from e
        except SimError as e:
            raise TargetError(f"{self.description}: {e}") from e
        groups: list[tuple[int, int, bytearray]] = []  # consecutive bytes of one sender
        for b in out.bytes:
            if not 0 <= b.node < n:
                continue  # the host's own bytes
            if groups and groups[-1][1] == b.node:
                groups[-1][2].append(b.byte)
            else:
                groups.append((b.done_ns, b.node, bytearray((b.byte,))))
        outputs.tx.extend(TxChunk(t, mc, bytes(data)) for t, mc, data in groups)
        for p in out.pins:
            outputs.pins.append(PinLevel(p.t_ns, p.node, p.pin, 1 if p.state in (1, 3) else 0))
        for w in out.pwm:
            outputs.pwm.append(DutyChange(w.t_ns, w.node, w.duty))
        for note in out.notes:
            outputs.notes.append(TargetNote(note.t_ns, -1 if note.node is None else note.node,
                                            note.text))

    def _read_var(self, mc: int, name: str) -> int:
        assert self.session is not None
        _check_mc(mc, self.mc_count, "read_var")
        try:
            return self.session.nodes[mc].read_var(name)
        except SimCrashed as e:
            raise TargetError(str(e)) from e


def _check_mc(mc: int, n: int, what: str) -> None:
    if not 0 <= mc < n:
        raise ValueError(f"{what}: controller {mc} does not exist (the rig has {n})")
