"""Factory bring-up of dsPID boards: an OpenHTF test station (docs/bringup.md).

    procedure.py  the bring-up procedure as OpenHTF phases (limits: fixtures/limits/bringup.toml)
    plugs.py      the target, operator and instruments plugs (SimInstruments on the simulator)
    station.py    N slots at once, the FIFO lock on the shared instruments, the records
    faults.py     faulty simulated boards (bench options the engine acts on)
    cli.py        `hil bringup run`
    status.py     what every slot is doing, as the operator's page and the CLI show it
    records.py    OpenHTF output callbacks: JSON record, HTML report per board, batch summary
    db.py         the station database (SQLAlchemy: SQLite or PostgreSQL) and its spool
    report.py     yields, first-pass yield, Cp/Cpk, failed boards; report_cli.py its commands
    web.py        the operator's page (127.0.0.1, polls /status.json)
"""
