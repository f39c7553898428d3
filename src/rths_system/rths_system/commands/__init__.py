"""One module per ``./rths`` sub-command (see :mod:`rths_system.cli`)."""
