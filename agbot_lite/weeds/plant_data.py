"""Labelled plant patches from a folder, for ``weeds-train`` and ``weeds-eval``.

Two layouts are recognised automatically:

* a **CWFID-format** folder (``images/``, ``masks/``, ``annotations/``; see
  :mod:`agbot_lite.datasets.cwfid`): one square patch per annotated plant, classes
  ``crop`` and ``weed``, grouped by image;
* a **class-per-folder** image set (``DIR/<class>/<image>``, see
  :mod:`agbot_lite.datasets.image_folder`): every image is one patch, resized to a square.

An image that cannot be read is skipped with a warning naming it (``warnings.warn``; the
commands print these as ``warning:`` lines); a folder with nothing usable, or with fewer
than two classes, is an error naming the folder.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agbot_lite.datasets.cwfid import (
    PLANT_TYPES,
    CwfidImage,
    image_numbers,
    is_cwfid_folder,
    plant_patches,
    read_cwfid_image,
)

#: Patch geometry for CWFID plants: square box around the plant with this margin (fraction
#: of its longer side, on each side), the geometry of the shared README's measurements; the
#: grouped-CV results in docs/weeds.md were measured with it.
PATCH_MARGIN = 0.1


@dataclass(frozen=True)
class PlantData:
    """Patches ``images`` (N, S, S, 3) uint8 RGB, ``labels`` (N,), ``class_names``,
    ``groups`` (N,) the source image of each patch, ``layout`` ('cwfid' or 'folders'),
    ``records`` the CWFID images (empty for class folders), ``skipped`` unreadable files.

    Parameters
    ----------
    images : numpy.ndarray
        ``(N, S, S, 3)`` uint8 RGB patches.
    labels : numpy.ndarray
        ``(N,)`` int class indices.
    class_names : tuple of str
        Class names by index.
    groups : numpy.ndarray
        ``(N,)`` source image of each patch (CWFID number or file path).
    layout : {"cwfid", "folders"}
        The folder layout.
    records : tuple of CwfidImage
        The CWFID images (empty for class folders).
    skipped : tuple of str
        Unreadable files or image numbers.
    """

    images: np.ndarray
    labels: np.ndarray
    class_names: tuple[str, ...]
    groups: np.ndarray
    layout: str
    records: tuple[CwfidImage, ...]
    skipped: tuple[str, ...]


def read_cwfid_records(root: Path) -> tuple[list[CwfidImage], list[str]]:
    """Every readable image of a CWFID folder; unreadable or incomplete ones are skipped
    with a warning naming the file.

    Parameters
    ----------
    root : Path
        A CWFID-format folder.

    Returns
    -------
    records : list of CwfidImage
        The readable images.
    skipped : list of str
        Numbers of the skipped ones.

    Raises
    ------
    ValueError
        No readable image.
    """
    records, skipped = [], []
    for number in image_numbers(root):
        try:
            records.append(read_cwfid_image(root, number))
        except (ValueError, FileNotFoundError) as error:
            warnings.warn(f"skipping CWFID image {number}: {error}", stacklevel=2)
            skipped.append(number)
    if not records:
        raise ValueError(f"{root}: no readable CWFID image (all {len(skipped)} skipped)")
    return records, skipped


def load_plant_data(
    root: Path | str,
    size: int,
    class_names: tuple[str, ...] | None = None,
    margin: float = PATCH_MARGIN,
    need_labels: bool = True,
) -> PlantData:
    """Patches of side ``size`` from a CWFID or class-per-folder ``root``.

    ``class_names``: the classes a trained model expects; the folder's classes must be
    exactly these (a ``ValueError`` says how they differ).  ``need_labels=False`` lets a
    CWFID folder without annotations through (no patches; images and masks only).

    Parameters
    ----------
    root : Path or str
        A CWFID-format or class-per-folder directory.
    size : int
        Patch side, pixels.
    class_names : tuple of str or None, default=None
        The classes a trained model expects; None accepts the folder's.
    margin : float, default=PATCH_MARGIN
        CWFID patch margin, fraction of the plant's longer side on each side.
    need_labels : bool, default=True
        Require annotated plants of at least two classes.

    Returns
    -------
    PlantData
        Patches, labels and groups.

    Raises
    ------
    FileNotFoundError
        ``root`` does not exist, or it has CWFID images (``images/NNN_image.png``) but no
        ``masks/`` folder.
    ValueError
        Classes that differ from ``class_names``, nothing usable, or fewer than two classes
        when ``need_labels``.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"data folder {root} does not exist")
    if is_cwfid_folder(root):
        if class_names is not None and tuple(class_names) != PLANT_TYPES:
            raise ValueError(
                f"{root} is a CWFID folder (classes {list(PLANT_TYPES)}) but the model's "
                f"classes are {list(class_names)}"
            )
        records, skipped = read_cwfid_records(root)
        if not any(r.plants for r in records):
            if need_labels:
                raise ValueError(f"{root}: no annotated plant (annotations/ missing or empty)")
            empty = np.zeros((0, size, size, 3), np.uint8)
            return PlantData(
                empty,
                np.zeros(0, np.int64),
                PLANT_TYPES,
                np.zeros(0),
                "cwfid",
                tuple(records),
                tuple(skipped),
            )
        patches = plant_patches(records, margin=margin, size=size)
        _require_two_classes(patches.labels, PLANT_TYPES, root, need_labels)
        return PlantData(
            patches.images,
            patches.labels,
            PLANT_TYPES,
            patches.groups,
            "cwfid",
            tuple(records),
            tuple(skipped),
        )
    if _has_cwfid_images(root):
        # without masks/ it was read as a class-per-folder set: a model trained to tell
        # the class "images" (photos) from the class "annotations" (their colour maps)
        raise FileNotFoundError(
            f"{root} has CWFID images ({root / 'images'}/NNN_image.png) but no masks folder "
            f"{root / 'masks'}; a CWFID-format folder needs both")
    return _load_folders(root, size, class_names, need_labels)


def _has_cwfid_images(root: Path) -> bool:
    """Whether ``root/images`` holds an ``NNN_image.png`` (with or without ``masks/``)."""
    if not (root / "images").is_dir():
        return False
    try:
        image_numbers(root)
    except ValueError:  # no NNN_image.png in it
        return False
    return True


def _load_folders(root: Path, size: int, class_names, need_labels: bool) -> PlantData:
    from agbot_lite.datasets.image_folder import load_image_folder

    found = sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not found:
        raise ValueError(
            f"{root} is neither a CWFID folder (images/, masks/) nor a class-per-folder "
            f"image set (no sub-folders)"
        )
    if class_names is not None and set(found) != set(class_names):
        raise ValueError(
            f"the classes of {root} ({found}) do not match the model's classes {list(class_names)}"
        )
    data = load_image_folder(root, size=size, class_names=class_names)
    _require_two_classes(data.labels, data.class_names, root, need_labels)
    return PlantData(
        data.images,
        data.labels,
        data.class_names,
        np.asarray([str(p) for p in data.paths]),
        "folders",
        (),
        tuple(str(p) for p in data.skipped),
    )


def _require_two_classes(labels, names, root: Path, need_labels: bool) -> None:
    present = np.unique(labels)
    if need_labels and len(present) < 2:
        only = names[int(present[0])] if len(present) else "none"
        raise ValueError(
            f"{root}: need at least two classes to train, found only {only!r} "
            f"(classes {list(names)})"
        )
