"""Synthetic young weeds of three species on soil, seen from above (thesis ch. 4 dataset).

No real weed dataset can ship with the toolkit, so this module draws one.  Each species
follows its real leaf morphology, because that is what a classifier must learn:

* **giant ragweed** (*Ambrosia trifida*): large leaves in *opposite* pairs (successive
  pairs turned by 90 degrees), deeply three-lobed (older leaves sometimes five-lobed),
  palmate, with one vein running into each lobe;
* **redroot pigweed** (*Amaranthus retroflexus*): *alternate* leaves on a spiral, ovate to
  rhombic, entire but slightly wavy margins, a pale midrib with prominent lateral veins;
* **common cocklebur** (*Xanthium strumarium*): *alternate* leaves, broadly triangular to
  heart-shaped with a notched base, coarsely and irregularly toothed, often shallowly
  three-lobed, three main veins from the base.

Every image varies growth stage (leaf count and size), pose (rotation, position),
scale, leaf colour, lighting (gain and a gradient), soil colour and texture, a cast
shadow, partial occlusion by debris and, optionally, a corn plant as a distractor.
Colours of the three species overlap on purpose: shape, not colour, must decide.

Drawing is polygon filling with OpenCV, about a millisecond per 160x160 image, so a
thousand-image dataset renders in a second or two.  :func:`write_weed_dataset` writes an
image-folder dataset (``split/class/NNNN.png``, the layout of table 4.1) into a cache
folder; :mod:`agbot_lite.datasets.image_folder` loads it, or any real dataset with the
same layout.  ``make_samples`` writes the small committed sample group ``weeds``.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from agbot_lite.config import env_folder, repo_root
from agbot_lite.thesis import SPECIES  # the class names, alphabetical (table 4.6: C, P, R)
from agbot_lite.vision.checks import Check, Interval, validate_params

SAMPLE_GROUP = "weeds"

#: Extra class for the detector: bare soil, corn or debris without a weed.
BACKGROUND = "background"

#: Table 4.1 of the thesis: images per class in each split (cocklebur, pigweed, ragweed).
THESIS_SPLIT = {"train": (544, 505, 552), "val": (65, 62, 69), "test": (65, 62, 69)}


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class RenderParams:
    """Ranges the renderer samples from (all uniform); defaults give a varied dataset.

    Sizes are fractions of the image side; colours are RGB 0-255.

    Parameters
    ----------
    stage : tuple of float, default=(0.0, 1.0)
        Growth stage range, 0 (two leaves) .. 1 (older).
    scale : tuple of float, default=(0.75, 1.15)
        Plant size multiplier range.
    offset : float, default=0.12
        Max centre offset, fraction of the side.
    leaf_green : tuple of float, default=(0.0, 1.0)
        Leaf colour range, 0 yellowish-light .. 1 dark green.
    gain : tuple of float, default=(0.7, 1.3)
        Global illumination gain range.
    gradient : float, default=0.25
        Max illumination gradient across the image.
    shadow : float, default=0.5
        Probability of a cast shadow.
    occlusion : float, default=0.3
        Probability of a debris occluder.
    corn : float, default=0.0
        Probability of a corn plant distractor.
    partial : float, default=0.5
        Background only: probability of a plant mostly off-view.
    noise : float, default=4.0
        Sensor noise sigma, grey levels.

    Raises
    ------
    ValueError
        A range that is not finite ``(low, high)`` with ``low <= high``, ``stage`` not
        within [0, 1], ``scale`` or ``gain`` not > 0, a negative or non-finite
        ``offset``, ``gradient`` or ``noise``, or a probability outside [0, 1].
    """

    stage: tuple[float, float] = (0.0, 1.0)  #: growth stage 0 (two leaves) .. 1 (older)
    scale: tuple[float, float] = (0.75, 1.15)  #: plant size multiplier
    offset: float = 0.12  #: max centre offset (fraction of side)
    leaf_green: tuple[float, float] = (0.0, 1.0)  #: 0 yellowish-light .. 1 dark green
    gain: tuple[float, float] = (0.7, 1.3)  #: global illumination gain
    gradient: float = 0.25  #: max illumination gradient across image
    shadow: float = 0.5  #: probability of a cast shadow
    occlusion: float = 0.3  #: probability of a debris occluder
    corn: float = 0.0  #: probability of a corn plant distractor
    partial: float = 0.5  #: background only: P(a plant mostly off-view)
    noise: float = 4.0  #: sensor noise sigma (grey levels)

    def __post_init__(self) -> None:
        # NaN ranges and probabilities were sampled as NaN (shapes, colours or never/always)
        for name in ("stage", "scale", "leaf_green", "gain"):
            lo, hi = getattr(self, name)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise ValueError(f"RenderParams: {name} must be a finite (low, high) range, got "
                                 f"{getattr(self, name)}")
        # the stage is documented 0..1: (5, 9) drew hundreds of leaves filling the image
        validate_params("RenderParams", {"stage": self.stage}, {"stage": Check(
            lambda r: 0 <= r[0] and r[1] <= 1, "a range within [0, 1]")})
        if self.scale[0] <= 0 or self.gain[0] <= 0:
            raise ValueError(f"RenderParams: scale and gain must be > 0, got {self.scale}, "
                             f"{self.gain}")
        for name in ("offset", "gradient", "noise"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"RenderParams: {name} must be a finite number >= 0, got "
                                 f"{getattr(self, name)}")
        for name in ("shadow", "occlusion", "corn", "partial"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"RenderParams: {name} must be a probability in [0, 1], got "
                                 f"{getattr(self, name)}")


DEFAULT_PARAMS = RenderParams()


# ----------------------------------------------------------------------------- leaf outlines
def _lanceolate(n: int, width: float) -> np.ndarray:
    """Outline of a lanceolate lobe from (0, 0) to (1, 0): shape (2n, 2) in leaf units."""
    t = np.linspace(0.0, 1.0, n)
    w = width * np.sin(np.pi * t**0.75) ** 0.9
    return np.concatenate([np.stack([t, w], 1), np.stack([t[::-1], -w[::-1]], 1)])


def ragweed_leaf(rng: np.random.Generator, n_lobes: int = 3) -> tuple[list[np.ndarray], list]:
    """Deeply palmately lobed leaf: a union of ``n_lobes`` lanceolate lobes (polygons).

    Returns ``(polygons, veins)`` in leaf units: the petiole sits at (0, 0), the leaf
    points along +x with length about 1; veins are (2, 2) segments, one per lobe.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random generator.
    n_lobes : int, default=3
        Lobes (3 or 5 in the renderer).

    Returns
    -------
    polygons : list of numpy.ndarray
        ``n_lobes`` lobe outlines and, last, the palm joining them (``n_lobes + 1``).
    veins : list of numpy.ndarray
        ``n_lobes`` segments of shape (2, 2).
    """
    spread = np.deg2rad(rng.uniform(38, 55))
    angles = (np.arange(n_lobes) - (n_lobes - 1) / 2) * spread
    polys, veins = [], []
    for k, a in enumerate(angles):
        side = abs(k - (n_lobes - 1) / 2)
        length = 1.0 if side == 0 else rng.uniform(0.72, 0.88) / (1 + 0.25 * (side - 1))
        lobe = _lanceolate(14, rng.uniform(0.16, 0.22)) * length
        lobe[:, 0] += 0.12  # lobes join at a palm above the petiole
        c, s = np.cos(a), np.sin(a)
        polys.append(lobe @ np.array([[c, s], [-s, c]]))
        veins.append(np.array([[0.0, 0.0], [0.12 + 0.85 * length * c, 0.85 * length * s]]))
    palm = np.array([[0.0, 0.0], [0.2, -0.12], [0.3, 0.0], [0.2, 0.12]])
    polys.append(palm)
    return polys, veins


def pigweed_leaf(rng: np.random.Generator) -> tuple[list[np.ndarray], list]:
    """Ovate-rhombic leaf with an entire, slightly wavy margin and a pinnate vein set.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random generator.

    Returns
    -------
    polygons : list of numpy.ndarray
        One ``(K, 2)`` outline, leaf units (petiole at (0, 0), tip near (1, 0)).
    veins : list of numpy.ndarray
        ``(2, 2)`` segments: midrib and laterals.
    """
    n = 40
    t = np.linspace(0.0, 1.0, n)
    widest = rng.uniform(0.35, 0.5)
    # rhombic-ovate width profile: rises to the widest point, falls to a blunt tip
    w = np.where(t < widest, (t / widest) ** 0.8, ((1 - t) / (1 - widest)) ** 1.1)
    w = 0.36 * rng.uniform(0.85, 1.1) * w
    w *= 1 + 0.05 * np.sin(2 * np.pi * rng.uniform(4, 6) * t + rng.uniform(0, 6.3))  # wavy
    outline = np.concatenate([np.stack([t, w], 1), np.stack([t[::-1], -w[::-1]], 1)])
    veins = [np.array([[0.0, 0.0], [0.95, 0.0]])]
    for x0 in np.linspace(0.18, 0.75, 5):
        reach = 0.8 * np.interp(x0 + 0.12, t, w)
        for sign in (1, -1):
            veins.append(np.array([[x0, 0.0], [x0 + 0.14, sign * reach]]))
    return [outline], veins


def cocklebur_leaf(rng: np.random.Generator) -> tuple[list[np.ndarray], list]:
    """Broadly triangular / heart-shaped leaf, coarsely toothed, often shallowly 3-lobed.

    Parameters
    ----------
    rng : numpy.random.Generator
        Random generator.

    Returns
    -------
    polygons : list of numpy.ndarray
        ``(K, 2)`` outlines, leaf units (petiole at (0, 0), pointing along +x).
    veins : list of numpy.ndarray
        Vein polylines, leaf units.
    """
    n = 90
    theta = np.linspace(-np.pi, np.pi, n, endpoint=False)
    # polar outline around a centre at x = 0.45: triangle-ish (3-fold) with a cordate notch
    lobed = rng.uniform(0.0, 0.22)
    r = 0.5 * (1 + 0.2 * np.cos(3 * theta) + lobed * np.cos(3 * theta) ** 3)
    r *= 1 + 0.32 * np.cos(theta)  # pointed apex on +x, broad base
    notch = np.exp(-((np.abs(theta) - np.pi) ** 2) / 0.05)
    r *= 1 - 0.35 * notch  # heart-shaped base around the petiole
    teeth = rng.uniform(10, 14)
    phase = (teeth * theta / (2 * np.pi) + rng.uniform(0, 1)) % 1.0
    r *= 1 + 0.13 * phase * rng.uniform(0.7, 1.3, n)  # coarse, irregular saw teeth
    x = 0.42 + 0.62 * r * np.cos(theta)
    y = 0.62 * r * np.sin(theta)
    outline = np.stack([x, y], 1)
    veins = [np.array([[0.1, 0.0], [0.95, 0.0]])]
    for a in (0.9, -0.9):
        veins.append(np.array([[0.1, 0.0], [0.1 + 0.42 * np.cos(a), 0.42 * np.sin(a)]]))
    return [outline], veins


def corn_leaf(rng: np.random.Generator) -> tuple[list[np.ndarray], list]:
    """Long strap-shaped grass leaf with a pale midrib (the crop, a distractor).

    Parameters
    ----------
    rng : numpy.random.Generator
        Random generator.

    Returns
    -------
    polygons : list of numpy.ndarray
        One ``(K, 2)`` outline, leaf units.
    veins : list of numpy.ndarray
        The midrib polyline.
    """
    t = np.linspace(0.0, 1.0, 24)
    w = 0.05 * np.minimum(1.0, 4 * (1 - t)) * rng.uniform(0.8, 1.2)
    bend = rng.uniform(-0.15, 0.15) * t**2
    outline = np.concatenate(
        [np.stack([t, bend + w], 1), np.stack([t[::-1], bend[::-1] - w[::-1]], 1)]
    )
    return [outline], [np.stack([t[:-4], bend[:-4]], 1)]


# ----------------------------------------------------------------------------- plants
@dataclass(frozen=True)
class Leaf:
    """One leaf placed in the image: polygons and veins already in pixel coordinates.

    Parameters
    ----------
    polygons : list of numpy.ndarray
        ``(K, 2)`` outlines, pixels.
    veins : list of numpy.ndarray
        Vein polylines, pixels.
    rgb : numpy.ndarray
        ``(3,)`` float leaf colour, 0-255.
    """

    polygons: list
    veins: list
    rgb: np.ndarray


def _place(points: np.ndarray, origin, angle: float, length: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return (points * length) @ np.array([[c, s], [-s, c]]) + np.asarray(origin, float)


def _leaf_colour(rng: np.random.Generator, greenness: float) -> np.ndarray:
    """Leaf RGB from a shared species-independent range (so colour cannot decide)."""
    light = np.array([110, 160, 60], float)
    dark = np.array([40, 95, 35], float)
    base = light + (dark - light) * greenness
    return base * rng.uniform(0.92, 1.08, 3)


def plant_leaves(
    species: str, centre, size: float, stage: float, rng: np.random.Generator, greenness: float
) -> list[Leaf]:
    """Leaves of one young plant in pixel units (``size``: leaf length of a mature leaf, px).

    ``stage`` 0..1 sets the number of leaves (2 cotyledon-like leaves up to about 8) and
    their sizes; newer (inner) leaves are smaller.  Leaves are returned oldest first, so
    drawing them in order puts young leaves on top, as seen from above.

    Parameters
    ----------
    species : str
        One of :data:`SPECIES`, or ``"corn"``.
    centre : sequence of float
        ``(x, y)`` of the plant, pixels.
    size : float
        Leaf length of a mature leaf, pixels.
    stage : float
        Growth stage, 0..1.
    rng : numpy.random.Generator
        Random generator.
    greenness : float
        Leaf colour, 0 yellowish-light .. 1 dark green.

    Returns
    -------
    list of Leaf
        Oldest first.

    Raises
    ------
    ValueError
        An unknown species.
    """
    if species not in SPECIES and species != "corn":
        raise ValueError(f"unknown species {species!r}; expected one of {SPECIES + ('corn',)}")
    rot = rng.uniform(0, 2 * np.pi)
    leaves: list[Leaf] = []
    base_rgb = _leaf_colour(rng, greenness)
    if species == "ragweed":
        n_pairs = 1 + int(round(stage * 2.4 + rng.uniform(-0.3, 0.3)))
        for p in range(n_pairs):
            length = size * (1.0 - 0.22 * p) * rng.uniform(0.9, 1.05)
            n_lobes = 5 if (p == 0 and stage > 0.7 and rng.random() < 0.4) else 3
            if p == n_pairs - 1 and n_pairs > 1 and rng.random() < 0.5:
                n_lobes = 1 if rng.random() < 0.3 else 3  # the newest pair may be unlobed
            for side in (0.0, np.pi):  # opposite pair
                angle = rot + side + p * np.pi / 2 + rng.normal(0, 0.08)
                if n_lobes == 1:
                    polys, veins = [_lanceolate(14, 0.22)], [np.array([[0, 0], [0.9, 0]])]
                else:
                    polys, veins = ragweed_leaf(rng, n_lobes)
                leaves.append(_make_leaf(polys, veins, centre, angle, length, base_rgb, rng))
    else:
        if species == "corn":
            count = rng.integers(3, 6)
            maker = corn_leaf
            golden = np.pi  # two-ranked (distichous) leaves
        else:
            count = 2 + int(round(stage * 5.5 + rng.uniform(-0.5, 0.5)))
            maker = pigweed_leaf if species == "pigweed" else cocklebur_leaf
            golden = np.deg2rad(137.5)  # alternate, spiral phyllotaxis
        for k in range(count):
            age = (count - k) / count
            length = size * (0.45 + 0.55 * age) * rng.uniform(0.9, 1.1)
            if species == "corn":
                length = size * rng.uniform(1.6, 2.2)
            angle = rot + k * golden + rng.normal(0, 0.12)
            polys, veins = maker(rng)
            leaves.append(_make_leaf(polys, veins, centre, angle, length, base_rgb, rng))
    return leaves


def _make_leaf(polys, veins, centre, angle, length, base_rgb, rng) -> Leaf:
    petiole = 0.08 * length
    origin = np.asarray(centre, float) + petiole * np.array([np.cos(angle), np.sin(angle)])
    return Leaf(
        polygons=[_place(p, origin, angle, length) for p in polys],
        veins=[_place(v, origin, angle, length) for v in veins],
        rgb=base_rgb * rng.uniform(0.9, 1.1),
    )


# ----------------------------------------------------------------------------- soil & scene
def render_soil(height: int, width: int, rng: np.random.Generator) -> np.ndarray:
    """Textured soil, float32 RGB (height, width, 3): clods, pebbles and fine grain.

    Parameters
    ----------
    height, width : int
        Size, pixels.
    rng : numpy.random.Generator
        Random generator.

    Returns
    -------
    numpy.ndarray
        ``(height, width, 3)`` float32 RGB, 0-255 scale (not clipped).
    """
    base = np.array([120, 92, 66], float) * rng.uniform(0.7, 1.2) * rng.uniform(0.94, 1.06, 3)
    coarse = cv2.resize(
        rng.normal(0, 1, (max(2, height // 16), max(2, width // 16))).astype(np.float32),
        (width, height),
        interpolation=cv2.INTER_CUBIC,
    )
    fine = rng.normal(0, 1, (height, width)).astype(np.float32)
    soil = base[None, None, :] * (1 + 0.12 * coarse[..., None] + 0.06 * fine[..., None])
    n_pebbles = int(rng.integers(0, 1 + height * width // 900))
    for _ in range(n_pebbles):
        c = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        tone = tuple(float(v) for v in base * rng.uniform(0.75, 1.35))
        cv2.circle(soil, c, int(rng.integers(1, 4)), tone, -1)
    return soil.astype(np.float32)


def _fill(canvas: np.ndarray, polygons, rgb, mask: np.ndarray | None = None) -> None:
    pts = [np.round(p * 16).astype(np.int32) for p in polygons]  # 4 fractional bits
    cv2.fillPoly(canvas, pts, tuple(float(v) for v in rgb), lineType=cv2.LINE_AA, shift=4)
    if mask is not None:
        cv2.fillPoly(mask, pts, 1, shift=4)


def draw_leaves(
    canvas: np.ndarray,
    leaves: list[Leaf],
    mask: np.ndarray | None = None,
    vein_strength: float = 1.0,
) -> None:
    """Draw leaves (in order) onto a float32 RGB canvas; also fill ``mask`` with 1.

    Parameters
    ----------
    canvas : numpy.ndarray
        ``(H, W, 3)`` float32 RGB, drawn in place.
    leaves : list of Leaf
        In drawing order.
    mask : numpy.ndarray or None, default=None
        ``(H, W)`` uint8, set to 1 under the leaves (in place).
    vein_strength : float, default=1.0
        How much lighter the veins are (0: invisible).
    """
    width = canvas.shape[1]
    for leaf in leaves:
        _fill(canvas, leaf.polygons, leaf.rgb, mask)
        vein_rgb = np.minimum(leaf.rgb * (1 + 0.35 * vein_strength) + 12 * vein_strength, 255)
        thick = max(1, int(round(width / 160)))
        for v in leaf.veins:
            pts = np.round(v * 16).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(
                canvas, [pts], False, tuple(float(c) for c in vein_rgb), thick, cv2.LINE_AA, shift=4
            )


@dataclass(frozen=True)
class WeedImage:
    """A rendered image with its ground truth.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    mask : numpy.ndarray
        ``(H, W)`` bool, True on the labelled plant's leaves.
    label : str
        Species (or ``"background"``).
    box : tuple of int or None
        ``(x0, y0, x1, y1)`` of the plant, pixels; None for background.
    meta : dict, default={}
        ``stage``, ``corn``, ``n_leaves``.
    """

    image: np.ndarray  #: (H, W, 3) uint8 RGB
    mask: np.ndarray  #: (H, W) bool, True on the labelled plant's leaves
    label: str  #: species (or ``"background"``)
    box: tuple[int, int, int, int] | None  #: (x0, y0, x1, y1) of the plant, None for background
    meta: dict = field(default_factory=dict)


def _finish(canvas: np.ndarray, rng: np.random.Generator, params: RenderParams) -> np.ndarray:
    h, w = canvas.shape[:2]
    gain = rng.uniform(*params.gain)
    gy, gx = np.mgrid[0:h, 0:w].astype(np.float32)
    direction = rng.uniform(0, 2 * np.pi)
    ramp = np.cos(direction) * (gx / w - 0.5) + np.sin(direction) * (gy / h - 0.5)
    light = gain * (1 + params.gradient * rng.uniform(-1, 1) * ramp)
    out = canvas * light[..., None] + rng.normal(0, params.noise, canvas.shape).astype(np.float32)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def _occluder(canvas: np.ndarray, rng: np.random.Generator) -> None:
    """Straw or a dry leaf fragment crossing part of the image."""
    h, w = canvas.shape[:2]
    tone = np.array([170, 150, 100]) * rng.uniform(0.7, 1.15)
    if rng.random() < 0.5:  # straw: a thick line from an edge
        p0 = np.array([rng.uniform(0, w), 0 if rng.random() < 0.5 else h])
        p1 = np.array([rng.uniform(0, w), rng.uniform(0.3 * h, 0.7 * h)])
        cv2.line(
            canvas,
            tuple(int(v) for v in p0),
            tuple(int(v) for v in p1),
            tuple(float(v) for v in tone),
            int(rng.integers(2, max(3, w // 25))),
            cv2.LINE_AA,
        )
    else:  # a blob at the border
        c = np.array([rng.choice([0, w]), rng.uniform(0, h)])
        n = 9
        ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
        r = rng.uniform(0.12, 0.25) * w * rng.uniform(0.7, 1.3, n)
        pts = c + np.stack([r * np.cos(ang), r * np.sin(ang)], 1)
        _fill(canvas, [pts], tone * 0.8)


#: Largest side, px, of a rendered weed image (the chapter's images are 64-224 px; 10**6
#: was accepted and failed allocating a 29 GiB array).
MAX_WEED_SIZE = 2048


def _check_size(size: int) -> None:
    """An image side: an integer of at least 32 pixels (smaller plants lose their shape)
    and at most :data:`MAX_WEED_SIZE`."""
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 32:
        raise ValueError(f"size must be an integer of at least 32 pixels, got {size!r}")
    if size > MAX_WEED_SIZE:
        raise ValueError(f"size must be at most MAX_WEED_SIZE = {MAX_WEED_SIZE} pixels, got "
                         f"{size!r}")


def render_weed(
    species: str,
    size: int = 160,
    seed: int | np.random.Generator = 0,
    params: RenderParams = DEFAULT_PARAMS,
    *,
    stage: float | None = None,
    corn: bool | None = None,
) -> WeedImage:
    """Render one young plant of ``species`` (or ``"background"``) in a square image.

    Parameters
    ----------
    species : str
        One of :data:`SPECIES`, or ``"background"`` for soil (possibly with corn) only.
    size : int, default=160
        Image side in pixels (at least 32, at most :data:`MAX_WEED_SIZE`, 2048).
    seed : int or numpy.random.Generator, default=0
        An integer seed or a NumPy Generator; the same seed gives the same pixels.
    params : RenderParams, default=DEFAULT_PARAMS
        Sampling ranges, see :class:`RenderParams`.
    stage : float or None, default=None
        Override the growth stage (0..1); None samples it from ``params.stage``.
    corn : bool or None, default=None
        Force the corn distractor on/off; None samples it from ``params.corn``.

    Returns
    -------
    WeedImage
        The image, the plant's mask and box.

    Raises
    ------
    ValueError
        An unknown species, ``size < 32``, ``stage`` neither None nor a number in [0, 1],
        ``seed`` neither an integer >= 0 nor a Generator, or ``corn`` not True, False or
        None.
    """
    if species not in SPECIES and species != BACKGROUND:
        raise ValueError(f"unknown species {species!r}; expected one of {SPECIES} or 'background'")
    _check_size(size)
    # -5 drew no plant at all, 50 hundreds of leaves, NaN failed naming nothing; seed=True
    # rendered seed 1, 2.5 was numpy's SeedSequence TypeError; corn="no" forced the corn on
    validate_params("render_weed", locals(), {
        "stage": Check(Interval(float, 0, 1), str(Interval(float, 0, 1)), allow_none=True),
        "seed": Check(lambda v: isinstance(v, np.random.Generator) or Interval(int, 0)(v),
                      f"{Interval(int, 0)} or a numpy Generator"),
        "corn": Check(lambda v: isinstance(v, (bool, np.bool_)), "True, False or None",
                      allow_none=True)})
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    stage = float(rng.uniform(*params.stage)) if stage is None else float(stage)
    canvas = render_soil(size, size, rng)
    mask = np.zeros((size, size), np.uint8)
    with_corn = (rng.random() < params.corn) if corn is None else corn
    if species == BACKGROUND:
        with_corn = with_corn or rng.random() < 0.4
    leaves: list[Leaf] = []
    centre = size * (0.5 + rng.uniform(-params.offset, params.offset, 2))
    leaf_len = size * 0.36 * rng.uniform(*params.scale) * (0.75 + 0.35 * stage)
    greenness = rng.uniform(*params.leaf_green)
    if species != BACKGROUND:
        leaves = plant_leaves(species, centre, leaf_len, stage, rng, greenness)
    elif rng.random() < params.partial:
        # a plant mostly outside the view: what a detector's off-centre window sees
        name = SPECIES[int(rng.integers(len(SPECIES)))]
        a = rng.uniform(0, 2 * np.pi)
        edge = size * (0.5 + rng.uniform(0.55, 0.8) * np.array([np.cos(a), np.sin(a)]))
        draw_leaves(canvas, plant_leaves(name, edge, leaf_len, stage, rng, greenness))
    corn_leaves: list[Leaf] = []
    if with_corn:
        cc = np.array([rng.choice([0.1, 0.9]) * size, rng.uniform(0, size)])
        corn_leaves = plant_leaves("corn", cc, size * 0.3, 0.5, rng, rng.uniform(0.2, 0.8))
    # cast shadow: the plant silhouette shifted and blurred darkens the soil
    if rng.random() < params.shadow and (leaves or corn_leaves):
        shade = np.zeros((size, size), np.float32)
        shift = (
            rng.uniform(0.03, 0.08) * size * np.array([np.cos(a := rng.uniform(0, 6.3)), np.sin(a)])
        )
        for leaf in leaves + corn_leaves:
            _fill(shade, [p + shift for p in leaf.polygons], (1.0,))
        shade = cv2.GaussianBlur(shade, (0, 0), size / 60)
        canvas *= (1 - rng.uniform(0.25, 0.5) * shade)[..., None]
    draw_leaves(canvas, corn_leaves)
    draw_leaves(canvas, leaves, mask, vein_strength=1.0 if species == "pigweed" else 0.5)
    if rng.random() < params.occlusion:
        _occluder(canvas, rng)
    image = _finish(canvas, rng, params)
    ys, xs = np.nonzero(mask)
    box = (
        None
        if len(xs) == 0
        else (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)
    )
    meta = {"stage": stage, "corn": bool(with_corn), "n_leaves": len(leaves)}
    return WeedImage(image, mask.astype(bool), species, box, meta)


def render_batch(
    labels: list[str] | tuple[str, ...],
    size: int = 160,
    seed: int = 0,
    params: RenderParams = DEFAULT_PARAMS,
) -> np.ndarray:
    """Render one image per label: (N, size, size, 3) uint8.  Deterministic in ``seed``.

    Parameters
    ----------
    labels : list of str or tuple of str
        Species (or ``"background"``) of every image.
    size : int, default=160
        Image side, pixels (in [32, :data:`MAX_WEED_SIZE`]).
    seed : int, default=0
        Seed (each image gets its own spawned stream).
    params : RenderParams, default=DEFAULT_PARAMS
        Sampling ranges.

    Returns
    -------
    numpy.ndarray
        ``(N, size, size, 3)`` uint8 RGB.

    Raises
    ------
    ValueError
        ``labels`` one string or not a list or tuple of strings, ``seed`` not an integer
        >= 0, or as :func:`render_weed`.
    """
    # "ragweed" rendered the labels 'r', 'a', ...; True was seed 1, 2.5 numpy's TypeError
    validate_params("render_batch", locals(), {
        "labels": Check(lambda v: isinstance(v, (list, tuple))
                        and all(isinstance(label, str) for label in v),
                        "a list or tuple of species names (not one string)"),
        "seed": Interval(int, 0)})
    seeds = np.random.SeedSequence(seed).spawn(len(labels))
    _check_size(size)
    out = np.empty((len(labels), size, size, 3), np.uint8)
    for k, (label, s) in enumerate(zip(labels, seeds, strict=True)):
        out[k] = render_weed(label, size, np.random.default_rng(s), params).image
    return out


# ----------------------------------------------------------------------------- datasets
@dataclass(frozen=True)
class WeedDataset:
    """Images in memory: ``images`` (N, H, W, 3) uint8 RGB, ``labels`` (N,) int.

    Parameters
    ----------
    images : numpy.ndarray
        ``(N, H, W, 3)`` uint8 RGB.
    labels : numpy.ndarray
        ``(N,)`` int64 index into ``class_names``.
    class_names : tuple of str
        Class names by index.
    """

    images: np.ndarray
    labels: np.ndarray
    class_names: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.labels)


def make_weed_dataset(
    n_per_class: int | tuple[int, ...],
    size: int = 160,
    seed: int = 0,
    classes: tuple[str, ...] = SPECIES,
    params: RenderParams = DEFAULT_PARAMS,
) -> WeedDataset:
    """Render a balanced (or per-class sized) dataset in memory, classes interleaved.

    Parameters
    ----------
    n_per_class : int or tuple of int
        Images per class: one count (>= 1), or one per class (each >= 0, not all 0).
        NumPy integers are accepted.
    size : int, default=160
        Image side, pixels (in [32, :data:`MAX_WEED_SIZE`]).
    seed : int, default=0
        Seed of the order and the images.
    classes : tuple of str, default=SPECIES
        Class names (species or ``"background"``), at least one.
    params : RenderParams, default=DEFAULT_PARAMS
        Sampling ranges.

    Returns
    -------
    WeedDataset
        Shuffled images and labels.

    Raises
    ------
    ValueError
        ``classes`` empty or not a tuple (or list) of names; ``n_per_class`` neither an
        integer >= 1 nor one integer >= 0 per class with at least one > 0 (a float such as
        2.0, or all-zero counts, an empty dataset, included); ``seed`` not an integer >= 0.
    """
    validate_params("make_weed_dataset", locals(), {"classes": Check(
        lambda c: isinstance(c, tuple | list) and len(c) > 0
        and all(isinstance(n, str) for n in c), "a non-empty tuple of class names"),
        "seed": Interval(int, 0)})  # (True was seed 1, 2.5 numpy's SeedSequence TypeError)
    validate_params("make_weed_dataset", locals(), {"n_per_class": Check(
        lambda n: Interval(int, 1)(n) or (
            isinstance(n, tuple | list) and len(n) == len(classes)
            and all(Interval(int, 0)(c) for c in n) and sum(n) > 0),
        f"an integer >= 1 or one non-negative count (integer) per class of {tuple(classes)}, "
        "not all 0")})
    counts = (int(n_per_class),) * len(classes) if Interval(int)(n_per_class) else tuple(
        int(c) for c in n_per_class)
    labels = np.concatenate([np.full(c, k) for k, c in enumerate(counts)]).astype(np.int64)
    order = np.random.default_rng(seed).permutation(len(labels))
    labels = labels[order]
    images = render_batch([classes[k] for k in labels], size, seed, params)
    return WeedDataset(images, labels, tuple(classes))


def split_sizes(n_train_per_class: int) -> dict[str, int]:
    """Per-class split sizes in the ~80/10/10 proportions of table 4.1.

    Parameters
    ----------
    n_train_per_class : int
        Training images per class (>= 1).

    Returns
    -------
    dict of str to int
        ``{"train": n, "val": m, "test": m}``, ``m = max(1, round(n / 8))``.

    Raises
    ------
    ValueError
        ``n_train_per_class`` not an integer >= 1.
    """
    # NaN passed "< 1" and failed in int(round()) with a message naming nothing
    validate_params("split_sizes", locals(), {"n_train_per_class": Interval(int, 1)})
    other = max(1, int(round(n_train_per_class / 8)))
    return {"train": n_train_per_class, "val": other, "test": other}


def cache_dir() -> Path:
    """Where generated datasets go: ``AGBOT_CACHE`` or ``out/cache`` (gitignored).

    Returns
    -------
    Path
        The folder (``AGBOT_CACHE`` resolved as the other folder variables, see
        :mod:`agbot_lite.config`; it need not exist yet).

    Raises
    ------
    ValueError
        ``AGBOT_CACHE`` names a file, or has leading or trailing whitespace and names nothing
        (a folder named with the stray space was created, silently).
    """
    override = env_folder("AGBOT_CACHE", "a cache folder")
    return override if override is not None else repo_root() / "out" / "cache"


def _ours(root: Path) -> bool:
    """True when ``root`` is missing, empty or holds a marker of :func:`write_weed_dataset`.

    Decided from one listing of the folder: a writer creates ``.writing`` before anything
    else and writes ``.complete`` before it removes ``.writing``, so every listing of a
    folder being written shows a marker.  Three separate tests (``.complete``, ``.writing``,
    then "any file") could miss both while a concurrent writer started or finished between
    them, and call the folder somebody else's.
    """
    try:
        names = {p.name for p in root.iterdir()}
    except FileNotFoundError:
        return True
    return not names or bool(names & {".complete", ".writing"})


def _files_of_key(text: str) -> list[Path] | None:
    """The image paths (relative to the root) a run of :func:`write_weed_dataset` with the
    marker text ``text`` writes, or None when ``text`` is not a key of this function.

    A key is ``[sizes, size, seed, classes, params]`` (JSON); the run writes
    ``split/class/NNNN.png`` for ``NNNN < sizes[split]``, nothing else.  Names that are not
    plain folder names (``..``, ``a/b``) make it no key: nothing outside the root is named.
    """
    try:
        sizes, _size, _seed, classes, _params = json.loads(text)
    except (ValueError, TypeError):
        return None
    if not isinstance(sizes, dict) or not isinstance(classes, list):
        return None
    names = [*sizes, *classes]
    if not all(isinstance(n, str) and n not in ("", ".", "..") and Path(n).name == n
               for n in names):
        return None
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0
               for n in sizes.values()):
        return None
    return [Path(split, c, f"{i:04d}.png")
            for split, n in sizes.items() for c in classes for i in range(n)]


def _read_marker(path: Path) -> str | None:
    """The text of a marker, or None when it is missing (a concurrent writer may remove
    ``.writing`` at any instant, so "exists, then read" could fail in between)."""
    try:
        return path.read_text()
    except (FileNotFoundError, IsADirectoryError):
        return None


def _remove_earlier_run(root: Path, texts: list[str]) -> None:
    """Delete the images the earlier runs with marker texts ``texts`` wrote in ``root``.

    Only the paths their keys name (:func:`_files_of_key`); a marker that is no key names
    nothing.  Class and split folders left empty go too; anything else stays.
    """
    folders: set[Path] = set()
    for text in texts:
        for rel in _files_of_key(text) or ():
            (root / rel).unlink(missing_ok=True)
            folders.update((root / rel.parent, root / rel.parent.parent))
    for folder in sorted(folders, key=lambda f: len(f.parts), reverse=True):
        try:
            folder.rmdir()  # only when empty
        except OSError:
            pass


def _check_sizes(sizes: dict[str, int]) -> dict[str, int]:
    """``write_weed_dataset(sizes=...)``: a non-empty ``{split folder name: count >= 1}``."""
    validate_params("write_weed_dataset", {"sizes": sizes}, {"sizes": Check(
        lambda v: isinstance(v, dict) and len(v) > 0, "a non-empty dict {split: images per "
        "class}")})
    for split, n in sizes.items():
        # a split of 0 was refused later by make_weed_dataset, naming n_per_class
        if not isinstance(split, str) or split in ("", ".", "..") or "/" in split \
                or "\\" in split:
            raise ValueError(f"write_weed_dataset: sizes keys must be split folder names "
                             f"like 'train', got {split!r}")
        if not Interval(int, 1)(n):
            raise ValueError(f"write_weed_dataset: sizes[{split!r}] (images per class of the "
                             f"{split} split) must be an integer >= 1, got {n!r}")
    return sizes


def write_weed_dataset(
    root: Path | str | None = None,
    n_train_per_class: int = 200,
    size: int = 160,
    seed: int = 0,
    classes: tuple[str, ...] = SPECIES,
    params: RenderParams = DEFAULT_PARAMS,
    sizes: dict[str, int] | None = None,
    progress: bool = False,
) -> Path:
    """Write ``root/{train,val,test}/<class>/NNNN.png``; reuse it when already complete.

    ``progress=True`` shows a tqdm bar over the images while a dataset is rendered (none
    when the cache already holds it); it advances one split at a time.

    ``root`` defaults to a folder in :func:`cache_dir` named after the arguments' hash, so
    repeated calls with the same arguments render only once.  Splits use different seeds
    (disjoint images).  Each PNG appears at once, complete (written beside it, then renamed),
    so two writers filling the same cache folder at the same time (notebooks run in
    parallel by the test suite) never read a half-written image.  A folder this function
    wrote earlier with other settings (other ``sizes`` or ``classes``, ...) is rewritten:
    the images that earlier run wrote (its ``.complete`` or ``.writing`` marker names them)
    are removed first, so no stale image is mixed in; files it did not write stay.
    Returns ``root``.

    Parameters
    ----------
    root : Path or str or None, default=None
        Output folder; None is a folder in :func:`cache_dir` named after the arguments.
    n_train_per_class : int, default=200
        Training images per class (:func:`split_sizes` gives the others).
    size : int, default=160
        Image side, pixels (in [32, :data:`MAX_WEED_SIZE`]).
    seed : int, default=0
        Base seed (each split derives its own).
    classes : tuple of str, default=SPECIES
        Class names.
    params : RenderParams, default=DEFAULT_PARAMS
        Sampling ranges.
    sizes : dict of str to int or None, default=None
        ``{split: images per class}`` instead of :func:`split_sizes`: a non-empty dict
        whose keys are folder names (``"train"``, ...) and whose counts are integers >= 1
        (a split of 0 images would be an empty folder a loader cannot use).
    progress : bool, default=False
        Show a tqdm bar.

    Returns
    -------
    Path
        ``root``.

    Raises
    ------
    ValueError
        ``size`` not an integer of at least 32 pixels, ``seed`` not an integer >= 0,
        ``sizes`` not as above (the message names the split); ``root`` a file, or a folder
        holding files this function did not write (they would be overwritten).  All
        checked before anything is written.
    """
    _check_size(size)
    validate_params("write_weed_dataset", locals(), {"seed": Interval(int, 0)})
    sizes = split_sizes(n_train_per_class) if sizes is None else _check_sizes(sizes)
    key = json.dumps(
        [sizes, size, seed, list(classes), params.__dict__], sort_keys=True, default=str
    )
    digest = hashlib.sha1(key.encode()).hexdigest()[:10]
    given = root is not None
    root = Path(root) if given else cache_dir() / f"weeds-{digest}"
    done, writing = root / ".complete", root / ".writing"
    if done.exists() and done.read_text() == key:
        return root
    if root.exists() and not root.is_dir():
        raise ValueError(f"{root} is a file, not a folder")
    # a given folder that holds files but none of this function's markers is somebody
    # else's: its images would be overwritten (0000.png, ...); the cache's folders are ours
    if given and not _ours(root):
        raise ValueError(f"{root} holds files write_weed_dataset did not write; give an empty "
                         "or new folder")
    # an earlier run with other settings (other sizes or classes) left its images here: a
    # loader would read both datasets mixed.  Its markers name what it wrote, so those go
    # (and nothing else).  A writer with these settings already running here (".writing"
    # holds this key) removed them before it wrote its marker.
    earlier = [t for t in map(_read_marker, (done, writing)) if t is not None]
    if key in earlier:
        earlier = []
    root.mkdir(parents=True, exist_ok=True)
    writing.write_text(key)  # (first: a second writer of the same folder sees the marker)
    if earlier:
        done.unlink(missing_ok=True)  # (an interruption must not leave it claiming the old key)
        _remove_earlier_run(root, earlier)
    bar = tqdm(
        total=sum(sizes.values()) * len(classes),
        desc="rendering weeds",
        unit="image",
        disable=not progress,
        leave=False,
        mininterval=0,  # one update per split: show each
    )
    for k, (split, n) in enumerate(sizes.items()):
        data = make_weed_dataset(n, size, seed * 1000 + 17 * k + 1, classes, params)
        bar.update(len(data.labels))
        for c in classes:
            (root / split / c).mkdir(parents=True, exist_ok=True)
        counters = dict.fromkeys(classes, 0)
        for image, label in zip(data.images, data.labels, strict=True):
            name = classes[label]
            path = root / split / name / f"{counters[name]:04d}.png"
            counters[name] += 1
            encoded = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))[1]
            partial = path.with_name(f".{path.name}.{os.getpid()}-{threading.get_ident()}.part")
            partial.write_bytes(encoded.tobytes())
            os.replace(partial, path)
    bar.close()
    done.write_text(key)
    writing.unlink(missing_ok=True)
    return root


# ----------------------------------------------------------------------------- scenes
@dataclass(frozen=True)
class Scene:
    """A field image with several plants and their boxes (for the detector).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    boxes : numpy.ndarray
        ``(K, 4)`` float ``(x0, y0, x1, y1)`` pixels.
    labels : tuple of str
        Species of each box.
    """

    image: np.ndarray  #: (H, W, 3) uint8 RGB
    boxes: np.ndarray  #: (K, 4) x0, y0, x1, y1 pixels
    labels: tuple[str, ...]  #: species of each box


def render_scene(
    species: tuple[str, ...] | list[str] = ("ragweed", "pigweed", "cocklebur"),
    height: int = 240,
    width: int = 400,
    plant_size: float = 60.0,
    seed: int = 0,
    corn: bool = True,
    positions: np.ndarray | None = None,
    occluders: int = 0,
) -> Scene:
    """Several plants on one soil patch (plus a corn row), with their bounding boxes.

    ``plant_size`` is the leaf length of a mature leaf in pixels; ``positions`` (K, 2)
    optionally fixes the plant centres (x, y), otherwise they are spread without overlap.

    Parameters
    ----------
    species : tuple of str or list of str, default=("ragweed", "pigweed", "cocklebur")
        One plant per entry.
    height, width : int, default=240, 400
        Image size, pixels.
    plant_size : float, default=60.0
        Leaf length of a mature leaf, pixels.
    seed : int, default=0
        Random seed.
    corn : bool, default=True
        Draw a corn row along the top.
    positions : numpy.ndarray or None, default=None
        ``(K, 2)`` plant centres ``(x, y)`` pixels; None spreads them across the image.
    occluders : int, default=0
        Debris occluders drawn over the scene.

    Returns
    -------
    Scene
        Image, boxes and labels (a plant with no visible pixel gets no box).

    Raises
    ------
    ValueError
        ``plant_size`` not a finite length > 0 px (NaN drew no plant, silently), an image
        smaller than 32x32, a negative number of occluders or ``seed`` not an integer >= 0.
    """
    if not (np.isfinite(plant_size) and plant_size > 0):
        raise ValueError(f"plant_size must be a finite leaf length > 0 px, got {plant_size}")
    # 0 or 2.5 reached cv2.resize as OpenCV errors; -1 occluders drew none, silently
    validate_params("render_scene", locals(), {
        "height": Interval(int, 32), "width": Interval(int, 32), "occluders": Interval(int, 0),
        "seed": Interval(int, 0)})  # (NaN reached numpy's SeedSequence as a TypeError)
    rng = np.random.default_rng(seed)
    canvas = render_soil(height, width, rng)
    if positions is None:
        xs = (np.arange(len(species)) + 0.5) / max(1, len(species)) * width
        positions = np.stack(
            [
                xs + rng.uniform(-0.05, 0.05, len(species)) * width,
                rng.uniform(0.35, 0.65, len(species)) * height,
            ],
            1,
        )
    positions = np.asarray(positions, float)
    if corn:
        for x in np.arange(0.15, 1.0, 0.35) * width:
            leaves = plant_leaves("corn", (x, 0.08 * height), plant_size * 0.9, 0.5, rng, 0.5)
            draw_leaves(canvas, leaves)
    boxes, labels = [], []
    for name, centre in zip(species, positions, strict=True):
        mask = np.zeros((height, width), np.uint8)
        leaves = plant_leaves(
            name,
            centre,
            plant_size * rng.uniform(0.85, 1.1),
            rng.uniform(0.4, 1.0),
            rng,
            rng.uniform(0, 1),
        )
        draw_leaves(canvas, leaves, mask, 1.0 if name == "pigweed" else 0.5)
        ys, xs = np.nonzero(mask)
        if len(xs):
            boxes.append((xs.min(), ys.min(), xs.max() + 1, ys.max() + 1))
            labels.append(name)
    for _ in range(occluders):
        _occluder(canvas, rng)
    image = _finish(canvas, rng, RenderParams(gain=(0.95, 1.05), gradient=0.1))
    return Scene(image, np.asarray(boxes, float).reshape(-1, 4), tuple(labels))


@dataclass(frozen=True)
class Sequence:
    """A video-like sequence: frames, which plants are in view and the scenario of each frame.

    Parameters
    ----------
    frames : numpy.ndarray
        ``(T, S, S, 3)`` uint8 RGB.
    visible : numpy.ndarray
        ``(T, n_species)`` float, visible leaf-area fraction per species.
    scenario : numpy.ndarray
        ``(T,)`` str, the situation of each frame (:data:`SITUATIONS`).
    class_names : tuple of str
        Species order of ``visible``.
    """

    frames: np.ndarray  #: (T, S, S, 3) uint8 RGB
    visible: np.ndarray  #: (T, n_species) float, visible leaf-area fraction per species
    scenario: np.ndarray  #: (T,) str, the scenario label of each frame
    class_names: tuple[str, ...]


#: The four situations of the synthetic sequence (cf. the video tests of §4.4); the
#: ``scenario`` field of :class:`Sequence` (and of the committed sample files) holds them.
SITUATIONS = ("one weed", "two weeds", "weed leaving view", "partial occlusion")


def render_sequence(frames_per_scenario: int = 15, size: int = 160, seed: int = 0) -> Sequence:
    """A camera sliding over a strip of field, in four situations (:data:`SITUATIONS`).

    1. one pigweed in view all the time; 2. a ragweed and a pigweed side by side;
    3. a cocklebur that drifts out of the view; 4. a ragweed progressively hidden by a
    straw-coloured occluder.  ``visible[t, k]`` is the fraction of frame ``t`` covered by
    species ``k`` (ground truth for the evidence chapter).

    Parameters
    ----------
    frames_per_scenario : int, default=15
        Frames per situation.
    size : int, default=160
        Frame side, pixels.
    seed : int, default=0
        Random seed.

    Returns
    -------
    Sequence
        ``4 * frames_per_scenario`` frames.

    Raises
    ------
    ValueError
        ``frames_per_scenario < 1``, ``size < 32`` (a size of 0 was an OpenCV assertion) or
        ``seed`` not an integer >= 0.
    """
    validate_params("render_sequence", locals(), {
        "frames_per_scenario": Interval(int, 1), "size": Interval(int, 32),
        "seed": Interval(int, 0)})
    rng = np.random.default_rng(seed)
    T = frames_per_scenario
    frames, visible, scen = [], [], []
    plans = [
        [("pigweed", (0.5, 0.5))],
        [("ragweed", (0.3, 0.5)), ("pigweed", (0.75, 0.5))],
        [("cocklebur", (0.5, 0.5))],
        [("ragweed", (0.5, 0.5))],
    ]
    for s, plan in enumerate(plans):
        strip_w = 3 * size
        strip = render_soil(size, strip_w, rng)
        masks = []
        for name, (fx, fy) in plan:
            m = np.zeros((size, strip_w), np.uint8)
            cx = (fx * size + size) if s != 2 else size  # scenario 3: centred in the first frame
            leaves = plant_leaves(
                name, (cx, fy * size), size * 0.3, 0.7, rng, rng.uniform(0.3, 0.7)
            )
            draw_leaves(strip, leaves, m, 1.0 if name == "pigweed" else 0.5)
            masks.append((name, m))
        for t in range(T):
            if s == 2:  # the camera moves on and the plant leaves the view
                x0 = int(round(size / 2 + t / max(1, T - 1) * size * 1.5))
            else:  # the camera sways around the plants
                x0 = int(round(size + 0.15 * size * np.sin(2 * np.pi * t / T)))
            frame = strip[:, x0 : x0 + size].copy()
            vis = np.zeros(len(SPECIES))
            occ = np.zeros((size, size), np.uint8)
            if s == 3:  # an occluder slides over the plant
                reach = int(round((t + 1) / T * 0.8 * size))
                cv2.rectangle(occ, (0, 0), (reach, size), 1, -1)
                tone = np.array([165, 145, 100], np.float32)
                frame = np.where(occ[..., None] > 0, tone, frame)
            for name, m in masks:
                area = (m[:, x0 : x0 + size] > 0) & (occ == 0)
                vis[SPECIES.index(name)] += area.mean()
            fr = _finish(
                frame,
                np.random.default_rng(seed * 7919 + s * 100 + t),
                RenderParams(gain=(0.95, 1.05), gradient=0.05),
            )
            frames.append(fr)
            visible.append(vis)
            scen.append(SITUATIONS[s])
    return Sequence(np.stack(frames), np.stack(visible), np.array(scen), SPECIES)


# ----------------------------------------------------------------------------- samples
def make_samples(folder: Path) -> list[Path]:
    """The committed sample group ``weeds``.

    * ``<species>_<k>.png`` (3 per species) and ``background_0.png``: 160x160 examples;
    * ``sequence.npz``: the video-like sequence (frames, visible fractions, scenarios).

    ``python -m agbot_lite make-samples`` adds ``sequence_probs.csv``, the per-frame class
    probabilities of a small trained classifier (:mod:`agbot_lite.samples`; a generator
    runs no classifier).

    Parameters
    ----------
    folder : Path
        Output folder (created).

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, name in enumerate(SPECIES + (BACKGROUND,)):
        for j in range(3 if name != BACKGROUND else 1):
            weed = render_weed(name, 160, seed=1000 * k + j)
            path = folder / f"{name}_{j}.png"
            cv2.imwrite(str(path), cv2.cvtColor(weed.image, cv2.COLOR_RGB2BGR))
            paths.append(path)
    seq = render_sequence(frames_per_scenario=10, size=112, seed=0)
    path = folder / "sequence.npz"
    np.savez_compressed(
        path,
        frames=seq.frames,
        visible=np.round(seq.visible, 4),
        scenario=seq.scenario,
        class_names=np.array(seq.class_names),
    )
    paths.append(path)
    return paths


def scene_windows(
    n_scenes: int,
    window: int = 96,
    seed: int = 0,
    plant_size: float = 36.0,
    negatives_per_scene: int = 1,
    height: int = 240,
    width: int = 400,
) -> WeedDataset:
    """Training windows for a sliding-window detector, cut from :func:`render_scene` fields.

    Each scene holds the three species once (random order).  Every plant gives one
    window centred on it (jittered, side 1.0-1.3 x its box) labelled with its species;
    ``negatives_per_scene`` random windows overlapping no plant by more than 0.15 IoU
    are labelled ``"background"``.  All windows are resized to ``window`` pixels.
    Classes: :data:`SPECIES` + ``("background",)``.

    Parameters
    ----------
    n_scenes : int
        Scenes rendered.
    window : int, default=96
        Output window side, pixels.
    seed : int, default=0
        Random seed.
    plant_size : float, default=36.0
        Leaf length of a mature leaf, pixels (:func:`render_scene`).
    negatives_per_scene : int, default=1
        Background windows per scene (fewer when none is found in 50 tries each).
    height, width : int, default=240, 400
        Scene size, pixels.

    Returns
    -------
    WeedDataset
        ``(N, window, window, 3)`` windows, classes :data:`SPECIES` + ``("background",)``.
    """
    rng = np.random.default_rng(seed)
    classes = SPECIES + (BACKGROUND,)
    images, labels = [], []
    for s in range(n_scenes):
        order = tuple(SPECIES[k] for k in rng.permutation(len(SPECIES)))
        scene = render_scene(order, height, width, plant_size, seed=seed * 100_003 + s)
        pad = width
        big = cv2.copyMakeBorder(scene.image, pad, pad, pad, pad, cv2.BORDER_REFLECT_101)

        def cut(cx, cy, side, big=big, pad=pad):
            x0, y0 = int(round(cx - side / 2)) + pad, int(round(cy - side / 2)) + pad
            crop = big[y0 : y0 + int(side), x0 : x0 + int(side)]
            return cv2.resize(crop, (window, window), interpolation=cv2.INTER_AREA)

        for box, label in zip(scene.boxes, scene.labels, strict=True):
            side = max(box[2] - box[0], box[3] - box[1]) * rng.uniform(1.0, 1.3)
            jitter = rng.uniform(-0.08, 0.08, 2) * side
            images.append(
                cut((box[0] + box[2]) / 2 + jitter[0], (box[1] + box[3]) / 2 + jitter[1], side)
            )
            labels.append(classes.index(label))
        made = 0
        for _ in range(50 * negatives_per_scene):
            if made >= negatives_per_scene:
                break
            side = window * rng.uniform(0.7, 1.6)
            cx, cy = (
                rng.uniform(side / 2, width - side / 2),
                rng.uniform(side / 2, height - side / 2),
            )
            cand = np.array([cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2])
            inter_w = np.clip(
                np.minimum(cand[2], scene.boxes[:, 2]) - np.maximum(cand[0], scene.boxes[:, 0]),
                0,
                None,
            )
            inter_h = np.clip(
                np.minimum(cand[3], scene.boxes[:, 3]) - np.maximum(cand[1], scene.boxes[:, 1]),
                0,
                None,
            )
            inter = inter_w * inter_h
            areas = (scene.boxes[:, 2] - scene.boxes[:, 0]) * (
                scene.boxes[:, 3] - scene.boxes[:, 1]
            )
            overlap = inter / (side**2 + areas - inter)
            if overlap.max(initial=0) < 0.15:
                images.append(cut(cx, cy, side))
                labels.append(classes.index(BACKGROUND))
                made += 1
    return WeedDataset(np.stack(images), np.asarray(labels, np.int64), classes)
