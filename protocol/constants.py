"""The protocol's line and timing constants, read from protocol/catalog.toml (the only place
they are written). Code that needs the baud rate or a protocol time imports it from here
(`from protocol import BAUD`); the C side has the same values in firmware/common/proto_catalog.h.
"""

from __future__ import annotations

from .catalog import default

_K = default().constants

BAUD: int = int(_K["baud"])  # the UART line rate of every dsNavCon link, 8N1
BITS_PER_BYTE = 10  # 8N1: start bit, 8 data bits, stop bit
BYTE_NS: float = BITS_PER_BYTE * 1e9 / BAUD  # one character's time on the line
TICK_US: int = int(_K["tick_us"])  # the receiver's timebase tick
RX_TIMEOUT_TICKS: int = int(_K["rx_timeout_ticks"])  # inter-byte timeout inside a packet
HEARTBEAT_PERIOD_US: int = int(_K["heartbeat_period_us"])
HEARTBEAT_LOST_MS: int = int(_K["heartbeat_lost_ms"])
FCY_HZ: int = int(_K["fcy_hz"])  # the dsPIC30F instruction clock
XTAL_HZ: int = int(_K["xtal_hz"])
# dsPID's overload guard: more than this motor current for longer than this trips it (-30)
MC_CURRENT_LIMIT_MA: int = int(_K["mc_current_limit_ma"])
MC_CURRENT_LIMIT_MS: int = int(_K["mc_current_limit_ms"])
# dsPID's speed loop at power-up, as 'K' (gains x 10000) and 'L' (Kvel) carry it
MC_KP_DEFAULT: int = int(_K["mc_kp_default"])
MC_KI_DEFAULT: int = int(_K["mc_ki_default"])
MC_KD_DEFAULT: int = int(_K["mc_kd_default"])
MC_KVEL_DEFAULT: int = int(_K["mc_kvel_default"])
# the bits of the state byte in dsPID's `G` (read_all_state) reply, what dsODO polls
MC_STATE_ERROR: int = int(_K["mc_state_error"])        # a status is latched: read it with `e`
MC_STATE_HB_LOST: int = int(_K["mc_state_hb_lost"])    # no heartbeat now: motor stopped
MC_STATE_OVERLOAD: int = int(_K["mc_state_overload"])  # overload latched: bridge off until `W`
MC_STATE_STOPPED: int = int(_K["mc_state_stopped"])    # stopped by itself since the last W/S/H

__all__ = [
    "BAUD",
    "BITS_PER_BYTE",
    "BYTE_NS",
    "FCY_HZ",
    "HEARTBEAT_LOST_MS",
    "HEARTBEAT_PERIOD_US",
    "MC_CURRENT_LIMIT_MA",
    "MC_CURRENT_LIMIT_MS",
    "MC_KD_DEFAULT",
    "MC_KI_DEFAULT",
    "MC_KP_DEFAULT",
    "MC_KVEL_DEFAULT",
    "MC_STATE_ERROR",
    "MC_STATE_HB_LOST",
    "MC_STATE_OVERLOAD",
    "MC_STATE_STOPPED",
    "RX_TIMEOUT_TICKS",
    "TICK_US",
    "XTAL_HZ",
]
