"""Bad weed-model files and detector parameters: one clear error each (issue 15)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from agbot_lite.cli import main  # noqa: E402
from agbot_lite.synth.weeds import SPECIES, make_weed_dataset  # noqa: E402
from agbot_lite.weeds.detect import SlidingWindowDetector, nms, nms_per_class  # noqa: E402
from agbot_lite.weeds.train import WeedClassifier  # noqa: E402


@pytest.fixture(scope="module")
def saved_model(tmp_path_factory):
    """A small end-to-end CNN trained one epoch and saved: (path, its payload)."""
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        data = make_weed_dataset(2, 64, seed=3)
        clf = WeedClassifier("cnn", SPECIES, epochs=1, progress=False)
        clf.fit(data.images, data.labels)
        path = clf.save(tmp_path_factory.mktemp("model") / "good.pt")
    finally:
        torch.set_num_threads(old)
    return path, torch.load(path, weights_only=True)


def _empty(path, payload):
    path.write_bytes(b"")


def _truncated(path, payload):
    torch.save(payload, path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _no_class_names(path, payload):
    torch.save({k: v for k, v in payload.items() if k != "class_names"}, path)


def _four_class_names(path, payload):
    torch.save({**payload, "class_names": [*SPECIES, "thistle"]}, path)


def _nan_weights(path, payload):
    state = {k: v.clone() for k, v in payload["state_dict"].items()}
    key = next(k for k, v in state.items() if v.is_floating_point())
    state[key].view(-1)[0] = float("nan")
    torch.save({**payload, "state_dict": state}, path)


MODEL_FILES = [
    (_empty, "is empty"),
    (_truncated, "cannot be read (truncated"),
    (_no_class_names, "has no 'class_names' entry"),
    (_four_class_names, "the file lists 4 class names but these weights have 3 outputs"),
    (_nan_weights, "holds NaN or infinite values"),
]


@pytest.mark.parametrize("write, message", MODEL_FILES, ids=[w.__name__ for w, _ in MODEL_FILES])
def test_bad_model_file_names_the_file_and_the_problem(saved_model, tmp_path, capsys, write,
                                                       message):
    good, payload = saved_model
    bad = tmp_path / "bad.pt"
    write(bad, payload)
    with pytest.raises(ValueError, match="model file") as info:
        WeedClassifier.load(bad)
    assert message in str(info.value) and str(bad) in str(info.value)
    image = tmp_path / "leaf.png"
    import cv2

    cv2.imwrite(str(image), make_weed_dataset(1, 64, seed=4).images[0][..., ::-1])
    assert main(["classify", str(image), "--model", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err
    assert main(["classify", str(image), "--model", str(good)]) == 0  # the good file works


class _Fake:
    class_names = ("background", "ragweed")

    def predict_proba(self, crops):
        return np.tile([0.5, 0.5], (len(crops), 1))


DETECTOR_BAD = [
    ({"batch": 0}, "batch must be >= 1, got 0"),
    ({"batch": 2.5}, "batch must be an integer"),
    ({"scale": float("nan")}, "scale must be finite"),
    ({"scale": 1.0}, "scale must be > 1"),
    ({"iou_threshold": 2.0}, "iou_threshold must be in [0, 1], got 2.0"),
    ({"min_score": float("nan")}, "min_score must be finite"),
    ({"min_score": 5}, "min_score must be in [0, 1], got 5"),
    ({"min_green": -0.1}, "min_green must be in [0, 1]"),
    ({"window": 4}, "window must be >= 8"),
    ({"step": 0}, "step must be >= 1"),
    ({"min_size": 0}, "min_size must be >= 1"),
]


@pytest.mark.parametrize("params, message", DETECTOR_BAD, ids=[str(p) for p, _ in DETECTOR_BAD])
def test_detector_parameters_are_checked_in_the_constructor(params, message):
    with pytest.raises(ValueError) as info:
        SlidingWindowDetector(_Fake(), **params)
    assert message in str(info.value)


def test_valid_detector_parameters_are_kept():
    det = SlidingWindowDetector(_Fake(), window=32, step=4, scale=1.25, min_score=0.0,
                                iou_threshold=1.0, batch=np.int64(3))
    assert (det.window, det.step, det.scale, det.batch) == (32, 4, 1.25, 3)
    assert det.min_size == 32 and det.iou_threshold == 1.0


def test_nms_per_class_takes_lists_and_needs_one_label_per_box():
    """Plain lists (which nms takes) failed with "only integer scalar arrays ..."; labels
    shorter than the boxes dropped the unlabelled boxes silently, longer ones gave a raw
    IndexError."""
    boxes = [[0, 0, 10, 10], [1, 1, 11, 11], [50, 50, 60, 60]]
    scores = [0.9, 0.8, 0.7]
    assert nms_per_class(boxes, scores, ["a", "a", "b"]).tolist() == nms(boxes, scores).tolist()
    assert nms_per_class(boxes, scores, ["a", "b", "b"]).tolist() == [0, 1, 2]
    for labels in (["a", "a"], ["a", "a", "b", "c"]):
        with pytest.raises(ValueError, match=rf"one label per box: 3 boxes, labels shape "
                                             rf"\({len(labels)},\)"):
            nms_per_class(np.array(boxes, float), np.array(scores), labels)
    # no detections: an empty list is no boxes for both (it was refused as shape (0,))
    assert nms([], []).tolist() == [] and nms_per_class([], [], []).tolist() == []
    with pytest.raises(ValueError, match="one score per box: 0 boxes"):
        nms([], [0.5])


@pytest.mark.parametrize("scores", [["0.9", "0.8"], [True, False], [None, 0.5]])
def test_nms_scores_must_be_numbers(scores):
    """["0.9", "0.8"] was parsed and [True, False] ranked as 1 and 0, silently."""
    boxes = [[0, 0, 10, 10], [1, 1, 11, 11]]
    with pytest.raises(ValueError, match="scores must be numbers"):
        nms(boxes, scores)
    with pytest.raises(ValueError, match="scores must be numbers"):
        nms_per_class(boxes, scores, ["a", "a"])
    assert nms(boxes, np.array([0.8, 0.9], np.float32)).tolist() == [1]


@pytest.mark.parametrize("threshold, message", [
    (True, "iou_threshold must be a number, got True"),  # a threshold of 1: every box kept
    ("0.3", "iou_threshold must be a number, got '0.3'"),  # a '<=' TypeError
    (None, "iou_threshold must be a number, got None"),
    (1.5, r"iou_threshold must be in \[0, 1\], got 1.5"),
])
def test_nms_threshold_must_be_a_number_in_0_1(threshold, message):
    boxes, scores = [[0, 0, 10, 10], [1, 1, 11, 11]], [0.9, 0.8]
    with pytest.raises(ValueError, match=message):
        nms(boxes, scores, threshold)
    for b, s in ((boxes, scores), ([], [])):  # nms_per_class too, with or without boxes
        with pytest.raises(ValueError, match=message):
            nms_per_class(b, s, ["a"] * len(s), threshold)
    assert nms(boxes, scores, np.float32(0.3)).tolist() == [0]


class _Proba:
    """A classifier whose predict_proba gives ``value`` everywhere, or an array of ``shape``."""

    class_names = ("background", "pigweed", "ragweed")

    def __init__(self, value=None, shape=None):
        self.value, self.shape = value, shape

    def predict_proba(self, crops):
        if self.shape is not None:
            return np.zeros(self.shape)
        p = np.zeros((len(crops), 3))
        p[:, 1] = 1.0
        return p if self.value is None else np.full((len(crops), 3), self.value)


def test_detect_refuses_an_image_smaller_than_the_window():
    """An 80x80 image with the default 96 px window gave 0 detections and n_windows=0."""
    green = np.zeros((200, 200, 3), np.uint8)
    green[..., 1] = 200
    with pytest.raises(ValueError, match=r"image is 80x80 px, smaller than the detector's "
                                         r"window of 96 px"):
        SlidingWindowDetector(_Proba()).detect(green[:80, :80])
    with pytest.raises(ValueError, match=r"image is 200x100 px, .* min_size of 120 px"):
        SlidingWindowDetector(_Proba(), window=32, min_size=120).detect(green[:100])
    assert SlidingWindowDetector(_Proba()).detect(green[:96, :96]).n_windows == 1


@pytest.mark.parametrize("clf, message", [
    (_Proba(np.nan), "NaN or infinite"),  # was: no detections, silently
    (_Proba(5.0), r"outside \[0, 1\] \(from 5 to 5\)"),  # was: "score 5.0"
    (_Proba(shape=(1, 3)), r"shape \(1, 3\) for 25 windows; need \(25, 3\)"),
], ids=["nan", "five", "shape"])
def test_detect_checks_what_predict_proba_returns(clf, message):
    green = np.zeros((200, 200, 3), np.uint8)
    green[..., 1] = 200
    with pytest.raises(ValueError, match=rf"classifier.predict_proba returned .*{message}"):
        SlidingWindowDetector(clf).detect(green)
