"""The ``tetrabot`` command: its subcommands, the demo, offline replay, process helpers."""
