"""``python -m agbot_lite``: the command line (see :mod:`agbot_lite.cli`)."""

from agbot_lite.cli import main

raise SystemExit(main())
