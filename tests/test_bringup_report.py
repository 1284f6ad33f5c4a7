"""`hil bringup report`: yields, first-pass yield, Cp/Cpk, histograms, failed boards, errors."""

from __future__ import annotations

import json
import statistics

import pytest
from bringup_support import LIMITS, run_board

from hil.bringup import db as station_db
from hil.bringup import records
from hil.bringup.report import ReportError, build_report, capability
from hil.bringup.report_cli import main as bringup_main

#: batch B1: serial, vbus, rise_ms (B3's first run fails rise, its retest passes)
B1 = [("B1-01", 11.9, 80.0), ("B1-02", 12.0, 85.0), ("B1-03", 12.1, 130.0),
      ("B1-04", 12.0, 90.0), ("B1-05", 11.8, 75.0), ("B1-03", 12.2, 95.0)]
B2 = [("B2-01", 12.5, 100.0), ("B2-02", 12.7, 70.0)]  # B2-02: vbus above 12.6


@pytest.fixture(scope="module")
def station(tmp_path_factory):
    out = tmp_path_factory.mktemp("station")
    for batch, boards in (("B1", B1), ("B2", B2)):
        cbs = records.output_callbacks(out, batch=batch, station="st-1", db_url=None)
        for i, (serial, vbus, rise) in enumerate(boards):
            run_board(serial, vbus=vbus, rise_ms=rise, slot=i % 4, batch=batch,
                      callbacks=cbs, png=b"")
    return out


def _report(station, batch=None):
    db = station_db.StationDB(station_db.default_url(station))
    try:
        return build_report(db, batch)
    finally:
        db.close()


def test_yield_counts_boards_by_their_last_run_and_first_pass_by_their_first(station):
    rep = _report(station)
    b = {x["batch"]: x for x in rep["batches"]}
    assert (b["B1"]["boards"], b["B1"]["runs"], b["B1"]["passed"]) == (5, 6, 5)
    assert b["B1"]["yield"] == 1.0 and b["B1"]["first_pass_yield"] == pytest.approx(4 / 5)
    assert (b["B2"]["boards"], b["B2"]["passed"], b["B2"]["yield"]) == (2, 1, 0.5)
    ph = {x["phase"]: x for x in rep["phases"]}
    assert (ph["step_response"]["runs"], ph["step_response"]["passed"]) == (8, 7)
    assert (ph["power_and_identity"]["runs"], ph["power_and_identity"]["passed"]) == (8, 7)
    assert [f["serial"] for f in rep["failed_boards"]] == ["B2-02"]
    why = rep["failed_boards"][0]["why"]
    assert why == "power_and_identity: vbus = 12.7 V outside 11.4 <= x <= 12.6"


def test_cp_and_cpk_against_the_limits(station):
    rep = _report(station, "B1")
    vbus = next(m for m in rep["measurements"] if m["measurement"] == "vbus")
    values = [v for _, v, _ in B1]
    mean, sd = statistics.mean(values), statistics.stdev(values)
    low, high = LIMITS["vbus"]
    assert (vbus["n"], vbus["low"], vbus["high"], vbus["units"]) == (6, low, high, "V")
    assert vbus["mean"] == pytest.approx(mean) and vbus["std"] == pytest.approx(sd)
    assert vbus["cp"] == pytest.approx((high - low) / (6 * sd))
    assert vbus["cpk"] == pytest.approx(min(high - mean, mean - low) / (3 * sd))
    rise = next(m for m in rep["measurements"] if m["measurement"] == "rise_ms")
    rvals = [r for _, _, r in B1]
    # one-sided (rise <= 120): no Cp, Cpk is Cpu
    assert rise["cp"] is None and rise["failed"] == 1
    assert rise["cpk"] == pytest.approx((120.0 - statistics.mean(rvals))
                                        / (3 * statistics.stdev(rvals)))
    assert capability([1.0], 0.0, 2.0)["cpk"] is None  # one value: no spread, no index


def test_the_command_prints_text_json_and_draws_a_histogram_per_measurement(
        station, tmp_path, capsys):
    plots = tmp_path / "plots"
    assert bringup_main(["report", "--out", str(station), "--plots", str(plots)]) == 0
    text = capsys.readouterr().out
    assert "B1                    5     6     5     0  100.0 %     80.0 %" in text
    assert "failed boards: 1" in text and "B2 B2-02 (FAIL, slot 1, 1 run)" in text
    pngs = sorted(p.name for p in plots.iterdir())
    assert pngs == ["overshoot_pct.png", "rise_ms.png", "vbus.png"]
    assert all((plots / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in pngs)

    assert bringup_main(["report", "--out", str(station), "--batch", "B2", "--json",
                         "--no-plots"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert [b["batch"] for b in rep["batches"]] == ["B2"] and "plots" not in rep
    assert next(m for m in rep["measurements"] if m["measurement"] == "vbus")["values"] == \
        [12.5, 12.7]


def test_an_unknown_batch_and_a_missing_database_are_clear_errors(station, tmp_path, capsys):
    assert bringup_main(["report", "--out", str(station), "--batch", "B9"]) == 2
    err = capsys.readouterr().err
    assert "batch 'B9' is not in the station database" in err and "(batches there: B1, B2)" in err
    assert bringup_main(["report", "--out", str(tmp_path / "none")]) == 2
    assert "no station database at" in capsys.readouterr().err
    db = station_db.StationDB(station_db.default_url(tmp_path))
    with pytest.raises(ReportError, match="has no runs yet"):
        build_report(db)
    db.close()
