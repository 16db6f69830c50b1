"""The demo's frame figure explains itself: legend, herbicide names, "nothing detected",
and camera/fault labels read from the pass (not fixed to the faulty-camera pass)."""

from __future__ import annotations

import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from agbot_lite.ablation import ABLATION_ROWS, run_scenario  # noqa: E402
from agbot_lite.widgets.robot import draw_frame, fault_note, pick_frame  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:.*non-interactive.*:UserWarning")


@pytest.fixture(scope="module")
def occluded():
    run, measures = run_scenario("occluded", 12, seed=0)
    return run, measures


def _texts(fig) -> list[str]:
    out = [t.get_text() for t in fig.texts]
    for leg in fig.legends:
        out += [t.get_text() for t in leg.get_texts()]
    for ax in fig.axes:
        out += [ax.get_title()] + [t.get_text() for t in ax.texts]
        if ax.get_legend() is not None:
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    return out


def test_frame_figure_has_a_legend_for_boxes_colours_and_lines(occluded):
    run, _ = occluded
    fig = draw_frame(run, pick_frame(run))
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    for species in ("cocklebur", "pigweed", "ragweed"):
        assert any(species in t and "box" in t for t in legend), legend
    for needed in ("outside the decision zone", "crop rows", "reference image row",
                   "fuzzy box confidence"):
        assert any(needed in t for t in legend), (needed, legend)
    assert all(t.get_fontsize() >= 8 for t in fig.legends[0].get_texts())
    plt.close(fig)


def test_frame_figure_names_herbicides_and_says_nothing_detected(occluded):
    run, _ = occluded
    empty = [i for i, f in enumerate(run.frames)
             if any(all(f.evidence[c][s] is None for c in range(3)) for s in range(2))]
    sprayed = [i for i, f in enumerate(run.frames) if any(f.spray)]
    assert empty and sprayed, "the 12-frame occluded pass should have both kinds of frame"
    texts = " | ".join(_texts(draw_frame(run, empty[0])))
    assert "nothing detected" in texts
    texts = " | ".join(_texts(draw_frame(run, sprayed[0])))
    # the herbicide by name (its target weed), not only the tank it sits in
    assert re.search(r"spray (cocklebur|pigweed|ragweed) herbicide \(tank [ABC]\)", texts)
    plt.close("all")


def test_fault_labels_follow_the_pass(occluded):
    run, measures = occluded
    states = run.scenario.states
    for i in range(len(run.frames)):
        titles = [ax.get_title() for ax in draw_frame(run, i).axes[:3]]
        for c, title in enumerate(titles):
            # each camera is labelled with its own state this frame, and only with it
            assert title.split("\n")[0].endswith(states[c, i].upper() if states[c, i] != "ok"
                                                 else "ok"), (i, title)
            assert "FAULTY" not in title
        plt.close("all")
    note = fault_note(run)
    assert note.startswith("occluded pass") and "left camera occluded" in note
    assert "right" not in note
    assert measures.fault_frames == {"left": int((states[0] == "occluded").sum())}
    labels = [label for label, _ in ABLATION_ROWS]
    assert not any("faulty" in label for label in labels)  # cameras are named by position
    assert {"raw left", "raw centre", "raw right"} <= {key for _, key in ABLATION_ROWS}


def test_plot_timeline_checks_its_section_and_configurations(occluded):
    """A section past the last was numpy's IndexError, configs="dempster" a KeyError 'd'
    (iterated by letter) and an unknown configuration a bare KeyError."""
    from agbot_lite.widgets.robot import plot_timeline

    run, _ = occluded
    n = run.truth().shape[1]
    with pytest.raises(ValueError, match=rf"section must be in \[0, {n - 1}\].*got {n}"):
        plot_timeline(run, n)
    with pytest.raises(ValueError, match="configs must be a sequence of configuration names"):
        plot_timeline(run, 0, "dempster")
    with pytest.raises(ValueError, match=r"unknown configuration\(s\) \['nope'\]"):
        plot_timeline(run, 0, ("nope",))
    plt.close("all")
