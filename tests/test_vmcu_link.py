"""The vmcu control link in lock-step, through the probe firmware (firmware/vmcu/tests)."""

from __future__ import annotations

import pytest

from hil.engine import link as engine_link
from hil.sim import PinChange, PwmChange, SimLinkError, SimMcu, UartTx, link
from protocol import BYTE_NS, FCY_HZ

FRAME_NS = int(BYTE_NS)  # 10 bits at the catalogue's baud, whole ns


@pytest.fixture
def probe():
    """A fresh probe MCU; closed (QUIT) after the test."""
    mcu = SimMcu.start("probe")
    yield mcu
    assert mcu.close() == 0


def test_hello_names_link_version_device_firmware_and_board(probe):
    assert probe.hello.version == engine_link.LINK_VERSION
    assert probe.hello.device == "dsPIC30F4012"
    assert probe.hello.firmware == "probe"
    assert probe.hello.board == "dspid"
    assert probe.hello.fcy_hz == FCY_HZ


def test_start_up_reports_initial_pin_states_at_time_zero(probe):
    assert all(e.t_ns == 0 for e in probe.events)
    assert probe.pins["led1"] == "0"
    assert probe.pins["tx"] == "driven"  # the probe enables its transmitter at once


def test_each_run_until_returns_only_its_own_events_and_sets_now(probe):
    probe.uart_send(b"ab", at=0)
    first = probe.run_until(FRAME_NS * 2 + 1000)
    assert probe.now_ns == FRAME_NS * 2 + 1000
    second = probe.run_until(10_000_000)
    tx = [e for e in first + second if isinstance(e, UartTx)]
    assert bytes(e.byte for e in tx) == b"ab"
    assert all(e.t_ns <= probe.now_ns for e in second)
    assert tx[0] in first or tx[0] in second


def test_echoed_bytes_leave_ten_bit_times_apart(probe):
    probe.uart_send(b"hello")
    probe.run_for(5_000_000)
    tx = [e for e in probe.events if isinstance(e, UartTx)]
    assert bytes(e.byte for e in tx) == b"hello"
    gaps = {b.t_ns - a.t_ns for a, b in zip(tx, tx[1:], strict=False)}
    assert gaps <= {FRAME_NS, FRAME_NS + 1}


def test_framing_error_byte_is_dropped_by_the_firmware(probe):
    probe.uart_send(b"xyz", flags=[0, link.FRAMING, 0])
    probe.run_for(3_000_000)
    assert probe.uart_bytes() == b"xz"
    assert probe.read_var("ferr_count") == 1


def test_held_rx_interrupt_makes_the_uart_overrun(probe):
    t0 = probe.now_ns
    probe.hold_irq("U1RX", t0, t0 + 2_000_000)
    probe.uart_send(b"123456")
    probe.run_until(t0 + 1_500_000)
    assert probe.read_sfr("U1STA.OERR") == 1
    probe.run_until(t0 + 5_000_000)
    assert probe.read_var("oerr_count") == 1
    assert probe.read_sfr("U1STA.OERR") == 0
    assert probe.uart_bytes() == b"1234"


def test_heartbeat_pulses_reach_int0(probe):
    probe.heartbeat_every(1_000_000)
    probe.run_for(250_500_000)
    assert probe.read_var("hb_count") == 251
    led = [e for e in probe.events if isinstance(e, PinChange) and e.pin == "led1"]
    assert [e.value for e in led[-2:]] == ["1", "0"]


def test_chip_select_and_tx_enable_levels_seen_by_cn_and_int1(probe):
    probe.set_pin("cs", 1)
    probe.set_pin("txen", 1)
    probe.run_for(1_000_000)
    assert probe.read_var("cs") == 1
    assert probe.read_var("txen") == 1
    probe.set_pin("txen", 0)
    probe.run_for(1_000_000)
    assert probe.read_var("txen") == 0


def test_encoder_segment_moves_poscnt_and_feeds_input_capture(probe):
    probe.encoder_segment(1200, 10_000_000)
    probe.run_for(10_100_000)
    assert probe.read_sfr("POSCNT") == 1200
    assert probe.read_sfr("QEICON.UPDN") == 1
    assert probe.read_var("ic_count") == 300
    # 33.3 us between rising edges of A, in TMR2 ticks of 8 TCY
    assert probe.read_var("ic_period") in (122, 123)
    probe.encoder_segment(-200, 1_000_000)
    probe.run_for(1_100_000)
    assert probe.read_sfr("POSCNT") == 1000
    assert probe.read_sfr("QEICON.UPDN") == 0


def test_adc_volts_reach_the_firmware_average(probe):
    probe.adc_volts("AN1", 2.5)
    probe.run_for(3_000_000)
    assert probe.read_var("adc_mean") == 512  # 2.5 V of the 5 V AVDD reference


def test_pwm_duty_change_is_reported(probe):
    probe.uart_send(bytes([0xF3]))
    probe.run_for(2_000_000)
    pwm = [e for e in probe.events if isinstance(e, PwmChange)]
    assert pwm[-1].pdc == 1024 + 64
    assert pwm[-1].enabled
    assert pwm[-1].duty == pytest.approx(1088 / 2048)


def test_read_of_unknown_names_is_rejected(probe):
    with pytest.raises(SimLinkError, match="no such debug variable"):
        probe.read_var("nope")
    with pytest.raises(SimLinkError, match="no such register"):
        probe.read_sfr("U9STA")
    probe.set_pin("nope", 1)
    with pytest.raises(SimLinkError, match="no such pin"):
        probe.run_for(1000)


def test_input_in_the_past_is_rejected(probe):
    probe.run_for(1_000_000)
    probe.set_pin("cs", 1, at=10)
    with pytest.raises(SimLinkError, match="before the current virtual time"):
        probe.run_for(1000)


def test_two_runs_with_the_same_inputs_give_identical_outputs():
    def run() -> list:
        with SimMcu.start("probe") as mcu:
            mcu.heartbeat_every(1_000_000)
            for ms in range(20):
                mcu.encoder_segment(120, 1_000_000)
                if ms % 5 == 0:
                    mcu.uart_send(bytes([0x41 + ms, 0xF3]))
                mcu.run_for(1_000_000)
            return list(mcu.events)

    assert run() == run()


def test_heartbeat_generator_stops_and_restarts_at_the_given_times(probe):
    t0 = probe.now_ns
    probe.heartbeat_every(1_000_000, at=t0)
    probe.heartbeat_every(0, at=t0 + 10_500_000)
    probe.heartbeat_every(1_000_000, at=t0 + 20_000_000)
    probe.run_until(t0 + 30_500_000)
    assert probe.read_var("hb_count") == 11 + 11  # t0+0..10 ms, then t0+20..30 ms


def test_held_main_loop_delays_the_echo_but_not_the_rx_interrupt(probe):
    t0 = probe.now_ns
    probe.hold_main(t0, t0 + 5_000_000)
    probe.uart_send(b"abc", at=t0)
    probe.run_until(t0 + 4_000_000)
    assert probe.read_var("rx_count") == 3  # the ISR ran
    assert probe.uart_bytes() == b""         # the main loop did not
    probe.run_until(t0 + 6_000_000)
    tx = [e for e in probe.events if isinstance(e, UartTx)]
    assert bytes(e.byte for e in tx) == b"abc"
    assert tx[0].t_ns > t0 + 5_000_000


def test_fcy_is_a_parameter_and_scales_the_line_rate():
    with SimMcu.start("probe", "--fcy", "14745600") as slow:  # half of 29.4912 MHz
        assert slow.hello.fcy_hz == 14_745_600
        slow.uart_send(b"ab", baud=28800)  # BRG = 31 now gives 28800 baud
        slow.run_for(5_000_000)
        tx = [e for e in slow.events if isinstance(e, UartTx)]
        assert bytes(e.byte for e in tx) == b"ab"
        assert tx[1].t_ns - tx[0].t_ns in (2 * FRAME_NS, 2 * FRAME_NS + 1)
