"""``python -m agbot_lite reproduce``: every thesis number the toolkit covers, printed vs computed.

See :mod:`agbot_lite.reproduce` for the rows and their statuses.  Uses ``--shared PATH``,
else the reference data found by :func:`agbot_lite.config.shared_dir` (``../shared`` or
``AGBOT_SHARED``), else the package's own data only (and says what it skipped).  Writes
``reproduce.json`` (every row) to ``--out`` when given.  Exit code 1 when any row is a
``MISMATCH``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agbot_lite.commands.common import add_overwrite, check_out_dir

CHAPTERS = ("ch3", "ch4", "ch5", "ch6", "ch7")

#: Entries of ``thesis_values.json`` that ``reproduce`` reads unconditionally (key paths).
REQUIRED_VALUES = (
    ("space_fusion_example_6_7", "distance_sums_d_i", "printed"),
    ("space_fusion_example_6_7", "entropies", "printed"),
    ("space_fusion_example_6_7", "weights", "printed"),
    ("crop_rows_table_3_2_mean_iou",),
    ("fuzzy_chapter_7", "printed_scores"),
)


def check_thesis_values(shared: Path) -> None:
    """Refuse a malformed ``reference/thesis_values.json`` with its path (and line).

    Parameters
    ----------
    shared : Path
        The reference-data folder (a missing ``thesis_values.json`` is fine).

    Raises
    ------
    ValueError
        The file is not UTF-8 JSON, not an object, or lacks an entry of
        :data:`REQUIRED_VALUES`.
    """
    path = shared / "reference" / "thesis_values.json"
    if not path.is_file():
        return  # optional: reproduce then uses the quoted printed values
    try:
        values = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not UTF-8 text ({error.reason} at byte {error.start})"
                         ) from None
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}:{error.lineno}:{error.colno}: not valid JSON ({error.msg})"
                         ) from None
    if not isinstance(values, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(values).__name__}")
    for keys in REQUIRED_VALUES:
        node = values
        for depth, key in enumerate(keys):
            if not isinstance(node, dict) or key not in node:
                raise ValueError(f"{path}: missing entry {'.'.join(keys[: depth + 1])!r}")
            node = node[key]


def run(args: argparse.Namespace) -> int:
    """Run the ``reproduce`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0, or 1 when a row is a ``MISMATCH``.
    """
    from agbot_lite.config import shared_dir
    from agbot_lite.reproduce import format_rows, reproduce, rows_to_json, status_counts

    repeated = sorted({c for c in args.only or () if args.only.count(c) > 1})
    if repeated:  # checked before --out is created or any chapter runs
        raise ValueError(f"--only {repeated[0]} given more than once; give each chapter once")
    if args.shared is not None:
        shared = Path(args.shared).expanduser()
        if not shared.is_dir():
            raise FileNotFoundError(f"--shared {shared} is not a folder")
        if not (shared / "reference").is_dir() and not (shared / "data").is_dir():
            raise FileNotFoundError(f"--shared {shared} has neither reference/ nor data/: "
                                    "is it the shared reference folder?")
    else:
        shared = shared_dir()
    if shared is not None:
        check_thesis_values(Path(shared))
    out = (check_out_dir(args.out, "--out", results=("reproduce.json", "synthetic-crbd"),
                         overwrite=args.overwrite)
           if args.out else None)
    only = tuple(args.only) if args.only else None
    from tqdm import tqdm

    bar = tqdm(total=len(only or CHAPTERS), desc="reproducing", unit="chapter",
               disable=args.quiet)
    try:
        rows, info = reproduce(shared, work=out, only=only, progress=lambda key: bar.update(1))
    except (KeyError, TypeError) as error:  # a thesis_values.json entry of the wrong shape
        if shared is None:
            raise
        raise ValueError(f"{Path(shared) / 'reference' / 'thesis_values.json'}: an entry has "
                         f"the wrong shape or is missing ({type(error).__name__}: {error})"
                         ) from error
    bar.close()
    print(f"values: {info['values']}; shared data: {info['shared'] or 'none (samples only)'}")
    print(format_rows(rows))
    counts = status_counts(rows)
    print("\n" + ", ".join(f"{k}: {v}" for k, v in counts.items()))
    if shared is None:
        print("without ../shared: CRBD tables ran on synthetic frames; the two-camera rows and "
              "the verified values of thesis_values.json were skipped")
    if out is not None:
        path = out / "reproduce.json"
        path.write_text(json.dumps(rows_to_json(rows, info), indent=2))
        print(f"wrote {path}")
    return 1 if counts.get("MISMATCH") else 0


def register(subparsers) -> None:
    """Add the ``reproduce`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "reproduce", help="recompute the thesis's numbers: printed vs computed, with a status")
    parser.add_argument("--out", default=None, help="folder for reproduce.json (optional)")
    parser.add_argument("--shared", default=None,
                        help="the shared reference folder (default: ../shared or AGBOT_SHARED)")
    parser.add_argument("--only", nargs="+", choices=CHAPTERS, default=None,
                        help="restrict to some chapters")
    add_overwrite(parser, "reproduce.json and synthetic-crbd/ in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)
