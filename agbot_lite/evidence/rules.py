"""Combination rules for two sources (thesis §6.1.3, §6.3) and Deng's credibility weights.

Two-source rules, :func:`combine` (``m1 ⊕ m2``):

``"dempster"``      eq. 6.5-6.6: conjunctive sum renormalised by ``1 - K``;
                    ``K = 1`` raises :class:`TotalConflictError`.
``"conjunctive"``   Smets' unnormalised rule (transferable belief model): the conflict
                    ``K`` stays on the empty set (an open-world mass function).
``"disjunctive"``   ``m(C) = Σ_{A ∪ B = C} m1(A) m2(B)``: at least one source is right.
``"yager"``         conjunctive, then the conflict ``K`` moves to Θ (ignorance).
``"dubois_prade"``  conjunctive where ``A ∩ B ≠ ∅``; each conflicting product goes to
                    ``A ∪ B`` instead.

The multi-source methods (:func:`~agbot_lite.evidence.fusion.fuse`) live in
:mod:`agbot_lite.evidence.fusion`, which uses this module (never the other way round).
"""

from __future__ import annotations

import numpy as np

from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence import _sparse as Sp
from agbot_lite.evidence.frame import EvidenceError, Frame
from agbot_lite.evidence.mass import MassFunction, check_same_frame

RULES = ("dempster", "conjunctive", "disjunctive", "yager", "dubois_prade")


def conflict(m1: MassFunction, m2: MassFunction) -> float:
    """Degree of conflict ``K = Σ_{B ∩ C = ∅} m1(B) m2(C)`` (eq. 6.6).

    Parameters
    ----------
    m1, m2 : MassFunction
        Mass functions over the same frame.

    Returns
    -------
    float
        ``K`` in [0, 1].
    """
    frame = check_same_frame(m1, m2)
    f1, f2 = m1._focal(), m2._focal()
    if Sp.use_sparse(f1, f2):
        return sum(x * y for a, x in f1.items() for b, y in f2.items() if not a & b)
    return float(Kn.conjunctive(m1.values, m2.values, frame)[0])


def combine_arrays(
    m1: np.ndarray, m2: np.ndarray, frame: Frame, rule: str = "dempster"
) -> np.ndarray:
    """Combine batches of mass vectors ``(..., 2**M)`` by ``rule``; returns the same shape.

    Parameters
    ----------
    m1, m2 : numpy.ndarray
        Mass vectors ``(..., 2**M)`` indexed by bitmask (broadcast against each other).
    frame : Frame
        Their frame of ``M`` hypotheses.
    rule : str, default="dempster"
        One of :data:`RULES` (as in :func:`combine`).

    Returns
    -------
    numpy.ndarray
        ``(..., 2**M)`` float64.

    Raises
    ------
    EvidenceError
        Unknown ``rule``.
    TotalConflictError
        Dempster's rule with ``K = 1``.
    """
    if rule == "dempster":
        return Kn.dempster(m1, m2, frame)[0]
    if rule == "conjunctive":
        return Kn.conjunctive(m1, m2, frame)
    if rule == "disjunctive":
        return Kn.disjunctive(m1, m2, frame)
    if rule == "yager":
        c = Kn.conjunctive(m1, m2, frame)
        c[..., frame.theta] += c[..., 0]
        c[..., 0] = 0.0
        return c
    if rule == "dubois_prade":
        if frame.size <= Kn.TABLE_MAX_HYPOTHESES:
            return Kn._pairwise(m1, m2, frame.conflict_or_table)
        return _dubois_prade_large(m1, m2, frame)
    raise EvidenceError(f"unknown combination rule {rule!r}; choose one of {list(RULES)}")


def _dubois_prade_large(m1: np.ndarray, m2: np.ndarray, frame: Frame) -> np.ndarray:
    """Dubois-Prade for frames too large for the tables: loop over pairs of focal sets."""
    m1, m2 = np.broadcast_arrays(m1, m2)
    out = np.zeros(m1.shape)
    lead = tuple(range(m1.ndim - 1))
    focal1 = np.flatnonzero(np.any(m1 > 0, axis=lead))
    focal2 = np.flatnonzero(np.any(m2 > 0, axis=lead))
    for a in focal1:
        for b in focal2:
            target = (a & b) or (a | b)
            out[..., target] += m1[..., a] * m2[..., b]
    return out


def combine(m1: MassFunction, m2: MassFunction, rule: str = "dempster") -> MassFunction:
    """Combine two bodies of evidence over the same frame by a named rule.

    Parameters
    ----------
    m1, m2 : MassFunction
        Mass functions over the same frame (:class:`FrameMismatchError` otherwise).
    rule : str, default="dempster"
        ``"dempster"`` (eq. 6.5-6.6), ``"conjunctive"`` (Smets, keeps ``m(∅) = K``),
        ``"disjunctive"``, ``"yager"`` or ``"dubois_prade"``.

    Returns
    -------
    MassFunction
        Over the same frame (open world for ``"conjunctive"``).

    Raises
    ------
    EvidenceError
        Unknown ``rule``.
    TotalConflictError
        Dempster's rule with ``K = 1`` (the completely conflicting paradox, §6.2.1).
    """
    if type(m1) is MassFunction and type(m2) is MassFunction and m1.frame is m2.frame:
        frame = m1.frame  # the common case, checked without a call
    else:
        frame = check_same_frame(m1, m2)
    if rule not in RULES:
        raise EvidenceError(f"unknown combination rule {rule!r}; choose one of {list(RULES)}")
    f1 = m1._f if m1._f is not None else m1._focal()
    f2 = m2._f if m2._f is not None else m2._focal()
    if len(f1) * len(f2) <= Sp.SPARSE_MAX_PAIRS:
        if rule == "dempster":
            return MassFunction._trusted(frame, Sp.dempster(f1, f2)[0])
        return MassFunction._trusted(frame, Sp.conjunctive(f1, f2, frame.theta, rule))
    out = combine_arrays(m1.values, m2.values, frame, rule)
    return MassFunction._trusted(frame, values=out)


def deng_weights(x: np.ndarray, frame: Frame) -> np.ndarray:
    """Deng et al.'s credibility weights for ``x`` of shape ``(..., n, 2**M)`` → ``(..., n)``.

    Parameters
    ----------
    x : numpy.ndarray
        Mass vectors ``(..., n, 2**M)``: ``n`` sources per group.
    frame : Frame
        Their frame.

    Returns
    -------
    numpy.ndarray
        ``(..., n)`` float64, each group summing to 1.
    """
    dm = Kn.jousselme_pairwise(x, frame)
    return deng_weights_from_distances(dm.sum(axis=-1))


def deng_weights_from_distances(d: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Deng weights from each source's distance sum ``d_i = Σ_j d_J(m_i, m_j)`` ``(..., n)``.

    The support ``Σ_{j≠i} (1 - d_J(m_i, m_j))`` is ``n - 1 - d_i``, normalised to sum to 1
    (uniform weights when every support is 0).  ``valid`` ``(..., n)`` marks the members of
    windows padded to a common length (padding gets weight 0).

    Parameters
    ----------
    d : numpy.ndarray
        Distance sums ``(..., n)``.
    valid : numpy.ndarray or None, default=None
        ``(..., n)`` bool, True for real members; None means all are.

    Returns
    -------
    numpy.ndarray
        ``(..., n)`` float64 weights summing to 1 over the valid members.
    """
    if valid is None:
        n = np.full(d.shape[:-1], float(d.shape[-1]))
        valid = np.ones(d.shape, dtype=bool)
    else:
        n = valid.sum(axis=-1).astype(np.float64)
    support = np.where(valid, n[..., None] - 1.0 - d, 0.0)
    total = support.sum(axis=-1, keepdims=True)
    uniform = np.where(valid, 1.0 / n[..., None], 0.0)
    return np.where(total > 0, support / np.where(total > 0, total, 1.0), uniform)
