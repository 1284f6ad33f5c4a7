"""The station database: every bring-up run, its phases and measurements (docs/bringup.md).

SQLAlchemy Core over SQLite by default (`out_dir/bringup.sqlite`, nothing to install) or
PostgreSQL by URL (`postgresql+psycopg://user@host/db`) for a factory with many stations.

A run goes in as one transaction: its batch, the run row, its phases and measurements, all or
nothing. A database that is locked (SQLite busy) or unreachable is tried again a bounded number
of times; then the run is appended to a spool file (JSON lines, next to the records) that
`hil bringup db sync`, or the next run stored, replays. A run is keyed by (station, serial,
start time), so replaying one that did get in is harmless.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import (
    BigInteger,
    Column,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
    create_engine,
    event,
    insert,
    select,
)
from sqlalchemy.engine import Connection, CursorResult, Engine, make_url
from sqlalchemy.exc import ArgumentError, IntegrityError, OperationalError

#: the database file's name in the records folder
SQLITE_NAME = "bringup.sqlite"
#: the spool file's name in the records folder
SPOOL_NAME = "bringup-spool.jsonl"

#: bounded tries of one write, the first wait between them (doubling), SQLite's busy wait
RETRIES = 3
RETRY_DELAY_S = 0.2
BUSY_TIMEOUT_S = 1.0
#: how long to wait for a PostgreSQL server to answer (unless the URL says connect_timeout)
CONNECT_TIMEOUT_S = 5

metadata = MetaData()

batches = Table(
    "batches", metadata,
    Column("id", Integer, primary_key=True),
    Column("name", String(200), nullable=False, unique=True),
    Column("created", DateTime(timezone=True), nullable=False),
)

runs = Table(
    "runs", metadata,
    Column("id", Integer, primary_key=True),
    Column("batch_id", Integer, ForeignKey("batches.id"), nullable=False, index=True),
    Column("dut_serial", String(200), nullable=False, index=True),
    Column("slot", Integer),
    Column("station", String(200), nullable=False),
    Column("target", String(500)),
    Column("firmware_version", String(200)),
    Column("start", DateTime(timezone=True), nullable=False),
    Column("end", DateTime(timezone=True)),
    Column("start_ms", BigInteger, nullable=False),
    Column("outcome", String(40), nullable=False),
    Column("message", Text, nullable=False, default=""),
    Column("record_path", Text),
    UniqueConstraint("station", "dut_serial", "start_ms", name="uq_run"),
)

phases = Table(
    "phases", metadata,
    Column("id", Integer, primary_key=True),
    Column("run_id", Integer, ForeignKey("runs.id", ondelete="CASCADE"), nullable=False,
           index=True),
    Column("seq", Integer, nullable=False),
    Column("name", String(300), nullable=False),
    Column("outcome", String(40), nullable=False),
    Column("message", Text, nullable=False, default=""),
    Column("duration_s", Float),
)

measurements = Table(
    "measurements", metadata,
    Column("id", Integer, primary_key=True),
    Column("phase_id", Integer, ForeignKey("phases.id", ondelete="CASCADE"), nullable=False,
           index=True),
    Column("run_id", Integer, ForeignKey("runs.id", ondelete="CASCADE"), nullable=False,
           index=True),
    Column("name", String(300), nullable=False, index=True),
    Column("value", Float),
    Column("value_text", Text),
    Column("units", String(60), nullable=False, default=""),
    Column("low", Float),
    Column("high", Float),
    Column("outcome", String(40), nullable=False),
)


class DatabaseError(RuntimeError):
    """The station database cannot be used (bad URL, unreachable, locked); says what to do."""


class SpoolError(RuntimeError):
    """The spool file cannot be read back (a line is not a run); names the file and line."""


def default_url(out_dir: Path) -> str:
    """The SQLite database next to the records: `out_dir/bringup.sqlite`."""
    return f"sqlite:///{(Path(out_dir) / SQLITE_NAME).resolve()}"


def _dt(ms: int | None) -> datetime | None:
    return None if ms is None else datetime.fromtimestamp(ms / 1000.0, tz=UTC)


def describe_url(url: str) -> str:
    """The URL without its password, for messages."""
    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:
        return url


class StationDB:
    """One station database. `store_run` is the only writer; the report reads `engine`.

    `retries` bounded attempts `retry_delay_s` apart (doubling; defaults: the module's
    RETRIES, RETRY_DELAY_S) are made when the database is
    locked or cannot be reached; then `DatabaseError` says what happened."""

    def __init__(self, url: str, *, retries: int | None = None,
                 retry_delay_s: float | None = None, busy_timeout_s: float | None = None,
                 connect_timeout_s: int | None = None) -> None:
        self.url = url
        self.retries = max(1, RETRIES if retries is None else retries)
        self.retry_delay_s = RETRY_DELAY_S if retry_delay_s is None else retry_delay_s
        busy_timeout_s = BUSY_TIMEOUT_S if busy_timeout_s is None else busy_timeout_s
        connect_timeout_s = CONNECT_TIMEOUT_S if connect_timeout_s is None \
            else connect_timeout_s
        try:
            parsed = make_url(url)
        except ArgumentError as exc:
            raise DatabaseError(
                f"station database URL {url!r} is not a database URL ({exc}); give "
                "sqlite:///path/bringup.sqlite or postgresql+psycopg://user@host/dbname"
            ) from exc
        connect_args: dict[str, Any] = {}
        if parsed.get_backend_name() == "sqlite":
            connect_args["timeout"] = busy_timeout_s
            if parsed.database and parsed.database != ":memory:":
                Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        elif parsed.get_backend_name() == "postgresql" and "connect_timeout" not in parsed.query:
            connect_args["connect_timeout"] = connect_timeout_s
        try:
            self.engine: Engine = create_engine(url, connect_args=connect_args,
                                                pool_pre_ping=True)
        except (ArgumentError, ImportError) as exc:
            raise DatabaseError(f"station database {describe_url(url)}: {exc}") from exc
        if parsed.get_backend_name() == "sqlite":
            event.listen(self.engine, "connect", _sqlite_pragmas)
        self._schema_ready = False

    def close(self) -> None:
        """Release the connections."""
        self.engine.dispose()

    def _retry(self, what: str, fn: Callable[[], Any]) -> Any:
        delay = self.retry_delay_s
        last: Exception | None = None
        for attempt in range(self.retries):
            try:
                return fn()
            except (OperationalError, IntegrityError) as exc:
                # locked / unreachable; or two slots creating the same batch at once (the
                # store is idempotent, so trying again finds the other's row)
                last = exc
                if attempt + 1 < self.retries:
                    time.sleep(delay)
                    delay *= 2
        assert last is not None
        reason = str(getattr(last, "orig", None) or last).strip().splitlines()[0]
        raise DatabaseError(
            f"station database {describe_url(self.url)}: {what} failed after {self.retries} "
            f"attempts: {reason}. Check that the database is reachable and not held by "
            "another program; runs are kept in the spool until `hil bringup db sync`."
        ) from last

    def ensure_schema(self) -> None:
        """Create the tables that are missing (idempotent)."""
        if not self._schema_ready:
            self._retry("creating the tables", lambda: metadata.create_all(self.engine))
            self._schema_ready = True

    def store_run(self, run: Mapping[str, Any]) -> bool:
        """Store one run (the dict `records.run_from_record` makes) in one transaction.

        Returns False when the run was already there (a replay), True when stored."""
        self.ensure_schema()
        return bool(self._retry(f"storing the run of {run.get('serial')!r}",
                                lambda: self._store(run)))

    def _store(self, run: Mapping[str, Any]) -> bool:
        with self.engine.begin() as conn:
            exists = conn.execute(
                select(runs.c.id).where(runs.c.station == run["station"],
                                        runs.c.dut_serial == run["serial"],
                                        runs.c.start_ms == run["start_ms"])).first()
            if exists is not None:
                return False
            batch_id = _batch_id(conn, str(run["batch"]))
            run_id = _pk(conn.execute(insert(runs).values(
                batch_id=batch_id, dut_serial=run["serial"], slot=run.get("slot"),
                station=run["station"], target=run.get("target"),
                firmware_version=run.get("firmware_version"),
                start=_dt(run["start_ms"]), end=_dt(run.get("end_ms")),
                start_ms=run["start_ms"], outcome=run["outcome"],
                message=run.get("message", ""), record_path=run.get("record_path"),
            )))
            for seq, ph in enumerate(run.get("phases", ())):
                phase_id = _pk(conn.execute(insert(phases).values(
                    run_id=run_id, seq=seq, name=ph["name"], outcome=ph["outcome"],
                    message=ph.get("message", ""), duration_s=ph.get("duration_s"),
                )))
                rows = [_measurement_row(run_id, phase_id, m) for m in ph.get("measurements", ())]
                if rows:
                    conn.execute(insert(measurements), rows)
        return True


def _measurement_row(run_id: int, phase_id: int, m: Mapping[str, Any]) -> dict[str, Any]:
    value = m.get("value")
    number = float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
        else None
    return {"run_id": run_id, "phase_id": phase_id, "name": m["name"], "value": number,
            "value_text": None if value is None or number is not None else str(value),
            "units": m.get("units") or "", "low": m.get("low"), "high": m.get("high"),
            "outcome": m.get("outcome", "UNSET")}


def _batch_id(conn: Connection, name: str) -> int:
    row = conn.execute(select(batches.c.id).where(batches.c.name == name)).first()
    if row is not None:
        return int(row[0])
    return _pk(conn.execute(insert(batches).values(name=name, created=datetime.now(tz=UTC))))


def _pk(result: CursorResult[Any]) -> int:
    """The primary key an insert made."""
    key = result.inserted_primary_key
    if key is None:
        raise RuntimeError("the database did not return the new row's key")
    return int(key[0])


def _sqlite_pragmas(dbapi_conn: Any, _record: Any) -> None:
    # WAL: a report reading the file never holds up the station writing it, and a commit
    # costs one fsync (synchronous stays FULL: a stored run survives a power cut)
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute("PRAGMA journal_mode=WAL")
    cur.close()


# -- the spool: runs the database did not take yet --------------------------------------------

def spool_path(out_dir: Path) -> Path:
    """The spool file of a records folder."""
    return Path(out_dir) / SPOOL_NAME


def spool_run(out_dir: Path, run: Mapping[str, Any]) -> Path:
    """Append a run to the spool (one JSON line, flushed to disk)."""
    path = spool_path(out_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(run, sort_keys=True) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
    return path


def read_spool(out_dir: Path) -> list[dict[str, Any]]:
    """The spooled runs, oldest first; `SpoolError` names a line that is not a run."""
    path = spool_path(out_dir)
    if not path.exists():
        return []
    out: list[dict[str, Any]] = []
    for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            run = json.loads(line)
        except json.JSONDecodeError as exc:
            raise SpoolError(f"{path}:{lineno}: not a JSON run ({exc.msg}); fix or remove "
                             "that line (the JSON records next to it hold every run)") from exc
        if not isinstance(run, dict) or not {"serial", "station", "start_ms",
                                              "batch", "outcome"} <= run.keys():
            raise SpoolError(f"{path}:{lineno}: not a spooled run (needs serial, station, "
                             "start_ms, batch, outcome); fix or remove that line")
        out.append(run)
    return out


def sync_spool(db: StationDB, out_dir: Path) -> tuple[int, int]:
    """Replay the spool into the database. Returns (stored, already there).

    The spool is rewritten (temp + rename) without the runs that got in, after each one, so
    a failure part-way (DatabaseError) leaves exactly the runs still to store."""
    pending = read_spool(out_dir)
    stored = dup = 0
    path = spool_path(out_dir)
    while pending:
        if db.store_run(pending[0]):
            stored += 1
        else:
            dup += 1
        pending.pop(0)
        _rewrite_spool(path, pending)
    return stored, dup


def _rewrite_spool(path: Path, pending: list[dict[str, Any]]) -> None:
    if not pending:
        path.unlink(missing_ok=True)
        return
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(json.dumps(r, sort_keys=True) + "\n" for r in pending),
                   encoding="utf-8")
    os.replace(tmp, path)
