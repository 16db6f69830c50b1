"""Single mass functions as sparse ``{bitmask: mass}`` dicts: the one-call-at-a-time path.

A mass function from a classifier or a notebook has a handful of focal sets, so combining
two of them is a few dozen products.  Building dense ``2**M`` vectors, a ``4**M`` table
product and validating the result costs far more than that arithmetic; here the focal sets
are plain Python ints (``A ∩ B`` is ``a & b``) and the loops run over the focal sets only.

The dense kernels of :mod:`~agbot_lite.evidence._kernels` stay the path for batches and
for masses with many focal sets (:func:`use_sparse` decides); the tests check both paths
against each other and against :mod:`~agbot_lite.evidence.reference` to 1e-12, total
conflict included.  Normalisation is Dempster's, as in
:func:`~agbot_lite.evidence._kernels.normalise_conjunctive`: by the sum of what is kept.
"""

from __future__ import annotations

import math

from agbot_lite.evidence._kernels import (
    TOTAL_CONFLICT_TOL,
    TotalConflictError,
    total_conflict_message,
)

Focal = dict  # {bitmask: mass > 0}

#: Pairs of focal sets up to which the sparse loops beat the dense kernels.
SPARSE_MAX_PAIRS = 256


def use_sparse(f1: Focal, f2: Focal) -> bool:
    """True when combining ``f1`` and ``f2`` pair by pair is cheaper than the dense kernels.

    Parameters
    ----------
    f1, f2 : dict of int to float
        ``{bitmask: mass}`` of the focal sets.

    Returns
    -------
    bool
        At most :data:`SPARSE_MAX_PAIRS` pairs of focal sets.
    """
    return len(f1) * len(f2) <= SPARSE_MAX_PAIRS


def dempster(f1: Focal, f2: Focal) -> tuple[Focal, float]:
    """Dempster's rule (eq. 6.5-6.6) → ``(m12, K)``; raises :class:`TotalConflictError`.

    Parameters
    ----------
    f1, f2 : dict of int to float
        ``{bitmask: mass}`` of the focal sets.

    Returns
    -------
    m12 : dict of int to float
        The combination's focal sets.
    K : float
        The conflict.
    """
    out: Focal = {}
    get = out.get
    empty = 0.0
    items2 = tuple(f2.items())
    for a, x in f1.items():
        for b, y in items2:
            c = a & b
            if c:
                out[c] = get(c, 0.0) + x * y
            else:
                empty += x * y
    kept = sum(out.values())
    total = kept + empty
    if kept <= TOTAL_CONFLICT_TOL * total:
        raise TotalConflictError(total_conflict_message())
    return {c: v / kept for c, v in out.items() if v > 0.0}, empty / total


def conjunctive(f1: Focal, f2: Focal, theta: int, rule: str) -> Focal:
    """Unnormalised rules: ``"conjunctive"`` (∅ kept), ``"yager"`` (∅ → Θ), ``"dubois_prade"``
    (a conflicting product goes to ``A ∪ B``) or ``"disjunctive"`` (every product to ``A ∪ B``).

    Parameters
    ----------
    f1, f2 : dict of int to float
        ``{bitmask: mass}`` of the focal sets.
    theta : int
        Bitmask of Θ (the target of ``"yager"``'s conflict).
    rule : {"conjunctive", "yager", "dubois_prade", "disjunctive"}
        The rule (any other value behaves as ``"conjunctive"``).

    Returns
    -------
    dict of int to float
        The combination's focal sets (mass > 0).
    """
    out: Focal = {}
    get = out.get
    for a, x in f1.items():
        for b, y in f2.items():
            if rule == "disjunctive":
                c = a | b
            else:
                c = a & b
                if not c:
                    if rule == "yager":
                        c = theta
                    elif rule == "dubois_prade":
                        c = a | b
            out[c] = get(c, 0.0) + x * y
    return {c: v for c, v in out.items() if v > 0.0}


def average(focals: list[Focal], weights: list[float] | None = None) -> Focal:
    """``Σ_i w_i m_i`` (plain mean when ``weights`` is None).

    Parameters
    ----------
    focals : list of dict of int to float
        Mass functions.
    weights : list of float or None, default=None
        One per mass function; None gives ``1 / n`` each.

    Returns
    -------
    dict of int to float
        Focal sets with mass > 0.
    """
    n = len(focals)
    out: Focal = {}
    get = out.get
    for i, f in enumerate(focals):
        w = 1.0 / n if weights is None else weights[i]
        for a, x in f.items():
            out[a] = get(a, 0.0) + w * x
    return {a: v for a, v in out.items() if v > 0.0}


def bel(f: Focal, a: int) -> float:
    """``Bel(A) = Σ_{∅ ≠ B ⊆ A} m(B)`` (eq. 6.7).

    Parameters
    ----------
    f : dict of int to float
        ``{bitmask: mass}``.
    a : int
        Bitmask of ``A``.

    Returns
    -------
    float
        ``Bel(A)``.
    """
    return sum(x for b, x in f.items() if b and not b & ~a)


def pl(f: Focal, a: int) -> float:
    """``Pl(A) = Σ_{B ∩ A ≠ ∅} m(B)``.

    Parameters
    ----------
    f : dict of int to float
        ``{bitmask: mass}``.
    a : int
        Bitmask of ``A``.

    Returns
    -------
    float
        ``Pl(A)``.
    """
    return sum(x for b, x in f.items() if b & a)


def commonality(f: Focal, a: int) -> float:
    """``q(A) = Σ_{B ⊇ A} m(B)``.

    Parameters
    ----------
    f : dict of int to float
        ``{bitmask: mass}``.
    a : int
        Bitmask of ``A``.

    Returns
    -------
    float
        ``q(A)``.
    """
    return sum(x for b, x in f.items() if b & a == a)


def pignistic(f: Focal, size: int) -> list[float]:
    """``BetP(θ_i) = Σ_{A ∋ θ_i} m(A) / (|A| (1 - m(∅)))`` in frame order.

    Parameters
    ----------
    f : dict of int to float
        ``{bitmask: mass}``.
    size : int
        Number of hypotheses ``M``.

    Returns
    -------
    list of float
        ``M`` probabilities (not divided by ``1 - m(∅)`` when that is 0).
    """
    out = [0.0] * size
    for a, x in f.items():
        if not a:
            continue
        share = x / a.bit_count()
        for i in range(size):
            if a >> i & 1:
                out[i] += share
    closed = 1.0 - f.get(0, 0.0)
    if closed > 0:
        out = [p / closed for p in out]
    return out


def entropy(f: Focal, size: int, kind: str) -> float:
    """Shannon (6.9 over focal sets), Deng (6.10) or proposed (6.11) entropy in bits.

    Parameters
    ----------
    f : dict of int to float
        ``{bitmask: mass}``.
    size : int
        Number of hypotheses ``M``.
    kind : {"shannon", "deng", "proposed"}
        Which measure; any other value is computed as ``"proposed"`` (callers check it).

    Returns
    -------
    float
        Entropy in bits.
    """
    out = 0.0
    for a, x in f.items():
        if not a:
            continue
        card = a.bit_count()
        if kind == "shannon":
            out -= x * math.log2(x)
        elif kind == "deng":
            out -= x * math.log2(x / (2.0**card - 1.0))
        else:
            c = 0.5 * (bel(f, a) + pl(f, a))
            out -= c * math.log2(c / (2.0**card - 1.0) * math.exp((card - 1.0) / size))
    return out


def jousselme(f1: Focal, f2: Focal) -> float:
    """Eq. 6.13 summed over the focal sets of either mass (``D`` restricted to them).

    Parameters
    ----------
    f1, f2 : dict of int to float
        ``{bitmask: mass}`` of the two mass functions.

    Returns
    -------
    float
        ``d_J`` in [0, 1].
    """
    diff = dict(f1)
    for b, y in f2.items():
        diff[b] = diff.get(b, 0.0) - y
    items = [(a, d) for a, d in diff.items() if d != 0.0]
    quad = 0.0
    for i, (a, x) in enumerate(items):
        # D(A, A) = 1 on the diagonal; each off-diagonal pair appears twice
        quad += x * x
        for b, y in items[i + 1 :]:
            quad += 2.0 * x * y * (a & b).bit_count() / (a | b).bit_count()
    return math.sqrt(max(0.5 * quad, 0.0))
