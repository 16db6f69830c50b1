"""Chapters 3 and 5 benchmark: rendering, segmentation and the quality policy at 320x240.

Prints milliseconds per frame (median of repeats, wall clock) and, for the GREEN index,
the speed ratio of the vectorised NumPy version against a plain per-pixel Python loop
measured in the same run (so machine load affects both sides alike).  Also prints the
segmentation IoU of every index on every preset and the IoU change of the CLAHE policy.

    PYTHONPATH=. python benchmarks/ch5_vision.py [--frames N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from agbot_lite.synth.field import PRESETS, render_field
from agbot_lite.vision.homography import TopViewWarp, boundary_points_from_truth
from agbot_lite.vision.quality import assess_quality, image_statistics, quality_policy
from agbot_lite.vision.vegetation import (
    GREEN_WEIGHTS,
    INDEX_NAMES,
    green_index,
    mask_iou,
    segment_vegetation,
)


def green_loop(image: np.ndarray) -> np.ndarray:
    """Reference: GREEN (eq. 5.6) pixel by pixel in plain Python."""
    h, w, _ = image.shape
    out = np.zeros((h, w), np.float32)
    wg, wr, wc = GREEN_WEIGHTS["ExG"], GREEN_WEIGHTS["ExGR"], GREEN_WEIGHTS["CIVE"]
    for y in range(h):
        for x in range(w):
            R, G, B = (int(v) / 255.0 for v in image[y, x])
            s = R + G + B
            r, g, b = (R / s, G / s, B / s) if s > 0 else (0.0, 0.0, 0.0)
            exg = 2 * g - r - b
            exgr = exg - (1.4 * r - g)
            cive = 0.441 * r - 0.811 * g + 0.385 * b + 18.78745
            out[y, x] = wg * exg + wr * exgr + wc * cive
    return out


def ms(fn, repeats: int, clock=time.perf_counter) -> float:
    """Median milliseconds of ``fn()`` over ``repeats`` calls, by ``clock``."""
    times = []
    for _ in range(repeats):
        t = clock()
        fn()
        times.append((clock() - t) * 1000)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10, help="repeats per timing")
    parser.add_argument("--seeds", type=int, default=5, help="frames per preset for IoU")
    args = parser.parse_args()
    n = args.frames

    print("== rendering, 320x240 (ms per frame, median; wall clock and CPU time of this "
          "process, which differ when the machine is shared)")
    for name in PRESETS:
        seeds = iter(range(10_000))
        wall = ms(lambda name=name, seeds=seeds: render_field(name, seed=next(seeds)), n)
        cpu = ms(lambda name=name, seeds=seeds: render_field(name, seed=next(seeds)), n,
                 time.process_time)
        print(f"  {name:12s} {wall:7.1f} ms wall  {cpu:7.1f} ms CPU")

    frame = render_field("easy", seed=0)
    image = frame.image
    print("== segmentation, 320x240 (ms per frame, median)")
    for index in INDEX_NAMES:
        t = ms(lambda index=index: segment_vegetation(image, "rgb", index=index), n)
        print(f"  {index:12s} {t:7.2f} ms  (index, 0-255, Otsu, open+close)")
    print(f"  statistics   {ms(lambda: assess_quality(image_statistics(image)), n):7.2f} ms"
          "  (eq. 5.7-5.10)")
    print(f"  policy       {ms(lambda: quality_policy(image, 'rgb'), n):7.2f} ms"
          "  (statistics + CLAHE + GREEN)")
    warp = TopViewWarp(boundary_points_from_truth(frame.truth, 100, 200), (120, 80))
    print(f"  top view     {ms(lambda: warp.warp(image), n):7.2f} ms  (warpPerspective 120x80)")

    vec = ms(lambda: green_index(image), n)
    loop = ms(lambda: green_loop(image), 1)
    np.testing.assert_allclose(green_index(image), green_loop(image), rtol=1e-5, atol=1e-5)
    print("== GREEN index, vectorised vs per-pixel loop (same run, same result)")
    print(f"  numpy {vec:.2f} ms, loop {loop:.0f} ms: {loop / vec:.0f}x faster")

    print(f"== segmentation IoU vs label mask (mean of {args.seeds} frames per preset)")
    print("  preset       " + "  ".join(f"{i:>6s}" for i in INDEX_NAMES)
          + "   GREEN+policy  gain")
    for name in PRESETS:
        ious = {i: [] for i in INDEX_NAMES}
        policy = []
        for seed in range(args.seeds):
            f = render_field(name, seed=100 + seed)
            for i in INDEX_NAMES:
                ious[i].append(mask_iou(segment_vegetation(f.image, "rgb", index=i).mask,
                                        f.plant_mask))
            policy.append(mask_iou(quality_policy(f.image, "rgb").mask, f.plant_mask))
        row = "  ".join(f"{np.mean(ious[i]):6.3f}" for i in INDEX_NAMES)
        gain = np.mean(policy) - np.mean(ious["green"])
        print(f"  {name:12s} {row}   {np.mean(policy):12.3f}  {gain:+.3f}")


if __name__ == "__main__":
    main()
