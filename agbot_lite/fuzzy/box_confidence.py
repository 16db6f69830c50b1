"""A fuzzy confidence for weed boxes seen by several cameras of one boom (§7.4, adapted).

The thesis's system (``fuzzy_bb_fusion.fis``) is tuned to its two-webcam rig (720-pixel
images, IoU values per weed distance before reprojection).  On the simulated boom every
camera's box is mapped into the centre camera through the ground-plane homography of the
calibrated poses, where a correct box overlaps the other cameras' boxes well at any
distance; :func:`box_confidence_system` is a small Mamdani system on that: two inputs
(IoU with the other cameras' mapped boxes and the relative box size, %) and the thesis's
Low/OK/High output terms.
"""

from __future__ import annotations

from agbot_lite.fuzzy.bb_fusion import bb_fusion_system
from agbot_lite.fuzzy.membership import MembershipFunction as MF
from agbot_lite.fuzzy.system import FuzzySystem, Rule, Variable


def box_confidence_system() -> FuzzySystem:
    """Mamdani system: (IoU with other cameras' mapped boxes %, relative size %) -> 0-100.

    Built with :mod:`agbot_lite.fuzzy` (Variable, Rule, FuzzySystem; min/max, centroid);
    the output variable is the thesis's ``Confidence`` (Low trapezoid, OK pi, High
    trapezoid, fig. 7.11) taken from :func:`agbot_lite.fuzzy.bb_fusion_system`.
    """
    iou = Variable("IoU_overlap", (0, 100), (
        MF("low", "trapmf", (-1, 0, 15, 35)),
        MF("medium", "trimf", (20, 42, 65)),
        MF("high", "trapmf", (50, 70, 100, 101)),
    ))
    size = Variable("Size_ratio", (0, 200), (
        MF("small", "trapmf", (-1, 0, 40, 70)),
        MF("normal", "trapmf", (50, 80, 125, 150)),
        MF("large", "trapmf", (130, 160, 200, 201)),
    ))
    confidence = bb_fusion_system().outputs[0]
    low, ok, high = 1, 2, 3
    rules = [
        Rule((3, 2), (high,)), Rule((2, 2), (ok,)), Rule((1, 0), (low,)),
        Rule((3, 1), (ok,)), Rule((3, 3), (ok,)), Rule((2, 1), (low,)), Rule((2, 3), (low,)),
    ]
    return FuzzySystem("box_confidence", [iou, size], [confidence], rules,
                       out_of_range="clip")
