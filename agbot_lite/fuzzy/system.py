"""A Mamdani fuzzy inference system: scikit-fuzzy underneath, explainable and vectorised.

The system is described by plain data (variables with membership functions, rules in the
MATLAB numeric form) so that it can be read from and written to a MATLAB ``.fis`` file
(:mod:`agbot_lite.fuzzy.fis`), turned into a ``skfuzzy.control.ControlSystem``, and
evaluated three ways:

``compute(inputs)``
    one crisp output, computed by scikit-fuzzy's ``ControlSystemSimulation`` (the
    reference);
``explain(inputs)``
    the same inference written out in NumPy, returning every intermediate: each term's
    degree of membership, each rule's firing strength, each output term's clipped set and
    the aggregated output set (scikit-fuzzy keeps these inside its simulation state);
``compute_many(arrays)``
    the NumPy inference on arrays of inputs at once (the fast path).

Mamdani inference with the thesis's choices (§7.4, eq. 7.10): a rule's firing strength is
the AND (min) or OR (max) of its antecedent degrees, NOT is ``1 - mu``, times the rule
weight; implication clips the consequent's set at that strength (min); the rules'
clipped sets are aggregated with max; the crisp output is the centroid of the aggregated
set, ``y* = integral(y mu(y) dy) / integral(mu(y) dy)``, over the output universe.

**No rule fired.**  When every rule has strength 0 the aggregated set is empty and the
centroid is undefined: the rule base does not cover that input (the thesis's system
leaves, for example, a box near the top of the image uncovered).  ``compute`` and
``compute_many`` take ``no_rule=`` to say what happens there (:data:`NO_RULE_CHOICES`):

``"warn"`` (default)
    NaN at those inputs and one :class:`NoRuleFiredWarning` per call, naming how many
    inputs fired no rule, the first few of them and how to choose another behaviour;
``"nan"``
    NaN, quietly: for callers that map the uncovered region on purpose (control surfaces);
``"raise"``
    :class:`NoRuleFiredError` (a ``ValueError``) naming the inputs; nothing is returned;
a finite number
    that number at those inputs, quietly (e.g. ``0.0`` for "no confidence"; MATLAB's
    ``evalfis`` uses the middle of the output range, with a warning).

Inputs where a rule fires are never touched: their outputs are the same bit for bit
under every choice.  ``explain`` applies no policy: its result says so itself
(``no_rule_fired`` is True, ``output`` is NaN, ``table()`` prints "no rule fired").
(scikit-fuzzy alone, in its default lenient mode, leaves the output out of its result
dict, so reading it raises a ``KeyError``; with ``lenient=False`` it raises
"The membership area is empty. Probably the rule system is too sparse.")

**Inputs outside a variable's range** raise ``ValueError`` naming the variable, unless
the system was built with ``out_of_range="clip"``, which clips to the range on purpose.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import reduce

import numpy as np

from agbot_lite.fuzzy.membership import MembershipFunction

AND_METHODS = ("min", "prod")
OR_METHODS = ("max", "probor")
#: Most samples of a variable's universe a :class:`FuzzySystem` takes (100 times the
#: default 1001; every term and rule output is an array of that many floats, and
#: ``points=10**9`` was accepted, to need gigabytes once sampled).
MAX_POINTS = 100_001

#: The named choices of ``no_rule=`` (a finite number is the fourth kind).
NO_RULE_CHOICES = ("warn", "nan", "raise")

#: How many of the inputs that fired no rule a warning or error message lists.
_NO_RULE_SHOWN = 3

_NO_RULE_HOW = (
    "pass no_rule='nan' to accept NaN there without this warning, no_rule=<number> "
    "(e.g. 0.0) to return that number instead, or no_rule='raise' to make it an error"
)


class NoRuleFiredWarning(UserWarning):
    """No rule fired for some inputs, so NaN was returned there (``no_rule="warn"``).

    Issued once per :meth:`FuzzySystem.compute` / :meth:`FuzzySystem.compute_many` call,
    whatever the number of such inputs; the message names the system, the output, how
    many inputs fired no rule, the first few of them and the other ``no_rule`` choices.
    Silence it with ``no_rule="nan"`` (or a number), or with
    ``warnings.simplefilter("ignore", NoRuleFiredWarning)``.
    """


class NoRuleFiredError(ValueError):
    """No rule fired for some inputs and ``no_rule="raise"`` was asked.

    The message names the system, the output, how many inputs fired no rule and the
    first few of them.
    """


def check_no_rule(no_rule: object) -> str | float:
    """Validate a ``no_rule=`` value: one of :data:`NO_RULE_CHOICES` or a finite number.

    Parameters
    ----------
    no_rule : {"warn", "nan", "raise"} or float
        The value to check.

    Returns
    -------
    str or float
        The choice, a number as a float.

    Raises
    ------
    ValueError
        Anything else (an unknown string, a bool, NaN, infinity, a non-number).
    """
    if isinstance(no_rule, str):
        if no_rule in NO_RULE_CHOICES:
            return no_rule
    elif isinstance(no_rule, (int, float, np.integer, np.floating)) and not isinstance(
        no_rule, (bool, np.bool_)
    ):
        value = float(no_rule)
        if math.isfinite(value):
            return value
        raise ValueError(
            f"no_rule must be a finite number when it is a number, got {no_rule!r}; "
            "use no_rule='nan' to get NaN where no rule fires"
        )
    raise ValueError(
        "no_rule must be 'warn', 'nan', 'raise' or a finite number (the output where no "
        f"rule fires), got {no_rule!r}"
    )


@dataclass(frozen=True)
class Variable:
    """An input or output variable: name, range ``(lo, hi)`` and its terms.

    Parameters
    ----------
    name : str
        Variable name (non-empty).
    range : tuple of float
        ``(lo, hi)``, finite, ``lo < hi``, in the variable's units.
    mfs : tuple of MembershipFunction
        Its terms (at least one, distinct names).

    Raises
    ------
    ValueError
        Empty name, a range that is not finite with lo < hi, no terms or repeated term
        names.
    TypeError
        A range that is not two numbers (a string, bools), or a term that is not a
        MembershipFunction.
    """

    name: str
    range: tuple[float, float]
    mfs: tuple[MembershipFunction, ...]

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"variable needs a non-empty name, got {self.name!r}")
        # "05" was read as the range (0, 5) and ("0", "10") parsed, silently
        if (isinstance(self.range, (str, bytes)) or not isinstance(self.range, Iterable)
                or len(tuple(self.range)) != 2 or any(
                    isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real)
                    for v in self.range)):
            raise TypeError(f"variable {self.name!r}: range must be two numbers (lo, hi), got "
                            f"{self.range!r}")
        lo, hi = (float(v) for v in self.range)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(
                f"variable {self.name!r}: range must be finite with lo < hi, got {self.range}"
            )
        object.__setattr__(self, "range", (lo, hi))
        object.__setattr__(self, "mfs", tuple(self.mfs))
        if not self.mfs:
            raise ValueError(f"variable {self.name!r} has no membership functions")
        for mf in self.mfs:  # (a string was an AttributeError on .name)
            if not isinstance(mf, MembershipFunction):
                raise TypeError(f"variable {self.name!r}: mfs must be MembershipFunction "
                                f"objects, got {mf!r}")
        names = [mf.name for mf in self.mfs]
        if len(set(names)) != len(names):
            raise ValueError(f"variable {self.name!r}: term names repeat: {names}")

    @property
    def term_names(self) -> list[str]:
        return [mf.name for mf in self.mfs]

    def term(self, name: str) -> MembershipFunction:
        """The membership function called ``name``."""
        for mf in self.mfs:
            if mf.name == name:
                return mf
        raise KeyError(f"variable {self.name!r} has no term {name!r}; terms: {self.term_names}")

    def universe(self, points: int | None = None) -> np.ndarray:
        """Evenly spaced values covering the range, shape (points,).

        ``points=None`` picks the sample count automatically: for a range of integer
        width W, ``k W + 1`` samples with the smallest k giving at least 1001, so integer
        (and half-integer) breakpoints such as a triangle's peak fall exactly on a sample;
        otherwise 1001.

        Parameters
        ----------
        points : int or None, default=None
            Samples, a whole number in ``[2, MAX_POINTS]`` (the range's two ends at least;
            :data:`MAX_POINTS` is 100001, as for :class:`FuzzySystem`), or None.

        Returns
        -------
        numpy.ndarray
            ``(points,)`` from ``lo`` to ``hi``.

        Raises
        ------
        ValueError
            ``points`` not a whole number (a bool, a string, 2.5, NaN) or outside
            ``[2, MAX_POINTS]`` (0 gave an empty universe, 1 only ``lo``, 2.5 was cut to 2,
            ``10**9`` asked for 8 GB, a negative count was numpy's "must be non-negative").
        """
        lo, hi = self.range
        if points is not None:
            if isinstance(points, (bool, np.bool_)) or not isinstance(
                    points, (int, np.integer, float, np.floating)) or not np.isfinite(points) \
                    or int(points) != points:
                raise ValueError(f"variable {self.name!r}: points must be an integer number of "
                                 f"samples, got {points!r}")
            if points < 2:
                raise ValueError(f"variable {self.name!r}: points must be >= 2 (the range's "
                                 f"two ends), got {points!r}")
            if points > MAX_POINTS:
                raise ValueError(f"variable {self.name!r}: points must be at most MAX_POINTS = "
                                 f"{MAX_POINTS} samples, got {points!r}")
        if points is None:
            width = hi - lo
            if float(width).is_integer() and float(lo).is_integer():
                points = int(width) * int(np.ceil(1000 / width)) + 1
            else:
                points = 1001
        return np.linspace(lo, hi, int(points))

    def replace_term(self, name: str, *params: float) -> Variable:
        """A copy with term ``name`` given new parameters (same type)."""
        self.term(name)
        mfs = tuple(mf.with_params(*params) if mf.name == name else mf for mf in self.mfs)
        return Variable(self.name, self.range, mfs)


def _rule_entries(values, what: str) -> tuple[int, ...]:
    """A rule's antecedents or consequents as ints: integers (or integral floats) only."""
    # int() truncated 1.7 to the term 1 and read "12" as (1, 2), silently
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise TypeError(f"rule {what} must be a sequence of integer term indices, got {values!r}")
    values = tuple(values)
    for v in values:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) \
                or not float(v).is_integer():
            raise TypeError(f"rule {what} must be integer term indices, got {v!r} in {values}")
    return tuple(int(v) for v in values)


@dataclass(frozen=True)
class Rule:
    """One rule in MATLAB's numeric form.

    ``antecedents``: one entry per input, the 1-based term index, 0 = "any" (the input
    does not take part), negative = NOT that term.  ``consequents``: one entry per output,
    1-based term index or 0 (the rule does not touch that output).  ``weight`` in [0, 1]
    scales the firing strength; ``connective`` joins the antecedents: "and" or "or".

    Parameters
    ----------
    antecedents : tuple of int
        One entry per input (see above).
    consequents : tuple of int
        One entry per output, >= 0, not all 0.
    weight : float, default=1.0
        In [0, 1].
    connective : {"and", "or"}, default="and"
        How the antecedents are joined.

    Raises
    ------
    ValueError
        Bad connective or weight, no antecedent, no consequent, a negated consequent.
    TypeError
        Antecedents or consequents that are not integers, a weight that is not a number.
    """

    antecedents: tuple[int, ...]
    consequents: tuple[int, ...]
    weight: float = 1.0
    connective: str = "and"

    def __post_init__(self) -> None:
        object.__setattr__(self, "antecedents", _rule_entries(self.antecedents, "antecedents"))
        object.__setattr__(self, "consequents", _rule_entries(self.consequents, "consequents"))
        if isinstance(self.weight, (bool, np.bool_)) or not isinstance(self.weight, numbers.Real):
            raise TypeError(f"rule weight must be a number in [0, 1], got {self.weight!r}")
        object.__setattr__(self, "weight", float(self.weight))
        if self.connective not in ("and", "or"):
            raise ValueError(f"rule connective must be 'and' or 'or', got {self.connective!r}")
        if not 0.0 <= self.weight <= 1.0:
            raise ValueError(f"rule weight must be in [0, 1], got {self.weight}")
        if all(a == 0 for a in self.antecedents):
            raise ValueError("a rule needs at least one antecedent (all entries are 0 = any)")
        if all(c == 0 for c in self.consequents):
            raise ValueError("a rule needs at least one consequent (all entries are 0)")
        if any(c < 0 for c in self.consequents):
            raise ValueError(
                "negated consequents are not supported (scikit-fuzzy has no NOT on outputs), "
                f"got {self.consequents}"
            )


@dataclass(frozen=True)
class RuleFiring:
    """How strongly one rule fired: 1-based ``index``, readable ``text``, ``strength``.

    Parameters
    ----------
    index : int
        1-based rule number.
    text : str
        The rule as text.
    strength : float
        Firing strength in [0, 1] after the weight.
    consequent : str
        Name of the output term it clips (``"-"`` when it does not touch the output).
    """

    index: int
    text: str
    strength: float
    consequent: str


@dataclass(frozen=True)
class FuzzyExplanation:
    """Every intermediate of one Mamdani inference (see :meth:`FuzzySystem.explain`).

    ``memberships[input][term]`` degree in [0, 1]; ``rule_strengths`` (R,) firing strength
    of each rule after its weight; ``term_activation[term]`` the clip height of each output
    term (max over its rules); ``universe`` (U,) output values; ``term_sets[term]`` (U,) the
    clipped output sets; ``aggregated`` (U,) their max; ``output`` the centroid (NaN when
    no rule fired).

    Parameters
    ----------
    inputs : dict of str to float
        The input values used (after clipping).
    output_name : str
        The explained output variable.
    memberships : dict of str to dict of str to float
        ``memberships[input][term]``.
    rule_strengths : numpy.ndarray
        ``(R,)``.
    rule_texts : tuple of str
        ``R`` rule descriptions.
    rule_consequents : tuple of str
        ``R`` output term names (``"-"`` for rules not touching the output).
    term_activation : dict of str to float
        Clip height of each output term.
    universe : numpy.ndarray
        ``(U,)`` output values.
    term_sets : dict of str to numpy.ndarray
        ``(U,)`` clipped set of each output term.
    aggregated : numpy.ndarray
        ``(U,)`` their max.
    output : float
        The centroid (NaN when no rule fired).
    clipped : dict of str to int, default={}
        Number of values clipped to the range, per input that had any
        (``out_of_range="clip"``).
    """

    inputs: dict[str, float]
    output_name: str
    memberships: dict[str, dict[str, float]]
    rule_strengths: np.ndarray
    rule_texts: tuple[str, ...]
    rule_consequents: tuple[str, ...]
    term_activation: dict[str, float]
    universe: np.ndarray
    term_sets: dict[str, np.ndarray]
    aggregated: np.ndarray
    output: float
    clipped: dict[str, int] = field(default_factory=dict)

    @property
    def no_rule_fired(self) -> bool:
        """True when every rule had strength 0, so the output is NaN.

        ``explain`` applies no ``no_rule`` policy (it neither warns nor raises): check this
        flag before using :attr:`output`.
        """
        return not bool(np.any(self.rule_strengths > 0))

    @property
    def fired(self) -> list[RuleFiring]:
        """Rules with non-zero strength, strongest first."""
        order = np.argsort(-self.rule_strengths, kind="stable")
        return [
            RuleFiring(
                int(k) + 1,
                self.rule_texts[k],
                float(self.rule_strengths[k]),
                self.rule_consequents[k],
            )
            for k in order
            if self.rule_strengths[k] > 0
        ]

    def table(self, all_rules: bool = False, digits: int = 3) -> str:
        """The rule table with strengths, as text (only fired rules unless ``all_rules``)."""
        lines = [f"{'rule':>4}  {'strength':>8}  description"]
        for k, text in enumerate(self.rule_texts):
            s = float(self.rule_strengths[k])
            if all_rules or s > 0:
                lines.append(f"R{k + 1:<3d}  {s:8.{digits}f}  {text}")
        if self.no_rule_fired:
            lines.append(f"no rule fired: {self.output_name} is undefined (NaN)")
        else:
            lines.append(f"{self.output_name} = {self.output:.{max(digits - 2, 1)}f}")
        return "\n".join(lines)


def _compute_quietly(simulation) -> None:
    """``simulation.compute()`` without scikit-fuzzy 0.5's numpy >= 2.4 DeprecationWarning.

    Its defuzzification calls ``np.maximum(a, b, out)`` with ``out`` positional, which numpy
    2.4 deprecates but still computes the same way; the warning is not the caller's to fix.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Passing more than 2 positional arguments",
                                category=DeprecationWarning)
        simulation.compute()


def _centroid_rows(universe: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Exact centroid of the piecewise-linear sets ``y`` (N, U) on ``universe`` (U,).

    Each segment between two samples is a trapezoid: area ``dx (y1 + y2) / 2`` and first
    moment ``dx (x1 (2 y1 + y2) + x2 (y1 + 2 y2)) / 6``.  Rows with zero area give NaN.
    """
    x1, x2 = universe[:-1], universe[1:]
    dx = x2 - x1
    area = y[:, :-1] @ (dx / 2) + y[:, 1:] @ (dx / 2)
    moment = y[:, :-1] @ (dx * (2 * x1 + x2) / 6) + y[:, 1:] @ (dx * (x1 + 2 * x2) / 6)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = moment / area
    out[area <= 0] = np.nan
    return out


class FuzzySystem:
    """A Mamdani fuzzy inference system.

    Parameters
    ----------
    name : str
        Name of the system (the ``.fis`` ``Name``).
    inputs, outputs : sequence of Variable
        The variables, in ``.fis`` order (at least one each, distinct names).
    rules : sequence of Rule
        At least one rule; each has one antecedent entry per input and one consequent entry
        per output.
    and_method : {"min", "prod"}, default="min"
        The AND of the antecedents.
    or_method : {"max", "probor"}, default="max"
        The OR of the antecedents.  Implication is min, aggregation max, defuzzification
        centroid (what scikit-fuzzy's control module does).
    points : int or None, default=None
        Samples of every variable's universe (in ``[11, MAX_POINTS]``, :data:`MAX_POINTS`
        is 100001; the output set is integrated on it;
        input terms are sampled on it, as scikit-fuzzy does).  None chooses at least 1001
        per variable so that integer breakpoints fall on samples (see
        :meth:`Variable.universe`).
    out_of_range : {"error", "clip"}, default="error"
        ``"error"``: an input outside its variable's range raises ``ValueError``;
        ``"clip"``: such inputs are clipped to the range (recorded in ``explain``'s result).

    Raises
    ------
    ValueError
        An inconsistent system (no variable or rule, repeated names, rules that do not
        match the variables, unknown methods, ``points`` outside ``[11, MAX_POINTS]``).
    """

    def __init__(
        self,
        name: str,
        inputs: Sequence[Variable],
        outputs: Sequence[Variable],
        rules: Sequence[Rule],
        *,
        and_method: str = "min",
        or_method: str = "max",
        points: int | None = None,
        out_of_range: str = "error",
    ) -> None:
        self.name = str(name)
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        self.rules = tuple(rules)
        self.and_method = and_method
        self.or_method = or_method
        if points is not None and (isinstance(points, bool) or not isinstance(
                points, (int, np.integer, float, np.floating)) or not np.isfinite(points)
                or int(points) != points):
            # int(10.5) truncated silently and int(nan) failed without naming the argument
            raise ValueError(f"points must be an integer number of samples, got {points!r}")
        self.points = None if points is None else int(points)
        self.out_of_range = out_of_range
        self._ctrl = None
        self._validate()

    # ------------------------------------------------------------------ structure
    def _validate(self) -> None:
        if not self.inputs or not self.outputs:
            raise ValueError("a fuzzy system needs at least one input and one output")
        if not self.rules:
            raise ValueError(
                "a fuzzy system needs at least one rule (its output would be undefined)"
            )
        names = [v.name for v in self.inputs + self.outputs]
        if len(set(names)) != len(names):
            raise ValueError(f"variable names repeat: {names}")
        if self.and_method not in AND_METHODS:
            raise ValueError(f"and_method must be one of {AND_METHODS}, got {self.and_method!r}")
        if self.or_method not in OR_METHODS:
            raise ValueError(f"or_method must be one of {OR_METHODS}, got {self.or_method!r}")
        if self.out_of_range not in ("error", "clip"):
            raise ValueError(f"out_of_range must be 'error' or 'clip', got {self.out_of_range!r}")
        if self.points is not None and self.points < 11:
            raise ValueError(f"points must be >= 11, got {self.points}")
        if self.points is not None and self.points > MAX_POINTS:
            raise ValueError(f"points must be at most MAX_POINTS = {MAX_POINTS} samples, got "
                             f"{self.points}")
        for k, rule in enumerate(self.rules, start=1):
            if len(rule.antecedents) != len(self.inputs):
                raise ValueError(
                    f"rule {k}: {len(rule.antecedents)} antecedent entries for "
                    f"{len(self.inputs)} inputs"
                )
            if len(rule.consequents) != len(self.outputs):
                raise ValueError(
                    f"rule {k}: {len(rule.consequents)} consequent entries for "
                    f"{len(self.outputs)} outputs"
                )
            for var, a in zip(self.inputs, rule.antecedents, strict=False):
                if abs(a) > len(var.mfs):
                    raise ValueError(
                        f"rule {k}: input {var.name!r} has {len(var.mfs)} terms, rule uses {a}"
                    )
            for var, c in zip(self.outputs, rule.consequents, strict=False):
                if c > len(var.mfs):
                    raise ValueError(
                        f"rule {k}: output {var.name!r} has {len(var.mfs)} terms, rule uses {c}"
                    )

    @property
    def input_names(self) -> list[str]:
        return [v.name for v in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return [v.name for v in self.outputs]

    def variable(self, name: str) -> Variable:
        """The input or output variable called ``name``."""
        for var in self.inputs + self.outputs:
            if var.name == name:
                return var
        raise KeyError(
            f"no variable {name!r}; inputs {self.input_names}, outputs {self.output_names}"
        )

    def spec(self) -> tuple:
        """Everything that defines the system, as a hashable tuple (used for ``==``)."""
        return (
            self.name,
            self.inputs,
            self.outputs,
            self.rules,
            self.and_method,
            self.or_method,
            self.points,
            self.out_of_range,
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FuzzySystem) and self.spec() == other.spec()

    def __hash__(self) -> int:
        return hash(self.spec())

    def __repr__(self) -> str:
        return (
            f"FuzzySystem({self.name!r}, inputs={self.input_names}, "
            f"outputs={self.output_names}, rules={len(self.rules)})"
        )

    def replace(self, **changes) -> FuzzySystem:
        """A copy with some constructor arguments changed."""
        args = dict(
            name=self.name,
            inputs=self.inputs,
            outputs=self.outputs,
            rules=self.rules,
            and_method=self.and_method,
            or_method=self.or_method,
            points=self.points,
            out_of_range=self.out_of_range,
        )
        args.update(changes)
        return FuzzySystem(**args)

    def with_term(self, variable: str, term: str, *params: float) -> FuzzySystem:
        """A copy in which ``variable``'s term ``term`` has new parameters (MATLAB order)."""
        self.variable(variable)
        inputs = tuple(
            v.replace_term(term, *params) if v.name == variable else v for v in self.inputs
        )
        outputs = tuple(
            v.replace_term(term, *params) if v.name == variable else v for v in self.outputs
        )
        return self.replace(inputs=inputs, outputs=outputs)

    def rule_text(self, index: int) -> str:
        """Rule ``index`` (1-based) in words: ``IF (A is x) and (B is not y) THEN (C is z)``."""
        n = len(self.rules)
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)) \
                or not 1 <= index <= n:  # 0 was the last rule (Python's index -1), silently
            raise ValueError(f"rule index must be an integer from 1 to {n} (1-based), "
                             f"got {index!r}")
        rule = self.rules[index - 1]
        parts = []
        for var, a in zip(self.inputs, rule.antecedents, strict=False):
            if a != 0:
                term = var.mfs[abs(a) - 1].name
                parts.append(f"({var.name} is {'not ' if a < 0 else ''}{term})")
        then = [
            f"({var.name} is {var.mfs[c - 1].name})"
            for var, c in zip(self.outputs, rule.consequents, strict=False)
            if c > 0
        ]
        text = f"IF {f' {rule.connective} '.join(parts)} THEN {' and '.join(then)}"
        return text + (f" (weight {rule.weight:g})" if rule.weight != 1.0 else "")

    # ------------------------------------------------------------------ inputs
    def check_inputs(
        self, inputs: Mapping[str, object]
    ) -> tuple[dict[str, np.ndarray], dict[str, int]]:
        """Validate input values by name; return ``(arrays, n_clipped)``.

        Raises ``KeyError`` for missing or unknown names, ``TypeError`` for strings or bools,
        ``ValueError`` for non-finite values or values outside a variable's range (unless
        ``out_of_range="clip"``).
        """
        if not isinstance(inputs, Mapping):
            raise TypeError(
                f"inputs must be a dict keyed by input name, got {type(inputs).__name__}"
            )
        missing = [n for n in self.input_names if n not in inputs]
        unknown = [n for n in inputs if n not in self.input_names]
        if missing or unknown:
            raise KeyError(
                f"inputs must be exactly {self.input_names}; missing {missing}, unknown {unknown}"
            )
        arrays = {}
        clipped = {}
        shapes = []
        for var in self.inputs:
            value = np.asarray(inputs[var.name])
            # '545' was parsed and True read as 1, silently; None was 'has non-finite values'
            if value.dtype.kind in "bUScO":
                raise TypeError(f"input {var.name!r} must be numbers, got {inputs[var.name]!r}")
            value = np.asarray(value, dtype=np.float64)
            if not np.all(np.isfinite(value)):
                raise ValueError(f"input {var.name!r} has non-finite values")
            lo, hi = var.range
            outside = (value < lo) | (value > hi)
            if np.any(outside):
                if self.out_of_range == "error":
                    bad = value[outside].ravel()[0]
                    raise ValueError(
                        f"input {var.name!r} = {bad:g} is outside its range [{lo:g}, {hi:g}] "
                        f"({int(outside.sum())} value(s)); build the system with "
                        "out_of_range='clip' to clip instead"
                    )
                value = np.clip(value, lo, hi)
            clipped[var.name] = int(outside.sum())
            arrays[var.name] = value
            shapes.append(value.shape)
        try:
            shape = np.broadcast_shapes(*shapes)
        except ValueError as error:
            raise ValueError(f"input arrays do not broadcast together: shapes {shapes}") from error
        arrays = {k: np.broadcast_to(v, shape) for k, v in arrays.items()}
        return arrays, clipped

    # ------------------------------------------------------------------ numpy inference
    def _output_index(self, output: str | None) -> int:
        if output is None:
            if len(self.outputs) != 1:
                raise ValueError(f"system has outputs {self.output_names}; say which one")
            return 0
        if output in self.input_names:  # was "'RightCam_y' is not in list"
            raise KeyError(f"{output!r} is an input, not an output; outputs {self.output_names}")
        return self.output_names.index(self.variable(output).name)

    def _strengths(self, arrays: Mapping[str, np.ndarray]) -> tuple[np.ndarray, dict]:
        """Rule strengths (R, N) and input memberships {input: (K, N)} for flat arrays."""
        # Like scikit-fuzzy, a term's degree is read off the term sampled on the universe
        # (linear interpolation), so both paths see exactly the same input degrees.
        mu = {}
        for var in self.inputs:
            universe = var.universe(self.points)
            mu[var.name] = np.stack(
                [np.interp(arrays[var.name], universe, mf(universe)) for mf in var.mfs]
            )
        n = next(iter(arrays.values())).shape[0]
        strengths = np.empty((len(self.rules), n))
        for r, rule in enumerate(self.rules):
            degrees = []
            for var, a in zip(self.inputs, rule.antecedents, strict=False):
                if a == 0:
                    continue
                m = mu[var.name][abs(a) - 1]
                degrees.append(1.0 - m if a < 0 else m)
            if rule.connective == "and":
                combine = np.minimum if self.and_method == "min" else np.multiply
            else:
                combine = np.maximum if self.or_method == "max" else (lambda p, q: p + q - p * q)
            strengths[r] = reduce(combine, degrees) * rule.weight
        return strengths, mu

    def _activations(self, strengths: np.ndarray, o: int) -> np.ndarray:
        """Clip height of each term of output ``o``: (K, N), max over the term's rules."""
        var = self.outputs[o]
        act = np.zeros((len(var.mfs), strengths.shape[1]))
        for r, rule in enumerate(self.rules):
            c = rule.consequents[o]
            if c > 0:
                np.maximum(act[c - 1], strengths[r], out=act[c - 1])
        return act

    def _no_rule(
        self,
        out: np.ndarray,
        flat: Mapping[str, np.ndarray],
        shape: tuple[int, ...],
        name: str,
        policy: str | float,
    ) -> np.ndarray:
        """Apply the ``no_rule`` policy to ``out`` (N,) in place where it is NaN.

        ``flat`` holds the (N,) inputs, ``shape`` the caller's shape (for the indices
        named in the message).  Elements where a rule fired are left alone.
        """
        empty = np.isnan(out)
        count = int(empty.sum())
        if count == 0 or policy == "nan":
            return out
        if not isinstance(policy, str):
            out[empty] = policy
            return out
        where = np.flatnonzero(empty)[:_NO_RULE_SHOWN]
        shown = []
        for k in where:
            values = ", ".join(f"{v}={flat[v][k]:g}" for v in self.input_names)
            if shape:
                index = np.unravel_index(int(k), shape)
                at = int(index[0]) if len(shape) == 1 else tuple(int(i) for i in index)
                values += f" (index {at})"
            shown.append(values)
        listed = "; ".join(shown) + ("; ..." if count > len(shown) else "")
        total = int(np.prod(shape)) if shape else 1
        head = (
            f"{self.name}: no rule fired for {count} of {total} inputs ({listed})"
            if shape
            else f"{self.name}: no rule fired for {listed}"
        )
        there = " there" if shape else ""
        if policy == "raise":
            raise NoRuleFiredError(
                f"{head}, so {name} is undefined{there} (no_rule='raise'); pass "
                f"no_rule='nan' or no_rule=<number> to get NaN or that number{there} instead"
            )
        warnings.warn(
            f"{head}, so {name} is undefined{there} and NaN was returned; {_NO_RULE_HOW}",
            NoRuleFiredWarning,
            stacklevel=3,
        )
        return out

    def compute_many(
        self,
        arrays: Mapping[str, object],
        output: str | None = None,
        *,
        chunk: int = 4096,
        no_rule: str | float = "warn",
    ) -> np.ndarray:
        """Vectorised Mamdani inference for arrays of inputs (NumPy; same maths as skfuzzy).

        Membership functions are those of :mod:`agbot_lite.fuzzy.membership`
        (scikit-fuzzy's), sampled on the same ``points``-sample universes scikit-fuzzy uses;
        input degrees are interpolated on them as scikit-fuzzy does; the centroid is the
        exact centroid of the piecewise-linear aggregated set on the output universe
        (scikit-fuzzy adds the points where the clip lines cross the sets; the difference
        is a few hundredths of a point with 1001 samples).

        Parameters
        ----------
        arrays : mapping of str to array-like
            Every input name to an array; all broadcastable to one shape S.
        output : str or None, default=None
            The output variable; None for a system's only output.
        chunk : int, default=4096
            Inputs per block of the centroid computation (memory, not results).
        no_rule : {"warn", "nan", "raise"} or float, default="warn"
            What the output is where no rule fired, element by element (see the module
            docstring): ``"warn"`` NaN there and one :class:`NoRuleFiredWarning` for the
            call; ``"nan"`` NaN quietly; ``"raise"`` :class:`NoRuleFiredError` if any
            element fired no rule; a finite number: that number there, quietly.

        Returns
        -------
        numpy.ndarray
            The crisp output, shape S (float64).

        Raises
        ------
        ValueError
            Bad ``chunk`` or ``no_rule``, inputs out of range or not finite (see
            :meth:`check_inputs`); :class:`NoRuleFiredError` with ``no_rule="raise"``.
        KeyError
            Missing or unknown input names, an unknown ``output``.
        TypeError
            Inputs that are strings or bools.
        """
        if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
            raise ValueError(f"chunk must be an integer >= 1 (inputs per block), got {chunk!r}")
        policy = check_no_rule(no_rule)
        checked, _ = self.check_inputs(arrays)
        shape = next(iter(checked.values())).shape
        flat = {k: np.ascontiguousarray(v).ravel() for k, v in checked.items()}
        o = self._output_index(output)
        var = self.outputs[o]
        universe = var.universe(self.points)
        sets = np.stack([mf(universe) for mf in var.mfs])  # (K, U)
        strengths, _ = self._strengths(flat)
        act = self._activations(strengths, o)  # (K, N)
        n = act.shape[1]
        out = np.empty(n)
        for start in range(0, n, chunk):
            stop = min(start + chunk, n)
            agg = np.minimum(act[0, start:stop, None], sets[0][None, :])
            for k in range(1, len(sets)):
                np.maximum(agg, np.minimum(act[k, start:stop, None], sets[k][None, :]), out=agg)
            out[start:stop] = _centroid_rows(universe, agg)
        return self._no_rule(out, flat, shape, var.name, policy).reshape(shape)

    def explain(self, inputs: Mapping[str, float], output: str | None = None) -> FuzzyExplanation:
        """One inference with every intermediate (memberships, rule strengths, output sets).

        No ``no_rule`` policy applies here: when no rule fired the result says so itself
        (``no_rule_fired`` True, ``output`` NaN, ``table()`` prints "no rule fired"), and
        nothing warns or raises, so figures and tables can show that case.

        Parameters
        ----------
        inputs : mapping of str to float
            One value per input name.
        output : str or None, default=None
            The output variable; None for a system's only output.

        Returns
        -------
        FuzzyExplanation
            Every intermediate of the inference.

        Raises
        ------
        ValueError
            Arrays instead of single values, inputs out of range or not finite.
        KeyError
            Missing or unknown input names, an unknown ``output``.
        TypeError
            Inputs that are strings or bools.
        """
        checked, clipped = self.check_inputs(inputs)
        if any(v.ndim != 0 for v in checked.values()):
            raise ValueError("explain takes one value per input; use compute_many for arrays")
        flat = {k: v.reshape(1) for k, v in checked.items()}
        o = self._output_index(output)
        var = self.outputs[o]
        strengths, mu = self._strengths(flat)
        act = self._activations(strengths, o)[:, 0]
        universe = var.universe(self.points)
        term_sets = {mf.name: np.minimum(act[k], mf(universe)) for k, mf in enumerate(var.mfs)}
        aggregated = np.max(np.stack(list(term_sets.values())), axis=0)
        value = float(_centroid_rows(universe, aggregated[None, :])[0])
        consequent_names = tuple(
            var.mfs[rule.consequents[o] - 1].name if rule.consequents[o] > 0 else "-"
            for rule in self.rules
        )
        return FuzzyExplanation(
            inputs={k: float(v[0]) for k, v in flat.items()},
            output_name=var.name,
            memberships={
                v.name: {mf.name: float(mu[v.name][k, 0]) for k, mf in enumerate(v.mfs)}
                for v in self.inputs
            },
            rule_strengths=strengths[:, 0].copy(),
            rule_texts=tuple(self.rule_text(k) for k in range(1, len(self.rules) + 1)),
            rule_consequents=consequent_names,
            term_activation={mf.name: float(act[k]) for k, mf in enumerate(var.mfs)},
            universe=universe,
            term_sets=term_sets,
            aggregated=aggregated,
            output=value,
            clipped={k: n for k, n in clipped.items() if n},
        )

    # ------------------------------------------------------------------ scikit-fuzzy
    def to_skfuzzy(self):
        """The equivalent ``skfuzzy.control.ControlSystem`` (built once, then cached).

        Antecedents and consequents are sampled on ``points`` values of their ranges; rule
        weights become weighted consequents (``term % weight``), NOT becomes ``~term``.
        """
        if self._ctrl is not None:
            return self._ctrl
        import skfuzzy.control as ctrl

        antecedents = {}
        for var in self.inputs:
            ant = ctrl.Antecedent(var.universe(self.points), var.name)
            for mf in var.mfs:
                ant[mf.name] = mf(ant.universe)
            antecedents[var.name] = ant
        consequents = {}
        for var in self.outputs:
            con = ctrl.Consequent(var.universe(self.points), var.name, defuzzify_method="centroid")
            for mf in var.mfs:
                con[mf.name] = mf(con.universe)
            consequents[var.name] = con
        and_func = np.fmin if self.and_method == "min" else np.multiply
        or_func = np.fmax if self.or_method == "max" else (lambda p, q: p + q - p * q)
        rules = []
        for k, rule in enumerate(self.rules, start=1):
            terms = []
            for var, a in zip(self.inputs, rule.antecedents, strict=False):
                if a != 0:
                    term = antecedents[var.name][var.mfs[abs(a) - 1].name]
                    terms.append(~term if a < 0 else term)
            joined = reduce(
                (lambda p, q: p & q) if rule.connective == "and" else (lambda p, q: p | q), terms
            )
            outs = [
                consequents[var.name][var.mfs[c - 1].name] % float(rule.weight)
                for var, c in zip(self.outputs, rule.consequents, strict=False)
                if c > 0
            ]
            rules.append(
                ctrl.Rule(
                    joined,
                    outs if len(outs) > 1 else outs[0],
                    label=f"R{k}",
                    and_func=and_func,
                    or_func=or_func,
                )
            )
        self._ctrl = ctrl.ControlSystem(rules)
        return self._ctrl

    def simulation(self):
        """A fresh ``skfuzzy.control.ControlSystemSimulation`` of this system."""
        import skfuzzy.control as ctrl

        return ctrl.ControlSystemSimulation(self.to_skfuzzy(), clip_to_bounds=False, cache=False)

    def compute(
        self,
        inputs: Mapping[str, float],
        output: str | None = None,
        *,
        simulation=None,
        no_rule: str | float = "warn",
    ) -> float:
        """Crisp output for one set of inputs, by scikit-fuzzy's ``ControlSystemSimulation``.

        Parameters
        ----------
        inputs : mapping of str to float
            One value per input name.
        output : str or None, default=None
            The output variable; None for a system's only output.
        simulation : skfuzzy.control.ControlSystemSimulation or None, default=None
            One from :meth:`simulation`, to reuse in a loop; None makes a fresh one.
        no_rule : {"warn", "nan", "raise"} or float, default="warn"
            What is returned when no rule fired (see the module docstring): ``"warn"`` NaN
            and a :class:`NoRuleFiredWarning`; ``"nan"`` NaN quietly; ``"raise"``
            :class:`NoRuleFiredError`; a finite number: that number, quietly.

        Returns
        -------
        float
            The crisp output.

        Raises
        ------
        ValueError
            Arrays instead of single values, bad ``no_rule``, inputs out of range or not
            finite; :class:`NoRuleFiredError` with ``no_rule="raise"``.
        KeyError
            Missing or unknown input names, an unknown ``output``.
        TypeError
            Inputs that are strings or bools.
        """
        policy = check_no_rule(no_rule)
        checked, _ = self.check_inputs(inputs)
        if any(v.ndim != 0 for v in checked.values()):
            raise ValueError("compute takes one value per input; use compute_many for arrays")
        name = self.outputs[self._output_index(output)].name
        sim = simulation if simulation is not None else self.simulation()
        values = {k: float(v) for k, v in checked.items()}
        sim.inputs(values)
        _compute_quietly(sim)
        # scikit-fuzzy (lenient mode) leaves an output out when no rule gave it any mass.
        if name in sim.output:
            return float(sim.output[name])
        out = np.array([np.nan])
        flat = {k: np.array([v]) for k, v in values.items()}
        return float(self._no_rule(out, flat, (), name, policy)[0])

    def skfuzzy_rule_strengths(self, inputs: Mapping[str, float]) -> np.ndarray:
        """Each rule's firing strength as scikit-fuzzy computed it (R,), for cross-checks."""
        import skfuzzy.control as ctrl

        checked, _ = self.check_inputs(inputs)
        sim = ctrl.ControlSystemSimulation(self.to_skfuzzy(), clip_to_bounds=False, cache=True)
        sim.inputs({k: float(v) for k, v in checked.items()})
        _compute_quietly(sim)
        by_label = {
            rule.label: float(rule.aggregate_firing[sim]) * float(rule.consequent[0].weight)
            for rule in self.to_skfuzzy().rules
        }
        return np.array([by_label[f"R{k}"] for k in range(1, len(self.rules) + 1)])
