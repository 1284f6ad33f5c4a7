"""The supervisor bus emulator against a behavioural model of two motor controllers.

The model (a test double, not the firmware) follows the board contract: start-up ID '9',
`I` honoured only under chip select, TX driven only while INT1 is high, replies at line rate.
It lets the bus logic be checked byte for byte without the simulator: ID assignment,
broadcast, the 10 ms poll, reply matching, timeouts and contention.
"""

from __future__ import annotations

import heapq

import pytest

from hil.emulators.supervisor_bus import (
    CHIP_SELECT_PIN,
    TX_ENABLE_PIN,
    RequestLog,
    SupervisorBus,
    Transaction,
    describe_packet,
)
from hil.targets.base import (
    PIN_EVENTS,
    PINS,
    SERIAL,
    VIRTUAL_TIME,
    PinLevel,
    StepInputs,
    StepOutputs,
    Target,
    TxChunk,
)
from hil.targets.observer import RigObserver
from hil.targets.rig import Rig
from hil.targets.rig_report import BACKGROUND_LINES, failure_report
from protocol import BYTE_NS as PROTOCOL_BYTE_NS
from protocol.decoder import Decoder, PacketEvent
from protocol.directions import REPLY
from protocol.nodes import mc as cmds

BYTE_NS = int(PROTOCOL_BYTE_NS)


class ModelMc:
    """Just enough of a dsPID to exercise the bus."""

    def __init__(self, index: int, reply_to_broadcast: bool = False):
        self.index = index
        self.id = "9"
        self.cs = 0
        self.int1 = 0
        self.enabled = False
        self.decoder = Decoder()
        self.outbox: list[bytes] = []
        self.speed = 0
        self.counts = 0
        self.reply_to_broadcast = reply_to_broadcast

    @property
    def driven(self) -> int:
        return int(self.enabled and self.int1)

    def packet(self, ev: PacketEvent) -> None:
        mine = chr(ev.id) == self.id
        if not (mine or chr(ev.id) == "0"):
            return
        cmd = chr(ev.cmd)
        if cmd == "I" and self.cs:
            self.id = chr(ev.data[0])
        elif cmd == "W":
            self.speed = int.from_bytes(ev.data, "big", signed=True)
        elif cmd == "A" and (mine or self.reply_to_broadcast):
            self.counts += 4
            self.outbox.append(
                cmds.ReadAllReply(speed=self.speed, current=1, counts=4).encode(self.id)
            )
        elif cmd == "e" and (mine or self.reply_to_broadcast):
            self.outbox.append(cmds.ReadStatusReply(status=0).encode(self.id))


class ModelTarget(Target):
    """Two model controllers on one wire, in virtual time."""

    kind = "model"
    capabilities = frozenset({SERIAL, PINS, PIN_EVENTS, VIRTUAL_TIME})

    def __init__(self, count: int = 2, **kw):
        super().__init__()
        self.mc_count = count
        self.mcs = [ModelMc(i, **kw) for i in range(count)]
        self.now = 0
        self.events: list[tuple[int, int, str, object]] = []  # heap: (t, seq, kind, payload)
        self._seq = 0

    def _open_target(self) -> None: ...

    def _close_target(self) -> None: ...

    def _now_ns(self) -> int:
        return self.now

    def _push(self, t: int, kind: str, payload: object) -> None:
        self._seq += 1
        heapq.heappush(self.events, (t, self._seq, kind, payload))

    def _step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
        for t, mc, pin, level in inputs.pins:
            self._push(t, "pin", (mc, pin, level))
        for t, data in inputs.wire:
            for k, b in enumerate(data):
                self._push(t + (k + 1) * BYTE_NS, "byte", b)
        while self.events and self.events[0][0] <= until_ns:
            t, _, kind, payload = heapq.heappop(self.events)
            if kind == "pin":
                mc, pin, level = payload
                m = self.mcs[mc]
                before = m.driven
                if pin == "chip_select":
                    m.cs = level
                    m.enabled = m.enabled or bool(level)
                elif pin == "tx_enable":
                    m.int1 = level
                if m.driven != before:
                    outputs.pins.append(PinLevel(t, mc, "tx", m.driven))
            else:
                for m in self.mcs:
                    for ev in m.decoder.feed(bytes((payload,))):
                        if isinstance(ev, PacketEvent):
                            m.packet(ev)
            for m in self.mcs:
                if m.driven and m.outbox:
                    data = m.outbox.pop(0)
                    outputs.tx.append(TxChunk(t, m.index, data))
        self.now = until_ns


def make_rig(**kw) -> Rig:
    return Rig(ModelTarget(**kw), plant=None)


def test_ids_are_assigned_one_controller_at_a_time_under_chip_select():
    rig = make_rig().start(assign_ids="12")
    assert [m.id for m in rig.target.mcs] == ["1", "2"]
    assert [mc.id for mc in rig.mcs] == ["1", "2"]
    assert rig.state == "assigned"


def test_i_without_chip_select_is_ignored():
    rig = make_rig().start(assign_ids="12")
    rig.mcs[0].assign_id("5")
    assert rig.target.mcs[0].id == "1"


def test_broadcast_reaches_both_controllers():
    rig = make_rig().start()
    rig.broadcast(cmds.SetSpeed(speed=250))
    assert [m.speed for m in rig.target.mcs] == [250, 250]


def test_addressed_setpoint_reaches_only_its_controller():
    rig = make_rig().start()
    rig.mcs[1].set_speed(-120)
    assert [m.speed for m in rig.target.mcs] == [0, -120]


def test_a_is_polled_every_10_ms_from_each_controller():
    rig = make_rig().start()
    start = rig.now_ms
    rig.run_ms(100)
    for mc in rig.mcs:
        times = [p.t_ns // 1_000_000 for p in mc.polls if p.t_ns // 1_000_000 > start]
        assert len(times) in (9, 10, 11)
        gaps = {b - a for a, b in zip(times, times[1:], strict=False)}
        assert gaps <= {9, 10, 11}
    assert rig.bus.polls_skipped == 0


def test_poll_counts_add_up_to_the_odometry():
    rig = make_rig().start()
    rig.run_ms(200)
    for mc, model in zip(rig.mcs, rig.target.mcs, strict=True):
        assert mc.line.counts_total == model.counts == 4 * len(mc.polls)


def test_a_reply_comes_back_decoded():
    rig = make_rig().start()
    assert rig.mcs[0].read_status() == 0
    rig.mcs[1].set_speed(77)
    assert rig.mcs[1].read_all().speed == 77


def test_tx_enable_is_raised_for_the_addressed_controller_only():
    rig = make_rig().start()
    rig.run_ms(50)
    enables = [(t, mc, lv) for t, mc, pin, lv in rig.pin_log if pin == "tx"]
    assert enables  # the TX pins were driven
    assert rig.bus.contentions == []


def test_a_request_to_a_silent_id_times_out_with_a_note():
    rig = make_rig().start()
    tr = rig.bus.submit(cmds.ReadStatus().packet("7"), mc=0, reply=True, timeout_ms=3)
    rig.run_until(lambda: tr.done, timeout_ms=50)
    assert tr.reply_packet is None
    assert "no reply within 3 ms" in tr.error
    assert "no reply" in rig.bus.traffic()


def test_two_tx_drivers_at_once_are_flagged_as_contention():
    rig = make_rig(reply_to_broadcast=True).start()
    rig.bus.polling = False
    rig.run_ms(10)
    for mc in rig.mcs:
        rig.bus.set_pin(rig.now_ns, mc.index, TX_ENABLE_PIN, 1)
    rig.run_ms(2)
    assert rig.bus.contentions
    t, who = rig.bus.contentions[0]
    assert who == (0, 1)
    assert "bus contention" in rig.bus.traffic()


def test_colliding_replies_reach_the_supervisor_as_the_and_of_the_bytes():
    seen = bytearray()

    class Wire(RigObserver):
        def on_bytes(self, t_ns, bus, direction, data):
            if direction == REPLY:
                seen.extend(data)

    rig = Rig(ModelTarget(reply_to_broadcast=True), plant=None, observers=[Wire()]).start()
    rig.bus.polling = False
    rig.mcs[0].set_speed(0x0305)
    rig.mcs[1].set_speed(0x0106)
    rig.run_ms(10)
    seen.clear()
    for mc in rig.mcs:
        rig.bus.set_pin(rig.now_ns, mc.index, TX_ENABLE_PIN, 1)
    rig.run_ms(1)
    rig.bus.submit(cmds.ReadAll().packet("0"))
    rig.run_ms(10)
    r1 = cmds.ReadAllReply(speed=0x0305, current=1, counts=4).encode("1")
    r2 = cmds.ReadAllReply(speed=0x0106, current=1, counts=4).encode("2")
    assert bytes(seen) == bytes(a & b for a, b in zip(r1, r2, strict=True))
    assert rig.bus.rx_errors[-1].name == "checksum"


def test_chip_select_is_only_driven_on_a_target_with_pins():
    bus = SupervisorBus(2, pins=False, pin_events=False)
    bus.set_pin(0, 0, CHIP_SELECT_PIN, 1)
    inputs = StepInputs()
    bus.begin_window(0, 1_000_000, inputs)
    assert inputs.pins == []
    assert bus.lines[0].chip_select == 1


def test_reply_without_a_controller_to_enable_is_refused():
    bus = SupervisorBus(1, pins=True, pin_events=True)
    with pytest.raises(ValueError, match="TX to enable"):
        bus.submit(cmds.ReadStatus().packet("1"), reply=True)


def test_traffic_lines_name_the_command_and_its_fields():
    text = describe_packet(cmds.SetSpeed(speed=300).packet("1"), "request")
    assert text == "@'1' 'W' set_speed speed=300 mm/s"
    assert "data=" in describe_packet(cmds.ReadStatus().packet("1").__class__(0x31, 0x57, b"\x01"),
                                      "request")


def test_chunks_of_one_serial_wire_stay_in_order_even_with_equal_times():
    # A serial port's reader stamps chunks by arrival; several can carry the window's end time.
    bus = SupervisorBus(1, pins=False, pin_events=True)
    bus.submit(cmds.ReadAll().packet("1"), mc=0, reply=True)
    bus.begin_window(0, 1_000_000, StepInputs())
    reply = cmds.ReadAllReply(speed=-5, current=7, counts=123456).encode("1")
    out = StepOutputs()
    out.tx.extend(TxChunk(4_000_000, -1, reply[i : i + 3]) for i in range(0, len(reply), 3))
    bus.end_window(4_000_000, out)
    assert bus.rx_errors == []
    assert bus.history[-1].payload().counts == 123456


# ------------------------------------------------------------------ the test's own requests


def test_the_bus_logs_the_harness_requests_but_not_the_polls():
    rig = make_rig().start()
    started = rig.bus.requests.total
    rig.run_ms(50)
    rig.mcs[0].set_speed(10)
    rig.mcs[1].read_status()
    rig.send_raw(b"@1X")
    names = [(n, chr(tr.packet.cmd), tr.raw) for n, tr in rig.bus.requests.numbered()]
    assert names == [(0, "I", None), (1, "I", None), (2, "W", None), (3, "e", None),
                     (4, "\0", b"@1X")]
    assert started == 2
    assert [n for n, _ in rig.bus.requests.numbered(since=started)] == [2, 3, 4]
    assert rig.bus.requests.numbered()[3][1].reply_packet.cmd == ord("e")


def test_the_request_log_keeps_the_last_ones_with_their_numbers():
    log = RequestLog(size=3)
    trs = [Transaction(cmds.Halt().packet("1"), None, False) for _ in range(5)]
    for tr in trs:
        log.add(tr)
    assert log.total == 5 and len(log) == 3
    assert log.numbered() == [(2, trs[2]), (3, trs[3]), (4, trs[4])]
    assert log.numbered(since=4) == [(4, trs[4])]


def test_the_failure_report_puts_the_tests_requests_before_the_polls():
    rig = make_rig().start()
    started = rig.bus.requests.total
    rig.mcs[1].set_speed(-120)
    rig.run_ms(400)  # 80 polls and their replies after it: the bus's tail no longer has it
    assert rig.mcs[0].read_status() == 0
    tr = rig.bus.submit(cmds.ReadStatus().packet("7"), mc=0, reply=True, timeout_ms=3)
    rig.run_until(lambda: tr.done, timeout_ms=50)
    rig.bus.submit(cmds.Halt().packet("1"))  # queued, never sent
    text = failure_report(rig, startup_requests=started)
    lines = text.splitlines()
    own = lines.index("the test's requests and their replies (4):")
    start = lines.index("the rig's start-up (2):")
    tail = next(i for i, line in enumerate(lines) if line.startswith("the bus's last"))
    assert own < start < tail
    mine = lines[own + 1:start]
    assert "tx  @'2' 'W' set_speed speed=-120 mm/s" in mine[0]
    assert "tx  @'1' 'e' read_status" in mine[1]
    assert "rx  @'1' 'e' read_status status=0" in mine[2]
    assert "tx  @'7' 'e' read_status" in mine[3]
    assert mine[4].endswith("!   no reply within 3 ms")
    assert mine[5].endswith("tx  @'1' 'H' halt  (queued, not sent when the test ended)")
    assert len(mine) == 6
    assert all("set_id" in line for line in lines[start + 1:tail])
    background = lines[tail + 1:]
    assert len(background) == BACKGROUND_LINES
    assert not any("set_speed" in line for line in background)
    assert any("read_all" in line for line in background)
