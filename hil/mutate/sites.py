"""Mutants: the sites the operators find in a firmware's sources, named, filtered, sampled.

A mutant is one or more text changes to files under firmware/ (the operator's site, plus,
for drop-volatile, the `extern` declarations of the same variable, which must agree with its
definition). Its id is made from what it changes — the file, the function, the operator,
the line's text and the replacement — not from line numbers, so it stays the same when code
elsewhere in the file moves (fixtures/mutants/equivalent.toml lists mutants by id).
Enumeration is deterministic: files in sorted order, operators in registry order, sites in
source order; `sample` draws a reproducible subset from a seed.
"""

from __future__ import annotations

import difflib
import fnmatch
import hashlib
import random
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from hil.mutate.operators import OPERATORS, Site


class MutateError(ValueError):
    """Bad input to the mutation tool; the message says what, where and how to fix it."""


@dataclass(frozen=True)
class Firmware:
    """A part of firmware/ that can be mutated, and the node objects built from it."""

    name: str
    folder: str  # under firmware/
    nodes: tuple[str, ...]  # build/host/nodes/NAME.so made from its sources
    # build/host/NAME: the C unit tests of its pure modules, built with each mutant too (the
    # selection runs them with tests/test_firmware_units.py)
    unit_tests: tuple[str, ...] = ()


FIRMWARES = {
    "dspid": Firmware("dspid", "dspid", ("dspid",), ("test_dspid",)),
    "dsodo": Firmware("dsodo", "dsodo", ("dsodo",), ("test_dsodo",)),
    # linked into both
    "common": Firmware("common", "common", ("dspid", "dsodo"),
                       ("test_proto", "test_decode", "test_dspid", "test_dsodo")),
}


@dataclass(frozen=True)
class Edit:
    """Replace [start, end) of firmware/<file> with `new`."""

    file: str  # relative to firmware/, e.g. "dspid/heartbeat.c"
    start: int
    end: int
    new: str


@dataclass(frozen=True)
class Mutant:
    """One mutant of the firmware."""

    id: str
    firmware: str
    operator: str
    file: str  # where its first change is, relative to firmware/
    line: int
    column: int
    function: str | None
    original: str
    replacement: str
    edits: tuple[Edit, ...]

    @property
    def site(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"

    @property
    def files(self) -> list[str]:
        return sorted({e.file for e in self.edits})

    def mutated(self, firmware_root: Path) -> dict[str, tuple[str, str]]:
        """file -> (original text, mutated text) of each file it changes, read from
        firmware_root (a firmware/ folder)."""
        out = {}
        for f in self.files:
            text = (firmware_root / f).read_text(encoding="utf-8")
            edits = sorted((e for e in self.edits if e.file == f), key=lambda e: e.start,
                           reverse=True)
            new = text
            for e in edits:
                new = new[:e.start] + e.new + new[e.end:]
            out[f] = (text, new)
        return out

    def diff(self, firmware_root: Path) -> str:
        """The unified diff of the change, paths as in the repository (firmware/...)."""
        parts: list[str] = []
        for f, (old, new) in self.mutated(firmware_root).items():
            parts.extend(difflib.unified_diff(
                old.splitlines(keepends=True), new.splitlines(keepends=True),
                f"a/firmware/{f}", f"b/firmware/{f}"))
        return "".join(p if p.endswith("\n") else p + "\n" for p in parts)


def source_files(firmware: str, root: Path) -> list[str]:
    """The C sources of one firmware, relative to firmware/ (root), sorted: its folder's own
    .c and .h files (not tests/ or the MPLAB X project)."""
    fw = FIRMWARES[firmware]
    folder = root / fw.folder
    return sorted(f"{fw.folder}/{p.name}" for p in folder.iterdir()
                  if p.is_file() and p.suffix in (".c", ".h"))


def _matches(file: str, patterns: Sequence[str]) -> bool:
    """Whether a file (relative to firmware/) matches one of the --files globs, taken
    against firmware/FILE, FILE and its name."""
    names = (f"firmware/{file}", file, file.rsplit("/", 1)[-1])
    return any(fnmatch.fnmatchcase(n, p) for p in patterns for n in names)


def _key(file: str, site: Site, text: str) -> str:
    start = site.changes[0].start
    line_start = text.rfind("\n", 0, start) + 1
    line_end = text.find("\n", start)
    line = text[line_start:line_end if line_end >= 0 else len(text)]
    offset = start - line_start - (len(line) - len(line.lstrip()))
    return "\0".join((file, site.function or "", site.operator, site.original,
                      site.replacement, line.strip(), str(offset)))


def _mutant_id(file: str, operator: str, key: str) -> str:
    digest = hashlib.sha1(key.encode("utf-8")).hexdigest()[:8]
    return f"{file.replace('/', '-')}-{operator}-{digest}"


def enumerate_mutants(firmware: str, root: Path, operators: Iterable[str] | None = None,
                      files: Sequence[str] | None = None) -> list[Mutant]:
    """Every mutant of one firmware (root: the firmware/ folder), in a fixed order; only the
    given operators and the files matching the `files` globs when given."""
    if firmware not in FIRMWARES:
        raise MutateError(f"unknown firmware {firmware!r}: give one of "
                          f"{', '.join(FIRMWARES)}")
    wanted = list(OPERATORS) if operators is None else list(operators)
    unknown = [o for o in wanted if o not in OPERATORS]
    if unknown:
        raise MutateError(f"unknown operator {unknown[0]!r}: the operators are "
                          f"{', '.join(OPERATORS)}")
    own = source_files(firmware, root)
    # extern declarations of a variable may sit in the common headers too
    search = sorted(set(own) | set(source_files("common", root)))
    texts = {f: (root / f).read_text(encoding="utf-8") for f in search}
    found = {f: {op: OPERATORS[op](texts[f]) for op in wanted} for f in search}

    externs: dict[str, list[tuple[str, Site]]] = {}
    defined: set[str] = set()
    if "drop-volatile" in wanted:
        for f in search:
            for s in found[f]["drop-volatile"]:
                if s.symbol and s.extern:
                    externs.setdefault(s.symbol, []).append((f, s))
                elif s.symbol:
                    defined.add(s.symbol)

    mutants: list[Mutant] = []
    seen: dict[str, int] = {}
    for f in own:
        if files and not _matches(f, files):
            continue
        for op in wanted:
            for s in found[f][op]:
                edits = [Edit(f, c.start, c.end, c.new) for c in s.changes]
                if op == "drop-volatile" and s.symbol:
                    if s.extern and s.symbol in defined:
                        continue  # its definition's mutant drops this one too
                    if not s.extern:
                        for g, e in externs.get(s.symbol, []):
                            edits.extend(Edit(g, c.start, c.end, c.new) for c in e.changes)
                key = _key(f, s, texts[f])
                n = seen.get(key, 0)
                seen[key] = n + 1
                mid = _mutant_id(f, op, key if n == 0 else f"{key}\0{n}")
                mutants.append(Mutant(mid, firmware, op, f, s.line, s.column, s.function,
                                      s.original, s.replacement, tuple(edits)))
    return mutants


def sample(mutants: Sequence[Mutant], limit: int | None, seed: int) -> list[Mutant]:
    """`limit` of the mutants drawn with the seed, in enumeration order; all without a limit.
    The same mutants, seed and limit give the same sample on every run."""
    if limit is None or limit >= len(mutants):
        return list(mutants)
    picked = sorted(random.Random(seed).sample(range(len(mutants)), limit))
    return [mutants[i] for i in picked]


def select(mutants: Sequence[Mutant], ids: Sequence[str]) -> list[Mutant]:
    """The mutants with these ids, in the order given; MutateError naming an unknown one."""
    by_id = {m.id: m for m in mutants}
    out = []
    for i in ids:
        if i not in by_id:
            near = difflib.get_close_matches(i, list(by_id), n=1, cutoff=0.6)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise MutateError(f"--mutant {i!r}: no such mutant among the sites of this "
                              f"selection{hint}; `hil mutate --list` prints the ids")
        out.append(by_id[i])
    return out


def only(mutants: Sequence[Mutant], operator: str, function: str | None = None,
         file: str | None = None) -> Mutant:
    """The one mutant of `operator` in `function` (and `file`); MutateError when there is
    none or several, so that a named mutant cannot silently stop existing."""
    hits = [m for m in mutants if m.operator == operator
            and (function is None or m.function == function)
            and (file is None or m.file == file)]
    if len(hits) != 1:
        where = " ".join(x for x in (function and f"in {function}", file and f"of {file}") if x)
        raise MutateError(f"{len(hits)} {operator} mutants {where}, not one: the source "
                          "changed; name the mutant anew")
    return hits[0]


def from_text(mid: str, firmware: str, changes: Sequence[tuple[str, str, str]],
              root: Path) -> Mutant:
    """A hand-written mutant: each (file under firmware/, old text, new text) replaces text
    that must be there exactly once (MutateError otherwise: the source moved on)."""
    edits = []
    for f, old, new in changes:
        text = (root / f).read_text(encoding="utf-8")
        if text.count(old) != 1:
            raise MutateError(f"mutant {mid}: firmware/{f} has the text it changes "
                              f"{text.count(old)} times, not once; update the mutant")
        start = text.index(old)
        edits.append(Edit(f, start, start + len(old), new))
    first = edits[0]
    text = (root / first.file).read_text(encoding="utf-8")
    line = text.count("\n", 0, first.start) + 1
    column = first.start - (text.rfind("\n", 0, first.start) + 1) + 1
    return Mutant(mid, firmware, "text", first.file, line, column, None,
                  " ".join(changes[0][1].split()), " ".join(changes[0][2].split()),
                  tuple(edits))
