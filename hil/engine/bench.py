"""A bench: the MCUs, their firmware, the wiring and the components around them.

A bench is described in a file (fixtures/benches/*.toml) or built in code, and started by
the harness on the engine (docs/engine.md, "Bench files"):

    [[node]]                       # an MCU running a firmware (build/host/nodes/NAME.so)
    name = "mc1"
    firmware = "dspid"
    presets = { cs = 1 }           # pin levels from power-on
    timing = "timed"               # or "zero" (docs/vmcu.md "Time"); costs = { block = 4 }

    [[bus]]                        # a UART bus: master TX to every slave's RX, the slaves'
    name = "uart1"                 # TX pins (three-state) onto one return wire
    master = "host"                # the engine's supervisor emulator, or a node name
    slaves = ["mc1", "mc2"]        # node names (UART1, TX pin "tx"), or tables

    [host]                         # the supervisor emulator on a bus (when master = "host")
    [heartbeat]                    # the 1 ms heartbeat on the nodes' "heartbeat" pins
    [[plant]]                      # a motor plant on a node (fixtures/plants/*.toml)
    [[net]]                        # an output pin of one node wired to inputs of others
    [[mcemu]]                      # a motor-controller emulator: a slave of a node-mastered
    name = "mc1"                   # bus that answers like dsPID; nets drive its "cs",
    bus = "uart1"                  # "txen" and "heartbeat" inputs
    [robot]                        # two wheels (plants or emulators) as a differential-drive
    left = "mc2"                   # robot (fixtures/robots/*.toml): the true pose, obstacles,
    right = "mc1"                  # an obstacle sensor on a node's input pin

Every key is checked when the file is loaded: an unknown key is an error that names the
nearest valid one.
"""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from hil import fixtures, pins
from protocol import HEARTBEAT_LOST_MS
from protocol.catalog import default as default_catalog

BENCHES_DIR = fixtures.directory("benches")
ROBOTS_DIR = fixtures.directory("robots")
BAUD = int(default_catalog().constants["baud"])
NS_PER_US = 1000


# The virtual dsPIC30F's time model when a node does not say (docs/vmcu.md "Time"): "timed"
# (firmware code takes cycles, interrupts preempt it) or "zero" (code in zero time, interrupts
# only at Idle(): faster, blind to races). HIL_TIMING=zero|timed changes the default.
TIMINGS = ("timed", "zero")
DEFAULT_TIMING = os.environ.get("HIL_TIMING", "timed")
if DEFAULT_TIMING not in TIMINGS:
    raise SystemExit(f"HIL_TIMING={DEFAULT_TIMING!r}: expected one of {', '.join(TIMINGS)}")
COST_NAMES = ("block", "mem", "sfr", "entry", "retfie", "jitter", "stretch")


class BenchError(ValueError):
    """A bench description that cannot be used; the message says where and how to fix it."""


@dataclass(frozen=True)
class NodeSpec:
    """One MCU."""

    name: str
    firmware: str = "dspid"
    fcy_hz: int = 0  # 0: the board's
    presets: dict[str, int] = field(default_factory=dict)
    timing: str = DEFAULT_TIMING  # "timed" or "zero"
    costs: dict[str, int] = field(default_factory=dict)  # cost-table overrides (cycles)
    timing_seed: int = 0  # the jitter's seed (costs.jitter > 0: interrupt-arrival fuzzing)


@dataclass(frozen=True)
class SlaveSpec:
    """A node's UART on a bus; its TX pin decides when it drives the return wire."""

    node: str
    uart: int = 1
    tx_pin: str = pins.TX
    # A faulty receiver (docs/engine.md "Board faults"): each byte the supervisor emulator
    # sends is lost with probability rx_drop_ppm / 1e6, from a generator seeded rx_drop_seed.
    rx_drop_ppm: int = 0
    rx_drop_seed: int = 0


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
    chip_select: str = pins.CS
    tx_enable: str = pins.TXEN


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
    hbridge: str = pins.HBRIDGE
    # Faults of the board around the motor controller (docs/engine.md "Board faults"), from
    # power-on: the encoder's channels "swapped" (the firmware counts backwards) or channel A
    # "lost_a"; the motor's leads "reversed"; the current sense's gain (1.0: as the plant file
    # says; 0.8: the shunt amplifier 20 % low).
    encoder: str = "ok"
    motor_leads: str = "ok"
    sense_gain: float = 1.0


ENCODER_STATES = ("ok", "swapped", "lost_a")
MOTOR_LEAD_STATES = ("ok", "reversed")


@dataclass(frozen=True)
class NetSpec:
    """An output pin wired to input pins: "node.pin" each."""

    source: str
    sinks: tuple[str, ...]


MCEMU_INPUTS = (pins.CS, pins.TXEN, pins.HEARTBEAT)


@dataclass(frozen=True)
class McEmuSpec:
    """A motor-controller emulator (docs/engine.md, "Motor-controller emulators"): the next
    slave of `bus` (whose master must be a node), answering the MC catalogue like dsPID with
    a wheel that follows the `W` ramp exactly. Its inputs are driven by [[net]] sinks
    "NAME.cs", "NAME.txen", "NAME.heartbeat"."""

    name: str
    bus: str = "uart1"
    start_id: str = "9"  # the ID at power-on (PROTO_STARTUP_ID)
    wait_for_cs: bool = True  # commands run only after the first chip select, as dsPID
    reply_latency_us: float = 20.0  # a request's last byte to its reply being ready
    accel_mm_s2: float = 1000.0  # dsPID's ramp (firmware/dspid/ramp.h)
    decel_mm_s2: float = 2500.0
    mm_per_count: float = 0.005061455  # the Rino's encoder (58 mm wheel, 36000 counts/turn)
    wheel_diameter_mm: float = 58.0  # nominal: must agree with the robot file's
    current_offset_ma: float = 0.0  # reported current = offset + per_mm_s x |speed|
    current_ma_per_mm_s: float = 1.0
    heartbeat_lost_ms: int = HEARTBEAT_LOST_MS  # the catalogue's; 0: no watchdog

    def check(self, where: str) -> None:
        """Every value in its range; BenchError names the first that is not."""
        if len(self.start_id) != 1 or self.start_id == "0":
            raise BenchError(f"{where}: start_id = {self.start_id!r}: one character, not the "
                             "broadcast ID '0'")
        for name in ("accel_mm_s2", "decel_mm_s2", "mm_per_count", "wheel_diameter_mm"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise BenchError(f"{where}: {name} = {v!r}: must be a positive number")
        for name in ("current_offset_ma", "current_ma_per_mm_s"):
            if not math.isfinite(getattr(self, name)):
                raise BenchError(f"{where}: {name} must be a finite number")
        if not (math.isfinite(self.reply_latency_us) and self.reply_latency_us >= 0):
            raise BenchError(f"{where}: reply_latency_us = {self.reply_latency_us!r}: >= 0")
        if self.heartbeat_lost_ms < 0:
            raise BenchError(f"{where}: heartbeat_lost_ms = {self.heartbeat_lost_ms}: >= 0 "
                             "(0: no watchdog)")


@dataclass(frozen=True)
class RobotParams:
    """A robot file (fixtures/robots/NAME.toml): what the firmware believes (nominal), the
    truth (actual, the systematic odometry errors), the random errors and the obstacle
    sensor's geometry."""

    name: str
    doc: str = ""
    nominal_wheel_diameter_mm: float = 58.0
    nominal_wheelbase_mm: float = 185.2
    wheel_diameter_left_mm: float = 58.0
    wheel_diameter_right_mm: float = 58.0
    wheelbase_mm: float = 185.2
    slip_sigma: float = 0.0  # relative, per wheel and 1 ms window
    floor_sigma_mm: float = 0.0  # mm per sqrt(mm travelled), per wheel
    seed: int = 0
    sensor_range_mm: float = 300.0
    sensor_offset_mm: float = 0.0  # the sector's apex, ahead of the centre
    sensor_half_angle_deg: float = 15.0
    path: Path | None = None

    _TABLES = {
        "nominal": {"wheel_diameter_mm": "nominal_wheel_diameter_mm",
                    "wheelbase_mm": "nominal_wheelbase_mm"},
        "actual": {"wheel_diameter_left_mm": "wheel_diameter_left_mm",
                   "wheel_diameter_right_mm": "wheel_diameter_right_mm",
                   "wheelbase_mm": "wheelbase_mm"},
        "noise": {"slip_sigma": "slip_sigma", "floor_sigma_mm": "floor_sigma_mm",
                  "seed": "seed"},
        "sensor": {"range_mm": "sensor_range_mm", "offset_mm": "sensor_offset_mm",
                   "half_angle_deg": "sensor_half_angle_deg"},
    }

    @classmethod
    def load(cls, name_or_path: str | Path) -> RobotParams:
        """Read fixtures/robots/NAME.toml or a path; BenchError says what is wrong."""
        path, raw = fixtures.read("robots", name_or_path, BenchError)
        where = str(path)
        _check_keys(raw, {"name", "doc", *cls._TABLES}, where)
        for table in ("nominal", "actual"):
            if table not in raw:
                raise BenchError(f"{where}: a robot file needs a [{table}] table")
        kw: dict = {"name": str(raw.get("name", path.stem)), "doc": str(raw.get("doc", "")),
                    "path": path}
        for table, keys in cls._TABLES.items():
            t = raw.get(table, {})
            if not isinstance(t, dict):
                raise BenchError(f"{where}: {table}: expected a table, got {t!r}")
            _check_keys(t, set(keys), f"{where}: [{table}]")
            for key, attr in keys.items():
                if key in t:
                    typ = int if attr == "seed" else float
                    kw[attr] = _typed(t[key], typ, f"{where}: [{table}]", key)
        # The file states the belief and the truth in full, even where they agree: a missing
        # actual value silently taken from a default would be a systematic error nobody wrote.
        for table in ("nominal", "actual"):
            missing = sorted(set(cls._TABLES[table]) - set(raw[table]))
            if missing:
                raise BenchError(f"{where}: [{table}] needs {', '.join(missing)}")
        params = cls(**kw)
        params.check(where)
        return params

    def check(self, where: str) -> None:
        """Every value in its range; BenchError names the first that is not."""
        positive = ("nominal_wheel_diameter_mm", "nominal_wheelbase_mm",
                    "wheel_diameter_left_mm", "wheel_diameter_right_mm", "wheelbase_mm")
        for name in positive:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise BenchError(f"{where}: {name} = {v!r}: must be a positive number (mm)")
        for name in ("slip_sigma", "floor_sigma_mm", "sensor_range_mm"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise BenchError(f"{where}: {name} = {v!r}: must be a number >= 0")
        if not math.isfinite(self.sensor_offset_mm):
            raise BenchError(f"{where}: sensor_offset_mm = {self.sensor_offset_mm!r}: must be "
                             "a finite number")
        if not 0 < self.sensor_half_angle_deg <= 180:
            raise BenchError(f"{where}: sensor_half_angle_deg = {self.sensor_half_angle_deg!r}"
                             ": must be in (0, 180]")
        if not 0 <= self.seed < 2**64:
            raise BenchError(f"{where}: seed = {self.seed!r}: must be in [0, 2**64)")


@dataclass(frozen=True)
class RobotSpec:
    """Two wheels as a differential-drive robot; the robot file's values, with overrides.
    `left` and `right` name nodes with a [[plant]] or [[mcemu]] emulators.

    `sensor` is "node.pin" (an input pin of any node of the bench) or "" for none; `start`
    is (x mm, y mm, theta degrees)."""

    left: str
    right: str
    params: str = "rino"  # fixtures/robots/NAME.toml or a path
    wheel_diameter_left_mm: float | None = None  # None: as the robot file says
    wheel_diameter_right_mm: float | None = None
    wheelbase_mm: float | None = None
    slip_sigma: float | None = None
    floor_sigma_mm: float | None = None
    seed: int | None = None
    record_ms: int = 10
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sensor: str = ""
    sensor_range_mm: float | None = None
    sensor_offset_mm: float | None = None
    sensor_half_angle_deg: float | None = None

    _OVERRIDES = ("wheel_diameter_left_mm", "wheel_diameter_right_mm", "wheelbase_mm",
                  "slip_sigma", "floor_sigma_mm", "seed", "sensor_range_mm",
                  "sensor_offset_mm", "sensor_half_angle_deg")

    def resolved(self) -> RobotParams:
        """The robot file's values with this spec's overrides applied (and checked)."""
        base = RobotParams.load(self.params)
        changes = {k: getattr(self, k) for k in self._OVERRIDES if getattr(self, k) is not None}
        params = replace(base, **changes)
        params.check(f"robot {self.params!r} with the bench's overrides")
        return params

    @property
    def sensor_node(self) -> str | None:
        """The node the obstacle sensor drives, or None."""
        return self.sensor.partition(".")[0] if self.sensor else None

    @property
    def sensor_pin(self) -> str:
        """The input pin of that node ("" without a sensor)."""
        return self.sensor.partition(".")[2]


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
    robot: RobotSpec | None = None
    mcemus: tuple[McEmuSpec, ...] = ()
    quantum_ns: int = 0  # 0: the largest the bench allows
    path: Path | None = None

    # ------------------------------------------------------------------ common benches

    @classmethod
    def single(cls, firmware: str = "dspid", *, presets: dict[str, int] | None = None,
               fcy_hz: int = 0, name: str = "mcu", timing: str = "") -> Bench:
        """One MCU and nothing around it: the harness drives every input itself."""
        return cls(name=f"single {firmware}",
                   nodes=(NodeSpec(name, firmware, fcy_hz, dict(presets or {}),
                                   timing or DEFAULT_TIMING),))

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

    def with_timing(self, timing: str) -> Bench:
        """This bench with every node in the time model `timing` ("" leaves each node's)."""
        if not timing:
            return self
        if timing not in TIMINGS:
            raise BenchError(f"{self._where()}: timing {timing!r}: expected one of "
                             f"{', '.join(TIMINGS)}")
        return replace(self, nodes=tuple(replace(n, timing=timing) for n in self.nodes))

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

    def emulator_index(self, name: str) -> int | None:
        """The index of a motor-controller emulator by name, or None."""
        for i, m in enumerate(self.mcemus):
            if m.name == name:
                return i
        return None

    def _where(self) -> str:
        return str(self.path) if self.path else f"bench {self.name!r}"

    def check(self) -> None:
        """Consistency: names unique and known, a host only on a host-mastered bus, ..."""
        names = [n.name for n in self.nodes]
        if not names:
            raise BenchError(f"{self._where()}: a bench needs at least one [[node]]")
        names += [m.name for m in self.mcemus]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise BenchError(f"{self._where()}: node and emulator names must be unique: "
                             f"{sorted(dup)}")
        for b in self.buses:
            if b.master != "host":
                self.node_index(b.master)
            for s in b.slaves:
                if self.emulator_index(s.node) is not None:
                    raise BenchError(f"{self._where()}: bus {b.name}: {s.node!r} is an "
                                     f"emulator: it joins its bus with [[mcemu]] bus = "
                                     f"{b.name!r}, not in slaves")
                self.node_index(s.node)
            if b.baud <= 0:
                raise BenchError(f"{self._where()}: bus {b.name}: baud must be positive")
        for i, m in enumerate(self.mcemus):
            where = f"{self._where()}: mcemu[{i}] {m.name!r}"
            bus = [b for b in self.buses if b.name == m.bus]
            if not bus:
                raise BenchError(f"{where}: no bus {m.bus!r}; buses: "
                                 f"{', '.join(b.name for b in self.buses) or 'none'}")
            if bus[0].master == "host":
                raise BenchError(f"{where}: bus {m.bus!r} has the host as master; an emulator "
                                 "needs a node master (a supervisor firmware)")
            m.check(where)
        for b in self.buses:
            count = len(b.slaves) + sum(1 for m in self.mcemus if m.bus == b.name)
            if count > 4:
                raise BenchError(f"{self._where()}: bus {b.name}: {count} slaves with its "
                                 "emulators; a bus has at most 4")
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
            where = f"{self._where()}: plant {p.node!r}"
            if p.encoder not in ENCODER_STATES:
                raise BenchError(f"{where}: encoder = {p.encoder!r}: expected one of "
                                 f"{', '.join(ENCODER_STATES)}")
            if p.motor_leads not in MOTOR_LEAD_STATES:
                raise BenchError(f"{where}: motor_leads = {p.motor_leads!r}: expected one of "
                                 f"{', '.join(MOTOR_LEAD_STATES)}")
            if not (math.isfinite(p.sense_gain) and p.sense_gain > 0):
                raise BenchError(f"{where}: sense_gain = {p.sense_gain!r}: a number > 0 "
                                 "(1.0: the plant file's volts_per_amp)")
        for b in self.buses:
            for s in b.slaves:
                if not 0 <= s.rx_drop_ppm <= 1_000_000:
                    raise BenchError(f"{self._where()}: bus {b.name}: slave {s.node!r}: "
                                     f"rx_drop_ppm = {s.rx_drop_ppm}: 0..1000000 (per million)")
                if s.rx_drop_ppm and b.master != "host":
                    raise BenchError(f"{self._where()}: bus {b.name}: slave {s.node!r}: "
                                     "rx_drop_ppm needs master = \"host\" (the supervisor "
                                     "emulator's bytes are the ones lost)")
        for net in self.nets:
            for k, end in enumerate((net.source, *net.sinks)):
                node, _, pin = end.partition(".")
                if not pin:
                    raise BenchError(f"{self._where()}: net end {end!r}: write node.pin")
                if k > 0 and self.emulator_index(node) is not None:
                    if pin not in MCEMU_INPUTS:
                        raise BenchError(f"{self._where()}: net sink {end!r}: an emulator's "
                                         f"inputs are {', '.join(MCEMU_INPUTS)}")
                    continue
                self.node_index(node)
        if self.robot is not None:
            self._check_robot(self.robot)

    def _check_robot(self, r: RobotSpec) -> None:
        where = f"{self._where()}: [robot]"
        plants = {p.node: p for p in self.plants}
        for side, node in (("left", r.left), ("right", r.right)):
            if self.emulator_index(node) is not None:
                continue
            self.node_index(node)
            if node not in plants:
                raise BenchError(f"{where}: {side} = {node!r}: that node has no [[plant]] "
                                 f"(nodes with plants: {', '.join(plants) or 'none'}; "
                                 f"emulators: {', '.join(m.name for m in self.mcemus) or 'none'})")
        if r.left == r.right:
            raise BenchError(f"{where}: left and right are the same node {r.left!r}")
        if r.record_ms < 0:
            raise BenchError(f"{where}: record_ms = {r.record_ms}: must be >= 0 (0: no records)")
        if len(r.start) != 3 or not all(math.isfinite(v) for v in r.start):
            raise BenchError(f"{where}: start = {r.start!r}: expected [x mm, y mm, theta deg]")
        if r.sensor:
            node, _, pin = r.sensor.partition(".")
            self.node_index(node)
            if not pin:
                raise BenchError(f"{where}: sensor = {r.sensor!r}: write node.pin")
        params = r.resolved()
        # The nominal geometry is what the firmware computes with; the plants' wheel diameter
        # is the same belief (the controllers' mm per count): two different beliefs would make
        # the systematic errors of the robot file mean something else than they say.
        from hil.plant import PlantParams

        for node in (r.left, r.right):
            emu = self.emulator_index(node)
            if emu is not None:
                d = self.mcemus[emu].wheel_diameter_mm
                what = f"the emulator {node}"
            else:
                d = PlantParams.load(plants[node].params).wheel_diameter_mm
                what = f"the plant of {node} ({plants[node].params})"
            nominal = params.nominal_wheel_diameter_mm
            if d != nominal:
                raise BenchError(
                    f"{where}: robot {params.name!r} believes in a {nominal} mm wheel, "
                    f"{what} in {d} mm: make them agree (the actual diameters go in the robot "
                    "file's [actual])")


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


def _timing(v, where: str) -> str:
    if v not in TIMINGS:
        raise BenchError(f"{where}: timing = {v!r}: expected one of {', '.join(TIMINGS)}")
    return v


def _costs(v, where: str) -> dict[str, int]:
    if not isinstance(v, dict):
        raise BenchError(f"{where}: expected a table of cost = cycles, got {v!r}")
    for k, x in v.items():
        if k not in COST_NAMES:
            near = difflib.get_close_matches(str(k), COST_NAMES, 1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise BenchError(f"{where}: unknown cost {k!r}{hint}; costs are "
                             f"{', '.join(COST_NAMES)}")
        if not isinstance(x, int) or isinstance(x, bool) or not 0 <= x <= 0xFFFF:
            raise BenchError(f"{where}: {k} = {x!r}: cycles, an integer 0..65535")
    return {str(k): int(x) for k, x in v.items()}


ARRIVAL_ENV = "HIL_ARRIVAL"
ARRIVAL_KEYS = ("jitter", "stretch", "seed")


def arrival_from_env() -> tuple[dict[str, int], int] | None:
    """Interrupt-arrival fuzzing for every timed node that sets none itself (docs/vmcu.md
    "The timed mode"): $HIL_ARRIVAL = "jitter=3,stretch=400,seed=7" gives the costs to add
    and the seed (each node's is the seed plus its index). None when unset or empty."""
    raw = os.environ.get(ARRIVAL_ENV, "").strip()
    if not raw:
        return None
    got: dict[str, int] = {}
    for part in raw.split(","):
        key, sep, value = part.strip().partition("=")
        if not sep or key not in ARRIVAL_KEYS or not value.strip().isdigit():
            raise BenchError(f"{ARRIVAL_ENV}={raw!r}: expected comma-separated key=cycles "
                             f"with keys {', '.join(ARRIVAL_KEYS)}, e.g. "
                             f"\"jitter=3,stretch=400,seed=1\"")
        got[key] = int(value)
    seed = got.pop("seed", 1)
    costs = _costs(got, ARRIVAL_ENV)
    if not costs:
        raise BenchError(f"{ARRIVAL_ENV}={raw!r}: give jitter and/or stretch cycles")
    return costs, seed


def with_arrival(spec: NodeSpec, index: int,
                 arrival: tuple[dict[str, int], int] | None) -> NodeSpec:
    """`spec` with $HIL_ARRIVAL's fuzzing if it is timed and sets no jitter or stretch."""
    if arrival is None or spec.timing != "timed" or \
            spec.costs.get("jitter") or spec.costs.get("stretch"):
        return spec
    costs, seed = arrival
    return replace(spec, costs={**spec.costs, **costs}, timing_seed=seed + index)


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


def _bool(v, where: str) -> bool:
    if not isinstance(v, bool):
        raise BenchError(f"{where}: expected true or false, got {v!r}")
    return v


def _load(v, where: str) -> float | None:
    if v == "open":
        return None
    if isinstance(v, int | float) and not isinstance(v, bool) and v > 0:
        return float(v)
    raise BenchError(f"{where}: expected ohms > 0 or \"open\", got {v!r}")


def _start(v, where: str) -> tuple[float, float, float]:
    if (not isinstance(v, list) or len(v) != 3
            or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)):
        raise BenchError(f"{where}: expected [x mm, y mm, theta deg], got {v!r}")
    return (float(v[0]), float(v[1]), float(v[2]))


def _optional(typ):
    """A converter for an override: _spec passes "where: key"."""
    return lambda v, where_key: _typed(v, typ, *where_key.rsplit(": ", 1))


_ROBOT_CONVERT = {"start": _start, "seed": _optional(int),
                  **{k: _optional(float) for k in RobotSpec._OVERRIDES if k != "seed"}}


def _parse(raw: dict, path: Path) -> Bench:
    where = str(path)
    allowed = {"name", "doc", "node", "bus", "host", "heartbeat", "plant", "net", "robot",
               "mcemu", "quantum_ns"}
    _check_keys(raw, allowed, where)
    nodes = tuple(_spec(NodeSpec, t, f"{where}: node[{i}]",
                        {"presets": _presets, "timing": _timing, "costs": _costs})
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
    robot = (_spec(RobotSpec, raw["robot"], f"{where}: robot", _ROBOT_CONVERT)
             if "robot" in raw else None)
    mcemus = tuple(_spec(McEmuSpec, t, f"{where}: mcemu[{i}]", {"wait_for_cs": _bool})
                   for i, t in enumerate(raw.get("mcemu", [])))
    q = raw.get("quantum_ns", 0)
    if not isinstance(q, int) or q < 0:
        raise BenchError(f"{where}: quantum_ns = {q!r}: expected an integer >= 0")
    return Bench(name=str(raw.get("name", path.stem)), doc=str(raw.get("doc", "")),
                 nodes=nodes, buses=buses, host=host, heartbeat=hb, plants=plants, nets=nets,
                 robot=robot, mcemus=mcemus, quantum_ns=q, path=path)
