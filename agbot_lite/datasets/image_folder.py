"""Image-folder datasets: ``root/<class>/*.png|jpg`` (optionally under ``train/val/test``).

The synthetic weeds are written in this layout (:func:`agbot_lite.synth.weeds.write_weed_dataset`)
and a folder of real photos with the same layout loads the same way.  A file OpenCV cannot
read is skipped with a warning naming it; a class folder with no readable image is an error.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class ImageFolder:
    """Loaded images: ``images`` (N, S, S, 3) uint8 RGB when resized, else a list.

    Parameters
    ----------
    images : numpy.ndarray or list of numpy.ndarray
        ``(N, S, S, 3)`` uint8 RGB, or a list of ``(H, W, 3)`` uint8 RGB images.
    labels : numpy.ndarray
        ``(N,)`` int64 index into ``class_names``.
    class_names : tuple of str
        Class names by index.
    paths : tuple of Path
        ``N`` source files.
    skipped : tuple of Path
        Unreadable files.
    """

    images: np.ndarray | list
    labels: np.ndarray  #: (N,) int64 index into ``class_names``
    class_names: tuple[str, ...]
    paths: tuple[Path, ...]
    skipped: tuple[Path, ...]  #: unreadable files

    def __len__(self) -> int:
        return len(self.labels)


def read_rgb(path: Path | str) -> np.ndarray | None:
    """An image file as (H, W, 3) uint8 RGB, or None when OpenCV cannot decode it.

    Parameters
    ----------
    path : Path or str
        The image file.

    Returns
    -------
    numpy.ndarray or None
        ``(H, W, 3)`` uint8 RGB.
    """
    data = np.fromfile(str(path), np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    return None if image is None else cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _check_side(size, allow_none: bool = False) -> None:
    """Raise ``ValueError`` unless ``size`` is an integer >= 1 (pixels), or None if allowed."""
    if allow_none and size is None:
        return
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
        # 0 or -1 reached cv2.resize as an OpenCV assertion, 8.0 as "Can't parse 'dsize'"
        raise ValueError(f"size must be an integer >= 1 px{' or None' if allow_none else ''}, "
                         f"got {size!r}")


def resize_square(image: np.ndarray, size: int) -> np.ndarray:
    """``image`` resized to ``size`` x ``size`` (area interpolation when shrinking).

    How :func:`load_image_folder` makes every image one square patch (the aspect ratio is
    not kept).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W[, C])``.
    size : int
        Side of the output, px.

    Returns
    -------
    numpy.ndarray
        ``(size, size[, C])``, ``image``'s dtype.

    Raises
    ------
    ValueError
        ``size`` not an integer >= 1, or ``image`` not a non-empty (H, W) or (H, W, C)
        array.
    """
    _check_side(size)
    if not isinstance(image, np.ndarray) or image.ndim not in (2, 3) or image.size == 0:
        raise ValueError(f"image must be a non-empty (H, W) or (H, W, C) array, got "
                         f"{getattr(image, 'shape', type(image).__name__)}")
    interp = cv2.INTER_AREA if min(image.shape[:2]) > size else cv2.INTER_LINEAR
    return cv2.resize(image, (size, size), interpolation=interp)


def load_image_folder(
    root: Path | str, size: int | None = 160, class_names: tuple[str, ...] | None = None
) -> ImageFolder:
    """Load ``root/<class>/<image>``; classes sorted by name unless ``class_names`` is given.

    ``size`` resizes every image to ``size`` x ``size`` (area interpolation when shrinking)
    so they stack into one array; ``None`` keeps them as a list at their own sizes.

    Parameters
    ----------
    root : Path or str
        The folder, one sub-folder per class.
    size : int or None, default=160
        Side of the square every image is resized to, px; None keeps the sizes.
    class_names : tuple of str or None, default=None
        Classes to load, in label order (other sub-folders are ignored); None loads every
        sub-folder, sorted by name.

    Returns
    -------
    ImageFolder
        Images, labels and paths.

    Raises
    ------
    FileNotFoundError
        ``root`` does not exist.
    ValueError
        ``size`` not an integer >= 1 (or None), no class folder, a missing or repeated class
        folder, or a class folder without a readable image.
    """
    root = Path(root)
    _check_side(size, allow_none=True)
    if not root.is_dir():
        raise FileNotFoundError(f"image folder {root} does not exist")
    found = sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    names = tuple(class_names) if class_names is not None else tuple(found)
    if not names:
        raise ValueError(f"{root} has no class sub-folders (expected {root}/<class>/<image>)")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:  # the same folder under two labels
        raise ValueError(f"class_names repeat {repeated}")
    missing = [n for n in names if n not in found]
    if missing:
        raise ValueError(f"{root} lacks the class folder(s) {missing}; found {found}")
    images, labels, paths, skipped = [], [], [], []
    for k, name in enumerate(names):
        # a sub-folder named like an image ("x.png/") is not an image: skip it, not crash
        files = sorted(p for p in (root / name).iterdir()
                       if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
        n_ok = 0
        for path in files:
            image = read_rgb(path)
            if image is None:
                warnings.warn(f"skipping unreadable image {path}", stacklevel=2)
                skipped.append(path)
                continue
            if size is not None:
                image = resize_square(image, size)
            images.append(image)
            labels.append(k)
            paths.append(path)
            n_ok += 1
        if n_ok == 0:
            raise ValueError(
                f"class folder {root / name} holds no readable image "
                f"(suffixes {', '.join(IMAGE_SUFFIXES)})"
            )
    stacked = np.stack(images) if size is not None else images
    return ImageFolder(stacked, np.asarray(labels, np.int64), names, tuple(paths), tuple(skipped))


def load_splits(
    root: Path | str, size: int | None = 160, splits: tuple[str, ...] = SPLITS
) -> dict[str, ImageFolder]:
    """Load ``root/<split>/<class>/...`` for each split, every split with the first one's classes.

    Later splits are loaded with the first split's class names (in its label order), so a
    label means the same class in every split; a later split with a missing or an extra
    class folder is an error (an extra folder's images would otherwise be dropped unseen).

    Parameters
    ----------
    root : Path or str
        The folder holding one sub-folder per split.
    size : int or None, default=160
        As :func:`load_image_folder`.
    splits : tuple of str, default=SPLITS
        The split folders (``("train", "val", "test")``).

    Returns
    -------
    dict of str to ImageFolder
        One per split.

    Raises
    ------
    FileNotFoundError
        A split folder is missing.
    ValueError
        A later split lacks one of the first split's class folders or holds one more.
    """
    root = Path(root)
    out = {}
    for split in splits:
        if not (root / split).is_dir():
            raise FileNotFoundError(
                f"{root} has no '{split}' folder (expected {root}/{split}/<class>/)"
            )
        first = next(iter(out.values())).class_names if out else None
        if first is not None:
            extra = sorted(p.name for p in (root / split).iterdir() if p.is_dir()
                           and not p.name.startswith(".") and p.name not in first)
            if extra:
                raise ValueError(f"split '{split}' ({root / split}) has class folder(s) "
                                 f"{extra} that the first split '{splits[0]}' lacks; its "
                                 f"classes are {list(first)}")
        out[split] = load_image_folder(root / split, size, first)
    return out
