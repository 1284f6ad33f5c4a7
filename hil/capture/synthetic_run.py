"""A synthetic but plausible recording, made without the simulator: for docs, tests and benches.

Two motor controllers ("1" right, "2" left) on the MC bus follow a 100 -> 600 -> 100 mm/s step
(the seed's Photo 2 test, scaled into the `W` range) through an acceleration-limited ramp and a
first-order wheel; the supervisor polls `A` every 10 ms, reads the version and the status; one
corrupted packet (bad checksum, two stray bytes) lights LED2 until `e` is read. On the
telemetry bus the supervisor reports its pose every 100 ms and, at the end, the field map row
by row. Every packet is encoded here from the catalogue's field layout, bytes at 57600 baud.
Deterministic for a given seed.
"""

from __future__ import annotations

import math
import random
import struct
from pathlib import Path

from hil import pins
from hil.capture.recorder import Recorder
from hil.odometry import mm_per_count
from protocol import BYTE_NS as PROTOCOL_BYTE_NS
from protocol.catalog import default as catalog
from protocol.directions import REPLY, REQUEST

NS = 1_000_000_000
BYTE_NS = int(PROTOCOL_BYTE_NS)  # one 8N1 character at the catalogue's baud, whole ns
MM_PER_COUNT = mm_per_count("rino")
AXLE_MM = 185.2


def packet(node_id: str, cmd: str, data: bytes = b"") -> bytes:
    """'@' ID Cmd CmdLen Data Checksum."""
    body = bytes([catalog().header, ord(node_id), ord(cmd), len(data) + 1]) + data
    return body + bytes([sum(body) & 0xFF])


class _Wheel:
    """Ramp (accel 1500 mm/s^2, decel 3000 mm/s^2) then a first-order lag (tau 60 ms)."""

    def __init__(self, gain: float) -> None:
        self.setpoint = 0.0
        self.ramp = 0.0
        self.speed = 0.0
        self.counts = 0.0
        self.unread = 0
        self.gain = gain

    def step(self, dt: float) -> None:
        err = self.setpoint - self.ramp
        rate = 1500.0 if abs(self.setpoint) > abs(self.ramp) else 3000.0
        self.ramp += max(-rate * dt, min(rate * dt, err))
        self.speed += (self.gain * self.ramp - self.speed) * dt / 0.060
        before = int(self.counts)
        self.counts += self.speed * dt / MM_PER_COUNT
        self.unread += int(self.counts) - before

    @property
    def duty(self) -> float:
        return 0.5 + max(-0.5, min(0.5, self.ramp / 1400.0))

    @property
    def current_ma(self) -> float:
        return 40.0 + abs(self.speed) * 0.9 + 600.0 * abs(self.ramp - self.speed) / 100.0


def write(path: str | Path, *, seed: int = 1, duration_s: float = 3.0) -> Path:
    """Write the synthetic recording to `path`; returns the path."""
    rng = random.Random(seed)
    wheels = {"1": _Wheel(1.0), "2": _Wheel(0.9)}  # the left wheel slower: the robot curves left
    x = y = theta = 0.0
    visits = [[0] * 50 for _ in range(50)]
    status = {"1": 0, "2": 0}
    meta = {"target": "synthetic", "seed": seed, "firmware_version": "dsPID 1.0 (synthetic)"}
    with Recorder(path, metadata=meta, clock="virtual") as rec:
        rec.declare_bus("mc", "mc")
        rec.declare_bus("telemetry", "supervisor")
        rec.log(0, "synthetic run start", name="harness")
        steps = int(duration_s * 1000)
        for ms in range(steps):
            t = ms * 1_000_000
            for w in wheels.values():
                w.step(0.001)
            if ms == 50:
                for nid in wheels:
                    rec.raw("mc", REQUEST, t, packet(nid, "R"))
                    rec.raw("mc", REPLY, t + 600_000, packet(nid, "R", b"dsPID 1.0"))
            for when, speed in ((100, 100), (1000, 600), (2000, 100)):
                if ms == when:
                    for nid, w in wheels.items():
                        w.setpoint = speed
                        rec.raw("mc", REQUEST, t, packet(nid, "W", struct.pack(">h", speed)))
            if ms % 10 == 0:
                for k, (nid, w) in enumerate(wheels.items()):
                    tq = t + k * 4_000_000
                    rec.raw("mc", REQUEST, tq, packet(nid, "A"))
                    noise = rng.gauss(0.0, 3.0)
                    reply = packet(
                        nid,
                        "A",
                        struct.pack(">hhi", round(w.speed + noise), round(w.current_ma), w.unread),
                    )
                    w.unread = 0
                    rec.raw("mc", REPLY, tq + (5 + len(reply)) * BYTE_NS, reply)
                    rec.plant(t, f"mc{nid}", speed_mm_s=w.speed, current_ma=w.current_ma)
                    rec.debug_vars(
                        t,
                        f"mc{nid}",
                        {"speed_ref": w.setpoint, "ramp": round(w.ramp), "status": status[nid]},
                    )
                vr, vl = wheels["1"].speed, wheels["2"].speed
                ds, dth = (vr + vl) / 2 * 0.010, (vr - vl) / AXLE_MM * 0.010
                x += ds * math.cos(theta + dth / 2)
                y += ds * math.sin(theta + dth / 2)
                theta += dth
                rec.pose(t, x, y, math.degrees(theta))
                cx, cy = (int(x // 100) + 50) % 50, (int(y // 100) + 50) % 50
                visits[cy][cx] = min(10, visits[cy][cx] + 1)
            for nid, w in wheels.items():
                rec.pwm(t, f"mc{nid}", w.duty, pdc=round(w.duty * 2 * 1473))
            phase = ms % 1000
            if phase in (0, 200):
                for nid in wheels:
                    rec.pin(t, f"mc{nid}", pins.LED1, 1 if phase == 0 else 0)
            if ms == 1505:
                bad = bytearray(packet("1", "W", struct.pack(">h", 600)))
                bad[-1] ^= 0x5A
                rec.raw("mc", REQUEST, t + 300_000, b"\x00\xff" + bytes(bad))
                status["1"] = -1
                rec.pin(t + 300_000 + len(bad) * BYTE_NS, "mc1", pins.LED2, 1)
                rec.log(t + 300_000, "mc1: checksum error, LED2 on", level="warning", name="mc1")
            if ms == 1708:
                rec.raw("mc", REQUEST, t, packet("1", "e"))
                rec.raw(
                    "mc", REPLY, t + 1_000_000, packet("1", "e", struct.pack(">h", status["1"]))
                )
                status["1"] = 0
                rec.pin(t + 1_000_000, "mc1", pins.LED2, 0)
            if ms % 100 == 50:
                rec.raw("telemetry", REQUEST, t, packet("0", "A"))
                reply = packet(
                    "0",
                    "A",
                    struct.pack(
                        ">hhhhhB",
                        round((wheels["1"].speed + wheels["2"].speed) / 2),
                        round(wheels["1"].current_ma + wheels["2"].current_ma),
                        round(x),
                        round(y),
                        round(math.degrees(theta) * 10),
                        rng.randrange(40, 60),
                    ),
                )
                rec.raw("telemetry", REPLY, t + 2_000_000, reply)
        t_end = steps * 1_000_000
        for r in range(50):
            tr = t_end + r * 8_000_000
            rec.raw("telemetry", REQUEST, tr, packet("0", "$", bytes([r])))
            cells = bytes(visits[r][2 * i] | (visits[r][2 * i + 1] << 4) for i in range(25))
            rec.raw(
                "telemetry", REPLY, tr + 6_000_000, packet("0", "$", bytes([r, 25, 25]) + cells)
            )
        rec.verdict(t_end + 400_000_000, "step_response", "pass", "synthetic data")
        rec.log(t_end + 400_000_000, "synthetic run end", name="harness")
    return Path(path)


def main(argv: list[str] | None = None) -> int:
    """`python -m hil.capture.synthetic_run OUT.mcap [--seed N] [--seconds S]`."""
    import argparse

    ap = argparse.ArgumentParser(
        prog="python -m hil.capture.synthetic_run", description=__doc__.split("\n")[0]
    )
    ap.add_argument("output", metavar="OUT.mcap")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=3.0)
    args = ap.parse_args(argv)
    write(args.output, seed=args.seed, duration_s=args.seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
