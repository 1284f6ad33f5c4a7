"""`hil` command errors: bad input ends with one clear line on stderr (what, where, how to fix),
exit status 2 and no traceback; a failed command leaves the user's files as they were."""

from __future__ import annotations

import json
import os
import socket
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from hil.capture import reading
from hil.capture.recorder import Recorder
from protocol.packet import Packet

MS = 1_000_000


def hil(*args, cwd=None, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "hil.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def refused(p, *words):
    """Exit 2, no traceback, and every word in stderr."""
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr, p.stderr
    for w in words:
        assert w in p.stderr, (w, p.stderr)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A small valid recording."""
    path = tmp_path_factory.mktemp("errors") / "run.mcap"
    with Recorder(path) as rec:
        rec.raw("mc", "request", 100 * MS, Packet("1", "W", struct.pack(">h", 200)).encode())
        rec.raw("mc", "reply", 121 * MS, Packet("1", "V", struct.pack(">h", 190)).encode())
    return path


def _existing(tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    path.write_text("the user's file\n")
    return path


# ---------------------------------------------------------------------------- 1. short files


@pytest.mark.parametrize("cut", ["empty", "short", "no-footer", "one-byte-short", "not-mcap"])
def test_a_short_or_foreign_file_is_refused_by_name(run, tmp_path, cut):
    data = run.read_bytes()
    body = {
        "empty": b"",
        "short": data[:5],
        "no-footer": data[:20],
        "one-byte-short": data[:-1],
        "not-mcap": b"hello, this is plainly no recording at all\n",
    }[cut]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(body)
    why = {
        "empty": "empty",
        "short": "too short",
        "no-footer": "too short",
        "one-byte-short": "truncated",
        "not-mcap": "not an MCAP file",
    }[cut]
    refused(hil("decode", bad), "bad.mcap", why)


@pytest.mark.parametrize("size", range(0, 64))
def test_every_short_prefix_gives_a_recording_error_naming_the_file(run, tmp_path, size):
    bad = tmp_path / "cut.mcap"
    bad.write_bytes(run.read_bytes()[:size])
    with pytest.raises(reading.RecordingError, match="cut.mcap: not a"):
        reading.rows(bad)
    with pytest.raises(reading.RecordingError, match="cut.mcap: not a"):
        reading.stats(bad)


@pytest.mark.parametrize("command", [["stats"], ["view", "--png", "{tmp}/x.png"]])
@pytest.mark.parametrize("size", [3, 20])
def test_stats_and_view_refuse_a_short_file_too(run, tmp_path, command, size):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(run.read_bytes()[:size])
    args = [a.format(tmp=tmp_path) for a in command]
    refused(hil(args[0], bad, *args[1:]), "bad.mcap", "too short")
    assert not (tmp_path / "x.png").exists()


# ---------------------------------------------------------------------------- 2. targets


def test_run_with_an_unknown_target_lists_the_valid_ones():
    refused(hil("run", "photo2_step", "--target", "bogus"), "'bogus'", "sim", "pty-sim",
            "socket://")


def test_fuzz_with_an_unknown_target_lists_the_valid_ones():
    refused(hil("fuzz", "--target", "bogus", "--cases", "1"), "'bogus'", "sim", "serial:PORT")


def test_fuzz_on_the_real_time_simulator_runs_as_on_a_board():
    """`hil fuzz --target pty-sim` is among the listed targets and runs: the simulator
    started for the campaign, driven as a board (no UART-model faults)."""
    refused(hil("fuzz", "--target", "bogus", "--cases", "1"), "pty-sim")
    p = hil("fuzz", "--target", "pty-sim", "--cases", "4", "--seed", "3", "--json",
            "--no-minimise")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["target"].startswith("pty-sim") and out["failed"] == 0
    assert out["cases"] + len(out["unjudged"]) == 4 and "framing" in out["skipped"]


@pytest.mark.parametrize("target", ["/dev/nonexistent", "serial:/dev/nonexistent"])
def test_a_missing_serial_device_is_named(target):
    refused(hil("run", "photo2_step", "--target", target), "/dev/nonexistent", "does not exist")
    refused(hil("fuzz", "--target", target, "--cases", "1"), "/dev/nonexistent", "does not exist")


def test_a_socket_url_with_a_port_out_of_range_is_refused():
    url = "socket://127.0.0.1:99999"
    refused(hil("run", "photo2_step", "--target", url), "99999", "1..65535")
    refused(hil("fuzz", "--target", url, "--cases", "1"), "99999", "1..65535")


# ---------------------------------------------------------------------------- 3. output folders


@pytest.mark.parametrize("opt,name", [("--png", "x.png"), ("-o", "x.rrd")])
def test_view_into_a_missing_folder_is_refused_before_any_work(run, tmp_path, opt, name):
    target = tmp_path / "nodir" / name
    refused(hil("view", run, opt, target), str(target.parent), "does not exist")


# ---------------------------------------------------------------------------- 4. --out a file


@pytest.mark.parametrize("command", [["run", "photo2_step"], ["demo"]])
def test_out_naming_an_existing_file_is_refused(tmp_path, command):
    out = _existing(tmp_path, "report")
    refused(hil(*command, "--out", out, "--no-progress"), str(out), "is a file")
    assert out.read_text() == "the user's file\n"


# ---------------------------------------------------------------------------- 5. no clobbering


def _closed_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("port", ["/dev/nonexistent", "socket://127.0.0.1:{closed}"])
def test_a_capture_whose_port_fails_leaves_the_existing_output(tmp_path, port):
    out = _existing(tmp_path, "existing.mcap")
    p = hil("capture", "--port", port.format(closed=_closed_tcp_port()), "-o", out, "--quiet")
    refused(p, "capture")
    assert out.read_text() == "the user's file\n"
    assert sorted(os.listdir(tmp_path)) == ["existing.mcap"]


def test_a_capture_that_ends_well_replaces_the_existing_output(tmp_path):
    out = _existing(tmp_path, "existing.mcap")
    os.chmod(out, 0o640)
    p = hil("capture", "--port", "loop://", "-o", out, "--duration", "0.2", "--quiet")
    assert p.returncode == 0, p.stderr
    assert out.read_bytes().startswith(b"\x89MCAP0\r\n")
    assert reading.stats(out) == []
    assert out.stat().st_mode & 0o777 == 0o640
    assert sorted(os.listdir(tmp_path)) == ["existing.mcap"]


@pytest.mark.parametrize("port", ["/dev/nonexistent", "socket://127.0.0.1:{closed}"])
def test_a_tap_whose_port_fails_leaves_the_existing_output(tmp_path, port):
    out = _existing(tmp_path, "existing.mcap")
    p = hil("tap", "--port", port.format(closed=_closed_tcp_port()), "-o", out)
    refused(p, "tap: --port")
    assert p.stdout == ""  # no pty announced
    assert out.read_text() == "the user's file\n"
    assert sorted(os.listdir(tmp_path)) == ["existing.mcap"]


def test_a_tap_that_ends_well_replaces_the_existing_output(tmp_path):
    out = _existing(tmp_path, "existing.mcap")
    os.chmod(out, 0o640)
    p = hil("tap", "--port", "loop://", "-o", out, "--seconds", "0.2")
    assert p.returncode == 0, p.stderr
    assert out.read_bytes().startswith(b"\x89MCAP0\r\n")
    assert out.stat().st_mode & 0o777 == 0o640
    assert sorted(os.listdir(tmp_path)) == ["existing.mcap"]


@pytest.mark.parametrize("fmt,name", [("can", "existing.asc"), ("pcap", "existing.pcap")])
def test_a_failed_export_leaves_the_existing_output(tmp_path, fmt, name):
    out = _existing(tmp_path, name)
    refused(hil("export", fmt, tmp_path / "garbage", "-o", out), "garbage")
    assert out.read_text() == "the user's file\n"
    assert sorted(os.listdir(tmp_path)) == [name]


def test_an_export_that_works_replaces_the_existing_output(run, tmp_path):
    out = _existing(tmp_path, "existing.pcap")
    p = hil("export", "pcap", run, "-o", out)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:4] in (b"\xd4\xc3\xb2\xa1", b"\xa1\xb2\xc3\xd4", b"\x4d\x3c\xb2\xa1")
    assert sorted(os.listdir(tmp_path)) == ["existing.pcap"]


def test_a_failed_run_does_not_touch_the_demo_folder(tmp_path):
    demo = tmp_path / "out" / "demo"
    demo.mkdir(parents=True)
    keep = _existing(demo, "run.mcap")
    # /dev/null opens as a serial port with one (silent) controller; the scenario needs two.
    p = hil("run", "photo2_step", "--target", "/dev/null", "--no-progress", cwd=tmp_path)
    refused(p, "needs 2 controller")
    assert keep.read_text() == "the user's file\n"
    assert sorted(os.listdir(demo)) == ["run.mcap"]
    assert (tmp_path / "out" / "run" / "photo2_step").is_dir()


# ---------------------------------------------------------------------------- 6. numbers


@pytest.mark.parametrize(
    "args,words",
    [
        (["sim", "dspid", "--seconds", "-1"], ["--seconds", "-1"]),
        (["capture", "--port", "loop://", "-o", "{tmp}/x.mcap", "--baud", "0"], ["--baud", "0"]),
        (["capture", "--port", "loop://", "-o", "{tmp}/x.mcap", "--duration", "0"],
         ["--duration", "0"]),
        (["capture", "--port", "loop://", "-o", "{tmp}/x.mcap", "--duration", "-1"],
         ["--duration", "-1"]),
        (["capture", "--port", "socket://host:99999", "-o", "{tmp}/x.mcap"],
         ["--port socket://host:99999", "1..65535"]),
        (["tap", "--port", "loop://", "-o", "{tmp}/x.mcap", "--seconds", "0"], ["--seconds", "0"]),
        (["tap", "--port", "loop://", "-o", "{tmp}/x.mcap", "--baud", "0"], ["--baud", "0"]),
        (["tap", "--port", "socket://host:99999", "-o", "{tmp}/x.mcap"],
         ["--port socket://host:99999", "1..65535"]),
        (["farm", "lock", "--lease", "-3", "bench-1"], ["--lease", "-3", "> 0"]),
        (["farm", "lock", "--lease", "0", "bench-1"], ["--lease", "0", "> 0"]),
        (["farm", "lock", "--wait", "-1", "bench-1"], ["--wait", "-1", ">= 0"]),
        (["farm", "lock", "--lease", "nan", "bench-1"], ["--lease", "nan", "finite"]),
        (["farm", "watch", "--seconds", "-1", "bench-1"], ["--seconds", "-1", ">= 0"]),
        (["bringup", "run", "--page", "70000", "--serial", "SN0001", "--out", "{tmp}/b"],
         ["--page", "70000", "1..65535"]),
        (["bringup", "run", "--serial-pattern", "[", "--serial", "SN0001", "--out", "{tmp}/b"],
         ["--serial-pattern", "not a regular expression"]),
        (["bringup", "run", "--batch=", "--serial", "SN0001", "--out", "{tmp}/b"],
         ["--batch", "empty value"]),
        (["sim", "dspid", "--plant", "nosuch", "--seconds", "0.1"],
         ["no plant 'nosuch'", "known plants"]),
        (["arrival", "--firmware", "nosuch", "--trials", "1"],
         ["--firmware nosuch", "built: "]),
    ],
)
def test_numbers_out_of_range_are_refused(tmp_path, args, words):
    refused(hil(*[a.format(tmp=tmp_path) for a in args]), *words)
    assert not (tmp_path / "x.mcap").exists() and not (tmp_path / "b").exists()


def test_decode_of_a_bus_that_is_not_there_warns_and_exits_0(run):
    p = hil("decode", run, "--bus", "nope")
    assert p.returncode == 0, p.stderr
    assert "warning" in p.stderr and "'nope'" in p.stderr and "mc" in p.stderr


def test_decode_with_a_filter_that_matches_nothing_warns(run):
    p = hil("decode", run, "--since", "50")
    assert p.returncode == 0, p.stderr
    assert "warning" in p.stderr and "--since 50" in p.stderr


def test_decode_since_after_until_is_a_contradiction(run):
    refused(hil("decode", run, "--since", "5", "--until", "1"), "--since 5", "--until 1")


@pytest.mark.parametrize("fmt", ["can", "pcap"])
def test_export_of_a_missing_recording_names_it(tmp_path, fmt):
    p = hil("export", fmt, tmp_path / "missing.mcap", "-o", tmp_path / "x.out")
    refused(p, "missing.mcap", "no such file")
    assert not (tmp_path / "x.out").exists()


def test_a_fuzz_target_port_that_does_not_open_is_no_finding(tmp_path):
    url = f"socket://127.0.0.1:{_closed_tcp_port()}"
    p = hil("fuzz", "--target", url, "--cases", "5", "--out", tmp_path / "fz", timeout=120)
    assert p.returncode == 3, (p.returncode, p.stderr)
    assert "could not be opened" in p.stderr and "Traceback" not in p.stderr
    assert not list((tmp_path / "fz").rglob("*.bin")), "no reproducer for an unopened port"
