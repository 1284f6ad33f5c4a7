"""`hil tap`: a client on the tap's pty talks to a port through it, byte for byte, while the tap
records both directions; signals, a port that goes away, bad ports and --link.

The "real port" is a scripted board on a socket:// port of 127.0.0.1, or the simulated dsPID in
real time on a pty (`hil sim dspid --realtime --pty`). Every wait is bounded; nothing is timed.
"""

from __future__ import annotations

import base64
import json
import os
import select
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import serial
from mcap.reader import make_reader
from mcap_support import file_order_problems

from hil.capture import reading, run_data
from hil.capture.pcap_export import export
from hil.engine.process import engine_program, node_object
from protocol import BAUD
from protocol.catalog import default as catalog
from protocol.decoder import Decoder, PacketEvent
from protocol.packet import Packet

ROOT = Path(__file__).resolve().parent.parent
WAIT_S = 30.0  # a bound for a loaded machine: the tests wait for events, they never time them
READS = "AVCPRe"  # the mc commands that have a reply

needs_sim = pytest.mark.skipif(
    not (node_object("dspid").exists() and engine_program().exists()),
    reason="dspid or the engine is not built (make -C firmware)",
)


# ---------------------------------------------------------------------------- the tap process


class TapProc:
    """`python -m hil.cli tap ARGS`: stdout piped (the announcement), stderr in a file."""

    def __init__(self, tmp_path: Path, *args) -> None:
        self.err_path = tmp_path / f"tap-{time.monotonic_ns()}.err"
        with open(self.err_path, "wb") as err:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "hil.cli", "tap", *map(str, args)],
                cwd=ROOT, stdout=subprocess.PIPE, stderr=err, text=True,
            )

    def announced(self) -> dict:
        """The first stdout line, as JSON (fails with the tap's stderr if none comes)."""
        box: list[str] = []
        reader = threading.Thread(target=lambda: box.append(self.proc.stdout.readline()),
                                  daemon=True)
        reader.start()
        reader.join(WAIT_S)
        if not box or not box[0]:
            pytest.fail(f"hil tap announced no pty; stderr: {self.stderr()}")
        return json.loads(box[0])

    def stderr(self) -> str:
        return self.err_path.read_text()

    def wait_for_stderr(self, text: str) -> None:
        deadline = time.monotonic() + WAIT_S
        while text not in self.stderr():
            if time.monotonic() > deadline or self.proc.poll() is not None:
                pytest.fail(f"hil tap never said {text!r}; stderr: {self.stderr()}")
            time.sleep(0.02)

    def end(self, sig: int = signal.SIGTERM) -> int:
        self.proc.send_signal(sig)
        return self.wait()

    def wait(self) -> int:
        try:
            return self.proc.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            pytest.fail(f"hil tap did not end; stderr: {self.stderr()}")

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()


@pytest.fixture()
def tap_proc(tmp_path):
    started: list[TapProc] = []

    def start(*args) -> TapProc:
        t = TapProc(tmp_path, *args)
        started.append(t)
        return t

    yield start
    for t in started:
        t.kill()


# ---------------------------------------------------------------------------- the scripted board


def reply_data(k: int) -> bytes:
    """The k-th `A` reply's 8 data bytes: over 32 replies, every byte value once."""
    return bytes((8 * k + j) % 256 for j in range(8))


class Board(threading.Thread):
    """A motor controller on a socket:// port of 127.0.0.1: answers every read request (one
    `A` reply with reply_data(k) per request, whatever the command), stays silent on writes,
    and keeps every byte it received and sent."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.srv = socket.create_server(("127.0.0.1", 0))
        self.port = self.srv.getsockname()[1]
        self.received = bytearray()
        self.sent = bytearray()
        self.conn: socket.socket | None = None
        self.connected = threading.Event()
        self._lock = threading.Lock()

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}"

    def run(self) -> None:
        self.srv.settimeout(WAIT_S)
        try:
            self.conn, _ = self.srv.accept()
        except OSError:
            return
        self.connected.set()
        decoder, k = Decoder(), 0
        while True:
            try:
                data = self.conn.recv(4096)
            except OSError:
                return
            if not data:
                return
            self.received += data
            for ev in decoder.feed(data):
                if isinstance(ev, PacketEvent) and chr(ev.cmd) in READS:
                    self.send(Packet(ev.id, "A", reply_data(k)).encode())
                    k += 1

    def send(self, data: bytes) -> None:
        with self._lock:
            self.conn.sendall(data)
            self.sent += data

    def hang_up(self) -> None:
        """The port goes away (a board switched off, a USB adapter pulled)."""
        with self._lock:
            self.conn.shutdown(socket.SHUT_RDWR)
            self.conn.close()

    def close(self) -> None:
        self.srv.close()
        if self.conn is not None:
            self.conn.close()


@pytest.fixture()
def board():
    b = Board()
    b.start()
    yield b
    b.close()


# ---------------------------------------------------------------------------- clients


class PyserialClient:
    """The usual client: pyserial on the pty (it sets raw mode itself)."""

    def __init__(self, path: str) -> None:
        self.port = serial.Serial(path, BAUD, timeout=0.05)

    def write(self, data: bytes) -> None:
        self.port.write(data)

    def read(self, n: int) -> bytes:
        got = bytearray()
        deadline = time.monotonic() + WAIT_S
        while len(got) < n and time.monotonic() < deadline:
            got += self.port.read(n - len(got))
        return bytes(got)

    def close(self) -> None:
        self.port.close()


class BareClient:
    """A client that sets no termios at all (as cat or a shell redirect): whatever translation
    the pty does is the tap's raw mode's doing."""

    def __init__(self, path: str) -> None:
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[os.write(self.fd, view):]

    def read(self, n: int) -> bytes:
        got = bytearray()
        deadline = time.monotonic() + WAIT_S
        while len(got) < n and time.monotonic() < deadline:
            if select.select([self.fd], [], [], 0.05)[0]:
                got += os.read(self.fd, n - len(got))
        return bytes(got)

    def close(self) -> None:
        os.close(self.fd)


# Bytes a cooked tty would eat or change: CR, NL, ^C (a signal), ^D, XON/XOFF, ^Z, DEL, 0xff.
TRICKY = b"\r\n\x03\x04\x11\x13\x1a\x7f\xff\x00"


def conversation(client, rounds: int, first: int = 0) -> tuple[bytes, bytes]:
    """`rounds` rounds of two `W` (4 data bytes: every byte value over 64 rounds), an `A` and
    its reply, with TRICKY stray bytes now and then; (bytes sent, bytes received)."""
    sent, received = bytearray(), bytearray()
    for i in range(first, first + rounds):
        out = b"".join(
            Packet("1", "W", bytes([(4 * i + 2 * w) % 256, (4 * i + 2 * w + 1) % 256])).encode()
            for w in range(2)
        )
        if i % 8 == 7:
            out += TRICKY
        out += Packet("1", "A").encode()
        client.write(out)
        sent += out
        reply = client.read(len(Packet("1", "A", reply_data(i)).encode()))
        assert reply == Packet("1", "A", reply_data(i)).encode(), f"round {i}: {reply!r}"
        received += reply
    return bytes(sent), bytes(received)


# ---------------------------------------------------------------------------- the recording


def raw_streams(path: Path) -> dict[str, bytes]:
    """{direction: bytes} of the raw channels, checked gap-free by their offsets."""
    parts: dict[str, list] = {}
    with open(path, "rb") as f:
        for _s, ch, m in make_reader(f, validate_crcs=True).iter_messages(log_time_order=False):
            if ch.metadata.get("kind") == "raw":
                o = json.loads(m.data)
                parts.setdefault(ch.metadata["direction"], []).append(
                    (o["offset"], base64.b64decode(o["data"])))
    out = {}
    for direction, chunks in parts.items():
        buf = bytearray()
        for off, data in sorted(chunks):
            assert off == len(buf), f"{direction}: gap or overlap at offset {off}"
            buf += data
        out[direction] = bytes(buf)
    return out


def packets(path: Path) -> list[tuple[int, str, str, dict]]:
    """(publish time, direction, cmd, message) of every decoded packet, in file order."""
    out = []
    with open(path, "rb") as f:
        for _s, ch, m in make_reader(f).iter_messages(log_time_order=False):
            if ch.metadata.get("kind") == "packet":
                o = json.loads(m.data)
                out.append((m.publish_time, ch.metadata["direction"], o["cmd"], o))
    return out


def hil(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hil.cli", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


# ---------------------------------------------------------------------------- tests


@pytest.mark.parametrize("client_kind", [PyserialClient, BareClient])
def test_a_client_through_the_tap_gets_every_byte_and_the_file_has_both_directions(
    tmp_path, tap_proc, board, client_kind
):
    out = tmp_path / "tap.mcap"
    tap = tap_proc("--port", board.url, "-o", out)
    pty = tap.announced()["pty"]
    assert pty.startswith("/dev/pts/") and os.path.exists(pty)
    client = client_kind(pty)
    try:
        sent, received = conversation(client, rounds=64)
    finally:
        client.close()
    assert tap.end(signal.SIGTERM) == 0, tap.stderr()
    # The board got exactly what the client sent, the client exactly what the board sent.
    assert bytes(board.received) == sent
    assert received == bytes(board.sent)
    assert set(range(256)) <= set(sent) and set(range(256)) <= set(received)
    # The file is finalised and holds both directions, byte for byte ...
    assert raw_streams(out) == {"request": sent, "reply": received}
    assert file_order_problems(out, raised=False) == []
    with open(out, "rb") as f:
        r = make_reader(f)
        topics = {c.topic for c in r.get_summary().channels.values()}
        meta = {m.name: m.metadata for m in r.iter_metadata()}["dsnavcon.run"]
    assert {"/bus/mc/request/set_speed", "/bus/mc/request/read_all",
            "/bus/mc/reply/read_all"} <= topics
    assert meta["clock"] == "wall" and meta["ports"] == board.url and meta["tap_pty"] == pty
    # ... decoded, in the conversation's order: each reply after its request and before the
    # next round's first request (the times are the tap's reads: causal, whatever the load).
    pk = packets(out)
    requests = [p for p in pk if p[1] == "request"]
    replies = [p for p in pk if p[1] == "reply"]
    assert [p[2] for p in requests] == ["W", "W", "A"] * 64
    assert len(replies) == 64
    for i, rep in enumerate(replies):
        assert rep[2] == "A" and rep[3]["data"] == reply_data(i).hex()
        assert rep[0] > requests[3 * i + 2][0], f"reply {i} stamped before its request"
        if i + 1 < 64:
            assert rep[0] < requests[3 * i + 3][0], f"reply {i} stamped after the next request"
    speed = struct.unpack(">h", bytes([4, 5]))[0]
    assert requests[3][3]["speed"] == speed  # round 1's first W: data 04 05


def test_hil_decode_stats_view_and_pcap_read_the_tap_recording(tmp_path, tap_proc, board):
    out = tmp_path / "tap.mcap"
    tap = tap_proc("--port", board.url, "-o", out, "--meta", "firmware_version=test")
    client = PyserialClient(tap.announced()["pty"])
    try:
        conversation(client, rounds=8)
    finally:
        client.close()
    assert tap.end() == 0, tap.stderr()
    dec = hil("decode", out, "--json")
    assert dec.returncode == 0, dec.stderr
    events = [json.loads(line) for line in dec.stdout.splitlines()]
    got = [(e["direction"], e["cmd"]) for e in events if e["event"] == "packet"]
    assert got == [("request", "W"), ("request", "W"), ("request", "A"), ("reply", "A")] * 8
    st = hil("stats", out, "--json")
    assert st.returncode == 0, st.stderr
    per = {s["direction"]: s for s in json.loads(st.stdout)}
    assert per["request"]["packets"] == {"W": 16, "A": 8}
    assert per["reply"]["packets"] == {"A": 8}
    assert export(out, tmp_path / "tap.pcap") == 32
    rd = run_data.load(out)
    assert rd.clock == "wall"
    assert len(rd.nodes["mc1"]["setpoint"].t) == 16 and len(rd.nodes["mc1"]["measured"].t) == 8
    assert reading.metadata(out)["dsnavcon.run"]["firmware_version"] == "test"


def test_sigint_ends_the_tap_with_a_valid_file_and_link_replaced_then_removed(
    tmp_path, tap_proc, board
):
    out, link = tmp_path / "i.mcap", tmp_path / "dsnavcon-tap"
    os.symlink("/dev/pts/nowhere", link)  # an old tap's link: replaced
    tap = tap_proc("--port", board.url, "-o", out, "--link", link)
    info = tap.announced()
    assert info["link"] == str(link) and os.readlink(link) == info["pty"]
    client = PyserialClient(str(link))  # the client knows the stable name only
    try:
        sent, received = conversation(client, rounds=4)
    finally:
        client.close()
    assert tap.end(signal.SIGINT) == 0, tap.stderr()
    assert not os.path.lexists(link)
    assert raw_streams(out) == {"request": sent, "reply": received}


def test_the_client_may_close_and_reopen_the_pty(tmp_path, tap_proc, board):
    out = tmp_path / "re.mcap"
    tap = tap_proc("--port", board.url, "-o", out)
    pty = tap.announced()["pty"]
    first = PyserialClient(pty)
    sent1, received1 = conversation(first, rounds=3)
    first.close()
    tap.wait_for_stderr("the client closed")
    assert tap.proc.poll() is None  # still running
    second = PyserialClient(pty)
    try:
        sent2, received2 = conversation(second, rounds=3, first=3)
    finally:
        second.close()
    assert tap.end() == 0, tap.stderr()
    assert raw_streams(out) == {"request": sent1 + sent2, "reply": received1 + received2}
    texts = [o["message"] for _topic, _meta, _t, o in
             reading.iter_messages(out, lambda c: c.topic == "/log")]
    assert sum("a client opened" in t for t in texts) == 2
    assert sum("the client closed" in t for t in texts) >= 1


def test_a_port_that_goes_away_ends_the_tap_with_exit_3_and_a_complete_file(
    tmp_path, tap_proc, board
):
    out, link = tmp_path / "gone.mcap", tmp_path / "tap-link"
    tap = tap_proc("--port", board.url, "-o", out, "--link", link)
    client = PyserialClient(tap.announced()["pty"])
    sent, received = conversation(client, rounds=4)
    client.close()
    tap.wait_for_stderr("the client closed")
    late = Packet("1", "A", b"late!!!!").encode()
    board.send(late)  # nobody has the pty open: recorded, not delivered
    board.hang_up()
    assert tap.wait() == 3
    err = tap.stderr()
    assert f"--port {board.url} went away" in err and str(out) in err
    assert f"{len(late)} bytes from the port came while no client had the pty open" in err
    assert "Traceback" not in err
    assert raw_streams(out) == {"request": sent, "reply": received + late}
    assert not os.path.lexists(link)


@needs_sim
def test_a_simulated_board_answers_through_the_tap_byte_for_byte_as_directly(
    tmp_path, tap_proc
):
    sim = subprocess.Popen([sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime",
                            "--pty"], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        sim_pty = json.loads(sim.stdout.readline())["pty"]
        script = [Packet("9", c) for c in "ReVCPAR"]  # reads that change nothing at rest
        direct = PyserialClient(sim_pty)
        try:
            boot_until_it_answers(direct)
            direct_replies = [ask(direct, p) for p in script]
        finally:
            direct.close()
        out = tmp_path / "sim.mcap"
        tap = tap_proc("--port", sim_pty, "-o", out)
        client = PyserialClient(tap.announced()["pty"])
        try:
            tapped_replies = [ask(client, p) for p in script]
            more = [Packet("9", "I", b"1"), Packet("1", "R"), Packet("1", "A")]
            client.write(more[0].encode())  # `I` has no reply
            more_replies = [ask(client, p) for p in more[1:]]
        finally:
            client.close()
        assert tap.end() == 0, tap.stderr()
    finally:
        sim.terminate()
        sim.wait(WAIT_S)
    assert tapped_replies == direct_replies
    assert [Decoder().feed(r)[0].cmd for r in direct_replies] == [ord(c) for c in "ReVCPAR"]
    assert more_replies[0].startswith(b"@1R")  # the new ID answers: the conversation went on
    sent = b"".join(p.encode() for p in script + more)
    assert raw_streams(out) == {"request": sent,
                                "reply": b"".join(tapped_replies + more_replies)}
    dec = hil("decode", out, "--json")
    assert dec.returncode == 0, dec.stderr
    rows = [json.loads(line) for line in dec.stdout.splitlines()]
    names = [(r["direction"], r["name"]) for r in rows if r["event"] == "packet"]
    expect = []
    for p in script:
        name = reading_name(p.cmd)
        expect += [("request", name), ("reply", name)]
    expect += [("request", "set_id"), ("request", "read_version"), ("reply", "read_version"),
               ("request", "read_all"), ("reply", "read_all")]
    assert names == expect
    version = [r for r in rows if r["direction"] == "reply" and r["name"] == "read_version"]
    assert version[0]["version"].startswith("dsPID")


def reading_name(cmd: int) -> str:
    """The catalogue's name of an mc command letter (as `hil decode` shows it)."""
    return catalog().nodes["mc"].by_cmd()[chr(cmd)].name


def boot_until_it_answers(client) -> None:
    """The board boots before it answers: ask `R` until a reply comes (not compared)."""
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        client.write(Packet("9", "R").encode())
        got = client.port.read(64)
        time.sleep(0.2)
        if got:
            client.port.reset_input_buffer()
            return
    pytest.fail("the simulated board never answered")


def ask(client, pkt: Packet) -> bytes:
    """Send one request; the bytes read up to its reply's end (one packet)."""
    client.write(pkt.encode())
    decoder, got = Decoder(), bytearray()
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        data = client.port.read(64)
        got += data
        if any(isinstance(e, PacketEvent) for e in decoder.feed(data)):
            return bytes(got)
    pytest.fail(f"no reply to {pkt!r}; got {bytes(got)!r}")


# ---------------------------------------------------------------------------- bad input


def _closed_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("port", ["/dev/does-not-exist", "socket://127.0.0.1:{closed}"])
def test_a_port_that_does_not_open_is_a_clear_error_with_exit_2(tmp_path, tap_proc, port):
    port = port.format(closed=_closed_tcp_port())
    out, link = tmp_path / "x.mcap", tmp_path / "link"
    tap = tap_proc("--port", port, "-o", out, "--link", link)
    assert tap.wait() == 2
    err = tap.stderr()
    assert err.startswith("hil: tap: --port ") and port in err and "Traceback" not in err
    assert tap.proc.stdout.read() == ""  # no pty announced
    assert sorted(os.listdir(tmp_path)) == [tap.err_path.name]  # no file, no link


def _listener() -> socket.socket:
    """A port that would accept a connection: an attempt to open it would show."""
    srv = socket.create_server(("127.0.0.1", 0))
    srv.setblocking(False)
    return srv


def _nobody_connected(srv: socket.socket) -> bool:
    try:
        srv.accept()[0].close()
    except BlockingIOError:
        return True
    return False


def test_an_output_in_a_missing_folder_is_refused_before_the_port_opens(tmp_path, tap_proc):
    with _listener() as srv:
        url = f"socket://127.0.0.1:{srv.getsockname()[1]}"
        out = tmp_path / "nodir" / "x.mcap"
        tap = tap_proc("--port", url, "-o", out)
        assert tap.wait() == 2
        err = tap.stderr()
        assert f"-o {out}" in err and "does not exist" in err and "mkdir -p" in err
        assert _nobody_connected(srv)


def test_link_refuses_to_replace_a_file_that_is_not_a_link(tmp_path, tap_proc):
    keep = tmp_path / "ttyTAP"
    keep.write_text("the user's file\n")
    with _listener() as srv:
        tap = tap_proc("--port", f"socket://127.0.0.1:{srv.getsockname()[1]}",
                       "-o", tmp_path / "x.mcap", "--link", keep)
        assert tap.wait() == 2
        assert f"--link {keep}: exists and is not a symbolic link" in tap.stderr()
        assert _nobody_connected(srv)
    assert keep.read_text() == "the user's file\n"
    assert not (tmp_path / "x.mcap").exists()


def test_seconds_stops_the_tap_by_itself(tmp_path, tap_proc):
    out = tmp_path / "s.mcap"
    tap = tap_proc("--port", "loop://", "-o", out, "--seconds", "0.5")
    tap.announced()
    assert tap.wait() == 0, tap.stderr()
    assert "tap: 0 bytes request" in tap.stderr()
    with open(out, "rb") as f:
        assert make_reader(f).get_summary() is not None


# ---------------------------------------------------------------------------- one user per port


def test_a_second_tap_on_a_port_in_use_is_refused_naming_the_first(tmp_path, tap_proc):
    """Two taps on one device would split the board's replies between them: the second one
    is refused (exit 2) and told which process has the port; the first goes on relaying."""
    master, slave = os.openpty()
    try:
        device = os.ttyname(slave)
        first = tap_proc("--port", device, "-o", tmp_path / "first.mcap")
        pty_path = first.announced()["pty"]
        second = tap_proc("--port", device, "-o", tmp_path / "second.mcap")
        assert second.wait() == 2
        err = second.stderr()
        assert f"{device} is in use by pid {first.proc.pid}" in err, err
        assert "hil.cli tap" in err and "Traceback" not in err
        assert not (tmp_path / "second.mcap").exists()
        # the first tap still relays: a byte from the board reaches its client
        with serial.Serial(pty_path, BAUD, timeout=WAIT_S) as client:
            os.write(master, b"\x42")
            assert client.read(1) == b"\x42"
        assert first.end() == 0
    finally:
        os.close(master)
        os.close(slave)


def test_a_capture_on_a_port_a_tap_holds_is_refused(tmp_path, tap_proc):
    master, slave = os.openpty()
    try:
        device = os.ttyname(slave)
        tap = tap_proc("--port", device, "-o", tmp_path / "tap.mcap")
        tap.announced()
        r = hil("capture", "--port", device, "-o", tmp_path / "cap.mcap", "--duration", "1")
        assert r.returncode == 2, r.stderr
        assert f"{device} is in use by pid {tap.proc.pid}" in r.stderr
        assert not (tmp_path / "cap.mcap").exists()
        assert tap.end() == 0
    finally:
        os.close(master)
        os.close(slave)


def test_a_port_given_twice_to_a_tap_is_refused(tmp_path):
    r = hil("tap", "--port", "loop://", "--port", "socket://127.0.0.1:9", "-o",
            tmp_path / "x.mcap")
    assert r.returncode == 2
    assert "--port: given twice (loop:// and socket://127.0.0.1:9)" in r.stderr
