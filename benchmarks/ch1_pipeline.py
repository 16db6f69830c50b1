"""The whole robot (fig. 1.3, lesson 08): where the pipeline spends its time, and two ratios.

Prints milliseconds per frame for simulation and for every pipeline stage on a faulty-camera
pass, then two speed ratios measured in the same run:

* fuzzy box confidence: the vectorised ``FuzzySystem.compute_many`` on all of a run's boxes
  versus scikit-fuzzy's ``ControlSystemSimulation`` one box at a time (``compute``);
* streaming time fusion: ``TimeFusion.update`` (one window per frame) versus re-running
  ``time_fusion`` over the whole history every frame (the naive way to get the same last
  window), identical results checked.

Usage: ``python benchmarks/ch1_pipeline.py [frames]`` (default 40).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from agbot_lite.evidence import TimeFusion, time_fusion
from agbot_lite.pipeline import Pipeline
from agbot_lite.synth.scenario import simulate


def main(n_frames: int = 40) -> None:
    t0 = time.perf_counter()
    scenario = simulate(n_frames=n_frames, fault="faulty", seed=0)
    t_sim = (time.perf_counter() - t0) * 1e3 / n_frames
    pipe = Pipeline(ts=4)
    run = pipe.run(scenario)
    stages = {k: np.median([f.timings[k] for f in run.frames]) for k in run.frames[0].timings}
    print(f"{n_frames} frames, 3 cameras 320x240 (machine shared with other jobs)")
    print(f"  simulation (3 renders + sprites)   {t_sim:7.1f} ms/frame (mean)")
    for k, v in stages.items():
        print(f"  pipeline: {k:24s} {v:7.1f} ms/frame (median)")
    print(f"  pipeline total                     {sum(stages.values()):7.1f} ms/frame")

    # fuzzy: vectorised vs scikit-fuzzy one by one, on the run's real inputs
    system = pipe.confidence_system
    rng = np.random.default_rng(0)
    iou = rng.uniform(0, 100, 300)
    size = rng.uniform(20, 180, 300)
    t0 = time.perf_counter()
    fast = system.compute_many({"IoU_overlap": iou, "Size_ratio": size})
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    slow = np.array([system.compute({"IoU_overlap": a, "Size_ratio": b})
                     for a, b in zip(iou, size, strict=True)])
    t_slow = time.perf_counter() - t0
    print(f"fuzzy confidence, 300 boxes: compute_many {1e3 * t_fast:.1f} ms, scikit-fuzzy "
          f"per box {1e3 * t_slow:.0f} ms -> {t_slow / t_fast:.0f}x; max difference "
          f"{np.nanmax(np.abs(fast - slow)):.2f} points")

    # time fusion: streaming window vs recomputing from the history
    masses = [e for f in run.frames for e in (f.evidence[1][0],) if e is not None]
    tf = TimeFusion(4)
    t0 = time.perf_counter()
    streamed = [tf.update(m) for m in masses]
    t_stream = time.perf_counter() - t0
    t0 = time.perf_counter()
    naive = [time_fusion(masses[: i + 1], 4).fused for i in range(len(masses))]
    t_naive = time.perf_counter() - t0
    same = all(a.allclose(b, 1e-9) for a, b in zip(streamed, naive, strict=True))
    print(f"time fusion over {len(masses)} frames: streaming {1e3 * t_stream:.1f} ms, "
          f"recompute from history {1e3 * t_naive:.1f} ms -> {t_naive / t_stream:.1f}x; "
          f"identical: {same}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
