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

from collections.abc import Iterable

import numpy as np

from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence import _sparse as Sp
from agbot_lite.evidence.frame import EvidenceError, Frame
from agbot_lite.evidence.mass import MassFunction, check_same_frame

RULES = ("dempster", "conjunctive", "disjunctive", "yager", "dubois_prade")
METHODS = ("dempster", "murphy", "deng", "proposed")


def conflict(m1: MassFunction, m2: MassFunction) -> float:
    """Degree of conflict ``K = Σ_{B ∩ C = ∅} m1(B) m2(C)`` (eq. 6.6)."""
    frame = check_same_frame(m1, m2)
    f1, f2 = m1._focal(), m2._focal()
    if Sp.use_sparse(f1, f2):
        return sum(x * y for a, x in f1.items() for b, y in f2.items() if not a & b)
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


def _check_masses(masses: Iterable[MassFunction], what: str = "fuse") -> tuple[list, Frame]:
    """``masses`` as a list (an iterator is read once) and their common closed-world frame."""
    masses = list(masses)
    if len(masses) == 0:
        raise EvidenceError(f"{what} needs at least one mass function")
    frame = check_same_frame(*masses)
    if any(0 in m._focal() for m in masses):
        raise EvidenceError(f"{what} needs closed-world mass functions (m(∅) = 0)")
    return masses, frame


def self_combine(
    avg: np.ndarray, frame: Frame, n: int, count: np.ndarray | None = None
) -> np.ndarray:
    """``avg ⊕ avg ⊕ ... ⊕ avg`` (``n`` copies) by Dempster's rule, batched ``(..., 2**M)``.

    Always the running result with ``avg``: ``r_1 = avg ⊕ avg``, ``r_k = r_{k-1} ⊕ avg``.
    ``count`` ``(...)`` gives each batch item its own number of copies (at most ``n``; sliding
    windows still filling up).  Self-combination never meets total conflict.
    """
    run = avg
    for i in range(n - 1):
        if count is None:
            run = Kn.dempster(run, avg, frame)[0]
        else:
            active = count - 1 > i
            run = run.copy()
            run[active] = Kn.dempster(run[active], avg[active], frame)[0]
    return run


def _self_combine_sparse(avg: dict, n: int) -> dict:
    """Sparse twin of :func:`self_combine` (self-combination never meets total conflict)."""
    run = avg
    for _ in range(n - 1):
        run = Sp.dempster(run, avg)[0]
    return run


def deng_weights(x: np.ndarray, frame: Frame) -> np.ndarray:
    """Deng et al.'s credibility weights for ``x`` of shape ``(..., n, 2**M)`` → ``(..., n)``."""
    dm = Kn.jousselme_pairwise(x, frame)
    return deng_weights_from_distances(dm.sum(axis=-1))


def deng_weights_from_distances(d: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Deng weights from each source's distance sum ``d_i = Σ_j d_J(m_i, m_j)`` ``(..., n)``.

    The support ``Σ_{j≠i} (1 - d_J(m_i, m_j))`` is ``n - 1 - d_i``, normalised to sum to 1
    (uniform weights when every support is 0).  ``valid`` ``(..., n)`` marks the members of
    windows padded to a common length (padding gets weight 0).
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


def fuse(masses: Iterable[MassFunction], method: str = "dempster") -> MassFunction:
    """Fuse ``n`` bodies of evidence by a multi-source method (see the module docstring).

    Parameters
    ----------
    masses : iterable of MassFunction
        Closed-world mass functions over one frame (a list, tuple or iterator; read once).
    method : str, default="dempster"
        ``"dempster"``, ``"murphy"``, ``"deng"`` or ``"proposed"``.  One mass function is
        returned unchanged by every method.

    Returns
    -------
    MassFunction
        The fused evidence, normalised to rounding however many sources are fused.
    """
    masses = list(masses)
    if not masses:
        raise EvidenceError("fuse needs at least one mass function")
    if method not in METHODS:
        raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")
    # one pass: frame, closed world and size of every source (the checks of _check_masses,
    # whose messages are used when something is wrong)
    first = masses[0]
    frame = first.frame if isinstance(first, MassFunction) else None
    focals, sparse = [], True
    for m in masses:
        if not isinstance(m, MassFunction) or (m.frame is not frame and m.frame != frame):
            masses, frame = _check_masses(masses)
        f = m._f if m._f is not None else m._focal()
        if 0 in f:
            raise EvidenceError("fuse needs closed-world mass functions (m(∅) = 0)")
        sparse = sparse and len(f) <= 16
        focals.append(f)
    n = len(masses)
    if n == 1:
        return first
    if method == "proposed":
        from agbot_lite.evidence.fusion import space_fusion

        return space_fusion(masses).fused
    if not sparse:
        return MassFunction._trusted(
            frame, values=fuse_arrays(np.stack([m.values for m in masses]), frame, method)
        )
    if method == "dempster":
        run = focals[0]
        dempster = Sp.dempster
        i = 1
        try:
            for i in range(1, n):
                run = dempster(run, focals[i])[0]
        except Kn.TotalConflictError as err:
            raise Kn.TotalConflictError(
                f"while combining source #{i} with sources 0..{i - 1}: {err}"
            ) from None
        return MassFunction._trusted(frame, run)
    if method == "murphy":
        return MassFunction._trusted(frame, _self_combine_sparse(Sp.average(focals), n))
    w = deng_weights(np.stack([m.values for m in masses]), frame)
    return MassFunction._trusted(
        frame, _self_combine_sparse(Sp.average(focals, w.tolist()), n)
    )


def fuse_arrays(
    x: np.ndarray,
    frame: Frame,
    method: str = "dempster",
    *,
    valid: np.ndarray | None = None,
    distance_sums: np.ndarray | None = None,
) -> np.ndarray:
    """Vectorised :func:`fuse` over a batch: ``x`` ``(..., n, 2**M)`` → ``(..., 2**M)``.

    Parameters
    ----------
    x : ndarray of shape (..., n, 2**M)
        Closed-world mass vectors; the ``n`` sources of each batch item are fused.
    frame : Frame
        Their frame.
    method : str, default="dempster"
        As :func:`fuse`.
    valid : ndarray of bool, shape (..., n), optional
        Windows of different lengths padded to ``n``: ``valid`` is True on the members, which
        must be the last ones of each item (sliding windows still filling up).
    distance_sums : ndarray of shape (..., n), optional
        ``Σ_j d_J(m_i, m_j)`` over each item's members, if already known (``"deng"`` and
        ``"proposed"``).
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim < 2 or x.shape[-1] != frame.n_subsets or x.shape[-2] == 0:
        raise EvidenceError(
            f"evidence array must have shape (..., n >= 1, {frame.n_subsets}), got {x.shape}"
        )
    if method not in METHODS:
        raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")
    n = x.shape[-2]
    count = None if valid is None else valid.sum(axis=-1)
    if method == "dempster":
        run = x[..., 0, :]
        for i in range(1, n):
            try:
                if count is None:
                    run = Kn.dempster(run, x[..., i, :], frame)[0]
                else:
                    # members are the last `count`: start at the first, combine the rest
                    run = np.where((n - count == i)[..., None], x[..., i, :], run)
                    later = n - count < i
                    run[later] = Kn.dempster(run[later], x[..., i, :][later], frame)[0]
            except Kn.TotalConflictError as err:
                raise Kn.TotalConflictError(
                    f"while combining source #{i} with the sources before it: {err}"
                ) from None
        return run
    if method == "proposed":
        from agbot_lite.evidence.fusion import eight_step_arrays

        return eight_step_arrays(x, frame, valid=valid, distance_sums=distance_sums)["fused"]
    if method == "murphy":
        avg = x.mean(axis=-2) if count is None else x.sum(axis=-2) / count[..., None]
    else:
        if distance_sums is None:
            distance_sums = Kn.jousselme_pairwise(x, frame).sum(axis=-1)
        w = deng_weights_from_distances(distance_sums, valid)
        avg = np.einsum("...n,...nk->...k", w, x)
    return self_combine(avg, frame, n, count)
