"""The pipeline's weed classifiers: the labelled stand-in and the real network.

Both answer ``predict_proba(view, boxes, rng) -> (n_boxes, 3)`` for boxes of a camera view.

:class:`ThesisConfusionClassifier` is a **stand-in**, a simulated sensor: it reads the
species under each box from the simulator and draws a softmax from the thesis-like
:class:`~agbot_lite.synth.confusion.ConfusionModel` (the same model as the chapter 6
streams).  It stays on the simulator's side of the interface: the pipeline never reads the
truth itself.

:class:`SceneCNNClassifier` is the real one.  The weeds chapter
(:class:`agbot_lite.weeds.train.WeedClassifier`, kind ``"transfer"``: frozen ImageNet
EfficientNet-Lite0 + a new linear head) is trained here on *crops of the scenario itself*:
a separate, fault-free drive with another seed is simulated, every weed's visible box is
cut out of every camera (with a margin) and labelled with its species.  This closes the
domain gap between the weeds chapter's close-up images and the small, perspective-warped
plants a boom camera sees.  The trained head is cached under
:func:`agbot_lite.synth.weeds.cache_dir` (``out/cache``, gitignored).

A faulty camera cannot be produced by a healthy network, so, as the thesis did
("synthetically introduced data", §6.7.1), the faulty camera's output is swapped to the
look-alike species (its probability columns permuted) with probability ``fault_rate``.
Everything else (blur, occlusion, dropped frames, small and partial boxes) reaches the
network as pixels.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from scipy.special import softmax

from agbot_lite.synth.confusion import LOOK_ALIKE, ConfusionModel
from agbot_lite.synth.scenario import SPECIES, CameraView, Scenario, simulate
from agbot_lite.thesis import TABLE_6_8_RECALL
from agbot_lite.vision.boxes import as_box
from agbot_lite.vision.checks import Check, Interval, validate_params


class ThesisConfusionClassifier:
    """**Stand-in** classifier: a simulated sensor with the thesis's confusion.

    It looks up the true species of the weed under a box (``view.weed_ids``, the
    simulator's truth) and draws a softmax from :class:`ConfusionModel`: the class it
    "sees" is the true one, except ``1 - recall`` of the time in good conditions (table
    6.8), ``blur_error`` during motion blur, the look-alike species for a faulty camera
    (fig. 6.10); a box cut by an occluder gives weak, look-alike biased output (fig. 6.12).

    Parameters
    ----------
    confidence : float, default=3.0
        Logit margin of the class the camera "sees".
    noise : float, default=0.7
        Logit noise standard deviation.
    blur_error : float, default=0.5
        Misclassification probability during motion blur.
    fault_rate : float, default=0.9
        Probability that a faulty camera reports the look-alike species.
    recall : mapping of str to float or None, default=None
        Recall in [0, 1] of every species of :data:`~agbot_lite.synth.scenario.SPECIES`
        (None: table 6.8).

    Raises
    ------
    ValueError
        A parameter out of its range, or ``recall`` not naming every species with a
        probability in [0, 1].
    """

    name = "stand-in (thesis confusion)"
    _parameter_constraints = {
        "confidence": Interval(float, 0),
        "noise": Interval(float, 0),
        "blur_error": Interval(float, 0, 1),
        "fault_rate": Interval(float, 0, 1),
    }

    def __init__(self, confidence: float = 3.0, noise: float = 0.7, blur_error: float = 0.5,
                 fault_rate: float = 0.9, recall: Mapping[str, float] | None = None):
        validate_params("ThesisConfusionClassifier", locals(), self._parameter_constraints)
        # a species missing from recall was a KeyError mid-pipeline, a NaN recall never
        # misclassified and 1.5 was taken as 1, silently
        validate_params("ThesisConfusionClassifier", {"recall": recall}, {"recall": Check(
            lambda r: isinstance(r, Mapping) and set(r) == set(SPECIES)
            and all(Interval(float, 0, 1)(v) for v in r.values()),
            f"a mapping giving each of {list(SPECIES)} a recall in [0, 1]", allow_none=True)})
        self.confidence, self.noise = confidence, noise
        self.blur_error, self.fault_rate = blur_error, fault_rate
        self.recall = dict(TABLE_6_8_RECALL if recall is None else recall)
        self.model = ConfusionModel(confidence, noise)

    def predict_proba(self, view: CameraView, boxes: list, rng: np.random.Generator) -> np.ndarray:
        """(n_boxes, 3) class probabilities for boxes (x0, y0, x1, y1) in ``view``.

        Parameters
        ----------
        view : CameraView
            The camera view the boxes are in.
        boxes : list of sequence of float
            ``(x0, y0, x1, y1)`` px each.
        rng : numpy.random.Generator
            The source of the sensor's randomness.

        Returns
        -------
        numpy.ndarray
            ``(n_boxes, 3)``, each row summing to 1.

        Raises
        ------
        ValueError
            A box that is not four finite numbers ``(x0, y0, x1, y1)`` with ``x1 > x0``
            and ``y1 > y0`` (:func:`~agbot_lite.vision.boxes.as_box`; a NaN corner was
            "cannot convert float NaN to integer", an inverted box read as bare soil).
        """
        checked = [as_box(b, name=f"boxes[{i}]") for i, b in enumerate(boxes)]
        out = np.zeros((len(boxes), len(SPECIES)))
        for i, (x0, y0, x1, y1) in enumerate(checked):
            ids = view.weed_ids[int(y0):int(y1), int(x0):int(x1)]
            ids = ids[ids >= 0]
            logits = rng.normal(0.0, self.noise, len(SPECIES))
            if ids.size == 0:  # not a weed of the scenario (crop leaf, stray plant)
                out[i] = softmax(logits)
                continue
            true = view.truth_species[int(np.bincount(ids).argmax())]
            seen = true
            weak = False
            if view.state == "faulty" and rng.random() < self.fault_rate:
                seen = LOOK_ALIKE[true]
            elif view.state == "blur" and rng.random() < self.blur_error:
                seen = SPECIES[(SPECIES.index(true) + int(rng.integers(1, 3))) % 3]
            elif view.occluder.any():
                cut = view.occluder[max(0, int(y0) - 4):int(y1) + 4,
                                    max(0, int(x0) - 4):int(x1) + 4].mean()
                weak = cut > 0.1
            elif rng.random() > self.recall[true]:
                seen = SPECIES[(SPECIES.index(true) + int(rng.integers(1, 3))) % 3]
            k = len(SPECIES)
            if weak:
                t, look = SPECIES.index(true), SPECIES.index(LOOK_ALIKE[true])
                out[i] = softmax(self.model.weak_logits(logits, t, look, k))
            else:
                out[i] = softmax(self.model.logits(logits, SPECIES.index(seen), k))
        return out


def crop(image: np.ndarray, box, margin: float = 0.3, min_side: int = 8) -> np.ndarray:
    """The box (x0, y0, x1, y1) grown by ``margin`` of its size, clipped to the image.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W[, C])``.
    box : sequence of float
        ``(x0, y0, x1, y1)`` px.
    margin : float, default=0.3
        Growth per side as a fraction of the box's width/height (at least 2 px).
    min_side : int, default=8
        A crop narrower or lower than this is replaced by the window of half-side
        ``min_side`` around its centre (clipped to the image).

    Returns
    -------
    numpy.ndarray
        A contiguous copy of the cut (never empty).

    Raises
    ------
    ValueError
        A box that is not four finite numbers with positive area
        (:func:`~agbot_lite.vision.boxes.as_box`), a negative or non-finite ``margin``,
        ``min_side < 1``, or a box with no pixel inside the image.
    """
    if not isinstance(image, np.ndarray) or image.ndim not in (2, 3) or image.size == 0:
        raise ValueError(f"image must be a non-empty (H, W[, C]) array, got "
                         f"{type(image).__name__} of shape {np.shape(image)}")
    H, W = image.shape[:2]
    # a NaN corner became column 0 through max(0, nan), and a box beside the image gave an
    # empty crop that failed later in cv2.resize
    x0, y0, x1, y1 = as_box(box, name="box")
    if not np.isfinite(margin) or margin < 0:
        raise ValueError(f"margin must be a finite number >= 0, got {margin}")
    if isinstance(min_side, bool) or int(min_side) != min_side or min_side < 1:
        raise ValueError(f"min_side must be an integer >= 1 px, got {min_side}")
    mx = max(2.0, margin * (x1 - x0))
    my = max(2.0, margin * (y1 - y0))
    a, b = int(max(0, x0 - mx)), int(max(0, y0 - my))
    c, d = int(min(W, x1 + mx)), int(min(H, y1 + my))
    if c - a < min_side or d - b < min_side:
        cx, cy = (a + c) / 2, (b + d) / 2
        a, c = int(max(0, cx - min_side)), int(min(W, cx + min_side))
        b, d = int(max(0, cy - min_side)), int(min(H, cy + min_side))
    if c <= a or d <= b:
        raise ValueError(f"box {tuple(box)} has no pixel inside the {W}x{H} image")
    return np.ascontiguousarray(image[b:d, a:c])


def training_crops(scenario: Scenario, min_area: int = 60,
                   stride: int = 1) -> tuple[list[np.ndarray], np.ndarray]:
    """Crops of every visible weed in every healthy view (every ``stride``-th frame), and
    their species indices.

    Parameters
    ----------
    scenario : Scenario
        A simulated pass.
    min_area : int, default=60
        Smallest visible weed box, px².
    stride : int, default=1
        Use every ``stride``-th frame.

    Returns
    -------
    crops : list of numpy.ndarray
        :func:`crop` of every box.
    labels : numpy.ndarray
        ``(N,)`` species indices.

    Raises
    ------
    ValueError
        ``min_area`` not a finite number >= 0 or ``stride`` not an integer >= 1.
    """
    # stride=0 was "slice step cannot be zero", 1.5 a slice TypeError, a NaN min_area kept
    # every box silently
    validate_params("training_crops", locals(), {"min_area": Interval(float, 0),
                                                 "stride": Interval(int, 1)})
    crops, labels = [], []
    for fr in scenario.frames[::stride]:
        for view in fr.views:
            if view.state != "ok":
                continue
            for wid, box in view.truth_boxes.items():
                x0, y0, x1, y1 = box
                if (x1 - x0) * (y1 - y0) < min_area:
                    continue
                crops.append(crop(view.image, box))
                labels.append(SPECIES.index(scenario.weeds[wid].species))
    return crops, np.array(labels)


def _net_input(crops: list[np.ndarray]) -> np.ndarray:
    """Crops resized to 96 x 96 (area interpolation) and stacked: one (N, 96, 96, 3) batch,
    the form :class:`~agbot_lite.weeds.train.WeedClassifier` takes for training and
    prediction alike."""
    import cv2

    return np.stack([cv2.resize(c, (96, 96), interpolation=cv2.INTER_AREA) for c in crops])


class SceneCNNClassifier:
    """EfficientNet-Lite0 transfer classifier on scenario crops (see the module docstring).

    Parameters
    ----------
    train_frames : int, default=40
        Frames of each training drive.
    train_seed : int, default=101
        Seed of the first drive (the others ``train_seed + 1 ..``); also the classifier's
        seed.
    n_drives : int, default=4
        Training drives (fault-free, weeds twice as dense as the default scenario), cropped
        every second frame.
    epochs : int, default=40
        Head training epochs (early stopping on a validation split).
    fault_rate : float, default=0.9
        Probability that a faulty camera's output is swapped to the look-alike species.
    cache : str or Path or None, default="default"
        Folder for the trained head; ``"default"`` is ``synth.weeds.cache_dir() / "pipeline"``,
        None = no cache.
    progress : bool, default=False
        Show training progress bars.

    Raises
    ------
    ValueError
        A count or seed not a (positive) integer, ``fault_rate`` outside [0, 1], or
        ``cache`` neither None, ``"default"`` nor a folder path (an existing file, or an
        empty or blank string).
    """

    name = "EfficientNet-Lite0 transfer head on scenario crops"
    zone_only = True  # the pipeline asks only about boxes in a nozzle section's zone

    def __init__(self, train_frames: int = 40, train_seed: int = 101, n_drives: int = 4,
                 epochs: int = 40,
                 fault_rate: float = 0.9, cache: str | Path | None = "default",
                 progress: bool = False):
        # -1 drives or frames trained on nothing (found out minutes later); 2.5 failed late
        validate_params("SceneCNNClassifier", locals(), {
            "train_frames": Interval(int, 1), "train_seed": Interval(int, 0),
            "n_drives": Interval(int, 1), "epochs": Interval(int, 1),
            "fault_rate": Interval(float, 0, 1),
            # a file given as the cache trained for minutes, then failed to save the head;
            # "" is Path("."): the head was written into whatever the working directory was
            "cache": Check(lambda c: isinstance(c, (str, Path)) and not (
                isinstance(c, str) and not c.strip()) and not (
                Path(c).exists() and not Path(c).is_dir()),
                "a folder path (not empty, not an existing file), \"default\"",
                allow_none=True)})
        self.train_frames, self.train_seed, self.epochs = train_frames, train_seed, epochs
        self.n_drives = n_drives
        self.fault_rate = fault_rate
        self.progress = progress
        if cache == "default":
            from agbot_lite.synth.weeds import cache_dir

            cache = cache_dir() / "pipeline"
        self.cache = None if cache is None else Path(cache)
        self.model_ = None
        self.validation_accuracy_: float | None = None

    def _key(self) -> str:
        text = f"v2-{self.train_frames}-{self.train_seed}-{self.n_drives}-{self.epochs}"
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    def fit(self) -> SceneCNNClassifier:
        """Train (or load from the cache) the transfer head."""
        from agbot_lite.weeds.train import WeedClassifier

        path = None if self.cache is None else self.cache / f"scene_cnn_{self._key()}.pt"
        if path is not None and path.is_file():
            self.model_ = WeedClassifier.load(path, SPECIES)
            return self
        crops, labels = [], []
        for k in range(self.n_drives):
            scenario = simulate(n_frames=self.train_frames, fault="none",
                                seed=self.train_seed + k, lost_prob=0.0, weed_gap=(0.5, 0.9))
            c, y = training_crops(scenario, stride=2)
            crops += c
            labels.append(y)
        labels = np.concatenate(labels)
        if len(crops) < 30 or len(set(labels.tolist())) < len(SPECIES):
            raise ValueError(f"the training drive gave only {len(crops)} crops; use more frames")
        rng = np.random.default_rng(self.train_seed)
        order = rng.permutation(len(crops))
        n_val = max(len(crops) // 6, 6)
        val, train = order[:n_val], order[n_val:]

        def batch(idx):
            return _net_input([crops[i] for i in idx])

        clf = WeedClassifier("transfer", SPECIES, epochs=self.epochs, n_augment=1,
                             progress=self.progress, seed=self.train_seed)
        clf.fit(batch(train), labels[train], batch(val), labels[val])
        self.validation_accuracy_ = float(clf.score(batch(val), labels[val]))
        self.model_ = clf
        if path is not None:
            clf.save(path)
        return self

    def predict_proba(self, view: CameraView, boxes: list, rng: np.random.Generator) -> np.ndarray:
        """(n_boxes, 3) class probabilities of the network for the boxes in ``view``."""
        if self.model_ is None:
            self.fit()
        if not boxes:
            return np.zeros((0, len(SPECIES)))
        p = np.asarray(self.model_.predict_proba(_net_input([crop(view.image, b) for b in boxes])),
                       float)
        if view.state == "faulty":
            target = [SPECIES.index(LOOK_ALIKE[s]) for s in SPECIES]
            swap = rng.random(len(boxes)) < self.fault_rate
            swapped = np.zeros_like(p)
            for i, j in enumerate(target):  # the look-alike of class i receives i's score
                swapped[:, j] += p[:, i]
            p = np.where(swap[:, None], swapped, p)
        return p


__all__ = ["SceneCNNClassifier", "ThesisConfusionClassifier", "crop", "training_crops"]
