"""``python -m agbot_lite weeds-train --data DIR --out MODEL [--kind transfer|cnn]``.

Trains a plant classifier (:class:`agbot_lite.weeds.plants.PlantClassifier`) on either a
CWFID-format folder (classes ``crop`` and ``weed``, one patch per annotated plant; a
pixel vegetation model is trained on its masks as well and stored in the same file, and
the transfer model adds a second stage on plant context: shape, NIR/red statistics and the
distance to a crop row estimated from each image) or a class-per-folder image set
(``DIR/<class>/<image>``), detected automatically.

The output path is checked before any training (missing folders are created, it must be writable;
an existing file is replaced only when it is itself a model written by this command).
Unreadable images are skipped with a ``warning:`` line naming them.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from agbot_lite.commands.common import check_out_file, integer, print_warnings

#: Most ``--threads`` accepted: 4 per CPU.  More threads than cores only add switching,
#: and torch has no bound of its own (``--threads 100000`` crashed the interpreter with a
#: segmentation fault, no error line).
MAX_THREADS = 4 * (os.cpu_count() or 1)


def is_model_file(path: Path) -> bool:
    """True when ``path`` loads as a model written by weeds-train.

    Parameters
    ----------
    path : Path
        An existing file.

    Returns
    -------
    bool
        Whether :meth:`~agbot_lite.weeds.plants.PlantClassifier.load` reads it.
    """
    from agbot_lite.weeds.plants import PlantClassifier

    try:
        PlantClassifier.load(path)
    except (ValueError, OSError):
        return False
    return True


def train(
    data: Path,
    out: Path,
    kind: str = "transfer",
    epochs: int = 40,
    seed: int = 0,
    progress: bool = True,
) -> dict:
    """Train and save; returns a summary (layout, classes, counts, vegetation model).

    Parameters
    ----------
    data : Path
        A CWFID-format or class-per-folder directory.
    out : Path
        Model file to write (replaced only when it is a weeds-train model).
    kind : {"transfer", "cnn"}, default="transfer"
        The classifier (a CWFID folder with ``"transfer"`` also gets plant context).
    epochs : int, default=40
        Training epochs of the ``"cnn"`` kind.
    seed : int, default=0
        Seed of the classifier and of the vegetation model.
    progress : bool, default=True
        Show progress bars.

    Returns
    -------
    dict
        ``layout``, ``classes``, ``counts``, ``vegetation_model``, ``context``, ``skipped``.

    Raises
    ------
    FileExistsError, IsADirectoryError, NotADirectoryError, PermissionError
        ``out`` cannot or may not be written.
    ValueError
        Unusable data (see :func:`~agbot_lite.weeds.plant_data.load_plant_data`).
    """
    import numpy as np

    from agbot_lite.weeds.plant_data import load_plant_data
    from agbot_lite.weeds.plants import PlantClassifier

    check_out_file(out, "--out", replaceable=is_model_file)
    clf = PlantClassifier(kind, epochs=epochs, seed=seed, progress=progress)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        data_set = load_plant_data(data, clf.input_size)
    print_warnings(caught)
    sites = None
    if data_set.layout == "cwfid" and kind == "transfer":
        from agbot_lite.weeds.plant_context import CWFID_CONTEXT, cwfid_sites
        from agbot_lite.weeds.plants import CWFID_CONTEXT_C, CWFID_LAYERS

        # field images: heads on two backbone layers and a second stage on where each
        # plant grows and what it reflects (docs/weeds.md)
        clf = PlantClassifier(
            kind,
            context=CWFID_CONTEXT,
            context_C=CWFID_CONTEXT_C,
            layers=CWFID_LAYERS,
            epochs=epochs,
            seed=seed,
            progress=progress,
        )
        sites = cwfid_sites(data_set.records)
    clf.class_names = data_set.class_names
    counts = np.bincount(data_set.labels, minlength=len(clf.class_names))
    print(
        f"training {kind} on {len(data_set.labels)} patches from {data} ({data_set.layout}): "
        + ", ".join(f"{n} {name}" for name, n in zip(clf.class_names, counts, strict=True)),
        file=sys.stderr,
    )
    clf.fit(data_set.images, data_set.labels, sites)
    if data_set.layout == "cwfid":
        from agbot_lite.vision.learned_vegetation import PixelVegetationModel

        records = data_set.records
        clf.vegetation_ = PixelVegetationModel(random_state=seed).fit(
            [r.image for r in records], [r.mask for r in records]
        )
    clf.save(out)
    return {
        "layout": data_set.layout,
        "classes": list(clf.class_names),
        "counts": counts.tolist(),
        "vegetation_model": clf.vegetation_ is not None,
        "context": list(clf.context),
        "skipped": list(data_set.skipped),
    }


def run(args: argparse.Namespace) -> int:
    """Run the ``weeds-train`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0, or 2 after printing one ``error:`` line (missing folder,
        unwritable ``--out``, bad data, ...).
    """
    try:
        if args.threads is not None:
            import torch

            torch.set_num_threads(args.threads)
        summary = train(args.data, args.out, args.kind, args.epochs, args.seed)
    except (OSError, ValueError, ImportError) as error:
        # one line, whatever the cause (missing folder, unwritable --out, bad data, ...)
        print(f"error: {error}", file=sys.stderr)
        return 2
    extra = " (+ vegetation pixel model)" if summary["vegetation_model"] else ""
    if summary["context"]:
        extra += f" (+ context stage: {', '.join(summary['context'])})"
    print(f"saved {args.kind} model{extra} with classes {summary['classes']} to {args.out}")
    return 0


def register(subparsers) -> None:
    """Add the ``weeds-train`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "weeds-train",
        help="train a crop/weed classifier on a CWFID folder or a class-per-folder image set",
        description=__doc__.split("\n\n")[1],
    )
    parser.add_argument(
        "--data",
        type=Path,
        required=True,
        help="CWFID-format folder or DIR/<class>/<image> folders",
    )
    parser.add_argument("--out", type=Path, required=True, help="model file to write (.pt)")
    parser.add_argument(
        "--kind",
        choices=("transfer", "cnn"),
        default="transfer",
        help="frozen EfficientNet-Lite0 + logistic head (default) or model-1 from scratch",
    )
    parser.add_argument(
        "--epochs",
        type=integer(minimum=1),
        default=40,
        help="training epochs of --kind cnn (default 40; transfer is one pass)",
    )
    parser.add_argument("--seed", type=integer(minimum=0), default=0,
                        help="random seed, an integer >= 0 (default 0)")
    parser.add_argument(
        "--threads", type=integer(1, MAX_THREADS), default=None,
        help=f"torch threads, 1 to {MAX_THREADS} (4 per CPU; default: torch's choice)",
    )
    parser.set_defaults(func=run)
