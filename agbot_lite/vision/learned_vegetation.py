"""A small learned pixel classifier for vegetation, trained on masks (CWFID, ch. 3 and 5).

The plain pipeline (:func:`agbot_lite.vision.vegetation.segment_vegetation`) thresholds one
index at Otsu's value and cleans the result with morphology.  Its two weak points on real
field images are the boundary pixels (mixed plant/soil, blurred) and thin leaves whose
index barely passes the threshold.  The pixel model keeps the same index but adds
**context**: each pixel is described by

* ``d``: the ExG index on the 0-255 scale **minus the image's own Otsu threshold** (so the
  features are comparable across images with different lighting),
* ``d`` smoothed by Gaussians of standard deviation ``scales`` (pixels): is the pixel in
  a green neighbourhood?,
* the local standard deviation of ``d`` (texture, edges),
* the raw red and green (NIR on CWFID) channels, scaled to [0, 1], plain and smoothed,

and a standardised logistic regression (``sklearn.linear_model.LogisticRegression``)
learns from pixels sampled in the training masks which combination predicts "plant";
the probability is thresholded at ``threshold`` and cleaned with opening and closing
(:func:`~agbot_lite.vision.vegetation.clean_mask`, 3 px).

A linear model on these features is deliberately small: 11 weights (10 features and an
intercept), storable as plain numbers (:meth:`PixelVegetationModel.to_dict`), a second per
image to apply, and little room to overfit 39 images.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from agbot_lite.vision.checks import Check, Interval, check_color_image, validate_params
from agbot_lite.vision.vegetation import clean_mask, excess_green, otsu_threshold, to_uint8


def pixel_features(
    image: np.ndarray, order: str = "rgb", scales: Sequence[float] = (1, 2, 4, 8)
) -> np.ndarray:
    """Per-pixel features of an (H, W, 3) uint8 image: (H, W, F) float32 (see module doc).

    F = 1 + len(scales) + 1 + 4: ``d``, ``d`` smoothed at each scale, local std of ``d``
    (at scale 3 px), red and green plain and smoothed at 4 px.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}, default="rgb"
        Channel order of ``image``.
    scales : sequence of float, default=(1, 2, 4, 8)
        Gaussian standard deviations (pixels) of the smoothed index features.

    Returns
    -------
    numpy.ndarray
        ``(H, W, F)`` float32.

    Raises
    ------
    ValueError
        A scale that is not a finite sigma > 0.
    """
    check_color_image(image, order)
    scales = tuple(scales)
    if not all(isinstance(s, (int, float, np.integer, np.floating)) and not isinstance(s, bool)
               and np.isfinite(s) and s > 0 for s in scales):
        # 0, a negative or NaN sigma reached cv2.GaussianBlur as an OpenCV assertion
        raise ValueError(f"scales must be Gaussian sigmas > 0 px, got {scales}")
    rgb = image if order == "rgb" else image[..., ::-1]
    u8 = to_uint8(excess_green(rgb, "rgb"))
    t, _ = otsu_threshold(u8)
    d = (u8.astype(np.float32) - np.float32(t)) / 255.0
    feats = [d] + [cv2.GaussianBlur(d, (0, 0), float(s)) for s in scales]
    mean3 = cv2.GaussianBlur(d, (0, 0), 3.0)
    feats.append(np.sqrt(np.maximum(cv2.GaussianBlur(d * d, (0, 0), 3.0) - mean3 * mean3, 0)))
    for c in (0, 1):
        channel = rgb[..., c].astype(np.float32) / 255.0
        feats += [channel, cv2.GaussianBlur(channel, (0, 0), 4.0)]
    return np.stack(feats, axis=-1)


class PixelVegetationModel:
    """Logistic regression on :func:`pixel_features`, then threshold and morphology.

    Parameters
    ----------
    scales : sequence of float, default=(1, 2, 4, 8)
        Gaussian standard deviations (pixels) of the smoothed index features.
    n_pixels : int, default=5000
        Pixels sampled (uniformly, without replacement) from each training image.
    C : float, default=1.0
        Inverse L2 strength of the logistic regression (standardised features).
    threshold : float, default=0.5
        Probability above which a pixel is vegetation.
    kernel_size : int, default=3
        Odd size (pixels) of the opening/closing element applied to the thresholded mask
        (the defaults are the setting measured in grouped CV on CWFID, docs/weeds.md).
    random_state : int, default=0
        Seed of the pixel sampling.
    """

    def __init__(
        self,
        scales: Sequence[float] = (1, 2, 4, 8),
        n_pixels: int = 5000,
        C: float = 1.0,
        threshold: float = 0.5,
        kernel_size: int = 3,
        random_state: int = 0,
    ):
        # one message per parameter: NaN passed "n_pixels < 10" (then failed in int()),
        # infinite C reached the solver, a NaN random_state the sampler, and one message
        # covered n_pixels, C and threshold alike
        positive = Interval(float, 0, closed="neither")
        validate_params("PixelVegetationModel", locals(), {
            "scales": Check(lambda v: len(v) > 0 and all(positive(x) for x in v),
                            "finite pixel sizes > 0"),
            "n_pixels": Interval(float, 10), "C": positive,
            "threshold": Interval(float, 0, 1, closed="neither"),
            "kernel_size": Check(lambda v: Interval(float, 1)(v) and v == int(v)
                                 and int(v) % 2 == 1, "a positive odd integer"),
            "random_state": Check(Interval(int, 0), "an integer >= 0", allow_none=True)})
        self.scales = tuple(float(s) for s in scales)
        self.n_pixels = int(n_pixels)
        self.C = float(C)
        self.threshold = float(threshold)
        self.kernel_size = int(kernel_size)
        self.random_state = random_state
        self.model_ = None

    def features(self, image: np.ndarray, order: str = "rgb") -> np.ndarray:
        """:func:`pixel_features` with this model's scales."""
        return pixel_features(image, order, self.scales)

    def fit(
        self, images: Sequence[np.ndarray], masks: Sequence[np.ndarray], order: str = "rgb"
    ) -> PixelVegetationModel:
        """Learn from images and their bool (H, W) vegetation masks (True = plant)."""
        from sklearn.linear_model import LogisticRegression
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        if len(images) == 0 or len(images) != len(masks):
            raise ValueError(f"need as many masks as images (>0), got {len(images)}, {len(masks)}")
        rng = np.random.default_rng(self.random_state)
        xs, ys = [], []
        for k, (image, mask) in enumerate(zip(images, masks, strict=True)):
            mask = np.asarray(mask, bool)
            if mask.shape != image.shape[:2]:
                raise ValueError(f"mask {k} is {mask.shape}, its image {image.shape[:2]}")
            f = self.features(image, order).reshape(-1, len(self.scales) + 6)
            pick = rng.choice(len(f), min(self.n_pixels, len(f)), replace=False)
            xs.append(f[pick])
            ys.append(mask.reshape(-1)[pick])
        y = np.concatenate(ys)
        if y.all() or not y.any():
            raise ValueError("the training masks hold only one class (all plant or all soil)")
        self.model_ = make_pipeline(
            StandardScaler(), LogisticRegression(C=self.C, max_iter=2000)
        ).fit(np.concatenate(xs), y)
        return self

    def predict_proba(self, image: np.ndarray, order: str = "rgb") -> np.ndarray:
        """Probability of vegetation per pixel, (H, W) float64."""
        if self.model_ is None:
            raise RuntimeError("this PixelVegetationModel is not fitted: call fit()")
        f = self.features(image, order)
        return self.model_.predict_proba(f.reshape(-1, f.shape[-1]))[:, 1].reshape(f.shape[:2])

    def predict(self, image: np.ndarray, order: str = "rgb") -> np.ndarray:
        """Vegetation mask, bool (H, W), True = plant (after opening and closing)."""
        raw = self.predict_proba(image, order) > self.threshold
        return clean_mask(raw, "open-close", self.kernel_size)

    # -- persistence (plain numbers, so a model file can hold it safely) -------------------
    def to_dict(self) -> dict:
        """Parameters and fitted weights as plain lists and floats."""
        if self.model_ is None:
            raise RuntimeError("this PixelVegetationModel is not fitted: call fit()")
        return {
            "params": {
                "scales": list(self.scales),
                "n_pixels": self.n_pixels,
                "C": self.C,
                "threshold": self.threshold,
                "kernel_size": self.kernel_size,
            },
            **{k: v.tolist() for k, v in logistic_to_arrays(self.model_).items()},
        }

    @classmethod
    def from_dict(cls, data: dict) -> PixelVegetationModel:
        """The fitted model back from :meth:`to_dict` (rebuilds the sklearn objects).

        The weights are checked: NaN weights predicted NaN (no pixel was vegetation), an
        infinite intercept every pixel, and arrays of other shapes failed only at the first
        prediction, in scikit-learn.
        """
        model = cls(**data["params"])
        arrays = {k: np.asarray(data[k]) for k in ("mean", "scale", "coef", "intercept", "classes")}
        n = len(model.scales) + 6
        shapes = {"mean": (n,), "scale": (n,), "coef": (1, n), "intercept": (1,), "classes": (2,)}
        for key, shape in shapes.items():
            if arrays[key].shape != shape:
                raise ValueError(f"vegetation model weights do not match its scales: {key} has "
                                 f"shape {arrays[key].shape}, expected {shape}")
        if arrays["classes"].tolist() != [False, True]:
            raise ValueError(f"vegetation model classes must be [False, True] (soil, plant), "
                             f"got {arrays['classes'].tolist()}")
        for key in ("mean", "scale", "coef", "intercept"):
            if arrays[key].dtype.kind not in "iuf" or not np.all(np.isfinite(arrays[key])):
                raise ValueError(f"vegetation model weights: {key} must be finite numbers")
        if np.any(arrays["scale"] <= 0):
            raise ValueError("vegetation model weights: scale must be > 0")
        model.model_ = logistic_from_arrays(arrays)
        return model


def logistic_to_arrays(pipeline) -> dict[str, np.ndarray]:
    """The arrays of a fitted ``StandardScaler -> LogisticRegression`` pipeline.

    Parameters
    ----------
    pipeline : sklearn.pipeline.Pipeline
        Fitted, first step a ``StandardScaler``, last a ``LogisticRegression``.

    Returns
    -------
    dict of str to numpy.ndarray
        ``mean``, ``scale``, ``coef``, ``intercept``, ``classes``.
    """
    scaler, lr = pipeline[0], pipeline[-1]
    return {
        "mean": scaler.mean_,
        "scale": scaler.scale_,
        "coef": lr.coef_,
        "intercept": lr.intercept_,
        "classes": lr.classes_,
    }


def logistic_from_arrays(arrays: dict):
    """The fitted pipeline back from :func:`logistic_to_arrays` (sklearn objects whose
    fitted attributes are set; predictions equal the original's).

    Parameters
    ----------
    arrays : dict of str to array-like
        As returned by :func:`logistic_to_arrays`.

    Returns
    -------
    sklearn.pipeline.Pipeline
        ``StandardScaler -> LogisticRegression``, ready to predict.
    """
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    scaler = StandardScaler()
    scaler.mean_, scaler.scale_ = np.asarray(arrays["mean"]), np.asarray(arrays["scale"])
    scaler.var_, scaler.n_features_in_ = scaler.scale_**2, len(scaler.mean_)
    lr = LogisticRegression()
    lr.coef_, lr.intercept_ = np.asarray(arrays["coef"]), np.asarray(arrays["intercept"])
    lr.classes_, lr.n_features_in_ = np.asarray(arrays["classes"]), lr.coef_.shape[1]
    return make_pipeline(scaler, lr)
