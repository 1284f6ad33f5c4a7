"""Mutants of the dsPID firmware for the tests that must catch them (no tests here).

A mutant is the firmware tree copied to a temporary folder with one textual change, built
there as a node (make -C <copy>/firmware BUILD=<dir> <dir>/nodes/dspid.so) next to a link to
the real engine, so `HIL_BUILD=<dir>` runs it. Each change names the text it replaces, which
must be found exactly once: a mutant that silently stopped applying would pass every test.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# name -> [(file under firmware/, old text, new text)]
MUTANTS = {
    # The capture ISR below the heartbeat's priority: the heartbeat preempts it in the middle
    # of the speed window it hands over (board.h says why they share a level).
    "capture_priority_1": [("dspid/board.h", "#define IPL_CAPTURE 6", "#define IPL_CAPTURE 1")],
    # The main loop's read-and-zero of the odometry accumulator without masking INT0.
    "int0_unmasked_take": [(
        "dspid/heartbeat.c",
        "    IEC0bits.INT0IE = 0;         "
        "/* a pending heartbeat waits in INT0IF for a few cycles */\n"
        "    counts = odometry_take(&heartbeat_odometry);\n"
        "    IEC0bits.INT0IE = 1;\n",
        "    counts = odometry_take(&heartbeat_odometry);\n")],
    # The 32-bit speed constant written by the main loop (an `L` command) without masking the
    # heartbeat ISR that reads it: two 16-bit stores on the chip, an ISR may see half of it.
    "kvel_unmasked_write": [(
        "dspid/heartbeat.c",
        "    IEC0bits.INT0IE = 0;\n"
        "    heartbeat_meter.kvel = kvel;\n"
        "    IEC0bits.INT0IE = 1;\n",
        "    heartbeat_meter.kvel = kvel;\n")],
}


def build_mutant(name: str, where: Path) -> Path:
    """Build mutant `name` under `where`; the folder to use as HIL_BUILD."""
    src = where / "firmware"
    shutil.copytree(REPO / "firmware", src)
    for rel, old, new in MUTANTS[name]:
        path = src / rel
        text = path.read_text()
        if text.count(old) != 1:
            raise AssertionError(f"mutant {name}: {rel} no longer has the text it changes "
                                 f"exactly once; update tests/firmware_mutants.py")
        path.write_text(text.replace(old, new))
    build = where / "build"
    san = os.environ.get("HIL_BUILD", "").rstrip("/").endswith("asan")
    cmd = ["make", "-s", "-C", str(src), f"BUILD={build}", f"ROOT={where}",
           f"-j{os.cpu_count() or 1}", str(build / "nodes" / "dspid.so")]
    if san:
        cmd.insert(3, "SAN=1")
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    engine = REPO / "build" / ("asan" if san else "host") / "engine"
    (build / "engine").symlink_to(engine)
    return build
