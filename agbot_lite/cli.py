"""``python -m agbot_lite COMMAND``: a thin layer over the functions the notebooks use.

Each command lives in its own module of :mod:`agbot_lite.commands` and defines
``register(subparsers)``, which adds its parser and sets ``func`` to a callable taking the
parsed arguments and returning an exit code.  New chapters add a module; nothing here
changes.

Errors: every failure, a bad argument as well as a bad file found while working, prints
one ``error: ...`` line on stderr and exits with code 2.  ``--debug`` (before or after the
command name) shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from pathlib import Path

#: Exit code of every error.
ERROR_EXIT = 2

#: Exceptions whose message is already written for the user (no type name printed).
_EXPECTED = (ValueError, OSError, TypeError)


class _OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one ``error:`` line (no usage block)."""

    def error(self, message: str):
        self.exit(ERROR_EXIT, f"error: {message} (see '{self.prog} --help')\n")


def _one_line(error: BaseException) -> str:
    from agbot_lite.commands.common import CommandError

    text = " ".join(str(error).split())
    if not isinstance(error, (*_EXPECTED, CommandError)) or not text:
        text = f"{type(error).__name__}: {text}" if text else type(error).__name__
        text += " (run with --debug for the traceback)"
    return text


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command module's sub-command registered."""
    import agbot_lite.commands as commands

    # the console script is installed as agbot-lite; anything else is "python -m agbot_lite"
    script = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else ""
    parser = _OneLineParser(
        prog="agbot-lite" if script.startswith("agbot-lite") else "python -m agbot_lite",
        description="agbot_lite: precision-agriculture robotics teaching toolkit.",
    )
    parser.add_argument("--debug", action="store_true",
                        help="on an error, show the traceback instead of one error line")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        module = importlib.import_module(f"agbot_lite.commands.{info.name}")
        if hasattr(module, "register"):
            module.register(sub)
    for command in sub.choices.values():  # --debug also after the command name
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help="on an error, show the traceback")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return its exit code (errors print one line and return 2).

    Parameters
    ----------
    argv : sequence of str or None, default=None
        Command-line arguments without the program name; None reads ``sys.argv``.

    Returns
    -------
    int
        The command's exit code; :data:`ERROR_EXIT` after printing one ``error:`` line
        (the traceback is raised instead with ``--debug``), 130 when interrupted.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as error:
        if args.debug:
            raise
        print(f"error: {_one_line(error)}", file=sys.stderr)
        return ERROR_EXIT


if __name__ == "__main__":
    raise SystemExit(main())
