"""Light scikit-learn estimators for RANSAC (kept apart so importing the row detectors does
not import scikit-learn; :mod:`agbot_lite.rows.carolif` and :mod:`agbot_lite.rows.refine`
load this module when they fit)."""

from __future__ import annotations

import inspect
import threading

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin

from agbot_lite.rows._lstsq import lstsq

_LOCAL = threading.local()


def seeded_random_state(seed: int) -> np.random.RandomState:
    """A ``numpy.random.RandomState`` that draws exactly what ``RandomState(seed)`` draws.

    sklearn's ``check_random_state(seed)`` builds a new ``RandomState`` for an integer
    seed, and its default ``MT19937`` first seeds itself from the operating system's
    entropy before the legacy seeding replaces that state: about 0.1-0.2 ms, a fifth of a
    small RANSAC fit, on every ``RANSACRegressor.fit``.  Here one ``RandomState`` per
    thread is re-seeded in place by its documented legacy ``RandomState.seed(seed)``
    (about 2 us), and passed as ``random_state`` (which sklearn accepts as it is).

    The returned object is shared: it is only valid until the next call in the same
    thread, so pass it to one fit and do not keep it.

    Parameters
    ----------
    seed : int
        Seed in [0, 2**32 - 1], as sklearn's integer ``random_state``.

    Returns
    -------
    numpy.random.RandomState
        This thread's shared generator, re-seeded with ``seed``.
    """
    state = getattr(_LOCAL, "state", None)
    if state is None:
        state = _LOCAL.state = np.random.RandomState()
    state.seed(seed)
    return state


class PolyFit(RegressorMixin, BaseEstimator):
    """Least-squares polynomial ``y = polyval(coef_, X[:, 0])``, a light sklearn estimator.

    sklearn's RANSAC refits its estimator on every random minimal sample; with
    ``LinearRegression`` the per-call input checking costs ~1 ms, ten times the arithmetic.
    This estimator does the same least squares (``numpy.linalg.lstsq`` on a Vandermonde
    matrix) without the checks; ``RANSACRegressor`` still does all the consensus work.

    Parameters
    ----------
    degree : int, default=1
        Polynomial degree; ``fit`` sets ``coef_`` (degree + 1,), highest power first.
    """

    def __init__(self, degree: int = 1):
        self.degree = degree

    # RANSACRegressor clones its estimator and tries ``set_params(random_state=...)`` on
    # every fit; sklearn's generic versions read the constructor signature with ``inspect``
    # and, for the missing random_state, format the estimator's repr into an error:
    # together more than half of a small RANSAC fit.  Same contract, without that.
    def get_params(self, deep: bool = True) -> dict:
        return {"degree": self.degree}

    def set_params(self, **params):
        if set(params) - {"degree"}:
            raise ValueError(f"invalid parameter(s) {sorted(set(params) - {'degree'})} for "
                             f"{type(self).__name__}")
        self.__dict__.update(params)
        return self

    def fit(self, X, y):
        # lstsq also for RANSAC's minimal samples: an LU solve is cheaper, but its last-bit
        # differences move residuals that sit exactly on the threshold (pixel data), which
        # changed 3 of 57 curved crbd-dev results (docs/rows.md, "Speed")
        # (numpy.linalg.lstsq's result through less Python: rows._lstsq)
        self.coef_ = lstsq(np.vander(X[:, 0], self.degree + 1), y)
        return self

    def predict(self, X):
        # Horner's scheme as numpy.polyval, without its zero start array (called on every
        # point in every RANSAC trial); the same arithmetic, so the same values
        t = X[:, 0]
        coef = self.coef_
        y = coef[0] * t if coef.size > 1 else np.full(t.shape, float(coef[0]))
        for c in coef[1:-1]:
            y += c
            y *= t
        if coef.size > 1:
            y += coef[-1]
        return y

    def score(self, X, y):
        # RANSAC scores every trial's inliers; numpy.mean is this same sum divided by the
        # count (umr_sum, then a float64 division), through several Python layers
        residual = y - self.predict(X)
        total = float(((y - y.sum() / y.shape[0]) ** 2).sum())
        return 1.0 - float(residual @ residual) / max(total, 1e-12)


class VanderFit(PolyFit):
    """:class:`PolyFit` on its Vandermonde matrix: ``X`` is ``numpy.vander(t, degree + 1)``
    (powers of ``t`` highest first, ``t`` in column ``-2``), built once per RANSAC fit.

    RANSAC fits its estimator on ``X[idx]`` for every random minimal sample; the rows of
    the Vandermonde matrix of all points are the Vandermonde matrix of the sample's points
    (``numpy.vander`` builds each row from its own ``t`` alone), so ``fit`` solves exactly
    :class:`PolyFit`'s system without building it again per trial, and ``predict`` is
    :class:`PolyFit`'s Horner scheme on the ``t`` column: the same coefficients, residuals
    and inliers.

    Parameters
    ----------
    degree : int, default=1
        Polynomial degree (``X`` has ``degree + 1`` columns).
    """

    def fit(self, X, y):
        self.coef_ = lstsq(X, y)
        return self

    def predict(self, X):
        # t is column -2 (column -1 holds t**0 = 1); degree 0 has no t and is a constant
        return super().predict(X[:, -2:-1] if self.degree >= 1 else X)


class LinearFit(PolyFit):
    """Least squares ``y = X @ coef_`` (no intercept) for RANSAC on a given design matrix.

    Parameters
    ----------
    degree : int, default=1
        Inherited from :class:`PolyFit` and not used (the design matrix sets the terms).
    """

    def fit(self, X, y):
        self.coef_ = lstsq(X, y)
        return self

    def predict(self, X):
        return X @ self.coef_


# sklearn's RANSAC asks ``inspect.signature(estimator.fit)`` on every fit whether the
# estimator takes ``sample_weight`` (``has_fit_parameter``); a signature stored once as the
# function's ``__signature__`` (PEP 362, which ``inspect`` reads first) answers that without
# rebuilding it from the code object: about half of that check's cost.
for _estimator in (PolyFit, VanderFit, LinearFit):
    _estimator.fit.__signature__ = inspect.signature(_estimator.fit)
del _estimator
