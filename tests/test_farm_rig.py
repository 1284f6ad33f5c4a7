"""A rig served over zenoh (hil/farm): the step interface, telemetry, listing, the zenoh
target through the rig, pytest and the CLI. Every process on loopback, on free ports."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

import pytest
from farm_support import ROOT, child_env, hil, needs_sim, serving
from farm_support import session as _session

from hil.cli import main as cli_main
from hil.farm import keys, wire
from hil.farm.client import FarmError, Lock, Watch, ZenohTarget, list_rigs, parse_url, query
from hil.farm.stepped import SteppedSim
from hil.targets import check_target, make_target
from hil.targets.base import (
    NS_PER_MS,
    PinLevel,
    StepInputs,
    StepOutputs,
    TxChunk,
    WireBytes,
)
from hil.targets.rig import Rig
from protocol.directions import REQUEST

pytestmark = needs_sim


@pytest.fixture(scope="module")
def farm():
    """One serving process (2 simulated controllers) for the module: its endpoint."""
    with serving("bench-1", "--target", "sim", "--mcs", "2") as (proc, ep):
        yield SimpleNamespace(proc=proc, ep=ep)


session = _session  # a client session on `farm`'s endpoint

def _drive(target) -> tuple[list, list, int]:
    with Rig(target, plant="rino") as rig:
        rig.start(assign_ids="12")
        assert rig.mcs[0].read_status() == 0
        rig.set_speed(rig.mcs[0], 200)
        rig.run_ms(200)
        return list(rig.pwm_log), [p for p in rig.pin_log if p[2] != "tx"], rig.now_ms


def test_a_remote_rig_runs_as_the_local_one_does(farm, session):
    remote = make_target(f"zenoh://bench-1?connect={farm.ep}")
    assert isinstance(remote, ZenohTarget)
    assert remote.mc_count == 2 and remote.has("plant", "pins", "virtual_time")
    pwm, pins, now = _drive(remote)
    local = _drive(SteppedSim(2))
    assert now == local[2]
    assert pwm == local[0] and pwm, "the remote rig's PWM differs from the same rig run here"
    assert pins == local[1]


def test_telemetry_reaches_every_observer_numbered(farm, session):
    a = Watch(session, "bench-1")
    seen: list[bytes] = []
    b = Watch(session, "bench-1", ["uart"],
              on_message=lambda s, q, t, items: seen.extend(bytes(x[3]) for x in items))
    time.sleep(0.3)  # the subscriptions reach the server
    before = query(session, keys.info("bench-1"))["seq"]["uart"]
    with Rig(ZenohTarget("bench-1", session=session), plant=None) as rig:
        rig.start(assign_ids="12")
        assert rig.mcs[0].version().startswith("dsPID")
        rig.run_ms(20)
    sent = query(session, keys.info("bench-1"))["seq"]["uart"] - before
    deadline = time.monotonic() + 5
    while b.stats["uart"].received < sent and time.monotonic() < deadline:
        time.sleep(0.05)
    a.close()
    b.close()
    assert a.stats["uart"].received == b.stats["uart"].received == sent > 0
    assert a.lost == 0 and b.lost == 0
    assert any(b"R" in chunk for chunk in seen)  # the version request went by


def test_a_gap_or_a_late_message_in_a_stream_is_reported(session):
    gaps: list[str] = []
    w = Watch(session, "nobody", ["pins"], on_gap=lambda s, m: gaps.append(m))
    feed = w._handler("pins")
    for seq in (4, 5, 8, 6):
        feed(SimpleNamespace(payload=SimpleNamespace(to_bytes=lambda q=seq: wire.encode(
            (q, 0, [])))))
    w.close()
    st = w.stats["pins"]
    assert (st.received, st.lost, st.reordered) == (4, 1, 1)
    assert "2 message(s) lost before #8" in gaps[0] and "reordered" in gaps[1]


def test_a_step_without_the_lock_is_refused(farm, session):
    raw = wire.encode_step("not-a-token", NS_PER_MS, StepInputs())
    replies = list(session.get(keys.step("bench-1"), payload=raw, timeout=5))
    assert replies and replies[0].err is not None
    assert "not locked" in replies[0].err.payload.to_bytes().decode()
    with pytest.raises(FarmError, match="not locked"):
        query(session, keys.ctl("bench-1", "write"), {"token": "x", "data": b"ab"})


def test_ls_shows_the_holder_and_since_when(farm, session):
    with Lock(session, "bench-1", owner="ci-job-7"):
        out = subprocess.run(hil("farm", "ls", "--json", "--connect", farm.ep), cwd=ROOT,
                             env=child_env(), capture_output=True, text=True, timeout=30)
        assert out.returncode == 0, out.stderr
        rigs = json.loads(out.stdout)
        assert [r["name"] for r in rigs] == ["bench-1"]
        assert rigs[0]["state"] == "locked" and rigs[0]["holder"]["owner"] == "ci-job-7"
        assert rigs[0]["holder"]["since"] > 0
    assert list_rigs(session)[0]["state"] == "free"


def test_virtual_time_read_var_and_writes_go_through_control(farm, session):
    t = ZenohTarget("bench-1", session=session)
    t.open()
    try:
        ran = t.control("run", ms=5)
        assert ran["now_ns"] == 5 * NS_PER_MS
        assert t.read_var(0, "speed_ref") == 0  # nothing was asked of it yet
        t.write(b"\xff")
        out = StepOutputs()
        t.step(6 * NS_PER_MS, StepInputs(), out)
        assert t.now_ns == 6 * NS_PER_MS
    finally:
        t.close()


def test_the_step_codec_round_trips():
    inp = StepInputs(wire=[WireBytes(5, b"\x01\x02")], pins=[PinLevel(7, 1, "heartbeat", 1)])
    token, until, back = wire.decode_step(wire.encode_step("tok", 99, inp))
    assert (token, until, back.wire, back.pins) == ("tok", 99, inp.wire, inp.pins)
    out = StepOutputs(tx=[TxChunk(3, 0, b"ok")])
    into = StepOutputs()
    assert wire.decode_step_reply(wire.encode_step_reply(42, out), into) == 42
    assert into.tx == out.tx
    with pytest.raises(wire.WireError, match="step request"):
        wire.decode_step(b"\x93\x01")


def test_zenoh_urls_are_the_farm_targets():
    assert parse_url("zenoh://bench-1") == ("bench-1", None)
    assert parse_url("zenoh://b2?connect=tcp/127.0.0.1:9,tcp/127.0.0.1:10") == (
        "b2", ["tcp/127.0.0.1:9", "tcp/127.0.0.1:10"])
    check_target("zenoh://bench-1")  # no network: a syntax check
    with pytest.raises(ValueError, match="unknown option"):
        parse_url("zenoh://bench-1?listen=x")
    with pytest.raises(ValueError, match="rig name"):
        parse_url("zenoh://a*b")


def test_a_rig_nobody_serves_is_named_in_the_error(farm, session):
    with pytest.raises(FarmError, match="rig 'bench-9' did not answer.*hil farm ls"):
        ZenohTarget("bench-9", session=session, timeout_s=1.0)


@pytest.mark.parametrize(("args", "message"), [
    (["--name", "a/b", "--target", "sim"], "rig name 'a/b'"),
    (["--name", "x", "--target", "zenoh://bench-1"], "cannot be served again"),
    (["--name", "x", "--target", "sim", "--mcs", "7"], "1 to 4 motor controllers"),
    (["--name", "x", "--target", "nonsense"], "unknown target 'nonsense'"),
])
def test_serve_refuses_bad_arguments(args, message, capsys):
    assert cli_main(["farm", "serve", *args, "--listen", "tcp/127.0.0.1:1"]) == 2
    assert message in capsys.readouterr().err


def test_pytest_runs_unchanged_against_a_remote_rig(farm):
    test = ROOT / "tests" / "test_closed_loop_protocol.py"
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", str(test),
         "--hil-target", f"zenoh://bench-1?connect={farm.ep}",
         "-k", "assigned_id or checksum or unknown_command"],
        cwd=ROOT, env=child_env(), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert " passed" in out.stdout


def test_farm_watch_prints_the_telemetry_and_reports_no_loss(farm, session):
    watch = subprocess.Popen(hil("farm", "watch", "--seconds", "4", "--json", "--streams",
                                 "uart", "--connect", farm.ep, "bench-1"),
                             cwd=ROOT, env=child_env(), text=True, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(watch.stdout), daemon=True)
    reader.start()
    t = ZenohTarget("bench-1", session=session)
    t.open()
    try:
        deadline = time.monotonic() + 4
        while not lines and time.monotonic() < deadline:  # until the watcher is subscribed
            t.write(b"\x55")
            t.step(t.now_ns + NS_PER_MS, StepInputs(), StepOutputs())
            time.sleep(0.02)
    finally:
        t.close()
    watch.wait(30)
    reader.join(5)
    err = watch.stderr.read()
    assert watch.returncode == 0, err
    first = json.loads(lines[0])
    assert first["stream"] == "uart" and first["items"][0][1] == REQUEST
    summary = json.loads(err.strip().splitlines()[-1])
    assert summary["streams"]["uart"]["lost"] == 0
    assert summary["streams"]["uart"]["received"] == len(lines)


def test_hil_run_passes_unchanged_on_a_remote_rig(farm, tmp_path):
    out = subprocess.run(hil("run", "load_step", "--target", f"zenoh://bench-1?connect={farm.ep}",
                             "--out", str(tmp_path), "--no-plot", "--no-capture", "--json"),
                         cwd=ROOT, env=child_env(), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    record = json.loads(out.stdout)
    assert record["passed"] and record["meta"]["target"].startswith("zenoh://bench-1")
