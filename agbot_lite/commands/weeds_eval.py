"""``python -m agbot_lite weeds-eval --model MODEL --data DIR [--json OUT]``.

Scores a model written by ``weeds-train`` on a CWFID-format folder (one patch per
annotated plant) or a class-per-folder image set: accuracy, balanced accuracy, per-class
precision / recall / F1 / support and the confusion matrix (rows: truth, columns:
prediction).  For a CWFID folder it also segments the vegetation of every image (with the
model's pixel vegetation model when it has one, else ExG + Otsu + opening/closing) and
reports the mean IoU against the masks.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from agbot_lite.commands.common import check_out_file, print_warnings


def evaluate(model_path: Path, data: Path, progress: bool = True) -> dict:
    """The scores as a JSON-ready dict (keys documented in docs/commands.md).

    Parameters
    ----------
    model_path : Path
        A model written by ``weeds-train``.
    data : Path
        A CWFID-format or class-per-folder directory.
    progress : bool, default=True
        Show progress bars while predicting.

    Returns
    -------
    dict
        ``model``, ``data``, ``layout``, ``classes``, ``n``, ``skipped``, ``accuracy``,
        ``balanced_accuracy``, ``per_class``, ``confusion`` (None / empty without annotated
        plants) and, for CWFID folders, :func:`vegetation_scores`' keys.

    Raises
    ------
    ValueError
        A context model on a class-per-folder set, or unusable data (see
        :func:`~agbot_lite.weeds.plant_data.load_plant_data`).
    """
    from sklearn.metrics import (
        balanced_accuracy_score,
        confusion_matrix,
        precision_recall_fscore_support,
    )

    from agbot_lite.weeds.plant_data import load_plant_data
    from agbot_lite.weeds.plants import PlantClassifier

    clf = PlantClassifier.load(model_path)
    clf.progress = progress
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        data_set = load_plant_data(data, clf.input_size, clf.class_names, need_labels=False)
    print_warnings(caught)
    names = list(clf.class_names)
    result: dict = {
        "model": str(model_path),
        "data": str(data),
        "layout": data_set.layout,
        "classes": names,
        "n": int(len(data_set.labels)),
        "skipped": list(data_set.skipped),
    }
    sites = None
    if clf.context and len(data_set.labels):
        if data_set.layout != "cwfid":
            raise ValueError(
                f"{model_path} uses plant context ({', '.join(clf.context)}), which needs a "
                f"CWFID-format folder; {data} is a class-per-folder set"
            )
        from agbot_lite.weeds.plant_context import cwfid_sites

        sites = cwfid_sites(data_set.records)
    if len(data_set.labels):
        y, pred = data_set.labels, clf.predict(data_set.images, sites)
        labels = list(range(len(names)))
        p, r, f, s = precision_recall_fscore_support(y, pred, labels=labels, zero_division=0)
        result.update(
            accuracy=float((pred == y).mean()),
            balanced_accuracy=float(balanced_accuracy_score(y, pred)),
            per_class={
                n: {
                    "precision": float(p[k]),
                    "recall": float(r[k]),
                    "f1": float(f[k]),
                    "support": int(s[k]),
                }
                for k, n in enumerate(names)
            },
            confusion=confusion_matrix(y, pred, labels=labels).tolist(),
        )
    else:
        result.update(accuracy=None, balanced_accuracy=None, per_class={}, confusion=[])
    if data_set.layout == "cwfid":
        result.update(vegetation_scores(clf, data_set.records))
    return result


def vegetation_scores(clf, records) -> dict:
    """Mean and per-image IoU of the segmented vegetation against the CWFID masks.

    Parameters
    ----------
    clf : PlantClassifier
        The loaded model (its ``vegetation_`` pixel model when it has one, else ExG + Otsu).
    records : iterable of CwfidImage
        Images with their vegetation masks.

    Returns
    -------
    dict
        ``vegetation_iou`` (mean), ``vegetation_method`` and ``vegetation_iou_per_image``
        (``{number: IoU}``).
    """
    import numpy as np

    from agbot_lite.vision.vegetation import mask_iou, segment_vegetation

    ious = {}
    for rec in records:
        if clf.vegetation_ is not None:
            mask = clf.vegetation_.predict(rec.image)
        else:
            mask = segment_vegetation(rec.image, "rgb", index="exg", kernel_size=5).mask
        ious[rec.number] = mask_iou(mask, rec.mask)
    method = "pixel model" if clf.vegetation_ is not None else "ExG + Otsu + open-close (5 px)"
    return {
        "vegetation_iou": float(np.mean(list(ious.values()))),
        "vegetation_method": method,
        "vegetation_iou_per_image": ious,
    }


def is_scores_file(path: Path) -> bool:
    """True when ``path`` is a JSON file written by weeds-eval (safe to replace).

    Parameters
    ----------
    path : Path
        An existing file.

    Returns
    -------
    bool
        Whether it is a JSON object with weeds-eval's keys.
    """
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and {"n", "accuracy", "classes", "confusion"} <= set(data)


def print_report(result: dict) -> None:
    """Print the scores of :func:`evaluate` as text on stdout.

    Parameters
    ----------
    result : dict
        As returned by :func:`evaluate`.
    """
    names = result["classes"]
    print(f"{result['n']} plants scored from {result['data']} ({result['layout']})")
    if result["accuracy"] is not None:
        print(f"accuracy           {result['accuracy']:.4f}")
        print(f"balanced accuracy  {result['balanced_accuracy']:.4f}")
        print(f"{'class':<14}{'precision':>10}{'recall':>8}{'f1':>8}{'support':>9}")
        for name in names:
            c = result["per_class"][name]
            print(
                f"{name:<14}{c['precision']:>10.4f}{c['recall']:>8.4f}{c['f1']:>8.4f}"
                f"{c['support']:>9d}"
            )
        width = max(len(n) for n in names) + 2
        print("confusion (rows: truth, columns: predicted)")
        print(" " * width + "".join(f"{n:>{width}}" for n in names))
        for name, row in zip(names, result["confusion"], strict=True):
            print(f"{name:<{width}}" + "".join(f"{v:>{width}d}" for v in row))
    else:
        print("no annotated plants: classification not scored")
    if "vegetation_iou" in result:
        print(
            f"vegetation IoU     {result['vegetation_iou']:.4f} "
            f"(mean over {len(result['vegetation_iou_per_image'])} images, "
            f"{result['vegetation_method']})"
        )


def run(args: argparse.Namespace) -> int:
    """Run the ``weeds-eval`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0, or 2 after printing one ``error:`` line (unreadable data, bad
        model, ...).
    """
    try:
        if args.json is not None:
            check_out_file(args.json, "--json", replaceable=is_scores_file)
        result = evaluate(args.model, args.data)
        print_report(result)
        if args.json is not None:
            args.json.write_text(json.dumps(result, indent=2) + "\n")
            print(f"wrote {args.json}")
    except (OSError, ValueError, ImportError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


def register(subparsers) -> None:
    """Add the ``weeds-eval`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "weeds-eval",
        help="score a weeds-train model on a CWFID folder or class-per-folder image set",
        description=__doc__.split("\n\n")[1],
    )
    parser.add_argument("--model", type=Path, required=True, help="a file written by weeds-train")
    parser.add_argument(
        "--data",
        type=Path,
        required=True,
        help="CWFID-format folder or DIR/<class>/<image> folders",
    )
    parser.add_argument("--json", type=Path, default=None, help="also write the scores here")
    parser.set_defaults(func=run)
