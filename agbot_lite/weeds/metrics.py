"""Classification report (eq. 4.1-4.4, table 4.5-4.6) and inference timing.

The confusion matrix ``X`` has true classes in rows and predicted classes in columns
(table 4.5).  From it:

* accuracy (eq. 4.1): ``sum_i X_ii / sum_ij X_ij``;
* precision of class i (eq. 4.2): ``X_ii / sum_k X_ki`` (column sum: everything predicted i);
* recall of class i (eq. 4.3): ``X_ii / sum_k X_ik`` (row sum: everything truly i);
* F1 of class i (eq. 4.4): ``2 P_i R_i / (P_i + R_i)``.

These are written out here because they are the lesson; the tests check them against
``sklearn.metrics``.  A class never predicted has precision 0 (sklearn's
``zero_division=0``), and the same for recall and F1.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from agbot_lite.vision.checks import Interval, validate_params


def confusion_matrix(y_true, y_pred, n_classes: int | None = None) -> np.ndarray:
    """(n, n) int64 counts: row = true class, column = predicted class (table 4.5).

    Parameters
    ----------
    y_true, y_pred : array-like
        ``(N,)`` non-negative integer class indices, ``N >= 1``.
    n_classes : int or None, default=None
        Number of classes, an integer >= 1; None is the largest label + 1.

    Returns
    -------
    numpy.ndarray
        ``(n_classes, n_classes)`` int64.

    Raises
    ------
    ValueError
        Shapes differ, no sample, labels not non-negative integers or not below
        ``n_classes``, or ``n_classes`` not an integer >= 1 (2.7 was cut to 2).
    """
    if n_classes is not None:
        validate_params("confusion_matrix", locals(), {"n_classes": Interval(int, 1)})
    y_true = np.asarray(y_true)
    y_pred = np.asarray(y_pred)
    if y_true.shape != y_pred.shape or y_true.ndim != 1:
        raise ValueError(
            f"y_true and y_pred must be 1-D of equal length, got {y_true.shape}, {y_pred.shape}"
        )
    if len(y_true) == 0:
        raise ValueError("cannot build a confusion matrix from zero samples")
    for name, y in (("y_true", y_true), ("y_pred", y_pred)):
        if not np.issubdtype(y.dtype, np.integer) or y.min() < 0:
            raise ValueError(f"{name} must hold non-negative integer class indices")
    n = int(max(y_true.max(), y_pred.max()) + 1) if n_classes is None else int(n_classes)
    if max(y_true.max(), y_pred.max()) >= n:
        raise ValueError(f"labels go up to {max(y_true.max(), y_pred.max())} but n_classes={n}")
    cm = np.zeros((n, n), np.int64)
    np.add.at(cm, (y_true, y_pred), 1)
    return cm


def _safe_div(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    return np.divide(a, b, out=np.zeros_like(a), where=b > 0)


@dataclass(frozen=True)
class ClassificationReport:
    """Per-class precision, recall, F1 and support, overall accuracy; the matrix it came from.

    Parameters
    ----------
    confusion : numpy.ndarray
        ``(n, n)`` counts, rows true, columns predicted.
    class_names : tuple of str
        ``n`` names.
    precision, recall, f1 : numpy.ndarray
        ``(n,)`` each, in [0, 1].
    support : numpy.ndarray
        ``(n,)`` samples per true class.
    accuracy : float
        In [0, 1].
    """

    confusion: np.ndarray
    class_names: tuple[str, ...]
    precision: np.ndarray
    recall: np.ndarray
    f1: np.ndarray
    support: np.ndarray
    accuracy: float

    def as_table(self, digits: int = 2) -> str:
        """A text table in the layout of table 4.6 (classes as columns).

        Parameters
        ----------
        digits : int, default=2
            Decimals of precision, recall and F1 (accuracy gets one more), 0 to 15.

        Returns
        -------
        str
            The table.

        Raises
        ------
        ValueError
            ``digits`` not an integer in [0, 15] (-1, 2.5 and True were Python's format
            errors, "Format specifier missing precision", naming nothing).
        """
        validate_params("ClassificationReport.as_table", {"digits": digits},
                        {"digits": Interval(int, 0, 15)})
        w = max(9, max(len(c) for c in self.class_names) + 1)
        lines = ["".ljust(10) + "".join(c.rjust(w) for c in self.class_names)]
        for label, values in (
            ("precision", self.precision),
            ("recall", self.recall),
            ("F1 score", self.f1),
        ):
            lines.append(label.ljust(10) + "".join(f"{v:.{digits}f}".rjust(w) for v in values))
        lines.append("support".ljust(10) + "".join(str(int(v)).rjust(w) for v in self.support))
        lines.append(f"accuracy  {self.accuracy:.{digits + 1}f}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.as_table()


def classification_report(confusion: np.ndarray, class_names=None) -> ClassificationReport:
    """Eq. 4.1-4.4 from a confusion matrix (rows true, columns predicted).

    Parameters
    ----------
    confusion : numpy.ndarray
        ``(n, n)`` counts: finite, non-negative whole numbers (an integer, float or bool
        array), not all zero.
    class_names : sequence of str or None, default=None
        ``n`` names; None names the classes ``"0"``, ``"1"`` ...

    Returns
    -------
    ClassificationReport
        Per-class metrics and the accuracy.

    Raises
    ------
    ValueError
        A non-square or empty matrix, counts that are not numbers, NaN, inf, fractional
        (NaN gave a NaN accuracy), negative or all zero, or the wrong number of names.
    TypeError
        ``class_names`` one string, or names that are not strings.
    """
    cm = np.asarray(confusion)
    if cm.ndim != 2 or cm.shape[0] != cm.shape[1] or cm.shape[0] == 0:
        raise ValueError(f"confusion matrix must be square (n, n), got shape {cm.shape}")
    if cm.dtype.kind not in "biuf":  # strings or objects failed in numpy's comparison
        raise ValueError("classification_report: confusion must hold counts (integers), got "
                         f"dtype {cm.dtype}")
    bad = ~np.isfinite(cm) | (cm != np.round(cm)) if cm.dtype.kind == "f" else None
    if bad is not None and bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError("classification_report: confusion must hold finite whole counts, got "
                         f"{float(cm[i, j])} at row {i}, column {j} ({int(bad.sum())} such "
                         "entries)")
    if (cm < 0).any() or cm.sum() == 0:
        raise ValueError("confusion matrix must hold non-negative counts, not all zero")
    n = cm.shape[0]
    # "ab" was read as the classes 'a' and 'b'; [0, 1] failed later in as_table()
    names = tuple(class_names) if class_names is not None else tuple(str(i) for i in range(n))
    if isinstance(class_names, str) or not all(isinstance(c, str) for c in names):
        raise TypeError(f"classification_report: class_names must be a sequence of strings, "
                        f"one per class, or None, got {class_names!r}")
    if len(names) != n:
        raise ValueError(f"{len(names)} class names for a {n}x{n} confusion matrix")
    diag = np.diag(cm).astype(float)
    precision = _safe_div(diag, cm.sum(axis=0))  # eq. 4.2, column sums
    recall = _safe_div(diag, cm.sum(axis=1))  # eq. 4.3, row sums
    f1 = _safe_div(2 * precision * recall, precision + recall)  # eq. 4.4
    accuracy = float(diag.sum() / cm.sum())  # eq. 4.1
    return ClassificationReport(cm, names, precision, recall, f1, cm.sum(axis=1), accuracy)


def report_from_predictions(y_true, y_pred, class_names) -> ClassificationReport:
    """Shortcut: confusion matrix then :func:`classification_report`.

    Parameters
    ----------
    y_true, y_pred : array-like
        ``(N,)`` integer class indices.
    class_names : sequence of str
        The classes (their count fixes the matrix size).

    Returns
    -------
    ClassificationReport
        As :func:`classification_report`.

    Raises
    ------
    TypeError
        ``class_names`` None, a string or not iterable.
    ValueError
        As :func:`confusion_matrix` and :func:`classification_report`.
    """
    if class_names is None or isinstance(class_names, str):
        raise TypeError("report_from_predictions: class_names must be a sequence of names, one "
                        f"per class (their count fixes the matrix size), got {class_names!r}; "
                        "for classes named 0, 1, ... use "
                        "classification_report(confusion_matrix(y_true, y_pred))")
    try:
        names = tuple(class_names)
    except TypeError:
        raise TypeError("report_from_predictions: class_names must be a sequence of names, "
                        f"got {type(class_names).__name__}") from None
    return classification_report(confusion_matrix(y_true, y_pred, len(names)), names)


@dataclass(frozen=True)
class Timing:
    """Inference time at batch 1: median and spread over repeats (seconds per image).

    Parameters
    ----------
    median_s : float
        Median seconds per image.
    p10_s, p90_s : float
        10th and 90th percentiles, seconds.
    repeats : int
        Timed runs.
    threads : int
        Torch threads used.
    """

    median_s: float
    p10_s: float
    p90_s: float
    repeats: int
    threads: int

    @property
    def ms(self) -> float:
        return 1000 * self.median_s


def inference_time(
    model, input_size: int, repeats: int = 20, warmup: int = 3, threads: int | None = 2
) -> Timing:
    """Seconds per (1, 3, input_size, input_size) forward pass of a torch ``model`` (eval mode).

    ``threads`` sets ``torch.set_num_threads`` for the measurement (restored after);
    the median is robust to the odd slow run on a shared machine.

    Parameters
    ----------
    model : torch.nn.Module
        Put in eval mode.
    input_size : int
        Side of the square input, px (>= 1).
    repeats : int, default=20
        Timed passes (>= 1).
    warmup : int, default=3
        Untimed passes first (>= 0).
    threads : int or None, default=2
        Torch threads during the measurement (>= 1); None keeps the current setting.

    Returns
    -------
    Timing
        Median and spread in seconds per image.

    Raises
    ------
    ValueError
        A count that is not an integer in its range (``repeats`` 2.5 was a TypeError,
        ``threads=0`` torch's RuntimeError, ``warmup=-1`` no warm-up without a word).
    """
    import torch

    constraints = {"input_size": Interval(int, 1), "repeats": Interval(int, 1),
                   "warmup": Interval(int, 0)}
    if threads is not None:
        constraints["threads"] = Interval(int, 1)
    validate_params("inference_time", locals(), constraints)
    old = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        model.eval()
        x = torch.rand(1, 3, input_size, input_size)
        times = []
        with torch.inference_mode():
            for _ in range(warmup):
                model(x)
            for _ in range(repeats):
                t0 = time.perf_counter()
                model(x)
                times.append(time.perf_counter() - t0)
        used = torch.get_num_threads()
    finally:
        torch.set_num_threads(old)
    t = np.asarray(times)
    return Timing(
        float(np.median(t)), float(np.percentile(t, 10)), float(np.percentile(t, 90)), repeats, used
    )
