"""Kalman tracking of crop-row centres across video frames (thesis §3.6, eq. 3.10-3.21).

Each crop row seen in a frame gives one point, its centre (x, y) in pixels.  Between frames
the points move because the vehicle moves and the camera shakes; some frames lose a row
(shadow, occlusion, a detector miss).  A constant-velocity Kalman filter per row smooths the
jitter and bridges the gaps; the Hungarian algorithm decides which new point belongs to
which track; tracks are born from unmatched points and die after too many misses.

The model, with the state ``s = (x, y, v_x, v_y)`` and one frame as the time step
(``dt = 1``, eq. 3.12-3.16)::

    s_t = A s_{t-1} + w,   A = [[1,0,1,0],[0,1,0,1],[0,0,1,0],[0,0,0,1]],  w ~ N(0, Q)
    z_t = H s_t + v,       H = [[1,0,0,0],[0,1,0,0]],                      v ~ N(0, R)

Predict (eq. 3.17-3.18) and correct (eq. 3.19-3.21)::

    s^- = A s                      P^- = A P A^T + Q
    K = P^- H^T (H P^- H^T + R)^-1
    s = s^- + K (z - H s^-)         P = (I - K H) P^-

(Eq. 3.17 as printed adds the noise ``w_t`` to the prediction; the noise has zero mean, so
the predicted estimate is just ``A s``; its effect is the ``+ Q`` of eq. 3.18.)

``Q`` comes from a white-noise acceleration of standard deviation ``q`` pixels/frame^2
(per axis ``q^2 [[1/4, 1/2], [1/2, 1]]``, the discrete model of Bar-Shalom), ``R`` from a
measurement noise of ``r`` pixels.  Large ``q`` trusts the measurements (follows every
jitter); large ``r`` trusts the model (smooth, but lags a real turn).

:func:`cv_axis_step` writes the same two steps out by hand for one axis, scalar by scalar,
as a teaching re-derivation; a test checks it against :class:`KalmanCV`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agbot_lite.vision.checks import Interval, validate_params

#: State transition of the constant-velocity model, dt = 1 frame (eq. 3.14).
A = np.array([[1.0, 0, 1, 0], [0, 1, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]])
#: Measurement matrix: only the position is measured (eq. 3.16).
H = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0]])


def process_noise(q: float) -> np.ndarray:
    """Q (4x4) for a white-noise acceleration of std ``q`` px/frame^2 on each axis.

    Parameters
    ----------
    q : float
        Acceleration standard deviation, px/frame^2 (0 = a perfectly constant velocity).

    Returns
    -------
    numpy.ndarray
        (4, 4) covariance in the state order (x, y, v_x, v_y).

    Raises
    ------
    ValueError
        ``q`` not a finite number >= 0 (NaN or inf made every later estimate NaN).
    """
    if not Interval(float, 0)(q):
        raise ValueError(f"process noise q must be a finite number >= 0 px/frame^2, got {q!r}")
    block = q**2 * np.array([[0.25, 0.5], [0.5, 1.0]])
    Q = np.zeros((4, 4))
    Q[np.ix_([0, 2], [0, 2])] = block
    Q[np.ix_([1, 3], [1, 3])] = block
    return Q


def measurement_noise(r: float) -> np.ndarray:
    """R (2x2) for a measurement noise of std ``r`` px on each axis.

    Parameters
    ----------
    r : float
        Measurement standard deviation, pixels.

    Returns
    -------
    numpy.ndarray
        (2, 2) covariance ``r^2 I``.

    Raises
    ------
    ValueError
        ``r`` not a finite number > 0 (NaN or inf made every later estimate NaN).
    """
    if not Interval(float, 0, closed="neither")(r):
        raise ValueError(f"measurement noise r must be a finite number > 0 px, got {r!r}")
    return r**2 * np.eye(2)


class KalmanCV:
    """Constant-velocity Kalman filter on one row centre, in matrix form (eq. 3.13-3.21).

    Parameters
    ----------
    z0 : array_like of float
        First measured centre (x, y), pixels, shape (2,); the velocity starts at 0 and the
        position's standard deviation at ``r``.
    q : float, default=1.0
        Process noise: acceleration standard deviation, px/frame^2 (:func:`process_noise`).
    r : float, default=3.0
        Measurement noise standard deviation, pixels (:func:`measurement_noise`).
    p0_velocity : float, default=10.0
        Initial velocity standard deviation, px/frame (how unsure the first frame is),
        finite and > 0.

    Raises
    ------
    ValueError
        ``z0`` not of shape (2,) or not finite, ``q`` not a finite number >= 0, ``r`` not
        a finite number > 0 or ``p0_velocity`` not a finite number > 0.
    """

    def __init__(self, z0, q: float = 1.0, r: float = 3.0, p0_velocity: float = 10.0):
        z0 = np.asarray(z0, dtype=float)
        if z0.shape != (2,) or not np.isfinite(z0).all():
            raise ValueError(f"z0: a row centre is a finite (x, y) of shape (2,), got {z0!r}")
        if not Interval(float, 0, closed="neither")(p0_velocity):
            raise ValueError(f"p0_velocity must be a finite number > 0 px/frame, got "
                             f"{p0_velocity!r}")
        self.Q = process_noise(q)  # checks q and r before they reach P
        self.R = measurement_noise(r)
        self.x = np.array([z0[0], z0[1], 0.0, 0.0])
        self.P = np.diag([r**2, r**2, p0_velocity**2, p0_velocity**2])

    def predict(self) -> np.ndarray:
        """Eq. 3.17-3.18: a-priori state and covariance; returns the predicted (x, y)."""
        self.x = A @ self.x
        self.P = A @ self.P @ A.T + self.Q
        return self.x[:2].copy()

    def update(self, z) -> np.ndarray:
        """Eq. 3.19-3.21 with measurement ``z`` = (x, y); returns the corrected (x, y).

        A frame without a detection has no update: call :meth:`predict` only (as
        :class:`RowCenterTracker` does for a missed row).

        Parameters
        ----------
        z : array_like of float
            Measured centre (x, y), pixels, shape (2,), finite.

        Returns
        -------
        numpy.ndarray
            Corrected position (x, y), pixels, shape (2,).

        Raises
        ------
        ValueError
            ``z`` not of shape (2,) or holding NaN or inf (a NaN made every later estimate
            NaN; a scalar was spread to both x and y).  The filter is left unchanged.
        """
        z = np.asarray(z, dtype=float)
        if z.shape != (2,) or not np.isfinite(z).all():
            raise ValueError(f"z must be a finite measured centre (x, y) of shape (2,), got "
                             f"{z!r}; for a missed detection call predict() only and skip "
                             "update()")
        S = H @ self.P @ H.T + self.R
        K = self.P @ H.T @ np.linalg.inv(S)  # eq. 3.19
        self.x = self.x + K @ (z - H @ self.x)  # eq. 3.20
        self.P = (np.eye(4) - K @ H) @ self.P  # eq. 3.21
        return self.x[:2].copy()

    @property
    def position(self) -> np.ndarray:
        return self.x[:2].copy()


def cv_axis_step(pos, vel, p11, p12, p22, z, q, r):
    """One predict + correct of the constant-velocity filter on one axis, written out.

    Teaching re-derivation of eq. 3.17-3.21 for the 2-state block (position, velocity) of
    one axis (x and y do not mix: A, H, Q and R are block diagonal).  The covariance is
    ``[[p11, p12], [p12, p22]]``.  ``z=None`` skips the correction (a missed detection).
    Returns the new ``(pos, vel, p11, p12, p22)``.

    Parameters
    ----------
    pos : float
        Position estimate, pixels.
    vel : float
        Velocity estimate, px/frame.
    p11, p12, p22 : float
        Covariance entries: position variance (px^2), position-velocity covariance
        (px^2/frame), velocity variance (px^2/frame^2).
    z : float or None
        Measured position, pixels; None = no measurement this frame.
    q : float
        Acceleration standard deviation, px/frame^2.
    r : float
        Measurement standard deviation, pixels.

    Returns
    -------
    tuple of float
        ``(pos, vel, p11, p12, p22)`` after the step.
    """
    # predict: pos += vel; P = A P A^T + Q with A = [[1, 1], [0, 1]]
    pos, vel = pos + vel, vel
    p11, p12, p22 = (
        p11 + 2 * p12 + p22 + 0.25 * q**2,
        p12 + p22 + 0.5 * q**2,
        p22 + q**2,
    )
    if z is None:
        return pos, vel, p11, p12, p22
    # gain: K = P H^T / (H P H^T + r^2) with H = [1, 0]
    s = p11 + r**2
    k1, k2 = p11 / s, p12 / s
    innovation = z - pos
    pos, vel = pos + k1 * innovation, vel + k2 * innovation
    # P = (I - K H) P
    p11, p12, p22 = (1 - k1) * p11, (1 - k1) * p12, p22 - k2 * p12
    return pos, vel, p11, p12, p22


@dataclass
class Track:
    """One tracked row centre (the bookkeeping of :class:`RowCenterTracker`).

    Parameters
    ----------
    id : int
        Track number, unique within its tracker.
    kf : KalmanCV
        The track's filter.
    hits : int, default=1
        Detections assigned so far, the one that started the track included.
    misses : int, default=0
        Consecutive frames without a detection.
    history : list, default=[]
        Free for a caller's use; the tracker does not fill it.
    """

    id: int
    kf: KalmanCV
    hits: int = 1
    misses: int = 0
    history: list = field(default_factory=list)

    @property
    def position(self) -> np.ndarray:
        return self.kf.position


@dataclass(frozen=True)
class TrackEstimate:
    """A track's state after one frame: id, (x, y) px, (vx, vy) px/frame, flags.

    Parameters
    ----------
    id : int
        Track number.
    position : numpy.ndarray
        Filtered centre (x, y), pixels, shape (2,).
    velocity : numpy.ndarray
        Filtered velocity (v_x, v_y), px/frame, shape (2,).
    confirmed : bool
        The track has at least ``min_hits`` detections (reported as a row).
    measured : bool
        A detection was assigned to it this frame (else ``position`` is the prediction).
    """

    id: int
    position: np.ndarray
    velocity: np.ndarray
    confirmed: bool
    measured: bool


class RowCenterTracker:
    """Multi-row tracker: one :class:`KalmanCV` per row, Hungarian data association.

    Parameters
    ----------
    q : float, default=1.0
        Process noise of every track's filter, px/frame^2 (see :class:`KalmanCV`), >= 0.
    r : float, default=3.0
        Measurement noise of every track's filter, pixels, > 0.
    gate : float, default=20.0
        Largest distance (px) between a predicted track and a detection that may be paired.
    max_misses : int, default=5
        A track survives this many consecutive frames without a detection and dies at the
        next miss (0: it dies at its first miss).
    min_hits : int, default=2
        A track is *confirmed* (reported as a row) once it has this many detections, the
        one that started it included (1: confirmed at birth).

    Raises
    ------
    ValueError
        ``q`` or ``r`` out of range (as :class:`KalmanCV`), ``gate`` not a finite number
        > 0, ``max_misses`` not an integer >= 0 or ``min_hits`` not an integer >= 1.
    """

    def __init__(self, q: float = 1.0, r: float = 3.0, gate: float = 20.0,
                 max_misses: int = 5, min_hits: int = 2):
        process_noise(q), measurement_noise(r)  # their checks, before any track is born
        if not Interval(float, 0, closed="neither")(gate):  # (None or "20" too, not a TypeError)
            raise ValueError(f"gate must be a finite positive distance in pixels, got {gate!r}")
        for name, value, low in (("max_misses", max_misses, 0), ("min_hits", min_hits, 1)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ValueError(f"{name} must be an integer >= {low} (frames), got {value!r}")
        self.q, self.r, self.gate = q, r, gate
        self.max_misses, self.min_hits = max_misses, min_hits
        self.tracks: list[Track] = []
        self._next_id = 0

    def step(self, detections) -> list[TrackEstimate]:
        """Advance one frame with detected centres (n, 2) px (n may be 0); return estimates.

        Every track predicts; the Hungarian algorithm pairs predictions and detections
        within ``gate`` of each other, as many pairs as possible and, among those, of the
        least total distance; each pair updates its track; unpaired tracks count a miss;
        every unpaired detection starts a new track.

        Parameters
        ----------
        detections : array_like of float
            Centres (x, y) in pixels, shape (n, 2) (a single (2,) centre is one point); an
            empty list for none.

        Returns
        -------
        list of TrackEstimate
            One per live track, confirmed or not, in birth order.

        Raises
        ------
        ValueError
            ``detections`` not of shape (n, 2), or holding NaN or inf.
        """
        from scipy.optimize import linear_sum_assignment

        z = np.asarray(detections, dtype=float)
        if z.size == 0:
            z = z.reshape(0, 2)
        elif z.shape == (2,):
            z = z[None, :]
        if z.ndim != 2 or z.shape[1] != 2:
            raise ValueError(f"detections must be (x, y) centres of shape (n, 2), got shape "
                             f"{z.shape}")
        if not np.isfinite(z).all():
            bad = int((~np.isfinite(z)).any(axis=1).sum())
            raise ValueError(f"detections must be finite: {bad} of the {len(z)} centres hold "
                             "NaN or inf")
        predicted = np.array([t.kf.predict() for t in self.tracks]).reshape(-1, 2)
        matched_tracks, matched_dets = set(), set()
        if len(self.tracks) and len(z):
            cost = np.linalg.norm(predicted[:, None, :] - z[None, :, :], axis=2)
            # gated before the assignment: on the raw distances the cheapest full pairing
            # can put every pair beyond the gate while a pair within it existed
            beyond = cost.max() * cost.size + 1.0  # dearer than any set of pairs within
            rows, cols = linear_sum_assignment(np.where(cost <= self.gate, cost, beyond))
            for i, j in zip(rows, cols, strict=True):
                if cost[i, j] <= self.gate:
                    self.tracks[i].kf.update(z[j])
                    self.tracks[i].hits += 1
                    self.tracks[i].misses = 0
                    matched_tracks.add(i)
                    matched_dets.add(j)
        for i, track in enumerate(self.tracks):
            if i not in matched_tracks:
                track.misses += 1
        self.tracks = [t for t in self.tracks if t.misses <= self.max_misses]
        for j in range(len(z)):
            if j not in matched_dets:  # birth
                self.tracks.append(Track(self._next_id, KalmanCV(z[j], self.q, self.r)))
                self._next_id += 1
        return [
            TrackEstimate(t.id, t.kf.position, t.kf.x[2:].copy(), t.hits >= self.min_hits,
                          t.misses == 0)
            for t in self.tracks
        ]


# --------------------------------------------------------------------------- synthetic
@dataclass(frozen=True)
class CentreSequence:
    """A synthetic video of row centres with exact truth.

    Parameters
    ----------
    truth : numpy.ndarray
        (n_frames, n_rows, 2) true centres (x, y), pixels.
    detections : list of numpy.ndarray
        One (n_t, 2) array of measured centres (x, y), pixels, per frame (jittered, some
        rows dropped, occasional false detections).
    """

    truth: np.ndarray
    detections: list


def synthetic_centres(
    n_frames: int = 120,
    n_rows: int = 3,
    spacing: float = 60.0,
    *,
    vibration: float = 4.0,
    dropout: float = 0.2,
    false_rate: float = 0.05,
    turn: float = 40.0,
    width: int = 320,
    y: float = 160.0,
    seed: int = 0,
) -> CentreSequence:
    """Row centres drifting smoothly sideways (a gentle turn of ``turn`` px over the drive),
    measured with camera vibration of std ``vibration`` px (shared by all rows of a frame,
    plus a third of it per row), each row missed with probability ``dropout`` and a false
    detection with probability ``false_rate`` per frame.

    Parameters
    ----------
    n_frames : int, default=120
        Frames (at least 2).
    n_rows : int, default=3
        Rows (at least 1), centred on ``width / 2``.
    spacing : float, default=60.0
        Distance between adjacent rows, pixels.
    vibration : float, default=4.0
        Standard deviation of the frame's common shake, pixels (each row adds a third of it
        of its own), on x and y.
    dropout : float, default=0.2
        Probability that a row is missed in a frame.
    false_rate : float, default=0.05
        Probability of one false detection in a frame (uniform column, ``y`` jittered by
        20 px).
    turn : float, default=40.0
        Total sideways drift of every row over the drive, pixels (a half cosine: slow at
        the start and end).
    width : int, default=320
        Image width, pixels.
    y : float, default=160.0
        Image row of the centres, pixels.
    seed : int, default=0
        Seed of the noise, dropouts and false detections.

    Returns
    -------
    CentreSequence
        Truth and detections.

    Raises
    ------
    ValueError
        ``n_frames`` not an integer >= 2, ``n_rows`` not an integer >= 1, ``spacing`` or
        ``vibration`` not a finite number >= 0, ``dropout`` / ``false_rate`` outside
        [0, 1], ``turn`` or ``y`` not finite, ``width`` not an integer >= 1 or ``seed`` not
        an integer >= 0 (NaN gave NaN truth or detections silently, the rest raw numpy
        errors).
    """
    validate_params("synthetic_centres", locals(), {
        "n_frames": Interval(int, 2), "n_rows": Interval(int, 1),
        "spacing": Interval(float, 0), "vibration": Interval(float, 0),
        "dropout": Interval(float, 0, 1), "false_rate": Interval(float, 0, 1),
        "turn": Interval(float), "width": Interval(int, 1), "y": Interval(float),
        "seed": Interval(int, 0)})
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)
    drift = turn * 0.5 * (1 - np.cos(np.pi * t / (n_frames - 1)))
    base = width / 2 + (np.arange(n_rows) - (n_rows - 1) / 2) * spacing
    truth = np.zeros((n_frames, n_rows, 2))
    truth[..., 0] = base[None, :] + drift[:, None]
    truth[..., 1] = y
    detections = []
    for k in range(n_frames):
        shake = rng.normal(0, vibration, 2)
        pts = truth[k] + shake + rng.normal(0, vibration / 3, (n_rows, 2))
        keep = rng.random(n_rows) >= dropout
        pts = pts[keep]
        if rng.random() < false_rate:
            pts = np.vstack([pts, [rng.uniform(0, width), y + rng.normal(0, 20)]])
        detections.append(pts)
    return CentreSequence(truth, detections)


@dataclass(frozen=True)
class TrackingErrors:
    """Per-frame error (px) of raw detections and of tracked centres against the truth.

    ``raw`` holds the last detection of a row when the current frame misses it (what a
    controller without a tracker would have to use); NaN before the first detection.

    Parameters
    ----------
    raw : numpy.ndarray
        (n_frames, n_rows) distance of the latest detection to the true centre, pixels.
    tracked : numpy.ndarray
        (n_frames, n_rows) distance of the nearest confirmed track, pixels; NaN when none
        is within the match radius.
    """

    raw: np.ndarray
    tracked: np.ndarray

    @property
    def raw_rmse(self) -> float:
        return float(np.sqrt(np.nanmean(self.raw**2)))

    @property
    def tracked_rmse(self) -> float:
        return float(np.sqrt(np.nanmean(self.tracked**2)))

    @property
    def coverage(self) -> tuple[float, float]:
        """Fraction of (frame, row) pairs with a raw / a tracked value."""
        return float(np.isfinite(self.raw).mean()), float(np.isfinite(self.tracked).mean())


def tracking_errors(seq: CentreSequence, tracker: RowCenterTracker,
                    match_radius: float | None = None) -> TrackingErrors:
    """Run ``tracker`` over ``seq``; per frame and row, error of raw and tracked centres.

    A true row takes the nearest detection (raw) or confirmed track (tracked) within
    ``match_radius`` (default half the smallest distance between true rows); a row with
    nothing within the radius is NaN that frame (see :attr:`TrackingErrors.coverage`).

    Parameters
    ----------
    seq : CentreSequence
        Truth and detections.
    tracker : RowCenterTracker
        Stepped once per frame, so it keeps its state: pass a fresh one.
    match_radius : float or None, default=None
        Pixels, finite and > 0; None = half the smallest distance between the true rows of
        the first frame (50 px with a single row).

    Returns
    -------
    TrackingErrors
        Raw and tracked errors, (n_frames, n_rows) each.

    Raises
    ------
    ValueError
        ``match_radius`` not a finite number > 0, or None while two true rows of the
        first frame are at the same place (the default radius would be 0).  Either matched
        nothing, and the RMSEs came out NaN with only a "Mean of empty slice" warning.
    """
    n_frames, n_rows, _ = seq.truth.shape
    if match_radius is None:
        gaps = np.diff(np.sort(seq.truth[0, :, 0]))
        match_radius = 0.5 * float(gaps.min()) if gaps.size else 50.0
        if match_radius == 0:
            raise ValueError("tracking_errors: two true rows of the first frame are at the "
                             "same place, so the default match_radius (half the smallest "
                             "gap between rows) is 0; separate the rows or pass "
                             "match_radius > 0")
    else:
        validate_params("tracking_errors", locals(),
                        {"match_radius": Interval(float, 0, closed="neither")})
    raw = np.full((n_frames, n_rows), np.nan)
    tracked = np.full((n_frames, n_rows), np.nan)
    last = np.full((n_rows, 2), np.nan)
    for k in range(n_frames):
        truth = seq.truth[k]
        det = seq.detections[k]
        if len(det):
            d = np.linalg.norm(truth[:, None, :] - det[None, :, :], axis=2)
            for i in range(n_rows):
                j = int(np.argmin(d[i]))
                if d[i, j] <= match_radius:
                    last[i] = det[j]
        raw[k] = np.linalg.norm(last - truth, axis=1)
        estimates = [e for e in tracker.step(det) if e.confirmed]
        if estimates:
            pos = np.array([e.position for e in estimates])
            d = np.linalg.norm(truth[:, None, :] - pos[None, :, :], axis=2)
            best = d.min(axis=1)
            tracked[k] = np.where(best <= match_radius, best, np.nan)
    return TrackingErrors(raw, tracked)
