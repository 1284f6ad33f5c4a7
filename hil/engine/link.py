"""The bench engine's control link, version 2 (docs/engine.md): frames and records.

A frame is type (1 byte), payload length (4 bytes, little-endian), payload. Requests describe
the bench, start it, queue inputs and run it; the engine answers a run with its outputs, in
bulk, then SYNC. Per-node requests are control-link v1 messages (hil/sim/link.py) wrapped in
NODE_REQ, so one codec serves a single simulated MCU and a whole bench.

This module only encodes and decodes; firmware/engine/elink.c is the other end.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, NamedTuple

from hil import pins

LINK_VERSION = 2

# harness -> engine
NODE = 0x20
PRESET = 0x21
BUS = 0x22
HEARTBEAT = 0x23
PLANT = 0x24
QUANTUM = 0x25
HOST = 0x26
NET = 0x27
OBSERVE = 0x28
ROBOT = 0x29
MCEMU = 0x2A
START = 0x2F
NODE_REQ = 0x30
RUN = 0x31
SUBMIT = 0x32
HOST_PIN = 0x33
POLL = 0x34
HB = 0x35
PLANT_FAULT = 0x36
PLANT_QUERY = 0x37
STATS = 0x38
REALTIME = 0x39
OBSTACLE = 0x3A
POSE = 0x3B
MCEMU_CTL = 0x3C
MCEMU_QUERY = 0x3D
LINE_FAULT = 0x3E
QUIT = 0x3F

# engine -> harness
HELLO = 0xA0
NODE_INFO = 0xA1
SYNC = 0xA2
NODE_OUT = 0xA3
PINS = 0xA4
UART = 0xA5
PWM = 0xA6
PLANT_STEPS = 0xA7
TXN = 0xA8
NOTE = 0xA9
PIN_NAME = 0xAA
HOST_PINS = 0xAB
ERROR = 0xAC
BYE = 0xAD
STATS_OUT = 0xAE
PLANT_INFO = 0xAF
CONTENTION = 0xB0
POSES = 0xB1
POSE_INFO = 0xB2
MCEMU_INFO = 0xB3

SYNC_TIME, SYNC_COND, SYNC_DIED = 0, 1, 2
ERROR_NAMES = {1: "unknown name", 2: "time in the past", 3: "malformed", 4: "full",
               5: "wrong state", 6: "cannot load"}

HOST_MASTER = 0xFF  # a bus whose master is the engine's supervisor emulator
SENDER_HOST = 0xFF
SENDER_MASTER = 0xFE
NO_BUS = 0xFF  # a byte of a UART that is on no bus
EMU_REF = 0x80  # a NET sink or ROBOT wheel "node" of EMU_REF | i: motor-controller emulator i
EMU_NODE = 0xF0  # the `node` of a byte record sent by emulator i: EMU_NODE + i
MCEMU_INPUTS = (pins.CS, pins.TXEN, pins.HEARTBEAT)
CTL_DELAY, CTL_DROP, CTL_CORRUPT, CTL_SCALE, CTL_MUTE = 1, 2, 3, 4, 5
BYTE_COLLISION = 1
BYTE_LATE_COLLISION = 2

TXN_OK, TXN_TIMEOUT, TXN_SENT = 0, 1, 2
PIN_CS, PIN_TXEN = 0, 1
PLANT_LOAD, PLANT_GLITCH, PLANT_LOSE_A = 1, 2, 3
PLANT_ENCODER_REVERSED, PLANT_MOTOR_REVERSED = 4, 5
COND_TXN, COND_PIN, COND_VAR, COND_PACKET = 1, 2, 3, 4
PIN_STATES = ("0", "1", "z", "driven")

_HDR = struct.Struct("<BI")
PIN_REC = struct.Struct("<QBBBx")
UART_REC = struct.Struct("<QQBBBBB3x")
PWM_REC = struct.Struct("<QBBBxHH")
PLANT_REC = struct.Struct("<QBBBxi" + "d" * 8 + "qq")
HOST_PIN_REC = struct.Struct("<QBBBx")
POSE_REC = struct.Struct("<Q5dBB6x")
MCEMU_REC = struct.Struct("<QBBBBBBh4dqiihhhHIIIIQ")
TXN_HEAD = struct.Struct("<IBBBBBBBBQQQ")
_SYNC = struct.Struct("<QBB")


def frame(kind: int, payload: bytes = b"") -> bytes:
    """One request frame."""
    return _HDR.pack(kind, len(payload)) + payload


def _name(s: str) -> bytes:
    b = s.encode()
    if len(b) > 255:
        raise ValueError(f"name too long: {s!r}")
    return bytes((len(b),)) + b


# ------------------------------------------------------------------ requests


def node(name: str, path: str, fcy_hz: int = 0) -> bytes:
    """NODE: load a node object (fcy 0: the board's)."""
    return frame(NODE, struct.pack("<I", fcy_hz) + name.encode() + b"\0" + path.encode())


def preset(node_index: int, pin: str, level: int) -> bytes:
    """PRESET: a pin's level from power-on."""
    return frame(PRESET, bytes((node_index, 1 if level else 0)) + pin.encode())


def bus(baud: int, master: int, master_unit: int, slaves: list[tuple[int, int, str]]) -> bytes:
    """BUS: master (HOST_MASTER or a node) and slaves (node, UART unit, TX pin name)."""
    body = struct.pack("<IBBB", baud, master, master_unit, len(slaves))
    for n, unit, tx in slaves:
        body += bytes((n, unit)) + _name(tx)
    return frame(BUS, body)


def heartbeat(period_ns: int, width_ns: int, jitter_ns: int, seed: int,
              sinks: list[tuple[int, str]]) -> bytes:
    """HEARTBEAT: pulses on these node pins."""
    body = struct.pack("<QQQQB", period_ns, width_ns, jitter_ns, seed & (2**64 - 1), len(sinks))
    for n, pin in sinks:
        body += bytes((n,)) + _name(pin)
    return frame(HEARTBEAT, body)


def plant(node_index: int, params, *, pwm_channel: int = 1, encoder_channel: int = 0,
          adc_channel: int = 1, hbridge: str = pins.HBRIDGE) -> bytes:
    """PLANT: a motor plant (hil.plant.PlantParams) on this node."""
    p = params
    load = math.nan if p.load_resistance_ohm is None else float(p.load_resistance_ohm)
    doubles = (p.supply_v, p.resistance_ohm, p.ke, p.inertia, p.friction, p.coulomb,
               p.gear_ratio, p.wheel_diameter_mm, p.volts_per_amp, p.offset_v, p.load_viscous,
               p.generator_ke, p.generator_resistance_ohm, load)
    body = struct.pack("<BBBBii", node_index, pwm_channel, encoder_channel, adc_channel,
                       p.encoder_cpr, p.decoding)
    body += struct.pack("<" + "d" * len(doubles), *(float(x) for x in doubles))
    return frame(PLANT, body + hbridge.encode())


def quantum(q_ns: int) -> bytes:
    """QUANTUM: the synchronisation quantum (0: the largest the bench allows)."""
    return frame(QUANTUM, struct.pack("<Q", q_ns))


def host(bus_index: int, *, reply_timeout_ms: int, turnaround_ns: int, guard_ns: int,
         poll_period_ms: int, lines: list[tuple[str, str]]) -> bytes:
    """HOST: the supervisor emulator on a bus; lines are (chip select, TX enable) pins."""
    body = struct.pack("<BIQQIB", bus_index, reply_timeout_ms, turnaround_ns, guard_ns,
                       poll_period_ms, len(lines))
    for cs, txen in lines:
        body += _name(cs) + _name(txen)
    return frame(HOST, body)


def net(src: int, output: str, sinks: list[tuple[int, str]]) -> bytes:
    """NET: an output pin of one node wired to input pins of others."""
    body = bytes((src,)) + _name(output) + bytes((len(sinks),))
    for n, pin in sinks:
        body += bytes((n,)) + _name(pin)
    return frame(NET, body)


def observe(plants: bool) -> bytes:
    """OBSERVE: a record per plant step or not."""
    return frame(OBSERVE, bytes((1 if plants else 0,)))


NO_SENSOR = 0xFF  # ROBOT: no obstacle sensor
_ROBOT = struct.Struct("<BB5dQI3dB3d")


def robot(left: int, right: int, *, wheel_diameter_left_mm: float,
          wheel_diameter_right_mm: float, wheelbase_mm: float, slip_sigma: float,
          floor_sigma_mm: float, seed: int, record_ms: int, start: tuple[float, float, float],
          sensor_node: int | None = None, sensor_pin: str = "", sensor_range_mm: float = 0.0,
          sensor_offset_mm: float = 0.0, sensor_half_angle_rad: float = 0.0) -> bytes:
    """ROBOT: the plants of nodes `left` and `right` as a differential drive with this actual
    geometry (mm), random errors and start pose (x mm, y mm, theta rad); a pose record every
    record_ms (0: none); an obstacle sensor on a node's input pin (None: none)."""
    x0, y0, th0 = (float(v) for v in start)
    body = _ROBOT.pack(left, right, float(wheel_diameter_left_mm),
                       float(wheel_diameter_right_mm), float(wheelbase_mm), float(slip_sigma),
                       float(floor_sigma_mm), seed & (2**64 - 1), record_ms, x0, y0, th0,
                       NO_SENSOR if sensor_node is None else sensor_node,
                       float(sensor_range_mm), float(sensor_offset_mm),
                       float(sensor_half_angle_rad))
    return frame(ROBOT, body + _name(sensor_pin if sensor_node is not None else ""))


def obstacle_add(x_mm: float, y_mm: float, r_mm: float) -> bytes:
    """OBSTACLE: a circle in the world (from the next window on)."""
    return frame(OBSTACLE, struct.pack("<Bddd", 0, x_mm, y_mm, r_mm))


def obstacle_clear() -> bytes:
    """OBSTACLE: no obstacle any more (from the next window on)."""
    return frame(OBSTACLE, struct.pack("<Bddd", 1, 0.0, 0.0, 0.0))


def pose_query() -> bytes:
    """POSE: the robot's pose now -> POSE_INFO."""
    return frame(POSE)


_MCEMU = struct.Struct("<BBBIQ6d")


def mcemu(bus_index: int, name: str, *, start_id: int, wait_for_cs: bool, hb_lost_ms: int,
          latency_ns: int, accel_mm_s2: float, decel_mm_s2: float, mm_per_count: float,
          wheel_diameter_mm: float, current_offset_ma: float,
          current_ma_per_mm_s: float) -> bytes:
    """MCEMU: a motor-controller emulator, the next slave of a node-mastered bus (before
    START; its index is the order of these requests). Its inputs are NET sinks
    (EMU_REF | index, "cs" / "txen" / "heartbeat")."""
    body = _MCEMU.pack(bus_index, start_id, int(wait_for_cs), hb_lost_ms, latency_ns,
                       float(accel_mm_s2), float(decel_mm_s2), float(mm_per_count),
                       float(wheel_diameter_mm), float(current_offset_ma),
                       float(current_ma_per_mm_s))
    return frame(MCEMU, body + name.encode())


def mcemu_ctl(emu: int, op: int, value: int = 0, real: float = 0.0) -> bytes:
    """MCEMU_CTL: a test hook of an emulator (CTL_DELAY ns, CTL_DROP n, CTL_CORRUPT n,
    CTL_SCALE real, CTL_MUTE 0/1), from now."""
    return frame(MCEMU_CTL, struct.pack("<BBqd", emu, op, value, float(real)))


def mcemu_query(emu: int) -> bytes:
    """MCEMU_QUERY: an emulator's state -> MCEMU_INFO."""
    return frame(MCEMU_QUERY, bytes((emu,)))


def start() -> bytes:
    """START: power-on; every firmware runs to its first Idle()."""
    return frame(START)


def node_request(node_index: int, v1_frame: bytes) -> bytes:
    """NODE_REQ: a control-link v1 request (type, u16 length, payload) for one node."""
    return frame(NODE_REQ, bytes((node_index, v1_frame[0])) + v1_frame[3:])


_COND = struct.Struct("<BBBBIq")


def cond_txn(seq: int) -> bytes:
    """A run condition: transaction `seq` is done."""
    return _COND.pack(COND_TXN, 0, 0, 0, seq, 0) + _name("")


def cond_pin(node_index: int, pin: str, state: int) -> bytes:
    """A run condition: output `pin` of a node reaches state (PIN_STATES index)."""
    return _COND.pack(COND_PIN, node_index, state, 0, 0, 0) + _name(pin)


def cond_var(node_index: int, name: str, op: int, value: int) -> bytes:
    """A run condition: a debug variable compares to value (op: 0 == 1 != 2 < 3 <= 4 > 5 >=)."""
    return _COND.pack(COND_VAR, node_index, 0, op, 0, value) + _name(name)


def cond_packet(bus_index: int, packet_id: int = 0, cmd: int = 0) -> bytes:
    """A run condition: the supervisor emulator framed a packet (ID, command; 0: any) on the
    return wire of a bus."""
    return _COND.pack(COND_PACKET, bus_index, 0, 0, packet_id << 8 | cmd, 0) + _name("")


def run(until_ns: int, check_ns: int = 0, conds: list[bytes] | None = None) -> bytes:
    """RUN: to until_ns, or until a condition holds at a multiple of check_ns."""
    conds = conds or []
    return frame(RUN, struct.pack("<QQB", until_ns, check_ns, len(conds)) + b"".join(conds))


def submit(seq: int, data: bytes, *, mc: int | None, reply: bool, front: bool, req_id: int,
           req_cmd: int, timeout_ms: int) -> bytes:
    """SUBMIT: a transaction for the supervisor emulator."""
    return frame(SUBMIT, struct.pack("<IBBBBBI", seq, 0xFF if mc is None else mc,
                                     int(reply), int(front), req_id, req_cmd, timeout_ms) + data)


def host_pin(t_ns: int, line: int, which: int, level: int) -> bytes:
    """HOST_PIN: the emulator drives a chip select (0) or TX enable (1) of a line."""
    return frame(HOST_PIN, struct.pack("<QBBB", t_ns, line, which, 1 if level else 0))


def poll(on: bool, period_ms: int, ids: list[int]) -> bytes:
    """POLL: the `A` poll on or off, with the ID of each line (0: not polled)."""
    return frame(POLL, struct.pack("<BIB", int(on), period_ms, len(ids)) + bytes(ids))


def hb_gap(first: int, count: int) -> bytes:
    """HB: no pulse in periods [first, first + count)."""
    return frame(HB, struct.pack("<Bqq", 0, first, count))


def hb_stop() -> bytes:
    """HB: no pulse from the next period not yet queued, until resumed."""
    return frame(HB, struct.pack("<Bqq", 1, 0, 0))


def hb_resume() -> bytes:
    """HB: pulses again from the next period not yet queued."""
    return frame(HB, struct.pack("<Bqq", 2, 0, 0))


def plant_fault(node_index: int, kind: int, window: int, windows: int = 0,
                value: float = 0.0) -> bytes:
    """PLANT_FAULT: a load step (value ohms, NaN open), a glitch (value counts), a lost
    channel A, swapped encoder channels or swapped motor leads (windows, 0 for ever), from
    window `window`."""
    return frame(PLANT_FAULT, struct.pack("<BBqqd", node_index, kind, window, windows, value))


def line_fault(line: int, drop_ppm: int, seed: int = 0) -> bytes:
    """LINE_FAULT: controller `line`'s receiver loses drop_ppm per million of the bytes the
    supervisor sends from now on (seeded); 0 mends it."""
    return frame(LINE_FAULT, struct.pack("<BIQ", line, drop_ppm, seed))


def plant_query(node_index: int, window: int) -> bytes:
    """PLANT_QUERY: counts out of the encoder at the end of a window."""
    return frame(PLANT_QUERY, struct.pack("<Bq", node_index, window))


def stats() -> bytes:
    """STATS: the nodes' vmcu counters."""
    return frame(STATS)


def realtime(pty: bool) -> bytes:
    """REALTIME: answer SYNC, then run paced to wall time, bus 0's master end on a pty (or
    not), JSON lines on stdout instead of the link."""
    return frame(REALTIME, bytes((1 if pty else 0,)))


def quit_() -> bytes:
    """QUIT: the engine answers BYE and exits 0."""
    return frame(QUIT)


# ------------------------------------------------------------------ records


class BusByte(NamedTuple):
    """A byte on a bus (or on a UART wired to none): on the wire over [start_ns, done_ns]."""

    start_ns: int
    done_ns: int
    bus: int  # NO_BUS for a UART on no bus
    sender: int  # slave index, SENDER_HOST, SENDER_MASTER
    byte: int
    flags: int
    node: int  # the sending node (SENDER_HOST for the host)


class PinRecord(NamedTuple):
    """An observed output of a node changed state (PIN_STATES index)."""

    t_ns: int
    node: int
    pin: str
    state: int


class PwmRecord(NamedTuple):
    """A PWM channel's effective duty changed."""

    t_ns: int
    node: int
    channel: int
    flags: int
    pdc: int
    ptper: int

    @property
    def duty(self) -> float:
        """Duty of the high side, 0..1 (0.5 when the channel does not drive)."""
        if not (self.flags & 1 and self.flags & 6):
            return 0.5
        return min(1.0, self.pdc / (2.0 * (self.ptper + 1)))


class PlantStep(NamedTuple):
    """One 1 ms plant step: its inputs and the state after it."""

    t_ns: int  # start of the window it covers
    node: int
    hbridge: int
    has_load: int
    counts: int
    duty: float
    load_ohm: float
    w: float
    position_counts: float
    current_a: float
    mean_current_a: float
    voltage_v: float
    volts: float
    counts_in: int
    counts_out: int


class Pose(NamedTuple):
    """The robot's true pose at t_ns (frame: x forward at the start, y left, theta
    counter-clockwise, not wrapped), each wheel's cumulative true travel, and the obstacle
    sensor's level."""

    t_ns: int
    x_mm: float
    y_mm: float
    theta_rad: float
    s_left_mm: float
    s_right_mm: float
    sensor: int  # 1: an obstacle in view (0 without a sensor)
    has_sensor: int

    @property
    def theta_deg(self) -> float:
        """The heading in degrees (not wrapped)."""
        return math.degrees(self.theta_rad)


class McEmuState(NamedTuple):
    """A motor-controller emulator's state (the MCEMU_QUERY answer)."""

    t_ns: int  # it has processed everything up to here
    emu: int
    id: int  # the ID it answers to (ord('9') at power-on)
    enabled: int  # its chip select has been high once: commands run
    hb_lost: int
    mute: int
    driven: int  # its TX pin drives the return wire
    status: int  # latched (`e` reads and clears it; the query does not)
    target_mm_s: float  # the `W` setpoint
    speed_mm_s: float  # the ramp's reference
    travel_mm: float  # cumulative true travel of its wheel
    scale: float  # the wheel-speed scale error
    counts_total: int  # nominal encoder counts since power-on
    counts: int  # the accumulator since the last `A` / `P`
    kvel: int
    kp: int
    ki: int
    kd: int
    hb_missed: int
    requests: int  # commands it ran
    replies: int  # replies queued
    dropped: int  # replies the hooks dropped
    corrupted: int  # replies the hooks corrupted
    delay_ns: int


class HostPin(NamedTuple):
    """A pin the supervisor emulator drove: chip select (0) or TX enable (1) of a line."""

    t_ns: int
    line: int
    which: int
    level: int


@dataclass(frozen=True, slots=True)
class TxnDone:
    """A transaction the supervisor emulator finished."""

    seq: int
    status: int  # TXN_OK, TXN_TIMEOUT, TXN_SENT
    mc: int | None
    poll: bool
    req_id: int
    req_cmd: int
    sent_ns: int
    end_ns: int
    done_ns: int
    reply_id: int | None
    reply_cmd: int | None
    reply_data: bytes


class Note(NamedTuple):
    """A line for the log (node None: the bench)."""

    t_ns: int
    node: int | None
    text: str


class Contention(NamedTuple):
    """Two or more slaves drove a bus's return wire at once."""

    t_ns: int
    bus: int
    slaves: tuple[int, ...]


class Sync(NamedTuple):
    """The end of a run: where time is and why the run stopped."""

    t_ns: int
    reason: int
    met: int  # bit i: condition i held


class EngineError(NamedTuple):
    """A request the engine rejected."""

    code: int
    text: str


class Outputs:
    """Everything the engine reported in one exchange. The bulk records (bytes, pins, PWM,
    plant steps, host pins, poses) are kept as the engine sent them and unpacked on first use,
    so a run whose records nobody looks at costs no Python time per record."""

    def __init__(self, pin_names: dict[tuple[int, int], str] | None = None) -> None:
        self._raw: dict[int, list[bytes]] = {}
        self._cache: dict[int, list] = {}
        self._pin_names = pin_names if pin_names is not None else {}
        self.txns: list[TxnDone] = []
        self.notes: list[Note] = []
        self.contentions: list[Contention] = []
        self.node_frames: list[tuple[int, int, bytes]] = []  # (node, v1 type, v1 payload)
        self.errors: list[EngineError] = []

    @classmethod
    def empty(cls) -> Outputs:
        """No outputs."""
        return cls()

    def add_raw(self, kind: int, payload: bytes) -> None:
        """Keep a frame of records for later."""
        self._raw.setdefault(kind, []).append(payload)
        self._cache.pop(kind, None)

    def raw(self, kind: int) -> bytes:
        """The records of one kind as the engine packed them."""
        return b"".join(self._raw.get(kind, ()))

    def count(self, kind: int) -> int:
        """How many records of one kind."""
        size = _REC_SIZE[kind]
        return sum(len(c) for c in self._raw.get(kind, ())) // size

    def _records(self, kind: int) -> list:
        got = self._cache.get(kind)
        if got is None:
            data = self.raw(kind)
            if kind == PINS:
                names = self._pin_names
                got = [PinRecord(t, n, names[(n, k)], st) for t, n, k, st in
                       PIN_REC.iter_unpack(data)]
            else:
                make, rec = _REC_TYPES[kind]
                got = list(map(make, rec.iter_unpack(data)))
            self._cache[kind] = got
        return got

    @property
    def bytes(self) -> list[BusByte]:
        """Bytes on the buses (and on UARTs on no bus)."""
        return self._records(UART)

    @property
    def pins(self) -> list[PinRecord]:
        """Observed output pin changes."""
        return self._records(PINS)

    @property
    def pwm(self) -> list[PwmRecord]:
        """PWM duty changes."""
        return self._records(PWM)

    @property
    def plant(self) -> list[PlantStep]:
        """Plant steps (when observed)."""
        return self._records(PLANT_STEPS)

    @property
    def host_pins(self) -> list[HostPin]:
        """Pins the supervisor emulator drove."""
        return self._records(HOST_PINS)

    @property
    def poses(self) -> list[Pose]:
        """The robot's pose records (one every record_ms, on the grid of virtual time)."""
        return self._records(POSES)

    def last_pwm(self) -> dict[int, PwmRecord]:
        """The last PWM record of each node, without unpacking the others."""
        data = self.raw(PWM)
        last: dict[int, PwmRecord] = {}
        size = PWM_REC.size
        seen = 0
        for off in range(len(data) - size, -1, -size):
            rec = PwmRecord._make(PWM_REC.unpack_from(data, off))
            if rec.node not in last:
                last[rec.node] = rec
                seen += 1
                if seen == 256:
                    break
        return last


# Record kind -> (the record class's constructor from a tuple, its wire layout).
_REC_TYPES: dict[int, tuple[Callable[[Iterable[Any]], object], struct.Struct]] = {
    UART: (BusByte._make, UART_REC), PWM: (PwmRecord._make, PWM_REC),
    PLANT_STEPS: (PlantStep._make, PLANT_REC), HOST_PINS: (HostPin._make, HOST_PIN_REC),
    POSES: (Pose._make, POSE_REC)}
_REC_SIZE = {UART: UART_REC.size, PINS: PIN_REC.size, PWM: PWM_REC.size,
             PLANT_STEPS: PLANT_REC.size, HOST_PINS: HOST_PIN_REC.size,
             POSES: POSE_REC.size}


def unpack_poses(data: bytes) -> list[Pose]:
    """Pose records as the engine packed them (POSES frames, POSE_INFO)."""
    return list(map(Pose._make, POSE_REC.iter_unpack(data)))


class Decoder:
    """Turns the engine's output frames into records (pin names kept per node)."""

    def __init__(self) -> None:
        self.pin_names: dict[tuple[int, int], str] = {}

    def outputs(self) -> Outputs:
        """A fresh Outputs that knows this link's pin names."""
        return Outputs(self.pin_names)

    def decode(self, kind: int, p: bytes, out: Outputs) -> object | None:
        """Add one frame's records to `out`; returns SYNC/HELLO/NODE_INFO/... objects."""
        if kind in _REC_SIZE:
            out.add_raw(kind, p)
        elif kind == PIN_NAME:
            self.pin_names[(p[0], p[1])] = p[2:].decode()
        elif kind == TXN:
            (seq, status, mc, is_poll, rid, rcmd, pid, pcmd, plen, sent, end,
             done) = TXN_HEAD.unpack_from(p)
            data = bytes(p[TXN_HEAD.size: TXN_HEAD.size + plen])
            ok = status == TXN_OK
            out.txns.append(TxnDone(seq, status, None if mc == 0xFF else mc, bool(is_poll), rid,
                                    rcmd, sent, end, done, pid if ok else None,
                                    pcmd if ok else None, data))
        elif kind == NOTE:
            t, n = struct.unpack_from("<QB", p)
            out.notes.append(Note(t, None if n == 0xFF else n, p[9:].decode(errors="replace")))
        elif kind == CONTENTION:
            t, b, mask = struct.unpack_from("<QBB", p)
            out.contentions.append(Contention(t, b, tuple(i for i in range(8) if mask >> i & 1)))
        elif kind == NODE_OUT:
            node_index = p[0]
            pos = 1
            while pos + 3 <= len(p):
                t, n = p[pos], p[pos + 1] | p[pos + 2] << 8
                out.node_frames.append((node_index, t, bytes(p[pos + 3: pos + 3 + n])))
                pos += 3 + n
        elif kind == ERROR:
            out.errors.append(EngineError(p[0], p[1:].decode(errors="replace")))
        elif kind == SYNC:
            return Sync(*_SYNC.unpack_from(p))
        elif kind == NODE_INFO:
            fcy = struct.unpack_from("<I", p, 1)[0]
            device, board = p[5:].decode().split("\0")
            return NodeInfo(p[0], fcy, device, board)
        elif kind == PLANT_INFO:
            return struct.unpack_from("<Bqq", p)
        elif kind == POSE_INFO:
            return Pose._make(POSE_REC.unpack_from(p))
        elif kind == MCEMU_INFO:
            return McEmuState._make(MCEMU_REC.unpack_from(p))
        elif kind == STATS_OUT:
            return [tuple(r) for r in struct.iter_unpack("<QQQQ", p)]
        elif kind == HELLO:
            return ("hello", struct.unpack_from("<H", p)[0])
        elif kind == BYE:
            return ("bye",)
        return None


class NodeInfo(NamedTuple):
    """A node loaded: its index, Fcy, device and board."""

    index: int  # type: ignore[assignment]  # the node's index; shadows tuple.index on purpose
    fcy_hz: int
    device: str
    board: str
