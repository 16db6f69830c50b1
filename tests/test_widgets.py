"""The widget layer: interact shows things once, masks keep their colours, 04d's and 06c's
controls do what their labels say."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from IPython.core.formatters import DisplayFormatter  # noqa: E402

from agbot_lite import widgets  # noqa: E402
from agbot_lite.evidence import Frame  # noqa: E402
from agbot_lite.weeds import detect  # noqa: E402
from agbot_lite.widgets import evidence as wev  # noqa: E402
from agbot_lite.widgets import weeds as ww  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:.*non-interactive.*:UserWarning")


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def live(monkeypatch):
    monkeypatch.setenv("AGBOT_STATIC_WIDGETS", "0")


def _line(level=1):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, level])
    return fig


def _shown(obj) -> dict:
    """What IPython would display for a cell ending in ``obj`` (empty: nothing)."""
    data, _ = DisplayFormatter().format(obj)
    return data


def test_interact_static_draws_once_and_returns_nothing_displayable(monkeypatch):
    monkeypatch.setenv("AGBOT_STATIC_WIDGETS", "1")
    calls = []
    handle = widgets.interact(
        lambda level: calls.append(level) or _line(level),
        level=widgets.slider(3, 0, 10, 1, "level"),
    )
    assert calls == [3]
    assert isinstance(handle.result, plt.Figure)
    assert _shown(handle) == {}  # a cell ending in interact(...) without ';' shows it once


def test_interact_live_box_is_displayed_by_interact_only(live):
    calls = []
    level = widgets.slider(3, 0, 10, 1, "level")
    handle = widgets.interact(
        lambda level, colour: calls.append((level, colour)), level=level, colour="red"
    )
    assert _shown(handle) == {}
    assert handle.box.children[0].children == (level,) and handle.box.children[1] is handle.output
    level.value = 7
    assert calls == [(3, "red"), (7, "red")]


def test_interact_live_redraw_after_an_error_shows_only_the_new_figure(live, monkeypatch):
    """A draw failing after plt.subplots left its half-drawn figure open; the inline
    backend's plt.show() shows every open figure, so the next redraw showed it again."""
    shown = []

    def inline_show(*args, **kwargs):  # as matplotlib-inline: show all open figures, close
        shown.append([plt.figure(n).axes[0].get_title() for n in plt.get_fignums()])
        plt.close("all")

    monkeypatch.setattr(plt, "show", inline_show)

    def draw(level):
        fig, ax = plt.subplots()
        ax.set_title(f"level {level}")
        if level == 7:
            raise ValueError("no figure at level 7")
        return fig

    level = widgets.slider(3, 0, 10, 1, "level")
    widgets.interact(draw, level=level)
    with pytest.raises(ValueError, match="no figure at level 7"):
        level.value = 7
    assert plt.get_fignums() == []
    level.value = 5
    assert shown == [["level 3"], ["level 5"]]  # was [..., ["level 7", "level 5"]]


def _white_fraction(fig, ax) -> float:
    """Share of white pixels inside ``ax`` once the figure is rendered."""
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    x0, y0, x1, y1 = ax.get_window_extent().extents.astype(int)
    h = rgba.shape[0]
    patch = rgba[h - y1 + 2 : h - y0 - 2, x0 + 2 : x1 - 2, :3]
    return float(np.mean(np.all(patch == 255, axis=-1)))


@pytest.mark.parametrize(("image", "white"), [
    (np.ones((20, 30), bool), 1.0),
    (np.zeros((20, 30), bool), 0.0),
    (np.full((20, 30), 255, np.uint8), 1.0),
    # int64 (a mask .astype(int)) was drawn on int64's range: 0 and 1 the same mid grey
    (np.ones((20, 30), np.int64), 1.0),
    (np.zeros((20, 30), np.int64), 0.0),
    (np.repeat([[0, 1]], 20, axis=0).repeat(15, axis=1).astype(np.int32), 0.5),
    (np.full((20, 30), 3, np.int64), 1.0),
])  # fmt: skip
def test_show_gray_keeps_an_all_true_mask_white(image, white):
    fig, ax = plt.subplots()
    widgets.show_gray(ax, image)
    ax.axis("off")
    assert _white_fraction(fig, ax) == pytest.approx(white, abs=0.02)


def test_exg_threshold_figure_draws_an_all_plant_mask_white():
    from agbot_lite.widgets.tour import draw_exg_threshold

    image = np.zeros((24, 32, 3), np.uint8)
    image[..., 1] = 200  # all green: ExG > -0.2 everywhere
    fig = draw_exg_threshold(image, np.ones((24, 32), bool), threshold=-0.2)
    assert _white_fraction(fig, fig.axes[2]) > 0.98


def test_segmentation_figure_draws_an_all_plant_mask_white():
    from agbot_lite.widgets.vision import draw_segmentation

    image = np.full((24, 32, 3), 40, np.uint8)
    image[..., 1] = 250
    image[:, 16, 1] = 120  # one dull column, closed by the morphology: an all-plant mask
    fig = draw_segmentation(image, threshold=0.5, morphology="open-close", kernel_size=3)
    mask = fig.axes[2].images[0].get_array()
    assert np.asarray(mask).all(), "test image should give an all-plant mask"
    assert _white_fraction(fig, fig.axes[2]) > 0.98


@pytest.mark.parametrize("top_y, bottom_y, tl, tr, bl, br", [
    (155, 83, 72, 138, 280, 310),  # a truth point on the horizon line: "lie on the horizon"
    (238, 239, 100, 200, 0, 320),  # a 1-px band: apply_homography called its H "singular"
])  # fmt: skip
def test_top_view_widget_positions_draw_the_truth_instead_of_failing(
    top_y, bottom_y, tl, tr, bl, br
):
    """Slider positions top_view_widget allows, whose quad TopViewWarp accepts, made
    draw_top_view fail while mapping the truth rows into the top view."""
    from agbot_lite.synth.field import render_field
    from agbot_lite.widgets.vision import draw_top_view

    frame = render_field("easy", seed=0)
    src = [[tl, top_y], [tr, top_y], [br, bottom_y], [bl, bottom_y]]
    fig = draw_top_view(frame.image, src, (120, 80), frame.truth, margin=20)
    top = fig.axes[1]
    assert len(top.images) == 1 and len(top.lines) == 3
    # the truth points drawn are those on the quad's side of the horizon line, none folded
    from agbot_lite.vision.homography import TopViewWarp

    H = TopViewWarp(np.array(src, float), (120, 80), margin=20).H
    side = np.sign((H @ [*np.mean(src, axis=0), 1.0])[2])
    for k, line in zip((-1, 0, 1), top.lines, strict=True):
        w = np.c_[frame.truth.columns(k), frame.truth.rows, np.ones(frame.truth.height)] @ H[2]
        assert np.array_equal(np.isfinite(line.get_xydata()).all(axis=1), w * side > 1e-12)


def _detections(scores, boxes):
    boxes = np.asarray(boxes, float)
    scores = np.asarray(scores, float)
    labels = tuple("ragweed" for _ in scores)
    return detect.Detections(boxes[:0], scores[:0], (), boxes, scores, labels, 10, 8)


def test_threshold_view_filters_candidates_then_runs_nms():
    det = _detections(
        [0.95, 0.9, 0.5, 0.35],
        [[0, 0, 10, 10], [1, 1, 11, 11], [50, 50, 60, 60], [100, 0, 110, 10]],
    )
    high = ww.threshold_view(det, 0.7, 0.2)
    assert len(high.candidates) == 2 and high.scores.tolist() == [0.95]  # overlap suppressed
    low = ww.threshold_view(det, 0.3, 0.2)
    assert sorted(low.scores.tolist()) == [0.35, 0.5, 0.95]
    assert ww.threshold_view(det, 0.3, 1.0).scores.tolist() == [0.95, 0.9, 0.5, 0.35]
    image = np.zeros((120, 120, 3), np.uint8)
    titles = {ww.draw_thresholds(image, det, s, 0.2).axes[0].get_title() for s in (0.3, 0.6, 0.9)}
    assert len(titles) == 3  # the min-score slider changes the figure over its range


SENSORS = [
    {"A": 0.41, "B": 0.29, "C": 0.30},
    {"A": 0.0, "B": 0.9, "C": 0.1},
    {"A": 0.58, "B": 0.07, "AC": 0.35},
]


def test_replace_sensor_refuses_masses_above_one():
    frame = Frame("ABC")
    m = wev.replace_sensor(SENSORS, frame, 1, 0.3, 0.7)
    assert m[1]["B"] == pytest.approx(0.7) and m[1]["C"] == pytest.approx(0.0)
    with pytest.raises(ValueError, match=r"m\(A\) \+ m\(B\) <= 1"):
        wev.replace_sensor(SENSORS, frame, 1, 0.3, 0.9)


def test_faulty_sensor_widget_caps_m_b_visibly(live, monkeypatch):
    drawn = []
    real = wev.draw_faulty_sensor
    monkeypatch.setattr(
        wev, "draw_faulty_sensor", lambda **kw: drawn.append((kw["m_a"], kw["m_b"])) or real(**kw)
    )
    handle = wev.faulty_sensor_widget(SENSORS, Frame("ABC"), index=1, m_a=0.0, m_b=0.9)
    m_a, m_b = handle.controls["m_a"], handle.controls["m_b"]
    assert m_b.max == pytest.approx(1.0)
    m_a.value = 0.3
    assert m_b.max == pytest.approx(0.7) and m_b.value == pytest.approx(0.7)  # the cap shows
    m_a.value = 0.0
    assert m_b.max == pytest.approx(1.0) and m_b.value == pytest.approx(0.7)
    assert drawn[0] == (0.0, 0.9) and all(a + b <= 1 + 1e-9 for a, b in drawn)
    assert (0.3, pytest.approx(0.7)) in drawn
    title = real(SENSORS, Frame("ABC"), 1, 0.3, 0.7).axes[0].get_title()
    assert "m(C) = 1 - m(A) - m(B) = 0.00" in title


def test_fuzzy_plots_default_to_rgb_like_the_rest_of_the_package():
    """A red RGB image shows red by default; ``order="bgr"`` swaps the channels."""
    from agbot_lite.widgets import fuzzy as wf

    red = np.zeros((40, 60, 3), np.uint8)
    red[..., 0] = 255
    corners = np.array([[10.0, 10.0], [20.0, 10.0], [20.0, 20.0]])
    box = (5, 5, 30, 30)
    figures = {
        "corners": wf.plot_corners(red, red, corners, corners),
        "overlay": wf.plot_overlay(red),
        "pair": wf.plot_pair_boxes(red, red, box, box),
    }
    for name, fig in figures.items():
        for ax in fig.axes:
            shown = np.asarray(ax.images[0].get_array())
            assert tuple(shown[0, 0]) == (255, 0, 0), name
    fig = wf.plot_pair_boxes(red, red, box, box, order="bgr")
    assert tuple(np.asarray(fig.axes[0].images[0].get_array())[0, 0]) == (0, 0, 255)


def test_no_text_below_8_pt_in_the_figure_code():
    """Every call of the package's figure code that sets a font (legends, titles, tick
    labels, annotations) uses at least 8 pt (the house rule for figures): an explicit
    ``fontsize`` below 8 fails, and the style's legend default (``set_style``) is 8."""
    import ast
    from pathlib import Path

    import agbot_lite
    from agbot_lite.plotting import set_style

    root = Path(agbot_lite.__file__).parent
    small = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.Call):
                continue
            for kw in node.keywords:
                if (kw.arg == "fontsize" and isinstance(kw.value, ast.Constant)
                        and isinstance(kw.value.value, (int, float)) and kw.value.value < 8):
                    where = f"{path.relative_to(root)}:{node.lineno}"
                    small.append(f"{where} fontsize={kw.value.value}")
    assert not small, small
    with matplotlib.rc_context():
        set_style()
        assert matplotlib.rcParams["legend.fontsize"] >= 8


@pytest.mark.parametrize("image, error, match", [
    (np.array([["a", "b"], ["c", "d"]]), TypeError, "image must hold numbers"),
    (np.zeros((3, 3, 2)), ValueError, r"image must be a non-empty \(H, W\) or \(H, W, 3\)"),
    (np.zeros((0, 3)), ValueError, "image must be a non-empty"),
])
def test_show_gray_refuses_what_is_not_an_image(image, error, match):
    """A string image was matplotlib's "Image data of dtype <U1 cannot be converted to
    float" (gray_limits had returned (None, None) for it), (H, W, 2) matplotlib's shape
    error."""
    _, ax = plt.subplots()
    with pytest.raises(error, match=match):
        widgets.show_gray(ax, image)
    with pytest.raises(TypeError, match="image must hold numbers"):
        widgets.gray_limits(np.array(["a"]))


@pytest.mark.parametrize("static", [True, False])
def test_interact_needs_a_drawing_function(monkeypatch, static):
    """interact(3, ...) was "'int' object is not callable" (live: only at the first
    redraw, inside the output widget)."""
    monkeypatch.setenv("AGBOT_STATIC_WIDGETS", "1" if static else "0")
    with pytest.raises(TypeError, match="interact: draw must be a drawing function, got int"):
        widgets.interact(3, a=1)


def test_draw_histograms_names_no_image_and_a_title_count_that_does_not_match():
    """[] was matplotlib's 'Number of columns must be a positive integer, not 0'; two images
    with one title a zip(strict=True) error."""
    from agbot_lite.widgets.vision import draw_histograms

    image = np.random.default_rng(0).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="draw_histograms: images is empty"):
        draw_histograms([], [])
    with pytest.raises(ValueError, match="one title per image, got 1 titles for 2 images"):
        draw_histograms([image, image], ["a"])
    fig = draw_histograms((image for _ in range(2)), ("a", "b"))  # any iterables
    assert [ax.get_title() for ax in fig.axes] == ["a", "b"]
    plt.close("all")
