"""The comparison methods of thesis §3.4, with CAROLIF's interface (``detect(image)``).

All three share CAROLIF's step 1 (ROI or top view, ExG + Otsu + morphology) so that only
the row-finding idea differs:

:class:`HoughRows`
    Canny edges of the mask, ``cv2.HoughLines`` voting, then the two filters the thesis
    adds: lines outside the slope window are dropped, and lines closer than the row distance
    to a stronger one are near-duplicates (OpenCV returns lines by decreasing votes); the
    strongest line and its duplicates within a third of the row distance are averaged, so
    the two edges of one plant row give its centre line.
:class:`SlidingWindowRows`
    Start positions from peaks of the mask's column histogram in the bottom band, then a
    ``window`` x ``window`` box slides upwards re-centring on the plant pixels it contains;
    a least-squares line through each row's window centres.
:class:`ClusterLSQRows`
    CAROLIF's clustering and row-distance check, then an ordinary least-squares line per
    cluster instead of RANSAC (so weed pixels stuck to a cluster pull the line).

TMGEM (Vidović et al. 2016) is not reimplemented; :class:`TmgemResults` reads its published
per-image results (``.tmg`` files) so it can sit in the same tables.
"""

from __future__ import annotations

import inspect
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from agbot_lite.datasets.crbd import read_tmg
from agbot_lite.rows.base import Detection, RowCurve, sort_rows
from agbot_lite.rows.carolif import Carolif
from agbot_lite.rows.cluster_rows import ransac_row
from agbot_lite.rows.frontend import (
    FRONT_END_RULES,
    check_params,
    number,
    rows_to_image,
    segment_mask,
    working_view,
)
from agbot_lite.vision.checks import to_rgb
from agbot_lite.vision.vegetation import MIN_EXG


@dataclass(frozen=True)
class BaselineResult(Detection):
    """A baseline's output: rows in image coordinates plus its working-view intermediates.

    ``work_rows`` are in working (ROI / top-view) pixels; ``points`` are the (x, y) working
    pixels the method fitted to (window centres, edge pixels, ...), one array per row.

    Parameters
    ----------
    rows : tuple of RowCurve
        Rows in input-image pixels, left to right at the bottom image row.
    image_shape : tuple of int
        (height, width) of the input image, pixels.
    timings : dict of str to float, default={}
        Milliseconds of ``"segment"``, the method's own step (``"hough"``, ``"windows"``)
        and ``"map"`` (back to image coordinates).
    mask : numpy.ndarray or None, default=None
        (h, w) uint8 0/255 vegetation mask of the working view.
    work_image : numpy.ndarray or None, default=None
        The cropped / warped colour image, (h, w, 3) uint8 RGB.
    homography : numpy.ndarray or None, default=None
        (3, 3) map from input-image pixels to working pixels.
    work_rows : tuple of RowCurve, default=()
        Rows in working pixels, left to right at the working image's bottom row.
    points : tuple of numpy.ndarray, default=()
        (n_i, 2) (x, y) working pixels fitted, one array per row (:class:`HoughRows`: one
        array, every edge pixel).
    """

    work_image: np.ndarray | None = None
    homography: np.ndarray | None = None
    work_rows: tuple[RowCurve, ...] = ()
    points: tuple[np.ndarray, ...] = ()


class _Front:
    """Shared step 1 and parameter handling of the baselines.

    Subclasses store their own parameters after calling ``__init__`` and then validate all of
    them at once with :func:`~agbot_lite.rows.frontend.check_params` and their ``RULES``.
    """

    RULES = FRONT_END_RULES

    def __init__(
        self,
        roi=None,
        boundary_points=None,
        top_view_size=(160, 120),
        *,
        row_distance: float = 25.0,
        slope_window: tuple[float, float] = (70.0, 110.0),
        min_exg: float = MIN_EXG,
    ):
        self.roi = roi
        self.boundary_points = boundary_points
        self.top_view_size = top_view_size
        self.row_distance = row_distance
        self.slope_window = slope_window
        self.min_exg = min_exg

    def get_params(self) -> dict:
        return {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v)
                for k, v in vars(self).items() if not k.startswith("_")}

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({params})"

    def _front(self, image, order):
        t0 = time.perf_counter()
        rgb = to_rgb(image, order)
        work, homography = working_view(rgb, self.roi, self.boundary_points, self.top_view_size)
        mask = segment_mask(work, self.min_exg)
        return rgb, work, homography, mask, {"segment": (time.perf_counter() - t0) * 1e3}

    def _slope_ok(self, row: RowCurve) -> bool:
        return self.slope_window[0] <= row.angle_deg() <= self.slope_window[1]

    def _result(self, rgb, work, homography, mask, rows, points, timings):
        t = time.perf_counter()
        image_rows = rows_to_image(list(rows), homography)
        timings["map"] = (time.perf_counter() - t) * 1e3
        return BaselineResult(
            rows=sort_rows(image_rows, float(rgb.shape[0] - 1)),
            image_shape=rgb.shape[:2],
            timings=timings,
            mask=mask,
            work_image=work,
            homography=homography,
            work_rows=sort_rows(list(rows), float(work.shape[0] - 1)),
            points=tuple(points),
        )


class HoughRows(_Front):
    """Hough-transform rows (thesis §3.4, first method).

    Parameters
    ----------
    roi : tuple of int or None, default=None
        (x0, y0, x1, y1) pixels of the input image to work in (``x1``, ``y1`` exclusive);
        None = the whole image.  Ignored when ``boundary_points`` are given.
    boundary_points : array_like of float or None, default=None
        Four (x, y) input-image points, shape (4, 2): top-left, top-right, bottom-right,
        bottom-left of a ground quadrilateral warped to a ``top_view_size`` rectangle
        (as :class:`~agbot_lite.rows.carolif.Carolif`); None = no warp.
    top_view_size : tuple of int, default=(160, 120)
        (width, height) of the top view, pixels (at least 4 each).
    row_distance : float, default=25.0
        Expected distance between adjacent rows, working pixels.
    slope_window : tuple of float, default=(70.0, 110.0)
        (lo, hi) allowed row angle to the horizontal, degrees in working coordinates,
        ``0 <= lo < hi <= 180``.
    min_exg : float, default=MIN_EXG
        Floor on the segmentation threshold, ExG units in [-1, 2]
        (:func:`agbot_lite.rows.frontend.segment_mask`).
    threshold : int or None, default=None
        Minimum accumulator votes for ``cv2.HoughLines`` (the thesis's unintuitive knob);
        None = a fifth of the working image's height, at least 10.
    max_rows : int, default=6
        Keep at most this many rows (groups of near-duplicate lines), the strongest first.
    canny : tuple of int, default=(50, 150)
        (low, high) thresholds of ``cv2.Canny`` on the binary mask, in [0, 255].

    Raises
    ------
    ValueError
        A parameter out of its range (one message naming it,
        :func:`~agbot_lite.rows.frontend.check_params`).
    """

    RULES = {
        **FRONT_END_RULES,
        "threshold": number(1, integer=True, optional=True, unit="votes"),
        "max_rows": number(1, integer=True),
        "canny": lambda v: None if isinstance(v, tuple | list) and len(v) == 2 and all(
            number(0, 255)(t) is None for t in v) else "two thresholds (low, high) in [0, 255]",
    }

    def __init__(self, roi=None, boundary_points=None, top_view_size=(160, 120), *,
                 row_distance: float = 25.0, slope_window=(70.0, 110.0),
                 min_exg: float = MIN_EXG, threshold: int | None = None, max_rows: int = 6,
                 canny: tuple[int, int] = (50, 150)):
        super().__init__(roi, boundary_points, top_view_size, row_distance=row_distance,
                         slope_window=slope_window, min_exg=min_exg)
        self.threshold = threshold
        self.max_rows = max_rows
        self.canny = canny
        check_params(self, self.RULES)

    def detect(self, image: np.ndarray, order: str = "rgb") -> BaselineResult:
        """Rows of one uint8 colour image (H, W, 3); see the class docstring.

        Parameters
        ----------
        image : numpy.ndarray
            (H, W, 3) uint8 colour image.
        order : {"rgb", "bgr"}, default="rgb"
            Channel order of ``image``.

        Returns
        -------
        BaselineResult
            Rows in input-image pixels and the working-view intermediates.
        """
        rgb, work, homography, mask, timings = self._front(image, order)
        t = time.perf_counter()
        edges = cv2.Canny(mask, *self.canny)
        h = work.shape[0]
        votes = self.threshold if self.threshold is not None else max(10, round(0.2 * h))
        lines = cv2.HoughLines(edges, 1, np.pi / 180, int(votes))
        groups: list[list[RowCurve]] = []
        mid = (h - 1) / 2.0
        if lines is not None:
            for rho, theta in lines[:, 0, :]:
                c, s = np.cos(theta), np.sin(theta)
                if abs(c) < 1e-6:  # horizontal line: x undefined
                    continue
                # x cos(theta) + y sin(theta) = rho  ->  x = rho / c - (s / c) y
                row = RowCurve(np.array([-s / c, rho / c]), 0.0, float(h - 1))
                if not self._slope_ok(row):
                    continue
                x_mid = float(row.x_at(mid))
                near = [g for g in groups if abs(x_mid - float(g[0].x_at(mid))) < self.row_distance]
                if near:  # a near-duplicate (often the other edge of the same row)
                    near[0].append(row)
                elif len(groups) < self.max_rows:
                    groups.append([row])
        # each row: the mean of its strongest line and the near-duplicates within a third of
        # the row distance of it (the two edges of one plant row average to its centre)
        kept = []
        for g in groups:
            close = [r for r in g if abs(float(r.x_at(mid)) - float(g[0].x_at(mid)))
                     < self.row_distance / 3]
            kept.append(RowCurve(np.mean([r.coef for r in close], axis=0), 0.0, float(h - 1)))
        timings["hough"] = (time.perf_counter() - t) * 1e3
        ys, xs = np.nonzero(edges)
        return self._result(rgb, work, homography, mask, kept,
                            [np.column_stack([xs, ys])], timings)


class SlidingWindowRows(_Front):
    """Sliding-window centres + least squares (thesis §3.4, second method).

    A start column's windows climb the working image in steps of ``window`` rows; a row
    needs at least four window centres (spanning at least 2 pixels vertically) for its
    least-squares line, and the line must lie in ``slope_window``.

    Parameters
    ----------
    roi : tuple of int or None, default=None
        (x0, y0, x1, y1) pixels of the input image to work in (``x1``, ``y1`` exclusive);
        None = the whole image.  Ignored when ``boundary_points`` are given.
    boundary_points : array_like of float or None, default=None
        Four (x, y) input-image points, shape (4, 2): top-left, top-right, bottom-right,
        bottom-left of a ground quadrilateral warped to a ``top_view_size`` rectangle
        (as :class:`~agbot_lite.rows.carolif.Carolif`); None = no warp.
    top_view_size : tuple of int, default=(160, 120)
        (width, height) of the top view, pixels (at least 4 each).
    row_distance : float, default=25.0
        Expected distance between adjacent rows, working pixels.
    slope_window : tuple of float, default=(70.0, 110.0)
        (lo, hi) allowed row angle to the horizontal, degrees in working coordinates,
        ``0 <= lo < hi <= 180``.
    min_exg : float, default=MIN_EXG
        Floor on the segmentation threshold, ExG units in [-1, 2]
        (:func:`agbot_lite.rows.frontend.segment_mask`).
    window : int, default=20
        Side of the square window, working pixels (thesis: 20), at least 3; also the
        width of the box filter smoothing the start histogram.  An integral float (20.0)
        is stored as an int, as are ``min_pixels`` and ``max_rows``.
    min_pixels : int, default=10
        A window re-centres (and contributes a centre) only with this many plant pixels.
    start_band : float, default=0.3
        Fraction of the working image height, in (0, 1], at the bottom, whose column
        histogram gives the start positions (peaks at least ``row_distance`` apart).
    max_rows : int, default=6
        At most this many starting peaks (the tallest).

    Raises
    ------
    ValueError
        A parameter out of its range (one message naming it,
        :func:`~agbot_lite.rows.frontend.check_params`).
    """

    RULES = {
        **FRONT_END_RULES,
        "window": number(3, integer=True, unit="working pixels"),
        "min_pixels": number(1, integer=True),
        "start_band": number(0, 1, lo_open=True),
        "max_rows": number(1, integer=True),
    }

    def __init__(self, roi=None, boundary_points=None, top_view_size=(160, 120), *,
                 row_distance: float = 25.0, slope_window=(70.0, 110.0),
                 min_exg: float = MIN_EXG, window: int = 20, min_pixels: int = 10,
                 start_band: float = 0.3, max_rows: int = 6):
        super().__init__(roi, boundary_points, top_view_size, row_distance=row_distance,
                         slope_window=slope_window, min_exg=min_exg)
        self.window = window
        self.min_pixels = min_pixels
        self.start_band = start_band
        self.max_rows = max_rows
        check_params(self, self.RULES)  # (it stores integral floats such as 20.0 as ints)

    def start_columns(self, mask: np.ndarray) -> np.ndarray:
        """Start columns: peaks of the bottom band's column histogram, >= row_distance apart.

        Parameters
        ----------
        mask : numpy.ndarray
            (h, w) working-view vegetation mask, nonzero = plant.

        Returns
        -------
        numpy.ndarray
            Start columns, working pixels, ascending; at most ``max_rows``, each a peak of
            at least ``min_pixels / window`` plant pixels per column after smoothing.
        """
        from scipy.signal import find_peaks

        h = mask.shape[0]
        band = mask[int(h * (1 - self.start_band)) :] > 0
        hist = band.sum(axis=0)
        # the box filter sums whole pixel counts (exact) and divides once: equal sums give
        # identical values, so a flat top stays flat and find_peaks takes its middle.
        # Smoothing with ones / window instead rounds each product, and the last bits of the
        # sum depend on the processor's BLAS kernel (np.convolve uses it), which moved the
        # chosen peaks (docs/rows.md, "cpu17").  The peaks' distance rule is _tallest_apart,
        # for the same reason: equal heights in one order on every processor.
        box = np.ones(self.window, dtype=hist.dtype)
        smooth = np.convolve(hist, box, mode="same") / self.window
        peaks, props = find_peaks(smooth, height=self.min_pixels / self.window)
        distance = max(1, int(self.row_distance))  # (as find_peaks' distance= took it)
        return np.sort(_tallest_apart(peaks, props["peak_heights"], distance, self.max_rows))

    def detect(self, image: np.ndarray, order: str = "rgb") -> BaselineResult:
        """Rows of one uint8 colour image (H, W, 3); see the class docstring.

        Parameters
        ----------
        image : numpy.ndarray
            (H, W, 3) uint8 colour image.
        order : {"rgb", "bgr"}, default="rgb"
            Channel order of ``image``.

        Returns
        -------
        BaselineResult
            Rows in input-image pixels and the working-view intermediates.
        """
        rgb, work, homography, mask, timings = self._front(image, order)
        t = time.perf_counter()
        h, w = mask.shape
        fg = mask > 0
        half = self.window // 2
        rows, centres_all = [], []
        for x_start in self.start_columns(mask):
            x = float(x_start)
            centres = []
            for y_hi in range(h, 0, -self.window):
                y_lo = max(0, y_hi - self.window)
                x0, x1 = int(max(0, round(x) - half)), int(min(w, round(x) + half))
                if x1 <= x0:
                    break
                ys, xs = np.nonzero(fg[y_lo:y_hi, x0:x1])
                if len(xs) >= self.min_pixels:
                    x = float(xs.mean() + x0)
                    centres.append((x, float(ys.mean() + y_lo)))
            if len(centres) < 2:
                continue
            pts = np.array(centres)
            row = ransac_row(pts, 1, robust=False)
            if row is not None and self._slope_ok(row):
                rows.append(row)
                centres_all.append(pts)
        timings["windows"] = (time.perf_counter() - t) * 1e3
        return self._result(rgb, work, homography, mask, rows, centres_all, timings)


class ClusterLSQRows(Carolif):
    """CAROLIF's clusters with ordinary least squares instead of RANSAC (thesis §3.4, fourth).

    Same parameters as :class:`~agbot_lite.rows.carolif.Carolif`; only the line fit differs.
    (The ``Parameters`` section below is made from Carolif's signature and documented
    types when this module is imported, so it lists exactly the parameters the constructor
    takes.)
    """

    def _fit(self, cluster: np.ndarray, seed: int | None = None) -> RowCurve | None:
        return ransac_row(cluster, 2 if self.curved else 1, robust=False)


def _with_parameters_of(doc: str | None, cls: type) -> str:
    """``doc`` with a numpydoc ``Parameters`` section listing ``cls``'s constructor
    parameters, each with the ``name : type, default=...`` line of ``cls``'s own docstring
    and described as "as in ``cls``": for a subclass that takes its parent's parameters
    unchanged, so its documented names follow the parent's signature instead of a copy that
    would go stale.  A parameter ``cls`` does not document gets its annotation and default."""
    target = f":class:`~{cls.__module__}.{cls.__qualname__}`"
    headers: dict[str, str] = {}  # name -> its header line in cls's Parameters section
    parent = inspect.cleandoc(cls.__doc__ or "").splitlines()
    if "Parameters" in parent:
        start = parent.index("Parameters") + 2  # past the title and its underline
        for k, line in enumerate(parent[start:], start):
            if line.strip() and k + 1 < len(parent) and set(parent[k + 1].strip()) == {"-"}:
                break  # the next section's title
            if line and not line[0].isspace() and " : " in line:
                for name in line.split(" : ", 1)[0].split(","):
                    headers[name.strip()] = line
    lines = [inspect.cleandoc(doc or ""), "", "Parameters", "----------"]
    for p in inspect.signature(cls).parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        if p.name in headers:
            header = f"{p.name} : {headers[p.name].split(' : ', 1)[1]}"
        else:
            kind = "object" if p.annotation is p.empty else str(p.annotation)
            default = "" if p.default is p.empty else f", default={p.default!r}"
            header = f"{p.name} : {kind}{default}"
        lines += [header, f"    As in {target}."]
    return "\n".join(lines) + "\n"


ClusterLSQRows.__doc__ = _with_parameters_of(ClusterLSQRows.__doc__, Carolif)


class TmgemResults:
    """TMGEM's published per-image results (``.tmg`` files), usable as a fifth "method".

    ``columns(name)`` returns the (240, 3) array of ``<folder>/<name>.tmg``; there is no
    ``detect`` because TMGEM is not reimplemented here.

    Parameters
    ----------
    folder : str or Path
        Folder of the ``.tmg`` files (one per image, named by its file stem).

    Raises
    ------
    FileNotFoundError
        ``folder`` is not a directory.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"TMGEM result folder {self.folder} does not exist")

    def path(self, name: str) -> Path:
        """``<folder>/<name>.tmg`` (not checked to exist).

        Parameters
        ----------
        name : str
            The image's name (file stem).

        Returns
        -------
        Path
        """
        return self.folder / f"{name}.tmg"

    def columns(self, name: str, height: int = 240) -> np.ndarray:
        """The (height, 3) columns TMGEM published for image ``name`` (file stem).

        Parameters
        ----------
        name : str
            Image file stem, e.g. ``"crop_row_001"``.
        height : int, default=240
            Image height, pixels (image rows in the file).

        Returns
        -------
        numpy.ndarray
            (height, 3) absolute columns, pixels, of rows -1, 0, 1 (the ``.tmg`` form).
        """
        return read_tmg(self.path(name), height)

    def __repr__(self) -> str:
        return f"TmgemResults({str(self.folder)!r})"


def _tallest_apart(peaks: np.ndarray, heights: np.ndarray, distance: float,
                   limit: int) -> np.ndarray:
    """The tallest ``limit`` of ``peaks`` (positions, pixels) that lie at least ``distance``
    apart: tallest first, each kept unless a kept one lies closer than ``distance``.

    This is what ``scipy.signal.find_peaks(..., distance=)`` does (tests check the two
    agree where no two heights are equal), except for equal heights: scipy orders them with
    numpy's default sort, whose order of ties differs between processors, and here the left
    one goes first (a stable sort), so every machine keeps the same peaks.
    """
    kept: list[int] = []
    for i in np.argsort(-np.asarray(heights, dtype=float), kind="stable"):
        if all(abs(peaks[i] - peaks[j]) >= distance for j in kept):
            kept.append(i)
    return np.asarray(peaks)[kept[:limit]]
