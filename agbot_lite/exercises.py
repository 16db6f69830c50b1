"""Self-checks for the notebooks' exercises: a helpful message, never the answer.

An exercise cell in a notebook leaves the student a placeholder (``answer = None``) and
calls :func:`check`; the worked solution sits in a cell tagged ``solution`` (collapsed in
JupyterLab and removed by ``python -m agbot_lite student-copy``).  :func:`check` compares
the student's value with the expected one and prints what kind of mistake it looks like
(wrong shape, wrong sign, a percentage for a fraction, too large or too small) without
ever printing the expected value.

Example
-------
>>> from agbot_lite.exercises import check
>>> check(0.5, 0.5, name="exercise 1")
exercise 1: correct.
True
>>> check(None, 0.5, name="exercise 1")
exercise 1: not answered yet: replace the placeholder (None) with your answer.
False
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["check", "not_done", "diagnose"]


def not_done(exercise: str) -> NotImplementedError:
    """The error an unsolved *implement* exercise raises (``raise not_done("6b.3")``).

    Parameters
    ----------
    exercise : str
        The exercise's label as the notebook prints it, e.g. ``"exercise 3"``.
    """
    return NotImplementedError(
        f"{exercise} is not implemented yet: write the function body in the cell above "
        "(the worked solution is in the collapsed cell tagged 'solution' of the full notebook)."
    )


def diagnose(answer: Any, expected: Any, *, rtol: float = 1e-2, atol: float = 1e-9) -> str | None:
    """What is wrong with ``answer``, in words that do not give ``expected`` away.

    Parameters
    ----------
    answer : scalar, array-like, str or bool
        The student's value.
    expected : same kind as ``answer``
        The correct value.
    rtol, atol : float, default=1e-2, 1e-9
        Relative and absolute tolerance for numbers (as in :func:`numpy.allclose`).

    Returns
    -------
    message : str or None
        ``None`` when the answer is right, otherwise one sentence.

    Raises
    ------
    ValueError
        ``rtol`` or ``atol`` not a finite number >= 0 (an authoring error: NaN accepted
        every answer, a negative one refused the right answer as "too large").
    """
    for label, tol in (("rtol", rtol), ("atol", atol)):
        if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)) \
                or not np.isfinite(tol) or tol < 0:
            raise ValueError(f"{label} must be a finite tolerance >= 0, got {tol!r}")
    if answer is None or answer is Ellipsis:
        return "not answered yet: replace the placeholder (None) with your answer."
    if (
        isinstance(expected, (list, tuple))
        and expected
        and all(isinstance(v, str) for v in expected)
    ):
        if not isinstance(answer, (list, tuple)) or len(answer) != len(expected):
            return f"expected a list of {len(expected)} words."
        wrong = [
            i
            for i, (a, e) in enumerate(zip(answer, expected, strict=True))
            if str(a).strip().lower() != e.strip().lower()
        ]
        if not wrong:
            return None
        first = wrong[0]
        return f"{len(wrong)} of {len(expected)} entries are wrong (the first at index {first})."
    if isinstance(expected, (str, bool, np.bool_)):
        if isinstance(expected, str) and isinstance(answer, str):
            if answer.strip().lower() == expected.strip().lower():
                return None
            return "not the expected answer; re-read the question (spelling counts)."
        if answer == expected:
            return None
        return "not the expected answer; re-read the question."
    try:
        a = np.asarray(answer, dtype=float)
    except (TypeError, ValueError):
        return f"expected a number or an array of numbers, got {type(answer).__name__}."
    e = np.asarray(expected, dtype=float)
    if a.shape != e.shape:
        if a.size == e.size:
            return f"right number of values but shape {a.shape}; reshape it to {e.shape}."
        if a.ndim == 2 and a.T.shape == e.shape:
            return f"shape {a.shape} looks transposed."
        return f"shape {a.shape} is not the expected shape {e.shape}."
    if not np.all(np.isfinite(a)):
        return "your answer contains NaN or infinity; look for a division by zero."
    if np.allclose(a, e, rtol=rtol, atol=atol):
        return None
    if np.allclose(-a, e, rtol=rtol, atol=atol) and np.any(np.abs(e) > atol):
        return "the sign is wrong."
    if e.ndim == 2 and e.shape[0] == e.shape[1] and np.allclose(a.T, e, rtol=rtol, atol=atol):
        return "transposed: rows and columns are swapped."
    for factor, what in (
        (100.0, "a percentage where a fraction is expected (or vice versa)"),
        (1000.0, "off by a factor of 1000: check the units (ms or s, mm or m)"),
    ):
        if np.allclose(a, e * factor, rtol=rtol, atol=atol) or np.allclose(
            a * factor, e, rtol=rtol, atol=atol
        ):
            return f"looks like {what}."
    if a.size == 1:
        direction = "too large" if float(a.ravel()[0]) > float(e.ravel()[0]) else "too small"
        return f"not quite: your value is {direction} (tolerance {rtol:.0%} relative)."
    wrong = ~np.isclose(a, e, rtol=rtol, atol=atol)
    first = np.argwhere(wrong)[0].tolist()
    return f"{int(wrong.sum())} of {a.size} values are off (the first at index {first})."


def check(
    answer: Any,
    expected: Any,
    *,
    name: str = "your answer",
    rtol: float = 1e-2,
    atol: float = 1e-9,
    hint: str | None = None,
) -> bool:
    """Print whether ``answer`` matches ``expected``; return ``True`` when it does.

    The message says what looks wrong (shape, sign, units, direction) and adds ``hint``
    when the answer is wrong; it never prints ``expected``.

    Parameters
    ----------
    answer : scalar, array-like, str or bool
        The student's value (``None`` means "not answered yet").
    expected : same kind as ``answer``
        The correct value, computed by the notebook.
    name : str, default="your answer"
        The exercise's label, printed first.
    rtol, atol : float, default=1e-2, 1e-9
        Tolerances for numbers, as in :func:`numpy.allclose`.
    hint : str or None, default=None
        Printed after a wrong answer.

    Returns
    -------
    ok : bool
    """
    problem = diagnose(answer, expected, rtol=rtol, atol=atol)
    if problem is None:
        print(f"{name}: correct.")
        return True
    message = f"{name}: {problem}"
    if hint and not problem.startswith("not answered"):
        message += f" Hint: {hint}"
    print(message)
    return False
