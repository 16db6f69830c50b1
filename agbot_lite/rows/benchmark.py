"""Run crop-row detectors over a CRBD-format folder and score them (used by ``crbd-eval``).

:data:`CRBD_SETTINGS` are the one set of parameters every method uses on every image of a
320x240 CRBD-style folder (no per-image tuning): a fixed top-view warp of the lower image
(a trapezoid whose sides follow the typical convergence of CRBD's rows), a row distance
and cluster size for that 160x120 top view.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from agbot_lite.datasets.crbd import CRBDItem, iter_crbd, write_tmg
from agbot_lite.rows.evaluate import crda, row_iou, rows_to_columns
from agbot_lite.rows.variants import (
    Variant,
    apply_variant,
    stress_variants,
    transform_columns,
    transform_truth,
    variant_by_name,
)

METHODS = ("carolif", "carolif-curved", "hough", "sliding", "cluster-lsq", "tmgem")
#: Methods whose result depends on ``random_state`` (RANSAC's samples).
SEEDED_METHODS = ("carolif", "carolif-curved")

#: How far a mean CRDA of CAROLIF over the 57 crbd-dev images can move from one CPU to
#: another with the same code, libraries and seed (docs/rows.md, "cpu16").  HDBSCAN sorts
#: its spanning tree's edges by weight with numpy's default sort, which is not stable, and
#: numpy's vectorised sorts order equal weights differently on different CPUs (AVX-512,
#: AVX2, ...); points on a pixel grid have many equal distances, so some clusters differ by
#: a few points and some rows follow.  Three tie orders moved one seed's mean by up to
#: 0.0095 and the seed-averaged mean by up to 0.0027 (mean IoU and the cluster +
#: least-squares baseline, which is nothing but its clusters, move more; the sliding-window
#: baseline moved by 0.0095 too, until its smoothing became exact: "cpu17").  Checks of
#: quoted crbd-dev figures use :func:`cpu_tolerance`.
CPU_SPREAD = 0.012


def cpu_tolerance(n_images: int = 57) -> float:
    """The tolerance for a quoted mean CRDA over ``n_images`` crbd-dev images on another CPU.

    :data:`CPU_SPREAD` for all 57 images, growing as ``sqrt(57 / n_images)`` for subsets
    (the mean of fewer images moves more when single images change).

    Parameters
    ----------
    n_images : int, default=57
        Images the mean is taken over, >= 1.

    Returns
    -------
    float
        The tolerance, CRDA units.

    Raises
    ------
    ValueError
        ``n_images`` not an integer >= 1.
    """
    if isinstance(n_images, bool) or not isinstance(n_images, (int, np.integer)) or n_images < 1:
        raise ValueError(f"n_images must be an integer >= 1, got {n_images!r}")
    return CPU_SPREAD * float(np.sqrt(57 / int(n_images)))

#: Top-view trapezoid for 320x240 CRBD images (TL, TR, BR, BL), input pixels.
CRBD_BOUNDARY = [[80, 80], [240, 80], [320, 239], [0, 239]]
#: (height, width) of the frames the fixed CRBD settings are made for, pixels.
CRBD_FRAME = (240, 320)

#: Shared settings of every method on 320x240 CRBD-format images.
CRBD_SETTINGS: dict = {
    "boundary_points": CRBD_BOUNDARY,
    "top_view_size": (160, 120),
    "row_distance": 30.0,
}
#: Extra settings per method (on top of CRBD_SETTINGS).
METHOD_SETTINGS: dict[str, dict] = {
    "carolif": {"min_cluster_size": 50, "refine": True, "max_fit_points": 200, "min_exg": 0.03,
                "subsample": "grid", "geometry_fallback": True, "geometry_rescue": True,
                # chosen by cross-validation on crbd-dev (docs/rows.md, "rows-straight")
                "joint_options": {"whole_windows": True,
                                  "fractions": (0.35, 0.3, 0.25, 0.2, 0.15, 0.1),
                                  # (the geometry rescue observes the rows of the
                                  # refinement below: refine_row_step)
                                  "row_step": 6,
                                  # residuals in row spacings, but of at least 32 px:
                                  # cross-validated (docs/rows.md, "spacing-floor")
                                  "spacing_floor": 32.0},
                # free per-row lines pulled towards the joint ones, and retries for dense
                # rows at half and a third of the row distance (docs/rows.md, "straight-free")
                "row_relax": 3.0, "retry_below": 0.15, "retry_scale": (0.5, 1 / 3),
                # speed: at most 350 points to cluster, the refinement on every 6th image
                # row (docs/rows.md, "fast8s"), one pass of the free lines (docs/rows.md,
                # "speed13": -0.0008 CRDA on crbd-dev, within the noise of settings that
                # should not matter; the stress test's failures unchanged)
                "max_points": 350, "refine_row_step": 6, "relax_fractions": (0.1,),
                # frames whose clusters lock onto another row family (dense rows): the
                # image's own geometry rows when the plants follow them 1.5 times better
                # (rows.camera.take_over_geometry; docs/rows.md, "takeover10")
                "geometry_takeover": 1.5},
    "carolif-curved": {"min_cluster_size": 50, "curved": True, "refine": True, "min_exg": 0.03,
                       "subsample": "grid", "hypotheses": 3, "geometry_fallback": True,
                       "perspective": True, "alias_check": True,
                       "retry_below": 0.1,
                       # speed: seeds 1 and 2 only where seed 0 is not settled, a seed
                       # equal to an earlier one not refined again, a coarse-to-fine bend
                       # search (docs/rows.md, "curved-speed")
                       "stop_moved": 0.15, "stop_confidence": 0.4, "same_rows": 0.02,
                       "stop_on_same": True, "bend_stride": (4, 2),
                       # the camera-variant stress test (docs/rows.md, "generalise"): no change
                       # on crbd-dev itself, rows that cross or diverge no longer win elsewhere
                       "plausible_selection": True,
                       # cameras we did not tune on (docs/rows.md, "camera"): frames whose
                       # rows the plants hardly follow are looked at again through the
                       # image's own top view (rows.camera.retry_geometry)
                       "geometry_retry_below": 0.15, "geometry_retry_sides": 1.3,
                       # and, last, the image's own geometry rows (docs/rows.md, "takeover10")
                       "geometry_takeover": 1.5},
    "cluster-lsq": {"min_cluster_size": 50},
    "hough": {},
    "sliding": {"window": 20},
    "tmgem": {},
}


def make_detector(method: str, **overrides):
    """The detector of ``method`` (one of :data:`METHODS` except 'tmgem') with CRBD settings.

    ``overrides`` replace entries of :data:`CRBD_SETTINGS` / :data:`METHOD_SETTINGS` (e.g. the
    output of :func:`settings_for_camera`).  Only ``min_cluster_size`` is dropped for the
    detectors without clusters (Hough, sliding windows); any other key the detector does
    not take raises its ``TypeError``.

    Parameters
    ----------
    method : {'carolif', 'carolif-curved', 'hough', 'sliding', 'cluster-lsq'}
        The method.
    **overrides : dict
        Constructor parameters replacing the CRBD settings.

    Returns
    -------
    Carolif, HoughRows, SlidingWindowRows or ClusterLSQRows
        The configured detector.

    Raises
    ------
    ValueError
        If ``method`` is unknown (or, from the detector, a setting is out of range).
    TypeError
        If an override is not a parameter of the detector.
    """
    from agbot_lite.rows.baselines import ClusterLSQRows, HoughRows, SlidingWindowRows
    from agbot_lite.rows.carolif import Carolif

    classes = {
        "carolif": Carolif,
        "carolif-curved": Carolif,
        "hough": HoughRows,
        "sliding": SlidingWindowRows,
        "cluster-lsq": ClusterLSQRows,
    }
    if method not in classes:
        raise ValueError(f"unknown method {method!r}; choose from {', '.join(classes)}")
    settings = {**CRBD_SETTINGS, **METHOD_SETTINGS[method], **overrides}
    if classes[method] in (HoughRows, SlidingWindowRows):
        settings.pop("min_cluster_size", None)
    return classes[method](**settings)


@dataclass(frozen=True)
class ImageScore:
    """Scores of one method on one image.

    Parameters
    ----------
    name : str
        The image's name (file stem).
    method : str
        The method (:data:`METHODS`).
    crda : float
        Crop-row detection accuracy of the three rows, in [0, 1].
    iou : float
        Row-area intersection over union (:func:`agbot_lite.rows.evaluate.row_iou`), [0, 1].
    ms : float
        Wall time of ``detect``, milliseconds (NaN for 'tmgem').
    n_rows : int
        Rows the detector found (3 for 'tmgem').
    """

    name: str
    method: str
    crda: float
    iou: float
    ms: float
    n_rows: int


@dataclass(frozen=True)
class MethodSummary:
    """Mean/median over the images a method was scored on.

    Parameters
    ----------
    method : str
        The method.
    n_images : int
        Images scored.
    mean_crda, median_crda : float
        Mean / median CRDA over the images.
    mean_iou : float
        Mean row IoU.
    median_ms : float
        Median ``detect`` time, milliseconds.
    """

    method: str
    n_images: int
    mean_crda: float
    median_crda: float
    mean_iou: float
    median_ms: float


def summarize(scores: Iterable[ImageScore]) -> list[MethodSummary]:
    """One :class:`MethodSummary` per method, in order of first appearance.

    Parameters
    ----------
    scores : iterable of ImageScore
        Per-image scores (:func:`evaluate_folder`).

    Returns
    -------
    list of MethodSummary
    """
    by_method: dict[str, list[ImageScore]] = {}
    for s in scores:
        by_method.setdefault(s.method, []).append(s)
    out = []
    for method, items in by_method.items():
        c = np.array([s.crda for s in items])
        ms = np.array([s.ms for s in items])
        out.append(MethodSummary(
            method, len(items), float(c.mean()), float(np.median(c)),
            float(np.mean([s.iou for s in items])),
            float(np.median(ms)) if np.isfinite(ms).any() else float("nan"),
        ))
    return out


def unsuited_to_crbd(image: np.ndarray) -> str:
    """Why the fixed CRBD settings do not suit ``image``, or "" when they do.

    The settings' top view and row distance are pixels of a 320x240 frame
    (:data:`CRBD_FRAME`: a 640x480 image scored CRDA 0.1), and every method sees plants by
    their excess green, which is 0 everywhere in an image without colour.

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, 3) uint8 RGB image.

    Returns
    -------
    str
        The reason, naming the size or the missing colour; "" for a 320x240 colour frame.
    """
    if image.shape[:2] != CRBD_FRAME:
        return (f"is {image.shape[1]}x{image.shape[0]} pixels, but the settings are for "
                f"{CRBD_FRAME[1]}x{CRBD_FRAME[0]} CRBD frames; pass --calibrate for another "
                "camera")
    if (image[..., 0] == image[..., 1]).all() and (image[..., 1] == image[..., 2]).all():
        return ("has no colour (R = G = B): excess green is 0 everywhere, so no method can see "
                "a plant")
    return ""


def _score_item(item: CRBDItem, methods: list[str], detectors: dict, variant=None,
                check_frame: bool = False):
    """Scores of every method on one image (seen through ``variant``'s camera, if given),
    its columns per method, whether a .tmg result was missing, and (``check_frame``)
    :func:`unsuited_to_crbd` of the image as read, else "" (one unit of work for joblib: no
    shared state, no file written)."""
    from agbot_lite.datasets.crbd import read_tmg

    image = item.load_image()
    unsuited = unsuited_to_crbd(image) if check_frame else ""
    truth = item.load_truth(image.shape)
    if variant is not None:
        variant = _variant_for(variant, image.shape)
        image, truth = apply_variant(image, truth, variant)
    scores, columns, missing = [], {}, False
    for m in methods:
        if m == "tmgem":
            if item.tmg_path is None:
                missing = True
                continue
            cols, ms, n = read_tmg(item.tmg_path, truth.height), float("nan"), 3
            if variant is not None:  # the published rows carried into the variant's frame
                cols = transform_columns(cols, variant)
        else:
            t0 = time.perf_counter()
            result = detectors[m].detect(image)
            ms = (time.perf_counter() - t0) * 1e3
            cols = rows_to_columns(result.rows, *result.image_shape)
            n = len(result.rows)
        columns[m] = cols
        scores.append(ImageScore(item.name, m, crda(cols, truth), row_iou(cols, truth).score,
                                 ms, n))
    return scores, columns, missing, unsuited


def _variant_for(variant, shape: tuple[int, ...]):
    """``variant`` for an image of ``shape``: a stress-test name is built for that frame
    size (its zoom centre, mirror axis ...), a :class:`~agbot_lite.rows.variants.Variant`
    is used as given."""
    return variant_by_name(variant, shape[0], shape[1]) if isinstance(variant, str) else variant


def check_inputs(
    images: str | Path,
    gt: str | Path | None = None,
    methods: Iterable[str] = ("carolif",),
    *,
    tmgem: str | Path | None = None,
    variant: Variant | str | None = None,
) -> None:
    """Check the arguments and read every input :func:`evaluate_folder` will score, before
    anything is scored.

    The methods and the variant are checked first, then that 'tmgem' has results; then
    each image with ground truth is decoded, its ``.crp`` read (and moved by ``variant``, if
    given) and, for 'tmgem', its ``.tmg`` read.  A bad file then stops a run with its one
    error before any detector has run and before any ``.tmg`` is written, instead of after
    part of a long folder.  :func:`evaluate_folder` calls this first (unless told the caller
    did), and ``crbd-eval`` calls it before it prints its settings or creates a folder.

    Parameters
    ----------
    images : str or Path
        The image folder, or the dataset folder holding ``images/``.
    gt : str or Path or None, default=None
        The ``.crp`` folder; None as in :func:`agbot_lite.datasets.crbd.iter_crbd`.
    methods : iterable of str, default=("carolif",)
        Names from :data:`METHODS`.
    tmgem : str or Path or None, default=None
        Folder of TMGEM's published ``.tmg`` results (read only for method 'tmgem').
    variant : Variant or str or None, default=None
        A camera variant or a stress-test variant's name; None = the images as they are.

    Raises
    ------
    ValueError
        An unknown method or variant name; an image, ``.crp`` or ``.tmg`` that cannot be
        read (the error names the file, a bad ``.crp`` or ``.tmg`` line also its line); an
        image the variant leaves without ground truth.
    TypeError
        If ``variant`` is neither a Variant, a name nor None.
    FileNotFoundError
        A missing file or a folder without images; method 'tmgem' without any ``.tmg``
        result.
    """
    methods = list(methods)
    _check_arguments(methods, variant)
    items = list(iter_crbd(images, gt, tmgem))
    _check_tmgem_results(items, methods, images, tmgem)
    _read_items(items, methods, variant)


def _check_arguments(methods: list[str], variant) -> None:
    """The method names and the variant, before any file is read."""
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    if isinstance(variant, str):
        variant_by_name(variant)  # an unknown name fails here, before anything is read
    elif variant is not None and not isinstance(variant, Variant):
        raise TypeError(f"variant must be a Variant, a variant name or None, got "
                        f"{type(variant).__name__}")


def _check_tmgem_results(items: list[CRBDItem], methods: list[str], images, tmgem) -> None:
    """Method 'tmgem' needs at least one ``.tmg`` result among the images with truth."""
    with_truth = [i for i in items if i.gt_path is not None]  # none: "no ground truth" later
    if "tmgem" in methods and with_truth and all(i.tmg_path is None for i in with_truth):
        if tmgem is None:
            raise FileNotFoundError("method 'tmgem' needs its .tmg results: pass --tmgem DIR")
        # (an empty folder skipped every image, then blamed the ground truth)
        raise FileNotFoundError(f"no .tmg results in {tmgem} for the images in {images}")


def _read_items(items: list[CRBDItem], methods: list[str], variant=None) -> None:
    """Decode each image with ground truth, read its ``.crp`` (moved by ``variant``) and,
    for 'tmgem', its ``.tmg``; the first failure raises, naming its file."""
    from agbot_lite.datasets.crbd import read_tmg

    for item in items:
        if item.gt_path is None:
            continue
        shape = item.load_image().shape  # (its error names the image file)
        truth = item.load_truth(shape)  # (its errors name the .crp file and line)
        if variant is not None:
            try:
                transform_truth(truth, _variant_for(variant, shape))
            except ValueError as err:
                raise ValueError(f"{item.image_path.name}: {err}") from None
        if "tmgem" in methods and item.tmg_path is not None:
            read_tmg(item.tmg_path, truth.height)


def evaluate_folder(
    images: str | Path,
    gt: str | Path | None = None,
    methods: Iterable[str] = ("carolif",),
    *,
    tmgem: str | Path | None = None,
    save_tmg: str | Path | None = None,
    overwrite: bool = False,
    progress: Callable | None = None,
    on_missing: Callable[[CRBDItem], None] | None = None,
    on_unsuited: Callable[[CRBDItem, str], None] | None = None,
    settings: dict | None = None,
    n_jobs: int = 1,
    variant: Variant | str | None = None,
    validate: bool = True,
) -> list[ImageScore]:
    """Score ``methods`` on every image of a CRBD-format folder.

    Images without a ``.crp`` are passed to ``on_missing`` and skipped.  ``save_tmg``
    writes every image's three rows per method to ``<save_tmg>/<method>/<name>.tmg``; a
    folder already holding ``.tmg`` files raises FileExistsError unless ``overwrite``.
    ``progress`` wraps the item list (e.g. ``tqdm``).  ``settings`` override the CRBD
    settings of every detector (the same for every image), e.g. :func:`calibrate_folder`.
    ``n_jobs`` images are scored at once by :class:`joblib.Parallel` (1: in this process;
    -1: every core; the active ``joblib.parallel_config`` backend, e.g. dask or ray, is
    used); the scores do not depend on it, only ``ms`` does (processes share the cores).
    ``variant`` (a :class:`~agbot_lite.rows.variants.Variant` or the name of one of
    :func:`~agbot_lite.rows.variants.stress_variants`) scores every image as seen by that
    camera, its ground truth moved with it (the camera-variant stress test); a name is built
    for each image's own size, a ``Variant`` is applied as given.  Every image's truth is
    moved before the first image is scored, so an image the variant leaves without ground
    truth stops the run with a ValueError naming it, before any ``.tmg`` is written (so does
    any unreadable image, ``.crp`` or TMGEM ``.tmg``: all are read before the first image is
    scored, :func:`check_inputs`);
    ``save_tmg`` then holds rows in the variant's frame.  'tmgem' has no run on a variant:
    its published rows are carried into the variant's frame (:func:`~agbot_lite.rows.variants.
    transform_columns`), what a detector that sees every camera alike would score.

    Parameters
    ----------
    images : str or Path
        The image folder, or the dataset folder holding ``images/``.
    gt : str or Path or None, default=None
        The ``.crp`` folder; None as in :func:`agbot_lite.datasets.crbd.iter_crbd`.
    methods : iterable of str, default=("carolif",)
        Methods of :data:`METHODS`.
    tmgem : str or Path or None, default=None
        Folder of TMGEM's published ``.tmg`` results (for method 'tmgem').
    save_tmg : str or Path or None, default=None
        Output folder of the ``.tmg`` rows, or None.
    overwrite : bool, default=False
        Replace ``.tmg`` files already in ``save_tmg``.
    progress : callable or None, default=None
        Wraps the list of images, e.g. ``tqdm.tqdm``.
    on_missing : callable or None, default=None
        Called with each image without ground truth (or without its ``.tmg``).
    on_unsuited : callable or None, default=None
        Called with each scored image the fixed CRBD settings do not suit and the reason
        (:func:`unsuited_to_crbd`, checked on the image already read for scoring); None:
        not checked (e.g. with ``settings`` from :func:`calibrate_folder`).
    settings : dict or None, default=None
        Constructor parameters overriding every detector's CRBD settings.
    n_jobs : int, default=1
        Images scored at once (joblib).
    variant : Variant or str or None, default=None
        A camera variant or a stress-test variant's name; None = the images as they are.
    validate : bool, default=True
        Read every input before the first image is scored (:func:`check_inputs`); False
        when the caller has just done so (``crbd-eval``, and its runs of further seeds).

    Returns
    -------
    list of ImageScore
        One per (image with ground truth, method), images in folder order.

    Raises
    ------
    ValueError
        For an unknown method or variant name, an image, ``.crp`` or ``.tmg`` that cannot
        be read, or an image the variant leaves without ground truth.
    TypeError
        If ``variant`` is neither a Variant, a name nor None.
    FileExistsError
        If ``save_tmg`` holds ``.tmg`` files and not ``overwrite``.
    FileNotFoundError
        For method 'tmgem' without any ``.tmg`` result (none in ``tmgem``), or a missing
        image or ``.crp`` file.
    """
    from joblib import Parallel, delayed

    methods = list(methods)
    _check_arguments(methods, variant)
    if save_tmg is not None:  # before any scoring: nothing is replaced unasked
        check_tmg_folder(save_tmg, overwrite=overwrite)
    # the detectors first: a bad setting fails before any file is read
    detectors = {m: make_detector(m, **(settings or {})) for m in methods if m != "tmgem"}
    items = list(iter_crbd(images, gt, tmgem))
    _check_tmgem_results(items, methods, images, tmgem)
    if validate:  # (check_inputs)
        _read_items(items, methods, variant)
    scored = []
    for item in items:
        if item.gt_path is None:
            if on_missing is not None:
                on_missing(item)
        else:
            scored.append(item)
    check = on_unsuited is not None
    tasks = (delayed(_score_item)(item, methods, detectors, variant, check)
             for item in (progress(scored) if progress else scored))
    scores: list[ImageScore] = []
    results = Parallel(n_jobs=n_jobs, return_as="generator")(tasks)
    for item, (item_scores, columns, missing, unsuited) in zip(scored, results, strict=True):
        if missing and on_missing is not None:
            on_missing(item)
        if unsuited:
            on_unsuited(item, unsuited)
        if save_tmg is not None:
            for m, cols in columns.items():
                folder = Path(save_tmg) / m
                folder.mkdir(parents=True, exist_ok=True)
                write_tmg(cols, folder / f"{item.name}.tmg")  # (NaN: -1)
        scores += item_scores
    return scores


def scores_to_json(scores: list[ImageScore], settings: dict) -> dict:
    """JSON-ready dict: settings, per-method summary and per-image scores.

    Parameters
    ----------
    scores : list of ImageScore
        Per-image scores.
    settings : dict
        The settings used, stored as given (must be JSON-serialisable for ``json.dump``).

    Returns
    -------
    dict
        ``{"settings": ..., "summary": [...], "images": [...]}``, the dataclasses as dicts;
        a NaN (tmgem's ``ms`` and ``median_ms``) is None, JSON's null.
    """
    def record(item) -> dict:  # json.dumps wrote bare NaN, which is not JSON
        return {k: None if isinstance(v, float) and not np.isfinite(v) else v
                for k, v in asdict(item).items()}

    return {
        "settings": settings,
        "summary": [record(s) for s in summarize(scores)],
        "images": [record(s) for s in scores],
    }


def check_tmg_folder(folder: str | Path, *, overwrite: bool = False,
                     option: str = "save_tmg") -> None:
    """Refuse a ``save_tmg`` folder that already holds ``.tmg`` files, unless ``overwrite``.

    Looks in ``folder`` and its method folders (``<folder>/<method>/*.tmg``): results of an
    earlier run are never replaced silently.  The FileExistsError names ``option`` and the
    first files found.

    Parameters
    ----------
    folder : str or Path
        The output folder (need not exist).
    overwrite : bool, default=False
        Allow replacing; then nothing is checked.
    option : str, default='save_tmg'
        The option's name in the message (``"--save-tmg"`` for the command line).

    Raises
    ------
    FileExistsError
        If ``folder`` or a subfolder holds ``.tmg`` files and not ``overwrite``.
    """
    out = Path(folder)
    if overwrite or not out.is_dir():
        return
    held = sorted(p.relative_to(out).as_posix() for p in [*out.glob("*.tmg"), *out.glob("*/*.tmg")])
    if held:
        more = f" and {len(held) - 3} more" if len(held) > 3 else ""
        flag = "--overwrite" if option.startswith("--") else "overwrite=True"  # command or API
        raise FileExistsError(
            f"{option} {out} already holds .tmg files ({', '.join(held[:3])}{more}); "
            f"pass {flag} to replace them, or choose another folder")


def settings_for_camera(
    truth,
    *,
    top_view_size: tuple[int, int] = (160, 120),
    rows_each_side: float = 1.6,
    top_fraction: float = 0.0,
) -> dict:
    """CAROLIF settings for a fixed, known camera pose: boundary points and row distance.

    The thesis picks its four boundary points by hand for its camera (fig. 3.2(c)); with a
    ground truth of one frame (``CropRowTruth``, e.g. a synthetic frame's or a calibration
    image's) we place them on the lines ``rows_each_side`` row spacings left and right of
    the central row, at the image row ``top_fraction`` of the way down the ground-truth rows
    and at the bottom row.  In the top view the rows are then parallel, vertical and
    ``(width - 1) / (2 rows_each_side)`` pixels apart.  Points may fall outside the image
    (the warp fills those parts with black, which segments as soil).

    Parameters
    ----------
    truth : CropRowTruth
        Ground truth of one frame of the camera (``.crp`` form).
    top_view_size : tuple of int, default=(160, 120)
        (width, height) of the top view, pixels.
    rows_each_side : float, default=1.6
        Distance of the quad's sides from the central row, row spacings.
    top_fraction : float, default=0.0
        Where the quad's top edge lies, as a fraction of the way down the ground-truth rows
        (0 = their top image row), in [0, 1).

    Returns
    -------
    dict
        ``boundary_points`` (4 (x, y) lists, pixels), ``top_view_size`` and
        ``row_distance`` (working pixels): keyword arguments of
        :class:`~agbot_lite.rows.carolif.Carolif`.

    Raises
    ------
    ValueError
        ``top_fraction`` outside [0, 1) (the quad needs a top edge above its bottom one).
    """
    if not 0 <= top_fraction < 1:
        raise ValueError(f"top_fraction must be in [0, 1) (a fraction of the way down the "
                         f"ground-truth rows), got {top_fraction!r}")
    rows = truth.rows
    top = int(rows[int(top_fraction * (len(rows) - 1))])
    bottom = truth.height - 1
    k = np.array([-rows_each_side, rows_each_side])
    cols = truth.columns(k)
    t, b = top - truth.first_row, bottom - truth.first_row
    points = [[cols[t, 0], top], [cols[t, 1], top], [cols[b, 1], bottom], [cols[b, 0], bottom]]
    width = top_view_size[0]
    return {
        "boundary_points": np.round(np.array(points), 2).tolist(),
        "top_view_size": tuple(top_view_size),
        "row_distance": float((width - 1) / (2 * rows_each_side)),
    }


def calibrate_folder(images: str | Path, gt: str | Path | None = None,
                     min_cluster_size: int = 150) -> dict:
    """Settings for a folder from one fixed camera: :func:`settings_for_camera` of the first
    image that has ground truth (like choosing boundary points once for a robot's camera),
    plus ``min_cluster_size``.  Used by ``crbd-eval --calibrate`` for synthetic folders.

    Parameters
    ----------
    images : str or Path
        The image folder (as :func:`evaluate_folder`).
    gt : str or Path or None, default=None
        The ``.crp`` folder (as :func:`evaluate_folder`).
    min_cluster_size : int, default=150
        Added to the settings (working pixels).

    Returns
    -------
    dict
        :func:`settings_for_camera` plus ``min_cluster_size``.

    Raises
    ------
    FileNotFoundError
        If no image of the folder has ground truth.
    """
    for item in iter_crbd(images, gt):
        if item.gt_path is not None:
            out = settings_for_camera(item.load_truth())
            out["min_cluster_size"] = min_cluster_size
            return out
    raise FileNotFoundError(f"no image in {images} has ground truth to calibrate from")


@dataclass(frozen=True)
class CrossValidation:
    """Result of :func:`cross_validate`.

    Parameters
    ----------
    cv_mean : float
        Mean over all images of the held-out scores: each image scored with the setting
        chosen on the other folds (seed-averaged scores).
    in_sample_mean : float
        Mean of the setting that is best on all images (the optimistic, tuned-on-test number).
    in_sample_setting : str
        That setting.
    chosen : tuple of str
        The setting chosen in each fold.
    per_image : numpy.ndarray
        (n_images,) held-out seed-averaged score of every image.
    below : int
        Images whose held-out score is below ``threshold``.
    """

    cv_mean: float
    in_sample_mean: float
    in_sample_setting: str
    chosen: tuple[str, ...]
    per_image: np.ndarray
    below: int


def cross_validate(
    scores: dict[str, np.ndarray],
    n_folds: int = 5,
    *,
    random_state: int = 0,
    threshold: float = 0.5,
    groups: np.ndarray | list | None = None,
) -> CrossValidation:
    """Honest tuning: choose a setting on ``n_folds - 1`` folds, score it on the last one.

    Parameters
    ----------
    scores : dict of str to numpy.ndarray
        Per-image scores of every candidate setting, each (n_images,) or (n_seeds,
        n_images) (e.g. CRDA of several RANSAC seeds); seeds are averaged per image first.
        The same images in the same order for every setting.
    n_folds : int, default=5
        Folds of the images (``sklearn.model_selection.KFold``, shuffled).
    random_state : int, default=0
        Seed of the fold assignment.
    threshold : float, default=0.5
        Score below which an image counts in :attr:`CrossValidation.below`.
    groups : array-like of shape (n_images,) or None, default=None
        A label per score column; columns of one label always fall in the same fold
        (``sklearn.model_selection.GroupKFold``, shuffled with ``random_state``), e.g. the
        image a camera variant was made from, so that no fold is chosen on another camera's
        view of the images it is scored on.  With ``n_folds`` equal to the number of labels
        every fold is one label: leave-one-group-out (e.g. labels = the variant's name:
        choose on the other cameras, score the one held out).  ``n_folds`` is then at most
        the number of distinct labels.  None (default): every column its own group
        (``KFold``, shuffled; the folds of earlier runs).

    Returns
    -------
    CrossValidation
        Held-out and in-sample means; the gap between them is the optimism of tuning on
        the images one reports on.

    Raises
    ------
    ValueError
        Without scores, for non-finite or unequal-length scores, ``groups`` of the wrong
        shape, or ``n_folds`` outside [2, number of images or groups].
    """
    from sklearn.model_selection import GroupKFold, KFold

    if not scores:
        raise ValueError("cross_validate needs at least one setting's scores")
    names = list(scores)
    table = np.array([np.atleast_2d(np.asarray(scores[n], dtype=float)).mean(axis=0)
                      for n in names])  # (n_settings, n_images)
    if table.ndim != 2 or not np.all(np.isfinite(table)):
        raise ValueError("scores must be finite arrays of the same number of images")
    n_images = table.shape[1]
    if groups is None:
        n_groups = n_images
        splitter = KFold(n_folds, shuffle=True, random_state=random_state) \
            if 2 <= n_folds <= n_images else None
    else:
        groups = np.asarray(groups)
        if groups.shape != (n_images,):
            raise ValueError(f"groups must hold one label per image ({n_images},), got shape "
                             f"{groups.shape}")
        n_groups = len(np.unique(groups))
        splitter = GroupKFold(n_folds, shuffle=True, random_state=random_state) \
            if 2 <= n_folds <= n_groups else None
    if splitter is None:
        what = "images" if groups is None else "groups"
        raise ValueError(f"n_folds must be in [2, {n_groups}] (the number of {what}), "
                         f"got {n_folds}")
    held_out = np.zeros(n_images)
    chosen = []
    folds = splitter.split(np.arange(n_images), groups=groups)
    for train, test in folds:
        best = int(np.argmax(table[:, train].mean(axis=1)))  # first best on ties
        chosen.append(names[best])
        held_out[test] = table[best, test]
    best_all = int(np.argmax(table.mean(axis=1)))
    return CrossValidation(float(held_out.mean()), float(table[best_all].mean()),
                           names[best_all], tuple(chosen), held_out,
                           int((held_out < threshold).sum()))


@dataclass(frozen=True)
class VariantScore:
    """One method on one camera variant of a folder (:func:`stress_test`).

    Parameters
    ----------
    variant : str
        The variant's name ("original" for the images as they are).
    method : str
        The method.
    mean_crda : float
        Mean over the images of the seed-averaged CRDA.
    below : int
        Images whose seed-averaged CRDA is below 0.5.
    names : tuple of str
        The images, in the order of ``per_image``.
    per_image : numpy.ndarray
        (n_images,) seed-averaged CRDA per image.
    """

    variant: str
    method: str
    mean_crda: float
    below: int
    names: tuple[str, ...]
    per_image: np.ndarray


def stress_test(
    images: str | Path,
    gt: str | Path | None = None,
    methods: Iterable[str] = ("carolif", "carolif-curved"),
    *,
    variants: Iterable[Variant | str] | None = None,
    seeds: Iterable[int] = (0, 10, 20),
    tmgem: str | Path | None = None,
    n_jobs: int = 1,
) -> list[VariantScore]:
    """The camera-variant stress test: ``methods`` on the images as they are and on every
    variant, per-image CRDA averaged over the RANSAC seeds (docs/rows.md, "generalise").

    Takes ``(1 + len(variants)) * len(seeds)`` runs of every seeded detector over the
    folder; variants and seeds are checked before the first run.

    Parameters
    ----------
    images : str or Path
        As in :func:`evaluate_folder`.
    gt : str or Path or None, default=None
        As in :func:`evaluate_folder`.
    methods : iterable of str, default=("carolif", "carolif-curved")
        Methods of :data:`METHODS`.
    variants : list of Variant or str, or None, default=None
        The variants (objects or names of :func:`~agbot_lite.rows.variants.stress_variants`);
        None: all of :func:`~agbot_lite.rows.variants.stress_variants`.
    seeds : iterable of int, default=(0, 10, 20)
        ``random_state`` of the methods in :data:`SEEDED_METHODS` (integers >= 0); the
        other methods are scored once.
    tmgem : str or Path or None, default=None
        As in :func:`evaluate_folder` ('tmgem' is scored with its published rows carried
        into each variant's frame).
    n_jobs : int, default=1
        As in :func:`evaluate_folder`.

    Returns
    -------
    list of VariantScore
        One per (variant, method), the original images first.

    Raises
    ------
    ValueError
        For bad ``seeds``, an unknown variant name or method (as :func:`evaluate_folder`).
    TypeError
        If ``variants`` is a single Variant or name, or holds anything else.
    """
    seeds = list(seeds)
    if not seeds or not all(isinstance(s, int | np.integer) and not isinstance(s, bool)
                            and s >= 0 for s in seeds):
        raise ValueError(f"seeds must be a non-empty list of integers >= 0, got {seeds!r}")
    seeds = [int(s) for s in seeds]
    if isinstance(variants, str | Variant):
        raise TypeError(f"variants must be a list of Variants or variant names, got one: "
                        f"{variants!r}; pass [{variants!r}]")
    variants = list(stress_variants() if variants is None else variants)
    for v in variants:  # all checked before the first run
        if isinstance(v, str):
            variant_by_name(v)
        elif not isinstance(v, Variant):
            raise TypeError(f"variants must hold Variants or variant names, got "
                            f"{type(v).__name__}")
    methods = list(methods)
    conditions = [None, *variants]
    out = []
    for variant in conditions:
        per_method: dict[str, list[dict[str, float]]] = {m: [] for m in methods}
        seeded = [m for m in methods if m in SEEDED_METHODS]
        runs = [(seeded, {"random_state": seed}) for seed in seeds] if seeded else []
        unseeded = [m for m in methods if m not in SEEDED_METHODS]
        if unseeded:  # no RANSAC: one run
            runs.append((unseeded, None))
        for run, settings in runs:
            scores = evaluate_folder(images, gt, run, tmgem=tmgem, n_jobs=n_jobs,
                                     settings=settings, variant=variant)
            for m in run:
                per_method[m].append({s.name: s.crda for s in scores if s.method == m})
        for m in methods:
            names = tuple(per_method[m][0])
            table = np.array([[run[n] for n in names] for run in per_method[m]]).mean(axis=0)
            name = "original" if variant is None else getattr(variant, "name", str(variant))
            out.append(VariantScore(name, m, float(table.mean()), int((table < 0.5).sum()),
                                    names, table))
    return out
