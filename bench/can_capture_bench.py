"""`hil capture --can` throughput: frames recorded per second through python-can's Notifier.

    .venv/bin/python bench/can_capture_bench.py [--packets 20000] [--foreign 1]

A sender thread sends `A` replies of node '1' (13 bytes: two frames each) through
CanByteTransport on python-can's `virtual` bus as fast as it can, with `--foreign` frames of
other identifiers after each packet (the bus filters must drop them); the capture (CanCapture
and record(), what `hil capture --can` runs) records them. Prints frames sent and recorded,
packets decoded, and the process's CPU time per recorded frame. The virtual bus is
in-process, so sender, python-can's reader and the recorder share one interpreter: the figures
bound what the capture's Python side costs, not what a SocketCAN adapter delivers.
"""

from __future__ import annotations

import argparse
import json
import os
import struct
import sys
import tempfile
import threading
import time
from pathlib import Path

import can
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hil.can import mapping  # noqa: E402
from hil.can.capture import CanCapture, CanSpec  # noqa: E402
from hil.can.transport import CanByteTransport  # noqa: E402
from hil.capture.serial_capture import record  # noqa: E402
from protocol.packet import Packet  # noqa: E402


def main() -> int:
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--packets", type=int, default=20000)
    ap.add_argument("--foreign", type=int, default=1, help="foreign frames after each packet")
    args = ap.parse_args()
    channel = f"bench_{os.getpid()}"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "can.mcap"
        cap = CanCapture([CanSpec("virtual", channel)])
        stop = threading.Event()
        sent = {"frames": 0, "seconds": 0.0}

        def sender() -> None:
            bus = can.Bus(interface="virtual", channel=channel)
            node = CanByteTransport(bus, "1", role="node")
            while not path.exists():
                time.sleep(0.001)
            t0 = time.perf_counter()
            other = can.Message(arbitration_id=0x123, data=b"\x00" * 8, is_extended_id=False)
            for k in range(args.packets):
                pkt = Packet("1", "A", struct.pack(">hhi", k % 1000, 100, k)).encode()
                node.send(pkt)
                sent["frames"] += len(mapping.segment(pkt))
                for _ in range(args.foreign):
                    bus.send(other)
            sent["seconds"] = time.perf_counter() - t0
            bus.shutdown()
            time.sleep(0.2)
            stop.set()

        th = threading.Thread(target=sender)
        cpu0 = time.process_time()
        th.start()
        done = record(cap, str(path), {"target": "can"}, stop=stop)
        cpu = time.process_time() - cpu0
        th.join()
        frames = packets = 0
        with open(path, "rb") as f:
            for _s, c, m in make_reader(f).iter_messages():
                if c.topic.startswith("/can/"):
                    frames += 1
                    assert json.loads(m.data)["arbitration_id"] == 0x611
                elif c.topic.endswith("/read_all"):
                    packets += 1
        print(f"sent      {sent['frames']} frames of the mapping + "
              f"{args.packets * args.foreign} foreign, in {sent['seconds']:.2f} s "
              f"({(sent['frames'] + args.packets * args.foreign) / sent['seconds']:.0f} frames/s)")
        print(f"recorded  {frames} frames ({sent['frames'] - frames} lost), {packets} packets "
              f"decoded, file {path.stat().st_size / 1024:.0f} KiB, {done.chunks} chunks")
        print(f"cpu       {cpu:.2f} s for the whole process: {cpu / max(frames, 1) * 1e6:.1f} "
              "us per recorded frame (sender and reader included)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
