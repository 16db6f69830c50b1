"""Reproduce the numbers of thesis chapter 6 against ``thesis_values.json`` (the oracle).

Skipped without ``../shared``; the hand-computed and property tests of the other
``test_evidence_*`` files run everywhere.
"""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.evidence import (
    MassBatch,
    MassFunction,
    bpa_from_classifier,
    entropy,
    fuse,
    space_fusion,
    time_fusion,
)

LABELS = ("A", "B", "C", "AC")


def close(m: MassFunction, expected: dict, tol: float) -> None:
    for key, value in expected.items():
        assert m[key] == pytest.approx(value, abs=tol), f"m({key})"


@pytest.fixture(scope="module")
def ex67(thesis_values):
    return thesis_values["space_fusion_example_6_7"]


@pytest.fixture(scope="module")
def sensors67(ex67):
    return [MassFunction(ex67["fod"], s) for s in ex67["sensors"]]


def test_example_6_5(thesis_values):
    e = thesis_values["entropy"]["example_6_5"]
    m = MassFunction(e["fod"], e["masses"], tol=1e-8)
    for kind, printed in e["printed"].items():
        assert entropy(m, kind) == pytest.approx(printed, abs=1e-3)
    assert entropy(m, "proposed") == pytest.approx(e["verified"]["proposed"], abs=e["tol"])


def test_example_6_6(thesis_values):
    e = thesis_values["entropy"]["example_6_6"]
    m = MassFunction(e["fod"], {mask: 1 / 7 for mask in range(1, 8)})
    assert entropy(m, "shannon") == pytest.approx(e["printed"]["shannon"], abs=e["tol"])
    assert entropy(m, "deng") == pytest.approx(e["printed"]["deng"], abs=e["tol"])
    assert entropy(m, "proposed") == pytest.approx(e["verified"]["proposed"], abs=e["tol"])
    # the print truncates 6.7957 to 6.79
    assert entropy(m, "proposed") == pytest.approx(e["printed"]["proposed"], abs=0.01)


def test_example_6_7_distances(ex67, sensors67):
    r = space_fusion(sensors67)
    dd = ex67["distance_sums_d_i"]
    np.testing.assert_allclose(r.d, dd["printed"], atol=dd["tol"])
    g = ex67["global_average_distance"]
    assert r.d_mean == pytest.approx(g["printed"], abs=g["tol"])
    assert r.incredible.tolist() == [1]  # sensor 2 is the only incredible one


def test_example_6_7_as_eq_6_11_computes_it(ex67, sensors67):
    r = space_fusion(sensors67)
    tol = ex67["weights"]["tol"]
    np.testing.assert_allclose(r.entropies, ex67["entropies"]["verified_eq_6_11"], atol=tol)
    np.testing.assert_allclose(r.weights, ex67["weights"]["verified_eq_6_11"], atol=tol)
    tol_mod = ex67["modified_evidence"]["tol"]
    close(r.modified, ex67["modified_evidence"]["verified_eq_6_11"], tol_mod)
    close(r.fused, ex67["fused_all_five"]["verified_eq_6_11"], ex67["fused_all_five"]["tol"])
    # Bayesian sensors 1-2 agree with the print; sensors 3-5 do not (the print's slip)
    printed = np.array(ex67["entropies"]["printed"])
    np.testing.assert_allclose(r.entropies[:2], printed[:2], atol=tol)
    assert np.all(np.abs(r.entropies[2:] - printed[2:]) > 0.2)


def test_example_6_7_with_the_printed_entropies(ex67, sensors67):
    r = space_fusion(sensors67, entropies=ex67["entropies"]["printed"])
    tol = ex67["weights"]["tol"]
    np.testing.assert_allclose(r.weights, ex67["weights"]["printed"], atol=tol)
    np.testing.assert_allclose(r.weights, ex67["weights"]["from_printed_entropies"], atol=tol)
    # rewards/penalty printed in step 6; the printed entropies are rounded to 3-4
    # digits (E_5 = 1.483), which moves the last reward by 3e-4
    np.testing.assert_allclose(r.scores, [1.4103, 0.0759, 1.5326, 1.445, 1.4647], atol=5e-4)
    close(r.modified, ex67["modified_evidence"]["printed"], ex67["modified_evidence"]["tol"])
    close(r.fused, ex67["fused_all_five"]["printed"], ex67["fused_all_five"]["tol"])
    # the first step-8 combination printed in the text: m ⊕ m
    close(r.history[0], {"A": 0.8125, "B": 0.0325, "C": 0.062, "AC": 0.093}, 1e-3)


def test_table_6_4_proposed_m12(ex67, sensors67):
    e = ex67["fused_first_two_sensors_m12"]
    fused = space_fusion(sensors67[:2]).fused
    close(fused, e["printed"], e["tol"] + 5e-6)
    close(fused, e["verified_eq_6_11"], e["tol"])
    assert fused["AC"] == 0.0


def test_table_6_4_murphy_row(ex67, sensors67):
    e = ex67["murphy_all_five"]
    close(fuse(sensors67, "murphy"), e["printed"], e["tol"])
    # first column of the row (two sensors) from Table 6.4
    close(fuse(sensors67[:2], "murphy"), {"A": 0.0964, "B": 0.8119, "C": 0.0917}, 1e-4)


def test_table_6_4_dempster_row_corrected(ex67, sensors67):
    e = ex67["dempster_sequential"]
    close(fuse(sensors67[:2], "dempster"), e["verified"]["m12"], e["tol"])
    all_five = fuse(sensors67, "dempster")
    close(all_five, e["verified"]["m12345"], e["tol"])
    # the print repeats m12 in every column: that is not what the rule gives for 5 sensors
    assert abs(all_five["B"] - e["printed_all_columns"]["B"]) > 0.5
    for k in (2, 3, 4, 5):
        assert fuse(sensors67[:k], "dempster")["A"] == 0.0  # one ballot veto throughout


def test_example_6_8_cumulative_time_fusion(thesis_values):
    e = thesis_values["time_fusion_example_6_8"]
    seq = MassBatch.stack([MassFunction("ABC", s) for s in e["steps"]])
    res = time_fusion(seq, ts=5)  # a window of 5 = everything so far: cumulative fusion
    index = {"T1..T2": 1, "T1..T4": 3, "T1..T5": 4}
    for key, t in index.items():
        close(res.per_frame[t], e["verified_cumulative"][key], e["tol"])
    assert res.fused["A"] == pytest.approx(0.988, abs=e["tol"])
    # Table 6.6 prints the T1..T2 value (0.833) under T4 and T1..T4 (0.971) under T5
    assert res.per_frame[1]["A"] == pytest.approx(0.833, abs=2e-3)
    assert res.per_frame[3]["A"] == pytest.approx(0.971, abs=1e-3)
    # anti-disturbing: the disturbed step T4 does not pull fused m(A) down
    a = res.per_frame.column("A")
    assert np.all(np.diff(a) > 0)
    assert fuse(list(seq)[:4], "dempster")["A"] == 0.0


def test_example_6_9_transition():
    # Table 6.7 (no printed fused numbers): the target changes from A to B after T2.
    steps = [
        {"A": 0.6, "B": 0.1, "C": 0.3},
        {"A": 0.65, "B": 0.15, "C": 0.2},
        {"A": 0.2, "B": 0.6, "C": 0.2},
        {"A": 0.1, "B": 0.8, "C": 0.1},
        {"A": 0.15, "B": 0.75, "C": 0.1},
    ]
    res = time_fusion([MassFunction("ABC", s) for s in steps], ts=5)
    decisions = [m.decision() for m in res.per_frame]
    # The thesis: fused m(B) starts to rise only after T4, i.e. the switch takes two steps.
    assert decisions == ["A", "A", "A", "A", "B"]
    b = res.per_frame.column("B")
    assert b[3] < 0.5 < b[4]


def test_bpa_eq_6_29(thesis_values):
    e = thesis_values["bpa_from_classifier_eq_6_29"]
    frame = ["cocklebur", "pigweed", "ragweed"]
    m = bpa_from_classifier(e["example"]["cnn_output"], frame, e["precision"], e["recall"])
    assert m["ragweed"] == pytest.approx(e["example"]["bpa"]["ragweed"], abs=1e-4)
    assert m["Θ"] == pytest.approx(e["example"]["bpa"]["theta"], abs=1e-4)
