"""Fuzz campaigns over the farm (hil/farm/fuzz.py): shards on every free rig, the same merged
result whatever the number of rigs (and the same as on the local simulator), a rig lost
mid-shard has its shard rerun elsewhere."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from types import SimpleNamespace
from typing import Any

import pytest
from farm_support import ROOT, child_env, hil, needs_sim, routed_rigs

from hil.cli import main as cli_main
from hil.farm import fuzz as farm_fuzz
from hil.farm.client import FarmError, Watch, ZenohTarget, shared_session
from hil.fuzz import campaign
from hil.fuzz.drivers import RigsExhausted, WallDriver
from hil.fuzz.packets import PacketFactory
from hil.targets.base import StepInputs, StepOutputs
from protocol.directions import REQUEST

pytestmark = needs_sim

CASES, BATCH = 240, 40


@pytest.fixture(scope="module")
def farm():
    """A router and two serving processes (fz-1, fz-2) joined to it, zero-time vmcu."""
    with routed_rigs(("fz-1", "fz-2"), "--target", "sim", "--timing", "zero") as (ep, servers):
        yield SimpleNamespace(ep=ep, servers=servers)


def _cfg(**kw) -> campaign.Config:
    return campaign.Config(cases=CASES, batch=BATCH, seed=7, minimise=False, **kw)


def _same(a: campaign.Result, b: campaign.Result) -> None:
    assert a.counts == b.counts
    assert [f.to_json() for f in a.findings] == [f.to_json() for f in b.findings]
    assert a.virtual_s == b.virtual_s and a.skipped == b.skipped


@pytest.fixture(scope="module")
def local() -> campaign.Result:
    return campaign.run(_cfg())


def test_the_same_seed_gives_the_same_result_on_one_rig_two_rigs_and_locally(farm, local):
    both = campaign.run(_cfg(farm="fz-*", connect=farm.ep))
    one = campaign.run(_cfg(farm="fz-2", connect=farm.ep))
    assert both.cases == CASES
    _same(both, one)
    _same(both, local)


def test_a_rig_killed_mid_shard_has_its_shard_rerun_on_another(farm, local, monkeypatch):
    killed: list[str] = []
    original = farm_fuzz.FarmDriver._run_virtual

    def kill_first(self, seg):
        if self.rig == "fz-1" and not killed:
            killed.append(self.rig)
            os.kill(farm.servers["fz-1"].pid, signal.SIGKILL)
            farm.servers["fz-1"].p.wait(5)
        return original(self, seg)

    monkeypatch.setattr(farm_fuzz.FarmDriver, "_run_virtual", kill_first)
    result = campaign.run(_cfg(farm="fz-*", connect=farm.ep))
    assert killed == ["fz-1"]
    _same(result, local)


def test_run_shards_reruns_a_lost_shard_and_stops_when_every_rig_is_lost():
    batches = [[i] for i in range(6)]
    calls: list[tuple[str, int]] = []

    def run(rig: str, batch: list[int]) -> int:
        calls.append((rig, batch[0]))
        if rig == "a" and batch[0] >= 1:
            raise farm_fuzz.RigLost("a went away")
        time.sleep(0.01)
        return batch[0] * 10

    merged: list[int] = []
    farm_fuzz.run_shards(batches, ["a", "b"], run, merged.append)
    assert merged == [0, 10, 20, 30, 40, 50]  # in batch order, every batch once
    lost_batch = next(b for r, b in calls if r == "a" and b >= 1)
    assert ("b", lost_batch) in calls

    def always_lost(rig: str, batch: list[int]) -> int:
        raise farm_fuzz.RigLost("gone")

    with pytest.raises(RigsExhausted, match="every rig of the farm was lost"):
        farm_fuzz.run_shards(batches, ["a", "b"], always_lost, merged.append)


def test_fuzz_farm_with_no_matching_rig_exits_2_naming_the_pattern(farm, capsys):
    assert cli_main(["fuzz", "--farm", "nothing-*", "--connect", farm.ep, "--cases", "10",
                     "--json"]) == 2
    assert "--farm nothing-*: no free rig matches" in capsys.readouterr().err


def test_fuzz_farm_from_the_command_line_prints_the_merged_result(farm, local):
    out = subprocess.run(hil("fuzz", "--farm", "fz-*", "--connect", farm.ep, "--cases",
                             str(CASES), "--batch", str(BATCH), "--seed", "7", "--no-minimise",
                             "--json"), cwd=ROOT, env=child_env(), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode in (0, 1), out.stderr
    doc = json.loads(out.stdout)
    assert doc["cases"] == CASES and doc["target"].startswith("zenoh://fz-")
    assert doc["faults"] == local.to_json()["faults"]


# ------------------------------------------------------------------ wall-clock rigs

WALL_CASES, WALL_BATCH = 16, 8


@pytest.fixture(scope="module")
def wall_farm():
    """A router and two served pty-sim rigs (the simulator in real time behind a pty: a
    board's wall-clock link), pw-1 and pw-2."""
    with routed_rigs(("pw-1", "pw-2"), "--target", "pty-sim") as (ep, _servers):
        yield ep


def test_a_campaign_on_wall_clock_rigs_gives_no_finding_and_the_same_result_on_1_and_2(
        wall_farm):
    # ID '1': the rig's board starts as '9' and is given its ID with `I` at open
    cfg = {"cases": WALL_CASES, "batch": WALL_BATCH, "seed": 5, "minimise": False,
           "connect": wall_farm}
    both = campaign.run(campaign.Config(farm="pw-*", **cfg))
    assert both.failed == 0, campaign.summary_table(both)
    # a case the rig's simulator took late (a loaded host) is run but not judged
    assert both.cases + len(both.unjudged) == WALL_CASES and len(both.counts) >= 4
    assert "framing" in both.skipped  # judged as a board: no UART model on a wall link
    one = campaign.run(campaign.Config(farm="pw-1", **cfg))
    if both.unjudged or one.unjudged:  # then the judged cases differ: the rest is the same
        assert one.failed == 0 and one.cases + len(one.unjudged) == WALL_CASES
        assert one.skipped == both.skipped and one.virtual_s == both.virtual_s
    else:
        _same(both, one)


def test_the_wall_driver_of_the_farm_is_the_serial_drivers(wall_farm):
    drv = farm_fuzz.FarmDriver("pw-1", connect=wall_farm)
    assert isinstance(drv.wall, WallDriver) and drv.kind == "serial"
    try:
        session = drv.open()
        assert session.version  # the board's R reply, after its ID was given with I
    finally:
        drv.close()


# a client that is slow before every query (a busy machine, a far network): 0.2 s, against the
# firmware's 4-5 ms receive timeout; the pauses of a schedule are the serving process's
CLIENT_DELAY_S, GAP_NS, MS_NS = 0.2, 5_000_000, 1_000_000


def test_a_schedule_is_timed_by_the_serving_process_not_by_the_slow_client(wall_farm,
                                                                          monkeypatch):
    drv = farm_fuzz.FarmDriver("pw-2", connect=wall_farm)
    on_wire: list[tuple[int, bytes]] = []
    watch = Watch(drv.target.session, "pw-2", streams=("uart",),
                  on_message=lambda _s, _q, _t, items: on_wire.extend(
                      (int(i[0]), bytes(i[3])) for i in items if i[1] == REQUEST))
    try:
        drv.open()
        target = drv.target
        control, step = target.control, target._step

        def slow_control(*a: Any, **kw: Any) -> Any:
            time.sleep(CLIENT_DELAY_S)
            return control(*a, **kw)

        def slow_step(*a: Any, **kw: Any) -> None:
            time.sleep(CLIENT_DELAY_S)
            return step(*a, **kw)

        monkeypatch.setattr(target, "control", slow_control)
        monkeypatch.setattr(target, "_step", slow_step)
        on_wire.clear()
        fac = PacketFactory()
        plans = [[(k * GAP_NS, fac.raw(ord("8"), ord("R"), bytes((n, k)))) for k in range(3)]
                 for n in range(2)]  # for an ID nobody has: nothing answers
        sent = [drv.link.write_schedule(p) for p in plans]
        deadline = time.monotonic() + 5
        while len(on_wire) < 6 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert [d for _t, d in on_wire] == [d for p in plans for _o, d in p]
        times = [t for t, _d in on_wire]
        assert times == [t for s in sent for t in s]  # the telemetry is the writes' times
        for i in (0, 3):  # inside a schedule: the planned pauses, never shorter
            for k in (1, 2):
                gap = times[i + k] - times[i + k - 1]
                assert GAP_NS <= gap < GAP_NS + 100 * MS_NS, (i, k, gap)
        # between the two queries the client's delay shows: it was there, and is not inside
        assert times[3] - times[2] >= CLIENT_DELAY_S * 1e9
    finally:
        watch.close()
        drv.close()


def test_a_rig_refuses_a_bad_schedule_and_a_simulated_rig_any(farm, wall_farm):
    with pytest.raises(ValueError, match="comes before the previous"):
        ZenohTarget("pw-1", session=shared_session([wall_farm])).write_schedule(
            [(5, b"a"), (1, b"b")])
    sim = ZenohTarget("fz-2", session=shared_session([farm.ep]))
    sim.open()
    try:
        with pytest.raises(FarmError, match="for wall-clock rigs"):
            sim.write_schedule([(0, b"a")])
        sim.step(sim.now_ns + MS_NS, StepInputs(), StepOutputs())  # the rig is still fine
    finally:
        sim.close()
