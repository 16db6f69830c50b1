"""Camera variants (rows.variants): the truth moves with the image, exactly where it can."""

from __future__ import annotations

import re

import numpy as np
import pytest

from agbot_lite.datasets.crbd import CropRowTruth
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.synthetic import row_field
from agbot_lite.rows.variants import (
    STRESS_VARIANT_NAMES,
    Variant,
    apply_variant,
    mapped_truth_rows,
    mirror,
    photometric,
    rotate,
    shear,
    shift_down,
    stress_variants,
    transform_columns,
    transform_image,
    transform_truth,
    truth_fit_error,
    variant_by_name,
    zoom,
)


def perspective_truth(bottom_spacing: float = 60.0, horizon: float = -80.0,
                      vp_offset: float = 25.0, first_row: int = 20) -> CropRowTruth:
    """Straight rows through one vanishing point (horizon row ``horizon``, column
    ``160 + vp_offset``): the spacing shrinks linearly to 0 at the horizon."""
    rows = np.arange(first_row, 240, dtype=float)
    u = (rows - horizon) / (239 - horizon)
    return CropRowTruth(vp_offset + (7.0 - vp_offset) * u, bottom_spacing * u, first_row)


def tmg(truth: CropRowTruth) -> np.ndarray:
    """The truth's rows -1, 0, 1 in .tmg form (NaN above the first row)."""
    out = np.full((truth.height, 3), np.nan)
    out[truth.first_row:] = truth.columns(np.array([-1, 0, 1]))
    return out


def plant_centroids(image: np.ndarray, truth: CropRowTruth, ks=(-1, 0, 1)) -> np.ndarray:
    """Per truth image row and row k, the mean column of the green pixels within a third of
    a spacing of the truth's row k: (n, len(ks)), NaN where there are none."""
    exg = 2 * image[..., 1].astype(int) - image[..., 0] - image[..., 2]
    green = exg > 0.5 * np.percentile(exg, 99)  # leaves, whatever the exposure
    out = np.full((len(truth.rows), len(ks)), np.nan)
    xs = np.arange(truth.width)
    for i, y in enumerate(truth.rows):
        for j, k in enumerate(ks):
            x = truth.columns(k)[i]
            near = green[y] & (np.abs(xs - x) < truth.spacing[i] / 3)
            if near.sum() >= 3:
                out[i, j] = xs[near].mean()
    return out


# ------------------------------------------------------------------ exact truth maps
def test_zoom_scales_offset_and_spacing_about_the_bottom_centre():
    truth = perspective_truth()
    new = transform_truth(truth, zoom(1.2))
    # y' = 239 + 1.2 (y - 239): new row y' comes from y = 239 + (y' - 239) / 1.2
    y_old = 239 + (new.rows - 239) / 1.2
    d_old = np.interp(y_old, truth.rows, truth.spacing)
    c_old = np.interp(y_old, truth.rows, truth.offset)
    np.testing.assert_allclose(new.spacing, 1.2 * d_old, atol=1e-6)
    # x' = 159.5 + 1.2 (x - 159.5) with x = 160 + c
    np.testing.assert_allclose(new.offset, 1.2 * (160 + c_old - 159.5) + 159.5 - 160, atol=1e-6)
    assert new.first_row == 0  # zooming in crops the top: the truth fills the frame
    out = transform_truth(truth, zoom(0.8))
    assert out.first_row == int(np.ceil(239 + 0.8 * (20 - 239)))  # padded top, no truth


def test_shift_and_shear_and_mirror_are_exact():
    truth = perspective_truth()
    down = transform_truth(truth, shift_down(40))
    assert down.first_row == 60
    np.testing.assert_allclose(down.spacing, truth.spacing[:-40], atol=1e-9)
    np.testing.assert_allclose(down.offset, truth.offset[:-40], atol=1e-9)
    sheared = transform_truth(truth, shear(0.15))
    np.testing.assert_allclose(sheared.offset, truth.offset + 0.15 * (239 - truth.rows), atol=1e-6)
    np.testing.assert_allclose(sheared.spacing, truth.spacing, atol=1e-6)
    flipped = transform_truth(truth, mirror())
    np.testing.assert_allclose(flipped.spacing, truth.spacing, atol=1e-9)  # d' > 0
    np.testing.assert_allclose(flipped.offset, -1.0 - truth.offset, atol=1e-9)  # 319 - x
    for v in (zoom(1.2), zoom(0.8), shift_down(40), shear(-0.15), mirror()):
        assert truth_fit_error(truth, v) < 1e-6


def test_photometric_variants_leave_the_truth_and_geometry_alone():
    image, truth = row_field(spacing=60, offset=7)
    v = photometric(0.6, 60)
    new_image, new_truth = apply_variant(image, truth, v)
    np.testing.assert_allclose(new_truth.offset, truth.offset, atol=1e-9)
    np.testing.assert_allclose(new_truth.spacing, truth.spacing, atol=1e-9)
    assert new_truth.first_row == truth.first_row
    expected = np.clip(np.rint(image.astype(np.float32) * 0.6 + 60), 0, 255)
    np.testing.assert_array_equal(new_image, expected.astype(np.uint8))
    assert not v.geometric and zoom(1.2).geometric


def test_roll_truth_is_only_approximate_and_says_how_much():
    truth = perspective_truth()
    err = truth_fit_error(truth, rotate(5))
    assert 0.005 < err < 0.1  # rows converge, so a rolled image row sees unequal spacing
    assert truth_fit_error(truth, rotate(1)) < err / 3


# ------------------------------------------------------------------ image and truth agree
@pytest.mark.parametrize("name", STRESS_VARIANT_NAMES)
def test_transformed_plants_lie_on_the_transformed_truth(name):
    """On a synthetic frame whose rows are known, the green rows of the transformed image lie
    where the transformed truth puts them (to bilinear resampling and pixel rounding)."""
    image, truth = row_field(spacing=60, offset=7, tilt=0.08, bend=15, row_width=8)
    variant = variant_by_name(name)
    new_image, new_truth = apply_variant(image, truth, variant)
    assert new_image.shape == image.shape and new_image.dtype == np.uint8
    centres = plant_centroids(new_image, new_truth)
    expected = new_truth.columns(np.array([-1, 0, 1]))
    inside = np.isfinite(centres) & (expected > 8) & (expected < 312)
    assert inside.sum() > 0.8 * inside.size * 0.5
    err = np.abs(centres - expected)[inside]
    assert np.median(err) < 0.6 and err.max() < 2.0


def test_a_wrong_truth_map_would_be_caught():
    """The check above fails for a truth that was not moved (so it can fail)."""
    image, truth = row_field(spacing=60, offset=7, tilt=0.08, bend=15, row_width=8)
    new_image = transform_image(image, zoom(1.2))
    centres = plant_centroids(new_image, truth)
    expected = truth.columns(np.array([-1, 0, 1]))
    ok = np.isfinite(centres)
    assert np.median(np.abs(centres - expected)[ok]) > 2.0


# ------------------------------------------------------------------ round trips and CRDA
@pytest.mark.parametrize("variant", [zoom(1.2), zoom(0.8), shift_down(40), shear(0.15),
                                     mirror(), rotate(3)], ids=lambda v: v.name)
def test_transform_then_invert_gives_the_truth_back(variant):
    truth = perspective_truth()
    there = mapped_truth_rows(truth, variant)
    # map the point-wise rows back with the inverse map (its own rows k, read per image row)
    back = transform_columns(there[:, 4:7][:, ::-1] if variant.matrix[0, 0] < 0
                             else there[:, 4:7], variant.inverse())
    original = tmg(truth)
    ok = np.isfinite(back) & np.isfinite(original)
    assert ok[:, 1].sum() > 100
    np.testing.assert_allclose(back[ok], original[ok], atol=0.05)


@pytest.mark.parametrize("variant", stress_variants(), ids=lambda v: v.name)
def test_transported_truth_scores_one_on_the_transformed_truth(variant):
    truth = perspective_truth()
    new = transform_truth(truth, variant)
    assert crda(tmg(new), new) == pytest.approx(1.0)
    # the original rows carried into the variant's frame are the variant's truth
    assert crda(transform_columns(tmg(truth), variant), new) > 0.999


def test_transported_detection_keeps_its_error():
    """A detection 3 % of a spacing off stays 3 % off in every exact variant."""
    truth = perspective_truth()
    off = tmg(truth) + 0.03 * np.nan_to_num(
        np.concatenate([np.full(truth.first_row, np.nan), truth.spacing]))[:, None]
    score = crda(off, truth)
    for v in (zoom(1.2), zoom(0.8), shear(0.15), mirror()):
        assert crda(transform_columns(off, v), transform_truth(truth, v)) == pytest.approx(
            score, abs=0.01)


def test_transform_columns_keeps_gaps():
    truth = perspective_truth()
    cols = tmg(truth)
    cols[100:120, 0] = np.nan
    out = transform_columns(cols, shift_down(10))
    assert np.isnan(out[110:130, 0]).all() and np.isfinite(out[105, 0]) and np.isfinite(out[135, 0])
    assert np.isfinite(out[110:130, 1]).all()


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("make, message", [
    (lambda: zoom(0), "scale"),
    (lambda: zoom(float("nan")), "scale"),
    (lambda: shift_down(-1), "pixels"),
    (lambda: rotate(30), "degrees"),
    (lambda: shear(2), "slope"),
    (lambda: photometric(-1), "gain"),
    (lambda: photometric(channel_gains=(1, 0, 1)), "channel_gains"),
    (lambda: Variant("x", np.ones((3, 3))), "matrix"),
    (lambda: Variant("x", np.zeros((2, 3))), "invertible"),
    (lambda: Variant("x", gains=(1, 1)), "gains"),
    (lambda: Variant("x", offset=float("inf")), "offset"),
    (lambda: variant_by_name("fisheye"), "unknown variant"),
])
def test_bad_variant_parameters_are_refused(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_bad_images_truths_and_columns_are_refused():
    image, truth = row_field()
    with pytest.raises(ValueError, match="image"):
        transform_image(image[..., 0], zoom(1.2))
    with pytest.raises(ValueError, match="image"):
        transform_image(image.astype(float), zoom(1.2))
    with pytest.raises(ValueError, match="truth is for"):
        apply_variant(image[:200], truth, zoom(1.2))
    with pytest.raises(TypeError, match="CropRowTruth"):
        transform_truth(np.zeros(240), zoom(1.2))
    with pytest.raises(ValueError, match="columns"):
        transform_columns(np.zeros((240, 2)), zoom(1.2))
    with pytest.raises(ValueError, match="min_rows"):
        transform_truth(perspective_truth(first_row=230), shift_down(5))


# ------------------------------------------------------------------ scoring on a variant
def test_evaluate_folder_scores_the_variant_frame(tmp_path):
    import cv2

    from agbot_lite.datasets.crbd import write_crp, write_tmg
    from agbot_lite.rows.benchmark import evaluate_folder, make_detector
    from agbot_lite.rows.evaluate import rows_to_columns

    root = tmp_path / "data"
    for sub in ("images", "gt", "tmgem"):
        (root / sub).mkdir(parents=True)
    image, truth = row_field(spacing=70.0, offset=5.0, tilt=0.05, weeds=10, seed=1)
    cv2.imwrite(str(root / "images" / "crop_row_000.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    write_crp(truth, root / "gt" / "crop_row_000.crp")
    write_tmg(tmg(truth), root / "tmgem" / "crop_row_000.tmg")  # a perfect "published" result
    variant = zoom(0.8)
    scores = {s.method: s.crda for s in evaluate_folder(root, None, ["sliding", "tmgem"],
                                                        variant=variant)}
    # the published rows carried into the variant's frame still match its truth
    assert scores["tmgem"] > 0.99
    # the detector ran on the transformed image and was scored against the moved truth
    new_image, new_truth = apply_variant(image, truth, variant)
    result = make_detector("sliding").detect(new_image)
    assert scores["sliding"] == pytest.approx(
        crda(rows_to_columns(result.rows, *result.image_shape), new_truth))
    by_name = evaluate_folder(root, None, ["sliding"], variant="zoom-out-0.8")
    assert by_name[0].crda == pytest.approx(scores["sliding"])
    with pytest.raises(ValueError, match="unknown variant"):
        evaluate_folder(root, None, ["sliding"], variant="fisheye")
    with pytest.raises(TypeError, match="variant must be"):
        evaluate_folder(root, None, ["sliding"], variant=1.2)


def test_padding_is_soil_even_where_plants_cover_most_of_the_frame():
    image, truth = row_field(spacing=40, row_width=28)  # 70 % of the pixels are leaves
    fill = np.array(transform_image(image, zoom(0.8))[5, 5], float)
    exg = 2 * fill[1] - fill[0] - fill[2]
    assert exg < 10 and np.abs(fill - [125, 95, 70]).max() < 15  # the soil's colour


def test_stress_test_averages_seeds_per_variant(tmp_path):
    import cv2

    from agbot_lite.datasets.crbd import write_crp
    from agbot_lite.rows.benchmark import evaluate_folder, stress_test

    root = tmp_path / "data"
    for sub in ("images", "gt"):
        (root / sub).mkdir(parents=True)
    for k in range(2):
        image, truth = row_field(spacing=70.0, offset=5.0 * k, tilt=0.05, weeds=10, seed=k)
        cv2.imwrite(str(root / "images" / f"crop_row_{k:03d}.png"),
                    cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        write_crp(truth, root / "gt" / f"crop_row_{k:03d}.crp")
    result = stress_test(root, methods=["sliding"], variants=[zoom(1.2), mirror()],
                         seeds=(0, 10))
    assert [(r.variant, r.method) for r in result] == [
        ("original", "sliding"), ("zoom-1.2", "sliding"), ("mirror", "sliding")]
    plain = evaluate_folder(root, None, ["sliding"], variant=zoom(1.2))
    assert result[1].names == ("crop_row_000", "crop_row_001")
    # sliding windows do not depend on the seed: the seed average is the single run
    np.testing.assert_allclose(result[1].per_image, [s.crda for s in plain])
    assert result[1].mean_crda == pytest.approx(np.mean([s.crda for s in plain]))
    assert result[1].below == int(sum(s.crda < 0.5 for s in plain))
    seeded = stress_test(root, methods=["carolif"], variants=[mirror()], seeds=(0, 10))
    runs = [[s.crda for s in evaluate_folder(root, None, ["carolif"], variant=mirror(),
                                             settings={"random_state": seed})]
            for seed in (0, 10)]
    np.testing.assert_allclose(seeded[1].per_image, np.mean(runs, axis=0))
    with pytest.raises(ValueError, match="seeds"):
        stress_test(root, methods=["sliding"], seeds=())


def _folder(root, images_truths):
    import cv2

    from agbot_lite.datasets.crbd import write_crp, write_tmg

    for sub in ("images", "gt", "tmgem"):
        (root / sub).mkdir(parents=True)
    for k, (image, truth) in enumerate(images_truths):
        cv2.imwrite(str(root / "images" / f"crop_row_{k:03d}.png"),
                    cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        write_crp(truth, root / "gt" / f"crop_row_{k:03d}.crp")
        write_tmg(tmg(truth), root / "tmgem" / f"crop_row_{k:03d}.tmg")
    return root


def test_a_variant_name_is_built_for_each_image_size(tmp_path):
    from agbot_lite.rows.benchmark import evaluate_folder, make_detector
    from agbot_lite.rows.evaluate import rows_to_columns

    # a 640x480 frame: "mirror" must reflect about ITS centre column (the image flipped)
    image, truth = row_field(480, 640, spacing=120.0, offset=40.0, seed=3)
    root = _folder(tmp_path / "data", [(image, truth)])
    score = evaluate_folder(root, None, ["sliding"], variant="mirror")[0].crda
    flipped = np.ascontiguousarray(image[:, ::-1])
    result = make_detector("sliding").detect(flipped)
    expected = crda(rows_to_columns(result.rows, *result.image_shape),
                    transform_truth(truth, mirror(width=640)))
    assert score == pytest.approx(expected)
    np.testing.assert_array_equal(transform_image(image, mirror(width=640)), flipped)
    # the 320x240 mirror (it would fill the right half with soil) is refused on this frame
    with pytest.raises(ValueError, match="'mirror' is built for width 320 frames"):
        transform_image(image, mirror(width=320))


def test_an_image_the_variant_leaves_without_truth_stops_before_any_output(tmp_path):
    from agbot_lite.rows.benchmark import evaluate_folder

    image, truth = row_field(seed=1)
    short = CropRowTruth(truth.offset[-15:], truth.spacing[-15:], 225)  # the last 15 rows only
    root = _folder(tmp_path / "data", [(image, truth), (image, short)])
    out = tmp_path / "tmg"
    with pytest.raises(ValueError, match=r"crop_row_001\.png: variant 'horizon-down-40' leaves"):
        evaluate_folder(root, None, ["sliding"], variant="horizon-down-40", save_tmg=out)
    assert not list(out.rglob("*.tmg"))  # nothing written for the first image either


@pytest.mark.parametrize("kwargs, error, message", [
    ({"variants": "mirror"}, TypeError, "one: 'mirror'"),
    ({"variants": ["mirror", 3]}, TypeError, "int"),
    ({"variants": ["fisheye"]}, ValueError, "unknown variant"),
    ({"seeds": (0.7,)}, ValueError, "seeds"),
    ({"seeds": (True,)}, ValueError, "seeds"),
])
def test_stress_test_refuses_bad_variants_and_seeds_before_any_run(tmp_path, monkeypatch,
                                                                   kwargs, error, message):
    from agbot_lite.rows import benchmark

    calls = []
    monkeypatch.setattr(benchmark, "evaluate_folder", lambda *a, **k: calls.append(a))
    with pytest.raises(error, match=message):
        benchmark.stress_test(tmp_path, methods=["sliding"], **kwargs)
    assert not calls  # refused before the first (original) run


@pytest.mark.parametrize("make, error, message", [
    (lambda: photometric(offset="x"), ValueError, "offset must be a number"),
    (lambda: photometric(channel_gains=1.0), ValueError, "channel_gains must be three numbers"),
    (lambda: Variant("x", offset="a"), ValueError, "offset must be a number"),
    (lambda: zoom(1.2, height=0, width=-5), ValueError, "height must be an integer >= 2"),
    (lambda: mirror(width=1.5), ValueError, "width must be an integer >= 2"),
    (lambda: shear("steep"), ValueError, "slope must be a number"),
    (lambda: transform_image(row_field()[0], None), TypeError, "variant must be a Variant"),
    (lambda: transform_truth(row_field()[1], "mirror"), TypeError, "variant must be a Variant"),
    (lambda: transform_columns(np.zeros((240, 3)), None), TypeError, "variant must be"),
    (lambda: transform_truth(row_field()[1], zoom(1.2), min_rows=float("nan")), ValueError,
     "min_rows must be an integer >= 1"),
    (lambda: truth_fit_error(row_field()[1], zoom(1.2), ks=(7,)), ValueError, "ks must be"),
    # every row mapped far out of the frame: offsets of about 500000 px, no error
    (lambda: transform_truth(row_field()[1], zoom(1e6)), ValueError,
     r"'zoom-1e\+06' leaves 0 image rows of ground truth with the central crop row inside "
     r"the 320-pixel-wide frame \(fewer than min_rows=10\)"),
    (lambda: apply_variant(*row_field(), zoom(1e3)), ValueError, "leaves 0 image rows"),
])
def test_bad_arguments_give_one_clear_error_naming_them(make, error, message):
    with pytest.raises(error, match=message):
        make()


def test_a_variant_refuses_a_frame_of_another_size_than_it_is_built_for():
    """A 320x240 variant on a 160x120 frame moved the truth to nonsense without a word
    (mirror: bottom-row offset 159 px instead of -1 px): image, truth and detection are
    checked against the frame size the variant records; size-free variants take any."""
    image, truth = row_field(120, 160, spacing=40.0, offset=5.0, seed=2)
    for variant in (mirror(), variant_by_name("zoom-in-1.2"), shear(0.15), rotate(3)):
        with pytest.raises(ValueError, match=rf"'{re.escape(variant.name)}' is built for .*120"):
            apply_variant(image, truth, variant)
        with pytest.raises(ValueError, match="the truth is 160x120"):
            transform_truth(truth, variant)
    with pytest.raises(ValueError, match="the detection is"):
        transform_columns(np.full((120, 3), 80.0), shear(0.15))
    assert mirror().inverse().width == 320
    small = mirror(width=160)
    assert transform_truth(truth, small).offset[-1] == pytest.approx(-truth.offset[-1] - 1)
    for variant in (shift_down(10), photometric(0.6), Variant("own", np.eye(2, 3) * 1.0)):
        assert apply_variant(image, truth, variant)[0].shape == image.shape
    with pytest.raises(ValueError, match="height must be an integer >= 2"):
        Variant("x", height=1.5)


def test_a_variant_keeps_its_own_matrix_and_returns_a_new_image():
    # the variant shared the caller's matrix: made singular afterwards, it passed its own
    # invertibility check and warped to garbage; an identity variant handed back the
    # caller's image itself, so drawing on the "variant" drew on the original
    given = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 10.0]])
    v = Variant("down-10", given)
    given[1, 1] = 0.0
    assert v.matrix[1, 1] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        v.matrix[1, 1] = 0.0
    image, _ = row_field()
    for same in (photometric(), Variant("identity")):
        out = transform_image(image, same)
        assert out is not image and not np.shares_memory(out, image)
        np.testing.assert_array_equal(out, image)


def test_variant_frames_have_an_upper_bound_and_columns_must_be_numbers():
    """height=10**6 was taken (MAX_IMAGE_SIDE bounds every image the package makes), and
    string columns were parsed by transform_columns."""
    from agbot_lite.rows.variants import transform_columns, zoom

    with pytest.raises(ValueError, match="height must be at most MAX_IMAGE_SIDE = 16384"):
        zoom(1.2, height=10**6)
    with pytest.raises(ValueError, match="width must be at most MAX_IMAGE_SIDE"):
        zoom(1.2, width=10**6)
    with pytest.raises(ValueError, match="columns must be numbers"):
        transform_columns(np.full((240, 3), "100"), zoom(1.2))
    cols = np.full((240, 3), 100.0)
    assert transform_columns(cols, zoom(1.0)).shape == (240, 3)
