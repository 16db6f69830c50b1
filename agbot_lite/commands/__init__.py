"""Sub-commands of ``python -m agbot_lite``; one module per command (see :mod:`agbot_lite.cli`)."""
