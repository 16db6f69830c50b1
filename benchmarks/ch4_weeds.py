"""Chapter 4 benchmark: inference time at batch 1 and NMS speed, measured in the same run.

* ms per image at batch 1 for the end-to-end CNN (150x150), EfficientNet-Lite0 (224x224)
  and the VGG16 architecture (150x150, random weights: time does not depend on them),
  with ``torch.set_num_threads(2)`` and ``(1)`` (on a busy machine one thread is often
  faster: no waiting for a second core), and Lite0 with batch norm folded; table 4.6
  printed 0.064 s (model-1) and 0.266 s
  (VGG16) on a core-i5;
* vectorised NMS (:func:`agbot_lite.weeds.detect.nms`) against the plain-loop reference
  (:func:`~agbot_lite.weeds.detect.nms_bruteforce`) on the same random boxes.

The machine may be shared: medians over repeats, ratios from the same run.

    PYTHONPATH=$PWD python benchmarks/ch4_weeds.py
"""

from __future__ import annotations

import time

import numpy as np

from agbot_lite.weeds import detect, metrics, models


def main() -> None:
    lite0 = models.efficientnet_lite0(True)
    nets = {
        "end-to-end CNN (150)": (models.EndToEndCNN(3), 150, 0.064),
        "EfficientNet-Lite0 (224)": (lite0, 224, None),
        "Lite0, batch norm folded (224)": (models.fold_batchnorm(lite0), 224, None),
        "VGG16 architecture (150)": (models.VGG16(3, 150), 150, 0.266),
    }
    for threads in (2, 1):
        print(f"inference at batch 1, torch threads = {threads} (median of 30; p10-p90)")
        for name, (net, size, thesis) in nets.items():
            t = metrics.inference_time(net, size, repeats=30, warmup=5, threads=threads)
            ref = f"   thesis {thesis * 1000:.0f} ms (core-i5)" if thesis else ""
            print(f"  {name:32s} {t.ms:7.1f} ms  ({t.p10_s * 1e3:.1f}-{t.p90_s * 1e3:.1f}){ref}")

    rng = np.random.default_rng(0)
    n = 2000
    xy = rng.uniform(0, 1000, (n, 2))
    boxes = np.concatenate([xy, xy + rng.uniform(20, 120, (n, 2))], 1)
    scores = rng.random(n)
    t0 = time.perf_counter()
    fast = detect.nms(boxes, scores, 0.3)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    slow = detect.nms_bruteforce(boxes, scores, 0.3)
    t_slow = time.perf_counter() - t0
    assert fast.tolist() == slow
    print(
        f"NMS on {n} boxes: vectorised {t_fast * 1e3:.1f} ms, brute force {t_slow * 1e3:.1f} ms, "
        f"ratio {t_slow / t_fast:.0f}x (same {len(fast)} boxes kept)"
    )


if __name__ == "__main__":
    main()
