"""A detector fitted on top of a classifier (§7.3, fig. 7.5): pyramid, sliding window, NMS.

The thesis does not train a detector; it reuses the weed classifier:

1. build an **image pyramid** (the image at several scales) so a fixed window meets
   plants of different sizes;
2. slide a **window** over every level with a fixed step and classify each window
   (here all windows of a level go through the network as one batch);
3. keep windows whose best class is a weed with a score above ``min_score`` (a
   ``"background"`` class, when the classifier has one, rejects soil and corn);
4. **non-maximum suppression** (NMS): take the highest-scoring box, drop every other box
   of the same class whose intersection over union (IoU) with it exceeds a threshold,
   repeat with the next surviving box.

:func:`nms` is the vectorised version used by the detector; :func:`nms_bruteforce` is the
plain double loop it is tested against (and ``cv2.dnn.NMSBoxes`` agrees with both).
Windows with almost no green pixels (excess green, eq. 3.9) are skipped before the
network, a cheap gate that saves most of the work on bare soil.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from agbot_lite.vision.boxes import as_boxes, iou  # iou: one box against many (K, 4)
from agbot_lite.vision.checks import Interval, check_color_image, validate_params
from agbot_lite.vision.vegetation import excess_green


# ----------------------------------------------------------------------------- IoU and NMS
def _check_boxes(boxes: np.ndarray, scores: np.ndarray | None = None) -> np.ndarray:
    if np.size(boxes) == 0:  # no detections, [] as well as a (0, 4) array
        boxes = np.zeros((0, 4))
    n = len(np.atleast_2d(boxes))
    if scores is not None and np.ndim(boxes) == 2 and np.shape(scores) != (n,):
        raise ValueError(f"need one score per box: {n} boxes, scores shape {np.shape(scores)}")
    if scores is not None and np.size(scores) and np.asarray(scores).dtype.kind not in "iuf":
        # ["0.9", "0.8"] was parsed and [True, False] ranked as 1 and 0, silently
        raise ValueError(f"scores must be numbers, got an array of dtype "
                         f"{np.asarray(scores).dtype}")
    if scores is not None and not np.all(np.isfinite(np.asarray(scores, float))):
        # a NaN score sorts last: its box would be ranked below every other one, silently
        raise ValueError("scores must be finite numbers (a NaN or inf score has no rank)")
    return as_boxes(boxes) if n else np.zeros((0, 4))


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float = 0.3) -> np.ndarray:
    """Greedy NMS; indices of the kept boxes, highest score first (ties: lower index first).

    Parameters
    ----------
    boxes : numpy.ndarray
        ``(K, 4)`` boxes ``(x0, y0, x1, y1)`` px.
    scores : numpy.ndarray
        ``(K,)`` scores.
    iou_threshold : float, default=0.3
        In [0, 1]; a box overlapping a kept one by more is dropped.

    Returns
    -------
    numpy.ndarray
        ``(k,)`` int64 indices into ``boxes``.

    Raises
    ------
    ValueError
        Malformed boxes, one score per box missing, or a threshold that is not a number in
        [0, 1].
    """
    boxes = _check_boxes(boxes, scores)
    # (True was a threshold of 1, keeping every box; "0.3" was a '<=' TypeError)
    _check_parameters(iou_threshold=iou_threshold)
    order = np.argsort(-np.asarray(scores, float), kind="stable")
    keep = []
    while order.size:
        i = order[0]
        keep.append(i)
        if order.size == 1:
            break
        overlap = iou(boxes[i], boxes[order[1:]])
        order = order[1:][overlap <= iou_threshold]
    return np.asarray(keep, np.int64)


def nms_bruteforce(boxes, scores, iou_threshold: float = 0.3) -> list[int]:
    """Reference NMS in plain Python loops (teaching re-derivation; slow, obviously right).

    Parameters
    ----------
    boxes : array-like
        ``(K, 4)`` boxes ``(x0, y0, x1, y1)`` px.
    scores : array-like
        ``(K,)`` scores.
    iou_threshold : float, default=0.3
        A box overlapping a kept one by more is dropped.

    Returns
    -------
    list of int
        Kept indices, highest score first.
    """
    items = sorted(range(len(scores)), key=lambda k: (-float(scores[k]), k))
    suppressed = [False] * len(items)
    keep = []
    for a_pos, a in enumerate(items):
        if suppressed[a_pos]:
            continue
        keep.append(a)
        for b_pos in range(a_pos + 1, len(items)):
            if suppressed[b_pos]:
                continue
            b = items[b_pos]
            ax0, ay0, ax1, ay1 = (float(v) for v in boxes[a])
            bx0, by0, bx1, by1 = (float(v) for v in boxes[b])
            iw = max(0.0, min(ax1, bx1) - max(ax0, bx0))
            ih = max(0.0, min(ay1, by1) - max(ay0, by0))
            inter = iw * ih
            union = (ax1 - ax0) * (ay1 - ay0) + (bx1 - bx0) * (by1 - by0) - inter
            if union > 0 and inter / union > iou_threshold:
                suppressed[b_pos] = True
    return keep


def nms_per_class(boxes, scores, labels, iou_threshold: float = 0.3) -> np.ndarray:
    """NMS run separately inside each class; kept indices sorted by score.

    Parameters
    ----------
    boxes : array-like
        ``(K, 4)`` boxes ``(x0, y0, x1, y1)`` px.
    scores : array-like
        ``(K,)`` scores.
    labels : array-like
        ``(K,)`` class of every box.
    iou_threshold : float, default=0.3
        In [0, 1].

    Returns
    -------
    numpy.ndarray
        int64 indices into ``boxes``, highest score first.

    Raises
    ------
    ValueError
        As :func:`nms`, or not one label per box.
    """
    # lists failed in boxes[idx] ("only integer scalar arrays ..."); labels shorter than
    # the boxes dropped the unlabelled boxes silently, longer ones raised an IndexError
    boxes = _check_boxes(boxes, scores)
    _check_parameters(iou_threshold=iou_threshold)  # (also when there is no box to run nms on)
    scores = np.asarray(scores, float)
    labels = np.asarray(labels)
    if labels.shape != (len(boxes),):
        raise ValueError(f"need one label per box: {len(boxes)} boxes, labels shape "
                         f"{labels.shape}")
    keep = []
    for c in np.unique(labels):
        idx = np.nonzero(labels == c)[0]
        keep.extend(idx[nms(boxes[idx], scores[idx], iou_threshold)])
    keep = np.asarray(keep, np.int64)
    return keep[np.argsort(-np.asarray(scores)[keep], kind="stable")] if len(keep) else keep


# ----------------------------------------------------------------------------- detector
@dataclass(frozen=True)
class Detections:
    """Detector output: boxes in the input image's pixels, their class and score.

    Parameters
    ----------
    boxes : numpy.ndarray
        ``(K, 4)`` float ``(x0, y0, x1, y1)`` px after NMS.
    scores : numpy.ndarray
        ``(K,)`` class probability of each kept window.
    labels : tuple of str
        Class name per kept box.
    candidates : numpy.ndarray
        ``(M, 4)`` all weed windows before NMS, px.
    candidate_scores : numpy.ndarray
        ``(M,)``.
    candidate_labels : tuple of str
        ``M`` class names.
    n_windows : int
        Windows looked at (all levels).
    n_classified : int
        Windows that passed the green gate and went to the network.
    """

    boxes: np.ndarray  #: (K, 4) x0, y0, x1, y1
    scores: np.ndarray  #: (K,) class probability of the window
    labels: tuple[str, ...]  #: class name per box
    candidates: np.ndarray  #: (M, 4) all weed windows before NMS
    candidate_scores: np.ndarray
    candidate_labels: tuple[str, ...]
    n_windows: int  #: windows looked at (all levels)
    n_classified: int  #: windows that passed the green gate and went to the network

    def __len__(self) -> int:
        return len(self.scores)


def pyramid(image: np.ndarray, scale: float = 1.5, min_size: int = 64, max_levels: int = 8):
    """Image pyramid: list of ``(factor, image)`` from full size down by ``scale`` each level.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W[, C])``.
    scale : float, default=1.5
        Size ratio between levels (> 1).
    min_size : int, default=64
        Levels whose smaller side is below this (px) are left out.
    max_levels : int, default=8
        At most this many levels.

    Returns
    -------
    list of tuple of (float, numpy.ndarray)
        ``(factor, image)``, ``factor`` the level's size relative to the input (1 first);
        each level is resized from the full image (``cv2.INTER_AREA``).

    Raises
    ------
    ValueError
        ``scale <= 1`` (or not finite), ``min_size`` or ``max_levels`` below 1.
    """
    if not isinstance(image, np.ndarray) or image.ndim not in (2, 3) or image.size == 0:
        # an empty image gave no level at all, a list an AttributeError
        raise ValueError(f"image must be a non-empty (H, W[, C]) array, got "
                         f"{type(image).__name__} of shape {np.shape(image)}")
    if not np.isfinite(scale) or scale <= 1:
        raise ValueError(f"pyramid scale must be a finite number > 1, got {scale}")
    # (max_levels=0 returned no level at all, silently)
    validate_params("pyramid", locals(), dict.fromkeys(("min_size", "max_levels"),
                                                       Interval(int, 1)))
    levels, factor = [], 1.0
    current = image
    while min(current.shape[:2]) >= min_size and len(levels) < max_levels:
        levels.append((factor, current))
        factor /= scale
        h, w = image.shape[:2]
        current = cv2.resize(
            image,
            (max(1, round(w * factor)), max(1, round(h * factor))),
            interpolation=cv2.INTER_AREA,
        )
    return levels


def window_grid(height: int, width: int, window: int, step: int) -> np.ndarray:
    """Top-left corners (K, 2) as (x, y) of all windows of side ``window`` with ``step``.

    Parameters
    ----------
    height, width : int
        Image size, px.
    window : int
        Window side, px.
    step : int
        Stride, px.

    Returns
    -------
    numpy.ndarray
        ``(K, 2)`` int ``(x, y)``; empty when the window does not fit.

    Raises
    ------
    ValueError
        ``window`` or ``step`` not an integer >= 1, or an image size not an integer >= 0.
    """
    for name, value, low in (("height", height, 0), ("width", width, 0), ("window", window, 1),
                             ("step", step, 1)):
        # (finite first: int() of NaN or inf raised before this message could name it)
        if (isinstance(value, bool) or not np.isfinite(value) or int(value) != value
                or value < low):
            raise ValueError(f"{name} must be an integer >= {low} px, got {value}")
    if window > min(height, width):
        return np.zeros((0, 2), int)
    ys = np.arange(0, height - window + 1, step)
    xs = np.arange(0, width - window + 1, step)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], 1)


#: Constraints of :class:`SlidingWindowDetector`'s numeric parameters, checked in the
#: constructor: (type, lower bound, lower bound inclusive, upper bound or None).
PARAMETER_CONSTRAINTS = {
    "window": (int, 8, True, None),
    "step": (int, 1, True, None),
    "scale": (float, 1.0, False, None),
    "min_size": (int, 1, True, None),
    "min_score": (float, 0.0, True, 1.0),
    "iou_threshold": (float, 0.0, True, 1.0),
    "min_green": (float, 0.0, True, 1.0),
    "batch": (int, 1, True, None),
}


def _check_parameters(**values) -> None:
    """Raise one clear ``ValueError`` for the first value breaking its constraint."""
    for name, value in values.items():
        if value is None and name == "min_size":
            continue
        kind, lower, inclusive, upper = PARAMETER_CONSTRAINTS[name]
        number_types = (int, np.integer) if kind is int else (int, float, np.integer, np.floating)
        if isinstance(value, bool) or not isinstance(value, number_types):
            raise ValueError(f"{name} must be {'an integer' if kind is int else 'a number'}, "
                             f"got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
        low_ok = value >= lower if inclusive else value > lower
        if not low_ok or (upper is not None and value > upper):
            bound = (f"in [{lower:g}, {upper:g}]" if upper is not None
                     else f"{'>=' if inclusive else '>'} {lower:g}")
            raise ValueError(f"{name} must be {bound}, got {value!r}")


class SlidingWindowDetector:
    """Fit a detector on a classifier with ``predict_proba`` and ``class_names``.

    Parameters
    ----------
    classifier : object
        Has ``predict_proba(crops)`` on ``(n, window, window, 3)`` uint8 RGB and
        ``class_names``, e.g. a :class:`agbot_lite.weeds.train.WeedClassifier`.
    window : int, default=96
        Window side in pixels at each pyramid level (>= 8).
    step : int, default=24
        Stride in pixels (>= 1).
    scale : float, default=1.5
        Pyramid factor between levels (> 1).
    min_size : int or None, default=None
        Smallest level side, px; None is ``window``.
    min_score : float, default=0.8
        Keep windows whose weed probability is at least this.
    iou_threshold : float, default=0.3
        NMS overlap above which the weaker box is dropped.
    min_green : float, default=0.05
        Skip windows whose fraction of green pixels (ExG > 0.1) is below this.
    background_class : str, default="background"
        Class name never reported (any class of that name is masked out).
    batch : int, default=64
        Windows classified per call of the classifier.
    class_agnostic : bool, default=True
        True: one NMS over all classes (one box per plant, whatever its class);
        False: NMS inside each class.

    Raises
    ------
    ValueError
        A numeric parameter breaking :data:`PARAMETER_CONSTRAINTS` (``min_score``,
        ``iou_threshold`` and ``min_green`` are fractions in [0, 1]).
    """

    def __init__(
        self,
        classifier,
        window: int = 96,
        step: int = 24,
        scale: float = 1.5,
        min_size: int | None = None,
        min_score: float = 0.8,
        iou_threshold: float = 0.3,
        min_green: float = 0.05,
        background_class: str = "background",
        batch: int = 64,
        class_agnostic: bool = True,
    ):
        _check_parameters(window=window, step=step, scale=scale, min_size=min_size,
                          min_score=min_score, iou_threshold=iou_threshold, min_green=min_green,
                          batch=batch)
        self.classifier = classifier
        self.window, self.step, self.scale = int(window), int(step), float(scale)
        self.min_size = int(min_size) if min_size is not None else int(window)
        self.min_score, self.iou_threshold = float(min_score), float(iou_threshold)
        self.min_green, self.background_class, self.batch = (
            float(min_green),
            background_class,
            int(batch),
        )
        self.class_agnostic = bool(class_agnostic)

    @staticmethod
    def _check_proba(proba, n: int, names: tuple[str, ...]) -> np.ndarray:
        """``predict_proba``'s output as (n, len(names)) float; a clear error otherwise."""
        # NaN scores were never >= min_score (no detections, silently); 5.0 was "score 5.0"
        try:
            out = np.asarray(proba, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"classifier.predict_proba must return numbers, got "
                             f"{type(proba).__name__}") from None
        if out.shape != (n, len(names)):
            raise ValueError(
                f"classifier.predict_proba returned shape {out.shape} for {n} windows; need "
                f"({n}, {len(names)}): one probability per class_names entry {names}"
            )
        if not np.isfinite(out).all():
            raise ValueError("classifier.predict_proba returned NaN or infinite probabilities")
        if out.min() < -1e-6 or out.max() > 1 + 1e-6:
            raise ValueError(f"classifier.predict_proba returned values outside [0, 1] "
                             f"(from {out.min():g} to {out.max():g}); it must give "
                             "probabilities")
        return out

    def detect(self, image: np.ndarray, order: str = "rgb") -> Detections:
        """Boxes with class and score for one (H, W, 3) uint8 image.

        Parameters
        ----------
        image : numpy.ndarray
            ``(H, W, 3)`` uint8, at least ``window`` (and ``min_size``) px on each side.
        order : {"rgb", "bgr"}, default="rgb"
            Channel order of ``image``.

        Returns
        -------
        Detections
            Boxes after NMS, the candidates before it and the window counts.

        Raises
        ------
        TypeError, ValueError
            A bad image (as :func:`~agbot_lite.vision.checks.check_color_image`).
        ValueError
            An image smaller than the window or ``min_size`` (no window would fit), or a
            classifier whose ``predict_proba`` does not return one row of ``class_names``
            finite probabilities in [0, 1] per window.
        """
        check_color_image(image, order)
        height, width = image.shape[:2]
        # no window fitted, and detect returned 0 detections and n_windows=0 without a word
        for name, side in (("window", self.window), ("min_size", self.min_size)):
            if min(height, width) < side:
                raise ValueError(
                    f"image is {width}x{height} px, smaller than the detector's {name} of "
                    f"{side} px: no window fits (use a larger image or a smaller {name})"
                )
        rgb = image if order == "rgb" else image[..., ::-1]
        names = tuple(self.classifier.class_names)
        weed = np.array([n != self.background_class for n in names])
        boxes, scores, labels = [], [], []
        n_windows = n_classified = 0
        for factor, level in pyramid(rgb, self.scale, self.min_size):
            corners = window_grid(*level.shape[:2], self.window, self.step)
            n_windows += len(corners)
            if not len(corners):
                continue
            green = (excess_green(level) > 0.1).astype(np.float32)
            integral = cv2.integral(green)
            x, y, s = corners[:, 0], corners[:, 1], self.window
            frac = (
                integral[y + s, x + s] - integral[y, x + s] - integral[y + s, x] + integral[y, x]
            ) / s**2
            corners = corners[frac >= self.min_green]
            n_classified += len(corners)
            for i in range(0, len(corners), self.batch):
                chunk = corners[i : i + self.batch]
                crops = np.stack([level[cy : cy + s, cx : cx + s] for cx, cy in chunk])
                proba = self._check_proba(self.classifier.predict_proba(crops), len(chunk),
                                          names)
                proba = np.where(weed[None, :], proba, -1.0)
                best = proba.argmax(1)
                score = proba[np.arange(len(best)), best]
                ok = score >= self.min_score
                for (cx, cy), b, sc in zip(chunk[ok], best[ok], score[ok], strict=True):
                    boxes.append(np.array([cx, cy, cx + s, cy + s], float) / factor)
                    scores.append(float(sc))
                    labels.append(names[b])
        boxes_a = np.asarray(boxes, float).reshape(-1, 4)
        scores_a = np.asarray(scores, float)
        if not len(scores):
            keep = np.zeros(0, int)
        elif self.class_agnostic:
            keep = nms(boxes_a, scores_a, self.iou_threshold)
        else:
            keep = nms_per_class(boxes_a, scores_a, np.asarray(labels), self.iou_threshold)
        return Detections(
            boxes_a[keep],
            scores_a[keep],
            tuple(labels[k] for k in keep),
            boxes_a,
            scores_a,
            tuple(labels),
            n_windows,
            n_classified,
        )
