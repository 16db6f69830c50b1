"""agbot_lite.plotting: the shared image grid."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from agbot_lite.plotting import set_style, show_images  # noqa: E402


def test_show_images_lays_out_rows_and_refuses_bad_layouts():
    """ncols=0 was read as "one row" and a negative ncols or size failed inside matplotlib
    with a figure-size message naming neither argument."""
    import matplotlib.pyplot as plt

    fig = show_images([np.zeros((4, 6))] * 5, ncols=2)
    assert len(fig.axes) == 6 and fig.get_size_inches() == pytest.approx((2 * 2.4 * 1.5, 3 * 2.4))
    plt.close(fig)
    for kw, message in (({"ncols": 0}, "ncols"), ({"ncols": -1}, "ncols"),
                        ({"size": -2.0}, "size"), ({"size": float("nan")}, "size"),
                        ({"size": "2"}, "size")):  # a TypeError from inside numpy
        with pytest.raises(ValueError, match=message):
            show_images([np.zeros((4, 4))] * 3, **kw)
    with pytest.raises(ValueError, match="2 titles"):
        show_images([np.zeros((4, 4))] * 3, titles=["a", "b"])


@pytest.mark.parametrize("shape", [(0, 5), (5, 0), (5,), (5, 5, 2), (5, 5, 3, 1), ()])
def test_show_images_refuses_images_it_cannot_draw(shape):
    """(0, 5) was a ZeroDivisionError, a 1-D image an IndexError, naming nothing."""
    with pytest.raises(ValueError, match=r"images\[1\] must be a non-empty \(H, W\) or "
                                         r"\(H, W, 3\) RGB image, got shape"):
        show_images([np.zeros((4, 4)), np.zeros(shape)])


def test_show_images_takes_nested_lists_and_names_a_single_array():
    """A nested list was an AttributeError (images[0].shape); one (H, W) array was read as H
    one-pixel-high images and refused as "images[0] ... got shape (W,)"."""
    import matplotlib.pyplot as plt

    fig = show_images([[[0, 1], [1, 0]]])
    assert len(fig.axes) == 1
    plt.close(fig)
    for shape in ((4, 6), (4, 6, 3)):  # (4, 6, 3) was drawn as four grey (6, 3) strips
        with pytest.raises(ValueError, match=r"images must be a sequence of images, got one "
                                             r"\(4, 6(, 3)?\) array"):
            show_images(np.zeros(shape))
    fig = show_images(np.zeros((2, 4, 6)))  # a stack of two grey images
    assert len(fig.axes) == 2
    plt.close(fig)


@pytest.mark.parametrize("dpi", [1e9, 601, 29, 0, -80])
def test_set_style_refuses_an_absurd_dpi(dpi):
    """1e9 was stored, and the next figure asked for a canvas of petabytes."""
    with matplotlib.rc_context():
        with pytest.raises(ValueError, match=r"dpi must be a finite number in \[30, 600\] "
                                             r"dots per inch, got"):
            set_style(dpi=dpi)
        assert matplotlib.rcParams["figure.dpi"] != dpi


@pytest.mark.parametrize("dpi", ["80", True, None, [80]])
def test_set_style_dpi_of_another_type_is_a_type_error(dpi):
    with matplotlib.rc_context(), pytest.raises(TypeError, match=r"dpi must be a number of "
                                                                 r"dots per inch in \[30, 600\]"):
        set_style(dpi=dpi)


@pytest.mark.parametrize("dpi", [30, 72.5, np.int64(150), 600])
def test_set_style_takes_every_dpi_in_range(dpi):
    with matplotlib.rc_context():
        set_style(dpi=dpi)
        assert matplotlib.rcParams["figure.dpi"] == dpi == matplotlib.rcParams["savefig.dpi"]


@pytest.mark.parametrize("images, message", [
    ("field.png", r"images must be a list of image arrays, got one str \('field.png'\)"),
    (b"field.png", r"images must be a list of image arrays, got one bytes"),
    (3, r"images must be a list of image arrays, got int"),
    ([np.zeros((4, 4)), "field.png"], r"images\[1\] is a str \('field.png'\), not an image: "
                                      r"read the file first"),
    ([[["a", "b"]]], r"images\[0\] must hold numbers, got an array of dtype <U1"),
    ([None], r"images\[0\] must hold numbers, got an array of dtype object"),
])
def test_show_images_names_a_string_or_a_non_image(images, message):
    """A file name was drawn as its letters and refused as "images[0] ... got shape ()"."""
    with pytest.raises(TypeError, match=message):
        show_images(images)


def test_show_images_takes_any_iterable_of_images_and_titles():
    """A generator (or map) of images was a TypeError from len() naming nothing; titles="ab"
    titled two images "a" and "b", silently."""
    import matplotlib.pyplot as plt

    fig = show_images((np.zeros((4, 6)) for _ in range(3)), titles=(f"t{k}" for k in range(3)))
    assert [ax.get_title() for ax in fig.axes] == ["t0", "t1", "t2"]
    plt.close(fig)
    fig = show_images(map(np.zeros, [(4, 4), (4, 4)]), ncols=1)
    assert len(fig.axes) == 2
    plt.close(fig)
    with pytest.raises(TypeError, match=r"titles must be a list of str, one per image, got "
                                        r"one str \('ab'\)"):
        show_images([np.zeros((4, 4))] * 2, titles="ab")
    with pytest.raises(ValueError, match="show_images needs at least one image"):
        show_images(iter([]))
    with pytest.raises(ValueError, match=r"images\[0\] is a ragged nested list"):
        show_images([[[0, 1], [1]]])


def test_legends_drawn_on_images_have_a_frame():
    """The house style draws legends without a frame; over the spacing-floor widget's dark
    mask (lesson 3d) the legend text could not be read."""
    import matplotlib.pyplot as plt

    from agbot_lite.plotting import legend_on_image, set_style
    from agbot_lite.widgets import rows as wr

    set_style()
    fig, ax = plt.subplots()
    ax.imshow(np.zeros((10, 10)), cmap="gray")
    ax.plot([0, 9], [0, 9], label="row")
    legend = legend_on_image(ax, loc="lower left")
    assert legend.get_frame_on() and legend.get_frame().get_facecolor()[:3] == (1.0, 1.0, 1.0)
    assert legend.get_texts()[0].get_fontsize() >= 8
    fig = wr.draw_spacing_floor()
    on_image = fig.axes[0].get_legend()
    assert on_image.get_frame_on() and on_image.get_frame().get_alpha() >= 0.9
    plt.close("all")


def test_tracking_figure_keeps_its_legend_off_the_curves():
    """Lesson 3f: the legend, inside the axes, covered the raw curve's peak."""
    import matplotlib.pyplot as plt

    from agbot_lite.rows.tracking import RowCenterTracker, synthetic_centres, tracking_errors
    from agbot_lite.widgets.rows import tracking_figure

    seq = synthetic_centres(n_frames=30, vibration=4.0, dropout=0.2, seed=3)
    fig = tracking_figure(seq, tracking_errors(seq, RowCenterTracker(q=0.2, r=4.0)), "t")
    fig.canvas.draw()
    ax = fig.axes[0]
    legend_box = ax.get_legend().get_window_extent()
    assert legend_box.x0 >= ax.get_window_extent().x1  # beside the plot, not over it
    assert legend_box.x1 <= fig.bbox.x1 + 1  # and still inside the figure
    plt.close("all")


@pytest.mark.parametrize("kwargs", [{"size": 1e9}, {"ncols": 10**9}, {"size": 60.0}])
def test_show_images_figure_has_an_upper_bound(kwargs):
    """size=1e9 failed inside Agg ("incompatible constructor arguments") and ncols=10**9
    hung making a billion empty panels."""
    with pytest.raises(ValueError, match="more than MAX_FIGURE_INCHES = 100"):
        show_images([np.zeros((4, 6))] * 2, **kwargs)
    assert show_images([np.zeros((4, 6))] * 2, size=30.0).get_size_inches()[0] == 90.0
