"""A bench running on the engine: the harness's handle on its time and its nodes.

    with BenchSession.start(Bench.single("probe")) as s:
        mcu = s.node("mcu")
        mcu.uart_send(b"hi")                # inputs are queued ...
        s.run_for(5_000_000)                # ... and go out with the next run
        mcu.uart_bytes(), mcu.read_var("rx_count")

Node inputs are control-link v1 requests (hil/sim/link.py) addressed to one node; node
outputs come back as the v1 event objects (UartTx, PinChange, PwmChange, Trap, Hang), so a
test of one MCU reads the same whether it runs alone or on a bench of three.

A bench with a [robot] has its true pose recorded by the engine (`poses`, every record_ms),
answers `pose()` at once, and takes obstacles (`place_obstacle`, `clear_obstacles`) that the
robot's obstacle sensor sees from the next 1 ms window on (docs/engine.md, "The robot").

A bench with [[mcemu]] emulators has a handle per emulator (`session.emulator("mc1")`): its
state now, the bytes it sent, and the test hooks (a reply delay, replies dropped or
corrupted, a wheel-speed scale error, silence), which go out with the next run
(docs/engine.md, "Motor-controller emulators").
"""

from __future__ import annotations

import builtins
import math
from pathlib import Path

from hil.engine import link
from hil.engine.bench import Bench, BenchError, arrival_from_env, with_arrival
from hil.engine.link import McEmuState, Outputs, Pose, Sync
from hil.engine.process import (
    DEFAULT_TIMEOUT_S,
    EngineProcess,
    SimCrashed,
    SimError,
    SimLinkError,
    node_object,
)
from hil.engine.torn import TornAccess, symbolize
from hil.plant import PlantParams
from hil.sim import link as v1
from hil.sim.link import Hello, PinChange, PwmChange, Trap, UartTx
from protocol import BAUD, HEARTBEAT_PERIOD_US

DEFAULT_BAUD = BAUD
STATE_NAMES = v1.PIN_STATES


class NodeHandle:
    """One node of a running bench: its inputs (queued until the next run) and what it did."""

    def __init__(self, session: BenchSession | None, index: int, name: str, firmware: str,
                 info: link.NodeInfo) -> None:
        self._session = session  # None while BenchSession.start builds the bench
        self.index = index
        self.name = name
        self.firmware = firmware
        self.info = info
        self._events: list = []
        self._pins: dict[str, str] = {}
        self._pending: list[Outputs] = []  # runs whose records are not turned into events yet
        self.died: SimCrashed | None = None
        self.object_path: Path = Path(firmware)  # the node's object, to name torn-access sites

    def __repr__(self) -> str:
        return f"<NodeHandle {self.name} ({self.firmware})>"

    @property
    def session(self) -> BenchSession:
        """The bench session this node belongs to."""
        if self._session is None:
            raise SimError(f"node {self.name}: its bench has not started yet")
        return self._session

    @session.setter
    def session(self, session: BenchSession) -> None:
        self._session = session

    @property
    def hello(self) -> Hello:
        """Who it is: link version, Fcy, device, firmware, board."""
        return Hello(link.LINK_VERSION, self.info.fcy_hz, self.info.device, self.firmware,
                     self.info.board)

    @property
    def now_ns(self) -> int:
        """The bench's virtual time."""
        return self.session.now_ns

    def _at(self, at: int | None) -> int:
        return self.session.now_ns if at is None else at

    def request(self, v1_frame: bytes) -> None:
        """Queue a control-link v1 request for this node."""
        self.session.engine.queue(link.node_request(self.index, v1_frame))

    # ------------------------------------------------------------------ inputs

    def set_pin(self, name: str, level: int, at: int | None = None) -> None:
        """Drive a board input (heartbeat, txen, cs, or a pin like RB2) from `at` (ns)."""
        self.request(v1.set_pin(self._at(at), name, level))

    def heartbeat(self, at: int | None = None, width_ns: int = 20_000) -> None:
        """One heartbeat pulse on INT0."""
        self.request(v1.pulse(self._at(at), "heartbeat", width_ns))

    def heartbeat_every(self, period_ns: int = HEARTBEAT_PERIOD_US * 1000, width_ns: int = 20_000,
                        at: int | None = None) -> None:
        """From `at`, a heartbeat pulse every period_ns, generated inside the node; period 0
        stops it at `at` (a later call restarts it)."""
        self.request(v1.periodic(self._at(at), "heartbeat", period_ns, width_ns))

    def pulse(self, name: str, width_ns: int, at: int | None = None) -> None:
        """A high pulse on any board input."""
        self.request(v1.pulse(self._at(at), name, width_ns))

    def encoder_segment(self, counts: int, duration_ns: int, at: int | None = None) -> None:
        """Encoder motion: counts (4x, signed) spread evenly over duration_ns."""
        self.request(v1.encoder(self._at(at), counts, duration_ns))

    def adc_volts(self, name: str | int, volts: float, at: int | None = None) -> None:
        """An analog input: 'AN1' (or 1), 'VREF+', 'VREF-', 'AVDD'."""
        n = f"AN{name}" if isinstance(name, int) else name
        self.request(v1.analog(self._at(at), n, volts))

    def uart_send(self, data: bytes, flags: bytes | list[int] | None = None,
                  at: int | None = None, baud: int = DEFAULT_BAUD) -> None:
        """Bytes on UART1's RX wire from `at`, back to back at `baud`, with per-byte flags
        (v1.FRAMING, v1.PARITY, v1.BREAK)."""
        fl = bytes(flags) if flags is not None else None
        for i in range(0, len(data), 2048):
            part = data[i: i + 2048]
            pf = fl[i: i + 2048] if fl is not None else None
            self.request(v1.uart_rx(self._at(at), part, pf, baud))

    def hold_irq(self, name: str, t0_ns: int, t1_ns: int) -> None:
        """Hold the named interrupt ('U1RX' or '_U1RXInterrupt') off during [t0, t1)."""
        self.request(v1.hold_irq(t0_ns, t1_ns, name))

    def hold_main(self, t0_ns: int, t1_ns: int) -> None:
        """Stall the firmware's main loop during [t0, t1): ISRs run, Idle() does not return."""
        self.request(v1.hold_main(t0_ns, t1_ns))

    def reset(self, cause: str = "mclr", at: int | None = None) -> None:
        """Reset the MCU in place at `at`: 'mclr' (the MCLR pin), 'bor' (a brown-out) or
        'por' (a power cycle). The firmware starts again; a Reset event reports it."""
        self.request(v1.reset(self._at(at), cause))

    def set_timing(self, timed: bool = True, costs: v1.Costs | None = None,
                   seed: int = 0) -> None:
        """The zero-time or the timed mode (docs/vmcu.md "Time"), from the next run on."""
        self.request(v1.timing(timed, costs, seed))

    @property
    def resets(self) -> list:
        """Every reset of this MCU so far (v1.Reset events)."""
        return [e for e in self.events if isinstance(e, v1.Reset)]

    @property
    def torn(self) -> list:
        """Every torn access the timed vmcu found on this MCU so far (v1.Torn events)."""
        return [e for e in self.events if isinstance(e, v1.Torn)]

    # ------------------------------------------------------------------ reads

    def _read(self, frame: bytes, answer: int):
        s = self.session
        s.check_alive(self)
        obj, out = s.engine.exchange(link.node_request(self.index, frame), link.NODE_OUT)
        # The answer frame came with the requests queued before it: errors first.
        for node, kind, payload in out.node_frames:
            if node != self.index:
                continue
            if kind == v1.ERROR:
                raise SimLinkError(payload[0], payload[1:].decode(errors="replace"))
            if kind == answer:
                return v1.decode(kind, payload)
        if out.errors:
            raise SimLinkError(out.errors[0].code, out.errors[0].text)
        raise SimError(f"{self.name}: no answer to a read")

    def read_var(self, name: str) -> int:
        """A firmware variable by its debug_vars[] name."""
        return self._read(v1.read_var(name), v1.VAR).value

    def stats(self) -> dict[str, int]:
        """The vmcu's counters (cycles, idle_cycles, isr_calls, preemptions, resets,
        sfr_accesses, events) and the CPU load they give (load: 0..1, the share of the
        cycles not slept in Idle())."""
        st = dict(self._read(v1.read_stats(), v1.STATS))
        st["load"] = 1 - st["idle_cycles"] / st["cycles"] if st["cycles"] else 0.0
        return st

    def read_sfr(self, name: str) -> int:
        """A register ('U1STA') or field ('U1STA.OERR') now, without side effects."""
        return self._read(v1.read_sfr(name), v1.SFR).value

    # ------------------------------------------------------------------ outputs

    def uart_bytes(self, since_ns: int = 0) -> builtins.bytes:
        """Every byte this node transmitted (at or after since_ns)."""
        return bytes(e.byte for e in self.events if isinstance(e, UartTx) and e.t_ns >= since_ns)

    def pwm(self) -> list[PwmChange]:
        """Every PWM change so far."""
        return [e for e in self.events if isinstance(e, PwmChange)]

    @property
    def events(self) -> list:
        """Every output so far as v1 event objects (UartTx, PinChange, PwmChange, Trap, Hang);
        a list the caller may clear."""
        if self._pending:
            for out in self._pending:
                self._convert(out)
            self._pending.clear()
        return self._events

    @property
    def pins(self) -> dict[str, str]:
        """The last state of every observed output pin ("0", "1", "z", "driven")."""
        self.events  # noqa: B018 - brings the states up to date
        return self._pins

    def take(self, out: Outputs) -> None:
        """Keep one exchange's outputs; they become events when someone looks."""
        self._pending.append(out)

    def events_of(self, out: Outputs) -> list:
        """This node's events of one exchange (after the earlier ones)."""
        self.events  # noqa: B018
        before = len(self._events)
        self._convert(out)
        return self._events[before:]

    def _convert(self, out: Outputs) -> None:
        i = self.index
        got: list = []
        for b in out.bytes:
            if b.node == i:
                got.append((b.done_ns, 0, UartTx(b.done_ns, 1 if b.bus != link.NO_BUS
                                                 else b.sender, b.byte)))
        for p in out.pins:
            if p.node == i:
                value = STATE_NAMES[p.state & 3]
                self._pins[p.pin] = value
                got.append((p.t_ns, 1, PinChange(p.t_ns, p.pin, value)))
        for w in out.pwm:
            if w.node == i:
                got.append((w.t_ns, 2, PwmChange(w.t_ns, w.channel, w.flags, w.pdc, w.ptper)))
        for node, kind, payload in out.node_frames:
            if node == i and kind in (v1.TRAP, v1.HANG, v1.RESET_EVENT, v1.TORN):
                ev = v1.decode(kind, payload)
                if isinstance(ev, Trap | v1.Hang | v1.Reset | v1.Torn):
                    got.append((ev.t_ns, 3, ev))
        got.sort(key=lambda x: (x[0], x[1]))
        self._events.extend(g[2] for g in got)


class EmulatorHandle:
    """A motor-controller emulator of a running bench: its state, its bytes, its hooks.

    The hooks are queued and take effect when the next run starts (the engine's time now)."""

    def __init__(self, session: BenchSession, index: int, name: str) -> None:
        self.session = session
        self.index = index
        self.name = name
        self._bytes: list[link.BusByte] = []
        self._pending: list[Outputs] = []

    def __repr__(self) -> str:
        return f"<EmulatorHandle {self.name}>"

    def state(self) -> McEmuState:
        """Its state now (ID, setpoint, speed, counts, status, hook counters, ...)."""
        obj, _out = self.session.engine.exchange(link.mcemu_query(self.index), link.MCEMU_INFO)
        if not isinstance(obj, McEmuState):
            raise SimError(f"{self.name}: the engine answered a state query with {obj!r}")
        return obj

    @property
    def id(self) -> str:
        """The ID it answers to now ('9' until the supervisor assigns one)."""
        return chr(self.state().id)

    def _ctl(self, op: int, value: int = 0, real: float = 0.0) -> None:
        self.session.engine.queue(link.mcemu_ctl(self.index, op, value, real))

    def set_reply_delay(self, delay_ns: int) -> None:
        """Every reply from now on is ready delay_ns later than usual (0: as usual)."""
        if delay_ns < 0:
            raise ValueError(f"reply delay {delay_ns} ns: must be >= 0")
        self._ctl(link.CTL_DELAY, int(delay_ns))

    def drop_replies(self, n: int = 1) -> None:
        """The next n replies are not sent (the supervisor times out); 0 cancels."""
        if n < 0:
            raise ValueError(f"drop_replies({n}): n >= 0")
        self._ctl(link.CTL_DROP, int(n))

    def corrupt_checksum(self, n: int = 1) -> None:
        """The next n replies go out with their checksum byte off by one; 0 cancels."""
        if n < 0:
            raise ValueError(f"corrupt_checksum({n}): n >= 0")
        self._ctl(link.CTL_CORRUPT, int(n))

    def set_speed_scale(self, scale: float) -> None:
        """The wheel really moves `scale` times what its encoder reports (1.0: exact), from
        the next 1 ms window on: the counts and speeds it reports do not change, the truth
        does."""
        if not (math.isfinite(scale) and scale >= 0):
            raise ValueError(f"speed scale {scale!r}: a finite number >= 0")
        self._ctl(link.CTL_SCALE, 0, float(scale))

    def mute(self, on: bool = True) -> None:
        """Stop answering entirely (no reply, TX three-state), or answer again; replies that
        were waiting are discarded."""
        self._ctl(link.CTL_MUTE, 1 if on else 0)

    def take(self, out: Outputs) -> None:
        """Keep one exchange's outputs (its bytes are picked out when someone looks)."""
        self._pending.append(out)

    @property
    def bytes(self) -> list[link.BusByte]:
        """Every byte it put on the return wire so far."""
        node = link.EMU_NODE + self.index
        for out in self._pending:
            self._bytes.extend(b for b in out.bytes if b.node == node and b.bus != link.NO_BUS)
        self._pending.clear()
        return self._bytes

    def uart_bytes(self, since_ns: int = 0) -> builtins.bytes:
        """The bytes it sent (those that started at or after since_ns)."""
        return bytes(b.byte for b in self.bytes if b.start_ns >= since_ns)


class BenchSession:
    """A bench started on an engine process."""

    def __init__(self, bench: Bench, engine: EngineProcess, nodes: list[NodeHandle],
                 start: Outputs, on_torn: str = "raise") -> None:
        self.bench = bench
        self.engine = engine
        self.nodes = nodes
        # A torn access (docs/vmcu.md "Torn accesses"): "raise" TornAccess from the run that
        # found it, or "record" it in the node's events only.
        self.on_torn = on_torn
        self.start_outputs = start
        self.last_sync: Sync | None = None
        self.obstacles: list[tuple[float, float, float]] = []  # as placed, (x, y, r) mm
        self._pose_chunks: list[bytes] = []  # the pose records as the engine packed them
        self._poses: list[Pose] = []
        self._poses_unpacked = 0  # chunks already in _poses
        self.emulators = [EmulatorHandle(self, i, m.name) for i, m in enumerate(bench.mcemus)]
        self._keep_poses(start)
        for m in self.emulators:
            m.take(start)

    @classmethod
    def start(cls, bench: Bench, *, timeout_s: float = DEFAULT_TIMEOUT_S,
              observe_plants: bool = False, on_torn: str = "raise") -> BenchSession:
        """Spawn an engine, build the bench on it and power it on. A torn access the timed
        vmcu finds raises TornAccess from the run (on_torn "raise"), or is only recorded in
        the node's events ("record")."""
        if on_torn not in ("raise", "record"):
            raise ValueError(f"on_torn={on_torn!r}: 'raise' or 'record'")
        bench.check()
        arrival = arrival_from_env()
        eng = EngineProcess.spawn(timeout_s=timeout_s)
        try:
            handles = []
            for i, spec in enumerate(bench.nodes):
                info = eng.add_node(spec.name, spec.firmware, spec.fcy_hz, spec.timing)
                h = NodeHandle(None, i, spec.name, spec.firmware, info)
                h.object_path = node_object(spec.firmware, spec.timing)
                handles.append(h)
            for i, spec in enumerate(bench.nodes):
                for pin, level in spec.presets.items():
                    eng.queue(link.preset(i, pin, level))
            _wire(bench, eng)
            eng.queue(link.observe(observe_plants))
            if bench.quantum_ns:
                eng.queue(link.quantum(bench.quantum_ns))
            out = eng.start()
            _board_faults(bench, eng)
            # The time model, before the first run starts the firmware (docs/vmcu.md "Time"),
            # with $HIL_ARRIVAL's interrupt-arrival fuzzing where a timed node has none.
            for i, spec in enumerate(bench.nodes):
                spec = with_arrival(spec, i, arrival)
                eng.queue(link.node_request(i, v1.timing(
                    spec.timing == "timed", v1.Costs(**spec.costs), spec.timing_seed)))
        except BaseException:
            eng.kill()
            raise
        s = cls(bench, eng, handles, out, on_torn)
        for h in handles:
            h.session = s
            h.take(out)
        s._died(out, None)
        return s

    # ------------------------------------------------------------------ time

    @property
    def now_ns(self) -> int:
        """Virtual time: every node has run every event at or before it."""
        return self.engine.now_ns

    def node(self, name: str | int) -> NodeHandle:
        """A node by name or index."""
        if isinstance(name, int):
            return self.nodes[name]
        for h in self.nodes:
            if h.name == name:
                return h
        raise BenchError(f"no node {name!r} in {self.bench.name}")

    def emulator(self, name: str | int) -> EmulatorHandle:
        """A motor-controller emulator by name or index."""
        if isinstance(name, int):
            return self.emulators[name]
        for m in self.emulators:
            if m.name == name:
                return m
        raise BenchError(f"no emulator {name!r} in {self.bench.name}; emulators: "
                         f"{', '.join(m.name for m in self.emulators) or 'none'}")

    def check_alive(self, node: NodeHandle | None = None) -> None:
        """Raise the SimCrashed of a node that died earlier."""
        for h in (node,) if node is not None else self.nodes:
            if h.died is not None:
                raise h.died

    def run_until(self, t_ns: int, conds: list[bytes] | None = None, check_ns: int = 0,
                  *, keep: bool = True) -> Outputs:
        """Run to t_ns (everything at or before it happens), or until a condition holds at a
        multiple of check_ns; the outputs (kept for the nodes' event lists unless keep is
        False). SimCrashed if a node died."""
        self.check_alive()
        out, sync = self.engine.run(t_ns, check_ns, conds)
        self.last_sync = sync
        self._keep_poses(out)
        if keep:
            for h in self.nodes:
                h.take(out)
            for m in self.emulators:
                m.take(out)
        self._died(out, sync)
        self._torn(out)
        return out

    def run_for(self, dt_ns: int, **kw) -> Outputs:
        """Run dt_ns more."""
        return self.run_until(self.now_ns + dt_ns, **kw)

    def _died(self, out: Outputs, sync: Sync | None) -> None:
        fatal: dict[int, SimCrashed | None] = {}
        for node, kind, payload in out.node_frames:
            if kind in (v1.TRAP, v1.HANG):
                last = v1.decode(kind, payload)
                status = 3 if isinstance(last, Trap) else 4
                fatal[node] = SimCrashed(status, self.engine.stderr_tail(), last,
                                         self.nodes[node].name)
            elif kind == v1.RESET_EVENT:
                fatal[node] = None  # the trap reset the device, which runs on
        for node, crash in fatal.items():
            if crash is not None:
                self.nodes[node].died = crash
        if sync is None or sync.reason == link.SYNC_DIED:
            self.check_alive()

    def _torn(self, out: Outputs) -> None:
        if self.on_torn != "raise":
            return
        found: dict[int, list[str]] = {}
        for node, kind, payload in out.node_frames:
            if kind == v1.TORN:
                ev = v1.decode(kind, payload)
                if isinstance(ev, v1.Torn):
                    h = self.nodes[node]
                    found.setdefault(node, []).append(symbolize(ev.text, h.object_path))
        for node, texts in found.items():
            raise TornAccess(self.nodes[node].name, texts)

    # ------------------------------------------------------------------ the robot

    def _keep_poses(self, out: Outputs) -> None:
        if out.count(link.POSES):
            self._pose_chunks.append(out.raw(link.POSES))

    def _need_robot(self, what: str) -> None:
        if self.bench.robot is None:
            raise BenchError(f"{what}: bench {self.bench.name!r} has no [robot]")

    @property
    def poses(self) -> list[Pose]:
        """Every pose record of the robot so far, one per record_ms: the record of time t is
        made as the window at t starts, so a run to T brings those before T (the pose at T
        itself: pose()). Unpacked when first read."""
        chunks = self._pose_chunks
        for raw in chunks[self._poses_unpacked:]:
            self._poses.extend(link.unpack_poses(raw))
        self._poses_unpacked = len(chunks)
        return self._poses

    def pose_bytes(self) -> bytes:
        """The pose records so far exactly as the engine packed them (for comparing runs)."""
        return b"".join(self._pose_chunks)

    def pose(self) -> Pose:
        """The robot's pose now: at the end of the last 1 ms window run (t_ns says when)."""
        self._need_robot("pose()")
        self.check_alive()
        obj, _out = self.engine.exchange(link.pose_query(), link.POSE_INFO)
        if not isinstance(obj, Pose):
            raise SimError(f"the engine answered a pose query with {obj!r}")
        return obj

    def place_obstacle(self, x_mm: float, y_mm: float, r_mm: float) -> None:
        """A circular obstacle (centre and radius in mm, in the world frame: the start frame
        for a start pose of 0, 0, 0), seen by the obstacle sensor from the next window on; it
        goes out with the next run."""
        self._need_robot("place_obstacle()")
        x, y, r = float(x_mm), float(y_mm), float(r_mm)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(r) and r > 0):
            raise ValueError(f"obstacle ({x_mm}, {y_mm}, r {r_mm}): finite, with r > 0 (mm)")
        self.engine.queue(link.obstacle_add(x, y, r))
        self.obstacles.append((x, y, r))

    def clear_obstacles(self) -> None:
        """No obstacle any more, from the next window on."""
        self._need_robot("clear_obstacles()")
        self.engine.queue(link.obstacle_clear())
        self.obstacles.clear()

    # ------------------------------------------------------------------ end

    def close(self) -> int:
        """QUIT; the exit status (a node's trap/hang status if one died, for one node)."""
        status = self.engine.close()
        dead = [h.died.status for h in self.nodes if h.died is not None]
        if status == 0 and dead and len(self.nodes) == 1:
            return dead[0]
        return status

    def __enter__(self) -> BenchSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def plant_params(spec) -> PlantParams:
    """The parameters of a PlantSpec, its load resistor applied."""
    p = PlantParams.load(spec.params)
    if spec.sense_gain != 1.0:
        p.volts_per_amp *= spec.sense_gain
    if spec.load_ohms is None:
        p.load_resistance_ohm = None
    elif not math.isnan(spec.load_ohms):
        p.load_resistance_ohm = float(spec.load_ohms)
    return p


def _board_faults(bench: Bench, eng: EngineProcess) -> None:
    """The bench's board faults (docs/engine.md "Board faults"), from window 0: queued after
    START, before the first run."""
    if bench.host is not None:
        bus = next(b for b in bench.buses if b.name == bench.host.bus)
        for line, slave in enumerate(bus.slaves):
            if slave.rx_drop_ppm:
                eng.queue(link.line_fault(line, slave.rx_drop_ppm, slave.rx_drop_seed))
    encoder = {"swapped": link.PLANT_ENCODER_REVERSED, "lost_a": link.PLANT_LOSE_A}
    for p in bench.plants:
        node = bench.node_index(p.node)
        if p.encoder in encoder:
            eng.queue(link.plant_fault(node, encoder[p.encoder], 0))
        if p.motor_leads == "reversed":
            eng.queue(link.plant_fault(node, link.PLANT_MOTOR_REVERSED, 0))


def _wire(bench: Bench, eng: EngineProcess) -> None:
    """Send the bench's wiring and components to the engine."""

    def idx(name: str) -> int:
        """A node's index, or EMU_REF | an emulator's (NET sinks, ROBOT wheels)."""
        emu = bench.emulator_index(name)
        return link.EMU_REF | emu if emu is not None else bench.node_index(name)

    bus_index = {}
    for k, b in enumerate(bench.buses):
        bus_index[b.name] = k
        master = link.HOST_MASTER if b.master == "host" else idx(b.master)
        eng.queue(link.bus(b.baud, master, b.master_uart,
                           [(idx(s.node), s.uart, s.tx_pin) for s in b.slaves]))
    # After the buses (each joins one, after its node slaves) and before the nets (which
    # drive the emulators' inputs) and the robot (which may take its wheels).
    for m in bench.mcemus:
        eng.queue(link.mcemu(
            bus_index[m.bus], m.name, start_id=ord(m.start_id), wait_for_cs=m.wait_for_cs,
            hb_lost_ms=m.heartbeat_lost_ms, latency_ns=round(m.reply_latency_us * 1000),
            accel_mm_s2=m.accel_mm_s2, decel_mm_s2=m.decel_mm_s2, mm_per_count=m.mm_per_count,
            wheel_diameter_mm=m.wheel_diameter_mm, current_offset_ma=m.current_offset_ma,
            current_ma_per_mm_s=m.current_ma_per_mm_s))
    if bench.host is not None:
        h = bench.host
        bus = bench.buses[bus_index[h.bus]]
        eng.queue(link.host(bus_index[h.bus], reply_timeout_ms=h.reply_timeout_ms,
                            turnaround_ns=h.turnaround_us * 1000,
                            guard_ns=h.enable_guard_us * 1000, poll_period_ms=h.poll_period_ms,
                            lines=[(h.chip_select, h.tx_enable)] * len(bus.slaves)))
    if bench.heartbeat is not None:
        hb = bench.heartbeat
        eng.queue(link.heartbeat(hb.period_us * 1000, hb.width_us * 1000, hb.jitter_ns, hb.seed,
                                 [(idx(n), hb.pin) for n in hb.nodes]))
    for p in bench.plants:
        eng.queue(link.plant(idx(p.node), plant_params(p), pwm_channel=p.pwm_channel,
                             encoder_channel=p.encoder_channel, adc_channel=p.adc_channel,
                             hbridge=p.hbridge))
    for net in bench.nets:
        src, _, pin = net.source.partition(".")
        eng.queue(link.net(idx(src), pin, [(idx(n), p) for n, _, p in
                                           (s.partition(".") for s in net.sinks)]))
    if bench.robot is not None:  # after the plants (or emulators): it is made of two of them
        r = bench.robot
        rp = r.resolved()
        x0, y0, theta0_deg = r.start
        sensor = r.sensor_node if r.sensor else None
        eng.queue(link.robot(
            idx(r.left), idx(r.right), wheel_diameter_left_mm=rp.wheel_diameter_left_mm,
            wheel_diameter_right_mm=rp.wheel_diameter_right_mm, wheelbase_mm=rp.wheelbase_mm,
            slip_sigma=rp.slip_sigma, floor_sigma_mm=rp.floor_sigma_mm, seed=rp.seed,
            record_ms=r.record_ms, start=(x0, y0, math.radians(theta0_deg)),
            sensor_node=idx(sensor) if sensor is not None else None, sensor_pin=r.sensor_pin,
            sensor_range_mm=rp.sensor_range_mm, sensor_offset_mm=rp.sensor_offset_mm,
            sensor_half_angle_rad=math.radians(rp.sensor_half_angle_deg)))
    # Errors in the wiring come back with START.
