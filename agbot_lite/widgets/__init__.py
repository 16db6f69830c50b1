"""ipywidgets front ends, one module per chapter.

Widgets hold no logic: each one builds controls and redraws a figure by calling a pure
function of the package with the controls' values.  :func:`interact` is the single entry
point every chapter uses, so all of them behave the same way:

* live (JupyterLab, Notebook, VS Code): the controls and a figure that redraws on change;
  sliders default to ``continuous_update=False`` so an expensive redraw runs once per
  release, not once per pixel of drag;
* headless (``AGBOT_STATIC_WIDGETS=1``, implied by fast mode, as under nbval in CI): one
  static figure drawn with the default values, so an executed notebook still shows it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agbot_lite.config import static_widgets
from agbot_lite.vision.checks import Check, Interval, validate_params


def slider(
    value: float,
    min: float,
    max: float,
    step: float | None = None,
    description: str = "",
    *,
    integer: bool | None = None,
    continuous_update: bool = False,
):
    """An ipywidgets slider (int or float by the type of ``value``) with our defaults.

    Parameters
    ----------
    value : float
        Initial value, in ``[min, max]``.
    min, max : float
        Range.
    step : float or None, default=None
        Step; None keeps ipywidgets' default.
    description : str, default=""
        Label.
    integer : bool or None, default=None
        ``IntSlider`` or ``FloatSlider``; None decides by the type of ``value`` (an ``int``
        or a numpy integer gives an ``IntSlider``).
    continuous_update : bool, default=False
        Redraw while dragging.

    Returns
    -------
    ipywidgets.IntSlider or ipywidgets.FloatSlider
        The slider.

    Raises
    ------
    ValueError
        ``value``, ``min`` or ``max`` not a finite number, ``step`` not a finite number > 0,
        ``value`` outside ``[min, max]``, or a number that is not whole for an integer slider.
    """
    import ipywidgets as w
    import numpy as np

    # NaN failed the range test below with a message blaming ``value`` (or passed it, for a
    # NaN step or an infinite max, and ipywidgets drew a broken slider): name the argument
    validate_params(f"slider {description!r}", locals(), {
        "value": Interval(float), "min": Interval(float), "max": Interval(float),
        "step": Check(lambda v: v is None or Interval(float, 0, closed="neither")(v),
                      "a finite number > 0 or None")})
    if not (min <= value <= max):
        raise ValueError(f"slider {description!r}: value {value} outside [{min}, {max}]")
    if integer is None:  # np.int64 (an argmax, a len of an array) made a FloatSlider
        integer = isinstance(value, (int, np.integer))
    if integer:  # IntSlider truncates: a step of 0.5 became 0, a max of 10.5 became 10
        for label, number in (("value", value), ("min", min), ("max", max), ("step", step)):
            if number is not None and float(number) != int(number):
                raise ValueError(
                    f"slider {description!r}: {label} {number} is not a whole number for an "
                    f"integer slider (give value={float(value)} for a float slider)"
                )
        value, min, max = int(value), int(min), int(max)
        step = None if step is None else int(step)
    cls = w.IntSlider if integer else w.FloatSlider
    kwargs: dict[str, Any] = dict(
        value=value,
        min=min,
        max=max,
        description=description,
        continuous_update=continuous_update,
        style={"description_width": "initial"},
    )
    if step is not None:
        kwargs["step"] = step
    return cls(**kwargs)


def control_value(control: Any) -> Any:
    """The current value of an ipywidgets control, or the object itself for plain values.

    Parameters
    ----------
    control : object
        An ipywidgets control or a plain value.

    Returns
    -------
    object
        ``control.value``, or ``control`` itself.
    """
    return getattr(control, "value", control)


def gray_limits(image) -> tuple[float | None, float | None]:
    """``(vmin, vmax)`` that draw a one-channel image on its dtype's full range.

    Without them ``imshow`` stretches the colour map to the data, so an all-plant (all
    True) mask is drawn black like an empty one.  bool -> (0, 1), uint8 and uint16 -> the
    dtype's range (uint8: 0-255), other integers (labels, counts, a mask ``.astype(int)``)
    -> from ``min(0, image.min())`` to ``max(1, image.max())``; floats keep matplotlib's
    autoscaling (None, None).

    Parameters
    ----------
    image : array-like
        A one-channel image.

    Returns
    -------
    tuple of (float or None)
        ``(vmin, vmax)``.

    Raises
    ------
    TypeError
        ``image`` does not hold numbers (a string was given float limits of None, and
        ``imshow`` failed later naming nothing).
    """
    import numpy as np

    image = np.asarray(image)
    dtype = image.dtype
    if dtype.kind not in "biuf":
        raise TypeError(f"image must hold numbers (bool, integer or float), got dtype {dtype}")
    if np.issubdtype(dtype, np.bool_):
        return 0, 1
    if dtype in (np.uint8, np.uint16):
        info = np.iinfo(dtype)
        return info.min, info.max
    if np.issubdtype(dtype, np.integer):
        # the range of int64 (a mask .astype(int)) drew 0 and 1 as one mid grey
        if image.size == 0:
            return 0, 1
        return min(0, int(image.min())), max(1, int(image.max()))
    return None, None


def show_gray(ax, image, **kwargs):
    """``ax.imshow`` of a one-channel image (mask, index) on fixed grey limits.

    ``image`` : (H, W) bool, integer or float array; see :func:`gray_limits`.  Colour
    (H, W, 3) images are drawn as they are.  Extra keyword arguments go to ``imshow``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    image : array-like
        ``(H, W)`` or ``(H, W, 3)``.
    **kwargs
        Passed to ``imshow`` (override the grey defaults).

    Returns
    -------
    matplotlib.image.AxesImage
        The image artist.

    Raises
    ------
    TypeError
        ``image`` does not hold numbers.
    ValueError
        ``image`` not a non-empty ``(H, W)``, ``(H, W, 3)`` or ``(H, W, 4)`` array.
    """
    import numpy as np

    image = np.asarray(image)
    if image.dtype.kind not in "biuf":  # was matplotlib's "Image data of dtype <U3 ..."
        raise TypeError(f"image must hold numbers (bool, integer or float), got dtype "
                        f"{image.dtype}")
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] in (3, 4))) \
            or 0 in image.shape[:2]:
        raise ValueError(f"image must be a non-empty (H, W) or (H, W, 3) image, got shape "
                         f"{image.shape}")
    if image.ndim == 2:
        vmin, vmax = gray_limits(image)
        kwargs = {"cmap": "gray", "vmin": vmin, "vmax": vmax, **kwargs}
    return ax.imshow(image, **kwargs)


@dataclass(frozen=True)
class Interaction:
    """What :func:`interact` returns: the pieces of one interactive figure.

    It displays nothing itself (``_ipython_display_`` is a no-op), so a cell that ends in
    ``interact(...)`` shows the controls and the figure exactly once, with or without a
    trailing ``;``.

    Parameters
    ----------
    controls : dict
        The ipywidgets controls by name (live mode) or their values (static mode).
    box : ipywidgets.VBox or None, default=None
        The displayed container (controls, then the output), None in static mode.
    output : ipywidgets.Output or None, default=None
        Where ``draw`` redraws, None in static mode.
    result : object, default=None
        ``draw``'s return value in static mode (the figure), None in live mode.
    """

    controls: dict
    box: Any = None
    output: Any = None
    result: Any = None

    def _ipython_display_(self) -> None:
        """Already displayed by :func:`interact`: showing it again would duplicate it."""


def interact(draw: Callable[..., Any], **controls: Any) -> Interaction:
    """Show ``draw(**values)`` with live controls, or once statically when headless.

    ``draw`` must be a pure drawing function: it receives the controls' values as keyword
    arguments and draws (and may return) a matplotlib figure.  ``controls`` are ipywidgets
    controls (see :func:`slider`) or plain values that stay fixed.  When ``draw`` raises,
    the figures it opened are closed (the error is shown instead, and the next redraw does
    not show them again).

    Returns an :class:`Interaction` that is not displayable itself: ``interact`` has
    already displayed the controls and the figure, once.

    Parameters
    ----------
    draw : callable
        ``draw(**values)``, drawing a matplotlib figure.
    **controls
        ipywidgets controls or fixed values, by ``draw``'s keyword.

    Returns
    -------
    Interaction
        The controls, container and output (live) or the result (static).

    Raises
    ------
    TypeError
        ``draw`` not callable.
    """
    import matplotlib.pyplot as plt

    if not callable(draw):  # was "'int' object is not callable" (live: at the first redraw)
        raise TypeError(f"interact: draw must be a drawing function, got "
                        f"{type(draw).__name__}")

    def _draw(**kw):
        # a draw failing half-way leaves its figure open, and the inline backend's next
        # plt.show() (the next redraw's) shows every open figure: close what it opened
        before = set(plt.get_fignums())
        try:
            return draw(**kw)
        except BaseException:
            for number in set(plt.get_fignums()) - before:
                plt.close(number)
            raise

    values = {name: control_value(c) for name, c in controls.items()}
    if static_widgets():
        result = _draw(**values)
        plt.show()
        return Interaction(controls=values, result=result)

    import ipywidgets as w
    from IPython.display import display

    live = {name: c for name, c in controls.items() if isinstance(c, w.ValueWidget)}
    fixed = {name: c for name, c in controls.items() if name not in live}

    def _redraw(**kw):
        _draw(**kw, **fixed)
        plt.show()

    out = w.interactive_output(_redraw, live)
    box = w.VBox([w.HBox(list(live.values()), layout=w.Layout(flex_flow="row wrap")), out])
    display(box)
    return Interaction(controls=dict(live), box=box, output=out)
