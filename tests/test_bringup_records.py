"""Bring-up records from real OpenHTF runs: JSON record, board report, batch summary."""

from __future__ import annotations

import base64
import json
import os
from pathlib import Path

import pytest
from bringup_support import run_board, step_png

from hil.bringup import records


def _callbacks(out: Path) -> list:
    return records.output_callbacks(out, batch="B1", station="st-1", db_url=None)


def _files(out: Path, suffix: str) -> list[Path]:
    return sorted(p for p in (out / "B1").glob(f"*{suffix}") if not p.name.startswith("batch_"))


def test_a_passing_board_leaves_its_openhtf_record_and_a_report(tmp_path):
    png = step_png(3)
    rec = run_board("SN-0001", slot=2, callbacks=_callbacks(tmp_path), png=png)
    assert rec.outcome.name == "PASS"
    [json_path] = _files(tmp_path, ".json")
    assert json_path.name == f"SN-0001_{rec.start_time_millis}.json"
    data = records.load_record(json_path)
    assert data["dut_id"] == "SN-0001" and data["outcome"] == "PASS"
    assert data["metadata"]["slot"] == 2 and data["metadata"]["firmware_version"] == "dsPID 1.4"
    att = next(p["attachments"]["step_response.png"] for p in data["phases"]
               if "step_response.png" in p["attachments"])
    assert base64.standard_b64decode(att["data"]) == png
    # no temporary file left beside the record
    assert sorted(p.name for p in (tmp_path / "B1").iterdir()) == sorted(
        [json_path.name, json_path.with_suffix(".html").name])

    page = json_path.with_suffix(".html").read_text()
    assert "Board SN-0001" in page and "badge PASS" in page
    assert base64.standard_b64encode(png).decode() in page  # the step response, embedded
    # vbus 12.0 V against 11.4..12.6: margin 0.6 V; rise 80 ms against <= 120: margin 40
    assert "<td>vbus</td><td class='num'>12</td><td>V</td><td class='num'>11.4</td>" \
           "<td class='num'>12.6</td><td class='num'>0.6</td>" in page
    assert "<td class='num'>40</td><td>x &lt;= 120.0</td>" in page
    assert "Why it failed" not in page


def test_a_measurement_out_of_limits_is_the_failing_message(tmp_path):
    run_board("SN-0002", rise_ms=150.0, callbacks=_callbacks(tmp_path))
    [json_path] = _files(tmp_path, ".json")
    page = json_path.with_suffix(".html").read_text()
    assert "badge FAIL" in page
    assert "step_response: rise_ms = 150.0 ms outside x &lt;= 120.0" in page
    assert "<td class='num'>-30</td>" in page  # the margin: 30 ms outside


def test_an_exception_in_a_phase_is_the_error_message(tmp_path):
    rec = run_board("SN-0003", fail_with="encoder A stuck low: check R12",
                    callbacks=_callbacks(tmp_path))
    run = records.run_from_record(rec, batch="B1", station="st-1")
    assert run["outcome"] == "ERROR"
    assert run["message"] == "encoder_check: RuntimeError: encoder A stuck low: check R12"
    assert [p["outcome"] for p in run["phases"]][-1] == "ERROR"
    assert run["slot"] == 0 and run["target"] == "sim:0"


@pytest.mark.parametrize("step", ["fsync", "replace"])
def test_an_interrupted_write_keeps_the_old_file_and_no_temp(tmp_path, monkeypatch, step):
    # the one atomic writer of hil/bringup: records, reports and summaries all go through it
    target = tmp_path / "rec.json"
    records.atomic_write(target, b"old")

    def boom(*_args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, step, boom)  # a full disk at the flush, or at the rename
    with pytest.raises(OSError, match="No space"):
        records.atomic_write(target, b"new")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["rec.json"]
    monkeypatch.undo()
    records.atomic_write(target, b"new")
    assert target.read_bytes() == b"new"


def test_records_get_the_mode_every_other_output_gets(tmp_path):
    """0666 less the umask, as open() gives (mkstemp alone made them 0600)."""
    old = os.umask(0o022)
    try:
        records.atomic_write(tmp_path / "rec.json", b"{}")
        os.umask(0o027)
        records.atomic_write(tmp_path / "rec2.json", b"{}")
    finally:
        os.umask(old)
    assert (tmp_path / "rec.json").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "rec2.json").stat().st_mode & 0o777 == 0o640


def test_batch_summary_counts_boards_yield_and_first_pass(tmp_path):
    cbs = _callbacks(tmp_path)
    run_board("SN-A", callbacks=cbs)
    run_board("SN-B", vbus=13.0, callbacks=cbs, slot=1)    # fails, retested below
    run_board("SN-C", fail_with="no heartbeat", callbacks=cbs, slot=2)
    run_board("SN-B", callbacks=cbs, slot=1)                 # passes the second time
    json_path, html_path = records.write_batch_summary(tmp_path, "B1")
    summary = json.loads(json_path.read_text())
    # SN-C's run ended in an ERROR (its phase raised): no verdict on the board, so it is in
    # no yield, and counted apart
    assert summary["boards"] == 2 and summary["runs"] == 4 and summary["unjudged"] == 1
    assert summary["passed"] == 2 and summary["failed"] == 0 and summary["error_runs"] == 1
    assert summary["yield"] == pytest.approx(1.0)
    assert summary["first_pass_yield"] == pytest.approx(1 / 2)
    b = {x["serial"]: x for x in summary["board_list"]}
    assert (b["SN-B"]["first_outcome"], b["SN-B"]["outcome"], b["SN-B"]["runs"]) == \
        ("FAIL", "PASS", 2)
    assert b["SN-C"]["outcome"] is None and b["SN-C"]["last_run"] == "ERROR"
    page = html_path.read_text()
    assert "yield 100.0 %" in page and "first-pass yield 50.0 %" in page
    assert "no verdict (ERROR)" in page
    assert f"<a href='{b['SN-A']['report']}'>SN-A</a>" in page


def test_a_corrupt_record_file_is_named_in_the_error(tmp_path):
    run_board("SN-A", callbacks=_callbacks(tmp_path))
    [good] = _files(tmp_path, ".json")
    bad = tmp_path / "B1" / "SN-Z_1.json"
    bad.write_text(good.read_text()[:200])  # cut short, as a full disk leaves it
    with pytest.raises(records.RecordError, match=r"SN-Z_1\.json: not a readable JSON record"):
        records.write_batch_summary(tmp_path, "B1")
    bad.write_text('{"hello": 1}')
    with pytest.raises(records.RecordError, match="not an OpenHTF test record"):
        records.batch_summary(tmp_path, "B1")
    with pytest.raises(records.RecordError, match="no records folder"):
        records.batch_summary(tmp_path, "B9")


def test_a_batch_name_that_is_not_a_folder_name_is_refused(tmp_path):
    with pytest.raises(ValueError, match="batch '../x'"):
        records.output_callbacks(tmp_path, batch="../x", station="s", db_url=None)
    assert records.safe_name("SN 01/ä") == "SN_01__"
