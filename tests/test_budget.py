"""The resource-budget tool (firmware/check16/budget.py, docs/xc16.md "Resource budgets"): it
fails a firmware that does not fit, with the exact figures, and the real firmwares fit.

The tool reads avr-gcc objects (the 16-bit check's compiler); without avr-gcc these tests skip
(scripts/system-deps.sh installs it where CI runs).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "firmware"
BUDGET = FIRMWARE / "check16" / "budget.py"
BUILD = ROOT / "build" / "check16"

pytestmark = pytest.mark.skipif(
    shutil.which("avr-gcc") is None or shutil.which("avr-readelf") is None,
    reason="avr-gcc and the AVR binutils are not installed (apt-get install gcc-avr "
           "binutils-avr avr-libc, or scripts/system-deps.sh): the budget tool reads their "
           "objects",
)

sys.path.insert(0, str(FIRMWARE / "check16"))
import budget_model as model  # noqa: E402

# A firmware in miniature: 1500 bytes of one array, ten structs of a byte and a word (3 bytes
# each on the AVR, 4 on the dsPIC: the word goes on an even address), a call chain main ->
# outer -> inner with a 40-byte local buffer at its end, and two interrupts at priorities 5
# and 6 (the assignments the tool reads), which nest unless NSTDIS is set.
TINY = r"""
#include <stdint.h>

extern volatile struct { unsigned T1IP : 3; } IPC0bits;
extern volatile struct { unsigned U1RXIP : 3; } IPC2bits;
extern volatile struct { unsigned NSTDIS : 1; } INTCON1bits;

volatile uint8_t big[1500];
struct pair { uint8_t tag; int16_t value; };
volatile struct pair pairs[10];

__attribute__((noinline)) uint8_t inner(uint8_t seed)
{
    volatile uint8_t buf[40];
    uint8_t i;
    for (i = 0; i < sizeof buf; i++) {
        buf[i] = (uint8_t)(seed + i);
    }
    return buf[seed & 31u]; /* no library call on the path */
}

__attribute__((noinline)) uint8_t outer(uint8_t seed)
{
    return (uint8_t)(inner(seed) + big[seed]);
}

void _T1Interrupt(void) { big[1] = big[0]; }
void _U1RXInterrupt(void) { pairs[0].value = big[2]; }

int vmcu_firmware_main(void)
{
    IPC0bits.T1IP = 5;
    IPC2bits.U1RXIP = 6;
    NESTING
    for (;;) {
        pairs[1].tag = outer(big[3]);
    }
}
"""


def compile_tiny(tmp: Path, nesting: str = "") -> Path:
    """The miniature compiled as make check16 compiles the firmware (objects, .su, .d)."""
    (tmp / "tiny.c").write_text(TINY.replace("NESTING", nesting), encoding="utf-8")
    subprocess.run(
        ["avr-gcc", "-mmcu=atmega2560", "-std=gnu99", "-Os", "-fstack-usage", "-gdwarf-4",
         "-MMD", "-MP", "-c", "tiny.c", "-o", "tiny.o"],
        cwd=tmp, check=True, capture_output=True, timeout=120,
    )
    return tmp / "tiny.o"


def run_budget(tmp: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """The tool's command line, where the compiler ran (the .d files name the sources so)."""
    return subprocess.run(
        [sys.executable, str(BUDGET), "--json", "out.json", *args,
         "--firmware", "tiny", "dsPIC30F3013", "tiny.o"],
        cwd=tmp, capture_output=True, text=True, timeout=300,
    )


def avr_frames(obj: Path) -> dict[str, int]:
    """Each function's dsPIC frame by the model's rule, from the compiler's own figures: its
    .su entry and the pushes of its prologue in the disassembly."""
    su = {line.split("\t")[0].rsplit(":", 1)[-1]: int(line.split("\t")[1])
          for line in obj.with_suffix(".su").read_text().splitlines()}
    pushes: dict[str, int] = {}
    current = None
    for line in subprocess.run(["avr-objdump", "-d", str(obj)], capture_output=True,
                               text=True, check=True).stdout.splitlines():
        m = re.match(r"^[0-9a-f]+ <(\w+)>:$", line)
        if m:
            current = m.group(1)
            pushes[current] = 0
        elif current and re.search(r"\tpush\t", line):
            pushes[current] += 1
    ret = 3  # the atmega2560's 22-bit return address
    return {f: model.dspic_frame(su[f], pushes[f], ret) for f in su}


def test_a_firmware_over_its_budget_fails_with_the_exact_figures(tmp_path):
    obj = compile_tiny(tmp_path)
    frames = avr_frames(obj)
    # the deepest path from main, and each interrupt's entry, prologue and body
    main = frames["vmcu_firmware_main"] + frames["outer"] + frames["inner"]
    isr_cost = {name: frames[name] - model.DSPIC_RETURN - model.DSPIC_LNK + model.ISR_ENTRY
                + model.ISR_PROLOGUE for name in ("_T1Interrupt", "_U1RXInterrupt")}
    stack = main + sum(isr_cost.values())  # priorities 5 and 6: one preempts the other
    static = 1500 + 10 * 4  # not 10 * 3: the dsPIC aligns each pair's word
    margin = model.ram_margin(stack)
    need = static + max(stack + margin, model.LINK_MIN_STACK)

    r = run_budget(tmp_path, "--ram-limit", "1024")
    assert r.returncode == 1, r.stdout + r.stderr
    assert f"{static} B as XC16 lays them out on the dsPIC (+10 B of alignment)" in r.stdout
    assert (f"tiny does not fit the dsPIC30F3013's RAM: needs {need} B (static {static} + "
            f"stack {stack} + margin {margin}") in r.stderr
    assert f"over by {need - 1024} B" in r.stderr
    assert "big 1500 B" in r.stderr and "pairs 40 B" in r.stderr
    figures = json.loads((tmp_path / "out.json").read_text())["firmwares"]["tiny"]
    assert figures["fits"] is False
    assert figures["ram"]["static"] == static and figures["ram"]["static_avr"] == 1530
    assert figures["stack"]["main"]["functions"] == ["vmcu_firmware_main", "outer", "inner"]
    assert figures["stack"]["main"]["bytes"] == main
    assert figures["stack"]["worst"] == stack and figures["stack"]["nested"] is True
    assert {lv["isr"]: lv["ipl"] for lv in figures["stack"]["levels"]} == {
        "_U1RXInterrupt": 6, "_T1Interrupt": 5}

    # the same firmware against the chip's own 2048 B fits, and says so
    ok = run_budget(tmp_path)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "every firmware fits its chip" in ok.stdout


def test_without_nesting_only_the_deepest_interrupt_counts(tmp_path):
    obj = compile_tiny(tmp_path, "INTCON1bits.NSTDIS = 1;")
    frames = avr_frames(obj)
    main = frames["vmcu_firmware_main"] + frames["outer"] + frames["inner"]
    deepest = max(frames[name] - model.DSPIC_RETURN - model.DSPIC_LNK + model.ISR_ENTRY
                  + model.ISR_PROLOGUE for name in ("_T1Interrupt", "_U1RXInterrupt"))
    r = run_budget(tmp_path, "--ram-limit", "1024")
    assert r.returncode == 1
    figures = json.loads((tmp_path / "out.json").read_text())["firmwares"]["tiny"]
    assert figures["stack"]["nested"] is False
    assert figures["stack"]["worst"] == main + deepest
    assert "no nesting: NSTDIS = 1, tiny.c:" in r.stdout


def test_recursion_and_a_missing_frame_are_refused(tmp_path):
    (tmp_path / "rec.c").write_text(
        "int vmcu_firmware_main(void);\n"
        "__attribute__((noinline)) int down(int n) { return n > 1 ? down(n - 1) + down(n - 2)"
        " : n; }\n"
        "int vmcu_firmware_main(void) { return down(3); }\n", encoding="utf-8")
    subprocess.run(["avr-gcc", "-mmcu=atmega2560", "-std=gnu99", "-Os", "-fstack-usage",
                    "-gdwarf-4", "-MMD", "-c", "rec.c", "-o", "rec.o"],
                   cwd=tmp_path, check=True, capture_output=True, timeout=120)
    r = subprocess.run([sys.executable, str(BUDGET), "--firmware", "rec", "dsPIC30F3013",
                        "rec.o"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "recursion, whose stack has no bound: down > down" in r.stderr
    (tmp_path / "rec.su").unlink()
    r = subprocess.run([sys.executable, str(BUDGET), "--firmware", "rec", "dsPIC30F3013",
                        "rec.o"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "rec.su: missing" in r.stderr


def test_ci_runs_the_budget_right_after_the_16_bit_check():
    test_sh = (ROOT / "scripts" / "test.sh").read_text(encoding="utf-8")
    check16 = test_sh.index("make -s -C firmware check16")
    budget = test_sh.index("make -s -C firmware budget")
    assert check16 < budget < test_sh.index('echo "== C unit tests (ASan+UBSan)"')


def test_the_real_firmwares_fit_their_chips():
    """make -C firmware budget (it builds the 16-bit objects first): both firmwares, each
    under its chip's RAM with the margin and under its flash."""
    proc = subprocess.run(["make", "-s", "-C", str(FIRMWARE), "budget"], capture_output=True,
                          text=True, timeout=1800)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    figures = json.loads((BUILD / "budget.json").read_text())["firmwares"]
    assert set(figures) == {"dsPID", "dsODO"}
    for name, chip in (("dsPID", "dsPIC30F4012"), ("dsODO", "dsPIC30F3013")):
        f = figures[name]
        assert f["chip"]["name"] == chip and f["fits"] and not f["failures"], name
        ram = f["ram"]
        assert ram["need"] == ram["static"] + max(f["stack"]["worst"] + ram["margin"],
                                                  ram["link_stack"])
        assert ram["margin"] >= model.ram_margin(f["stack"]["worst"])
        assert ram["need"] <= f["chip"]["ram_bytes"] == 2048, name
        assert f["flash"]["words"] <= f["chip"]["flash_words"], name
    # dsODO keeps the seed's field map whole: 50 x 50 cells of 4 bits and its range bytes
    largest = {v["name"]: v["bytes"] for v in figures["dsODO"]["ram"]["largest"]}
    assert largest["robot_map"] == 1250 + 8
    assert not figures["dsODO"]["stack"]["nested"], "dsODO runs its ISRs without nesting"
    # the link floor of dsODO's XC16 build is its stack reserve (dsodo/rules.mk)
    ram = figures["dsODO"]["ram"]
    assert ram["link_stack"] >= figures["dsODO"]["stack"]["worst"] + ram["margin"]


def test_flash_counts_a_16_bit_pair_of_avr_instructions_as_one_dspic_word(tmp_path):
    """The flash estimate: the AVR does a 16-bit add in two instructions (add, adc) and a
    32-bit one in four, where the dsPIC needs one and two; unpaired 8-bit work stays one word
    each. The upper bound, one word per AVR instruction, is reported beside it."""
    import budget_figures as figures
    from budget_elf import Insn

    def insns(*lines: str) -> list[Insn]:
        out = []
        for k, line in enumerate(lines):
            mnemonic, _, ops = line.partition(" ")
            out.append(Insn(2 * k, mnemonic, None, ops))
        return out

    assert figures.dspic_words(insns("add r24, r22", "adc r25, r23")) == 1
    assert figures.dspic_words(insns("add r22, r18", "adc r23, r19", "adc r24, r20",
                                     "adc r25, r21")) == 2
    assert figures.dspic_words(insns("std Y+1, r24", "std Y+2, r25", "ret")) == 2
    assert figures.dspic_words(insns("lsr r25", "ror r24")) == 1  # high byte first
    # not a pair: a lone 8-bit operation, or the same mnemonic on registers apart
    assert figures.dspic_words(insns("add r24, r22", "sub r25, r23")) == 2
    assert figures.dspic_words(insns("ldi r24, 0x01", "ldi r22, 0x02")) == 2
    assert figures.dspic_words(insns("inc r24", "inc r25")) == 2

    # on a compiled object: a 32-bit sum pairs, so the estimate is below the AVR count
    (tmp_path / "sum.c").write_text(
        "#include <stdint.h>\n"
        "volatile int32_t a, b, c;\n"
        "void add32(void) { c = a + b; }\n", encoding="utf-8")
    subprocess.run(["avr-gcc", "-mmcu=atmega2560", "-Os", "-c", "sum.c", "-o", "sum.o"],
                   cwd=tmp_path, check=True, capture_output=True, timeout=120)
    from budget_elf import disassemble
    code = disassemble("avr-objdump", tmp_path / "sum.o")[".text"]
    # 8 byte loads, 4 adds, 4 byte stores and the return: the bytes pair into 8 words, the
    # return stays one
    assert [i.mnemonic for i in code].count("lds") == 8
    assert figures.dspic_words(code) == (len(code) - 1) // 2 + 1
