"""Every motor-controller command of the catalogue against the dsPID firmware on the virtual
dsPIC30F: what it changes, and what it replies (decoded with the protocol package)."""

from __future__ import annotations

import pytest
from dspid_support import MS, DsPid

from hil.odometry import mm_per_count
from protocol.nodes import mc as cmds

MM_PER_COUNT = mm_per_count("rino")  # the wheel the firmware's default Kvel is made for


@pytest.fixture
def mc():
    """A dsPID past start-up."""
    with DsPid.start() as board:
        board.enable()
        yield board


def send(mc, payload) -> None:
    mc.send(payload.packet(mc.id))
    mc.run_ms(2)


def spin(mc, counts_per_ms: int, ms: int) -> None:
    """Turn the encoder at a constant rate (4x counts, signed) for ms milliseconds."""
    mc.mcu.encoder_segment(counts_per_ms * ms, ms * MS)
    mc.run_ms(ms)


def test_r_replies_with_the_firmware_version(mc):
    assert mc.ask_reply("R").version == "dsPID 1.0.0 dsPIC30F4012"


def test_w_sets_the_setpoint_and_the_reference_ramps_towards_it(mc):
    send(mc, cmds.SetSpeed(speed=300))
    assert mc.var("speed_ref") == 300
    mc.run_ms(1)
    ramp = mc.var("ramp_ref")
    assert 0 < ramp < 5
    mc.run_ms(100)
    assert mc.var("ramp_ref") == ramp + 100  # 1 mm/s per heartbeat


def test_w_beyond_the_catalogue_range_is_clipped_to_999(mc):
    mc.send(bytes.fromhex("4039570310") + bytes((0x00, (0x40 + 0x39 + 0x57 + 3 + 0x10) & 0xFF)))
    mc.run_ms(2)
    assert mc.var("speed_ref") == 999  # 0x1000 = 4096 mm/s asked


def test_w_negative_ramps_backwards(mc):
    send(mc, cmds.SetSpeed(speed=-200))
    mc.run_ms(50)
    assert mc.var("speed_ref") == -200
    assert -60 < mc.var("ramp_ref") < -40


def test_h_zeroes_setpoint_ramp_and_drive_at_once(mc):
    send(mc, cmds.SetSpeed(speed=300))
    mc.run_ms(100)
    send(mc, cmds.Halt())
    assert mc.var("speed_ref") == 0
    assert mc.var("ramp_ref") == 0
    assert mc.var("pid_out") == 0
    assert mc.var("pwm_duty") == 1024
    assert mc.var("hbridge") == 1  # 50 % in locked anti-phase holds the wheel


def test_k_converts_the_gains_to_q15(mc):
    send(mc, cmds.SetGains(kp=5000, ki=25, kd=10000))
    assert (mc.var("kp"), mc.var("ki"), mc.var("kd")) == (16384, 82, 32767)


def test_l_sets_kvel_and_the_speed_scales_with_it(mc):
    spin(mc, 60, 30)
    before = mc.ask_reply("V").speed
    send(mc, cmds.SetKvel(kvel=2 * mc.var("kvel")))
    spin(mc, 60, 5)
    assert mc.var("kvel") == 2 * 74634
    assert mc.ask_reply("V").speed == pytest.approx(2 * before, abs=2)


def test_l_zero_is_refused_and_kvel_kept(mc):
    mc.send(bytes.fromhex("40394c05000000") + bytes((0x00, (0x40 + 0x39 + 0x4C + 5) & 0xFF)))
    mc.run_ms(2)
    assert mc.var("kvel") == 74634


def test_p_returns_the_counts_since_the_last_read_and_resets_them(mc):
    spin(mc, 40, 25)
    mc.run_ms(3)  # every count sampled by a heartbeat
    assert mc.ask_reply("P").counts == 1000
    assert mc.ask_reply("P").counts == 0
    spin(mc, -30, 10)
    mc.run_ms(3)
    assert mc.ask_reply("P").counts == -300


def test_counts_add_up_exactly_over_many_reads(mc):
    total = 0
    for k in range(10):
        spin(mc, 7 * (k - 4), 10)
        total += mc.ask_reply("P").counts
    mc.run_ms(3)
    total += mc.ask_reply("P").counts
    assert total == sum(7 * (k - 4) * 10 for k in range(10))


@pytest.mark.parametrize("counts_per_ms", [120, 40, -60])
def test_v_returns_the_mean_speed_of_the_encoder(mc, counts_per_ms):
    spin(mc, counts_per_ms, 40)
    want = counts_per_ms * MM_PER_COUNT * 1000
    # the period of 4 counts is 3686.4 / counts_per_ms * 4 TMR2 ticks, captured to one tick:
    # the mean of a ms of periods is within a fraction of a tick, i.e. < 0.5 % of the speed,
    # and Kvel itself is rounded by 0.0003 %
    assert mc.ask_reply("V").speed == pytest.approx(want, rel=0.005, abs=1)


def test_v_of_a_stopped_wheel_is_zero(mc):
    spin(mc, 80, 20)
    mc.run_ms(40)
    assert mc.ask_reply("V").speed == 0


@pytest.mark.parametrize("volts, ma", [(0.0, 0), (0.5, 500), (1.0, 1000), (1.5, 1500)])
def test_c_returns_the_motor_current_in_ma(mc, volts, ma):
    mc.mcu.adc_volts("AN1", volts)
    mc.run_ms(3)
    # 1.000 V per A into 4.096 V / 1024 = 4 mV per LSB: these voltages are whole LSBs
    assert mc.ask_reply("C").current == ma


def test_a_returns_speed_current_and_counts_and_resets_the_counts(mc):
    mc.mcu.adc_volts("AN1", 0.5)
    spin(mc, 40, 30)
    reply = mc.ask_reply("A")
    assert reply.speed == pytest.approx(40 * MM_PER_COUNT * 1000, rel=0.005, abs=1)
    assert reply.current == 500
    assert 1200 - 80 <= reply.counts <= 1200
    mc.run_ms(3)
    assert mc.ask_reply("A").counts == 1200 - reply.counts


def test_e_returns_the_latched_status_then_clears_it(mc):
    mc.send(b"x")
    mc.run_ms(2)
    assert mc.status() == -5
    assert mc.status() == 0


def test_the_speed_reads_zero_exactly_speed_timeout_ms_heartbeats_after_the_last_edge(mc):
    """The zero-speed timeout: a heartbeat window without an encoder edge keeps the last speed,
    the 16th in a row (SPEED_TIMEOUT_MS, firmware/dspid/speed.h; under one TMR2 wrap of
    17.78 ms) sets it to 0 — not one window sooner, not later."""
    timeout_windows = 16  # the seed's slowest measurable speed: docs/dspid.md "Speed"
    spin(mc, 80, 20)
    mc.run_ms(0.5)  # past the heartbeat of the last window with edges
    moving = mc.var("speed")
    assert moving > 0
    readings = []
    for _ in range(timeout_windows + 3):
        mc.run_ms(1)
        readings.append(mc.var("speed"))
    # the heartbeats after the last window with an edge (the encoder stopped at a ms
    # boundary, read half a ms later): the first 15 keep the speed, the 16th reads 0
    first_zero = readings.index(0)
    assert readings[:first_zero] == [moving] * first_zero
    assert set(readings[first_zero:]) == {0}
    assert first_zero + 1 == timeout_windows, readings
