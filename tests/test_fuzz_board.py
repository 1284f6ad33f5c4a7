"""`hil fuzz` against a board on a serial port: the real-time simulator behind its pty, driven
exactly as a board behind a USB adapter (bytes only, wall time). The real firmware must give
no finding; the checksum-skipping mutant, run the same way, must still be caught. The model's
wall-clock conditions and the driver's writes are checked on their own first."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fuzz_support import MUTANT, sim_exe

from hil.engine.process import engine_program
from hil.fuzz import campaign
from hil.fuzz.campaign import Config, run
from hil.fuzz.case import Case, Send
from hil.fuzz.drivers import SerialDriver, TargetUnavailable, WallDriver
from hil.fuzz.model import LINK_JITTER_NS, Conditions, FirmwareModel, Unfollowable
from hil.fuzz.packets import PacketFactory
from hil.fuzz.schedule import Planned, Segment
from hil.targets.base import PINS, SERIAL, VIRTUAL_TIME
from hil.targets.serial_board import SerialBoardTarget, check_schedule
from protocol import Decoder, PacketEvent
from protocol.constants import MC_KD_DEFAULT, MC_KI_DEFAULT, MC_KP_DEFAULT, MC_KVEL_DEFAULT
from protocol.nodes import mc

ID = ord("1")
FAC = PacketFactory()


def test_conditions_of_a_board_and_of_the_simulator():
    board = Conditions.for_capabilities(frozenset({SERIAL}))
    assert board == Conditions(LINK_JITTER_NS, set_id_honoured=True, at_rest=False)
    assert Conditions.for_capabilities(frozenset({SERIAL, PINS, VIRTUAL_TIME})) == Conditions()


def test_an_honoured_id_change_is_drawn_again_but_its_own_id_is_not():
    board = Conditions.for_capabilities(frozenset({SERIAL}))
    model = FirmwareModel(ID, conditions=board)
    with pytest.raises(Unfollowable, match="'2'"):
        model.apply(0, [Send(0, FAC.raw(ID, ord("I"), b"2"))])
    exp = model.apply(0, [Send(0, FAC.raw(ID, ord("I"), b"1")),
                          Send(2_000_000, FAC.raw(ID, ord("P"), b""))])
    assert [chr(r.cmd) for r in exp.replies] == ["P"]
    # under a lowered chip select (the simulator's bench) the same I changes nothing
    FirmwareModel(ID).apply(0, [Send(0, FAC.raw(ID, ord("I"), b"2"))])


def test_on_a_board_counts_and_speed_are_not_held_to_zero():
    request = [Send(0, FAC.raw(ID, ord("A"), b""))]
    sim = FirmwareModel(ID).apply(0, request)
    board = FirmwareModel(ID, conditions=Conditions.for_capabilities(frozenset())).apply(
        0, request)
    assert sim.replies[0].fields == {"counts": 0, "speed": 0}
    assert board.replies[0].fields == {} and board.replies[0].length == sim.replies[0].length


def test_a_read_after_a_cut_packet_waits_for_the_links_jitter_too():
    cut = [Send(0, FAC.raw(ID, ord("W"), b"\x00\x10")[:3])]
    sim = FirmwareModel(ID).apply(0, cut)
    board = FirmwareModel(ID, conditions=Conditions.for_capabilities(frozenset())).apply(0, cut)
    assert board.quiet_ns - sim.quiet_ns == LINK_JITTER_NS


def test_sends_back_to_back_on_the_wire_go_in_one_write():
    drv = SerialDriver("loop://")
    byte = drv.byte_ns
    a = FAC.raw(ID, ord("P"), b"")
    case = Case(0, "valid", [Send(0, a[:2]), Send(int(2 * byte) + 1, a[2:]),
                             Send(int(20 * byte), a), Send(int(20 * byte), FAC.status_read(ID))])
    case.start_ns = 1000
    writes = drv._writes(Segment(1000, 10**9, [Planned(case, None)]))  # type: ignore[arg-type]
    assert writes == [(1000, a), (1000 + int(20 * byte), a + FAC.status_read(ID))]


class _RecordingLink:
    """A WallLink that answers nothing and keeps what the driver asked of it."""

    def __init__(self) -> None:
        self.schedules: list[list[tuple[int, bytes]]] = []
        self.writes: list[bytes] = []

    @property
    def now_ns(self) -> int:
        return time.monotonic_ns()

    def write(self, data: bytes) -> None:
        self.writes.append(data)

    def write_schedule(self, schedule):
        self.schedules.append(list(schedule))
        now = self.now_ns
        return [now + offset for offset, _d in schedule]

    def received(self):
        return []

    def late_input_ns(self) -> int:
        return self.late_ns

    late_ns = 0


REST = (mc.Halt().encode(ID) + mc.SetGains(kp=MC_KP_DEFAULT, ki=MC_KI_DEFAULT,
                                           kd=MC_KD_DEFAULT).encode(ID)
        + mc.SetKvel(kvel=MC_KVEL_DEFAULT).encode(ID))


def test_the_halt_after_a_case_is_the_last_write_of_its_schedule():
    """A client that runs late must not leave a fuzzed speed running into the overload guard:
    the `H` is timed with the case's writes, when the case is over; `K` and `L` with the
    power-up speed loop go with it, so a fuzzed gain or Kvel does not outlive its case."""
    link = _RecordingLink()
    drv = WallDriver(link, ID, reply_timeout_ms=5)
    w = FAC.raw(ID, ord("W"), b"\x00\x10")
    case = Case(0, "valid", [Send(0, w), Send(3_000_000, FAC.status_read(ID))])
    case.start_ns = 0
    drv.run(Segment(0, 4_000_000, [Planned(case, None)]))  # type: ignore[arg-type]
    (plan,) = link.schedules
    assert plan[:-1] == [(0, w), (3_000_000, FAC.status_read(ID))]
    assert plan[-1] == (4_000_000, REST)
    assert link.writes == []  # nothing after the schedule
    # a segment with nothing to send still ends with the halt, written on its own
    empty = Case(0, "quiet", [])
    empty.start_ns = 0
    drv.run(Segment(0, 1_000_000, [Planned(empty, None)]))  # type: ignore[arg-type]
    assert link.writes == [REST] and len(link.schedules) == 1


def test_a_case_the_board_took_late_is_not_judged_and_its_status_is_read_again():
    """A real-time simulator that ran behind the wall clock beyond the model's link jitter
    mistimed the case's bytes: the observation says why it cannot be judged, and the driver
    reads the status once more so nothing latched carries into the next case."""
    link = _RecordingLink()
    drv = WallDriver(link, ID, reply_timeout_ms=1)
    case = Case(0, "valid", [Send(0, FAC.raw(ID, ord("P"), b""))])
    case.start_ns = 0
    seg = Segment(0, 2_000_000, [Planned(case, None)])
    link.late_ns = LINK_JITTER_NS  # within the jitter: judged as usual
    assert drv.run(seg).unjudged == ""  # type: ignore[arg-type]
    assert link.writes == []
    link.late_ns = LINK_JITTER_NS + 1
    obs = drv.run(seg)  # type: ignore[arg-type]
    assert "4.0 ms behind the wall clock" in obs.unjudged
    assert FAC.status_read(ID) in link.writes


def test_a_write_schedule_on_a_port_keeps_its_pauses_and_its_order(monkeypatch):
    port = SerialBoardTarget("loop://")
    port.open()
    try:
        write = port.write
        slow = [0.03]  # the first write runs 30 ms late: the pauses after it stay whole

        def late_write(data: bytes) -> None:
            if slow:
                time.sleep(slow.pop())
            write(data)

        monkeypatch.setattr(port, "write", late_write)
        plan = [(0, b"ab"), (2_000_000, b"cd"), (2_000_000, b"e"), (9_000_000, b"fg")]
        sent = port.write_schedule(plan)
        gaps = [b - a for a, b in zip(sent, sent[1:], strict=False)]
        planned = [b[0] - a[0] for a, b in zip(plan, plan[1:], strict=False)]
        assert gaps[0] >= 30_000_000  # the late write
        assert all(g >= p for g, p in zip(gaps[1:], planned[1:], strict=True)), (gaps, planned)
        got = b""
        for _ in range(200):
            got += b"".join(d for _t, d in port.received())
            if len(got) >= 7:
                break
            time.sleep(0.005)
        assert got == b"abcdefg"
    finally:
        port.close()


@pytest.mark.parametrize(("plan", "why"), [
    ([(5, b"a"), (1, b"b")], "comes before the previous"),
    ([(-1, b"a")], "comes before"),
    ([(0, "text")], "is not bytes"),
    ([(0.5, b"a")], "no integer"),
    ([(0, b"a", 1)], "no \\(offset_ns, bytes\\) pair"),
    ([(20_000_000_000, b"a")], "past 10 s"),
])
def test_a_bad_write_schedule_is_refused_saying_what_is_wrong(plan, why):
    with pytest.raises(ValueError, match=why):
        check_schedule(plan)


# ---------------------------------------------------------------------- over the pty


def _pty_sim(firmware: str) -> Iterator[str]:
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "sim", firmware, "--realtime",
                             "--pty"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line, f"hil sim {firmware} --realtime --pty: {proc.stderr.read()}"  # type: ignore[union-attr]
        yield json.loads(line)["pty"]
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def _needs(name: str) -> Path:
    exe = sim_exe(name)
    if not engine_program().exists():
        pytest.skip(f"{engine_program()} is not built (make -C firmware)")
    return exe


@pytest.fixture
def dspid_pty() -> Iterator[str]:
    yield from _pty_sim(str(_needs("dspid")))


@pytest.fixture
def mutant_pty() -> Iterator[str]:
    yield from _pty_sim(str(_needs(MUTANT)))


def test_a_campaign_over_the_pty_gives_no_finding_on_the_real_firmware(dspid_pty, tmp_path):
    result = run(Config(target=dspid_pty, cases=80, seed=1, jobs=1, minimise=False,
                        reproducers=tmp_path))
    assert result.failed == 0, campaign.summary_table(result)
    assert result.cases == 80 and len(result.counts) >= 8  # the faults a board can take
    assert "framing" in result.skipped and "heartbeat_lost" in result.skipped


def test_the_checksum_skipping_mutant_is_still_caught_over_the_pty(mutant_pty, dspid_pty,
                                                                   tmp_path):
    cfg = {"cases": 15, "seed": 3, "jobs": 1, "minimise": False, "faults": ["checksum"],
           "reproducers": tmp_path}
    bad = run(Config(target=mutant_pty, **cfg))
    good = run(Config(target=dspid_pty, **cfg))
    assert good.failed == 0, campaign.summary_table(good)
    assert bad.failed >= 5, campaign.summary_table(bad)
    assert {f.signature for f in bad.findings} <= {"checksum:status", "checksum:replies",
                                                   "checksum:recovery"}


def test_a_board_that_answers_under_no_known_id_is_refused_with_the_reason(dspid_pty):
    drv = SerialDriver(dspid_pty, node_id=ord("2"))
    drv.open()  # gives the board '2' from the start-up ID
    drv.close()
    with pytest.raises(TargetUnavailable, match="no board answers `R` as '1'.*--id"):
        SerialDriver(dspid_pty, node_id=ord("1")).open()
    again = SerialDriver(dspid_pty, node_id=ord("2"))
    assert again.open().version == b"dsPID 1.0.0 dsPIC30F4012"
    again.close()


def _status_reads(port: SerialBoardTarget, seconds: float) -> list[int]:
    """The board's status, read with `e` every 0.2 s for `seconds`."""
    out = []
    for _ in range(int(seconds / 0.2)):
        time.sleep(0.2)
        port.received()
        port.write(FAC.status_read(ID))
        time.sleep(0.05)
        dec = Decoder()
        replies = [ev for _t, chunk in port.received() for ev in dec.feed(chunk)
                   if isinstance(ev, PacketEvent) and ev.cmd == ord("e")]
        out.extend(int.from_bytes(ev.data, "big", signed=True) for ev in replies[:1])
    return out


def test_the_rest_after_a_case_undoes_a_fuzzed_kvel_that_would_trip_the_overload_guard(
        dspid_pty):
    """A fuzzed `L` of 2^31-1 then a `W`: with `H` alone the loop chatters at full current and
    the guard latches -30 about half a second later (what a case without any `W` then read);
    the driver's rest (H, then K and L with the power-up values) leaves the status at 0."""
    port = SerialBoardTarget(dspid_pty)
    port.open()
    try:
        drv = WallDriver(port, ID, reply_timeout_ms=port.reply_timeout_ms)
        drv.bring_up()
        wild = FAC.raw(ID, ord("L"), (2**31 - 1).to_bytes(4, "big")) + mc.SetSpeed(
            speed=300).encode(ID)
        port.write(wild)
        time.sleep(0.06)
        port.write(mc.Halt().encode(ID))
        assert -30 in _status_reads(port, 1.6)  # the scenario does trip the guard
        port.write(wild)
        time.sleep(0.06)
        port.write(REST)
        assert _status_reads(port, 1.6) == [0] * 8  # eight reads, all answered 0
    finally:
        port.close()
