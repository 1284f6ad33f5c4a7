"""What a failed test's report shows of a rig: the test's own traffic first, then the bus.

First the requests the test itself sent (everything but the supervisor's 10 ms `A` polls),
each with its reply or what became of it; then the rig's start-up (the IDs assigned under chip
select); then the bus's last lines, polls and all, as context. Lines are those of
`bus.traffic()`: time, `tx` (supervisor to controllers), `rx` (the return wire) or `!` (a note),
the packet decoded with the catalogue.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from hil.emulators.supervisor_bus import TrafficRecord, Transaction, describe_packet
from protocol.directions import REPLY, REQUEST, SHORT

if TYPE_CHECKING:
    from hil.targets.rig import Rig

OWN_REQUESTS_SHOWN = 60  # the test's last requests shown; the capture holds every one
BACKGROUND_LINES = 20  # the bus's last lines after them
_NO_TIME = " " * 13  # where a line's "  12.345 ms" goes when there is no time


def request_lines(tr: Transaction, sent_at: int | None = None) -> list[str]:
    """One request as report lines: the request (at `sent_at`, the time the bus's log gives
    it; default its first byte), then its reply, error or state."""
    text = describe_packet(tr.packet, REQUEST) if tr.raw is None else f"raw {tr.raw.hex()}"
    if tr.sent_ns is None:
        return [f"{_NO_TIME}  {SHORT[REQUEST]}  {text}  (queued, not sent when the test ended)"]
    lines = [TrafficRecord(tr.sent_ns if sent_at is None else sent_at, REQUEST, text).format()]
    if tr.reply_packet is not None and tr.reply_ns is not None:
        reply = describe_packet(tr.reply_packet, REPLY)
        if tr.error:
            reply += f"  ({tr.error})"
        lines.append(TrafficRecord(tr.reply_ns, REPLY, reply).format())
    elif tr.error:  # the bus's log has the note with its time
        lines.append(f"{_NO_TIME}  !   {tr.error}")
    elif tr.reply and not tr.done:
        lines.append(f"{_NO_TIME}  !   no reply yet when the test ended")
    return lines


def _requests(bus, title: str, numbered: list[tuple[int, Transaction]], total: int) -> list[str]:
    shown = numbered[-OWN_REQUESTS_SHOWN:]
    out = [f"{title} ({total}):" if total else f"{title}: none"]
    left_out = total - len(shown)
    if left_out:
        out.append(f"{_NO_TIME}  ... {left_out} earlier not shown (the capture has them)")
    for _n, tr in shown:
        out.extend("  " + line for line in request_lines(tr, bus.logged_at(tr)))
    return out


def failure_report(rig: Rig, *, startup_requests: int = 0, capture: str | Path | None = None,
                   background: int = BACKGROUND_LINES) -> str:
    """The rig's part of a failure report (see the module docstring). `startup_requests`:
    how many of the bus's requests were the rig's start-up; `capture`: the MCAP written for
    the failure (or why there is none)."""
    bus = rig.bus
    log = bus.requests
    out = [rig.describe()]
    if capture is not None:
        out.append(f"capture of this rig: {capture}")
    own = log.numbered(since=startup_requests)
    out += _requests(bus, "the test's requests and their replies", own,
                     log.total - startup_requests)
    if startup_requests:
        start = [(n, tr) for n, tr in log.numbered() if n < startup_requests]
        out += _requests(bus, "the rig's start-up", start, startup_requests)
    tail = bus.traffic(background).splitlines() if background > 0 else []
    out.append(f"the bus's last {len(tail)} lines (the 10 ms A polls and everything else):")
    out.extend("  " + line for line in tail)
    notes = bus.contentions
    if notes:
        out.append(f"{len(notes)} bus contention(s), first at {notes[0][0] / 1e6:.3f} ms")
    return "\n".join(out)
