"""Widget helpers of chapter 6: the tables and curves they show are the package's numbers."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from agbot_lite.evidence import MassFunction, fuse  # noqa: E402
from agbot_lite.widgets import evidence as wev  # noqa: E402


def test_rules_rows_show_veto_and_total_conflict():
    s = [wev.masses_from_sliders(0.7, 0.2, 0.1), wev.masses_from_sliders(0.0, 0.9, 0.1)]
    rows = {r[0]: r for r in wev.rules_rows(s)}
    assert rows["Dempster"][1] == 0.0  # one ballot veto
    assert rows["Yager"][4] == pytest.approx(1 - 0.2 * 0.9 - 0.1 * 0.1 - 0.7 * 0.0)
    assert rows["proposed (fuse)"][1] == pytest.approx(fuse(s, "proposed")["A"])
    clash = [wev.masses_from_sliders(1, 0, 0), wev.masses_from_sliders(0, 1, 0)]
    assert {r[0]: r for r in wev.rules_rows(clash)}["Dempster"][1] == "K = 1"


def test_sliders_are_rescaled_and_zero_is_refused():
    m = wev.masses_from_sliders(2, 1, 1)
    assert m["A"] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="above zero"):
        wev.masses_from_sliders(0, 0, 0)


@pytest.mark.parametrize("weights", [(-0.5, 0.1, 0.1), (-0.1, 0.5, 0.5), (np.nan, 1, 1)])
def test_negative_or_nan_slider_is_named_as_such(weights):
    """(-0.5, 0.1, 0.1) was told "at least one slider must be above zero"."""
    with pytest.raises(ValueError, match="finite and >= 0"):
        wev.masses_from_sliders(*weights)


def test_all_zero_sliders_name_the_sensor_or_the_sliders():
    """All three of sensor 2's sliders at 0 (each slider starts at 0) was "at least one
    slider must be above zero", for any of the sensors; draw_entropies' seven at 0 was
    "cannot normalise: all masses are zero"."""
    with pytest.raises(ValueError, match=r"^draw_paradox: sensor 2's sliders a2, b2, c2 are "
                                         r"all 0; move one above zero$"):
        wev.draw_paradox(a2=0.0, b2=0.0, c2=0.0)
    assert wev.draw_paradox(a3=0.0, b3=0.0, c3=0.0, n_sensors=2) is not None  # unused sensor
    zeros = dict.fromkeys(("a", "b", "c", "ab", "ac", "bc", "abc"), 0.0)
    with pytest.raises(ValueError, match=r"^draw_entropies: the sliders a, b, c, ab, ac, bc, "
                                         r"abc are all 0"):
        wev.draw_entropies(**zeros)


def test_replace_sensor_checks_the_index_and_the_masses():
    """index -1 replaced the last sensor (errors then spoke of "sensor 0"); 5 an IndexError."""
    sensors = [{"A": 0.6, "B": 0.4}, {"B": 1.0}, {"A": 0.8, "C": 0.2}]
    for index in (-1, 3, 1.0):
        with pytest.raises(ValueError, match="index must be a sensor number in 0..2"):
            wev.replace_sensor(sensors, wev.ABC, index, 0.1, 0.1)
    with pytest.raises(ValueError, match="sensor 2"):
        wev.replace_sensor(sensors, wev.ABC, 1, np.nan, 0.1)
    out = wev.replace_sensor(sensors, wev.ABC, 1, 0.2, 0.3)
    assert out[1].allclose({"A": 0.2, "B": 0.3, "C": 0.5}) and out[0].allclose(sensors[0])


def test_convergence_curves_match_fuse():
    s = [MassFunction("ABC", d) for d in ({"A": 0.6, "B": 0.4}, {"B": 1.0}, {"A": 0.8, "C": 0.2})]
    curves = wev.convergence_curves(s)
    # Dempster: m1 ⊕ m2 is certain of B, which then totally conflicts with sensor 3
    assert curves["dempster"][0] == 0.0 and np.isnan(curves["dempster"][1])
    assert curves["murphy"][1] == pytest.approx(fuse(s, "murphy")["A"])


def test_draw_functions_return_figures():
    import matplotlib.pyplot as plt

    fig = wev.draw_entropies()
    assert len(fig.axes) == 1 and len(fig.axes[0].patches) == 3
    plt.close("all")
    probs = np.array([[0.8, 0.1, 0.1], [0.7, 0.2, 0.1], [0.1, 0.8, 0.1]])
    fig = wev.draw_time_window(probs, ["a", "b", "c"], ts=2)
    assert len(fig.axes) == 2
    plt.close("all")


def test_paradox_and_three_camera_figures_label_their_mass_axes():
    """The paradox bars and the three-camera panels (06a, 06e) had no y-axis label."""
    import matplotlib.pyplot as plt

    from agbot_lite.ablation import stream_masses
    from agbot_lite.synth.streams import three_camera_stream

    assert wev.draw_paradox().axes[0].get_ylabel() == "fused mass (0-1)"
    streams = three_camera_stream("clean", 20, seed=0)
    fig = wev.draw_three_camera(streams, stream_masses(streams), ts=3, weed="pigweed")
    assert [ax.get_ylabel() for ax in fig.axes] == ["truth (0/1)"] + ["m(pigweed)"] * 3
    plt.close("all")


def test_three_camera_figure_with_dempster_total_conflict_draws_nan_there():
    """06e's widget, case "faulty", method "dempster", ts=15 (all on its controls) failed
    with TotalConflictError: the cameras' time-fused masses totally conflict at frame 138."""
    import matplotlib.pyplot as plt

    from agbot_lite.ablation import stream_masses
    from agbot_lite.evidence.fusion import fuse_arrays, sliding_fusion_arrays
    from agbot_lite.synth.streams import three_camera_stream

    streams = three_camera_stream("faulty", 150, seed=0)
    masses = stream_masses(streams)
    fig = wev.draw_three_camera(streams, masses, ts=15, method="dempster")
    fused = fig.axes[3].lines[0].get_ydata()
    assert np.flatnonzero(np.isnan(fused)).tolist() == [138]
    assert "undefined (K = 1) at 1 frame" in fig.axes[3].get_title()
    # the other frames: Dempster's rule on that frame's time-fused cameras, as usual
    frame = wev.Frame(streams.classes)
    timed = sliding_fusion_arrays(masses, frame, 15, "dempster")
    col = frame.mask("ragweed")
    for t in (0, 137, 139, 149):
        assert fused[t] == pytest.approx(fuse_arrays(timed[:, t], frame, "dempster")[col])
    plt.close("all")


def test_entropy_widget_table_names_the_sets_as_the_sliders_do(monkeypatch):
    """06b's sliders and text say m(A), m(AB), ...; the widget's table said a, ab, ..."""
    import IPython.display
    import matplotlib.pyplot as plt

    shown = []
    monkeypatch.setattr(IPython.display, "display", shown.append)
    wev.draw_entropies(a=2.0, ab=0.0)
    plt.close("all")
    html = shown[0].data
    cells = [c.split("</td>")[0] for c in html.split("<td>")[1:]]
    labels = cells[::4]
    assert labels == ["A", "B", "C", "AB", "AC", "BC", "Θ"]  # Θ: the whole frame, ABC
    assert float(cells[1]) == pytest.approx(2.0 / 7.0, abs=1e-3)  # m(A), rescaled to sum 1


@pytest.mark.parametrize("digits", [-1, 2.5, "2", True, 16])
def test_html_table_digits_is_an_integer_in_0_15(digits):
    """-1 was Python's "Format specifier missing precision", '2' was taken."""
    with pytest.raises(ValueError, match=r"html_table: digits must be an integer in \[0, 15\]"):
        wev.html_table([[1.0, 2.0]], ["a", "b"], digits=digits)
    assert "1.00" in wev.html_table([[1.0, 2.0]], ["a", "b"], digits=2).data


def test_html_table_refuses_a_row_that_does_not_fit_the_headers():
    """A row of three cells under two headers was drawn as a ragged table."""
    with pytest.raises(ValueError, match=r"html_table: rows\[1\] has 3 cells for 2 headers"):
        wev.html_table([[1.0, 2.0], [1.0, 2.0, 3.0]], ["a", "b"])


@pytest.mark.parametrize("weights", [("0.3", 0.3, 0.4), (True, 0.0, 0.0), (None, 1, 1)])
def test_slider_weights_must_be_numbers(weights):
    """'0.3' was parsed and True read as a weight of 1, silently."""
    with pytest.raises(ValueError, match="slider weights must be numbers, finite and >= 0"):
        wev.masses_from_sliders(*weights)


def test_convergence_needs_two_sensors_and_extra_lines_of_their_length():
    """One sensor gave empty curves and an empty figure; an extra line of the wrong length
    was matplotlib's "x and y must have same first dimension"."""
    s = [wev.masses_from_sliders(0.7, 0.2, 0.1), wev.masses_from_sliders(0.0, 0.9, 0.1)]
    with pytest.raises(ValueError, match="need at least two sensors to fuse, got 1"):
        wev.convergence_curves(s[:1])
    with pytest.raises(ValueError, match="need at least two sensors"):
        wev.draw_convergence(s[:1])
    with pytest.raises(ValueError, match=r"extra\['x'\] must hold 1 values"):
        wev.draw_convergence(s, extra={"x": [0.1, 0.2, 0.3]})
    import matplotlib.pyplot as plt

    plt.close("all")
