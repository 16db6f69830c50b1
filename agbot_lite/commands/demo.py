"""``python -m agbot_lite demo``: the whole robot on a simulated pass, headless.

Simulates the three-camera drive (:mod:`agbot_lite.synth.scenario`) with the chosen fault
and, for comparison, without faults; runs :class:`agbot_lite.pipeline.Pipeline`; writes
the ablation table (``ablation.md``, ``ablation.json``) and figures (``frame.png``,
``timeline.png``, ``ablation.png``) to ``--out``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from agbot_lite.config import fast_mode

FAULT_CHOICES = ("faulty", "occluded", "none")


def check_out_dir(path: str | Path) -> Path:
    """Create ``path`` if needed and check it can be written; clear error otherwise."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-"):
            pass
    except OSError as error:
        raise PermissionError(f"cannot write to the output folder {out}: {error.strerror or error}"
                              ) from None
    return out


def positive_frames(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--frames must be an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--frames must be at least 1, got {n}")
    return n


def run(args: argparse.Namespace) -> int:
    if args.fault not in FAULT_CHOICES:  # argparse checks too; keep the message if called directly
        raise ValueError(f"unknown --fault {args.fault!r}; choose one of {list(FAULT_CHOICES)}")
    if args.frames is not None and args.frames < 1:
        raise ValueError(f"--frames must be at least 1, got {args.frames}")
    out = check_out_dir(args.out)
    n_frames = args.frames or (60 if fast_mode() else 120)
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
        fig.savefig(out / name)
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
    parser = subparsers.add_parser(
        "demo", help="simulate the three-camera robot and write the ablation table and figures")
    parser.add_argument("--frames", type=positive_frames, default=None,
                        help="frames per scenario (default 120, 60 in fast mode)")
    parser.add_argument("--fault", choices=FAULT_CHOICES, default="faulty",
                        help="disturbance of the main scenario (default faulty)")
    parser.add_argument("--out", default=os.path.join("out", "demo"),
                        help="output folder (default out/demo)")
    parser.add_argument("--seed", type=int, default=0, help="scenario seed (default 0)")
    parser.add_argument("--ts", type=positive_frames, default=4,
                        help="time-fusion window in frames (default 4)")
    parser.add_argument("--classifier", choices=("standin", "cnn"), default="standin",
                        help="per-box classifier: the thesis-confusion stand-in (default) or "
                             "an EfficientNet-Lite0 head trained on scenario crops (slow: "
                             "minutes on a CPU; cached in out/cache)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)
