"""Distances and entropies of mass functions (thesis eq. 6.9-6.11, 6.13).

* :func:`jousselme` — ``d_J(m1, m2) = sqrt(½ (m1 - m2) D (m1 - m2)^T)`` with the Jaccard
  matrix ``D(A, B) = |A ∩ B| / |A ∪ B|`` over the power set (eq. 6.13).  It lies in
  [0, 1]: 0 for identical evidence, 1 for certain evidence on two disjoint sets.
* :func:`entropy` — three uncertainty measures, in bits, each summed over the focal
  elements ``A`` (``m(A) > 0``):

  - ``"shannon"`` (eq. 6.9 applied to the focal elements): ``-Σ m(A) log2 m(A)``;
  - ``"deng"`` (eq. 6.10): ``-Σ m(A) log2( m(A) / (2^|A| - 1) )``;
  - ``"proposed"`` (eq. 6.11): with the interval centre ``c(A) = (Bel(A) + Pl(A)) / 2``,
    ``-Σ c(A) log2( c(A) / (2^|A| - 1) · exp((|A| - 1) / |X|) )``.

  For a Bayesian mass function all three equal the Shannon entropy (§6.4.1, property 2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence import _sparse as Sp
from agbot_lite.evidence.frame import Frame, as_frame
from agbot_lite.evidence.mass import MassFunction, check_same_frame

ENTROPY_KINDS = ("shannon", "deng", "proposed")


def jaccard_matrix(frame: Frame | Sequence[str] | str) -> np.ndarray:
    """The matrix ``D`` of eq. 6.13 over all ``2**M`` subsets (bitmask order), a copy.

    Parameters
    ----------
    frame : Frame, sequence of str or str
        The frame of ``M`` hypotheses.

    Returns
    -------
    numpy.ndarray
        ``(2**M, 2**M)`` float64.
    """
    return as_frame(frame).jaccard.copy()


def jousselme(m1: MassFunction, m2: MassFunction) -> float:
    """Jousselme distance between two mass functions over the same frame (eq. 6.13).

    Parameters
    ----------
    m1, m2 : MassFunction
        Mass functions over the same frame.

    Returns
    -------
    float
        ``d_J`` in [0, 1].

    Raises
    ------
    FrameMismatchError
        The frames differ.
    """
    frame = check_same_frame(m1, m2)
    Kn.check_distance_frame(frame)
    f1, f2 = m1._focal(), m2._focal()
    if Sp.use_sparse(f1, f2):
        return Sp.jousselme(f1, f2)
    d = m1.values - m2.values
    return float(np.sqrt(max(0.5 * d @ frame.jaccard @ d, 0.0)))


def distance_matrix(masses: Sequence[MassFunction]) -> np.ndarray:
    """All pairwise Jousselme distances, shape ``(n, n)``, zero diagonal.

    Parameters
    ----------
    masses : sequence of MassFunction
        At least one mass function, all over the same frame.

    Returns
    -------
    numpy.ndarray
        ``(n, n)`` float64, symmetric.
    """
    masses = list(masses)
    frame = check_same_frame(*masses)
    Kn.check_distance_frame(frame)
    x = np.stack([m.values for m in masses])
    return Kn.jousselme_pairwise(x, frame)


def entropy(m: MassFunction, kind: str = "proposed") -> float:
    """Entropy of a mass function in bits: ``kind`` is ``"shannon"``, ``"deng"`` or ``"proposed"``.

    See the module docstring for the three formulas (eq. 6.9, 6.10, 6.11).

    Parameters
    ----------
    m : MassFunction
        The mass function.
    kind : {"shannon", "deng", "proposed"}, default="proposed"
        Which measure.

    Returns
    -------
    float
        Entropy in bits.

    Raises
    ------
    TypeError
        ``m`` is not a :class:`MassFunction`.
    ValueError
        Unknown ``kind``.
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"entropy needs a MassFunction, got {type(m).__name__}")
    if kind not in ENTROPY_KINDS:
        raise ValueError(f"unknown entropy kind {kind!r}; use one of {list(ENTROPY_KINDS)}")
    focal = m._focal()
    if len(focal) ** 2 <= Sp.SPARSE_MAX_PAIRS:
        return Sp.entropy(focal, m.frame.size, kind)
    return float(Kn.entropy(m.values, m.frame, kind))


def entropy_terms(m: MassFunction, kind: str = "proposed") -> list[tuple[str, float, float]]:
    """Per focal element ``(label, weight, term)`` of an entropy sum, for teaching tables.

    ``weight`` is ``m(A)`` (Shannon, Deng) or ``(Bel(A) + Pl(A)) / 2`` (proposed) and the
    terms add up to :func:`entropy`.

    Parameters
    ----------
    m : MassFunction
        The mass function.
    kind : {"shannon", "deng", "proposed"}, default="proposed"
        Which measure.

    Returns
    -------
    list of tuple of (str, float, float)
        ``(label, weight, term)`` per non-empty focal element, by bitmask.
    """
    frame = m.frame
    rows = []
    bel, pl = m.bel_all(), m.pl_all()
    for a in np.flatnonzero(m.values):
        if a == 0:
            continue
        one = np.zeros(frame.n_subsets)
        one[a] = m.values[a]
        c = frame.cardinality[a]
        if kind == "proposed":
            w = 0.5 * (bel[a] + pl[a])
            term = -w * np.log2(w / (2.0**c - 1) * np.exp((c - 1) / frame.size))
        elif kind == "deng":
            w = m.values[a]
            term = -w * np.log2(w / (2.0**c - 1))
        elif kind == "shannon":
            w = m.values[a]
            term = -w * np.log2(w)
        else:
            raise ValueError(f"unknown entropy kind {kind!r}; use one of {list(ENTROPY_KINDS)}")
        rows.append((frame.label(int(a)), float(w), float(term)))
    return rows
