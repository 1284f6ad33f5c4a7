"""Real OpenHTF tests that make bring-up records for the records/db/report tests.

`run_board` executes a small OpenHTF test shaped as the station's: a supply measurement with
limits, a firmware version, a step response with a PNG attachment and limits on rise time and
overshoot, an optional phase that raises; the record metadata the station sets (slot, batch,
station, target, firmware version), dut_id = serial. The callbacks get the real TestRecord.
"""

from __future__ import annotations

import io
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import openhtf as htf
from openhtf.core.test_record import TestRecord
from openhtf.util import units

LIMITS = {"vbus": (11.4, 12.6), "rise_ms": (None, 120.0), "overshoot_pct": (0.0, 10.0)}


def step_png(seed: int) -> bytes:
    """A small real PNG (matplotlib, Agg): a step response curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1.2), dpi=50)
    ax.plot([0, 1, 2, 3, 4], [0, 0.6 + seed % 3 * 0.1, 1.05, 1.0, 1.0])
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def run_board(serial: str, *, vbus: float = 12.0, rise_ms: float = 80.0,
              overshoot_pct: float = 5.0, fail_with: str | None = None, slot: int = 0,
              batch: str = "B1", station: str = "st-1", firmware: str = "dsPID 1.4",
              callbacks: list[Callable[[TestRecord], None]] | None = None,
              png: bytes | None = None) -> TestRecord:
    """Run one board's OpenHTF test; returns its TestRecord (after the callbacks ran)."""
    got: list[TestRecord] = []

    @htf.measures(htf.Measurement("vbus").in_range(*LIMITS["vbus"]).with_units(units.VOLT))
    @htf.measures(htf.Measurement("firmware").equals(firmware))
    def power_and_identity(test: Any) -> None:
        test.measurements.vbus = vbus
        test.measurements.firmware = firmware

    @htf.measures(htf.Measurement("rise_ms").in_range(maximum=LIMITS["rise_ms"][1])
                  .with_units(units.MILLISECOND))
    @htf.measures(htf.Measurement("overshoot_pct").in_range(*LIMITS["overshoot_pct"])
                  .with_units(units.PERCENT))
    def step_response(test: Any) -> None:
        test.measurements.rise_ms = rise_ms
        test.measurements.overshoot_pct = overshoot_pct
        test.attach("step_response.png", png if png is not None else step_png(slot),
                    "image/png")

    def encoder_check(test: Any) -> None:
        if fail_with is not None:
            raise RuntimeError(fail_with)

    test = htf.Test(power_and_identity, step_response, encoder_check, test_name="bringup",
                    slot=slot, batch=batch, station=station, target=f"sim:{slot}",
                    firmware_version=firmware)
    test.add_output_callbacks(*(callbacks or []), got.append)
    test.execute(test_start=lambda: serial)
    return got[0]


# -- a private PostgreSQL server for the database tests --------------------------------------

def postgres_bin() -> Path | None:
    """The folder of Debian's PostgreSQL programs (initdb, pg_ctl), newest version first."""
    found = sorted(Path("/usr/lib/postgresql").glob("*/bin/initdb"),
                   key=lambda p: int(p.parent.parent.name) if p.parent.parent.name.isdigit()
                   else 0, reverse=True)
    return found[0].parent if found else None


@contextmanager
def private_postgres() -> Iterator[str]:
    """Start a throw-away PostgreSQL server on a unix socket; yields its SQLAlchemy URL.

    initdb into a fresh temporary folder, pg_ctl start with TCP off (listen_addresses empty:
    nothing on the network), fsync off. As root, the server runs as the `postgres` user
    (PostgreSQL refuses to run as root). Stopped and removed afterwards."""
    bindir = postgres_bin()
    if bindir is None:
        raise FileNotFoundError("no /usr/lib/postgresql/*/bin/initdb")
    base = Path(tempfile.mkdtemp(prefix="hil-pg-"))
    data = base / "data"
    prefix: list[str] = []
    if os.geteuid() == 0:
        pw = pwd.getpwnam("postgres")
        os.chown(base, pw.pw_uid, pw.pw_gid)
        prefix = ["runuser", "-u", "postgres", "--"]
    with socket.socket() as s:  # a free number for the socket file's name
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "LC_ALL": "C"}

    def run(*cmd: str) -> None:
        subprocess.run(prefix + list(cmd), check=True, env=env, cwd=base,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)

    try:
        run(str(bindir / "initdb"), "-D", str(data), "-A", "trust", "-U", "postgres",
            "-E", "UTF8", "--no-sync")
        run(str(bindir / "pg_ctl"), "-D", str(data), "-l", str(base / "log"), "-w", "-t", "30",
            "-o", f"-k {base} -p {port} -c listen_addresses='' -c fsync=off", "start")
        try:
            yield f"postgresql+psycopg://postgres@/postgres?host={base}&port={port}"
        finally:
            run(str(bindir / "pg_ctl"), "-D", str(data), "-m", "immediate", "-w", "stop")
    finally:
        shutil.rmtree(base, ignore_errors=True)
