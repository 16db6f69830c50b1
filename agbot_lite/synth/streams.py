"""Synthetic three-camera classifier-output streams with exact ground truth (thesis §6.7).

The thesis feeds real CNN outputs from three cameras (left, centre, right) looking at a
ragweed and then a pigweed; we cannot ship those videos, so this module generates
streams with the same structure and *known* truth, one *stream case* per figure (a case
says what disturbs the cameras; not a :mod:`~agbot_lite.synth.scenario`, the simulated pass):

``"clean"``      every camera sees the weed well; only frame-to-frame noise;
``"faulty"``     the right camera is faulty and reports the *other* weed for most of the
                 stream (fig. 6.10), while the other two flicker now and then;
``"occlusion"``  the weed is partly hidden from the left camera for a stretch and from the
                 centre and right cameras for another stretch (fig. 6.12): a hidden
                 camera's output is weak, with the look-alike weed slightly ahead;
``"noise"``      short bursts in which random cameras output a random class.

In every case the weed changes from ragweed to pigweed part-way through
(``change_at``), so a fusion method must be both steady and responsive.

Each camera's output is a softmax over the classes: a logit ``confidence`` for the class
the camera believes it sees, Gaussian logit noise ``noise``, and a *confusion* (a wrong
class winning) during the case's disturbed frames.  The generator knows nothing about
evidence: :func:`agbot_lite.ablation.stream_masses` turns the probabilities into mass
functions with eq. 6.29-6.30 and :func:`agbot_lite.ablation.evaluate_streams` measures how
often each fusion method's decision is correct.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import softmax

from agbot_lite.synth.confusion import LOOK_ALIKE, ConfusionModel
from agbot_lite.thesis import CAMERAS
from agbot_lite.thesis import SPECIES as CLASSES  # the classifier's classes (Θ of eq. 6.30)
from agbot_lite.vision.checks import Interval, validate_params

#: The stream cases, in figure order.
STREAM_CASES = ("clean", "faulty", "occlusion", "noise")


@dataclass(frozen=True)
class ClassifierStreams:
    """Per-camera class probabilities and the truth.

    Parameters
    ----------
    case : str
        The stream case (one of :data:`STREAM_CASES`).
    classes : tuple of str
        The classifier's classes.
    cameras : tuple of str
        The camera names.
    probabilities : numpy.ndarray
        ``(cameras, frames, classes)`` softmax outputs, rows sum to 1.
    truth : numpy.ndarray
        ``(frames,)`` index of the true class in ``classes``.
    disturbed : numpy.ndarray
        ``(cameras, frames)`` bool, True where the case corrupted that camera.
    change_frame : int
        First frame of the second weed.
    """

    case: str
    classes: tuple[str, ...]
    cameras: tuple[str, ...]
    probabilities: np.ndarray
    truth: np.ndarray
    disturbed: np.ndarray
    change_frame: int

    @property
    def n_frames(self) -> int:
        return int(self.truth.shape[0])


def _span(n: int, a: float, b: float) -> slice:
    return slice(int(round(a * n)), int(round(b * n)))


def three_camera_stream(
    case: str = "faulty",
    n_frames: int = 150,
    *,
    seed: int = 0,
    change_at: float = 0.6,
    confidence: float = 3.0,
    noise: float = 0.7,
    flicker: float = 0.04,
) -> ClassifierStreams:
    """Generate one stream case's three-camera stream (see the module docstring).

    Parameters
    ----------
    case : str, default="faulty"
        One of :data:`STREAM_CASES`: ``"clean"``, ``"faulty"``, ``"occlusion"`` or
        ``"noise"``.
    n_frames : int, default=150
        Number of video frames (>= 10).
    seed : int, default=0
        The random seed (same seed, same stream).
    change_at : float, default=0.6
        Fraction of the stream, in (0, 1), after which the weed is a pigweed, not a ragweed;
        ``change_at * n_frames`` must round to a frame from 1 to ``n_frames - 1``.
    confidence : float, default=3.0
        Logit margin of the class a camera believes in (>= 0).
    noise : float, default=0.7
        Standard deviation of the per-frame logit noise (>= 0).
    flicker : float, default=0.04
        Per-frame probability that a camera briefly outputs a random wrong class.

    Returns
    -------
    ClassifierStreams
        Probabilities and truth.

    Raises
    ------
    ValueError
        Unknown ``case``, too few frames, ``change_at`` outside (0, 1) or leaving no frame
        of one of the weeds, a negative ``confidence`` or ``noise``, ``flicker`` outside
        [0, 1], or ``seed`` not an integer >= 0.
    """
    if case not in STREAM_CASES:
        raise ValueError(f"unknown stream case {case!r}; choose one of {list(STREAM_CASES)}")
    if isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer)) or n_frames < 10:
        raise ValueError(f"n_frames must be an integer >= 10, got {n_frames!r}")
    # NaN flickered never, silently, True always; "0.1" was numpy's isfinite TypeError
    if not Interval(float, 0, 1)(flicker):
        raise ValueError(f"flicker must be a probability in [0, 1], got {flicker!r}")
    if not Interval(float, 0, 1, closed="neither")(change_at):
        raise ValueError(f"change_at must lie in (0, 1), got {change_at!r}")
    if not 1 <= round(change_at * n_frames) <= n_frames - 1:  # one weed only, no change
        raise ValueError(f"change_at must leave both weeds a frame: {change_at:g} * {n_frames} "
                         f"frames rounds to frame {round(change_at * n_frames)}, not 1 to "
                         f"{n_frames - 1}")
    # (NaN or 1.5 reached numpy's SeedSequence as a TypeError)
    validate_params("three_camera_stream", locals(), {"seed": Interval(int, 0)})
    rng = np.random.default_rng(seed)
    n_cam, n_cls = len(CAMERAS), len(CLASSES)
    rag, pig = CLASSES.index("ragweed"), CLASSES.index("pigweed")
    change = int(round(change_at * n_frames))
    truth = np.full(n_frames, rag)
    truth[change:] = pig
    seen = np.tile(truth, (n_cam, 1))  # the class each camera believes it sees
    disturbed = np.zeros((n_cam, n_frames), bool)
    model = ConfusionModel(confidence, noise)
    # class -> the weed it is mistaken for (only ragweed and pigweed are ever the truth here)
    look_alike = np.array([CLASSES.index(LOOK_ALIKE[c]) for c in CLASSES])

    occluded = np.zeros((n_cam, n_frames), bool)

    def confuse(cam: int, span: slice) -> None:
        seen[cam, span] = look_alike[truth[span]]
        disturbed[cam, span] = True

    def occlude(cam: int, span: slice) -> None:
        occluded[cam, span] = True
        disturbed[cam, span] = True

    if case == "faulty":
        # the right camera swaps the two weeds over most of the stream (fig. 6.10)
        confuse(2, _span(n_frames, 0.13, 0.53))
        confuse(2, _span(n_frames, 0.67, 1.0))
        # the other two flicker more during two noisy stretches
        for cam in (0, 1):
            for a, b in ((0.13, 0.27), (0.4, 0.67)):
                sl = _span(n_frames, a, b)
                hits = np.flatnonzero(rng.random(sl.stop - sl.start) < 0.25) + sl.start
                seen[cam, hits] = look_alike[truth[hits]]
                disturbed[cam, hits] = True
    elif case == "occlusion":
        # pigweed partly hidden from the left camera, later from centre and right (fig. 6.12)
        occlude(0, _span(n_frames, 0.13, 0.2))
        occlude(1, _span(n_frames, 0.47, 0.53))
        occlude(2, _span(n_frames, 0.47, 0.53))
        occlude(0, _span(n_frames, 0.75, 0.8))
    elif case == "noise":
        n_bursts = max(1, n_frames // 25)
        for _ in range(n_bursts):
            start = int(rng.integers(0, n_frames - 4))
            length = int(rng.integers(2, 6))
            cams = rng.choice(n_cam, size=int(rng.integers(1, 3)), replace=False)
            sl = slice(start, min(n_frames, start + length))
            for cam in cams:
                seen[cam, sl] = rng.integers(0, n_cls, size=sl.stop - sl.start)
                disturbed[cam, sl] = seen[cam, sl] != truth[sl]
    # brief random flicker everywhere
    flick = rng.random((n_cam, n_frames)) < flicker
    seen[flick] = (seen[flick] + rng.integers(1, n_cls, size=int(flick.sum()))) % n_cls
    disturbed |= flick
    logits = model.logits(rng.normal(0.0, noise, (n_cam, n_frames, n_cls)), seen, n_cls)
    # a partly hidden weed: weak evidence, the look-alike weed slightly ahead of the truth
    hidden = occluded & ~flick
    true_h = np.broadcast_to(truth, (n_cam, n_frames))[hidden]
    logits[hidden] = model.weak_logits(
        rng.normal(0.0, noise, (int(hidden.sum()), n_cls)), true_h, look_alike[true_h], n_cls
    )
    probs = softmax(logits, axis=-1)
    return ClassifierStreams(
        case=case,
        classes=CLASSES,
        cameras=CAMERAS,
        probabilities=probs,
        truth=truth,
        disturbed=disturbed,
        change_frame=change,
    )
