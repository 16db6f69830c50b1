"""The thesis-like confusion of a weed classifier's softmax, shared by every simulated classifier.

A camera's classifier output is modelled in logit space (§6.7 and figs. 6.10-6.12): the
class the camera *believes* it sees gets a margin ``confidence`` over the others, every
logit gets Gaussian noise of std ``noise``, and a weed partly hidden by an occluder gives
weak evidence with its look-alike slightly ahead (``weak_true``, ``weak_look_alike`` times
the margin).  The softmax of those logits is the probability vector.  The three-camera
streams (:mod:`agbot_lite.synth.streams`) and the pipeline's stand-in classifier
(:class:`agbot_lite.classifiers.ThesisConfusionClassifier`) both draw from this model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agbot_lite.vision.checks import Interval, validate_params

#: The species each weed is mistaken for by a faulty camera (fig. 6.10: ragweed and pigweed
#: look alike; cocklebur is taken for ragweed).
LOOK_ALIKE: dict[str, str] = {"ragweed": "pigweed", "pigweed": "ragweed", "cocklebur": "ragweed"}


@dataclass(frozen=True)
class ConfusionModel:
    """Logits of a classifier that sees one class, with noise and occlusion.

    Parameters
    ----------
    confidence : float, default=3.0
        Logit margin of the class the camera believes it sees.
    noise : float, default=0.7
        Standard deviation of the Gaussian logit noise.
    weak_true, weak_look_alike : float, default=0.3, 0.5
        Margins (times ``confidence``) of the true class and of its look-alike when the
        weed is partly hidden.
    """

    confidence: float = 3.0
    noise: float = 0.7
    weak_true: float = 0.3
    weak_look_alike: float = 0.5

    def __post_init__(self) -> None:
        validate_params(
            "ConfusionModel", self.__dict__, {name: Interval(float, 0) for name in self.__dict__}
        )

    def logits(self, noise: np.ndarray, seen: np.ndarray | int, n_classes: int) -> np.ndarray:
        """``noise + confidence * onehot(seen)``; ``noise`` (..., n_classes) drawn by the
        caller (``rng.normal(0, self.noise, ...)``), ``seen`` class index (...)."""
        return noise + self.confidence * np.eye(n_classes)[seen]

    def weak_logits(
        self, noise: np.ndarray, true: np.ndarray | int, look_alike: np.ndarray | int,
        n_classes: int,
    ) -> np.ndarray:
        """Logits of a partly hidden weed: the look-alike slightly ahead of the true class."""
        eye = np.eye(n_classes)
        weak = self.weak_true * eye[true] + self.weak_look_alike * eye[look_alike]
        return noise + self.confidence * weak
