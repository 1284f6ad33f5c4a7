"""What quality engineers ask of the station database (docs/bringup.md, "Report").

`build_report(db, batch=None)` reads the runs and answers: the yield of each batch (boards
whose last run passed) and its first-pass yield (boards whose *first* run passed: a serial
tested twice counts by its first outcome), the yield of each phase, the distribution of each
numeric measurement with Cp/Cpk against its limits, and the boards that failed with why.
`write_histograms` draws one PNG per measurement with its limits (matplotlib, Agg).
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

from sqlalchemy import select

from hil.bringup import db as station_db
from hil.bringup import verdicts


class ReportError(RuntimeError):
    """The report cannot be made as asked (unknown batch, empty database); says why."""


def capability(values: list[float], low: float | None, high: float | None) -> dict[str, Any]:
    """n, mean, sample standard deviation, min, max, and Cp/Cpk against the limits.

    Cp = (high - low) / 6σ needs both limits; Cpk = min(high - mean, mean - low) / 3σ uses the
    limits there are (a one-sided limit gives Cpu or Cpl). Both are None with fewer than two
    values or no spread."""
    n = len(values)
    mean = sum(values) / n if n else None
    sigma = (math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
             if n >= 2 and mean is not None else None)
    if sigma is not None and max(values) == min(values):
        sigma = 0.0  # equal values: no spread (not the rounding of their float mean)
    cp = cpk = None
    if sigma and mean is not None:
        if low is not None and high is not None:
            cp = (high - low) / (6 * sigma)
        sides = []
        if high is not None:
            sides.append((high - mean) / (3 * sigma))
        if low is not None:
            sides.append((mean - low) / (3 * sigma))
        cpk = min(sides) if sides else None
    return {"n": n, "mean": mean, "std": sigma, "min": min(values) if values else None,
            "max": max(values) if values else None, "low": low, "high": high,
            "cp": cp, "cpk": cpk}


def _batch_names(conn: Any) -> list[str]:
    return [r[0] for r in conn.execute(select(station_db.batches.c.name)
                                       .order_by(station_db.batches.c.name))]


def build_report(db: station_db.StationDB, batch: str | None = None) -> dict[str, Any]:
    """The whole report as plain data (what `--json` prints)."""
    b, r, p, m = (station_db.batches, station_db.runs, station_db.phases,
                  station_db.measurements)
    db.ensure_schema()
    with db.engine.connect() as conn:
        names = _batch_names(conn)
        if batch is not None and batch not in names:
            known = ", ".join(names) if names else "none yet"
            raise ReportError(f"batch {batch!r} is not in the station database "
                              f"{station_db.describe_url(db.url)} (batches there: {known})")
        q = (select(r.c.id, b.c.name, r.c.dut_serial, r.c.slot, r.c.station,
                    r.c.firmware_version, r.c.start_ms, r.c.outcome, r.c.message,
                    r.c.record_path)
             .join(b, r.c.batch_id == b.c.id).order_by(r.c.start_ms, r.c.id))
        if batch is not None:
            q = q.where(b.c.name == batch)
        run_rows = [dict(row._mapping) for row in conn.execute(q)]
        ids = [row["id"] for row in run_rows]
        phase_rows: list[dict[str, Any]] = []
        meas_rows: list[dict[str, Any]] = []
        for chunk in (ids[i:i + 500] for i in range(0, len(ids), 500)):
            phase_rows += [dict(x._mapping) for x in conn.execute(
                select(p.c.run_id, p.c.seq, p.c.name, p.c.outcome, p.c.message,
                       p.c.duration_s).where(p.c.run_id.in_(chunk)))]
            meas_rows += [dict(x._mapping) for x in conn.execute(
                select(m.c.run_id, m.c.name, m.c.value, m.c.units, m.c.low, m.c.high,
                       m.c.outcome).where(m.c.run_id.in_(chunk)).order_by(m.c.id))]
    if not run_rows:
        raise ReportError(f"the station database {station_db.describe_url(db.url)} has no "
                          "runs yet; run `hil bringup run` (or `hil bringup db sync` to store "
                          "spooled runs) first")

    # boards: first and last run of each (batch, serial)
    boards: dict[tuple[str, str], dict[str, Any]] = {}
    for row in run_rows:
        key = (row["name"], row["dut_serial"])
        entry = boards.setdefault(key, {"batch": row["name"], "serial": row["dut_serial"],
                                        "runs": 0, "first": row, "last": row,
                                        "outcomes": []})
        entry["runs"] += 1
        entry["last"] = row
        entry["outcomes"].append(row["outcome"])
    batches_out = []
    for name in sorted({k[0] for k in boards}):
        mine = [e for k, e in boards.items() if k[0] == name]
        batches_out.append({"batch": name, "runs": sum(e["runs"] for e in mine),
                            **verdicts.yields(e["outcomes"] for e in mine)})

    # phases: of the runs that ran a phase, how many passed it
    by_phase: dict[str, dict[str, Any]] = {}
    for ph in sorted(phase_rows, key=lambda x: x["seq"]):
        e = by_phase.setdefault(ph["name"], {"phase": ph["name"], "runs": 0, "passed": 0,
                                             "failed": 0, "order": ph["seq"]})
        e["runs"] += 1
        if ph["outcome"] == "PASS":
            e["passed"] += 1
        elif ph["outcome"] != "SKIP":
            e["failed"] += 1
    phases_out = []
    for e in sorted(by_phase.values(), key=lambda x: (x["order"], x["phase"])):
        e.pop("order")
        e["yield"] = e["passed"] / e["runs"] if e["runs"] else None
        phases_out.append(e)

    # measurements: numeric values, the limits of the latest run
    values: dict[str, list[float]] = defaultdict(list)
    limits: dict[str, tuple[float | None, float | None, str]] = {}
    fails: dict[str, int] = defaultdict(int)
    for row in meas_rows:
        if row["value"] is None:
            continue
        values[row["name"]].append(float(row["value"]))
        limits[row["name"]] = (row["low"], row["high"], row["units"] or "")
        fails[row["name"]] += row["outcome"] == "FAIL"
    meas_out = []
    for name in sorted(values):
        low, high, units = limits[name]
        cap = capability(values[name], low, high)
        meas_out.append({"measurement": name, "units": units, "failed": fails[name], **cap,
                         "values": values[name]})

    # failed boards: the last run did not pass
    phases_by_run: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for ph in phase_rows:
        phases_by_run[ph["run_id"]].append(ph)
    failed_out = []
    for e in sorted(boards.values(), key=lambda x: (x["batch"], x["serial"])):
        last = e["last"]
        if verdicts.first_and_last(e["outcomes"])[1] == "PASS":
            continue  # its last verdict passed (an aborted retest after it judges nothing)
        bad = sorted((ph for ph in phases_by_run[last["id"]]
                      if ph["outcome"] not in ("PASS", "SKIP")), key=lambda x: x["seq"])
        failed_out.append({"batch": e["batch"], "serial": e["serial"], "runs": e["runs"],
                           "outcome": last["outcome"], "station": last["station"],
                           "slot": last["slot"],
                           "phase": bad[0]["name"] if bad else None,
                           "why": last["message"], "record": last["record_path"]})
    return {"database": station_db.describe_url(db.url), "batch": batch,
            "batches": batches_out, "phases": phases_out, "measurements": meas_out,
            "failed_boards": failed_out}


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} %"


def _num(x: float | None) -> str:
    if x is None:
        return "n/a"
    if float(x).is_integer() and abs(x) < 1e9:
        return str(int(x))  # a code or a count: 10000, not 1e+04
    return f"{x:.4g}"


def format_text(report: dict[str, Any]) -> str:
    """The report as the terminal shows it."""
    out = [f"station database: {report['database']}"
           + (f"   batch: {report['batch']}" if report["batch"] else "")]
    out.append("\nyield per batch")
    out.append(f"  {'batch':<16} {'boards':>6} {'runs':>5} {'pass':>5} {'fail':>5} "
               f"{'yield':>8} {'first-pass':>10}")
    for b in report["batches"]:
        out.append(f"  {b['batch']:<16} {b['boards']:>6} {b['runs']:>5} {b['passed']:>5} "
                   f"{b['failed']:>5} {_pct(b['yield']):>8} {_pct(b['first_pass_yield']):>10}")
    out.append("\nyield per phase (runs that ran it)")
    pw = max([32] + [len(ph["phase"]) for ph in report["phases"]])
    for ph in report["phases"]:
        out.append(f"  {ph['phase']:<{pw}} {ph['passed']:>4}/{ph['runs']:<4} "
                   f"{_pct(ph['yield']):>8}")
    out.append("\nmeasurements")
    nw = max([24] + [len(m["measurement"]) for m in report["measurements"]])
    uw = max([6] + [len(m["units"] or "") for m in report["measurements"]])
    out.append(f"  {'name':<{nw}} {'units':<{uw}} {'n':>4} {'mean':>9} {'std':>9} {'low':>8} "
               f"{'high':>8} {'Cp':>7} {'Cpk':>7} {'fail':>4}")
    for m in report["measurements"]:
        out.append(f"  {m['measurement']:<{nw}} {m['units'] or '':<{uw}} {m['n']:>4} "
                   f"{_num(m['mean']):>9} {_num(m['std']):>9} {_num(m['low']):>8} "
                   f"{_num(m['high']):>8} {_num(m['cp']):>7} {_num(m['cpk']):>7} "
                   f"{m['failed']:>4}")
    out.append(f"\nfailed boards: {len(report['failed_boards'])}")
    for f in report["failed_boards"]:
        out.append(f"  {f['batch']} {f['serial']} ({f['outcome']}, slot {f['slot']}, "
                   f"{f['runs']} run{'s' if f['runs'] != 1 else ''}): {f['why']}")
    if "plots" in report:
        out.append(f"\nhistograms: {report['plots']}")
    return "\n".join(out) + "\n"


def write_histograms(report: dict[str, Any], folder: Path) -> list[Path]:
    """One PNG per measurement: its histogram with the limits and the mean drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for m in report["measurements"]:
        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=90)
        vals = m["values"]
        edges = [x for x in (m["low"], m["high"]) if x is not None] + vals
        span = (max(edges) - min(edges)) or 1.0
        # bins as wide as the data's spread asks, laid over the whole axis (limits included)
        width = ((max(vals) - min(vals)) or span / 10) / max(5, min(30, 2 * math.isqrt(len(vals))))
        lo, hi = min(edges) - 0.05 * span, max(edges) + 0.05 * span
        count = min(400, max(1, math.ceil((hi - lo) / width)))
        ax.hist(vals, bins=[lo + i * (hi - lo) / count for i in range(count + 1)],
                color="#4a78b0")
        for x, label in ((m["low"], "low"), (m["high"], "high")):
            if x is not None:
                ax.axvline(x, color="#b02020", linewidth=2, label=f"{label} limit {x:g}")
        if m["mean"] is not None:
            ax.axvline(m["mean"], color="#222", linestyle="--", label=f"mean {m['mean']:.4g}")
        unit = f" ({m['units']})" if m["units"] else ""
        ax.set_title(f"{m['measurement']}: n={m['n']}, Cp {_num(m['cp'])}, "
                     f"Cpk {_num(m['cpk'])}")
        ax.set_xlabel(f"{m['measurement']}{unit}")
        ax.set_ylabel("boards")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = folder / f"{re.sub(r'[^A-Za-z0-9._-]', '_', m['measurement'])}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    return written
