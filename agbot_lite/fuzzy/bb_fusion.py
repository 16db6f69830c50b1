"""The thesis's bounding-box confidence system (§7.4, figs. 7.8-7.11, table 7.2), built in code.

Three inputs and one output:

* ``RightCam_y`` (0-720 px): vertical centre of the right camera's box, measured from the
  top of the image; four triangles ``too_far`` ... ``too_close`` (fig. 7.8).  A weed far
  from the cameras sits high in the image (small y), a close one low (large y).
* ``IoU_overlap`` (0-50 %): IoU of the right box and the left box mapped into the right
  image by the two-camera homography, in percent; four Gaussians centred on the IoU a
  correct detection gives at each distance (fig. 7.10, from fig. 7.7a).
* ``LeftCam_y`` (0-720 px): the same for the left camera (fig. 7.9).
* ``Confidence`` (0-100): ``Low`` (trapezoid), ``OK`` (pi-shaped), ``High`` (trapezoid)
  (fig. 7.11).

Rules (table 7.2): R1-R4 all three agree on one distance -> High; R5-R16 the two cameras
put the weed at different distances -> Low (IoU not used); R17-R20 both cameras agree but
the IoU does not match that distance -> OK.  Min/max Mamdani, centroid (eq. 7.10).

The numbers are those of the author's MATLAB file ``fuzzy_bb_fusion.fis``; a test checks
that reading that file gives exactly this system.
"""

from __future__ import annotations

from agbot_lite.fuzzy.membership import MembershipFunction as MF
from agbot_lite.fuzzy.system import FuzzySystem, Rule, Variable

#: The distance terms in the order of the .fis file (index 1..4).
DISTANCE_TERMS = ("too_far", "far", "close", "too_close")

#: Table 7.2 in the .fis numeric form: (RightCam_y, IoU_overlap, LeftCam_y) -> Confidence
#: (1 Low, 2 OK, 3 High); 0 = any, negative = NOT.
TABLE_7_2: tuple[tuple[tuple[int, int, int], int], ...] = (
    ((1, 4, 1), 3),
    ((2, 3, 2), 3),
    ((3, 2, 3), 3),
    ((4, 1, 4), 3),
    ((1, 0, 4), 1),
    ((1, 0, 3), 1),
    ((1, 0, 2), 1),
    ((2, 0, 1), 1),
    ((2, 0, 3), 1),
    ((2, 0, 4), 1),
    ((3, 0, 1), 1),
    ((3, 0, 2), 1),
    ((3, 0, 4), 1),
    ((4, 0, 3), 1),
    ((4, 0, 2), 1),
    ((4, 0, 1), 1),
    ((1, -4, 1), 2),
    ((2, -3, 2), 2),
    ((3, -2, 3), 2),
    ((4, -1, 4), 2),
)


def bb_fusion_system(points: int | None = None, out_of_range: str = "error") -> FuzzySystem:
    """The chapter-7 confidence system, identical to the author's ``fuzzy_bb_fusion.fis``.

    Parameters
    ----------
    points : int or None, default=None
        Universe samples (see :class:`~agbot_lite.fuzzy.system.FuzzySystem`).
    out_of_range : {"error", "clip"}, default="error"
        What an input outside its range does.

    Returns
    -------
    FuzzySystem
        Inputs ``RightCam_y``, ``IoU_overlap``, ``LeftCam_y``; output ``Confidence``.
    """
    right = Variable(
        "RightCam_y",
        (0, 720),
        (
            MF("too_far", "trimf", (75, 150, 225)),
            MF("far", "trimf", (150, 250, 350)),
            MF("close", "trimf", (300, 400, 500)),
            MF("too_close", "trimf", (450, 550, 650)),
        ),
    )
    # gaussmf parameters in MATLAB order: [sigma centre]
    iou = Variable(
        "IoU_overlap",
        (0, 50),
        (
            MF("too_close", "gaussmf", (1.5, 2)),
            MF("close", "gaussmf", (3, 15)),
            MF("far", "gaussmf", (3, 25)),
            MF("too_far", "gaussmf", (4, 40)),
        ),
    )
    left = Variable(
        "LeftCam_y",
        (0, 720),
        (
            MF("too_far", "trimf", (150, 250, 350)),
            MF("far", "trimf", (250, 350, 450)),
            MF("close", "trimf", (400, 450, 500)),
            MF("too_close", "trimf", (500, 550, 600)),
        ),
    )
    confidence = Variable(
        "Confidence",
        (0, 100),
        (
            MF("Low", "trapmf", (-10, 0, 10, 34)),
            MF("OK", "pimf", (29.1, 45.8, 52.5369978858351, 68)),
            MF("High", "trapmf", (64.42, 85, 101, 110)),
        ),
    )
    rules = [Rule(ants, (out,), 1.0, "and") for ants, out in TABLE_7_2]
    return FuzzySystem(
        "fuzzy_bb_fusion",
        [right, iou, left],
        [confidence],
        rules,
        points=points,
        out_of_range=out_of_range,
    )


# ---------------------------------------------------------------------------- from boxes
def confidence_inputs(left_box, right_box, H) -> dict[str, float]:
    """The system's three inputs from the two cameras' boxes and the rig homography.

    ``RightCam_y`` / ``LeftCam_y``: vertical centres of the boxes (px from the top);
    ``IoU_overlap``: IoU, in percent, of the right box and the left box mapped into the
    right image through ``H`` (left -> right, see :func:`agbot_lite.vision.boxes.warp_box`).

    Parameters
    ----------
    left_box, right_box : array-like
        ``(x0, y0, x1, y1)`` px in the left and right images.
    H : numpy.ndarray
        ``(3, 3)`` homography, left image pixels -> right image pixels.

    Returns
    -------
    dict of str to float
        ``{"RightCam_y": px, "IoU_overlap": %, "LeftCam_y": px}``.
    """
    from agbot_lite.vision.boxes import box_center, iou, warp_box

    return {
        "RightCam_y": box_center(right_box)[1],
        "IoU_overlap": 100.0 * iou(warp_box(left_box, H), right_box),
        "LeftCam_y": box_center(left_box)[1],
    }


def calibrate_iou_terms(system: FuzzySystem, measured: dict[str, float]) -> FuzzySystem:
    """Move the IoU Gaussians' centres to IoUs measured on a rig (sigmas unchanged).

    This is how the thesis designed fig. 7.10: each term is centred on the IoU that a
    correct detection gives at that distance on *its* rig with *its* detector (fig. 7.7a).
    ``measured`` maps IoU term names (``too_close`` ...) to IoU in percent.

    Parameters
    ----------
    system : FuzzySystem
        A system with an ``IoU_overlap`` input of Gaussian terms (e.g.
        :func:`bb_fusion_system`).
    measured : dict of str to float
        ``{IoU term name: IoU %}``, within the variable's range.

    Returns
    -------
    FuzzySystem
        A copy with the centres moved.

    Raises
    ------
    ValueError
        A term that is not a ``gaussmf`` or a value outside the range.
    KeyError
        An unknown term name.
    """
    var = system.variable("IoU_overlap")
    for term, value in measured.items():
        mf = var.term(term)
        if mf.kind != "gaussmf":
            raise ValueError(f"IoU term {term!r} is a {mf.kind}, not a gaussmf")
        lo, hi = var.range
        if not lo <= value <= hi:
            raise ValueError(f"measured IoU {value} for {term!r} is outside [{lo}, {hi}]")
        system = system.with_term("IoU_overlap", term, mf.params[0], float(value))
    return system
