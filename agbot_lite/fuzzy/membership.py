"""Membership functions by their MATLAB names, evaluated with scikit-fuzzy.

MATLAB's Fuzzy Logic Toolbox and scikit-fuzzy implement the same shapes but order some
parameters differently; this module is the one place that translates.  Every function
takes the parameters exactly as a MATLAB ``.fis`` file writes them:

=========  ==================  ==========================================================
type       MATLAB params       shape
=========  ==================  ==========================================================
trimf      [a b c]             triangle: 0 at a, 1 at b, 0 at c
trapmf     [a b c d]           trapezoid: 0 at a, 1 on [b, c], 0 at d
gaussmf    [sigma c]           exp(-(x - c)^2 / (2 sigma^2))
gauss2mf   [s1 c1 s2 c2]       left Gaussian (s1, c1), 1 between c1 and c2, right (s2, c2)
gbellmf    [a b c]             1 / (1 + |(x - c) / a|^(2b))
pimf       [a b c d]           spline pi: S-curve up from a to b, 1, Z-curve down c to d
sigmf      [a c]               1 / (1 + exp(-a (x - c)))
smf        [a b]               spline S-curve from 0 at a to 1 at b
zmf        [a b]               spline Z-curve from 1 at a to 0 at b
=========  ==================  ==========================================================

(scikit-fuzzy calls ``gaussmf(x, mean, sigma)`` and ``sigmf(x, b=centre, c=slope)``, the
reverse of MATLAB's order.)  Two shapes MATLAB accepts are refused at construction because
scikit-fuzzy cannot evaluate them: ``smf`` and ``pimf`` with ``a == b`` (its S-curve is
0/0 at ``x = a``) and ``gauss2mf`` with ``c1 > c2``.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np


def _skfuzzy():
    import skfuzzy

    return skfuzzy


def _trimf(x, p):
    return _skfuzzy().trimf(x, [p[0], p[1], p[2]])


def _trapmf(x, p):
    return _skfuzzy().trapmf(x, [p[0], p[1], p[2], p[3]])


def _gaussmf(x, p):
    return _skfuzzy().gaussmf(x, p[1], p[0])


def _gauss2mf(x, p):
    return _skfuzzy().gauss2mf(x, p[1], p[0], p[3], p[2])


def _gbellmf(x, p):
    return _skfuzzy().gbellmf(x, p[0], p[1], p[2])


def _pimf(x, p):
    # with c == d scikit-fuzzy's Z-half computes 0/0 at x = d, then overwrites it with 0:
    # the values are right, the RuntimeWarning is noise (zmf with a == b alike)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _skfuzzy().pimf(x, p[0], p[1], p[2], p[3])


def _sigmf(x, p):
    return _skfuzzy().sigmf(x, p[1], p[0])


def _smf(x, p):
    return _skfuzzy().smf(x, p[0], p[1])


def _zmf(x, p):
    with np.errstate(divide="ignore", invalid="ignore"):  # a == b: as in _pimf
        return _skfuzzy().zmf(x, p[0], p[1])


def _ordered(p: Sequence[float]) -> bool:
    return all(p[k] <= p[k + 1] for k in range(len(p) - 1))


#: MATLAB type name -> (number of parameters, evaluator, parameter check, check message).
MF_TYPES: dict[str, tuple[int, Callable, Callable[[Sequence[float]], bool], str]] = {
    "trimf": (3, _trimf, _ordered, "needs a <= b <= c"),
    "trapmf": (4, _trapmf, _ordered, "needs a <= b <= c <= d"),
    "gaussmf": (2, _gaussmf, lambda p: p[0] > 0, "needs sigma > 0"),
    # c1 > c2 failed at the first evaluation with scikit-fuzzy's bare AssertionError
    "gauss2mf": (4, _gauss2mf, lambda p: p[0] > 0 and p[2] > 0 and p[1] <= p[3],
                 "needs both sigmas > 0 and c1 <= c2 ([s1 c1 s2 c2])"),
    "gbellmf": (3, _gbellmf, lambda p: p[0] != 0, "needs a != 0"),
    # a == b is 0/0 = NaN at x = a in scikit-fuzzy's S-curve (smf too): NaN rule strengths
    "pimf": (4, _pimf, lambda p: p[0] < p[1] and _ordered(p), "needs a < b <= c <= d"),
    "sigmf": (2, _sigmf, lambda p: True, ""),
    "smf": (2, _smf, lambda p: p[0] < p[1], "needs a < b"),
    "zmf": (2, _zmf, lambda p: p[0] <= p[1], "needs a <= b"),
}


@dataclass(frozen=True)
class MembershipFunction:
    """One linguistic term: a name, a MATLAB type and its parameters (MATLAB order).

    Calling it evaluates the degree of membership, in [0, 1], at any array of x values
    (same shape out as in).

    Parameters
    ----------
    name : str
        The term's name (non-empty).
    kind : str
        MATLAB type name, a key of :data:`MF_TYPES` (``"trimf"``, ``"gaussmf"`` ...).
    params : tuple of float
        The type's parameters in MATLAB order (count and ordering checked, see the module
        docstring), in the variable's units.

    Raises
    ------
    ValueError
        Empty name, unknown type, wrong number of parameters, non-finite or badly ordered
        parameters.
    TypeError
        ``params`` not a sequence of numbers (a string, bools).
    """

    name: str
    kind: str
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"membership function needs a non-empty name, got {self.name!r}")
        if self.kind not in MF_TYPES:
            raise ValueError(
                f"membership function {self.name!r}: unknown type {self.kind!r}; "
                f"supported: {sorted(MF_TYPES)}"
            )
        # float() read '123' as (1, 2, 3), True as 1 and parsed numeric strings, silently
        raw = self.params
        if not isinstance(raw, (str, bytes)) and isinstance(raw, Iterable):
            raw = tuple(raw)
        if not isinstance(raw, tuple) or any(
                isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) for v in raw):
            raise TypeError(f"membership function {self.name!r}: params must be a sequence of "
                            f"numbers (MATLAB order), got {self.params!r}")
        params = tuple(float(v) for v in raw)
        object.__setattr__(self, "params", params)
        count, _, check, message = MF_TYPES[self.kind]
        if len(params) != count:
            raise ValueError(
                f"membership function {self.name!r}: {self.kind} takes {count} parameters, "
                f"got {len(params)}: {list(params)}"
            )
        if not all(np.isfinite(params)):
            raise ValueError(f"membership function {self.name!r}: parameters must be finite")
        if not check(params):
            raise ValueError(
                f"membership function {self.name!r}: {self.kind} {message}, got {list(params)}"
            )

    def __call__(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        flat = np.atleast_1d(x).ravel()
        y = np.asarray(MF_TYPES[self.kind][1](flat, self.params), dtype=np.float64)
        return y.reshape(x.shape)

    def with_params(self, *params: float) -> MembershipFunction:
        """A copy with new parameters (for widgets that move a triangle or a Gaussian)."""
        return MembershipFunction(self.name, self.kind, tuple(params))
