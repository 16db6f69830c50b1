"""``python -m agbot_lite make-samples``: regenerate ``data/samples`` and its manifest."""

from __future__ import annotations

import argparse
from pathlib import Path


def run(args: argparse.Namespace) -> int:
    from agbot_lite.samples import make_samples, sample_groups

    if args.list:
        for group in sample_groups():
            print(f"{group.name:16s} {group.module.__name__}")
        return 0
    manifest = make_samples(args.out, args.group or None)
    root = args.out or "data/samples"
    print(f"wrote {len(manifest)} files under {root} (manifest: MANIFEST.json)")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "make-samples", help="regenerate the embedded samples deterministically"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="target folder (default data/samples)"
    )
    parser.add_argument("--group", action="append", help="only this sample group (repeatable)")
    parser.add_argument("--list", action="store_true", help="list the sample groups and exit")
    parser.set_defaults(func=run)
