"""Four clusterers on the same plant pixels (thesis fig. 3.3): why CAROLIF uses HDBSCAN.

Crop rows in a segmented ROI are long, thin, roughly parallel streaks plus scattered weed
blobs.  What each algorithm assumes decides how it does on that:

* **KMeans** (``sklearn.cluster.KMeans``) wants compact round blobs of similar size and the
  number of clusters in advance; it cuts long streaks across into horizontal bands and
  gives every weed pixel to some row.
* **MeanShift** (``sklearn.cluster.MeanShift``) finds density peaks without a cluster count,
  but its ``bandwidth`` (estimated from the data by default) is one scale for the whole
  image, and it is slow (each point climbs the density surface).
* **Agglomerative** (``sklearn.cluster.AgglomerativeClustering``) merges neighbours bottom
  up; with single linkage it follows streaks but needs the number of clusters and chains
  rows together through weeds; with Ward linkage it behaves like KMeans.
* **HDBSCAN** (``hdbscan.HDBSCAN``) keeps the groups that stay dense over a range of
  density levels; it needs no cluster count, follows any shape, and labels sparse points
  as noise (-1), which is exactly what weeds between rows should be.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

CLUSTERERS = ("kmeans", "meanshift", "agglomerative", "hdbscan")


@dataclass(frozen=True)
class ClusteringRun:
    """One clusterer's result on a point set.

    ``labels`` (n,) with -1 for noise; ``ms`` wall time in milliseconds; ``ari`` the
    adjusted Rand index against the true row labels when they were given (noise points of
    the truth excluded), else NaN.

    Parameters
    ----------
    name : str
        The clusterer (one of :data:`CLUSTERERS`).
    labels : numpy.ndarray
        (n,) int cluster label per point, -1 for noise.
    ms : float
        Wall time of the fit, milliseconds (one thread).
    n_clusters : int
        Clusters found (``labels.max() + 1``).
    ari : float
        Adjusted Rand index against the truth, or NaN.
    """

    name: str
    labels: np.ndarray
    ms: float
    n_clusters: int
    ari: float


def run_clusterer(
    name: str,
    points: np.ndarray,
    *,
    n_clusters: int = 4,
    min_cluster_size: int = 25,
    min_samples: int | None = None,
    linkage: str = "ward",
    truth: np.ndarray | None = None,
    random_state: int = 0,
) -> ClusteringRun:
    """Cluster points (n, 2) with one of :data:`CLUSTERERS`; time it; score it if ``truth``.

    ``n_clusters`` is given to KMeans and Agglomerative (``linkage``, sklearn's default
    "ward"; try "single"), which need it;
    ``min_cluster_size`` and ``min_samples`` to HDBSCAN (in points); MeanShift uses sklearn's
    estimated bandwidth.  Everything runs on one thread, so the times compare algorithms.
    ``truth`` (n,) are true row labels (-1 = weed/noise) for the adjusted Rand index.

    Parameters
    ----------
    name : {'kmeans', 'meanshift', 'agglomerative', 'hdbscan'}
        The clusterer.
    points : numpy.ndarray
        (n, 2) (x, y) pixels, n >= 2.
    n_clusters : int, default=4
        Clusters for KMeans and Agglomerative.
    min_cluster_size : int, default=25
        HDBSCAN's smallest cluster, points.
    min_samples : int or None, default=None
        HDBSCAN's density smoothing, points; None = ``min_cluster_size``.
    linkage : str, default='ward'
        Agglomerative's linkage (``'ward'``, ``'complete'``, ``'average'``, ``'single'``).
    truth : numpy.ndarray or None, default=None
        (n,) true row labels (-1 = weed/noise), or None: no score.
    random_state : int, default=0
        KMeans' seed (the other clusterers are deterministic).

    Returns
    -------
    ClusteringRun
        Labels, time and score.

    Raises
    ------
    ValueError
        If ``points`` is not (n >= 2, 2) or not finite, ``truth``'s shape differs from the
        labels', or ``name`` is unknown.
    """
    from sklearn.metrics import adjusted_rand_score

    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
        raise ValueError(f"points must be an (n >= 2, 2) array, got shape {points.shape}")
    if not np.isfinite(points).all():
        bad = int((~np.isfinite(points)).any(axis=1).sum())
        raise ValueError(f"points must be finite: {bad} of the {len(points)} points hold NaN "
                         "or inf")
    from threadpoolctl import threadpool_limits

    # the estimator is built (its module imported) before the clock starts: the time is the
    # fit alone, whichever clusterer happens to run first in a fresh process
    estimator = _estimator(name, n_clusters, min_cluster_size, min_samples, linkage, random_state)
    with threadpool_limits(1):
        start = time.perf_counter()
        labels = estimator.fit_predict(points)
        ms = (time.perf_counter() - start) * 1e3
    ari = float("nan")
    if truth is not None:
        truth = np.asarray(truth)
        if truth.shape != labels.shape:
            raise ValueError(f"truth has shape {truth.shape}, points give {labels.shape}")
        rows = truth >= 0
        ari = float(adjusted_rand_score(truth[rows], labels[rows]))
    return ClusteringRun(name, np.asarray(labels), ms, int(labels.max() + 1), ari)


def _estimator(name, n_clusters, min_cluster_size, min_samples, linkage, random_state):
    if name == "kmeans":
        from sklearn.cluster import KMeans

        return KMeans(n_clusters, n_init=4, random_state=random_state)
    if name == "meanshift":
        from sklearn.cluster import MeanShift

        return MeanShift(bin_seeding=True)
    if name == "agglomerative":
        from sklearn.cluster import AgglomerativeClustering

        return AgglomerativeClustering(n_clusters, linkage=linkage)
    if name == "hdbscan":
        import hdbscan

        return hdbscan.HDBSCAN(min_cluster_size=min_cluster_size, min_samples=min_samples,
                               core_dist_n_jobs=1)
    raise ValueError(f"unknown clusterer {name!r}; choose from {', '.join(CLUSTERERS)}")


def compare_clusterers(points: np.ndarray, names=CLUSTERERS, **kwargs) -> list[ClusteringRun]:
    """:func:`run_clusterer` for each name on the same points (same keyword arguments).

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) (x, y) pixels.
    names : iterable of str, default=CLUSTERERS
        Clusterers to run, in this order.
    **kwargs : dict
        Keyword arguments of :func:`run_clusterer`.

    Returns
    -------
    list of ClusteringRun
        One per name.

    Raises
    ------
    ValueError
        ``names`` a string or holding something other than strings, or as
        :func:`run_clusterer`.
    """
    given = names
    names = () if isinstance(names, str) else tuple(names)  # (an iterable read once)
    if isinstance(given, str) or not all(isinstance(n, str) for n in names):
        raise ValueError(f"names must be a sequence of clusterer names (e.g. ('kmeans',)), "
                         f"got {given!r}")
    return [run_clusterer(n, points, **kwargs) for n in names]


def synthetic_row_points(
    n_rows: int = 4,
    spacing: float = 30.0,
    height: float = 80.0,
    points_per_row: int = 250,
    row_width: float = 3.0,
    n_weeds: int = 6,
    weed_points: int = 25,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Plant pixels of a small top-view ROI: vertical rows plus round weed patches.

    Returns ``(points, labels)``: points (n, 2) as (x, y) pixels, labels the row index or
    -1 for weed pixels.  The default is about the thesis's 120x80 ROI with four rows.

    Parameters
    ----------
    n_rows : int, default=4
        Vertical rows.
    spacing : float, default=30.0
        Distance between neighbouring rows, pixels.
    height : float, default=80.0
        ROI height, pixels.
    points_per_row : int, default=250
        Plant pixels per row.
    row_width : float, default=3.0
        Standard deviation of a row's pixels about its centre line (x), pixels.
    n_weeds : int, default=6
        Round weed patches.
    weed_points : int, default=25
        Pixels per weed patch.
    seed : int, default=0
        Seed of the random points.

    Returns
    -------
    points : numpy.ndarray
        (n, 2) float (x, y) pixels.
    labels : numpy.ndarray
        (n,) int row index, -1 for weed pixels.
    """
    rng = np.random.default_rng(seed)
    pts, labels = [], []
    for k in range(n_rows):
        x = spacing * (k + 0.5) + rng.normal(0, row_width, points_per_row)
        y = rng.uniform(0, height, points_per_row)
        pts.append(np.column_stack([x, y]))
        labels.append(np.full(points_per_row, k))
    for _ in range(n_weeds):
        centre = rng.uniform([0, 0], [spacing * n_rows, height])
        pts.append(centre + rng.normal(0, 2.5, (weed_points, 2)))
        labels.append(np.full(weed_points, -1))
    return np.vstack(pts), np.concatenate(labels)
