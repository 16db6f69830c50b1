"""Fuzzy confidence system (ch. 7): membership functions, inference, .fis import/export."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from agbot_lite.fuzzy import (
    FisFormatError,
    FuzzySystem,
    MembershipFunction,
    Rule,
    Variable,
    bb_fusion_system,
    read_fis,
    write_fis,
)
from agbot_lite.fuzzy.fis import fis_text

# scikit-fuzzy 0.5 calls np.maximum with three positional arguments (its own deprecation).
pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional:DeprecationWarning")


@pytest.fixture(scope="module")
def system():
    return bb_fusion_system()


def _grid(system, n=7):
    """A grid of inputs over every variable's range, flattened."""
    axes = [np.linspace(v.range[0], v.range[1], n) for v in system.inputs]
    mesh = np.meshgrid(*axes, indexing="ij")
    return {v.name: m.ravel() for v, m in zip(system.inputs, mesh, strict=False)}


def _thesis_grid():
    """Inputs around the terms' peaks, where rules fire (plus some where none fires)."""
    ys = np.array([150.0, 250, 330, 450, 545, 600])
    ious = np.array([0.0, 2, 5, 15, 25, 40])
    r, i, l_ = np.meshgrid(ys, ious, ys, indexing="ij")
    return {"RightCam_y": r.ravel(), "IoU_overlap": i.ravel(), "LeftCam_y": l_.ravel()}


# ---------------------------------------------------------------- membership functions
MATLAB_FORMULAS = {
    "trimf": (
        (2.0, 5.0, 9.0),
        lambda x, a, b, c: np.maximum(np.minimum((x - a) / (b - a), (c - x) / (c - b)), 0),
    ),
    "trapmf": (
        (1.0, 3.0, 6.0, 9.0),
        lambda x, a, b, c, d: np.clip(np.minimum((x - a) / (b - a), (d - x) / (d - c)), 0, 1),
    ),
    "gaussmf": ((1.5, 4.0), lambda x, s, c: np.exp(-((x - c) ** 2) / (2 * s**2))),
    "gbellmf": ((2.0, 3.0, 5.0), lambda x, a, b, c: 1 / (1 + np.abs((x - c) / a) ** (2 * b))),
    "sigmf": ((2.0, 5.0), lambda x, a, c: 1 / (1 + np.exp(-a * (x - c)))),
}


@pytest.mark.parametrize("kind", sorted(MATLAB_FORMULAS))
def test_membership_matches_matlab_definition(kind):
    params, formula = MATLAB_FORMULAS[kind]
    x = np.linspace(0, 10, 101)
    got = MembershipFunction("t", kind, params)(x)
    np.testing.assert_allclose(got, formula(x, *params), atol=1e-12)


def test_pimf_is_one_on_its_shoulders_and_zero_at_feet():
    mf = MembershipFunction("OK", "pimf", (29.1, 45.8, 52.5, 68))
    np.testing.assert_allclose(mf([29.1, 45.8, 50.0, 52.5, 68.0]), [0, 1, 1, 1, 0], atol=1e-12)
    assert 0.45 < float(mf((29.1 + 45.8) / 2)) < 0.55


@pytest.mark.parametrize(
    "kind,params,match",
    [
        ("trimf", (3, 2, 1), "a <= b"),
        ("gaussmf", (0, 1), "sigma"),
        ("trimf", (1, 2), "3 parameters"),
        ("blobmf", (1, 2), "unknown type"),
        # a == b was 0/0 = NaN at x = a: NaN rule strengths, reported as 'no rule fired'
        ("smf", (5, 5), r"smf needs a < b"),
        ("pimf", (1, 1, 5, 5), r"pimf needs a < b <= c <= d"),
        # accepted, then scikit-fuzzy's bare AssertionError at the first evaluation
        ("gauss2mf", (1, 6, 1, 3), r"c1 <= c2"),
    ],
)
def test_membership_bad_parameters_are_named(kind, params, match):
    with pytest.raises(ValueError, match=match):
        MembershipFunction("t", kind, params)


@pytest.mark.parametrize("rng, match", [
    ("05", "range must be two numbers"),  # was the range (0, 5)
    (("0", "10"), "range must be two numbers"),  # parsed
    ((False, True), "range must be two numbers"),  # read as (0, 1)
    ((0, 5, 10), "range must be two numbers"),  # 'too many values to unpack'
    (10, "range must be two numbers"),
])
def test_variable_range_must_be_two_numbers(rng, match):
    mf = MembershipFunction("lo", "trimf", (0, 0, 1))
    with pytest.raises(TypeError, match=f"variable 'x': {match}"):
        Variable("x", rng, (mf,))
    with pytest.raises(TypeError, match="variable 'x': mfs must be MembershipFunction"):
        Variable("x", (0, 1), ("lo",))
    assert Variable("x", np.array([0, 5]), (mf,)).range == (0.0, 5.0)


@pytest.mark.parametrize("params", ["123", (False, True, True), ("0", "5", "10"), 5.0])
def test_membership_parameters_must_be_numbers(params):
    """'123' was read as the parameters (1, 2, 3), bools as 0 and 1, numeric strings parsed;
    a single number was "'float' object is not iterable"."""
    with pytest.raises(TypeError, match="membership function 't': params must be"):
        MembershipFunction("t", "trimf", params)
    assert MembershipFunction("t", "trimf", np.array([0, 5, 10])).params == (0.0, 5.0, 10.0)


@pytest.mark.parametrize("make, match", [
    (lambda: Rule((1.7, 2), (1,)), "antecedents"),  # was the term 1, silently
    (lambda: Rule(("1", 2), (1,)), "antecedents"),
    (lambda: Rule("12", (1,)), "antecedents"),  # was (1, 2)
    (lambda: Rule((True, 2), (1,)), "antecedents"),
    (lambda: Rule(1, (1,)), "antecedents"),  # "'int' object is not iterable"
    (lambda: Rule((1, 2), (2.5,)), "consequents"),
    (lambda: Rule((1, 2), (1,), "0.5"), "weight"),  # parsed silently
    (lambda: Rule((1, 2), (1,), True), "weight"),
])
def test_rule_entries_must_be_integers_and_the_weight_a_number(make, match):
    with pytest.raises(TypeError, match=f"rule {match} must be"):
        make()
    assert Rule((np.int64(1), 2.0), (1,), np.float32(0.5)).antecedents == (1, 2)


def test_degenerate_but_valid_shapes_have_no_nan_and_no_warning():
    """zmf with a == b and pimf with c == d gave the right values with two RuntimeWarnings
    from scikit-fuzzy's 0/0, which it overwrites."""
    x = np.linspace(0, 10, 101)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for kind, params in [("zmf", (5, 5)), ("pimf", (1, 4, 5, 5)), ("trimf", (2, 2, 2)),
                             ("trapmf", (1, 1, 5, 5)), ("gauss2mf", (1, 4, 1, 4))]:
            y = MembershipFunction("t", kind, params)(x)
            assert np.all((y >= 0) & (y <= 1)), kind
    assert MembershipFunction("t", "zmf", (5, 5))(np.array([4.9, 5.0, 5.1])).tolist() == [1, 0, 0]


# ---------------------------------------------------------------- inference
def test_compute_many_equals_skfuzzy_on_a_grid(system):
    grid = _thesis_grid()
    fast = system.compute_many(grid, no_rule="nan")
    sim = system.simulation()
    slow = np.array(
        [
            system.compute({k: v[i] for k, v in grid.items()}, simulation=sim, no_rule="nan")
            for i in range(fast.size)
        ]
    )
    assert np.array_equal(np.isnan(fast), np.isnan(slow))
    ok = ~np.isnan(slow)
    assert ok.sum() > 0.5 * ok.size  # the grid is mostly where rules fire
    assert np.max(np.abs(fast[ok] - slow[ok])) < 0.5


def test_compute_many_equals_skfuzzy_on_random_inputs(system):
    rng = np.random.default_rng(1)
    inputs = {v.name: rng.uniform(*v.range, 200) for v in system.inputs}
    fast = system.compute_many(inputs, no_rule="nan")
    sim = system.simulation()
    for i in range(200):
        slow = system.compute({k: v[i] for k, v in inputs.items()}, simulation=sim,
                              no_rule="nan")
        if math.isnan(slow):
            assert math.isnan(fast[i])
        else:
            assert abs(fast[i] - slow) < 0.5


def test_compute_many_keeps_shape_and_broadcasts(system):
    out = system.compute_many(
        {"RightCam_y": np.full((2, 3), 550.0), "IoU_overlap": 2.0, "LeftCam_y": 550.0}
    )
    assert out.shape == (2, 3)
    scalar = system.compute({"RightCam_y": 550.0, "IoU_overlap": 2.0, "LeftCam_y": 550.0})
    np.testing.assert_allclose(out, scalar, atol=0.5)
    # different values along the broadcast axes give different outputs, in the right places
    mixed = system.compute_many({"RightCam_y": np.array([[550.0], [240.0]]),
                                 "IoU_overlap": np.array([2.0, 24.0, 2.0]), "LeftCam_y": 550.0})
    assert mixed.shape == (2, 3)
    for i, right in enumerate((550.0, 240.0)):
        for j, iou in enumerate((2.0, 24.0, 2.0)):
            one = system.compute({"RightCam_y": right, "IoU_overlap": iou, "LeftCam_y": 550.0})
            assert abs(mixed[i, j] - one) < 0.5 or (np.isnan(one) and np.isnan(mixed[i, j]))


@pytest.mark.parametrize("points", [10.5, float("nan"), "1001", True])
def test_points_must_be_an_integer(points):
    """points=10.5 was truncated to 10 silently (and the error then said "got 10");
    points=NaN failed with "cannot convert float NaN to integer", naming nothing."""
    with pytest.raises(ValueError, match="points must be an integer"):
        bb_fusion_system(points=points)
    assert bb_fusion_system(points=1001.0).points == 1001


def test_points_has_an_upper_bound():
    """points=10**9 was accepted: sampling the universes would have needed gigabytes."""
    from agbot_lite.fuzzy.system import MAX_POINTS

    with pytest.raises(ValueError, match="points must be at most MAX_POINTS"):
        bb_fusion_system(points=10**9)
    with pytest.raises(ValueError, match="points must be at most"):
        bb_fusion_system(points=MAX_POINTS + 1)
    assert bb_fusion_system(points=MAX_POINTS).points == MAX_POINTS


@pytest.mark.parametrize("chunk", [0, -3, 2.5])
def test_compute_many_chunk_must_be_positive(system, chunk):
    """chunk=0 failed inside range() ("arg 3 must not be zero")."""
    inputs = {"RightCam_y": 550.0, "IoU_overlap": 2.0, "LeftCam_y": 550.0}
    with pytest.raises(ValueError, match="chunk must be an integer >= 1"):
        system.compute_many(inputs, chunk=chunk)
    assert system.compute_many(inputs, chunk=1) == system.compute_many(inputs)


def test_explain_strengths_equal_skfuzzys(system):
    for inputs in (
        {"RightCam_y": 545, "IoU_overlap": 2.5, "LeftCam_y": 540},
        {"RightCam_y": 520, "IoU_overlap": 9.0, "LeftCam_y": 560},
        {"RightCam_y": 240, "IoU_overlap": 24.0, "LeftCam_y": 330},
    ):
        explanation = system.explain(inputs)
        np.testing.assert_allclose(
            explanation.rule_strengths, system.skfuzzy_rule_strengths(inputs), atol=1e-9
        )
        assert abs(explanation.output - system.compute(inputs)) < 0.05


def test_full_high_rule_gives_the_high_centroid(system):
    # R4 fully fired (all three at their peaks) and nothing else: the High set's centroid.
    e = system.explain({"RightCam_y": 550, "IoU_overlap": 2, "LeftCam_y": 550})
    assert [f.index for f in e.fired] == [4]
    assert e.fired[0].strength == pytest.approx(1.0)
    high = system.variable("Confidence").term("High")
    u = np.linspace(0, 100, 20001)
    expected = float(np.sum(u * high(u)) / np.sum(high(u)))
    assert e.output == pytest.approx(expected, abs=0.05)
    assert 70 <= e.output <= 100


def test_explain_reports_the_aggregated_set(system):
    e = system.explain({"RightCam_y": 545, "IoU_overlap": 6.0, "LeftCam_y": 545})
    fired = {f.index for f in e.fired}
    assert {4, 20} <= fired  # High rule and the OK (IoU is not too_close) rule
    assert e.aggregated.shape == e.universe.shape
    np.testing.assert_allclose(e.aggregated, np.maximum(e.term_sets["High"], e.term_sets["OK"]))
    assert e.aggregated.max() == pytest.approx(max(e.term_activation.values()))
    assert "R20" in e.table()


# ---------------------------------------------------------------- no rule fired
# Inputs where no rule of table 7.2 fires: a box above every height triangle (y < 75 on the
# right), or a right box far from any left-camera term.  The probe's realistic case:
# RightCam_y=100, IoU=20 (the right box high in the image, "too far" barely reached).
NOTHING = {"RightCam_y": 20.0, "IoU_overlap": 10.0, "LeftCam_y": 20.0}
REALISTIC = {"RightCam_y": 100.0, "IoU_overlap": 20.0, "LeftCam_y": 100.0}
FIRES = {"RightCam_y": 545.0, "IoU_overlap": 3.5, "LeftCam_y": 545.0}


def _mixed_batch():
    """(2, 3) inputs, no rule firing at (0, 1), (1, 0) and (1, 2); rules fire elsewhere."""
    right = np.array([[545.0, 20.0, 250.0], [100.0, 545.0, 0.0]])
    iou = np.array([[3.5, 10.0, 25.0], [20.0, 20.0, 0.0]])
    left = np.array([[545.0, 20.0, 350.0], [100.0, 545.0, 0.0]])
    return {"RightCam_y": right, "IoU_overlap": iou, "LeftCam_y": left}


MIXED_EMPTY = np.array([[False, True, False], [True, False, True]])


def test_no_rule_fired_default_warns_and_returns_nan(system, recwarn):
    from agbot_lite.fuzzy import NoRuleFiredWarning

    for inputs in (NOTHING, REALISTIC):
        with pytest.warns(NoRuleFiredWarning) as record:
            value = system.compute(inputs)
        caught = [w for w in record if w.category is NoRuleFiredWarning]
        assert math.isnan(value) and len(caught) == 1
        message = str(caught[0].message)
        assert message.startswith("fuzzy_bb_fusion: no rule fired for RightCam_y=")
        for name, v in inputs.items():
            assert f"{name}={v:g}" in message
        assert "Confidence is undefined and NaN was returned" in message
        for choice in ("no_rule='nan'", "no_rule=<number>", "no_rule='raise'"):
            assert choice in message
        assert caught[0].filename == __file__  # points at the caller, not the library
        with pytest.warns(NoRuleFiredWarning, match="no rule fired for RightCam_y"):
            assert math.isnan(system.compute_many(inputs))


def test_no_rule_warning_is_once_per_call_and_names_the_elements(system):
    from agbot_lite.fuzzy import NoRuleFiredWarning

    with pytest.warns(NoRuleFiredWarning) as caught:
        out = system.compute_many(_mixed_batch())
    assert len(caught) == 1  # compute_many does not call scikit-fuzzy: nothing else warns
    message = str(caught[0].message)
    assert message.startswith("fuzzy_bb_fusion: no rule fired for 3 of 6 inputs (")
    assert "RightCam_y=20, IoU_overlap=10, LeftCam_y=20 (index (0, 1))" in message
    assert "RightCam_y=100, IoU_overlap=20, LeftCam_y=100 (index (1, 0))" in message
    assert "RightCam_y=0, IoU_overlap=0, LeftCam_y=0 (index (1, 2))" in message
    assert "Confidence is undefined there" in message
    np.testing.assert_array_equal(np.isnan(out), MIXED_EMPTY)
    # a long batch: still one warning, the first three listed, then "..."
    many = {"RightCam_y": np.linspace(0, 720, 200), "IoU_overlap": 2.0, "LeftCam_y": 545.0}
    with pytest.warns(NoRuleFiredWarning) as caught:
        out = system.compute_many(many)
    assert len(caught) == 1
    n_empty = int(np.isnan(out).sum())
    assert 0 < n_empty < 200
    message = str(caught[0].message)
    assert f"no rule fired for {n_empty} of 200 inputs (" in message
    assert "(index 0)" in message and "(index 2)" in message and "(index 3)" not in message
    assert "; ...)" in message


@pytest.mark.parametrize("no_rule", ["warn", "nan", "raise", 0.0, 50, -1.0])
def test_no_rule_policies_leave_fired_inputs_bit_for_bit(system, no_rule):
    batch = _mixed_batch()
    fires = {k: v[~MIXED_EMPTY] for k, v in batch.items()}
    reference = system.compute_many(fires, no_rule="raise")  # every rule-firing element
    quiet = system.compute_many(batch, no_rule="nan")
    # (a batch of another size may differ in the last bit: BLAS sums blocks differently)
    np.testing.assert_allclose(quiet[~MIXED_EMPTY], reference, rtol=1e-12)
    if no_rule == "raise":
        return  # the mixed batch raises (next test); the fired-only batch did not
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = system.compute_many(batch, no_rule=no_rule)
    assert out.shape == (2, 3) and out.dtype == np.float64
    assert np.array_equal(out[~MIXED_EMPTY], quiet[~MIXED_EMPTY])  # bit for bit
    if isinstance(no_rule, str):
        assert np.isnan(out[MIXED_EMPTY]).all()
    else:
        assert (out[MIXED_EMPTY] == no_rule).all()
    n_warned = sum(issubclass(w.category, UserWarning) for w in caught)
    assert n_warned == (1 if no_rule == "warn" else 0)
    # the scikit-fuzzy path: same values where rules fire, the policy elsewhere
    sim = system.simulation()
    for idx in np.ndindex(2, 3):
        one = {k: float(v[idx]) for k, v in batch.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            value = system.compute(one, simulation=sim, no_rule=no_rule)
        if MIXED_EMPTY[idx]:
            assert math.isnan(value) if isinstance(no_rule, str) else value == no_rule
        else:
            assert value == system.compute(one, simulation=sim, no_rule="raise")


def test_no_rule_raise_is_one_clear_error(system):
    from agbot_lite.fuzzy import NoRuleFiredError

    with pytest.raises(NoRuleFiredError) as info:
        system.compute(REALISTIC, no_rule="raise")
    assert isinstance(info.value, ValueError)
    assert str(info.value) == (
        "fuzzy_bb_fusion: no rule fired for RightCam_y=100, IoU_overlap=20, LeftCam_y=100, "
        "so Confidence is undefined (no_rule='raise'); pass no_rule='nan' or "
        "no_rule=<number> to get NaN or that number instead"
    )
    with pytest.raises(NoRuleFiredError, match=r"no rule fired for 3 of 6 inputs \(.*"
                       r"\(index \(0, 1\)\).*so Confidence is undefined there"):
        system.compute_many(_mixed_batch(), no_rule="raise")
    # nothing raises where every element fires a rule
    assert system.compute(FIRES, no_rule="raise") == system.compute(FIRES)


def test_no_rule_nan_and_numbers_are_quiet(system):
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # NoRuleFiredWarning is one
        assert math.isnan(system.compute(NOTHING, no_rule="nan"))
        assert math.isnan(system.compute_many(NOTHING, no_rule="nan"))
        assert system.compute(NOTHING, no_rule=0.0) == 0.0
        assert system.compute(NOTHING, no_rule=np.float32(50)) == 50.0
        assert system.compute_many(NOTHING, no_rule=7) == 7.0
        # explain applies no policy: the flag, NaN and the table say it
        e = system.explain(NOTHING)
    assert e.no_rule_fired and math.isnan(e.output) and e.fired == []
    assert "no rule fired" in e.table()


@pytest.mark.parametrize("bad", ["Warn", "ignore", None, True, float("nan"), float("inf"),
                                 [0.0], "0"])
def test_bad_no_rule_is_refused_before_computing(system, bad):
    with pytest.raises(ValueError, match="no_rule must be"):
        system.compute(FIRES, no_rule=bad)
    with pytest.raises(ValueError, match="no_rule must be"):
        system.compute_many(FIRES, no_rule=bad)
    if isinstance(bad, float):
        with pytest.raises(ValueError, match="use no_rule='nan'"):
            system.compute(FIRES, no_rule=bad)


def test_no_rule_is_per_output():
    """A rule that fires but does not touch an output leaves that output undefined."""
    from agbot_lite.fuzzy import NoRuleFiredWarning

    x = Variable("x", (0, 10), (MembershipFunction("a", "trimf", (0, 0, 5)),
                                MembershipFunction("b", "trimf", (5, 10, 10))))
    y = Variable("y", (0, 1), (MembershipFunction("lo", "trimf", (0, 0, 1)),))
    z = Variable("z", (0, 1), (MembershipFunction("hi", "trimf", (0, 1, 1)),))
    system = FuzzySystem("two", [x], [y, z], [Rule((1,), (1, 1)), Rule((2,), (0, 1))])
    with pytest.warns(NoRuleFiredWarning, match="two: no rule fired for x=8, so y is undef"):
        assert math.isnan(system.compute({"x": 8.0}, output="y"))
    assert system.compute({"x": 8.0}, output="y", no_rule=0.25) == 0.25
    out = system.compute_many({"x": [2.0, 8.0]}, output="y", no_rule=0.25)
    assert out[1] == 0.25 and out[0] != 0.25
    assert not math.isnan(system.compute({"x": 8.0}, output="z", no_rule="raise"))


def test_plot_surface_maps_the_no_rule_region_quietly(system):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agbot_lite.widgets.fuzzy import plot_surface

    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        ax = plot_surface(system, "RightCam_y", "IoU_overlap", {"LeftCam_y": 545.0}, n=12)
    z = ax.collections[0].get_array()
    assert np.ma.count_masked(z) > 0  # the grey region is there
    plt.close(ax.figure)


def test_box_confidence_rules_cover_all_inputs():
    """The pipeline's system fires a rule everywhere, so its no_rule=0.0 never applies."""
    from agbot_lite.fuzzy import box_confidence_system

    system = box_confidence_system()
    grid = np.meshgrid(np.linspace(0, 100, 201), np.linspace(0, 200, 201))
    out = system.compute_many({"IoU_overlap": grid[0], "Size_ratio": grid[1]}, no_rule="raise")
    assert np.isfinite(out).all()


def test_out_of_range_inputs_raise_or_clip_when_asked(system):
    bad = {"RightCam_y": 800.0, "IoU_overlap": 2.0, "LeftCam_y": 550.0}
    with pytest.raises(ValueError, match="RightCam_y.*outside its range"):
        system.compute(bad)
    with pytest.raises(ValueError, match="outside"):
        system.compute_many({k: [v] for k, v in bad.items()})
    clipping = bb_fusion_system(out_of_range="clip")
    far_off = {"RightCam_y": 545.0, "IoU_overlap": 65.0, "LeftCam_y": 545.0}
    e = clipping.explain(far_off)
    assert e.clipped == {"IoU_overlap": 1}
    assert e.inputs["IoU_overlap"] == 50.0
    edge = clipping.compute({"RightCam_y": 545.0, "IoU_overlap": 50.0, "LeftCam_y": 545.0})
    assert not math.isnan(edge)
    assert clipping.compute(far_off) == pytest.approx(edge)


def test_rule_text_index_is_one_based_and_checked(system):
    """rule_text(0) was the last rule and rule_text(-1) the one before (Python indexing of a
    1-based number); 100 an IndexError."""
    assert system.rule_text(1).startswith("IF (RightCam_y is")
    for index in (0, -1, len(system.rules) + 1, 1.0, True):
        with pytest.raises(ValueError, match=r"rule index must be an integer from 1 to 20"):
            system.rule_text(index)


@pytest.mark.parametrize("call", ["compute", "compute_many", "explain"])
def test_an_input_name_as_output_is_named(system, call):
    """output='RightCam_y' was "ValueError: 'RightCam_y' is not in list"."""
    inputs = {"RightCam_y": 545.0, "IoU_overlap": 2.0, "LeftCam_y": 545.0}
    with pytest.raises(KeyError, match=r"'RightCam_y' is an input, not an output; "
                                       r"outputs \['Confidence'\]"):
        getattr(system, call)(inputs, output="RightCam_y")


@pytest.mark.parametrize("value", ["545", True, ["545"], np.array([True]), None, [2.0, None]])
def test_inputs_that_are_strings_or_bools_are_refused(system, value):
    """'545' was parsed and True read as 1 (an IoU of 1 %), silently; None was reported as
    'has non-finite values'."""
    inputs = {"RightCam_y": 545.0, "IoU_overlap": value, "LeftCam_y": 545.0}
    with pytest.raises(TypeError, match="input 'IoU_overlap' must be numbers"):
        system.compute_many(inputs)
    if np.ndim(value) == 0:
        with pytest.raises(TypeError, match="input 'IoU_overlap' must be numbers"):
            system.compute(inputs)


def test_missing_or_unknown_inputs_are_named(system):
    with pytest.raises(KeyError, match="missing \\['LeftCam_y'\\]"):
        system.compute({"RightCam_y": 500, "IoU_overlap": 2})
    with pytest.raises(ValueError, match="non-finite"):
        system.compute({"RightCam_y": np.nan, "IoU_overlap": 2, "LeftCam_y": 500})


def test_negation_weights_and_or_connective_agree_with_skfuzzy():
    x = Variable(
        "x",
        (0, 10),
        (
            MembershipFunction("low", "trimf", (0, 0, 6)),
            MembershipFunction("high", "gbellmf", (3, 2, 10)),
        ),
    )
    y = Variable(
        "y",
        (0, 1),
        (
            MembershipFunction("small", "smf", (0.2, 0.8)),
            MembershipFunction("big", "sigmf", (12, 0.6)),
        ),
    )
    z = Variable(
        "z",
        (0, 5),
        (
            MembershipFunction("a", "trimf", (0, 1, 2)),
            MembershipFunction("b", "trapmf", (1.5, 2.5, 3.5, 4.5)),
            MembershipFunction("c", "gaussmf", (0.6, 4.2)),
        ),
    )
    rules = [
        Rule((1, -2), (1,), 0.7, "and"),
        Rule((2, 1), (3,), 1.0, "or"),
        Rule((-1, 0), (2,), 0.5, "and"),
    ]
    system = FuzzySystem("toy", [x, y], [z], rules)
    rng = np.random.default_rng(3)
    grid = {"x": rng.uniform(0, 10, 60), "y": rng.uniform(0, 1, 60)}
    fast = system.compute_many(grid)
    for i in range(60):
        inputs = {"x": grid["x"][i], "y": grid["y"][i]}
        assert abs(fast[i] - system.compute(inputs)) < 0.05
        np.testing.assert_allclose(
            system.explain(inputs).rule_strengths, system.skfuzzy_rule_strengths(inputs), atol=1e-9
        )


def test_with_term_moves_a_membership_function(system):
    moved = system.with_term("IoU_overlap", "too_close", 1.5, 6.0)
    inputs = {"RightCam_y": 545, "IoU_overlap": 6.0, "LeftCam_y": 545}
    assert moved.explain(inputs).rule_strengths[3] > system.explain(inputs).rule_strengths[3]
    assert moved.compute(inputs) > system.compute(inputs)
    assert system.variable("IoU_overlap").term("too_close").params == (1.5, 2.0)


# ---------------------------------------------------------------- .fis files
def test_fis_round_trip_is_equal(system, tmp_path):
    path = write_fis(system, tmp_path / "bb.fis")
    again = read_fis(path)
    assert again == system
    write_fis(again, tmp_path / "bb2.fis")
    assert (tmp_path / "bb2.fis").read_text() == path.read_text()
    assert read_fis(tmp_path / "bb2.fis") == system


def _toy_system(var_name="x", term_name="lo", name="toy", weight=1.0, sigma=1.5):
    x = Variable(var_name, (0, 10), (MembershipFunction(term_name, "gaussmf", (sigma, 2)),
                                     MembershipFunction("hi", "trimf", (0, 10, 10))))
    z = Variable("z", (0, 1), (MembershipFunction("a", "trimf", (0, 0, 1)),
                               MembershipFunction("b", "trimf", (0, 1, 1))))
    return FuzzySystem(name, [x], [z], [Rule((1,), (1,)), Rule((2,), (2,), weight)])


@pytest.mark.parametrize("names", [dict(var_name="a\nb"), dict(term_name="lo\r"),
                                   dict(name="two\nlines")])
def test_write_fis_refuses_a_name_with_a_line_break(tmp_path, names):
    """The file was written, and read_fis then failed on it ('expected Key=value')."""
    with pytest.raises(ValueError, match="contains a line break, which .fis cannot store"):
        write_fis(_toy_system(**names), tmp_path / "t.fis")
    assert not (tmp_path / "t.fis").exists()


def test_fis_round_trip_is_exact_for_any_number(tmp_path):
    """Numbers were written with 15 digits: a weight of 1/3 or a sigma of 0.1 + 0.2 came
    back as another system (read_fis(write_fis(s)) != s)."""
    toy = _toy_system(weight=1 / 3, sigma=0.1 + 0.2)
    again = read_fis(write_fis(toy, tmp_path / "t.fis"))
    assert again == toy
    assert "(1) : 1" in fis_text(toy) and "[1.5 2]" in fis_text(_toy_system())  # short stays


def test_fis_written_from_code_computes_the_same(system, tmp_path):
    loaded = read_fis(write_fis(system, tmp_path / "bb.fis"))
    grid = _grid(system)
    np.testing.assert_array_equal(loaded.compute_many(grid, no_rule="nan"),
                                  system.compute_many(grid, no_rule="nan"))


def test_shared_fis_equals_the_hand_built_system(shared, system):
    path = shared / "reference" / "fuzzy_bb_fusion.fis"
    if not path.exists():
        pytest.skip(f"{path} is not here")
    loaded = read_fis(path)
    assert loaded == system
    grid = _thesis_grid()
    a, b = loaded.compute_many(grid, no_rule="nan"), system.compute_many(grid, no_rule="nan")
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(a)
    assert np.max(np.abs(a[ok] - b[ok])) < 1e-9
    sim = loaded.simulation()
    for i in range(0, a.size, 97):
        inputs = {k: v[i] for k, v in grid.items()}
        slow = loaded.compute(inputs, simulation=sim, no_rule="nan")
        assert (math.isnan(slow) and math.isnan(b[i])) or abs(slow - b[i]) < 0.5


def test_fis_reads_old_rule_format_weights_or_and_negation(tmp_path):
    text = fis_text(bb_fusion_system()).replace("1 4 1, 3 (1) : 1", "1 4 1 3 (0.5) : 2")
    path = tmp_path / "old.fis"
    path.write_text(text)
    system = read_fis(path)
    assert system.rules[0] == Rule((1, 4, 1), (3,), 0.5, "or")
    assert system.rules[16].antecedents == (1, -4, 1)


def _broken(tmp_path, old, new):
    text = fis_text(bb_fusion_system())
    assert old in text
    path = tmp_path / "broken.fis"
    path.write_text(text.replace(old, new, 1))
    return path, text.replace(old, new, 1).splitlines()


@pytest.mark.parametrize(
    "old,new,match",
    [
        ("MF2='far':'trimf',[150 250 350]", "MF2='far':'trimf',[150 250]", "3 parameters"),
        (
            "MF2='far':'trimf',[150 250 350]",
            "MF2='far':'wobblemf',[150 250 350]",
            "unsupported membership",
        ),
        ("MF2='far':'trimf',[150 250 350]", "MF2 'far' trimf", "malformed membership"),
        ("2 3 2, 3 (1) : 1", "2 3 2, 3 (1) : 7", "connective"),
        ("2 3 2, 3 (1) : 1", "2 9 2, 3 (1) : 1", "has 4 terms, rule uses 9"),
        ("2 3 2, 3 (1) : 1", "2 3, 3 (1) : 1", "2 input"),
        ("2 3 2, 3 (1) : 1", "two three two", "malformed rule"),
        ("Range=[0 720]", "Range=[720 0]", "lo < hi"),
        ("Type='mamdani'", "Type='sugeno'", "only Mamdani"),
        ("DefuzzMethod='centroid'", "DefuzzMethod='bisector'", "not supported"),
    ],
)
def test_malformed_fis_names_the_line(tmp_path, old, new, match):
    path, lines = _broken(tmp_path, old, new)
    lineno = next(k for k, line in enumerate(lines, start=1) if line == new)
    with pytest.raises(FisFormatError, match=match) as info:
        read_fis(path)
    assert f"{path}:{lineno}:" in str(info.value)


def test_fis_count_mismatches_are_errors(tmp_path):
    path, _ = _broken(tmp_path, "NumRules=20", "NumRules=21")
    with pytest.raises(FisFormatError, match="NumRules=21 but"):
        read_fis(path)
    path, _ = _broken(tmp_path, "NumMFs=3", "NumMFs=4")
    with pytest.raises(FisFormatError, match="NumMFs=4"):
        read_fis(path)
    with pytest.raises(FileNotFoundError):
        read_fis(tmp_path / "absent.fis")


def test_two_outputs_need_a_name_and_round_trip(tmp_path):
    x = Variable(
        "x",
        (0, 10),
        (
            MembershipFunction("a", "trimf", (0, 0, 5)),
            MembershipFunction("b", "trimf", (5, 10, 10)),
        ),
    )
    y = Variable("y", (0, 1), (MembershipFunction("lo", "trimf", (0, 0, 1)),))
    z = Variable("z", (0, 1), (MembershipFunction("hi", "trimf", (0, 1, 1)),))
    system = FuzzySystem("two", [x], [y, z], [Rule((1,), (1, 1)), Rule((2,), (0, 1))])
    with pytest.raises(ValueError, match="say which"):
        system.compute({"x": 2.0})
    # only rule 1 touches y: its centroid is that of 'lo' clipped at 0.6
    u = np.linspace(0, 1, 100001)
    clipped = np.minimum(0.6, 1 - u)
    assert system.compute({"x": 2.0}, output="y") == pytest.approx(
        np.sum(u * clipped) / np.sum(clipped), abs=1e-3
    )
    assert system.compute_many({"x": [2.0]}, output="z")[0] == pytest.approx(
        system.compute({"x": 2.0}, output="z"), abs=0.01
    )
    assert read_fis(write_fis(system, tmp_path / "two.fis")) == system


def test_a_system_without_rules_is_an_error(tmp_path):
    x = Variable("x", (0, 1), (MembershipFunction("a", "trimf", (0, 0, 1)),))
    with pytest.raises(ValueError, match="at least one rule"):
        FuzzySystem("none", [x], [x.replace_term("a", 0, 1, 1)], [])


# ---------------------------------------------------------------- .fis: bounded, strict reading
FIS_BAD = [
    # (old line, replacement lines, offending line, expected message fragment)
    ("NumInputs=3", "NumInputs=100000000", "NumInputs=100000000", "NumInputs must be from 1 to 64"),
    ("NumInputs=3", "NumInputs=1e9", "NumInputs=1e9", "NumInputs must be from 1 to 64"),
    ("NumInputs=3", "NumInputs=inf", "NumInputs=inf", "NumInputs must be an integer"),
    ("NumRules=20", "NumRules=1e400", "NumRules=1e400", "NumRules must be an integer"),
    ("NumRules=20", "NumRules=2.5", "NumRules=2.5", "NumRules must be an integer"),
    ("NumMFs=4", "NumMFs=1e9", "NumMFs=1e9", "NumMFs must be from 1 to 256"),
    ("2 3 2, 3 (1) : 1", "2 1.7 2, 3 (1) : 1", "2 1.7 2, 3 (1) : 1", "term index must be an int"),
    ("2 3 2, 3 (1) : 1", "2 inf 2, 3 (1) : 1", "2 inf 2, 3 (1) : 1", "term index must be an int"),
    ("2 3 2, 3 (1) : 1", "1e400 3 2, 3 (1) : 1", "1e400 3 2, 3 (1) : 1", "must be an integer"),
    ("[Input2]", "[Input02]", "[Input02]", "unknown section [Input02]"),
    ("[Input2]", "[Input100000000]", "[Input100000000]", "at most 64 inputs"),
    ("[Input2]", "[Bogus]", "[Bogus]", "unknown section [Bogus]"),
    ("[Rules]", "[Rules]\n[Bogus]", "[Bogus]", "unknown section [Bogus]"),
    ("Range=[0 720]", "Range=[0 720]\nRange=[0 500]", "Range=[0 500]", "given twice"),
    ("NumRules=20", "NumRules=20\nNumRules=21", "NumRules=21", "given twice"),
    ("Range=[0 720]", "Range=[0 720]\nFoo=1", "Foo=1", "unknown key 'Foo' in [Input1]"),
    ("NumRules=20", "NumRules=20\nFoo=1", "Foo=1", "unknown key 'Foo' in [System]"),
    ("Range=[0 720]", "Range=[0 inf]", "Range=[0 inf]", "Range must be finite"),
    ("MF1='too_far'", "MF999999999999='too_far'", "MF999999999999", "MF number must be from 1"),
]


@pytest.mark.parametrize("old,new,bad,message", FIS_BAD, ids=[c[1] for c in FIS_BAD])
def test_bad_fis_is_one_clear_error_with_file_and_line(tmp_path, old, new, bad, message):
    text = fis_text(bb_fusion_system())
    assert old in text
    text = text.replace(old, new, 1)
    lineno = next(k for k, line in enumerate(text.splitlines(), start=1) if line.startswith(bad))
    path = tmp_path / "bad.fis"
    path.write_text(text)
    with pytest.raises(FisFormatError) as info:
        read_fis(path)
    assert message in str(info.value)
    assert str(info.value).startswith(f"{path}:{lineno}:")


def test_latin1_fis_is_refused_with_its_line(tmp_path):
    text = fis_text(bb_fusion_system()).replace("Name='IoU_overlap'", "Name='maïs'")
    path = tmp_path / "latin1.fis"
    path.write_bytes(text.encode("latin-1"))
    lineno = next(k for k, line in enumerate(text.splitlines(), start=1) if "maïs" in line)
    with pytest.raises(FisFormatError, match=f"{lineno}: not UTF-8 text .byte 0xef"):
        read_fis(path)
    path.write_bytes(text.encode("utf-8"))  # the same name in UTF-8 reads fine
    assert read_fis(path).inputs[1].name == "maïs"


def test_write_fis_names_a_folder_given_as_the_file(tmp_path):
    """A folder as the path was a raw "[Errno 21] Is a directory"."""
    with pytest.raises(IsADirectoryError, match=r"\.fis file .* is a folder, not a file"):
        write_fis(_toy_system(), tmp_path)
    assert tmp_path.is_dir()


@pytest.mark.parametrize("points, match", [
    (0, "points must be >= 2"),            # was an empty universe
    (1, "points must be >= 2"),            # was only lo: the range not covered
    (-3, "points must be >= 2"),           # was numpy's "Number of samples, -3, ..."
    (True, "points must be an integer number of samples, got True"),  # was 1 sample
    (2.5, "points must be an integer number of samples, got 2.5"),    # was cut to 2
    (np.nan, "points must be an integer number of samples"),  # int()'s "cannot convert"
    ("5", "points must be an integer number of samples"),     # was parsed by int()
    (10**9, "points must be at most MAX_POINTS = 100001 samples, got 1000000000"),  # 8 GB
])
def test_variable_universe_checks_points_like_the_system(points, match):
    var = bb_fusion_system().variable("IoU_overlap")
    with pytest.raises(ValueError, match=f"^variable 'IoU_overlap': {match}"):
        var.universe(points)


def test_variable_universe_keeps_whole_counts_and_the_automatic_one():
    from agbot_lite.fuzzy.system import MAX_POINTS

    var = bb_fusion_system().variable("IoU_overlap")
    assert np.array_equal(var.universe(2), var.range)
    assert np.array_equal(var.universe(11.0), var.universe(np.int64(11)))
    assert len(var.universe(MAX_POINTS)) == MAX_POINTS
    assert len(var.universe()) == len(var.universe(None)) >= 1001


def test_compute_passes_on_no_deprecation_warning_of_scikit_fuzzy():
    # scikit-fuzzy 0.5 defuzzifies with np.maximum(a, b, out): numpy 2.4 warns about the
    # positional out on every such call; the value is the same, the warning is not ours
    import warnings

    from agbot_lite.fuzzy.bb_fusion import bb_fusion_system

    system = bb_fusion_system()
    inputs = {"RightCam_y": 545.0, "IoU_overlap": 50.0, "LeftCam_y": 545.0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value = system.compute(inputs, no_rule="nan")
        strengths = system.skfuzzy_rule_strengths(inputs)
    assert np.isfinite(value) and strengths.max() > 0
