"""The synthetic field renderer: labels, exact crop-row truth, presets, drives."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.datasets.crbd import read_crp, write_crp
from agbot_lite.synth.field import (
    CROP,
    PRESETS,
    SOIL,
    WEED,
    FieldParams,
    ground_coordinates,
    project_ground,
    render_drive,
    render_field,
    render_image,
    row_centre,
    row_truth,
)


def crop_row_fraction(frame) -> np.ndarray:
    """For each crop pixel below the truth's first row: distance to the nearest truth line,
    as a fraction of the local row spacing d (0 on a line, 0.5 halfway between lines)."""
    truth = frame.truth
    v, u = np.nonzero(frame.labels == CROP)
    keep = v >= truth.first_row
    v, u = v[keep], u[keep]
    c = truth.offset[v - truth.first_row]
    d = truth.spacing[v - truth.first_row]
    q = (u - truth.width / 2 - c) / d
    return np.abs(q - np.rint(q))


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_frame_shapes_and_labels(preset):
    frame = render_field(preset, seed=3)
    assert frame.image.shape == (240, 320, 3) and frame.image.dtype == np.uint8
    assert frame.labels.shape == (240, 320) and frame.labels.dtype == np.uint8
    assert set(np.unique(frame.labels)) <= {SOIL, CROP, WEED}
    assert (frame.labels == CROP).mean() > 0.03
    assert frame.truth.height == 240 and frame.truth.width == 320
    assert frame.params == PRESETS[preset]


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"yaw_deg": 6.0, "lateral_offset": 0.2},
        {"roll_deg": 3.0, "pitch_deg": 50.0},
        {"curvature": 0.05},
    ],
)
def test_crp_truth_lines_pass_through_crop_pixels(overrides):
    frame = render_field("easy", seed=1, **overrides)
    frac = crop_row_fraction(frame)
    # plants have radius 0.10 m (+25 %) plus 0.02 m jitter on a 0.75 m row spacing: ~0.2 d
    assert np.mean(frac < 0.22) > 0.95
    # and the truth's central line runs over crop pixels much more often than chance
    truth = frame.truth
    cols = np.rint(truth.columns(0)).astype(int)
    inside = (cols >= 0) & (cols < truth.width)
    on_line = frame.labels[truth.rows[inside], cols[inside]] == CROP
    assert on_line.mean() > 2 * (frame.labels == CROP).mean()


def truth_line_coverage(frame, k: int) -> float:
    """Of the image rows where truth line ``k`` (-1, 0, 1) lies in the image, the fraction
    with a crop pixel within d/4 of it."""
    truth = frame.truth
    cols, hits = truth.columns(k), []
    for v, c, d in zip(truth.rows, cols, truth.spacing, strict=True):
        if 0 <= c < truth.width:
            lo, hi = int(max(0, c - d / 4)), int(min(truth.width, c + d / 4 + 1))
            hits.append((frame.labels[v, lo:hi] == CROP).any())
    return float(np.mean(hits)) if len(hits) >= 20 else 1.0


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"n_rows": 3},
        {"n_rows": 3, "yaw_deg": 6.0, "lateral_offset": 0.2},
        {"n_rows": 7, "lateral_offset": 1.5},  # the camera over row 1: row 0 is the edge
        {"n_rows": 4, "lateral_offset": -0.375, "curvature": 0.05},
    ],
)
def test_every_truth_line_runs_over_rendered_crop(overrides):
    frame = render_field("easy", seed=1, **overrides)
    for k in (-1, 0, 1):  # the truth ignored n_rows: lines over bare soil past the edge
        assert truth_line_coverage(frame, k) > 0.6, (overrides, k)


@pytest.mark.parametrize(
    "overrides, rendered_rows",
    [
        ({"n_rows": 1}, 1),
        ({"n_rows": 2}, 2),
        ({"n_rows": 7, "lateral_offset": 2.25}, 2),  # the camera over the edge row 0
        ({"n_rows": 7, "lateral_offset": 100.0}, 0),  # the field is 100 m to the right
        ({"n_rows": 7, "x0": -100.0}, 0),
    ],
)
def test_truth_refuses_rows_beyond_the_field(overrides, rendered_rows):
    params = FieldParams(**overrides)
    _, labels, _ = render_image(params, seed=1)
    # the image shows fewer than three rows (crop columns at the bottom, in row clusters)
    bottom = np.flatnonzero((labels[-40:] == CROP).any(axis=0))
    clusters = 0 if bottom.size == 0 else 1 + int(np.sum(np.diff(bottom) > 40))
    assert clusters == rendered_rows
    # the truth still reported three rows there (CRDA scored detectors on bare soil)
    with pytest.raises(ValueError, match=r"needs the central crop row and a rendered row on "
                                         r"each side.*n_rows="):
        render_field("easy", seed=1, **overrides)
    with pytest.raises(ValueError, match="lateral_offset="):
        row_truth(params)


def test_challenging_truth_holds_despite_weeds():
    frame = render_field("challenging", seed=2)
    assert (frame.labels == WEED).mean() > 0.02
    assert np.mean(crop_row_fraction(frame) < 0.2) > 0.95


def test_truth_equals_projection_of_row_centre_lines():
    params = PRESETS["easy"].replace(yaw_deg=5.0, lateral_offset=0.1)
    frame = render_field(params=params, seed=0)
    truth = frame.truth
    Y = np.linspace(0.8, 3.0, 30)

    def error(k: int, j: int) -> float:
        """Largest pixel gap between ground row k's projection and the truth's row j."""
        uv = project_ground(params, row_centre(params, k, Y), Y)
        v = uv[:, 1]
        ok = (v >= truth.first_row) & (v <= truth.height - 1)
        return float(np.max(np.abs(np.interp(v[ok], truth.rows, truth.columns(j)) - uv[ok, 0])))

    # the central ground row is the one the truth's row 0 follows; its neighbours must then
    # be the truth's rows -1 and +1, exactly (the truth is the projection, not an estimate)
    central = int(np.argmin([error(k, 0) for k in range(params.n_rows)]))
    assert 0 < central < params.n_rows - 1
    for j in (-1, 0, 1):
        assert error(central + j, j) < 0.05, j


def test_ground_projection_round_trip():
    params = FieldParams(yaw_deg=4.0, roll_deg=-2.0, pitch_deg=35.0, x0=0.3, y0=5.0)
    v, u = np.mgrid[0:240:17, 0:320:23]
    g = ground_coordinates(params, u, v)
    back = project_ground(params, g[..., 0], g[..., 1])
    np.testing.assert_allclose(back[..., 0], u, atol=1e-6)
    np.testing.assert_allclose(back[..., 1], v, atol=1e-6)


def test_horizon_shows_sky_and_no_plants():
    frame = render_field("easy", pitch_deg=12.0)
    sky = np.isnan(frame.ground[..., 0])
    assert sky[0].all() and not sky[-1].any()
    assert (frame.labels[sky] == SOIL).all()


def test_seeded_and_overridable():
    a = render_field("easy", seed=5)
    b = render_field("easy", seed=5)
    c = render_field("easy", seed=6)
    np.testing.assert_array_equal(a.image, b.image)
    assert not np.array_equal(a.labels, c.labels)
    same = render_field(params=PRESETS["challenging"], seed=5)
    np.testing.assert_array_equal(same.image, render_field("challenging", seed=5).image)
    none = render_field("easy", seed=5, weed_pressure=0.0)
    lots = render_field("easy", seed=5, weed_pressure=1.0, weed_patchiness=0.0)
    assert (none.labels == WEED).sum() == 0
    assert (lots.labels == WEED).mean() > 0.03


def test_lighting_presets_change_brightness():
    easy = render_field("easy").image.mean()
    assert render_field("dark").image.mean() < 0.6 * easy
    assert render_field("glare").image.mean() > 1.5 * easy


def test_truth_writes_as_crp(tmp_path):
    frame = render_field("challenging", seed=4)
    write_crp(frame.truth, tmp_path / "x.crp")
    back = read_crp(tmp_path / "x.crp")
    np.testing.assert_allclose(back.offset, frame.truth.offset, atol=1e-5)
    np.testing.assert_allclose(back.spacing, frame.truth.spacing, atol=1e-5)
    assert back.first_row == frame.truth.first_row


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="unknown preset"):
        render_field("muddy")
    with pytest.raises(TypeError, match="colour"):
        render_field("easy", colour=3)
    with pytest.raises(ValueError, match="pitch_deg"):
        render_field("easy", pitch_deg=95)
    with pytest.raises(ValueError, match="weed_pressure"):
        FieldParams(weed_pressure=1.5)
    with pytest.raises(ValueError, match="either preset"):
        render_field("easy", params=FieldParams())
    with pytest.raises(ValueError, match="seed"):
        render_field("easy", seed=-1)
    # height=10**6 used to allocate gigabytes (the machine's OOM killer stopped it)
    for size in ({"height": 10**6}, {"width": 320.5}, {"height": True}):
        with pytest.raises(ValueError, match="at most 4096 px|>= 16x16"):
            FieldParams(**size)
    # 2.5 rows failed inside rendering with an IndexError naming nothing
    for n_rows in (2.5, 0, True, 10**7, 1001):  # 10**7 hung
        with pytest.raises(ValueError, match=r"FieldParams: n_rows must be an integer in "
                                             r"\[1, 1000\]"):
            FieldParams(n_rows=n_rows)
    assert FieldParams(n_rows=1000).n_rows == 1000
    assert FieldParams(n_rows=np.int64(3)).n_rows == 3


@pytest.mark.parametrize("field, value", [
    ("glare_pos", [float("nan"), 0.0]),  # a list skipped the finiteness test: a black image
    ("glare_pos", (0.5,)),               # accepted, then an IndexError inside the renderer
    ("glare_pos", (0.5, 0.5, 0.5)),
    ("glare_pos", 0.5),
    ("soil_rgb", [128, 100, float("inf")]),
    ("gap_prob", True),                  # bools were read as 0 and 1
    ("exposure", True),
    ("plant_size", "0.1"),               # was "'<=' not supported between 'int' and 'str'"
])
def test_field_numbers_are_checked_whatever_their_container(field, value):
    with pytest.raises(ValueError, match=f"FieldParams: {field}"):
        FieldParams(**{field: value})


@pytest.mark.parametrize("step", [0, -8.0, float("nan"), float("inf"), True, "8"])
def test_row_truth_names_a_bad_sampling_step(step):
    # 0 was a ZeroDivisionError, -8 "does not see the ground", NaN numpy's "arange: cannot
    # compute length", True a step of one pixel, "8" a '+' TypeError
    with pytest.raises(ValueError, match=r"row_truth: step must be a number in \(0, "):
        row_truth(FieldParams(), step)
    assert np.allclose(row_truth(FieldParams(), np.float64(4.0)).offset,
                       row_truth(FieldParams()).offset, atol=1e-6)


@pytest.mark.parametrize("render", [
    lambda seed: render_field("easy", seed=seed),
    lambda seed: render_drive("easy", n_frames=1, seed=seed),
    lambda seed: render_image(FieldParams(width=32, height=24), seed=seed),
])
def test_a_bool_seed_is_refused(render):
    with pytest.raises(ValueError, match="seed must be a non-negative integer, got True"):
        render(True)  # was the scene of seed 1, silently


def test_drive_moves_forward_and_loses_frames():
    drive = render_drive("easy", n_frames=12, seed=0, lost_prob=0.3, speed=2.0, fps=10)
    assert len(drive.frames) == 12
    ys = [f.params.y0 for f in drive.frames]
    np.testing.assert_allclose(np.diff(ys), 0.2)
    assert drive.lost, "with lost_prob=0.3 some of 11 frames must be lost"
    for i in drive.lost:
        frame = drive.frames[i]
        assert frame.lost and frame.image.max() == 0 and (frame.labels == SOIL).all()
        assert len(frame.truth.offset) > 0
    kept = [f for f in drive.frames if not f.lost]
    # the scene is fixed on the ground: consecutive frames differ, but only by motion
    assert not np.array_equal(kept[0].labels, kept[1].labels)
    assert all(np.mean(crop_row_fraction(f) < 0.25) > 0.9 for f in kept)
    assert render_drive("easy", n_frames=6, lost_prob=0.0).lost == []


def test_drive_follows_curved_rows():
    drive = render_drive("easy", n_frames=8, seed=1, curvature=0.05, speed=3.0, fps=2,
                         vibration_deg=0.0, wander_deg=0.0, drift_m=0.0, lost_prob=0.0)
    centres = [f.truth.offset[-1] for f in drive.frames]
    # the vehicle steers along the curve: the central row stays near the image centre
    assert np.max(np.abs(centres)) < 20


def test_drive_rejects_bad_arguments():
    with pytest.raises(ValueError, match="n_frames"):
        render_drive("easy", n_frames=0)
    with pytest.raises(ValueError, match="lost_prob"):
        render_drive("easy", n_frames=3, lost_prob=1.0)


def test_samples_are_a_crbd_like_folder(tmp_path, monkeypatch):
    import json

    import cv2

    from agbot_lite.datasets.crbd import iter_crbd
    from agbot_lite.synth import field_samples

    monkeypatch.setattr(field_samples, "FRAMES_PER_PRESET", 2)  # CI-sized
    monkeypatch.setattr(field_samples, "DRIVE_FRAMES", 12)
    files = field_samples.make_samples(tmp_path / "field")
    assert all(p.is_file() for p in files)
    items = list(iter_crbd(tmp_path / "field"))
    assert len(items) == len(PRESETS) * field_samples.FRAMES_PER_PRESET
    item = next(i for i in items if i.name == "challenging_1")
    frame = render_field("challenging", seed=1)
    np.testing.assert_array_equal(item.load_image(), frame.image)  # PNG is lossless
    np.testing.assert_allclose(item.load_truth().offset, frame.truth.offset, atol=1e-5)
    labels = cv2.imread(str(tmp_path / "field" / "labels" / "challenging_1.png"),
                        cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(labels, frame.labels)
    meta = json.loads((tmp_path / "field" / "drive" / "drive.json").read_text())
    drive = list(iter_crbd(tmp_path / "field" / "drive"))
    assert len(drive) == field_samples.DRIVE_FRAMES == len(meta["frames"])
    for i in meta["lost"]:
        assert drive[i].load_image().max() == 0
    kept = [d for k, d in enumerate(drive) if k not in meta["lost"]]
    assert all(d.load_image().max() > 0 for d in kept)
    total = sum(p.stat().st_size for p in files)
    assert total < 3_000_000 * 12 / 30  # the full group (30 drive frames) stays under ~3 MB


@pytest.mark.parametrize("pose_seed", range(6))
def test_truth_holds_for_random_moderate_poses(pose_seed):
    rng = np.random.default_rng(pose_seed)
    pose = dict(pitch_deg=float(rng.uniform(28, 60)), yaw_deg=float(rng.uniform(-15, 15)),
                roll_deg=float(rng.uniform(-4, 4)), lateral_offset=float(rng.uniform(-0.3, 0.3)),
                curvature=float(rng.uniform(-0.04, 0.04)))
    frame = render_field("easy", seed=pose_seed, weed_pressure=0.0, **pose)
    assert np.mean(crop_row_fraction(frame) < 0.25) > 0.93, pose


def test_crop_mask_is_the_crop_part_of_the_plant_mask():
    frame = render_field("challenging", seed=3)
    crop, plants = frame.crop_mask, frame.plant_mask
    assert crop.shape == plants.shape == frame.image.shape[:2] and crop.dtype == bool
    assert crop.any() and (plants & ~crop).any()  # crop and weeds both present
    assert not (crop & ~plants).any()              # every crop pixel is a plant pixel


def test_iter_crbd_skips_a_folder_named_like_an_image(tmp_path):
    """A folder "x.png/" in images/ was yielded as an image (and failed when read)."""
    from agbot_lite.datasets.crbd import iter_crbd

    frame = render_field("easy", seed=0)
    (tmp_path / "images" / "x.png").mkdir(parents=True)
    (tmp_path / "gt").mkdir()
    import cv2

    cv2.imwrite(str(tmp_path / "images" / "a.png"), frame.image[..., ::-1])
    assert [item.name for item in iter_crbd(tmp_path)] == ["a"]


@pytest.mark.parametrize("kw", [{"seed": 2.5}, {"seed": -1}, {"n_frames": 2.5},
                                {"fps": float("inf")}, {"drift_m": float("inf")},
                                {"speed": float("nan")}])
def test_drive_checks_seed_frames_and_finite_motion(kw):
    """seed=2.5 was truncated to 2, fps=inf drove nowhere, drift_m=inf overflowed."""
    with pytest.raises(ValueError, match=next(iter(kw))):
        render_drive("easy", **({"n_frames": 2} | kw))
