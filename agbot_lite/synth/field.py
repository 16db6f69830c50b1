"""Synthetic crop field seen by a pinhole camera, with exact labels and crop-row truth.

The renderer works per pixel on the ground plane: every pixel's viewing ray is intersected
with the flat ground ``Z = 0`` (one vectorised NumPy expression for the whole image), and the
ground point ``(X, Y)`` (metres; ``X`` across the rows, ``Y`` along them) decides what the
pixel sees: a crop plant, a weed or soil.  The scene itself is defined by hashing integer
coordinates (row index, plant index, weed cell) with the seed, so it is infinite, the same
for every camera pose, and a forward drive (:func:`render_drive`) sees the same plants move
through the image.

Camera model (thesis fig. 3.2(a): a camera on the front of the vehicle, tilted down)
-----------------------------------------------------------------------------------------
The camera sits at ``(x0, y0, h)`` (``h`` = ``cam_height`` in metres, ``(x0, y0)`` = the
vehicle's position on the ground).  Camera axes: ``x`` right, ``y`` down, ``z`` forward
(OpenCV).  With pitch ``theta`` (down from horizontal), the optical axis is
``(0, cos theta, -sin theta)`` in the world; roll turns the camera about its optical axis,
then yaw turns it about the world's vertical axis.  A pixel ``(u, v)`` (integer
coordinates at pixel centres, principal point ``(cx, cy) = (width / 2, height / 2)``, the
convention of CRBD's ``column = width / 2 + c``) looks along ``d = R (u - cx, v - cy, f)``
and meets the ground at ``t = h / (-d_Z)`` (only when ``d_Z < 0``; rays above the horizon,
or ground farther than :data:`MAX_RANGE`, see the sky).

Crop rows
---------
Row ``k`` (``k = 0 .. n_rows - 1``) runs along ``X_k(Y) = lateral_offset +
(k - (n_rows - 1) / 2) * row_spacing + curvature * Y**2 / 2`` (a gentle parabola when
``curvature != 0``).  Plants sit every ``plant_spacing`` metres along it, with jitter,
random size (growth stage) and a chance ``gap_prob`` of being missing.

Ground truth in CRBD ``.crp`` form
----------------------------------
For each image row ``v`` the truth gives ``c`` (column of the central crop row minus
``width / 2``) and ``d`` (inter-row distance in pixels), see
:class:`agbot_lite.datasets.crbd.CropRowTruth`.  Here both come from the exact projection
of the row centre lines: ``u_k(v)`` is found where the ray of image row ``v`` crosses row
``k``, then ``c = u_0(v) - width / 2`` and ``d = (u_{+1}(v) - u_{-1}(v)) / 2`` for the
central row ``0`` and its two neighbours.  For straight rows and zero roll this is exact
(an image row then sees the ground at one depth, so the three crossings are equally
spaced); with roll or curvature the two spacings differ slightly and ``d`` is their mean,
the best the ``.crp`` form can say.
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.vision.camera import (  # noqa: F401  (camera_rotation: re-exported)
    CameraPose,
    camera_rotation,
    ground_coordinates,
    project_ground,
)
from agbot_lite.vision.checks import Interval, validate_params

#: Label values of :attr:`FieldFrame.labels`.
SOIL, CROP, WEED = 0, 1, 2
LABEL_NAMES = {SOIL: "soil", CROP: "crop", WEED: "weed"}

SKY_RGB = (186, 196, 210)

#: Most crop rows a :class:`FieldParams` may have (750 m of field at the default spacing).
#: Rendering hashes a table for every row, so its time grows with ``n_rows`` even where the
#: rows are out of view: 1000 rows render as fast as 7, 10**6 took 17 s, 10**7 hung.
MAX_ROWS = 1000


@dataclass(frozen=True)
class FieldParams(CameraPose):
    """Every knob of the synthetic field.  Lengths in metres, angles in degrees.

    The camera and vehicle fields are those of :class:`agbot_lite.vision.camera.CameraPose`
    (a ``FieldParams`` is a camera pose); :func:`render_drive` moves the vehicle.

    Parameters
    ----------
    width, height : int, default=320, 240
        Camera: image size in pixels (each >= 16).
    focal_px : float, default=290.0
        Focal length in pixels.
    cam_height : float, default=1.2
        Height above the ground, m.
    pitch_deg : float, default=40.0
        Down from horizontal, in (0, 90).
    yaw_deg : float, default=0.0
        Heading relative to the rows, + turns right, in (-60, 60).
    roll_deg : float, default=0.0
        Roll, in (-45, 45).
    x0, y0 : float, default=0.0
        Vehicle: the camera's position on the ground (across and along the rows), m.
    n_rows : int, default=7
        Rows: number of crop rows, an integer in [1, :data:`MAX_ROWS`] (1000; the renderer
        hashes every row, so 10**7 rows hung).  :func:`render_field` and
        :func:`render_drive` need the central row and one row each side of it (so
        ``n_rows >= 3``), :func:`render_image` any count.
    row_spacing : float, default=0.75
        Distance between rows, m.
    lateral_offset : float, default=0.0
        Of the row pattern, + right, m.
    curvature : float, default=0.0
        1/m; rows bend by ``curvature * Y**2 / 2``.
    plant_spacing : float, default=0.16
        Along a row, m.
    plant_size : float, default=0.10
        Mean plant radius (the growth stage), m, below ``row_spacing / 2``.
    plant_size_jitter : float, default=0.25
        Relative, in [0, 1).
    plant_jitter : float, default=0.02
        Plant position scatter, m.
    gap_prob : float, default=0.03
        Chance of a missing plant, in [0, 1].
    weed_pressure : float, default=0.05
        Weeds: chance in [0, 1] that a weed cell holds a weed.
    weed_cell : float, default=0.3
        Cell size, m: one weed per cell at most.
    weed_size : float, default=0.05
        Maximum weed radius, m, up to ``weed_cell``.
    weed_patchiness : float, default=0.5
        0 uniform, 1 weeds only in patches.
    soil_rgb : tuple of int, default=(128, 100, 76)
        Scene: soil colour, 0-255.
    soil_texture : float, default=0.18
        Relative amplitude of the soil texture.
    soil_moisture : float, default=0.3
        0-1, how much of the soil is darker wet patches.
    residue : float, default=0.05
        0-1, cover of straw fragments (yellowish, counted as soil).
    shadow_strength : float, default=0.0
        0 none, 1 black.
    shadow_cover : float, default=0.3
        Fraction of the ground in shadow.
    glare : float, default=0.0
        0-1, strength of a sun flare.
    glare_pos : tuple of float, default=(0.7, 0.05)
        ``(x, y)`` of the flare as fractions of the image.
    glare_radius : float, default=0.45
        Fraction of the image diagonal (> 0).
    exposure : float, default=1.0
        Gain (> 0).
    white_balance : tuple of float, default=(1.0, 1.0, 1.0)
        Per-channel R, G, B gains (> 0): the colour of the light, e.g. bluish skylight in
        shade.
    contrast : float, default=1.0
        About mid-grey (> 0).
    gamma : float, default=1.0
        Display gamma (> 0).
    noise_sigma : float, default=3.0
        Sensor noise, grey levels, independent per channel (>= 0).
    jpeg_quality : int, default=90
        0 = no compression; otherwise (10-100) the image goes through a JPEG round trip
        with 4:2:0 chroma subsampling, like CRBD's JPEG files.

    Raises
    ------
    ValueError
        A field outside its range (the message names it).
    """

    # the camera fields (width ... roll_deg, x0, y0) come from vision.camera.CameraPose
    n_rows: int = 7
    row_spacing: float = 0.75
    lateral_offset: float = 0.0
    curvature: float = 0.0
    plant_spacing: float = 0.16
    plant_size: float = 0.10
    plant_size_jitter: float = 0.25
    plant_jitter: float = 0.02
    gap_prob: float = 0.03
    weed_pressure: float = 0.05
    weed_cell: float = 0.3
    weed_size: float = 0.05
    weed_patchiness: float = 0.5
    soil_rgb: tuple[int, int, int] = (128, 100, 76)
    soil_texture: float = 0.18
    soil_moisture: float = 0.3
    residue: float = 0.05
    shadow_strength: float = 0.0
    shadow_cover: float = 0.3
    glare: float = 0.0
    glare_pos: tuple[float, float] = (0.7, 0.05)
    glare_radius: float = 0.45
    exposure: float = 1.0
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    contrast: float = 1.0
    gamma: float = 1.0
    noise_sigma: float = 3.0
    jpeg_quality: int = 90

    def __post_init__(self):
        def need(ok: bool, message: str) -> None:
            if not ok:
                raise ValueError(f"FieldParams: {message}")

        def sized(value, n: int) -> bool:
            return isinstance(value, (tuple, list, np.ndarray)) and len(value) == n

        # first, and for every field: the range tests below let NaN through (x0, curvature,
        # soil_texture, ... rendered garbage) and infinity where only a lower bound is
        # checked; this override also skips CameraPose's own finiteness test.  Every number,
        # alone or in a tuple or list: a list skipped it (glare_pos=[nan, 0] rendered a black
        # image), True was read as 1 and "0.1" failed in a comparison below
        # the integer fields have their own type tests (and messages) below
        integers = ("width", "height", "n_rows", "jpeg_quality")
        for name in (f.name for f in dataclasses.fields(self)):
            value = getattr(self, name)
            parts = value if isinstance(value, (tuple, list, np.ndarray)) else (value,)
            need(all(Interval(float)(v) or (name in integers and (
                     isinstance(v, bool) or not isinstance(v, numbers.Real))) for v in parts),
                 f"{name} must be finite numbers (not bools or text), got {value!r}")
        need(self.width >= 16 and self.height >= 16, f"image must be >= 16x16, got "
             f"{self.width}x{self.height}")
        # no cap let height=10**6 allocate gigabytes of float images before anything failed
        need(all(isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                 for v in (self.width, self.height)) and max(self.width, self.height) <= 4096,
             f"width and height must be integers of at most 4096 px, got "
             f"{self.width!r}x{self.height!r}")
        need(self.focal_px > 0, f"focal_px must be > 0, got {self.focal_px}")
        need(self.cam_height > 0, f"cam_height must be > 0 m, got {self.cam_height}")
        need(0 < self.pitch_deg < 90, f"pitch_deg must be in (0, 90), got {self.pitch_deg}")
        need(abs(self.yaw_deg) < 60, f"yaw_deg must be in (-60, 60), got {self.yaw_deg}")
        need(abs(self.roll_deg) < 45, f"roll_deg must be in (-45, 45), got {self.roll_deg}")
        # 2.5 passed ">= 1" and failed later as an IndexError naming nothing; 10**7 hung
        validate_params("FieldParams", {"n_rows": self.n_rows},
                        {"n_rows": Interval(int, 1, MAX_ROWS)})
        need(self.row_spacing > 0, f"row_spacing must be > 0 m, got {self.row_spacing}")
        need(self.plant_spacing > 0, f"plant_spacing must be > 0 m, got {self.plant_spacing}")
        need(0 <= self.plant_size < self.row_spacing / 2,
             f"plant_size must be in [0, row_spacing/2), got {self.plant_size}")
        need(0 <= self.plant_size_jitter < 1, "plant_size_jitter must be in [0, 1)")
        need(self.plant_jitter >= 0, "plant_jitter must be >= 0")
        for name in ("gap_prob", "weed_pressure", "weed_patchiness", "shadow_strength",
                     "shadow_cover", "glare"):
            value = getattr(self, name)
            need(0 <= value <= 1, f"{name} must be in [0, 1], got {value}")
        need(self.weed_cell > 0, f"weed_cell must be > 0 m, got {self.weed_cell}")
        need(0 <= self.weed_size <= self.weed_cell,
             f"weed_size must be in [0, weed_cell], got {self.weed_size}")
        need(sized(self.soil_rgb, 3) and all(0 <= c <= 255 for c in self.soil_rgb),
             f"soil_rgb must be three values in 0-255, got {self.soil_rgb}")
        need(sized(self.white_balance, 3) and all(g > 0 for g in self.white_balance),
             f"white_balance must be three gains > 0, got {self.white_balance}")
        need(self.exposure > 0 and self.contrast > 0 and self.gamma > 0,
             "exposure, contrast and gamma must be > 0")
        need(self.noise_sigma >= 0, "noise_sigma must be >= 0")
        need(self.jpeg_quality == 0 or 10 <= self.jpeg_quality <= 100,
             f"jpeg_quality must be 0 (off) or in [10, 100], got {self.jpeg_quality}")
        need(0 <= self.soil_moisture <= 1 and 0 <= self.residue <= 1,
             "soil_moisture and residue must be in [0, 1]")
        need(self.glare_radius > 0, "glare_radius must be > 0")
        # (0.5,) was an IndexError inside the renderer
        need(sized(self.glare_pos, 2), f"glare_pos must be (x, y) fractions of the image, got "
                                        f"{self.glare_pos!r}")

    def replace(self, **changes: Any) -> FieldParams:
        """A copy with some fields changed; unknown names raise ``TypeError`` naming them."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise TypeError(f"unknown FieldParams field(s) {unknown}")
        return dataclasses.replace(self, **changes)


#: Named scenes.  ``easy`` and ``challenging`` follow the thesis's two scenarios (§3.5):
#: easy = separate, straight or gently curved rows, little weed; challenging = early and
#: intermittent crop, missing plants, high patchy weed pressure with weeds as big as the
#: crop, curved rows and shadows.  ``dark`` and ``glare`` are the lighting extremes of
#: ch. 5 (fig. 5.3).
PRESETS: dict[str, FieldParams] = {
    "easy": FieldParams(),
    "challenging": FieldParams(
        plant_size=0.07, plant_size_jitter=0.45, gap_prob=0.25, weed_pressure=0.8,
        weed_cell=0.25, weed_size=0.08, weed_patchiness=0.7, curvature=0.04, yaw_deg=3.0,
        shadow_strength=0.45, shadow_cover=0.35, soil_texture=0.25,
    ),
    "dark": FieldParams(exposure=0.14, white_balance=(0.8, 0.9, 1.25), contrast=0.9,
                        noise_sigma=2.5, shadow_strength=0.4,
                        weed_pressure=0.08),
    "glare": FieldParams(glare=0.9, exposure=1.45, contrast=0.75, glare_radius=0.6,
                         weed_pressure=0.08),
}


@dataclass(frozen=True)
class FieldFrame:
    """One rendered frame.

    ``image`` (H, W, 3) uint8 RGB; ``labels`` (H, W) uint8 (:data:`SOIL`, :data:`CROP`,
    :data:`WEED`); ``truth`` the crop-row ground truth in ``.crp`` form; ``params`` the
    :class:`FieldParams` used; ``seed``; ``lost`` True for a dropped video frame (then
    ``image`` is all black and ``labels`` all :data:`SOIL`, while ``truth`` still says where
    the rows really were); ``ground`` (H, W, 2) float32 ground coordinates X, Y of each
    pixel in metres (NaN above the horizon); ``time`` in seconds for drive frames;
    ``steady_truth`` (drive frames only) the truth of the same pose without the camera's
    vibration (pitch, roll and height reset to the drive's base values, heading and drift
    kept): where the rows are relative to the vehicle, which a tracker should follow.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    labels : numpy.ndarray
        ``(H, W)`` uint8 labels.
    truth : CropRowTruth
        Crop-row ground truth.
    params : FieldParams
        The pose and scene.
    seed : int, default=0
        Scene seed.
    lost : bool, default=False
        A dropped video frame.
    ground : numpy.ndarray or None, default=None
        ``(H, W, 2)`` float32 ground ``(X, Y)``, m (None for lost frames).
    time : float, default=0.0
        Seconds since the drive's start.
    steady_truth : CropRowTruth or None, default=None
        Drive frames only (see above).
    """

    image: np.ndarray
    labels: np.ndarray
    truth: CropRowTruth
    params: FieldParams
    seed: int = 0
    lost: bool = False
    ground: np.ndarray | None = field(default=None, repr=False)
    time: float = 0.0
    steady_truth: CropRowTruth | None = field(default=None, repr=False)

    @property
    def crop_mask(self) -> np.ndarray:
        """Boolean (H, W) mask of crop pixels."""
        return self.labels == CROP

    @property
    def plant_mask(self) -> np.ndarray:
        """Boolean (H, W) mask of all vegetation (crop or weed)."""
        return self.labels != SOIL


@dataclass(frozen=True)
class DriveSequence:
    """A forward drive: ``frames`` (list of :class:`FieldFrame`), ``fps``, ``speed`` (m/s),
    ``params`` (the base parameters) and ``lost`` (indices of dropped frames).

    Parameters
    ----------
    frames : list of FieldFrame
        The frames in order.
    params : FieldParams
        The base parameters.
    fps : float
        Frames per second.
    speed : float
        Vehicle speed, m/s.
    seed : int
        Scene seed.
    """

    frames: list[FieldFrame]
    params: FieldParams
    fps: float
    speed: float
    seed: int

    @property
    def lost(self) -> list[int]:
        return [i for i, f in enumerate(self.frames) if f.lost]

    def __len__(self) -> int:
        return len(self.frames)


# ----------------------------------------------------------------------------- hashing
_M1 = np.uint64(0x9E3779B97F4A7C15)
_M2 = np.uint64(0xBF58476D1CE4E5B9)
_M3 = np.uint64(0x94D049BB133111EB)


def _hash_uniform(seed: int, channel: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Deterministic uniform [0, 1) numbers from integer lattice coordinates (splitmix64)."""
    a = np.asarray(a, np.int64).astype(np.uint64)
    b = np.asarray(b, np.int64).astype(np.uint64)
    with np.errstate(over="ignore"):
        x = a * np.uint64(0x8DA6B343) + b * np.uint64(0xD8163841)
        x = x + np.uint64((seed * 1_000_003 + channel * 7919) & 0xFFFFFFFFFFFFFFFF) * _M1
        x = x ^ (x >> np.uint64(30))
        x = x * _M2
        x = x ^ (x >> np.uint64(27))
        x = x * _M3
        x = x ^ (x >> np.uint64(31))
    return (x >> np.uint64(11)).astype(np.float64) * (1.0 / 2**53)


def _value_noise(seed: int, channel: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Smooth lattice noise in [0, 1] at real coordinates (x, y) (lattice step 1).

    The lattice values are hashed once per lattice point of the covered range (a small
    table) and gathered, unless the range is much larger than the number of points.
    """
    xf, yf = np.floor(x), np.floor(y)
    tx, ty = x - xf, y - yf
    tx = tx * tx * (3 - 2 * tx)
    ty = ty * ty * (3 - 2 * ty)
    xi, yi = xf.astype(np.int64), yf.astype(np.int64)
    x0, y0 = int(xi.min()), int(yi.min())
    nx, ny = int(xi.max()) - x0 + 2, int(yi.max()) - y0 + 2
    if nx * ny <= 2 * xi.size:
        table = _table(seed, channel, x0, nx, y0, ny).ravel()
        i = (xi - x0) * ny + (yi - y0)
        v00, v10, v01, v11 = table[i], table[i + ny], table[i + 1], table[i + ny + 1]
    else:
        v00 = _hash_uniform(seed, channel, xi, yi)
        v10 = _hash_uniform(seed, channel, xi + 1, yi)
        v01 = _hash_uniform(seed, channel, xi, yi + 1)
        v11 = _hash_uniform(seed, channel, xi + 1, yi + 1)
    return (v00 * (1 - tx) + v10 * tx) * (1 - ty) + (v01 * (1 - tx) + v11 * tx) * ty


# ----------------------------------------------------------------------------- camera
# The pinhole model lives in vision.camera (the robot uses the same one); a FieldParams is a
# pose for it, and the names stay importable from here for the lessons that render a field.


# ----------------------------------------------------------------------------- scene
def row_centre(params: FieldParams, k: np.ndarray | float, Y: np.ndarray | float) -> np.ndarray:
    """Lateral position X (m) of crop row ``k`` at forward distance ``Y`` (m).

    Parameters
    ----------
    params : FieldParams
        The field.
    k : numpy.ndarray or float
        Row index (0 = leftmost; fractional values interpolate).
    Y : numpy.ndarray or float
        Forward distance, m (broadcast against ``k``).

    Returns
    -------
    numpy.ndarray
        ``X`` in metres, ``broadcast(k, Y).shape``.
    """
    k = np.asarray(k, float)
    Y = np.asarray(Y, float)
    return (
        params.lateral_offset
        + (k - (params.n_rows - 1) / 2) * params.row_spacing
        + 0.5 * params.curvature * Y**2
    )


def _stamp(X, Y, pix, cx, cy, radius, leaves, phase, ident, shade, owner):
    """Draw star-shaped plants into ``shade``/``owner`` (flat arrays, updated in place).

    ``pix`` are candidate pixel indices; ``cx`` .. ``ident`` give, for each candidate, the
    centre, radius, leaf count, phase and id of the plant it might belong to.  A pixel is
    inside when its distance to the centre is below the outline
    ``radius * (0.55 + 0.45 |cos(leaves * theta / 2 + phase)|)``; ``shade`` (1 at the centre,
    0 at the outline) decides which of several overlapping plants a pixel shows.  Only
    candidates inside the bounding circle reach the trigonometry.
    """
    dx, dy = X[pix] - cx, Y[pix] - cy
    near = np.flatnonzero(dx * dx + dy * dy < radius * radius)
    if near.size == 0:
        return
    pix, dx, dy = pix[near], dx[near], dy[near]
    r = np.hypot(dx, dy)
    theta = np.arctan2(dy, dx)
    outline = radius[near] * (0.55 + 0.45 * np.abs(np.cos(0.5 * leaves[near] * theta
                                                           + phase[near])))
    sh = 1.0 - r / np.maximum(outline, 1e-9)
    better = sh > shade[pix]
    shade[pix[better]] = sh[better]
    owner[pix[better]] = ident[near][better]


def _table(seed: int, channel: int, a0: int, na: int, b0: int, nb: int) -> np.ndarray:
    """Hash values for the integer lattice [a0, a0 + na) x [b0, b0 + nb), shape (na, nb)."""
    a = np.arange(a0, a0 + na)[:, None]
    b = np.arange(b0, b0 + nb)[None, :]
    return _hash_uniform(seed, channel, a, b)


def _crops(params: FieldParams, seed: int, X: np.ndarray, Y: np.ndarray):
    """Crop plants at ground points (flat arrays): (inside, shade, brightness, hue)."""
    p = params
    n = X.size
    shade = np.full(n, -1.0)
    owner = np.full(n, -1, np.int64)
    k = np.rint((X - row_centre(p, 0, Y)) / p.row_spacing).astype(np.int64)
    valid = (k >= 0) & (k < p.n_rows)
    kc = np.clip(k, 0, p.n_rows - 1)
    phase_k = _hash_uniform(seed, 1, np.arange(p.n_rows), 0) * p.plant_spacing
    j0 = np.rint((Y - phase_k[kc]) / p.plant_spacing).astype(np.int64)
    jmin = int(j0[valid].min()) - 1 if valid.any() else 0
    nj = (int(j0[valid].max()) - jmin + 2) if valid.any() else 1
    t = {c: _table(seed, c, 0, p.n_rows, jmin, nj).ravel() for c in range(2, 10)}
    kk = np.repeat(np.arange(p.n_rows), nj)
    jj = np.tile(np.arange(jmin, jmin + nj), p.n_rows)
    py_t = phase_k[kk] + jj * p.plant_spacing + (t[2] - 0.5) * 2 * p.plant_jitter
    px_t = row_centre(p, kk, py_t) + (t[3] - 0.5) * 2 * p.plant_jitter
    size_t = p.plant_size * (1 + p.plant_size_jitter * (2 * t[4] - 1))
    present_t = t[5] >= p.gap_prob
    leaves_t = 4 + np.floor(t[6] * 4)
    phase_t = t[7] * np.pi
    base = kc * nj + (j0 - jmin)
    for dj in (-1, 0, 1):
        plant = np.clip(base + dj, 0, p.n_rows * nj - 1)
        pix = np.flatnonzero(valid & present_t[plant])
        q = plant[pix]
        _stamp(X, Y, pix, px_t[q], py_t[q], size_t[q], leaves_t[q], phase_t[q], q, shade,
               owner)
    inside = owner >= 0
    o = np.where(inside, owner, 0)
    bright = np.where(inside, 0.8 + 0.4 * t[8][o], 1.0)
    hue = np.where(inside, t[9][o], 0.0)
    return inside, np.clip(shade, 0, 1), bright, hue


def _weeds(params: FieldParams, seed: int, X: np.ndarray, Y: np.ndarray):
    """Weeds at ground points (flat arrays): (inside mask, shade, per-weed hue)."""
    p = params
    n = X.size
    shade = np.full(n, -1.0)
    owner = np.full(n, -1, np.int64)
    if p.weed_pressure <= 0 or p.weed_size <= 0:
        return np.zeros(n, bool), np.zeros(n), np.zeros(n)
    ci = np.floor(X / p.weed_cell).astype(np.int64)
    cj = np.floor(Y / p.weed_cell).astype(np.int64)
    a0, b0 = int(ci.min()) - 1, int(cj.min()) - 1
    na, nb = int(ci.max()) - a0 + 2, int(cj.max()) - b0 + 2
    t = {c: _table(seed, c, a0, na, b0, nb).ravel() for c in range(20, 28) if c != 22}
    aa = np.repeat(np.arange(a0, a0 + na), nb)
    bb = np.tile(np.arange(b0, b0 + nb), na)
    cx = (aa + t[20]) * p.weed_cell
    cy = (bb + t[21]) * p.weed_cell
    # patchiness: the chance of a weed follows smooth noise on a ~2 m scale
    patch = _value_noise(seed, 22, cx / 2.0, cy / 2.0)
    local = np.clip((1 - p.weed_patchiness) + p.weed_patchiness * 2.2 * (patch - 0.3), 0, 1)
    present_t = t[23] < p.weed_pressure * local
    size_t = p.weed_size * (0.35 + 0.65 * t[24])
    leaves_t = 3 + np.floor(t[25] * 5)
    phase_t = t[26] * 3.0
    base = (ci - a0) * nb + (cj - b0)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            cell = base + di * nb + dj
            pix = np.flatnonzero(present_t[cell])
            q = cell[pix]
            _stamp(X, Y, pix, cx[q], cy[q], size_t[q], leaves_t[q], phase_t[q], q, shade,
                   owner)
    inside = owner >= 0
    hue = np.where(inside, t[27][np.where(inside, owner, 0)], 0.0)
    return inside, np.clip(shade, 0, 1), hue


_CROP_DARK = np.array([34, 82, 28], np.float64)
_CROP_LIGHT = np.array([92, 160, 58], np.float64)
_WEED_DARK = np.array([60, 92, 30], np.float64)
_WEED_LIGHT = np.array([128, 170, 60], np.float64)


#: Ground farther than this (m) from the camera is drawn as hazy sky (keeps tables small).
MAX_RANGE = 40.0


def _render(params: FieldParams, seed: int, rng: np.random.Generator):
    """Image, labels and ground coordinates for one pose."""
    p = params
    H, W = p.height, p.width
    v, u = np.mgrid[0:H, 0:W]
    ground = ground_coordinates(p, u, v)
    far = np.hypot(ground[..., 0] - p.x0, ground[..., 1] - p.y0) > MAX_RANGE
    ground[far] = np.nan
    X, Y = ground[..., 0].ravel(), ground[..., 1].ravel()
    sky = np.isnan(X)
    Xs = np.where(sky, p.x0, X)
    Ys = np.where(sky, p.y0, Y)

    # soil: colour times two octaves of ground-fixed texture
    tex = (
        0.6 * _value_noise(seed, 30, Xs / 0.35, Ys / 0.35)
        + 0.4 * _value_noise(seed, 31, Xs / 0.07, Ys / 0.07)
    )
    soil_gain = 1 + p.soil_texture * 2 * (tex - 0.5)
    image = np.asarray(p.soil_rgb, np.float64) * soil_gain[:, None]
    if p.soil_moisture > 0:  # wet soil: darker and a little redder, in smooth patches
        wet = np.clip((_value_noise(seed, 32, Xs / 1.3, Ys / 1.3) - 1 + p.soil_moisture) * 4, 0, 1)
        image *= (1 - 0.35 * wet[:, None] * np.array([0.9, 1.0, 1.1]))
    if p.residue > 0:  # straw fragments: thin streaks along the rows
        streak = _value_noise(seed, 33, Xs / 0.025, Ys / 0.12)
        straw = streak > 1 - 0.5 * p.residue
        image[straw] = np.array([168.0, 150.0, 98.0]) * (0.8 + 0.4 * tex[straw, None])

    crop_in, crop_shade, crop_bright, crop_hue = _crops(p, seed, Xs, Ys)
    weed_in, weed_shade, weed_hue = _weeds(p, seed, Xs, Ys)
    crop_in &= ~sky
    weed_only = weed_in & ~crop_in & ~sky
    labels = np.zeros(H * W, np.uint8)
    labels[weed_only] = WEED
    labels[crop_in] = CROP

    t = (0.35 + 0.65 * crop_shade * crop_bright / 1.2)[:, None]
    crop_rgb = (_CROP_DARK + (_CROP_LIGHT - _CROP_DARK) * t) * (0.9 + 0.2 * crop_hue)[:, None]
    tw = (0.3 + 0.7 * weed_shade)[:, None]
    weed_rgb = (_WEED_DARK + (_WEED_LIGHT - _WEED_DARK) * tw) * (0.85 + 0.3 * weed_hue)[:, None]
    image[crop_in] = crop_rgb[crop_in]
    image[weed_only] = weed_rgb[weed_only]

    # cast shadows: ground-fixed soft blobs (clouds, the vehicle, tall plants)
    if p.shadow_strength > 0 and p.shadow_cover > 0:
        s = _value_noise(seed, 40, Xs / 0.9, Ys / 1.4)
        level = np.quantile(s[~sky], 1 - p.shadow_cover) if (~sky).any() else 1.0
        edge = np.clip((s - level) * 12 + 0.5, 0, 1)
        image *= (1 - p.shadow_strength * edge)[:, None]

    image[sky] = SKY_RGB
    image = image.reshape(H, W, 3)

    # photometry: exposure, contrast about mid-grey, sun glare, gamma, sensor noise
    image = (image * (p.exposure * np.asarray(p.white_balance)) - 128.0) * p.contrast + 128.0
    if p.glare > 0:
        gx, gy = p.glare_pos[0] * W, p.glare_pos[1] * H
        dist = np.hypot(u - gx, v - gy) / np.hypot(W, H)
        bloom = p.glare * np.exp(-((dist / p.glare_radius) ** 2))
        image += (300.0 - image) * bloom[..., None]
    np.clip(image, 0, 255, out=image)
    if p.gamma != 1.0:
        image = 255.0 * (image / 255.0) ** (1.0 / p.gamma)
    if p.noise_sigma > 0:
        image += rng.normal(0.0, p.noise_sigma, image.shape)
    image = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    if p.jpeg_quality:
        ok, buf = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY,
                                                         int(p.jpeg_quality)])
        image = cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1].copy()
    return image, labels.reshape(H, W), ground.astype(np.float32)


def row_truth(params: FieldParams, step: float = 8.0) -> CropRowTruth:
    """The exact crop-row ground truth of a pose in ``.crp`` form (see the module docstring).

    Each image row is a straight line on the ground.  Its ground points are sampled every
    ``step`` pixels (over nine image widths, rows may cross outside the image); between the
    two samples that bracket crop row ``k`` the crossing is solved on the ground (exact for
    straight rows, where the row coordinate is linear along the line) and projected back to
    the image.  The central row (the one crossing the bottom image row nearest its centre)
    and its two neighbours must be rendered rows, ``1 <= k <= n_rows - 2``: the truth
    describes the crop rows the image shows (the same :func:`row_centre` lines the
    renderer draws plants on), never rows beyond the field's edge.

    Parameters
    ----------
    params : FieldParams
        The pose and field.
    step : float, default=8.0
        Sampling step along each image row, pixels (> 0).

    Returns
    -------
    CropRowTruth
        The truth, from the first image row that sees three crop rows.

    Raises
    ------
    ValueError
        ``step`` not a finite number > 0; the pose sees no ground at the bottom, no three
        rows, or rows leaving the bottom;
        or the central row is an edge row or outside the field (``n_rows < 3``, or a
        ``lateral_offset`` / ``x0`` that puts the camera over the field's edge or beyond).
    """
    # 0 was a ZeroDivisionError, NaN numpy's "arange: cannot compute length", -8 blamed the pose
    validate_params("row_truth", {"step": step}, {"step": Interval(float, 0, closed="neither")})
    p = params
    H, W = p.height, p.width
    us = np.arange(-4.0 * W, 5.0 * W + step, step)
    vs = np.arange(H, dtype=float)
    ground = ground_coordinates(p, us[None, :], vs[:, None])
    X, Y = ground[..., 0], ground[..., 1]
    q = (X - row_centre(p, 0, Y)) / p.row_spacing  # crop row k lies where q == k

    # the central row: the one crossing the bottom image row nearest the image centre
    bottom = q[-1]
    ok = ~np.isnan(bottom)
    if ok.sum() < 2:
        raise ValueError("the bottom image row does not see the ground; check the camera pose")
    k0 = int(np.rint(np.interp(W / 2, us[ok], bottom[ok])))
    # only rows 0 .. n_rows - 1 are rendered (_crops); the truth described the row pattern
    # as endless, so n_rows=1 or lateral_offset=100 had three truth rows over bare soil
    if not 1 <= k0 <= p.n_rows - 2:
        where = (f"row {k0}, an edge row of rows 0 to {p.n_rows - 1}" if 0 <= k0 < p.n_rows
                 else f"row index {k0}, outside the field's rows 0 to {p.n_rows - 1}")
        raise ValueError(
            f"the .crp truth needs the central crop row and a rendered row on each side of it, "
            f"but the bottom image row's centre sees {where} (n_rows={p.n_rows}, "
            f"lateral_offset={p.lateral_offset:g} m, x0={p.x0:g} m); use n_rows >= 3 with "
            f"the camera over an inner row, or render_image for pixels without the truth")

    cols = np.full((H, 3), np.nan)
    rows = np.arange(H)
    with np.errstate(invalid="ignore"):
        for i, k in enumerate((k0 - 1, k0, k0 + 1)):
            # a crossing: consecutive finite samples with q <= k < q_next (NaN compares False)
            cross = (q[:, :-1] <= k) & (q[:, 1:] > k)
            found = cross.any(axis=1)
            idx = np.argmax(cross, axis=1)
            qa, qb = q[rows, idx], q[rows, idx + 1]
            s = (k - qa) / (qb - qa)
            Pa, Pb = ground[rows, idx], ground[rows, idx + 1]
            P = Pa + s[:, None] * (Pb - Pa)
            uv = project_ground(p, P[:, 0], P[:, 1])
            cols[:, i] = np.where(found, uv[:, 0], np.nan)
    complete = ~np.isnan(cols).any(axis=1)
    if not complete.any():
        raise ValueError("no image row sees three crop rows; the camera looks past the field")
    first = int(np.argmax(complete))
    if not complete[first:].all():
        raise ValueError("crop rows leave the image bottom; check the camera pose")
    cols = cols[first:]
    offset = cols[:, 1] - W / 2
    spacing = (cols[:, 2] - cols[:, 0]) / 2
    return CropRowTruth(offset, spacing, first, H, W)


def _check_seed(seed) -> int:
    """A scene seed as a plain int; raise for anything but a non-negative integer."""
    # (True was the scene of seed 1)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def _resolve(preset: str | None, params: FieldParams | None, overrides: dict) -> FieldParams:
    if params is not None and preset is not None:
        raise ValueError("give either preset= or params=, not both")
    if params is None:
        name = "easy" if preset is None else preset
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r}; available: {sorted(PRESETS)}")
        params = PRESETS[name]
    elif not isinstance(params, FieldParams):
        raise TypeError(f"params must be a FieldParams, got {type(params).__name__}")
    return params.replace(**overrides) if overrides else params


def render_image(
    params: FieldParams, seed: int = 0, rng: np.random.Generator | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Render pixels only, without the ``.crp`` row ground truth.

    For camera poses where the crop rows need not cross the bottom of the image (a side
    camera turned inwards, say), so the CRBD-form truth is undefined. Returns ``(image,
    labels, ground)``: (H, W, 3) uint8 RGB, (H, W) uint8 labels and the ground-plane
    coordinates of every pixel, exactly as :func:`render_field` computes them.

    Parameters
    ----------
    params : FieldParams
        The pose and scene.
    seed : int, default=0
        Scene seed (non-negative).
    rng : numpy.random.Generator or None, default=None
        Generator of the sensor noise; None is ``default_rng([seed, 1])`` (as
        :func:`render_field`).

    Returns
    -------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    labels : numpy.ndarray
        ``(H, W)`` uint8.
    ground : numpy.ndarray
        ``(H, W, 2)`` float32 ``(X, Y)`` m, NaN above the horizon.
    """
    seed = _check_seed(seed)
    rng = rng if rng is not None else np.random.default_rng([seed, 1])
    return _render(params, seed, rng)


def render_field(
    preset: str | None = None,
    seed: int = 0,
    *,
    params: FieldParams | None = None,
    **overrides: Any,
) -> FieldFrame:
    """Render one frame of a synthetic field.

    Parameters
    ----------
    preset : str or None, default=None
        A name in :data:`PRESETS` (``"easy"`` when neither ``preset`` nor ``params`` is
        given).
    seed : int, default=0
        Scene seed (non-negative): same seed and parameters, same pixels.
    params : FieldParams or None, default=None
        A full :class:`FieldParams` instead of a preset (not both).
    **overrides : Any
        Any :class:`FieldParams` field, replacing the preset's value.

    Returns
    -------
    FieldFrame
        ``image`` (H, W, 3) uint8 RGB, ``labels`` (H, W) uint8, ``truth`` (``.crp`` form).

    Raises
    ------
    ValueError
        Both ``preset`` and ``params``, an unknown preset, a bad seed or field value.
    TypeError
        An unknown field name, or ``params`` not a :class:`FieldParams`.
    """
    seed = _check_seed(seed)
    p = _resolve(preset, params, overrides)
    rng = np.random.default_rng([seed, 1])
    image, labels, ground = _render(p, seed, rng)
    return FieldFrame(image, labels, row_truth(p), p, seed, False, ground)


def render_drive(
    preset: str | None = None,
    n_frames: int = 40,
    seed: int = 0,
    *,
    params: FieldParams | None = None,
    fps: float = 10.0,
    speed: float = 1.5,
    vibration_deg: float = 0.6,
    bounce_m: float = 0.01,
    wander_deg: float = 1.5,
    drift_m: float = 0.05,
    lost_prob: float = 0.05,
    **overrides: Any,
) -> DriveSequence:
    """Render a forward drive along the rows (a video for tracking).

    The vehicle advances ``speed / fps`` metres per frame through the same (seeded) field.
    The vehicle follows the rows (on curved rows it steers along the curve); on top of that
    the camera shakes: pitch and roll jitter with standard deviation ``vibration_deg``, the
    height bounces by ``bounce_m``; the heading wanders slowly (a random walk bounded by
    ``wander_deg``) and the vehicle drifts sideways (bounded by ``drift_m``), so the rows
    move in the image as they do when a driver steers.  Each frame is lost with
    probability ``lost_prob`` (never the first): a lost frame has ``lost=True``, an all-black
    image and all-soil labels, but its ``truth`` still holds where the rows really were.

    Returns a :class:`DriveSequence`; frame ``i`` has ``time = i / fps``.

    Parameters
    ----------
    preset : str or None, default=None
        A name in :data:`PRESETS` (as :func:`render_field`).
    n_frames : int, default=40
        Frames (>= 1).
    seed : int, default=0
        Scene seed.
    params : FieldParams or None, default=None
        Base parameters instead of a preset.
    fps : float, default=10.0
        Frames per second (> 0).
    speed : float, default=1.5
        m/s (>= 0).
    vibration_deg : float, default=0.6
        Standard deviation of the pitch and roll jitter, degrees.
    bounce_m : float, default=0.01
        Standard deviation of the height bounce, m.
    wander_deg : float, default=1.5
        Bound of the heading's random walk, degrees.
    drift_m : float, default=0.05
        Bound of the sideways drift, m.
    lost_prob : float, default=0.05
        Chance that a frame (not the first) is lost, in [0, 1).
    **overrides : Any
        :class:`FieldParams` fields replacing the base's.

    Returns
    -------
    DriveSequence
        The frames.

    Raises
    ------
    ValueError
        A count, rate or amplitude out of range (or as :func:`render_field`).
    """
    if isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer)) or n_frames < 1:
        raise ValueError(f"n_frames must be an integer >= 1, got {n_frames!r}")
    seed = _check_seed(seed)  # 2.5 was truncated to 2 silently, -1 failed inside NumPy
    motion = dict(fps=fps, speed=speed, vibration_deg=vibration_deg, bounce_m=bounce_m,
                  wander_deg=wander_deg, drift_m=drift_m, lost_prob=lost_prob)
    bad = [name for name, value in motion.items() if not np.isfinite(value)]
    if bad:  # fps=inf drove zero metres per frame; drift_m=inf overflowed
        raise ValueError(f"{', '.join(bad)} must be finite, got "
                         f"{', '.join(f'{n}={motion[n]}' for n in bad)}")
    if fps <= 0 or speed < 0:
        raise ValueError(f"fps must be > 0 and speed >= 0, got fps={fps}, speed={speed}")
    if not 0 <= lost_prob < 1:
        raise ValueError(f"lost_prob must be in [0, 1), got {lost_prob}")
    if min(vibration_deg, bounce_m, wander_deg, drift_m) < 0:
        raise ValueError("vibration_deg, bounce_m, wander_deg and drift_m must be >= 0")
    base = _resolve(preset, params, overrides)
    rng = np.random.default_rng([int(seed), 2])
    frames = []
    yaw, drift = 0.0, 0.0
    for i in range(n_frames):
        if i > 0:
            yaw = float(np.clip(0.9 * yaw + rng.normal(0, wander_deg * 0.3), -wander_deg,
                                wander_deg))
            drift = float(np.clip(drift + rng.normal(0, drift_m * 0.3), -drift_m, drift_m))
        y0 = base.y0 + i * speed / fps
        # follow the rows' curve: lateral position and heading of the row pattern at y0
        follow_x = 0.5 * base.curvature * (y0**2 - base.y0**2)
        follow_yaw = np.degrees(
            np.arctan(base.curvature * y0) - np.arctan(base.curvature * base.y0)
        )
        pose = base.replace(
            y0=y0,
            x0=base.x0 + follow_x + drift,
            pitch_deg=float(np.clip(base.pitch_deg + rng.normal(0, vibration_deg), 1, 89)),
            roll_deg=float(np.clip(base.roll_deg + rng.normal(0, vibration_deg), -44, 44)),
            yaw_deg=float(np.clip(base.yaw_deg + follow_yaw + yaw, -59, 59)),
            cam_height=max(0.05, base.cam_height + rng.normal(0, bounce_m)),
        )
        lost = i > 0 and rng.uniform() < lost_prob
        frame_rng = np.random.default_rng([int(seed), 3, i])
        truth = row_truth(pose)
        steady = row_truth(pose.replace(pitch_deg=base.pitch_deg, roll_deg=base.roll_deg,
                                        cam_height=base.cam_height))
        if lost:
            image = np.zeros((pose.height, pose.width, 3), np.uint8)
            labels = np.zeros((pose.height, pose.width), np.uint8)
            ground = None
        else:
            image, labels, ground = _render(pose, int(seed), frame_rng)
        frames.append(FieldFrame(image, labels, truth, pose, int(seed), lost, ground, i / fps,
                                 steady))
    return DriveSequence(frames, base, float(fps), float(speed), int(seed))
