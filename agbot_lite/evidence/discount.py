"""Shafer's discounting: a source trusted only partly keeps part of its mass (Shafer 1976).

With reliability ``alpha`` in [0, 1], every focal element keeps ``alpha`` of its mass and
the rest moves to Θ (total ignorance): ``m'(A) = alpha m(A)`` for ``A != Θ`` and
``m'(Θ) = alpha m(Θ) + 1 - alpha``.  ``alpha = 1`` trusts the source fully, ``alpha = 0``
ignores it.  The pipeline weights each camera's evidence this way by its fuzzy box
confidence (chapter 7's score used as a reliability).
"""

from __future__ import annotations

import numbers

from agbot_lite.evidence.mass import MassFunction


def discount(m: MassFunction, alpha: float) -> MassFunction:
    """``m`` discounted with reliability ``alpha`` in [0, 1] (the rest goes to Θ).

    Parameters
    ----------
    m : MassFunction
        The source's evidence.
    alpha : float
        Reliability in [0, 1].

    Returns
    -------
    MassFunction
        Over the same frame.

    Raises
    ------
    ValueError
        ``alpha`` not a number in [0, 1].
    TypeError
        ``m`` not a :class:`MassFunction`.
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"discount needs a MassFunction, got {type(m).__name__}")
    if isinstance(alpha, bool) or not isinstance(alpha, numbers.Real) or not 0.0 <= alpha <= 1.0:
        raise ValueError(f"discount factor alpha must be a number in [0, 1], got {alpha!r}")
    v = m.values * alpha
    v[m.frame.theta] += 1.0 - alpha
    # an open-world m keeps alpha m(∅) on the empty set (it used to be refused as closed-world)
    return MassFunction(m.frame, v, allow_empty=bool(v[0] > 0))
