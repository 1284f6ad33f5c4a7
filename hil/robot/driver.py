"""The whole robot on the engine, driven as its main board would drive it (docs/dsodo.md).

    with RobotDriver.start() as robot:            # fixtures/benches/robot.toml
        robot.wait_ready()                        # dsODO brought both controllers up
        robot.send("goto_xy", x=1000, y=0)        # telemetry on the supervisor's UART2
        robot.run_ms(6000)
        robot.ask("read_mean")                    # the reply, decoded by the catalogue
        robot.truth()                             # the kinematics' ground truth

Everything reaches the firmware the way it would on the robot: packets on UART2, the obstacle
sensor's pin (from obstacles placed in the world). Debug variables are read only through the
firmware's named debug interface, for waits and diagnostics.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from hil.engine import link
from hil.engine.bench import Bench, BenchError
from hil.engine.session import BenchSession
from hil.sim import link as v1
from protocol import supervisor
from protocol.catalog import default as default_catalog
from protocol.commands import Payload, reply_class, request_class
from protocol.decoder import Decoder, ErrorEvent, PacketEvent

SUPERVISOR = "odo"
TELEMETRY_UART = 2
MS = 1_000_000
SUPERVISOR_ID = default_catalog().constants["supervisor_id"]
I2C_ADDRESS = int(default_catalog().constants["supervisor_i2c_address"])

# dsODO's states, as its debug interface reports them (firmware/dsodo/motors.h, sequencer.h).
MOTORS_RUN, MOTORS_FAILED = 4, 5
SEQ_IDLE, SEQ_RUNNING, SEQ_BLOCKED, SEQ_DONE = 0, 1, 2, 3
# The sequencer's steps: set_step's index range in the catalogue (SEQ_STEPS in sequencer.h).
_INDEX = next(f for f in default_catalog().nodes["supervisor"].by_cmd()["s"].request
              if f.name == "index")
SEQ_STEPS = int(_INDEX.max if _INDEX.max is not None else 0) + 1


class RobotError(RuntimeError):
    """The robot did not do what the harness waited for; the message says what and when."""


@dataclass(frozen=True)
class Step:
    """One sequencer primitive (docs/dsodo.md "Sequencer"): H S D O o T P W E, two params."""

    primitive: str
    p1: int = 0
    p2: int = 0


class RobotDriver:
    """A running whole-robot bench and the main board's side of its telemetry."""

    def __init__(self, session: BenchSession, supervisor_node: str = SUPERVISOR) -> None:
        self.session = session
        self.odo = session.node(supervisor_node)
        self._decoder = Decoder()
        self._packets: list[tuple[int, PacketEvent]] = []  # (t_ns, packet) from UART2
        self.errors: list[tuple[int, ErrorEvent]] = []     # what the PC side could not frame
        self.i2c_events: list[v1.I2cEvent] = []            # the main board's I2C transfers
        self._output_listeners: list[Callable[[link.Outputs], None]] = []
        self._send_listeners: list[Callable[[int, bytes], None]] = []

    @classmethod
    def start(cls, bench: Bench | str = "robot", **kw) -> RobotDriver:
        """Start a whole-robot bench (a Bench, or a file name in fixtures/benches)."""
        b = Bench.load(bench) if isinstance(bench, str) else bench
        if not any(n.name == SUPERVISOR for n in b.nodes):
            raise BenchError(f"bench {b.name!r} has no supervisor node {SUPERVISOR!r}")
        return cls(BenchSession.start(b, **kw))

    # ------------------------------------------------------------------ time

    @property
    def now_ns(self) -> int:
        """Virtual time."""
        return self.session.now_ns

    def run_ms(self, ms: float, conds: list[bytes] | None = None, check_ms: int = 10) -> bool:
        """Run ms of virtual time (or until a condition holds); True if a condition stopped it."""
        out = self.session.run_until(self.now_ns + int(ms * MS), conds, check_ms * MS if conds
                                     else 0)
        self._take(out)
        return self.session.last_sync is not None and self.session.last_sync.reason == \
            link.SYNC_COND

    def on_outputs(self, listener: Callable[[link.Outputs], None]) -> None:
        """Call listener with every run's outputs (after the driver has taken its own)."""
        self._output_listeners.append(listener)

    def on_send(self, listener: Callable[[int, bytes], None]) -> None:
        """Call listener(t_ns, bytes) with everything sent on the telemetry port."""
        self._send_listeners.append(listener)

    def _take(self, out) -> None:
        i = self.odo.index
        for b in out.bytes:
            if b.node == i and b.bus == link.NO_BUS and b.sender == TELEMETRY_UART:
                for ev in self._decoder.feed(bytes([b.byte])):
                    if isinstance(ev, PacketEvent):
                        self._packets.append((b.done_ns, ev))
                    else:
                        self.errors.append((b.done_ns, ev))
        for node, kind, payload in out.node_frames:
            if node == i and kind == v1.I2C_EVENT:
                i2c = v1.decode(kind, payload)
                if not isinstance(i2c, v1.I2cEvent):
                    raise RobotError(f"an I2C_EVENT frame decoded as {i2c!r}")
                self.i2c_events.append(i2c)
        for listener in self._output_listeners:
            listener(out)

    @property
    def poses(self) -> list:
        """The kinematics' ground-truth records so far (one per record_ms)."""
        return self.session.poses

    def wait_var(self, name: str, op: int, value: int, timeout_ms: float, what: str) -> None:
        """Run until the supervisor's debug variable compares to value (checked every 10 ms)."""
        cond = link.cond_var(self.odo.index, name, op, value)
        if not self.run_ms(timeout_ms, [cond]):
            raise RobotError(f"{what}: not within {timeout_ms:g} ms (t = {self.now_ns / MS:.0f} "
                             f"ms, {name} = {self.odo.read_var(name)})")

    def wait_ready(self, timeout_ms: float = 1000) -> None:
        """Run until dsODO has brought both motor controllers up (RobotError if it failed)."""
        self.wait_var("motors_state", OP_GE, MOTORS_RUN, timeout_ms, "motor controllers' bring-up")
        if self.odo.read_var("motors_state") == MOTORS_FAILED:
            raise RobotError("dsODO could not bring the motor controllers up (no `R` reply)")

    # ------------------------------------------------------------------ telemetry

    def send(self, command: str, **fields) -> bytes:
        """Send one supervisor request on UART2 now; the packet sent."""
        cls = request_class("supervisor", command)
        packet = cls(**fields).encode(id=SUPERVISOR_ID)
        self.send_raw(packet)
        return packet

    def send_raw(self, data: bytes, flags: bytes | None = None) -> None:
        """Bytes on UART2's RX wire from now (flags per byte: v1.FRAMING, v1.PARITY)."""
        for listener in self._send_listeners:
            listener(self.now_ns, data)
        for k in range(0, len(data), 2048):
            part = data[k: k + 2048]
            self.odo.request(v1.uart_rx(self.now_ns, part, flags[k: k + 2048] if flags else None,
                                        0, unit=TELEMETRY_UART))

    def packets(self, cmd: str | int | None = None, since_ns: int = 0) -> list[PacketEvent]:
        """Packets the supervisor sent on UART2 (of one command letter), in order."""
        code = ord(cmd) if isinstance(cmd, str) else cmd
        return [p for t, p in self._packets if t >= since_ns and (code is None or p.cmd == code)]

    def ask(self, command: str, timeout_ms: float = 100, **fields) -> Payload:
        """Send a request and run until its reply comes; the decoded reply."""
        req = request_class("supervisor", command)
        letter = req.COMMAND.cmd
        since = self.now_ns
        self.send(command, **fields)
        for _ in range(int(timeout_ms // 5) + 1):
            self.run_ms(5)
            got = self.packets(letter, since)
            if got:
                return reply_class("supervisor", command).from_data(got[0].data)
        raise RobotError(f"no reply to {command!r} within {timeout_ms:g} ms")

    def mean_stream(self) -> list[Payload]:
        """Every `A` record the supervisor sent (continuous telemetry `c` 1, or replies)."""
        cls = reply_class("supervisor", "read_mean")
        return [cls.from_data(p.data) for p in self.packets("A") if len(p.data) == cls.LENGTH]

    # ------------------------------------------------------------------ I2C (the main board)

    def i2c_transfer(self, write: bytes = b"", nread: int = 0, address: int = I2C_ADDRESS,
                     timeout_ms: float = 20) -> tuple[bytes, v1.I2cEvent]:
        """One I2C transaction as the main board's master, run to its STOP: the bytes read and
        the STOP event (its flags say whether the address or a byte was not acknowledged)."""
        before = len(self.i2c_events)
        self.odo.request(v1.i2c(self.now_ns, address, write, nread))
        for _ in range(int(timeout_ms) + 1):
            self.run_ms(1)
            new = self.i2c_events[before:]
            stop = [e for e in new if e.flags & v1.I2C_STOP]
            if stop:
                data = bytes(e.byte for e in sorted((e for e in new if not e.flags & v1.I2C_STOP),
                                                    key=lambda e: e.index))
                return data, stop[0]
        raise RobotError(f"the I2C transaction to {address:#04x} did not end in {timeout_ms} ms")

    def i2c_ask(self, command: str, **fields) -> Payload | None:
        """A supervisor request written over I2C, its reply read back (None if the request
        has no reply): 4 bytes, then the CmdLen bytes that follow an '@'."""
        req = request_class("supervisor", command)
        packet = req(**fields).encode(id=SUPERVISOR_ID)
        _, stop = self.i2c_transfer(packet)
        if stop.flags & (v1.I2C_NACK_ADDR | v1.I2C_NACK_DATA):
            raise RobotError(f"I2C write of {command!r} not acknowledged (flags {stop.flags})")
        if not req.COMMAND.reply:
            return None
        head, _ = self.i2c_transfer(nread=4)
        if head[:1] != b"@":
            raise RobotError(f"no reply to {command!r} over I2C (read {head.hex()})")
        rest, _ = self.i2c_transfer(nread=head[3])
        events = Decoder().feed(head + rest)
        packets = [e for e in events if isinstance(e, PacketEvent)]
        if not packets:
            raise RobotError(f"the I2C reply to {command!r} is not a packet: {(head + rest).hex()}")
        return reply_class("supervisor", command).from_data(packets[0].data)

    def status(self) -> int:
        """The supervisor's latched status (`e`, then cleared)."""
        return supervisor.ReadStatusReply.of(self.ask("read_status")).status

    # ------------------------------------------------------------------ the robot

    def pose(self) -> tuple[float, float, float]:
        """Where dsODO believes it is: x, y (mm), heading (degrees), from `A`."""
        r = supervisor.ReadMeanReply.of(self.ask("read_mean"))
        return float(r.x), float(r.y), r.theta / 10.0

    def truth(self) -> tuple[float, float, float]:
        """Where the robot really is (the kinematics): x, y (mm), heading (degrees)."""
        p = self.session.pose()
        return p.x_mm, p.y_mm, float(np.degrees(p.theta_rad))

    def load_sequence(self, steps: Iterable[Step | tuple]) -> int:
        """Store the steps (an END is appended when room is left); how many were sent."""
        steps = [s if isinstance(s, Step) else Step(*s) for s in steps]
        if len(steps) < SEQ_STEPS:
            steps.append(Step("E"))
        if len(steps) > SEQ_STEPS:
            raise ValueError(f"a sequence has at most {SEQ_STEPS} steps, got {len(steps)}")
        for i, s in enumerate(steps):
            self.send("set_step", index=i, primitive=s.primitive, p1=s.p1, p2=s.p2)
            self.run_ms(3)
        return len(steps)

    def run_sequence(self, timeout_ms: float) -> None:
        """Start the stored sequence and run until it is done."""
        self.send("start_sequence")
        self.run_ms(20)
        self.wait_var("seq_state", OP_EQ, SEQ_DONE, timeout_ms, "the sequence")

    def place_obstacle(self, x_mm: float, y_mm: float, r_mm: float) -> None:
        """A round obstacle in the world (the supervisor's sensor may see it)."""
        self.session.place_obstacle(x_mm, y_mm, r_mm)

    def field_map(self) -> np.ndarray:
        """The 50 x 50 field map as dsODO holds it ([y, x] cell values, `$` row by row)."""
        grid = np.zeros((50, 50), dtype=np.uint8)
        for row in range(50):
            r = supervisor.ReadMapRowReply.of(self.ask("read_map_row", row=row))
            cells = np.frombuffer(r.cells, dtype=np.uint8)
            grid[row, 0::2] = cells & 0x0F
            grid[row, 1::2] = cells >> 4
        return grid

    # ------------------------------------------------------------------ end

    def close(self) -> int:
        """Stop the engine; its exit status."""
        return self.session.close()

    def __enter__(self) -> RobotDriver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


OP_EQ, OP_NE, OP_LT, OP_LE, OP_GT, OP_GE = range(6)

__all__ = ["RobotDriver", "RobotError", "Step", "supervisor"]
