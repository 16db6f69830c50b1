"""docs/vision.md's segmentation IoU table is what notebook 03b's experiment gives now."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def test_segmentation_iou_table_is_current():
    """Mean IoU of each index on 8 frames per preset (seeds 100-107, notebook 03b, full mode)."""
    from agbot_lite.synth.field import render_field
    from agbot_lite.vision.vegetation import INDEX_NAMES, mask_iou, segment_vegetation

    text = (REPO / "docs" / "vision.md").read_text(encoding="utf-8")
    section = text[text.index("Segmentation IoU against the exact vegetation mask"):]
    section = section[: section.index("CLAHE policy")]
    header = re.search(r"\| preset \| (.+) \|", section).group(1).lower().split(" | ")
    assert header == list(INDEX_NAMES), header
    for preset in ("easy", "challenging", "dark", "glare"):
        row = re.search(rf"\| {preset} \| (.+) \|", section).group(1).split(" | ")
        frames = [render_field(preset, seed=100 + seed) for seed in range(8)]
        got = [
            round(float(np.mean([mask_iou(segment_vegetation(f.image, "rgb", index=i).mask,
                                          f.plant_mask) for f in frames])), 3)
            for i in INDEX_NAMES
        ]
        assert [float(x) for x in row] == got, (preset, row, got)
