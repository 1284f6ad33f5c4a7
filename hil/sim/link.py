"""The vmcu control link, version 1: what a harness asks of one MCU and what it reports
(docs/vmcu.md). The bench engine carries these messages per node inside its own link
(hil/engine/link.py, docs/engine.md); time itself is the engine's (RUN, SYNC).

A frame is type (1 byte), payload length (2 bytes, little-endian), payload. Integers are
little-endian, times are integer nanoseconds of virtual time. This module only encodes and
decodes; firmware/vmcu/requests.c is the other end.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

LINK_VERSION = 1

# harness -> MCU
SET_PIN = 0x02
PULSE = 0x03
PERIODIC = 0x04
ENCODER = 0x05
ANALOG = 0x06
UART_RX = 0x07
HOLD_IRQ = 0x08
READ_VAR = 0x09
READ_SFR = 0x0A
HOLD_MAIN = 0x0C
I2C = 0x0D
TIMING = 0x0E
RESET = 0x0F
READ_STATS = 0x10
# MCU -> harness
UART_TX = 0x83
PIN = 0x84
PWM = 0x85
TRAP = 0x86
HANG = 0x87
VAR = 0x88
SFR = 0x89
ERROR = 0x8A
I2C_EVENT = 0x8C
RESET_EVENT = 0x8E
STATS = 0x8F
TORN = 0x90
STATS_FIELDS = ("cycles", "idle_cycles", "isr_calls", "preemptions", "resets",
                "sfr_accesses", "events")

# Per-byte flags of UART_RX.
FRAMING = 1
PARITY = 2
BREAK = 4

PIN_STATES = ("0", "1", "z", "driven")
TRAP_KINDS = {1: "no ISR for the vector", 2: "main() returned", 3: "no Idle()",
              4: "reset with no restart point"}
# Reset causes (RESET request and RESET_EVENT): the RCON bit each sets.
RESET_CAUSES = {1: "por", 2: "bor", 3: "mclr", 4: "swr", 5: "wdt", 6: "trap"}
RESET_CAUSE_IDS = {v: k for k, v in RESET_CAUSES.items()}
# The harness may cause these (the others come from the firmware).
EXTERNAL_RESETS = ("por", "bor", "mclr")
VAR_TYPES = {1: "i8", 2: "u8", 3: "i16", 4: "u16", 5: "i32", 6: "u32"}

_HDR = struct.Struct("<BH")
_U64 = struct.Struct("<Q")
_ENC = struct.Struct("<BHQQiB")
_PULSE_HDR = struct.Struct("<QQ")


def frame(kind: int, payload: bytes = b"") -> bytes:
    """One frame."""
    return _HDR.pack(kind, len(payload)) + payload


def set_pin(t_ns: int, name: str, level: int) -> bytes:
    """SET_PIN: the board drives pin `name` to level from t_ns."""
    return frame(SET_PIN, _U64.pack(t_ns) + bytes([1 if level else 0]) + name.encode())


def pulse(t_ns: int, name: str, width_ns: int) -> bytes:
    """PULSE: high at t_ns, low width_ns later."""
    return frame(PULSE, _PULSE_HDR.pack(t_ns, width_ns) + name.encode())


def periodic(t_ns: int, name: str, period_ns: int, width_ns: int) -> bytes:
    """PERIODIC: a pulse every period_ns from t_ns (period 0 stops it)."""
    return frame(PERIODIC, struct.pack("<QQQ", t_ns, period_ns, width_ns) + name.encode())


def encoder(t_ns: int, counts: int, duration_ns: int, channel: int = 0) -> bytes:
    """ENCODER: counts (4x, signed) spread evenly over duration_ns from t_ns."""
    return _ENC.pack(ENCODER, 21, t_ns, duration_ns, counts, channel)


def analog(t_ns: int, name: str, volts: float) -> bytes:
    """ANALOG: input `name` (AN0..AN15, VREF+, VREF-, AVDD) at volts from t_ns."""
    uv = int(round(volts * 1e6))
    return frame(ANALOG, struct.pack("<Qi", t_ns, uv) + name.encode())


def uart_rx(t_ns: int, data: bytes, flags: bytes | None = None, baud: int = 0,
            unit: int = 1) -> bytes:
    """UART_RX: bytes clocked onto the RX wire from t_ns at baud (0: the UART's own rate)."""
    fl = flags if flags is not None else bytes(len(data))
    if len(fl) != len(data):
        raise ValueError("one flag byte per data byte")
    body = bytes(b for pair in zip(data, fl, strict=True) for b in pair)
    return frame(UART_RX, struct.pack("<QIB", t_ns, baud, unit) + body)


def hold_irq(t0_ns: int, t1_ns: int, name: str) -> bytes:
    """HOLD_IRQ: the named interrupt is not taken during [t0, t1)."""
    return frame(HOLD_IRQ, struct.pack("<QQ", t0_ns, t1_ns) + name.encode())


def hold_main(t0_ns: int, t1_ns: int) -> bytes:
    """HOLD_MAIN: the main loop is stalled during [t0, t1) (Idle() returns at t1)."""
    return frame(HOLD_MAIN, struct.pack("<QQ", t0_ns, t1_ns))


@dataclass(frozen=True)
class Costs:
    """The timed mode's cost table, in instruction cycles (docs/vmcu.md "Time")."""

    block: int = 4
    mem: int = 1
    sfr: int = 1
    entry: int = 4
    retfie: int = 3
    jitter: int = 0
    stretch: int = 0

    def __post_init__(self) -> None:
        for name in ("block", "mem", "sfr", "entry", "retfie", "jitter", "stretch"):
            v = getattr(self, name)
            if not isinstance(v, int) or not 0 <= v <= 0xFFFF:
                raise ValueError(f"cost {name} = {v!r}: an integer 0..65535 (cycles)")


def timing(timed: bool, costs: Costs | None = None, seed: int = 0) -> bytes:
    """TIMING: zero-time (False) or timed mode with this cost table and jitter seed."""
    c = costs or Costs()
    return frame(TIMING, struct.pack("<B7HQ", 1 if timed else 0, c.block, c.mem, c.sfr,
                                     c.entry, c.retfie, c.jitter, c.stretch,
                                     seed & (2**64 - 1)))


def reset(t_ns: int, cause: str) -> bytes:
    """RESET: a reset from outside at t_ns: 'por' (power cycle), 'bor' or 'mclr'."""
    if cause not in EXTERNAL_RESETS:
        raise ValueError(f"reset cause {cause!r}: one of {', '.join(EXTERNAL_RESETS)}")
    return frame(RESET, _U64.pack(t_ns) + bytes([RESET_CAUSE_IDS[cause]]))


def read_stats() -> bytes:
    """READ_STATS: the vmcu's counters -> STATS."""
    return frame(READ_STATS)


def read_var(name: str) -> bytes:
    """READ_VAR: a firmware variable from debug_vars[]."""
    return frame(READ_VAR, name.encode())


def read_sfr(name: str) -> bytes:
    """READ_SFR: a register or REG.FIELD, without side effects."""
    return frame(READ_SFR, name.encode())


@dataclass(frozen=True)
class UartTx:
    """A byte the MCU transmitted, stamped when its stop bit was complete."""

    t_ns: int
    unit: int
    byte: int


@dataclass(frozen=True)
class PinChange:
    """An observed output pin changed: '0', '1', 'z' or 'driven'."""

    t_ns: int
    pin: str
    value: str


@dataclass(frozen=True)
class PwmChange:
    """A PWM channel's effective duty changed (PDC in TCY/2 steps of a PTPER+1 period)."""

    t_ns: int
    channel: int
    flags: int
    pdc: int
    ptper: int

    @property
    def enabled(self) -> bool:
        """The time base runs and the channel drives at least one pin."""
        return bool(self.flags & 1) and bool(self.flags & 6)

    @property
    def duty(self) -> float:
        """Duty cycle of the H output, 0..1."""
        return min(1.0, max(0.0, self.pdc / (2.0 * (self.ptper + 1))))


@dataclass(frozen=True)
class Trap:
    """The MCU trapped (an interrupt without ISR, main() returned)."""

    t_ns: int
    kind: int
    name: str


@dataclass(frozen=True)
class Hang:
    """An ISR was dispatched 10 000 times at one instant (it never clears its flag)."""

    t_ns: int
    count: int
    name: str


@dataclass(frozen=True)
class Hello:
    """Who an MCU is: the engine's link version, its Fcy, device, firmware and board."""

    version: int
    fcy_hz: int
    device: str
    firmware: str
    board: str


@dataclass(frozen=True)
class VarValue:
    """A firmware variable read by name (READ_VAR's answer)."""

    name: str
    value: int
    type: str  # VAR_TYPES


@dataclass(frozen=True)
class SfrValue:
    """A register or field read without side effects (READ_SFR's answer)."""

    name: str
    value: int
    address: int


@dataclass(frozen=True)
class LinkError:
    """A request the MCU rejected: code (1 unknown name, 2 time in the past, 3 malformed,
    4 queue full) and text."""

    code: int
    text: str


@dataclass(frozen=True)
class Unknown:
    """A frame of a type this client does not know."""

    kind: int
    payload: bytes


@dataclass(frozen=True)
class Reset:
    """The MCU reset in place (cause: por bor mclr swr wdt trap; rcon: RCON after it) and
    its firmware started again at the same virtual time."""

    t_ns: int
    cause: str
    rcon: int
    why: str


# Torn accesses (TORN, docs/vmcu.md "Torn accesses"): what the ISR did to a 32-bit value
# the interrupted code was halfway through.
TORN_KINDS = {1: "read", 2: "write", 3: "lost"}


@dataclass(frozen=True)
class Torn:
    """A torn access the timed vmcu found: kind "read" (the code read a mix of the old value
    and the ISR's), "write" (the ISR read the code's half-written value) or "lost" (the ISR's
    write into the code's split write left a mix); text names both sites and the values."""

    t_ns: int
    kind: str
    text: str


Event = UartTx | PinChange | PwmChange | Trap | Hang | Reset | Torn


def i2c(t_ns: int, addr7: int, write: bytes = b"", nread: int = 0) -> bytes:
    """I2C: the harness as bus master from t_ns: address+W and the bytes, then (nread > 0) a
    repeated START, address+R and nread bytes, STOP (docs/vmcu.md)."""
    if not 0 <= addr7 < 0x80:
        raise ValueError(f"I2C address {addr7:#x}: 7 bits")
    return frame(I2C, struct.pack("<QBH", t_ns, addr7, len(write)) + bytes(write)
                 + struct.pack("<H", nread))


@dataclass(frozen=True)
class I2cEvent:
    """A byte the master read (flags & I2C_LAST on the last), or the STOP (flags & I2C_STOP,
    index = bytes written and acknowledged, count = bytes transferred)."""

    t_ns: int
    addr: int
    flags: int
    index: int
    byte: int
    count: int


I2C_NACK_ADDR, I2C_NACK_DATA, I2C_LAST, I2C_STOP = 1, 2, 4, 8


def decode(kind: int, p: bytes) -> object:
    """One received frame as an object: an Event, VarValue, SfrValue, LinkError, or Unknown."""
    if kind == UART_TX:
        t, unit, byte = struct.unpack_from("<QBB", p)
        return UartTx(t, unit, byte)
    if kind == PIN:
        t, state = struct.unpack_from("<QB", p)
        return PinChange(t, p[9:].decode(), PIN_STATES[state & 3])
    if kind == PWM:
        return PwmChange(*struct.unpack_from("<QBBHH", p))
    if kind == TRAP:
        t, k = struct.unpack_from("<QB", p)
        return Trap(t, k, p[9:].decode())
    if kind == HANG:
        t, n = struct.unpack_from("<QI", p)
        return Hang(t, n, p[12:].decode())
    if kind == VAR:
        val, typ = struct.unpack_from("<qB", p)
        return VarValue(p[9:].decode(), val, VAR_TYPES.get(typ, "?"))
    if kind == SFR:
        val, addr = struct.unpack_from("<HH", p)
        return SfrValue(p[4:].decode(), val, addr)
    if kind == ERROR:
        return LinkError(p[0], p[1:].decode(errors="replace"))
    if kind == I2C_EVENT:
        return I2cEvent(*struct.unpack_from("<QBBHBH", p))
    if kind == STATS:
        return dict(zip(STATS_FIELDS, struct.unpack_from(f"<{len(STATS_FIELDS)}Q", p),
                        strict=True))
    if kind == RESET_EVENT:
        t, cause, rcon = struct.unpack_from("<QBH", p)
        return Reset(t, RESET_CAUSES.get(cause, str(cause)), rcon, p[11:].decode())
    if kind == TORN:
        t, k = struct.unpack_from("<QB", p)
        return Torn(t, TORN_KINDS.get(k, str(k)), p[9:].decode(errors="replace"))
    return Unknown(kind, p)
