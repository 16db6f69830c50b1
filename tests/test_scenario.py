"""Scenario simulation (synth.scenario): config checks, determinism, consistent ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from agbot_lite.synth.field import project_ground
from agbot_lite.synth.scenario import SPECIES, ScenarioConfig, camera_states, simulate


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
