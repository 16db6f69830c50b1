"""Scenario simulation (synth.scenario): config checks, determinism, consistent ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.synth.field import project_ground
from agbot_lite.synth.scenario import (
    DEFAULT_RIG,
    MAX_SECTIONS,
    MIN_WEED_GAP,
    PAINTED,
    SPECIES,
    ScenarioConfig,
    boom_shake,
    camera_states,
    simulate,
)


@pytest.fixture(scope="module")
def occluded():
    return simulate(n_frames=12, fault="occluded", seed=3)


def test_bad_config_is_rejected():
    with pytest.raises(ValueError, match="unknown fault"):
        ScenarioConfig(fault="broken")
    with pytest.raises(ValueError, match="n_frames"):
        ScenarioConfig(n_frames=0)
    with pytest.raises(ValueError, match="zone"):
        ScenarioConfig(zone=(2.0, 1.0))


@pytest.mark.parametrize("progress", [1, "bar", True])
def test_simulate_refuses_a_progress_that_cannot_be_called(progress):
    # progress=1 failed after the first frame's renders: "'int' object is not callable"
    with pytest.raises(TypeError, match=r"simulate: progress must be None or a callable"):
        simulate(n_frames=1, fault="none", seed=0, progress=progress)


def test_same_seed_same_pixels():
    a = simulate(n_frames=2, fault="none", seed=5)
    b = simulate(n_frames=2, fault="none", seed=5)
    c = simulate(n_frames=2, fault="none", seed=6)
    assert np.array_equal(a.frames[1].views[2].image, b.frames[1].views[2].image)
    assert not np.array_equal(a.frames[1].views[2].image, c.frames[1].views[2].image)


def test_fault_states_follow_the_scenario():
    rng = np.random.default_rng(0)
    none = camera_states(ScenarioConfig(n_frames=60, fault="none"), rng)
    assert set(np.unique(none)) <= {"ok", "lost"} and (none == "lost").mean() < 0.15
    assert (camera_states(ScenarioConfig(n_frames=60, fault="none", lost_prob=0.0), rng)
            == "ok").all()
    faulty = camera_states(ScenarioConfig(n_frames=60, fault="faulty"), rng)
    assert (faulty[2] == "faulty").mean() > 0.6  # the right camera, most of the drive
    assert not (faulty[:2] == "faulty").any()
    assert (faulty[:2] == "blur").any()
    occ = camera_states(ScenarioConfig(n_frames=60, fault="occluded"), rng)
    assert set(np.flatnonzero((occ == "occluded").any(axis=0))) == set(range(12, 30))
    assert not (occ[1:] == "occluded").any()


def test_weeds_in_the_zone_are_seen_by_every_camera(occluded):
    sc = occluded
    seen = 0
    for fr in sc.frames:
        for wid in fr.in_zone:
            if wid < 0:
                continue
            weed = sc.weeds[wid]
            assert weed.species in SPECIES
            for view in fr.views:
                if view.state in ("occluded", "lost"):
                    continue
                assert wid in view.truth_boxes, (fr.index, view.name, wid)
                x0, y0, x1, y1 = view.truth_boxes[wid]
                u, v = project_ground(view.pose, weed.x, weed.y)
                assert x0 - 2 <= u <= x1 + 2 and y0 - 2 <= v <= y1 + 2  # the box holds the weed
                seen += 1
    assert seen > 10


def test_lost_frames_are_black():
    sc = simulate(n_frames=4, fault="none", seed=1, lost_prob=0.4)
    lost = [v for fr in sc.frames for v in fr.views if v.state == "lost"]
    assert lost
    for view in lost:
        assert view.image.max() == 0 and not view.truth_boxes


def test_occluder_hides_weeds(occluded):
    views = [fr.views[0] for fr in occluded.frames if fr.views[0].state == "occluded"]
    assert views
    for view in views:
        assert view.occluder.any()
        assert (view.weed_ids[view.occluder] == -1).all()
        mud = view.image[view.occluder].astype(float)
        assert mud[:, 1].mean() < mud[:, 0].mean()  # brown, not green


def test_boom_shake_is_seeded_bounded_and_switchable():
    cfg = ScenarioConfig(n_frames=400, seed=3)
    shake = boom_shake(cfg)
    assert shake.shape == (400, 4)
    assert np.array_equal(shake, boom_shake(cfg))
    assert not np.array_equal(shake, boom_shake(cfg.replace(seed=4)))
    assert np.all(shake[0] == 0)
    # the jitter has roughly the configured spread; bumps add rare larger jolts in roll/yaw
    assert 0.6 * cfg.sway_m < shake[1:, 3].std() < 1.4 * cfg.sway_m
    robust_std = np.median(np.abs(shake[1:, 2])) / 0.6745  # bumps barely move the median
    assert 0.6 * cfg.shake_deg[2] < robust_std < 1.6 * cfg.shake_deg[2]
    bumpy = boom_shake(cfg.replace(bump_prob=0.2, bump_deg=5.0))
    assert np.abs(bumpy[:, 1]).max() > np.abs(shake[:, 1]).max() + 1.0
    still = boom_shake(cfg.replace(shake_deg=(0, 0, 0), sway_m=0.0, bump_prob=0.0))
    assert not still.any()
    with pytest.raises(ValueError, match="shake_deg"):
        ScenarioConfig(shake_deg=(0.1, -1.0, 0.0))
    with pytest.raises(ValueError, match="bump_prob"):
        ScenarioConfig(bump_prob=1.5)


def test_steer_truth_ignores_the_shake_but_follows_the_drift():
    shaken = simulate(n_frames=6, fault="none", seed=1, lost_prob=0.0)
    calm = simulate(n_frames=6, fault="none", seed=1, lost_prob=0.0, shake_deg=(0, 0, 0),
                    sway_m=0.0, bump_prob=0.0)
    moved = 0
    for a, b in zip(shaken.frames, calm.frames, strict=True):
        assert a.drift == b.drift  # the shake does not steer the vehicle
        assert np.allclose(a.steer_truth.offset, b.steer_truth.offset, equal_nan=True)
        ok = np.isfinite(a.row_truth.offset) & np.isfinite(b.row_truth.offset)
        moved += int(np.abs(a.row_truth.offset[ok] - b.row_truth.offset[ok]).max() > 0.5)
    assert moved >= 3  # ...but it moves the rows in the images
    # without any vibration the image truth is the steady truth
    still = simulate(n_frames=3, fault="none", seed=1, lost_prob=0.0, vibration_deg=0.0,
                     shake_deg=(0, 0, 0), sway_m=0.0, bump_prob=0.0)
    for fr in still.frames:
        assert np.allclose(fr.steer_truth.offset, fr.row_truth.offset, equal_nan=True)
    # the steady truth follows the vehicle: drifted right, the row is seen further left
    far = max(shaken.frames, key=lambda fr: abs(fr.drift))
    d0, d1 = shaken.frames[0].steer_truth.offset, far.steer_truth.offset
    ok = np.isfinite(d0) & np.isfinite(d1)
    assert abs(far.drift) > 1e-3
    assert np.all(np.sign(d1[ok] - d0[ok]) == -np.sign(far.drift))


@pytest.mark.parametrize("field, value", [
    ("speed", float("nan")),          # passed "speed <= 0" and drove NaN metres per frame
    ("fps", float("inf")),
    ("zone", (float("nan"), 1.7)),
    ("seed", -1),
    ("weed_gap", (0.0, 1.0)),
    ("weed_radius", (0.12, 0.08)),
    ("lost_prob", 1.5),
    ("blur_share", -0.1),
    ("blur_length", 0),
    ("blur_bursts", 2.5),
    ("vibration_deg", -1.0),
    ("image_size", (320.0, 240)),
    ("image_size", (100000, 240)),     # would allocate gigabytes before failing
])
def test_every_scenario_knob_is_checked(field, value):
    with pytest.raises(ValueError, match=field):
        ScenarioConfig(**{field: value})


@pytest.mark.parametrize("field, value", [
    ("fps", True),                    # were read as 1: one frame a second, silently
    ("speed", True),
    ("blur_share", True),             # every frame of a stretch blurred
    ("lost_prob", True),              # every camera lost on every frame but the first
    ("bump_prob", True),
    ("fps", "10"),                    # were "'<=' not supported between 'str' and 'int'"
    ("blur_share", "0.5"),
    ("sway_m", "0.01"),
    ("drift_m", [0.1]),
    ("vibration_deg", np.array([0.1, 0.2])),  # "truth value of an array ... is ambiguous"
])
def test_scenario_scalar_knobs_must_be_numbers(field, value):
    with pytest.raises(ValueError, match=f"ScenarioConfig: {field} must be a finite number"):
        ScenarioConfig(**{field: value})
    assert ScenarioConfig(**{field: np.float64(0.5)}).replace() is not None


@pytest.mark.parametrize("field, value", [
    # a reordered rig ran, and the pipeline took views[1] (here "left") as its centre camera
    ("rig", (DEFAULT_RIG[1], DEFAULT_RIG[0], DEFAULT_RIG[2])),
    ("rig", (1, 2, 3)),                    # was an AttributeError inside simulate
    ("rig", DEFAULT_RIG[:2]),
    ("zone", (0.9, 1.7, 2.0)),             # was "too many values to unpack" in simulate
    ("zone", 1.7),
    ("sections", ((0, 1, 2),)),            # was "too many values to unpack" in simulate
    ("sections", ((0, 1), (0.5,))),
    ("sections", ()),
    # unbounded: every section is a line of weeds along the pass (10**6 never finished)
    ("sections", tuple((i / 100, (i + 1) / 100) for i in range(MAX_SECTIONS + 1))),
    ("weed_gap", (1.1,)),
    ("weed_radius", "ab"),
    ("shake_deg", (0.2, 0.6)),
])
def test_scenario_shapes_and_rig_are_checked(field, value):
    with pytest.raises(ValueError, match=f"ScenarioConfig: {field} must be"):
        ScenarioConfig(**{field: value})


@pytest.mark.parametrize("field, value", [
    ("zone", (0.9, 1e5)),           # simulate(n_frames=1) had not returned after 30 s
    ("zone", (0.9, 6.5)),           # beyond the painted strip: never a weed in the zone
    ("weed_gap", (1e-3, 1e-3)),     # 8511 weeds, about 30 s for one 64x48 frame
    ("weed_gap", (0.04, 1.0)),
    ("speed", 1e5),                 # a pass of 10 km for one frame, all filled with weeds
    ("speed", 61.0),                # more than 6 m per frame at 10 fps
])
def test_scenario_sizes_that_hang_simulate_are_refused(field, value):
    with pytest.raises(ValueError, match=f"ScenarioConfig: {field} must be"):
        ScenarioConfig(**{field: value})


def test_scenario_bounds_keep_the_documented_edges():
    cfg = ScenarioConfig(zone=(0.1, PAINTED[1]), weed_gap=(MIN_WEED_GAP, MIN_WEED_GAP),
                         speed=PAINTED[1] * 10.0, fps=10.0, sections=[(-1.0, 1.0)],
                         rig=list(DEFAULT_RIG))
    many = tuple((i / 100, (i + 1) / 100) for i in range(MAX_SECTIONS))
    assert len(ScenarioConfig(sections=many).sections) == MAX_SECTIONS
    assert cfg.zone == (0.1, 6.0) and cfg.weed_gap == (0.05, 0.05)
