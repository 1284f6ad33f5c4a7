"""The farm's locks: exclusive among threads and processes, refused to others, released when
the holder dies (liveliness) or stops renewing (lease), broken on request."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

import pytest
from farm_support import ROOT, Proc, child_env, hil, needs_sim, serving
from farm_support import session as _session

from hil.farm import keys
from hil.farm.client import FarmError, Lock, Watch, ZenohTarget, query
from hil.farm.config import open_session
from hil.targets.base import StepInputs, StepOutputs

pytestmark = needs_sim


@pytest.fixture(scope="module")
def farm():
    with serving("rig-a", "--target", "sim") as (proc, ep):
        yield SimpleNamespace(proc=proc, ep=ep)


session = _session  # a client session on `farm`'s endpoint

def _state(session) -> dict:
    return query(session, keys.info("rig-a"))


def test_of_threads_locking_at_once_exactly_one_wins(session):
    barrier = threading.Barrier(8)
    won: list[Lock] = []
    refused: list[str] = []

    def attempt(i: int) -> None:
        lock = Lock(session, "rig-a", owner=f"thread-{i}")
        barrier.wait()
        try:
            won.append(lock.acquire())
        except FarmError as e:
            refused.append(str(e))

    threads = [threading.Thread(target=attempt, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    try:
        assert len(won) == 1 and len(refused) == 7
        assert all(f"locked by {won[0].owner}" in r for r in refused)
        assert _state(session)["holder"]["owner"] == won[0].owner
    finally:
        for lock in won:
            lock.release()
    assert _state(session)["state"] == "free"


def test_processes_waiting_for_the_lock_never_overlap(farm, tmp_path):
    log = tmp_path / "spans.txt"
    body = ("import os, sys, time; t0 = time.time(); time.sleep(0.3); "
            f"open({str(log)!r}, 'a').write(f'{{t0}} {{time.time()}} "
            "{os.environ[\"HIL_FARM_TOKEN\"]}\\n')")
    procs = [subprocess.Popen(hil("farm", "lock", "--wait", "60", "--connect", farm.ep,
                                  "--owner", f"proc-{i}", "rig-a", "--", sys.executable, "-c",
                                  body),
                              cwd=ROOT, env=child_env(), stderr=subprocess.PIPE, text=True)
             for i in range(3)]
    try:
        codes = [p.wait(90) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(5)
    assert codes == [0, 0, 0], [p.stderr.read() for p in procs if p.stderr]
    spans = sorted(tuple(line.split()) for line in log.read_text().splitlines())
    assert len(spans) == 3 and len({s[2] for s in spans}) == 3  # three different locks
    for (_a0, a1, _), (b0, _b1, _) in zip(spans, spans[1:], strict=False):
        assert float(a1) <= float(b0), f"two holders at once: {spans}"


def test_a_locked_rig_refuses_everyone_else_but_observers_still_watch(farm, session):
    other = open_session("client", connect=[farm.ep])
    watch = Watch(other, "rig-a", ["uart"])
    holder = ZenohTarget("rig-a", session=session, owner="holder")
    holder.open()
    try:
        intruder = ZenohTarget("rig-a", session=other, owner="intruder")
        with pytest.raises(FarmError, match="locked by holder"):
            intruder.open()
        intruder.token = "guessed"
        with pytest.raises(FarmError, match="only its holder may drive it"):
            intruder._step(1_000_000, StepInputs(), StepOutputs())  # as a raw client would
        for op, fields in (("write", {"data": b"x"}), ("read_var", {"mc": 0, "name": "id"}),
                           ("power", {"state": "off"})):
            with pytest.raises(FarmError, match="only its holder"):
                intruder.control(op, **fields)
        time.sleep(0.3)  # the subscription reaches the server
        holder.write(b"\x01\x02")
        holder.step(1_000_000, StepInputs(), StepOutputs())
        deadline = time.monotonic() + 5
        while watch.stats["uart"].received == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert watch.stats["uart"].received >= 1
    finally:
        holder.close()
        watch.close()
        other.close()


def test_a_killed_holder_loses_the_lock_by_liveliness(farm, session):
    # a lease far longer than the test: only the holder's liveliness token can free it
    proc = Proc(hil("farm", "lock", "--lease", "120", "--owner", "doomed",
                    "--connect", farm.ep, "rig-a"))
    try:
        assert proc.first["locked"] == "rig-a"
        assert _state(session)["holder"]["owner"] == "doomed"
        os.kill(proc.pid, signal.SIGKILL)
        lock = Lock(session, "rig-a", owner="next").acquire(wait_s=30)
        lock.release()
    finally:
        proc.stop()
    assert _state(session)["state"] == "free"


def test_a_holder_that_stops_renewing_loses_the_lock_by_its_lease(session):
    live = session.liveliness().declare_token(keys.holder("rig-a", "silent"))
    try:
        rep = query(session, keys.lock("rig-a"),
                    {"op": "acquire", "owner": "silent", "lock_id": "silent", "lease_s": 0.5})
        with pytest.raises(FarmError, match="locked by silent"):
            Lock(session, "rig-a").acquire()
        lock = Lock(session, "rig-a", owner="patient").acquire(wait_s=10)
        with pytest.raises(FarmError, match="only its holder"):
            query(session, keys.lock("rig-a"), {"op": "renew", "token": rep["token"]})
        lock.release()
    finally:
        live.undeclare()


def test_unlock_force_breaks_a_lock_and_its_holder_is_refused(farm, session):
    holder = ZenohTarget("rig-a", session=session, owner="stubborn")
    holder.open()
    try:
        out = subprocess.run(hil("farm", "unlock", "rig-a", "--force", "--connect", farm.ep),
                             cwd=ROOT, env=child_env(), capture_output=True, text=True,
                             timeout=30)
        assert out.returncode == 0, out.stderr
        assert "lock of stubborn broken" in out.stdout
        with pytest.raises(FarmError, match="not locked"):
            holder.step(1_000_000, StepInputs(), StepOutputs())
    finally:
        holder.close()


def test_lock_refused_while_held_exits_1_with_the_holder(farm, session):
    with Lock(session, "rig-a", owner="first"):
        out = subprocess.run(hil("farm", "lock", "--connect", farm.ep, "rig-a", "--", "true"),
                             cwd=ROOT, env=child_env(), capture_output=True, text=True,
                             timeout=30)
    assert out.returncode == 1
    assert "locked by first" in out.stderr
    assert json.loads(json.dumps(_state(session)))["state"] == "free"


# ------------------------------------------------------------------ lock -- CMD as a parent


def _lock_cmd(farm, *cmd: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(hil("farm", "lock", "--connect", farm.ep, "rig-a", "--", *cmd),
                            cwd=ROOT, env=child_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _wait_locked(session, timeout_s: float = 30) -> None:
    deadline = time.monotonic() + timeout_s
    while _state(session)["state"] != "locked":
        assert time.monotonic() < deadline, "the lock was never taken"
        time.sleep(0.05)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is gone for every purpose here
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        return f.read().split(") ", 1)[1][0] != "Z"


def test_sigterm_to_lock_ends_its_command_first_then_releases(farm, session, tmp_path):
    pidfile = tmp_path / "pid"
    script = ("import os, sys, time\n"
              f"open({str(pidfile)!r}, 'w').write(str(os.getpid()))\n"
              "time.sleep(120)\n")
    p = _lock_cmd(farm, sys.executable, "-c", script)
    _wait_locked(session)
    deadline = time.monotonic() + 30
    while not pidfile.exists() or not pidfile.read_text():
        assert time.monotonic() < deadline
        time.sleep(0.05)
    child = int(pidfile.read_text())
    p.send_signal(signal.SIGTERM)
    assert p.wait(30) == 128 + signal.SIGTERM, p.stderr.read()
    assert not _alive(child), "the command outlived its lock"
    assert _state(session)["state"] == "free"


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_command_ended_by_a_signal_gives_128_plus_its_number(farm, session, sig):
    p = _lock_cmd(farm, sys.executable, "-c",
                  f"import os, signal; os.kill(os.getpid(), {int(sig)})")
    assert p.wait(60) == 128 + sig, p.stderr.read()
    assert _state(session)["state"] == "free"


def test_a_command_that_does_not_exist_is_refused_before_locking(farm, session):
    p = _lock_cmd(farm, "/nonexistent/program")
    assert p.wait(30) == 2
    err = p.stderr.read()
    assert "/nonexistent/program: no such program" in err and "Traceback" not in err
    assert _state(session)["state"] == "free"


def test_the_command_exit_status_is_passed_on(farm, session):
    p = _lock_cmd(farm, sys.executable, "-c", "raise SystemExit(7)")
    assert p.wait(60) == 7


# ------------------------------------------------------------------ serving: names and routers


def test_a_second_server_of_a_served_name_is_refused(farm):
    """Two servers of one name would split its locks between them: the second one refuses to
    start (exit 2), naming what serves it already; the first goes on serving."""
    r = subprocess.run(hil("farm", "serve", "--name", "rig-a", "--target", "sim", "--connect",
                           farm.ep), cwd=ROOT, env=child_env(), capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "a rig named rig-a is already served on this farm" in r.stderr
    assert "sim" in r.stderr and r.stdout == ""
    assert farm.proc.p.poll() is None


def test_a_server_whose_router_does_not_answer_says_so_within_a_bound():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens there once closed
    t0 = time.monotonic()
    r = subprocess.run(hil("farm", "serve", "--name", "lonely", "--target", "sim", "--connect",
                           f"tcp/127.0.0.1:{port}"), cwd=ROOT, env=child_env(),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and f"tcp/127.0.0.1:{port}" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    print(f"refused after {time.monotonic() - t0:.1f} s")
