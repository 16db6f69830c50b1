"""``python -m agbot_lite demo``: the whole robot on a simulated pass, headless.

Simulates the three-camera drive (:mod:`agbot_lite.synth.scenario`) with the chosen fault
and, for comparison, without faults; runs :class:`agbot_lite.pipeline.Pipeline`; writes
the ablation table (``ablation.md``, ``ablation.json``) and figures (``frame.png``,
``timeline.png``, ``ablation.png``) to ``--out``.
"""

from __future__ import annotations

import argparse
import os
import time

from agbot_lite.commands.common import add_overwrite, check_out_dir, integer
from agbot_lite.config import fast_mode

FAULT_CHOICES = ("faulty", "occluded", "none")


#: Upper limit of ``--frames``.  The simulated drive is held in memory (about 1.6 MB per
#: frame and scenario: three 320x240 views with their label images), and two scenarios are
#: run, so 600 frames (one minute at 10 fps) take about 2 GB and 5-10 minutes on one core.
MAX_FRAMES = 600

#: The files ``demo`` writes into ``--out`` (refused without ``--overwrite`` if present).
RESULT_FILES = ("ablation.md", "ablation.json", "frame.png", "timeline.png", "ablation.png")


def run(args: argparse.Namespace) -> int:
    """Run the ``demo`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    if args.fault not in FAULT_CHOICES:  # argparse checks too; keep the message if called directly
        raise ValueError(f"unknown --fault {args.fault!r}; choose one of {list(FAULT_CHOICES)}")
    n_frames = args.frames or (60 if fast_mode() else 120)
    if not 1 <= n_frames <= MAX_FRAMES:
        raise ValueError(f"--frames must be from 1 to {MAX_FRAMES}, got {n_frames}")
    out = check_out_dir(args.out, "--out", results=RESULT_FILES, overwrite=args.overwrite)
    import matplotlib

    matplotlib.use("Agg")
    from tqdm import tqdm

    from agbot_lite.ablation import ablation
    from agbot_lite.plotting import set_style
    from agbot_lite.widgets.robot import draw_frame, pick_frame, plot_ablation, plot_timeline

    faults = (args.fault,) if args.fault == "none" else (args.fault, "none")
    start = time.perf_counter()
    classifier = None
    if args.classifier == "cnn":
        from agbot_lite.classifiers import SceneCNNClassifier

        print("training (or loading from the cache) the EfficientNet-Lite0 head on scenario "
              "crops ...")
        classifier = SceneCNNClassifier(progress=not args.quiet).fit()
    bar = tqdm(total=n_frames * len(faults), desc="simulating", unit="frame",
               disable=args.quiet)

    def progress(i, n):
        bar.update(1)

    result, runs = ablation(faults, n_frames=n_frames, seed=args.seed, ts=args.ts,
                            progress=progress, classifier=classifier)
    bar.close()
    written = result.write(out)
    set_style()
    main_run = runs[faults[0]]
    busy = pick_frame(main_run)
    figures = {
        "frame.png": draw_frame(main_run, busy),
        "timeline.png": plot_timeline(main_run, 0),
        "ablation.png": plot_ablation(result, "species"),
    }
    import matplotlib.pyplot as plt

    for name, fig in figures.items():
        fig.savefig(out / name, dpi=110)  # 8 pt legends stay legible in an image viewer
        plt.close(fig)
        written.append(out / name)
    elapsed = time.perf_counter() - start
    print(result.markdown())
    print(f"{n_frames} frames x {len(faults)} scenario(s) in {elapsed:.1f} s "
          f"({'fast' if fast_mode() else 'full'} mode); wrote:")
    for p in written:
        print(f"  {p}")
    return 0


def register(subparsers) -> None:
    """Add the ``demo`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "demo", help="simulate the three-camera robot and write the ablation table and figures")
    parser.add_argument("--frames", type=integer(1, MAX_FRAMES), default=None,
                        help=f"frames per scenario, 1 to {MAX_FRAMES} (default 120, 60 in fast "
                             "mode)")
    parser.add_argument("--fault", choices=FAULT_CHOICES, default="faulty",
                        help="disturbance of the main scenario (default faulty)")
    parser.add_argument("--out", default=os.path.join("out", "demo"),
                        help="output folder (default out/demo)")
    parser.add_argument("--seed", type=integer(minimum=0), default=0,
                        help="scenario seed, an integer >= 0 (default 0)")
    parser.add_argument("--ts", type=integer(1, MAX_FRAMES), default=4,
                        help=f"time-fusion window in frames, 1 to {MAX_FRAMES} (default 4)")
    parser.add_argument("--classifier", choices=("standin", "cnn"), default="standin",
                        help="per-box classifier: the thesis-confusion stand-in (default) or "
                             "an EfficientNet-Lite0 head trained on scenario crops (slow: "
                             "minutes on a CPU; cached in out/cache)")
    add_overwrite(parser, f"the result files in --out ({', '.join(RESULT_FILES)})")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)
