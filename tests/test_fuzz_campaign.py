"""Campaigns through the simulated dsPID: clean on the real firmware, reproducible, the
broken build caught with a minimised reproducer, crashes survived."""

from __future__ import annotations

import json
import os
import signal

import pytest
from fuzz_support import MUTANT, sim_exe

from hil.fuzz import campaign
from hil.fuzz.campaign import Config, run
from hil.fuzz.drivers import SimDriver, heartbeat_times
from hil.fuzz.fault import REGISTRY
from hil.fuzz.model import HEARTBEAT_PERIOD_NS, MS
from hil.fuzz.reproducer import load, replay


def _cfg(tmp_path, **kw) -> Config:
    kw.setdefault("firmware", str(sim_exe()))
    return Config(reproducers=tmp_path / "repro", jobs=1, **kw)


def test_heartbeat_times_skip_the_pulses_inside_a_gap():
    # pulses at 0.5 ms + k ms (the drivers' phase, away from case boundaries)
    assert HEARTBEAT_PERIOD_NS == MS
    assert list(heartbeat_times(0, 5 * MS, [])) == [k * MS + MS // 2 for k in range(5)]
    # gaps [1.2, 3.6) and [5, 6) ms drop the pulses at 1.5, 2.5, 3.5 and 5.5 ms; in any order
    got = list(heartbeat_times(MS, 6 * MS, [(5 * MS, 6 * MS), (1200_000, 3600_000)]))
    assert got == [4500_000]


def test_campaign_with_every_fault_class_passes_on_the_firmware(tmp_path):
    result = run(_cfg(tmp_path, cases=500, seed=11))
    overload = run(_cfg(tmp_path, cases=4, seed=11, faults=["current_overload"]))
    ran = set(result.counts) | set(overload.counts)
    assert result.failed == 0 and overload.failed == 0, campaign.summary_table(result)
    assert ran == set(REGISTRY) - set(result.skipped)
    assert not result.findings and not list((tmp_path / "repro").glob("*"))


def test_same_seed_gives_the_same_cases_and_the_same_result(tmp_path):
    a = run(_cfg(tmp_path, cases=120, seed="same", batch=50)).to_json()
    b = run(_cfg(tmp_path, cases=120, seed="same", batch=50)).to_json()
    for r in (a, b):
        r.pop("wall_s")
        r.pop("cases_per_s")
    assert a == b
    assert a["virtual_s"] > 0


def test_a_campaign_runs_the_sim_in_the_time_model_it_is_given(tmp_path):
    assert campaign.make_target(_cfg(tmp_path)).bench.nodes[0].timing == "zero"
    timed = _cfg(tmp_path, cases=30, seed=3, timing="timed", minimise=False)
    assert campaign.make_target(timed).bench.nodes[0].timing == "timed"
    result = run(timed)
    # the model's windows are zero-time ones, so timed findings are not asserted either way
    # (docs/fuzzing.md "Known gaps"); every case ran
    assert result.cases + len(result.unjudged) == 30
    with pytest.raises(ValueError, match="timing 'fast'"):
        campaign.make_target(_cfg(tmp_path, timing="fast"))


def test_checksum_skipping_build_is_caught_with_a_minimised_reproducer(tmp_path):
    mutant = sim_exe(MUTANT)
    result = run(_cfg(tmp_path, cases=40, seed=5, faults=["checksum"], firmware=str(mutant),
                      max_reproducers=1))
    assert result.failed > 0
    status = [f for f in result.findings if f.signature == "checksum:status"]
    assert status and status[0].reproducer
    rep = load(status[0].reproducer)
    assert rep.history == []
    injected = sum(len(a.data) for a in rep.case.injection())
    assert injected <= 5 + 63
    from hil.fuzz.fault import GenContext

    ctx = GenContext(rep.node_id, capabilities=SimDriver().capabilities)
    bad = replay(lambda: SimDriver(rep.node_id, str(mutant)), ctx, rep.cases)
    good = replay(lambda: SimDriver(rep.node_id, str(sim_exe())), ctx, rep.cases)
    assert bad.matches("oracle", "status")
    assert good.verdict is not None and good.verdict.passed


class _KilledOnce(SimDriver):
    """Sends the engine a SIGSEGV in the middle of the first segment it runs."""

    killed = False

    def run(self, seg):
        if not _KilledOnce.killed:
            _KilledOnce.killed = True
            os.kill(self.pid, signal.SIGSEGV)
        return super().run(seg)


def test_crash_is_recorded_the_sim_restarted_and_the_campaign_finishes(tmp_path, monkeypatch):
    exe = str(sim_exe())
    monkeypatch.setattr(campaign, "make_target", lambda cfg: _KilledOnce(cfg.node_id, exe))
    _KilledOnce.killed = False
    result = run(_cfg(tmp_path, cases=60, seed=2, minimise=False))
    crashes = [f for f in result.findings if f.kind == "crash"]
    assert len(crashes) == 1 and "SEGV" in crashes[0].failures[0]["detail"]
    assert result.restarts == 1
    assert result.cases == 60 and result.failed == 1


@pytest.mark.parametrize("fault", ["framing", "overrun", "heartbeat_lost"])
def test_board_target_skips_faults_that_need_the_uart_model(fault):
    target = campaign.make_target(Config(target="loop://"))
    _, skipped = campaign.select_faults(Config(faults=[fault]), target.capabilities)
    assert fault in skipped and "needs" in skipped[fault]


def test_cli_prints_json_with_per_fault_counts_and_exits_0_when_clean(tmp_path, capsys):
    from hil.fuzz.cli import standalone

    rc = standalone(["--cases", "30", "--seed", "4", "--jobs", "1", "--json", "--sim",
                     str(sim_exe()), "--reproducers", str(tmp_path), "--faults", "stray,checksum"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert set(out["faults"]) == {"stray", "checksum"} and out["cases"] == 30
    assert sum(f["cases"] for f in out["faults"].values()) == 30


def test_cli_rejects_an_unknown_fault_with_status_2(capsys):
    from hil.fuzz.cli import standalone

    assert standalone(["--cases", "1", "--faults", "no_such_fault", "--jobs", "1"]) == 2
    assert "unknown fault" in capsys.readouterr().err


def test_board_target_over_a_loop_url_runs_and_flags_a_port_that_only_echoes(tmp_path):
    # loop:// sends every request straight back: an "e" echoed is no status reply
    result = run(Config(target="loop://", cases=3, seed=1, jobs=1, minimise=False,
                        faults=["stray", "framing"], reproducers=tmp_path))
    assert result.skipped == {"framing": campaign.REGISTRY["framing"].missing(frozenset())}
    assert result.cases == 3 and result.failed == 3
    assert {f.failures[0]["check"] for f in result.findings} <= {"status", "replies"}
