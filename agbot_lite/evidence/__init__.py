"""Dempster-Shafer evidence: mass functions, combination rules, entropies, fusion (ch. 6).

Evidence code knows nothing about images.  The public API:

* :class:`MassFunction` (one body of evidence), :class:`MassBatch` (a stack), :class:`Frame`;
* :func:`combine` (two sources, rules ``"dempster"``, ``"conjunctive"``, ``"disjunctive"``,
  ``"yager"``, ``"dubois_prade"``) and :func:`fuse` (``n`` sources, methods ``"dempster"``,
  ``"murphy"``, ``"deng"``, ``"proposed"``);
* :func:`jousselme`, :func:`distance_matrix`, :func:`entropy`;
* :func:`space_fusion` (the eight steps of §6.5), :func:`time_fusion` / :class:`TimeFusion`
  (§6.6), :func:`space_time_fusion` / :class:`SpaceTimeFusion` (fig. 6.9);
* :func:`bpa_from_classifier` (eq. 6.29-6.30).
"""

from agbot_lite.evidence._kernels import TotalConflictError
from agbot_lite.evidence.bpa import bpa_from_classifier
from agbot_lite.evidence.discount import discount  # noqa: F401  (Shafer discounting)
from agbot_lite.evidence.frame import EvidenceError, Frame, FrameMismatchError
from agbot_lite.evidence.fusion import (
    SpaceFusionResult,
    SpaceTimeFusion,
    SpaceTimeResult,
    TimeFusion,
    TimeFusionResult,
    space_fusion,
    space_time_fusion,
    time_fusion,
)
from agbot_lite.evidence.mass import MassBatch, MassFunction
from agbot_lite.evidence.measures import distance_matrix, entropy, jaccard_matrix, jousselme
from agbot_lite.evidence.rules import METHODS, RULES, combine, conflict, fuse

__all__ = [
    "METHODS",
    "RULES",
    "EvidenceError",
    "Frame",
    "FrameMismatchError",
    "MassBatch",
    "MassFunction",
    "SpaceFusionResult",
    "SpaceTimeFusion",
    "SpaceTimeResult",
    "TimeFusion",
    "TimeFusionResult",
    "TotalConflictError",
    "bpa_from_classifier",
    "combine",
    "conflict",
    "distance_matrix",
    "entropy",
    "fuse",
    "jaccard_matrix",
    "jousselme",
    "space_fusion",
    "space_time_fusion",
    "time_fusion",
]
