"""Basic probability assignment from a classifier's output (thesis §6.6.2, eq. 6.29-6.30).

A classifier's softmax is never the whole truth: a class with precision ``P_i`` and recall
``R_i`` deserves only part of the score it receives.  The thesis discounts each class score
by both and leaves the remainder as ignorance on the whole frame Θ::

    m({H_i}) = P_i · R_i · p_i                 (eq. 6.29)
    m(Θ)     = 1 - Σ_i m({H_i})                (eq. 6.30)

The result is a mass function with singletons plus Θ, so Dempster's rule never meets total
conflict between two such outputs (both always keep some mass on Θ unless ``P·R = 1``).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence

import numpy as np

from agbot_lite.evidence.frame import EvidenceError, Frame, as_frame
from agbot_lite.evidence.mass import MassBatch, MassFunction, _float_array


def _is_number(value) -> bool:
    """A real number, not a bool and not a numeric string."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _per_class(values, frame: Frame, what: str) -> np.ndarray:
    # precision="3" was refused as "needs 3 values, got ()", and ["0.9", ...] or
    # {"pigweed": "0.9", ...} were parsed as numbers, silently
    expected = (f"a mapping {{class: number}} naming every class of {list(frame.names)}, or "
                f"{frame.size} numbers in frame order")
    if isinstance(values, (str, bytes)):
        raise TypeError(f"{what} must be {expected}, got the string {values!r}")
    if isinstance(values, Mapping):
        missing = [n for n in frame.names if n not in values]
        extra = [k for k in values if k not in frame.names]
        if missing or extra:
            raise EvidenceError(
                f"{what} must name every class of {list(frame.names)}; "
                f"missing {missing}, unknown {extra}"
            )
        for n in frame.names:
            if not _is_number(values[n]):
                raise TypeError(f"{what}[{n!r}] must be a number, got {values[n]!r} "
                                f"({type(values[n]).__name__})")
        arr = np.array([float(values[n]) for n in frame.names])
    else:
        if isinstance(values, np.ndarray):
            if values.dtype.kind not in "iuf":
                raise TypeError(f"{what} must be {expected}, got an array of dtype "
                                f"{values.dtype}")
        elif isinstance(values, Sequence):
            for k, value in enumerate(values):
                if not _is_number(value):
                    raise TypeError(f"{what}[{k}] must be a number, got {value!r} "
                                    f"({type(value).__name__})")
        elif not _is_number(values):  # (one number: the shape check below names it)
            raise TypeError(f"{what} must be {expected}, got {type(values).__name__}")
        arr = np.asarray(values, dtype=np.float64)
        if arr.shape != (frame.size,):
            raise EvidenceError(
                f"{what} needs {frame.size} values (one per class), got {arr.shape}"
            )
    if np.any(arr < 0) or np.any(arr > 1) or not np.all(np.isfinite(arr)):
        raise EvidenceError(f"{what} must lie in [0, 1], got {arr}")
    return arr


def bpa_arrays(
    probabilities: np.ndarray, frame: Frame, precision, recall, *, tol: float = 1e-6
) -> np.ndarray:
    """Vectorised eq. 6.29-6.30: probabilities ``(..., M)`` → mass vectors ``(..., 2**M)``.

    Parameters
    ----------
    probabilities : numpy.ndarray
        Class probabilities ``(..., M)`` in frame order, finite, non-negative, each row
        summing to at most ``1 + tol``.
    frame : Frame
        The frame of the ``M`` classes.
    precision, recall : mapping of str to float or sequence of float
        Per class, in [0, 1], as dicts naming every class or ``M`` numbers in frame order.
    tol : float, default=1e-6
        Tolerance on a row's sum exceeding 1.

    Returns
    -------
    numpy.ndarray
        Mass vectors ``(..., 2**M)`` float64 indexed by bitmask: singletons plus Θ.

    Raises
    ------
    EvidenceError
        Probabilities that are not numbers (bools, strings), a wrong last axis, negative or
        non-finite probabilities, rows summing to more than 1, precision/recall outside
        [0, 1] or not naming the classes.
    TypeError
        precision/recall one string, not a mapping or sequence, or holding a value that is
        not a number (a string such as ``"0.9"``, a bool).
    """
    # ["0.5", "0.3", "0.2"] was parsed and [True, False, False] read as p = 1, 0, 0, silently
    p = _float_array(probabilities, "class probabilities")
    if p.shape[-1:] != (frame.size,):
        raise EvidenceError(
            f"class probabilities must have last axis {frame.size} (classes {list(frame.names)}), "
            f"got shape {p.shape}"
        )
    if np.any(p < -1e-12) or not np.all(np.isfinite(p)):
        raise EvidenceError("class probabilities must be finite and non-negative")
    totals = p.sum(axis=-1)
    if np.any(totals > 1 + tol):
        raise EvidenceError(
            f"class probabilities sum to more than 1 (max {totals.max():.6g}); pass a softmax"
        )
    factor = _per_class(precision, frame, "precision") * _per_class(recall, frame, "recall")
    out = np.zeros(p.shape[:-1] + (frame.n_subsets,))
    single = p * factor
    out[..., [1 << i for i in range(frame.size)]] = single
    out[..., frame.theta] += 1.0 - single.sum(axis=-1)
    return out


def bpa_from_classifier(
    probabilities: Mapping[str, float] | Sequence[float] | np.ndarray,
    frame: Frame | Sequence[str] | str,
    precision: Mapping[str, float] | Sequence[float],
    recall: Mapping[str, float] | Sequence[float],
) -> MassFunction | MassBatch:
    """Mass function(s) from classifier scores, precision and recall (eq. 6.29-6.30).

    Parameters
    ----------
    probabilities : mapping of str to float, sequence of float or numpy.ndarray
        One output (``{class: p}``, or ``M`` numbers in frame order; classes left out of a
        dict score 0) or a batch ``(n, M)``; each row sums to at most 1.
    frame : Frame, sequence of str or str
        The classes (e.g. ``("cocklebur", "pigweed", "ragweed")``).
    precision, recall : mapping of str to float or sequence of float
        Per class, in [0, 1], as dicts or in frame order.

    Returns
    -------
    MassFunction or MassBatch
        A :class:`MassFunction` for one output, a :class:`MassBatch` for a batch.

    Raises
    ------
    EvidenceError
        Unknown classes, bad shapes or values (see :func:`bpa_arrays`).
    TypeError
        precision/recall of a wrong type (see :func:`bpa_arrays`).
    """
    f = as_frame(frame)
    if isinstance(probabilities, Mapping):
        extra = [k for k in probabilities if k not in f.names]
        if extra:
            raise EvidenceError(f"unknown classes {extra}; frame is {list(f.names)}")
        probabilities = [probabilities.get(n, 0.0) for n in f.names]  # (checked below)
    p = _float_array(probabilities, "class probabilities")
    out = bpa_arrays(p, f, precision, recall)
    if out.ndim == 1:
        return MassFunction(f, out)
    if out.ndim == 2:
        return MassBatch(f, out)
    raise EvidenceError(f"probabilities must be (M,) or (n, M), got shape {p.shape}")
