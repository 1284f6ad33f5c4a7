"""The dsNavCon packet protocol: catalogue, codecs and the streaming decoder."""

from .commands import (
    NODES,
    Payload,
    decode_payload,
    payload_class,
    reply_class,
    request_class,
)
from .constants import (
    BAUD,
    BITS_PER_BYTE,
    BYTE_NS,
    FCY_HZ,
    HEARTBEAT_LOST_MS,
    HEARTBEAT_PERIOD_US,
    RX_TIMEOUT_TICKS,
    TICK_US,
    XTAL_HZ,
)
from .decoder import Decoder, ErrorEvent, Event, PacketEvent, ReferenceDecoder, event_from_json
from .directions import DIRECTIONS, REPLY, REQUEST
from .fields import PayloadError
from .nodes import mc, supervisor
from .packet import MAX_DATA, Packet, ProtocolError, to_byte

__all__ = [
    "BAUD",
    "BITS_PER_BYTE",
    "BYTE_NS",
    "DIRECTIONS",
    "FCY_HZ",
    "HEARTBEAT_LOST_MS",
    "HEARTBEAT_PERIOD_US",
    "RX_TIMEOUT_TICKS",
    "TICK_US",
    "XTAL_HZ",
    "MAX_DATA",
    "NODES",
    "Decoder",
    "ErrorEvent",
    "Event",
    "Packet",
    "PacketEvent",
    "Payload",
    "PayloadError",
    "REPLY",
    "REQUEST",
    "ProtocolError",
    "ReferenceDecoder",
    "decode_payload",
    "event_from_json",
    "mc",
    "payload_class",
    "reply_class",
    "request_class",
    "supervisor",
    "to_byte",
]
