"""The CNN adapter of the pipeline: crops, training crops, the faulty-camera swap.

Training the EfficientNet-Lite0 head takes minutes on a CPU, so it is exercised by
``demo --classifier cnn`` and the issue note, not here; these tests check the adapter's
own logic with a stand-in model.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from agbot_lite.classifiers import (
    SceneCNNClassifier,
    ThesisConfusionClassifier,
    crop,
    training_crops,
)
from agbot_lite.synth.scenario import SPECIES, simulate


def test_crop_grows_and_clips():
    image = np.arange(100 * 120 * 3, dtype=np.uint8).reshape(100, 120, 3)
    c = crop(image, (10, 20, 30, 40), margin=0.5)
    assert c.shape == (40, 40, 3)
    assert np.array_equal(c, image[10:50, 0:40])
    edge = crop(image, (110, 90, 120, 100), margin=0.3)
    assert edge.shape[0] <= 100 and edge.shape[1] <= 120 and min(edge.shape[:2]) >= 8


@pytest.mark.parametrize("box, kw, message", [
    ((np.nan, 20, 30, 40), {}, "box has non-finite"),  # was cut from column 0 (max(0, nan))
    ((30, 20, 10, 40), {}, "zero or negative area"),
    ((10, 20, 10, 40), {}, "zero or negative area"),  # a zero-area box was accepted
    (("10", "20", "30", "40"), {}, "box must be numbers"),  # was parsed through float()
    ((500, 500, 520, 520), {}, "no pixel inside the 120x100 image"),  # was an empty crop
    ((10, 20, 30, 40), {"margin": np.nan}, "margin"),
    ((10, 20, 30, 40), {"margin": -0.5}, "margin"),
    ((10, 20, 30, 40), {"min_side": 0}, "min_side"),
    ((10, 20, 30), {}, r"box must be \(x0, y0, x1, y1\)"),  # "not enough values to unpack"
    ("abcd", {}, "box must be numbers"),        # was "could not convert string to float"
])
def test_crop_refuses_boxes_it_cannot_cut(box, kw, message):
    with pytest.raises(ValueError, match="non-empty"):  # a list was an AttributeError
        crop([[1, 2], [3, 4]], box, **kw)
    image = np.zeros((100, 120, 3), np.uint8)
    with pytest.raises(ValueError, match=message):
        crop(image, box, **kw)


def test_training_crops_are_labelled_by_species():
    sc = simulate(n_frames=6, fault="none", seed=4, lost_prob=0.0)
    crops, labels = training_crops(sc)
    assert len(crops) == len(labels) > 5
    assert set(labels.tolist()) <= set(range(len(SPECIES)))
    assert all(c.ndim == 3 and c.shape[2] == 3 for c in crops)


class _Fixed:
    """A 'network' that always answers the same probabilities."""

    def __init__(self, p):
        self.p = np.asarray(p, float)

    def predict_proba(self, images):
        return np.tile(self.p, (len(images), 1))


def test_faulty_camera_output_is_swapped_to_the_look_alike():
    sc = simulate(n_frames=8, fault="faulty", seed=0, lost_prob=0.0)
    views = [fr.views[2] for fr in sc.frames]
    faulty = next(v for v in views if v.state == "faulty")
    healthy = sc.frames[0].views[1]
    clf = SceneCNNClassifier(cache=None, fault_rate=1.0)
    clf.model_ = _Fixed([0.0, 0.9, 0.1])  # "pigweed"
    rng = np.random.default_rng(0)
    box = [(10, 10, 40, 40)]
    assert np.allclose(clf.predict_proba(healthy, box, rng), [[0.0, 0.9, 0.1]])
    swapped = clf.predict_proba(faulty, box, rng)[0]
    assert SPECIES[int(np.argmax(swapped))] == "ragweed"  # pigweed's look-alike
    assert swapped.sum() == np.float64(1.0)


@pytest.mark.parametrize("kw", [{"train_frames": -1}, {"n_drives": 2.5}, {"epochs": 0},
                                {"train_seed": -1}, {"fault_rate": float("nan")}])
def test_cnn_adapter_checks_its_settings(kw):
    with pytest.raises(ValueError, match=f"SceneCNNClassifier: {next(iter(kw))} must be"):
        SceneCNNClassifier(**kw, cache=None)


def test_cnn_adapter_refuses_a_file_as_its_cache(tmp_path):
    """A file (or a number) as the cache trained for minutes, then failed to save the head."""
    (tmp_path / "head.pt").write_bytes(b"")
    for cache in (tmp_path / "head.pt", str(tmp_path / "head.pt"), 3):
        with pytest.raises(ValueError, match="SceneCNNClassifier: cache must be a folder path"):
            SceneCNNClassifier(cache=cache)
    assert SceneCNNClassifier(cache=tmp_path / "new").cache == tmp_path / "new"


@pytest.mark.parametrize("cache", ["", "  ", "\t"])
def test_cnn_adapter_refuses_an_empty_cache_path(cache):
    """"" is Path("."): the trained head was written into the working directory, silently."""
    with pytest.raises(ValueError, match=r"SceneCNNClassifier: cache must be a folder path "
                                         r"\(not empty, not an existing file\).* got " +
                                         re.escape(repr(cache))):
        SceneCNNClassifier(cache=cache)
    assert SceneCNNClassifier(cache=None).cache is None
    assert SceneCNNClassifier(cache="out/x").cache == Path("out/x")


@pytest.mark.parametrize("kw", [{"stride": 0}, {"stride": 1.5}, {"stride": -1},
                                {"min_area": float("nan")}, {"min_area": -1}])
def test_training_crops_checks_its_settings(kw):
    """stride=0 was "slice step cannot be zero", a NaN min_area kept every box silently."""
    sc = simulate(n_frames=2, fault="none", seed=4, lost_prob=0.0)
    with pytest.raises(ValueError, match=f"training_crops: {next(iter(kw))} must be"):
        training_crops(sc, **kw)


@pytest.mark.parametrize("box", [(np.nan, 0, 10, 10), (30, 30, 10, 10), (0, 0, 10),
                                 (10, 10, 10, 40), ("0", "0", "10", "10")])
def test_stand_in_classifier_refuses_boxes_it_cannot_read(box):
    """A NaN corner was "cannot convert float NaN to integer", an inverted box was read as
    bare soil (a uniform-ish softmax), three corners an unpacking error; a zero-area box
    was read as bare soil too, and string corners were parsed through float()."""
    view = simulate(n_frames=1, fault="none", seed=0).frames[0].views[1]
    rng = np.random.default_rng(0)
    clf = ThesisConfusionClassifier()
    assert clf.predict_proba(view, [(10, 10, 40, 40)], rng).shape == (1, 3)
    with pytest.raises(ValueError, match=r"boxes\[1\] (must be|has|\[)"):
        clf.predict_proba(view, [(10, 10, 40, 40), box], rng)
