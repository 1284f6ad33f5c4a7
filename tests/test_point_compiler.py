"""The point compiler's charges (firmware/vmcu/tools/points.py, docs/vmcu.md "Charged library
time"): what a block costs is the block plus the library work its host instructions stand for
on the dsPIC30F, and an interrupt service routine pays XC16's context save and restore.

The C cases are compiled by the host compiler with the node build's own flags, so a change of
compiler or flags that moves an operation out of the class it is charged by fails here."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TOOLS = REPO / "firmware" / "vmcu" / "tools"


def _load_points():
    spec = importlib.util.spec_from_file_location("vmcu_points", TOOLS / "points.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["vmcu_points"] = mod
    spec.loader.exec_module(mod)
    return mod


points = _load_points()
COSTS = points.Costs.load(points.DEFAULT_COSTS)
LIB = COSTS.library
BLOCK = COSTS.block

# The flags firmware/vmcu/rules.mk compiles a node's firmware with (VMCU_POINT_FLAGS).
NODE_FLAGS = ["-std=c11", "-O2", "-g", "-fPIC", "-fsanitize-coverage=trace-pc",
              "-fsanitize=thread", "--param=tsan-instrument-func-entry-exit=0",
              "--param=tsan-distinguish-volatile=1", "-fno-tree-vectorize"]


def test_the_node_build_compiles_firmware_with_these_flags():
    rules = (REPO / "firmware" / "vmcu" / "rules.mk").read_text()
    flat = re.sub(r"\\\n\s*", " ", rules)
    access = re.search(r"^VMCU_ACCESS_FLAGS := (.*)$", flat, re.M)
    point = re.search(r"^VMCU_POINT_FLAGS := (.*)$", flat, re.M)
    assert access and point
    have = set(access.group(1).split()) | set(point.group(1).split())
    for flag in NODE_FLAGS[4:]:
        assert flag in have, f"rules.mk no longer compiles nodes with {flag}: update this test"


def charges(c_source: str) -> dict[str, list[int]]:
    """Per function of the compiled C: the cost of each block point beyond the block."""
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    src = textwrap.dedent(c_source)
    proc = subprocess.run(["gcc", *NODE_FLAGS, "-x", "c", "-S", "-o", "-", "-"], input=src,
                          capture_output=True, text=True, check=True)
    return block_extras(proc.stdout)


def block_extras(asm: str) -> dict[str, list[int]]:
    lines = asm.splitlines()
    costs = points.Rewriter("timed", COSTS).block_costs(lines)
    out: dict[str, list[int]] = {}
    fn = None
    for i, line in enumerate(lines):
        m = re.match(r"^([A-Za-z_][\w.$]*):", line)
        if m:
            fn = m.group(1)
        if i in costs:
            out.setdefault(fn or "?", []).append(costs[i] - BLOCK)
    return out


def test_software_float_is_charged_by_operation():
    got = charges("""
        float fdiv(float a, float b) { return a / b; }
        float fmul(float a, float b) { return a * b; }
        float fadd(float a, float b) { return a - b; }
        int ftoi(float a) { return (int)a; }
        float itof(int a) { return (float)a; }
        int fcmp(float a, float b) { return a < b; }
    """)
    assert sum(got["fdiv"]) == LIB["float_div"]
    assert sum(got["fmul"]) == LIB["float_mul"]
    assert sum(got["fadd"]) == LIB["float_add"]
    assert sum(got["ftoi"]) == LIB["float_to_int"]
    assert sum(got["itof"]) == LIB["float_from_int"]
    assert sum(got["fcmp"]) == LIB["float_cmp"]


def test_double_is_float_on_the_chip_so_widening_costs_nothing():
    got = charges("float half(float a) { return (float)(a * 0.5); }")
    # float -> double, a double product, double -> float: one product on the chip.
    assert sum(got["half"]) == LIB["float_mul"]


def test_math_functions_are_charged_by_the_calls_table():
    got = charges("""
        #include <math.h>
        float s(float a) { return sinf(a); }
        float a2(float y, float x) { return atan2f(y, x); }
        void sc(float a, float *s, float *c) { *s = sinf(a); *c = cosf(a); }
    """)
    assert sum(got["s"]) == COSTS.calls["sinf"]
    assert sum(got["a2"]) == COSTS.calls["atan2f"]
    # GCC merges the pair into sincosf; the chip's library computes both.
    assert sum(got["sc"]) == COSTS.calls["sinf"] + COSTS.calls["cosf"]


def test_a_division_is_the_hardware_divide_for_16_bit_operands_and_the_library_for_32():
    got = charges("""
        #include <stdint.h>
        int16_t d16(int16_t a, int16_t b) { return (int16_t)(a / b); }
        uint16_t u16(uint16_t a, uint16_t b) { return (uint16_t)(a % b); }
        int32_t d32(int32_t a, int32_t b) { return a / b; }
        uint32_t c32(uint32_t a) { return a / 1000u; }
    """)
    assert sum(got["d16"]) == LIB["div16"]
    assert sum(got["u16"]) == LIB["div16"]
    assert sum(got["d32"]) == LIB["div32"]
    assert sum(got["c32"]) == LIB["div32"], "a division by a constant is a division"


def test_a_product_of_16_bit_values_is_the_hardware_multiplier_and_of_32_bit_ones_is_not():
    got = charges("""
        #include <stdint.h>
        int32_t m16(int16_t a, int16_t b) { return (int32_t)a * b; }
        int32_t m32(int32_t a, int32_t b) { return a * b; }
    """)
    assert sum(got.get("m16", [0])) == 0
    assert sum(got["m32"]) == LIB["mul32"]


def rewritten(c_source: str) -> dict[str, tuple[list[int], list[int]]]:
    """Per function of the compiled and rewritten C: the cycles its block points add beyond
    the block, and those of its return points (an ISR's context restore)."""
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    proc = subprocess.run(["gcc", *NODE_FLAGS, "-x", "c", "-S", "-o", "-", "-"],
                          input=textwrap.dedent(c_source), capture_output=True, text=True,
                          check=True)
    out: dict[str, tuple[list[int], list[int]]] = {}
    fn = "?"
    lines = points.Rewriter("timed", COSTS).rewrite(proc.stdout).splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"^([A-Za-z_][\w.$]*):", line)
        if m:
            fn = m.group(1)
            out.setdefault(fn, ([], []))
        add = re.match(r"^\s+addq\s+\$(\d+), %rax$", line)
        if add:
            # Which point: the vmcu entry it calls when its deadline is met.
            callee = next((c.group(1) for x in lines[i + 1:i + 6]
                           if (c := re.search(r"call\s+(vmcu_\w+)", x))), "")
            if callee == "vmcu_cost_reached":
                out[fn][1].append(int(add.group(1)))
            elif callee == "vmcu_block_reached":
                out[fn][0].append(int(add.group(1)) - BLOCK)
    return out


def test_an_interrupt_service_routine_pays_the_context_save_at_entry_and_restore_at_return():
    got = rewritten("""
        extern void work(void);
        extern volatile int flag;
        void _T1Interrupt(void) { work(); flag = 1; }
        void _INT0Interrupt(void) { flag = 2; }
        void _INT1Interrupt(void) { if (flag) work(); else flag = 4; }
        void plain(void) { work(); flag = 3; }
    """)
    isr = COSTS.isr
    blocks, returns = got["_T1Interrupt"]
    assert blocks[0] == isr["save_calls"], "the save at the entry block"
    assert sum(blocks) - blocks[0] + sum(returns) == isr["restore_calls"], "one restore"
    blocks, returns = got["_INT0Interrupt"]
    assert (blocks[0], returns) == (isr["save_leaf"], [isr["restore_leaf"]])
    blocks, returns = got["_INT1Interrupt"]   # two ways out, a restore on each
    assert blocks[0] == isr["save_calls"]
    assert sum(blocks) - blocks[0] + sum(returns) == 2 * isr["restore_calls"]
    assert got["plain"] == ([0], [])


def test_debug_labels_do_not_split_a_block():
    # With -g, GCC puts .LVL labels inside blocks; only jump targets end one.
    asm = "\n".join([
        "f:", "\t.cfi_startproc", "\tcall\t__sanitizer_cov_trace_pc@PLT", ".LVL3:",
        "\tdivss\t%xmm1, %xmm0", ".LBB4:", "\tmulss\t%xmm1, %xmm0", ".L2:",
        "\tcall\t__sanitizer_cov_trace_pc@PLT", "\taddss\t%xmm1, %xmm0", "\tret",
        "\t.cfi_endproc"])
    lines = asm.splitlines()
    costs = points.Rewriter("timed", COSTS).block_costs(lines)
    assert sorted(costs.values()) == sorted([BLOCK + LIB["float_div"] + LIB["float_mul"],
                                             BLOCK + LIB["float_add"]])


def test_a_math_function_without_a_price_is_a_build_error(tmp_path):
    asm = "\n".join(["f:", "\tcall\t__sanitizer_cov_trace_pc@PLT", "\tcall\ttanf@PLT",
                     "\tret"])
    src, dst = tmp_path / "in.s", tmp_path / "out.s"
    src.write_text(asm + "\n")
    assert points.main(["--mode", "timed", str(src), str(dst)]) == 1
    assert not dst.exists()


def test_an_incomplete_cost_table_is_refused(tmp_path, capsys):
    table = points.DEFAULT_COSTS.read_text().replace("div16 = 19\n", "")
    bad = tmp_path / "costs.toml"
    bad.write_text(table)
    assert points.main(["--c-defines", "--costs", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "[library]" in err and "div16" in err
