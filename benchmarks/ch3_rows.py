"""CAROLIF speed (thesis table 3.3, fig. 3.10) against the plain appendix-style reference.

Both run in the same process on the same frames, so a busy machine slows both alike; the
ratio is what to read.  Times are CPU time of this process (``time.process_time``) with
every thread pool limited to one thread (OpenCV's, and numpy's BLAS/OpenMP through
``OMP_NUM_THREADS=1`` and threadpoolctl), i.e. milliseconds of one core, which waiting for
a shared CPU does not inflate; the wall time of the same runs is printed next to it (on a
busy machine it is the larger one), with the load average before and after.  The fast
and the reference detector each take the least CPU of ``--passes`` (3) runs per frame,
the runs a whole pass over the frames apart (``time_pair``).

The reference follows the thesis appendix: HDBSCAN with its default settings on every
foreground pixel, sklearn's default RANSAC (``LinearRegression``, MAD threshold);
everything else (warp, segmentation, checks) is shared code.

Three working-image sizes:

* ``crbd``: the crbd-eval settings on 320x240 CRBD frames (160x120 top view of the lower
  image), also scored with CRDA so speed is not bought with accuracy; once as crbd-eval
  runs it (with our joint refinement ``refine=True``, the same ~2 ms on both sides) and
  once with the thesis's steps only (``refine=False``);
* ``320x240``: the whole 320x240 frame as the working image (no ROI, no warp);
* ``120x80``: the thesis's 120x80 ROI (table 3.1, fig. 3.10).

Then the curved option with crbd-eval's settings (``make_detector("carolif-curved")``),
against the same reference steps with its settings (``Carolif.reference``, three seeds).

Frames: the CRBD images when ``crbd_dir()`` is available, else synthetic fields.

    PYTHONPATH=. python benchmarks/ch3_rows.py [--frames N] [--ref-frames M]
    PYTHONPATH=. python benchmarks/ch3_rows.py --callgrind 10 30   # instructions, no clock
    PYTHONPATH=. python benchmarks/ch3_rows.py --callgrind 2 8 --curved   # the curved option
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy loads its BLAS: one core

import numpy as np  # noqa: E402

from agbot_lite.config import crbd_dir  # noqa: E402
from agbot_lite.rows.benchmark import CRBD_SETTINGS, METHOD_SETTINGS  # noqa: E402
from agbot_lite.rows.carolif import Carolif  # noqa: E402
from agbot_lite.rows.evaluate import crda  # noqa: E402


def load_frames(n: int):
    folder = crbd_dir()
    if folder is not None:
        from agbot_lite.datasets.crbd import iter_crbd

        items = [i for i in iter_crbd(folder) if i.gt_path is not None][:n]
        return "CRBD " + str(folder.name), [(im, i.load_truth(im.shape))
                                            for i, im in ((i, i.load_image()) for i in items)]
    from agbot_lite.rows.synthetic import row_field

    frames = [row_field(spacing=70, tilt=0.05 * (k % 5 - 2), weeds=20, gaps=k % 2 == 1, seed=k)
              for k in range(n)]
    return "synthetic row_field", frames


def _timed(detector, image) -> tuple[float, float, object]:
    """CPU and wall milliseconds of one ``detector.detect(image)``, and its result."""
    t0, w0 = time.process_time(), time.perf_counter()
    result = detector.detect(image)
    return (time.process_time() - t0) * 1e3, (time.perf_counter() - w0) * 1e3, result


def time_pair(fast, ref, frames, n_ref: int, passes: int = 3):
    """Per-frame CPU and wall milliseconds and CRDA of ``fast`` (every frame) and ``ref``
    (the first ``n_ref`` frames), each the run with the least CPU of ``passes``.

    A pass runs ``fast`` over all frames in turn, as on a video, then ``ref`` over its
    frames; the repeats of a frame are thus a pass apart.  Repeats taken back to back would
    find the frame's arrays still in the CPU caches and come out several per cent faster
    than a frame seen once, and the least of them would understate the time a frame takes;
    taking the least of each side's passes alike keeps the ratio fair.

    Returns
    -------
    tuple
        ``(fast_cpu, fast_wall, fast_crda, ref_cpu, ref_wall, ref_crda)``, numpy arrays of
        shape (len(frames),) for ``fast`` and (n_ref,) for ``ref``.
    """
    sides = (("fast", fast, len(frames)), ("ref", ref, n_ref))
    for _, detector, _ in sides:
        detector.detect(frames[0][0])  # warm-up (imports, caches)
    best = {(side, i): (np.inf, np.inf, None) for side, _, n in sides for i in range(n)}
    for _ in range(passes):
        for side, detector, n in sides:
            for i, (image, _) in enumerate(frames[:n]):
                cpu, wall, result = _timed(detector, image)
                if cpu < best[side, i][0]:
                    best[side, i] = (cpu, wall, result)
    out = []
    for side, _, n in sides:
        runs = [best[side, i] for i in range(n)]
        out += [np.array([r[0] for r in runs]), np.array([r[1] for r in runs]),
                np.array([crda(r[2].columns(), frames[i][1]) for i, r in enumerate(runs)])]
    return tuple(out)


def load() -> str:
    """The 1-minute load average (how busy the shared machine was)."""
    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "?"


def reference(settings: dict) -> Carolif:
    """The appendix-style reference with ``settings``, clustering every foreground pixel:
    a fast setting's point budget (``max_points``, the straight crbd setting's 350) is not
    passed on, so the reference stays the one of the earlier rounds' ratios."""
    return Carolif.reference(**{k: v for k, v in settings.items() if k != "max_points"})


def detect_only(mode: str, n: int, load: int) -> None:
    """Run one detector over the first ``n`` of ``load`` loaded frames; for ``--callgrind``.

    ``mode``: "fast" or "reference", with "-curved" for the curved option's settings
    (else the straight crbd settings).  Both runs of a count load the same ``load`` frames,
    so that decoding the JPEG files (about 10 M instructions per image) cancels out of the
    difference instead of counting as detection."""
    kind, _, curved = mode.partition("-")
    crbd = {**CRBD_SETTINGS, **METHOD_SETTINGS["carolif-curved" if curved else "carolif"]}
    detector = Carolif(**crbd) if kind == "fast" else reference(crbd)
    _, frames = load_frames(max(n, load))
    detector.detect(frames[0][0])
    for image, _ in frames[:n]:
        detector.detect(image)


def callgrind(first: int, last: int, curved: bool = False) -> None:
    """Instructions per frame, counted by valgrind's callgrind (repeatable whatever the load).

    Each detector runs over the first ``first`` and the first ``last`` frames in two
    processes; the difference divided by ``last - first`` is its count per frame on frames
    ``first + 1 .. last``, with start-up, imports and warm-up cancelled out.  Slow: valgrind
    runs Python about 50 times slower (about 5 minutes on two cores).
    ``curved``: the curved option's settings (about four times the instructions;
    the reference with them is slow under valgrind, use few frames).
    The window decides what is counted: a frame that retries (``retry_below``,
    ``geometry_retry_below``) runs the detector two or three times, e.g. crbd-dev's frame
    13 (crop_row_061) about 400-500 M instructions with the straight settings against about
    72 M for a frame that does not (docs/rows.md, section "speed7"), so compare counts of
    one window only.
    """
    import re
    import shutil
    import subprocess
    import sys
    import tempfile
    from concurrent.futures import ThreadPoolExecutor

    if shutil.which("valgrind") is None:
        raise SystemExit("--callgrind needs valgrind on the PATH")

    def count(mode: str, n: int) -> int:
        with tempfile.TemporaryDirectory() as tmp:
            out = subprocess.run(
                ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out",
                 sys.executable, __file__, "--detect-only", mode + suffix, str(n), str(last)],
                capture_output=True, text=True, check=True)
        return int(re.search(r"Collected : (\d+)", out.stderr).group(1))

    suffix = "-curved" if curved else ""
    runs = [(m, n) for m in ("fast", "reference") for n in (first, last)]
    with ThreadPoolExecutor(2) as pool:
        counts = dict(zip(runs, pool.map(lambda r: count(*r), runs), strict=True))
    per_frame = {m: (counts[m, last] - counts[m, first]) / (last - first)
                 for m in ("fast", "reference")}
    which = "curved option" if curved else "crbd settings"
    print(f"instructions per frame, {which}, frames {first + 1}-{last} (callgrind):")
    for m, v in per_frame.items():
        print(f"  {m:<10} {v / 1e6:8.1f} M")
    print(f"  ratio      {per_frame['reference'] / per_frame['fast']:8.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=57, help="frames for the fast detector")
    parser.add_argument("--ref-frames", type=int, default=57, help="frames for the reference")
    parser.add_argument("--passes", type=int, default=3,
                        help="timed passes over the frames; each frame's least CPU counts")
    parser.add_argument("--callgrind", nargs=2, type=int, metavar=("FIRST", "LAST"),
                        help="instead of timing, count instructions per frame with valgrind "
                             "over frames FIRST+1..LAST (e.g. 10 30)")
    parser.add_argument("--curved", action="store_true",
                        help="with --callgrind: the curved option's settings (crbd-eval's "
                             "carolif-curved) instead of the straight ones")
    parser.add_argument("--detect-only", nargs=3, metavar=("MODE", "N", "LOAD"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    import cv2
    from threadpoolctl import threadpool_limits

    cv2.setNumThreads(1)  # OpenCV's own pool is not one threadpoolctl knows
    with threadpool_limits(1):
        if args.detect_only:
            detect_only(args.detect_only[0], int(args.detect_only[1]), int(args.detect_only[2]))
        elif args.callgrind:
            callgrind(*args.callgrind, curved=args.curved)
        else:
            run(args)


def run(args) -> None:
    source, frames = load_frames(args.frames)
    ref_frames = frames[: args.ref_frames]
    print(f"frames: {source}, {len(frames)} (reference: {len(ref_frames)}); one process, "
          f"one thread; load average at start {load()} on {os.cpu_count()} cores")
    crbd = {**CRBD_SETTINGS, **METHOD_SETTINGS["carolif"]}
    # the rescue, the free per-row lines and the retry are ours
    thesis_steps = {**crbd, "refine": False, "geometry_rescue": False, "row_relax": None,
                    "retry_below": 0.0}
    configs = {
        "crbd (160x120 top view)": crbd,
        "crbd, thesis steps only": thesis_steps,
        "320x240 whole frame": {"row_distance": 60.0, "min_cluster_size": 200,
                                "slope_window": (55.0, 125.0)},
        "120x80 ROI (thesis)": {"roi": (100, 140, 220, 220), "row_distance": 30.0,
                                "min_cluster_size": 50, "slope_window": (55.0, 125.0)},
    }
    curved = {**CRBD_SETTINGS, **METHOD_SETTINGS["carolif-curved"]}
    configs["crbd curved option"] = curved
    print("median ms per frame, CPU of one core (wall in brackets); ratio of the CPU medians "
          "on the same frames (the reference's, the first --ref-frames: the fast column's "
          "median is over all frames, so the two columns' quotient can differ from it)")
    print(f"{'working image':<26}{'fast ms':>15}{'ref ms':>17}{'ratio':>8}"
          f"{'fast CRDA*':>12}{'ref CRDA*':>11}")
    for name, settings in configs.items():
        fast = Carolif(**settings)
        ref = reference(settings)
        fast_t, fast_w, fast_s, ref_t, ref_w, ref_s = time_pair(
            fast, ref, frames, len(ref_frames), args.passes)
        fast_sub = fast_s[: len(ref_frames)]
        ratio = np.median(ref_t) / np.median(fast_t[: len(ref_frames)])
        fast_ms = f"{np.median(fast_t):.1f} ({np.median(fast_w):.1f})"
        ref_ms = f"{np.median(ref_t):.1f} ({np.median(ref_w):.1f})"
        print(f"{name:<26}{fast_ms:>15}{ref_ms:>17}{ratio:>7.1f}x"
              f"{fast_sub.mean():>12.3f}{ref_s.mean():>11.3f}")
        if settings is curved:
            print(f"curved option (crbd settings): {np.median(fast_t):.1f} ms CPU "
                  f"({np.median(fast_w):.1f} ms wall) per frame median, "
                  f"mean CRDA {fast_s.mean():.3f} on {len(frames)} frames")
    print("* CRDA on the reference's frames (the first --ref-frames); only the crbd settings "
          "are meant for CRBD, the others show speed.")
    print(f"load average at the end {load()}")
    print("thesis table 3.3: CAROLIF 108.52 ms (120x80 ROI, dual-core 1.4 GHz i5); "
          "TMGEM 1750 ms (320x240)")


if __name__ == "__main__":
    main()
