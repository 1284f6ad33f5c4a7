"""Factory bring-up of dsPID boards: an OpenHTF test station (docs/bringup.md).

    status.py     what every slot is doing, as the operator's page and the CLI show it
    records.py    OpenHTF output callbacks: JSON record, HTML report per board, batch summary
    db.py         the station database (SQLAlchemy: SQLite or PostgreSQL) and its spool
    report.py     yields, first-pass yield, Cp/Cpk, failed boards; report_cli.py its commands
    web.py        the operator's page (127.0.0.1, polls /status.json)
"""
