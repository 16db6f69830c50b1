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
from typing import Any

from agbot_lite.config import static_widgets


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
    """An ipywidgets slider (int or float by the type of ``value``) with our defaults."""
    import ipywidgets as w

    if not (min <= value <= max):
        raise ValueError(f"slider {description!r}: value {value} outside [{min}, {max}]")
    integer = isinstance(value, int) if integer is None else integer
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
    """The current value of an ipywidgets control, or the object itself for plain values."""
    return getattr(control, "value", control)


def interact(draw: Callable[..., Any], **controls: Any):
    """Show ``draw(**values)`` with live controls, or once statically when headless.

    ``draw`` must be a pure drawing function: it receives the controls' values as keyword
    arguments and draws (and may return) a matplotlib figure.  ``controls`` are ipywidgets
    controls (see :func:`slider`) or plain values that stay fixed.

    Returns the ipywidgets container in live mode and ``draw``'s return value in static mode.
    """
    import matplotlib.pyplot as plt

    values = {name: control_value(c) for name, c in controls.items()}
    if static_widgets():
        result = draw(**values)
        plt.show()
        return result

    import ipywidgets as w
    from IPython.display import display

    live = {name: c for name, c in controls.items() if isinstance(c, w.ValueWidget)}
    fixed = {name: c for name, c in controls.items() if name not in live}

    def _redraw(**kw):
        draw(**kw, **fixed)
        plt.show()

    out = w.interactive_output(_redraw, live)
    box = w.VBox([w.HBox(list(live.values()), layout=w.Layout(flex_flow="row wrap")), out])
    display(box)
    return box
