"""Image quality from histogram statistics, and CLAHE for the bad images (thesis ch. 5).

Colour indices fail when the light is extreme (fig. 5.3).  Chapter 5 therefore looks at the
histogram of each colour channel first.  With ``h(a)`` the number of pixels of grey level
``a`` and ``p(a) = h(a) / (M N)``:

    m    = sum_a a p(a)                      (eq. 5.8, the mean)
    mu_n = sum_a (a - m)^n p(a)              (eq. 5.7, the n-th central moment)
    variance = mu_2,  skewness = mu_3 / mu_2^1.5,  kurtosis = mu_4 / mu_2^2     (eq. 5.9)

(the thesis writes ``n(a)`` for the grey level in eq. 5.7-5.8).  Kurtosis here is the plain
moment ratio, 3 for a Gaussian and 1.8 for a flat histogram (not the "excess" kurtosis).

An image is *good* (eq. 5.10) when in every channel kurtosis and skewness stay at or below
the thresholds (R, G, B): kurtosis 1.73, 2.07, 1.98 and skewness 0.37, 0.62, 0.34.  The
comparison is inclusive (``<=``): the thesis's own good example (fig. 5.4) sits exactly on
the G and B thresholds.  A bad image goes through CLAHE (clip limit 3.0, 8x8 tiles,
``cv2.createCLAHE``) before segmentation; a good one is left alone (§5.3, steps 1-5).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from agbot_lite.vision.checks import check_color_image, to_rgb
from agbot_lite.vision.vegetation import VegetationSegmentation, segment_vegetation

CHANNELS = ("R", "G", "B")

#: A channel's variance at or below this (grey levels squared) is one grey level.
_FLAT_VARIANCE = 1e-12


@dataclass(frozen=True)
class ChannelStats:
    """Histogram statistics of the R, G, B channels (each an array of shape (3,)).

    ``mean`` and ``variance`` in grey levels and grey levels squared; ``skewness`` and
    ``kurtosis`` dimensionless (kurtosis not in excess: 3 for a Gaussian).

    Parameters
    ----------
    mean : numpy.ndarray
        ``(3,)`` grey levels.
    variance : numpy.ndarray
        ``(3,)`` grey levels squared.
    skewness : numpy.ndarray
        ``(3,)``.
    kurtosis : numpy.ndarray
        ``(3,)``.
    """

    mean: np.ndarray
    variance: np.ndarray
    skewness: np.ndarray
    kurtosis: np.ndarray

    def table(self, decimals: int = 3) -> dict[str, dict[str, float]]:
        """``{statistic: {channel: value}}``, rounded, like the table of fig. 5.4."""
        return {
            name: {c: round(float(v), decimals) for c, v in zip(CHANNELS, values, strict=True)}
            for name, values in (("mean", self.mean), ("variance", self.variance),
                                 ("skewness", self.skewness), ("kurtosis", self.kurtosis))
        }


def channel_histograms(image: np.ndarray, order: str = "rgb") -> np.ndarray:
    """Histograms of R, G, B: int64 array (3, 256) of pixel counts per grey level.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    numpy.ndarray
        ``(3, 256)`` int64, R, G, B.
    """
    rgb = to_rgb(image, order)
    return np.stack([np.bincount(rgb[..., c].ravel(), minlength=256) for c in range(3)])


def histogram_moments(hist: np.ndarray) -> tuple[np.ndarray, ...]:
    """Mean, variance, skewness, kurtosis from histograms (eq. 5.7-5.9), each shape (C,).

    Teaching re-derivation written straight from the equations; the tests check it equals
    ``scipy.stats.skew`` / ``scipy.stats.kurtosis(fisher=False)`` on the raw pixels.
    ``hist``: (256,) or (C, 256) counts.  A channel with zero variance (a flat colour) has
    undefined skewness and kurtosis and raises ``ValueError``.

    Parameters
    ----------
    hist : numpy.ndarray
        ``(256,)`` or ``(C, 256)`` non-negative counts (one bin per grey level 0-255,
        ``C >= 1`` channels), at least one pixel per channel.

    Returns
    -------
    tuple of numpy.ndarray
        ``(mean, variance, skewness, kurtosis)``, each ``(C,)``.

    Raises
    ------
    ValueError
        Counts that are not numbers (strings, bools), another shape (a (3, 100) histogram
        was read as grey levels 0-99, a (0, 256) one gave empty results), NaN or inf,
        negative counts, or a channel of no pixels or of a single grey level.
    """
    shape = np.shape(hist)
    kind = np.asarray(hist).dtype.kind
    if kind not in "iuf":  # strings were parsed and bools read as counts of 0 and 1
        raise ValueError(f"histograms must be counts (numbers), got an array of dtype "
                         f"{np.asarray(hist).dtype}")
    hist = np.atleast_2d(np.asarray(hist, dtype=float))
    if hist.ndim != 2 or hist.shape[0] < 1 or hist.shape[1] != 256:
        raise ValueError(f"histograms must be (256,) or (C, 256) counts (C >= 1 channels, "
                         f"one bin per grey level 0-255), got shape {shape}")
    if not np.all(np.isfinite(hist)):
        raise ValueError(f"histograms must be finite (256,) or (C, 256) counts, got shape "
                         f"{shape} with NaN or inf")
    if np.any(hist < 0) or np.any(hist.sum(axis=1) <= 0):
        raise ValueError("histograms must be non-negative counts with at least one pixel")
    return _moments(hist, flat="raise")


def _moments(hist: np.ndarray, flat: str) -> tuple[np.ndarray, ...]:
    """Eq. 5.7-5.9 of checked (C, 256) counts; a one-grey-level channel raises
    (``flat="raise"``) or gets NaN skewness and kurtosis (``flat="nan"``)."""
    a = np.arange(hist.shape[1], dtype=float)
    p = hist / hist.sum(axis=1, keepdims=True)           # p(a) = h(a) / (M N)
    m = (a * p).sum(axis=1)                                # eq. 5.8
    centred = a[None, :] - m[:, None]
    mu2, mu3, mu4 = ((centred**n * p).sum(axis=1) for n in (2, 3, 4))  # eq. 5.7
    is_flat = mu2 <= _FLAT_VARIANCE
    if flat == "raise" and is_flat.any():
        names = [CHANNELS[i] if hist.shape[0] == 3 else str(i) for i in np.flatnonzero(is_flat)]
        raise ValueError(f"channel(s) {names} have a single grey level: skewness and kurtosis "
                         "are undefined")
    with np.errstate(divide="ignore", invalid="ignore"):
        skew, kurt = mu3 / mu2**1.5, mu4 / mu2**2        # eq. 5.9
    skew[is_flat] = kurt[is_flat] = np.nan
    return m, mu2, skew, kurt


def _image_statistics_allowing_flat(image: np.ndarray, order: str) -> ChannelStats:
    """:func:`image_statistics`, with NaN skewness and kurtosis for one-grey-level channels
    (for :func:`assess_quality`, which judges such a channel bad instead of raising)."""
    return ChannelStats(*_moments(channel_histograms(image, order).astype(float), flat="nan"))


def image_statistics(image: np.ndarray, order: str = "rgb") -> ChannelStats:
    """Per-channel mean, variance, skewness and kurtosis of a uint8 colour image.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.

    Returns
    -------
    ChannelStats
        R, G, B statistics.
    """
    return ChannelStats(*histogram_moments(channel_histograms(image, order)))


@dataclass(frozen=True)
class QualityThresholds:
    """Upper limits of a good image, per channel (R, G, B), from eq. 5.10.

    ``mean_range`` (optional, not part of eq. 5.10): ``(low, high)`` grey levels the mean of
    every channel must lie in.  Skewness and kurtosis do not change when the exposure
    scales all grey levels, so eq. 5.10 alone cannot see an evenly under-exposed image;
    the mean can (§5.2 names "mean values either low or high" as a sign of a bad image).

    Parameters
    ----------
    kurtosis : tuple of float, default=(1.73, 2.07, 1.98)
        Upper limits (R, G, B).
    skewness : tuple of float, default=(0.37, 0.62, 0.34)
        Upper limits (R, G, B).
    mean_range : tuple of float or None, default=None
        ``(low, high)`` grey levels, see above; None skips the check.
    """

    kurtosis: tuple[float, float, float] = (1.73, 2.07, 1.98)
    skewness: tuple[float, float, float] = (0.37, 0.62, 0.34)
    mean_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        # a NaN limit fails every "value <= limit" test: every image was judged bad
        for name in ("kurtosis", "skewness"):
            limits = np.asarray(getattr(self, name), dtype=np.float64)
            if limits.shape != (3,) or not np.all(np.isfinite(limits)):
                raise ValueError(f"QualityThresholds: {name} must be three finite limits (R, G, "
                                 f"B), got {getattr(self, name)}")
        if self.mean_range is not None:
            lo, hi = (float(v) for v in self.mean_range)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"QualityThresholds: mean_range must be finite (low, high) with "
                                 f"low < high, got {self.mean_range}")


@dataclass(frozen=True)
class QualityDecision:
    """Result of :func:`assess_quality`: ``good`` and which checks passed.

    ``checks`` maps e.g. ``"G kurtosis"`` to ``(value, threshold, passed)`` (for the
    optional mean check the threshold is the ``(low, high)`` range).

    Parameters
    ----------
    good : bool
        Every check passed.
    stats : ChannelStats
        The statistics judged.
    checks : dict of str to tuple, default={}
        ``{check name: (value, threshold, passed)}``.
    """

    good: bool
    stats: ChannelStats
    checks: dict[str, tuple] = field(default_factory=dict)

    @property
    def failed(self) -> list[str]:
        """Names of the checks that failed."""
        return [name for name, (_, _, ok) in self.checks.items() if not ok]


def assess_quality(
    stats: ChannelStats | np.ndarray, thresholds: QualityThresholds | None = None,
    order: str = "rgb",
) -> QualityDecision:
    """Eq. 5.10: good when every channel's kurtosis and skewness are <= the thresholds.

    ``stats`` is a :class:`ChannelStats` or a uint8 colour image (then ``order`` applies).
    Skewness is compared with its sign, as printed: a left-leaning histogram (negative
    skew, e.g. a bright image) passes the skewness test and is caught, if at all, by the
    kurtosis test.

    Parameters
    ----------
    stats : ChannelStats or numpy.ndarray
        Statistics, or an ``(H, W, 3)`` uint8 image.
    thresholds : QualityThresholds or None, default=None
        None is ``QualityThresholds()`` (eq. 5.10).
    order : {"rgb", "bgr"}, default="rgb"
        Channel order when ``stats`` is an image.

    Returns
    -------
    QualityDecision
        The verdict and every check.

    Raises
    ------
    TypeError
        ``stats`` is neither, or ``thresholds`` is not a :class:`QualityThresholds`.

    Notes
    -----
    An image with a channel of one grey level (a covered lens, a frame of one colour) has
    no skewness or kurtosis there; such a channel is judged bad by a ``"<c> variance"``
    check ``(0.0, 0.0, False)`` (the variance must exceed 0) instead of raising, and its
    skewness and kurtosis are NaN in the returned statistics.
    """
    if isinstance(stats, np.ndarray):
        stats = _image_statistics_allowing_flat(stats, order)
    if not isinstance(stats, ChannelStats):
        raise TypeError(f"stats must be ChannelStats or an image, got {type(stats).__name__}")
    if thresholds is not None and not isinstance(thresholds, QualityThresholds):
        # a dict was an AttributeError on .kurtosis
        raise TypeError(f"thresholds must be a QualityThresholds or None, got "
                        f"{type(thresholds).__name__}")
    th = thresholds or QualityThresholds()
    checks = {}
    for i, c in enumerate(CHANNELS):
        if np.isnan(stats.kurtosis[i]) and stats.variance[i] <= _FLAT_VARIANCE:
            checks[f"{c} variance"] = (float(stats.variance[i]), 0.0, False)
        else:
            for name, values, limits in (("kurtosis", stats.kurtosis, th.kurtosis),
                                         ("skewness", stats.skewness, th.skewness)):
                value, limit = float(values[i]), float(limits[i])
                checks[f"{c} {name}"] = (value, limit, value <= limit)
        if th.mean_range is not None:
            lo, hi = th.mean_range
            value = float(stats.mean[i])
            checks[f"{c} mean"] = (value, (lo, hi), lo <= value <= hi)
    return QualityDecision(all(ok for _, _, ok in checks.values()), stats, checks)


def apply_clahe(
    image: np.ndarray,
    order: str = "rgb",
    clip_limit: float = 3.0,
    grid: tuple[int, int] = (8, 8),
    mode: str = "channels",
) -> np.ndarray:
    """Contrast-limited adaptive histogram equalisation (``cv2.createCLAHE``).

    ``mode="channels"`` equalises R, G and B separately, as the thesis's per-channel
    histograms show (fig. 5.6); ``mode="lab"`` equalises only the lightness L of CIELAB,
    which keeps the hue.  Returns a uint8 image in the same channel order.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.
    clip_limit : float, default=3.0
        CLAHE clip limit (> 0).
    grid : tuple of int, default=(8, 8)
        Tile grid ``(across, down)``: two positive counts, at most the image's width and
        height.
    mode : {"channels", "lab"}, default="channels"
        Per channel, or CIELAB lightness only.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8 in ``order``.

    Raises
    ------
    TypeError
        ``clip_limit`` not a number or ``grid`` not a pair (as :func:`check_color_image`
        for the image).
    ValueError
        Bad ``clip_limit``, ``grid`` (or one larger than the image) or ``mode``.
    """
    check_color_image(image, order)
    _check_clahe(image, clip_limit, grid, mode)
    clahe = cv2.createCLAHE(clipLimit=float(clip_limit), tileGridSize=tuple(int(g) for g in grid))
    if mode == "channels":
        return np.dstack([clahe.apply(np.ascontiguousarray(image[..., c])) for c in range(3)])
    code, back = ((cv2.COLOR_RGB2LAB, cv2.COLOR_LAB2RGB) if order == "rgb"
                  else (cv2.COLOR_BGR2LAB, cv2.COLOR_LAB2BGR))
    lab = cv2.cvtColor(image, code)
    lab[..., 0] = clahe.apply(np.ascontiguousarray(lab[..., 0]))
    return cv2.cvtColor(lab, back)


def _check_clahe(image: np.ndarray, clip_limit, grid, mode, mode_name: str = "mode") -> None:
    """:func:`apply_clahe`'s checks of its settings, for the checked ``image``."""
    # None or '3' failed inside np.isfinite ("ufunc 'isfinite' not supported")
    if isinstance(clip_limit, bool) or not isinstance(clip_limit, numbers.Real):
        raise TypeError(f"clip_limit must be a finite number > 0, got {clip_limit!r}")
    # NaN passed the "<= 0" test and OpenCV then equalised with no limit at all
    if not np.isfinite(clip_limit) or clip_limit <= 0:
        raise ValueError(f"clip_limit must be a finite number > 0, got {clip_limit}")
    # grid=8 failed in len() ("object of type 'int' has no len()")
    if isinstance(grid, (str, bytes)) or not isinstance(grid, (Sequence, np.ndarray)):
        raise TypeError(f"grid must be a pair of tile counts (across, down) such as (8, 8), "
                        f"got {grid!r}")
    # a NaN or infinite count failed inside int() with a message that named nothing
    if (len(grid) != 2 or any(isinstance(g, bool) or not isinstance(g, numbers.Real)
                              or not np.isfinite(g) or int(g) != g for g in grid)
            or min(grid) < 1):
        raise ValueError(f"grid must be two positive integer tile counts, got {grid}")
    # OpenCV pads the image to whole tiles: grid=(1e6, 1e6) asked for a terabyte
    height, width = image.shape[:2]
    if grid[0] > width or grid[1] > height:
        raise ValueError(f"grid {tuple(int(g) for g in grid)} (tiles across, down) is larger "
                         f"than the {width}x{height} image; use at most one tile per pixel")
    if mode not in ("channels", "lab"):
        raise ValueError(f"{mode_name} must be 'channels' or 'lab', got {mode!r}")


@dataclass(frozen=True)
class QualityPolicyResult:
    """Result of :func:`quality_policy`.

    ``decision`` the eq. 5.10 verdict on the input; ``clahe_applied``; ``image`` the image
    that was segmented (the input, or its CLAHE version); ``segmentation``.

    Parameters
    ----------
    decision : QualityDecision
        Eq. 5.10 on the input.
    clahe_applied : bool
        Whether CLAHE ran.
    image : numpy.ndarray
        ``(H, W, 3)`` uint8, the image segmented.
    segmentation : VegetationSegmentation
        Its segmentation.
    """

    decision: QualityDecision
    clahe_applied: bool
    image: np.ndarray
    segmentation: VegetationSegmentation

    @property
    def mask(self) -> np.ndarray:
        return self.segmentation.mask


def quality_policy(
    image: np.ndarray,
    order: str = "rgb",
    *,
    index: str = "green",
    morphology: str | None = "open-close",
    kernel_size: int = 3,
    thresholds: QualityThresholds | None = None,
    clip_limit: float = 3.0,
    grid: tuple[int, int] = (8, 8),
    clahe_mode: str = "channels",
    force: bool | None = None,
) -> QualityPolicyResult:
    """The chapter-5 policy in one call (§5.3 steps 1-5).

    Statistics -> eq. 5.10 -> CLAHE only if the image is bad -> vegetation index (GREEN by
    default) with Otsu -> opening and closing.  ``force=True``/``False`` overrides the
    decision (always / never CLAHE), for comparisons.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.
    index : str, default="green"
        Vegetation index (:data:`~agbot_lite.vision.vegetation.INDEX_NAMES`).
    morphology : str or None, default="open-close"
        As :func:`~agbot_lite.vision.vegetation.clean_mask`.
    kernel_size : int, default=3
        Odd structuring-element side, pixels.
    thresholds : QualityThresholds or None, default=None
        Eq. 5.10 limits; None is the thesis's.
    clip_limit : float, default=3.0
        CLAHE clip limit.
    grid : tuple of int, default=(8, 8)
        CLAHE tile grid.
    clahe_mode : {"channels", "lab"}, default="channels"
        As :func:`apply_clahe`'s ``mode``.
    force : bool or None, default=None
        True always applies CLAHE, False never; None follows the decision.

    Returns
    -------
    QualityPolicyResult
        Decision, the image segmented and its segmentation.

    Raises
    ------
    TypeError
        ``force`` not True, False or None, or as :func:`assess_quality` and
        :func:`apply_clahe`.
    ValueError
        As :func:`apply_clahe` (its settings are checked whether or not CLAHE runs).
    """
    if force is not None and not isinstance(force, (bool, np.bool_)):  # "no" forced CLAHE
        raise TypeError(f"force must be True, False or None, got {force!r}")
    decision = assess_quality(image, thresholds, order)
    # checked for good images too: a bad setting used to surface at the first bad image
    _check_clahe(image, clip_limit, grid, clahe_mode, "clahe_mode")
    use_clahe = (not decision.good) if force is None else bool(force)
    work = apply_clahe(image, order, clip_limit, grid, clahe_mode) if use_clahe else image
    seg = segment_vegetation(work, order, index=index, morphology=morphology,
                             kernel_size=kernel_size)
    return QualityPolicyResult(decision, use_clahe, work, seg)
