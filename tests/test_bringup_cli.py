"""`hil bringup run`: bad input is refused before any board is powered (exit 2, one line
naming what and how to fix it, nothing written); a board that fails gives exit 1; a run
where every board passes, 0."""

import io
import json

import pytest

from hil.cli import main


def run(capsys, *args, stdin=None, monkeypatch=None):
    if stdin is not None:
        monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    code = main(["bringup", "run", *args])
    out, err = capsys.readouterr()
    return code, out, err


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
                             stdin="SN-0042\n", monkeypatch=monkeypatch)
    assert code == 1
    assert "slot 0 SN-0042: FAIL at 'Firmware version'" in stdout
    assert "0 of 1 board(s) passed" in stdout
    (rec,) = [json.loads(p.read_text()) for p in out.glob("*.json")]
    assert rec["dut_id"] == "SN-0042" and rec["outcome"] == "FAIL"
    meta = rec["metadata"]
    assert (meta["batch"], meta["station"], meta["slot"]) == ("B9", "line-2", 0)
    assert meta["firmware_version"] == "dsPID 0.9.0 dsPIC30F4012"
    assert "fault wrong_firmware" not in meta["target"]  # the target's own description
    assert meta["target"].startswith("sim (bench dsPID board, wrong_firmware)")


def test_every_board_passing_gives_exit_0(capsys, tmp_path):
    code, stdout, _err = run(capsys, "--serial", "SN-0100", "--out", str(tmp_path))
    assert code == 0, stdout
    assert "slot 0 SN-0100: PASS: all checks passed" in stdout
    assert "1 of 1 board(s) passed" in stdout
    (rec,) = [json.loads(p.read_text()) for p in tmp_path.glob("*.json")]
    assert rec["outcome"] == "PASS" and rec["metadata"]["station"] == "station"


def test_a_station_without_instruments_says_which_one_it_lacks(capsys, tmp_path):
    # A serial target (here pyserial's loop://) is a real board's path: no simulated bench
    # behind it, so the base InstrumentsPlug answers and the first phase names what is missing.
    code, stdout, _err = run(capsys, "--serial", "SN-0200", "--target", "loop://",
                             "--out", str(tmp_path))
    assert code == 1
    assert "ERROR at 'Power-up and LED1 steady'" in stdout
    assert "this station has no bench supply meter" in stdout
    assert "what to check" not in stdout  # the station's trouble, not the board's
    (rec,) = [json.loads(p.read_text()) for p in tmp_path.glob("*.json")]
    assert rec["outcome"] == "ERROR" and rec["metadata"]["target"].startswith("serial loop://")
