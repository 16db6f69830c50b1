"""Bad input to the plotting helpers of ``agbot_lite.widgets``: one ValueError or TypeError
that names the argument and what was wrong, instead of an AttributeError, IndexError or
matplotlib shape error from deep inside, or a figure drawn silently from garbage."""

from __future__ import annotations

from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from agbot_lite.weeds import detect  # noqa: E402
from agbot_lite.widgets import evidence as wev  # noqa: E402
from agbot_lite.widgets import fuzzy as wf  # noqa: E402
from agbot_lite.widgets import robot as wrob  # noqa: E402
from agbot_lite.widgets import rows as wr  # noqa: E402
from agbot_lite.widgets import vision as wv  # noqa: E402
from agbot_lite.widgets import weeds as ww  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:.*non-interactive.*:UserWarning")


IMAGE = np.zeros((40, 60, 3), np.uint8)
IMAGE[..., 1] = 150
_BOXES = np.array([[2, 2, 20, 20], [30, 5, 50, 30]], float)
DETECTIONS = detect.Detections(_BOXES, np.array([0.9, 0.8]), ("ragweed", "pigweed"), _BOXES,
                               np.array([0.9, 0.8]), ("ragweed", "pigweed"), 10, 8)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@dataclass
class _History:
    """What ``draw_curves`` reads of a training History (the real one needs torch)."""

    train_loss: list = field(default_factory=lambda: [1.0, 0.6, 0.4])
    train_acc: list = field(default_factory=lambda: [0.5, 0.7, 0.8])
    val_loss: list = field(default_factory=list)
    val_acc: list = field(default_factory=list)
    best_epoch: int = 2

    @property
    def epochs(self) -> int:
        return len(self.train_loss)


@pytest.mark.parametrize("histories, match", [
    ({"a": 3}, r"histories\['a'\] must be a training History .*got int"),  # AttributeError
    ({}, "histories is empty"),                                     # an empty figure
    ([_History()], "histories must be a dict of run name to History, got list"),
    ({"a": _History(train_acc=[0.5])}, r"histories\['a'\]: train_acc has 1 values for 3 "
                                       "epochs"),                   # matplotlib's shape error
    ({"a": _History(val_loss=[1.0])}, r"histories\['a'\]: val_loss has 1 values for 3 epochs"),
    ({"a": _History(train_loss=[], train_acc=[])}, r"histories\['a'\] has no epoch"),
])
def test_draw_curves_names_the_run_that_is_not_a_history(histories, match):
    with pytest.raises(ValueError, match=f"draw_curves: {match}"):
        ww.draw_curves(histories)


def test_draw_curves_still_draws_train_and_validation_curves():
    fig = ww.draw_curves({"a": _History(val_loss=[1.1, 0.7, 0.5], val_acc=[0.4, 0.6, 0.7])})
    a1, a2 = fig.axes
    assert [tuple(line.get_ydata()) for line in a1.lines[:2]] == [(0.5, 0.7, 0.8),
                                                                   (0.4, 0.6, 0.7)]
    assert len(a2.lines) == 2


_ERRORS = {"least_squares": 0.4, "ransac": 0.5}


@pytest.mark.parametrize("errors, thesis, match", [
    ({"ransac": np.nan}, None, r"errors\['ransac'\] must be a finite number >= 0 \(px/point\), "
                               "got nan"),          # drawn as no bar, as if the error were 0
    ({"ransac": np.inf}, None, r"errors\['ransac'\] must be a finite number"),
    ({"ransac": -1.0}, None, r"errors\['ransac'\] must be a finite number >= 0"),  # below 0
    ({"ransac": "1.2"}, None, r"errors\['ransac'\] must be a finite number"),  # a category
    ({}, None, "errors must be a non-empty mapping"),               # an empty figure
    ([0.4], None, "errors must be a non-empty mapping"),            # a TypeError
    (_ERRORS, {"prosac": 1.9}, r"thesis names estimator\(s\) \['prosac'\] that errors lacks"),
    (_ERRORS, {"ransac": "x"}, r"thesis\['ransac'\] must be a finite number >= 0 or NaN"),
    (_ERRORS, {"ransac": -2.0}, r"thesis\['ransac'\] must be a finite number >= 0 or NaN"),
    (_ERRORS, [1.6], "thesis must be a mapping"),
])
def test_plot_error_bars_refuses_errors_it_cannot_draw(errors, thesis, match):
    with pytest.raises(ValueError, match=f"plot_error_bars: {match}"):
        wf.plot_error_bars(errors, thesis)


def test_plot_error_bars_marks_a_missing_thesis_value():
    """NaN in ``thesis`` (or no entry) is documented as missing: no bar, and "n/a" on it."""
    fig = wf.plot_error_bars(_ERRORS, {"least_squares": 1.62, "ransac": np.nan})
    ax = fig.axes[0]
    ours, theirs = ax.containers
    assert [b.get_height() for b in ours] == [0.4, 0.5]
    assert theirs[0].get_height() == 1.62 and np.isnan(theirs[1].get_height())
    assert [t.get_text() for t in ax.texts] == ["n/a"]
    assert [t.get_text() for t in wf.plot_error_bars(_ERRORS).axes[0].texts] == []


@pytest.mark.parametrize("kwargs, error, match", [
    ({"image": IMAGE.astype(float)}, TypeError, "image must have dtype uint8"),  # clipped
    ({"image": IMAGE[..., 0]}, ValueError, r"image must be a 3-channel colour image"),
    ({"detections": None}, ValueError, "detections must be a detector's Detections, got "
                                       "NoneType"),                 # an AttributeError
    ({"truth_boxes": [[0, 0, 5]]}, ValueError, r"truth_boxes must be a \(K, 4\) array"),
    ({"truth_boxes": [[0, 0, 5, np.nan]]}, ValueError, r"truth_boxes must be a \(K, 4\)"),
    ({"truth_boxes": _BOXES, "truth_labels": ["ragweed"]}, ValueError,
     r"truth_labels must give one label per true box \(2\)"),    # an IndexError
])
def test_draw_detections_checks_image_detections_and_truth(kwargs, error, match):
    args = {"image": IMAGE, "detections": DETECTIONS} | kwargs
    with pytest.raises(error, match=f"draw_detections: {match}"):
        ww.draw_detections(**args)


def test_draw_detections_draws_boxes_and_truth():
    fig = ww.draw_detections(IMAGE, DETECTIONS, _BOXES + 1, ["a", "b"])
    ax = fig.axes[0]
    assert len(ax.patches) == 4  # two true, two detected
    assert [t.get_text() for t in ax.texts] == ["a", "b", "ragweed 0.90", "pigweed 0.80"]


_NAMES = ["cocklebur", "pigweed", "ragweed"]
_PROBS = np.full((5, 3), 1 / 3)


@pytest.mark.parametrize("kwargs, match", [
    ({"visible": np.ones((4, 3))}, r"visible must be .* of the shape of probs \(5, 3\)"),
    ({"visible": np.full((5, 3), np.nan)}, "visible must be finite leaf areas >= 0"),
    ({"scenario": ["a"] * 3}, r"scenario must give one situation name per frame \(5\)"),
    ({"class_names": _NAMES[:2]}, r"class_names must give one name per column of probs \(3\)"),
    ({"class_names": _NAMES + ["x"]}, r"class_names must give one name per column"),
    ({"probs": np.zeros((0, 3)), "visible": np.zeros((0, 3)), "scenario": []},
     r"probs must be a non-empty \(T, n_classes\) array"),
    ({"probs": np.full((5, 3), np.nan)}, "probs must be .* finite probabilities"),
])
def test_draw_sequence_refuses_shapes_that_do_not_match(kwargs, match):
    """Two class names for three columns drew two classes silently; the others were
    IndexErrors, matplotlib's size error or numpy's zero-size reduction error."""
    args = {"probs": _PROBS, "visible": np.ones((5, 3)), "scenario": ["a"] * 5,
            "class_names": _NAMES} | kwargs
    with pytest.raises(ValueError, match=f"draw_sequence: {match}"):
        ww.draw_sequence(**args)


def test_draw_sequence_takes_lists_and_draws_each_class():
    """Lists were "'list' object has no attribute 'max'"."""
    fig = ww.draw_sequence(_PROBS.tolist(), np.ones((5, 3)).tolist(), ["a"] * 3 + ["b"] * 2,
                           _NAMES)
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.lines[:3]] == [f"P({n})" for n in _NAMES]
    assert [t.get_text() for t in ax.texts] == ["a", "b"]


_CURVE = ([0, 10, 20], [0.9, 0.8, 0.6])


@pytest.mark.parametrize("curves, thesis, match", [
    ({"a": ([0, 10, 20], [0.9, 0.8])}, None, r"curves\['a'\] must hold as many levels as "
                                            "accuracies"),       # matplotlib's shape error
    ({"a": [0.9, 0.8, 0.6]}, None, r"curves\['a'\] must be a pair"),  # an unpacking error
    ({"a": ([0, 10, 20], [90, 80, 60])}, None, r"curves\['a'\] accuracies must be fractions"),
    ({"a": ([0, 10, np.nan], [0.9, 0.8, 0.6])}, None, r"curves\['a'\] levels must be finite"),
    ({}, None, "curves must be a non-empty dict"),                     # an empty figure
    ({"a": _CURVE}, np.nan, r"thesis must be a number in \[0, 1\] or None, got nan"),  # no line
    ({"a": _CURVE}, "0.9", r"thesis must be a number in \[0, 1\] or None"),
])
def test_draw_accuracy_curves_refuses_curves_it_cannot_draw(curves, thesis, match):
    with pytest.raises(ValueError, match=f"draw_accuracy_curves: {match}"):
        ww.draw_accuracy_curves(curves, "level", "t", thesis)


def test_draw_accuracy_curves_still_draws_curves_and_the_thesis_line():
    ax = ww.draw_accuracy_curves({"a": _CURVE}, "level", "t", thesis=0.95).axes[0]
    assert list(ax.lines[0].get_ydata()) == [0.9, 0.8, 0.6]
    assert list(ax.lines[1].get_ydata()) == [0.95, 0.95]


_CORNERS = np.array([[5.0, 5.0], [20.0, 8.0], [40.0, 30.0]])


@pytest.mark.parametrize("corners, match", [
    (np.zeros((0, 2)), r"shape \(0, 2\)"),                 # was an IndexError
    (np.zeros((3, 3)), r"shape \(3, 3\)"),                 # was an unpacking error
    (np.full((3, 2), np.nan), r"shape \(3, 2\) and dtype float64"),  # drawn as no corner
    ([["a", "b"]], r"shape \(1, 2\) and dtype <U1"),
])
def test_plot_corners_and_overlay_check_their_corners(corners, match):
    with pytest.raises(ValueError, match=r"plot_corners: left_corners must be a non-empty "
                                         rf"\(N, 2\) array of finite \(x, y\) px, got {match}"):
        wf.plot_corners(IMAGE, IMAGE, corners, _CORNERS)
    with pytest.raises(ValueError, match=rf"plot_overlay: mapped_corners must be .*{match}"):
        wf.plot_overlay(IMAGE, _CORNERS, corners)


def test_plot_corners_and_overlay_take_lists_of_corners():
    """A list of corners was "list indices must be integers or slices, not tuple"."""
    fig = wf.plot_corners(IMAGE, IMAGE, _CORNERS.tolist(), _CORNERS)
    assert [ax.get_title() for ax in fig.axes[:2]] == ["left camera: 3 corners",
                                                       "right camera: 3 corners"]
    ax = wf.plot_overlay(IMAGE, _CORNERS.tolist(), _CORNERS.tolist()).axes[0]
    assert [len(c.get_offsets()) for c in ax.collections] == [3, 3]


@pytest.mark.parametrize("tables, match", [
    ({"a": {"near": (np.nan, 0.5)}}, r"tables\['a'\]\['near'\] must be \(IoU before, IoU "
                                     r"after\), each in \[0, 1\], got \(nan, 0.5\)"),
    ({"a": {"near": (50.0, 60.0)}}, r"tables\['a'\]\['near'\] must be"),  # % drawn as 5000 %
    ({"a": {"near": ("x", 0.5)}}, r"tables\['a'\]\['near'\] must be"),  # a category axis
    ({"a": {"near": 0.5}}, r"tables\['a'\]\['near'\] must be"),  # 'float' not subscriptable
    ({"a": {}}, r"tables\['a'\] must be a non-empty mapping"),
    ({}, "tables must be a non-empty mapping"),                         # an empty figure
    ([1], "tables must be a non-empty mapping"),                        # an AttributeError
])
def test_plot_iou_vs_distance_refuses_what_is_not_a_pair_of_ious(tables, match):
    with pytest.raises(ValueError, match=f"plot_iou_vs_distance: {match}"):
        wf.plot_iou_vs_distance(tables)


def test_plot_iou_vs_distance_draws_percentages():
    ax = wf.plot_iou_vs_distance({"a": {"near": (0.1, 0.8), "far": (0.3, 0.9)}}).axes[0]
    assert [list(line.get_ydata()) for line in ax.lines] == [[10.0, 30.0], [80.0, 90.0]]


@dataclass
class _Run:
    """What ``clustering_figure`` reads of a clusterer run."""

    labels: np.ndarray
    name: str = "kmeans"
    ms: float = 1.0
    n_clusters: int = 2
    ari: float = float("nan")


_POINTS = np.array([[0.0, 0.0], [1.0, 1.0], [10.0, 0.0], [11.0, 1.0], [5.0, 5.0]])


@pytest.mark.parametrize("points, runs, match", [
    (_POINTS, [_Run(np.zeros(4, int))], r"runs\[0\].labels must hold one integer label per "
                                        r"point \(5\), got shape \(4,\)"),  # boolean-index
    (_POINTS, [_Run(np.full(5, 0.5))], r"runs\[0\].labels must hold one integer label"),
    (_POINTS, [], "runs is empty"),               # "Number of columns must be a positive ..."
    (np.zeros((5, 3)), [_Run(np.zeros(5, int))], r"points must be a non-empty \(N, 2\) array"),
    (np.full((5, 2), np.nan), [_Run(np.zeros(5, int))], r"points must be .* finite"),
])
def test_clustering_figure_refuses_labels_that_do_not_fit_the_points(points, runs, match):
    with pytest.raises(ValueError, match=f"clustering_figure: {match}"):
        wr.clustering_figure(points, runs)


def test_clustering_figure_draws_noise_black_and_one_panel_per_run():
    labels = np.array([0, 0, 1, 1, -1])
    fig = wr.clustering_figure(_POINTS.tolist(), [_Run(labels), _Run(labels, "hdbscan")])
    assert [ax.get_title().split("\n")[0] for ax in fig.axes] == ["kmeans", "hdbscan"]
    noise, clustered = fig.axes[0].collections
    assert len(noise.get_offsets()) == 1 and len(clustered.get_offsets()) == 4


@pytest.mark.parametrize("scores, match", [
    ({"carolif": [np.nan, 0.5]}, r"scores\['carolif'\] must be a non-empty sequence of CRDAs "
                                 r"in \[0, 1\], got \[nan, 0.5\]"),   # mean "nan", lower curve
    ({"carolif": []}, r"scores\['carolif'\] must be a non-empty"),  # an empty curve, a warning
    ({"carolif": "0.5"}, r"scores\['carolif'\] must be"),           # numpy's ufunc error
    ({"carolif": [[0.5, 0.7]]}, r"scores\['carolif'\] must be"),
    ({"carolif": [72.9]}, r"scores\['carolif'\] must be"),          # a CRDA in %
    ({}, "scores must be a non-empty mapping"),                     # an empty figure
])
def test_cumulative_crda_figure_refuses_scores_that_are_not_crdas(scores, match):
    with pytest.raises(ValueError, match=f"cumulative_crda_figure: {match}"):
        wr.cumulative_crda_figure(scores)


def test_cumulative_crda_figure_draws_the_fraction_at_least_s():
    line = wr.cumulative_crda_figure({"carolif": [0.2, 0.6, 1.0, 0.0]}).axes[0].lines[0]
    assert line.get_label() == "carolif (mean 0.450)"
    y = line.get_ydata()
    assert (y[0], y[20], y[21], y[60], y[61], y[100]) == (1.0, 0.75, 0.5, 0.5, 0.25, 0.25)


@pytest.mark.parametrize("kwargs, match", [
    ({"results": {}}, "results must be a non-empty mapping"),  # "Number of columns must be ..."
    ({"scores": {"hough": 0.5}}, r"scores has no CRDA for \['tmgem'\]"),  # a bare KeyError
    ({"results": {"tmgem": np.zeros((40, 2))}}, r"draw_columns: columns must be the \(H, 3\) "
                                                r".tmg form .*got shape \(40, 2\)"),  # IndexError
])
def test_methods_panel_checks_results_scores_and_columns(kwargs, match):
    args = {"image": IMAGE, "results": {"tmgem": np.full((40, 3), 30.0)}} | kwargs
    if "scores" in kwargs:
        args["results"] = {"hough": np.full((40, 3), 20.0), "tmgem": np.full((40, 3), 30.0)}
    with pytest.raises(ValueError, match=match):
        wr.methods_panel(**args)


def test_methods_panel_titles_each_method_with_its_score():
    fig = wr.methods_panel(IMAGE, {"tmgem": np.full((40, 3), 30.0)}, scores={"tmgem": 0.25})
    ax = fig.axes[0]
    assert ax.get_title() == "tmgem 0.25" and len(ax.lines) == 3


_GRID = np.zeros((2, 8, 8, 3), np.uint8)


@pytest.mark.parametrize("images, error, match", [
    (_GRID.astype(float), TypeError, r"images\[0\] must have dtype uint8"),  # clipped to white
    (_GRID[0], ValueError, r"images must be an \(N, H, W, 3\) array, got shape \(8, 8, 3\)"),
    (_GRID[..., 0], ValueError, r"images must be an \(N, H, W, 3\) array"),
    ([_GRID[0], _GRID[0, ..., 0]], ValueError, r"images\[1\] must be a 3-channel colour"),
    ("ab", TypeError, "images must be an .* got str"),  # matplotlib's "dtype <U1" error
])
def test_draw_grid_checks_each_image(images, error, match):
    """One (H, W, 3) image with H labels was drawn as H grey strips; float images were
    clipped to white."""
    with pytest.raises(error, match=f"draw_grid: {match}"):
        ww.draw_grid(images, [0, 1] * (len(images) // 2) + [0] * (len(images) % 2), ["a", "b"])


def test_draw_grid_takes_an_array_or_a_list_of_images():
    for images in (_GRID, list(_GRID)):
        fig = ww.draw_grid(images, [0, 1], ["a", "b"], ncols=2)
        assert [ax.get_title() for ax in fig.axes] == ["a", "b"]
        plt.close(fig)


@pytest.fixture(scope="module")
def fusion():
    from agbot_lite.fuzzy.bb_fusion import bb_fusion_system

    return bb_fusion_system()


def test_plot_variable_refuses_an_unknown_term_and_a_value_off_the_range(fusion):
    """highlight="zzz" highlighted nothing, and value=1e6 drew its line off the terms with
    the degrees of the range's end, both silently."""
    with pytest.raises(ValueError, match=r"plot_variable: highlight must be a term of "
                                         r"'IoU_overlap' \(\[.*'too_close'.*\]\) or None, got "
                                         "'zzz'"):
        wf.plot_variable(fusion, "IoU_overlap", highlight="zzz")
    with pytest.raises(ValueError, match=r"plot_variable: value 1000000.0 is outside the range "
                                         r"\[0, 50\] of 'IoU_overlap'"):
        wf.plot_variable(fusion, "IoU_overlap", value=1e6)
    assert not plt.get_fignums()  # checked before a figure was made


def test_plot_variable_clips_a_value_for_a_clipping_system(fusion):
    from agbot_lite.fuzzy import FuzzySystem

    clipping = FuzzySystem(fusion.name, fusion.inputs, fusion.outputs, fusion.rules,
                           out_of_range="clip")
    ax = wf.plot_variable(clipping, "IoU_overlap", value=1e6, highlight="too_close")
    assert list(ax.lines[-1].get_xdata()) == [50.0, 50.0]
    widths = {line.get_label().split(" ")[0]: line.get_linewidth() for line in ax.lines[:-1]}
    assert widths.pop("too_close") == 2.2 and set(widths.values()) == {1.2}


class _Ablation:
    """What ``plot_ablation`` reads of an Ablation: its scenarios and table rows."""

    def __init__(self, faults=("none", "occluded")):
        self.measures = dict.fromkeys(faults)

    def rows(self):
        return [{"stage": s, **{f"{f}: {k}": v for f in self.measures
                                for k, v in (("species", 0.5), ("decided", 0.6),
                                             ("spray", 0.7), ("herbicide", 0.4))}}
                for s in ("raw", "fused")]


def test_plot_ablation_names_an_unknown_metric_and_an_empty_ablation():
    """metric="accuracy" was the bare KeyError 'none: accuracy'; no scenario a
    ZeroDivisionError."""
    with pytest.raises(ValueError, match=r"plot_ablation: metric must be one of \['species', "
                                         r"'decided', 'spray', 'herbicide'\], got 'accuracy'"):
        wrob.plot_ablation(_Ablation(), "accuracy")
    with pytest.raises(ValueError, match="plot_ablation: the ablation has no scenario"):
        wrob.plot_ablation(_Ablation(()), "species")
    ax = wrob.plot_ablation(_Ablation(), "herbicide").axes[0]
    assert [b.get_height() for b in ax.patches] == [0.4] * 4
    assert ax.get_ylabel() == "herbicide use"


@pytest.mark.parametrize("masses, label", [
    (("0.1", 0.2), "m_a"),    # was numpy's "ufunc 'isfinite' not supported for the input types"
    ((0.1, True), "m_b"),     # was read as a mass of 1
    ((0.1, None), "m_b"),
])
def test_replace_sensor_names_a_mass_that_is_not_a_number(masses, label):
    from agbot_lite.widgets import evidence as wev

    sensors = [{"A": 0.6, "B": 0.4}, {"B": 1.0}, {"A": 0.8, "C": 0.2}]
    with pytest.raises(ValueError, match=f"sensor 2: {label} must be a finite number"):
        wev.replace_sensor(sensors, wev.ABC, 1, *masses)
    with pytest.raises(ValueError, match=f"sensor 2: {label} must be a finite number"):
        wev.draw_faulty_sensor(sensors, wev.ABC, 1, *masses)


_WINDOW = [[0.6, 0.4], [0.5, 0.5], [0.2, 0.8], [0.3, 0.7]]


def test_draw_time_window_takes_a_list_of_probabilities_as_an_array():
    """A list was "list indices must be integers or slices, not tuple"."""
    listed = wev.draw_time_window(_WINDOW, ["A", "B"], 2)
    array = wev.draw_time_window(np.array(_WINDOW), ["A", "B"], 2)
    for a, b in zip(listed.axes, array.axes, strict=True):
        assert [list(line.get_ydata()) for line in a.lines] == \
            [list(line.get_ydata()) for line in b.lines]
    assert list(listed.axes[0].lines[1].get_ydata()) == [0.4, 0.5, 0.8, 0.7]


@pytest.mark.parametrize("probabilities, match", [
    ([[0.2, 0.3, 0.5]] * 3, r"shape \(3, 3\)"),     # "need 2 probabilities ..., got (3,)"
    ([0.6, 0.4], r"shape \(2,\)"),                  # "need 2 probabilities ..., got ()"
    (np.zeros((0, 2)), r"shape \(0, 2\)"),          # "need at least one mass function"
    ([["0.6", "0.4"]], r"shape \(1, 2\) and dtype <U3"),
    ([[np.nan, 0.4]], r"shape \(1, 2\) and dtype float64"),
])
def test_draw_time_window_refuses_probabilities_that_are_not_one_row_a_frame(probabilities,
                                                                            match):
    """The errors came from MassFunction or time_fusion, naming neither the function nor
    ``probabilities``."""
    with pytest.raises(ValueError, match=r"draw_time_window: probabilities must be a non-empty "
                                         r"\(frames, 2\) array of finite probabilities, one "
                                         rf"column per class, got {match}"):
        wev.draw_time_window(probabilities, ["A", "B"], 2)
    assert not plt.get_fignums()


_QUAD = [[20, 10], [40, 10], [55, 35], [5, 35]]


@pytest.mark.parametrize("src_points, error, match", [
    # three points were an IndexError, five drew a quad of four
    (_QUAD[:3], ValueError, "src_points: a homography needs at least 4 points, got 3"),
    ([*_QUAD, [30, 20]], ValueError, "src_points must hold exactly 4 points, got 5"),
    ([[0, 0, 1]] * 4, ValueError, r"src_points must have shape \(N, 2\) \(x, y pixel "
                                  r"pairs\), got \(4, 3\)"),  # "slider 'bottom row': value 0"
    ([["a", "b"]] * 4, ValueError, "src_points must be numbers"),  # float()'s ValueError
    (_QUAD, TypeError, "image must be a numpy array, got NoneType"),  # an AttributeError
])
def test_top_view_widget_refuses_points_that_are_not_four(src_points, error, match):
    image = None if error is TypeError else IMAGE
    with pytest.raises(error, match=f"top_view_widget: {match}"):
        wv.top_view_widget(image, src_points, (30, 20))


def test_top_view_widget_starts_its_sliders_at_the_points():
    controls = wv.top_view_widget(IMAGE, _QUAD, (30, 20)).controls
    values = {k: getattr(v, "value", v) for k, v in controls.items()}
    assert values == {"top_y": 10, "bottom_y": 35, "top_left": 20, "top_right": 40,
                      "bottom_left": 5, "bottom_right": 55}


@pytest.fixture(scope="module")
def field_frame():
    from agbot_lite.rows.benchmark import settings_for_camera
    from agbot_lite.synth.field import render_field

    frame = render_field("easy", seed=0)
    return frame, settings_for_camera(frame.truth)


@pytest.mark.parametrize("kwargs, match", [
    ({"min_cluster_size": 2.5}, r"min_cluster_size must be an integer .*got 2.5"),  # cut to 2
    ({"settings": {}}, r"settings must give row_distance \(px\), a finite number > 0; "
                       r"got keys \[\]"),                            # a bare KeyError
    ({"settings": {"row_distance": "20"}}, r"settings\['row_distance'\] must be a finite "
                                           r"number > 0 \(px\), got '20'"),
    ({"settings": {"row_distance": 20.0, "min_cluster_size": 50}},
     "settings must not give min_cluster_size"),   # "got multiple values for keyword argument"
    ({"settings": [("row_distance", 20.0)]}, "settings must be a mapping"),
])
def test_draw_carolif_params_refuses_a_fractional_size_and_settings_without_a_distance(
        kwargs, match):
    args = {"image": IMAGE, "settings": {"row_distance": 20.0}, "min_cluster_size": 150} | kwargs
    with pytest.raises(ValueError, match=f"draw_carolif_params: {match}"):
        wr.draw_carolif_params(**args)
    assert not plt.get_fignums()


def test_draw_carolif_params_takes_an_integral_float_size(field_frame):
    frame, settings = field_frame
    titles = [[ax.get_title() for ax in wr.draw_carolif_params(frame.image, settings, size,
                                                               truth=frame.truth).axes]
              for size in (150, 150.0)]
    assert titles[0] == titles[1] and "CRDA" in titles[0][1]


@pytest.mark.parametrize("x, fixed, match", [
    ("RightCam_y", {}, r"fixed must give exactly the inputs other than x and y "
                       r"\(\['LeftCam_y'\]\); missing \['LeftCam_y'\], extra \[\]"),
    ("RightCam_y", {"LeftCam_y": 545.0, "zz": 1.0}, r"fixed must give .*extra \['zz'\]"),
    ("RightCam_y", {"LeftCam_y": 545.0, "IoU_overlap": 1.0},  # drew a surface flat in y
     r"fixed must give .*missing \[\], extra \['IoU_overlap'\]"),
    ("zz", {"LeftCam_y": 545.0}, r"x must be an input of the system \(\['RightCam_y', "
                                 r"'IoU_overlap', 'LeftCam_y'\]\), got 'zz'"),
])
def test_plot_surface_names_fixed_inputs_that_do_not_complete_x_and_y(fusion, x, fixed, match):
    """compute_many's KeyError "inputs must be exactly [...]" named neither fixed nor
    plot_surface."""
    with pytest.raises(ValueError, match=f"plot_surface: {match}"):
        wf.plot_surface(fusion, x, "IoU_overlap", fixed, n=5)
    assert not plt.get_fignums()


def test_plot_surface_draws_the_output_over_x_and_y(fusion):
    ax = wf.plot_surface(fusion, "RightCam_y", "IoU_overlap", {"LeftCam_y": 545.0}, n=5)
    z = np.ma.filled(ax.collections[0].get_array(), np.nan).reshape(5, 5)
    assert ax.get_title() == "surface at LeftCam_y=545"
    expected = [fusion.compute({"RightCam_y": r, "IoU_overlap": 50.0, "LeftCam_y": 545.0},
                               no_rule="nan")
                for r in np.linspace(*fusion.variable("RightCam_y").range, 5)]
    assert np.isfinite(expected).any() and np.allclose(z[-1], expected, equal_nan=True)


@pytest.mark.parametrize("ax", [3, "ax", plt.figure])  # each an AttributeError
def test_draw_confusion_refuses_an_ax_that_is_not_an_axes(ax):
    with pytest.raises(TypeError, match=r"draw_confusion: ax must be a matplotlib Axes or "
                                        rf"None, got {type(ax).__name__}"):
        ww.draw_confusion(np.eye(2, dtype=int), ["a", "b"], ax=ax)


def test_draw_confusion_draws_on_the_given_axes():
    fig, (left, right) = plt.subplots(1, 2)
    assert ww.draw_confusion(np.array([[3, 1], [0, 4]]), ["a", "b"], "t", ax=right) is fig
    assert [t.get_text() for t in right.texts] == ["3", "1", "0", "4"] and not left.texts
    assert right.get_title() == "t"


@pytest.mark.parametrize("rows, headers, match", [
    ("ab", ["x"], "rows must be a sequence of rows, got str"),    # one letter a row
    ([[1, 2]], "ab", "headers must be a sequence of column titles, got str"),  # a, b titles
    (["ab", "cd"], ["x", "y"], r"rows\[0\] must be a sequence of cells, got str"),
    (5, ["x"], "rows must be a sequence of rows, got int"),      # "'int' object is not ..."
    ([[1]], None, "headers must be a sequence of column titles, got NoneType"),
])
def test_html_table_refuses_a_string_for_rows_or_headers(rows, headers, match):
    """A string was split into its letters: one cell, row or title each."""
    with pytest.raises(TypeError, match=f"html_table: {match}"):
        wev.html_table(rows, headers)


def test_html_table_takes_any_sequence_of_rows():
    rows = ((name, value) for name, value in (("a", 0.5), ("b", 1.25)))
    html = wev.html_table(rows, ("name", "m"), 2).data
    assert html == ("<table><tr><th>name</th><th>m</th></tr><tr><td>a</td><td>0.50</td></tr>"
                    "<tr><td>b</td><td>1.25</td></tr></table>")
    assert "<td>1.50</td>" in wev.html_table(np.array([[1.5]]), ["m"], 2).data
