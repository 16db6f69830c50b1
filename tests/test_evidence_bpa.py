"""BPA from a classifier's output, precision and recall (eq. 6.29-6.30)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.evidence import EvidenceError, MassBatch, MassFunction, bpa_from_classifier

FRAME = ["cocklebur", "pigweed", "ragweed"]
PREC = {"cocklebur": 0.94, "pigweed": 0.94, "ragweed": 0.96}
REC = {"cocklebur": 1.0, "pigweed": 0.89, "ragweed": 0.94}


def test_one_output_by_hand():
    m = bpa_from_classifier({"pigweed": 0.7, "ragweed": 0.3}, FRAME, PREC, REC)
    assert isinstance(m, MassFunction)
    assert m["pigweed"] == pytest.approx(0.7 * 0.94 * 0.89)
    assert m["ragweed"] == pytest.approx(0.3 * 0.96 * 0.94)
    assert m["cocklebur"] == 0.0
    assert m["Θ"] == pytest.approx(1 - 0.7 * 0.94 * 0.89 - 0.3 * 0.96 * 0.94)


def test_batch_and_perfect_classifier():
    p = np.array([[0.2, 0.3, 0.5], [1.0, 0.0, 0.0]])
    batch = bpa_from_classifier(p, FRAME, [1, 1, 1], [1, 1, 1])
    assert isinstance(batch, MassBatch)
    np.testing.assert_allclose(batch.values.sum(axis=1), 1.0)
    assert batch[1]["cocklebur"] == 1.0 and batch[1]["Θ"] == 0.0  # P = R = 1: no ignorance
    assert batch.decisions().tolist() == [2, 0]


@pytest.mark.parametrize(
    "probs, prec, match",
    [
        ({"foxtail": 1.0}, PREC, "unknown classes"),
        ([0.7, 0.7, 0.1], PREC, "more than 1"),
        ([0.5, 0.5], PREC, "last axis 3"),
        ([0.2, 0.3, 0.5], {"pigweed": 0.9}, "must name every class"),
        ([0.2, 0.3, 0.5], [1.2, 0.9, 0.9], r"\[0, 1\]"),
    ],
)
def test_bad_inputs(probs, prec, match):
    with pytest.raises(EvidenceError, match=match):
        bpa_from_classifier(probs, FRAME, prec, REC)


@pytest.mark.parametrize("prec, message", [
    ("0.9", r"precision must be a mapping \{class: number\} naming every class of "
            r"\['cocklebur', 'pigweed', 'ragweed'\], or 3 numbers in frame order, got the "
            r"string '0.9'"),
    (["0.94", 0.94, 0.96], r"precision\[0\] must be a number, got '0.94' \(str\)"),
    ({"cocklebur": 0.94, "pigweed": None, "ragweed": 0.96},
     r"precision\['pigweed'\] must be a number, got None"),
    (np.array(["0.9"] * 3), r"precision must be .* got an array of dtype <U3"),
    (None, r"precision must be .* got NoneType"),
])
def test_a_precision_of_a_wrong_type_is_a_type_error_naming_it(prec, message):
    """Numeric strings were parsed as numbers, silently; one string was refused as a shape."""
    with pytest.raises(TypeError, match=message):
        bpa_from_classifier([0.2, 0.3, 0.5], FRAME, prec, REC)
    m = bpa_from_classifier([0.2, 0.3, 0.5], FRAME, np.array([0.94, 0.94, 0.96]), REC)
    assert m["ragweed"] == pytest.approx(0.5 * 0.96 * 0.94)


@pytest.mark.parametrize("probs", [
    ["0.2", "0.3", "0.5"],  # parsed as numbers
    [0.2, "0.3", 0.5],
    [True, False, False],  # read as p = 1, 0, 0
    [0.0, True, 0.0],
    {"pigweed": True},
    {"pigweed": "0.7"},
    np.array([True, False, False]),
    [[0.2, 0.3, 0.5], [True, 0.0, 0.0]],
])
def test_probabilities_that_are_not_numbers_are_refused(probs):
    """Class probabilities that are bools or strings were read as numbers, silently."""
    with pytest.raises(EvidenceError, match="class probabilities must be numbers"):
        bpa_from_classifier(probs, FRAME, PREC, REC)
    m = bpa_from_classifier({"pigweed": np.float32(0.7)}, FRAME, PREC, REC)
    assert m["pigweed"] == pytest.approx(0.7 * 0.94 * 0.89)
