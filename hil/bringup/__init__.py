"""Factory bring-up of dsPID boards: an OpenHTF test station (docs/bringup.md).

    status.py     what every slot is doing, as the operator's page and the CLI show it
"""
