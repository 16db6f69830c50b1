"""Vectorised kernels on mass vectors: arrays of shape ``(..., 2**M)`` indexed by bitmask.

Every public function of :mod:`agbot_lite.evidence` is a thin wrapper around these, so a
single mass function and a batch of ten thousand frames go through the same code.

Two ways to combine are provided and checked against each other in the tests:

* **tables** (frames with at most :data:`TABLE_MAX_HYPOTHESES` hypotheses): the outer
  product ``m1[a] * m2[b]`` is mapped to ``a & b`` (or ``a | b``) with one matrix product
  against a 0/1 table of shape ``(4**M, 2**M)``;
* **Möbius transforms** (any size): the conjunctive rule multiplies commonalities,
  ``q12 = q1 * q2``, and the disjunctive rule multiplies implicabilities, ``b12 = b1 * b2``;
  the fast zeta/Möbius transforms cost ``O(M 2**M)`` per vector.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.evidence.frame import EvidenceError, Frame

#: Frames up to this many hypotheses combine through precomputed tables.
TABLE_MAX_HYPOTHESES = 6

#: Conflicts at least this close to 1 count as total conflict (eq. 6.6, K = 1).
TOTAL_CONFLICT_TOL = 1e-12


class TotalConflictError(EvidenceError):
    """Dempster's rule met K = 1: the *completely conflicting paradox* (thesis §6.2.1)."""


def _as_bits(x: np.ndarray, size: int) -> np.ndarray:
    return x.reshape(x.shape[:-1] + (2,) * size)


def superset_sum(m: np.ndarray, size: int) -> np.ndarray:
    """Commonality transform ``q(A) = Σ_{B ⊇ A} m(B)`` along the last axis."""
    x = _as_bits(np.array(m, dtype=np.float64, copy=True), size)
    for axis in range(x.ndim - size, x.ndim):
        lo = [slice(None)] * x.ndim
        hi = [slice(None)] * x.ndim
        lo[axis], hi[axis] = 0, 1
        x[tuple(lo)] += x[tuple(hi)]
    return x.reshape(m.shape)


def superset_diff(q: np.ndarray, size: int) -> np.ndarray:
    """Inverse of :func:`superset_sum` (Möbius transform from commonalities to masses)."""
    x = _as_bits(np.array(q, dtype=np.float64, copy=True), size)
    for axis in range(x.ndim - size, x.ndim):
        lo = [slice(None)] * x.ndim
        hi = [slice(None)] * x.ndim
        lo[axis], hi[axis] = 0, 1
        x[tuple(lo)] -= x[tuple(hi)]
    return x.reshape(q.shape)


def subset_sum(m: np.ndarray, size: int) -> np.ndarray:
    """Implicability transform ``b(A) = Σ_{B ⊆ A} m(B)`` (includes ``m(∅)``)."""
    x = _as_bits(np.array(m, dtype=np.float64, copy=True), size)
    for axis in range(x.ndim - size, x.ndim):
        lo = [slice(None)] * x.ndim
        hi = [slice(None)] * x.ndim
        lo[axis], hi[axis] = 0, 1
        x[tuple(hi)] += x[tuple(lo)]
    return x.reshape(m.shape)


def subset_diff(b: np.ndarray, size: int) -> np.ndarray:
    """Inverse of :func:`subset_sum`."""
    x = _as_bits(np.array(b, dtype=np.float64, copy=True), size)
    for axis in range(x.ndim - size, x.ndim):
        lo = [slice(None)] * x.ndim
        hi = [slice(None)] * x.ndim
        lo[axis], hi[axis] = 0, 1
        x[tuple(hi)] -= x[tuple(lo)]
    return x.reshape(b.shape)


def _clean(m: np.ndarray) -> np.ndarray:
    """Remove round-off negatives of the Möbius path (exact zeros stay zeros)."""
    m[np.abs(m) < 1e-15] = 0.0
    return m


def _pairwise(m1: np.ndarray, m2: np.ndarray, table: np.ndarray) -> np.ndarray:
    m1, m2 = np.broadcast_arrays(m1, m2)
    k = m1.shape[-1]
    outer = (m1[..., :, None] * m2[..., None, :]).reshape(m1.shape[:-1] + (k * k,))
    return outer @ table


def conjunctive(m1: np.ndarray, m2: np.ndarray, frame: Frame, method: str = "auto") -> np.ndarray:
    """Unnormalised conjunctive rule: ``m(C) = Σ_{A ∩ B = C} m1(A) m2(B)``, mass on ∅ kept."""
    if method == "auto":
        method = "table" if frame.size <= TABLE_MAX_HYPOTHESES else "mobius"
    if method == "table":
        return _pairwise(m1, m2, frame.and_table)
    if method == "mobius":
        q = superset_sum(m1, frame.size) * superset_sum(m2, frame.size)
        return _clean(superset_diff(q, frame.size))
    raise ValueError(f"unknown method {method!r}; use 'auto', 'table' or 'mobius'")


def disjunctive(m1: np.ndarray, m2: np.ndarray, frame: Frame, method: str = "auto") -> np.ndarray:
    """Disjunctive rule: ``m(C) = Σ_{A ∪ B = C} m1(A) m2(B)``."""
    if method == "auto":
        method = "table" if frame.size <= TABLE_MAX_HYPOTHESES else "mobius"
    if method == "table":
        return _pairwise(m1, m2, frame.or_table)
    if method == "mobius":
        b = subset_sum(m1, frame.size) * subset_sum(m2, frame.size)
        return _clean(subset_diff(b, frame.size))
    raise ValueError(f"unknown method {method!r}; use 'auto', 'table' or 'mobius'")


def dempster(m1: np.ndarray, m2: np.ndarray, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """Dempster's rule (eq. 6.5-6.6) on batches: returns ``(m12, K)``.

    Raises :class:`TotalConflictError` if any pair in the batch has ``K = 1``.
    """
    c = conjunctive(m1, m2, frame)
    k = c[..., 0].copy()
    if np.any(k >= 1.0 - TOTAL_CONFLICT_TOL):
        where = np.argwhere(np.atleast_1d(k >= 1.0 - TOTAL_CONFLICT_TOL))
        at = "" if c.ndim == 1 else f" (batch index {tuple(where[0])})"
        raise TotalConflictError(
            "Dempster's rule is undefined: the two bodies of evidence are completely "
            f"conflicting, K = 1{at} (the 'completely conflicting paradox', thesis §6.2.1); "
            "no focal element of one intersects a focal element of the other. Use the "
            "'yager', 'dubois_prade' or 'conjunctive' rule, or fuse(..., method='proposed')"
        )
    c[..., 0] = 0.0
    return c / (1.0 - k)[..., None], k


def bel(m: np.ndarray, size: int) -> np.ndarray:
    """``Bel(A) = Σ_{∅ ≠ B ⊆ A} m(B)`` (eq. 6.7) for every ``A``; ``Bel(∅) = 0``."""
    b = subset_sum(m, size)
    return b - m[..., :1]


def pl(m: np.ndarray, size: int) -> np.ndarray:
    """``Pl(A) = Σ_{B ∩ A ≠ ∅} m(B)`` for every ``A`` (eq. 6.8 for closed-world masses)."""
    b = subset_sum(m, size)
    total = m.sum(axis=-1, keepdims=True)
    theta = (1 << size) - 1
    complement = theta - np.arange(1 << size)
    return total - b[..., complement]


def entropy(m: np.ndarray, frame: Frame, kind: str) -> np.ndarray:
    """Shannon (eq. 6.9 over focal elements), Deng (eq. 6.10) or proposed (eq. 6.11), bits.

    Sums run over the focal elements (``m(A) > 0``) only; shape ``(...,)``.
    """
    card = frame.cardinality
    focal = m > 0
    focal[..., 0] = False
    if kind == "shannon":
        x = m
        denom = np.ones_like(card, dtype=np.float64)
        factor = np.ones_like(denom)
    elif kind == "deng":
        x = m
        denom = (2.0**card - 1.0)
        factor = np.ones_like(denom)
    elif kind == "proposed":
        x = 0.5 * (bel(m, frame.size) + pl(m, frame.size))
        denom = 2.0**card - 1.0
        factor = np.exp((card - 1.0) / frame.size)
    else:
        raise ValueError(
            f"unknown entropy kind {kind!r}; use 'shannon', 'deng' or 'proposed'"
        )
    denom = denom.astype(np.float64).copy()
    denom[0] = 1.0
    safe = np.where(focal, x, 1.0)
    terms = np.where(focal, -safe * np.log2(safe / denom * factor), 0.0)
    return terms.sum(axis=-1)


def jousselme_pairwise(x: np.ndarray, frame: Frame) -> np.ndarray:
    """Jousselme distances between all pairs of the ``n`` masses of each batch item.

    ``x`` has shape ``(..., n, 2**M)``; returns ``(..., n, n)`` with
    ``DM[i, j] = sqrt(0.5 (m_i - m_j) D (m_i - m_j)^T)`` (eq. 6.13).
    """
    diff = x[..., :, None, :] - x[..., None, :, :]
    quad = 0.5 * np.einsum("...k,kl,...l->...", diff, frame.jaccard, diff, optimize=True)
    return np.sqrt(np.maximum(quad, 0.0))
