"""The two directions of a dsNavCon link: the one vocabulary for captures, the tap, the rig's
observers and traffic logs, fuzzing, CAN and reports.

A link has a host (the supervisor, a bus master, the client of `hil capture tap`) and nodes:
`request` is what the host sends (on a motor-controller bus: the supervisor's TX wire),
`reply` what a node sends back (the return wire). Code passes these two strings; `canonical`
also reads the older spellings "tx" and "rx" (early captures, external observers).
"""

from __future__ import annotations

REQUEST = "request"  # host -> node
REPLY = "reply"  # node -> host
DIRECTIONS = (REQUEST, REPLY)

# The two-character marks of the traffic listing in failure reports ("  12.345 ms  tx  @1 W").
SHORT = {REQUEST: "tx", REPLY: "rx"}
_ALIASES = {"tx": REQUEST, "rx": REPLY}


def canonical(direction: str) -> str:
    """`request` or `reply` for any spelling of a direction; ValueError names the accepted ones."""
    if direction in DIRECTIONS:
        return direction
    try:
        return _ALIASES[direction]
    except KeyError:
        raise ValueError(
            f"direction must be 'request' or 'reply' ('tx' or 'rx'), not {direction!r}"
        ) from None


__all__ = ["DIRECTIONS", "REPLY", "REQUEST", "SHORT", "canonical"]
