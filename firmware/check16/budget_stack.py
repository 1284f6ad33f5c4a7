"""The worst-case stack of a firmware: its call graph from the avr-gcc objects (call and jump
relocations; calls through a pointer reach every function whose address is taken), each
function's frame from its .su entry rebuilt for the dsPIC (budget_model), the deepest path from
main() and from every ISR, and the nesting of interrupts by priority.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import budget_model as model
from budget_elf import CONTROL_RELOCS, BudgetError, Function, LinkedImage, ObjectFile
from budget_priorities import Priority
from budget_types import DebugInfo

ISR_NAME = re.compile(r"^_\w+Interrupt$")
# Visits of the path search before it gives up (the graphs here need a few thousand).
SEARCH_LIMIT = 2_000_000


@dataclass
class Node:
    """A function in the call graph; frame is its dsPIC frame with the call overhead, body
    the part an ISR keeps when the interrupt entry replaces that overhead."""

    key: str
    where: str
    frame: int
    body: int
    callees: list[str] = field(default_factory=list)
    indirect: bool = False
    # what its calls through pointers can reach: None for every address-taken function
    pointer_targets: list[str] | None = None


@dataclass(frozen=True)
class CallPath:
    """A call path and the bytes of stack it takes."""

    bytes: int
    keys: tuple[str, ...]
    pointer_calls: frozenset[int] = frozenset()  # positions in keys reached through a pointer

    def text(self) -> str:
        """main > a > *b (a '*' marks a call through a pointer)."""
        return " > ".join(("*" if i in self.pointer_calls else "") + _plain(k)
                          for i, k in enumerate(self.keys))


def _plain(key: str) -> str:
    return key.split("@")[0]


def read_su(obj: Path) -> dict[str, int]:
    """Frame bytes per function from the .su file beside an object (gcc -fstack-usage)."""
    su = obj.with_suffix(".su")
    if not su.is_file():
        raise BudgetError(f"{su}: missing; the check16 objects must be compiled with "
                          "-fstack-usage (make -C firmware check16)")
    out = {}
    for n, line in enumerate(su.read_text(encoding="utf-8").splitlines(), 1):
        parts = line.split("\t")
        if len(parts) != 3:
            raise BudgetError(f"{su}:{n}: not 'file:line:col:function<TAB>bytes<TAB>kind'")
        name = parts[0].rsplit(":", 1)[-1]
        if "dynamic" in parts[2] and "bounded" not in parts[2]:
            raise BudgetError(f"{su}:{n}: {name} has an unbounded dynamic frame (alloca or a "
                              "variable-length array); its stack cannot be estimated")
        out[name] = int(parts[1])
    return out


@dataclass
class CallGraph:
    """The functions of one firmware and the calls between them."""

    nodes: dict[str, Node]
    address_taken: set[str]
    entries: dict[str, str]  # "main" and each ISR's name -> node key
    _reach_cache: dict[str, frozenset[str]] | None = field(default=None, init=False, repr=False)

    def callees(self, key: str) -> list[tuple[str, bool]]:
        """(callee, through a pointer) of a function."""
        node = self.nodes[key]
        out = [(c, False) for c in node.callees]
        if node.indirect:
            targets = self.address_taken if node.pointer_targets is None else node.pointer_targets
            out += [(c, True) for c in sorted(targets)]
        return out

    def check_direct_recursion(self) -> None:
        """Fail on a cycle of direct calls: its stack has no bound."""
        state: dict[str, int] = {}

        def visit(key: str, path: list[str]) -> None:
            state[key] = 1
            for callee in self.nodes[key].callees:
                if state.get(callee) == 1:
                    cycle = path[path.index(callee):] + [callee]
                    raise BudgetError("recursion, whose stack has no bound: "
                                      + " > ".join(_plain(k) for k in cycle))
                if callee not in state:
                    visit(callee, path + [callee])
            state[key] = 2

        for key in sorted(self.nodes):
            if key not in state:
                visit(key, [key])

    def deepest(self, key: str, isr: bool = False) -> CallPath:
        """The deepest path from a function: no function twice on one path (the firmware does
        not recurse; direct recursion is an error, a pointer call back into its own caller
        chain is taken as impossible)."""
        reach = self._reach()
        memo: dict[tuple[str, frozenset[str]], CallPath] = {}
        visits = [0]

        def walk(k: str, on_path: frozenset[str]) -> CallPath:
            memo_key = (k, on_path & reach[k])
            if memo_key in memo:
                return memo[memo_key]
            visits[0] += 1
            if visits[0] > SEARCH_LIMIT:
                raise BudgetError(f"the call graph below {_plain(key)} has too many paths to "
                                  "search; see the calls through pointers")
            best = CallPath(0, ())
            for callee, pointer in self.callees(k):
                if callee in on_path:
                    continue
                sub = walk(callee, on_path | {callee})
                if sub.bytes > best.bytes or not best.keys:
                    marks = sub.pointer_calls | ({0} if pointer else frozenset())
                    best = CallPath(sub.bytes, sub.keys, marks)
            # the callee's path one position further down, below this function's frame
            memo[memo_key] = CallPath(self.nodes[k].frame + best.bytes, (k, *best.keys),
                                   frozenset(i + 1 for i in best.pointer_calls))
            return memo[memo_key]

        path = walk(key, frozenset({key}))
        if isr:
            node = self.nodes[key]
            cost = path.bytes - node.frame + node.body + model.ISR_ENTRY + model.ISR_PROLOGUE
            return CallPath(cost, path.keys, path.pointer_calls)
        return path

    def _reach(self) -> dict[str, frozenset[str]]:
        """Every function reachable from each one (itself included)."""
        if self._reach_cache is None:
            out: dict[str, frozenset[str]] = {}
            for key in self.nodes:
                seen, todo = {key}, [key]
                while todo:
                    for callee, _ in self.callees(todo.pop()):
                        if callee not in seen:
                            seen.add(callee)
                            todo.append(callee)
                out[key] = frozenset(seen)
            self._reach_cache = out
        return self._reach_cache


def _resolve_name(name: str, globals_: dict[str, Function], image: LinkedImage,
                  where: str) -> str:
    """Node key of a function an object calls by name and does not define."""
    if name in globals_:
        return globals_[name].key
    if name in model.INTRINSICS:
        return f"{name}@intrinsic"
    if name in image.by_name:
        return f"{name}@library"
    raise BudgetError(f"{where} calls {name}, which neither the firmware's objects nor "
                      "libm/libgcc define")


def build(objects: list[ObjectFile], image: LinkedImage, avr_return: int,
          readelf: str, infos: dict[Path, DebugInfo] | None = None) -> CallGraph:
    """The call graph of one firmware's objects and the library routines they reach."""
    globals_: dict[str, Function] = {}
    for obj in objects:
        for fn in obj.functions:
            if fn.is_global:
                if fn.name in globals_:
                    raise BudgetError(f"{fn.name} is defined in {globals_[fn.name].where} and "
                                      f"{fn.where}")
                globals_[fn.name] = fn
    nodes: dict[str, Node] = {}
    taken: set[str] = set()
    for obj in objects:
        frames = read_su(obj.path)
        for fn in obj.functions:
            # a clone's symbol carries a number the .su name has not (f.constprop.2 there is
            # f.constprop here)
            candidates = [fn.name, *fn.aliases]
            candidates += [re.sub(r"\.\d+$", "", n) for n in candidates]
            names = [n for n in candidates if n in frames]
            if not names:
                raise BudgetError(f"{obj.path.with_suffix('.su')}: no frame for {fn.name}")
            su = frames[names[0]]
            try:
                frame = model.dspic_frame(su, fn.pushes, avr_return)
                body = model.dspic_body(su, fn.pushes, avr_return)
            except ValueError as e:
                raise BudgetError(f"{obj.path}: {fn.name}: {e}") from None
            nodes[fn.key] = Node(fn.key, fn.where, frame, body, indirect=fn.calls_indirect)
        for rel in obj.relocs:
            target = obj.target(rel)
            if target is None or not obj.allocated(rel.section):
                continue  # debug information refers to every function; it is no use of one
            caller = obj.function_at((rel.section, rel.offset))
            if isinstance(target, str):
                if rel.kind in CONTROL_RELOCS and caller is not None:
                    callee_key = _resolve_name(target, globals_, image, caller.name)
                    if callee_key not in nodes[caller.key].callees:
                        nodes[caller.key].callees.append(callee_key)
                elif target in globals_:
                    taken.add(globals_[target].key)
                continue
            callee = obj.function_at(target)
            if callee is None:
                continue
            if rel.kind in CONTROL_RELOCS and caller is not None:
                # a branch inside the function is no call; a call of its own entry is
                # recursion (the object names the section, not the function, as the target)
                self_call = (callee is caller and target[1] == caller.start
                             and _is_call(caller, rel.offset))
                if ((callee is not caller or self_call)
                        and callee.key not in nodes[caller.key].callees):
                    nodes[caller.key].callees.append(callee.key)
            elif callee.start == target[1]:
                taken.add(callee.key)
    _add_library(nodes, image, avr_return)
    _narrow_pointer_calls(nodes, taken, objects, readelf, infos)
    entries = {}
    for name in model.MAIN_NAMES:
        if name in globals_:
            entries["main"] = globals_[name].key
            break
    else:
        raise BudgetError("no main() in the firmware's objects")
    for name, fn in globals_.items():
        if ISR_NAME.match(name):
            entries[name] = fn.key
    return CallGraph(nodes, taken, entries)


def _is_call(fn: Function, offset: int) -> bool:
    """The instruction of fn at offset is a call (not a jump)."""
    return any(i.offset == offset and i.mnemonic in ("call", "rcall") for i in fn.insns)


def _narrow_pointer_calls(nodes: dict[str, Node], taken: set[str], objects: list[ObjectFile],
                          readelf: str, infos: dict[Path, DebugInfo] | None = None) -> None:
    """Each pointer call of the firmware's code reaches the address-taken functions whose type
    is one it can call through (budget_types); without debug information, all of them."""
    by_key = {fn.key: (obj, fn) for obj in objects for fn in obj.functions}
    info = infos if infos is not None else {o.path: DebugInfo(readelf, o.path) for o in objects}
    signature: dict[str, str | None] = {}
    for key in taken:
        obj, fn = by_key[key]
        die = info[obj.path].function(fn.name)
        signature[key] = info[obj.path].signature(die) if die is not None else None
    for node in nodes.values():
        if not node.indirect or node.key not in by_key:
            continue
        obj, fn = by_key[node.key]
        die = info[obj.path].function(fn.name)
        if die is None:
            continue
        types = info[obj.path].pointer_types(die, obj.variables_used(fn),
                                             [c.split("@")[0] for c in node.callees])
        node.pointer_targets = sorted(k for k, sig in signature.items()
                                      if sig is None or sig in types)


def _add_library(nodes: dict[str, Node], image: LinkedImage, avr_return: int) -> None:
    """Nodes for the intrinsics and the library routines the firmware reaches."""
    todo = [c for n in list(nodes.values()) for c in n.callees if c not in nodes]
    while todo:
        key = todo.pop()
        if key in nodes:
            continue
        name, _, kind = key.partition("@")
        if kind == "intrinsic":
            nodes[key] = Node(key, "intrinsic", 0, 0)
            continue
        r = image.routine(name)
        su = avr_return + r.pushes  # what -fstack-usage would say: no locals in these
        callees = [f"{c}@library" for c in r.calls]
        indirect = r.indirect and name not in model.TABLE_JUMPS
        nodes[key] = Node(key, "library", model.dspic_frame(su, r.pushes, avr_return),
                          model.dspic_body(su, r.pushes, avr_return), callees, indirect)
        todo += [c for c in callees if c not in nodes]


@dataclass(frozen=True)
class Level:
    """The deepest ISR at one interrupt priority."""

    ipl: int
    isr: str
    path: CallPath


@dataclass(frozen=True)
class StackEstimate:
    """main's deepest path, the ISRs that can be on the stack at once above it (the deepest of
    each priority level when interrupts nest; the deepest of all when they do not), their sum."""

    main: CallPath
    levels: tuple[Level, ...]
    isrs: dict[str, CallPath]
    nested: bool = True

    @property
    def worst(self) -> int:
        """main plus the ISRs above it: one per level, each preempting the one below it, or
        the deepest one alone without nesting."""
        return self.main.bytes + sum(lv.path.bytes for lv in self.levels)


def estimate(graph: CallGraph, prio: dict[str, Priority], nested: bool = True) -> StackEstimate:
    """The worst-case stack: main + the deepest ISR of every distinct priority level, or with
    nesting disabled (INTCON1.NSTDIS = 1) main + the deepest ISR of any level."""
    graph.check_direct_recursion()
    main = graph.deepest(graph.entries["main"])
    isrs = {name: graph.deepest(key, isr=True) for name, key in graph.entries.items()
            if name != "main"}
    by_level: dict[int, Level] = {}
    for name, path in sorted(isrs.items()):
        for ipl in prio[name].levels:
            if ipl == 0:  # priority 0 disables the source
                continue
            if ipl not in by_level or path.bytes > by_level[ipl].path.bytes:
                by_level[ipl] = Level(ipl, name, path)
    levels = tuple(by_level[k] for k in sorted(by_level, reverse=True))
    if not nested and levels:
        levels = (max(levels, key=lambda lv: (lv.path.bytes, lv.ipl)),)
    return StackEstimate(main, levels, isrs, nested)
