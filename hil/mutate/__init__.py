"""`hil mutate`: mutation testing of the firmware (docs/mutation.md).

    operators.py    the mutation operators over C source text (on tokens: ctokens.py)
    sites.py        mutants of a firmware: enumeration, ids, filters, the seeded sample
    build.py        the built snapshot of the unmutated firmware, each mutant built from it
    run.py          the pytest selection against each mutant, in parallel; verdicts, score
    equivalents.py  fixtures/mutants/equivalent.toml: mutants no test can kill, with reasons
    report.py       report.json, survivors/*.diff, the summary
    cli.py          the `hil mutate` command
"""
