"""Benchmark (issue 5): space-time fusion of 10,000 frames from 3 cameras, 3 classes + Θ.

Each camera's classifier output becomes a BPA (eq. 6.29-6.30: mass on the three weeds and
on Θ), is fused in time over a sliding window of ``ts = 5`` frames with the eight-step
algorithm, and the three time-fused cameras are then fused in space (fig. 6.9).

Compared, in the same run:

* the vectorised toolkit (:func:`agbot_lite.evidence.fusion.space_time_arrays`: bitmask
  arrays, one einsum for all Jousselme distances, table-driven Dempster on whole batches);
* the plain frozenset/dict reference (:mod:`agbot_lite.evidence.reference`), on a subset
  of frames (it is slow) — the rate is per frame, so the ratio is fair.

Both results are asserted identical (to 1e-9) on the frames the reference computes.
The machine may be shared: ratios are measured in the same run, so contention hits both.

Run:  PYTHONPATH=$PWD python benchmarks/issue5_fusion.py [--frames 10000] [--ref-frames 300]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from agbot_lite.evidence import reference as ref
from agbot_lite.evidence.frame import Frame
from agbot_lite.evidence.fusion import space_time_arrays
from agbot_lite.synth.streams import three_camera_stream, to_masses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--ref-frames", type=int, default=300)
    parser.add_argument("--ts", type=int, default=5)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    streams = three_camera_stream("faulty", args.frames, seed=0)
    frame: Frame = streams.frame
    x = to_masses(streams)  # (3, frames, 8)
    assert x.shape == (3, args.frames, 8)

    # vectorised toolkit: best of a few runs
    best = np.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        _, fused = space_time_arrays(x, frame, args.ts, "proposed")
        best = min(best, time.perf_counter() - t0)
    fast_rate = args.frames / best

    # plain reference on the first ref_frames frames
    n_ref = min(args.ref_frames, args.frames)
    theta = frozenset(frame.names)
    ref_streams = [
        [{frame.subset(int(a)): float(v[a]) for a in np.flatnonzero(v)} for v in cam[:n_ref]]
        for cam in x
    ]
    t0 = time.perf_counter()
    ref_out = ref.space_time(ref_streams, theta, args.ts)
    ref_time = time.perf_counter() - t0
    ref_rate = n_ref / ref_time

    ref_arr = np.zeros((n_ref, frame.n_subsets))
    for t, m in enumerate(ref_out):
        for s, v in m.items():
            ref_arr[t, frame.mask(tuple(s))] = v
    err = np.abs(ref_arr - fused[:n_ref]).max()
    assert err < 1e-9, f"vectorised and reference results differ by {err:.3g}"

    print(f"space-time fusion, 3 cameras x {args.frames} frames, 3 classes + Θ, ts = {args.ts}")
    print(f"vectorised : {best * 1e3:.1f} ms total, {fast_rate:,.0f} frames/s")
    print(f"reference  : {ref_time * 1e3:.1f} ms for {n_ref} frames, {ref_rate:,.0f} frames/s")
    print(f"speed-up   : {fast_rate / ref_rate:.0f}x   (max |difference| {err:.1e})")
    print("goal       : >= 10,000 frames/s and >= 20x the reference "
          f"-> {'met' if fast_rate >= 1e4 and fast_rate / ref_rate >= 20 else 'NOT met'}")


if __name__ == "__main__":
    main()
