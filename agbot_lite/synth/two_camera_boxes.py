"""Synthetic two-camera weed boxes with a known rig homography (ch. 7 without the rig data).

The rig is reduced to what the fuzzy system sees.  The homography maps the left image
onto the right one as a plain shift (the ground plane seen by two side-by-side cameras);
a weed sticks out of that plane, so after mapping its left box lands beside its right box
by a parallax that grows as the weed comes closer (§7.3.1: a 2-D homography cannot align
a 3-D object).  Equal w x h boxes offset by (p, v) overlap in I = (w - p)(h - v) and have
IoU = I / (2wh - I), so the parallax p is solved for a target IoU at each distance.

Default targets are the centres of the thesis's IoU membership functions (fig. 7.10:
2, 15, 25 and 40 %) and box heights at the peaks of figs. 7.8-7.9, so this fallback is
laid out to agree with the thesis's design by construction; it demonstrates the pipeline,
it does not measure anything.  The rig's real images measure it (notebook 07b).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Distance name -> (target IoU %, right-camera box y centre, left-camera box y centre).
THESIS_DESIGN = {
    "tooclose": (2.0, 545.0, 545.0),
    "close": (15.0, 400.0, 450.0),
    "med": (25.0, 250.0, 350.0),
    "far": (40.0, 175.0, 250.0),
}


@dataclass(frozen=True)
class SyntheticRig:
    """``H`` (3x3, left -> right), ``boxes[distance] = (left_box, right_box)``, image size.

    Parameters
    ----------
    H : numpy.ndarray
        ``(3, 3)`` left -> right homography (a pure x shift).
    boxes : dict of str to tuple of numpy.ndarray
        ``{distance: (left_box, right_box)}``, boxes ``(x0, y0, x1, y1)`` px.
    image_size : tuple of int
        ``(width, height)`` px of both images.
    targets : dict of str to float
        Target IoU % per distance.
    """

    H: np.ndarray
    boxes: dict[str, tuple[np.ndarray, np.ndarray]]
    image_size: tuple[int, int]
    targets: dict[str, float]


def synthetic_rig(
    box_size: tuple[float, float] = (500.0, 350.0),
    shift: float = 300.0,
    design: dict[str, tuple[float, float, float]] | None = None,
) -> SyntheticRig:
    """Boxes for a weed at each distance of ``design`` (default :data:`THESIS_DESIGN`).

    ``box_size`` is (width, height) px, ``shift`` the homography's left-to-right shift, px.

    Parameters
    ----------
    box_size : tuple of float, default=(500.0, 350.0)
        ``(width, height)`` of every box, px (positive).
    shift : float, default=300.0
        The homography's left-to-right x shift, px.
    design : dict of str to tuple of float or None, default=None
        ``{distance: (target IoU %, right box y centre px, left box y centre px)}``; None
        is :data:`THESIS_DESIGN`.

    Returns
    -------
    SyntheticRig
        Homography and boxes.

    Raises
    ------
    ValueError
        A box size not finite and positive, a shift or box centre not finite, a target IoU
        outside (0, 100) % or one the vertical offset makes unreachable.
    """
    design = THESIS_DESIGN if design is None else design
    w, h = (float(v) for v in box_size)
    # NaN passed "<= 0" and every box came out NaN; a NaN shift made H NaN
    if not (np.isfinite(w) and np.isfinite(h)) or w <= 0 or h <= 0:
        raise ValueError(f"box_size must be two finite numbers > 0 px, got {box_size}")
    if not np.isfinite(shift):
        raise ValueError(f"shift must be a finite number of px, got {shift}")
    H = np.array([[1.0, 0.0, -shift], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    boxes = {}
    for name, (target, y_right, y_left) in design.items():
        if not np.all(np.isfinite([y_right, y_left])):
            raise ValueError(f"{name}: the box y centres must be finite, got {y_right}, {y_left}")
        if not 0 < target < 100:
            raise ValueError(f"{name}: target IoU must be in (0, 100) %, got {target}")
        q = target / 100.0
        v = abs(y_left - y_right)  # the pure x-shift keeps this vertical offset
        if v >= h:
            raise ValueError(f"{name}: the boxes' y centres differ by more than a box height")
        # equal boxes offset by (p, v) overlap in I = (w - p)(h - v); IoU = I / (2wh - I)
        inter = 2 * w * h * q / (1 + q)
        parallax = w - inter / (h - v)
        if parallax < 0:
            raise ValueError(f"{name}: target IoU {target}% is unreachable with that offset")
        x_right = 380.0
        right = np.array([x_right - w / 2, y_right - h / 2, x_right + w / 2, y_right + h / 2])
        # the left box, mapped by H (x - shift), lands `parallax` px right of the right box
        x_left = x_right + parallax + shift
        left = np.array([x_left - w / 2, y_left - h / 2, x_left + w / 2, y_left + h / 2])
        boxes[name] = (left, right)
    return SyntheticRig(H, boxes, (1280, 720), {k: v[0] for k, v in design.items()})
