"""`hil capture --can`: CAN buses recorded through python-can's Notifier (virtual interface
only), the mapping's filters, a bus that does not open or fails, combined with a serial port."""

from __future__ import annotations

import itertools
import json
import os
import signal
import struct
import threading
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import can
import pytest
from mcap.reader import make_reader

from hil.can import mapping
from hil.can.capture import CanCapture, CanSpec, CanSpecError, identifier_filters
from hil.can.transport import CanByteTransport
from hil.capture.cli import main
from hil.capture.serial_capture import record
from protocol.packet import Packet

_channels = itertools.count()
WAIT_S = 20.0  # how long a helper thread waits for the capture to begin (a loaded machine)


@pytest.fixture()
def channel() -> str:
    """A virtual-bus channel of this test alone (virtual buses are per process)."""
    return f"dsnavcon_capture_{os.getpid()}_{next(_channels)}"


def _messages(path: Path) -> list[tuple[str, dict[str, Any], Any]]:
    with open(path, "rb") as f:
        return [(c.topic, json.loads(m.data), m) for _s, c, m in make_reader(f).iter_messages()]


def _run_metadata(path: Path) -> dict[str, str]:
    with open(path, "rb") as f:
        for rec in make_reader(f).iter_metadata():
            if rec.name == "dsnavcon.run":
                return dict(rec.metadata)
    raise AssertionError("no dsnavcon.run metadata")


def _wait_for(path: Path) -> None:
    """Until the capture has made its file: its buses are open by then."""
    deadline = time.monotonic() + WAIT_S
    while not path.exists():
        if time.monotonic() > deadline:
            raise AssertionError(f"the capture did not start writing {path}")
        time.sleep(0.005)


# ---------------------------------------------------------------------------- filters


def _passes(filters: list[dict[str, Any]], can_id: int, extended: bool = False) -> bool:
    """python-can's filter rule: id & mask == can_id & mask, and `extended` matching."""
    return any(
        (can_id & f["can_mask"]) == (f["can_id"] & f["can_mask"])
        and f.get("extended", extended) == extended
        for f in filters
    )


@pytest.mark.parametrize("base", [0x600, 0x601, 0x5F3, 0x000, 0x7E0])
def test_the_filters_pass_exactly_the_mappings_32_identifiers(base: int) -> None:
    filters = identifier_filters(base)
    passed = [i for i in range(0x800) if _passes(filters, i)]
    assert passed == list(range(base, base + 32))
    assert not any(_passes(filters, i, extended=True) for i in range(base, base + 32))


def test_the_default_base_needs_one_filter() -> None:
    assert identifier_filters() == [{"can_id": 0x600, "can_mask": 0x7E0, "extended": False}]


def test_a_base_whose_identifiers_do_not_fit_eleven_bits_is_refused() -> None:
    with pytest.raises(ValueError, match="must fit 11 bits"):
        identifier_filters(0x7F0)


# ---------------------------------------------------------------------------- the command


def _traffic(channel: str, path: Path, done: threading.Event, sent: dict[int, list[bytes]],
             *, stop_with_sigint: bool) -> None:
    """Once the capture is writing: requests and replies of node '1' through CanByteTransport
    on two buses of their own, and frames of other identifiers between them; then Ctrl-C."""
    master_bus = can.Bus(interface="virtual", channel=channel)
    node_bus = can.Bus(interface="virtual", channel=channel)
    started = False
    try:
        _wait_for(path)
        started = True  # from here on the capture's own handler takes SIGINT
        master = CanByteTransport(master_bus, "1", role="master")
        node = CanByteTransport(node_bus, "1", role="node")
        for k in range(12):
            req = Packet("1", "W", struct.pack(">h", 25 * k)).encode()
            rep = Packet("1", "A", struct.pack(">hhi", 10 * k, 100 + k, -7 * k)).encode()
            master.send(req)
            node.send(rep)
            sent[0x601].extend(mapping.segment(req))
            sent[0x611].extend(mapping.segment(rep))
            for foreign in (
                can.Message(arbitration_id=0x123, data=b"\x80\x01", is_extended_id=False),
                can.Message(arbitration_id=0x620, data=b"\xc0\x40", is_extended_id=False),
                can.Message(arbitration_id=0x601, data=b"\xc0\x40", is_extended_id=True),
            ):
                master_bus.send(foreign)
        version = Packet("1", "R", b"dsPID 1.0 (can)").encode()  # three frames
        node.send(version)
        sent[0x611].extend(mapping.segment(version))
    finally:
        master_bus.shutdown()
        node_bus.shutdown()
        done.set()
        if stop_with_sigint and started:
            os.kill(os.getpid(), signal.SIGINT)  # the capture's handler: a clean stop


def test_hil_capture_can_records_every_frame_and_the_packets_it_carries(
        channel: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "can.mcap"
    done = threading.Event()
    sent: dict[int, list[bytes]] = defaultdict(list)
    sender = threading.Thread(target=_traffic, args=(channel, path, done, sent),
                              kwargs={"stop_with_sigint": True})
    sender.start()
    try:
        status = main(["capture", "--can", f"virtual:{channel}", "-o", str(path), "--quiet",
                       "--duration", "60", "--meta", "firmware_version=dsPID 1.0"])
    finally:
        sender.join()
    assert status == 0 and done.is_set()
    err = capsys.readouterr().err
    frames_sent = sum(len(v) for v in sent.values())
    assert f"capture: {frames_sent} CAN frames" in err, err
    msgs = _messages(path)
    got: dict[int, list[bytes]] = defaultdict(list)
    for topic, o, _m in msgs:
        if topic.startswith("/can/"):
            assert topic == f"/can/{channel}" and not o["is_extended_id"]
            got[o["arbitration_id"]].append(bytes.fromhex(o["data"]))
    assert got == sent  # every frame of the mapping, in order per identifier; nothing foreign
    sets = [o for topic, o, _m in msgs if topic == f"/bus/{channel}/request/set_speed"]
    assert [o["speed"] for o in sets] == [25 * k for k in range(12)]
    polls = [o for topic, o, _m in msgs if topic == f"/bus/{channel}/reply/read_all"]
    assert [(o["speed"], o["current"], o["counts"]) for o in polls] == [
        (10 * k, 100 + k, -7 * k) for k in range(12)]
    (ver,) = [o for topic, o, _m in msgs if topic == f"/bus/{channel}/reply/read_version"]
    assert ver["version"] == "dsPID 1.0 (can)"
    assert not [o for topic, o, _m in msgs if topic == "/log"]  # no message lost
    times = [m.log_time for _t, _o, m in msgs]
    assert times == sorted(times) and abs(times[0] / 1e9 - time.time()) < 600  # wall clock
    meta = _run_metadata(path)
    assert (meta["clock"], meta["target"], meta["can"]) == ("wall", "can", f"virtual:{channel}")
    assert meta["firmware_version"] == "dsPID 1.0"


def test_a_can_bus_and_a_serial_port_go_into_one_file_until_the_duration(
        channel: str, tmp_path: Path) -> None:
    path = tmp_path / "both.mcap"
    t0 = time.monotonic()
    status = main(["capture", "--port", "loop://", "--bus", "uart1", "--can",
                   f"virtual:{channel}", "-o", str(path), "--quiet", "--duration", "0.3"])
    assert status == 0 and time.monotonic() - t0 < WAIT_S
    meta = _run_metadata(path)
    assert meta["target"] == "serial+can" and meta["ports"] == "loop://"
    assert meta["can"] == f"virtual:{channel}"


def _fail(argv: list[str], capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("hil: capture: ") and "Traceback" not in err
    return err


@pytest.mark.parametrize("spec, says", [
    ("vcan0", "write INTERFACE:CHANNEL"),
    ("virtual:", "write INTERFACE:CHANNEL"),
    (":vcan0", "write INTERFACE:CHANNEL"),
    ("nosuchcan:vcan0", "python-can has no interface 'nosuchcan'; it knows"),
])
def test_a_bad_can_spec_exits_2_and_writes_nothing(
        spec: str, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "x.mcap"
    err = _fail(["capture", "--can", spec, "-o", str(out), "--quiet"], capsys)
    assert says in err and "virtual" in err
    assert not out.exists()


def test_a_bus_that_does_not_open_exits_2_and_leaves_the_output_as_it_was(
        channel: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch:
        pytest.MonkeyPatch) -> None:
    out = tmp_path / "old.mcap"
    out.write_bytes(b"an earlier capture")
    opened: list[can.BusABC] = []
    real_bus = can.Bus

    def bus(**kw: Any) -> can.BusABC:
        if kw["channel"] == "absent0":
            raise can.CanInitializationError("No such device")
        b = real_bus(**kw)
        opened.append(b)
        return b

    monkeypatch.setattr(can, "Bus", bus)
    err = _fail(["capture", "--can", f"virtual:{channel}", "--can", "virtual:absent0",
                 "-o", str(out), "--quiet"], capsys)
    assert "--can virtual:absent0: the bus does not open" in err and "No such device" in err
    assert out.read_bytes() == b"an earlier capture"
    assert len(opened) == 1 and opened[0]._is_shutdown  # the first bus is shut down again
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.mcap"]


def test_two_buses_on_one_channel_name_are_refused(
        channel: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _fail(["capture", "--can", f"virtual:{channel}", "--can", f"virtual:{channel}",
                 "-o", str(tmp_path / "x.mcap")], capsys)
    assert "its own channel" in err


def test_port_options_without_a_port_are_refused(
        channel: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _fail(["capture", "--can", f"virtual:{channel}", "--bus", "mc",
                 "-o", str(tmp_path / "x.mcap")], capsys)
    assert "--bus is per --port" in err


# ---------------------------------------------------------------------------- the source


def test_a_bus_that_fails_while_recorded_ends_the_capture_with_the_file_complete(
        channel: str, tmp_path: Path) -> None:
    cap = CanCapture([CanSpec("virtual", channel)])
    bus = cap.buses[0]
    sender = can.Bus(interface="virtual", channel=channel)
    frames = mapping.segment(Packet("1", "V", b"\x01\x2c").encode())
    real_recv = bus.recv
    taken: list[can.Message] = []

    def recv(timeout: float | None = None) -> can.Message | None:
        if len(taken) == len(frames):
            raise can.CanOperationError("bus-off")
        msg = real_recv(timeout)
        if msg is not None:
            taken.append(msg)
        return msg

    bus.recv = recv  # type: ignore[method-assign]
    for f in frames:
        sender.send(can.Message(arbitration_id=0x611, data=f, is_extended_id=False))
    path = tmp_path / "failed.mcap"
    try:
        done = record(cap, str(path), {"target": "can"}, stop=threading.Event(),
                      duration_s=WAIT_S)
    finally:
        sender.shutdown()
    assert done.seconds < WAIT_S  # it ended because the bus failed, not on the duration
    ((where, err),) = cap.errors
    assert where == f"virtual:{channel}" and "bus-off" in str(err)
    speeds = [o["speed"] for t, o, _m in _messages(path) if t == f"/bus/{channel}/reply/read_speed"]
    assert speeds == [300]


def test_can_spec_parse_keeps_a_channel_with_colons() -> None:
    assert CanSpec.parse("slcan:/dev/ttyACM0:115200") == CanSpec("slcan", "/dev/ttyACM0:115200")
    with pytest.raises(CanSpecError):
        CanSpec.parse("virtual")
