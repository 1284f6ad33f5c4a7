"""The real-time simulator running behind the wall clock (a loaded host): it says so, the
pty-sim target turns what it says into late-input notes, and a fuzz campaign does not judge
the cases it ran late in (their bytes entered the UART at the simulator's slice times, not at
their own, so the model's pauses no longer hold). The lateness is made here by stopping the
engine process (SIGSTOP) for a while, as a busy host's scheduler does."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import pytest
from farm_support import needs_sim

from hil.farm import wire
from hil.farm.fuzz import FarmWallLink
from hil.fuzz.campaign import Config, run, summary_table
from hil.targets.base import StepInputs, StepOutputs, TargetNote
from hil.targets.pty_sim import PtySimTarget, late_note, parse_late_line

pytestmark = needs_sim
STOP_S = 0.15


def _engine_of(pid: int) -> int:
    """The engine process under `hil sim` (its only child)."""
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            kids = [int(x) for x in f.read().split()]
        if kids:
            return kids[0]
        time.sleep(0.01)
    raise AssertionError(f"hil sim (pid {pid}) started no engine")


def _stall(pid: int, seconds: float = STOP_S) -> None:
    """Stop a process for `seconds`, as a host too busy to run it does."""
    os.kill(pid, signal.SIGSTOP)
    try:
        time.sleep(seconds)
    finally:
        os.kill(pid, signal.SIGCONT)


@pytest.mark.parametrize(("line", "parsed"), [
    ('{"t_ns": 300000000, "late_ns": 150277312}\n', (300000000, 150277312, None)),
    ('{"t_ns": 7000000, "sync": 3, "late_ns": 0}', (7000000, 0, 3)),
    ('{"t_ns": 5, "pin": "led1", "value": "1"}', None),
    ('{"late_ns": "soon"}', None),
    ("not json", None),
    ("[1, 2]", None),
])
def test_late_lines_are_parsed_and_nothing_else_is_taken_for_one(line, parsed):
    assert parse_late_line(line) == parsed


def test_the_real_time_simulator_reports_when_it_runs_behind_the_wall_clock():
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime",
                             "--pty"], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        assert json.loads(proc.stdout.readline())["pty"].startswith("/dev/pts/")
        time.sleep(0.2)
        _stall(_engine_of(proc.pid))
        time.sleep(0.3)
    finally:
        proc.terminate()
        out, _ = proc.communicate(timeout=20)
    late = [parse_late_line(x) for x in out.splitlines()]
    reports = [r for r in late if r is not None]
    assert reports, f"no late report after a {STOP_S} s stop in:\n{out[:2000]}"
    # the first report of the stop says about how long it was; the later ones, taken while the
    # simulator catches up, shrink to nothing (it is reported again each 10 ms of its time)
    worst = max(r[1] for r in reports)
    assert 0.8 * STOP_S * 1e9 <= worst <= 10 * STOP_S * 1e9
    assert all(r[1] > 2_000_000 for r in reports)  # only beyond 2 ms
    assert proc.returncode == 0


def test_a_clock_request_is_answered_at_once_and_by_a_stopped_simulator_when_it_runs_again():
    target = PtySimTarget()
    target.open()
    try:
        assert target.engine_pid is not None and target.proc is not None
        assert target.engine_pid == _engine_of(target.proc.pid)  # the pty line names it
        target.late_input_ns()  # whatever the start-up cost
        t0 = time.monotonic()
        target.late_input_ns()
        assert time.monotonic() - t0 < 2.0  # answered (bounded: it must come, not come fast)
        os.kill(target.engine_pid, signal.SIGSTOP)
        threading.Timer(0.4, os.kill, (target.engine_pid, signal.SIGCONT)).start()
        late = target.late_input_ns()
        assert late >= 0.3e9, late  # it answered after it ran again, saying how late it was
        # one that never answers (stopped for good) is taken as late by the whole wait
        os.kill(target.engine_pid, signal.SIGSTOP)
        try:
            assert target.late_input_ns(timeout_s=0.3) >= 0.3e9
        finally:
            os.kill(target.engine_pid, signal.SIGCONT)
    finally:
        target.close()


def test_the_pty_sim_target_gives_the_reports_as_late_input_notes():
    target = PtySimTarget()
    target.open()
    try:
        assert target.proc is not None
        engine = _engine_of(target.proc.pid)
        _stall(engine)
        time.sleep(0.3)
        out = StepOutputs()
        target.step(target.now_ns, StepInputs(), out)
        late = [n for n in out.notes if n.late_ns]
        assert late and max(n.late_ns for n in late) >= 0.8 * STOP_S * 1e9, out.notes
        assert "behind the wall clock" in late[0].text and late[0].mc == -1
        # the same reports through late_input_ns, as a fuzz driver reads them
        _stall(engine)
        time.sleep(0.3)
        assert target.late_input_ns() >= 0.8 * STOP_S * 1e9
    finally:
        target.close()


def test_a_late_input_note_crosses_the_farm_and_reaches_the_fuzz_link():
    note = late_note(7, 12_000_000)
    out = StepOutputs()
    wire.decode_step_reply(wire.encode_step_reply(9, StepOutputs(notes=[note])), out)
    assert out.notes == [note] and out.notes[0].late_ns == 12_000_000

    class _Rig:  # a farm target whose steps bring the note back once
        now_ns = 0
        notes = [note, TargetNote(8, -1, "reconnected")]

        def step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
            outputs.notes.extend(self.notes)
            self.notes = []

        def control(self, op: str) -> dict:  # the serving process's own account, asked
            assert op == "late"
            return {"late_ns": self.asked.pop(0)}

        asked = [0, 0, 30_000_000]

    link = FarmWallLink(_Rig())  # type: ignore[arg-type]
    assert link.received() == []
    assert link.late_input_ns() == 12_000_000
    assert link.late_input_ns() == 0  # said once
    assert link.late_input_ns() == 30_000_000  # the serving process's answer counts too


@pytest.fixture
def stalls() -> Iterator[list[int]]:
    """Stops the real-time engine of a running campaign on pty-sim now and then; the pids it
    stopped."""
    stopped: list[int] = []
    done = threading.Event()

    def stall_engines() -> None:
        me = os.getpid()
        while not done.wait(0.8):
            with open(f"/proc/{me}/task/{me}/children") as f:
                sims = [int(x) for x in f.read().split()]
            for sim in sims:
                try:
                    engine = _engine_of(sim)
                    _stall(engine, 0.6)  # longer than the overload guard's 500 ms
                    stopped.append(engine)
                except (AssertionError, OSError):
                    pass  # not a simulator, or it ended meanwhile

    t = threading.Thread(target=stall_engines, daemon=True)
    t.start()
    yield stopped
    done.set()
    t.join(5)


def test_a_campaign_does_not_judge_the_cases_the_simulator_ran_late_in(stalls, tmp_path):
    result = run(Config(target="pty-sim", cases=40, seed=4, jobs=1, minimise=False,
                        reproducers=tmp_path))
    table = summary_table(result)
    assert stalls, "the campaign's simulator was never stopped"
    assert result.unjudged, table
    assert result.failed == 0, table
    assert result.cases + len(result.unjudged) == 40
    why = next(iter(result.unjudged.values()))
    assert "ms behind the wall clock" in why and "not judged" in table
    assert result.to_json()["unjudged"][0]["why"] == why


def _engine_nice(env: dict[str, str]) -> tuple[int, int]:
    """(nice of this process, nice of a real-time engine started under `env`)."""
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime",
                             "--pty"], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout is not None
        pid = json.loads(proc.stdout.readline())["pid"]
        return os.getpriority(os.PRIO_PROCESS, 0), os.getpriority(os.PRIO_PROCESS, pid)
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_the_real_time_engine_asks_for_a_higher_priority_and_can_be_told_not_to():
    mine, engine = _engine_nice(dict(os.environ))
    try:  # can this user raise a priority at all (root, or RLIMIT_NICE)?
        os.setpriority(os.PRIO_PROCESS, 0, mine - 1)
        os.setpriority(os.PRIO_PROCESS, 0, mine)
        allowed = True
    except PermissionError:
        allowed = False
    assert engine == (min(mine, -10) if allowed else mine)
    _mine, engine = _engine_nice({**os.environ, "HIL_REALTIME_NICE": str(mine)})
    assert engine == mine  # asked to keep the priority it was given
