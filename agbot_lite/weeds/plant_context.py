"""Context and shape features of plants in a field image: where a plant sits, not only how it looks.

A patch classifier sees one plant at a time.  A farmer also looks at *where* the plant
is: carrots are sown in a row, weeds come up anywhere.  Haug et al. ("Plant classification
system for crop/weed discrimination without segmentation", WACV 2014), the CWFID authors,
add exactly this kind of context to their per-pixel classifier.  This module computes,
for each plant region of an image,

* **shape**: log area, elongation (ratio of the principal axes of the second moments),
  solidity (area / convex-hull area), extent (area / bounding-box area) and
  log isoperimetric ratio (perimeter^2 / (4 pi area));
* **spectral**: mean and standard deviation of the red and the green channel (NIR on
  CWFID, whose images are (R, NIR, R)) and of the normalised difference
  (G - R) / (G + R) (NDVI on CWFID) inside the region;
* **row position**: the distance of the region's centroid to the crop row, as a fraction
  of the image width.  The row is estimated **from the image itself** (never from
  annotations) as a line x = a + b y (the camera travels along the row, so the row runs
  along the image's y axis, as on CWFID), fitted by weighted least squares
  (:func:`fit_row`) to the regions' centroids weighted by their area -- or, in the
  second pass, by their area times their crop probability from the patch classifier
  (:func:`row_distances`).
  Each region's distance is to the line fitted to the *other* regions, so a plant does
  not pull the row onto itself.

The features use the image, the plant regions (the same localisation that defines a
plant's patch) and, optionally, class probabilities; never the plants' labels.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

#: Names of the columns of :func:`region_features`, in order.
SHAPE_SPECTRAL_NAMES = (
    "log_area",
    "elongation",
    "solidity",
    "extent",
    "log_isoperimetric",
    "red_mean",
    "red_std",
    "green_mean",
    "green_std",
    "ndvi_mean",
    "ndvi_std",
)


def check_regions(regions: Sequence[np.ndarray], shape: tuple[int, int]) -> list[np.ndarray]:
    """Each region as a bool (H, W) mask with at least one pixel; a clear error otherwise.

    Parameters
    ----------
    regions : sequence of numpy.ndarray
        ``(H, W)`` masks (cast to bool).
    shape : tuple of int
        The image's ``(H, W)``.

    Returns
    -------
    list of numpy.ndarray
        ``(H, W)`` bool masks.

    Raises
    ------
    ValueError
        A region of another shape, or an empty one.
    """
    out = []
    for k, region in enumerate(regions):
        region = np.asarray(region)
        if region.shape != tuple(shape):
            raise ValueError(f"region {k} has shape {region.shape}, the image {tuple(shape)}")
        region = region.astype(bool)
        if not region.any():
            raise ValueError(f"region {k} is empty (no pixel set)")
        out.append(region)
    return out


def region_features(image: np.ndarray, regions: Sequence[np.ndarray]) -> np.ndarray:
    """Shape and spectral features (R, 11) of bool (H, W) ``regions`` of an (H, W, 3) uint8 image.

    Columns: :data:`SHAPE_SPECTRAL_NAMES`.  Channels 0 and 1 of ``image`` are the red and
    the green (NIR on CWFID) band; values are on the 0-1 scale.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    regions : sequence of numpy.ndarray
        ``R`` non-empty ``(H, W)`` bool masks.

    Returns
    -------
    numpy.ndarray
        ``(R, 11)`` float64.
    """
    from agbot_lite.vision.checks import check_color_image

    check_color_image(image, "rgb")
    regions = check_regions(regions, image.shape[:2])
    red = image[..., 0].astype(np.float64) / 255.0
    green = image[..., 1].astype(np.float64) / 255.0
    ndvi = (green - red) / np.maximum(green + red, 1e-3)
    rows = []
    for region in regions:
        ys, xs = np.nonzero(region)
        x0, y0 = xs.min(), ys.min()
        crop = region[y0 : ys.max() + 1, x0 : xs.max() + 1].astype(np.uint8)
        area = float(crop.sum())
        cov = np.cov(np.stack([xs, ys]).astype(np.float64)) if area > 1 else np.zeros((2, 2))
        eig = np.sort(np.linalg.eigvalsh(cov + 1e-6 * np.eye(2)))
        contours, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        points = np.concatenate(contours)
        hull = max(cv2.contourArea(cv2.convexHull(points)), 1.0)
        perimeter = max(sum(cv2.arcLength(c, True) for c in contours), 1.0)
        values = [
            np.log(area),
            np.sqrt(eig[1] / eig[0]),
            min(area / hull, 1.0),
            area / crop.size,
            np.log(perimeter**2 / (4 * np.pi * area)),
        ]
        for channel in (red, green, ndvi):
            inside = channel[region]
            values += [inside.mean(), inside.std()]
        rows.append(values)
    return np.asarray(rows, np.float64).reshape(-1, len(SHAPE_SPECTRAL_NAMES))


def centroids(regions: Sequence[np.ndarray]) -> np.ndarray:
    """x, y centroid (pixels) and area (pixels) of each bool region, one (R, 3) array.

    Parameters
    ----------
    regions : sequence of numpy.ndarray
        ``R`` non-empty ``(H, W)`` bool masks.

    Returns
    -------
    numpy.ndarray
        ``(R, 3)`` float64 ``(x, y, area)``.

    Raises
    ------
    ValueError
        An empty region, or regions of different shapes (see :func:`check_regions`).
    """
    # an empty region was the centroid (NaN, NaN) with two "Mean of empty slice" warnings
    regions = check_regions(regions, np.shape(regions[0])) if len(regions) else []
    out = []
    for region in regions:
        ys, xs = np.nonzero(region)
        out.append((xs.mean(), ys.mean(), len(xs)))
    return np.asarray(out, np.float64).reshape(-1, 3)


def fit_row(points: np.ndarray, weights: np.ndarray) -> tuple[float, float]:
    """Weighted least-squares line x = a + b y through (P, 2) x, y ``points``: returns (a, b).

    ``numpy.polyfit`` with weights sqrt(``weights``) (so each point counts in proportion
    to its weight).  Robustness comes from the weights: in the second pass a weed's
    weight is its area times its small crop probability.  (A Huber fit from scikit-learn
    was tried first; it cost about 0.3 s per line, too slow for a leave-one-out fit per
    plant.)  Fewer than three weighted points, or all at one height, give the vertical
    line through their weighted mean (b = 0); no usable point is an error.

    Parameters
    ----------
    points : numpy.ndarray
        ``(P, 2)`` ``(x, y)`` pixels.
    weights : numpy.ndarray
        ``(P,)`` finite, >= 0, at least one positive.

    Returns
    -------
    tuple of float
        ``(a, b)``: ``a`` in pixels, ``b`` pixels of x per pixel of y.

    Raises
    ------
    ValueError
        Bad weights or no point with positive weight.
    """
    points = np.asarray(points, np.float64).reshape(-1, 2)
    weights = np.asarray(weights, np.float64).reshape(-1)
    if len(weights) != len(points) or not np.all(np.isfinite(weights)) or (weights < 0).any():
        raise ValueError("weights must be finite, >= 0 and one per point")
    if not np.all(np.isfinite(points)):  # a NaN y slipped past the "all at one height" test
        raise ValueError("points must be finite (x, y) pixels")
    use = weights > 0
    if not use.any():
        raise ValueError("no point with positive weight to fit the row to")
    x, y, w = points[use, 0], points[use, 1], weights[use]
    if use.sum() < 3 or np.ptp(y) < 1.0:
        return float(np.average(x, weights=w)), 0.0
    b, a = np.polyfit(y, x, 1, w=np.sqrt(w / w.max()))
    return float(a), float(b)


def row_distances(
    cents: np.ndarray,
    width: int,
    crop_proba: np.ndarray | None = None,
) -> np.ndarray:
    """Distance (R,) of each region's centroid to the crop row, as a fraction of ``width``.

    ``cents``: (R, 3) x, y centroid (pixels) and area (pixels) of each region, as
    :func:`centroids` returns them.
    The row (:func:`fit_row`) is fitted, for each region, to the *other* regions'
    centroids weighted by area (``crop_proba`` None: the first pass, vegetation only) or
    by area x crop probability (the second pass).  A region alone in its image gets 0.5
    (no row evidence: half the image width, an uninformative mid value).

    Parameters
    ----------
    cents : numpy.ndarray
        ``(R, 3)`` ``(x, y, area)`` pixels (:func:`centroids`).
    width : int
        Image width, pixels (>= 1).
    crop_proba : numpy.ndarray or None, default=None
        ``(R,)`` crop probabilities in [0, 1] for the second pass; None: the first pass.

    Returns
    -------
    numpy.ndarray
        ``(R,)`` float64 fractions of ``width``.

    Raises
    ------
    ValueError
        Bad ``width``, ``cents`` or ``crop_proba``.
    """
    if width < 1:
        raise ValueError(f"width must be >= 1 pixel, got {width}")
    cents = np.asarray(cents, np.float64)
    if cents.ndim != 2 or cents.shape[1] != 3 or not np.all(np.isfinite(cents)):
        raise ValueError(f"cents must be finite (R, 3) x, y, area, got shape {cents.shape}")
    n = len(cents)
    weights = cents[:, 2].copy()
    if crop_proba is not None:
        crop_proba = np.asarray(crop_proba, np.float64).reshape(-1)
        if crop_proba.shape != (n,) or not np.all((crop_proba >= 0) & (crop_proba <= 1)):
            raise ValueError(f"crop_proba must be ({n},) probabilities in [0, 1]")
        weights = weights * crop_proba
    out = np.full(n, 0.5)
    for k in range(n):
        others = np.arange(n) != k
        if not (weights[others] > 0).any():
            continue
        a, b = fit_row(cents[others, :2], weights[others])
        x, y = cents[k, :2]
        # perpendicular distance to the line x - b y - a = 0
        out[k] = abs(x - a - b * y) / np.hypot(1.0, b) / width
    return out


#: Names of the columns of :meth:`PlantSites.matrix`.
CONTEXT_NAMES = SHAPE_SPECTRAL_NAMES + ("row_distance", "row_distance_crop_weighted")
#: The context ``weeds-train`` uses on CWFID folders: every shape and spectral column and
#: the crop-weighted row distance (grouped 5-fold CV over the 39 shared images: 0.940
#: against 0.909 without context on the head's logit; 0.953 on the logits of the head and
#: block 14, ``plants.CWFID_LAYERS``; 0.943 when the variant is also chosen inside each
#: training fold among all 169 compared, i.e. without selection bias; docs/weeds.md).
CWFID_CONTEXT = SHAPE_SPECTRAL_NAMES + ("row_distance_crop_weighted",)


def plant_regions(plants, shape: tuple[int, int]) -> list[np.ndarray]:
    """Bool (H, W) region of each plant (its filled ``polygon``); the plant's type is not used.

    Parameters
    ----------
    plants : iterable
        Objects with a ``polygon`` ``(K, 2)`` of ``(x, y)`` pixels.
    shape : tuple of int
        The image's ``(H, W)``.

    Returns
    -------
    list of numpy.ndarray
        ``(H, W)`` bool masks.
    """
    out = []
    for plant in plants:
        layer = np.zeros(shape, np.uint8)
        cv2.fillPoly(layer, [np.asarray(plant.polygon, np.int32).reshape(-1, 1, 2)], 1)
        out.append(layer > 0)
    return out


class PlantSites:
    """Where the plants of some images are: what :class:`~agbot_lite.weeds.plants.PlantClassifier`
    needs besides the patches to use context.

    Parameters
    ----------
    features : (N, 11) float array
        :func:`region_features` of each plant.
    cents : (N, 3) float array
        x, y centroid (pixels) and area (pixels) of each plant (:func:`centroids`).
    groups : (N,) array
        Source image of each plant: the row is estimated per image, from its own plants.
    widths : (N,) int array
        Width (pixels) of each plant's image.
    """

    def __init__(self, features, cents, groups, widths):
        features = np.asarray(features, np.float64).reshape(-1, len(SHAPE_SPECTRAL_NAMES))
        n = len(features)
        cents = np.asarray(cents, np.float64)
        groups, widths = np.asarray(groups), np.asarray(widths)
        if cents.shape != (n, 3) or groups.shape != (n,) or widths.shape != (n,):
            raise ValueError(
                f"PlantSites needs one row per plant: features {features.shape}, cents "
                f"{cents.shape}, groups {groups.shape}, widths {widths.shape}"
            )
        if not (np.all(np.isfinite(features)) and np.all(np.isfinite(cents))):
            raise ValueError("PlantSites features and centroids must be finite")
        if n and widths.min() < 1:
            raise ValueError("image widths must be >= 1 pixel")
        self.features, self.cents, self.groups, self.widths = features, cents, groups, widths

    def __len__(self) -> int:
        return len(self.features)

    def subset(self, index) -> PlantSites:
        """The sites of the plants ``index`` (an index array or bool mask)."""
        return PlantSites(
            self.features[index], self.cents[index], self.groups[index], self.widths[index]
        )

    def matrix(self, crop_proba: np.ndarray | None = None) -> np.ndarray:
        """(N, 13) :data:`CONTEXT_NAMES` columns; rows are estimated image by image."""
        first, second = np.zeros(len(self)), np.zeros(len(self))
        for group in np.unique(self.groups):
            rows = np.nonzero(self.groups == group)[0]
            width = int(self.widths[rows[0]])
            first[rows] = row_distances(self.cents[rows], width)
            second[rows] = (
                first[rows]
                if crop_proba is None
                else row_distances(self.cents[rows], width, np.asarray(crop_proba)[rows])
            )
        return np.column_stack([self.features, first, second])

    @classmethod
    def concatenate(cls, parts: Sequence[PlantSites]) -> PlantSites:
        """The sites of several sets, in order."""
        return cls(
            np.concatenate([p.features for p in parts]),
            np.concatenate([p.cents for p in parts]),
            np.concatenate([p.groups for p in parts]),
            np.concatenate([p.widths for p in parts]),
        )


def image_sites(image: np.ndarray, regions: Sequence[np.ndarray], group=0) -> PlantSites:
    """:class:`PlantSites` of the bool ``regions`` of one (H, W, 3) uint8 image.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    regions : sequence of numpy.ndarray
        ``(H, W)`` bool masks, one per plant.
    group : object, default=0
        Identifier of the image (every plant's ``groups`` entry).

    Returns
    -------
    PlantSites
        One row per region.
    """
    regions = check_regions(regions, image.shape[:2])
    n = len(regions)
    return PlantSites(
        region_features(image, regions),
        centroids(regions),
        np.asarray([group] * n),
        np.full(n, image.shape[1]),
    )


def cwfid_sites(records) -> PlantSites:
    """:class:`PlantSites` of the annotated plants of CWFID records (in :func:`plant_patches`
    order): the plants' polygons localise them, their types are not read.

    Parameters
    ----------
    records : iterable of CwfidRecord
        With ``image``, ``plants`` and ``number``.

    Returns
    -------
    PlantSites
        The plants of every record with plants, in order.

    Raises
    ------
    ValueError
        No annotated plant.
    """
    parts = [
        image_sites(rec.image, plant_regions(rec.plants, rec.image.shape[:2]), rec.number)
        for rec in records
        if rec.plants
    ]
    if not parts:
        raise ValueError("no annotated plant in these images")
    return PlantSites.concatenate(parts)
