"""Chapter 7 figures and widgets: two-camera homography, box overlap, fuzzy confidence.

Pure drawing functions (each returns a matplotlib figure) that the notebooks call
directly or through :func:`agbot_lite.widgets.interact`; all the computing is done by
:mod:`agbot_lite.vision.two_camera`, :mod:`agbot_lite.vision.boxes` and
:mod:`agbot_lite.fuzzy`.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np

from agbot_lite.vision.boxes import as_box
from agbot_lite.vision.checks import Check, Interval, to_rgb, validate_params

_FINITE = Interval(float)


def _finite_values(mapping) -> bool:
    """True when every value of ``mapping`` is a finite number (a point or fixed inputs)."""
    return all(_FINITE(v) for v in dict(mapping).values())

BOX_COLORS = {"left": "tab:orange", "right": "tab:cyan", "mapped": "tab:red"}



# axis labels with units for the bounding-box fusion system's variables (figs. 7.8-7.12)
AXIS_LABELS = {
    "RightCam_y": "right box centre y (px)",
    "LeftCam_y": "left box centre y (px)",
    "IoU_overlap": "IoU after mapping (%)",
    "Confidence": "confidence (0-100)",
}

def _plt():
    import matplotlib.pyplot as plt

    return plt


def draw_box(ax, box, color: str, label: str | None = None, lw: float = 2.0, ls: str = "-"):
    """Draw an ``(x0, y0, x1, y1)`` box on an image axis.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        An image axis.
    box : sequence of float
        ``(x0, y0, x1, y1)`` px.
    color : str
        Matplotlib colour.
    label : str or None, default=None
        Legend label.
    lw : float, default=2.0
        Line width, points.
    ls : str, default="-"
        Line style.

    Raises
    ------
    ValueError
        ``box`` not four finite numbers with ``x1 > x0`` and ``y1 > y0``
        (:func:`~agbot_lite.vision.boxes.as_box`).
    """
    from matplotlib.patches import Rectangle

    # float() parsed string corners and drew a NaN box as nothing; 3 corners was an
    # unpacking error
    x0, y0, x1, y1 = as_box(box, name="draw_box: box")
    ax.add_patch(
        Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color=color, lw=lw, ls=ls, label=label)
    )


def _corners(corners, name: str) -> np.ndarray:
    """``corners`` as an ``(N >= 1, 2)`` float array of finite px, or a ``ValueError``."""
    raw = np.asarray(corners)
    if raw.dtype.kind not in "iuf" or raw.ndim != 2 or raw.shape[1] != 2 or not len(raw) \
            or not np.isfinite(raw).all():
        raise ValueError(f"{name} must be a non-empty (N, 2) array of finite (x, y) px, got "
                         f"shape {raw.shape} and dtype {raw.dtype}")
    return raw.astype(float)


def plot_corners(left, right, left_corners, right_corners, order: str = "rgb"):
    """Figs. 7.2-7.3: the detected corners on both images, numbered from corner 0.

    ``order`` the images' channel order, ``"rgb"`` (default, as everywhere in the package)
    or ``"bgr"`` (images read with ``cv2.imread``, e.g. the rig's JPEGs).

    Parameters
    ----------
    left, right : numpy.ndarray
        ``(H, W, 3)`` uint8 images.
    left_corners, right_corners : numpy.ndarray
        ``(N, 2)`` corners px.
    order : {"rgb", "bgr"}, default="rgb"
        The images' channel order.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError, ValueError
        An image that :func:`~agbot_lite.vision.checks.to_rgb` refuses, or corners that are
        not a non-empty ``(N, 2)`` array of finite px (a list was "list indices must be
        integers", no corner an IndexError, NaN corners were drawn as none).
    """
    images = [to_rgb(left, order), to_rgb(right, order)]
    corner_sets = [_corners(left_corners, "plot_corners: left_corners"),
                   _corners(right_corners, "plot_corners: right_corners")]
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(8, 2.6))
    for ax, image, corners, title in zip(axes, images, corner_sets,
                                         ("left camera", "right camera"), strict=True):
        ax.imshow(image)
        ax.plot(corners[:, 0], corners[:, 1], "-", color="yellow", lw=0.6)
        ax.scatter(corners[:, 0], corners[:, 1], s=6, c=np.arange(len(corners)), cmap="plasma")
        ax.annotate(
            "0", corners[0], color="white", fontsize=8, xytext=(4, -4), textcoords="offset points"
        )
        ax.set_title(f"{title}: {len(corners)} corners")
        ax.axis("off")
    fig.tight_layout()
    return fig


def plot_overlay(
    overlay_image,
    right_corners=None,
    mapped_corners=None,
    order: str = "rgb",
    title: str = "left image warped onto the right image",
):
    """Fig. 7.4: the warped-left / right blend, optionally with true and mapped corners.

    ``order`` the blend's channel order, ``"rgb"`` (default) or ``"bgr"``.

    Parameters
    ----------
    overlay_image : numpy.ndarray
        ``(H, W, 3)`` uint8 blend (:func:`~agbot_lite.vision.two_camera.overlay`).
    right_corners : numpy.ndarray or None, default=None
        ``(N, 2)`` right-image corners px.
    mapped_corners : numpy.ndarray or None, default=None
        ``(N, 2)`` left corners mapped by ``H``, px.
    order : {"rgb", "bgr"}, default="rgb"
        The blend's channel order.
    title : str, default="left image warped onto the right image"
        Axis title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError, ValueError
        An image that :func:`~agbot_lite.vision.checks.to_rgb` refuses, or corners neither
        None nor a non-empty ``(N, 2)`` array of finite px (a list was "list indices must
        be integers", an ``(N, 3)`` array was drawn from its first two columns).
    """
    image = to_rgb(overlay_image, order)
    if right_corners is not None:
        right_corners = _corners(right_corners, "plot_overlay: right_corners")
    if mapped_corners is not None:
        mapped_corners = _corners(mapped_corners, "plot_overlay: mapped_corners")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.imshow(image)
    if right_corners is not None:
        ax.scatter(
            right_corners[:, 0],
            right_corners[:, 1],
            s=12,
            facecolors="none",
            edgecolors="cyan",
            label="right corners",
        )
    if mapped_corners is not None:
        ax.scatter(
            mapped_corners[:, 0],
            mapped_corners[:, 1],
            s=4,
            c="red",
            label="left corners mapped by H",
        )
    if right_corners is not None or mapped_corners is not None:
        ax.legend(loc="lower right")
    ax.set_title(title)
    ax.axis("off")
    fig.tight_layout()
    return fig


def plot_error_bars(errors: Mapping[str, float], thesis: Mapping[str, float] | None = None):
    """Table 7.1 as bars: mean reprojection error per estimator, ours vs the thesis.

    Parameters
    ----------
    errors : mapping of str to float
        Mean reprojection error per estimator, px/point: finite and >= 0.
    thesis : mapping of str to float or None, default=None
        The thesis's values for some of the estimators of ``errors``; an estimator it
        lacks, or gives as NaN, is missing: no bar, marked "n/a".

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``errors`` not a non-empty mapping of finite numbers >= 0 (NaN and infinity were
        drawn as no bar, as if the error were 0, a negative error below the axis and a
        string as a category), ``thesis`` neither None nor a mapping of numbers >= 0 or
        NaN, or ``thesis`` naming an estimator ``errors`` lacks (it was left out silently).
    """
    if not isinstance(errors, Mapping) or not errors:
        raise ValueError(f"plot_error_bars: errors must be a non-empty mapping of estimator "
                         f"name to mean error (px/point), got {errors!r}")
    for name, value in errors.items():
        if not Interval(float, 0)(value):
            raise ValueError(f"plot_error_bars: errors[{name!r}] must be a finite number >= 0 "
                             f"(px/point), got {value!r}")
    if thesis is not None:
        if not isinstance(thesis, Mapping):
            raise ValueError(f"plot_error_bars: thesis must be a mapping of estimator name to "
                             f"error or None, got {type(thesis).__name__}")
        extra = [name for name in thesis if name not in errors]
        if extra:
            raise ValueError(f"plot_error_bars: thesis names estimator(s) {extra} that errors "
                             f"lacks (errors has {list(errors)})")
        for name, value in thesis.items():
            missing = isinstance(value, numbers.Real) and np.isnan(value)
            if not (missing or Interval(float, 0)(value)):
                raise ValueError(f"plot_error_bars: thesis[{name!r}] must be a finite number "
                                 f">= 0 or NaN (missing), got {value!r}")
    plt = _plt()
    names = list(errors)
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(5, 2.6))
    width = 0.38 if thesis else 0.6
    ax.bar(x - (width / 2 if thesis else 0), [errors[n] for n in names], width, label="this run")
    if thesis:
        values = [float(thesis.get(n, np.nan)) for n in names]
        ax.bar(x + width / 2, values, width, label="thesis (table 7.1)")
        for k, v in enumerate(values):
            if np.isnan(v):  # no bar would read as an error of 0
                ax.text(x[k] + width / 2, 0, "n/a", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, names)
    ax.set_ylabel("px / point")
    ax.legend()
    fig.tight_layout()
    return fig


def plot_pair_boxes(left, right, left_box, right_box, H=None, order: str = "rgb", title: str = ""):
    """Both images with their boxes; with ``H`` the right image also shows the mapped left box.

    ``order`` the images' channel order, ``"rgb"`` (default) or ``"bgr"``.

    Parameters
    ----------
    left, right : numpy.ndarray
        ``(H, W, 3)`` uint8 images (both axes use the right image's size).
    left_box, right_box : sequence of float
        ``(x0, y0, x1, y1)`` px.
    H : numpy.ndarray or None, default=None
        ``(3, 3)`` left -> right homography.
    order : {"rgb", "bgr"}, default="rgb"
        The images' channel order.
    title : str, default=""
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from agbot_lite.vision.boxes import warp_box

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(7, 2.2))
    axes[0].imshow(to_rgb(left, order))
    draw_box(axes[0], left_box, BOX_COLORS["left"])
    axes[0].set_title("left camera")
    axes[1].imshow(to_rgb(right, order))
    draw_box(axes[1], right_box, BOX_COLORS["right"], "right box")
    if H is not None:
        draw_box(
            axes[1], warp_box(left_box, H), BOX_COLORS["mapped"], "left box mapped by H", ls="--"
        )
        axes[1].legend(loc="lower right", fontsize=8)
    axes[1].set_title("right camera")
    for ax in axes:
        ax.set_xlim(0, right.shape[1])
        ax.set_ylim(right.shape[0], 0)
        ax.axis("off")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_iou_vs_distance(tables: Mapping[str, Mapping[str, tuple[float, float]]]):
    """Fig. 7.7: IoU (%) before and after mapping vs distance, one line pair per table.

    Parameters
    ----------
    tables : mapping of str to mapping of str to tuple of float
        ``{label: {distance: (IoU before, IoU after)}}``, IoUs in [0, 1]
        (:func:`~agbot_lite.vision.boxes.overlap_table`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``tables`` not a non-empty mapping of non-empty mappings, or an entry that is not a
        pair of IoUs in [0, 1] (NaN, strings and IoUs in % were drawn without a word, a
        single number was "'float' object is not subscriptable").
    """
    if not isinstance(tables, Mapping) or not tables:
        raise ValueError(f"plot_iou_vs_distance: tables must be a non-empty mapping of label "
                         f"to {{distance: (IoU before, IoU after)}}, got {tables!r}")
    fraction = Interval(float, 0, 1)
    for label, table in tables.items():
        if not isinstance(table, Mapping) or not table:
            raise ValueError(f"plot_iou_vs_distance: tables[{label!r}] must be a non-empty "
                             f"mapping of distance to (IoU before, IoU after), got {table!r}")
        for name, pair in table.items():
            if isinstance(pair, str) or not hasattr(pair, "__len__") or len(pair) != 2 \
                    or not all(fraction(v) for v in pair):
                raise ValueError(f"plot_iou_vs_distance: tables[{label!r}][{name!r}] must be "
                                 f"(IoU before, IoU after), each in [0, 1], got {pair!r}")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 2.8))
    for k, (label, table) in enumerate(tables.items()):
        names = list(table)
        before = [100 * table[n][0] for n in names]
        after = [100 * table[n][1] for n in names]
        color = f"C{k}"
        ax.plot(names, before, "o--", color=color, label=f"{label}: before")
        ax.plot(names, after, "s-", color=color, label=f"{label}: after mapping")
    ax.set_xlabel("weed distance (nearest first)")
    ax.set_ylabel("IoU (%)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_variable(system, name: str, ax=None, value: float | None = None, highlight=None):
    """The terms of one variable; with ``value`` a line and each term's degree there.

    Parameters
    ----------
    system : FuzzySystem
        The system.
    name : str
        The variable.
    ax : matplotlib.axes.Axes or None, default=None
        Where to draw; None makes a figure.
    value : float or None, default=None
        An input value to mark, in the variable's range (clipped to it when the system was
        built with ``out_of_range="clip"``, as its ``compute`` does).
    highlight : str or None, default=None
        A term of the variable drawn thicker.

    Returns
    -------
    matplotlib.axes.Axes
        The axis.

    Raises
    ------
    ValueError
        ``value`` neither None nor a finite number (NaN drew no line and "(nan)" degrees),
        ``value`` outside the variable's range for a system that does not clip (the line
        was drawn off the terms, with the degrees of the nearest end), or ``highlight``
        not one of the variable's terms (nothing was highlighted, silently).
    """
    validate_params("plot_variable", locals(), {
        "value": Check(_FINITE, "a finite number", allow_none=True)})
    var = system.variable(name)
    if highlight is not None and highlight not in var.term_names:
        raise ValueError(f"plot_variable: highlight must be a term of {name!r} "
                         f"({var.term_names}) or None, got {highlight!r}")
    if value is not None:
        lo, hi = var.range
        if getattr(system, "out_of_range", "error") == "clip":
            value = min(max(float(value), lo), hi)
        elif not lo <= value <= hi:
            raise ValueError(f"plot_variable: value {value!r} is outside the range [{lo:g}, "
                             f"{hi:g}] of {name!r}")
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 2))
    u = var.universe(system.points)
    for k, mf in enumerate(var.mfs):
        y = mf(u)
        label = mf.name
        if value is not None:
            label += f" ({float(np.interp(value, u, y)):.2f})"
        ax.plot(u, y, color=f"C{k}", label=label, lw=2.2 if highlight == mf.name else 1.2)
    if value is not None:
        ax.axvline(value, color="k", lw=1, ls=":")
    ax.set_title(name)
    ax.set_xlabel(AXIS_LABELS.get(name, name))
    ax.set_ylabel("membership m(y)")
    ax.set_ylim(-0.02, 1.05)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def plot_explanation(system, explanation, title: str | None = None):
    """Fig. 7.13-style: the inputs on their terms, and the aggregated output with centroid.

    Parameters
    ----------
    system : FuzzySystem
        The system.
    explanation : FuzzyExplanation
        From ``system.explain``.
    title : str or None, default=None
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, len(system.inputs) + 1, figsize=(10, 2.3))
    for ax, var in zip(axes, system.inputs, strict=False):
        plot_variable(system, var.name, ax, explanation.inputs[var.name])
    ax = axes[-1]
    out = system.variable(explanation.output_name)
    u = explanation.universe
    for k, mf in enumerate(out.mfs):
        ax.plot(u, mf(u), color=f"C{k}", lw=0.8, ls="--")
        ax.fill_between(
            u,
            explanation.term_sets[mf.name],
            color=f"C{k}",
            alpha=0.35,
            label=f"{mf.name} (clip {explanation.term_activation[mf.name]:.2f})",
        )
    ax.plot(u, explanation.aggregated, color="k", lw=1.2)
    if explanation.no_rule_fired:
        ax.set_title(f"{out.name}: no rule fired (NaN)")
    else:
        ax.axvline(explanation.output, color="k", lw=1.5)
        ax.set_title(f"{out.name} = {explanation.output:.1f}")
    ax.set_ylim(-0.02, 1.05)
    ax.set_xlabel(AXIS_LABELS.get(out.name, out.name))
    ax.legend(fontsize=8, loc="upper left")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


#: Most grid samples per axis of :func:`plot_surface` (n * n evaluations of the system).
MAX_SURFACE_SAMPLES = 500


def plot_surface(
    system,
    x: str,
    y: str,
    fixed: Mapping[str, float],
    n: int = 60,
    ax=None,
    point: Mapping[str, float] | None = None,
):
    """Control surface: the output over two inputs (others fixed), by ``compute_many``.

    Where no rule fires the surface is grey: it is drawn with ``no_rule="nan"`` on
    purpose, so the uncovered region is shown, not warned about.

    Parameters
    ----------
    system : FuzzySystem
        The system.
    x, y : str
        The two input variables on the axes.
    fixed : mapping of str to float
        Values of the other inputs.
    n : int, default=60
        Grid samples per axis, at most :data:`MAX_SURFACE_SAMPLES` (500).
    ax : matplotlib.axes.Axes or None, default=None
        Where to draw; None makes a figure.
    point : mapping of str to float or None, default=None
        Inputs marked with a star.

    Returns
    -------
    matplotlib.axes.Axes
        The axis.

    Raises
    ------
    ValueError
        ``n`` not an integer in [2, :data:`MAX_SURFACE_SAMPLES`], a value of ``fixed`` or
        ``point`` not a finite number, ``x`` or ``y`` not an input of the system, ``x == y``,
        ``fixed`` not exactly the other inputs (``compute_many``'s KeyError named neither
        ``fixed`` nor this function; a ``fixed`` value for ``x`` or ``y`` drew a surface flat
        along it), or ``point`` without ``x`` and ``y``.
    """
    validate_params("plot_surface", locals(), {
        "n": Interval(int, 2, MAX_SURFACE_SAMPLES),  # 10**5 asked for 75 GiB
        "fixed": Check(_finite_values, "a mapping of finite numbers"),
        "point": Check(_finite_values, "a mapping of finite numbers", allow_none=True)})
    inputs = list(system.input_names)
    for name, value in (("x", x), ("y", y)):
        if value not in inputs:  # was the KeyError "no variable ..."
            raise ValueError(f"plot_surface: {name} must be an input of the system "
                             f"({inputs}), got {value!r}")
    if x == y:  # was "inputs must be exactly [...]; missing [...]"
        raise ValueError(f"plot_surface: x and y must be two different inputs, got {x!r} twice")
    others = [v for v in inputs if v not in (x, y)]
    if set(fixed) != set(others):
        raise ValueError(
            f"plot_surface: fixed must give exactly the inputs other than x and y ({others}); "
            f"missing {[v for v in others if v not in fixed]}, extra "
            f"{[k for k in fixed if k not in others]}")
    if point is not None and not {x, y} <= set(point):  # was a bare KeyError
        raise ValueError(f"plot_surface: point must give {x!r} and {y!r}, got {sorted(point)}")
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 3))
    vx, vy = system.variable(x), system.variable(y)
    gx, gy = np.meshgrid(np.linspace(*vx.range, n), np.linspace(*vy.range, n))
    arrays = {x: gx, y: gy, **{k: np.full(gx.shape, float(v)) for k, v in fixed.items()}}
    z = system.compute_many(arrays, no_rule="nan")  # grey where no rule fires, on purpose
    mesh = ax.pcolormesh(
        gx, gy, np.ma.masked_invalid(z), vmin=0, vmax=100, cmap="viridis", shading="auto"
    )
    ax.figure.colorbar(mesh, ax=ax, label="confidence (grey: no rule)")
    ax.set_facecolor("0.85")
    if point is not None:
        ax.plot(point[x], point[y], "r*", ms=10)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    fixed_text = ", ".join(f"{k}={v:g}" for k, v in fixed.items())
    ax.set_title(f"surface at {fixed_text}", fontsize=8)
    return ax


def membership_design(
    system,
    scenario_inputs: Mapping[str, float],
    *,
    iou_too_close_centre: float = 2.0,
    iou_too_close_sigma: float = 1.5,
    right_too_close_peak: float = 550.0,
    right_too_close_half_width: float = 100.0,
):
    """Design widget body: move the IoU 'too_close' Gaussian and the right camera's
    'too_close' triangle, see the terms, the control surface and the scenario's confidence.
    Returns the figure.

    Parameters
    ----------
    system : FuzzySystem
        The bounding-box fusion system.
    scenario_inputs : mapping of str to float
        ``RightCam_y``, ``IoU_overlap``, ``LeftCam_y``.
    iou_too_close_centre : float, default=2.0
        Centre of the IoU ``too_close`` Gaussian, %.
    iou_too_close_sigma : float, default=1.5
        Its sigma, %.
    right_too_close_peak : float, default=550.0
        Peak of the right camera's ``too_close`` triangle, px.
    right_too_close_half_width : float, default=100.0
        Its half-width, px.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        One of the four slider values not a finite number (the membership function's own
        error could not say which slider).
    """
    validate_params("membership_design", locals(), dict.fromkeys(
        ("iou_too_close_centre", "iou_too_close_sigma", "right_too_close_peak",
         "right_too_close_half_width"), _FINITE))
    plt = _plt()
    s = system.with_term("IoU_overlap", "too_close", iou_too_close_sigma, iou_too_close_centre)
    lo = right_too_close_peak - right_too_close_half_width
    hi = right_too_close_peak + right_too_close_half_width
    s = s.with_term("RightCam_y", "too_close", lo, right_too_close_peak, hi)
    explanation = s.explain(dict(scenario_inputs))
    fig, axes = plt.subplots(1, 3, figsize=(11, 2.8))
    plot_variable(s, "IoU_overlap", axes[0], scenario_inputs["IoU_overlap"], highlight="too_close")
    plot_variable(s, "RightCam_y", axes[1], scenario_inputs["RightCam_y"], highlight="too_close")
    plot_surface(
        s,
        "RightCam_y",
        "IoU_overlap",
        {"LeftCam_y": scenario_inputs["LeftCam_y"]},
        n=45,
        ax=axes[2],
        point=scenario_inputs,
    )
    conf = "NaN (no rule fired)" if explanation.no_rule_fired else f"{explanation.output:.1f}"
    fired = ", ".join(f"R{f.index}:{f.strength:.2f}" for f in explanation.fired[:3])
    fig.suptitle(f"scenario confidence = {conf}   (rules {fired or '-'})", fontsize=9)
    fig.tight_layout()
    return fig
