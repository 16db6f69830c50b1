"""``python -m agbot_lite make-samples``: regenerate ``data/samples`` and its manifest.

``--out`` must be a new or empty folder or one written by make-samples before (it holds the
marker file ``.agbot-samples``); only files listed in its manifest, and still as make-samples
wrote them (their SHA-256 in the manifest), are replaced or removed.  ``--overwrite`` also
replaces edited files and files at a generated name that make-samples did not write.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def run(args: argparse.Namespace) -> int:
    """Run the ``make-samples`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    from agbot_lite.samples import make_samples, sample_groups

    if args.list:
        for group in sample_groups():
            print(f"{group.name:16s} {group.module.__name__}")
        return 0
    from agbot_lite.config import samples_dir

    root = args.out if args.out is not None else samples_dir()
    manifest = make_samples(root, args.group or None, overwrite=args.overwrite)
    print(f"wrote {len(manifest)} files under {root} (manifest: {root / 'MANIFEST.json'})")
    return 0


def register(subparsers) -> None:
    """Add the ``make-samples`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "make-samples", help="regenerate the embedded samples deterministically"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="target folder (default data/samples)"
    )
    parser.add_argument("--group", action="append", help="only this sample group (repeatable)")
    parser.add_argument("--list", action="store_true", help="list the sample groups and exit")
    parser.add_argument(
        "--overwrite", action="store_true",
        help="also replace generated files edited since, and files at a generated name that "
        "make-samples did not write",
    )
    parser.set_defaults(func=run)
