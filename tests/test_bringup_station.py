"""The station: slots in parallel where one hangs and one loses its target, the FIFO lock on
the shared instruments, every slot's record, report and database row (slots as threads and
as processes), the batch summary, the same board measured the same."""

import json
import os
import re
import signal
import threading
import time

import pytest
from sqlalchemy import func, select

from hil.bringup import db as station_db
from hil.bringup import procedure
from hil.bringup.plugs import FifoLock, InstrumentBusy
from hil.bringup.station import Station, default_batch, open_slots, quiet_openhtf

HUNG_AT = procedure.CHECK_BY_ID["heartbeat_watchdog"].title


@pytest.fixture(scope="module")
def spoiled_run(tmp_path_factory):
    """Three slots: 0 good, 1 whose simulator stops answering (SIGSTOP) and 2 whose
    simulator is killed (SIGKILL), both as the heartbeat phase starts."""
    quiet_openhtf()
    out = tmp_path_factory.mktemp("spoiled")
    station = Station(open_slots(3), ["SN-A001", "SN-A002", "SN-A003"], out_dir=out,
                      batch="S1", phase_timeout_s=4.0)
    procs = {}

    def spoil(view):
        if view.phase == HUNG_AT and view.slot in (1, 2) and view.slot not in procs:
            procs[view.slot] = proc = station.contexts[view.slot].target.session.engine.proc
            os.kill(proc.pid, signal.SIGSTOP if view.slot == 1 else signal.SIGKILL)

    station.status.subscribe(spoil)
    results = station.run()
    station.spoiled = procs
    return station, results, out


def test_a_hung_slot_times_out_and_is_closed_while_the_others_finish(spoiled_run):
    station, results, _out = spoiled_run
    good, hung, _killed = results
    assert good.outcome == "PASS", good.message
    assert hung.outcome == "TIMEOUT" and hung.failed_phase == HUNG_AT
    assert "hung" in hung.message and "4 s" in hung.message
    assert station.status.snapshot()[1].state == "error"
    # The hung simulator was killed by the slot's tearDown: no engine is left stopped.
    assert station.spoiled[1].poll() is not None


def test_a_slot_whose_target_is_killed_errors_with_the_reason(spoiled_run):
    station, results, _out = spoiled_run
    killed = results[2]
    assert killed.outcome == "ERROR" and killed.failed_phase == HUNG_AT
    assert "killed by signal 9" in killed.message
    view = station.status.snapshot()[2]
    assert view.state == "error" and "killed" in view.message


def _stored(out, batch):
    """{serial: (outcome, phases, measurements)} of the batch's runs in out's SQLite file."""
    db = station_db.StationDB(station_db.default_url(out))
    try:
        with db.engine.connect() as conn:
            rows = conn.execute(
                select(station_db.runs.c.dut_serial, station_db.runs.c.outcome,
                       station_db.runs.c.record_path, station_db.runs.c.id)
                .join(station_db.batches)
                .where(station_db.batches.c.name == batch)).all()
            got = {}
            for serial, outcome, path, run_id in rows:
                n_ph, n_m = (conn.execute(select(func.count()).select_from(t)
                                          .where(t.c.run_id == run_id)).scalar_one()
                             for t in (station_db.phases, station_db.measurements))
                got[serial] = (outcome, n_ph, n_m, path)
            return got
    finally:
        db.close()


def test_every_slot_keeps_a_whole_record_a_report_and_its_row(spoiled_run):
    station, results, out = spoiled_run
    folder = out / "S1"
    jsons = [p for p in folder.glob("*.json") if p.name != "batch_summary.json"]
    recs = {json.loads(p.read_text())["dut_id"]: json.loads(p.read_text()) for p in jsons}
    assert sorted(recs) == ["SN-A001", "SN-A002", "SN-A003"]
    assert recs["SN-A001"]["outcome"] == "PASS"
    assert recs["SN-A002"]["outcome"] in ("TIMEOUT", "ERROR")
    assert recs["SN-A003"]["outcome"] == "ERROR"
    for p in jsons:  # <serial>_<start ms>.json beside its report
        assert p.stem == f"{recs[p.name.split('_')[0]]['dut_id']}_" \
            f"{recs[p.name.split('_')[0]]['start_time_millis']}"
        assert "<h1>Board " in p.with_suffix(".html").read_text()
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temporary file
    assert station.lock.owner is None
    stored = _stored(out, "S1")
    assert {sn: v[0] for sn, v in stored.items()} == {
        sn: r["outcome"] for sn, r in recs.items()}
    for sn, rec in recs.items():  # every phase and measurement the record has
        assert stored[sn][1:3] == (len(rec["phases"]), sum(len(p["measurements"])
                                                           for p in rec["phases"])), sn
    assert stored["SN-A003"][1] < stored["SN-A001"][1]  # stopped in the heartbeat phase
    assert not station_db.spool_path(out).exists()


def test_the_batch_summary_is_written_when_slots_hung_or_died(spoiled_run):
    station, _results, out = spoiled_run
    assert station.summary == (out / "S1" / "batch_summary.json",
                               out / "S1" / "batch_summary.html")
    summary = json.loads(station.summary[0].read_text())
    # the hung board is judged (TIMEOUT); the killed simulator's run is the station's ERROR,
    # apart from the yield
    assert (summary["boards"], summary["passed"], summary["failed"]) == (2, 1, 1)
    assert (summary["unjudged"], summary["error_runs"]) == (1, 1)
    assert [b["outcome"] for b in summary["board_list"]][0] == "PASS"
    assert "SN-A003" in station.summary[1].read_text()


def test_a_corrupt_record_in_the_batch_folder_leaves_the_summary_out_not_the_run(tmp_path,
                                                                                capsys):
    folder = tmp_path / "C1"
    folder.mkdir()
    (folder / "SN-OLD_1.json").write_text('{"dut_id": "SN-OLD", "outc')  # cut short
    station = Station(open_slots(1), ["SN-C001"], out_dir=tmp_path, batch="C1")
    station.phases = station.phases[:1]  # the summary is the point here, not the procedure
    (result,) = station.run()
    assert result.passed
    assert station.summary is None
    assert len(list(folder.glob("SN-C001_*.json"))) == 1  # the run's record is there
    assert set(_stored(tmp_path, "C1")) == {"SN-C001"}
    assert "SN-OLD_1.json: not a readable JSON record" in capsys.readouterr().err
    assert "SN-OLD_1.json" in (station.summary_error or "")


def test_a_station_without_a_batch_files_its_records_under_the_date():
    assert Station(open_slots(1), ["SN-X001"]).batch == default_batch()
    assert default_batch() == time.strftime("%Y-%m-%d", time.gmtime())


def test_the_same_good_board_measures_the_same_twice(tmp_path):
    quiet_openhtf()
    station = Station(open_slots(2), ["SN-B001", "SN-B002"], out_dir=tmp_path, batch="B")
    a, b = station.run()
    assert a.passed and b.passed

    def figures(r):
        return {(p.name, n): m.measured_value.value for p in r.record.phases
                for n, m in p.measurements.items() if n != "instrument_wait_s"}

    assert figures(a) == figures(b)  # seeded simulations: the slots differ in seed only
    assert len(figures(a)) > 30


# ------------------------------------------------------------------ the FIFO lock


def test_the_lock_goes_to_waiters_in_the_order_they_asked():
    lock = FifoLock()
    token, waited = lock.acquire("first", 1.0)
    assert waited < 0.5 and lock.owner == "first"
    order = []

    def take(name):
        t, _ = lock.acquire(name, 5.0)
        order.append(name)
        time.sleep(0.01)
        lock.release(t)

    threads = []
    for name in ("a", "b", "c", "d"):
        th = threading.Thread(target=take, args=(name,))
        th.start()
        threads.append(th)
        time.sleep(0.05)  # each one queued before the next
    lock.release(token)
    for th in threads:
        th.join(5)
    assert order == ["a", "b", "c", "d"]
    assert lock.grants == ["first", "a", "b", "c", "d"] and lock.owner is None


def test_a_busy_lock_times_out_naming_its_holder_and_a_stale_token_releases_nothing():
    lock = FifoLock("supply and load")
    token, _ = lock.acquire("slot 0 (SN1)", 1.0)
    with pytest.raises(InstrumentBusy, match=r"slot 1 .*held by slot 0 \(SN1\)"):
        lock.acquire("slot 1 (SN2)", 0.05)
    lock.release_owner("slot 0 (SN1)")  # slot 0's tearDown after its phase was abandoned
    t2, _ = lock.acquire("slot 2 (SN3)", 1.0)
    assert lock.release(token) is False  # slot 0's late release: slot 2 keeps it
    assert lock.owner == "slot 2 (SN3)"
    assert lock.release(t2) is True and lock.owner is None


def test_slots_in_processes_share_the_lock_report_to_the_station_and_all_land_in_the_db(
        tmp_path):
    quiet_openhtf()
    station = Station(open_slots(4, faults={1: "wrong_firmware", 2: "current_gain_low"}),
                      ["SN-D001", "SN-D002", "SN-D003", "SN-D004"], out_dir=tmp_path,
                      batch="P4", workers="processes")
    good, old, low, good2 = station.run()
    assert good.passed and good2.passed and good.record.dut_id == "SN-D001"
    assert (old.outcome, old.failed_phase) == ("FAIL", "Firmware version")
    assert low.failed_phase == "Current-sense gain under load"
    # The fault makes the gain 20 % low (hil/bringup/faults.py): the measured figure is 0.8
    # within the sampling of a rippling current (20 reads 8 ms apart).
    gain = re.search(r"current_gain = ([0-9.]+)", low.message)
    assert gain and abs(float(gain.group(1)) - 0.8) < 0.03, low.message
    views = station.status.snapshot()
    assert [v.state for v in views] == ["pass", "fail", "fail", "pass"]
    assert views[2].phase == "Current-sense gain under load"
    assert any(m.name == "current_gain" and m.outcome == "FAIL" for m in views[2].measurements)
    # The lock lives in this process: power-up for all four first; then the gain phase of
    # every board that got there and the overload of the two good ones.
    assert sorted(station.lock.grants[:4]) == [f"slot {i} (SN-D00{i + 1})" for i in range(4)]
    assert sorted(station.lock.grants) == sorted(
        ["slot 0 (SN-D001)"] * 3 + ["slot 1 (SN-D002)"] + ["slot 2 (SN-D003)"] * 2
        + ["slot 3 (SN-D004)"] * 3)
    assert station.lock.owner is None
    # Four processes wrote the one SQLite file at once (WAL, the busy wait, the writers'
    # lock): every run is in, none was spooled, and every record and report is there.
    stored = _stored(tmp_path, "P4")
    assert {sn: v[0] for sn, v in stored.items()} == {
        "SN-D001": "PASS", "SN-D002": "FAIL", "SN-D003": "FAIL", "SN-D004": "PASS"}
    for r in (good, old, low, good2):
        assert stored[r.serial][1] == len(r.record.phases)
    assert stored["SN-D002"][1] < stored["SN-D001"][1]
    assert not station_db.spool_path(tmp_path).exists()
    for _sn, (_o, _p, _m, path) in stored.items():
        assert os.path.exists(path) and os.path.exists(path[:-5] + ".html")
    summary = json.loads((tmp_path / "P4" / "batch_summary.json").read_text())
    assert (summary["boards"], summary["passed"]) == (4, 2)


def test_a_slot_process_that_dies_ends_its_slot_only(tmp_path):
    quiet_openhtf()
    station = Station(open_slots(2), ["SN-E001", "SN-E002"], out_dir=tmp_path,
                      batch="E", workers="processes")
    blink = procedure.CHECK_BY_ID["led1_blink"].title
    killed = []

    def kill(view):
        if view.slot == 1 and view.phase == blink and not killed:
            killed.append(station.processes[1].pid)
            os.kill(killed[0], signal.SIGKILL)

    station.status.subscribe(kill)
    good, dead = station.run()
    assert killed and good.passed
    assert dead.outcome == "ERROR" and "process died" in dead.message
    assert station.status.snapshot()[1].state == "error"
    assert station.lock.owner is None
    assert [p.name.split("_")[0] for p in (tmp_path / "E").glob("SN-*.json")] == ["SN-E001"]
    assert set(_stored(tmp_path, "E")) == {"SN-E001"}
    summary = json.loads((tmp_path / "E" / "batch_summary.json").read_text())
    assert summary["boards"] == 1  # the summary of the records there are
