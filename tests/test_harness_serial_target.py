"""The real-board target through pyserial URLs: loop://, socket:// with a board model, reset."""

from __future__ import annotations

import socket
import threading

import pytest

from hil.targets import make_target, target_names
from hil.targets.base import (
    NS_PER_MS,
    PINS,
    SERIAL,
    CapabilityMissing,
    StepInputs,
    StepOutputs,
    WireBytes,
)
from hil.targets.rig import Rig
from hil.targets.serial_board import SerialBoardTarget
from protocol.decoder import Decoder, PacketEvent
from protocol.nodes import mc as cmds


class BoardOnSocket:
    """A motor-controller model behind a TCP socket on 127.0.0.1, as ser2net would serve one."""

    def __init__(self) -> None:
        self.srv = socket.create_server(("127.0.0.1", 0))
        self.port = self.srv.getsockname()[1]
        self.id = "9"
        self.counts_sent = 0
        self.connections = 0
        self.conn: socket.socket | None = None
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.srv.accept()
            except OSError:
                return
            self.connections += 1
            self.conn = conn
            dec = Decoder()
            while True:
                try:
                    data = conn.recv(256)
                except OSError:
                    break
                if not data:
                    break
                for ev in dec.feed(data):
                    if isinstance(ev, PacketEvent) and chr(ev.id) in (self.id, "0"):
                        self._answer(conn, chr(ev.cmd), ev.data)

    def _answer(self, conn: socket.socket, cmd: str, data: bytes) -> None:
        if cmd == "I":
            self.id = chr(data[0])
        elif cmd == "A":
            self.counts_sent += 25
            conn.sendall(cmds.ReadAllReply(speed=120, current=300, counts=25).encode(self.id))
        elif cmd == "R":
            conn.sendall(cmds.ReadVersionReply(version="model 1.0").encode(self.id))

    def reset(self) -> None:
        """The board resets: the connection drops (a USB adapter re-enumerating)."""
        self.id = "9"
        if self.conn is not None:
            self.conn.shutdown(socket.SHUT_RDWR)
            self.conn.close()

    def close(self) -> None:
        self.srv.close()
        if self.conn is not None:
            self.conn.close()


@pytest.fixture
def board():
    b = BoardOnSocket()
    yield b
    b.close()


def test_target_names_include_sim_pty_sim_and_serial():
    assert {"sim", "pty-sim", "serial"} <= set(target_names())


@pytest.mark.parametrize(
    "spec", ["socket://127.0.0.1:9", "loop://", "/dev/ttyUSB0", "serial:loop://", "COM3"]
)
def test_urls_and_device_paths_select_the_serial_target(spec):
    t = make_target(spec)
    assert isinstance(t, SerialBoardTarget)
    assert t.capabilities == {SERIAL}


def test_unknown_target_name_lists_the_choices():
    with pytest.raises(ValueError, match="pty-sim.*pyserial URL"):
        make_target("nonsense")


def test_loop_url_returns_the_written_bytes_in_the_window():
    with make_target("loop://") as t:
        inputs, outputs = StepInputs(), StepOutputs()
        inputs.wire.append(WireBytes(0, b"@1e\x01\xd7"))
        t.step(t.now_ns + 20 * NS_PER_MS, inputs, outputs)
        assert b"".join(d for _t, _mc, d in outputs.tx) == b"@1e\x01\xd7"


def test_a_serial_board_lacks_pins_and_says_so():
    t = make_target("loop://")
    with pytest.raises(CapabilityMissing, match="lacks 'pins'"):
        t.require(PINS)


def test_board_on_a_socket_gets_its_id_and_answers_the_poll(board):
    rig = Rig(make_target(f"socket://127.0.0.1:{board.port}"), plant=None).start(assign_ids="1")
    mc = rig.mcs[0]
    assert mc.version() == "model 1.0"  # a round trip: the board has digested the I
    assert board.id == "1"
    rig.run_ms(60)
    assert len(mc.polls) >= 3
    assert mc.polls[-1].speed == 120
    rig.close()


def test_odometry_is_the_sum_of_every_counts_read(board):
    rig = Rig(make_target(f"socket://127.0.0.1:{board.port}"), plant=None).start(assign_ids="1")
    rig.run_ms(80)
    rig.bus.polling = False
    rig.run_ms(20)  # let a poll in flight finish
    assert rig.mcs[0].line.counts_total == board.counts_sent > 0
    rig.close()


def test_target_reconnects_after_a_board_reset(board):
    target = make_target(f"socket://127.0.0.1:{board.port}")
    rig = Rig(target, plant=None).start(assign_ids="1")
    board.reset()
    # The reader notices the drop, reconnects; the supervisor re-assigns the ID.
    rig.run_until(lambda: target.reconnects >= 1, timeout_ms=3000, what="reconnect")
    rig.run_until(lambda: board.connections == 2, timeout_ms=3000, what="board back")
    rig.bus.lines[0].id = ord("9")
    rig.assign_ids("1")
    assert rig.mcs[0].version() == "model 1.0"
    assert board.connections == 2
    assert any("reconnected" in text for _t, _i, text in rig.notes)
    rig.close()


def test_a_port_that_never_opens_fails_with_the_reason():
    from hil.targets.base import TargetError

    srv = socket.create_server(("127.0.0.1", 0))
    port = srv.getsockname()[1]
    srv.close()
    t = SerialBoardTarget(f"socket://127.0.0.1:{port}", reconnect_s=0.2, retry_s=0.05)
    with pytest.raises(TargetError, match="cannot open the port"):
        t.open()


def test_a_device_another_target_holds_is_refused_at_once_naming_the_holder():
    """Two targets on one device would split the board's replies: the second is refused at
    once (no retrying until the reconnect deadline), with the process that holds the port."""
    import os
    import time

    from hil.targets.base import TargetError

    master, slave = os.openpty()
    try:
        device = os.ttyname(slave)
        with SerialBoardTarget(device, reconnect_s=30):
            second = SerialBoardTarget(device, reconnect_s=30)
            t0 = time.monotonic()
            with pytest.raises(TargetError, match=f"{device} is in use by pid {os.getpid()}"):
                second.open()
            assert time.monotonic() - t0 < 10
        # once the first one closed it, the port opens again
        with SerialBoardTarget(device, reconnect_s=1):
            pass
    finally:
        os.close(master)
        os.close(slave)
