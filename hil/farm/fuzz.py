"""Fuzz campaigns over the farm: `hil fuzz --farm [PATTERN]` (docs/farm.md, docs/fuzzing.md).

A campaign's batches (each a list of case indices on a fresh target: hil/fuzz/campaign.py)
are its shards. Every free rig whose name matches PATTERN runs shards, one after another,
each on a freshly powered rig under its lock; the results are merged in batch order, so the
same seed gives the same merged result whatever the number of rigs. A rig that stops
answering mid-shard (its serving process died, someone broke the lock) is dropped and its
shard is put back for another rig; a firmware crash or hang is a finding, as on a local sim.

The driver (`FarmDriver`) is the campaign's SimDriver/SerialDriver over the step interface:
on a rig in virtual time (a served simulator, served with --timing zero) a segment of cases is
one step with every input placed to the nanosecond; on a wall-clock rig (pty-sim, a board)
the driver is hil/fuzz/drivers.py's WallDriver, the very code of `hil fuzz` on a serial port,
over the rig's steps (FarmWallLink): the board's ID found or assigned at open, `R` and `e`,
sends that follow each other in one write, a case's writes in one schedule the serving
process times next to the port (ctl/schedule), replies drained until the reply timeout, `H`
after every case, and the model's board Conditions (from the rig's capabilities).
"""

from __future__ import annotations

import fnmatch
import queue
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from hil import pins
from hil.farm.client import FarmError, FirmwareDied, RigGone, ZenohTarget, list_rigs, shared_session
from hil.fuzz.case import CurrentSense, HeartbeatGap, HoldRx, Send, StallMain
from hil.fuzz.drivers import (
    HEARTBEAT_PHASE_NS,
    HEARTBEAT_WIDTH_NS,
    RigsExhausted,
    Session,
    TargetDied,
    TargetKilled,
    TargetUnavailable,
    WallDriver,
    heartbeat_times,
    startup_version,
)
from hil.fuzz.model import HEARTBEAT_PERIOD_NS, MS
from hil.fuzz.oracle import Observation, PinEdge, TxByte
from hil.fuzz.packets import PacketFactory
from hil.fuzz.schedule import Segment
from hil.targets.base import (
    MAIN_STALL,
    VIRTUAL_TIME,
    AnalogLevel,
    IrqHold,
    PinLevel,
    StepInputs,
    StepOutputs,
    TargetError,
    UartFault,
    WireBytes,
)

FLAG_NAMES = ((1, "framing"), (2, "parity"), (4, "break"))  # the vmcu's bits (hil/sim/link)


class RigLost(RuntimeError):
    """The rig stopped answering (not the firmware's doing): rerun its shard elsewhere."""


class FarmDriver:
    """A campaign's driver on one rig of the farm."""

    def __init__(self, rig: str, node_id: int = ord("1"), *, connect: str | None = None,
                 lock_wait_s: float = 30.0) -> None:
        self.rig = rig
        self.node_id = node_id
        try:
            self.target = ZenohTarget(rig, session=shared_session(
                connect.split(",") if connect else None), lock_wait_s=lock_wait_s)
        except FarmError as e:  # listed a moment ago, gone now
            raise RigLost(str(e)) from e
        self.capabilities = self.target.capabilities
        self.virtual = VIRTUAL_TIME in self.capabilities
        # a wall-clock rig is judged as a board is (hil/fuzz/campaign.py: kind "serial")
        self.kind = "farm" if self.virtual else "serial"
        self.firmware = str(self.target.info.get("description", rig))
        timing = self.target.info.get("timing")
        if self.virtual and timing != "zero":
            raise ValueError(
                f"rig {rig} runs the vmcu in {timing or 'an unknown'} time mode; the fuzz "
                "model assumes zero-time code (docs/fuzzing.md): serve it with "
                f"`hil farm serve --name {rig} --target sim --timing zero`")
        self.wall: WallDriver | None = None
        self.link = FarmWallLink(self.target)
        if not self.virtual:
            self.wall = WallDriver(self.link, node_id,
                                   reply_timeout_ms=self.target.reply_timeout_ms,
                                   where=f"rig {rig}", died=self._died)

    @property
    def description(self) -> str:
        """The rig, for reports."""
        return self.target.description

    def _died(self, e: TargetError) -> Exception:
        if isinstance(e, FirmwareDied):
            if e.died == "killed":
                return TargetKilled(9, str(e))
            return TargetDied(e.died, str(e), e.t_ns)
        if isinstance(e, RigGone) or "only its holder" in str(e) or "not locked" in str(e):
            return RigLost(str(e))
        return TargetDied("crash", str(e))

    def _step(self, until_ns: int, inp: StepInputs, out: StepOutputs) -> None:
        try:
            self.target.step(until_ns, inp, out)
        except FarmError as e:
            raise self._died(e) from e

    def open(self) -> Session:
        """Lock and power the rig; on a rig in virtual time, assign the ID and learn the
        version (as SimDriver does), on a wall-clock rig bring the board up as SerialDriver
        does (WallDriver.bring_up)."""
        try:
            self.target.open()
        except RigGone as e:
            raise RigLost(str(e)) from e
        except FarmError as e:
            raise TargetUnavailable(str(e)) from e
        if self.wall is not None:
            self.link.reset()
            try:
                board_version = self.wall.bring_up()
            except TargetError as e:
                self.close()
                raise self._died(e) from e
            except TargetUnavailable:
                self.close()
                raise
            return Session(0, board_version, 0)
        inp = StepInputs()
        inp.pins += [PinLevel(0, 0, pins.CHIP_SELECT, 1), PinLevel(0, 0, pins.TX_ENABLE, 1)]
        warm = 12 * MS
        t = HEARTBEAT_PHASE_NS
        while t < warm:
            _pulse(inp, t)
            t += HEARTBEAT_PERIOD_NS
        fac = PacketFactory()
        startup = ord("9")
        if self.node_id != startup:
            inp.wire.append(WireBytes(1 * MS, fac.raw(startup, ord("I"), bytes((self.node_id,)))))
        inp.pins.append(PinLevel(3 * MS, 0, pins.CHIP_SELECT, 0))
        inp.wire.append(WireBytes(4 * MS, fac.raw(self.node_id, ord("R"), b"")))
        inp.wire.append(WireBytes(9 * MS, fac.status_read(self.node_id)))
        inp.pins.sort(key=lambda p: p.t_ns)
        out = StepOutputs()
        self._step(warm, inp, out)
        version = startup_version(b"".join(c.data for c in out.tx), self.node_id)
        return Session(warm, version, HEARTBEAT_PHASE_NS)

    def run(self, seg: Segment) -> Observation:
        """A segment's inputs in one step (virtual time), or case by case in wall time."""
        return self._run_virtual(seg) if self.wall is None else self.wall.run(seg)

    def _run_virtual(self, seg: Segment) -> Observation:
        inp = StepInputs()
        gaps: list[tuple[int, int]] = []
        for p in seg.cases:
            s = p.case.start_ns
            for a in p.case.actions:
                if isinstance(a, Send):
                    if a.flags:
                        inp.uart_faults.append(UartFault(0, s + a.t, a.data, tuple(
                            _flag_name(f) for f in a.flags)))
                    else:
                        inp.wire.append(WireBytes(s + a.t, a.data))
                elif isinstance(a, HoldRx):
                    inp.hold_irq.append(IrqHold(0, "U1RX", s + a.t, s + a.t1))
                elif isinstance(a, StallMain):
                    if MAIN_STALL not in self.capabilities:
                        raise ValueError(f"rig {self.rig} cannot stall the main loop")
                    self._main_stall(s + a.t, s + a.t1)
                elif isinstance(a, HeartbeatGap):
                    gaps.append((s + a.t, s + a.t1))
                elif isinstance(a, CurrentSense):
                    inp.adc.append(AnalogLevel(0, s + a.t, 1, a.volts))
        self._heartbeats(inp, seg.start_ns, seg.end_ns, gaps)
        out = StepOutputs()
        self._step(seg.end_ns, inp, out)
        return Observation([TxByte(c.t_ns, b) for c in out.tx for b in c.data],
                           [PinEdge(p.t_ns, p.pin, _state(p)) for p in out.pins])

    def _main_stall(self, t0_ns: int, t1_ns: int) -> None:
        try:
            self.target.control("fault", kind="main_stall", mc=0, t0_ns=t0_ns, t1_ns=t1_ns)
        except FarmError as e:
            raise self._died(e) from e

    @staticmethod
    def _heartbeats(inp: StepInputs, t0: int, t1: int, gaps: list[tuple[int, int]]) -> None:
        for t in heartbeat_times(t0, t1, gaps):
            _pulse(inp, t)

    def close(self) -> None:
        """Power off and release the rig (a rig already gone too)."""
        try:
            self.target.close()
        except Exception:  # noqa: BLE001 - a dying rig must not stop the campaign
            pass


class FarmWallLink:
    """A wall-clock rig as WallDriver's byte link: a write is one step carrying the bytes,
    a case's timed writes one `schedule` control query the serving process executes, a read
    one step to now; what a step brings back is kept for the next read. The rig's
    clock is its last reply's `now_ns` plus the time passed here since that reply (never
    ahead of the rig's own, so a step to it does not wait)."""

    def __init__(self, target: ZenohTarget) -> None:
        self.target = target
        self._rx: list[tuple[int, bytes]] = []
        self._late_ns = 0
        self.reset()

    def reset(self) -> None:
        """The rig was just opened: its clock is its open reply's, nothing is read yet."""
        self._rx.clear()
        self._mark = (self.target.now_ns, time.monotonic_ns())

    @property
    def now_ns(self) -> int:
        """The rig's wall clock, estimated between steps."""
        rig, local = self._mark
        return rig + time.monotonic_ns() - local

    def _step(self, inp: StepInputs) -> None:
        out = StepOutputs()
        self.target.step(self.now_ns, inp, out)
        self._mark = (self.target.now_ns, time.monotonic_ns())
        self._rx.extend((c.t_ns, c.data) for c in out.tx)
        self._late_ns = max([self._late_ns, *(n.late_ns for n in out.notes)])

    def write(self, data: bytes) -> None:
        """The bytes on the rig's wire now (what came back meanwhile is kept)."""
        inp = StepInputs()
        inp.wire.append(WireBytes(self.now_ns, data))
        self._step(inp)

    def write_schedule(self, schedule: Sequence[tuple[int, bytes]]) -> list[int]:
        """A case's writes with their offsets in one control query (`schedule`): the serving
        process times them next to the port, so neither zenoh nor this process's
        scheduling moves a pause inside a packet; the rig-clock times they went out."""
        sent = self.target.write_schedule(schedule)
        self._mark = (self.target.now_ns, time.monotonic_ns())
        return sent

    def late_input_ns(self) -> int:
        """The most the rig's board took its input behind the wall clock since the last call,
        up to now: the late-input notes of its steps and the serving process's answer to a
        `late` control query (a real-time simulator's own account, asked there); 0 for a
        board."""
        asked = int(self.target.control("late").get("late_ns", 0))
        late, self._late_ns = max(self._late_ns, asked), 0
        return late

    def received(self) -> list[tuple[int, bytes]]:
        """The chunks the rig read since the last call, time-stamped by the rig."""
        self._step(StepInputs())
        out, self._rx = self._rx, []
        return out


def _pulse(inp: StepInputs, t: int) -> None:
    inp.pins.append(PinLevel(t, 0, "heartbeat", 1))
    inp.pins.append(PinLevel(t + HEARTBEAT_WIDTH_NS, 0, "heartbeat", 0))


def _flag_name(bits: int) -> str:
    return "+".join(name for bit, name in FLAG_NAMES if bits & bit)


def _state(p: PinLevel) -> str:
    if p.pin == pins.TX:
        return "driven" if p.level else "z"
    return "1" if p.level else "0"


def free_rigs(pattern: str, connect: str | None = None) -> list[dict[str, Any]]:
    """The free rigs whose names match `pattern`; ValueError when there is none, or when they
    differ in capabilities (the same seed must give the same cases on each)."""
    rigs = list_rigs(shared_session(connect.split(",") if connect else None))
    match = [r for r in rigs if fnmatch.fnmatchcase(r["name"], pattern)]
    free = [r for r in match if r.get("state") == "free"]
    if not free:
        busy = ", ".join(f"{r['name']} ({r.get('state')})" for r in match) or "none"
        raise ValueError(f"--farm {pattern}: no free rig matches (matching: {busy}); "
                         "`hil farm ls` lists the rigs")
    caps = {tuple(r.get("capabilities", ())) for r in free}
    if len(caps) > 1:
        raise ValueError(
            f"--farm {pattern}: the free rigs differ in capabilities "
            f"({'; '.join(r['name'] + ': ' + ','.join(r['capabilities']) for r in free)}); "
            "narrow the pattern to rigs of one kind")
    return free


def run_shards(batches: list[list[int]], rigs: list[str],
               run: Callable[[str, list[int]], Any], merge: Callable[[Any], None],
               on_lost: Callable[[str, str], None] | None = None) -> None:
    """Run `run(rig, batch)` for every batch over the rigs (a thread per rig), merging the
    results in batch order; a rig that raises RigLost is dropped and its batch rerun by
    another. RigsExhausted when every rig is lost before the batches are done."""
    todo: queue.Queue[int] = queue.Queue()
    for i in range(len(batches)):
        todo.put(i)
    done: dict[int, Any] = {}  # finished, not merged yet
    finished = [0]
    cond = threading.Condition()
    alive = set(rigs)
    failure: list[BaseException] = []

    def worker(rig: str) -> None:
        while True:
            with cond:
                if failure or finished[0] == len(batches):
                    return
            try:
                i = todo.get(timeout=0.05)
            except queue.Empty:
                continue
            try:
                res = run(rig, batches[i])
            except RigLost as e:
                todo.put(i)
                with cond:
                    alive.discard(rig)
                    cond.notify_all()
                if on_lost is not None:
                    on_lost(rig, str(e))
                return
            except BaseException as e:  # noqa: BLE001 - handed to the campaign's thread
                with cond:
                    failure.append(e)
                    cond.notify_all()
                return
            with cond:
                done[i] = res
                finished[0] += 1
                cond.notify_all()

    threads = [threading.Thread(target=worker, args=(r,), name=f"shard-{r}", daemon=True)
               for r in rigs]
    for t in threads:
        t.start()
    nxt = 0
    with cond:
        while nxt < len(batches):
            while nxt in done:
                merge(done.pop(nxt))
                nxt += 1
            if nxt >= len(batches):
                break
            if failure:
                raise failure[0]
            if not alive:
                raise RigsExhausted(f"every rig of the farm was lost with {len(batches) - nxt} "
                                   "shard(s) left; see the messages above")
            cond.wait(0.1)
    for t in threads:
        t.join(1)
