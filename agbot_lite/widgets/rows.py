"""Figures and widget draw functions for chapter 3 (crop rows); no detection logic here.

Every function draws with matplotlib from results the package computed
(:mod:`agbot_lite.rows`); the ``draw_*`` functions are pure and take plain values, so the
notebooks hand them to :func:`agbot_lite.widgets.interact`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.plotting import legend_on_image
from agbot_lite.rows.base import RowCurve
from agbot_lite.vision.checks import Check, Interval, validate_params
from agbot_lite.widgets import show_gray

METHOD_COLORS = {
    "carolif": "tab:red",
    "carolif-curved": "tab:orange",
    "hough": "tab:blue",
    "sliding": "tab:purple",
    "cluster-lsq": "tab:green",
    "tmgem": "tab:brown",
}


def _plt():
    import matplotlib.pyplot as plt

    return plt


def draw_truth(ax, truth: CropRowTruth, ks: Sequence[int] = (-1, 0, 1), **kw) -> None:
    """Ground-truth rows ``ks`` as dashed lines over their image rows.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Image axis.
    truth : CropRowTruth
        The ground truth.
    ks : sequence of int, default=(-1, 0, 1)
        Crop rows relative to the central one.
    **kw
        Matplotlib line style overrides.
    """
    style = dict(color="white", ls="--", lw=1.0)
    style.update(kw)
    for k in ks:
        ax.plot(truth.columns(int(k)), truth.rows, **style)


def draw_rows(ax, rows: Sequence[RowCurve], height: int, *, full: bool = True, **kw) -> None:
    """Detected rows: over the whole image height (``full``) or their support only.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Image axis.
    rows : sequence of RowCurve
        Detected rows, image pixels.
    height : int
        Image height, px.
    full : bool, default=True
        Draw over the whole height; False draws each row's support only.
    **kw
        Matplotlib line style overrides.
    """
    style = dict(color="tab:red", lw=1.5)
    style.update(kw)
    for row in rows:
        y = np.arange(height, dtype=float) if full else np.linspace(row.y_min, row.y_max, 50)
        ax.plot(row.x_at(y), y, **style)


def draw_columns(ax, columns: np.ndarray, **kw) -> None:
    """The (H, 3) ``.tmg`` form: three adjacent rows, one column per image row.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Image axis.
    columns : numpy.ndarray
        ``(H, 3)`` columns, px.
    **kw
        Matplotlib line style overrides.

    Raises
    ------
    ValueError
        ``columns`` not an ``(H, 3)`` array of numbers (an ``(H, 2)`` one was numpy's
        IndexError after two rows were drawn; NaN, a row not found, is drawn as a gap).
    """
    columns = np.asarray(columns)
    if columns.dtype.kind not in "iuf" or columns.ndim != 2 or columns.shape[1] != 3:
        raise ValueError(f"draw_columns: columns must be the (H, 3) .tmg form (one column per "
                         f"image row for rows -1, 0, 1), got shape {columns.shape} and dtype "
                         f"{columns.dtype}")
    style = dict(color="yellow", lw=1.2)
    style.update(kw)
    y = np.arange(columns.shape[0])
    for j in range(3):
        ax.plot(columns[:, j], y, **style)


def show_detection(ax, image, result, truth: CropRowTruth | None = None, title: str = "",
                   color: str = "tab:red") -> None:
    """An image with a detector's rows (full height) and, optionally, the truth.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Image axis.
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB (or one channel).
    result : object
        A detection with ``rows`` (e.g. a CAROLIF result).
    truth : CropRowTruth or None, default=None
        Drawn dashed when given.
    title : str, default=""
        Axis title.
    color : str, default="tab:red"
        Colour of the detected rows.
    """
    show_gray(ax, image)
    if truth is not None:
        draw_truth(ax, truth)
    draw_rows(ax, result.rows, image.shape[0], color=color)
    ax.set_xlim(0, image.shape[1])
    ax.set_ylim(image.shape[0], 0)
    ax.set_title(title)
    ax.axis("off")


def draw_clusters(ax, result, *, background: str = "image") -> None:
    """CAROLIF's working view: clusters in colour, noise black, deleted white, lines.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axis.
    result : object
        A CAROLIF result (``work_image``, ``mask``, ``clusters``, ``noise``, ``deleted``,
        ``work_rows``, ``rejected_rows``).
    background : {"image", "mask"}, default="image"
        The working view or the vegetation mask underneath.
    """
    plt = _plt()
    base = result.work_image if background == "image" else result.mask
    show_gray(ax, base, alpha=0.5)
    cmap = plt.get_cmap("tab10")
    if len(result.noise):
        ax.scatter(*result.noise.T, s=2, c="k", label="noise")
    for k, c in enumerate(result.clusters):
        ax.scatter(*c.T, s=2, color=cmap(k % 10))
    for c in result.deleted:
        ax.scatter(*c.T, s=2, c="white", edgecolors="none")
    h = result.work_image.shape[0]
    for row in result.work_rows:
        y = np.array([0, h - 1.0])
        ax.plot(row.x_at(y), y, color="magenta", lw=1.5)
    for row in result.rejected_rows:
        y = np.array([0, h - 1.0])
        ax.plot(row.x_at(y), y, color="magenta", lw=1, ls=":")
    ax.set_xlim(0, result.work_image.shape[1])
    ax.set_ylim(h, 0)
    ax.axis("off")


def carolif_steps_figure(image, result, truth: CropRowTruth | None = None, boundary=None):
    """Algorithm 1 step by step: input, working view, mask, clusters, fits, output.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    result : object
        CAROLIF's result on ``image``.
    truth : CropRowTruth or None, default=None
        Drawn in the last panel when given.
    boundary : numpy.ndarray or None, default=None
        ``(4, 2)`` boundary points px, drawn on the input.

    Returns
    -------
    matplotlib.figure.Figure
        Five panels.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 5, figsize=(12, 2.6))
    axes[0].imshow(image)
    if boundary is not None:
        b = np.vstack([boundary, boundary[:1]])
        axes[0].plot(b[:, 0], b[:, 1], "y-o", ms=3, lw=1)
    axes[0].set_xlim(0, image.shape[1])
    axes[0].set_ylim(image.shape[0], 0)
    axes[0].set_title("1.1 input + boundary")
    axes[1].imshow(result.work_image)
    axes[1].set_title("1.1 working view")
    show_gray(axes[2], result.mask)
    axes[2].set_title("1.2-1.3 ExG, Otsu, morph.")
    draw_clusters(axes[3], result, background="mask")
    axes[3].set_title(f"2 HDBSCAN: {len(result.clusters)} kept, {len(result.deleted)} deleted")
    show_detection(axes[4], image, result, truth, "3 RANSAC rows (image)")
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    return fig


def methods_panel(image, results: Mapping[str, object], truth: CropRowTruth | None = None,
                  scores: Mapping[str, float] | None = None, size: float = 2.2,
                  title: str = ""):
    """One image, every method side by side (title: method and its CRDA when given).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    results : mapping of str to object
        Per method, a detection with ``rows`` or ``(H, 3)`` ``.tmg`` columns.
    truth : CropRowTruth or None, default=None
        Drawn dashed when given.
    scores : mapping of str to float or None, default=None
        CRDA per method, shown in the titles.
    size : float, default=2.2
        Panel height, inches.
    title : str, default=""
        Text left of the first panel.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per method.

    Raises
    ------
    ValueError
        ``results`` not a non-empty mapping (``{}`` was matplotlib's "Number of columns must
        be a positive integer"), ``scores`` without a method of ``results`` (a bare
        KeyError), or ``.tmg`` columns that :func:`draw_columns` refuses.
    """
    if not isinstance(results, Mapping) or not results:
        raise ValueError(f"methods_panel: results must be a non-empty mapping of method to "
                         f"detection, got {results!r}")
    if scores is not None:
        missing = [name for name in results if name not in scores]
        if missing:
            raise ValueError(f"methods_panel: scores has no CRDA for {missing} (it has "
                             f"{list(scores)})")
    plt = _plt()
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(size * 1.33 * n, size), squeeze=False)
    for ax, (name, result) in zip(axes[0], results.items(), strict=True):
        label = name if scores is None else f"{name} {scores[name]:.2f}"
        color = METHOD_COLORS.get(name, "tab:red")
        if isinstance(result, np.ndarray):  # .tmg columns (TMGEM)
            ax.imshow(image)
            if truth is not None:
                draw_truth(ax, truth)
            draw_columns(ax, result, color=color)
            ax.set_xlim(0, image.shape[1])
            ax.set_ylim(image.shape[0], 0)
            ax.set_title(label)
            ax.axis("off")
        else:
            show_detection(ax, image, result, truth, label, color)
    if title:
        axes[0, 0].text(-0.08, 0.5, title, transform=axes[0, 0].transAxes, rotation=90,
                        ha="right", va="center", fontsize=9)
    fig.tight_layout()
    return fig


def clustering_figure(points: np.ndarray, runs, size: float = 2.4):
    """Fig. 3.3: the same points coloured by each clusterer; run time in each title.

    Parameters
    ----------
    points : numpy.ndarray
        ``(N, 2)`` ``(x, y)`` points.
    runs : sequence
        Clusterer runs with ``labels`` ``(N,)``, ``name``, ``ms``, ``n_clusters``, ``ari``.
    size : float, default=2.4
        Panel size, inches.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per run.

    Raises
    ------
    ValueError
        ``points`` not a non-empty ``(N, 2)`` array of finite numbers, no run, or a run
        whose ``labels`` are not ``N`` integer labels (a length that differed was numpy's
        boolean-index error, an ``(N, 3)`` array "got multiple values for argument 's'",
        no run matplotlib's "Number of columns must be a positive integer").
    """
    points = np.asarray(points)
    if points.dtype.kind not in "iuf" or points.ndim != 2 or points.shape[1] != 2 \
            or not len(points) or not np.isfinite(points).all():
        raise ValueError(f"clustering_figure: points must be a non-empty (N, 2) array of "
                         f"finite (x, y), got shape {points.shape} and dtype {points.dtype}")
    runs = list(runs)
    if not runs:
        raise ValueError("clustering_figure: runs is empty; give at least one clusterer run")
    for k, run in enumerate(runs):
        labels = np.asarray(getattr(run, "labels", None))
        if labels.dtype.kind not in "iu" or labels.shape != (len(points),):
            raise ValueError(f"clustering_figure: runs[{k}].labels must hold one integer "
                             f"label per point ({len(points)}), got shape {labels.shape} and "
                             f"dtype {labels.dtype}")
    plt = _plt()
    fig, axes = plt.subplots(1, len(runs), figsize=(size * len(runs), size * 0.9),
                             squeeze=False)
    for ax, run in zip(axes[0], runs, strict=True):
        noise = run.labels < 0
        ax.scatter(*points[noise].T, s=2, c="k")
        ax.scatter(*points[~noise].T, s=2, c=run.labels[~noise] % 10, cmap="tab10",
                   vmin=0, vmax=9)
        ari = "" if np.isnan(run.ari) else f", ARI {run.ari:.2f}"
        ax.set_title(f"{run.name}\n{run.ms:.0f} ms, {run.n_clusters} clusters{ari}")
        ax.invert_yaxis()
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    return fig


def cumulative_crda_figure(scores: Mapping[str, Sequence[float]]):
    """Fraction of images with CRDA at least s, against s (the benchmark's curve).

    Parameters
    ----------
    scores : mapping of str to sequence of float
        Per-image CRDA per method, each in [0, 1].

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``scores`` not a non-empty mapping, or a method's scores not a non-empty sequence of
        CRDAs in [0, 1] (NaN lowered the curve and made the mean "nan" without a word, no
        score drew an empty curve with a RuntimeWarning, a string was numpy's ufunc error).
    """
    if not isinstance(scores, Mapping) or not scores:
        raise ValueError(f"cumulative_crda_figure: scores must be a non-empty mapping of "
                         f"method to per-image CRDA, got {scores!r}")
    checked = {}
    for name, values in scores.items():
        v = np.asarray(values)
        if isinstance(values, str) or v.dtype.kind not in "iuf" or v.ndim != 1 or not len(v) \
                or not (np.isfinite(v) & (v >= 0) & (v <= 1)).all():
            raise ValueError(f"cumulative_crda_figure: scores[{name!r}] must be a non-empty "
                             f"sequence of CRDAs in [0, 1], got {values!r}")
        checked[name] = v
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3.2))
    s = np.linspace(0, 1, 101)
    for name, v in checked.items():
        ax.plot(s, [(v >= t).mean() for t in s], label=f"{name} (mean {v.mean():.3f})",
                color=METHOD_COLORS.get(name))
    ax.set_xlabel("CRDA threshold s")
    ax.set_ylabel("fraction of images with CRDA >= s")
    ax.legend()
    fig.tight_layout()
    return fig


def tracking_figure(seq, errors, title: str = ""):
    """Per-frame error of raw detections and tracked centres (mean over rows).

    Parameters
    ----------
    seq : object
        The video sequence (``detections``, ``truth``).
    errors : object
        Tracking errors (``raw``, ``tracked`` ``(frames, rows)`` px and their RMSEs).
    title : str, default=""
        Axis title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import warnings

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 2.8))
    t = np.arange(len(errors.raw))
    with warnings.catch_warnings():  # frames before the first track: all NaN, drawn as gaps
        warnings.simplefilter("ignore", RuntimeWarning)
        raw = np.nanmean(errors.raw, axis=1)
        tracked = np.nanmean(errors.tracked, axis=1)
    ax.plot(t, raw, label=f"raw (RMSE {errors.raw_rmse:.2f} px)", color="tab:gray")
    ax.plot(t, tracked,
            label=f"tracked (RMSE {errors.tracked_rmse:.2f} px)", color="tab:red")
    missed = [k for k, d in enumerate(seq.detections) if len(d) < seq.truth.shape[1]]
    ax.plot(missed, np.zeros(len(missed)), "kx", ms=4, label="frame with a missed row")
    ax.set_xlabel("frame")
    ax.set_ylabel("error (px)")
    ax.set_title(title)
    # beside the plot: inside, it covered the curves' peaks
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


# ----------------------------------------------------------------- widget draw functions
def draw_carolif_params(image, settings: dict, min_cluster_size: int = 150,
                        row_distance_scale: float = 1.0, truth=None):
    """Widget: CAROLIF's clusters and rows for one ``min_cluster_size`` and row distance.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    settings : dict
        CAROLIF settings including ``row_distance`` (px), without ``min_cluster_size``.
    min_cluster_size : int, default=150
        HDBSCAN's smallest cluster, points (an integral float such as 150.0 is taken).
    row_distance_scale : float, default=1.0
        Factor on ``settings["row_distance"]``.
    truth : CropRowTruth or None, default=None
        Scores the result (CRDA) when given.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``min_cluster_size`` not an integer (2.5 was cut to 2 silently), ``row_distance_scale``
        not a finite number > 0 (NaN failed in ``int()``, or was reported as a bad
        ``row_distance``), or ``settings`` not a mapping with a finite ``row_distance`` > 0
        and no ``min_cluster_size`` (a bare KeyError, or Python's "got multiple values for
        keyword argument").
    """
    from agbot_lite.rows.carolif import Carolif
    from agbot_lite.rows.evaluate import crda

    validate_params("draw_carolif_params", locals(), {
        "min_cluster_size": Check(lambda v: Interval(float)(v) and float(v).is_integer(),
                                  "an integer (HDBSCAN's smallest cluster, points)"),
        "row_distance_scale": Interval(float, 0, closed="neither")})
    if not isinstance(settings, Mapping):
        raise ValueError(f"draw_carolif_params: settings must be a mapping of Carolif "
                         f"settings, got {type(settings).__name__}")
    if "row_distance" not in settings:
        raise ValueError(f"draw_carolif_params: settings must give row_distance (px), a "
                         f"finite number > 0; got keys {sorted(settings)}")
    if not Interval(float, 0, closed="neither")(settings["row_distance"]):
        raise ValueError(f"draw_carolif_params: settings['row_distance'] must be a finite "
                         f"number > 0 (px), got {settings['row_distance']!r}")
    if "min_cluster_size" in settings:
        raise ValueError("draw_carolif_params: settings must not give min_cluster_size (the "
                         "min_cluster_size argument sets it)")

    params = dict(settings)
    params["row_distance"] = settings["row_distance"] * row_distance_scale
    result = Carolif(**params, min_cluster_size=int(min_cluster_size)).detect(image)
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(7, 2.6))
    draw_clusters(axes[0], result, background="mask")
    axes[0].set_title(f"{len(result.clusters)} clusters, {len(result.deleted)} deleted, "
                      f"{len(result.noise)} noise pts")
    score = "" if truth is None else f", CRDA {crda(result.columns(), truth):.2f}"
    show_detection(axes[1], image, result, truth, f"{len(result.rows)} rows{score}")
    fig.tight_layout()
    return fig


#: Most weed points :func:`draw_ransac_vs_lsq` draws (the row has 300).
MAX_WEED_POINTS = 10_000


def draw_ransac_vs_lsq(n_weed_points: int = 120, threshold: float = 3.0, seed: int = 0):
    """Widget: one row cluster with a weed patch; RANSAC versus least squares.

    Parameters
    ----------
    n_weed_points : int, default=120
        Points of the weed patch, at most :data:`MAX_WEED_POINTS` (10000).
    threshold : float, default=3.0
        RANSAC's inlier distance, px.
    seed : int, default=0
        Random seed of the points.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``n_weed_points`` not an integer in [0, :data:`MAX_WEED_POINTS`] (10**8 was taken,
        to need gigabytes), ``threshold`` not a finite number > 0 (NaN found no line and
        failed with an AttributeError; inf took every point as an inlier), or ``seed`` not
        an integer >= 0 (1.5 was numpy's SeedSequence TypeError).
    """
    from agbot_lite.rows.cluster_rows import ransac_row

    validate_params("draw_ransac_vs_lsq", locals(), {
        "n_weed_points": Interval(int, 0, MAX_WEED_POINTS),
        "threshold": Interval(float, 0, closed="neither"), "seed": Interval(int, 0)})

    rng = np.random.default_rng(seed)
    y = rng.uniform(0, 100, 300)
    row = np.column_stack([50 + 0.1 * y + rng.normal(0, 1.5, 300), y])
    weed = np.column_stack([rng.normal(75, 4, n_weed_points), rng.normal(15, 8, n_weed_points)])
    pts = np.vstack([row, weed]) if n_weed_points else row
    robust = ransac_row(pts, 1, threshold)
    plain = ransac_row(pts, 1, robust=False)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4, 3.2))
    ax.scatter(*pts.T, s=3, c="tab:green")
    yy = np.array([0.0, 100.0])
    ax.plot(50 + 0.1 * yy, yy, "k--", lw=1, label="true row")
    ax.plot(plain.x_at(yy), yy, color="tab:blue", label="least squares")
    ax.plot(robust.x_at(yy), yy, color="tab:red", label=f"RANSAC ({robust.support} inliers)")
    ax.invert_yaxis()
    ax.legend(fontsize=8)
    ax.set_title(f"{n_weed_points} weed pixels")
    fig.tight_layout()
    return fig


def draw_tracking(seq, q: float = 0.3, r: float = 5.0, gate: float = 30.0):
    """Widget: run the tracker with process noise ``q`` and measurement noise ``r``.

    Parameters
    ----------
    seq : object
        The video sequence (``rows.video``).
    q : float, default=0.3
        Process noise, px/frame².
    r : float, default=5.0
        Measurement noise, px.
    gate : float, default=30.0
        Association gate, px.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from agbot_lite.rows.tracking import RowCenterTracker, tracking_errors

    errors = tracking_errors(seq, RowCenterTracker(q=q, r=r, gate=gate))
    return tracking_figure(seq, errors, f"q = {q:g} px/frame², r = {r:g} px")


def draw_geometry_retry(yaw_deg: float = 20.0, pitch_deg: float = 50.0,
                        row_spacing: float = 0.22, seed: int = 0):
    """Widget: one field seen by another camera, through the fixed CRBD top view and through
    the image's own (the curved option's geometry retry, :mod:`agbot_lite.rows.camera`).

    Parameters
    ----------
    yaw_deg : float, default=20.0
        The vehicle's heading against the rows, degrees.
    pitch_deg : float, default=50.0
        Camera pitch below the horizontal, degrees.
    row_spacing : float, default=0.22
        Distance between the rows on the ground, metres (more than twice the 0.1 m plants).
    seed : int, default=0
        Seed of the synthetic field (:func:`agbot_lite.synth.field.render_field`).

    Returns
    -------
    matplotlib.figure.Figure
        Left: one look through the fixed quad; right: the rows kept with the retry, and the
        quad estimated from the image (none is drawn when it finds no geometry).

    Raises
    ------
    ValueError
        An angle that is not a finite number (or a bool or a string), ``row_spacing`` not
        a number > 0, ``seed`` not an integer >= 0, or a camera
        :func:`~agbot_lite.synth.field.render_field` cannot render.
    """
    from agbot_lite.rows.benchmark import CRBD_BOUNDARY, make_detector
    from agbot_lite.rows.camera import retry_view
    from agbot_lite.rows.evaluate import crda
    from agbot_lite.rows.plant_score import plant_weights
    from agbot_lite.synth.field import render_field

    # int(1.5) and float('20') took a fractional seed and string angles silently
    validate_params("draw_geometry_retry", locals(), {
        "yaw_deg": Interval(float), "pitch_deg": Interval(float),
        "row_spacing": Interval(float, 0, closed="neither"), "seed": Interval(int, 0)})
    frame = render_field("easy", int(seed), yaw_deg=float(yaw_deg), pitch_deg=float(pitch_deg),
                         row_spacing=float(row_spacing))
    detector = make_detector("carolif-curved")
    one = make_detector("carolif-curved", geometry_retry_below=0.0).detect(frame.image)
    two = detector.detect(frame.image)
    _, own, _ = retry_view(detector, plant_weights(frame.image))  # the quad the retry uses
    if "geometry_retry" not in two.timings:
        second = "not retried (confident enough)"
    else:
        second = "retry kept" if two.confidence > one.confidence else "retry not kept"
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    panels = ((one, np.asarray(CRBD_BOUNDARY, float), "fixed CRBD top view", "one look"),
              (two, own, "the image's own top view", second))
    for ax, (result, quad, quad_label, label) in zip(axes, panels, strict=True):
        score = crda(result.columns(), frame.truth)
        show_detection(ax, frame.image, result, frame.truth,
                       f"{label}\nCRDA {score:.2f}, confidence {result.confidence:.2f}")
        if quad is not None:
            ring = np.vstack([quad, quad[:1]])
            ax.plot(ring[:, 0], ring[:, 1], color="cyan", lw=1.2, label=quad_label)
            legend_on_image(ax, loc="lower left")
        ax.title.set_fontsize(9)
    fig.tight_layout()
    return fig


def draw_spacing_floor(spacing_floor: float = 32.0, band_rows: int = 60):
    """Widget: the joint fit with and without a spacing floor (eq. 3d.6) on straight rows
    whose top ``band_rows`` image rows blur into one band (notebook 03d).

    Parameters
    ----------
    spacing_floor : float, default=32.0
        The floored fit's ``d_min``, pixels (:func:`agbot_lite.rows.joint.fit_rows`'s
        ``spacing_floor``); the other fit is the plain one (2 px).
    band_rows : int, default=60
        Image rows from the top replaced by the blurred band
        (:func:`agbot_lite.rows.synthetic.perspective_weights`).

    Returns
    -------
    matplotlib.figure.Figure
        Left: the plant weights and both fits' rows -1, 0, 1 over the far field; right: each
        fit's column error (mean over rows -1, 0, 1) per image row, in pixels.
    """
    from agbot_lite.rows.joint import fit_rows
    from agbot_lite.rows.plant_score import running_sums
    from agbot_lite.rows.synthetic import perspective_weights

    validate_params("draw_spacing_floor", locals(), {
        "spacing_floor": Interval(float, 0, closed="neither"), "band_rows": Interval(int, 0, 200)})
    height, width, horizon = 240, 320, -20.0
    weights, centre, spacing = perspective_weights(height, width, horizon=horizon,
                                                   band_rows=int(band_rows))
    observed = np.arange(height - 1, -1, -6)[::-1]  # every sixth image row, as crbd-eval
    s0, s1 = running_sums(weights[observed])
    start = dict(centre=centre + [0.0, 2.0], spacing=spacing * [1.0, 0.97])
    fits = {}
    for label, floor in (("plain (2 px)", 2.0), (f"floor {spacing_floor:g} px", spacing_floor)):
        fits[label] = fit_rows(s0, s1, rows_y=observed, image_shape=(height, width),
                               whole_windows=True, spacing_floor=float(floor), **start)
    y = np.arange(height, dtype=float)
    true_x = np.array([np.polyval(centre, y) + k * np.polyval(spacing, y) for k in (-1, 0, 1)])
    plt = _plt()
    fig, (ax, ax_err) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax.imshow(weights, cmap="Greens", aspect="auto",
              extent=(-0.5, width - 0.5, height - 0.5, -0.5))
    ax.axhline(horizon, color="k", ls=":", lw=1.2, label="true vanishing point")
    y_all = np.arange(-30.0, height)
    for (label, joint), color, style in zip(fits.items(), ("tab:red", "tab:blue"), ("-", "--"),
                                            strict=True):
        if joint is None:  # the fit collapsed (too few observations)
            continue
        for i, row in enumerate(joint.rows((-1, 0, 1))):
            ax.plot(row.x_at(y_all), y_all, color=color, ls=style, lw=1.5,
                    label=label if i == 0 else None)
        error = np.abs(np.array([r.x_at(y) for r in joint.rows((-1, 0, 1))]) - true_x).mean(0)
        horizon_error = -joint.spacing[1] / joint.spacing[0] - horizon
        ax_err.plot(y, error, color=color, ls=style, lw=1.5,
                    label=f"{label}: vanishing point {horizon_error:+.1f} px")
    if band_rows:
        ax_err.axvspan(0, band_rows, color="tab:green", alpha=0.15, label="blurred band")
    ax.set_xlim(60, 260)
    ax.set_ylim(120, -30)
    ax.set_xlabel("column (px)")
    ax.set_ylabel("image row (px)")
    ax.set_title("the far field and the fitted rows", fontsize=9)
    legend_on_image(ax, loc="lower left")
    ax_err.set_xlabel("image row (px)")
    ax_err.set_ylabel("column error, rows -1..1 (px)")
    ax_err.set_title("where each fit is off", fontsize=9)
    ax_err.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return fig
