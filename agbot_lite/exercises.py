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


def _describe(value: Any) -> str:
    """A few words on what ``value`` is (its type and size), for a message."""
    if isinstance(value, (bool, np.bool_)):
        return f"{bool(value)} (a bool)"
    if isinstance(value, str):
        return "a str" if len(value) > 12 else f"the text {value!r}"
    if isinstance(value, (int, float, np.number)):
        return "a single number"
    if hasattr(value, "shape") and hasattr(value, "dtype"):
        shape = tuple(value.shape)
        kind = "an array" if isinstance(value, np.ndarray) else f"a {type(value).__name__}"
        return f"{kind} of shape {shape}" if shape else "a single number"
    if isinstance(value, (list, tuple, dict, set)):
        return f"a {type(value).__name__} of {len(value)}"
    if callable(value):
        name = getattr(value, "__name__", "")
        return f"the {type(value).__name__} {name} itself" if name else "a function"
    return f"a {type(value).__name__}"


def _expected_numbers(shape: tuple) -> str:
    """How the numbers ``expected`` holds are described in a message."""
    if shape == ():
        return "a single number"
    if len(shape) == 1:
        return f"{shape[0]} numbers (shape {shape})"
    return f"an array of shape {shape}"


def _tolerance(rtol: float, atol: float) -> str:
    """The tolerance in words, e.g. ``"tolerance 1% relative"``, ``"it has to match exactly"``."""
    parts = [f"{rtol * 100:g}% relative"] if rtol > 0 else []
    if atol > 1e-9:
        parts.append(f"{atol:g} absolute")
    return "tolerance " + " + ".join(parts) if parts else "it has to match exactly"


def _as_numbers(value: Any) -> np.ndarray | str:
    """``value`` as a float array, or what it is instead ("got ...") when it is not numbers."""
    if hasattr(value, "detach") and hasattr(value, "cpu"):  # a torch tensor (maybe with grad)
        value = value.detach().cpu().numpy()
    if callable(value) and not hasattr(value, "__array__"):
        return f"got {_describe(value)}: call it (add the parentheses and the arguments)"
    if isinstance(value, (bool, np.bool_)):
        return f"got {_describe(value)}"
    try:
        raw = np.asarray(value)
    except Exception:  # ragged nested lists, objects whose __array__ fails
        what = _describe(value)
        return f"got {what} that is not a rectangular array (rows of different lengths?)"
    items = raw.ravel().tolist() if raw.dtype.kind == "O" else []
    if raw.dtype.kind in "US" or any(isinstance(v, (str, bytes)) for v in items):
        return f"got text ({_describe(value)}); remove the quotes"
    missing = sum(v is None for v in items)
    if missing:
        entries = "1 entry" if missing == 1 else f"{missing} entries"
        return f"got {_describe(value)} with {entries} still None"
    if raw.dtype.kind == "c":  # float() would drop the imaginary part: 1+1j read as 1.0
        if np.any(raw.imag != 0):
            return f"got {_describe(value)} with an imaginary part (a root of a negative number?)"
        raw = raw.real
    try:
        return np.asarray(raw, dtype=float)
    except OverflowError:
        return f"got {_describe(value)} too large for a float"
    except Exception:
        return f"got {_describe(value)}"


def diagnose(
    answer: Any, expected: Any, *, rtol: float | None = None, atol: float = 1e-9
) -> str | None:
    """What is wrong with ``answer``, in words that do not give ``expected`` away.

    Parameters
    ----------
    answer : scalar, array-like, str or bool
        The student's value (a torch tensor is read as its values).
    expected : same kind as ``answer``
        The correct value.  An integer (a count) has to be matched exactly unless ``rtol``
        is given; a bool asks for ``True`` or ``False``; a str or a list of str for words.
    rtol : float or None, default=None
        Relative tolerance for numbers (as in :func:`numpy.allclose`): ``None`` is 1e-2,
        or 0 when ``expected`` holds integers.
    atol : float, default=1e-9
        Absolute tolerance for numbers.

    Returns
    -------
    message : str or None
        ``None`` when the answer is right, otherwise one sentence.

    Raises
    ------
    ValueError
        ``rtol`` or ``atol`` not a finite number >= 0 (an authoring error: NaN accepted
        every answer, a negative one refused the right answer as "too large").
    TypeError
        ``expected`` none of the kinds above (None, a dict, a set, a function, a list mixing
        words and numbers: an authoring error, no answer could match it, and the student
        was told what was wrong with theirs).
    """
    for label, tol in (("rtol", rtol), ("atol", atol)):
        if label == "rtol" and tol is None:
            continue
        if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)) \
                or not np.isfinite(tol) or tol < 0:
            raise ValueError(f"{label} must be a finite tolerance >= 0, got {tol!r}")
    _check_expected(expected)
    if answer is None or answer is Ellipsis:
        return "not answered yet: replace the placeholder (None) with your answer."
    try:
        return _diagnose(answer, expected, rtol, float(atol))
    except Exception as error:  # a last resort: the student sees one line, not a traceback
        return (
            f"your answer ({_describe(answer)}) could not be compared with the expected one "
            f"({type(error).__name__}: {error})."
        )


def _check_expected(expected: Any) -> None:
    """``TypeError`` when ``expected`` is not numbers, a bool, a word or a list of words."""
    if isinstance(expected, (str, bool, np.bool_)) or (
        isinstance(expected, (list, tuple))
        and expected
        and all(isinstance(v, str) for v in expected)
    ):
        return
    if expected is None or isinstance(_as_numbers(expected), str):
        raise TypeError("expected must be numbers, True/False, a word or a list of words, "
                        f"got {'None' if expected is None else _describe(expected)}")


def _diagnose(answer: Any, expected: Any, rtol: float | None, atol: float) -> str | None:
    """:func:`diagnose` once the tolerances are checked and ``answer`` is not a placeholder."""
    if (
        isinstance(expected, (list, tuple))
        and expected
        and all(isinstance(v, str) for v in expected)
    ):
        if isinstance(answer, np.ndarray) and answer.ndim == 1:
            answer = answer.tolist()
        if not isinstance(answer, (list, tuple)) or len(answer) != len(expected):
            return f"expected a list of {len(expected)} words, got {_describe(answer)}."
        wrong = [
            i
            for i, (a, e) in enumerate(zip(answer, expected, strict=True))
            if str(a).strip().lower() != e.strip().lower()
        ]
        if not wrong:
            return None
        first = wrong[0]
        return f"{len(wrong)} of {len(expected)} entries are wrong (the first at index {first})."
    if isinstance(expected, str):
        if not isinstance(answer, str):
            return f"expected a word (a str), got {_describe(answer)}."
        if answer.strip().lower() == expected.strip().lower():
            return None
        return "not the expected answer; re-read the question (spelling counts)."
    if isinstance(expected, np.ndarray) and expected.shape == () and expected.dtype == bool:
        expected = expected.item()  # np.asarray(x > 0) for one x: a bool, not a number
    if isinstance(expected, (bool, np.bool_)):
        if isinstance(answer, np.ndarray) and answer.shape == () and answer.dtype == bool:
            answer = answer.item()
        if not isinstance(answer, (bool, np.bool_)):
            return f"expected True or False, got {_describe(answer)}."
        if bool(answer) == bool(expected):
            return None
        return "not the expected answer; re-read the question."
    a = _as_numbers(answer)
    if isinstance(a, str):
        return f"expected {_expected_numbers(np.shape(_as_numbers(expected)))}, {a}."
    e_raw = np.asarray(expected)
    e = np.asarray(expected, dtype=float)
    if rtol is None:
        rtol = 0.0 if e_raw.dtype.kind in "iu" else 1e-2
    if a.shape != e.shape:
        if e.shape == ():
            take = "; take the number out (float(x) or x.item())" if a.size == 1 else ""
            return f"expected a single number, got an array of shape {a.shape}{take}."
        if a.shape == ():
            return f"expected {_expected_numbers(e.shape)}, got a single number."
        if a.size == e.size:
            return f"right number of values but shape {a.shape}; reshape it to {e.shape}."
        if a.ndim == 2 and a.T.shape == e.shape:
            return f"shape {a.shape} looks transposed."
        return f"shape {a.shape} is not the expected shape {e.shape}."
    e_finite = np.isfinite(e)
    if not np.all(np.isfinite(a)[e_finite]):
        return "your answer contains NaN or infinity; look for a division by zero."
    if not np.all(e_finite):  # NaN or inf expected: only the same non-finite value is right
        same = (np.isnan(a) & np.isnan(e)) | (a == e)
        if not np.all(same[~e_finite]):
            return "some values should be NaN or infinity (read the question) but are not."
        a, e = np.where(e_finite, a, 0.0), np.where(e_finite, e, 0.0)
    tolerance = _tolerance(rtol, atol)
    if np.allclose(a, e, rtol=rtol, atol=atol):
        return None
    if e_raw.dtype == bool and np.array_equal(a, 1.0 - e):
        return "looks inverted: True where False is expected and the other way round."
    if e_raw.dtype == bool and not np.all(np.isin(a, (0.0, 1.0))):
        return "expected a True/False mask, got other values; compare with the threshold."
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
        return f"not quite: your value is {direction} ({tolerance})."
    wrong = ~np.isclose(a, e, rtol=rtol, atol=atol)
    first = np.argwhere(wrong)[0].tolist()
    return (
        f"{int(wrong.sum())} of {a.size} values are off ({tolerance}; "
        f"the first at index {first})."
    )


def check(
    answer: Any,
    expected: Any,
    *,
    name: str = "your answer",
    rtol: float | None = None,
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
    rtol : float or None, default=None
        Relative tolerance for numbers, as in :func:`numpy.allclose`: ``None`` is 1e-2, or
        0 when ``expected`` holds integers (a count has to be exact).
    atol : float, default=1e-9
        Absolute tolerance for numbers.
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
