"""Running a pytest selection against mutants, in parallel, each in its own folder.

The selection runs first on the snapshot (the unmutated firmware built the same way): it must
pass there, or every mutant would look killed. Then each mutant is built from the snapshot
and the selection runs with HIL_BUILD pointing at it, stopping at the first failure (-x).
Verdicts:

    killed      a test failed (pytest exit status 1)
    timeout     the run took longer than the per-mutant timeout; counted as killed
    survived    every test passed
    stillborn   the mutant does not compile (not in the score)
    equivalent  listed in the equivalents file with a reason; not built (not in the score)
    unused      the edit is in no object of the node: make rebuilt nothing (not in the score)
    error       pytest could not run the selection (exit status 2..5; not in the score)

The score is (killed + timeout) / (killed + timeout + survived).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from hil.mutate.build import Snapshot, build_mutant
from hil.mutate.sites import Mutant

KILLED = "killed"
TIMEOUT = "timeout"
SURVIVED = "survived"
STILLBORN = "stillborn"
EQUIVALENT = "equivalent"
UNUSED = "unused"
ERROR = "error"
STATUSES = (KILLED, TIMEOUT, SURVIVED, STILLBORN, EQUIVALENT, UNUSED, ERROR)

# The per-mutant timeout when none is given: this many times the unmutated run, plus a margin
# for a loaded machine.
TIMEOUT_FACTOR = 10.0
TIMEOUT_MARGIN_S = 30.0
BASELINE_TIMEOUT_S = 1800.0
_SUMMARY_LINE = re.compile(r"^(FAILED|ERROR) (\S+)")


def pytest_command(tests: Sequence[str]) -> list[str]:
    """The pytest run of a selection: quiet, stop at the first failure, no cache, and no
    failure captures (a killed mutant is expected to fail)."""
    return [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
            "--hil-failure-capture", "off", *tests]


@dataclass(frozen=True)
class TestRun:
    """One run of the selection."""

    status: str  # "passed", "failed", TIMEOUT or ERROR
    returncode: int | None  # None after a timeout
    seconds: float
    detail: str  # the first failing test, or what went wrong
    output: str


def _first_failure(output: str) -> str:
    for line in output.splitlines():
        m = _SUMMARY_LINE.match(line)
        if m:
            return line[:300]
    return ""


# The pytest runs under way (each the leader of its own process group), so that an
# interrupted session can end them and the simulators they started.
_RUNNING: set[subprocess.Popen[str]] = set()
_RUNNING_LOCK = threading.Lock()
_STOP = threading.Event()  # set by stop_running(): no new run starts


def _kill_group(proc: subprocess.Popen[str]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def stop_running() -> None:
    """Kill every pytest run under way, with what it started, and start no other."""
    with _RUNNING_LOCK:
        _STOP.set()
        procs = list(_RUNNING)
    for p in procs:
        _kill_group(p)


def run_tests(build: Path, tests: Sequence[str], timeout_s: float, cwd: Path) -> TestRun:
    """Run the selection with HIL_BUILD=build (from cwd, the checkout); on timeout the whole
    process group pytest made (its simulators too) is killed."""
    env = {**os.environ, "HIL_BUILD": str(build)}
    t0 = time.monotonic()
    with _RUNNING_LOCK:
        if _STOP.is_set():
            return TestRun(ERROR, None, 0.0, "stopped before it started", "")
        proc = subprocess.Popen(pytest_command(tests), cwd=cwd, env=env, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                start_new_session=True)
        _RUNNING.add(proc)
    try:
        out, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        out, _ = proc.communicate()
        return TestRun(TIMEOUT, None, time.monotonic() - t0,
                       f"no verdict after {timeout_s:.0f} s; killed", out)
    except BaseException:  # Ctrl-C or SIGTERM while waiting: the run goes too
        _kill_group(proc)
        proc.communicate()
        raise
    finally:
        with _RUNNING_LOCK:
            _RUNNING.discard(proc)
    seconds = time.monotonic() - t0
    rc = proc.returncode
    if rc == 0:
        return TestRun("passed", rc, seconds, "", out)
    if rc == 1:
        return TestRun("failed", rc, seconds, _first_failure(out) or "a test failed", out)
    tail = "\n".join(out.strip().splitlines()[-5:])
    return TestRun(ERROR, rc, seconds, f"pytest exited {rc}: {tail}", out)


@dataclass(frozen=True)
class Outcome:
    """What became of one mutant."""

    mutant: Mutant
    status: str  # one of STATUSES
    build_s: float
    test_s: float
    detail: str  # the failing test, the compiler's complaint, the equivalence reason, ...
    diff: str


def default_timeout(baseline_s: float) -> float:
    return TIMEOUT_FACTOR * baseline_s + TIMEOUT_MARGIN_S


def _one(mutant: Mutant, where: Path, snapshot: Snapshot, tests: Sequence[str],
         timeout_s: float, cwd: Path, keep: bool) -> Outcome:
    diff = mutant.diff(snapshot.firmware)
    try:
        built = build_mutant(mutant, where, snapshot)
        if not built.ok:
            return Outcome(mutant, STILLBORN, built.seconds, 0.0, built.log, diff)
        if not built.rebuilt:
            return Outcome(mutant, UNUSED, built.seconds, 0.0,
                           "make rebuilt no node object: the edited file is in none", diff)
        run = run_tests(built.build, tests, timeout_s, cwd)
        status = {"passed": SURVIVED, "failed": KILLED}.get(run.status, run.status)
        return Outcome(mutant, status, built.seconds, run.seconds, run.detail, diff)
    finally:
        if not keep:
            shutil.rmtree(where, ignore_errors=True)


def run_mutants(mutants: Sequence[Mutant], snapshot: Snapshot, tests: Sequence[str], *,
                work: Path, cwd: Path, timeout_s: float, jobs: int = 1,
                equivalents: dict[str, str] | None = None, keep: bool = False,
                progress: Callable[[Outcome, int, int], None] | None = None) -> list[Outcome]:
    """Build and test each mutant (jobs at a time) in work/mNNNN; the outcomes in the
    mutants' order. Mutants listed in `equivalents` (id -> reason) are not built."""
    equivalents = equivalents or {}
    _STOP.clear()
    outcomes: list[Outcome | None] = [None] * len(mutants)
    done = 0
    lock = threading.Lock()

    def finish(i: int, o: Outcome) -> None:
        nonlocal done
        with lock:
            outcomes[i] = o
            done += 1
            if progress:
                progress(o, done, len(mutants))

    def task(i: int) -> None:
        m = mutants[i]
        if _STOP.is_set():
            return
        try:
            o = _one(m, work / f"m{i:04d}", snapshot, tests, timeout_s, cwd, keep)
        except Exception as e:  # a broken folder or tool: that mutant's error, not the run's
            o = Outcome(m, ERROR, 0.0, 0.0, f"{type(e).__name__}: {e}", "")
        finish(i, o)

    todo = []
    for i, m in enumerate(mutants):
        if m.id in equivalents:
            finish(i, Outcome(m, EQUIVALENT, 0.0, 0.0, equivalents[m.id],
                              m.diff(snapshot.firmware)))
        else:
            todo.append(i)
    pool = ThreadPoolExecutor(max_workers=max(1, jobs))
    try:
        for f in [pool.submit(task, i) for i in todo]:
            f.result()
    except BaseException:  # Ctrl-C: no new mutants, and the runs under way end now
        pool.shutdown(wait=False, cancel_futures=True)
        stop_running()
        raise
    pool.shutdown()
    return [o for o in outcomes if o is not None]


def score(outcomes: Sequence[Outcome]) -> float | None:
    """killed (timeouts included) / (killed + survived); None when no mutant was scored."""
    killed = sum(o.status in (KILLED, TIMEOUT) for o in outcomes)
    scored = killed + sum(o.status == SURVIVED for o in outcomes)
    return killed / scored if scored else None
