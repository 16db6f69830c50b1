"""The whole robot, one frame at a time: rows -> steering, weeds -> evidence -> fusion -> spray.

:class:`Pipeline` joins the chapters' modules the way fig. 1.3 of the thesis draws the
robot.  For every frame of a :class:`~agbot_lite.synth.scenario.Scenario` it runs

1. **rows** (ch. 3): :class:`~agbot_lite.rows.carolif.Carolif` on the centre camera (top
   view from four boundary points, eq. 3.6, calibrated from the camera's nominal mounting
   and the planted row spacing, :func:`boundary_points_from_mounting`), the centre row's
   column at a reference image row, smoothed by
   :class:`~agbot_lite.rows.tracking.RowCenterTracker` (Kalman, eq. 3.12-3.21) -> the
   vehicle's lateral offset from the row, i.e. the steering error;
2. **weed boxes** per camera: vegetation segmentation (GREEN index + Otsu,
   :func:`~agbot_lite.vision.vegetation.segment_vegetation`), connected components
   (``cv2.connectedComponentsWithStats``), each blob placed on the ground with the camera's
   calibrated pose; blobs on a crop row (by the row estimate of step 1) are crop, the rest
   weed candidates; candidates in the decision zone are assigned to nozzle sections;
3. **class probabilities** per box, from a classifier (see below);
4. **evidence**: BPA of eq. 6.29-6.30 (:func:`~agbot_lite.evidence.bpa_from_classifier`,
   precision/recall of table 6.8), optionally discounted by the fuzzy box confidence;
5. **fusion**: time fusion per camera and section (:class:`~agbot_lite.evidence.TimeFusion`,
   §6.6), then space fusion across cameras (:func:`~agbot_lite.evidence.space_fusion`,
   the eight steps of §6.5); the same evidence also goes through the baselines of the
   ablation (raw camera, Dempster, time only, space only, fuzzy-weighted);
6. **spray**: per nozzle section, spray when a weed is seen in the zone, with the
   herbicide of the fused species.

The classifier is passed in (any object with ``predict_proba(view, boxes, rng)``); both
implementations live in :mod:`agbot_lite.classifiers`: the default
:class:`~agbot_lite.classifiers.ThesisConfusionClassifier`, a clearly labelled
**stand-in** (a simulated sensor: it reads the species under a box from the simulator and
draws a softmax from the shared :class:`~agbot_lite.synth.confusion.ConfusionModel`), and
:class:`~agbot_lite.classifiers.SceneCNNClassifier`, the weeds chapter's network.

The fuzzy box confidence is :func:`agbot_lite.fuzzy.box_confidence.box_confidence_system`
(the thesis's §7.4 system adapted to boxes mapped into the centre camera); it weights the
evidence by Shafer's discounting (:func:`agbot_lite.evidence.discount.discount`).  This
module only orchestrates: every computation is one of the chapters' functions.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import cv2
import numpy as np

from agbot_lite.classifiers import ThesisConfusionClassifier
from agbot_lite.evidence import (
    MassFunction,
    TimeFusion,
    bpa_from_classifier,
    fuse,
    space_fusion,
)
from agbot_lite.evidence.discount import discount
from agbot_lite.evidence.frame import Frame
from agbot_lite.fuzzy.box_confidence import box_confidence_system
from agbot_lite.synth.scenario import SPECIES, CameraView, Scenario
from agbot_lite.thesis import CAMERAS, TABLE_6_8_PRECISION, TABLE_6_8_RECALL
from agbot_lite.vision.boxes import box_area, grow_box, warp_box
from agbot_lite.vision.boxes import iou as box_iou  # public alias, see __all__
from agbot_lite.vision.camera import CameraPose, Pose, ground_coordinates, project_ground
from agbot_lite.vision.checks import Check, Interval, validate_params
from agbot_lite.vision.homography import homography_from_4_points
from agbot_lite.vision.vegetation import segment_vegetation

#: Herbicide per species and the tank holding it (placeholders named by their target weed;
#: configurable with ``Pipeline(herbicides=...)``; not agronomic advice).
HERBICIDES = {"cocklebur": "cocklebur herbicide (tank A)",
              "pigweed": "pigweed herbicide (tank B)",
              "ragweed": "ragweed herbicide (tank C)"}

#: Fusion configurations of the ablation, in table order.
CONFIGS = (
    "raw left", "raw centre", "raw right",
    "time centre",
    "dempster", "murphy", "space",
    "space+time", "space+time dempster", "space+time+fuzzy",
)


# ----------------------------------------------------------------------------- boxes
def map_box(box, H: np.ndarray) -> tuple[float, float, float, float]:
    """Bounding box of a box's four corners mapped by homography ``H`` (3x3):
    :func:`agbot_lite.vision.boxes.warp_box` as a tuple.

    Parameters
    ----------
    box : array-like
        ``(x0, y0, x1, y1)`` px in the source image.
    H : numpy.ndarray
        ``(3, 3)`` homography, source -> target pixels.

    Returns
    -------
    tuple of float
        ``(x0, y0, x1, y1)`` px in the target image.
    """
    return tuple(float(v) for v in warp_box(box, H))


def ground_homography(src_pose, dst_pose, zone: tuple[float, float]) -> np.ndarray:
    """Image-to-image homography of the ground plane between two calibrated camera poses.

    Four ground points spanning the decision zone are projected into both cameras and the
    four-point homography of eq. 3.6 is solved (:func:`homography_from_4_points`).

    Parameters
    ----------
    src_pose, dst_pose : Pose
        Calibrated poses of the two cameras.
    zone : tuple of float
        ``(near, far)`` metres ahead of ``dst_pose``.

    Returns
    -------
    numpy.ndarray
        ``(3, 3)``, ``src`` image pixels -> ``dst`` image pixels.

    Raises
    ------
    ValueError
        ``zone`` not two finite numbers (metres) with ``0 < near < far``.
    """
    # ("1", "2") passed float() and then failed in numpy's 'add' (UFuncTypeError)
    if (not isinstance(zone, tuple | list | np.ndarray) or len(zone) != 2
            or not all(Interval(float)(v) for v in zone)):
        raise ValueError(f"zone must be (near, far) metres with 0 < near < far, got {zone!r}")
    near, far = (float(v) for v in zone)
    if not 0 < near < far:
        # (2, 1) gave a homography of a flipped zone without complaint
        raise ValueError(f"zone must be (near, far) metres with 0 < near < far, got {zone!r}")
    X = np.array([-0.6, 0.6, 0.6, -0.6])
    Y = dst_pose.y0 + np.array([far, far, near, near])
    return homography_from_4_points(project_ground(src_pose, X, Y),
                                    project_ground(dst_pose, X, Y))


def boundary_points_from_mounting(pose: Pose, row_spacing: float, max_spacing: float = 0.44
                                  ) -> tuple[np.ndarray, int]:
    """Top-view boundary points (TL, TR, BR, BL) from a camera's mounting and the row spacing.

    What a robot knows before it sees a frame: its camera's calibrated pose (``pose``, see
    :mod:`agbot_lite.vision.camera`) and the planted row spacing.  Driving centred on a row,
    the rows lie on the ground at ``X = k * row_spacing`` (vehicle frame, the vehicle at
    ``X = pose.x0``); rows ``k = -1`` and ``+1`` are projected into the image
    (:func:`~agbot_lite.vision.camera.project_ground`) and sampled at two image rows: the
    bottom one is the lowest where their half-distance is below ``max_spacing`` of the image
    width (both stay inside the image with a margin), the top one a sixth of the way from
    the first image row that sees the ground down to it (at least 10 rows).

    Parameters
    ----------
    pose : Pose
        The camera's calibrated (nominal) pose; only its camera fields are read.
    row_spacing : float
        Distance between crop rows, m, > 0.
    max_spacing : float, default=0.44
        Largest half-distance between the rows ``-1`` and ``+1`` at the bottom image row,
        as a fraction of the image width.

    Returns
    -------
    points : ndarray of shape (4, 2)
        ``(x, y)`` pixels, the order of :class:`~agbot_lite.rows.carolif.Carolif`'s
        ``boundary_points``.
    bottom : int
        The bottom image row (the pipeline's reference row for the steering offset).
    """
    if not Interval(float, 0, closed="right")(row_spacing):  # ("0.75": 'ufunc isfinite')
        raise ValueError(f"row_spacing must be a finite distance > 0 m, got {row_spacing!r}")
    # NaN was reported as rows that "do not fit"; inf (or > 1) let rows wider than the image in
    validate_params("boundary_points_from_mounting", locals(),
                    {"max_spacing": Interval(float, 0, 1, closed="right")})
    pose = CameraPose.of(pose)
    W, H = pose.width, pose.height
    # every row as a dense ground line from 5 cm to 10 km ahead, read at each image row
    Y = pose.y0 + np.geomspace(0.05, 1e4, 20000)
    v = np.arange(H, dtype=float)
    cols = np.empty((H, 3))
    for i, k in enumerate((-1, 0, 1)):
        uv = project_ground(pose, np.full_like(Y, pose.x0 + k * row_spacing), Y)
        order = np.argsort(uv[:, 1], kind="stable")
        cols[:, i] = np.interp(v, uv[order, 1], uv[order, 0], left=np.nan, right=np.nan)
    spacing = (cols[:, 2] - cols[:, 0]) / 2
    seen = np.flatnonzero(np.isfinite(spacing))
    fits = seen[spacing[seen] < max_spacing * W]
    if fits.size < 2:
        raise ValueError(
            f"rows {row_spacing} m apart do not fit in the {W}-pixel-wide image of this camera "
            "pose; check the pose or the row spacing")
    first, bottom = int(seen[0]), int(fits[-1])
    top = first + max(10, (bottom - first) // 6)
    if top >= bottom:
        raise ValueError("the camera sees too few image rows of ground to calibrate a top view")
    points = np.array([[cols[top, 0], top], [cols[top, 2], top], [cols[bottom, 2], bottom],
                       [cols[bottom, 0], bottom]], float)
    return points, bottom


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class RowEstimate:
    """Row stage of one frame: detected rows (centre camera), centre column and offsets.

    ``measured_px``/``tracked_px``: centre row column minus image centre at ``y_ref`` (NaN
    when none); ``truth_px`` the same from the ``.crp`` truth of the un-shaken camera at
    the vehicle's true offset (:attr:`ScenarioFrame.steer_truth`: the jitter is noise to
    remove, not signal); ``offset_m`` the tracked vehicle offset from the row (m, + right; the
    steering error), ``raw_offset_m`` the same from the raw detection (the last one held
    when a frame has none), ``truth_m`` the
    vehicle's true offset.

    Parameters
    ----------
    rows : tuple
        The detected rows (``x_at(y)``).
    y_ref : int
        Reference image row, px.
    measured_px, tracked_px, truth_px : float
        Centre-row columns minus the image centre, px.
    offset_m : float
        Tracked vehicle offset, m (0 when unknown).
    truth_m : float
        True vehicle offset, m.
    ms : float
        Row detection time, ms.
    raw_offset_m : float, default=nan
        Offset from the raw (held) detection, m.
    """

    rows: tuple
    y_ref: int
    measured_px: float
    tracked_px: float
    truth_px: float
    offset_m: float
    truth_m: float
    ms: float
    raw_offset_m: float = float("nan")


@dataclass(frozen=True)
class WeedDetection:
    """One weed box in one camera: box px, ground position (m, vehicle frame), section
    (-1 = outside every section or the zone), class probabilities, fuzzy confidence 0-100.

    Parameters
    ----------
    camera : str
        Camera name.
    box : tuple of float
        ``(x0, y0, x1, y1)`` px.
    ground : tuple of float
        ``(X, Y)`` m, vehicle frame.
    section : int
        Nozzle section, -1 outside.
    probabilities : numpy.ndarray
        ``(3,)`` class probabilities (species order).
    confidence : float, default=nan
        Fuzzy confidence, 0-100 (NaN: not computed, outside the zone; 0 where no rule of
        the confidence system fires).
    """

    camera: str
    box: tuple[float, float, float, float]
    ground: tuple[float, float]
    section: int
    probabilities: np.ndarray
    confidence: float = float("nan")


@dataclass(frozen=True)
class FrameResult:
    """Every stage's output for one frame.

    ``detections[c]`` camera ``c``'s weed boxes; ``evidence[c][s]`` its BPA for section
    ``s`` (None when it saw nothing there); ``timed[c][s]`` its time-fused evidence (§6.6)
    this frame (None when it saw nothing); ``decisions[config][s]`` species index or -1
    (no weed seen); ``fused[config][s]`` the fused mass function (or None);
    ``spray[s]`` the herbicide (None = closed) of the main configuration; ``truth[s]`` the
    species index in the zone (-1 none); ``timings`` milliseconds per stage.

    Parameters
    ----------
    index : int
        Frame number.
    rows : RowEstimate
        Row stage.
    detections : tuple of tuple of WeedDetection
        Per camera.
    evidence : tuple of tuple of (MassFunction or None)
        Per camera and section.
    timed : tuple of tuple of (MassFunction or None)
        Per camera and section.
    fused : dict of str to tuple of (MassFunction or None)
        Per configuration and section.
    decisions : dict of str to tuple of int
        Per configuration and section.
    spray : tuple of (str or None)
        Per section.
    truth : tuple of int
        Per section.
    timings : dict of str to float, default={}
        Per stage, ms.
    """

    index: int
    rows: RowEstimate
    detections: tuple[tuple[WeedDetection, ...], ...]
    evidence: tuple[tuple[MassFunction | None, ...], ...]
    timed: tuple[tuple[MassFunction | None, ...], ...]
    fused: dict[str, tuple[MassFunction | None, ...]]
    decisions: dict[str, tuple[int, ...]]
    spray: tuple[str | None, ...]
    truth: tuple[int, ...]
    timings: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class PipelineRun:
    """A scenario run: per-frame results plus the settings used.

    Parameters
    ----------
    scenario : Scenario
        The simulated pass.
    frames : tuple of FrameResult
        One per frame.
    ts : int
        Time-fusion window, frames.
    classifier : str
        The classifier's name.
    main : str
        The configuration that drove the sprayer.
    settings : dict, default={}
        Settings recorded with the run.
    """

    scenario: Scenario
    frames: tuple[FrameResult, ...]
    ts: int
    classifier: str
    main: str
    settings: dict = field(default_factory=dict)

    def decisions(self, config: str) -> np.ndarray:
        """(n_frames, n_sections) species index decided by ``config`` (-1 = none)."""
        return np.array([f.decisions[config] for f in self.frames])

    def truth(self) -> np.ndarray:
        return np.array([f.truth for f in self.frames])


# ----------------------------------------------------------------------------- pipeline
def default_row_detector(boundary_points: np.ndarray):
    """CAROLIF with the simulated boom's settings, on the calibrated boundary points.

    Parameters
    ----------
    boundary_points : numpy.ndarray
        ``(4, 2)`` top-view boundary points px (TL, TR, BR, BL).

    Returns
    -------
    Carolif
        The detector.
    """
    from agbot_lite.rows.carolif import Carolif

    return Carolif(boundary_points=boundary_points, top_view_size=(160, 120),
                   row_distance=80.0, min_cluster_size=100)


def default_row_tracker():
    """The Kalman row-centre tracker with the simulated boom's settings."""
    from agbot_lite.rows.tracking import RowCenterTracker

    return RowCenterTracker(q=1.0, r=4.0, gate=40.0, max_misses=8, min_hits=2)


@dataclass(frozen=True)
class RowStageConfig:
    """The row stage's detector and tracker, built per scenario.

    Parameters
    ----------
    make_detector : callable, default=default_row_detector
        ``boundary_points (4, 2) -> detector`` with ``detect(image) -> result`` whose
        ``rows`` have ``x_at(y)`` and which has ``total_ms`` (e.g. ``rows.Carolif``).
    make_tracker : callable, default=default_row_tracker
        ``() -> tracker`` with ``step(points (n, 2)) -> estimates`` (``rows.RowCenterTracker``).
    """

    make_detector: Callable = default_row_detector
    make_tracker: Callable = default_row_tracker


def _per_species(values, ok, *, extra: bool = False) -> bool:
    """True when ``values`` is a mapping giving every species a value passing ``ok`` (and,
    unless ``extra``, naming nothing else)."""
    if not isinstance(values, Mapping) or not set(SPECIES) <= set(values):
        return False
    if not extra and set(values) != set(SPECIES):
        return False
    return all(ok(values[s]) for s in SPECIES)


def _check_probabilities(probs, n_boxes: int, classifier) -> np.ndarray:
    """Check a classifier's ``predict_proba`` output: ``(n_boxes, n_species)`` in [0, 1].

    A ``(1, 3)`` array used to be broadcast to every box without a word, and an
    ``(n, 2)`` one failed with a NumPy broadcast error naming neither the classifier nor
    the shape it needed.

    Parameters
    ----------
    probs : array-like
        What ``classifier.predict_proba(view, boxes, rng)`` returned.
    n_boxes : int
        How many boxes it was asked about.
    classifier : object
        The classifier (named in the message).

    Returns
    -------
    numpy.ndarray
        ``probs`` as a float64 array of shape ``(n_boxes, len(SPECIES))``.

    Raises
    ------
    ValueError
        Another shape, or values not finite or outside [0, 1].
    """
    name = f"{type(classifier).__name__}.predict_proba"
    want = (n_boxes, len(SPECIES))
    try:
        arr = np.asarray(probs, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must return a {want} array of probabilities (one row per "
                         f"box, columns {list(SPECIES)}), got {type(probs).__name__}") from None
    if arr.shape != want:
        raise ValueError(f"{name} must return shape (n_boxes, n_species) = {want} (one row "
                         f"per box, columns {list(SPECIES)}), got shape {arr.shape}")
    bad = arr[~(np.isfinite(arr) & (arr >= 0) & (arr <= 1))]
    if bad.size:
        raise ValueError(f"{name} must return finite probabilities in [0, 1], got "
                         f"{bad.size} value(s) outside, e.g. {float(bad[0])!r}")
    return arr


class Pipeline:
    """Rows, weeds, evidence, fusion and spray decisions for a simulated pass.

    Parameters
    ----------
    ts : int, default=4
        Time-fusion window (frames), the thesis's ``t_s``.
    classifier : object, default=None
        Object with ``predict_proba(view, boxes, rng) -> (n_boxes, 3)``, probabilities
        in [0, 1] with columns in :data:`SPECIES` order (checked on every call); None =
        the labelled stand-in :class:`~agbot_lite.classifiers.ThesisConfusionClassifier`.
    precision, recall : dict of str to float, default=None
        Per class, for eq. 6.29: every species, nothing else, each in [0, 1] (None =
        table 6.8).
    main : str, default="space+time"
        The configuration of :data:`CONFIGS` that drives the sprayer.
    crop_band : float, default=0.17
        Blobs whose ground position is within this distance (m) of a crop row are crop.
    min_area, max_area : int, default=25, 4000
        Blob size range (px) of weed candidates, ``1 <= min_area <= max_area``.
    reset_after : int, default=2
        Forget a section's time windows after this many frames with no detection there.
    herbicides : dict of str to str, default=None
        Species -> herbicide, naming every species (None = :data:`HERBICIDES`).
    box_margin : float, default=0.5
        Boxes are grown by this fraction of their size per side before the fuzzy IoU.
    seed : int, default=0
        Seed of the classifier's randomness.
    row_stage : RowStageConfig, default=None
        The row detector and tracker (None = CAROLIF + Kalman with the boom's settings).
    row_spacing : float, default=0.75
        The planted row spacing, m: a setting of the robot (like a seeder's), used with each
        camera's nominal mounting to calibrate the top view and to tell crop from weeds.

    Raises
    ------
    ValueError
        A parameter out of range (the message names it): among others ``precision``,
        ``recall`` or ``herbicides`` missing a species or (precision, recall) outside
        [0, 1], ``min_area > max_area``.  :meth:`run` raises it too when the classifier's
        ``predict_proba`` returns another shape than ``(n_boxes, 3)`` or values that are
        not finite or outside [0, 1].
    """

    _parameter_constraints = {
        "ts": Interval(int, 1),
        # checked here, not at the first weed seen mid-run (a bare KeyError / late
        # EvidenceError); the same rule as bpa_from_classifier's: every species, in [0, 1]
        "precision": Check(lambda v: _per_species(v, Interval(float, 0, 1)),
                           f"a dict giving every species of {list(SPECIES)} a number in [0, 1]",
                           allow_none=True),
        "recall": Check(lambda v: _per_species(v, Interval(float, 0, 1)),
                        f"a dict giving every species of {list(SPECIES)} a number in [0, 1]",
                        allow_none=True),
        "herbicides": Check(lambda v: _per_species(v, lambda h: isinstance(h, str), extra=True),
                            f"a dict naming a herbicide (str) for every species of "
                            f"{list(SPECIES)}", allow_none=True),
        "main": Check(lambda v: v in CONFIGS, f"a main configuration, one of {list(CONFIGS)}"),
        "crop_band": Interval(float, 0),
        "min_area": Interval(int, 1),
        "max_area": Interval(int, 1),
        "reset_after": Interval(int, 1),
        "box_margin": Interval(float, 0),
        "row_spacing": Interval(float, 0, closed="neither"),
        "seed": Interval(int, 0),  # -1 failed later inside NumPy, 2.5 there too
    }

    def __init__(self, ts: int = 4, classifier=None, precision=None, recall=None,
                 main: str = "space+time", crop_band: float = 0.17, min_area: int = 25,
                 max_area: int = 4000, reset_after: int = 2, herbicides: dict | None = None,
                 box_margin: float = 0.5, seed: int = 0,
                 row_stage: RowStageConfig | None = None, row_spacing: float = 0.75):
        validate_params("Pipeline", locals(), self._parameter_constraints)
        # min_area > max_area left no blob a weed candidate: the sprayer never opened
        validate_params("Pipeline", locals(), {"max_area": Check(
            lambda v: v >= min_area, f"an integer >= min_area ({min_area})")})
        if classifier is not None and not callable(getattr(classifier, "predict_proba", None)):
            # "cnn" or a class instead of an instance failed only after the whole simulation
            raise TypeError("Pipeline: classifier must be None or an object with "
                            "predict_proba(view, boxes, rng) (agbot_lite.classifiers), got "
                            f"{classifier!r}")
        self.ts = int(ts)
        self.classifier = classifier or ThesisConfusionClassifier()
        self.precision = dict(TABLE_6_8_PRECISION if precision is None else precision)
        self.recall = dict(TABLE_6_8_RECALL if recall is None else recall)
        self.main = main
        self.crop_band, self.min_area, self.max_area = crop_band, min_area, max_area
        self.reset_after = reset_after
        self.box_margin = box_margin
        self.herbicides = dict(HERBICIDES if herbicides is None else herbicides)
        self.seed = seed
        self.row_stage = RowStageConfig() if row_stage is None else row_stage
        self.row_spacing = float(row_spacing)
        self.frame = Frame(SPECIES)
        self.confidence_system = None

    # -- setup -----------------------------------------------------------------------
    def _setup(self, scenario: Scenario) -> None:
        cfg = scenario.config
        # the calibration: each camera's nominal mounting (no image, no truth is read)
        nominal = [CameraPose.of(v.nominal) for v in scenario.frames[0].views]
        centre = CAMERAS.index("centre")
        pts, self.y_ref = boundary_points_from_mounting(nominal[centre], self.row_spacing)
        self.carolif = self.row_stage.make_detector(pts)
        self.tracker = self.row_stage.make_tracker()
        # ground homographies from each camera into the centre camera (calibration)
        self.to_centre = [ground_homography(p, nominal[centre], cfg.zone) for p in nominal]
        self._rng = np.random.default_rng([self.seed, 88])
        self._windows = {name: [[TimeFusion(self.ts) for _ in cfg.sections] for _ in CAMERAS]
                         for name in ("time", "fuzzy")}
        self._dempster = [[deque(maxlen=self.ts) for _ in cfg.sections] for _ in CAMERAS]
        self._idle = [0] * len(cfg.sections)
        self._last_raw = float("nan")
        if self.confidence_system is None:
            self.confidence_system = box_confidence_system()

    # -- stages ----------------------------------------------------------------------
    def rows_stage(self, fr) -> RowEstimate:
        """CAROLIF on the centre image, Kalman-tracked centre row -> steering offset."""
        view = fr.views[CAMERAS.index("centre")]
        det = self.carolif.detect(view.image)
        W = view.image.shape[1]
        y = self.y_ref
        xs = np.array([float(r.x_at(y)) for r in det.rows])
        pts = np.column_stack([xs, np.full(xs.size, float(y))]) if xs.size else np.zeros((0, 2))
        measured = float(xs[np.argmin(np.abs(xs - W / 2))] - W / 2) if xs.size else np.nan
        if np.isfinite(measured):
            self._last_raw = measured
        held = self._last_raw  # without a tracker, a controller holds the last detection
        est = [e for e in self.tracker.step(pts) if e.confirmed]
        if est:
            cols = np.array([e.position[0] for e in est])
            tracked = float(cols[np.argmin(np.abs(cols - W / 2))] - W / 2)
        else:
            tracked = measured

        def metres(px: float) -> float:
            # the row's lateral position relative to the camera, on the calibrated ground
            # plane; the vehicle is offset by minus that (row seen left = vehicle right)
            if not np.isfinite(px):
                return float("nan")
            g = ground_coordinates(view.nominal, np.array([W / 2 + px, W / 2]),
                                   np.array([y, y]))
            return -float(g[0, 0] - g[1, 0])

        offset = metres(tracked)
        # the truth fields are filled by reference_truth, outside the robot's stages
        return RowEstimate(det.rows, y, measured, tracked, float("nan"),
                           offset if np.isfinite(offset) else 0.0, float("nan"), det.total_ms,
                           metres(held))

    def detect_weeds(self, view: CameraView, offset_m: float, zone, sections
                     ) -> list[WeedDetection]:
        """Vegetation blobs off the crop rows, placed on the ground, with probabilities.

        ``offset_m`` the vehicle's lateral offset from the rows (the row stage's estimate);
        ``zone`` (near, far) m ahead and ``sections`` lateral bands (m, vehicle frame).
        """
        seg = segment_vegetation(view.image, "rgb", "green")
        n, _, stats, cents = cv2.connectedComponentsWithStats(seg.mask.astype(np.uint8), 8)
        boxes, grounds, secs = [], [], []
        nominal = view.nominal
        # every blob centre on the ground at once (one camera model, arrays in, arrays out)
        ground = ground_coordinates(nominal, cents[:, 0], cents[:, 1])  # (n, 2) metres
        for j in range(1, n):
            x, y, w, h, area = stats[j]
            if not self.min_area <= area <= self.max_area:
                continue
            gx, gy = ground[j]
            if not np.isfinite(gx):
                continue
            X = float(gx)  # the nominal pose sits at the camera's mount: X is vehicle-frame
            Yv = float(gy) - nominal.y0
            # crop rows lie at k * spacing - vehicle offset (vehicle frame)
            k = np.rint((X + offset_m) / self.row_spacing)
            if abs(X + offset_m - k * self.row_spacing) < self.crop_band:
                continue
            sec = -1
            if zone[0] <= Yv < zone[1]:
                for s, (lo, hi) in enumerate(sections):
                    if lo <= X < hi:
                        sec = s
            boxes.append((float(x), float(y), float(x + w), float(y + h)))
            grounds.append((X, Yv))
            secs.append(sec)
        probs = np.full((len(boxes), 3), 1.0 / 3)
        # an expensive classifier (a CNN) may ask to see only the boxes that matter
        ask = ([i for i, s in enumerate(secs) if s >= 0]
               if getattr(self.classifier, "zone_only", False) else list(range(len(boxes))))
        if ask:
            probs[ask] = _check_probabilities(
                self.classifier.predict_proba(view, [boxes[i] for i in ask], self._rng),
                len(ask), self.classifier)
        return [WeedDetection(view.name, b, g, s, p)
                for b, g, s, p in zip(boxes, grounds, secs, probs, strict=True)]

    def _confidences(self, dets: list[list[WeedDetection]]) -> list[list[WeedDetection]]:
        """Fuzzy confidence of every in-zone box against the other cameras' boxes.

        Boxes are grown by ``box_margin`` of their size before the IoU: a weed box is only
        10-30 px wide, and the vibrating boom moves the true homography by a few pixels
        from the calibrated one, which should not read as disagreement.
        """
        g = self.box_margin
        mapped = [[grow_box(map_box(d.box, self.to_centre[c]), g) for d in cam]
                  for c, cam in enumerate(dets)]
        ious, ratios, where = [], [], []
        for c, cam in enumerate(dets):
            for i, d in enumerate(cam):
                if d.section < 0:
                    continue
                best, ratio = 0.0, 100.0
                for c2, cam2 in enumerate(dets):
                    if c2 == c:
                        continue
                    for i2, d2 in enumerate(cam2):
                        if d2.section != d.section:
                            continue
                        v = box_iou(mapped[c][i], mapped[c2][i2])
                        if v > best:
                            a1 = box_area(mapped[c][i])
                            a2 = box_area(mapped[c2][i2])
                            best, ratio = v, 100.0 * a1 / max(a2, 1e-9)
                ious.append(100 * best)
                ratios.append(ratio)
                where.append((c, i))
        out = [list(cam) for cam in dets]
        if where:
            # a box no rule speaks for gets no confidence (0), as before; the built-in
            # system's rules cover all its inputs, a user's system may not
            conf = self.confidence_system.compute_many({"IoU_overlap": np.array(ious),
                                                        "Size_ratio": np.array(ratios)},
                                                       no_rule=0.0)
            for (c, i), v in zip(where, conf, strict=True):
                d = out[c][i]
                out[c][i] = WeedDetection(d.camera, d.box, d.ground, d.section, d.probabilities,
                                          float(v))
        return out

    def evidence_stage(self, dets, n_sec: int):
        """Per camera and section, the largest in-section box's BPA (eq. 6.29-6.30), its
        probabilities and its fuzzy confidence (None where the camera saw nothing)."""
        evidence, probs, confs = [], [], []
        for cam in dets:
            ev, pr, cf = [], [], []
            for s in range(n_sec):
                inside = [d for d in cam if d.section == s]
                if not inside:
                    ev.append(None)
                    pr.append(None)
                    cf.append(None)
                    continue
                d = max(inside, key=lambda d: box_area(d.box))
                ev.append(bpa_from_classifier(d.probabilities, self.frame, self.precision,
                                              self.recall))
                pr.append(d.probabilities)
                cf.append(d.confidence)
            evidence.append(tuple(ev))
            probs.append(pr)
            confs.append(cf)
        return evidence, probs, confs

    def fusion_stage(self, evidence, probs, confs, n_sec: int):
        """Per section: time fusion per camera (§6.6), space fusion across cameras (§6.5)
        and the ablation's baselines; returns ``(fused, decisions, timed)``."""
        n_cam = len(CAMERAS)
        centre = CAMERAS.index("centre")
        fused: dict[str, list] = {k: [None] * n_sec for k in CONFIGS}
        decisions: dict[str, list] = {k: [-1] * n_sec for k in CONFIGS}
        timed_all = [[None] * n_sec for _ in range(n_cam)]
        for s in range(n_sec):
            seen = [c for c in range(n_cam) if evidence[c][s] is not None]
            if not seen:
                self._idle[s] += 1
                if self._idle[s] >= self.reset_after:
                    for c in range(n_cam):
                        for name in self._windows:
                            self._windows[name][c][s].reset()
                        self._dempster[c][s].clear()
                continue
            self._idle[s] = 0
            for c, cam in enumerate(CAMERAS):
                if probs[c][s] is not None:
                    decisions[f"raw {cam}"][s] = int(np.argmax(probs[c][s]))
            ms = [evidence[c][s] for c in seen]
            timed, timed_f = [], []
            for c in seen:
                timed.append(self._windows["time"][c][s].update(evidence[c][s]))
                timed_all[c][s] = timed[-1]
                alpha = confs[c][s] / 100.0 if np.isfinite(confs[c][s]) else 0.0
                timed_f.append(self._windows["fuzzy"][c][s].update(
                    discount(evidence[c][s], min(1.0, max(0.05, alpha)))))
            if centre in seen:
                fused["time centre"][s] = timed[seen.index(centre)]
            fused["dempster"][s] = fuse(ms, "dempster")
            fused["murphy"][s] = fuse(ms, "murphy")
            fused["space"][s] = space_fusion(ms).fused if len(ms) > 1 else ms[0]
            fused["space+time"][s] = space_fusion(timed).fused if len(timed) > 1 else timed[0]
            fused["space+time+fuzzy"][s] = (space_fusion(timed_f).fused if len(timed_f) > 1
                                            else timed_f[0])
            # Dempster in time and space: window of raw evidence combined by Dempster's rule
            dwin = [self._dempster_window(c, s, evidence[c][s]) for c in seen]
            fused["space+time dempster"][s] = fuse(dwin, "dempster")
            for k, m in fused.items():
                if m[s] is not None and not k.startswith("raw"):
                    decisions[k][s] = SPECIES.index(m[s].decision())
        return fused, decisions, timed_all

    def spray_stage(self, decisions) -> tuple[str | None, ...]:
        """The herbicide per nozzle section (None = closed) of the main configuration."""
        return tuple(self.herbicides[SPECIES[d]] if d >= 0 else None
                     for d in decisions[self.main])

    def step(self, scenario: Scenario, fr) -> FrameResult:
        """Run the named stages on one frame: rows, weeds, fuzzy, evidence, fusion, spray."""
        cfg = scenario.config
        clock = [time.perf_counter()]
        timings: dict[str, float] = {}

        def lap(name: str) -> None:
            clock.append(time.perf_counter())
            timings[name] = 1e3 * (clock[-1] - clock[-2])

        rows = self.rows_stage(fr)  # the robot's stages see images and poses only
        lap("rows")
        dets = [self.detect_weeds(v, rows.offset_m, cfg.zone, cfg.sections) for v in fr.views]
        lap("weeds")
        dets = self._confidences(dets)
        lap("fuzzy")
        n_sec = len(cfg.sections)
        evidence, probs, confs = self.evidence_stage(dets, n_sec)
        fused, decisions, timed_all = self.fusion_stage(evidence, probs, confs, n_sec)
        spray = self.spray_stage(decisions)
        lap("evidence+fusion")
        rows, truth = reference_truth(scenario, fr, rows)
        return FrameResult(
            fr.index, rows, tuple(tuple(c) for c in dets), tuple(evidence),
            tuple(tuple(c) for c in timed_all),
            {k: tuple(v) for k, v in fused.items()}, {k: tuple(v) for k, v in decisions.items()},
            spray, truth, timings,
        )

    def _dempster_window(self, c: int, s: int, m: MassFunction) -> MassFunction:
        """Dempster's rule over camera ``c``'s last ``ts`` frames in section ``s``."""
        win = self._dempster[c][s]
        win.append(m)
        return fuse(list(win), "dempster")

    def run(self, scenario: Scenario, progress=None) -> PipelineRun:
        """Run the whole scenario; ``progress(i, n)`` is called after each frame."""
        if len(scenario) == 0:
            raise ValueError("the scenario has no frames")
        self._setup(scenario)
        out = []
        for i, fr in enumerate(scenario.frames):
            out.append(self.step(scenario, fr))
            if progress is not None:
                progress(i + 1, len(scenario))
        return PipelineRun(scenario, tuple(out), self.ts, self.classifier.name, self.main,
                           dict(ts=self.ts, crop_band=self.crop_band, y_ref=self.y_ref,
                                classifier=self.classifier.name))


def reference_truth(scenario: Scenario, fr, rows: RowEstimate
                    ) -> tuple[RowEstimate, tuple[int, ...]]:
    """The simulator's truth recorded next to a frame's results, for scoring only.

    No stage reads it (they see images and calibrated poses); :mod:`agbot_lite.ablation`
    and the figures compare against it.  The row truth is where the row would be without
    the shake: the camera at its calibrated pose moved by the vehicle's true offset
    (:attr:`ScenarioFrame.steer_truth`; a tracker should smooth the jitter away, not follow
    it); the species truth is the weed species in each section's zone (-1 none).

    Parameters
    ----------
    scenario : Scenario
        The simulated pass.
    fr : ScenarioFrame
        The frame.
    rows : RowEstimate
        The row stage's estimate of that frame.

    Returns
    -------
    rows : RowEstimate
        ``rows`` with ``truth_px`` and ``truth_m`` filled in.
    species : tuple of int
        Species index per section (-1 none).
    """
    steady = fr.row_truth if fr.steer_truth is None else fr.steer_truth
    truth_px = float(steady.offset[rows.y_ref - steady.first_row])
    species = tuple(SPECIES.index(scenario.weeds[w].species) if w >= 0 else -1
                    for w in fr.in_zone)
    return dataclasses.replace(rows, truth_px=truth_px, truth_m=fr.drift), species


__all__ = [
    "CONFIGS",
    "reference_truth",
    "RowStageConfig",
    "boundary_points_from_mounting",
    "default_row_detector",
    "default_row_tracker",
    "HERBICIDES",
    "FrameResult",
    "Pipeline",
    "PipelineRun",
    "RowEstimate",
    "WeedDetection",
    "box_iou",
    "ground_homography",
    "map_box",
]
