"""The dsPID's two safety stops on the virtual dsPIC30F: the supervisor's heartbeat going
missing (-40) and a motor current over the limit for too long (-30)."""

from __future__ import annotations

import pytest
from dspid_support import HEARTBEAT_LOST_MS, MS, STATUS, DsPid

from protocol.catalog import default as catalog
from protocol.nodes import mc as cmds

NEUTRAL = 1024  # PDC1 at 50 %: locked anti-phase, no drive
LIMIT_MA = int(catalog().constants["mc_current_limit_ma"])  # current.h takes it from there
LIMIT_MS = int(catalog().constants["mc_current_limit_ms"])


@pytest.fixture
def mc():
    """A dsPID past start-up, driving towards 200 mm/s (its wheel held still)."""
    with DsPid.start() as board:
        board.enable()
        board.send(cmds.SetSpeed(speed=200).packet(board.id))
        board.run_ms(50)
        assert board.var("pwm_duty") != NEUTRAL
        yield board


def stop_heartbeat(mc) -> int:
    t = mc.now + MS // 2
    mc.mcu.heartbeat_every(0, at=t)
    return t


def test_missing_heartbeats_stop_the_motor_and_latch_minus_40(mc):
    stop_heartbeat(mc)
    mc.run_ms(HEARTBEAT_LOST_MS + 2)
    assert mc.var("hb_lost") == 1
    assert mc.var("pwm_duty") == NEUTRAL
    assert mc.pin("hbridge") == "0"
    assert (mc.var("speed_ref"), mc.var("ramp_ref")) == (0, 0)
    assert mc.var("hb_missed") == 1
    assert mc.pin("led2") == "1"
    assert mc.status() == STATUS["heartbeat_lost"]


def test_a_heartbeat_loss_is_declared_within_the_loss_time_of_the_last_beat(mc):
    """The last beat at a known instant t0, at four phases against dsPID's own 1 ms TMR1
    that counts the missing beats: the bridge goes off HEARTBEAT_LOST_MS after it at the
    earliest and within one count (1 ms) more (measured: 5.004-5.754 ms). A count that waits
    for one more millisecond, or one less, is outside at every phase."""
    for phase_ms in (0.0, 0.25, 0.5, 0.75):
        mc.mcu.heartbeat_every(MS)                 # beating again: the bridge back on
        mc.run_ms(10 + phase_ms)
        assert mc.pin("hbridge") == "1"
        t0 = mc.now
        mc.mcu.heartbeat_every(MS, at=t0)          # one beat at t0 ...
        mc.mcu.heartbeat_every(0, at=t0 + MS // 2)  # ... and none after it
        mc.run_ms(HEARTBEAT_LOST_MS + 2)
        off = [e.t_ns for e in mc.pin_changes("hbridge", t0) if e.value == "0"]
        assert off, f"phase {phase_ms} ms: the bridge stayed on"
        after_ms = (off[0] - t0) / MS
        assert HEARTBEAT_LOST_MS <= after_ms < HEARTBEAT_LOST_MS + 1, (
            f"phase {phase_ms} ms: the loss declared {after_ms:.3f} ms after the last beat")


def test_four_missing_heartbeats_are_not_yet_a_loss(mc):
    t = stop_heartbeat(mc)
    mc.mcu.heartbeat_every(MS, at=t + (HEARTBEAT_LOST_MS - 1) * MS)
    mc.run_ms(2 * HEARTBEAT_LOST_MS)
    assert mc.var("hb_missed") == 0
    assert mc.pin("hbridge") == "1"
    assert mc.var("status") == 0


def test_the_bridge_returns_with_the_heartbeat_but_the_motor_waits_for_a_new_w(mc):
    t = stop_heartbeat(mc)
    mc.mcu.heartbeat_every(MS, at=t + 20 * MS)
    mc.run_ms(30)
    assert mc.var("hb_lost") == 0
    assert mc.pin("hbridge") == "1"
    assert mc.var("speed_ref") == 0
    assert mc.var("pwm_duty") == NEUTRAL  # a zero reference and a still wheel: no drive
    mc.send(cmds.SetSpeed(speed=100).packet(mc.id))
    mc.run_ms(20)
    assert mc.var("speed_ref") == 100
    assert mc.var("pwm_duty") > NEUTRAL
    assert mc.status() == STATUS["heartbeat_lost"]  # latched until read


def test_a_second_loss_is_counted_again(mc):
    for n in (1, 2):
        t = stop_heartbeat(mc)
        mc.mcu.heartbeat_every(MS, at=t + 10 * MS)
        mc.run_ms(15)
        assert mc.var("hb_missed") == n


def current(mc, ma: int) -> None:
    mc.mcu.adc_volts("AN1", ma / 1000.0)  # 1.000 V per A


def test_current_over_the_limit_for_longer_than_the_limit_time_opens_the_bridge(mc):
    current(mc, LIMIT_MA + 500)
    mc.run_ms(LIMIT_MS - 10)
    assert mc.pin("hbridge") == "1"
    assert mc.var("overload") == 0
    mc.run_ms(20)
    assert mc.var("overload") == 1
    assert mc.pin("hbridge") == "0"
    assert mc.var("pwm_duty") == NEUTRAL
    assert mc.var("speed_ref") == 0
    assert mc.pin("led2") == "1"
    assert mc.status() == STATUS["current_overload"]


def test_a_current_peak_shorter_than_the_limit_time_is_tolerated(mc):
    current(mc, LIMIT_MA + 1500)
    mc.run_ms(LIMIT_MS // 2)
    current(mc, 300)
    mc.run_ms(LIMIT_MS)
    assert mc.var("overload") == 0
    assert mc.pin("hbridge") == "1"
    assert mc.var("status") == 0


def test_the_bridge_stays_off_after_an_overload_until_the_next_w(mc):
    current(mc, LIMIT_MA + 500)
    mc.run_ms(LIMIT_MS + 20)
    current(mc, 0)
    mc.run_ms(200)
    assert mc.pin("hbridge") == "0"
    mc.send(cmds.Halt().packet(mc.id))
    mc.run_ms(5)
    assert mc.pin("hbridge") == "0"
    mc.send(cmds.SetSpeed(speed=150).packet(mc.id))
    mc.run_ms(5)
    assert mc.var("overload") == 0
    assert mc.pin("hbridge") == "1"
    assert mc.var("speed_ref") == 150


# ------------------------------------------------------------------ `G`: the state bits


ERROR, HB_LOST, OVERLOAD, STOPPED = (int(catalog().constants[f"mc_state_{n}"])
                                     for n in ("error", "hb_lost", "overload", "stopped"))


def state(mc) -> int:
    """`G`'s state bits (the poll dsODO sends every 10 ms)."""
    return mc.ask_reply("G").state


def test_g_reports_a_heartbeat_loss_while_it_lasts_and_the_stop_until_the_next_w(mc):
    assert state(mc) == 0
    t = stop_heartbeat(mc)
    mc.run_ms(HEARTBEAT_LOST_MS + 2)
    assert state(mc) == ERROR | HB_LOST | STOPPED
    assert state(mc) == ERROR | HB_LOST | STOPPED, "`G` does not clear the status"
    mc.mcu.heartbeat_every(MS, at=t + 20 * MS)
    mc.run_ms(25)
    assert state(mc) == ERROR | STOPPED, "back: the setpoint is still the stop's 0"
    assert mc.status() == STATUS["heartbeat_lost"]
    assert state(mc) == STOPPED
    mc.send(cmds.SetSpeed(speed=0).packet(mc.id))
    mc.run_ms(5)
    assert state(mc) == 0, "a `W` (even of 0) is the supervisor's setpoint again"


def test_g_reports_an_overload_until_the_w_that_re_arms_it_and_h_does_not(mc):
    current(mc, LIMIT_MA + 500)
    mc.run_ms(LIMIT_MS + 20)
    current(mc, 0)
    assert state(mc) == ERROR | OVERLOAD | STOPPED
    mc.send(cmds.Halt().packet(mc.id))
    mc.run_ms(5)
    assert state(mc) == ERROR | OVERLOAD, "`H` clears the stop, not the trip"
    assert mc.pin("hbridge") == "0"
    mc.send(cmds.SetSpeed(speed=100).packet(mc.id))
    mc.run_ms(5)
    assert state(mc) == ERROR
    assert mc.status() == STATUS["current_overload"]
    assert state(mc) == 0


def test_g_takes_the_counts_as_a_does(mc):
    mc.mcu.encoder_segment(1234, 5 * MS)
    mc.run_ms(10)
    first = mc.ask_reply("G")
    assert first.counts == 1234 and first.speed == mc.var("speed")
    assert mc.ask_reply("A").counts == 0, "the accumulator was reset by `G`"


def test_s_is_a_setpoint_that_never_re_arms_an_overload(mc):
    set_no_rearm = cmds.SetSpeedNoRearm
    mc.send(set_no_rearm(speed=-150).packet(mc.id))
    mc.run_ms(5)
    assert mc.var("speed_ref") == -150, "`S` is a setpoint as `W` is"
    current(mc, LIMIT_MA + 500)
    mc.run_ms(LIMIT_MS + 20)
    current(mc, 0)
    for speed in (0, 100, 300):          # what a supervisor's navigation would send
        mc.send(set_no_rearm(speed=speed).packet(mc.id))
        mc.run_ms(5)
        assert mc.var("overload") == 1 and mc.pin("hbridge") == "0"
        assert mc.var("speed_ref") == 0 and mc.var("stopped") == 1, "ignored while tripped"
    mc.send(cmds.SetSpeed(speed=100).packet(mc.id))
    mc.run_ms(5)
    assert mc.var("overload") == 0 and mc.pin("hbridge") == "1", "`W` is the re-arm"
    mc.send(set_no_rearm(speed=120).packet(mc.id))
    mc.run_ms(5)
    assert mc.var("speed_ref") == 120
