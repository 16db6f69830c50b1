"""Slider values and thresholds of the widget layer: NaN or infinity is one ValueError that
names the argument (NaN used to pass silently, draw an empty mask, or fail deep inside
OpenCV, numpy or ipywidgets with a message naming nothing)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from agbot_lite import widgets  # noqa: E402
from agbot_lite.evidence import Frame  # noqa: E402
from agbot_lite.vision.quality import apply_clahe  # noqa: E402
from agbot_lite.vision.vegetation import clean_mask  # noqa: E402
from agbot_lite.weeds import detect  # noqa: E402
from agbot_lite.widgets import evidence as wev  # noqa: E402
from agbot_lite.widgets import fuzzy as wf  # noqa: E402
from agbot_lite.widgets import robot as wrob  # noqa: E402
from agbot_lite.widgets import rows as wr  # noqa: E402
from agbot_lite.widgets import tour  # noqa: E402
from agbot_lite.widgets import vision as wv  # noqa: E402
from agbot_lite.widgets import weeds as ww  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:.*non-interactive.*:UserWarning")

IMAGE = np.zeros((40, 60, 3), np.uint8)
IMAGE[..., 1] = 150
TRUTH = np.zeros((40, 60), bool)
_BOXES = np.array([[0, 0, 10, 10], [1, 1, 11, 11]], float)
_SCORES = np.array([0.9, 0.8])
DETECTIONS = detect.Detections(_BOXES[:0], _SCORES[:0], (), _BOXES, _SCORES,
                               ("ragweed", "ragweed"), 10, 8)
SENSORS = [{"A": 0.41, "B": 0.29, "C": 0.30}, {"A": 0.0, "B": 0.9, "C": 0.1}]
INPUTS = {"RightCam_y": 540.0, "IoU_overlap": 5.0, "LeftCam_y": 545.0}


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# (argument named in the error, call with the bad value).  The checks come before any work,
# so arguments the check does not need (the pipeline run, the fuzzy system) can be None.
CASES = {
    "slider value": ("value", lambda v: widgets.slider(v, 0.0, 1.0, 0.1, "s")),
    "slider min": ("min", lambda v: widgets.slider(0.5, v, 1.0, 0.1, "s")),
    "slider max": ("max", lambda v: widgets.slider(0.5, 0.0, v, 0.1, "s")),
    "slider step": ("step", lambda v: widgets.slider(0.5, 0.0, 1.0, v, "s")),
    "exg_mask": ("threshold", lambda v: tour.exg_mask(IMAGE, v)),
    "draw_exg_threshold": ("threshold", lambda v: tour.draw_exg_threshold(IMAGE, TRUTH, v)),
    "draw_segmentation threshold": ("threshold", lambda v: wv.draw_segmentation(IMAGE,
                                                                                threshold=v)),
    "draw_segmentation kernel": ("kernel_size", lambda v: wv.draw_segmentation(IMAGE,
                                                                               kernel_size=v)),
    "clean_mask": ("kernel_size", lambda v: clean_mask(TRUTH, "open", v)),
    "draw_clahe clip": ("clip_limit", lambda v: wv.draw_clahe(IMAGE, clip_limit=v)),
    "draw_clahe grid": ("grid", lambda v: wv.draw_clahe(IMAGE, grid=v)),
    "apply_clahe grid": ("grid", lambda v: apply_clahe(IMAGE, "rgb", 3.0, (8, v))),
    "draw_species": ("stage", lambda v: ww.draw_species(stage=v)),
    "threshold_view min_score": ("min_score", lambda v: ww.threshold_view(DETECTIONS, v, 0.2)),
    # no candidate reaches 0.99, so NMS (which checks its own threshold) never ran
    "threshold_view iou": ("iou_threshold", lambda v: ww.threshold_view(DETECTIONS, 0.99, v)),
    "draw_thresholds": ("min_score", lambda v: ww.draw_thresholds(IMAGE, DETECTIONS, v)),
    "draw_paradox weight": ("b2", lambda v: wev.draw_paradox(b2=v)),
    "draw_paradox n_sensors": ("n_sensors", lambda v: wev.draw_paradox(n_sensors=v)),
    "draw_entropies": ("ab", lambda v: wev.draw_entropies(ab=v)),
    "faulty_sensor_widget a_max": ("a_max", lambda v: wev.faulty_sensor_widget(
        SENSORS, Frame("ABC"), a_max=v)),
    "faulty_sensor_widget step": ("step", lambda v: wev.faulty_sensor_widget(
        SENSORS, Frame("ABC"), step=v)),
    "draw_carolif_params size": ("min_cluster_size", lambda v: wr.draw_carolif_params(
        IMAGE, {"row_distance": 40.0}, min_cluster_size=v)),
    "draw_carolif_params scale": ("row_distance_scale", lambda v: wr.draw_carolif_params(
        IMAGE, {"row_distance": 40.0}, row_distance_scale=v)),
    "draw_ransac_vs_lsq threshold": ("threshold", lambda v: wr.draw_ransac_vs_lsq(threshold=v)),
    "draw_ransac_vs_lsq points": ("n_weed_points", lambda v: wr.draw_ransac_vs_lsq(
        n_weed_points=v)),
    "draw_spacing_floor floor": ("spacing_floor", lambda v: wr.draw_spacing_floor(spacing_floor=v)),
    "draw_spacing_floor band": ("band_rows", lambda v: wr.draw_spacing_floor(band_rows=v)),
    "draw_frame": ("index", lambda v: wrob.draw_frame(None, v)),
    "plot_timeline": ("section", lambda v: wrob.plot_timeline(None, v)),
    "plot_variable": ("value", lambda v: wf.plot_variable(None, "IoU_overlap", value=v)),
    "plot_surface n": ("n", lambda v: wf.plot_surface(None, "RightCam_y", "IoU_overlap",
                                                      {"LeftCam_y": 545.0}, n=v)),
    "plot_surface fixed": ("fixed", lambda v: wf.plot_surface(None, "RightCam_y", "IoU_overlap",
                                                              {"LeftCam_y": v})),
    "plot_surface point": ("point", lambda v: wf.plot_surface(
        None, "RightCam_y", "IoU_overlap", {"LeftCam_y": 545.0}, point={"IoU_overlap": v})),
    "membership_design centre": ("iou_too_close_centre", lambda v: wf.membership_design(
        None, INPUTS, iou_too_close_centre=v)),
    "membership_design sigma": ("iou_too_close_sigma", lambda v: wf.membership_design(
        None, INPUTS, iou_too_close_sigma=v)),
    "membership_design peak": ("right_too_close_peak", lambda v: wf.membership_design(
        None, INPUTS, right_too_close_peak=v)),
    "membership_design width": ("right_too_close_half_width", lambda v: wf.membership_design(
        None, INPUTS, right_too_close_half_width=v)),
}


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("case", list(CASES))
def test_a_non_finite_value_is_one_error_naming_the_argument(case, bad):
    name, call = CASES[case]
    with pytest.raises(ValueError, match=rf"(^|[\s:']){name} (must|outside)"):
        call(bad)


def test_slider_messages_name_the_bound_not_the_value():
    # a NaN max used to read "value 0.5 outside [0, nan]", blaming the value
    with pytest.raises(ValueError, match=r"^slider 'level': max must be a finite number, got nan"):
        widgets.slider(0.5, 0.0, np.nan, 0.1, "level")
    with pytest.raises(ValueError, match=r"step must be a finite number > 0 or None, got 0"):
        widgets.slider(0.5, 0.0, 1.0, 0, "level")
    assert widgets.slider(3, 0, 10, 1, "level").value == 3  # the valid ones still work
    assert widgets.slider(np.float64(0.5), 0.0, 1.0).max == 1.0


@pytest.mark.parametrize(
    "args, label",
    [((3, 0, 10, 0.5), "step 0.5"), ((3, 0, 10.5, 1), "max 10.5"), ((3, 0.5, 10, 1), "min 0.5")],
)
def test_integer_slider_refuses_a_fraction_it_would_truncate(args, label):
    """IntSlider truncated them: slider(3, 0, 10, 0.5) had step 0 (it did not move)."""
    with pytest.raises(ValueError, match=rf"^slider 's': {label} is not a whole number for an "
                                         r"integer slider \(give value=3.0 for a float slider\)"):
        widgets.slider(*args, "s")


def test_slider_type_follows_a_numpy_integer_value():
    """slider(np.int64(3), ...) (an argmax, a len) was a FloatSlider passing 3.0 on."""
    import ipywidgets as w

    s = widgets.slider(np.int64(3), 0, 10, 1, "frame")
    assert isinstance(s, w.IntSlider) and s.value == 3 and isinstance(s.value, int)
    assert isinstance(widgets.slider(3.0, 0, 10, 1), w.FloatSlider)
    assert isinstance(widgets.slider(3, 0, 10, 0.5, integer=False), w.FloatSlider)


def test_faulty_sensor_widget_with_integer_masses_is_a_float_slider(monkeypatch):
    """m_a=0 made an IntSlider with step 0.05 (truncated to 0); now it would raise."""
    import ipywidgets as w

    monkeypatch.setattr(wev, "interact", lambda draw, **controls: controls)
    controls = wev.faulty_sensor_widget(SENSORS, Frame("ABC"), m_a=0, m_b=1)
    assert all(isinstance(controls[k], w.FloatSlider) and controls[k].step == 0.05
               for k in ("m_a", "m_b"))


def test_faulty_sensor_widget_a_max_is_a_mass(monkeypatch):
    """a_max=1.5 built the sliders; moving m(A) to 1.2 then set the m(B) slider's maximum
    to -0.2 and failed with traitlets' "setting max < min"."""
    monkeypatch.setattr(wev, "interact", lambda draw, **controls: controls)
    for bad in (1.5, 0.0, -0.5):
        with pytest.raises(ValueError, match=rf"a_max must be a number in \(0, 1\], got {bad}"):
            wev.faulty_sensor_widget(SENSORS, Frame("ABC"), a_max=bad)
    controls = wev.faulty_sensor_widget(SENSORS, Frame("ABC"), a_max=1.0)
    controls["m_a"].value = 1.0
    assert controls["m_b"].max == 0.0 and controls["m_b"].value == 0.0


def test_kernel_size_must_be_an_integer():
    # 3.0 (like NaN) passed the odd/positive test and OpenCV failed on "ksize"
    with pytest.raises(ValueError, match="kernel_size must be a positive odd integer, got 3.0"):
        clean_mask(TRUTH, "open", 3.0)
    assert clean_mask(TRUTH, "open", np.int64(3)).shape == TRUTH.shape


def test_thresholds_outside_zero_one_are_refused_too():
    with pytest.raises(ValueError, match=r"min_score must be a number in \[0, 1\], got 1.5"):
        ww.threshold_view(DETECTIONS, 1.5, 0.2)
    assert len(ww.threshold_view(DETECTIONS, 1.0, 0.2).candidates) == 0  # the edge still works
    with pytest.raises(ValueError, match=r"n_sensors must be one of \[2, 3\], got 5"):
        wev.draw_paradox(n_sensors=5)


_GRID = np.zeros((4, 16, 16, 3), np.uint8)


@pytest.mark.parametrize("kwargs, match", [
    ({"labels": [0, 1]}, r"labels must hold one class index per image \(4\), got 2"),
    ({"labels": [0, 1, 5, 1]}, r"labels must be class indices in \[0, 1\].*got 5"),
    ({"labels": [0, 1, 0.5, 1]}, r"labels must be class indices.*got 0.5"),
    ({"ncols": 0}, "draw_grid: ncols must be an integer"),     # was a ZeroDivisionError
    ({"ncols": 2.5}, "draw_grid: ncols must be an integer"),   # was matplotlib's error
    ({"size": np.nan}, "draw_grid: size must be a number"),    # was matplotlib's error
    ({"images": _GRID[:0], "labels": []}, "draw_grid: images is empty"),
    ({"class_names": "ab"}, "class_names must be a sequence"),
])
def test_draw_grid_checks_its_labels_and_layout(kwargs, match):
    """A short or out-of-range label list was "list index out of range", ncols=0 a
    ZeroDivisionError, a fractional ncols, a NaN size or no image matplotlib's errors."""
    args = {"images": _GRID, "labels": [0, 1, 0, 1], "class_names": ["a", "b"]} | kwargs
    with pytest.raises(ValueError, match=match):
        ww.draw_grid(**args)
    plt.close("all")


@pytest.mark.parametrize("cm, names, match", [
    (np.zeros((2, 3)), ["a", "b"], r"cm must be a square \(n, n\) matrix"),
    (np.eye(2), ["a", "b", "c"], "class_names must give one name per row"),
    (np.full((2, 2), np.nan), ["a", "b"], "cm must hold finite counts"),
    (np.array([["1", "2"], ["3", "4"]]), ["a", "b"], "cm must be a square .* of counts"),
])
def test_draw_confusion_refuses_a_matrix_that_does_not_fit_its_names(cm, names, match):
    """A non-square matrix, a name count that differs or NaN counts were drawn silently;
    strings were matplotlib's "Image data of dtype <U1 cannot be converted to float"."""
    with pytest.raises(ValueError, match=f"draw_confusion: {match}"):
        ww.draw_confusion(cm, names)
    plt.close("all")


@pytest.mark.parametrize("classifiers", [{}, {"a": 3}, [1]])
def test_draw_prediction_needs_classifiers(classifiers):
    """An empty dict was "'Axes' object is not subscriptable", a non-classifier an
    AttributeError."""
    with pytest.raises(ValueError, match="draw_prediction: classifiers must be a non-empty"):
        ww.draw_prediction(IMAGE, classifiers)
    plt.close("all")


@pytest.mark.parametrize("labels, match", [
    (np.full((4, 4), 1.5), "integer labels"),       # was drawn as crop
    (np.full((4, 4), np.nan), "integer labels"),    # was numpy's IndexError
    (np.full((4, 4), -5), r"0 \(soil\), 1 \(crop\) or 2 \(weed\), got values in \[-5, -5\]"),
    (np.full((4, 4), 3), r"got values in \[3, 3\]"),
    (np.zeros((4, 4, 3), int), r"\(H, W\) array"),  # was an (H, W, 3, 3) picture
    ("abc", "integer labels"),                       # was int()'s ValueError
])
def test_label_image_refuses_what_is_not_a_label_mask(labels, match):
    with pytest.raises(ValueError, match=match):
        wv.label_image(labels)
    assert wv.label_image(np.array([[0, 1], [2, 0]], np.uint8)).shape == (2, 2, 3)


_QUAD = [[10, 5], [50, 5], [58, 38], [2, 38]]


@pytest.mark.parametrize("kwargs, error, match", [
    ({"margin": "2"}, ValueError, "TopViewWarp: margin must be a number in"),  # '<=' TypeError
    ({"margin": True}, ValueError, "TopViewWarp: margin must be a number in"),  # was 1 px
    ({"truth": "abc"}, TypeError, "truth must be a CropRowTruth or None, got str"),
    ({"image": IMAGE.astype(float)}, TypeError, "image must have dtype uint8"),
    ({"src_points": "abcd"}, ValueError, "src_points"),
])
def test_draw_top_view_checks_its_inputs_before_drawing(kwargs, error, match):
    """A string margin was a '<=' TypeError and True a margin of 1 px; a string truth an
    AttributeError, a float image or a bad quad failed after the first panel was drawn."""
    args = {"image": IMAGE, "src_points": _QUAD, "out_size": (120, 80)} | kwargs
    plt.close("all")
    with pytest.raises(error, match=match):
        wv.draw_top_view(**args)
    assert not plt.get_fignums()  # no half-drawn figure left behind


@pytest.mark.parametrize("kwargs, match", [
    ({"n_weed_points": 10**8}, r"n_weed_points must be an integer in \[0, 10000\]"),
    ({"seed": 1.5}, "seed must be an integer"),  # was numpy's SeedSequence TypeError
    ({"seed": "a"}, "seed must be an integer"),
])
def test_draw_ransac_vs_lsq_bounds_its_points_and_checks_its_seed(kwargs, match):
    """10**8 weed points were taken (gigabytes of points); seed=1.5 was numpy's
    "SeedSequence expects int or sequence of ints"."""
    with pytest.raises(ValueError, match=f"draw_ransac_vs_lsq: {match}"):
        wr.draw_ransac_vs_lsq(**kwargs)


@pytest.mark.parametrize("kwargs, name", [
    ({"seed": 1.5}, "seed"), ({"seed": "1"}, "seed"),           # int() took them silently
    ({"yaw_deg": "20"}, "yaw_deg"), ({"row_spacing": "0.22"}, "row_spacing"),  # float()
    ({"pitch_deg": True}, "pitch_deg"),  # was read as 1 degree, a render error about rows
])
def test_draw_geometry_retry_refuses_strings_bools_and_fractional_seeds(kwargs, name):
    with pytest.raises(ValueError, match=f"draw_geometry_retry: {name} must be"):
        wr.draw_geometry_retry(**kwargs)


@pytest.mark.parametrize("box, match", [
    ((0, 0, 10), r"draw_box: box must be \(x0, y0, x1, y1\)"),  # was an unpacking error
    (("0", "0", "1", "1"), "draw_box: box must be numbers"),    # was parsed by float()
    ((np.nan, 0, 1, 1), "draw_box: box has non-finite"),        # was drawn as nothing
    ((5, 0, 1, 1), "zero or negative area"),                    # was drawn inverted
])
def test_draw_box_checks_its_box(box, match):
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match=match):
        wf.draw_box(ax, box, "r")
    plt.close("all")


def test_plot_surface_bounds_its_grid_and_checks_its_axes():
    """n=10**5 asked for 75 GiB; x == y was "inputs must be exactly [...]; missing [...]";
    a point without the axes' inputs a bare KeyError."""
    from agbot_lite.fuzzy.bb_fusion import bb_fusion_system

    system = bb_fusion_system()
    fixed = {"LeftCam_y": 545.0}
    with pytest.raises(ValueError, match=r"plot_surface: n must be an integer in \[2, 500\]"):
        wf.plot_surface(system, "RightCam_y", "IoU_overlap", fixed, n=10**5)
    with pytest.raises(ValueError, match="x and y must be two different inputs"):
        wf.plot_surface(system, "RightCam_y", "RightCam_y", fixed)
    with pytest.raises(ValueError, match="point must give 'RightCam_y' and 'IoU_overlap'"):
        wf.plot_surface(system, "RightCam_y", "IoU_overlap", fixed, point={"x": 1.0})
    plt.close("all")
