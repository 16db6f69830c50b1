"""Plant context (shape, NIR/red statistics, distance to a crop row estimated from the image)
and the two-stage PlantClassifier that uses it.  No backbone: the embedding is replaced by
a cheap colour feature so that these tests are fast."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch

from agbot_lite.datasets.cwfid import load_cwfid, plant_patches, write_synthetic_cwfid
from agbot_lite.weeds.plant_context import (
    CONTEXT_NAMES,
    PlantSites,
    centroids,
    check_regions,
    cwfid_sites,
    fit_row,
    image_sites,
    region_features,
    row_distances,
)
from agbot_lite.weeds.plants import PlantClassifier, image_folds


def disc(shape, x, y, r):
    layer = np.zeros(shape, np.uint8)
    cv2.circle(layer, (x, y), r, 1, -1)
    return layer > 0


def test_region_shape_features_separate_a_disc_from_a_bar():
    image = np.zeros((100, 200, 3), np.uint8)
    image[..., 1] = 200  # bright "NIR"
    image[..., 0] = image[..., 2] = 50
    bar = np.zeros((100, 200), bool)
    bar[45:55, 20:180] = True
    feats = region_features(image, [disc((100, 200), 50, 50, 20), bar])
    names = list(CONTEXT_NAMES)
    elong, solid = feats[:, names.index("elongation")], feats[:, names.index("solidity")]
    assert elong[0] == pytest.approx(1.0, abs=0.1) and elong[1] > 10
    assert solid[0] > 0.95 and solid[1] > 0.95
    ndvi = feats[:, names.index("ndvi_mean")]
    np.testing.assert_allclose(ndvi, (200 - 50) / (200 + 50), atol=1e-9)


def test_row_is_estimated_from_the_regions_and_crop_weights():
    """Crops on the line x = 100 + 0.1 y, weeds off it: the crop-weighted row puts the crops
    near distance 0 and the weeds far; without weights the weeds pull the line."""
    shape = (400, 400)
    crops = [(round(100 + 0.1 * y), y) for y in (40, 140, 240, 340)]
    weeds = [(300, 90), (320, 200), (280, 310)]
    regions = [disc(shape, x, y, 10) for x, y in crops + weeds]
    cents = centroids(regions)
    crop_p = np.array([1.0] * 4 + [0.0] * 3)
    d = row_distances(cents, 400, crop_p)
    assert d[:4].max() < 0.01 and d[4:].min() > 0.3
    a, b = fit_row(cents[:4, :2], np.ones(4))
    assert a == pytest.approx(100, abs=1) and b == pytest.approx(0.1, abs=0.01)
    # one region alone: no row evidence, the neutral mid value
    assert row_distances(cents[:1], 400).tolist() == [0.5]


def test_context_never_reads_the_plant_types(tmp_path):
    """Swapping every crop/weed label of the annotations leaves the sites unchanged."""
    root = write_synthetic_cwfid(tmp_path / "a", n_images=3, seed=1)
    swapped = tmp_path / "b"
    for sub in ("images", "masks", "annotations"):
        (swapped / sub).mkdir(parents=True)
        for f in (root / sub).iterdir():
            data = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
            if sub == "annotations":
                data = data[..., [0, 2, 1]]  # green (crop) <-> red (weed)
            cv2.imwrite(str(swapped / sub / f.name), data)
    a, b = load_cwfid(root), load_cwfid(swapped)
    assert [p.type for r in a for p in r.plants] != [p.type for r in b for p in r.plants]
    sa, sb = cwfid_sites(a), cwfid_sites(b)
    order_a = np.lexsort(sa.cents.T[::-1])
    order_b = np.lexsort(sb.cents.T[::-1])
    np.testing.assert_allclose(sa.matrix()[order_a], sb.matrix()[order_b])


def test_bad_context_inputs_are_refused():
    shape = (50, 60)
    with pytest.raises(ValueError, match="region 0 has shape"):
        check_regions([np.ones((10, 10), bool)], shape)
    with pytest.raises(ValueError, match="region 1 is empty"):
        check_regions([disc(shape, 20, 20, 5), np.zeros(shape, bool)], shape)
    with pytest.raises(ValueError, match="weights"):
        fit_row(np.zeros((3, 2)), np.array([1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="no point"):
        fit_row(np.zeros((3, 2)), np.zeros(3))
    # a NaN height passed the "all at one height" test and a NaN x became the row's offset
    with pytest.raises(ValueError, match="points must be finite"):
        fit_row(np.array([[1.0, np.nan], [3.0, 4.0]]), np.ones(2))
    with pytest.raises(ValueError, match="points must be finite"):
        fit_row(np.array([[np.nan, 1.0], [3.0, 4.0], [5.0, 9.0]]), np.ones(3))
    cents = centroids([disc(shape, 20, 20, 5), disc(shape, 40, 30, 5)])
    with pytest.raises(ValueError, match="crop_proba"):
        row_distances(cents, 60, np.array([0.5, 1.5]))
    with pytest.raises(ValueError, match="width"):
        row_distances(cents, 0)
    with pytest.raises(ValueError, match="one row per plant"):
        PlantSites(np.zeros((2, 11)), cents, np.zeros(3), np.full(2, 60))
    with pytest.raises(ValueError, match="context must be"):
        PlantClassifier(context=("colour",))
    with pytest.raises(ValueError, match="kind='transfer'"):
        PlantClassifier("cnn", context=("log_area",))


def test_image_folds_never_share_an_image():
    groups = np.repeat(np.array(["002", "005", "006", "007", "008", "011"]), [3, 1, 4, 2, 5, 1])
    folds = list(image_folds(groups, 4))
    assert len(folds) == 4
    seen = np.zeros(len(groups), int)
    for train, test in folds:
        assert not set(groups[train]) & set(groups[test])
        seen[test] += 1
    assert (seen == 1).all()  # every plant is held out exactly once
    with pytest.raises(ValueError, match="at least two images"):
        list(image_folds(np.zeros(5), 3))
    for n_folds in (1, 0, 2.5):  # sklearn's message spoke of "n_splits", not the argument
        with pytest.raises(ValueError, match="n_folds must be an integer >= 2"):
            list(image_folds(groups, n_folds))


def colour_embedding(self, images, desc="features", batch=32):
    """Stand-in for the backbone: mean colour of the patch centre (weeds are paler)."""
    s = images.shape[1]
    centre = images[:, s // 4 : 3 * s // 4, s // 4 : 3 * s // 4].astype(np.float64)
    return np.column_stack([centre.mean(axis=(1, 2)), centre.std(axis=(1, 2))])


def test_two_stage_classifier_trains_saves_and_needs_sites(tmp_path, monkeypatch):
    monkeypatch.setattr(PlantClassifier, "embed", colour_embedding)
    records = load_cwfid(write_synthetic_cwfid(tmp_path / "d", n_images=6, seed=3))
    patches = plant_patches(records, size=32)
    sites = cwfid_sites(records)
    clf = PlantClassifier(context=("elongation", "row_distance_crop_weighted"), progress=False)
    clf.fit(patches.images, patches.labels, sites)
    proba = clf.predict_proba(patches.images, sites)
    assert proba.shape == (len(patches), 2) and np.allclose(proba.sum(1), 1)
    assert (proba.argmax(1) == patches.labels).mean() >= 0.9
    with pytest.raises(ValueError, match="PlantSites"):
        clf.predict_proba(patches.images)
    with pytest.raises(ValueError, match="plant sites for"):
        clf.predict_proba(patches.images, sites.subset(np.arange(3)))
    back = PlantClassifier.load(clf.save(tmp_path / "m.pt"))
    assert back.context == clf.context
    np.testing.assert_allclose(back.predict_proba(patches.images, sites), proba, atol=1e-9)
    # a whole-image map computes the sites of its blobs itself
    from agbot_lite.weeds.plants import plant_map

    pmap = plant_map(records[0].image, records[0].mask, back, min_area=50)
    assert len(pmap.proba) == len(records[0].plants)


def test_old_and_future_model_files(tmp_path):
    rng = np.random.default_rng(0)
    features = rng.normal(size=(30, 4))
    clf = PlantClassifier(progress=False)
    clf.head_ = clf._fit_head(features, (features[:, 0] > 0).astype(int))
    path = clf.save(tmp_path / "m.pt")
    payload = torch.load(path, weights_only=True)
    # a version-1 file (no context keys) still loads, as a patch-only classifier
    old = dict(payload, format_version=1, params=dict(payload["params"]))
    for key in ("context", "context_C", "inner_folds"):
        old["params"].pop(key)
    old.pop("context_weights")
    torch.save(old, tmp_path / "v1.pt")
    back = PlantClassifier.load(tmp_path / "v1.pt")
    assert back.context == ()
    torch.save(dict(payload, format_version=99), tmp_path / "v99.pt")
    with pytest.raises(ValueError, match="v99.pt: format version 99 unsupported"):
        PlantClassifier.load(tmp_path / "v99.pt")


def test_image_sites_match_cwfid_sites_for_the_same_regions(tmp_path):
    records = load_cwfid(write_synthetic_cwfid(tmp_path / "d", n_images=1, seed=4))
    rec = records[0]
    from agbot_lite.weeds.plant_context import plant_regions

    a = image_sites(rec.image, plant_regions(rec.plants, rec.image.shape[:2]), rec.number)
    np.testing.assert_allclose(a.matrix(), cwfid_sites(records).matrix())


def two_layer_embedding(self, images, desc="features", batch=32):
    """Stand-in for a two-layer backbone pass: the colour feature for the head, and for
    'block14' the mean colour of the patch border (a second, different view of the plant)."""
    head = colour_embedding(self, images)
    border = images.astype(np.float64).copy()
    s = images.shape[1]
    border[:, s // 8 : 7 * s // 8, s // 8 : 7 * s // 8] = np.nan
    block = np.column_stack([np.nanmean(border, axis=(1, 2)), np.nanstd(border, axis=(1, 2))])
    return [{"head": head, "block14": block}[name] for name in self.layers]


def test_two_layer_first_stage_weighs_both_logits_and_round_trips(tmp_path, monkeypatch):
    monkeypatch.setattr(PlantClassifier, "embed_layers", two_layer_embedding)
    records = load_cwfid(write_synthetic_cwfid(tmp_path / "d", n_images=6, seed=3))
    patches = plant_patches(records, size=32)
    sites = cwfid_sites(records)
    context = ("elongation", "row_distance_crop_weighted")
    clf = PlantClassifier(context=context, layers=("head", "block14"), progress=False)
    clf.fit(patches.images, patches.labels, sites)
    # one logistic head per layer, the second stage has a logit column for each
    assert set(clf.layer_heads_) == {"block14"}
    assert clf.context_head_[-1].coef_.shape == (1, len(context) + 2)
    proba = clf.predict_proba(patches.images, sites)
    assert (proba.argmax(1) == patches.labels).mean() >= 0.9
    back = PlantClassifier.load(clf.save(tmp_path / "m.pt"))
    assert back.layers == ("head", "block14")
    np.testing.assert_allclose(back.predict_proba(patches.images, sites), proba, atol=1e-9)
    # a file whose layer weights do not match its layers is refused, naming the file
    payload = torch.load(tmp_path / "m.pt", weights_only=True)
    torch.save(dict(payload, layer_weights={}), tmp_path / "broken.pt")
    with pytest.raises(ValueError, match="broken.pt: layer weights"):
        PlantClassifier.load(tmp_path / "broken.pt")


def test_version_2_files_load_as_head_only(tmp_path):
    rng = np.random.default_rng(1)
    features = rng.normal(size=(30, 4))
    clf = PlantClassifier(progress=False)
    clf.head_ = clf._fit_head(features, (features[:, 0] > 0).astype(int))
    payload = torch.load(clf.save(tmp_path / "m.pt"), weights_only=True)
    assert payload["format_version"] == 3
    old = dict(payload, format_version=2, params=dict(payload["params"]))
    old["params"].pop("layers")
    old.pop("layer_weights")
    torch.save(old, tmp_path / "v2.pt")
    back = PlantClassifier.load(tmp_path / "v2.pt")
    assert back.layers == ("head",) and back.layer_heads_ == {}
    np.testing.assert_allclose(
        back.head_.predict_proba(features), clf.head_.predict_proba(features), atol=1e-12
    )


@pytest.mark.parametrize("layers", [("head", "block3"), (), None, "head", ("head", "head")])
def test_bad_layer_names_are_refused_with_one_clear_error(layers):
    with pytest.raises(ValueError, match="layers must be a non-empty tuple of distinct names"):
        PlantClassifier(layers=layers, context=("log_area",))


def test_bad_layer_settings_are_refused():
    with pytest.raises(ValueError, match="several layers need context"):
        PlantClassifier(layers=("head", "block14"))
    with pytest.raises(ValueError, match="need kind='transfer', got kind='cnn'"):
        PlantClassifier("cnn", layers=("block14",))
    # inner_folds=2.5 was truncated to 2, epochs=2.5 failed late, seed=-1 inside torch
    for kw in ({"inner_folds": 2.5}, {"epochs": 2.5}, {"seed": -1}):
        with pytest.raises(ValueError, match=f"{next(iter(kw))} must be an integer"):
            PlantClassifier(**kw)


def test_pooled_features_tap_blocks_in_one_pass():
    from agbot_lite.weeds.models import EfficientNetLite0

    torch.manual_seed(0)
    net = EfficientNetLite0().eval()
    x = torch.randn(2, 3, 64, 64)
    with torch.inference_mode():
        block10, block14, head = net.pooled_features(x, (10, 14))
        np.testing.assert_allclose(head.numpy(), net.features(x).numpy(), atol=1e-5)
        # block 14 is the last 192-channel block; its pooled output equals a partial pass
        np.testing.assert_allclose(
            block14.numpy(), net.feature_map(x, upto=15).mean(dim=(2, 3)).numpy(), atol=1e-5
        )
    assert block10.shape == (2, 112) and block14.shape == (2, 192)
    with pytest.raises(ValueError, match="blocks must be in 0..15"):
        net.pooled_features(x, (16,))


def test_centroids_refuses_an_empty_region():
    """An empty region was the centroid (NaN, NaN) with numpy's 'Mean of empty slice'."""
    full = np.zeros((5, 5), bool)
    full[1:3, 2:4] = True
    with pytest.raises(ValueError, match="region 1 is empty"):
        centroids([full, np.zeros((5, 5), bool)])
    with pytest.raises(ValueError, match=r"region 1 has shape \(4, 4\)"):
        centroids([full, np.ones((4, 4), bool)])
    np.testing.assert_allclose(centroids([full]), [[2.5, 1.5, 4.0]])
    assert centroids([]).shape == (0, 3)
