"""The CPU tolerance of quoted crbd-dev figures (rows.benchmark.CPU_SPREAD) and its reason:
HDBSCAN's partition depends on how equal spanning-tree weights are ordered."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import adjusted_rand_score

from agbot_lite.rows.benchmark import CPU_SPREAD, cpu_tolerance


def test_cpu_tolerance_is_the_spread_for_all_images_and_grows_for_subsets():
    assert cpu_tolerance() == CPU_SPREAD
    assert cpu_tolerance(57) == CPU_SPREAD
    assert cpu_tolerance(12) == pytest.approx(CPU_SPREAD * np.sqrt(57 / 12))
    assert cpu_tolerance(12) > cpu_tolerance(45) > CPU_SPREAD
    assert cpu_tolerance(np.int64(45)) == cpu_tolerance(45)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "57", None])
def test_cpu_tolerance_refuses_a_count_that_is_not_a_positive_integer(bad):
    with pytest.raises(ValueError, match="n_images must be an integer >= 1"):
        cpu_tolerance(bad)


def _labels_with_tie_order(monkeypatch, points, reverse_ties):
    """HDBSCAN's labels when its edge sort breaks ties in index order or in reverse
    (the shim of the tie-order harness, tests/tie_order/_patch.py)."""
    import hdbscan
    import hdbscan.hdbscan_ as module

    spec = importlib.util.spec_from_file_location(
        "_tie_order_patch", Path(__file__).resolve().parent / "tie_order" / "_patch.py")
    patch = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(patch)
    monkeypatch.setattr(module, "np", patch.numpy_with_tie_order(
        "reverse" if reverse_ties else "stable"))
    try:
        return hdbscan.HDBSCAN(min_cluster_size=8, min_samples=8,
                               core_dist_n_jobs=1).fit(points).labels_
    finally:
        monkeypatch.undo()


def test_hdbscan_partition_depends_on_the_order_of_equal_edge_weights(monkeypatch):
    # why CPU_SPREAD exists: points on a pixel grid (three rows and scattered weeds) have
    # equal distances, and two valid orders of the equal spanning-tree weights (numpy's
    # default sort gives one or the other, depending on the CPU) give two partitions; if a
    # future hdbscan sorts stably, this fails and the tolerance can be revisited
    rng = np.random.default_rng(1)
    points = np.vstack([np.column_stack([rng.integers(c - 2, c + 3, 60), rng.integers(0, 40, 60)])
                        for c in (10, 25, 40)] + [rng.integers(0, 50, (15, 2))]).astype(float)
    points = np.unique(points, axis=0)
    forward = _labels_with_tie_order(monkeypatch, points, reverse_ties=False)
    backward = _labels_with_tie_order(monkeypatch, points, reverse_ties=True)
    assert forward.max() == backward.max() == 2  # the same three clusters ...
    assert adjusted_rand_score(forward, backward) < 1.0  # ... but not the same points in them


def test_every_argsort_of_the_package_and_the_notebooks_is_stable():
    """numpy's default sort orders equal values differently on different processors
    (docs/rows.md, "cpu16" and "cpu17"), so the package and the notebooks ask for
    ``kind="stable"`` wherever they sort indices: ties then keep their index order on every
    machine."""
    import ast

    import nbformat

    repo = Path(__file__).resolve().parents[1]
    sources = [(p.relative_to(repo), p.read_text())
               for p in sorted(repo.glob("agbot_lite/**/*.py"))]
    for path in sorted(repo.glob("notebooks/*.ipynb")):  # the lessons sort the same way
        for k, cell in enumerate(nbformat.read(path, as_version=4).cells):
            code = "\n".join(line for line in cell.source.splitlines()
                             if not line.lstrip().startswith(("%", "!")))  # (magics)
            if cell.cell_type == "code":
                sources.append((f"{path.relative_to(repo)} cell {k}", code))
    unstable = []
    for where, text in sources:
        for node in ast.walk(ast.parse(text)):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "argsort"):
                kinds = [k.value for k in node.keywords if k.arg == "kind"]
                stable = kinds and isinstance(kinds[0], ast.Constant) and kinds[0].value == "stable"
                if not stable:
                    unstable.append(f"{where}:{node.lineno}")
    assert not unstable, f"argsort without kind='stable': {unstable}"
