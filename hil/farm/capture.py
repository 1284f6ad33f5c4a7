"""A remote rig's telemetry into an MCAP recording: `hil farm watch RIG -o run.mcap`.

The farm publishes what each step of a rig saw (docs/farm.md "Key space": `tele/uart`,
`pins`, `pwm`, `notes`); `FarmCapture` subscribes to them (`hil.farm.client.Watch`, which
numbers every message per stream) and hands them to the capture recorder
(`hil/capture/recorder.py`) as `hil run`'s CaptureObserver does for a local rig, so the file
has the layout of every other capture (docs/capture.md): bus `uart1` both ways as raw bytes
and decoded packets, `/node/<node>/pins`, `/node/<node>/pwm`, notes as log lines, nodes named
`mc1`, `mc2`, ... Messages are handed over in arrival order through the recorder's reorder
window. When the capture closes, the metadata record `dsnavcon.farm` says which rig and, per
stream, how many messages came, how many were lost (sequence numbers skipped) and how many
came out of order: never silently.

Times are the rig's: virtual ns for a simulated rig (`clock` virtual), wall ns since the
rig was opened for a board or pty-sim (`clock` wall, `time_origin` says so). A rig opened
again starts its clock again: record one session of a rig per file.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import zenoh

from hil.capture.recorder import Recorder, commit_writing, discard_writing, writing_path
from hil.farm import keys
from hil.farm.client import Watch, query
from hil.targets.base import VIRTUAL_TIME
from protocol.directions import DIRECTIONS

BUS = "uart1"  # the motor controllers' bus, as the local rig's capture names it
METADATA = "dsnavcon.farm"


def node_name(mc: int) -> str:
    """The recording's name of a rig's controller index (-1: the board, the port)."""
    return f"mc{mc + 1}" if mc >= 0 else "board"


class FarmCapture:
    """Records a rig's telemetry into `path` from now until close()."""

    def __init__(self, session: zenoh.Session, rig: str, path: str | Path, *,
                 streams: tuple[str, ...] = keys.STREAMS) -> None:
        keys.check_rig_name(rig)
        info = query(session, keys.info(rig), what="info")
        self.rig = rig
        self.info = info
        self.virtual = VIRTUAL_TIME in info.get("capabilities", ())
        self.path = Path(path)
        # an existing file is replaced only by a finished recording (recorder.writing_path)
        self._write_to = writing_path(self.path)
        self.recorder = Recorder(self._write_to, clock="virtual" if self.virtual else "wall",
                                 metadata={"target": f"zenoh://{rig}",
                                           "description": str(info.get("description", ""))})
        self.recorder.declare_bus(BUS, node="mc")
        self.messages = 0
        self.bad_items = 0  # items of a shape this version does not know (skipped, counted)
        self._mu = threading.Lock()
        self._closed = False
        try:
            self.watch = Watch(session, rig, streams, on_message=self._on_message)
        except BaseException:
            self.recorder.close()
            discard_writing(self._write_to, self.path)
            raise

    def _on_message(self, stream: str, seq: int, t_ns: int, items: list[Any]) -> None:
        with self._mu:
            if self._closed:
                return
            self.messages += 1
            for item in items:
                try:
                    self._item(stream, item)
                except (TypeError, ValueError, IndexError):
                    self.bad_items += 1

    def _item(self, stream: str, item: list[Any]) -> None:
        rec = self.recorder
        if stream == "uart":
            t, direction, _mc, data = item
            if direction not in DIRECTIONS:
                raise ValueError(direction)
            rec.raw(BUS, direction, int(t), bytes(data))
        elif stream == "pins":
            t, mc, pin, level = item
            rec.pin(int(t), node_name(int(mc)), str(pin), int(level))
        elif stream == "pwm":
            t, mc, duty = item
            rec.pwm(int(t), node_name(int(mc)), float(duty))
        elif stream == "notes":
            t, mc, text = item[:3]
            rec.log(int(t), str(text), level="warning", name=node_name(int(mc)))

    def counts(self) -> dict[str, dict[str, int]]:
        """Per stream: received, lost, reordered (so far)."""
        return {s: {"received": st.received, "lost": st.lost, "reordered": st.reordered}
                for s, st in self.watch.stats.items()}

    def close(self) -> dict[str, dict[str, int]]:
        """Stop watching, write the counts into the metadata and finish the file; the
        counts."""
        self.watch.close()
        with self._mu:
            self._closed = True
            counts = self.counts()
            meta: dict[str, Any] = {
                "rig": self.rig, "description": self.info.get("description", ""),
                "time_origin": "virtual time of the rig" if self.virtual
                else "ns since the rig was opened", "messages": self.messages,
                "bad_items": self.bad_items,
                "lost": sum(c["lost"] for c in counts.values()),
                "reordered": sum(c["reordered"] for c in counts.values())}
            for s, c in counts.items():
                for k, v in c.items():
                    meta[f"{s}.{k}"] = v
            self.recorder.metadata(METADATA, meta)
            self.recorder.close()
            commit_writing(self._write_to, self.path)
        return counts
