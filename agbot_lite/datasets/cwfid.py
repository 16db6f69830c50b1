"""The Crop/Weed Field Image Dataset (CWFID) format: images, vegetation masks, plant annotations.

A CWFID-format folder holds, for each image number ``NNN``::

    images/NNN_image.png            colour image (CWFID: false colour, see below)
    masks/NNN_mask.png              vegetation truth, single channel: 0 = plant, 255 = soil
    annotations/NNN_annotation.png  plant type per pixel (BGR): green = crop, red = weed
    annotations/NNN_annotation.yaml the same as polygons (only read when the PNG is absent)

(S. Haug, J. Ostermann, CVPPP workshop, ECCV 2014.)  The real images are false colour:
the green channel holds near-infrared and red and blue both hold the red band, so the
image's "RGB" is (R, NIR, R).  Nothing here depends on that; it only explains why green
vegetation indices work on it at all (plants are bright in NIR).

:func:`load_cwfid` reads a folder into :class:`CwfidImage` records (image, vegetation
mask with plant = True, plants); :func:`plant_patches` cuts one square patch per plant.
A folder without ``annotations/`` still loads (images and masks, no plants).  A missing or
unreadable file is an error naming it; nothing is guessed.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from agbot_lite.vision.checks import Check, Interval, validate_params

#: Plant types, index order of the labels that :func:`plant_patches` returns.
PLANT_TYPES = ("crop", "weed")
#: Annotation PNG colours (BGR, as OpenCV reads them) of each plant type.
ANNOTATION_BGR = {"crop": (0, 255, 0), "weed": (0, 0, 255)}
#: Default smallest plant (pixels): smaller annotation components are specks (a few
#: pixels of a neighbour's outline), not plants; 400 px is a 20 x 20 square at 1296 x 966.
MIN_PLANT_AREA = 400
_IMAGE_NAME = re.compile(r"^(\d+)_image\.png$")


@dataclass(frozen=True)
class Plant:
    """One annotated plant.

    ``polygon`` (K, 2) int32 outline (x, y) in pixels; ``type`` 'crop' or 'weed';
    ``box`` (x, y, w, h) in pixels, the axis-aligned bounding box; ``area`` in pixels.

    Parameters
    ----------
    polygon : numpy.ndarray
        ``(K, 2)`` int32 outline ``(x, y)``, pixels.
    type : {"crop", "weed"}
        The plant type.
    box : tuple of int
        ``(x, y, w, h)`` pixels.
    area : int
        Pixels.
    """

    polygon: np.ndarray
    type: str
    box: tuple[int, int, int, int]
    area: int

    @property
    def label(self) -> int:
        """Index of :attr:`type` in :data:`PLANT_TYPES`."""
        return PLANT_TYPES.index(self.type)


@dataclass(frozen=True)
class CwfidImage:
    """One CWFID image: ``image`` (H, W, 3) uint8 RGB, ``mask`` (H, W) bool (plant = True),
    ``plants`` (empty when the folder has no annotations), ``number`` (the NNN), ``path``.

    Parameters
    ----------
    number : str
        The image number ``NNN``.
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    mask : numpy.ndarray
        ``(H, W)`` bool, plant = True.
    plants : tuple of Plant
        The annotated plants.
    path : Path
        The image file.
    annotated : bool
        Whether the folder has annotations (False: ``plants`` is empty by absence, not
        because the image has none).
    """

    number: str
    image: np.ndarray
    mask: np.ndarray
    plants: tuple[Plant, ...]
    path: Path
    annotated: bool


def is_cwfid_folder(root: Path | str) -> bool:
    """True when ``root`` has ``images/`` with at least one ``NNN_image.png`` and ``masks/``.

    Parameters
    ----------
    root : Path or str
        The folder.

    Returns
    -------
    bool
        Whether it has ``images/`` with an ``NNN_image.png`` and ``masks/``.
    """
    root = Path(root)
    images = root / "images"
    return (
        images.is_dir()
        and (root / "masks").is_dir()
        and any(_IMAGE_NAME.match(p.name) and p.is_file() for p in images.iterdir())
    )


def image_numbers(root: Path | str) -> list[str]:
    """The image numbers ``NNN`` of a CWFID folder, sorted; an error when there are none.

    Parameters
    ----------
    root : Path or str
        A CWFID folder.

    Returns
    -------
    list of str
        The ``NNN`` of every ``images/NNN_image.png`` file (not folder), sorted.

    Raises
    ------
    FileNotFoundError
        No ``images/`` folder.
    ValueError
        No image in it.
    """
    root = Path(root)
    if not (root / "images").is_dir():
        raise FileNotFoundError(f"{root} is not a CWFID folder: {root / 'images'} does not exist")
    numbers = sorted(
        m.group(1) for p in (root / "images").iterdir()
        if (m := _IMAGE_NAME.match(p.name)) and p.is_file()  # not a folder named so
    )
    if not numbers:
        raise ValueError(f"{root / 'images'} holds no NNN_image.png file")
    return numbers


def _read(path: Path, flags: int) -> np.ndarray:
    if not path.is_file():
        raise FileNotFoundError(f"missing CWFID file {path}")
    data = np.fromfile(str(path), np.uint8)
    image = cv2.imdecode(data, flags) if data.size else None
    if image is None:
        raise ValueError(f"{path} is not an image OpenCV can read")
    return image


def read_mask(path: Path | str) -> np.ndarray:
    """A CWFID vegetation mask file as bool (H, W), plant = True (the file stores plant as 0).

    Parameters
    ----------
    path : Path or str
        A single-channel 0/255 mask image.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Unreadable, or values other than 0 and 255.
    """
    path = Path(path)
    mask = _read(path, cv2.IMREAD_GRAYSCALE)
    values = np.unique(mask)
    if not np.isin(values, (0, 255)).all():
        # CWFID masks are strictly binary; anything else is not a CWFID mask
        raise ValueError(f"{path} is not a CWFID mask: values {values[:6]} (expected 0 and 255)")
    return mask == 0


def _check_min_area(owner: str, min_area) -> None:
    """``min_area`` must be a finite number >= 0 of pixels (NaN kept every speck silently)."""
    validate_params(owner, {"min_area": min_area}, {"min_area": Interval(float, 0)})


def plants_from_annotation(annotation_bgr: np.ndarray, min_area: int = 0) -> tuple[Plant, ...]:
    """Plants of an annotation image (BGR): one per connected component of each colour.

    ``min_area``: components smaller than this (pixels) are dropped (annotation specks).
    Components are 8-connected; the polygon is the outer contour of the component.

    Parameters
    ----------
    annotation_bgr : numpy.ndarray
        ``(H, W, 3)`` uint8 BGR annotation image (:data:`ANNOTATION_BGR` colours).
    min_area : int, default=0
        Smallest component kept, pixels.

    Returns
    -------
    tuple of Plant
        Sorted top to bottom, then left to right (by box corner).

    Raises
    ------
    ValueError
        ``min_area`` not a finite number >= 0.
    """
    _check_min_area("plants_from_annotation", min_area)
    plants = []
    for kind in PLANT_TYPES:
        layer = np.all(annotation_bgr == ANNOTATION_BGR[kind], axis=2).astype(np.uint8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(layer, connectivity=8)
        for k in range(1, n):
            x, y, w, h, area = (int(v) for v in stats[k])
            if area < min_area:
                continue
            component = (labels[y : y + h, x : x + w] == k).astype(np.uint8)
            contours, _ = cv2.findContours(component, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            outline = max(contours, key=cv2.contourArea).reshape(-1, 2) + (x, y)
            plants.append(Plant(outline.astype(np.int32), kind, (x, y, w, h), area))
    return tuple(sorted(plants, key=lambda p: (p.box[1], p.box[0])))


def plants_from_yaml(
    path: Path | str, shape: tuple[int, int], min_area: int = 0
) -> tuple[Plant, ...]:
    """Plants of a CWFID ``NNN_annotation.yaml`` (polygons with ``type: crop|weed``).

    ``shape`` (H, W) of the image, to clip the polygons and measure their area.
    Needs PyYAML (``pip install pyyaml``); only used when the annotation PNG is absent.

    A polygon may reach past the image (annotators' points on or just over the border): its
    box and area are those of the part inside the image, its ``polygon`` keeps the file's
    points (rounded).  Points must be finite and within one image size of the image,
    ``-W <= x <= 2 W`` and ``-H <= y <= 2 H``: farther ones (``1e30`` became -2147483648
    in the int32 outline) cannot belong to this image, so the file is refused.

    Parameters
    ----------
    path : Path or str
        The ``NNN_annotation.yaml`` file.
    shape : tuple of int
        ``(H, W)`` of the image, pixels.
    min_area : int, default=0
        Smallest polygon kept, pixels (at least 1).

    Returns
    -------
    tuple of Plant
        Sorted top to bottom, then left to right (by box corner).

    Raises
    ------
    ImportError
        PyYAML is not installed.
    ValueError
        Not a CWFID annotation file, an unknown plant type, an entry without points, or a
        point that is not finite (NaN, inf) or lies more than one image size outside the
        image (the message names the file and the entry, counted from 0 in the file's
        ``annotation`` list); ``min_area`` not a finite number >= 0.
    """
    path = Path(path)
    _check_min_area("plants_from_yaml", min_area)
    try:
        import yaml
    except ImportError as error:
        raise ImportError(f"reading {path} needs PyYAML: pip install 'pyyaml>=6,<7'") from error
    try:
        doc = yaml.safe_load(path.read_text())
        entries = doc["annotation"] or []
        polys = [
            (
                e["type"],
                np.stack(  # a one-point "polygon" is stored as scalars
                    [np.atleast_1d(e["points"]["x"]), np.atleast_1d(e["points"]["y"])], 1
                ).astype(np.float64),
            )
            for e in entries
        ]
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        raise ValueError(f"{path} is not a CWFID annotation file: {error}") from error
    plants = []
    height, width = shape
    for i, (kind, points) in enumerate(polys):
        if kind not in PLANT_TYPES:
            raise ValueError(f"{path}: unknown plant type {kind!r} (expected crop or weed)")
        # NaN and 1e30 became -2147483648 in the int32 outline, with only a RuntimeWarning
        if not len(points):  # (an OpenCV assertion in fillPoly, naming no file)
            raise ValueError(f"{path}: annotation entry {i} ({kind}) has no points")
        if not np.all(np.isfinite(points)):
            raise ValueError(f"{path}: annotation entry {i} ({kind}) has a point that is not "
                             f"a finite number: {points.tolist()}")
        x, y = points[:, 0], points[:, 1]
        if np.any((x < -width) | (x > 2 * width) | (y < -height) | (y > 2 * height)):
            raise ValueError(
                f"{path}: annotation entry {i} ({kind}) has a point more than one image size "
                f"outside the {width}x{height} image (x in [{x.min():g}, {x.max():g}], y in "
                f"[{y.min():g}, {y.max():g}]; allowed x in [-{width}, {2 * width}], y in "
                f"[-{height}, {2 * height}])")
        outline = np.round(points).astype(np.int32)
        layer = np.zeros(shape, np.uint8)
        cv2.fillPoly(layer, [outline], 1)
        area = int(layer.sum())
        if area < max(min_area, 1):
            continue
        x, y, w, h = cv2.boundingRect(layer)
        plants.append(Plant(outline, kind, (x, y, w, h), area))
    return tuple(sorted(plants, key=lambda p: (p.box[1], p.box[0])))


def read_cwfid_image(root: Path | str, number: str, min_area: int = MIN_PLANT_AREA) -> CwfidImage:
    """Image ``number`` (e.g. ``"002"``) of the CWFID folder ``root``.

    ``min_area``: plants smaller than this (pixels) are dropped.
    The mask must exist and match the image size; annotations are optional (no
    ``annotations/`` folder: no plants, ``annotated=False``), but when the folder exists
    the image's PNG or YAML must be in it.

    Parameters
    ----------
    root : Path or str
        A CWFID folder.
    number : str
        The image number, e.g. ``"002"``.
    min_area : int, default=MIN_PLANT_AREA
        Smallest plant kept, pixels (:data:`MIN_PLANT_AREA` is 400).

    Returns
    -------
    CwfidImage
        Image, mask and plants.

    Raises
    ------
    FileNotFoundError
        A missing image (or a folder in its place), mask or (with ``annotations/``)
        annotation.
    ValueError
        An unreadable file or sizes that differ; ``min_area`` not a finite number >= 0.
    """
    root = Path(root)
    _check_min_area("read_cwfid_image", min_area)
    path = root / "images" / f"{number}_image.png"
    if not path.is_file():  # 2 for "002" was "missing CWFID file .../2_image.png" alone
        kind = "is a folder, not an image file" if path.is_dir() else "is missing"
        raise FileNotFoundError(
            f"CWFID image {path} {kind} (image numbers are zero-padded strings such as "
            f"'002', as image_numbers lists them; got {number!r})"
        )
    image = cv2.cvtColor(_read(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    mask_path = root / "masks" / f"{number}_mask.png"
    mask = read_mask(mask_path)
    if mask.shape != image.shape[:2]:
        raise ValueError(f"{mask_path} is {mask.shape}, its image {path.name} {image.shape[:2]}")
    folder = root / "annotations"
    if not folder.is_dir():
        return CwfidImage(number, image, mask, (), path, False)
    png, yml = folder / f"{number}_annotation.png", folder / f"{number}_annotation.yaml"
    if png.is_file():
        annotation = _read(png, cv2.IMREAD_COLOR)
        if annotation.shape[:2] != image.shape[:2]:
            raise ValueError(f"{png} is {annotation.shape[:2]}, its image {image.shape[:2]}")
        plants = plants_from_annotation(annotation, min_area)
    elif yml.is_file():
        plants = plants_from_yaml(yml, image.shape[:2], min_area)
    else:
        raise FileNotFoundError(f"missing CWFID annotation {png} (or {yml.name})")
    return CwfidImage(number, image, mask, plants, path, True)


def iter_cwfid(
    root: Path | str, numbers: Sequence[str] | None = None, min_area: int = MIN_PLANT_AREA
) -> Iterator[CwfidImage]:
    """Yield the images of a CWFID folder one at a time (each is ~4 MB in memory).

    Parameters
    ----------
    root : Path or str
        A CWFID folder.
    numbers : sequence of str or None, default=None
        Image numbers to read; None reads all (:func:`image_numbers`).
    min_area : int, default=MIN_PLANT_AREA
        Smallest plant kept, pixels.

    Yields
    ------
    CwfidImage
        One per number, in order.
    """
    for number in image_numbers(root) if numbers is None else numbers:
        yield read_cwfid_image(root, number, min_area)


def load_cwfid(root: Path | str, min_area: int = MIN_PLANT_AREA) -> list[CwfidImage]:
    """All images of a CWFID folder, in number order (see :func:`read_cwfid_image`).

    Parameters
    ----------
    root : Path or str
        A CWFID folder.
    min_area : int, default=MIN_PLANT_AREA
        Smallest plant kept, pixels.

    Returns
    -------
    list of CwfidImage
        Every image.
    """
    return list(iter_cwfid(root, min_area=min_area))


# ----------------------------------------------------------------------------- patches
def square_box(box: tuple[int, int, int, int], margin: float = 0.1) -> tuple[int, int, int]:
    """The square around a (x, y, w, h) box: ``(x0, y0, side)`` in pixels.

    Centred on the box; ``side = round(max(w, h) * (1 + 2 * margin))``, i.e. ``margin`` is
    the fraction of the longer side added on each side (0.1: 10 % context all round).

    Parameters
    ----------
    box : tuple of int
        ``(x, y, w, h)`` pixels.
    margin : float, default=0.1
        Fraction of the longer side added on each side (>= 0).

    Returns
    -------
    tuple of int
        ``(x0, y0, side)`` pixels (``x0``, ``y0`` may be negative).

    Raises
    ------
    ValueError
        ``margin`` not a finite number >= 0, or a box without a positive finite width and
        height.
    """
    if not Interval(float, 0)(margin):  # (True was a margin of 1, '0.1' numpy's TypeError)
        raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
    # (x, y, w) was 'not enough values to unpack', "0000" the box (0, 0, 0, 0) of its letters
    if (isinstance(box, str | bytes) or not hasattr(box, "__len__") or len(box) != 4
            or not all(Interval(float)(v) for v in box)):
        raise ValueError(f"box must be (x, y, w, h) with finite w > 0 and h > 0, got {box!r}")
    x, y, w, h = box
    if w <= 0 or h <= 0:
        # (x, y, w, h), not corners: (10, 10, 0, 0) would give a 1-pixel "square"
        raise ValueError(f"box must be (x, y, w, h) with finite w > 0 and h > 0, got {box}")
    side = max(1, round(max(w, h) * (1 + 2 * margin)))
    cx, cy = x + w / 2, y + h / 2
    return round(cx - side / 2), round(cy - side / 2), side


def crop_square(image: np.ndarray, x0: int, y0: int, side: int, size: int) -> np.ndarray:
    """The ``side`` square at (x0, y0) resized to ``size``; beyond the border it is mirrored.

    Mirroring (``cv2.BORDER_REFLECT_101``) keeps soil texture at the edge instead of black
    bars, which a classifier could otherwise learn as "plants near the border".

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W[, C])``.
    x0, y0 : int
        Top-left corner of the square, pixels (may lie outside the image).
    side : int
        Side of the square, pixels.
    size : int
        Side of the output, pixels.

    Returns
    -------
    numpy.ndarray
        ``(size, size[, C])``, ``image``'s dtype.

    Raises
    ------
    ValueError
        An empty image, ``x0`` or ``y0`` not a whole number, or ``side`` or ``size`` not a
        whole number >= 1.
    """
    if np.ndim(image) < 2 or np.size(image) == 0:
        raise ValueError(f"image must be a non-empty (H, W[, C]) array, got shape "
                         f"{np.shape(image)}")
    # (x0=0.5 or side=10.0 passed and failed in the slicing with "slice indices must be
    # integers"; an integral float is taken as the integer)
    for name, value, low in (("x0", x0, None), ("y0", y0, None), ("side", side, 1),
                             ("size", size, 1)):
        if not (Interval(float, low)(value) and float(value).is_integer()):
            what = "an integer" if low is None else "an integer >= 1"
            raise ValueError(f"{name} must be {what} pixel, got {value!r}")
    x0, y0, side, size = int(x0), int(y0), int(side), int(size)
    h, w = image.shape[:2]
    pad = max(0, -x0, -y0, x0 + side - w, y0 + side - h)
    if pad:
        reflect = min(pad, min(h, w) - 1)
        image = cv2.copyMakeBorder(
            image, reflect, reflect, reflect, reflect, cv2.BORDER_REFLECT_101
        )
        if pad > reflect:  # a square wider than the image itself: fill the rest plainly
            image = cv2.copyMakeBorder(
                image, *(pad - reflect,) * 4, cv2.BORDER_CONSTANT, value=(0, 0, 0)
            )
        x0, y0 = x0 + pad, y0 + pad
    patch = image[y0 : y0 + side, x0 : x0 + side]
    interp = cv2.INTER_AREA if side > size else cv2.INTER_LINEAR
    return cv2.resize(patch, (size, size), interpolation=interp)


@dataclass(frozen=True)
class PlantPatches:
    """Per-plant patches: ``images`` (N, size, size, 3) uint8 RGB, ``labels`` (N,) index into
    ``class_names`` (crop 0, weed 1), ``groups`` (N,) the image number of each plant (for
    grouped cross-validation), ``plants`` the :class:`Plant` records.

    Parameters
    ----------
    images : numpy.ndarray
        ``(N, size, size, 3)`` uint8 RGB.
    labels : numpy.ndarray
        ``(N,)`` int64 index into ``class_names``.
    groups : numpy.ndarray
        ``(N,)`` str image number of each plant.
    plants : tuple of Plant
        ``N`` plant records.
    class_names : tuple of str, default=PLANT_TYPES
        ``("crop", "weed")``.
    """

    images: np.ndarray
    labels: np.ndarray
    groups: np.ndarray
    plants: tuple[Plant, ...]
    class_names: tuple[str, ...] = PLANT_TYPES

    def __len__(self) -> int:
        return len(self.labels)


def plant_patches(
    records: Sequence[CwfidImage], margin: float = 0.1, size: int = 128
) -> PlantPatches:
    """One square patch per annotated plant (:func:`square_box`, :func:`crop_square`).

    ``margin``: context around the plant's bounding box, as a fraction of its longer side
    on each side; ``size``: side of the output patches in pixels.  Images without plants
    contribute nothing; no plant at all is an error.

    Parameters
    ----------
    records : sequence of CwfidImage
        The images.
    margin : float, default=0.1
        Context around each plant's box, fraction of its longer side on each side.
    size : int, default=128
        Side of the patches, pixels (>= 8).

    Returns
    -------
    PlantPatches
        One patch per plant.

    Raises
    ------
    ValueError
        ``size`` not an integer >= 8, ``margin`` not a finite number >= 0, or no annotated
        plant.
    """
    if not Interval(int, 8)(size):  # (64.0 was an OpenCV 'dsize' error, NaN int()'s)
        raise ValueError(f"size must be an integer >= 8 pixels, got {size!r}")
    images, labels, groups, plants = [], [], [], []
    for rec in records:
        for plant in rec.plants:
            images.append(crop_square(rec.image, *square_box(plant.box, margin), size))
            labels.append(plant.label)
            groups.append(rec.number)
            plants.append(plant)
    if not images:
        raise ValueError("no annotated plant in these images (is there an annotations/ folder?)")
    return PlantPatches(
        np.stack(images), np.asarray(labels, np.int64), np.asarray(groups), tuple(plants)
    )


def write_synthetic_cwfid(
    root: Path | str,
    n_images: int = 4,
    shape: tuple[int, int] = (192, 256),
    seed: int = 0,
    annotations: bool = True,
    overwrite: bool = False,
) -> Path:
    """Write a tiny CWFID-format folder of synthetic images (for tests and offline demos).

    Soil is reddish-grey noise; crops are round blobs and weeds elongated ellipses, both
    bright in the green channel like plants in NIR; one plant per image quadrant.
    Returns ``root``.

    Parameters
    ----------
    root : Path or str
        Folder to write into (created).  Existing files at the names it writes are refused
        unless ``overwrite``: pointed at a real CWFID folder it would have replaced the
        first ``n_images`` photos and masks with synthetic ones.
    n_images : int, default=4
        Images to write (an integer >= 1).
    shape : tuple of int, default=(192, 256)
        ``(H, W)`` of every image, pixels: integers of at least 152 each (each of the four
        plants, up to 38 px from its quadrant centre, stays in its quadrant: smaller
        images merged or cut plants, which the reader then dropped).
    seed : int, default=0
        Seed of the soil noise and the plant placement.
    annotations : bool, default=True
        Also write ``annotations/``.
    overwrite : bool, default=False
        Replace files that already exist at the names written.

    Returns
    -------
    Path
        ``root``.

    Raises
    ------
    FileExistsError
        A file to write exists and ``overwrite`` is False (nothing is written then).
    ValueError
        ``n_images`` not an integer >= 1, ``shape`` not two integers >= 152, ``seed`` not an
        integer >= 0, or ``annotations`` / ``overwrite`` not True or False (checked before
        anything is written).
    """
    # -2 wrote nothing without a word; (0, 0) failed in OpenCV after creating the folders
    validate_params("write_synthetic_cwfid", locals(), {
        "n_images": Interval(int, 1),
        "shape": Check(lambda s: isinstance(s, tuple | list) and len(s) == 2
                       and all(Interval(int, 152)(v) for v in s), "two integers >= 152 (H, W)"),
        # seed=True wrote the images of seed 1, -1 was numpy's "expected non-negative
        # integer" and "a" its SeedSequence TypeError; annotations="no" wrote annotations
        "seed": Interval(int, 0),
        "annotations": Check(lambda v: isinstance(v, bool | np.bool_), "True or False"),
        "overwrite": Check(lambda v: isinstance(v, bool | np.bool_), "True or False"),
    })
    root = Path(root)
    targets = [root / sub / f"{i + 1:03d}_{kind}.png" for i in range(n_images)
               for sub, kind in (("images", "image"), ("masks", "mask"))
               + ((("annotations", "annotation"),) if annotations else ())]
    existing = [p for p in targets if p.exists()]
    if existing and not overwrite:
        raise FileExistsError(
            f"write_synthetic_cwfid would overwrite {existing[0]}"
            f"{f' and {len(existing) - 1} more' if len(existing) > 1 else ''}; nothing was "
            "written (choose a new folder, or pass overwrite=True)")
    rng = np.random.default_rng(seed)
    for sub in ("images", "masks") + (("annotations",) if annotations else ()):
        (root / sub).mkdir(parents=True, exist_ok=True)
    h, w = shape
    for i in range(n_images):
        soil = rng.normal(110, 12, (h, w, 1)).clip(0, 255)
        image = np.concatenate([soil, soil * 0.8, soil], axis=2).astype(np.uint8)  # RGB, R = B
        annotation = np.zeros((h, w, 3), np.uint8)
        for k in range(4):
            kind = PLANT_TYPES[(i + k) % 2]
            # one plant per quadrant, jittered: plants never touch, so each is one component
            cx = (2 * (k % 2) + 1) * w // 4 + int(rng.integers(-8, 9))
            cy = (2 * (k // 2) + 1) * h // 4 + int(rng.integers(-8, 9))
            axes = (20, 20) if kind == "crop" else (30, 12)
            layer = np.zeros((h, w), np.uint8)
            cv2.ellipse(layer, (cx, cy), axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
            on = layer > 0
            image[on] = (70, 200, 70) if kind == "crop" else (90, 170, 90)
            annotation[on] = ANNOTATION_BGR[kind]
        mask = np.where(annotation.any(axis=2), 0, 255).astype(np.uint8)
        cv2.imwrite(str(root / "images" / f"{i + 1:03d}_image.png"), image[..., ::-1])
        cv2.imwrite(str(root / "masks" / f"{i + 1:03d}_mask.png"), mask)
        if annotations:
            cv2.imwrite(str(root / "annotations" / f"{i + 1:03d}_annotation.png"), annotation)
    return root
