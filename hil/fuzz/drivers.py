"""How a campaign drives a target of hil/targets: the simulated dsPID (every fault) or a real
board on a serial port (only what travels on the wire).

A driver is small: `open()` brings a fresh board up (powered, enabled, ID assigned, status
clear) and says where virtual time starts; `run(segment)` applies a segment's actions and
returns what the board did; `close()`. The targets themselves are hil/targets' (`sim` with a
bench of one bare dsPID, `serial` for a board); what a driver can do is the target's
capabilities, in the one vocabulary of hil/targets/base.py. A crash or hang of the firmware
raises TargetDied; the campaign restarts the driver and goes on. A simulator killed from
outside (SIGKILL, SIGTERM, ...: not the firmware's doing) raises TargetKilled, which is no
TargetDied: it stops the campaign or the replay instead of becoming a finding.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from hil import pins
from hil.engine.bench import TIMINGS, Bench
from hil.fuzz.case import CurrentSense, HeartbeatGap, HoldRx, Send, StallMain
from hil.fuzz.line import LineTiming
from hil.fuzz.model import HEARTBEAT_PERIOD_NS, LINK_JITTER_NS, MS, US
from hil.fuzz.oracle import Observation, PinEdge, TxByte
from hil.fuzz.packets import PacketFactory
from hil.fuzz.schedule import Segment
from hil.sim import link as v1
from hil.targets.base import TargetError
from protocol import BAUD, Decoder, PacketEvent
from protocol.catalog import default as _catalog
from protocol.constants import MC_KD_DEFAULT, MC_KI_DEFAULT, MC_KP_DEFAULT, MC_KVEL_DEFAULT
from protocol.nodes import mc

if TYPE_CHECKING:
    from hil.engine.session import NodeHandle
    from hil.targets.serial_board import SerialBoardTarget

RESYNC_TRIES = 100  # reply timeouts to wait for a late simulator to keep time again
HEARTBEAT_WIDTH_NS = 20 * US
HEARTBEAT_PHASE_NS = 500 * US  # pulses at 0.5 ms + k ms: away from the case boundaries
DEFAULT_FIRMWARE = "dspid"
LEGACY_SIM = {"dspid_sim": "dspid"}  # executable names of reproducers saved before the engine
_C_STARTUP = _catalog().constants["startup_id"]
_C_FCY = _catalog().constants["fcy_hz"]


class TargetDied(RuntimeError):
    """The firmware crashed or hung; `kind` is 'crash' or 'hang'."""

    def __init__(self, kind: str, detail: str, t_ns: int | None = None) -> None:
        super().__init__(f"{kind}: {detail}")
        self.kind = kind
        self.detail = detail
        self.t_ns = t_ns


class TargetUnavailable(RuntimeError):
    """The target could not be opened (a port that passes the checks but does not open):
    nothing was tested, so it is no finding."""


class RigsExhausted(RuntimeError):
    """A campaign over the farm lost every rig before its shards were done."""


class TargetKilled(RuntimeError):
    """The simulator process was killed by a signal from outside: not a firmware failure."""

    def __init__(self, signum: int, detail: str = "") -> None:
        super().__init__(signum, detail)
        self.signum = signum
        self.detail = detail

    def __str__(self) -> str:
        try:
            name = signal.Signals(self.signum).name
        except ValueError:
            name = str(self.signum)
        return (f"the simulator process was killed by signal {self.signum} ({name}) from "
                f"outside: not a firmware failure, no finding recorded")


@dataclass(frozen=True)
class Session:
    """A freshly opened target: where the campaign's virtual time starts, the firmware's
    version string (learnt with `R`, so `R` replies can be checked), the heartbeat phase."""

    t0_ns: int
    version: bytes | None
    heartbeat_phase_ns: int


class FuzzTarget(Protocol):
    """What a campaign and a replay drive: SimDriver or SerialDriver."""

    kind: str

    def open(self) -> Session: ...

    def run(self, seg: Segment) -> Observation: ...

    def close(self) -> None: ...


def firmware_name(name: str) -> str:
    """A firmware name, the executable names of older reproducers mapped to node names
    (dspid_sim -> dspid, dspid_sim_mutant_x -> dspid_mutant_x)."""
    if "/" in name:
        return name
    return LEGACY_SIM.get(name, name.replace("_sim_", "_"))


class SimDriver:
    """The dsPID firmware alone on a bench of the engine (hil/targets/sim.py), one engine
    process per session; the driver plays the supervisor's heartbeat itself, so that cases
    can leave gaps in it. The vmcu runs in the zero-time mode unless told: the model's windows
    assume code that takes no time, so the timed mode gives false findings (docs/fuzzing.md
    "Known gaps"); races are `hil arrival`'s."""

    kind = "sim"

    def __init__(self, node_id: int = ord("1"), firmware: str | None = None,
                 timeout_s: float = 20.0, timing: str = "zero") -> None:
        from hil.targets.sim import SimTarget

        self.node_id = node_id
        self.firmware = firmware_name(str(firmware or DEFAULT_FIRMWARE))
        self.timeout_s = timeout_s
        if timing not in TIMINGS:
            raise ValueError(f"timing {timing!r}: one of {', '.join(TIMINGS)} (docs/vmcu.md)")
        self.timing = timing
        self.bench = Bench.single(self.firmware, presets={pins.CS: 1, pins.TXEN: 1},
                                  timing=self.timing)
        self.target = SimTarget(bench=self.bench, timeout_s=timeout_s)
        self.capabilities = self.target.capabilities
        self.node: NodeHandle | None = None

    @property
    def description(self) -> str:
        """Which firmware, for reports."""
        return f"sim {self.firmware} on the engine"

    @property
    def pid(self) -> int | None:
        """The engine process (tests kill it to check crash handling)."""
        s = self.target.session
        return s.engine.proc.pid if s is not None else None

    def _died(self, exc: Exception) -> TargetDied | TargetKilled:
        from hil.engine.process import SimCrashed, SimKilled, SimLinkError, SimTimeout

        cause = exc.__cause__ if isinstance(exc, TargetError) and exc.__cause__ else exc
        if isinstance(cause, SimLinkError):
            # the harness asked for something the sim cannot do: a bug here, not a finding
            raise RuntimeError(f"fuzz harness error: {cause}") from exc
        if isinstance(cause, SimKilled):
            return TargetKilled(cause.signal, str(cause).splitlines()[0])
        if isinstance(cause, SimTimeout):
            return TargetDied("hang", str(cause).splitlines()[0])
        if isinstance(cause, SimCrashed):
            last = cause.last
            kind = "hang" if isinstance(last, v1.Hang) or cause.status == 4 else "crash"
            tail = cause.stderr_tail.strip().splitlines()[-8:]
            return TargetDied(kind, "; ".join([str(cause).splitlines()[0], *tail]),
                              getattr(last, "t_ns", None))
        return TargetDied("crash", str(exc))

    def _run(self, until_ns: int):
        from hil.engine.process import SimError

        try:
            return self.target.run(until_ns, check_ns=0)
        except (TargetError, SimError, OSError) as exc:
            raise self._died(exc) from exc

    def open(self) -> Session:
        """Start the bench, give the controller its ID, learn its version."""
        from hil.engine.process import SimError

        try:
            self.target.open()
        except (TargetError, SimError, OSError) as exc:
            raise self._died(exc) from exc
        node = self.node = self.target.node(0)
        fac = PacketFactory()
        t = HEARTBEAT_PHASE_NS
        warm = 12 * MS
        while t < warm:
            node.heartbeat(at=t, width_ns=HEARTBEAT_WIDTH_NS)
            t += HEARTBEAT_PERIOD_NS
        startup = ord("9")
        if self.node_id != startup:
            node.uart_send(fac.raw(startup, ord("I"), bytes((self.node_id,))), at=1 * MS)
        node.set_pin(pins.CS, 0, at=3 * MS)
        node.uart_send(fac.raw(self.node_id, ord("R"), b""), at=4 * MS)
        node.uart_send(fac.status_read(self.node_id), at=9 * MS)
        out = self._run(warm)
        version = startup_version(bytes(b.byte for b in out.bytes), self.node_id)
        return Session(warm, version, HEARTBEAT_PHASE_NS)

    def run(self, seg: Segment) -> Observation:
        """Queue the segment's inputs, run to its end, collect the outputs."""
        node = self.node
        if node is None:
            raise TargetError("run() before open(): the fuzz target is not open")
        gaps: list[tuple[int, int]] = []
        for p in seg.cases:
            s = p.case.start_ns
            for a in p.case.actions:
                if isinstance(a, Send):
                    node.uart_send(a.data, a.flags or None, at=s + a.t)
                elif isinstance(a, HoldRx):
                    node.hold_irq("U1RX", s + a.t, s + a.t1)
                elif isinstance(a, StallMain):
                    node.hold_main(s + a.t, s + a.t1)
                elif isinstance(a, HeartbeatGap):
                    gaps.append((s + a.t, s + a.t1))
                elif isinstance(a, CurrentSense):
                    node.adc_volts("AN1", a.volts, at=s + a.t)
        self._heartbeats(seg.start_ns, seg.end_ns, gaps)
        out = self._run(seg.end_ns)
        names = v1.PIN_STATES
        return Observation([TxByte(b.done_ns, b.byte) for b in out.bytes],
                           [PinEdge(p.t_ns, p.pin, names[p.state & 3]) for p in out.pins])

    def _heartbeats(self, t0: int, t1: int, gaps: list[tuple[int, int]]) -> None:
        node = self.node
        if node is None:
            raise TargetError("the fuzz target is not open")
        for t in heartbeat_times(t0, t1, gaps):
            node.heartbeat(at=t, width_ns=HEARTBEAT_WIDTH_NS)

    def close(self) -> None:
        """Stop the engine (a dead one too)."""
        try:
            self.target.close()
        except Exception:  # noqa: BLE001 - a dying process must not stop the campaign
            pass
        self.node = None


def startup_version(replies: bytes, node_id: int) -> bytes:
    """The version string the node answered `R` with in the bytes it sent at start-up;
    TargetDied when there is none (the ID assignment failed, the firmware did not start)."""
    version = None
    for ev in Decoder().feed(replies):
        if isinstance(ev, PacketEvent) and ev.cmd == ord("R") and ev.id == node_id:
            version = ev.data
    if version is None:
        raise TargetDied("crash", "no reply to R at start-up (ID assignment failed?)")
    return version


def heartbeat_times(t0: int, t1: int, gaps: list[tuple[int, int]]) -> Iterator[int]:
    """The heartbeat pulses in [t0, t1): every HEARTBEAT_PERIOD_NS at HEARTBEAT_PHASE_NS,
    except those inside one of the [start, end) gaps (a case's HeartbeatGap)."""
    period = HEARTBEAT_PERIOD_NS
    t = -((-(t0 - HEARTBEAT_PHASE_NS)) // period) * period + HEARTBEAT_PHASE_NS
    gaps = sorted(gaps)
    g = 0
    while t < t1:
        while g < len(gaps) and gaps[g][1] <= t:
            g += 1
        if not (g < len(gaps) and gaps[g][0] <= t < gaps[g][1]):
            yield t
        t += period


class WallLink(Protocol):
    """A byte link to a board in wall time: what WallDriver drives (a SerialBoardTarget, or a
    wall-clock rig of the farm through hil/farm/fuzz.py's FarmWallLink)."""

    @property
    def now_ns(self) -> int: ...

    def write(self, data: bytes) -> None: ...

    def write_schedule(self, schedule: Sequence[tuple[int, bytes]]) -> list[int]:
        """Write each `(offset_ns, data)` at its offset from now, a pause never shorter
        than planned, timed next to the port; the link-clock times the writes went out."""
        ...

    def received(self) -> list[tuple[int, bytes]]: ...

    def late_input_ns(self) -> int:
        """How far behind the wall clock the board took its input since the last call (0 for
        a board: its UART takes bytes as they come; the real-time simulator reports it)."""
        ...


class WallDriver:
    """How a campaign drives a board in wall time over a byte link (`WallLink`): bytes only.
    Faults that need the UART model, interrupt hold-offs, the heartbeat or the current sense
    are skipped (with the reason); LED and H-bridge checks need pins and are not made; the
    status is read over the protocol like everything else. One implementation for a board on
    a serial port (SerialDriver) and a wall-clock rig of the farm (hil/farm/fuzz.py).

    What a wall-clock link changes, and how the driver and the model (Conditions) meet it
    (docs/fuzzing.md "A real board"):

    * the board's chip select is tied high (the harness cannot lower it), so `I` is honoured:
      `bring_up()` finds the board under its ID or gives it the ID from the start-up ID, and
      the model never lets a case give it another;
    * sends that follow each other on the wire go in one write (the model has them back to
      back; separate writes would let the host's scheduling put gaps inside a packet), and a
      case's writes go as one schedule with their planned offsets (`write_schedule`), timed
      by the process next to the port (this one for a port, the serving process for a rig of
      the farm): every write waits at least its planned pause after the previous one, a pause
      can only grow there, and what that process adds is the model's `LINK_JITTER_NS`;
    * a case's replies are read until the supervisor's reply timeout has passed after the last
      one was due (`reply_timeout_ms` of the target), so they do not leak into the next case;
    * the board has a motor: `H` after every case stops what a fuzzed `W` started before the
      overload guard (-30 after 500 ms over the limit) can trip, and `K`/`L` with the
      catalogue's power-up gains and Kvel undo a fuzzed speed loop (an unstable one trips the
      guard too); they are the last write of the case's schedule, when the case is over, so
      they are timed next to the port too;
    * a real-time simulator that fell behind the wall clock during a case (on a loaded host)
      took the case's bytes at its slice times, not at theirs, so pauses moved by as much: it
      says so (`late_input_ns`, asked after the case's reply window), and beyond the model's
      `LINK_JITTER_NS` the case is not judged (`Observation.unjudged`, counted apart) and the
      board's status is read once more, so what the mistimed bytes latched does not carry
      into the next case.

    Errors of the link (TargetError) become what `died(error)` makes of them: by default a
    TargetDied crash (a port that fails mid-case), the farm's driver maps them its own way.
    """

    kind = "serial"
    STARTUP_ID = ord(str(_C_STARTUP))
    BRING_UP_TRIES = 3

    def __init__(self, link: WallLink, node_id: int, *, reply_timeout_ms: int,
                 baud: int = BAUD, where: str = "the board",
                 died: Callable[[TargetError], Exception] | None = None) -> None:
        self.link = link
        self.node_id = node_id
        self.baud = baud
        self.where = where
        self._died = died or (lambda e: TargetDied("crash", str(e)))
        # how late a reply may be and still count: the supervisor's reply timeout for a board
        # (USB adapter and host scheduling on top of line time)
        self.latency_ns = reply_timeout_ms * MS
        self.byte_ns = LineTiming(int(_C_FCY), baud).byte_ns
        # `H` after every case: a fuzzed speed runs for one case at most (under 100 ms), never
        # the overload guard's 500 ms; and the speed loop's power-up gains and Kvel with it, so
        # a fuzzed `K` or `L` (a Kvel of 2^31-1 makes the loop unstable: the wheel chatters
        # at full current after the next `W` and trips the guard half a second later) does
        # not outlive its case either. None has a reply or latches anything.
        self._rest = (mc.Halt().encode(node_id)
                      + mc.SetGains(kp=MC_KP_DEFAULT, ki=MC_KI_DEFAULT,
                                    kd=MC_KD_DEFAULT).encode(node_id)
                      + mc.SetKvel(kvel=MC_KVEL_DEFAULT).encode(node_id))

    def bring_up(self) -> bytes:
        """Find the board under its ID (or give it the ID from the start-up ID), learn its
        version with `R`, clear its status with `e`; its version. TargetUnavailable when no
        board answers."""
        fac = PacketFactory()
        me, startup = self.node_id, self.STARTUP_ID
        version = self._ask(fac.raw(me, ord("R"), b""), me, ord("R"))
        if version is None and me != startup:
            if self._ask(fac.raw(startup, ord("R"), b""), startup, ord("R")) is not None:
                self.link.write(fac.raw(startup, ord("I"), bytes((me,))))
                version = self._ask(fac.raw(me, ord("R"), b""), me, ord("R"))
        if version is None:
            raise TargetUnavailable(
                f"{self.where}: no board answers `R` as {chr(me)!r} (nor as the start-up ID "
                f"{chr(startup)!r}, to be given {chr(me)!r} with `I`) within "
                f"{self.latency_ns // MS} ms, {self.BRING_UP_TRIES} tries each: is it powered, "
                f"on this port at {self.baud} baud, with its chip select (CN5) and TX enable "
                f"(INT1) tied high? Or give its ID with --id (docs/fuzzing.md \"A real board\")")
        self.link.write(self._rest)  # a wheel an earlier campaign left turning stops
        if self._ask(fac.status_read(me), me, ord("e")) is None:
            raise TargetUnavailable(f"{self.where}: the board answered `R` as {chr(me)!r} but "
                                    f"not `e` (docs/fuzzing.md \"A real board\")")
        return version

    def _ask(self, request: bytes, node_id: int, cmd: int) -> bytes | None:
        """Write a request and wait up to the reply timeout for its reply (a few tries: a
        board just opened may miss the first; a try the board took late, a real-time
        simulator behind the wall clock, does not count); its data, or None."""
        link = self.link
        tries = late = 0
        while tries < self.BRING_UP_TRIES:
            if link.late_input_ns() > LINK_JITTER_NS and late < RESYNC_TRIES:
                late += 1  # the last try's silence says nothing of the board
            else:
                tries += 1
            link.received()  # what came before is no reply to this
            link.write(request)
            dec = Decoder()
            end = link.now_ns + self.latency_ns
            while link.now_ns < end:
                for _t, chunk in link.received():
                    for ev in dec.feed(chunk):
                        if isinstance(ev, PacketEvent) and ev.id == node_id and ev.cmd == cmd:
                            return ev.data
                time.sleep(0.001)
        return None

    def _writes(self, seg: Segment) -> list[tuple[int, bytes]]:
        """The segment's sends as writes: a send that starts within a byte time of the end of
        the one before on the wire (or before it) joins its write."""
        out: list[tuple[int, bytearray]] = []
        wire_free = float("-inf")
        for t, data in sorted(((p.case.start_ns + a.t, a.data) for p in seg.cases
                               for a in p.case.actions if isinstance(a, Send)),
                              key=lambda w: w[0]):
            if out and t <= wire_free + self.byte_ns:
                out[-1][1].extend(data)
            else:
                out.append((t, bytearray(data)))
            wire_free = max(t, wire_free) + len(data) * self.byte_ns
        return [(t, bytes(d)) for t, d in out]

    def run(self, seg: Segment) -> Observation:
        """Write the segment's writes as one schedule from the first one's time (never
        sooner after the previous write than planned), read what arrives until the segment is
        over plus the reply timeout. Times in the observation are the segment's own, so the
        oracle can attribute replies to cases."""
        obs = Observation()
        link = self.link
        try:
            base = link.now_ns - seg.start_ns
            late = 0  # how far the writes ran behind the plan
            writes = self._writes(seg)
            if writes:
                first = writes[0][0]
                while (now := link.now_ns) < base + first:
                    self._read(obs, base)
                    time.sleep(min(0.0005, (base + first - now) / 1e9))
                # the `H` goes in the schedule too, when the case is over (its replies are
                # sent by then; the window for late ones is still open, and H, K and L add
                # none): timed next to the port like the case's writes, so a client that runs
                # late cannot leave a fuzzed speed running into the overload guard, and their
                # line time is over before the next case starts
                halt_at = max(seg.end_ns, writes[-1][0])
                sent = link.write_schedule([(t - first, data) for t, data in writes]
                                           + [(halt_at - first, self._rest)])
                # the plan starts where its first write went out on the link's clock (a
                # query to a rig of the farm arrives when it arrives): the replies are
                # timed from there, and `late` is what the link's side added after it
                base = sent[0] - first
                late = max(0, *(s - base - t
                                for s, (t, _d) in zip(sent[:len(writes)], writes, strict=True)))
            end = base + seg.end_ns + late + self.latency_ns
            # the link stamps what it reads (a rig of the farm with its own clock), so one
            # read at the end of the reply window gets it all: no query per millisecond
            while (now := link.now_ns) < end:
                time.sleep(min(0.005, (end - now) / 1e9))
            if not writes:
                link.write(self._rest)
            self._read(obs, base)
            behind = link.late_input_ns()
            if behind > LINK_JITTER_NS:  # more than the model lets a pause move
                obs.unjudged = (f"the real-time simulator ran {behind / 1e6:.1f} ms behind the "
                                "wall clock during the case (a loaded host): its bytes were "
                                "taken at the simulator's times, not at theirs")
                self._resync()
        except TargetError as e:
            raise self._died(e) from e
        # a board answers late: everything read belongs to this segment's (single) case
        obs.tx = [TxByte(min(max(t, seg.start_ns), seg.end_ns - 1), b) for t, b in obs.tx]
        return obs

    def _resync(self) -> None:
        """After a case the board ran late in: once it keeps time again (a few tries), and
        the replies it still owed have come and gone, read its status, which clears what the
        mistimed bytes latched."""
        for _ in range(RESYNC_TRIES):
            time.sleep(self.latency_ns / 1e9)
            if self.link.late_input_ns() <= LINK_JITTER_NS:
                break
        time.sleep(self.latency_ns / 1e9)
        self._ask(PacketFactory().status_read(self.node_id), self.node_id, ord("e"))

    def _read(self, obs: Observation, base: int) -> None:
        for t, chunk in self.link.received():
            obs.tx.extend(TxByte(t - base, b) for b in chunk)


class SerialDriver(WallDriver):
    """A real motor controller behind a pyserial URL (hil/targets/serial_board.py), driven
    in wall time as WallDriver says."""

    def __init__(self, url: str, node_id: int = ord("1"), baud: int = BAUD,
                 target: SerialBoardTarget | None = None) -> None:
        """`target`: the port's target when it is not a plain SerialBoardTarget of `url` (the
        real-time simulator behind its pty, `pty-sim`, which reports when it runs late)."""
        from hil.targets.serial_board import SerialBoardTarget

        self.url = url
        self.target = target or SerialBoardTarget(url, baud=baud)
        super().__init__(self.target, node_id, reply_timeout_ms=self.target.reply_timeout_ms,
                         baud=baud, where=url)
        self.capabilities = self.target.capabilities
        self.firmware = url

    @property
    def description(self) -> str:
        """The port, for reports."""
        return self.target.description

    def open(self) -> Session:
        """Open the port and bring the board up (WallDriver.bring_up); time starts then."""
        try:
            self.target.open()
        except TargetError as e:
            raise TargetUnavailable(f"{self.url}: {e}") from e
        try:
            version = self.bring_up()
        except TargetError as e:
            self.target.close()
            raise TargetDied("crash", str(e)) from e
        except TargetUnavailable:
            self.target.close()
            raise
        return Session(0, version, 0)

    def close(self) -> None:
        """Close the port."""
        self.target.close()


def make_driver(target: str, node_id: int = ord("1"), firmware: str | None = None,
                timing: str = "zero"):
    """The driver of a campaign's target: 'sim' (its vmcu in the time model `timing`),
    'pty-sim' (the simulator in real time behind its pty, driven as a board) or a pyserial
    URL / device path."""
    if target == "sim":
        return SimDriver(node_id, firmware, timing=timing)
    if target == "pty-sim":
        from hil.targets.pty_sim import PtySimTarget

        return SerialDriver("pty-sim", node_id, target=PtySimTarget())
    return SerialDriver(target.removeprefix("serial:"), node_id)
