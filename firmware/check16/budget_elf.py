"""What the budget tool reads from avr-gcc objects, through the AVR binutils (avr-readelf -W
for sections, symbols and relocations, avr-objdump -d for the instructions): the data a
firmware allocates, its functions with their instructions, and the calls between them.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass, field
from pathlib import Path


class BudgetError(Exception):
    """Bad input or a missing tool: the message says what and where (exit status 2)."""


# Relocations a call or a jump puts on its target; any other relocation that points at a
# function's entry takes its address (a table of handlers, a pointer passed as an argument).
CONTROL_RELOCS = frozenset({"R_AVR_CALL", "R_AVR_13_PCREL", "R_AVR_7_PCREL"})
INDIRECT = frozenset({"icall", "eicall", "ijmp", "eijmp"})
# Instructions after which execution never falls into the next function.
NO_FALL_THROUGH = frozenset({"ret", "reti", "jmp", "rjmp", "ijmp", "eijmp"})
RAM_SECTIONS = (".data", ".bss", ".noinit")


def run_tool(argv: list[str]) -> str:
    """Run one binutils program and return its output; a clear BudgetError if it fails."""
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    except FileNotFoundError:
        raise BudgetError(
            f"'{argv[0]}' not found (apt-get install binutils-avr gcc-avr avr-libc, or "
            "scripts/system-deps.sh as root)"
        ) from None
    if proc.returncode != 0:
        raise BudgetError(f"{' '.join(argv)} failed: {proc.stderr.strip()}")
    return proc.stdout


@dataclass(frozen=True)
class Section:
    """One section header."""

    index: int
    name: str
    kind: str
    size: int
    flags: str


@dataclass(frozen=True)
class Symbol:
    """One symbol-table entry; ndx is a section index, or COM / UND / ABS."""

    name: str
    value: int
    size: int
    kind: str
    bind: str
    ndx: str


@dataclass(frozen=True)
class Reloc:
    """A relocation in `section` at `offset` against `symbol` + `addend`."""

    section: str
    offset: int
    kind: str
    symbol: str
    addend: int


@dataclass(frozen=True)
class Insn:
    """One disassembled instruction; target is the address a call or branch goes to."""

    offset: int
    mnemonic: str
    target: int | None
    operands: str = ""


@dataclass
class Function:
    """A function of an object (or of the linked library image)."""

    name: str
    where: str  # the object's path, or "library"
    section: str
    start: int
    size: int
    is_global: bool
    insns: list[Insn] = field(default_factory=list)
    aliases: list[str] = field(default_factory=list)  # other symbols of the same code

    @property
    def key(self) -> str:
        """A name unique in the firmware: statics carry their object's name."""
        path = Path(self.where)
        return self.name if self.is_global else f"{self.name}@{path.parent.name}/{path.stem}"

    @property
    def pushes(self) -> int:
        """Registers the function pushes (its prologue's saved registers)."""
        return sum(1 for i in self.insns if i.mnemonic == "push")

    @property
    def calls_indirect(self) -> bool:
        """It calls or jumps through a pointer."""
        return any(i.mnemonic in INDIRECT for i in self.insns)

    def contains(self, offset: int) -> bool:
        """The offset lies inside this function."""
        return self.start <= offset < self.start + self.size


# address: bytes <TAB> mnemonic [<TAB> operands] [; 0xTARGET <symbol>]
_INSN = re.compile(
    r"^\s*([0-9a-f]+):\t(?:[0-9a-f]{2} )+\s*\t(\S+)(?:\t([^;]*))?(?:;\s*0x([0-9a-f]+))?"
)
_SECTION_HEADER = re.compile(r"^Disassembly of section (\S+):")


def disassemble(objdump: str, path: Path) -> dict[str, list[Insn]]:
    """Every executable section's instructions, by section name."""
    out: dict[str, list[Insn]] = {}
    current: list[Insn] | None = None
    for line in run_tool([objdump, "-d", str(path)]).splitlines():
        m = _SECTION_HEADER.match(line)
        if m:
            current = out.setdefault(m.group(1), [])
            continue
        m = _INSN.match(line)
        if m and current is not None and not m.group(2).startswith("."):
            target = int(m.group(4), 16) if m.group(4) else None
            mnemonic = m.group(2)
            if mnemonic in ("call", "jmp") and m.group(3):
                # the operand is the absolute byte address; the comment may be missing
                try:
                    target = int(m.group(3).strip(), 0)
                except ValueError:
                    pass
            current.append(Insn(int(m.group(1), 16), mnemonic, target,
                                (m.group(3) or "").strip()))
    return out


def _sections(readelf: str, path: Path) -> list[Section]:
    out = []
    for line in run_tool([readelf, "-W", "-S", str(path)]).splitlines():
        m = re.match(r"^\s*\[\s*(\d+)\]\s+(.*)$", line)
        if not m or m.group(1) == "0":
            continue
        tok = m.group(2).split()
        if len(tok) < 9:
            continue
        flags = tok[6] if len(tok) >= 10 else ""
        out.append(Section(int(m.group(1)), tok[0], tok[1], int(tok[4], 16), flags))
    return out


def _symbols(readelf: str, path: Path) -> list[Symbol]:
    out = []
    for line in run_tool([readelf, "-W", "-s", str(path)]).splitlines():
        tok = line.split()
        if len(tok) < 7 or not re.fullmatch(r"\d+:", tok[0]):
            continue
        name = tok[7] if len(tok) > 7 else ""
        out.append(Symbol(name, int(tok[1], 16), int(tok[2], 0), tok[3], tok[4], tok[6]))
    return out


def _relocs(readelf: str, path: Path) -> list[Reloc]:
    out = []
    section = ""
    for line in run_tool([readelf, "-W", "-r", str(path)]).splitlines():
        m = re.match(r"^Relocation section '\.rela?(\S+)'", line)
        if m:
            section = m.group(1)
            continue
        tok = line.split()
        if len(tok) < 5 or not re.fullmatch(r"[0-9a-f]{8}", tok[0]) or not tok[2].startswith("R_"):
            continue
        addend = 0
        if len(tok) >= 7 and tok[5] in "+-":
            addend = int(tok[6], 16) * (-1 if tok[5] == "-" else 1)
        out.append(Reloc(section, int(tok[0], 16), tok[2], tok[4], addend))
    return out


@dataclass
class Variable:
    """A statically allocated variable of one object."""

    name: str
    where: str
    size: int
    section: str  # .data, .bss, .noinit or COMMON


def dependencies(obj: Path) -> tuple[Path, list[Path]]:
    """The source of an object and the headers it included, from the .d file beside it
    (gcc -MMD; paths as the compiler saw them, relative to where it ran)."""
    dep = obj.with_suffix(".d")
    if not dep.is_file():
        raise BudgetError(f"{dep}: missing; the check16 objects are compiled with -MMD "
                          "(make -C firmware check16)")
    rule = dep.read_text(encoding="utf-8").replace("\\\n", " ").split("\n", 1)[0]
    _, _, prereqs = rule.partition(": ")
    files = [Path(p) for p in prereqs.split()]
    if not files or files[0].suffix != ".c":
        raise BudgetError(f"{dep}: no C source as the first prerequisite")
    for f in files:
        if not f.is_file():
            raise BudgetError(f"{dep}: {f} not found from {Path.cwd()} (run the tool where "
                              "the compiler ran: firmware/)")
    return files[0], [f for f in files[1:] if f.suffix == ".h"]


class ObjectFile:
    """One avr-gcc object: its RAM, its functions and where their calls go."""

    def __init__(self, path: Path, readelf: str, objdump: str) -> None:
        if not path.is_file():
            raise BudgetError(f"{path}: no such object (run make -C firmware check16)")
        self.path = path
        self.source, self.headers = dependencies(path)
        self.sections = _sections(readelf, path)
        self.symbols = _symbols(readelf, path)
        self.relocs = _relocs(readelf, path)
        self._by_index = {s.index: s for s in self.sections}
        self.code = disassemble(objdump, path)
        self.functions: list[Function] = []
        at: dict[tuple[str, int], Function] = {}
        # global names first: of several names for one piece of code (identical functions
        # folded by the compiler), the one other objects can call names it
        for sym in sorted(self.symbols, key=lambda s: (s.bind == "LOCAL", s.name)):
            if sym.kind != "FUNC" or not sym.ndx.isdigit():
                continue
            sec = self._by_index[int(sym.ndx)].name
            if (sec, sym.value) in at:
                at[(sec, sym.value)].aliases.append(sym.name)
                continue
            fn = Function(sym.name, str(path), sec, sym.value, sym.size, sym.bind != "LOCAL")
            fn.insns = [i for i in self.code.get(sec, []) if fn.contains(i.offset)]
            at[(sec, sym.value)] = fn
            self.functions.append(fn)

    def allocated(self, name: str) -> bool:
        """The section is part of the program (code or data), not debug information."""
        return any(s.name == name and "A" in s.flags for s in self.sections)

    def section_size(self, name: str) -> int:
        """Bytes of the named section, 0 when the object has none."""
        return sum(s.size for s in self.sections if s.name == name)

    def section_sizes(self, prefix: str) -> int:
        """Bytes of every section whose name is `prefix` or starts with `prefix.`."""
        return sum(s.size for s in self.sections if s.name == prefix or
                   s.name.startswith(prefix + "."))

    @property
    def common_bytes(self) -> int:
        """Bytes of the tentative definitions (COMMON), which the linker allocates in .bss."""
        return sum(s.size for s in self.symbols if s.ndx == "COM")

    def variables(self) -> list[Variable]:
        """Every named variable in RAM (.data, .bss, .noinit, COMMON)."""
        out = []
        for s in self.symbols:
            if s.kind != "OBJECT":
                continue
            if s.ndx == "COM":
                out.append(Variable(s.name, str(self.path), s.size, "COMMON"))
            elif s.ndx.isdigit():
                sec = self._by_index[int(s.ndx)].name
                if sec in RAM_SECTIONS or sec.startswith(tuple(r + "." for r in RAM_SECTIONS)):
                    out.append(Variable(s.name, str(self.path), s.size, sec))
        return out

    def variables_used(self, fn: Function) -> list[str]:
        """Names of the data symbols the function's code refers to (its own object's, by the
        symbol at the referenced offset, and other objects' by name)."""
        names: list[str] = []
        for rel in self.relocs:
            if rel.section != fn.section or not fn.contains(rel.offset):
                continue
            target = self.target(rel)
            if isinstance(target, str):
                names.append(target)
            elif target is not None:
                sec, off = target
                for s in self.symbols:
                    if (s.kind == "OBJECT" and s.ndx.isdigit()
                            and self._section_name(s.ndx) == sec
                            and s.value <= off < s.value + max(s.size, 1)):
                        names.append(s.name)
        return sorted(set(names))

    def undefined(self) -> set[str]:
        """Names this object uses and does not define."""
        return {s.name for s in self.symbols if s.ndx == "UND" and s.name}

    def instructions(self) -> int:
        """Instructions in the object's executable sections (inside functions or not)."""
        return sum(len(insns) for insns in self.code.values())

    def all_insns(self) -> list[Insn]:
        """Every executable section's instructions, section after section."""
        return [i for insns in self.code.values() for i in insns]

    def _section_name(self, ndx: str) -> str | None:
        return self._by_index[int(ndx)].name if ndx.isdigit() else None

    def target(self, rel: Reloc) -> tuple[str, int] | str | None:
        """Where a relocation points: (section, offset) inside this object, an undefined
        name, or None (an absolute or unnamed target)."""
        for s in self.symbols:
            if s.name != rel.symbol:
                continue
            if s.ndx == "UND":
                return s.name
            name = self._section_name(s.ndx)
            if name is not None:
                return name, s.value + rel.addend
        for sec in self.sections:
            if sec.name == rel.symbol:
                return sec.name, rel.addend
        return None

    def function_at(self, section_offset: tuple[str, int]) -> Function | None:
        """The function of this object whose code holds (section, offset)."""
        sec, off = section_offset
        for fn in self.functions:
            if fn.section == sec and fn.contains(off):
                return fn
        return None


SKIPS = frozenset({"sbrc", "sbrs", "sbic", "sbis", "cpse"})  # may skip the next instruction


@dataclass(frozen=True)
class Routine:
    """A library routine: everything its entry reaches by jumps, branches and falling
    through (shared tails of other routines included), and the routines it calls."""

    name: str
    addresses: frozenset[int]
    pushes: int  # push instructions on any of its paths, plus bytes an `rcall .+0` reserves
    calls: tuple[str, ...]
    indirect: bool


class LinkedImage:
    """The firmware's objects linked with avr-libc's libm and libgcc (nothing else), read
    for the library routines the firmware calls: their instructions, pushes and callees."""

    def __init__(self, path: Path, readelf: str, objdump: str, avr_return: int) -> None:
        self.path = path
        self.avr_return = avr_return
        sections = {s.index: s for s in _sections(readelf, path)}
        self.names: dict[int, str] = {}
        self.by_name: dict[str, int] = {}
        for s in sorted(_symbols(readelf, path), key=lambda s: (s.bind != "GLOBAL", s.name)):
            if (s.kind in ("FUNC", "NOTYPE") and s.ndx.isdigit() and s.name
                    and not s.name.startswith(".")
                    and sections[int(s.ndx)].name == ".text"):
                self.names.setdefault(s.value, s.name)
                self.by_name[s.name] = s.value
        code = disassemble(objdump, path).get(".text", [])
        self.insns = {i.offset: i for i in code}
        self._next = {a.offset: b.offset for a, b in zip(code, code[1:], strict=False)}
        self._routines: dict[str, Routine] = {}

    def name_of(self, address: int) -> str:
        """The symbol at an address, or the nearest one before it plus the offset."""
        if address in self.names:
            return self.names[address]
        before = max((a for a in self.names if a < address), default=None)
        return f"{self.names[before]}+{address - before:#x}" if before is not None else hex(address)

    def routine(self, name: str) -> Routine:
        """The routine entered at a symbol (or at name+offset, as name_of spells it)."""
        if name not in self._routines:
            self._routines[name] = self._walk(name, self._address(name))
        return self._routines[name]

    def _address(self, name: str) -> int:
        base, _, off = name.partition("+")
        if base not in self.by_name:
            raise BudgetError(f"{self.path}: no library routine {name}")
        return self.by_name[base] + (int(off, 16) if off else 0)

    def _walk(self, name: str, entry: int) -> Routine:
        seen: set[int] = set()
        todo = [entry]
        pushes, calls, indirect = 0, [], False
        while todo:
            a = todo.pop()
            if a in seen or a not in self.insns:
                continue
            seen.add(a)
            i = self.insns[a]
            nxt = self._next.get(a)
            succ: list[int] = []
            if i.mnemonic == "push":
                pushes += 1
            if i.mnemonic in ("call", "rcall") and i.target is not None:
                if i.target == nxt:  # `rcall .+0` reserves a return address's bytes
                    pushes += self.avr_return
                else:
                    callee = self.name_of(i.target)
                    if callee not in calls:
                        calls.append(callee)
            if i.mnemonic in ("icall", "eicall", "ijmp", "eijmp"):
                indirect = True
            if i.mnemonic in ("jmp", "rjmp") or i.mnemonic.startswith("br"):
                if i.target is not None:
                    succ.append(i.target)
            if i.mnemonic not in NO_FALL_THROUGH and nxt is not None:
                succ.append(nxt)
                if i.mnemonic in SKIPS and nxt in self._next:
                    succ.append(self._next[nxt])
            todo += succ
        return Routine(name, frozenset(seen), pushes, tuple(calls), indirect)


def link_for_library(cc: str, mcu: str, objects: list[Path], out: Path) -> Path:
    """Link the objects with libm and libgcc only (no start files; the vmcu's register file
    and other host symbols stay unresolved), so the library routines they call are in."""
    run_tool([cc, f"-mmcu={mcu}", "-nostartfiles", "-Wl,--unresolved-symbols=ignore-all",
              *[str(o) for o in objects], "-lm", "-o", str(out)])
    return out
