"""`hil mutate` (docs/mutation.md): each operator on small C sources, the enumeration and its
ids, the test runs' verdicts, the report, the command's refusals, and one run on real dsPID
mutants: one killed, one surviving (in code the selected tests never reach), one stillborn."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from hil.mutate import build, ctokens, equivalents, report, run, sites
from hil.mutate.operators import (
    OPERATORS,
    apply,
    change_ipl,
    drop_volatile,
    flip_comparison,
    off_by_one,
    remove_critical_section,
    swap_arguments,
    widen_timeout,
)

ROOT = Path(__file__).resolve().parent.parent
FIRMWARE = ROOT / "firmware"


def hil(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "hil.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def c(text: str) -> str:
    return textwrap.dedent(text).lstrip("\n")


def changed(src: str, site) -> str:
    return apply(src, site.changes)


# ------------------------------------------------------------------ the tokenizer


def test_tokens_leave_out_comments_strings_and_know_their_function_and_directive():
    src = c('''
        #define TWO(a) \\
            ((a) * 2)   /* a comment
                           over lines */
        static const char *s = "x < y /* no comment */";
        ISR(_T1Interrupt)
        {
            char q = '"'; // a < b
            if (q < 'z') { }
        }
        ''')
    toks = ctokens.tokenize(src)
    assert [t.text for t in toks if t.text == "<"] == ["<"]
    lt = next(t for t in toks if t.text == "<")
    assert (lt.line, lt.function, lt.depth, lt.directive) == (8, "_T1Interrupt", 1, None)
    two = [t for t in toks if t.directive == "define"]
    assert [t.text for t in two][-3:] == ["*", "2", ")"] and two[-1].line == 2
    assert toks[len(two)].text == "static" and toks[len(two)].directive is None
    assert any(t.kind == ctokens.STRING and "<" in t.text for t in toks)
    with pytest.raises(ctokens.CSyntaxError, match="line 1: unterminated comment"):
        ctokens.tokenize("/* open")


def test_integer_literals_keep_their_style():
    assert ctokens.int_value("0x7Fu") == (127, "0x7F", "u")
    assert ctokens.int_value("010") == (8, "010", "")
    assert ctokens.int_value("1.5") is None
    assert ctokens.int_literal(128, "0x7Fu") == "0x80u"
    assert ctokens.int_literal(15, "0x0010") == "0x000F"
    assert ctokens.int_literal(9, "010") == "011"
    assert ctokens.int_literal(6, "5UL") == "6UL"


# ------------------------------------------------------------------ operators

def test_remove_critical_section_drops_both_halves_of_an_enable_pair():
    src = c('''
        void take(void)
        {
            /* IEC0bits.INT0IE = 0; in a comment is no statement */
            IEC0bits.INT0IE = 0;         /* a pending heartbeat waits */
            counts = odometry_take(&acc);
            IEC0bits.INT0IE = 1;
        }
        ''')
    (site,) = remove_critical_section(src)
    assert (site.line, site.column, site.function) == (4, 5, "take")
    out = changed(src, site)
    assert out.count("IEC0bits.INT0IE = ") == 1  # the one in the comment
    assert "    /* a pending heartbeat waits */\n    counts = odometry_take(&acc);\n}" in out
    assert out.count("\n") == src.count("\n") - 1  # the restore's line went, the rest stayed


def test_remove_critical_section_needs_a_pair_in_one_block():
    src = c('''
        void off(void) { IEC0bits.U1TXIE = 0; }
        void on(void) { IEC0bits.U1TXIE = 1; }
        void isr(void)
        {
            if (done) {
                IEC0bits.U1TXIE = 0;
            }
            IEC0bits.U1TXIE = 1;
            IEC0bits.T2IE = 1;
            IEC0bits.T2IE = 0;
        }
        void init(void) { IEC0bits.T1IE = 0; IFS0bits.T1IF = 0; }
        void twice(void) { IEC0bits.T1IE = 0; IEC0bits.T1IE = 0; n++; IEC0bits.T1IE = 1; }
        ''')
    (inner,) = remove_critical_section(src)  # the second mask and the restore
    assert (inner.line, inner.column, inner.function) == (13, 39, "twice")


def test_remove_critical_section_drops_the_ipl_raise_and_keeps_the_restore():
    src = c('''
        void a(void)
        {
            uint16_t old = SRbits.IPL;
            SRbits.IPL = 7;
            shared++;
            SRbits.IPL = old;
            SRbits.IPL = 7;
            other++;
            SRbits.IPL = old;
        }
        ''')
    sites_ = remove_critical_section(src)
    assert [s.line for s in sites_] == [4, 7]  # two sections; the first restore opens none
    out = changed(src, sites_[0])
    assert "SRbits.IPL = 7;\n    shared" not in out and out.count("SRbits.IPL = old;") == 2


def test_change_ipl_moves_a_priority_one_level_within_the_valid_range():
    src = c('''
        #define IPL_HEARTBEAT 6
        #define IPL_LOWEST 1   /* 0 would switch the source off */
        #define IPL_TOP (7)
        #define NOT_AN_IPL 3
        /* #define IPL_COMMENTED 4 */
        void init(void)
        {
            IPC0bits.T1IP = 4;
            IPC2bits.ADIP = IPL_HEARTBEAT;
            SRbits.IPL = 0;
        }
        ''')
    got = [(s.line, s.replacement) for s in change_ipl(src)]
    assert got == [(1, "IPL_HEARTBEAT 5"), (1, "IPL_HEARTBEAT 7"), (2, "IPL_LOWEST 2"),
                   (3, "IPL_TOP 6"), (8, "IPC0bits.T1IP = 3"), (8, "IPC0bits.T1IP = 5"),
                   (10, "SRbits.IPL = 1")]


def test_flip_comparison_flips_operators_in_code_and_macros_only():
    src = c('''
        #include <stdint.h>
        #if LIMIT > 3
        #define FULL(q) ((q)->n >= 64)
        #endif
        int f(int a, int b)
        {
            const char *s = "a < b";   /* a == b */
            char lt = '<';
            if (a < b && a != b) { return a >> 1; }
            return a == b || a > (b << 2) || a <= b;
        }
        ''')
    got = [(s.line, s.original, s.replacement) for s in flip_comparison(src)]
    assert got == [(3, "n >= 64", "n > 64"), (9, "a < b", "a <= b"), (9, "a != b", "a == b"),
                   (10, "a == b", "a != b"), (10, "a > (", "a >= ("), (10, "a <= b", "a < b")]
    out = changed(src, flip_comparison(src)[1])
    assert "if (a <= b && a != b)" in out and out.replace("<=", "<", 1) == src


def test_off_by_one_changes_a_comparison_constant_or_an_array_bound():
    src = c('''
        #define LIMIT 10u
        static uint8_t buf[8];
        static uint8_t one[1];
        int f(int n)
        {
            if (n < 0x10u) { return buf[3]; }   /* n < 99 */
            if (LIMIT <= n || n == 0) { return 1; }
            if (a * 5 < n || n > b[4]) { return 2; }
            return tab[2];
        }
        ''')
    got = [(s.line, s.original, s.replacement) for s in off_by_one(src)]
    assert got == [
        (2, "buf[8]", "buf[7]"),
        (6, "< 0x10u", "< 0x11u"), (6, "< 0x10u", "< 0x0Fu"),
        (7, "LIMIT <=", "(LIMIT + 1) <="), (7, "LIMIT <=", "(LIMIT - 1) <="),
        (7, "== 0", "== 1"),  # never below zero
    ]


def test_swap_arguments_swaps_neighbours_of_calls_in_function_bodies():
    src = c('''
        void set(int a, int b);
        #define M(a, b) set(a, b)
        void f(int x, int y, int *p)
        {
            set(x, y);
            put(x, g(y, 2), "a, b");
            set(x, x);
            take(&x, y);
            take(p, &y);
            if (x) { }
        }
        ''')
    got = [(s.line, s.replacement) for s in swap_arguments(src)]
    assert got == [(5, "set(y, x)"), (6, "put(g(y, 2), x)"), (6, 'put("a, b", g(y, 2))'),
                   (6, "g(2, y)")]
    assert "    put(g(y, 2), x, \"a, b\");" in changed(src, swap_arguments(src)[1])


def test_drop_volatile_names_file_scope_variables_and_their_externs():
    src = c('''
        volatile uint8_t flag;  /* volatile in a comment */
        extern volatile uint16_t ticks;
        static volatile uint16_t head;
        typedef struct { volatile uint16_t tail; } ring_t;
        void f(volatile uint8_t *p) { *(volatile uint8_t *)p = 1; }
        ''')
    got = [(s.line, s.symbol, s.extern) for s in drop_volatile(src)]
    assert got == [(1, "flag", False), (2, "ticks", True), (3, "head", False),
                   (4, None, False), (5, None, False), (5, None, False)]
    assert changed(src, drop_volatile(src)[0]).startswith("uint8_t flag;  /* volatile in")


def test_widen_timeout_doubles_and_increments_named_timeouts():
    src = c('''
        #define RX_TIMEOUT_TICKS 5
        #define TICK_MS 1u
        #define ST_TIMEOUT (-2)
        #define PERIOD 5
        static const uint16_t GUARD_TIMEOUT = 3;
        enum { WAIT_MS = 0x10, };
        void f(void) { over_ms = 5; }
        /* #define OLD_TIMEOUT 9 */
        ''')
    got = [(s.line, s.replacement) for s in widen_timeout(src)]
    assert got == [(1, "RX_TIMEOUT_TICKS 10"), (1, "RX_TIMEOUT_TICKS 6"), (2, "TICK_MS 2u"),
                   (5, "GUARD_TIMEOUT 6"), (5, "GUARD_TIMEOUT 4"), (6, "WAIT_MS 0x20"),
                   (6, "WAIT_MS 0x11")]


_COMPILES = c('''
    #include <stdint.h>
    struct { uint8_t T1IE; uint8_t T1IP; } IEC0bits, IPC0bits;
    #define IPL_TICK 4
    #define WAIT_TIMEOUT 5
    #define LIMIT 10
    #define FULL(v) ((v) >= LIMIT)
    typedef struct { volatile uint8_t n; } q_t;
    volatile uint8_t flag;
    static uint8_t buf[8];
    static int sub(int a, int b) { return a - b; }
    int work(q_t *q, int x);
    int work(q_t *q, int x)
    {
        int r = 0;
        IPC0bits.T1IP = 3;
        IEC0bits.T1IE = 0;
        flag = 1;   /* a < b */
        IEC0bits.T1IE = 1;
        if (x < LIMIT && x != 3) {
            r = sub(x, 2);
        }
        if (FULL(q->n) || x == WAIT_TIMEOUT) {
            r++;
        }
        buf[0] = (uint8_t)(r > 0);
        return r + IPL_TICK + buf[1];
    }
    ''')


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_every_mutant_of_a_c_file_still_compiles(tmp_path):
    """Each operator's output is C: every mutant of a file that uses all seven compiles
    with -Wall -Werror."""
    found = {name: op(_COMPILES) for name, op in OPERATORS.items()}
    assert all(found.values()), {n: len(s) for n, s in found.items()}
    for name, sites_ in found.items():
        for i, s in enumerate(sites_):
            f = tmp_path / f"{name}{i}.c"
            f.write_text(changed(_COMPILES, s))
            proc = subprocess.run(["gcc", "-std=c11", "-Wall", "-Werror", "-fsyntax-only",
                                   str(f)], capture_output=True, text=True, timeout=60)
            assert proc.returncode == 0, (name, s, proc.stderr)
            assert changed(_COMPILES, s) != _COMPILES


# ------------------------------------------------------------------ enumeration and ids


def test_enumeration_is_deterministic_and_the_sample_follows_the_seed():
    a = sites.enumerate_mutants("dspid", FIRMWARE)
    b = sites.enumerate_mutants("dspid", FIRMWARE)
    assert a == b and len(a) > 100
    assert len({m.id for m in a}) == len(a)
    assert {m.operator for m in a} == set(OPERATORS)
    first = sites.sample(a, 20, seed=1)
    assert first == sites.sample(b, 20, seed=1) and len(first) == 20
    assert first != sites.sample(a, 20, seed=2)
    assert [a.index(m) for m in first] == sorted(a.index(m) for m in first)
    assert sites.sample(a, None, seed=1) == a == sites.sample(a, 10_000, seed=1)


def test_ids_stay_when_code_above_moves(tmp_path):
    for part in ("dspid", "common"):
        shutil.copytree(FIRMWARE / part, tmp_path / part)
    before = {m.id: m for m in sites.enumerate_mutants("dspid", FIRMWARE,
                                                       files=["speed.c"])}
    speed = tmp_path / "dspid" / "speed.c"
    speed.write_text("/* a new first line */\n" + speed.read_text())
    after = {m.id: m for m in sites.enumerate_mutants("dspid", tmp_path, files=["speed.c"])}
    assert before.keys() == after.keys()
    assert all(after[i].line == m.line + 1 for i, m in before.items())


def test_the_filters_and_the_firmwares():
    only_speed = sites.enumerate_mutants("dspid", FIRMWARE, ["flip-comparison"],
                                         ["dspid/speed.*"])
    assert only_speed and {(m.file, m.operator) for m in only_speed} <= {
        ("dspid/speed.c", "flip-comparison"), ("dspid/speed.h", "flip-comparison")}
    assert sites.enumerate_mutants("dspid", FIRMWARE, files=["nothing.c"]) == []
    common = sites.enumerate_mutants("common", FIRMWARE)
    assert common and all(m.file.startswith("common/") for m in common)
    assert sites.FIRMWARES["common"].nodes == ("dspid", "dsodo")
    with pytest.raises(sites.MutateError, match="unknown operator 'flip'"):
        sites.enumerate_mutants("dspid", FIRMWARE, ["flip"])
    with pytest.raises(sites.MutateError, match="unknown firmware 'dsPID'"):
        sites.enumerate_mutants("dsPID", FIRMWARE)


def test_the_firmwares_critical_sections_are_found_and_a_volatile_goes_with_its_extern():
    found = sites.enumerate_mutants("dspid", FIRMWARE)
    crit = {m.function for m in found if m.operator == "remove-critical-section"}
    assert {"heartbeat_take_counts", "heartbeat_set_kvel", "uart1_tx_allow"} <= crit
    adc = [m for m in found if m.operator == "drop-volatile" and "adc_due" in m.original]
    assert len(adc) == 1 and adc[0].files == ["dspid/adc.c", "dspid/adc.h"]
    diff = adc[0].diff(FIRMWARE)
    assert "-volatile uint8_t adc_due;\n+uint8_t adc_due;\n" in diff
    assert "+extern uint8_t adc_due;" in diff and "--- a/firmware/dspid/adc.h" in diff


def test_a_named_mutant_must_exist_exactly_once(tmp_path):
    found = sites.enumerate_mutants("dspid", FIRMWARE)
    m = sites.only(found, "remove-critical-section", function="heartbeat_set_kvel")
    assert m.file == "dspid/heartbeat.c"
    with pytest.raises(sites.MutateError, match="0 remove-critical-section mutants in nope"):
        sites.only(found, "remove-critical-section", function="nope")
    with pytest.raises(sites.MutateError, match="did you mean"):
        sites.select(found, [m.id[:-1] + "x"])
    (tmp_path / "dspid").mkdir()
    (tmp_path / "dspid" / "a.c").write_text("int x = 1;\nint y = 1;\n")
    t = sites.from_text("t", "dspid", [("dspid/a.c", "y = 1", "y = 2")], tmp_path)
    assert (t.line, t.column) == (2, 5) and "+int y = 2;" in t.diff(tmp_path)
    with pytest.raises(sites.MutateError, match="2 times, not once"):
        sites.from_text("t", "dspid", [("dspid/a.c", "= 1", "= 2")], tmp_path)


# ------------------------------------------------------------------ builds


def test_a_header_mutant_recompiles_exactly_the_objects_that_include_it(tmp_path):
    """The copied dependency files point at the mutant's build: an edit of speed.h rebuilds
    the objects that include it, and only those, into a new node."""
    snap = build.create_snapshot(tmp_path / "pristine", ("dspid",), FIRMWARE,
                                 ROOT / "build" / "host", jobs=2)
    found = sites.enumerate_mutants("dspid", FIRMWARE, ["widen-timeout"], ["speed.h"])
    mutant = found[0]
    assert mutant.file == "dspid/speed.h"
    objects = {}
    for d in (snap.build / "nodeobj" / "dspid").glob("*.d"):
        obj = d.with_suffix(".o")
        objects[obj.name] = (obj.stat().st_mtime_ns, "dspid/speed.h" in d.read_text())
    assert sum(inc for _, inc in objects.values()) >= 2  # speed.c and its users
    result = build.build_mutant(mutant, tmp_path / "m", snap)
    assert result.ok and result.rebuilt, result.log
    for name, (before, includes) in objects.items():
        after = (result.build / "nodeobj" / "dspid" / name).stat().st_mtime_ns
        assert (after != before) == includes, name
    assert (result.build / "engine").resolve() == (ROOT / "build" / "host" / "engine").resolve()
    assert (result.build / "nodes" / "dsodo.so").is_symlink()
    assert not (result.build / "nodes" / "zero" / "dspid.so").exists()
    assert (result.build / "nodes" / "dspid.so").read_bytes() != \
        (snap.build / "nodes" / "dspid.so").read_bytes()


# ------------------------------------------------------------------ test runs


def _test_file(tmp_path: Path, body: str) -> str:
    path = tmp_path / "test_probe.py"
    path.write_text(c(body))
    return str(path)


def test_a_run_passes_fails_or_errs_by_pytests_status(tmp_path):
    build_dir = ROOT / "build" / "host"
    ok = run.run_tests(build_dir, [_test_file(tmp_path, '''
        import os
        def test_sees_the_build():
            assert os.environ["HIL_BUILD"].endswith("host")
        ''')], 120, ROOT)
    assert ok.status == "passed" and ok.returncode == 0
    bad = run.run_tests(build_dir, [_test_file(tmp_path, '''
        def test_one():
            assert False
        ''')], 120, ROOT)
    assert bad.status == "failed" and bad.detail.startswith("FAILED ")
    assert "test_probe.py::test_one" in bad.detail
    none = run.run_tests(build_dir, [_test_file(tmp_path, "X = 1\n")], 120, ROOT)
    assert none.status == run.ERROR and "pytest exited 5" in none.detail


def test_a_run_over_its_timeout_is_killed_with_what_it_started(tmp_path):
    pid_file = tmp_path / "child.pid"
    probe = _test_file(tmp_path, f'''
        import subprocess, time
        def test_hangs():
            child = subprocess.Popen(["sleep", "120"])
            open({str(pid_file)!r}, "w").write(str(child.pid))
            time.sleep(120)
        ''')
    t0 = time.monotonic()
    got = run.run_tests(ROOT / "build" / "host", [probe], 4, ROOT)
    assert got.status == run.TIMEOUT and got.returncode is None
    assert time.monotonic() - t0 < 30
    _assert_gone(int(pid_file.read_text()))


def _assert_gone(pid: int) -> None:
    for _ in range(50):  # a killed child is reaped by init shortly
        stat = Path(f"/proc/{pid}/stat")
        try:
            if stat.read_text().rsplit(")", 1)[1].split()[0] == "Z":
                return
        except FileNotFoundError:
            return
        time.sleep(0.1)
    pytest.fail(f"the test's child {pid} outlived its run")


def test_an_interrupted_run_ends_with_what_it_started(tmp_path):
    pid_file = tmp_path / "child.pid"
    probe = _test_file(tmp_path, f'''
        import subprocess, time
        def test_hangs():
            child = subprocess.Popen(["sleep", "120"])
            open({str(pid_file)!r}, "w").write(str(child.pid))
            time.sleep(120)
        ''')

    def interrupt_when_started():
        for _ in range(300):
            if pid_file.exists() and pid_file.read_text():
                break
            time.sleep(0.1)
        os.kill(os.getpid(), signal.SIGINT)

    # Python's own Ctrl-C handler for the test: another test of this worker may have imported
    # OpenHTF, whose SIGINT handler raises KeyboardInterrupt only once per process
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Thread(target=interrupt_when_started, daemon=True).start()
        with pytest.raises(KeyboardInterrupt):
            run.run_tests(ROOT / "build" / "host", [probe], 300, ROOT)
    finally:
        signal.signal(signal.SIGINT, old)
    _assert_gone(int(pid_file.read_text()))


# ------------------------------------------------------------------ the report


def _outcomes(tmp_path: Path) -> list[run.Outcome]:
    (tmp_path / "dspid").mkdir()
    (tmp_path / "dspid" / "a.c").write_text("int a = 1;\nint b = 2;\nint c = 3;\n")
    made = []
    for name, old, status in (("k", "a = 1", run.KILLED), ("s", "b = 2", run.SURVIVED),
                              ("t", "c = 3", run.TIMEOUT), ("x", "int a", run.STILLBORN),
                              ("e", "int b", run.EQUIVALENT)):
        m = sites.from_text(name, "dspid", [("dspid/a.c", old, old + "0")], tmp_path)
        made.append(run.Outcome(m, status, 1.0, 2.0, f"detail of {name}", m.diff(tmp_path)))
    return made


def test_the_report_follows_its_documented_schema(tmp_path):
    outcomes = _outcomes(tmp_path)
    info = report.RunInfo(command="hil mutate ...", firmware="dspid", nodes=("dspid",),
                          tests=["tests/test_x.py"], operators=list(OPERATORS), files=[],
                          seed=1, limit=5, sites=9, jobs=2, timeout_s=40, baseline_build_s=7,
                          baseline_tests_s=1, wall_s=30, min_score=None)
    doc = json.loads(json.dumps(report.document(info, outcomes)))
    assert doc["schema"] == report.SCHEMA == 1
    assert doc["counts"] == {"killed": 1, "timeout": 1, "survived": 1, "stillborn": 1,
                             "equivalent": 1, "unused": 0, "error": 0}
    assert doc["score"] == pytest.approx(2 / 3) and doc["sampled"] == 5
    documented = (ROOT / "docs" / "mutation.md").read_text()
    section = documented.split("## The report", 1)[1].split("\n## ", 1)[0]
    for key in (*doc, *doc["mutants"][0], *doc["baseline"]):
        assert f"`{key}`" in section, f"docs/mutation.md does not describe {key!r}"
    survivors = [m for m in doc["mutants"] if m["diff_file"]]
    assert [m["id"] for m in survivors] == ["s"]
    out = tmp_path / "out"
    (out / "survivors").mkdir(parents=True)
    (out / "survivors" / "stale.diff").write_text("from an older run")
    path = report.write(out, doc, outcomes)
    assert json.loads(path.read_text()) == doc
    assert sorted(p.name for p in (out / "survivors").iterdir()) == ["s.diff"]
    assert "+int b = 20;" in (out / "survivors" / "s.diff").read_text()
    text = report.summary(doc, out)
    assert "score 0.667: 2 killed (1 by timeout) of 3 scored, 1 survived" in text
    assert "survivors (diffs in" in text and "s  dspid/a.c:2:5" in text
    assert "equivalent (listed, not run):" in text and "detail of e" in text
    assert len(text.splitlines()) < 25
    many = {**doc, "mutants": [{**doc["mutants"][4], "id": f"e{i}"} for i in range(12)]}
    text = report.summary(many, out)
    assert "e4  dspid/a.c" in text and "e5  " not in text
    assert "  ... and 7 more (report.json)" in text


def test_equivalents_are_read_with_their_reasons(tmp_path):
    shipped = equivalents.load(equivalents.default_path())
    ids = {m.id for f in sites.FIRMWARES for m in sites.enumerate_mutants(f, FIRMWARE)}
    assert set(shipped) <= ids, "fixtures/mutants/equivalent.toml lists mutants that no " \
        f"longer exist: {sorted(set(shipped) - ids)}"
    bad = tmp_path / "eq.toml"
    bad.write_text('[[mutant]]\nid = "x"\nreason = "short"\n')
    with pytest.raises(sites.MutateError, match=r"eq.toml: .*reason"):
        equivalents.load(bad)
    bad.write_text('[[mutant]]\nid = "x"\nreason = "a long enough reason"\n' * 2)
    with pytest.raises(sites.MutateError, match="listed twice"):
        equivalents.load(bad)
    bad.write_text('[[mutant]]\nid = "x"\nreasn = "a long enough reason"\n')
    with pytest.raises(sites.MutateError, match="reasn"):
        equivalents.load(bad)


# ------------------------------------------------------------------ the command's refusals


@pytest.mark.parametrize(("args", "words"), [
    (("--firmware", "dsPID", "--list"), "invalid choice: 'dsPID' (choose from"),
    (("--operators", "flip-comparisons", "--list"), "did you mean 'flip-comparison'"),
    (("--files", "nothing*.c", "--list"), "nothing to mutate: no site in firmware/dspid"),
    (("--tests", "tests/test_no_such_file.py"), "--tests tests/test_no_such_file.py: no such"),
    (("--tests", "tests/test_dspid_safety.py -x"), "give paths or node ids only"),
    ((), "--tests is required"),
    (("--mutant", "dspid-nope", "--list"), "--mutant 'dspid-nope': no such mutant"),
    (("--min-score", "1.5", "--list"), "give a score from 0 to 1"),
    (("--limit", "0", "--list"), "give a whole number >= 1"),
])
def test_bad_input_exits_2_saying_what_to_fix(args, words):
    proc = hil("mutate", *args)
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and proc.stdout == ""


def test_a_bad_equivalents_file_or_out_folder_is_refused(tmp_path):
    bad = tmp_path / "eq.toml"
    bad.write_text("[[mutant]]\nid = 3\n")
    proc = hil("mutate", "--tests", "tests/test_dspid_safety.py", "--equivalents", str(bad))
    assert proc.returncode == 2 and f"{bad}:" in proc.stderr
    afile = tmp_path / "f"
    afile.write_text("")
    proc = hil("mutate", "--tests", "tests/test_dspid_safety.py", "--out", str(afile))
    assert proc.returncode == 2 and "is a file, not a folder" in proc.stderr


def test_mutate_needs_a_checkout(monkeypatch, capsys):
    from hil import cli, locations

    monkeypatch.setattr(locations, "checkout", lambda: None)
    assert cli.main(["mutate", "--list"]) == 2
    err = capsys.readouterr().err
    assert "hil mutate works on the repository's files" in err and "from a checkout" in err


def test_list_prints_the_same_sites_for_the_same_seed():
    one = hil("mutate", "--firmware", "dsodo", "--list", "--limit", "15", "--seed", "7")
    two = hil("mutate", "--firmware", "dsodo", "--list", "--limit", "15", "--seed", "7")
    other = hil("mutate", "--firmware", "dsodo", "--list", "--limit", "15", "--seed", "8")
    assert one.returncode == 0 and one.stdout == two.stdout != other.stdout
    rows = [line.split("\t") for line in one.stdout.splitlines()]
    assert len(rows) == 15 and all(len(r) == 4 and r[1].startswith("dsodo/") for r in rows)
    assert "15 of " in one.stderr


# ------------------------------------------------------------------ end to end


def test_a_run_on_dspid_mutants_kills_one_keeps_a_survivor_and_counts_a_stillborn(tmp_path):
    """With the heartbeat-loss tests: the loss threshold flipped is killed, the LED's blink
    period (which no safety test looks at) survives, arguments of another type swapped do
    not compile; a mutant listed as equivalent is not run; --min-score fails the run."""
    found = sites.enumerate_mutants("dspid", FIRMWARE)
    killed = sites.only([m for m in found if "PROTO_HEARTBEAT_LOST_MS" in m.original],
                        "flip-comparison", function="control_guard")
    survivor = sites.only([m for m in found if m.replacement.endswith("(LED1_PERIOD_MS + 1)")],
                          "off-by-one", file="dspid/timebase.c")
    stillborn = sites.only([m for m in found if m.replacement == "reply(data, pkt)"],
                           "swap-arguments", function="on_READ_STATUS")
    listed = sites.only([m for m in found if m.replacement.endswith("(LED1_ON_MS + 1)")],
                        "off-by-one", file="dspid/timebase.c")
    eq = tmp_path / "eq.toml"
    eq.write_text(f'[[mutant]]\nid = "{listed.id}"\nreason = "listed by the test as one"\n')
    out = tmp_path / "out"
    args = ["mutate", "--firmware", "dspid", "--tests", "tests/test_dspid_safety.py",
            "--keyword", "heartbeat", "--jobs", "2", "--out", str(out), "--equivalents",
            str(eq), "--min-score", "0.9", "--work", str(tmp_path / "work")]
    for m in (killed, survivor, stillborn, listed):
        args += ["--mutant", m.id]
    proc = hil(*args)
    assert proc.returncode == 1, proc.stdout + proc.stderr  # 0.5 < --min-score 0.9
    assert "score 0.500 is below --min-score 0.9" in proc.stderr
    doc = json.loads((out / "report.json").read_text())
    status = {m["id"]: m["status"] for m in doc["mutants"]}
    assert status == {killed.id: "killed", survivor.id: "survived",
                      stillborn.id: "stillborn", listed.id: "equivalent"}
    assert doc["score"] == 0.5 and doc["counts"]["stillborn"] == 1
    by_id = {m["id"]: m for m in doc["mutants"]}
    assert "test_dspid_safety.py::" in by_id[killed.id]["detail"]
    assert "error" in by_id[stillborn.id]["detail"]
    assert by_id[listed.id]["detail"] == "listed by the test as one"
    diffs = list((out / "survivors").iterdir())
    assert [p.name for p in diffs] == [f"{survivor.id}.diff"]
    assert "+        if (++led_phase_ms >= (LED1_PERIOD_MS + 1)) {" in diffs[0].read_text()
    assert f"survivors (diffs in {out / 'survivors'}):" in proc.stdout
    assert list((tmp_path / "work").iterdir()) == []  # the build folders are gone
    assert doc["tests"] == ["tests/test_dspid_safety.py", "-k", "heartbeat"]
    assert doc["sites"] == len(found) and f"--mutant {killed.id}" in doc["command"]
    assert doc["nodes"] == ["dspid"]
