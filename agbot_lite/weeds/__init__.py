"""Weed classification: models in plain torch, training, metrics, detection (ch. 4, §7.3).

torch is imported only when one of these names is used (lazy attributes), so
``import agbot_lite.weeds`` stays light.

Public API
----------
``efficientnet_lite0(pretrained=True)``
    the 1000-class ImageNet EfficientNet-Lite0 (:mod:`agbot_lite.weeds.models`), eval mode;
``imagenet_preprocess(image_rgb_uint8)``
    (H, W, 3) uint8 -> (3, 224, 224) normalised tensor;
``EndToEndCNN``, ``TransferModel``, ``VGG16``
    the networks; ``WeedClassifier`` trains and saves them (:mod:`agbot_lite.weeds.train`);
``confusion_matrix``, ``classification_report``, ``inference_time``
    :mod:`agbot_lite.weeds.metrics`;
``SlidingWindowDetector``, ``nms``
    :mod:`agbot_lite.weeds.detect`.
"""

from __future__ import annotations

from agbot_lite._lazy import lazy_exports

_EXPORTS = {
    "efficientnet_lite0": "models",
    "imagenet_preprocess": "models",
    "preprocess_batch": "models",
    "EfficientNetLite0": "models",
    "EndToEndCNN": "models",
    "TransferModel": "models",
    "VGG16": "models",
    "WeedClassifier": "train",
    "Augment": "train",
    "confusion_matrix": "metrics",
    "classification_report": "metrics",
    "report_from_predictions": "metrics",
    "inference_time": "metrics",
    "SlidingWindowDetector": "detect",
    "nms": "detect",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
