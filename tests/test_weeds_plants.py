"""Plant patches -> classifier pieces: dihedral views, saving, blob maps, per-plant scores,
spray area, and the pixel vegetation model (no backbone needed: these are fast)."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.datasets.cwfid import load_cwfid, write_synthetic_cwfid
from agbot_lite.vision.learned_vegetation import PixelVegetationModel, pixel_features
from agbot_lite.vision.vegetation import mask_iou, segment_vegetation
from agbot_lite.weeds.plants import (
    PlantClassifier,
    dihedral_views,
    match_plants,
    plant_map,
    spray_area,
)


def test_dihedral_views_are_the_eight_distinct_symmetries():
    image = np.arange(2 * 3 * 3 * 1).reshape(2, 3, 3, 1)
    views = dihedral_views(image)
    assert len(views) == 8 and np.array_equal(views[0], image)
    flat = {v[0].tobytes() for v in views}
    assert len(flat) == 8  # an asymmetric image: all 8 views differ
    # each view is a rotation or a mirrored rotation of the original
    for v in views:
        assert any(
            np.array_equal(v[0], np.rot90(m, k))
            for m in (image[0], image[0][:, ::-1])
            for k in range(4)
        )
    with pytest.raises(ValueError, match="square"):
        dihedral_views(np.zeros((1, 3, 4, 3)))


def test_classifier_parameters_are_validated():
    with pytest.raises(ValueError, match="kind"):
        PlantClassifier("forest")
    with pytest.raises(ValueError, match="two distinct"):
        PlantClassifier(class_names=("weed", "weed"))
    with pytest.raises(ValueError, match="C must"):
        PlantClassifier(C=0)
    with pytest.raises(RuntimeError, match="not trained"):
        PlantClassifier().predict_proba(np.zeros((1, 8, 8, 3), np.uint8))


@pytest.mark.parametrize("kw, match", [
    # "ab" was the classes 'a' and 'b'; numbers and '' were taken as names
    ({"class_names": "ab"}, "class_names must be a sequence of class names, not 'ab'"),
    ({"class_names": [0, 1]}, "class names must be non-empty strings"),
    ({"class_names": ("crop", "")}, "class names must be non-empty strings"),
    # 'no' switched the augmentation / test-time augmentation on
    ({"augment": "no"}, "augment must be True or False, got 'no'"),
    ({"tta": "no"}, "tta must be True or False, got 'no'"),
    ({"progress": 0}, "progress must be True or False"),
])
def test_class_names_and_switches_are_checked(kw, match):
    with pytest.raises(ValueError, match=match):
        PlantClassifier(**kw)


def test_single_class_training_is_refused():
    with pytest.raises(ValueError, match="two classes.*crop"):
        PlantClassifier().fit(np.zeros((3, 8, 8, 3), np.uint8), np.zeros(3, int))


def test_training_needs_every_class():
    """Classes (a, b, c) and labels 0 and 2 only: the logistic head had two columns, so
    the 'c' plants came back as 'b'."""
    images = np.zeros((4, 8, 8, 3), np.uint8)
    for kind in ("transfer", "cnn"):
        clf = PlantClassifier(kind, ("a", "b", "c"), progress=False)
        with pytest.raises(ValueError, match=r"no example of the class\(es\) \['b'\]"):
            clf.fit(images, np.array([0, 0, 2, 2]))
        assert clf.head_ is None


def test_save_names_a_folder_or_a_missing_folder(tmp_path):
    """torch.save's 'Parent directory ... does not exist' for a new folder (WeedClassifier.save
    created it) and '[enforce fail at inline_container.cc:747] ... Is a directory' for a
    folder named no argument."""
    rng = np.random.default_rng(0)
    features = rng.normal(size=(20, 1280))
    clf = PlantClassifier(progress=False)
    clf.head_ = clf._fit_head(features, (features[:, 0] > 0).astype(int))
    clf.vegetation_ = None
    with pytest.raises(IsADirectoryError, match="it is a folder; give a file name"):
        clf.save(tmp_path)
    (tmp_path / "afile").write_text("x")
    with pytest.raises(NotADirectoryError, match="afile is a file, not a folder"):
        clf.save(tmp_path / "afile" / "m.pt")
    path = clf.save(tmp_path / "new" / "sub" / "m.pt")  # the folders are created
    assert PlantClassifier.load(path).class_names == ("crop", "weed")


def test_transfer_head_save_load_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    features = rng.normal(size=(40, 1280))
    labels = (features[:, 0] > 0).astype(int)
    clf = PlantClassifier(progress=False)
    clf.head_ = clf._fit_head(features, labels)
    clf.vegetation_ = None
    path = clf.save(tmp_path / "m.pt")
    back = PlantClassifier.load(path)
    assert back.class_names == ("crop", "weed") and back.kind == "transfer"
    np.testing.assert_allclose(
        back.head_.predict_proba(features), clf.head_.predict_proba(features), atol=1e-12
    )
    (tmp_path / "bad.pt").write_bytes(b"junk")
    with pytest.raises(ValueError, match=r"bad.pt is not a plant classifier file .*torch cannot "
                                         r"read it \(\w+\)$"):
        PlantClassifier.load(tmp_path / "bad.pt")


def _tampered(payload, **changes):
    """``payload`` with entries replaced (a value None removes the entry); heads copied."""
    out = {**payload, "weights": {k: v.clone() for k, v in payload["weights"].items()}}
    for key, value in changes.items():
        if value is None:
            del out[key]
        else:
            out[key] = value
    return out


def test_load_checks_the_stored_heads_and_names_the_file(tmp_path):
    """A head for other classes loaded and predicted two columns for three class names (or
    NaN), a missing entry was a bare KeyError ('params'), a cnn file for other classes
    torch's many-line size-mismatch report naming no file."""
    import torch

    from agbot_lite.weeds.models import EndToEndCNN
    from agbot_lite.weeds.train import WeedClassifier

    rng = np.random.default_rng(0)
    features = rng.normal(size=(40, 1280))
    clf = PlantClassifier(progress=False)
    clf.head_ = clf._fit_head(features, (features[:, 0] > 0).astype(int))
    good = torch.load(clf.save(tmp_path / "good.pt"), weights_only=True)
    nan = _tampered(good)
    nan["weights"]["coef"][0, 0] = float("nan")
    short = _tampered(good)
    short["weights"]["mean"] = short["weights"]["mean"][:100]
    cases = [
        (_tampered(good, class_names=["a", "b", "c"]),
         "the head weights are for the classes [0, 1], the file lists 3 class names"),
        (nan, "the head weight 'coef' holds NaN or infinite values"),
        (short, "the head weight 'scale' has shape (1280,), expected (100,)"),
        (_tampered(good, params=None), "has no 'params' entry"),
        (_tampered(good, class_names=[0, 1]), "class names must be non-empty strings"),
        (_tampered(good, format_version=True), "format version True unsupported"),
    ]
    cnn = PlantClassifier("cnn", progress=False)
    cnn.head_ = WeedClassifier("cnn", cnn.class_names, progress=False)
    cnn.head_.model_ = EndToEndCNN(2)
    good_cnn = torch.load(cnn.save(tmp_path / "cnn.pt"), weights_only=True)
    cases.append((_tampered(good_cnn, class_names=["a", "b", "c"]),
                  "the file lists 3 class names but these weights have 2 outputs"))
    for k, (payload, message) in enumerate(cases):
        path = tmp_path / f"bad{k}.pt"
        torch.save(payload, path)
        with pytest.raises(ValueError) as info:
            PlantClassifier.load(path)
        assert message in str(info.value) and str(path) in str(info.value)
    assert PlantClassifier.load(tmp_path / "good.pt").class_names == ("crop", "weed")
    assert PlantClassifier.load(tmp_path / "cnn.pt").kind == "cnn"


class ColourClassifier:
    """Stand-in for a PlantClassifier (duck-typed): weed when the patch centre is paler."""

    input_size = 32
    class_names = ("crop", "weed")

    def predict_proba(self, patches):
        g = patches[:, 14:18, 14:18, 1].mean(axis=(1, 2))
        weed = (g < 185).astype(float)  # synthetic crops have G = 200, weeds G = 170
        return np.stack([1 - weed, weed], axis=1)


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    return load_cwfid(write_synthetic_cwfid(tmp_path_factory.mktemp("c"), n_images=3, seed=3))


def test_plant_map_match_and_spray(synthetic):
    rec = synthetic[0]
    pmap = plant_map(rec.image, rec.mask, ColourClassifier(), margin=0.1, min_area=50)
    assert len(pmap.areas) == len(rec.plants) == 4  # one blob per (separate) plant
    assert set(np.unique(pmap.labels)) == set(range(5))
    scores = match_plants(pmap, rec.plants)
    n_weeds = sum(p.type == "weed" for p in rec.plants)
    assert scores["weeds_called"] == n_weeds and scores["crops_called_weed"] == 0
    assert scores["precision"] == 1.0 and scores["recall"] == 1.0
    sprayed = spray_area(pmap, buffer=0)
    weed_pixels = np.zeros(rec.mask.shape, bool)
    crop_pixels = np.zeros(rec.mask.shape, bool)
    for k, c in enumerate(pmap.predicted):
        (weed_pixels if c == 1 else crop_pixels)[pmap.labels == k + 1] = True
    assert sprayed[weed_pixels].all() and 0 < sprayed.mean() < 0.5
    assert spray_area(pmap, buffer=10).sum() > sprayed.sum()
    # a blob without any annotated plant that is called weed is a false alarm
    scores = match_plants(pmap, [p for p in rec.plants if p.type == "crop"])
    assert scores["false_alarm_blobs"] == n_weeds and scores["precision"] == 0.0
    with pytest.raises(ValueError, match="buffer"):
        spray_area(pmap, -1)
    for buffer in (2.5, float("nan")):  # reached the slicing as a TypeError
        with pytest.raises(ValueError, match="buffer must be an integer"):
            spray_area(pmap, buffer)
    # a misspelt class gave an empty spray map ("no weed here") and an unnamed tuple error
    with pytest.raises(ValueError, match="weed class 'Weed' is not one of the map's classes"):
        spray_area(pmap, 0, weed="Weed")
    with pytest.raises(ValueError, match="weed class 'Weed' is not one of the map's classes"):
        match_plants(pmap, rec.plants, weed="Weed")


def test_plant_map_checks_min_area(synthetic):
    """min_area=NaN kept no blob (a map saying 'no plant here'), '400' was a numpy error."""
    rec = synthetic[0]
    for min_area in (float("nan"), "400", -5):
        with pytest.raises(ValueError, match="plant_map: min_area must be a number"):
            plant_map(rec.image, rec.mask, ColourClassifier(), min_area=min_area)


def test_plant_map_refuses_what_is_not_a_plant_classifier(synthetic):
    """classifier=None was an AttributeError on 'class_names' after the blobs were cut."""
    rec = synthetic[0]
    for classifier in (None, "colour"):
        with pytest.raises(TypeError, match=r"plant_map: classifier must be a fitted "
                                            r"PlantClassifier \(input_size, class_names, "
                                            r"predict_proba\), got"):
            plant_map(rec.image, rec.mask, classifier)


def test_plant_map_without_vegetation(synthetic):
    rec = synthetic[0]
    pmap = plant_map(rec.image, np.zeros(rec.mask.shape, bool), ColourClassifier())
    assert len(pmap.areas) == 0 and not spray_area(pmap).any()
    scores = match_plants(pmap, rec.plants)
    assert scores["plants_missed"] == len(rec.plants) and scores["recall"] == 0.0


def test_pixel_vegetation_model_learns_and_round_trips(synthetic):
    train, test = synthetic[:2], synthetic[2]
    model = PixelVegetationModel(n_pixels=3000).fit(
        [r.image for r in train], [r.mask for r in train]
    )
    iou = mask_iou(model.predict(test.image), test.mask)
    assert iou > 0.9
    back = PixelVegetationModel.from_dict(model.to_dict())
    np.testing.assert_allclose(
        back.predict_proba(test.image), model.predict_proba(test.image), atol=1e-6
    )
    assert pixel_features(test.image).shape == test.image.shape[:2] + (10,)
    with pytest.raises(ValueError, match="one class"):
        PixelVegetationModel().fit([test.image], [np.zeros(test.mask.shape, bool)])
    with pytest.raises(RuntimeError, match="not fitted"):
        PixelVegetationModel().predict(test.image)


@pytest.mark.parametrize("key, value, match", [
    ("coef", np.full((1, 10), np.nan), "coef must be finite numbers"),  # predicted NaN
    ("intercept", [np.inf], "intercept must be finite numbers"),  # every pixel a plant
    ("scale", np.zeros(10), "scale must be > 0"),
    ("mean", np.zeros(9), r"mean has shape \(9,\), expected \(10,\)"),  # sklearn, later
    ("classes", [0, 1, 2], r"classes has shape \(3,\)"),  # numpy's AxisError, later
    ("classes", ["a", "b"], r"classes must be \[False, True\]"),
])
def test_pixel_vegetation_model_from_dict_checks_its_weights(synthetic, key, value, match):
    """A stored vegetation model with NaN weights predicted no vegetation anywhere and an
    infinite intercept vegetation everywhere, silently; other shapes failed at the first
    prediction inside scikit-learn or numpy."""
    model = PixelVegetationModel(n_pixels=500).fit([synthetic[0].image], [synthetic[0].mask])
    data = model.to_dict()
    with pytest.raises(ValueError, match=match):
        PixelVegetationModel.from_dict({**data, key: np.asarray(value).tolist()})
    assert PixelVegetationModel.from_dict(data).predict(synthetic[0].image).any()


def test_pixel_model_has_the_weight_count_its_module_doc_states(synthetic):
    import re

    from agbot_lite.vision import learned_vegetation

    stated = re.search(r"deliberately small: (\d+) weights", learned_vegetation.__doc__)
    model = PixelVegetationModel(n_pixels=2000).fit(
        [r.image for r in synthetic[:2]], [r.mask for r in synthetic[:2]]
    )
    head = model.model_[-1]
    assert stated is not None
    assert int(stated.group(1)) == head.coef_.size + head.intercept_.size


def test_pixel_model_on_real_cwfid_beats_nothing_but_chance(shared):
    """On two real images: trained on one, the model must segment the other about as well
    as the plain threshold (the full grouped comparison is in notebook 04e)."""
    root = shared / "data" / "cwfid"
    if not root.is_dir():
        pytest.skip(f"needs the CWFID images in {root}")
    from agbot_lite.datasets.cwfid import iter_cwfid

    a, b = list(iter_cwfid(root, ["002", "005"]))
    model = PixelVegetationModel(n_pixels=5000).fit([a.image], [a.mask])
    learned = mask_iou(model.predict(b.image), b.mask)
    plain = mask_iou(segment_vegetation(b.image, "rgb", index="exg").mask, b.mask)
    assert learned > plain - 0.02 and learned > 0.75


@pytest.mark.parametrize("scales", [(0,), (-1.0,), (float("nan"),), (1, True)])
def test_pixel_features_refuse_bad_scales(scales):
    """A sigma of 0, a negative or NaN one reached cv2.GaussianBlur as an OpenCV assertion."""
    image = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(ValueError, match="scales must be Gaussian sigmas"):
        pixel_features(image, scales=scales)
    assert pixel_features(image, scales=(1.5,)).shape == (8, 8, 7)
