"""Combination rules (thesis §6.1.3, §6.3) and multi-source fusion methods.

Two-source rules, :func:`combine` (``m1 ⊕ m2``):

``"dempster"``      eq. 6.5-6.6: conjunctive sum renormalised by ``1 - K``;
                    ``K = 1`` raises :class:`TotalConflictError`.
``"conjunctive"``   Smets' unnormalised rule (transferable belief model): the conflict
                    ``K`` stays on the empty set (an open-world mass function).
``"disjunctive"``   ``m(C) = Σ_{A ∪ B = C} m1(A) m2(B)``: at least one source is right.
``"yager"``         conjunctive, then the conflict ``K`` moves to Θ (ignorance).
``"dubois_prade"``  conjunctive where ``A ∩ B ≠ ∅``; each conflicting product goes to
                    ``A ∪ B`` instead.

Multi-source methods, :func:`fuse` (``n`` bodies of evidence):

``"dempster"``  sequential Dempster's rule ``((m1 ⊕ m2) ⊕ m3) ⊕ ...``;
``"murphy"``    Murphy (2000): average the ``n`` masses, then combine the average with
                itself ``n - 1`` times by Dempster's rule;
``"deng"``      Deng et al. (2004): like Murphy, but a weighted average whose weights are
                each source's support ``Σ_j (1 - d_J(m_i, m_j))`` from the Jousselme
                distance, normalised (credibility);
``"proposed"``  the thesis's eight-step algorithm (§6.5), :func:`space_fusion`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence.frame import EvidenceError, Frame
from agbot_lite.evidence.mass import MassFunction, check_same_frame

RULES = ("dempster", "conjunctive", "disjunctive", "yager", "dubois_prade")
METHODS = ("dempster", "murphy", "deng", "proposed")


def conflict(m1: MassFunction, m2: MassFunction) -> float:
    """Degree of conflict ``K = Σ_{B ∩ C = ∅} m1(B) m2(C)`` (eq. 6.6)."""
    frame = check_same_frame(m1, m2)
    return float(Kn.conjunctive(m1.values, m2.values, frame)[0])


def combine_arrays(
    m1: np.ndarray, m2: np.ndarray, frame: Frame, rule: str = "dempster"
) -> np.ndarray:
    """Combine batches of mass vectors ``(..., 2**M)`` by ``rule``; returns the same shape."""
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
    m1, m2:
        Mass functions over the same frame (:class:`FrameMismatchError` otherwise).
    rule:
        ``"dempster"`` (eq. 6.5-6.6), ``"conjunctive"`` (Smets, keeps ``m(∅) = K``),
        ``"disjunctive"``, ``"yager"`` or ``"dubois_prade"``.

    Raises
    ------
    TotalConflictError
        Dempster's rule with ``K = 1`` (the completely conflicting paradox, §6.2.1).
    """
    frame = check_same_frame(m1, m2)
    out = combine_arrays(m1.values, m2.values, frame, rule)
    return MassFunction(frame, out, allow_empty=(rule == "conjunctive"))


def _check_masses(masses: Sequence[MassFunction]) -> Frame:
    masses = list(masses)
    if len(masses) == 0:
        raise EvidenceError("fuse needs at least one mass function")
    return check_same_frame(*masses)


def _self_combine(avg: np.ndarray, n: int, frame: Frame) -> np.ndarray:
    run = avg
    for _ in range(n - 1):
        run = Kn.dempster(run, avg, frame)[0]
    return run


def deng_weights(x: np.ndarray, frame: Frame) -> np.ndarray:
    """Deng et al.'s credibility weights for ``x`` of shape ``(..., n, 2**M)`` → ``(..., n)``."""
    dm = Kn.jousselme_pairwise(x, frame)
    sim = 1.0 - dm
    n = x.shape[-2]
    support = sim.sum(axis=-1) - 1.0  # drop Sim(m_i, m_i) = 1
    total = support.sum(axis=-1, keepdims=True)
    uniform = np.full_like(support, 1.0 / n)
    return np.where(total > 0, support / np.where(total > 0, total, 1.0), uniform)


def fuse(masses: Sequence[MassFunction], method: str = "dempster") -> MassFunction:
    """Fuse ``n`` bodies of evidence by a multi-source method (see the module docstring).

    ``method`` is ``"dempster"``, ``"murphy"``, ``"deng"`` or ``"proposed"``.  One mass
    function is returned unchanged by every method.
    """
    frame = _check_masses(masses)
    masses = list(masses)
    n = len(masses)
    x = np.stack([m.values for m in masses])
    if x[:, 0].any():
        raise EvidenceError("fuse needs closed-world mass functions (m(∅) = 0)")
    if method == "dempster":
        run = x[0]
        for i in range(1, n):
            try:
                run = Kn.dempster(run, x[i], frame)[0]
            except Kn.TotalConflictError as err:
                raise Kn.TotalConflictError(
                    f"while combining source #{i} with sources 0..{i - 1}: {err}"
                ) from None
        return MassFunction(frame, run)
    if method == "murphy":
        return MassFunction(frame, _self_combine(x.mean(axis=0), n, frame))
    if method == "deng":
        w = deng_weights(x, frame)
        return MassFunction(frame, _self_combine(w @ x, n, frame))
    if method == "proposed":
        from agbot_lite.evidence.fusion import space_fusion

        return space_fusion(masses).fused
    raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")


def fuse_arrays(x: np.ndarray, frame: Frame, method: str = "dempster") -> np.ndarray:
    """Vectorised :func:`fuse` over a batch: ``x`` ``(..., n, 2**M)`` → ``(..., 2**M)``."""
    n = x.shape[-2]
    if method == "dempster":
        run = x[..., 0, :]
        for i in range(1, n):
            run = Kn.dempster(run, x[..., i, :], frame)[0]
        return run
    if method == "murphy":
        return _self_combine(x.mean(axis=-2), n, frame)
    if method == "deng":
        w = deng_weights(x, frame)
        return _self_combine(np.einsum("...n,...nk->...k", w, x), n, frame)
    if method == "proposed":
        from agbot_lite.evidence.fusion import eight_step_arrays

        return eight_step_arrays(x, frame)["fused"]
    raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")
