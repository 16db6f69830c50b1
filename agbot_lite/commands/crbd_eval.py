"""``python -m agbot_lite crbd-eval``: score crop-row detectors on a CRBD-format folder.

Prints, per method, mean and median CRDA, mean IoU (our bounding-box protocol, see
:mod:`agbot_lite.rows.evaluate`) and median milliseconds per frame, and the settings used
(the same for every image; ``--calibrate`` derives the top view from the first image's
ground truth, for a folder from one known camera).  ``--json`` writes per-image results;
``--save-tmg DIR`` writes each image's three rows in the benchmark's ``.tmg`` form to
``DIR/<method>/`` (a missing row is written as column -1, which any CRDA implementation scores 0).

Every input folder and output path is checked before the first image is scored; an existing
``--json`` file or a ``--save-tmg`` folder that already holds ``.tmg`` files is refused unless
``--overwrite`` is given.  ``--variant NAME`` scores the images as seen by another camera
(:mod:`agbot_lite.rows.variants`; the ground truth is moved with the image).  ``--jobs N``
scores the images in N processes (joblib); the scores
are identical to ``--jobs 1``, only the milliseconds change (the processes share the cores).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agbot_lite.commands.common import (
    add_overwrite,
    check_in_dir,
    check_out_dir,
    check_out_file,
    integer,
)

#: Most ``--seeds`` accepted.  Every seed after the first scores the whole folder again
#: (CRBD's 281 images at 12 and 66 ms median per frame, docs/rows.md: about 4 s for carolif,
#: 20 s for carolif-curved), so 100 seeds is up to half an hour, and the spread of the mean
#: CRDA is settled long before (docs/rows.md reports 5 seeds); ``--seeds 100000000`` ran for
#: ever.
MAX_SEEDS = 100


def check_paths(args: argparse.Namespace, methods: list[str]) -> None:
    """Every input folder exists and every output can be written, before any scoring.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (``images``, ``gt``, ``tmgem``, ``variant``, ``json``,
        ``save_tmg``, ``overwrite``).
    methods : list of str
        The methods to be scored (one ``--save-tmg`` sub-folder each).

    Raises
    ------
    FileNotFoundError, NotADirectoryError, FileExistsError, PermissionError
        A missing input folder or an output that cannot (or may not) be written.
    ValueError
        An unknown method or variant, an image, ``.crp`` or TMGEM ``.tmg`` that cannot be
        read, or an image the variant leaves without ground truth
        (:func:`agbot_lite.rows.benchmark.check_inputs`).
    """
    check_in_dir(args.images, "--images")
    check_in_dir(args.gt, "--gt")
    check_in_dir(args.tmgem, "--tmgem")
    # a folder without images, or an image, .crp or .tmg that cannot be read: its one
    # error now, before the settings are printed and before any detector runs
    from agbot_lite.rows.benchmark import check_inputs

    check_inputs(args.images, args.gt, methods, tmgem=args.tmgem,
                 variant=getattr(args, "variant", None))
    if args.json is not None:
        from agbot_lite.datasets.crbd import iter_crbd

        # (--json images/x.jpg --overwrite replaced that image with the results)
        read = [path for item in iter_crbd(args.images, args.gt, args.tmgem)
                for path in (item.image_path, item.gt_path, item.tmg_path)]
        check_out_file(args.json, "--json", overwrite=args.overwrite, inputs=read)
    if args.save_tmg is not None:
        from agbot_lite.rows.benchmark import check_tmg_folder

        out = Path(args.save_tmg)
        check_tmg_folder(out, overwrite=args.overwrite, option="--save-tmg")
        for m in methods:
            check_out_dir(out / m, "--save-tmg")


def jobs(text: str) -> int:
    """``--jobs``: -1 (every core) or a number of processes >= 1.

    Parameters
    ----------
    text : str
        The option's text.

    Returns
    -------
    int
        -1 or a count >= 1.

    Raises
    ------
    argparse.ArgumentTypeError
        Not an integer, below -1, or 0.
    """
    n = integer(minimum=-1)(text)
    if n == 0:
        raise argparse.ArgumentTypeError("must be -1 (every core) or at least 1, got 0")
    return n


def run(args: argparse.Namespace) -> int:
    """Run the ``crbd-eval`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    from tqdm import tqdm

    from agbot_lite.rows.benchmark import (
        CRBD_SETTINGS,
        METHOD_SETTINGS,
        SEEDED_METHODS,
        calibrate_folder,
        evaluate_folder,
        scores_to_json,
        summarize,
    )

    methods = args.method or ["carolif"]
    repeated = sorted({m for m in methods if methods.count(m) > 1})
    if repeated:  # it was scored twice and reported as twice the images
        raise ValueError(f"--method {repeated[0]} given more than once; give each method once")
    if not 1 <= args.seeds <= MAX_SEEDS:
        raise ValueError(f"--seeds must be 1 to {MAX_SEEDS}, got {args.seeds}")
    if args.calibrate and getattr(args, "variant", None) is not None:
        # the calibration would come from the original camera, not the variant's
        raise ValueError("--calibrate and --variant cannot be combined: --calibrate takes the "
                         "top view and spacing from the original images' truth, not from the "
                         "variant's camera")
    check_paths(args, methods)
    missing = []

    def report_missing(item):
        what = "ground truth .crp" if item.gt_path is None else "TMGEM .tmg"
        missing.append(item.name)
        tqdm.write(f"warning: {item.image_path.name}: no {what}; skipped", file=sys.stderr)

    def report_unsuited(item, reason):  # (not with --calibrate: its own camera's settings)
        tqdm.write(f"warning: {item.image_path.name} {reason}", file=sys.stderr)

    overrides = calibrate_folder(args.images, args.gt) if args.calibrate else None
    shared = {**CRBD_SETTINGS, **(overrides or {})}
    own = {m: {k: v for k, v in METHOD_SETTINGS[m].items() if k not in (overrides or {})}
           for m in methods}
    settings = {"shared": shared, **own}
    if getattr(args, "variant", None) is not None:  # recorded with the scores and the JSON
        settings["variant"] = args.variant
    print("settings (same for every image):")
    for key, value in settings.items():
        print(f"  {key}: {value}")
    bars = []

    def progress(items):
        bars.append(tqdm(items, desc="crbd-eval", unit="img", file=sys.stderr))
        return bars[-1]

    try:
        scores = evaluate_folder(
            args.images,
            args.gt,
            methods,
            tmgem=args.tmgem,
            save_tmg=args.save_tmg,
            overwrite=args.overwrite,
            progress=progress,
            on_missing=report_missing,
            on_unsuited=report_unsuited if overrides is None else None,
            settings=overrides,
            n_jobs=args.jobs,
            variant=args.variant,
            validate=False,  # check_paths has read every input
        )
    finally:  # an error then prints after a finished bar line, not inside it
        for bar in bars:
            bar.close()
    if not scores:
        raise FileNotFoundError(f"no image in {args.images} has ground truth; nothing scored")
    print(f"{'method':<16}{'images':>7}{'mean CRDA':>11}{'median CRDA':>13}{'mean IoU':>10}"
          f"{'median ms':>11}")
    for s in summarize(scores):
        print(f"{s.method:<16}{s.n_images:>7}{s.mean_crda:>11.4f}{s.median_crda:>13.4f}"
              f"{s.mean_iou:>10.4f}{s.median_ms:>11.1f}")
    seeded = [m for m in methods if m in SEEDED_METHODS]
    if args.seeds > 1 and seeded:
        import numpy as np

        first = {s.method: s.mean_crda for s in summarize(scores) if s.method in seeded}
        spread = seed_spread(args, seeded, overrides, first)
        print(f"mean CRDA over {args.seeds} RANSAC seeds (random_state 0, 10, 20, ...):")
        for method, values in spread.items():
            print(f"  {method:<16} {np.mean(values):.4f} +- {np.std(values):.4f} "
                  f"(min {np.min(values):.4f}, max {np.max(values):.4f})")
    if missing:
        print(f"skipped {len(missing)} image(s) without ground truth/results: "
              f"{', '.join(sorted(set(missing)))}")
    if args.json is not None:
        payload = scores_to_json(scores, {k: str(v) for k, v in settings.items()})
        payload["skipped"] = sorted(set(missing))
        args.json.write_text(json.dumps(payload, indent=1, allow_nan=False))
        print(f"per-image results written to {args.json}")
    if args.save_tmg is not None:
        print(f".tmg files written to {args.save_tmg}/<method>/")
    return 0


def seed_spread(args: argparse.Namespace, methods: list[str], overrides: dict | None,
                first: dict[str, float]) -> dict[str, list[float]]:
    """Mean CRDA of each method for ``args.seeds`` seeds, 0, 10, 20, ... (10 apart, so the
    seeds of ``hypotheses`` > 1, ``random_state + k``, never overlap between runs).

    ``first``: each method's mean CRDA with seed 0, already scored by the main run.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (``seeds``, ``images``, ``gt``, ``jobs``, ``variant``).
    methods : list of str
        Methods scored.
    overrides : dict or None
        Settings applied to every method (None: the defaults).
    first : dict of str to float
        Mean CRDA of each method with seed 0.

    Returns
    -------
    dict of str to list of float
        ``args.seeds`` mean CRDAs per method, seed 0 first.
    """
    from agbot_lite.rows.benchmark import evaluate_folder, summarize

    spread: dict[str, list[float]] = {m: [first[m]] for m in methods}
    for seed in range(1, args.seeds):
        settings = {**(overrides or {}), "random_state": 10 * seed}
        scores = evaluate_folder(args.images, args.gt, methods, settings=settings,
                                 n_jobs=args.jobs, variant=getattr(args, "variant", None),
                                 validate=False)  # (read before the first seed's run)
        for summary in summarize(scores):
            spread[summary.method].append(summary.mean_crda)
    return spread


def register(subparsers) -> None:
    """Add the ``crbd-eval`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    from agbot_lite.rows.benchmark import METHODS
    from agbot_lite.rows.variants import STRESS_VARIANT_NAMES

    parser = subparsers.add_parser(
        "crbd-eval", help="score crop-row detectors (CRDA, IoU, ms/frame) on a CRBD folder"
    )
    parser.add_argument("--images", type=Path, required=True,
                        help="image folder, or a CRBD folder holding images/ gt/ [tmgem/]")
    parser.add_argument("--gt", type=Path, default=None,
                        help="folder of .crp ground truth (default: <images>/gt for a CRBD folder)")
    parser.add_argument("--method", action="append", choices=METHODS,
                        help="method to score (repeatable, each method once: a repeated "
                             "method is refused; default carolif)")
    parser.add_argument("--tmgem", type=Path, default=None, help="folder of TMGEM .tmg results")
    parser.add_argument("--json", type=Path, default=None, help="write per-image results here")
    parser.add_argument("--save-tmg", type=Path, default=None,
                        help="write each method's three rows per image as .tmg files here")
    parser.add_argument("--calibrate", action="store_true",
                        help="one fixed camera: boundary points and row distance from the first "
                             "image's ground truth (e.g. the synthetic samples); default: the "
                             "CRBD settings")
    add_overwrite(parser, "the --json file and the .tmg files in --save-tmg")
    parser.add_argument("--jobs", type=jobs, default=1,
                        help="score the images in this many processes (joblib's n_jobs: -1 = "
                             "every core; default 1); scores are identical to --jobs 1")
    parser.add_argument("--seeds", type=integer(1, MAX_SEEDS), default=1,
                        help=f"also score carolif/carolif-curved with this many RANSAC seeds, "
                             f"1 to {MAX_SEEDS} (each one scores the folder again), and print "
                             f"the mean CRDA's spread (default 1: seed 0 only)")
    parser.add_argument("--variant", choices=STRESS_VARIANT_NAMES, default=None,
                        help="score every image as seen by another camera (zoom, horizon "
                             "shift, heading, mirror, exposure; the ground truth moved with "
                             "it): the camera-variant stress test, see docs/rows.md")
    parser.set_defaults(func=run)
