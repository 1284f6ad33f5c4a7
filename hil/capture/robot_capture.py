"""Recording the whole simulated robot (hil/robot/driver.py) into a capture, in virtual time.

    rec = Recorder("robot.mcap", metadata={"target": "sim", "bench": "robot"})
    cap = RobotCapture(rec, robot.session)
    cap.outputs(out)                        # every engine exchange's outputs, in order
    cap.telemetry_request(t_ns, packet)     # what the main board (the harness) sent on UART2
    cap.field_map(t_ns, robot.field_map())  # at the end
    cap.finish()                            # with threaded=True: wait for the writer thread
    rec.close()

Each exchange's bytes are written as they come (a burst cut by the end of an exchange becomes
two raw messages). With threaded=True the calls only queue their work and one writer thread
does it, in the order of the calls: the capture's Python work then overlaps the engine's
(the driver mostly waits for the engine) and costs less wall time when a CPU is free.

What goes in:
  bus "telemetry" (node kind "supervisor"): the supervisor's UART2, requests (harness ->
      dsODO) and replies (dsODO -> harness), decoded into packets by the recorder;
  bus "uart1" (node kind "mc", as the bench names it): requests (dsODO -> controllers) and
      replies (the controllers on the shared return wire);
  /node/<name>/pins: every observed output pin of every node (0, 1; "z" three-state; the
      engine's "driven" is stored as 1, as the rig does);
  /robot/pose/truth: the kinematics' pose, one every `pose_every_ms` (virtual time);
  /robot/pose/odometry: what dsODO believes, from each `A` record on the telemetry port
      (continuous telemetry `c` 1 sends one every 100 ms; replies to `A` requests count too);
  /robot/map: the field map with the shifts of the last `$` reply seen (to unwrap it).

Bytes of one stream are grouped into one raw message per burst (bytes back to back on the
wire), stamped with the time the last byte's stop bit ended. An exchange's bursts, pin changes
and poses are handed to the recorder merged in time order (an exchange may span a second of
virtual time, far more than the recorder's reorder window), so the capture's log times never
go backwards. Like the Recorder, call it from one thread (threaded=True or not); the
Recorder is only used by it (or by its writer thread) until finish() returns.
"""

from __future__ import annotations

import math
import queue
import struct
import threading
from bisect import bisect_right
from collections.abc import Callable
from operator import itemgetter

import numpy as np

from hil.capture.recorder import Recorder
from hil.engine import link
from protocol import supervisor
from protocol.decoder import Decoder, PacketEvent
from protocol.directions import REPLY, REQUEST

TELEMETRY_BUS = "telemetry"
TELEMETRY_UART = 2
POSE_EVERY_MS = 10
MS = 1_000_000
# Pin states as the engine reports them (link.PIN_STATES): "0", "1", "z", "driven".
_LEVELS = (0, 1, "z", 1)
# A new raw message starts when a stream's next byte begins this long after the last one
# ended: at 57600 baud a byte takes 174 us, so back-to-back bytes (one packet) stay together.
BURST_GAP_NS = 50_000

# The engine's bulk records (hil/engine/link.py) read as numpy arrays; used only while the
# layouts are the ones written here (else the records' own unpacking is used, slower).
_UART = (
    "<QQBBBBB3x",
    np.dtype({"names": ["start", "done", "bus", "sender", "byte", "flags", "node"],
              "formats": ["<u8", "<u8", "u1", "u1", "u1", "u1", "u1"],
              "offsets": [0, 8, 16, 17, 18, 19, 20], "itemsize": 24}),
)
_PIN = (
    "<QBBBx",
    np.dtype({"names": ["t", "node", "pin", "state"], "formats": ["<u8", "u1", "u1", "u1"],
              "offsets": [0, 8, 9, 10], "itemsize": 12}),
)
_LAYOUTS = {link.UART: link.UART_REC, link.PINS: link.PIN_REC}


def _records(out: link.Outputs, kind: int, layout: tuple[str, np.dtype]) -> np.ndarray | None:
    fmt, dtype = layout
    rec: struct.Struct = _LAYOUTS[kind]
    if rec.format != fmt or rec.size != dtype.itemsize:
        return None
    return np.frombuffer(out.raw(kind), dtype=dtype)


_MEAN = supervisor.ReadMeanReply
_MAP_ROW = supervisor.ReadMapRowReply


# One recorder call for the writer thread: the function and its arguments.
_Job = tuple[Callable[..., object], tuple[object, ...]]


class RobotCapture:
    """Feeds a Recorder from a whole-robot bench session's outputs; see the module docstring."""

    def __init__(self, recorder: Recorder, session, *, supervisor: str = "odo",
                 pose_every_ms: int = POSE_EVERY_MS, threaded: bool = False) -> None:
        self.recorder = recorder
        self.names = [n.name for n in session.nodes]
        self.supervisor = self.names.index(supervisor)
        self.bus_names = [b.name for b in session.bench.buses]
        for name in self.bus_names:
            recorder.declare_bus(name, node="mc")
        recorder.declare_bus(TELEMETRY_BUS, node="supervisor")
        self.pose_every_ns = pose_every_ms * MS
        self._pose_due = 0
        self._telemetry = Decoder()  # dsODO's replies, for the odometry pose and map shifts
        self.map_shift: tuple[int, int] | None = None  # (x_shift, y_shift) of the last `$`
        self._pin_names: dict[int, tuple[str, str]] = {}  # node * 256 + pin number -> names
        self._queue: queue.Queue[_Job | None] | None = None
        self._thread: threading.Thread | None = None
        self._failed: BaseException | None = None
        if threaded:
            # Bounded: a writer that falls behind holds the producer back instead of memory.
            self._queue = queue.Queue(maxsize=64)
            self._thread = threading.Thread(target=self._work, name="robot-capture", daemon=True)
            self._thread.start()

    # ------------------------------------------------------------------ inputs

    def telemetry_request(self, t_ns: int, data: bytes) -> None:
        """Bytes the main board (the harness) put on UART2's RX wire at t_ns."""
        self._do(self.recorder.raw, TELEMETRY_BUS, REQUEST, t_ns, bytes(data))

    def outputs(self, out: link.Outputs) -> None:
        """One exchange's outputs: bus and UART bytes, pin changes, pose records."""
        self._do(self._outputs, out)

    def field_map(self, t_ns: int, cells) -> None:
        """The field map ([y][x] cell values) with the shifts of the last `$` reply seen."""
        self._do(self._field_map, t_ns, [list(map(int, row)) for row in cells])

    def finish(self) -> None:
        """Wait until everything queued is written (threaded); raise what the writer raised."""
        if self._thread is not None and self._queue is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
        if self._failed is not None:
            failed, self._failed = self._failed, None
            raise failed

    # ------------------------------------------------------------------ the writer

    def _do(self, fn: Callable[..., object], *args: object) -> None:
        if self._queue is None:
            fn(*args)
        elif self._failed is None:
            self._queue.put((fn, args))

    def _work(self) -> None:
        q = self._queue
        assert q is not None  # the thread runs only with a queue
        while True:
            item = q.get()
            if item is None:
                return
            if self._failed is None:
                try:
                    item[0](*item[1])
                except BaseException as e:  # noqa: BLE001 - handed to finish()
                    self._failed = e

    def _outputs(self, out: link.Outputs) -> None:
        # Bursts and poses (few), then the pin changes (many, already in time order) between
        # them: everything reaches the recorder in time order (pins first among equal times).
        events: list[tuple[int, Callable[..., object], tuple[object, ...]]] = []
        self._bytes(out, events)
        self._poses(out, events)
        events.sort(key=itemgetter(0))
        pins = self._pin_changes(out)
        times = [p[0] for p in pins]
        i = 0
        for t, fn, args in events:
            j = bisect_right(times, t, lo=i)
            if j > i:
                self.recorder.pins(pins[i:j])
                i = j
            fn(*args)
        if i < len(pins):
            self.recorder.pins(pins[i:])

    def _field_map(self, t_ns: int, cells: list[list[int]]) -> None:
        x_shift, y_shift = self.map_shift if self.map_shift is not None else (None, None)
        self.recorder.field_map(t_ns, cells, x_shift=x_shift, y_shift=y_shift)

    # ------------------------------------------------------------------ bytes

    def _stream(self, bus: int, sender: int, node: int) -> tuple[str, str]:
        if bus != link.NO_BUS:
            master = sender in (link.SENDER_MASTER, link.SENDER_HOST)
            return self.bus_names[bus], REQUEST if master else REPLY
        if node == self.supervisor and sender == TELEMETRY_UART:
            return TELEMETRY_BUS, REPLY
        # A UART wired to nothing else: its own stream, decoded with the motor catalogue.
        return f"{self._node_name(node)}_uart{sender}", REPLY

    def _node_name(self, index: int) -> str:
        """A node's bench name (a record of something else, an engine-side emulator: nodeN)."""
        return self.names[index] if 0 <= index < len(self.names) else f"node{index}"

    def _bytes(self, out: link.Outputs, events: list) -> None:
        """The exchange's bytes as bursts, (t_ns, self._burst, (stream, t_ns, data)) each."""
        if not out.count(link.UART):
            return
        a = _records(out, link.UART, _UART)
        if a is None:  # a record layout this module does not know: the slow, sure way
            recs = out.bytes
            a = np.array([(b.start_ns, b.done_ns, b.bus, b.sender, b.byte, b.node) for b in recs],
                         dtype=[("start", "<u8"), ("done", "<u8"), ("bus", "u1"),
                                ("sender", "u1"), ("byte", "u1"), ("node", "u1")])
        # One stream per bus and direction (the slaves share the return wire), and one per
        # UART on no bus; its bytes in the order their stop bits ended.
        key = np.where(a["bus"] != link.NO_BUS,
                       a["bus"].astype(np.int64) * 2
                       + ~np.isin(a["sender"], (link.SENDER_MASTER, link.SENDER_HOST)),
                       (1 << 20) + a["node"].astype(np.int64) * 256 + a["sender"])
        for k in np.unique(key):
            sel = a[key == k]
            sel = sel[np.argsort(sel["done"], kind="stable")]
            first = sel[0]
            stream = self._stream(int(first["bus"]), int(first["sender"]), int(first["node"]))
            gaps = sel["start"][1:].astype(np.int64) - sel["done"][:-1].astype(np.int64)
            cuts = [0, *(np.nonzero(gaps > BURST_GAP_NS)[0] + 1).tolist(), len(sel)]
            data = sel["byte"].tobytes()
            done = sel["done"].tolist()
            for c0, c1 in zip(cuts[:-1], cuts[1:], strict=True):
                t = done[c1 - 1]
                events.append((t, self._burst, (stream, t, data[c0:c1])))

    def _burst(self, stream: tuple[str, str], t_ns: int, data: bytes) -> None:
        bus, direction = stream
        self.recorder.raw(bus, direction, t_ns, data)
        if bus == TELEMETRY_BUS and direction == REPLY:
            for ev in self._telemetry.feed(data):
                if isinstance(ev, PacketEvent):
                    self._telemetry_packet(t_ns, ev)

    def _telemetry_packet(self, t_ns: int, ev: PacketEvent) -> None:
        if ev.cmd == ord("A") and len(ev.data) == _MEAN.LENGTH:
            r = _MEAN.from_data(ev.data)
            theta = r.theta / 10.0
            self.recorder.pose(t_ns, r.x, r.y, theta, source="odometry")
        elif ev.cmd == ord("$") and len(ev.data) == _MAP_ROW.LENGTH:
            row = _MAP_ROW.from_data(ev.data)
            self.map_shift = (int(row.x_shift), int(row.y_shift))

    # ------------------------------------------------------------------ pins, poses

    def _pin_changes(self, out: link.Outputs) -> list[tuple[int, str, str, int | str]]:
        """The exchange's pin changes, (t_ns, node, pin, level) each, in time order."""
        if not out.count(link.PINS):
            return []
        a = _records(out, link.PINS, _PIN)
        if a is None:
            return [(p.t_ns, self._node_name(p.node), p.pin, _LEVELS[p.state & 3])
                    for p in sorted(out.pins, key=lambda p: p.t_ns)]
        pairs = a["node"].astype(np.int64) * 256 + a["pin"]
        names = self._pin_names
        for i in np.unique(pairs, return_index=True)[1].tolist():
            pair = int(pairs[i])
            if pair not in names:  # the records carry a pin's number; its name comes once
                names[pair] = (self._node_name(int(a["node"][i])), out.pins[i].pin)
        # The records come per node: sorted into one time order.
        order = np.argsort(a["t"], kind="stable")
        levels = _LEVELS
        return [
            (t, *names[pair], levels[state])
            for t, pair, state in zip(a["t"][order].tolist(), pairs[order].tolist(),
                                      (a["state"][order] & 3).tolist(), strict=True)
        ]

    def _poses(self, out: link.Outputs, events: list) -> None:
        """The kinematics' poses, one every pose_every_ns, as (t_ns, recorder.pose, args)."""
        if not out.count(link.POSES):
            return
        pose = self.recorder.pose
        for p in out.poses:
            if p.t_ns >= self._pose_due:
                self._pose_due = p.t_ns + self.pose_every_ns
                events.append((p.t_ns, pose, (p.t_ns, p.x_mm, p.y_mm,
                                              math.degrees(p.theta_rad), "truth")))
