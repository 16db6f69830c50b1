"""Chapter 4 benchmark: ``weeds-train`` on the 39 CWFID images with the transfer model.

Target: the command finishes in at most 10 minutes on 2 cores.  Printed:
wall time and CPU time (user + system of this process and its threads; on a shared
machine the wall time includes waiting for a core, the CPU time does not), and as a plain
reference in the same run the loading + patches and one backbone pass over the patches
(1 view), so the ratio "training / one pass" is machine-independent.  Training is the plant
context (shape, spectral, row), backbone features of the 8 dihedral views (head and
block-14 layers, one pass), a logistic head per layer, the context stage (5 grouped inner
folds of the heads for out-of-fold probabilities) and the pixel vegetation model.

    PYTHONPATH=$PWD python benchmarks/ch4_cwfid_train.py [--data ../shared/data/cwfid] [--threads 2]
        [--keep MODEL]   # also keep the trained model (e.g. for an in-sample weeds-eval)
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path


def cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=None)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--keep", type=Path, default=None, help="copy the model here")
    args = parser.parse_args()
    import torch

    from agbot_lite.cli import main as cli
    from agbot_lite.config import shared_dir

    data = args.data
    if data is None:
        shared = shared_dir()
        data = None if shared is None else shared / "data" / "cwfid"
    if data is None or not data.is_dir():
        sys.exit("needs the CWFID images: ../shared/data/cwfid or --data DIR")
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cwfid.pt"
        w0, c0 = time.perf_counter(), cpu_seconds()
        code = cli(["weeds-train", "--data", str(data), "--out", str(out),
                    "--threads", str(args.threads)])
        wall, cpu = time.perf_counter() - w0, cpu_seconds() - c0
        if code != 0:
            sys.exit(f"weeds-train failed with exit code {code}")
        size_kb = out.stat().st_size / 1024
        if args.keep is not None:
            import shutil

            shutil.copyfile(out, args.keep)

    from agbot_lite.weeds.plant_data import load_plant_data
    from agbot_lite.weeds.plants import PlantClassifier

    w0, c0 = time.perf_counter(), cpu_seconds()
    patches = load_plant_data(data, 224)
    w_load, c_load = time.perf_counter() - w0, cpu_seconds() - c0
    clf = PlantClassifier(progress=False)
    w0, c0 = time.perf_counter(), cpu_seconds()
    clf.embed(patches.images)
    w_pass, c_pass = time.perf_counter() - w0, cpu_seconds() - c0
    n = len(patches.labels)
    print(f"weeds-train --kind transfer on {data} ({n} plants), torch threads {args.threads}")
    print(f"  wall {wall:7.1f} s ({wall / 60:.2f} min; limit 10 min)   CPU {cpu:7.1f} s   "
          f"model file {size_kb:.0f} kB")
    print(f"  reference, same run: loading + patches wall {w_load:.1f} s (CPU {c_load:.1f} s); "
          f"one backbone pass over {n} patches wall {w_pass:.1f} s (CPU {c_pass:.1f} s)")
    print(f"  training / (loading + one pass): wall {wall / (w_load + w_pass):.1f}x, "
          f"CPU {cpu / (c_load + c_pass):.1f}x  (8 views -> about 8x the pass, plus the heads)")
    print(f"  verdict: {'PASS' if wall <= 600 else 'FAIL'} (<= 600 s wall)")


if __name__ == "__main__":
    main()
