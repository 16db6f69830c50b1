"""The tie-order harness (tests/tie_order): a suite run as another CPU would sort."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

HARNESS = Path(__file__).resolve().parent / "tie_order"
PROBE = ("import numpy as np, hdbscan.hdbscan_ as h; "
         "print(h.np.TIE_ORDER, h.np.argsort(np.array([1.0, 0.0, 1.0, 0.0])).tolist());  "
         "print(np.argsort is h.np.argsort)")


@pytest.mark.parametrize("order, ties", [("stable", [1, 3, 0, 2]), ("reverse", [3, 1, 2, 0])])
def test_each_folder_orders_hdbscans_ties_and_nothing_else(order, ties):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(HARNESS / order), *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
                                 if p]])}
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, check=True).stdout.split("\n")
    assert out[0] == f"{order} {ties}"
    assert out[1] == "False"  # numpy itself is untouched
