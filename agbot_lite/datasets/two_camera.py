"""The thesis's two-camera rig images in ``../shared/data/two-camera`` (read in place).

Layout: ``checkerboard/l.jpg, r.jpg`` (7x7 inner corners); ``center/`` and ``corner/``
with ``{distance}_{left|right}.jpg`` for a weed at ``tooclose``, ``close``, ``med`` and
``far`` (``corner`` has no ``tooclose``); ``ragweed/``.  All 1280x720 BGR JPEGs.

The thesis names the four distances "too close", "close", "far" and "too far"
(§7.3.1, about 8 to 36 inches from the cameras); :data:`THESIS_NAMES` maps the file names
to the fuzzy system's term names.  This module only reads the images; the rig's
homography and plant boxes are computed in :mod:`agbot_lite.fuzzy.rig`.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from agbot_lite.datasets.shared import require_shared

#: File-name distances, nearest first.
DISTANCES = ("tooclose", "close", "med", "far")

#: File-name distance -> the fuzzy system's term (figs. 7.8-7.10).
THESIS_NAMES = {"tooclose": "too_close", "close": "close", "med": "far", "far": "too_far"}

#: The mat seen by the left camera, as a polygon in its 1280x720 image: it excludes the
#: tan floor along the left edge and in the top-right corner (fixed rig, fixed polygon).
LEFT_MAT_REGION = ((180, 0), (820, 0), (1280, 280), (1280, 720), (20, 720))

#: Image size of the rig's cameras, (width, height).
IMAGE_SIZE = (1280, 720)


def two_camera_dir() -> Path:
    """``<shared>/data/two-camera``; raises ``SharedDataMissing`` when absent."""
    return require_shared("data", "two-camera")


def read_image(path: Path) -> np.ndarray:
    """A BGR uint8 image from disk; clear errors for a missing or unreadable file.

    Parameters
    ----------
    path : Path
        The image file.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8 BGR.

    Raises
    ------
    FileNotFoundError
        No such file.
    IsADirectoryError
        ``path`` is a folder.
    ValueError
        OpenCV cannot decode it.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"image {path} is a folder, not an image file")
    if not path.is_file():
        raise FileNotFoundError(f"image {path} does not exist")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"{path} could not be read as an image")
    return image


def checkerboard_pair() -> tuple[np.ndarray, np.ndarray]:
    """The rig's checkerboard pair (left, right), BGR."""
    root = two_camera_dir() / "checkerboard"
    return read_image(root / "l.jpg"), read_image(root / "r.jpg")


def weed_pair(placement: str, distance: str) -> tuple[np.ndarray, np.ndarray]:
    """The weed at ``distance`` in the ``placement`` ('center' or 'corner') set, (left, right).

    Parameters
    ----------
    placement : {"center", "corner"}
        The image set.
    distance : str
        One of :data:`DISTANCES`.

    Returns
    -------
    tuple of numpy.ndarray
        ``(left, right)``, each ``(720, 1280, 3)`` uint8 BGR.

    Raises
    ------
    ValueError
        Unknown ``placement`` or ``distance``.
    SharedDataMissing
        The rig's images are not on this machine.
    """
    if placement not in ("center", "corner"):
        raise ValueError(f"placement must be 'center' or 'corner', got {placement!r}")
    if distance not in DISTANCES:
        raise ValueError(f"distance must be one of {DISTANCES}, got {distance!r}")
    root = two_camera_dir() / placement
    return read_image(root / f"{distance}_left.jpg"), read_image(root / f"{distance}_right.jpg")


def available_distances(placement: str) -> list[str]:
    """Distances for which both images of ``placement`` exist, nearest first.

    Parameters
    ----------
    placement : {"center", "corner"}
        The image set.

    Returns
    -------
    list of str
        Names from :data:`DISTANCES`.

    Raises
    ------
    ValueError
        Unknown ``placement`` (it gave an empty list, and ``rig_boxes`` an empty dict).
    """
    if placement not in ("center", "corner"):
        raise ValueError(f"placement must be 'center' or 'corner', got {placement!r}")
    root = two_camera_dir() / placement
    return [
        d
        for d in DISTANCES
        if (root / f"{d}_left.jpg").is_file() and (root / f"{d}_right.jpg").is_file()
    ]
