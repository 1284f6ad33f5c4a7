"""Typed schemas of the fixture files (scenarios, limits, plants), checked when a file is loaded.

Why msgspec: its Structs declare a file's keys, types and ranges in one place (`Meta(ge=, le=)`),
`forbid_unknown_fields` rejects stray keys, a tagged union (`tag_field="do"`) picks a scenario
step's schema by its keyword, and `msgspec.convert` checks a parsed TOML dict strictly (no
"800" -> 800, no 150.7 -> int, no bool for a number) with the path of the bad value
(`$.step[3].ms`). It is small, has no dependencies and no runtime code generation; pydantic
would do the same with a larger dependency and lax coercion to switch off. What msgspec does
not do, this module adds: the nearest valid key of an unknown one (difflib), the bad value
and a "write ..." hint built from the schema (type, range, unit) in every message, and the
file's own path in front of it.

The structs are the specification; docs/user-guide.md ("Scenario reference") lists them.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import msgspec
import msgspec.inspect as mi
from msgspec import Meta, Struct, field

from protocol import BAUD

# ------------------------------------------------------------------ value types

MAX_MCS = 2  # the dsNavCon bus: motor controllers with IDs 1 and 2 (left and right wheel)
MAX_WAIT_MS = 600_000  # 10 minutes of rig time: anything longer is a typo
SPEED_LIMIT = 999  # the firmware's setpoint range, +-999 mm/s (protocol/catalog.toml)

McCount = Annotated[int, Meta(ge=1, le=MAX_MCS, description="the dsNavCon bus has IDs 1, 2")]
Mc = Annotated[int, Meta(ge=1, le=MAX_MCS, description="controller number, 1 = first")]
Speed = Annotated[int, Meta(ge=-SPEED_LIMIT, le=SPEED_LIMIT, description="mm/s")]
Ms = Annotated[int, Meta(ge=1, le=MAX_WAIT_MS, description="ms")]
Gain = Annotated[float, Meta(ge=0.0, le=3.2767, description="sent as gain x 10000, int16")]
Ohms = Annotated[float, Meta(gt=0.0, description="ohm")]
Name = Annotated[str, Meta(min_length=1)]
Counts = Annotated[int, Meta(ge=-32768, le=32767, description="encoder counts, signed")]
Status = Annotated[int, Meta(ge=-32768, le=32767, description="status code, e.g. 0 or -30")]
JitterNs = Annotated[int, Meta(ge=0, le=979_999, description="ns")]  # < 1 ms - 20 us pulse
Positive = Annotated[float, Meta(gt=0.0)]
NonNegative = Annotated[float, Meta(ge=0.0)]


# ------------------------------------------------------------------ scenario steps


class _Step(Struct, tag_field="do", forbid_unknown_fields=True, kw_only=True, frozen=True):
    """One [[step]] of a scenario; `do` (the keyword) selects the subclass."""


class SetSpeed(_Step, tag="set_speed", frozen=True):
    speed: Speed
    mc: Mc = 1


class BroadcastSpeed(_Step, tag="broadcast_speed", frozen=True):
    speed: Speed


class Wait(_Step, tag="wait", frozen=True):
    ms: Ms


class Mark(_Step, tag="mark", frozen=True):
    name: Name


class Halt(_Step, tag="halt", frozen=True):
    mc: Mc = 1


class SetGains(_Step, tag="set_gains", frozen=True):
    kp: Gain
    ki: Gain
    kd: Gain
    mc: Mc = 1


class LoadStep(_Step, tag="load_step", frozen=True):
    ohms: Ohms | Literal["open"]
    mc: Mc | None = None  # None: every controller's plant


class HeartbeatStop(_Step, tag="heartbeat_stop", frozen=True):
    pass


class HeartbeatResume(_Step, tag="heartbeat_resume", frozen=True):
    pass


class EncoderGlitch(_Step, tag="encoder_glitch", frozen=True):
    counts: Counts
    mc: Mc = 1


class EncoderLose(_Step, tag="encoder_lose", frozen=True):
    channel: Literal["A", "B"]
    ms: Ms | None = None  # None: for the rest of the run
    mc: Mc = 1


class ExpectStep(_Step, tag="expect_step", rename={"from_": "from"}, frozen=True):
    mark: Name
    to: Speed
    from_: Speed | None = None  # None: the mean speed of the 200 ms before the mark
    until: Name | None = None  # None: up to the end of the run
    label: Name | None = None  # None: "rise" if to > from, else "fall"
    prefix_mc: bool = False
    mc: Mc = 1

    def known_label(self) -> str | None:
        """The label its figures get, when the file says it (None: decided by the run)."""
        if self.label is not None:
            return self.label
        if self.from_ is None:
            return None
        return "rise" if self.to > self.from_ else "fall"


class ExpectRampAsymmetry(_Step, tag="expect_ramp_asymmetry", frozen=True):
    rise: Name = "rise"
    fall: Name = "fall"


class ExpectSpeed(_Step, tag="expect_speed", frozen=True):
    speed: Speed
    ms: Ms = 200
    limit: Name = "speed_error"
    mc: Mc = 1


class ExpectSpeedDip(_Step, tag="expect_speed_dip", frozen=True):
    mark: Name
    mc: Mc = 1


class ExpectStatus(_Step, tag="expect_status", frozen=True):
    value: Status
    mc: Mc = 1


class ExpectNoContention(_Step, tag="expect_no_contention", frozen=True):
    pass


Step = (
    SetSpeed | BroadcastSpeed | Wait | Mark | Halt | SetGains | LoadStep | HeartbeatStop
    | HeartbeatResume | EncoderGlitch | EncoderLose | ExpectStep | ExpectRampAsymmetry
    | ExpectSpeed | ExpectSpeedDip | ExpectStatus | ExpectNoContention
)
STEP_TYPES: dict[str, type[_Step]] = {
    t.__struct_config__.tag: t for t in Step.__args__
}


class ScenarioFile(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """fixtures/scenarios/*.toml."""

    step: Annotated[list[Step], Meta(min_length=1)]
    name: Name | None = None  # None: the file's stem
    doc: str = ""
    plant: Name = "bench"  # fixtures/plants/NAME.toml
    mcs: McCount = 2
    limits: Name = "step_response"  # fixtures/limits/NAME.toml
    load_ohms: Ohms | None = None  # None: as the plant file says
    heartbeat_jitter_ns: JitterNs = 0


# ------------------------------------------------------------------ limits


class LimitEntry(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """One [name] table of a fixtures/limits/*.toml file."""

    unit: str = ""
    low: float | None = None
    high: float | None = None
    why: str = ""


LimitFile = dict[str, LimitEntry]


# ------------------------------------------------------------------ bring-up stations


class StationSlot(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """One [[slot]] of a bring-up station file (hil bringup run --station-file)."""

    target: Name = "sim"  # "sim", a serial URL or device path (hil.targets.make_target)
    fault: str | None = None  # sim only: a board fault (hil/bringup/faults.py)
    baud: Annotated[int, Meta(ge=300, le=4_000_000, description="baud")] = BAUD


class StationFile(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """A bring-up station file: its name, the batch and its slots (docs/bringup.md)."""

    station: Name = "station"
    batch: str = ""
    slot: Annotated[list[StationSlot], Meta(min_length=1, max_length=64)]


# ------------------------------------------------------------------ plants


class Motor(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    supply_v: Positive
    resistance_ohm: Positive
    ke_v_s_per_rad: Positive
    inertia_kg_m2: Positive
    friction_n_m_s: NonNegative
    coulomb_n_m: NonNegative = 0.0


class Drive(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    gear_ratio: Positive
    wheel_diameter_mm: Positive
    encoder_cpr: Annotated[int, Meta(ge=1)]
    decoding: Literal[1, 2, 4]


class CurrentSense(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    volts_per_amp: Positive
    offset_v: float = 0.0


class Load(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    viscous_n_m_s: NonNegative = 0.0
    generator_ke_v_s_per_rad: NonNegative = 0.0
    generator_resistance_ohm: NonNegative = 0.0
    load_resistance_ohm: Ohms | None = None  # absent: open circuit


class PlantFile(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """fixtures/plants/*.toml."""

    motor: Motor
    drive: Drive
    current_sense: CurrentSense
    load: Load = field(default_factory=Load)
    name: Name | None = None
    doc: str = ""


# ------------------------------------------------------------------ equivalent mutants


class EquivalentMutant(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """One [[mutant]] of fixtures/mutants/equivalent.toml (docs/mutation.md)."""

    id: Name  # as `hil mutate --list` prints it
    reason: Annotated[str, Meta(min_length=10, description="why no test can tell it apart")]
    site: str = ""  # file:line:column when it was judged, for the reader


class EquivalentFile(Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """fixtures/mutants/*.toml: mutants that behave as the firmware does, with the reason."""

    mutant: list[EquivalentMutant] = field(default_factory=list)


# ------------------------------------------------------------------ checking


def _strip(t: Any) -> tuple[Any, str]:
    """The type under an Annotated Meta, and its description."""
    if isinstance(t, mi.Metadata):
        return t.type, (t.extra_json_schema or {}).get("description", "")
    return t, ""


def _range(t: Any) -> str:
    lo = t.ge if t.ge is not None else t.gt
    hi = t.le if t.le is not None else t.lt
    if lo is not None and hi is not None:
        return f" {lo}..{hi}"
    if lo is not None:
        return f" > {lo}" if t.gt is not None else f" >= {lo}"
    if hi is not None:
        return f" <= {hi}"
    return ""


def describe(t: Any) -> str:
    """What a value of a schema type looks like, for an error's "write ..." hint."""
    t, unit = _strip(t)
    u = f" ({unit})" if unit else ""
    if isinstance(t, mi.IntType):
        return f"an integer{_range(t)}{u}"
    if isinstance(t, mi.FloatType):
        return f"a number{_range(t)}{u}"
    if isinstance(t, mi.StrType):
        return f'a string in quotes{u}'
    if isinstance(t, mi.BoolType):
        return "true or false"
    if isinstance(t, mi.LiteralType):
        return "one of " + ", ".join(repr(v) for v in t.values)
    if isinstance(t, mi.UnionType):
        parts = [describe(x) for x in t.types if not isinstance(x, mi.NoneType)]
        return " or ".join(parts)
    if isinstance(t, mi.ListType):
        return "an array of tables"
    if isinstance(t, mi.StructType | mi.DictType):
        return "a table"
    return str(t)


def _pick(t: Any, raw: Any) -> Any:
    """The schema that applies to raw: tagged unions pick by tag, None is dropped."""
    t, _ = _strip(t)
    if isinstance(t, mi.UnionType):
        structs = [x for x in t.types if isinstance(x, mi.StructType)]
        if structs and isinstance(raw, dict):
            for s in structs:
                if s.tag_field is None or raw.get(s.tag_field) == s.tag:
                    return s
            return None
        rest = [x for x in t.types if not isinstance(x, mi.NoneType)]
        return rest[0] if len(rest) == 1 else t
    return t


def _keys_of(s: mi.StructType) -> list[str]:
    keys = [f.encode_name for f in s.fields]
    return ([s.tag_field] if s.tag_field else []) + keys


def where(raw: Any, tokens: list[str | int]) -> str:
    """A path as a person reads it: 'step 3 (wait): ms', '[motor] supply_v', 'top level'."""
    parts: list[str] = []
    node = raw
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        nxt = tokens[i + 1] if i + 1 < len(tokens) else None
        child = node.get(tok) if isinstance(node, dict) else None
        if isinstance(nxt, int) and isinstance(child, list):
            item = child[nxt] if nxt < len(child) else None
            kw = f" ({item['do']})" if isinstance(item, dict) and "do" in item else ""
            parts.append(f"{tok} {nxt + 1}{kw}")
            node, i = item, i + 2
        elif isinstance(child, dict):
            parts.append(f"[{tok}]")
            node, i = child, i + 1
        else:
            parts.append(str(tok))
            node, i = child, i + 1
    return ": ".join(parts) if parts else "top level"


def unknown_keys(t: Any, raw: Any, root: Any, tokens: list[str | int]) -> str | None:
    """The first place raw (at tokens in the document root) has a key its schema does not
    know, as a message naming the nearest valid key; else None."""
    t = _pick(t, raw)
    if isinstance(t, mi.StructType) and isinstance(raw, dict):
        valid = _keys_of(t)
        extra = [k for k in raw if k not in valid]
        if extra:
            hints = []
            for k in extra:
                near = difflib.get_close_matches(k, valid, n=1, cutoff=0.6)
                hints.append(f"{k!r}: did you mean {near[0]!r}?" if near else f"{k!r}: no such key")
            return (
                f"{where(root, tokens)}: unknown keys {extra} "
                f"({'; '.join(hints)}); valid keys: {', '.join(valid)}"
            )
        for f in t.fields:
            if f.encode_name in raw:
                msg = unknown_keys(f.type, raw[f.encode_name], root, [*tokens, f.encode_name])
                if msg:
                    return msg
    elif isinstance(t, mi.ListType) and isinstance(raw, list):
        for i, item in enumerate(raw):
            msg = unknown_keys(t.item_type, item, root, [*tokens, i])
            if msg:
                return msg
    elif isinstance(t, mi.DictType) and isinstance(raw, dict):
        for k, v in raw.items():
            msg = unknown_keys(t.value_type, v, root, [*tokens, k])
            if msg:
                return msg
    return None


def _tokens(path: str) -> list[str | int]:
    """'$.step[3].ms' -> ['step', 3, 'ms']."""
    out: list[str | int] = []
    for name, index in re.findall(r"\.([^.\[]+)|\[(\d+)\]", path.removeprefix("$")):
        out.append(int(index) if index else name)
    return out


def _resolve(t: Any, raw: Any, tokens: list[str | int]) -> tuple[Any, Any]:
    """The schema type and the raw value at a path."""
    for tok in tokens:
        t = _pick(t, raw)
        if isinstance(t, mi.StructType) and isinstance(raw, dict):
            f = next((f for f in t.fields if f.encode_name == tok), None)
            t, raw = (f.type if f else None), raw.get(tok)
        elif isinstance(t, mi.ListType) and isinstance(raw, list) and isinstance(tok, int):
            t, raw = t.item_type, raw[tok] if tok < len(raw) else None
        elif isinstance(t, mi.DictType) and isinstance(raw, dict):
            t, raw = t.value_type, raw.get(tok)
        else:
            return None, None
    return t, raw


def _explain(schema: Any, raw: Any, e: msgspec.ValidationError, prefix: list[str | int]) -> str:
    """A msgspec error as 'where: what; write what'; prefix: the path of what was converted."""
    text = str(e)
    what, _, at = text.partition(" - at `")
    tokens = prefix + (_tokens(at.rstrip("`")) if at else [])
    top = mi.type_info(schema)
    missing = re.match(r"Object missing required field `(.+)`", what)
    if missing:
        key = missing.group(1)
        t, _ = _resolve(top, raw, [*tokens, key])
        return f"{where(raw, tokens)}: missing {key}; add {key} = <{describe(t)}>"
    t, value = _resolve(top, raw, tokens)
    fix = f"; write {describe(t)}" if t is not None else ""
    if isinstance(value, str) and fix and re.fullmatch(r"[-+]?\d+(\.\d*)?", value.strip()):
        fix += ", without quotes"
    elif isinstance(value, float) and "`int`" in what:
        fix += f" (an integer is meant: {round(value)}, not {value})"
    shown = "" if value is None or isinstance(value, dict | list) else f" = {_toml(value)}"
    if shown and tokens and not isinstance(tokens[-1], int):
        # 'step 2 (wait): ms = "800"', '[motor] supply_v = 0.0': the key and its value
        head = where(raw, tokens[:-1])
        place = f"{tokens[-1]}{shown}" if head == "top level" else f"{head}: {tokens[-1]}{shown}"
    else:
        place = where(raw, tokens)
    return f"{place}: {what[:1].lower()}{what[1:]}{fix}"


def _toml(value: Any) -> str:
    """A scalar as TOML writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return f'"{value}"' if isinstance(value, str) else repr(value)


def check(path: Path, raw: dict, schema: Any, error: type[Exception]) -> Any:
    """raw (a parsed TOML file) as an instance of schema; `error` names the file, the place,
    what is wrong and how to write it otherwise."""
    msg = unknown_keys(mi.type_info(schema), raw, raw, [])
    if msg:
        raise error(f"{path}: {msg}")
    info = mi.type_info(schema)
    if isinstance(info, mi.DictType) and isinstance(raw, dict):
        # msgspec's path hides a dict's keys (`$[...]`): convert entry by entry to name it
        value_schema = schema.__args__[1]
        out = {}
        for key, value in raw.items():
            try:
                out[key] = msgspec.convert(value, value_schema)
            except msgspec.ValidationError as e:
                raise error(f"{path}: {_explain(schema, raw, e, [key])}") from None
        return out
    try:
        return msgspec.convert(raw, schema)
    except msgspec.ValidationError as e:
        raise error(f"{path}: {_explain(schema, raw, e, [])}") from None


def nearest(word: str, choices: list[str]) -> str:
    """' (did you mean X?)' for the closest choice, or ''."""
    near = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f" (did you mean {near[0]!r}?)" if near else ""
