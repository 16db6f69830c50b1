"""Vectorised kernels on mass vectors: arrays of shape ``(..., 2**M)`` indexed by bitmask.

Batches (a ``MassBatch``, the ``*_arrays`` functions, time and space-time fusion) go
through these; single mass functions with a few focal sets take the sparse path of
:mod:`~agbot_lite.evidence._sparse`, and the tests check the two against each other.

Two ways to combine are provided and checked against each other in the tests:

* **tables** (a few vectors on frames of at most :data:`TABLE_MAX_HYPOTHESES`
  hypotheses): the outer product ``m1[a] * m2[b]`` is mapped to ``a & b`` (or ``a | b``)
  with one matrix product against a 0/1 table of shape ``(4**M, 2**M)``;
* **pairs** (batches on small frames): the batch is laid out subset-major, one contiguous
  row of ``n`` values per subset, and the kernel loops over the pairs of focal sets that
  occur anywhere in the batch, adding ``m1[a] * m2[b]`` (a whole row at once) to row
  ``a & b``.  A BPA from a classifier (singletons + Θ) has 4 focal sets out of 8, so a
  combination is 16 vectorised row products whatever the batch size;
* **Möbius transforms** (any size): the conjunctive rule multiplies commonalities,
  ``q12 = q1 * q2``, and the disjunctive rule multiplies implicabilities, ``b12 = b1 * b2``;
  the fast zeta/Möbius transforms cost ``O(M 2**M)`` per vector.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.evidence.frame import EvidenceError, Frame

#: Frames up to this many hypotheses may combine through precomputed tables.
TABLE_MAX_HYPOTHESES = 6
#: Frames up to this many hypotheses combine batches by looping over pairs of focal sets.
PAIRS_MAX_HYPOTHESES = 5

#: Numbers per chunk of the pairwise-difference array of :func:`jousselme_pairwise`.
PAIRWISE_CHUNK = 1 << 22

#: Conflicts at least this close to 1 count as total conflict (eq. 6.6, K = 1).
TOTAL_CONFLICT_TOL = 1e-12


#: Largest frame for the Jousselme distance: its Jaccard matrix ``D`` has ``4**M`` entries
#: (128 MiB at 12 hypotheses; 16 hypotheses would need 32 GiB).
MAX_DISTANCE_HYPOTHESES = 12


def check_distance_frame(frame: Frame, what: str = "the Jousselme distance (eq. 6.13)") -> None:
    """Raise :class:`EvidenceError` before ``D`` is built when the frame is too large for it.

    Parameters
    ----------
    frame : Frame
        The frame.
    what : str, default="the Jousselme distance (eq. 6.13)"
        What needs the distance (starts the error message).

    Raises
    ------
    EvidenceError
        ``frame`` has more than :data:`MAX_DISTANCE_HYPOTHESES` hypotheses.
    """
    if frame.size > MAX_DISTANCE_HYPOTHESES:
        raise EvidenceError(
            f"{what} needs the {frame.n_subsets} x {frame.n_subsets} Jaccard matrix of the "
            f"power set ({8 * 4 ** frame.size / 2**30:.3g} GiB for {frame.size} hypotheses); "
            f"frames of at most {MAX_DISTANCE_HYPOTHESES} hypotheses are supported"
        )


class TotalConflictError(EvidenceError):
    """Dempster's rule met K = 1: the *completely conflicting paradox* (thesis §6.2.1).

    Also raised when a pignistic probability or a decision is asked of a mass function
    with all its mass on ∅ (what the conjunctive rule leaves of total conflict).
    """


def _to_soa(m: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """``(..., K)`` → a contiguous float ``(K, n)`` copy (one row per subset) and the lead shape."""
    m = np.asarray(m, dtype=np.float64)
    lead = m.shape[:-1]
    return np.array(m.reshape(-1, m.shape[-1]).T, order="C", copy=True), lead


def _from_soa(x: np.ndarray, lead: tuple[int, ...]) -> np.ndarray:
    return np.ascontiguousarray(x.T).reshape(lead + (x.shape[0],))


def _zeta(m: np.ndarray, size: int, *, superset: bool, inverse: bool) -> np.ndarray:
    """Fast zeta/Möbius transforms over the subset lattice, ``O(M 2**M)`` operations.

    For bit ``i`` the last axis is viewed as ``(2**(M-1-i), 2, 2**i)``: the middle index is
    that bit, so one slice operation pairs every ``A`` without the bit with ``A ∪ {θ_i}``.
    """
    x = np.array(m, dtype=np.float64, copy=True)
    lead = x.shape[:-1]
    for i in range(size):
        v = x.reshape(lead + (1 << (size - 1 - i), 2, 1 << i))
        lo, hi = (v[..., 0, :], v[..., 1, :]) if superset else (v[..., 1, :], v[..., 0, :])
        if inverse:
            lo -= hi
        else:
            lo += hi
    return x


def superset_sum(m: np.ndarray, size: int) -> np.ndarray:
    """Commonality transform ``q(A) = Σ_{B ⊇ A} m(B)`` along the last axis.

    Parameters
    ----------
    m : numpy.ndarray
        Mass vectors ``(..., 2**size)``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**size)`` commonalities.
    """
    return _zeta(m, size, superset=True, inverse=False)


def superset_diff(q: np.ndarray, size: int) -> np.ndarray:
    """Inverse of :func:`superset_sum` (Möbius transform from commonalities to masses).

    Parameters
    ----------
    q : numpy.ndarray
        Commonalities ``(..., 2**size)``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**size)`` masses.
    """
    return _zeta(q, size, superset=True, inverse=True)


def subset_sum(m: np.ndarray, size: int) -> np.ndarray:
    """Implicability transform ``b(A) = Σ_{B ⊆ A} m(B)`` (includes ``m(∅)``).

    Parameters
    ----------
    m : numpy.ndarray
        Mass vectors ``(..., 2**size)``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**size)`` implicabilities.
    """
    return _zeta(m, size, superset=False, inverse=False)


def subset_diff(b: np.ndarray, size: int) -> np.ndarray:
    """Inverse of :func:`subset_sum`.

    Parameters
    ----------
    b : numpy.ndarray
        Implicabilities ``(..., 2**size)``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**size)`` masses.
    """
    return _zeta(b, size, superset=False, inverse=True)


def _clean(m: np.ndarray) -> np.ndarray:
    """Remove round-off residue of the Möbius path (exact zeros stay zeros)."""
    m[np.abs(m) < 1e-15] = 0.0
    return m


def _pairwise(m1: np.ndarray, m2: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Table path: outer product of the two masses times a 0/1 ``(4**M, 2**M)`` table."""
    m1, m2 = np.broadcast_arrays(m1, m2)
    k = m1.shape[-1]
    outer = (m1[..., :, None] * m2[..., None, :]).reshape(m1.shape[:-1] + (k * k,))
    return outer @ table


def _pairs_soa(m1: np.ndarray, m2: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Pair path: loop over the focal sets present anywhere in the batch (rows of SoA arrays).

    ``target[a, b]`` is the subset that receives ``m1(a) m2(b)``.  Only non-negative products
    are added, so exact zeros stay exact.
    """
    m1, m2 = np.broadcast_arrays(m1, m2)
    a1, lead = _to_soa(m1)
    a2, _ = _to_soa(m2)
    out = np.zeros_like(a1)
    rows1 = np.flatnonzero(a1.any(axis=1))
    rows2 = np.flatnonzero(a2.any(axis=1))
    for a in rows1:
        x = a1[a]
        for b in rows2:
            out[target[a, b]] += x * a2[b]
    return _from_soa(out, lead)


def _choose(method: str, frame: Frame, m1: np.ndarray, m2: np.ndarray) -> str:
    if method != "auto":
        return method
    n = max(int(np.prod(np.shape(m1)[:-1])), int(np.prod(np.shape(m2)[:-1])))
    if frame.size <= TABLE_MAX_HYPOTHESES and n < 64:
        return "table"
    return "pairs" if frame.size <= PAIRS_MAX_HYPOTHESES else "mobius"


def conjunctive(m1: np.ndarray, m2: np.ndarray, frame: Frame, method: str = "auto") -> np.ndarray:
    """Unnormalised conjunctive rule: ``m(C) = Σ_{A ∩ B = C} m1(A) m2(B)``, mass on ∅ kept.

    ``method``: ``"table"``, ``"pairs"``, ``"mobius"`` or ``"auto"`` (table for a few
    vectors, pairs for batches on small frames, Möbius for large frames).

    Parameters
    ----------
    m1, m2 : numpy.ndarray
        Mass vectors ``(..., 2**M)`` (broadcast against each other).
    frame : Frame
        Their frame.
    method : {"auto", "table", "pairs", "mobius"}, default="auto"
        Kernel.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**M)``, open world.

    Raises
    ------
    ValueError
        Unknown ``method``.
    """
    method = _choose(method, frame, m1, m2)
    if method == "table":
        return _pairwise(m1, m2, frame.and_table)
    if method == "pairs":
        idx = np.arange(frame.n_subsets)
        return _pairs_soa(m1, m2, idx[:, None] & idx[None, :])
    if method == "mobius":
        m1, m2 = np.broadcast_arrays(m1, m2)
        q = superset_sum(m1, frame.size) * superset_sum(m2, frame.size)
        return _clean(superset_diff(q, frame.size))
    raise ValueError(f"unknown method {method!r}; use 'auto', 'table', 'pairs' or 'mobius'")


def disjunctive(m1: np.ndarray, m2: np.ndarray, frame: Frame, method: str = "auto") -> np.ndarray:
    """Disjunctive rule: ``m(C) = Σ_{A ∪ B = C} m1(A) m2(B)``.

    Parameters
    ----------
    m1, m2 : numpy.ndarray
        Mass vectors ``(..., 2**M)`` (broadcast against each other).
    frame : Frame
        Their frame.
    method : {"auto", "table", "pairs", "mobius"}, default="auto"
        Kernel (as :func:`conjunctive`).

    Returns
    -------
    numpy.ndarray
        ``(..., 2**M)``.

    Raises
    ------
    ValueError
        Unknown ``method``.
    """
    method = _choose(method, frame, m1, m2)
    if method == "table":
        return _pairwise(m1, m2, frame.or_table)
    if method == "pairs":
        idx = np.arange(frame.n_subsets)
        return _pairs_soa(m1, m2, idx[:, None] | idx[None, :])
    if method == "mobius":
        m1, m2 = np.broadcast_arrays(m1, m2)
        b = subset_sum(m1, frame.size) * subset_sum(m2, frame.size)
        return _clean(subset_diff(b, frame.size))
    raise ValueError(f"unknown method {method!r}; use 'auto', 'table', 'pairs' or 'mobius'")


def normalise_conjunctive(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dempster's normalisation of conjunctive sums ``c`` ``(..., 2**M)`` in place → ``(m12, K)``.

    The non-empty part is divided by its own sum, not by ``1 - K``: on exact inputs the two
    are equal (eq. 6.6), but dividing by ``1 - K`` multiplies every earlier rounding error by
    ``1 / (1 - K)``, so a long chain of combinations drifts away from ``Σ m = 1`` and can
    end up reporting agreeing sources as totally conflicting.  Renormalising by the actual
    sum keeps every step normalised to rounding.  ``K`` is returned as the conflicting share
    of the product mass, ``c(∅) / Σ c`` (equal to eq. 6.6 for normalised inputs).

    Raises :class:`TotalConflictError` if any item has ``K = 1`` (within
    :data:`TOTAL_CONFLICT_TOL`).

    Parameters
    ----------
    c : numpy.ndarray
        Conjunctive sums ``(..., 2**M)`` float, overwritten.

    Returns
    -------
    m12 : numpy.ndarray
        ``c`` itself, ``(..., 2**M)``, closed world.
    K : numpy.ndarray
        ``(...)`` conflicts.
    """
    empty = c[..., 0].copy()
    c[..., 0] = 0.0
    kept = c.sum(axis=-1)
    total = kept + empty
    total_conflict = kept <= TOTAL_CONFLICT_TOL * total
    if np.any(total_conflict):
        raise TotalConflictError(total_conflict_message(np.argwhere(np.atleast_1d(
            total_conflict))[0] if c.ndim > 1 else None))
    c /= kept[..., None]
    return c, empty / total


def total_conflict_message(where=None) -> str:
    """The :class:`TotalConflictError` text; ``where`` is the batch index (or None).

    Parameters
    ----------
    where : sequence of int or None, default=None
        Batch index of the conflicting item.

    Returns
    -------
    str
        The message.
    """
    at = "" if where is None else " (batch index " + ", ".join(str(int(i)) for i in where) + ")"
    return (
        "Dempster's rule is undefined: the two bodies of evidence are completely "
        f"conflicting, K = 1{at} (the 'completely conflicting paradox', thesis §6.2.1); "
        "no focal element of one intersects a focal element of the other. Use the "
        "'yager', 'dubois_prade' or 'conjunctive' rule, or fuse(..., method='proposed')"
    )


def dempster(m1: np.ndarray, m2: np.ndarray, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """Dempster's rule (eq. 6.5-6.6) on batches: returns ``(m12, K)``.

    Raises :class:`TotalConflictError` if any pair in the batch has ``K = 1``.

    Parameters
    ----------
    m1, m2 : numpy.ndarray
        Mass vectors ``(..., 2**M)`` (broadcast against each other).
    frame : Frame
        Their frame.

    Returns
    -------
    m12 : numpy.ndarray
        ``(..., 2**M)`` closed-world combinations.
    K : numpy.ndarray
        ``(...)`` conflicts.
    """
    return normalise_conjunctive(conjunctive(m1, m2, frame))


def bel(m: np.ndarray, size: int) -> np.ndarray:
    """``Bel(A) = Σ_{∅ ≠ B ⊆ A} m(B)`` (eq. 6.7) for every ``A``; ``Bel(∅) = 0``.

    Parameters
    ----------
    m : numpy.ndarray
        Mass vectors ``(..., 2**size)``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**size)``.
    """
    b = subset_sum(m, size)
    return b - m[..., :1]


def pl(m: np.ndarray, size: int) -> np.ndarray:
    """``Pl(A) = Σ_{B ∩ A ≠ ∅} m(B)`` for every ``A`` (eq. 6.8 for closed-world masses).

    Parameters
    ----------
    m : numpy.ndarray
        Mass vectors ``(..., 2**size)``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    numpy.ndarray
        ``(..., 2**size)``.
    """
    b = subset_sum(m, size)
    total = m.sum(axis=-1, keepdims=True)
    theta = (1 << size) - 1
    complement = theta - np.arange(1 << size)
    return total - b[..., complement]


def entropy(m: np.ndarray, frame: Frame, kind: str) -> np.ndarray:
    """Shannon (eq. 6.9 over focal elements), Deng (eq. 6.10) or proposed (eq. 6.11), bits.

    Sums run over the focal elements (``m(A) > 0``) only; shape ``(...,)``.

    Parameters
    ----------
    m : numpy.ndarray
        Mass vectors ``(..., 2**M)``.
    frame : Frame
        Their frame.
    kind : {"shannon", "deng", "proposed"}
        Which measure.

    Returns
    -------
    numpy.ndarray
        ``(...)`` entropies in bits.

    Raises
    ------
    ValueError
        Unknown ``kind``.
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

    Parameters
    ----------
    x : numpy.ndarray
        Mass vectors ``(..., n, 2**M)``.
    frame : Frame
        Their frame (at most :data:`MAX_DISTANCE_HYPOTHESES` hypotheses).

    Returns
    -------
    numpy.ndarray
        ``(..., n, n)`` float64, zero diagonal.
    """
    check_distance_frame(frame)
    # D is positive definite, D = L L^T, so (m_i - m_j) D (m_i - m_j)^T = |(m_i - m_j) L|^2:
    # one small matmul per mass, then plain squared differences (exactly 0 for equal rows).
    y = np.asarray(x, dtype=np.float64) @ frame.jaccard_factor
    n = y.shape[-2]
    out = np.empty(y.shape[:-1] + (n,))
    # rows of the (n, n, K) difference array in chunks of about 2**22 numbers, so hundreds
    # of sources do not allocate gigabytes
    step = max(1, PAIRWISE_CHUNK // max(1, y.size))
    for s in range(0, n, step):
        diff = y[..., s : s + step, None, :] - y[..., None, :, :]
        quad = 0.5 * np.einsum("...k,...k->...", diff, diff)
        out[..., s : s + step, :] = np.sqrt(np.maximum(quad, 0.0))
    return out
