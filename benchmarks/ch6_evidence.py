"""Benchmark (chapter 6, issues 5 and 18): evidence one call at a time and in batches.

Part 1, single mass functions (the way notebooks and most users call the API): random
cases of 2-5 sources with 1-5 focal sets each, on frames of 3, 4, 6 and 10 hypotheses.
For every case, in the same run:

* ``combine(m1, m2, "dempster")`` (a pair), ``fuse(sources, "dempster")`` (2-5 sources) and
  ``space_fusion(sources)`` (the eight steps of §6.5) from the public API;
* the plain frozenset/dict reference (:mod:`agbot_lite.evidence.reference`): ``dempster``,
  the same sequential loop, ``eight_step``;
* the peer library py_dempster_shafer (``pyds``) for the pair and the sequential fusion,
  only when it is importable (``pip install py_dempster_shafer``; not a requirement of
  this project, the column is skipped otherwise).

Every result is checked against the reference (max |difference| printed, total conflicts
counted by both sides).  Each case is timed on its own, the three implementations in turn,
``--repeat`` times; the table gives the sum over cases of each case's best time divided by
the number of cases (on a shared machine whole passes are preempted too often to compare).

Part 2, batches: space-time fusion of ``--frames`` frames from 3 cameras, 3 classes + Θ,
``ts = 5`` (BPAs of eq. 6.29-6.30, time fusion per camera then space fusion, fig. 6.9),
vectorised (:func:`agbot_lite.evidence.fusion.space_time_arrays`) against the reference on
the first ``--ref-frames`` frames (rate per frame, results asserted equal to 1e-9).

The machine may be shared: ratios are measured in the same run, so contention hits both.

Run:  PYTHONPATH=$PWD python benchmarks/ch6_evidence.py [--cases 300] [--frames 10000]
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np

from agbot_lite.ablation import stream_masses as to_masses
from agbot_lite.evidence import Frame, MassFunction, TotalConflictError, combine, fuse
from agbot_lite.evidence import reference as ref
from agbot_lite.evidence.fusion import space_fusion, space_time_arrays
from agbot_lite.synth.streams import three_camera_stream

try:  # optional peer library, measured only when installed
    import pyds
except ImportError:  # pragma: no cover - depends on the environment
    pyds = None

#: Cases the (slow) reference eight steps run per frame size; the rate is per case.
REF_EIGHT_STEP_CASES = {3: 300, 4: 300, 6: 20, 10: 1}


def random_cases(frame: Frame, n_cases: int, rng: np.random.Generator) -> list[list[dict]]:
    """``n_cases`` lists of 2-5 sources, each ``{bitmask: mass}`` with 1-5 focal sets."""
    cases = []
    for _ in range(n_cases):
        sources = []
        for _ in range(rng.integers(2, 6)):
            k = int(rng.integers(1, 6))
            sets = rng.choice(np.arange(1, frame.n_subsets), size=min(k, frame.theta),
                              replace=False)
            w = rng.dirichlet(np.ones(len(sets)))
            sources.append({int(a): float(x) for a, x in zip(sets, w, strict=True)})
        cases.append(sources)
    return cases


def best_of(fns: list, repeat: int) -> list[float]:
    """Best time of each function over ``repeat`` rounds; the functions alternate within a
    round, so a burst of load on a shared machine hits all of them alike."""
    best = [np.inf] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def per_case_best(fns: list, items: list[list], repeat: int) -> list[float]:
    """``Σ_cases min_rounds t(fn, case)`` for each function ``fns[i]`` on ``items[i]``.

    Each case is timed on its own, all functions one after the other, ``repeat`` times, and
    the best of each case is kept: a pass of a few µs is rarely preempted, so on a shared
    machine this filters the load out far better than the best of whole passes.  As timeit
    does, the cyclic garbage collector is off while timing.
    """
    best = [[np.inf] * len(items[0]) for _ in fns]
    clock = time.perf_counter
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeat):
            for c in range(len(items[0])):
                for i, fn in enumerate(fns):
                    case = items[i][c]
                    t0 = clock()
                    fn(case)
                    t = clock() - t0
                    if t < best[i][c]:
                        best[i][c] = t
    finally:
        gc.enable()
    return [sum(b) for b in best]


def _ref_fuse(sources: list[dict]) -> dict:
    run = sources[0]
    for m in sources[1:]:
        run = ref.dempster(run, m)
    return run


def single_mass_rows(size: int, n_cases: int, repeat: int, seed: int) -> list[dict]:
    frame = Frame([f"h{i}" for i in range(size)])
    cases = random_cases(frame, n_cases, np.random.default_rng(seed))
    ours = [[MassFunction(frame, s) for s in case] for case in cases]
    plain = [[{frame.subset(a): x for a, x in s.items()} for s in case] for case in cases]
    peer = [[pyds.MassFunction(s) for s in case] for case in plain] if pyds else None

    def vec(d: dict) -> np.ndarray:
        v = np.zeros(frame.n_subsets)
        for k, x in d.items():
            v[frame.mask(tuple(k))] = x
        return v

    rows = []

    def guard(fn, error):
        """``fn`` with ``None`` where it raises ``error`` (total conflict)."""

        def call(case):
            try:
                return fn(case)
            except error:
                return None

        return call

    ops = [
        (
            "combine(m1, m2) pair",
            guard(lambda s: combine(s[0], s[1], "dempster"), TotalConflictError),
            guard(lambda s: ref.dempster(s[0], s[1]), ZeroDivisionError),
            (lambda s: s[0] & s[1]) if peer else None,
        ),
        (
            "fuse(2-5 sources)",
            guard(lambda s: fuse(s, "dempster"), TotalConflictError),
            guard(_ref_fuse, ZeroDivisionError),
            (lambda s: s[0].combine_conjunctive(s[1:])) if peer else None,
        ),
    ]
    for op, api, plain_ref, peer_fn in ops:
        a, r = [api(s) for s in ours], [plain_ref(s) for s in plain]
        pairs = [(x, y) for x, y in zip(a, r, strict=True) if x is not None and y is not None]
        err = max((np.abs(x.values - vec(y)).max() for x, y in pairs), default=0.0)
        if peer_fn:  # pyds returns an empty mass function on total conflict
            for x, p in zip(a, map(peer_fn, peer), strict=True):
                if x is not None:
                    err = max(err, np.abs(x.values - vec(dict(p))).max())
        fns, items = [api, plain_ref], [ours, plain]
        if peer_fn:
            fns, items = fns + [peer_fn], items + [peer]
        times = per_case_best(fns, items, repeat)
        rows.append(dict(op=op, api=times[0], ref=times[1],
                         peer=times[2] if peer_fn else None, n=n_cases,
                         err=err, conflicts=(a.count(None), r.count(None))))

    # -- eight steps ---------------------------------------------------------------------
    theta = frozenset(frame.names)
    n_ref = min(n_cases, REF_EIGHT_STEP_CASES.get(size, 1))

    def api_space(s):
        return space_fusion(s).fused

    def ref_space(s):
        return ref.eight_step(s, theta)

    a, r = [api_space(s) for s in ours], [ref_space(s) for s in plain[:n_ref]]
    err = max(np.abs(x.values - vec(y)).max() for x, y in zip(a, r, strict=False))
    if n_ref < n_cases:  # the reference is too slow to repeat: its first cases once, scaled
        t_api = per_case_best([api_space], [ours], repeat)[0]
        t_ref = per_case_best([ref_space], [plain[:n_ref]], 1)[0] * n_cases / n_ref
    else:
        t_api, t_ref = per_case_best([api_space, ref_space], [ours, plain], repeat)
    rows.append(dict(op="space_fusion (eight steps)", api=t_api, ref=t_ref,
                     peer=None, n=n_cases, err=err, conflicts=None))
    return rows


def batched(frames: int, ref_frames: int, ts: int, repeat: int) -> dict:
    streams = three_camera_stream("faulty", frames, seed=0)
    frame = Frame(streams.classes)
    x = to_masses(streams)  # (3, frames, 8)
    fused = None

    def api():
        nonlocal fused
        fused = space_time_arrays(x, frame, ts, "proposed")[1]

    best = best_of([api], repeat)[0]
    n_ref = min(ref_frames, frames)
    theta = frozenset(frame.names)
    ref_streams = [
        [{frame.subset(int(a)): float(v[a]) for a in np.flatnonzero(v)} for v in cam[:n_ref]]
        for cam in x
    ]
    t0 = time.perf_counter()
    ref_out = ref.space_time(ref_streams, theta, ts)
    ref_time = time.perf_counter() - t0
    ref_arr = np.zeros((n_ref, frame.n_subsets))
    for t, m in enumerate(ref_out):
        for s, v in m.items():
            ref_arr[t, frame.mask(tuple(s))] = v
    err = np.abs(ref_arr - fused[:n_ref]).max()
    assert err < 1e-9, f"vectorised and reference results differ by {err:.3g}"
    return dict(api_rate=frames / best, ref_rate=n_ref / ref_time, err=err, frames=frames,
                n_ref=n_ref, ts=ts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=300)
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 4, 6, 10])
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--ref-frames", type=int, default=300)
    parser.add_argument("--ts", type=int, default=5)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    print(f"single mass functions: {args.cases} random cases per frame, 2-5 sources, "
          "1-5 focal sets each; µs per case, best of "
          f"{args.repeat}; pyds {'0.7 present' if pyds else 'not installed (column skipped)'}")
    head = "| M | operation | public API | reference | API / reference |"
    head += " pyds | API / pyds |" if pyds else ""
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    goals = {}
    for size in args.sizes:
        for row in single_mass_rows(size, args.cases, args.repeat, args.seed + size):
            api, rf = 1e6 * row["api"] / row["n"], 1e6 * row["ref"] / row["n"]
            line = f"| {size} | {row['op']} | {api:,.1f} | {rf:,.1f} | {api / rf:.2f}x |"
            if pyds:
                if row["peer"] is None:
                    line += " – | – |"
                else:
                    pe = 1e6 * row["peer"] / row["n"]
                    line += f" {pe:,.1f} | {api / pe:.2f}x |"
            print(line)
            note = f"max |diff| {row['err']:.1e}"
            if row["conflicts"]:
                note += f", total conflicts API/reference {row['conflicts'][0]}/" \
                        f"{row['conflicts'][1]}"
                assert row["conflicts"][0] == row["conflicts"][1], "total conflicts differ"
            assert row["err"] < 1e-12, f"results differ from the reference by {row['err']:.3g}"
            print(f"|   | ({note}) | | | |" + (" | |" if pyds else ""))
            if size == 4:
                goals[row["op"]] = api / rf

    b = batched(args.frames, args.ref_frames, args.ts, max(1, args.repeat // 2))
    speed = b["api_rate"] / b["ref_rate"]
    print(f"\nbatched space-time fusion, 3 cameras x {b['frames']} frames, 3 classes + Θ, "
          f"ts = {b['ts']}: {b['api_rate']:,.0f} frames/s vectorised, {b['ref_rate']:,.0f} "
          f"frames/s reference ({b['n_ref']} frames) -> {speed:.0f}x (max |diff| {b['err']:.1e})")

    print("\ngoals (frame of 4):")
    checks = [
        ("combine pair <= 1.5x reference", goals.get("combine(m1, m2) pair"), 1.5),
        ("fuse 2-5 sources <= 1x reference", goals.get("fuse(2-5 sources)"), 1.0),
        ("space_fusion <= 0.5x reference", goals.get("space_fusion (eight steps)"), 0.5),
    ]
    for text, ratio, limit in checks:
        if ratio is not None:
            print(f"  {text}: {ratio:.2f}x -> {'met' if ratio <= limit else 'NOT met'}")
    print(f"  batched space + time >= 20x reference: {speed:.0f}x -> "
          f"{'met' if speed >= 20 else 'NOT met'}")


if __name__ == "__main__":
    main()
