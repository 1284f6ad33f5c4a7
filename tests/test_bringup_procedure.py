"""The bring-up procedure on simulated boards: a good board passes every phase within its
limits; each faulty board is stopped by the phase that should catch it, with that phase's
message. One station run of eight slots (a good board and one per fault) is shared by every
assertion here."""

import json
import math

import pytest

from hil.bringup import procedure
from hil.bringup.faults import FAULTS
from hil.bringup.station import Station, open_slots, quiet_openhtf

FAULT_NAMES = sorted(FAULTS)


@pytest.fixture(scope="module")
def station_run(tmp_path_factory):
    quiet_openhtf()
    out = tmp_path_factory.mktemp("bringup")
    faults = {i + 1: name for i, name in enumerate(FAULT_NAMES)}
    slots = open_slots(1 + len(faults), faults=faults)
    serials = [f"SN-{i:04d}" for i in range(len(slots))]
    station = Station(slots, serials, station="test-line", batch="B7", out_dir=out)
    results = station.run()
    return station, results, out, faults


def _slot_of(faults, name):
    return next(s for s, f in faults.items() if f == name)


def test_a_good_board_passes_every_phase_within_its_limits(station_run):
    station, results, _out, _faults = station_run
    good = results[0]
    assert good.outcome == "PASS", good.message
    rec = good.record
    phases = [p for p in rec.phases if p.name != "trigger_phase"]
    assert [p.name for p in phases] == [c.title for c in procedure.CHECKS]
    limits = procedure.load_limits()
    for ph in phases:
        assert ph.outcome.name == "PASS", ph.name
        for name, m in ph.measurements.items():
            value = m.measured_value.value
            assert limits[name].check(float(value)), (ph.name, name, value)
    # What the figures are, not only that they pass: the firmware's own constants.
    by = {n: m.measured_value.value for p in phases for n, m in p.measurements.items()}
    assert by["firmware_version_code"] == 10000
    assert by["led1_period_ms"] == pytest.approx(1000, abs=1)
    assert by["led1_on_ms"] == pytest.approx(200, abs=1)
    assert by["uart_error_status"] == -1 and by["heartbeat_lost_status"] == -40
    assert by["overload_status"] == -30
    mm_per_count = math.pi * 58 / (300 * 4 * 30)
    assert by["encoder_counts_per_mm"] == pytest.approx(1 / mm_per_count, rel=0.01)
    assert by["current_gain"] == pytest.approx(1.0, abs=0.03)
    step = next(p for p in phases if p.name == procedure.CHECK_BY_ID["step_response"].title)
    png = step.attachments["step_response.png"]
    assert png.mimetype == "image/png" and png.data[:8] == b"\x89PNG\r\n\x1a\n"
    assert rec.dut_id == "SN-0000"
    assert rec.metadata["slot"] == 0 and rec.metadata["batch"] == "B7"
    assert rec.metadata["station"] == "test-line"
    assert rec.metadata["firmware_version"] == "dsPID 1.0.0 dsPIC30F4012"
    assert rec.metadata["target"].startswith("sim (bench dsPID board, good)")


@pytest.mark.parametrize("fault", FAULT_NAMES)
def test_each_fault_is_caught_by_its_phase_with_its_message(station_run, fault):
    _station, results, _out, faults = station_run
    r = results[_slot_of(faults, fault)]
    check = procedure.CHECK_BY_ID[FAULTS[fault].caught_by]
    assert r.outcome == "FAIL", r.message
    assert r.failed_phase == check.title
    assert check.failure in r.message
    # Every phase before it passed; none after it ran (stop at the first failure).
    names = [p.name for p in r.record.phases if p.name != "trigger_phase"]
    assert names[-1] == check.title
    assert all(p.outcome.name == "PASS" for p in r.record.phases[:-1])
    (diag,) = r.record.diagnoses
    assert diag.is_failure and diag.result.value == f"bringup_{check.id}_failed"
    assert check.failure in diag.description


def test_each_board_has_its_json_record_and_the_status_shows_every_slot(station_run):
    station, results, out, faults = station_run
    files = sorted(out.glob("*.json"))
    assert [f.name.split(".")[0] for f in files] == [r.serial for r in results]
    assert not list(out.glob("*.partial"))
    for f in files:
        rec = json.loads(f.read_text())
        assert rec["metadata"]["batch"] == "B7"
        assert rec["outcome"] in ("PASS", "FAIL")
    views = station.status.snapshot()
    assert [v.serial for v in views] == [r.serial for r in results]
    assert views[0].state == "pass" and views[0].message == "all checks passed"
    assert {v.state for v in views[1:]} == {"fail"}
    swapped = views[_slot_of(faults, "encoder_swapped")]
    assert swapped.phase == procedure.CHECK_BY_ID["encoder_scale"].title
    bad = [m for m in swapped.measurements if m.name == "encoder_counts_per_mm"]
    assert bad and bad[0].outcome == "FAIL" and bad[0].value < 0
    assert len(views[0].measurements) > 30  # every measurement of the good board
    json.dumps(station.status.to_json())  # the page's poll is plain JSON


def test_the_shared_instruments_were_taken_in_turn(station_run):
    station, results, _out, _faults = station_run
    # power_up, current_gain and overload_trip hold the lock: every slot took it at power-up
    # and only good-enough boards came back for the load.
    assert sorted(station.lock.grants[: len(results)]) == sorted(
        f"slot {r.slot} ({r.serial})" for r in results)
    assert station.lock.owner is None
    waits = [m.measured_value.value for r in results for p in r.record.phases
             for n, m in p.measurements.items() if n == "instrument_wait_s"]
    assert waits and all(w >= 0 for w in waits)


def test_the_docs_list_every_phase_measurement_and_fault():
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "bringup.md").read_text()
    for check in procedure.CHECKS:
        assert f"{check.title} (`{check.id}`)" in text, check.id
        for name in check.measurements:
            assert f"`{name}`" in text, name
    for name in FAULTS:
        assert f"| `{name}` |" in text, name
