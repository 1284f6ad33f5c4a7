"""A bench: the MCUs, their firmware, the wiring and the components around them.

A bench is described in a file (fixtures/benches/*.toml) or built in code, and started by
the harness on the engine (docs/engine.md, "Bench files"):

    [[node]]                       # an MCU running a firmware (build/host/nodes/NAME.so)
    name = "mc1"
    firmware = "dspid"
    presets = { cs = 1 }           # pin levels from power-on

    [[bus]]                        # a UART bus: master TX to every slave's RX, the slaves'
    name = "uart1"                 # TX pins (three-state) onto one return wire
    master = "host"                # the engine's supervisor emulator, or a node name
    slaves = ["mc1", "mc2"]        # node names (UART1, TX pin "tx"), or tables

    [host]                         # the supervisor emulator on a bus (when master = "host")
    [heartbeat]                    # the 1 ms heartbeat on the nodes' "heartbeat" pins
    [[plant]]                      # a motor plant on a node (fixtures/plants/*.toml)
    [[net]]                        # an output pin of one node wired to inputs of others

Every key is checked when the file is loaded: an unknown key is an error that names the
nearest valid one.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from hil import fixtures
from protocol.catalog import default as default_catalog

BENCHES_DIR = fixtures.directory("benches")
BAUD = int(default_catalog().constants["baud"])
NS_PER_US = 1000


class BenchError(ValueError):
    """A bench description that cannot be used; the message says where and how to fix it."""


@dataclass(frozen=True)
class NodeSpec:
    """One MCU."""

    name: str
    firmware: str = "dspid"
    fcy_hz: int = 0  # 0: the board's
    presets: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class SlaveSpec:
    """A node's UART on a bus; its TX pin decides when it drives the return wire."""

    node: str
    uart: int = 1
    tx_pin: str = "tx"


@dataclass(frozen=True)
class BusSpec:
    """A master and its slaves on one UART line."""

    name: str = "uart1"
    master: str = "host"
    master_uart: int = 1
    baud: int = BAUD
    slaves: tuple[SlaveSpec, ...] = ()


@dataclass(frozen=True)
class HostSpec:
    """The supervisor emulator (dsODO's side of the motor-controller bus)."""

    bus: str = "uart1"
    reply_timeout_ms: int = 5
    turnaround_us: int = 200
    enable_guard_us: int = 20
    poll_period_ms: int = 10
    chip_select: str = "cs"
    tx_enable: str = "txen"


@dataclass(frozen=True)
class HeartbeatSpec:
    """The 1 ms heartbeat pulse on the nodes' INT0."""

    nodes: tuple[str, ...] = ()
    pin: str = "heartbeat"
    period_us: int = 1000
    width_us: int = 20
    jitter_ns: int = 0
    seed: int = 0


@dataclass(frozen=True)
class PlantSpec:
    """A DC motor + encoder + H-bridge + current sense around a motor controller."""

    node: str
    params: str = "rino"  # fixtures/plants/NAME.toml or a path
    load_ohms: float | None = math.nan  # NaN: as the parameter file says; None: open
    pwm_channel: int = 1
    encoder_channel: int = 0
    adc_channel: int = 1
    hbridge: str = "hbridge"


@dataclass(frozen=True)
class NetSpec:
    """An output pin wired to input pins: "node.pin" each."""

    source: str
    sinks: tuple[str, ...]


@dataclass(frozen=True)
class Bench:
    """Everything the engine needs to build a bench."""

    name: str
    doc: str = ""
    nodes: tuple[NodeSpec, ...] = ()
    buses: tuple[BusSpec, ...] = ()
    host: HostSpec | None = None
    heartbeat: HeartbeatSpec | None = None
    plants: tuple[PlantSpec, ...] = ()
    nets: tuple[NetSpec, ...] = ()
    quantum_ns: int = 0  # 0: the largest the bench allows
    path: Path | None = None

    # ------------------------------------------------------------------ common benches

    @classmethod
    def single(cls, firmware: str = "dspid", *, presets: dict[str, int] | None = None,
               fcy_hz: int = 0, name: str = "mcu") -> Bench:
        """One MCU and nothing around it: the harness drives every input itself."""
        return cls(name=f"single {firmware}",
                   nodes=(NodeSpec(name, firmware, fcy_hz, dict(presets or {})),))

    @classmethod
    def motor_controllers(cls, count: int, *, firmware: str = "dspid", plant: str | None = "rino",
                          load_ohms: float | None = math.nan, jitter_ns: int = 0,
                          seed: int = 0) -> Bench:
        """The dsNavCon motor-controller bus: `count` controllers, the supervisor emulator,
        the heartbeat and (unless plant is None) a plant per controller."""
        if not 1 <= count <= 4:
            raise BenchError(f"motor_controllers: count = {count}: a bus has 1 to 4 controllers")
        names = tuple(f"mc{i + 1}" for i in range(count))
        return cls(
            name=f"{count} motor controller(s)",
            nodes=tuple(NodeSpec(n, firmware) for n in names),
            buses=(BusSpec(slaves=tuple(SlaveSpec(n) for n in names)),),
            host=HostSpec(),
            heartbeat=HeartbeatSpec(nodes=names, jitter_ns=jitter_ns, seed=seed),
            plants=tuple(PlantSpec(n, plant, load_ohms) for n in names) if plant else (),
        )

    # ------------------------------------------------------------------ files

    @classmethod
    def load(cls, name_or_path: str | Path) -> Bench:
        """Read fixtures/benches/NAME.toml or a path; BenchError says what is wrong."""
        path, raw = fixtures.read("benches", name_or_path, BenchError)
        bench = _parse(raw, path)
        bench.check()
        return bench

    # ------------------------------------------------------------------ checks

    def node_index(self, name: str) -> int:
        """The index of a node by name."""
        for i, n in enumerate(self.nodes):
            if n.name == name:
                return i
        raise BenchError(f"{self._where()}: no node {name!r}; nodes: "
                         f"{', '.join(n.name for n in self.nodes) or 'none'}")

    def _where(self) -> str:
        return str(self.path) if self.path else f"bench {self.name!r}"

    def check(self) -> None:
        """Consistency: names unique and known, a host only on a host-mastered bus, ..."""
        names = [n.name for n in self.nodes]
        if not names:
            raise BenchError(f"{self._where()}: a bench needs at least one [[node]]")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise BenchError(f"{self._where()}: node names must be unique: {sorted(dup)}")
        for b in self.buses:
            if b.master != "host":
                self.node_index(b.master)
            for s in b.slaves:
                self.node_index(s.node)
            if b.baud <= 0:
                raise BenchError(f"{self._where()}: bus {b.name}: baud must be positive")
        if self.host is not None:
            bus = [b for b in self.buses if b.name == self.host.bus]
            if not bus or bus[0].master != "host":
                raise BenchError(f"{self._where()}: [host] needs a bus {self.host.bus!r} with "
                                 "master = \"host\"")
        if self.heartbeat is not None:
            for n in self.heartbeat.nodes:
                self.node_index(n)
        for p in self.plants:
            self.node_index(p.node)
        for net in self.nets:
            for end in (net.source, *net.sinks):
                node, _, pin = end.partition(".")
                self.node_index(node)
                if not pin:
                    raise BenchError(f"{self._where()}: net end {end!r}: write node.pin")


# ------------------------------------------------------------------ parsing


def _check_keys(table: dict, allowed: set[str], where: str) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, sorted(allowed), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise BenchError(f"{where}: unknown key {key!r}{hint}; valid keys: "
                             f"{', '.join(sorted(allowed))}")


def _typed(value, typ, where: str, key: str):
    ok = {int: lambda v: isinstance(v, int) and not isinstance(v, bool),
          float: lambda v: isinstance(v, int | float) and not isinstance(v, bool),
          str: lambda v: isinstance(v, str)}[typ]
    if not ok(value):
        raise BenchError(f"{where}: {key} = {value!r}: expected {typ.__name__}")
    return typ(value)


def _spec(cls, table, where: str, convert: dict | None = None):
    if not isinstance(table, dict):
        raise BenchError(f"{where}: expected a table, got {table!r}")
    names = {f.name for f in fields(cls)}
    _check_keys(table, names, where)
    kw = {}
    types = {f.name: f.type for f in fields(cls)}
    for k, v in table.items():
        if convert and k in convert:
            kw[k] = convert[k](v, f"{where}: {k}")
            continue
        t = types[k]
        if t in ("int", int):
            kw[k] = _typed(v, int, where, k)
        elif t in ("str", str):
            kw[k] = _typed(v, str, where, k)
        elif t in ("float", float):
            kw[k] = _typed(v, float, where, k)
        else:
            kw[k] = v
    try:
        return cls(**kw)
    except TypeError as e:
        raise BenchError(f"{where}: {e}") from None


def _str_tuple(v, where: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise BenchError(f"{where}: expected a list of strings, got {v!r}")
    return tuple(v)


def _presets(v, where: str) -> dict[str, int]:
    if not isinstance(v, dict) or not all(x in (0, 1) for x in v.values()):
        raise BenchError(f"{where}: expected a table of pin = 0 | 1, got {v!r}")
    return {str(k): int(x) for k, x in v.items()}


def _slaves(v, where: str) -> tuple[SlaveSpec, ...]:
    if not isinstance(v, list):
        raise BenchError(f"{where}: expected a list of node names or tables")
    out = []
    for i, s in enumerate(v):
        if isinstance(s, str):
            out.append(SlaveSpec(s))
        else:
            out.append(_spec(SlaveSpec, s, f"{where}[{i}]"))
    return tuple(out)


def _load(v, where: str) -> float | None:
    if v == "open":
        return None
    if isinstance(v, int | float) and not isinstance(v, bool) and v > 0:
        return float(v)
    raise BenchError(f"{where}: expected ohms > 0 or \"open\", got {v!r}")


def _parse(raw: dict, path: Path) -> Bench:
    where = str(path)
    allowed = {"name", "doc", "node", "bus", "host", "heartbeat", "plant", "net", "quantum_ns"}
    _check_keys(raw, allowed, where)
    nodes = tuple(_spec(NodeSpec, t, f"{where}: node[{i}]", {"presets": _presets})
                  for i, t in enumerate(raw.get("node", [])))
    buses = tuple(_spec(BusSpec, t, f"{where}: bus[{i}]", {"slaves": _slaves})
                  for i, t in enumerate(raw.get("bus", [])))
    host = _spec(HostSpec, raw["host"], f"{where}: host") if "host" in raw else None
    hb = (_spec(HeartbeatSpec, raw["heartbeat"], f"{where}: heartbeat", {"nodes": _str_tuple})
          if "heartbeat" in raw else None)
    plants = tuple(_spec(PlantSpec, t, f"{where}: plant[{i}]", {"load_ohms": _load})
                   for i, t in enumerate(raw.get("plant", [])))
    nets = tuple(_spec(NetSpec, t, f"{where}: net[{i}]", {"sinks": _str_tuple})
                 for i, t in enumerate(raw.get("net", [])))
    q = raw.get("quantum_ns", 0)
    if not isinstance(q, int) or q < 0:
        raise BenchError(f"{where}: quantum_ns = {q!r}: expected an integer >= 0")
    return Bench(name=str(raw.get("name", path.stem)), doc=str(raw.get("doc", "")),
                 nodes=nodes, buses=buses, host=host, heartbeat=hb, plants=plants, nets=nets,
                 quantum_ns=q, path=path)
