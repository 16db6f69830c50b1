"""Three-camera classifier streams: structure, determinism, and fusion beating a faulty camera."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.ablation import evaluate_streams as evaluate
from agbot_lite.ablation import stream_masses as to_masses
from agbot_lite.synth.streams import CLASSES, STREAM_CASES, three_camera_stream


@pytest.mark.parametrize("case", STREAM_CASES)
def test_streams_are_valid_and_deterministic(case):
    s = three_camera_stream(case, 60, seed=3)
    assert s.case == case and evaluate(s, ts_values=(1,), methods=("dempster",)).case == case
    assert s.probabilities.shape == (3, 60, 3)
    np.testing.assert_allclose(s.probabilities.sum(axis=-1), 1.0)
    assert s.truth[0] == CLASSES.index("ragweed") and s.truth[-1] == CLASSES.index("pigweed")
    assert s.truth[s.change_frame] == CLASSES.index("pigweed")
    again = three_camera_stream(case, 60, seed=3)
    np.testing.assert_array_equal(s.probabilities, again.probabilities)
    x = to_masses(s)
    assert x.shape == (3, 60, 8)
    np.testing.assert_allclose(x.sum(axis=-1), 1.0)
    assert np.all(x[..., 7] > 0)  # eq. 6.30 always leaves some ignorance on Θ


def test_faulty_camera_is_mostly_wrong_and_fusion_recovers():
    s = three_camera_stream("faulty", 150, seed=0)
    e = evaluate(s, ts_values=(5,), methods=("dempster", "proposed"))
    assert e.raw["right"] < 0.5  # the faulty camera
    assert e.fused[("proposed", 5)] > max(e.raw.values())
    assert len(e.table()) == 3 + 2


def test_occlusion_weakens_but_does_not_flip_all_cameras():
    s = three_camera_stream("occlusion", 150, seed=0)
    hidden = s.disturbed[1] & s.disturbed[2]
    assert hidden.sum() >= 5
    # while centre and right are hidden, their top probability is low (weak evidence)
    assert s.probabilities[1][hidden].max(axis=-1).mean() < 0.7


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown stream case"):
        three_camera_stream("fog")
    with pytest.raises(ValueError, match="n_frames"):
        three_camera_stream("clean", 5)


@pytest.mark.parametrize("kw, message", [
    ({"n_frames": 12.5}, "n_frames must be an integer"),  # was a numpy TypeError
    ({"n_frames": float("nan")}, "n_frames must be an integer"),
    ({"flicker": float("nan")}, "flicker must be a probability"),  # never flickered, silently
    ({"flicker": 1.5}, "flicker must be a probability"),
    ({"flicker": True}, "flicker must be a probability"),  # read as 1: every frame flickered
    ({"flicker": "0.1"}, "flicker must be a probability"),  # was numpy's isfinite TypeError
    ({"change_at": "0.5"}, "change_at must lie in"),        # was a '<' TypeError
    ({"change_at": True}, "change_at must lie in"),
    # rounded to frame 0 or 20 of 20: one weed only, no change to follow
    ({"change_at": 0.01}, r"change_at must leave both weeds a frame: 0.01 \* 20 frames"),
    ({"change_at": 0.99}, r"change_at must leave both weeds a frame: 0.99 \* 20 frames"),
])
def test_stream_arguments_are_checked(kw, message):
    with pytest.raises(ValueError, match=message):
        three_camera_stream("faulty", **({"n_frames": 20} | kw))


def test_evaluate_streams_checks_its_table_and_masses():
    """ts_values=() returned an empty table silently; masses of another shape failed deep in
    the fusion code."""
    s = three_camera_stream("faulty", 20, seed=0)
    for kw in ({"ts_values": ()}, {"methods": ()}):
        with pytest.raises(ValueError, match="at least one ts value and one method"):
            evaluate(s, **kw)
    with pytest.raises(ValueError, match=r"masses must have shape \(cameras, frames, 2\*\*M\)"):
        evaluate(s, masses=np.zeros((3, 19, 16)))


@pytest.mark.parametrize("kw, message", [
    # ran the methods 'm', 'u', ...: "unknown fusion method 'm'"
    ({"methods": "murphy"}, "evaluate_streams: methods must be a sequence of names"),
    ({"ts_values": 5}, "evaluate_streams: ts_values must be a sequence"),  # len() TypeError
    # NaN masses scored 0.0 for every method, masses summing to 2 were fused silently
    ({"masses": "nan"}, "evaluate_streams: masses are not mass vectors.*finite"),
    ({"masses": "double"}, "evaluate_streams: masses are not mass vectors.*sum to 1"),
    ({"masses": "negative"}, "evaluate_streams: masses are not mass vectors.*negative"),
])
def test_evaluate_streams_names_a_bad_argument(kw, message):
    s = three_camera_stream("faulty", 20, seed=0)
    good = to_masses(s)
    bad = {"nan": np.where(good > 0, np.nan, 0.0), "double": 2 * good, "negative": -good}
    if "masses" in kw:
        kw = {"masses": bad[kw["masses"]]}
    with pytest.raises(ValueError, match=message):
        evaluate(s, **kw)


def test_evaluate_streams_takes_arrays_and_its_own_masses():
    s = three_camera_stream("faulty", 20, seed=0)
    a = evaluate(s, ts_values=np.array([1, 3]), methods=["murphy"])
    b = evaluate(s, ts_values=(1, 3), methods=("murphy",), masses=to_masses(s))
    assert a.fused == b.fused and list(a.fused) == [("murphy", 1), ("murphy", 3)]


@pytest.mark.parametrize("kw, message", [
    # "needs 3 values (one per class), got ()", an EvidenceError worded as a shape
    ({"precision": "3"}, r"precision must be a mapping \{class: number\} .* got the string '3'"),
    ({"recall": "0.9"}, r"recall must be a mapping .* got the string '0.9'"),
    # parsed as numbers, silently
    ({"precision": ["0.9", "0.9", "0.9"]}, r"precision\[0\] must be a number, got '0.9' \(str\)"),
    ({"recall": {"cocklebur": "1", "pigweed": 0.9, "ragweed": 0.9}},
     r"recall\['cocklebur'\] must be a number, got '1' \(str\)"),
    ({"recall": [True, True, False]}, r"recall\[0\] must be a number, got True \(bool\)"),
    ({"precision": {0.9, 0.8, 0.7}}, r"precision must be a mapping .* got set"),  # float(set)
])
def test_stream_masses_names_a_precision_or_recall_of_a_wrong_type(kw, message):
    s = three_camera_stream("faulty", 20, seed=0)
    with pytest.raises(TypeError, match=message):
        to_masses(s, **kw)


def test_stream_masses_names_streams_of_a_wrong_type_and_takes_good_tables():
    with pytest.raises(TypeError, match="stream_masses: streams must be ClassifierStreams"):
        to_masses("faulty")  # was an AttributeError ('str' has no attribute 'probabilities')
    s = three_camera_stream("faulty", 20, seed=0)
    default = to_masses(s)
    as_lists = to_masses(s, precision=[0.94, 0.94, 0.96], recall=np.array([1.0, 0.89, 0.94]))
    np.testing.assert_array_equal(default, as_lists)
    perfect = to_masses(s, precision=[1, 1, 1], recall=(np.float32(1),) * 3)
    np.testing.assert_allclose(perfect.sum(axis=-1), 1.0)
