"""Declared measurements with limits, the run's record, and its output as a table or JSON.

As in OpenHTF, a measurement is declared with its unit and limits (fixtures/limits/*.toml,
one file per topic), a value is checked against them, and a run produces a Record: an
immutable list of measured figures with their verdicts. Reports (a text table, JSON) are made
from the record afterwards, never while measuring.

A limits file:

    [overshoot]
    unit = "%"
    high = 10.0
    why = "the ramp limits the reference slope, so the loop barely overshoots"
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hil import fixtures, tables

LIMITS_DIR = fixtures.directory("limits")


@dataclass(frozen=True)
class Limit:
    """The allowed range of one measurement: low <= value <= high (either may be absent)."""

    name: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    why: str = ""

    def check(self, value: float) -> bool:
        """True when value is within the limits (NaN never is)."""
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return False
        if self.low is not None and value < self.low:
            return False
        return not (self.high is not None and value > self.high)

    def describe(self) -> str:
        """'10 .. 40 mm/s', '<= 10 %', '>= 1.5'."""
        u = f" {self.unit}" if self.unit else ""
        if self.low is not None and self.high is not None:
            return f"{self.low:g} .. {self.high:g}{u}"
        if self.high is not None:
            return f"<= {self.high:g}{u}"
        if self.low is not None:
            return f">= {self.low:g}{u}"
        return "(recorded)"

    def measure(self, value: float, **details) -> Measurement:
        """A Measurement of this limit's name with its verdict."""
        return Measurement(
            self.name, value, self.unit, self.low, self.high, self.check(value), details
        )


class LimitSet(dict):
    """The limits of one topic file, by measurement name."""

    def __init__(self, topic: str, limits: dict[str, Limit]):
        super().__init__(limits)
        self.topic = topic

    def __missing__(self, key: str) -> Limit:
        raise KeyError(f"fixtures/limits/{self.topic}.toml has no [{key}]; it has {sorted(self)}")


class Limits(dict):
    """Every limits file, by topic: Limits.load()["step_response"]["overshoot"]."""

    @classmethod
    def load(cls, directory: Path = LIMITS_DIR) -> Limits:
        """Read every fixtures/limits/*.toml."""
        out = cls()
        for path in sorted(directory.glob("*.toml")):
            out[path.stem] = load_limit_file(path)
        return out

    def __missing__(self, key: str) -> LimitSet:
        raise KeyError(f"no fixtures/limits/{key}.toml; topics are {sorted(self)}")

    def get_path(self, dotted: str) -> Limit:
        """A limit by 'topic.name'."""
        topic, _, name = dotted.partition(".")
        return self[topic][name]


def load_limit_file(path: Path) -> LimitSet:
    """One limits file, checked against hil/schemas.py's LimitEntry; fixtures.FixtureError
    (a ValueError) names the file, the bad entry and the fix."""
    from hil.schemas import LimitFile

    path = Path(path)
    _, _raw, entries = fixtures.load("limits", path, LimitFile)
    limits = {}
    for name, entry in entries.items():
        lo, hi = entry.low, entry.high
        if lo is not None and hi is not None and lo > hi:
            raise fixtures.FixtureError(
                f"{path}: [{name}] low {lo:g} > high {hi:g}; swap them or fix one"
            )
        limits[name] = Limit(name, entry.unit, lo, hi, entry.why)
    return LimitSet(path.stem, limits)


@dataclass(frozen=True)
class Measurement:
    """One measured figure, its limits and verdict."""

    name: str
    value: float
    unit: str
    low: float | None
    high: float | None
    passed: bool
    details: dict = field(default_factory=dict)

    def limit_text(self) -> str:
        """The limits as text."""
        return Limit(self.name, self.unit, self.low, self.high).describe()


@dataclass(frozen=True)
class Record:
    """What a run produced: its measurements and facts about the run."""

    name: str
    measurements: tuple[Measurement, ...]
    meta: dict = field(default_factory=dict)
    artifacts: dict = field(default_factory=dict)  # name -> path of a file the run wrote

    @property
    def passed(self) -> bool:
        """True when every measurement passed (and there is at least one)."""
        return bool(self.measurements) and all(m.passed for m in self.measurements)

    def to_json(self) -> str:
        """The record as one JSON document."""
        return json.dumps(
            {
                "name": self.name,
                "passed": self.passed,
                "meta": self.meta,
                "measurements": [asdict(m) for m in self.measurements],
                "artifacts": {k: str(v) for k, v in self.artifacts.items()},
            },
            indent=2,
            default=str,
        )


def _fmt(v: float) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if v is None or math.isnan(v):
        return "n/a"
    return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.0f}"


def render_table(record: Record) -> str:
    """The record as a plain-text table: measurement, value, limits, verdict."""
    rows = [("measurement", "value", "limits", "result")]
    for m in record.measurements:
        value = _fmt(m.value) + (f" {m.unit}" if m.unit else "")
        rows.append((m.name, value, m.limit_text(), "PASS" if m.passed else "FAIL"))
    lines = [f"{record.name}: {'PASS' if record.passed else 'FAIL'}"]
    for k, v in record.meta.items():
        lines.append(f"  {k}: {v}")
    lines += tables.render(rows, rule="columns")
    for k, v in record.artifacts.items():
        lines.append(f"  {k}: {v}")
    return "\n".join(lines)
