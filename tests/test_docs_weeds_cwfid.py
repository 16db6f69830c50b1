"""docs/weeds.md's claims about the four indices on the 39 CWFID images hold (needs ../shared)."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TEXT = " ".join((REPO / "docs" / "weeds.md").read_text(encoding="utf-8").split())


def test_four_indices_tie_on_cwfid_as_quoted(shared):
    from agbot_lite.datasets.cwfid import load_cwfid
    from agbot_lite.vision.vegetation import INDEX_NAMES, mask_iou, segment_vegetation

    records = load_cwfid(shared / "data" / "cwfid")
    assert f"the {len(records)} images" in TEXT or f"all {len(records)} images" in TEXT
    differ, ious = 0, {k: [] for k in (3, 5)}
    for rec in records:
        for k in (3, 5):
            segs = [segment_vegetation(rec.image, "rgb", index=i, kernel_size=k)
                    for i in INDEX_NAMES]
            assert len({s.threshold for s in segs}) == 1  # "Otsu picks the same threshold"
            if k == 3:
                differ += sum(int(np.count_nonzero(segs[0].mask != s.mask)) for s in segs[1:])
            ious[k].append([mask_iou(s.mask, rec.mask) for s in segs])
    quoted = re.search(r"the masks agree on all but (\d+) pixels", TEXT)
    assert quoted, "docs/weeds.md no longer says how many mask pixels differ"
    assert int(quoted.group(1)) == differ
    for k, cell in ((3, r"open-close 3 px \| ([\d.]+) \|"), (5, r"open-close 5 px \| ([\d.]+) \|")):
        means = np.round(np.mean(ious[k], axis=0), 3)
        assert len(set(means)) == 1, means  # "the mean IoUs agree to three decimals"
        assert float(re.search(cell, TEXT).group(1)) == means[0]
