"""The station: slots in parallel where one hangs and one loses its target, the FIFO lock on
the shared instruments, records written atomically, the same board measured the same."""

import json
import os
import signal
import threading
import time

import pytest

from hil.bringup import procedure
from hil.bringup.plugs import FifoLock, InstrumentBusy
from hil.bringup.station import (
    AtomicJsonRecord,
    Station,
    open_slots,
    quiet_openhtf,
    record_callbacks,
    write_atomic,
)

HUNG_AT = procedure.CHECK_BY_ID["heartbeat_watchdog"].title


@pytest.fixture(scope="module")
def spoiled_run(tmp_path_factory):
    """Three slots: 0 good, 1 whose simulator stops answering (SIGSTOP) and 2 whose
    simulator is killed (SIGKILL), both as the heartbeat phase starts."""
    quiet_openhtf()
    out = tmp_path_factory.mktemp("spoiled")
    station = Station(open_slots(3), ["SN-A001", "SN-A002", "SN-A003"], out_dir=out,
                      phase_timeout_s=4.0)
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


def test_every_slot_keeps_a_whole_record_and_the_lock_is_free(spoiled_run):
    station, results, out = spoiled_run
    recs = {json.loads(p.read_text())["dut_id"]: json.loads(p.read_text())
            for p in out.glob("*.json")}
    assert sorted(recs) == ["SN-A001", "SN-A002", "SN-A003"]
    assert recs["SN-A001"]["outcome"] == "PASS"
    assert recs["SN-A002"]["outcome"] in ("TIMEOUT", "ERROR")
    assert recs["SN-A003"]["outcome"] == "ERROR"
    assert not list(out.glob("*.partial"))
    assert station.lock.owner is None


def test_the_same_good_board_measures_the_same_twice(tmp_path):
    quiet_openhtf()
    station = Station(open_slots(2), ["SN-B001", "SN-B002"], out_dir=tmp_path)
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


# ------------------------------------------------------------------ records


def test_a_record_whose_write_fails_leaves_no_file_and_the_old_one_whole(tmp_path,
                                                                         monkeypatch):
    import errno

    from openhtf.core.test_record import TestRecord

    rec = TestRecord(dut_id="SN-C001", station_id="s", start_time_millis=1,
                     metadata={"batch": "B"})
    writer = AtomicJsonRecord(tmp_path)
    writer(rec)
    (f,) = tmp_path.iterdir()
    assert f.name == "SN-C001.1.json"
    before = f.read_bytes()
    rec.metadata["batch"] = "changed"

    def disk_full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)
    with pytest.raises(OSError, match="No space"):
        writer(rec)
    assert [p.name for p in tmp_path.iterdir()] == ["SN-C001.1.json"]  # no .partial left
    assert f.read_bytes() == before
    monkeypatch.undo()
    write_atomic(f, b"{}")
    assert f.read_bytes() == b"{}"


def test_records_go_to_openhtfs_json_until_the_records_module_is_there(tmp_path):
    import importlib.util

    cbs = record_callbacks(tmp_path, batch="B", station="S", db_url=None)
    if importlib.util.find_spec("hil.bringup.records") is None:
        assert len(cbs) == 1 and isinstance(cbs[0], AtomicJsonRecord)
    else:
        assert cbs  # the records module's callbacks


def test_slots_in_processes_share_the_lock_and_report_to_the_station(tmp_path):
    quiet_openhtf()
    station = Station(open_slots(3, faults={1: "wrong_firmware", 2: "current_gain_low"}),
                      ["SN-D001", "SN-D002", "SN-D003"], out_dir=tmp_path,
                      workers="processes")
    good, old, low = station.run()
    assert good.passed and good.record.dut_id == "SN-D001"
    assert (old.outcome, old.failed_phase) == ("FAIL", "Firmware version")
    assert low.failed_phase == "Current-sense gain under load"
    assert "current_gain = 0.79" in low.message
    views = station.status.snapshot()
    assert [v.state for v in views] == ["pass", "fail", "fail"]
    assert views[2].phase == "Current-sense gain under load"
    assert any(m.name == "current_gain" and m.outcome == "FAIL" for m in views[2].measurements)
    # The lock lives in this process: power-up for all three, then the gain phase of the
    # good board and the low-gain one, then the good board's overload.
    assert sorted(station.lock.grants[:3]) == [f"slot {i} (SN-D00{i + 1})" for i in range(3)]
    assert sorted(station.lock.grants[3:5]) == ["slot 0 (SN-D001)", "slot 2 (SN-D003)"]
    assert station.lock.grants[5:] == ["slot 0 (SN-D001)"] and station.lock.owner is None
    assert sorted(p.name.split(".")[0] for p in tmp_path.glob("*.json")) == [
        "SN-D001", "SN-D002", "SN-D003"]


def test_a_slot_process_that_dies_ends_its_slot_only(tmp_path):
    quiet_openhtf()
    station = Station(open_slots(2), ["SN-E001", "SN-E002"], out_dir=tmp_path,
                      workers="processes")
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
    assert [p.name.split(".")[0] for p in tmp_path.glob("*.json")] == ["SN-E001"]
