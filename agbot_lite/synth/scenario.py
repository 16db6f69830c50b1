"""A seeded three-camera pass over a weedy field, with exact ground truth.

The thesis draws the whole robot in fig. 1.3 but never runs it end to end; this module
simulates the input such a run needs.  A vehicle drives forward along the crop rows of a
synthetic field (:mod:`agbot_lite.synth.field`).  Weeds of the three species of the
thesis (giant ragweed, redroot pigweed, common cocklebur) sit at known ground positions
between the rows.  Three cameras on the front boom (left, centre, right, as in fig. 6.8)
look at the same strip of ground ahead of the sprayer, each from its own pose, with its
own exposure, white balance and sensor noise.

Disturbances (``fault``):

``"none"``      all three cameras healthy;
``"faulty"``    the right camera is faulty for most of the drive (the stretches of
                fig. 6.10): its classifier reports the look-alike species; its images have
                a colour cast; vibration stretches blur the other cameras' frames now and then;
``"occluded"``  a clod of mud covers part of the left camera's view for a stretch
                (fig. 6.12), so weeds there are hidden or cut; blur bursts as above;
``"blur"``      motion-blur bursts only.

In every scenario a camera drops a frame now and then (``lost_prob``): a black image.
And in every scenario the boom shakes (:func:`boom_shake`; thesis §3.5.4 and §3.6 name
camera vibration and dropped detections as what row tracking must survive): per-frame
pitch/roll/yaw jitter and lateral sway shared by the three cameras, plus occasional bumps.
The shake moves the rows in the images but not the vehicle, so
:attr:`ScenarioFrame.steer_truth` (the un-shaken camera at the true offset) is the truth
a row tracker is scored against.

Weed sprites: each weed is painted from a top-view image of its species drawn by the weeds
chapter's renderer (:func:`agbot_lite.synth.weeds.render_weed`); :attr:`Scenario.sprite_source`
records it (``"synth.weeds"``).  The sprite
lies flat on the ground: its four corners are projected into each camera
(:func:`~agbot_lite.synth.field.project_ground`) and the sprite is warped with the
resulting homography (``cv2.warpPerspective``), so all cameras see one consistent weed.

Ground-truth conventions: field coordinates ``X`` (m, across the rows, 0 = the centre
row) and ``Y`` (m, along the rows); the vehicle is at ``(x0, y0)``.  Vehicle coordinates
are field coordinates minus ``(x0, y0)``.  Nozzle sections are lateral bands in vehicle
coordinates; the *decision zone* is the band ``zone`` (m ahead of the vehicle) that all
three cameras see, where the spray decision is made.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import cv2
import numpy as np

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.synth.confusion import LOOK_ALIKE  # noqa: F401  (re-exported)
from agbot_lite.synth.field import FieldParams, project_ground, render_image, row_truth
from agbot_lite.synth.weeds import render_weed
from agbot_lite.thesis import CAMERAS, SPECIES
from agbot_lite.vision.checks import Check, Interval, validate_params

FAULTS = ("none", "faulty", "occluded", "blur")
#: Ground strip (m ahead of a camera) in which weeds are painted into its image.
PAINTED = (0.3, 6.0)
#: Smallest ``weed_gap`` (m) between consecutive weeds of a section.
MIN_WEED_GAP = 0.05
#: Most nozzle ``sections``.  Each section gets its own line of weeds along the whole pass
#: (sprites rendered and painted, a fusion window per camera in the pipeline), so the work
#: grows with the count (2 sections: 8 s for the default 60 frames, 32: 14 s) and a million
#: never finished; 64 bands across the rig's ~2 m view are 3 cm each, narrower than a weed.
MAX_SECTIONS = 64
#: Camera states recorded per frame.
STATES = ("ok", "blur", "occluded", "faulty", "lost")


@dataclass(frozen=True)
class CameraSpec:
    """One boom camera: lateral mount position (m, + right), heading and photometry.

    Parameters
    ----------
    name : str
        Camera name (``"left"``, ``"centre"``, ``"right"``).
    lateral : float
        Mount position across the boom, m, + right.
    yaw_deg : float
        Heading, degrees, + right.
    pitch_deg : float, default=40.0
        Down from horizontal, degrees.
    height : float, default=1.2
        Above the ground, m.
    exposure : float, default=1.0
        Gain.
    white_balance : tuple of float, default=(1.0, 1.0, 1.0)
        R, G, B gains.
    noise_sigma : float, default=3.0
        Sensor noise, grey levels.
    """

    name: str
    lateral: float
    yaw_deg: float
    pitch_deg: float = 40.0
    height: float = 1.2
    exposure: float = 1.0
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    noise_sigma: float = 3.0


#: The default rig: left and right cameras 0.5 m off-centre, turned in to see the centre.
DEFAULT_RIG = (
    CameraSpec("left", -0.5, 14.0, 50.0, 1.25, 1.05, (1.02, 1.0, 0.97), 3.0),
    CameraSpec("centre", 0.0, 0.0, 48.0, 1.2, 1.0, (1.0, 1.0, 1.0), 2.5),
    CameraSpec("right", 0.5, -14.0, 50.0, 1.25, 0.95, (0.98, 1.0, 1.03), 3.5),
)


def _numbers(value, shape: tuple) -> bool:
    """True when ``value`` is finite numbers of ``shape`` (None = any length there)."""
    if isinstance(value, (str, bytes)):
        return False
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):  # ragged, or not numbers
        return False
    return (a.ndim == len(shape) and all(n is None or a.shape[k] == n
                                         for k, n in enumerate(shape))
            and bool(np.all(np.isfinite(a))))


@dataclass(frozen=True)
class ScenarioConfig:
    """Every knob of the simulated pass.

    Parameters
    ----------
    n_frames : int, default=60
        Frames of the pass (>= 1).
    fault : str, default="faulty"
        One of :data:`FAULTS`.
    seed : int, default=0
        Seed of everything random in the pass.
    fps : float, default=10.0
        Frames per second (> 0).
    speed : float, default=0.8
        Vehicle speed, m/s (> 0), at most ``6 * fps``: a step of more than 6 m between two
        frames (the strip weeds are painted in, :data:`PAINTED`) would carry weeds past
        the cameras unseen, and the pass (hence the weeds placed) grows with it
        (``speed=1e5`` placed millions).
    weed_gap : tuple of float, default=(1.1, 2.4)
        ``(min, max)`` m along a section between consecutive weeds (uniform jitter),
        ``0.05 <= min <= max`` (:data:`MIN_WEED_GAP`): closer than 5 cm, below the
        default weed radius (8-12 cm), the weeds of a section pile on each other, and their
        number grows as ``1 / gap`` (1 mm gave 8511 weeds and 30 s for one 64x48 frame).
    weed_radius : tuple of float, default=(0.08, 0.12)
        ``(min, max)`` weed radius, m.
    sections : tuple of tuple of float, default=((-0.75, 0.0), (0.0, 0.75))
        Nozzle sections: lateral ``(lo, hi)`` bands, m, vehicle coordinates (1 to
        :data:`MAX_SECTIONS` = 64 of them, each ``lo < hi``).
    zone : tuple of float, default=(0.9, 1.7)
        ``(near, far)`` metres ahead of the vehicle where decisions are made,
        ``0 < near < far <= 6``: weeds are painted only up to 6 m ahead of a camera
        (:data:`PAINTED`; the default rig sees the ground from about 0.4 to 2.5 m), so a
        zone beyond never shows a weed, while the pass is extended by ``far`` metres and
        filled with weeds (``far=1e5`` ran for minutes).
    blur_bursts : int, default=3
        Vibration stretches per 60 frames (none when ``fault="none"``).
    blur_share : float, default=0.5
        Chance that a camera's frame in a stretch is blurred.
    blur_length : int, default=11
        The blur, px.
    vibration_deg : float, default=0.6
        Per-frame pitch/roll jitter (std, degrees) of each camera on its own mount.
    drift_m : float, default=0.08
        Bounded lateral wander of the vehicle off the row centre, m (what steering must
        correct).
    lost_prob : float, default=0.05
        Chance that a camera drops a frame (black image, state ``lost``).
    shake_deg : tuple of float, default=(0.2, 0.6, 0.8)
        Shake of the whole boom (thesis §3.5.4/§3.6: an engine and uneven ground make the
        vehicle vibrate, so the rows jump in the image from frame to frame; see
        :func:`boom_shake`): (pitch, roll, yaw) standard deviations in degrees of the
        per-frame jitter shared by all three cameras (each >= 0).
    sway_m : float, default=0.015
        Lateral sway of the boom (m, std per frame; the cameras swing, the vehicle does
        not).
    bump_prob : float, default=0.05
        Chance per frame, in [0, 1], that a wheel hits a clod or rut: a jolt of up to
        ``bump_deg`` degrees (mostly roll and yaw, random signs) that dies out by half each
        frame.  All shake terms zero give the smooth drive of the first version.
    bump_deg : float, default=1.5
        Size of a bump's jolt, degrees (>= 0).
    image_size : tuple of int, default=(320, 240)
        ``(width, height)`` of every camera's image, px.
    rig : tuple of CameraSpec, default=DEFAULT_RIG
        Exactly three cameras named ``"left"``, ``"centre"``, ``"right"``, in that order
        (:data:`~agbot_lite.thesis.CAMERAS`): the fault stretches, the pipeline and
        :attr:`ScenarioFrame.row_truth` find each camera by its position.

    Raises
    ------
    ValueError
        A field out of range or of the wrong shape or type (the message names it).
    """

    n_frames: int = 60
    fault: str = "faulty"
    seed: int = 0
    fps: float = 10.0
    speed: float = 0.8
    weed_gap: tuple[float, float] = (1.1, 2.4)
    weed_radius: tuple[float, float] = (0.08, 0.12)
    sections: tuple[tuple[float, float], ...] = ((-0.75, 0.0), (0.0, 0.75))
    zone: tuple[float, float] = (0.9, 1.7)
    blur_bursts: int = 3
    blur_share: float = 0.5
    blur_length: int = 11
    vibration_deg: float = 0.6
    drift_m: float = 0.08
    lost_prob: float = 0.05
    shake_deg: tuple[float, float, float] = (0.2, 0.6, 0.8)
    sway_m: float = 0.015
    bump_prob: float = 0.05
    bump_deg: float = 1.5
    image_size: tuple[int, int] = (320, 240)
    rig: tuple[CameraSpec, ...] = DEFAULT_RIG

    def __post_init__(self):
        if isinstance(self.n_frames, bool) or not isinstance(self.n_frames, (int, np.integer)) \
                or self.n_frames < 1:
            raise ValueError(f"n_frames must be an integer >= 1, got {self.n_frames!r}")
        # NaN passes every "<= 0" test below (speed=NaN simulated a drive of NaN positions);
        # True was read as 1 and "10" failed in a comparison below
        for name in ("fps", "speed", "blur_share", "vibration_deg", "drift_m", "lost_prob",
                     "sway_m", "bump_prob", "bump_deg"):
            value = getattr(self, name)
            if not Interval(float)(value):
                raise ValueError(f"ScenarioConfig: {name} must be a finite number, got {value!r}")
        far = PAINTED[1]
        # the tuple fields: a wrong length was an unnamed "too many values to unpack" later,
        # a rig of non-cameras an AttributeError inside simulate; the bounds keep simulate
        # finite (zone=(0.9, 1e5) or weed_gap=(1e-3, 1e-3) ran for minutes, see the docstring)
        validate_params("ScenarioConfig", vars(self), {
            "seed": Interval(int, 0), "blur_bursts": Interval(int, 0),
            "blur_length": Interval(int, 1),
            "weed_gap": Check(lambda v: _numbers(v, (2,)) and MIN_WEED_GAP <= v[0] <= v[1],
                              f"(min, max) metres with {MIN_WEED_GAP:g} <= min <= max"),
            "weed_radius": Check(lambda v: _numbers(v, (2,)) and 0 < v[0] <= v[1],
                                 "(min, max) metres with 0 < min <= max"),
            "zone": Check(lambda v: _numbers(v, (2,)) and 0 < v[0] < v[1] <= far,
                          f"(near, far) metres with 0 < near < far <= {far:g}"),
            "sections": Check(lambda v: _numbers(v, (None, 2)) and 0 < len(v) <= MAX_SECTIONS
                              and all(lo < hi for lo, hi in v),
                              f"1 to {MAX_SECTIONS} (lo, hi) lateral bands, metres, lo < hi"),
            "shake_deg": Check(lambda v: _numbers(v, (3,)) and min(v) >= 0,
                               "three (pitch, roll, yaw) degrees >= 0"),
            "rig": Check(lambda v: isinstance(v, (tuple, list)) and len(v) == 3
                         and all(isinstance(c, CameraSpec) for c in v)
                         and tuple(c.name for c in v) == CAMERAS,
                         f"three CameraSpec named {list(CAMERAS)}, in that order"),
        })
        for name in ("blur_share", "lost_prob"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"ScenarioConfig: {name} must be a probability in [0, 1], "
                                 f"got {getattr(self, name)}")
        if self.vibration_deg < 0 or self.drift_m < 0:
            raise ValueError(f"ScenarioConfig: vibration_deg and drift_m must be >= 0, got "
                             f"{self.vibration_deg}, {self.drift_m}")
        if len(self.image_size) != 2 or any(
                isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 16 <= v <= 4096
                for v in self.image_size):
            raise ValueError(f"ScenarioConfig: image_size must be (width, height), integers "
                             f"from 16 to 4096 px, got {self.image_size}")
        if self.fault not in FAULTS:
            raise ValueError(f"unknown fault {self.fault!r}; choose one of {list(FAULTS)}")
        if self.fps <= 0 or self.speed <= 0:
            raise ValueError(f"fps and speed must be > 0, got {self.fps}, {self.speed}")
        validate_params("ScenarioConfig", vars(self), {"speed": Check(
            lambda v: v / self.fps <= far,
            f"at most {far:g} m per frame, i.e. <= {far:g} * fps = {far * self.fps:g} m/s")})
        if self.sway_m < 0 or self.bump_deg < 0 or not 0 <= self.bump_prob <= 1:
            raise ValueError(
                f"sway_m and bump_deg must be >= 0 and bump_prob in [0, 1], got {self.sway_m}, "
                f"{self.bump_deg}, {self.bump_prob}")

    def replace(self, **changes) -> ScenarioConfig:
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Weed:
    """A weed at field position (x, y) metres, radius metres, species name.

    Parameters
    ----------
    id : int
        Index in :attr:`Scenario.weeds`.
    species : str
        One of :data:`SPECIES`.
    x, y : float
        Field position, m.
    radius : float
        m.
    section : int
        Index of its nozzle section.
    """

    id: int
    species: str
    x: float
    y: float
    radius: float
    section: int


@dataclass(frozen=True)
class CameraView:
    """What one camera saw in one frame.

    ``image`` (H, W, 3) uint8 RGB; ``weed_ids`` (H, W) int16, the id of the weed a pixel
    shows (-1 elsewhere); ``labels`` soil/crop/weed as :mod:`agbot_lite.synth.field`;
    ``pose`` the camera's :class:`FieldParams` this frame (jittered); ``nominal`` its
    calibrated pose (what the robot believes); ``state`` one of :data:`STATES`;
    ``occluder`` (H, W) bool, pixels hidden by mud (all False when not occluded);
    ``truth_boxes`` weed id -> visible box (x0, y0, x1, y1) px; ``truth_species`` weed
    id -> species of the weeds in view (what a stand-in classifier may consult).

    Parameters
    ----------
    name : str
        The camera.
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    weed_ids : numpy.ndarray
        ``(H, W)`` int16.
    labels : numpy.ndarray
        ``(H, W)`` uint8 labels.
    pose : FieldParams
        Pose this frame (jittered).
    nominal : FieldParams
        Calibrated pose.
    state : str
        One of :data:`STATES`.
    occluder : numpy.ndarray
        ``(H, W)`` bool.
    truth_boxes : dict of int to tuple of int, default={}
        Weed id -> ``(x0, y0, x1, y1)`` px.
    truth_species : dict of int to str, default={}
        Weed id -> species.
    """

    name: str
    image: np.ndarray
    weed_ids: np.ndarray
    labels: np.ndarray
    pose: FieldParams
    nominal: FieldParams
    state: str
    occluder: np.ndarray
    truth_boxes: dict[int, tuple[int, int, int, int]] = field(default_factory=dict)
    truth_species: dict[int, str] = field(default_factory=dict)


@dataclass(frozen=True)
class ScenarioFrame:
    """One time step: the three views, the vehicle pose and the truth in the zone.

    ``in_zone[s]`` the weed id in the decision zone of section ``s`` (-1 = none);
    ``row_truth`` the centre camera's crop-row truth (``.crp`` form) in the image it took
    (moves with every shake); ``drift`` the vehicle's true lateral offset from the row
    pattern (m, + right); ``steer_truth`` the centre camera's row truth at the vehicle's
    true offset without any shake (the calibrated pose moved by ``drift``): where the rows
    would be if the camera did not vibrate, which is what steering must follow;
    ``shake`` this frame's boom shake (pitch, roll, yaw deg, sway m), see :func:`boom_shake`.

    Parameters
    ----------
    index : int
        Frame number.
    time : float
        Seconds since the start.
    x0, y0 : float
        Vehicle position, m.
    views : tuple of CameraView
        Left, centre, right.
    in_zone : tuple of int
        One weed id (or -1) per section.
    row_truth : CropRowTruth
        Centre camera's truth in its image.
    drift : float
        Vehicle's lateral offset, m.
    steer_truth : CropRowTruth or None, default=None
        The un-shaken truth (see above).
    shake : tuple of float, default=(0.0, 0.0, 0.0, 0.0)
        (pitch, roll, yaw deg, sway m).
    """

    index: int
    time: float
    x0: float
    y0: float
    views: tuple[CameraView, ...]
    in_zone: tuple[int, ...]
    row_truth: CropRowTruth
    drift: float
    steer_truth: CropRowTruth | None = None
    shake: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Scenario:
    """A simulated pass: config, weeds, frames and per-camera states ``(3, n_frames)``.

    Parameters
    ----------
    config : ScenarioConfig
        The configuration used.
    weeds : tuple of Weed
        Every weed of the pass.
    frames : tuple of ScenarioFrame
        The frames.
    states : numpy.ndarray
        ``(3, n_frames)`` object array of :data:`STATES` names.
    sprite_source : str
        Where the weed sprites came from.
    """

    config: ScenarioConfig
    weeds: tuple[Weed, ...]
    frames: tuple[ScenarioFrame, ...]
    states: np.ndarray
    sprite_source: str

    def __len__(self) -> int:
        return len(self.frames)

    def weed(self, weed_id: int) -> Weed:
        return self.weeds[weed_id]


# ----------------------------------------------------------------------------- sprites
def _sprite(species: str, size: int, seed: int):
    """(rgb, mask, source) for one weed, drawn by the weeds chapter's renderer."""
    w = render_weed(species, size=size, seed=seed)
    return w.image, w.mask, "synth.weeds"


# ----------------------------------------------------------------------------- building
def _place_weeds(cfg: ScenarioConfig, rng: np.random.Generator, y_end: float) -> list[Weed]:
    weeds: list[Weed] = []
    for s, (lo, hi) in enumerate(cfg.sections):
        y = cfg.zone[0] + rng.uniform(0.1, 0.9)  # the first weed reaches the zone early
        while y < y_end:
            margin = min(0.27, 0.4 * (hi - lo))  # weeds in the middle of the gap
            x = rng.uniform(lo + margin, hi - margin)
            species = SPECIES[int(rng.integers(len(SPECIES)))]
            r = rng.uniform(*cfg.weed_radius)
            weeds.append(Weed(len(weeds), species, float(x), float(y), float(r), s))
            y += rng.uniform(*cfg.weed_gap)
    return weeds


def _spans(n: int, parts: tuple[tuple[float, float], ...]) -> np.ndarray:
    out = np.zeros(n, bool)
    for a, b in parts:
        out[int(round(a * n)):int(round(b * n))] = True
    return out


def camera_states(cfg: ScenarioConfig, rng: np.random.Generator) -> np.ndarray:
    """(3, n_frames) array of :data:`STATES` names for the scenario's disturbances.

    Vibration stretches (``blur_bursts`` per 60 frames, 6-12 frames each) shake the whole
    boom; within a stretch each camera's frame is motion-blurred with probability
    ``blur_share``, independently (the blur changes from frame to frame).  The faulty
    camera stays faulty and the occluded one occluded during a stretch.

    Parameters
    ----------
    cfg : ScenarioConfig
        The configuration.
    rng : numpy.random.Generator
        Draws the vibration stretches (lost frames come from a generator seeded by
        ``cfg.seed`` alone).

    Returns
    -------
    numpy.ndarray
        ``(3, n_frames)`` object array of state names.
    """
    n = cfg.n_frames
    states = np.full((3, n), "ok", dtype=object)
    bursts = 0 if cfg.fault == "none" else max(1, int(round(cfg.blur_bursts * n / 60)))
    for _ in range(bursts):
        length = int(rng.integers(6, 13))
        start = int(rng.integers(0, max(1, n - length)))
        hit = rng.random((3, min(length, n - start))) < cfg.blur_share
        states[:, start:start + hit.shape[1]][hit] = "blur"
    if cfg.fault == "faulty":
        states[2, _spans(n, ((0.13, 0.53), (0.67, 1.0)))] = "faulty"
    elif cfg.fault == "occluded":
        states[0, _spans(n, ((0.2, 0.5),))] = "occluded"
    lost = np.random.default_rng([cfg.seed, 8, 3]).random((3, n)) < cfg.lost_prob
    lost[:, 0] = False
    states[lost] = "lost"
    return states


#: Share of a bump's jolt on (pitch, roll, yaw): a wheel on a clod rolls and turns the vehicle.
BUMP_AXES = np.array([0.2, 1.0, 1.0])


def boom_shake(cfg: ScenarioConfig) -> np.ndarray:
    """(n_frames, 4) boom shake per frame: pitch, roll, yaw (deg) and lateral sway (m).

    Each frame draws fresh jitter (std ``cfg.shake_deg`` and ``cfg.sway_m``; at 10 frames
    a second the vibration of an engine and of the ground is uncorrelated from one frame
    to the next).  With probability ``cfg.bump_prob`` a frame starts a bump: one wheel
    hits a clod or a rut, so the vehicle mostly rolls and turns: a jolt of ``cfg.bump_deg``
    times :data:`BUMP_AXES` on (pitch, roll, yaw) with random signs, halving every frame
    after (a damped suspension).  Seeded by ``cfg.seed`` alone, from its own generator, so the
    other random streams of the scenario do not depend on it.  Frame 0 is still.

    Parameters
    ----------
    cfg : ScenarioConfig
        The configuration.

    Returns
    -------
    numpy.ndarray
        ``(n_frames, 4)`` float64.
    """
    n = cfg.n_frames
    rng = np.random.default_rng([cfg.seed, 8, 4])
    out = np.zeros((n, 4))
    out[:, :3] = rng.normal(0.0, 1.0, (n, 3)) * np.asarray(cfg.shake_deg, float)
    out[:, 3] = rng.normal(0.0, cfg.sway_m, n) if cfg.sway_m > 0 else 0.0
    starts = rng.random(n) < cfg.bump_prob
    signs = rng.choice([-1.0, 1.0], (n, 3))
    jolt = np.zeros(3)
    for i in range(n):
        jolt = 0.5 * jolt + (cfg.bump_deg * BUMP_AXES * signs[i] if starts[i] else 0.0)
        out[i, :3] += jolt
    out[0] = 0.0
    return out


def _camera_pose(base: FieldParams, spec: CameraSpec, x0: float, y0: float,
                 rng: np.random.Generator | None, vibration: float,
                 shake=(0.0, 0.0, 0.0, 0.0)) -> FieldParams:
    jp = jr = 0.0
    if rng is not None and vibration > 0:
        jp, jr = rng.normal(0, vibration, 2)
    sp, sr, sy, sx = (float(v) for v in shake)
    return base.replace(
        x0=x0 + spec.lateral + sx, y0=y0, yaw_deg=spec.yaw_deg + sy,
        pitch_deg=spec.pitch_deg + jp + sp,
        roll_deg=jr + sr, cam_height=spec.height, exposure=spec.exposure,
        white_balance=spec.white_balance, noise_sigma=spec.noise_sigma,
    )


def _occluder_mask(w: int, h: int) -> np.ndarray:
    """A clod of mud on the lens: a blob over the lower middle of the view."""
    mask = np.zeros((h, w), np.uint8)
    cv2.ellipse(mask, (int(0.55 * w), int(0.62 * h)), (int(0.3 * w), int(0.22 * h)), 15, 0, 360,
                255, -1)
    return mask > 0


def _paint(image: np.ndarray, weed_ids: np.ndarray, labels: np.ndarray, pose: FieldParams,
           weeds: list[Weed], sprites: dict, rng: np.random.Generator, spec: CameraSpec) -> None:
    """Warp each visible weed's sprite onto the ground in ``image`` (in place)."""
    H, W = image.shape[:2]
    gain = spec.exposure * np.asarray(spec.white_balance)
    for w in weeds:
        dy = w.y - pose.y0
        if not PAINTED[0] < dy < PAINTED[1]:
            continue
        rgb, mask = sprites[w.id]
        size = rgb.shape[0]
        half = w.radius * 1.25  # the sprite's plant fills ~80 % of its square
        # sprite corners (TL, TR, BR, BL in sprite pixels) lie at these ground points;
        # sprite "up" points forward (+Y)
        X = np.array([w.x - half, w.x + half, w.x + half, w.x - half])
        Y = np.array([w.y + half, w.y + half, w.y - half, w.y - half])
        uv = project_ground(pose, X, Y)
        if not np.all(np.isfinite(uv)):
            continue
        if uv[:, 0].max() < 0 or uv[:, 0].min() >= W or uv[:, 1].max() < 0 or uv[:, 1].min() >= H:
            continue
        src = np.array([[0, 0], [size - 1, 0], [size - 1, size - 1], [0, size - 1]], np.float32)
        M = cv2.getPerspectiveTransform(src, uv.astype(np.float32))
        warped = cv2.warpPerspective(rgb, M, (W, H), flags=cv2.INTER_LINEAR)
        m = cv2.warpPerspective(mask.astype(np.uint8) * 255, M, (W, H),
                                flags=cv2.INTER_LINEAR) > 127
        if not m.any():
            continue
        pix = warped[m].astype(np.float64) * gain
        pix += rng.normal(0, spec.noise_sigma, pix.shape)
        image[m] = np.clip(pix, 0, 255).astype(np.uint8)
        weed_ids[m] = w.id
        labels[m] = 2


def _blur(image: np.ndarray, length: int) -> np.ndarray:
    """Vertical motion blur (the vehicle pitching/bouncing), ``cv2.filter2D``."""
    k = np.zeros((length, length), np.float32)
    k[:, length // 2] = 1.0 / length
    return cv2.filter2D(image, -1, k, borderType=cv2.BORDER_REFLECT)


def _boxes(weed_ids: np.ndarray) -> dict[int, tuple[int, int, int, int]]:
    out = {}
    for wid in np.unique(weed_ids):
        if wid < 0:
            continue
        ys, xs = np.nonzero(weed_ids == wid)
        out[int(wid)] = (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)
    return out


def simulate(config: ScenarioConfig | None = None, progress=None, **overrides) -> Scenario:
    """Simulate one pass (see the module docstring); seeded, same config same pixels.

    ``progress`` an optional callable ``progress(i, n)`` called after each frame (e.g. a
    tqdm update).  Keyword overrides replace :class:`ScenarioConfig` fields.
    Cost: three field renders per frame, about 0.15-0.3 s per frame on one core.

    Parameters
    ----------
    config : ScenarioConfig or None, default=None
        The configuration; None is ``ScenarioConfig()``.
    progress : callable or None, default=None
        ``progress(i, n)`` after each frame.
    **overrides
        :class:`ScenarioConfig` fields replacing ``config``'s.

    Returns
    -------
    Scenario
        Weeds, frames and camera states.

    Raises
    ------
    ValueError
        An override out of range (see :class:`ScenarioConfig`).
    TypeError
        ``progress`` neither None nor callable.
    """
    if progress is not None and not callable(progress):
        # progress=1 failed after the first frame's renders ("'int' object is not callable")
        raise TypeError(f"simulate: progress must be None or a callable progress(i, n), got "
                        f"{progress!r}")
    cfg = (config or ScenarioConfig())
    if overrides:
        cfg = cfg.replace(**overrides)
    rng = np.random.default_rng([cfg.seed, 8])
    W, H = cfg.image_size
    base = FieldParams(width=W, height=H, focal_px=290.0 * W / 320, weed_pressure=0.0,
                       weed_size=0.03, gap_prob=0.05, jpeg_quality=0)
    step = cfg.speed / cfg.fps
    y_end = cfg.n_frames * step + cfg.zone[1] + 4.0
    weeds = _place_weeds(cfg, np.random.default_rng([cfg.seed, 8, 1]), y_end)
    sprites, source = {}, "synth.weeds"
    for w in weeds:
        img, mask, source = _sprite(w.species, 96, cfg.seed * 1000 + w.id)
        sprites[w.id] = (img, mask)
    states = camera_states(cfg, np.random.default_rng([cfg.seed, 8, 2]))
    occ = _occluder_mask(W, H)
    shake = boom_shake(cfg)
    frames = []
    drift, drift_v = 0.0, 0.0
    for i in range(cfg.n_frames):
        if i:  # a smooth lateral wander: the lateral speed is a slowly varying random walk
            drift_v = 0.9 * drift_v + rng.normal(0, 0.1 * cfg.drift_m)
            drift = float(np.clip(drift + drift_v / cfg.fps * 2, -cfg.drift_m, cfg.drift_m))
            if abs(drift) >= cfg.drift_m:
                drift_v = 0.0
        y0 = i * step
        x0 = drift
        views = []
        for c, spec in enumerate(cfg.rig):
            state = str(states[c, i])
            pose = _camera_pose(base, spec, x0, y0, rng, cfg.vibration_deg, shake[i])
            nominal = _camera_pose(base, spec, 0.0, y0, None, 0.0)
            if state == "faulty":  # a failing sensor: colour cast and more noise
                pose = pose.replace(white_balance=(1.25, 0.92, 0.8), noise_sigma=7.0)
            frame_rng = np.random.default_rng([cfg.seed, 9, i, c])
            image, labels, _ = render_image(pose, cfg.seed, frame_rng)
            image = image.copy()
            weed_ids = np.full((H, W), -1, np.int16)
            _paint(image, weed_ids, labels, pose, weeds, sprites, frame_rng, spec)
            occluder = np.zeros((H, W), bool)
            if state == "occluded":
                occluder = occ
                mud = np.array([92, 70, 50]) * (0.85 + 0.3 * frame_rng.random((int(occ.sum()), 1)))
                image[occ] = mud.astype(np.uint8)
                weed_ids[occ] = -1
                labels[occ] = 0
            if state == "blur":
                image = _blur(image, cfg.blur_length)
            if state == "lost":  # a dropped frame: black, nothing visible
                image[:] = 0
                weed_ids[:] = -1
                labels[:] = 0
            boxes = _boxes(weed_ids)
            views.append(CameraView(spec.name, image, weed_ids, labels, pose, nominal, state,
                                    occluder, boxes, {k: weeds[k].species for k in boxes}))
        in_zone = []
        for s in range(len(cfg.sections)):
            wid = -1
            for w in weeds:
                if w.section == s and cfg.zone[0] <= w.y - y0 < cfg.zone[1]:
                    wid = w.id
                    break
            in_zone.append(wid)
        centre_pose = views[1].pose
        steady = views[1].nominal.replace(x0=x0 + cfg.rig[1].lateral)
        frames.append(ScenarioFrame(i, i / cfg.fps, x0, y0, tuple(views), tuple(in_zone),
                                    row_truth(centre_pose), drift, row_truth(steady),
                                    tuple(float(v) for v in shake[i])))
        if progress is not None:
            progress(i + 1, cfg.n_frames)
    return Scenario(cfg, tuple(weeds), tuple(frames), states, source)


__all__ = [
    "CAMERAS",
    "DEFAULT_RIG",
    "FAULTS",
    "LOOK_ALIKE",
    "MIN_WEED_GAP",
    "PAINTED",
    "SPECIES",
    "STATES",
    "CameraSpec",
    "CameraView",
    "Scenario",
    "ScenarioConfig",
    "ScenarioFrame",
    "Weed",
    "boom_shake",
    "camera_states",
    "simulate",
]
