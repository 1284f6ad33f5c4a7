"""What a bring-up run leaves behind: its OpenHTF record, a report per board, the database row.

`output_callbacks(out_dir, batch=..., station=..., db_url=...)` gives the OpenHTF output
callbacks the station adds to every slot's test. For each board (dut_id = serial number) they
write into `out_dir/<batch>/`:

* `<serial>_<start ms>.json` — OpenHTF's own JSON record, attachments inlined, written to a
  temporary file and renamed, so a reader never sees half a record;
* `<serial>_<start ms>.html` — the board's report: outcome, the failing phase's message, every
  phase and measurement with its limits and margin, the step response PNG (the attachment
  `step_response.png`) embedded;

and store the run in the station database (`hil.bringup.db`); when the database is locked or
unreachable, the run goes to the spool and the error says so (nothing is lost).
`write_batch_summary(out_dir, batch)` writes `batch_summary.json` and `.html` (boards,
pass/fail, yield) from the batch's records; the station calls it when the batch ends.

The record metadata the station sets (`htf.Test(..., slot=, batch=, station=, target=,
firmware_version=)`) is read from `record.metadata`; batch and station fall back to the
callbacks' own arguments.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import re
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from openhtf.core.test_record import PhaseRecord, TestRecord
from openhtf.output.callbacks import json_factory
from openhtf.util import validators

from hil.bringup import db as station_db
from hil.bringup import verdicts
from hil.file_modes import new_file_mode

#: the attachment a board's report embeds
STEP_RESPONSE = "step_response.png"
#: the batch summary files in `out_dir/<batch>/`
SUMMARY_JSON = "batch_summary.json"
SUMMARY_HTML = "batch_summary.html"

RecordCallback = Callable[[TestRecord], None]

class RecordError(RuntimeError):
    """A record file that cannot be read (corrupt, not an OpenHTF record); names the file."""


def safe_name(text: str) -> str:
    """A serial number as a file-name part: letters, digits, `.-_`; anything else `_`."""
    cleaned = re.sub(r"[^A-Za-z0-9._-]", "_", text).strip(".")
    return cleaned or "unknown"


def check_batch_name(batch: str) -> str:
    """A batch name is a folder name: refuse one with a path separator or nothing in it."""
    if not batch or batch != safe_name(batch):
        raise ValueError(f"batch {batch!r}: use letters, digits, '.', '-' and '_' only "
                         "(it names the records folder)")
    return batch


def record_stem(record: TestRecord) -> str:
    """`<serial>_<start ms>`: the name of a run's JSON record and HTML report."""
    return f"{safe_name(str(record.dut_id or 'unknown'))}_{int(record.start_time_millis or 0)}"


# -- a record as plain data -------------------------------------------------------------------

def _outcome(value: Any) -> str:
    return "UNSET" if value is None else str(getattr(value, "name", value))


def _plain(value: Any) -> float | int | str | None:
    """A measured value as JSON-ready data (numpy scalars to Python numbers)."""
    if value is None or isinstance(value, bool | str):
        return value if not isinstance(value, bool) else int(value)
    if isinstance(value, int):
        return value
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    return number if math.isfinite(number) else str(number)


def _limits(validator_list: list[Any]) -> tuple[float | None, float | None, str]:
    """Low and high limit of a measurement (from its range or numeric equals validator)."""
    low = high = None
    texts = []
    for v in validator_list:
        texts.append(str(v))
        if isinstance(v, validators.RangeValidatorBase):
            low = None if v.minimum is None else float(v.minimum)
            high = None if v.maximum is None else float(v.maximum)
        elif isinstance(v, validators.Equals) and isinstance(v.expected, int | float) \
                and not isinstance(v.expected, bool):
            low = high = float(v.expected)
    return low, high, "; ".join(texts)


def _units(unit: Any) -> str:
    """A measurement's units as shown: the suffix (`mA`), else the name; "" for none
    (OpenHTF's `units.NONE` is named 'None', with no suffix)."""
    if unit is None or (unit.suffix is None and unit.code is None):
        return ""
    return str(unit.suffix or unit.name)


def margin(value: Any, low: float | None, high: float | None) -> float | None:
    """How far a value is inside its limits (negative: outside), in its own units."""
    if not isinstance(value, int | float) or (low is None and high is None):
        return None
    sides = [value - low] if low is not None else []
    if high is not None:
        sides.append(high - value)
    return float(min(sides))


def _phase_message(phase: PhaseRecord, measured: list[dict[str, Any]],
                   diagnoses: list[Any]) -> str:
    result = getattr(phase.result, "phase_result", None)
    exc_val = getattr(result, "exc_val", None)
    parts: list[str] = []
    if exc_val is not None:
        parts.append(f"{type(exc_val).__name__}: {exc_val}")
    for m in measured:
        if m["outcome"] == "FAIL":
            parts.append(f"{m['name']} = {m['value']}{(' ' + m['units']) if m['units'] else ''}"
                         f" outside {m['limits'] or 'its validator'}")
        elif m["outcome"] == "UNSET" and phase.outcome is not None \
                and _outcome(phase.outcome) != "PASS":
            parts.append(f"{m['name']} not measured")
    # the phase keeps its diagnoses' results; their descriptions are the test record's
    results = list(phase.failure_diagnosis_results) + list(phase.diagnosis_results)
    for diag in diagnoses:
        desc = str(getattr(diag, "description", "") or "")
        if getattr(diag, "result", None) in results and desc and desc not in parts:
            parts.append(desc)
    return "; ".join(parts)


def run_from_record(record: TestRecord, *, batch: str, station: str,
                    record_path: Path | None = None) -> dict[str, Any]:
    """A run as plain data: what the database stores, the spool keeps and the report shows."""
    meta = dict(record.metadata or {})
    phases: list[dict[str, Any]] = []
    for phase in record.phases:
        measured = []
        for name, m in phase.measurements.items():
            low, high, text = _limits(list(m.validators))
            value = _plain(m.measured_value.value) if m.measured_value.is_value_set else None
            measured.append({
                "name": name, "value": value,
                "units": _units(m.units),
                "low": low, "high": high, "limits": text, "outcome": _outcome(m.outcome),
                "margin": margin(value, low, high),
            })
        start, end = phase.start_time_millis, phase.end_time_millis
        phases.append({
            "name": phase.name, "outcome": _outcome(phase.outcome),
            "message": _phase_message(phase, measured, list(record.diagnoses)),
            "duration_s": (end - start) / 1000.0 if start and end else None,
            "measurements": measured,
        })
    outcome = _outcome(record.outcome)
    message = ""
    for ph in phases:
        if ph["outcome"] not in ("PASS", "SKIP"):
            message = f"{ph['name']}: {ph['message'] or ph['outcome']}"
            break
    if not message and outcome != "PASS":
        message = "; ".join(f"{d.code}: {d.description}" for d in record.outcome_details)
    slot = meta.get("slot")
    return {
        "serial": str(record.dut_id or "unknown"), "batch": str(meta.get("batch") or batch),
        "station": str(meta.get("station") or station or record.station_id),
        "slot": int(slot) if isinstance(slot, int | str) and str(slot).isdigit() else None,
        "target": None if meta.get("target") is None else str(meta["target"]),
        "firmware_version": None if meta.get("firmware_version") is None
        else str(meta["firmware_version"]),
        "start_ms": int(record.start_time_millis or 0),
        "end_ms": int(record.end_time_millis) if record.end_time_millis else None,
        "outcome": outcome, "message": message,
        "record_path": None if record_path is None else str(record_path),
        "phases": phases,
    }


def step_response_png(record: TestRecord) -> bytes | None:
    """The step response attachment's bytes (the last phase that attached one)."""
    found = None
    for phase in record.phases:
        att = phase.attachments.get(STEP_RESPONSE)
        if att is not None:
            found = att.data
    return found


# -- files --------------------------------------------------------------------------------------

def atomic_write(path: Path, data: bytes) -> None:
    """Write a file through a temporary file in the same folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, new_file_mode())  # mkstemp makes it 0600; a record is ordinary output
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_record(record: TestRecord, path: Path) -> None:
    """OpenHTF's JSON form of the record (attachments inlined, base64), atomically."""
    as_dict = json_factory.convert_test_record_to_json(record, inline_attachments=True)
    text = "".join(json_factory.stream_json(as_dict, indent=1, sort_keys=True))
    atomic_write(path, text.encode("utf-8"))


def load_record(path: Path) -> dict[str, Any]:
    """Read a JSON record back; `RecordError` says which file is not one and what to do."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordError(f"{path}: not a readable JSON record ({exc}); move it out of the "
                          "batch folder (the station database still has the run)") from exc
    if not isinstance(data, dict) or not {"dut_id", "outcome", "phases"} <= data.keys():
        raise RecordError(f"{path}: JSON, but not an OpenHTF test record (needs dut_id, "
                          "outcome, phases); move it out of the batch folder")
    return data


_CSS = """body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #bbb;padding:.25em .6em}
th{background:#eee;text-align:left}.PASS{color:#fff;background:#2a7d2a}
.FAIL,.ERROR,.TIMEOUT,.ABORTED{color:#fff;background:#b02020}.num{text-align:right}
.badge{display:inline-block;padding:.2em .8em;border-radius:.3em;font-weight:bold}
.msg{background:#fdecea;border-left:4px solid #b02020;padding:.5em 1em}img{max-width:100%}"""


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def render_board_html(run: Mapping[str, Any], png: bytes | None) -> str:
    """The board's HTML report (self-contained: CSS inline, the PNG as a data URL)."""
    e = html.escape
    out = [f"<!doctype html><html><head><meta charset='utf-8'><title>{e(run['serial'])} "
           f"{e(run['outcome'])}</title><style>{_CSS}</style></head><body>",
           f"<h1>Board {e(run['serial'])} <span class='badge {e(run['outcome'])}'>"
           f"{e(run['outcome'])}</span></h1>", "<table>"]
    start = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(run["start_ms"] / 1000))
    took = "" if run.get("end_ms") is None else f"{(run['end_ms'] - run['start_ms']) / 1000:.2f} s"
    for label, value in (("batch", run["batch"]), ("station", run["station"]),
                         ("slot", run.get("slot")), ("target", run.get("target")),
                         ("firmware", run.get("firmware_version")), ("started", start),
                         ("took", took)):
        out.append(f"<tr><th>{label}</th><td>{e(_fmt(value))}</td></tr>")
    out.append("</table>")
    if run["message"]:
        out.append(f"<p class='msg'><b>Why it failed:</b> {e(run['message'])}</p>")
    out.append("<h2>Phases</h2><table><tr><th>phase</th><th>outcome</th><th>time (s)</th>"
               "<th>message</th></tr>")
    for ph in run["phases"]:
        out.append(f"<tr><td>{e(ph['name'])}</td><td class='{e(ph['outcome'])}'>"
                   f"{e(ph['outcome'])}</td><td class='num'>{e(_fmt(ph['duration_s']))}</td>"
                   f"<td>{e(ph['message'])}</td></tr>")
    out.append("</table><h2>Measurements</h2><table><tr><th>phase</th><th>measurement</th>"
               "<th>value</th><th>units</th><th>low</th><th>high</th><th>margin</th>"
               "<th>validator</th><th>outcome</th></tr>")
    for ph in run["phases"]:
        for m in ph["measurements"]:
            out.append(
                f"<tr><td>{e(ph['name'])}</td><td>{e(m['name'])}</td>"
                f"<td class='num'>{e(_fmt(m['value']))}</td><td>{e(m['units'])}</td>"
                f"<td class='num'>{e(_fmt(m['low']))}</td>"
                f"<td class='num'>{e(_fmt(m['high']))}</td>"
                f"<td class='num'>{e(_fmt(m['margin']))}</td><td>{e(m['limits'])}</td>"
                f"<td class='{e(m['outcome'])}'>{e(m['outcome'])}</td></tr>")
    out.append("</table>")
    if png:
        data = base64.standard_b64encode(png).decode("ascii")
        out.append(f"<h2>Step response</h2><img alt='step response' "
                   f"src='data:image/png;base64,{data}'>")
    out.append("</body></html>\n")
    return "\n".join(out)


# -- the callbacks ------------------------------------------------------------------------------

def output_callbacks(out_dir: Path, *, batch: str, station: str,
                     db_url: str | None) -> list[RecordCallback]:
    """The callbacks a slot's OpenHTF test gets: files first, then the database.

    `db_url` None: the SQLite file `out_dir/bringup.sqlite`. A database error never loses a
    run: it is spooled (`out_dir/bringup-spool.jsonl`) and the error printed to stderr."""
    out_dir = Path(out_dir)
    check_batch_name(batch)
    url = db_url or station_db.default_url(out_dir)
    holder: dict[str, station_db.StationDB] = {}

    def paths(record: TestRecord) -> tuple[Path, Path]:
        rec_batch = str((record.metadata or {}).get("batch") or batch)
        folder = out_dir / check_batch_name(rec_batch)
        stem = record_stem(record)
        return folder / f"{stem}.json", folder / f"{stem}.html"

    def write_files(record: TestRecord) -> None:
        json_path, html_path = paths(record)
        write_json_record(record, json_path)
        run = run_from_record(record, batch=batch, station=station, record_path=json_path)
        atomic_write(html_path, render_board_html(run, step_response_png(record))
                     .encode("utf-8"))

    def store(record: TestRecord) -> None:
        json_path, _ = paths(record)
        run = run_from_record(record, batch=batch, station=station, record_path=json_path)
        store_or_spool(out_dir, url, run, holder)

    return [write_files, store]


def store_or_spool(out_dir: Path, url: str, run: Mapping[str, Any],
                   holder: dict[str, station_db.StationDB] | None = None) -> bool:
    """Replay the spool, then store the run; on a database error spool it. True: stored.

    Under the records folder's writers' lock (`db.writer_lock`): the slots' threads and
    processes, and a `hil bringup db sync`, take turns, so a replay's rewrite of the spool
    never drops a run another writer spooled meanwhile."""
    with station_db.writer_lock(out_dir):
        return _store_or_spool(out_dir, url, run, {} if holder is None else holder)


def _store_or_spool(out_dir: Path, url: str, run: Mapping[str, Any],
                    holder: dict[str, station_db.StationDB]) -> bool:
    try:
        if "db" not in holder:
            holder["db"] = station_db.StationDB(url)
        db = holder["db"]
        if station_db.spool_path(out_dir).exists():
            try:
                station_db.sync_spool(db, out_dir)
            except station_db.SpoolError as exc:
                print(f"hil bringup: {exc}", file=sys.stderr)
        db.store_run(run)
        return True
    except station_db.DatabaseError as exc:
        spool = station_db.spool_run(out_dir, run)
        db_arg = "" if url == station_db.default_url(out_dir) \
            else f" --db {station_db.describe_url(url)}"
        # stderr only: a log record as well would print it twice on an unconfigured logger
        print(f"hil bringup: board {run['serial']}: not stored in the station database: "
              f"{str(exc).rstrip('.')}. The run is kept in {spool} (and its JSON record); run "
              f"`hil bringup db sync --out {out_dir}{db_arg}` once the database is back.",
              file=sys.stderr, flush=True)
        return False


# -- the batch summary ------------------------------------------------------------------------

def batch_summary(out_dir: Path, batch: str) -> dict[str, Any]:
    """Boards, pass/fail and yield of a batch, from its JSON records (oldest run first)."""
    folder = Path(out_dir) / check_batch_name(batch)
    if not folder.is_dir():
        raise RecordError(f"batch {batch!r}: no records folder {folder}")
    recs = []
    for path in sorted(folder.glob("*.json")):
        if path.name == SUMMARY_JSON:
            continue
        rec = load_record(path)
        recs.append((int(rec.get("start_time_millis") or 0), path, rec))
    recs.sort(key=lambda t: (t[0], t[1].name))
    boards: dict[str, dict[str, Any]] = {}
    outcomes: dict[str, list[str]] = {}
    for _start, path, rec in recs:
        serial = str(rec["dut_id"])
        b = boards.setdefault(serial, {"serial": serial, "runs": 0, "first_outcome": None,
                                       "outcome": None, "last_run": None, "record": None,
                                       "report": None, "slot": None})
        b["runs"] += 1
        b["last_run"] = str(rec["outcome"])
        b["record"] = path.name
        b["report"] = path.with_suffix(".html").name
        b["slot"] = (rec.get("metadata") or {}).get("slot")
        outcomes.setdefault(serial, []).append(str(rec["outcome"]))
    for serial, b in boards.items():
        # the first and last verdicts (an aborted or errored run judges no board)
        b["first_outcome"], b["outcome"] = verdicts.first_and_last(outcomes[serial])
    return {"batch": batch, "runs": len(recs), **verdicts.yields(outcomes.values()),
            "board_list": sorted(boards.values(), key=lambda b: b["serial"])}


def write_batch_summary(out_dir: Path, batch: str) -> tuple[Path, Path]:
    """Write `batch_summary.json` and `batch_summary.html` in `out_dir/<batch>/`."""
    summary = batch_summary(out_dir, batch)
    folder = Path(out_dir) / batch
    json_path, html_path = folder / SUMMARY_JSON, folder / SUMMARY_HTML
    atomic_write(json_path, (json.dumps(summary, indent=1) + "\n").encode("utf-8"))
    e = html.escape
    pct = "n/a" if summary["yield"] is None else f"{100 * summary['yield']:.1f} %"
    fpy = "n/a" if summary["first_pass_yield"] is None \
        else f"{100 * summary['first_pass_yield']:.1f} %"
    rows = "\n".join(
        f"<tr><td><a href='{e(b['report'])}'>{e(b['serial'])}</a></td>"
        f"<td class='num'>{e(_fmt(b['slot']))}</td><td class='num'>{b['runs']}</td>"
        f"<td class='{e(b['first_outcome'] or b['last_run'])}'>"
        f"{e(b['first_outcome'] or '-')}</td>"
        f"<td class='{e(b['outcome'] or b['last_run'])}'>"
        f"{e(b['outcome'] or 'no verdict (' + b['last_run'] + ')')}</td></tr>"
        for b in summary["board_list"])
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>Batch {e(batch)}</title>"
            f"<style>{_CSS}</style></head><body><h1>Batch {e(batch)}</h1>"
            f"<p>{summary['boards']} boards judged, {summary['passed']} passed, "
            f"{summary['failed']} failed: yield {pct}, first-pass yield {fpy} "
            f"({summary['runs']} runs; apart: {summary['aborted_runs']} aborted, "
            f"{summary['error_runs']} ended by a station error, {summary['unjudged']} "
            "board(s) with no verdict yet)</p>"
            "<table><tr><th>serial</th><th>slot</th><th>runs</th><th>first</th>"
            f"<th>last</th></tr>\n{rows}\n</table></body></html>\n")
    atomic_write(html_path, page.encode("utf-8"))
    return json_path, html_path
