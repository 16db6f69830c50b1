"""Plain reference implementation with frozensets and dicts (teaching re-derivation).

Every formula written the way a textbook states it, one mass function at a time, with no
bitmasks and no NumPy.  The tests check the vectorised toolkit against it on random
inputs, and ``benchmarks/ch6_evidence.py`` measures the speed-up over it.

A mass function here is a ``dict`` mapping ``frozenset`` focal sets to floats.
"""

from __future__ import annotations

import math
from itertools import combinations

Mass = dict


def powerset(theta: frozenset) -> list[frozenset]:
    """All non-empty subsets of ``theta``.

    Parameters
    ----------
    theta : frozenset
        The frame.

    Returns
    -------
    list of frozenset
        By size, then in sorted order within a size.
    """
    items = sorted(theta)
    return [frozenset(c) for r in range(1, len(items) + 1) for c in combinations(items, r)]


def dempster(m1: Mass, m2: Mass) -> Mass:
    """Eq. 6.5-6.6 by enumerating pairs of focal sets.

    Parameters
    ----------
    m1, m2 : dict of frozenset to float
        Mass functions.

    Returns
    -------
    dict of frozenset to float
        The combination.

    Raises
    ------
    ZeroDivisionError
        Total conflict (``K = 1``).
    """
    out: Mass = {}
    k = 0.0
    for b, x in m1.items():
        for c, y in m2.items():
            a = b & c
            if a:
                out[a] = out.get(a, 0.0) + x * y
            else:
                k += x * y
    if k >= 1.0 - 1e-12:
        raise ZeroDivisionError("total conflict (K = 1)")
    return {a: v / (1.0 - k) for a, v in out.items()}


def average(masses: list[Mass], weights: list[float] | None = None) -> Mass:
    """``Σ_i w_i m_i`` (the plain mean when ``weights`` is None).

    Parameters
    ----------
    masses : list of dict of frozenset to float
        Mass functions.
    weights : list of float or None, default=None
        One per mass function; None gives ``1 / n`` each.

    Returns
    -------
    dict of frozenset to float
        The weighted sum.
    """
    n = len(masses)
    out: Mass = {}
    for i, m in enumerate(masses):
        w = 1.0 / n if weights is None else weights[i]
        for a, v in m.items():
            out[a] = out.get(a, 0.0) + w * v
    return out


def murphy(masses: list[Mass]) -> Mass:
    """Murphy (2000): the mean combined with itself ``n - 1`` times by Dempster's rule.

    Parameters
    ----------
    masses : list of dict of frozenset to float
        At least one mass function.

    Returns
    -------
    dict of frozenset to float
        The combination.
    """
    avg = average(masses)
    run = avg
    for _ in range(len(masses) - 1):
        run = dempster(run, avg)
    return run


def deng(masses: list[Mass], theta: frozenset) -> Mass:
    """Deng et al. (2004): weights from the support ``Σ_{j≠i} (1 - d_J)``, then as Murphy.

    Parameters
    ----------
    masses : list of dict of frozenset to float
        At least one mass function.
    theta : frozenset
        The frame.

    Returns
    -------
    dict of frozenset to float
        The combination.
    """
    n = len(masses)
    support = [
        sum(1.0 - jousselme(a, b, theta) for j, b in enumerate(masses) if j != i)
        for i, a in enumerate(masses)
    ]
    total = sum(support)
    w = [s / total for s in support] if total > 0 else [1.0 / n] * n
    avg = average(masses, w)
    run = avg
    for _ in range(n - 1):
        run = dempster(run, avg)
    return run


def bel(m: Mass, a: frozenset) -> float:
    """Eq. 6.7.

    Parameters
    ----------
    m : dict of frozenset to float
        Mass function.
    a : frozenset
        The set.

    Returns
    -------
    float
        ``Bel(a)``.
    """
    return sum(v for b, v in m.items() if b and b <= a)


def pl(m: Mass, a: frozenset) -> float:
    """``Σ_{B ∩ A ≠ ∅} m(B)``.

    Parameters
    ----------
    m : dict of frozenset to float
        Mass function.
    a : frozenset
        The set.

    Returns
    -------
    float
        ``Pl(a)``.
    """
    return sum(v for b, v in m.items() if b & a)


def jousselme(m1: Mass, m2: Mass, theta: frozenset) -> float:
    """Eq. 6.13 with the Jaccard matrix over the power set.

    Parameters
    ----------
    m1, m2 : dict of frozenset to float
        Mass functions over ``theta``.
    theta : frozenset
        The frame.

    Returns
    -------
    float
        ``d_J`` in [0, 1].
    """
    subsets = powerset(theta)
    diff = [m1.get(s, 0.0) - m2.get(s, 0.0) for s in subsets]
    total = 0.0
    for i, a in enumerate(subsets):
        for j, b in enumerate(subsets):
            total += diff[i] * len(a & b) / len(a | b) * diff[j]
    return math.sqrt(max(0.5 * total, 0.0))


def proposed_entropy(m: Mass, theta: frozenset) -> float:
    """Eq. 6.11 over the focal elements.

    Parameters
    ----------
    m : dict of frozenset to float
        Mass function.
    theta : frozenset
        The frame.

    Returns
    -------
    float
        Entropy in bits.
    """
    out = 0.0
    for a, v in m.items():
        if v <= 0:
            continue
        c = 0.5 * (bel(m, a) + pl(m, a))
        out -= c * math.log2(c / (2 ** len(a) - 1) * math.exp((len(a) - 1) / len(theta)))
    return out


def eight_step(masses: list[Mass], theta: frozenset, eps: float = 1e-4) -> Mass:
    """The eight-step algorithm of §6.5, written out step by step.

    Parameters
    ----------
    masses : list of dict of frozenset to float
        At least one mass function (one source is returned as a copy).
    theta : frozenset
        The frame.
    eps : float, default=1e-4
        Floor of each entropy before normalising (step 4).

    Returns
    -------
    dict of frozenset to float
        The fused mass function.
    """
    n = len(masses)
    if n == 1:
        return dict(masses[0])
    dist = [[jousselme(a, b, theta) for b in masses] for a in masses]
    d = [sum(row) for row in dist]
    d_mean = sum(d) / n
    ent = [max(proposed_entropy(m, theta), eps) for m in masses]
    total = sum(ent)
    ent = [e / total for e in ent]
    scores = [
        -math.log(e) if d[i] <= d_mean + 1e-12 * (1 + abs(d_mean)) else -math.log(1 - e)
        for i, e in enumerate(ent)
    ]
    total = sum(scores)
    w = [s / total for s in scores]
    modified = average(masses, w)
    run = modified
    for _ in range(n - 1):
        run = dempster(run, modified)
    return run


def space_time(streams: list[list[Mass]], theta: frozenset, ts: int) -> list[Mass]:
    """Time fusion per sensor (window ``ts``, growing at the start), then space fusion.

    Parameters
    ----------
    streams : list of list of dict of frozenset to float
        One stream per sensor, all of the same length (frames).
    theta : frozenset
        The frame.
    ts : int
        Time window in frames (>= 1).

    Returns
    -------
    list of dict of frozenset to float
        One fused mass function per frame.
    """
    n_frames = len(streams[0])
    timed = [
        [eight_step(s[max(0, t - ts + 1) : t + 1], theta) for t in range(n_frames)]
        for s in streams
    ]
    return [eight_step([timed[s][t] for s in range(len(streams))], theta) for t in range(n_frames)]
