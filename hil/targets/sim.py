"""The simulator target: a bench of motor controllers on the engine (docs/engine.md).

By default the bench is the dsNavCon motor-controller bus: `mcs` dsPID firmwares on the
virtual dsPIC30F, the engine's supervisor emulator on their shared UART, the 1 ms heartbeat
and a plant per controller; or any bench file (fixtures/benches/*.toml). Everything in the
millisecond loop runs in C in virtual time; the harness hands the engine what to do (a
request to send, a pin to drive, a fault) and runs it for a window or until a condition the
engine evaluates (a transaction done, a pin state), then reads what happened in bulk. The
same inputs give the same bytes at the same ns.

The rig sees the bench's bus, plants and heartbeat through the proxies of engine_bus.py and
engine_plant.py, with the interface of the Python emulators it uses for a real board.
"""

from __future__ import annotations

from pathlib import Path

from hil.emulators.heartbeat import Heartbeat
from hil.engine import link
from hil.engine.bench import DEFAULT_TIMING, TIMINGS, Bench, BenchError
from hil.engine.conditions import Condition, TxnDone
from hil.engine.link import Outputs
from hil.engine.process import SimCrashed, SimError, build_dir
from hil.engine.session import BenchSession, NodeHandle, plant_params
from hil.targets.base import (
    ALL_CAPABILITIES,
    ANALOG,
    BENCH,
    PLANT,
    CapabilityMissing,
    Target,
    TargetError,
)
from hil.targets.engine_bus import EngineBus
from hil.targets.engine_plant import EngineHeartbeat, EnginePlant
from hil.targets.observer import Observers

DEFAULT_FIRMWARE = "dspid"
NS_PER_MS = 1_000_000

__all__ = ["DEFAULT_FIRMWARE", "SimTarget", "build_dir"]


class SimTarget(Target):
    """Motor controllers on the bench engine."""

    kind = "sim"

    def __init__(self, mcs: int = 2, *, bench: Bench | str | Path | None = None,
                 firmware: str = DEFAULT_FIRMWARE, seed: int = 1, timeout_s: float = 30.0,
                 program: str | None = None, timing: str = "") -> None:
        super().__init__()
        if program is not None:  # the former executable name: dspid_sim -> dspid
            firmware = program.removesuffix("_sim")
        if bench is not None and not isinstance(bench, Bench):
            bench = Bench.load(bench)
        if timing not in ("", *TIMINGS):
            raise ValueError(f"timing {timing!r}: one of {', '.join(TIMINGS)} (docs/vmcu.md)")
        self._timing = timing  # every node's; "" keeps the bench's (default bench: HIL_TIMING's)
        if bench is not None:
            bench = bench.with_timing(timing)
        self.bench_file = bench
        if bench is not None:
            host = [b for b in bench.buses if bench.host and b.name == bench.host.bus]
            mcs = len(host[0].slaves) if host else len(bench.nodes)
        if not 1 <= mcs <= 4:
            raise ValueError(f"mcs = {mcs}: the simulated bus has 1 to 4 motor controllers")
        self.mc_count = mcs
        self.firmware = firmware
        self.seed = seed
        self.timeout_s = timeout_s
        self.session: BenchSession | None = None
        self.bus: EngineBus | None = None
        self.plants: list[EnginePlant] = []
        self.heartbeat: EngineHeartbeat | None = None
        self._plant: str | None = "rino"
        self._hb = Heartbeat()
        self._observe = False
        self._observers: Observers | None = None
        self._bench: Bench | None = None
        self._prequeue: list[bytes] = []

    @property
    def capabilities(self) -> frozenset[str]:  # type: ignore[override]  # an attribute elsewhere
        """Everything, but the plant and the analog inputs exclude each other: a bench with
        plants owns AN1, a bench without lets the harness drive it."""
        caps = {*ALL_CAPABILITIES, BENCH}
        if self.bench_file is not None and not self.bench_file.plants:
            caps.discard(PLANT)
            caps.add(ANALOG)
        return frozenset(caps)

    @property
    def timing(self) -> str:
        """The vmcu's time model of the first node ("timed" or "zero")."""
        bench = self.bench_file or self._bench
        return bench.nodes[0].timing if bench is not None else self._timing or DEFAULT_TIMING

    @property
    def description(self) -> str:
        """'sim (2 x dspid on the engine)'."""
        if self.bench_file is not None:
            return f"sim (bench {self.bench_file.name})"
        return f"sim ({self.mc_count} x {self.firmware} on the engine)"

    # ------------------------------------------------------------------ set-up

    def prepare(self, *, plant: str | None, heartbeat: Heartbeat | None, observe_plants: bool,
                observers: Observers | None) -> None:
        """What the rig wants around the controllers (before open); makes the bus, plant and
        heartbeat handles, which queue their requests until the bench starts."""
        if self._open:
            raise TargetError(f"target {self.description!r} is open already")
        if self.bench_file is not None and plant is not None:
            have = sorted({Path(p.params).stem for p in self.bench_file.plants})
            if have and have != [Path(plant).stem]:
                raise TargetError(
                    f"bench {self.bench_file.name!r} has plant(s) {', '.join(have)}; the rig "
                    f"asked for {plant!r}: use a bench file with that plant, or no bench file")
        self._plant = plant
        self._hb = heartbeat or Heartbeat()
        self._observe = observe_plants
        self._observers = observers
        bench = self._bench = self.bench()
        self.bus = EngineBus(self, self.mc_count, observers=observers,
                             reply_timeout_ms=bench.host.reply_timeout_ms if bench.host else 5)
        self.plants = [EnginePlant(self, bench.node_index(p.node), plant_params(p))
                       for p in bench.plants]
        self.heartbeat = EngineHeartbeat(self, self._hb) if bench.heartbeat else None

    def bench(self) -> Bench:
        """The bench this target runs."""
        if self.bench_file is not None:
            return self.bench_file
        b = Bench.motor_controllers(self.mc_count, firmware=self.firmware, plant=self._plant,
                                    jitter_ns=self._hb.jitter_ns, seed=self._hb.seed)
        return b.with_timing(self._timing)

    def _open_target(self) -> None:
        if self._bench is None:
            self.prepare(plant=self._plant, heartbeat=self._hb, observe_plants=self._observe,
                         observers=self._observers)
        bench = self._bench
        assert bench is not None  # prepare() made it
        try:
            session = self.session = BenchSession.start(bench, timeout_s=self.timeout_s,
                                                        observe_plants=self._observe)
        except (SimError, BenchError) as e:
            raise TargetError(f"{self.description}: {e}") from e
        for frame in self._prequeue:
            session.engine.queue(frame)
        self._prequeue.clear()

    def _close_target(self) -> None:
        if self.session is not None:
            self.session.close()
            self.session = None
        self._bench = None

    def _now_ns(self) -> int:
        return self.session.now_ns if self.session is not None else 0

    # ------------------------------------------------------------------ driving

    def queue(self, frame: bytes) -> None:
        """A request for the engine; it goes out with the next run."""
        if self.session is None:
            self._prequeue.append(frame)
        else:
            self.session.engine.queue(frame)

    @property
    def _live(self) -> BenchSession:
        """The running bench session; TargetError while the target is not open."""
        if self.session is None:
            raise TargetError(f"target {self.description!r} is not open")
        return self.session

    def drop_rx_bytes(self, mc: int, ppm: int, seed: int = 0) -> None:
        """Controller `mc`'s UART receiver loses `ppm` per million of the bytes sent to it
        from the next run on (seeded, deterministic); 0 mends it."""
        if not 0 <= mc < self.mc_count or not 0 <= ppm <= 1_000_000:
            raise ValueError(f"drop_rx_bytes: mc 0..{self.mc_count - 1}, ppm 0..1000000")
        self.queue(link.line_fault(mc, ppm, seed))

    def node(self, mc: int) -> NodeHandle:
        """The node of controller `mc` (0-based): its inputs and outputs, one by one."""
        return self._live.nodes[mc]

    def run(self, until_ns: int, *, txn: int | None = None, check_ns: int = NS_PER_MS,
            conds: list[Condition] | None = None) -> Outputs:
        """Run to until_ns, or until transaction `txn` is done or one of `conds` holds
        (looked at every check_ns)."""
        if not self._open:
            raise TargetError(f"target {self.description!r} is not open")
        wanted = [*(conds or ()), *((TxnDone(txn),) if txn is not None else ())]
        frames = [c.encode() for c in wanted] or None
        try:
            out = self._live.run_until(until_ns, frames, check_ns if frames else 0,
                                       keep=False)
        except SimCrashed as e:
            raise TargetError(str(e)) from e
        except SimError as e:
            raise TargetError(f"{self.description}: {e}") from e
        self._digest(out)
        return out

    def _digest(self, out: Outputs) -> None:
        bus = self.bus
        if bus is not None:
            for rec in out.host_pins:
                bus.on_host_pin(rec)
            bus.digest(out)
        if self.plants:
            latest = {}
            for step in out.plant:
                latest[step.node] = step
            for p in self.plants:
                if p.index in latest:
                    p.update(latest[p.index])

    def _step(self, until_ns, inputs, outputs) -> None:
        raise CapabilityMissing(
            f"target {self.description!r} runs its bench itself: drive it with run(), not "
            "window by window")

    def _read_var(self, mc: int, name: str) -> int:
        return self._node_read(mc, lambda n: n.read_var(name))

    def read_sfr(self, mc: int, name: str) -> int:
        """A register (or REG.FIELD) of one controller, read without side effects."""
        return self._node_read(mc, lambda n: n.read_sfr(name))

    def _node_read(self, mc: int, fn):
        try:
            return fn(self._live.nodes[mc])
        except SimCrashed as e:
            raise TargetError(str(e)) from e

    def plant_counts_out_after(self, node: int, window: int) -> int:
        """The encoder's counts out at the end of `window` (from the engine's history)."""
        obj, out = self._live.engine.exchange(link.plant_query(node, window), link.PLANT_INFO)
        if out.errors:
            raise ValueError(out.errors[0].text)
        if not isinstance(obj, tuple):
            raise TargetError(f"the engine answered a plant query with {obj!r}")
        return int(obj[2])
