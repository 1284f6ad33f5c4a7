"""`hil bringup run`: bad input is refused before any board is powered (exit 2, one line
naming what and how to fix it, nothing written); a board that fails gives exit 1; a run
where every board passes, 0, even when the station database is out of reach (the run is
spooled, `hil bringup db sync` stores it); a station file's batch run end to end and then
`hil bringup report` on it."""

import contextlib
import io
import json
import socket
import statistics
import urllib.error
import urllib.request

import pytest

from hil.bringup import db as station_db
from hil.bringup.station import default_batch
from hil.cli import main


def run(capsys, *args, stdin=None, monkeypatch=None):
    if stdin is not None:
        monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    code = main(["bringup", "run", *args])
    out, err = capsys.readouterr()
    return code, out, err


def records_in(folder):
    """The boards' JSON records in a batch folder (not its summary)."""
    return [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))
            if p.name != "batch_summary.json"]


@pytest.mark.parametrize(("args", "stdin", "message"), [
    (["--serial", "SN-0001", "--serial", "SN-0001", "--slots", "2"], None,
     "serial number 'SN-0001' is scanned twice"),
    (["--serial", "sn 1"], None, "serial number 'sn 1' is not of the form"),
    (["--slots", "2", "--serial", "SN-0001"], None, "2 slot(s) need 2 serial number(s), got 1"),
    (["--slots", "3"], "SN-0001\nSN-0002\n", "stdin ended after 2 serial number(s)"),
    (["--serial", "SN-0001", "--fault", "0:encoder_swaped"], None,
     "unknown fault 'encoder_swaped'"),
    (["--serial", "SN-0001", "--fault", "3:dead_led"], None, "slot 3 is not one of 0..0"),
    (["--serial", "SN-0001", "--fault", "dead_led"], None, "write SLOT:NAME"),
    (["--serial", "SN-0001", "--target", "/dev/ttyNOPE9"], None,
     "serial device /dev/ttyNOPE9 does not exist"),
    (["--serial", "SN-0001", "--target", "socket://127.0.0.1:5000", "--fault", "0:dead_led"],
     None, "faults are for simulated slots"),
    (["--serial", "SN-0001", "--limits", "nope"], None, "no limits topic 'nope'"),
    (["--serial", "SN-0001", "--station-file", "nope"], None, "no station 'nope'"),
    (["--serial", "SN-0001", "--phase-timeout", "0"], None, "--phase-timeout 0: give seconds"),
    (["--serial", "SN-0001", "--batch", "../B1"], None,
     "--batch: batch '../B1': use letters, digits"),
    (["--serial", "SN-0001", "--db", "postgres-ish://x"], None,
     "--db 'postgres-ish://x': not a database URL"),
    (["--serial", "SN-0001", "--db", "oracle9+nope://x@h/d"], None, "not a database URL"),
    (["--serial", "SN-0001", "--page-hold", "-1"], None, "--page-hold -1: give seconds"),
])
def test_bad_input_is_refused_with_exit_2_and_a_clear_line(capsys, monkeypatch, tmp_path,
                                                           args, stdin, message):
    out = tmp_path / "out"
    code, _out, err = run(capsys, *args, "--out", str(out), stdin=stdin,
                          monkeypatch=monkeypatch)
    assert code == 2
    assert message in err and err.startswith("hil bringup run: ")
    assert "Traceback" not in err
    assert not out.exists()  # nothing was written


def test_a_serial_number_not_in_the_batch_list_is_refused(capsys, tmp_path):
    known = tmp_path / "batch.txt"
    known.write_text("# batch B7\nSN-0001\nSN-0002\n")
    code, _o, err = run(capsys, "--serial", "SN-0009", "--known-serials", str(known),
                        "--out", str(tmp_path / "o"))
    assert code == 2 and "'SN-0009' is not in the batch's list" in err


@pytest.mark.parametrize(("body", "message"), [
    ("[supply_voltage]\nunit = \"V\"\nlow = 13.0\nhigh = 11.0\n",
     "[supply_voltage] low 13 > high 11; swap them or fix one"),
    ("[supply_voltage]\nunit = \"V\"\nlow = \"11.4\"\n", "without quotes"),
    ("[supply_voltage]\nunit = \"V\"\nlo = 11.4\n", "did you mean 'low'?"),
    ("[supply_voltage]\nunit = \"V\"\nlow = 11.4\n", "no [supply_current_idle]"),
    ("[supply_voltage\n", "bringup_bad.toml"),
])
def test_a_limits_file_with_an_error_is_named_with_the_fix(capsys, tmp_path, body, message):
    bad = tmp_path / "bringup_bad.toml"
    bad.write_text(body)
    code, _o, err = run(capsys, "--serial", "SN-0001", "--limits", str(bad),
                        "--out", str(tmp_path / "o"))
    assert code == 2 and message in err and str(bad) in err


def test_a_station_file_with_an_error_is_named(capsys, tmp_path):
    bad = tmp_path / "line.toml"
    bad.write_text('station = "x"\n[[slot]]\ntarget = "sim"\nfualt = "dead_led"\n')
    code, _o, err = run(capsys, "--serial", "SN-0001", "--station-file", str(bad),
                        "--out", str(tmp_path / "o"))
    assert code == 2 and "did you mean 'fault'?" in err and str(bad) in err
    bad.write_text('[[slot]]\nfault = "no_such"\n')
    code, _o, err = run(capsys, "--serial", "SN-0001", "--station-file", str(bad),
                        "--out", str(tmp_path / "o"))
    assert code == 2 and "unknown fault 'no_such'" in err


def test_an_out_that_is_a_file_is_refused(capsys, tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    code, _o, err = run(capsys, "--serial", "SN-0001", "--out", str(f))
    assert code == 2 and "is a file, not a folder" in err


def test_serials_from_stdin_and_a_failed_board_give_exit_1_with_its_record(
        capsys, monkeypatch, tmp_path):
    out = tmp_path / "records"
    code, stdout, _err = run(capsys, "--slots", "1", "--fault", "0:wrong_firmware",
                             "--batch", "B9", "--station", "line-2", "--out", str(out),
                             "--page", "0", stdin="SN-0042\n", monkeypatch=monkeypatch)
    assert code == 1
    # the operator's page was served for the run, on this machine only, and closed after it
    (url,) = [ln.split(": ", 1)[1] for ln in stdout.splitlines()
              if ln.startswith("operator's page: ")]
    assert url.startswith("http://127.0.0.1:")
    with pytest.raises(urllib.error.URLError, match="refused"):
        urllib.request.urlopen(url + "status.json", timeout=5)
    assert "slot 0 SN-0042: FAIL at 'Firmware version'" in stdout
    assert "0 of 1 board(s) passed" in stdout
    (rec,) = records_in(out / "B9")
    assert rec["dut_id"] == "SN-0042" and rec["outcome"] == "FAIL"
    meta = rec["metadata"]
    assert (meta["batch"], meta["station"], meta["slot"]) == ("B9", "line-2", 0)
    assert meta["firmware_version"] == "dsPID 0.9.0 dsPIC30F4012"
    assert "fault wrong_firmware" not in meta["target"]  # the target's own description
    assert meta["target"].startswith("sim (bench dsPID board, wrong_firmware)")


def _closed_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_every_board_passing_gives_exit_0_also_when_the_database_is_away(capsys, tmp_path):
    down = f"postgresql+psycopg://hil@127.0.0.1:{_closed_port()}/bringup"
    code, stdout, err = run(capsys, "--serial", "SN-0100", "--out", str(tmp_path),
                            "--batch", "B0", "--db", down)
    assert code == 0, stdout  # the board's outcome, not the database's
    assert "slot 0 SN-0100: PASS: all checks passed" in stdout
    assert "1 of 1 board(s) passed" in stdout
    assert err.count("board SN-0100: not stored in the station database") == 1
    assert "Connection refused" in err
    assert f"run `hil bringup db sync --out {tmp_path} --db {down}` once" in err
    spool = station_db.spool_path(tmp_path)
    assert f"1 run(s) not in the database yet, kept in {spool}" in stdout
    assert f"hil bringup db sync --out {tmp_path} --db {down}" in stdout
    assert f"batch summary: {tmp_path / 'B0' / 'batch_summary.html'}" in stdout
    (rec,) = records_in(tmp_path / "B0")
    assert rec["outcome"] == "PASS" and rec["metadata"]["station"] == "station"
    # the database back (here: the SQLite file instead), the spool replays
    assert main(["bringup", "db", "sync", "--out", str(tmp_path)]) == 0
    assert "1 run stored" in capsys.readouterr().out
    assert not spool.exists()


def test_a_station_without_instruments_says_which_one_it_lacks(capsys, tmp_path):
    # A serial target (here pyserial's loop://) is a real board's path: no simulated bench
    # behind it, so the base InstrumentsPlug answers and the first phase names what is missing.
    code, stdout, _err = run(capsys, "--serial", "SN-0200", "--target", "loop://",
                             "--out", str(tmp_path))
    assert code == 1
    assert "ERROR at 'Power-up and LED1 steady'" in stdout
    assert "this station has no bench supply meter" in stdout
    assert "what to check" not in stdout  # the station's trouble, not the board's
    (folder,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert folder.name == default_batch()  # no batch given: the day's
    (rec,) = records_in(folder)
    assert rec["outcome"] == "ERROR" and rec["metadata"]["target"].startswith("serial loop://")


# ------------------------------------------------------------------ a batch end to end


@pytest.fixture(scope="module")
def sim4_batch(tmp_path_factory):
    """`hil bringup run --station-file sim4 --batch B1`: four simulated slots, slot 3's
    encoder plugged the wrong way round; then `hil bringup report --json` on it."""
    out = tmp_path_factory.mktemp("sim4")
    buf_out, buf_err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(buf_out), contextlib.redirect_stderr(buf_err):
        code = main(["bringup", "run", "--station-file", "sim4", "--batch", "B1",
                     "--serial", "SN-0001", "--serial", "SN-0002", "--serial", "SN-0003",
                     "--serial", "SN-0004", "--out", str(out)])
        rcode = main(["bringup", "report", "--out", str(out), "--batch", "B1", "--json",
                      "--no-plots"])
    text = buf_out.getvalue()
    report_start = text.index("{\n")
    return out, code, text[:report_start], rcode, json.loads(text[report_start:])


def test_a_station_file_batch_runs_and_says_where_its_summary_and_database_are(sim4_batch):
    out, code, stdout, _rc, _report = sim4_batch
    assert code == 1  # one bad board
    assert "slot 3 SN-0004: FAIL at 'Encoder direction and count scale'" in stdout
    assert "3 of 4 board(s) passed" in stdout
    assert f"batch summary: {out / 'B1' / 'batch_summary.html'}" in stdout
    assert f"station database: sqlite:///{(out / 'bringup.sqlite').resolve()}" in stdout
    summary = json.loads((out / "B1" / "batch_summary.json").read_text())
    assert (summary["boards"], summary["passed"], summary["yield"]) == (4, 3, 0.75)
    recs = records_in(out / "B1")
    assert sorted(r["dut_id"] for r in recs) == ["SN-0001", "SN-0002", "SN-0003", "SN-0004"]
    assert {r["metadata"]["station"] for r in recs} == {"sim-line"}


def test_hil_bringup_report_on_the_batch_just_run(sim4_batch):
    _out, _code, _stdout, rcode, report = sim4_batch
    assert rcode == 0
    (b1,) = report["batches"]
    assert (b1["batch"], b1["boards"], b1["passed"], b1["failed"]) == ("B1", 4, 3, 1)
    assert b1["yield"] == 0.75 and b1["first_pass_yield"] == 0.75
    (bad,) = report["failed_boards"]
    assert (bad["serial"], bad["slot"], bad["outcome"]) == ("SN-0004", 3, "FAIL")
    assert bad["phase"] == "Encoder direction and count scale"
    assert "encoder_counts_per_mm = -197.5" in bad["why"]
    assert "channels A and B swapped" in bad["why"]
    meas = {m["measurement"]: m for m in report["measurements"]}
    # the encoder scale of the four boards, the swapped one at -197.6: Cp/Cpk of that spread
    enc = meas["encoder_counts_per_mm"]
    assert (enc["n"], enc["failed"], enc["low"], enc["high"]) == (4, 1, 191.6, 203.5)
    assert sorted(enc["values"])[0] == pytest.approx(-197.56, abs=0.05)
    sigma = statistics.stdev(enc["values"])
    mean = statistics.fmean(enc["values"])
    assert enc["cp"] == pytest.approx((203.5 - 191.6) / (6 * sigma))
    assert enc["cpk"] == pytest.approx((mean - 191.6) / (3 * sigma)) and enc["cpk"] < 0
    # the simulated good boards measure alike: no spread, no index (not a huge one)
    supply = meas["supply_voltage"]
    assert (supply["n"], supply["failed"], supply["cpk"]) == (4, 0, None)
    assert meas["rise_overshoot"]["cpk"] is None
    phases = {p["phase"]: p for p in report["phases"]}
    assert (phases["Encoder direction and count scale"]["runs"],
            phases["Encoder direction and count scale"]["failed"]) == (4, 1)
    assert phases["Heartbeat watchdog"]["runs"] == 3


def test_report_and_db_sync_are_hil_bringup_subcommands(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bringup", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    listed = [ln.split()[0] for ln in text.splitlines()
              if ln.startswith("    ") and not ln.startswith("     ")]
    assert listed[:3] == ["run", "report", "db"]
    with pytest.raises(SystemExit):
        main(["bringup", "db", "--help"])
    assert "sync" in capsys.readouterr().out


def test_a_database_folder_that_cannot_be_made_spools_the_run(capsys, tmp_path):
    code, _stdout, err = run(capsys, "--serial", "SN-0400", "--out", str(tmp_path),
                             "--batch", "R1", "--db", "sqlite:////proc/no-such/x.sqlite")
    assert code == 0
    assert "cannot make its folder /proc/no-such" in err and "hil bringup db sync" in err
    assert [r["serial"] for r in station_db.read_spool(tmp_path)] == ["SN-0400"]


def test_a_page_port_in_use_is_refused_before_any_board(capsys, tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code, stdout, err = run(capsys, "--serial", "SN-0300", "--page", str(port),
                                "--out", str(tmp_path / "o"))
    assert code == 2 and f"cannot listen on 127.0.0.1:{port}" in err
    assert "--page PORT" in err and "slot 0" not in stdout
    assert not (tmp_path / "o").exists()
