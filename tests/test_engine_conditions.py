"""Runs that stop on a condition the engine evaluates in virtual time: a status value, a pin
state, a packet seen on the bus, a transaction done (docs/engine.md, "Windows and
conditions")."""

from __future__ import annotations

import pytest

from hil.engine.conditions import PacketSeen, PinState, TxnDone, VarIs
from hil.engine.process import SimLinkError
from hil.targets.base import NS_PER_MS, TargetError
from hil.targets.rig import RigTimeout
from protocol.catalog import default as catalog
from protocol.nodes import mc as cmds

STATUS = {s.name: s.code for s in catalog().statuses}

pytestmark = pytest.mark.needs("bench")


def test_a_run_stops_when_the_status_variable_shows_the_heartbeat_loss(rig, mc):
    rig.set_speed(mc, 200)
    rig.run_ms(300)
    lost_at = rig.now_ms
    rig.heartbeat.stop()
    took = rig.run_until_condition(VarIs(mc.index, "status", "==", STATUS["heartbeat_lost"]),
                                   timeout_ms=100)
    # heartbeat_lost_ms = 5 without a beat, seen on the 1 ms timebase
    assert 5 <= took <= 7
    assert rig.now_ms == lost_at + took
    assert mc.var("status") == STATUS["heartbeat_lost"]


def test_a_run_stops_when_led2_lights_after_a_corrupt_packet(rig, mc):
    rig.bus.polling = False
    rig.run_ms(20)
    rig.bus.send_raw(b"@1W\x03\x00\x64\x00")  # a wrong checksum
    took = rig.run_until_condition(PinState(mc.index, "led2", "1"), timeout_ms=50)
    assert took <= 3
    assert mc.pin("led2") == 1
    assert mc.read_status() == STATUS["checksum"]


def test_a_run_stops_when_the_supervisor_sees_a_reply_on_the_wire(rig, mc2):
    rig.bus.polling = False
    rig.run_ms(20)
    rig.bus.submit(cmds.ReadVersion().packet(mc2.id), mc=mc2.index, reply=True)
    rig.run_until_condition(PacketSeen(id=mc2.id, cmd="R"), timeout_ms=50)
    assert rig.bus.history[-1].reply_packet.cmd == ord("R")


def test_a_condition_that_never_holds_times_out_at_its_deadline(rig, mc):
    t0 = rig.now_ms
    with pytest.raises(RigTimeout, match="not true after 30 ms"):
        rig.run_until_condition(VarIs(mc.index, "status", "==", -99), timeout_ms=30)
    assert rig.now_ms == t0 + 30


def test_a_condition_on_an_unknown_variable_is_refused_by_name(rig, mc):
    with pytest.raises(TargetError, match="no such debug variable: nosuch"):
        rig.run_until_condition(VarIs(mc.index, "nosuch", "==", 0), timeout_ms=5)


def test_a_bad_operator_or_pin_state_is_refused_before_anything_runs():
    with pytest.raises(ValueError, match="operator '=<'"):
        VarIs(0, "status", "=<", 0).encode()
    with pytest.raises(ValueError, match="pin state 'high'"):
        PinState(0, "led1", "high").encode()


def test_a_transaction_condition_stops_at_the_first_ms_after_the_reply(rig, mc):
    rig.bus.polling = False
    rig.run_ms(20)
    tr = rig.bus.submit(cmds.ReadStatus().packet(mc.id), mc=mc.index, reply=True)
    rig.run_until_condition(TxnDone(rig.bus.seq_of(tr)), timeout_ms=50)
    assert tr.done and tr.reply_ns <= rig.now_ns < tr.reply_ns + NS_PER_MS


def test_a_condition_the_engine_cannot_parse_is_a_link_error():
    from hil.engine.bench import Bench
    from hil.engine.session import BenchSession

    with BenchSession.start(Bench.single("probe")) as s:
        bad = VarIs(0, "x" * 30, "==", 0).encode()[:-5]  # the name cut short
        with pytest.raises(SimLinkError, match="malformed condition"):
            s.run_for(1_000_000, conds=[bad])
        s.run_for(1_000_000)  # the link is still in step


def test_missed_heartbeat_periods_are_missed_by_the_firmware_and_lost_after_five(rig, mc):
    rig.set_speed(mc, 150)
    rig.run_ms(200)
    first = rig.now_ms + 2
    rig.heartbeat.miss(first, 3)  # three missed beats: short of the 5 ms loss
    rig.run_ms(20)
    assert mc.var("hb_lost") == 0 and mc.var("status") == 0
    rig.heartbeat.miss(rig.now_ms + 2, 8)  # eight: lost, the bridge off, -40 latched
    took = rig.run_until_condition(VarIs(mc.index, "hb_lost", "==", 1), timeout_ms=30)
    assert 6 <= took <= 9
    assert mc.read_status() == STATUS["heartbeat_lost"]


def test_a_heartbeat_gap_in_the_past_is_refused(rig):
    rig.run_ms(10)
    with pytest.raises(TargetError, match="is already queued"):
        rig.heartbeat.miss(3, 2)
        rig.run_ms(1)
