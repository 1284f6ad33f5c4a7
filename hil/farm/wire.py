"""What crosses the farm: the step interface and the telemetry, in MessagePack (msgspec).

A step request is `[token, until_ns, inputs]`, its reply `[now_ns, outputs]`; inputs and
outputs are the records of hil/targets/base.py as arrays (a NamedTuple is an array, so a
window with one request costs a few dozen bytes). A telemetry message is `[seq, t_ns,
items]`: `seq` counts the messages of one stream from 0, so a subscriber sees any loss or
reordering (hil/farm/client.py `Watch`).
"""

from __future__ import annotations

from typing import Any

import msgspec

from hil.targets.base import (
    AnalogLevel,
    DutyChange,
    EncoderMotion,
    IrqHold,
    PinLevel,
    StepInputs,
    StepOutputs,
    TargetNote,
    TxChunk,
    UartFault,
    WireBytes,
)

InputsWire = tuple[list[WireBytes], list[UartFault], list[PinLevel], list[EncoderMotion],
                   list[AnalogLevel], list[IrqHold]]
OutputsWire = tuple[list[TxChunk], list[PinLevel], list[DutyChange], list[TargetNote]]

_enc = msgspec.msgpack.Encoder()
_step_req = msgspec.msgpack.Decoder(tuple[str, int, InputsWire])
_step_rep = msgspec.msgpack.Decoder(tuple[int, OutputsWire])
_any = msgspec.msgpack.Decoder()


class WireError(ValueError):
    """A message that does not decode as what its key carries."""


def encode(obj: Any) -> bytes:
    """Any msgspec-encodable object as MessagePack."""
    return _enc.encode(obj)


def decode(data: bytes, what: str) -> Any:
    """MessagePack as plain Python objects; WireError naming `what` if it is not."""
    try:
        return _any.decode(data)
    except msgspec.DecodeError as e:
        raise WireError(f"{what}: not a farm message ({e})") from None


def encode_step(token: str, until_ns: int, inputs: StepInputs) -> bytes:
    """A step request."""
    return _enc.encode((token, until_ns, (inputs.wire, inputs.uart_faults, inputs.pins,
                                          inputs.encoder, inputs.adc, inputs.hold_irq)))


def decode_step(data: bytes) -> tuple[str, int, StepInputs]:
    """A step request as (token, until_ns, inputs); WireError if it is not one."""
    try:
        token, until_ns, (wire, faults, pins, enc, adc, holds) = _step_req.decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError) as e:
        raise WireError(f"step request: {e}") from None
    return token, until_ns, StepInputs(wire, faults, pins, enc, adc, holds)


def encode_step_reply(now_ns: int, out: StepOutputs) -> bytes:
    """A step reply."""
    return _enc.encode((now_ns, (out.tx, out.pins, out.pwm, out.notes)))


def decode_step_reply(data: bytes, into: StepOutputs) -> int:
    """Append a step reply's outputs to `into`; returns the target's clock after the step."""
    try:
        now_ns, (tx, pins, pwm, notes) = _step_rep.decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError) as e:
        raise WireError(f"step reply: {e}") from None
    into.tx.extend(tx)
    into.pins.extend(pins)
    into.pwm.extend(pwm)
    into.notes.extend(notes)
    return now_ns
