"""The thesis's printed numbers, in one place (M. N. Khan, PhD thesis, Purdue 2021).

Everything the package, its tests and its notebooks compare against the thesis is quoted
here once, cited by table, example or equation: the weed classes and cameras of chapter 6,
the classifier's precision and recall of table 6.8, and :data:`PRINTED`, the values
``agbot_lite.reproduce`` checks (used when ``../shared/reference/thesis_values.json`` is
not available).  Pure data: this module imports only the standard library.

Every table is read-only (a ``types.MappingProxyType``, lists as tuples, at every level):
an assignment such as ``PRINTED["table3_2"]["hough"] = 0.9`` in one notebook cell used to
change what every later comparison read as "the thesis", silently.  ``dict(...)`` copies
one level (the nested tables stay read-only: copy each one you edit the same way);
``copy.deepcopy`` and ``json.dumps`` need such a conversion first.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType


def _frozen(value):
    """``value`` read-only at every level: dicts as mapping proxies, lists as tuples."""
    if isinstance(value, Mapping):
        return MappingProxyType({key: _frozen(item) for key, item in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(item) for item in value)
    return value


#: The three weed species the thesis classifies (alphabetical; Θ of eq. 6.30).
SPECIES: tuple[str, ...] = ("cocklebur", "pigweed", "ragweed")

#: The three cameras of the thesis's rig (§6.7), left to right.
CAMERAS: tuple[str, ...] = ("left", "centre", "right")

#: Precision per class of the thesis's CNN (table 6.8, model 2).
TABLE_6_8_PRECISION: Mapping[str, float] = _frozen(
    {"cocklebur": 0.94, "pigweed": 0.94, "ragweed": 0.96})
#: Recall per class of the thesis's CNN (table 6.8, model 2).
TABLE_6_8_RECALL: Mapping[str, float] = _frozen(
    {"cocklebur": 1.0, "pigweed": 0.89, "ragweed": 0.94})

#: Printed values, cited by example / table / equation (``reproduce`` checks each).
PRINTED: Mapping[str, Mapping] = _frozen({
    "ex6_5": {"masses": {"a": 1 / 3, "b": 1 / 3, "c": 1 / 3},
              "printed": {"shannon": 1.585, "deng": 1.585, "proposed": 1.585}},
    "ex6_6": {"printed": {"shannon": 2.8074, "deng": 3.887, "proposed": 6.79}},
    "ex6_7": {
        "sensors": [{"A": 0.41, "B": 0.29, "C": 0.3}, {"A": 0.0, "B": 0.9, "C": 0.1},
                    {"A": 0.58, "B": 0.07, "AC": 0.35}, {"A": 0.55, "B": 0.1, "AC": 0.35},
                    {"A": 0.6, "B": 0.1, "AC": 0.3}],
        "d": [1.5449, 2.9284, 1.2311, 1.1761, 1.1944],
        "d_mean": 1.615,
        "entropies": [1.5664, 0.469, 1.3861, 1.513, 1.483],
        "weights": [0.2379, 0.0128, 0.2585, 0.2437, 0.2471],
        "modified": {"A": 0.5298, "B": 0.1477, "C": 0.0726, "AC": 0.2499},
        "fused": {"A": 0.9877, "B": 0.0002, "C": 0.0087, "AC": 0.0034},
        "m12": {"A": 0.00573, "B": 0.96906, "C": 0.02522},
        "murphy": {"A": 0.962, "B": 0.021, "C": 0.0138, "AC": 0.0032},
        "dempster": {"A": 0.0, "B": 0.8969, "C": 0.1031},
    },
    "ex6_8": {"steps": [{"A": 0.6, "B": 0.1, "C": 0.3}, {"A": 0.65, "B": 0.15, "C": 0.2},
                        {"A": 0.6, "B": 0.2, "C": 0.2}, {"A": 0.0, "B": 0.85, "C": 0.15},
                        {"A": 0.55, "B": 0.2, "C": 0.25}],
              "final_A": 0.987},
    "eq6_29": {"bpa": {"ragweed": 0.9024, "theta": 0.0976}},
    "eq5_6": {"ExG": 0.28, "ExGR": 0.34, "CIVE": 0.38},
    "eq5_10": {"kurtosis": (1.73, 2.07, 1.98), "skew": (0.37, 0.62, 0.34),
               "fig5_4_good": {"kurtosis": (1.59, 2.07, 1.98), "skew": (0.124, 0.62, 0.34)}},
    "table3_2": {"hough": 0.58, "sliding_window": 0.61, "cluster_least_squares": 0.7,
                 "carolif": 0.73, "tmgem": 0.75},
    "table3_3": {"hough": 2.02, "sliding_window": 2.88, "cluster_least_squares": 100.12,
                 "carolif": 108.52, "tmgem": 1750},
    "table4_6": {"end_to_end": 0.064, "vgg16_transfer": 0.266},
    "table7_1": {"least_squares": 1.621, "ransac": 1.715, "lmeds": 1.621, "prosac": 1.961},
    "fuzzy7": {"high": 88.6, "ok": 50.0, "low": 10.8},
})
