"""Light scikit-learn estimators for RANSAC (kept apart so importing the row detectors does
not import scikit-learn; :mod:`agbot_lite.rows.carolif` and :mod:`agbot_lite.rows.refine`
load this module when they fit)."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin


class PolyFit(RegressorMixin, BaseEstimator):
    """Least-squares polynomial ``y = polyval(coef_, X[:, 0])``, a light sklearn estimator.

    sklearn's RANSAC refits its estimator on every random minimal sample; with
    ``LinearRegression`` the per-call input checking costs ~1 ms, ten times the arithmetic.
    This estimator does the same least squares (``numpy.linalg.lstsq`` on a Vandermonde
    matrix) without the checks; ``RANSACRegressor`` still does all the consensus work.
    """

    def __init__(self, degree: int = 1):
        self.degree = degree

    def fit(self, X, y):
        self.coef_ = np.linalg.lstsq(np.vander(X[:, 0], self.degree + 1), y, rcond=None)[0]
        return self

    def predict(self, X):
        return np.polyval(self.coef_, X[:, 0])

    def score(self, X, y):
        residual = y - self.predict(X)
        total = float(((y - y.mean()) ** 2).sum())
        return 1.0 - float(residual @ residual) / max(total, 1e-12)


class LinearFit(PolyFit):
    """Least squares ``y = X @ coef_`` (no intercept) for RANSAC on a given design matrix."""

    def fit(self, X, y):
        self.coef_ = np.linalg.lstsq(X, y, rcond=None)[0]
        return self

    def predict(self, X):
        return X @ self.coef_
