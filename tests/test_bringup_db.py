"""The station database: SQLite and a real PostgreSQL server; transactions, lock, spool."""

from __future__ import annotations

import json
import socket
import sqlite3
import threading
import time

import pytest
from bringup_support import postgres_bin, private_postgres, run_board
from sqlalchemy import func, select

from hil.bringup import db as station_db
from hil.bringup import records
from hil.bringup.report import build_report
from hil.bringup.report_cli import main as bringup_main


@pytest.fixture
def fast_retries(monkeypatch):
    """Bounded retries kept short, so a locked database costs a fraction of a second."""
    monkeypatch.setattr(station_db, "RETRIES", 2)
    monkeypatch.setattr(station_db, "RETRY_DELAY_S", 0.05)
    monkeypatch.setattr(station_db, "BUSY_TIMEOUT_S", 0.1)
    monkeypatch.setattr(station_db, "CONNECT_TIMEOUT_S", 2)


def _count(db: station_db.StationDB, table) -> int:
    with db.engine.connect() as conn:
        return int(conn.execute(select(func.count()).select_from(table)).scalar_one())


def _check_stored(url: str | None, tmp_path) -> None:
    cbs = records.output_callbacks(tmp_path, batch="B7", station="st-2", db_url=url)
    rec = run_board("SN-100", slot=3, batch="B7", station="st-2", rise_ms=130.0, callbacks=cbs)
    db = station_db.StationDB(url or station_db.default_url(tmp_path))
    try:
        with db.engine.connect() as conn:
            r = station_db.runs
            run = conn.execute(select(r)).one()._mapping
            assert (run["dut_serial"], run["slot"], run["station"], run["outcome"],
                    run["firmware_version"], run["start_ms"]) == \
                ("SN-100", 3, "st-2", "FAIL", "dsPID 1.4", rec.start_time_millis)
            assert run["record_path"].endswith(f"B7/SN-100_{rec.start_time_millis}.json")
            assert "rise_ms = 130.0 ms" in run["message"]
            ph = [tuple(x) for x in conn.execute(
                select(station_db.phases.c.name, station_db.phases.c.outcome)
                .order_by(station_db.phases.c.seq))]
            assert ph == [("trigger_phase", "PASS"), ("power_and_identity", "PASS"),
                          ("step_response", "FAIL"), ("encoder_check", "PASS")]
            m = station_db.measurements
            rows = {x.name: x for x in conn.execute(select(m))}
            assert (rows["vbus"].value, rows["vbus"].units, rows["vbus"].low,
                    rows["vbus"].high, rows["vbus"].outcome) == (12.0, "V", 11.4, 12.6, "PASS")
            assert (rows["rise_ms"].low, rows["rise_ms"].high, rows["rise_ms"].outcome) == \
                (None, 120.0, "FAIL")
            assert (rows["firmware"].value, rows["firmware"].value_text) == (None, "dsPID 1.4")
            assert conn.execute(select(station_db.batches.c.name)).scalar_one() == "B7"
    finally:
        db.close()


def test_sqlite_is_the_default_next_to_the_records(tmp_path):
    _check_stored(None, tmp_path)
    assert (tmp_path / "bringup.sqlite").is_file()


def test_a_run_goes_in_whole_or_not_at_all(tmp_path):
    db = station_db.StationDB(station_db.default_url(tmp_path), retries=1)
    rec = run_board("SN-1")
    run = records.run_from_record(rec, batch="B1", station="st-1")
    run["phases"][2]["measurements"][0]["name"] = None  # NOT NULL: the insert fails late
    with pytest.raises(station_db.DatabaseError, match="storing the run of 'SN-1'"):
        db.store_run(run)
    assert [_count(db, t) for t in (station_db.runs, station_db.phases,
                                    station_db.measurements)] == [0, 0, 0]
    run["phases"][2]["measurements"][0]["name"] = "rise_ms"
    assert db.store_run(run) is True
    assert db.store_run(run) is False  # the same run again (a replay): not stored twice
    assert _count(db, station_db.runs) == 1
    db.close()


def test_a_locked_database_spools_the_run_and_the_next_run_replays_it(
        tmp_path, capsys, fast_retries):
    url = station_db.default_url(tmp_path)
    cbs = records.output_callbacks(tmp_path, batch="B1", station="st-1", db_url=url)
    run_board("SN-0", callbacks=cbs)  # creates the database
    holder = sqlite3.connect(tmp_path / "bringup.sqlite")
    holder.execute("BEGIN EXCLUSIVE")  # another program holds it
    run_board("SN-1", callbacks=cbs)
    err = capsys.readouterr().err
    assert "board SN-1: not stored in the station database" in err
    assert "database is locked" in err and "hil bringup db sync" in err
    spooled = station_db.read_spool(tmp_path)
    assert [r["serial"] for r in spooled] == ["SN-1"]
    assert len(list((tmp_path / "B1").glob("SN-1_*.json"))) == 1  # the record is there
    holder.rollback()
    holder.close()
    run_board("SN-2", callbacks=cbs)  # replays the spool first
    assert not station_db.spool_path(tmp_path).exists()
    db = station_db.StationDB(url)
    with db.engine.connect() as conn:
        serials = [r[0] for r in conn.execute(select(station_db.runs.c.dut_serial)
                                              .order_by(station_db.runs.c.id))]
    db.close()
    assert serials == ["SN-0", "SN-1", "SN-2"]


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_an_unreachable_server_spools_and_db_sync_replays(tmp_path, capsys, fast_retries):
    down = f"postgresql+psycopg://hil@127.0.0.1:{_closed_port()}/bringup"
    cbs = records.output_callbacks(tmp_path, batch="B1", station="st-1", db_url=down)
    run_board("SN-1", callbacks=cbs)
    run_board("SN-2", callbacks=cbs, vbus=10.0)
    assert "Connection refused" in capsys.readouterr().err
    assert [r["serial"] for r in station_db.read_spool(tmp_path)] == ["SN-1", "SN-2"]

    assert bringup_main(["db", "sync", "--out", str(tmp_path), "--db", down]) == 1
    err = capsys.readouterr().err
    assert "failed after 2 attempts" in err and "2 runs still in" in err
    assert len(station_db.read_spool(tmp_path)) == 2  # nothing lost

    assert bringup_main(["db", "sync", "--out", str(tmp_path)]) == 0  # into the SQLite file
    assert "2 runs stored" in capsys.readouterr().out
    assert not station_db.spool_path(tmp_path).exists()
    assert bringup_main(["db", "sync", "--out", str(tmp_path)]) == 0
    assert "0 runs stored" in capsys.readouterr().out


def test_a_corrupt_spool_line_is_named_and_kept(tmp_path, capsys):
    run = records.run_from_record(run_board("SN-1"), batch="B1", station="st-1")
    station_db.spool_run(tmp_path, run)
    with open(station_db.spool_path(tmp_path), "a") as fh:
        fh.write('{"serial": "SN-2", "outcome"\n')
    before = station_db.spool_path(tmp_path).read_text()
    assert bringup_main(["db", "sync", "--out", str(tmp_path)]) == 2
    assert "bringup-spool.jsonl:2: not a JSON run" in capsys.readouterr().err
    assert station_db.spool_path(tmp_path).read_text() == before
    station_db.spool_path(tmp_path).write_text(json.dumps({"serial": "x"}) + "\n")
    with pytest.raises(station_db.SpoolError, match=":1: not a spooled run"):
        station_db.read_spool(tmp_path)


def test_a_bad_url_says_what_a_url_looks_like():
    with pytest.raises(station_db.DatabaseError, match="is not a database URL"):
        station_db.StationDB("bringup.sqlite")
    with pytest.raises(station_db.DatabaseError, match="nosuchdb"):
        station_db.StationDB("nosuchdb://x/y")


@pytest.fixture
def postgres_url():
    """A fresh private server per test (about a second): no test sees another's runs."""
    if postgres_bin() is None:
        pytest.skip("PostgreSQL is not installed (no /usr/lib/postgresql/*/bin/initdb); "
                    "scripts/system-deps.sh installs it")
    with private_postgres() as url:
        yield url


def test_postgresql_stores_runs_as_sqlite_does(postgres_url, tmp_path):
    _check_stored(postgres_url, tmp_path)


def test_postgresql_takes_slots_storing_at_once(postgres_url, tmp_path):
    cbs = records.output_callbacks(tmp_path, batch="P1", station="st-3", db_url=postgres_url)
    errors: list[BaseException] = []

    def slot(i: int) -> None:
        try:
            run_board(f"P-{i}", slot=i, batch="P1", station="st-3", callbacks=cbs,
                      vbus=11.8 + 0.1 * i, fail_with="no heartbeat" if i == 3 else None)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=slot, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and not station_db.spool_path(tmp_path).exists()
    db = station_db.StationDB(postgres_url)
    report = build_report(db, "P1")
    db.close()
    [b] = report["batches"]
    # P-3's run ended in an ERROR (its heartbeat phase raised): no verdict, apart
    assert (b["boards"], b["passed"], b["failed"], b["unjudged"]) == (3, 3, 0, 1)
    vbus = next(m for m in report["measurements"] if m["measurement"] == "vbus")
    assert sorted(vbus["values"]) == pytest.approx([11.8, 11.9, 12.0, 12.1])
    assert report["failed_boards"][0]["serial"] == "P-3"


def test_slot_processes_spooling_beside_a_replaying_one_lose_no_run(tmp_path, fast_retries):
    """Two processes whose database is away spool their runs while a third, whose database
    answers, replays the spool (a rewrite) before each of its own: with the writers' lock
    every run ends in the database or the spool, none lost, none twice."""
    import multiprocessing
    import os

    base = records.run_from_record(run_board("SN-0", png=b""), batch="B1", station="st-1")
    down = f"postgresql+psycopg://hil@127.0.0.1:{_closed_port()}/bringup"
    good = station_db.default_url(tmp_path)

    def writer(k: int, url: str) -> None:
        code = 0
        try:
            for i in range(8):
                run = {**base, "serial": f"P{k}-{i}", "start_ms": base["start_ms"] + i}
                records.store_or_spool(tmp_path, url, run)
                if url == good:
                    time.sleep(0.05)  # its replays spread over the others' spooling
        except BaseException:  # noqa: BLE001 - the exit status says so
            code = 1
        finally:
            os._exit(code)

    mp = multiprocessing.get_context("fork")
    procs = [mp.Process(target=writer, args=(k, down if k < 2 else good)) for k in range(3)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0, 0, 0]
    db = station_db.StationDB(good)
    with db.engine.connect() as conn:
        stored = [r[0] for r in conn.execute(select(station_db.runs.c.dut_serial))]
    db.close()
    spooled = [r["serial"] for r in station_db.read_spool(tmp_path)]
    assert sorted(stored + spooled) == sorted(f"P{k}-{i}" for k in range(3) for i in range(8))
    assert {s for s in stored if s.startswith("P2-")} == {f"P2-{i}" for i in range(8)}
