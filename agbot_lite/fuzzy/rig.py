"""The thesis's two-camera rig (§7.2-7.3) computed from its images: homography and boxes.

The images are read by :mod:`agbot_lite.datasets.two_camera` (``../shared``); here the
vision layer's estimators run on them: the left-to-right homography fitted on the rig's
checkerboard (eq. 7.8's role) and the plant boxes of each weed distance, the inputs of the
fuzzy confidence of §7.4-7.5.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.datasets.two_camera import (
    IMAGE_SIZE,
    LEFT_MAT_REGION,
    available_distances,
    checkerboard_pair,
    weed_pair,
)
from agbot_lite.vision.boxes import PlantBoxDetector, box_center, fixed_size_box
from agbot_lite.vision.two_camera import TwoCameraHomography


def rig_homography(method: str = "least_squares", pattern: str = "7x7") -> np.ndarray:
    """The rig's left -> right homography fitted on its checkerboard pair (eq. 7.8's role).

    Parameters
    ----------
    method : str, default="least_squares"
        Estimator of :class:`~agbot_lite.vision.two_camera.TwoCameraHomography`.
    pattern : str, default="7x7"
        Inner-corner grid of the checkerboard (``"COLSxROWS"``).

    Returns
    -------
    numpy.ndarray
        ``(3, 3)`` homography, left image pixels -> right image pixels.
    """
    return (
        TwoCameraHomography(pattern, estimators=(method,))
        .fit(*checkerboard_pair(), order="bgr")
        .fits[method]
        .H
    )


def rig_boxes(
    placement: str = "center", box_size: tuple[float, float] | None = (500.0, 350.0)
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(left, right) plant boxes for every distance of ``placement``, nearest first.

    Boxes come from :class:`~agbot_lite.vision.boxes.PlantBoxDetector` (the left camera
    restricted to :data:`LEFT_MAT_REGION`).  With ``box_size=(w, h)`` each box is replaced by
    a fixed-size box on the detection's centre, as the thesis does (§7.3.1); ``None``
    keeps the tight detector boxes.

    Parameters
    ----------
    placement : {"center", "corner"}, default="center"
        Which image set of the rig.
    box_size : tuple of float or None, default=(500.0, 350.0)
        ``(width, height)`` of the fixed-size boxes in pixels; None keeps the detector boxes.

    Returns
    -------
    dict of str to tuple of numpy.ndarray
        ``{distance: (left box, right box)}``, boxes ``(x0, y0, x1, y1)`` float px.

    Raises
    ------
    NoPlantFound
        The detector found no plant in an image.
    """
    detectors = (PlantBoxDetector(region=LEFT_MAT_REGION), PlantBoxDetector())
    out = {}
    for distance in available_distances(placement):
        images = weed_pair(placement, distance)
        boxes = [d.detect(im, order="bgr").box for d, im in zip(detectors, images, strict=True)]
        if box_size is not None:
            boxes = [fixed_size_box(box_center(b), box_size, IMAGE_SIZE) for b in boxes]
        out[distance] = (boxes[0], boxes[1])
    return out
