"""The fig. 3.3 clustering comparison (agbot_lite.rows.clustering)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.rows.clustering import (
    CLUSTERERS,
    compare_clusterers,
    run_clusterer,
    synthetic_row_points,
)


def test_hdbscan_separates_rows_that_kmeans_cuts_across():
    points, truth = synthetic_row_points(n_weeds=12, weed_points=40, row_width=2.5, seed=0)
    runs = {r.name: r for r in compare_clusterers(points, names=("kmeans", "hdbscan"),
                                                  truth=truth, n_clusters=4)}
    assert runs["hdbscan"].ari > 0.9
    assert runs["kmeans"].ari < 0.5
    # KMeans' clusters are horizontal bands: each spans several true rows
    labels = runs["kmeans"].labels[truth >= 0]
    rows_per_cluster = [len(set(truth[truth >= 0][labels == k])) for k in range(4)]
    assert max(rows_per_cluster) >= 2
    # HDBSCAN leaves points as noise (-1); KMeans cannot
    assert (runs["hdbscan"].labels == -1).any() and (runs["kmeans"].labels >= 0).all()


def test_every_clusterer_runs_and_bad_input_raises():
    points, truth = synthetic_row_points(points_per_row=60, n_weeds=2, seed=1)
    runs = compare_clusterers(points, truth=truth)
    assert [r.name for r in runs] == list(CLUSTERERS)
    assert all(r.labels.shape == (len(points),) for r in runs)
    # every clusterer finds some of the row structure (ARI 0 = chance); KMeans and
    # agglomerative make exactly the number of clusters they are asked for
    assert all(r.ari > 0.2 for r in runs), {r.name: r.ari for r in runs}
    n_rows = len(set(truth[truth >= 0]))
    assert {r.name: r.n_clusters for r in runs}["kmeans"] == n_rows
    with pytest.raises(ValueError, match="unknown clusterer"):
        run_clusterer("dbscan", points)
    with pytest.raises(ValueError, match=r"\(n >= 2, 2\)"):
        run_clusterer("kmeans", np.zeros((5, 3)))


@pytest.mark.parametrize("name", CLUSTERERS)
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_points_must_be_finite_for_every_clusterer(name, bad):
    # HDBSCAN labelled a NaN or infinite point noise and went on; the others failed inside
    # scikit-learn with "Input X contains NaN" (naming X, not points)
    points, _ = synthetic_row_points(points_per_row=30, n_weeds=0)
    points[3, 0] = bad
    with pytest.raises(ValueError, match="points must be finite: 1 of the 120 points"):
        run_clusterer(name, points)


@pytest.mark.parametrize("names", ["kmeans", ("kmeans", 3)])
def test_compare_clusterers_wants_a_sequence_of_names(names):
    # "kmeans" ran the clusterers 'k', 'm', ... and failed at the first with "unknown
    # clusterer 'k'"
    points, _ = synthetic_row_points(points_per_row=30, n_weeds=0)
    with pytest.raises(ValueError, match="names must be a sequence of clusterer names"):
        compare_clusterers(points, names=names)


def test_run_clusterer_times_the_fit_not_the_import(monkeypatch):
    # The first clusterer of a fresh process used to pay for importing its module inside
    # the timed region (KMeans looked slower than MeanShift in lesson 3c): a slow import
    # must not show up in ``ms``.
    import builtins
    import time

    real_import = builtins.__import__

    def slow_import(name, *args, **kwargs):
        if name == "sklearn.cluster":
            time.sleep(1.0)
        return real_import(name, *args, **kwargs)

    points, truth = synthetic_row_points(seed=0)
    monkeypatch.setattr(builtins, "__import__", slow_import)
    run = run_clusterer("kmeans", points, n_clusters=4, truth=truth)
    assert run.ms < 1000.0, run.ms
