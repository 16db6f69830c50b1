"""The embedded two-camera checkerboard pair (``data/samples/two-camera``).

One pair rendered by :func:`agbot_lite.synth.checkerboard.synthetic_two_camera_pair`, so
``python -m agbot_lite two-camera-homography`` and chapter 7 run out of the box.  The
true left-to-right homography is stored beside the images (``truth.json``), so an estimate
can be compared with the exact answer.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2

from agbot_lite.synth.checkerboard import synthetic_two_camera_pair

SAMPLE_GROUP = "two-camera"
SEED = 0


def make_samples(folder: Path) -> list[Path]:
    """Write ``left.png``, ``right.png`` (BGR, 640x360) and ``truth.json`` (``H``, pattern).

    Parameters
    ----------
    folder : Path
        Output folder (created).

    Returns
    -------
    list of Path
        ``left.png``, ``right.png``, ``truth.json``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    pair = synthetic_two_camera_pair(seed=SEED)
    paths = [folder / "left.png", folder / "right.png", folder / "truth.json"]
    cv2.imwrite(str(paths[0]), pair.left)
    cv2.imwrite(str(paths[1]), pair.right)
    truth = {
        "seed": SEED,
        "pattern": list(pair.pattern),
        "direction": "left image -> right image",
        "H": [[round(float(v), 12) for v in row] for row in pair.H],
    }
    paths[2].write_text(json.dumps(truth, indent=1) + "\n")
    return paths
