"""Figure style and small plotting helpers shared by the notebooks.

Chapter-specific drawing lives next to each chapter's widgets; this module only holds
what every chapter uses: one consistent, modest figure style and an image grid.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import matplotlib as mpl
import numpy as np

#: Default figure size in inches: small enough that a committed notebook stays readable.
FIGSIZE = (7.0, 3.2)

#: The figure resolutions :func:`set_style` accepts, dots per inch (inclusive): below 30 the
#: text is unreadable, above 600 one figure is tens of megabytes in a notebook.
DPI_RANGE = (30, 600)


#: Largest side, inches, of a :func:`show_images` figure (Agg draws at most 2**16 px a
#: side: 100 inches at the largest :data:`DPI_RANGE` resolution, 600 dpi, is 60000 px).
MAX_FIGURE_INCHES = 100


def set_style(dpi: int = 80) -> None:
    """Apply the toolkit's figure style (modest size, readable fonts, no top/right spines).

    Parameters
    ----------
    dpi : int, default=80
        Figure and savefig resolution, dots per inch, in [:data:`DPI_RANGE`] (30 to 600).

    Raises
    ------
    TypeError
        ``dpi`` not a number (or a bool).
    ValueError
        ``dpi`` not a finite number in [30, 600] (NaN was stored, and every later figure
        failed; 1e9 was stored, and the next figure asked for petabytes).
    """
    # (a hand-written test: vision.checks.validate_params is a layer above this module)
    low, high = DPI_RANGE
    if isinstance(dpi, bool) or not isinstance(dpi, (int, float, np.number)):
        raise TypeError(f"dpi must be a number of dots per inch in [{low}, {high}], got "
                        f"{dpi!r} ({type(dpi).__name__})")
    if not np.isfinite(dpi) or not low <= dpi <= high:
        raise ValueError(f"dpi must be a finite number in [{low}, {high}] dots per inch, got "
                         f"{dpi!r}")
    mpl.rcParams.update(
        {
            "figure.figsize": FIGSIZE,
            "figure.dpi": dpi,
            "savefig.dpi": dpi,
            "font.size": 9,
            "axes.titlesize": 10,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "axes.grid": False,
            "image.interpolation": "nearest",
            "legend.fontsize": 8,
            "legend.frameon": False,
        }
    )


def legend_on_image(ax, **kwargs):
    """A legend that stays readable on top of an image: a white frame behind its text.

    :func:`set_style` draws legends without a frame (on a plain plot the frame is only
    clutter); over a photograph or a dark mask the text then vanishes.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes holding the image and the labelled lines.
    **kwargs : dict
        Passed on to :meth:`matplotlib.axes.Axes.legend` (``loc``, ``fontsize``, ...);
        ``fontsize`` defaults to 8 (points).

    Returns
    -------
    matplotlib.legend.Legend
    """
    kwargs.setdefault("fontsize", 8)
    kwargs.update(frameon=True, facecolor="white", edgecolor="0.6", framealpha=0.9)
    return ax.legend(**kwargs)


def show_images(
    images: Iterable[np.ndarray],
    titles: Iterable[str] | None = None,
    *,
    cmap: str = "gray",
    ncols: int | None = None,
    size: float = 2.4,
):
    """Draw images side by side; return the matplotlib figure.

    ``images`` are HxW (drawn with ``cmap``) or HxWx3 RGB arrays; ``size`` is the height
    of one panel in inches.

    Parameters
    ----------
    images : iterable of array-like
        At least one image (an array or a nested list of numbers), ``(H, W)`` or
        ``(H, W, 3)`` RGB (``(H, W, 4)`` RGBA too), each at least 1x1 pixel (the first one's
        aspect sets the panel shape).  Any iterable: a list, a tuple, a generator, an
        ``(N, H, W)`` stack.
    titles : iterable of str or None, default=None
        One title per image (a list, a tuple or a generator; not one string).
    cmap : str, default="gray"
        Colour map of the single-channel images.
    ncols : int or None, default=None
        Panels per row; None puts all in one row.
    size : float, default=2.4
        Height of one panel, inches.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        ``images`` (or one of them) a string, such as a file name, or not iterable; an
        image that does not hold numbers; ``titles`` one string or not iterable.
    ValueError
        No image (or one bare ``(H, W)`` or ``(H, W, 3)`` image array instead of a sequence;
        an ``(N, H, W)`` stack is drawn as ``N`` images), an image of another
        shape or with no pixel, a title count that differs from the image count,
        ``ncols < 1``, ``size`` not a number > 0, or a figure larger than
        :data:`MAX_FIGURE_INCHES` on a side.
    """
    import matplotlib.pyplot as plt

    # one image, not a sequence: (H, W) was refused as "images[0] ... got shape (W,)", an
    # (H, W, 3) RGB image drawn as H grey (W, 3) strips in one row (too large to render)
    if isinstance(images, np.ndarray) and (
            images.ndim == 2 or (images.ndim == 3 and images.shape[2] in (3, 4))):
        raise ValueError(f"images must be a sequence of images, got one {images.shape} array "
                         "(an image, not a stack of them): wrap it in a list")
    # a file name was drawn as its letters ("images[0] ... got shape ()"), a generator was
    # a TypeError from len() naming nothing
    images = _materialise(images, "images", "a list of image arrays")
    if len(images) == 0:
        raise ValueError("show_images needs at least one image")
    for k, image in enumerate(images):
        if isinstance(image, (str, bytes, Path)):
            raise TypeError(f"images[{k}] is a {type(image).__name__} ({str(image)[:60]!r}), "
                            "not an image: read the file first (e.g. plt.imread(path))")
    # a nested list (drawable) failed at images[0].shape with an AttributeError
    images = [_as_image(image, k) for k, image in enumerate(images)]
    for k, image in enumerate(images):
        if image.dtype.kind not in "biuf":
            raise TypeError(f"images[{k}] must hold numbers, got an array of dtype {image.dtype}")
        # (0, 5) was a ZeroDivisionError in the aspect, a 1-D image an IndexError
        shape = np.shape(image)
        if not (len(shape) == 2 or (len(shape) == 3 and shape[2] in (3, 4))) \
                or 0 in shape[:2]:
            raise ValueError(f"images[{k}] must be a non-empty (H, W) or (H, W, 3) RGB image, "
                             f"got shape {shape}")
    if titles is not None:
        # "ab" titled two images "a" and "b", silently
        titles = _materialise(titles, "titles", "a list of str, one per image")
    if titles is not None and len(titles) != len(images):
        raise ValueError(f"got {len(images)} images but {len(titles)} titles")
    if ncols is not None and (isinstance(ncols, bool) or not isinstance(ncols, (int, np.integer))
                              or ncols < 1):
        raise ValueError(f"ncols must be an integer >= 1 or None, got {ncols!r}")
    # (a string was a TypeError from inside numpy's isfinite)
    if isinstance(size, bool) or not isinstance(size, (int, float, np.number)) \
            or not (np.isfinite(size) and size > 0):
        raise ValueError(f"size must be a panel height > 0 inches, got {size}")
    ncols = ncols or len(images)
    nrows = int(np.ceil(len(images) / ncols))
    aspect = images[0].shape[1] / images[0].shape[0]
    width, height = size * aspect * ncols, size * nrows
    if max(width, height) > MAX_FIGURE_INCHES:  # size=1e9 failed in Agg, ncols=10**9 hung
        raise ValueError(f"the figure would be {width:.3g} x {height:.3g} inches, more than "
                         f"MAX_FIGURE_INCHES = {MAX_FIGURE_INCHES}: lower size ({size}) or "
                         f"ncols ({ncols}), or draw fewer images ({len(images)})")
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(size * aspect * ncols, size * nrows), squeeze=False
    )
    for ax in axes.flat:
        ax.axis("off")
    for k, image in enumerate(images):
        ax = axes.flat[k]
        ax.imshow(image, cmap=None if image.ndim == 3 else cmap)
        if titles is not None:
            ax.set_title(titles[k])
    fig.tight_layout()
    return fig


def _materialise(values, name: str, expected: str) -> list:
    """``values`` as a list (any iterable); ``TypeError`` for one string or a non-iterable."""
    if isinstance(values, (str, bytes, Path)):
        raise TypeError(f"{name} must be {expected}, got one {type(values).__name__} "
                        f"({str(values)[:60]!r})")
    try:
        return list(values)
    except TypeError:
        raise TypeError(f"{name} must be {expected}, got {type(values).__name__}") from None


def _as_image(image, k: int) -> np.ndarray:
    """``images[k]`` as an array; ``ValueError`` naming it for a ragged nested list (numpy's
    own message names no argument)."""
    try:
        return np.asarray(image)
    except ValueError:
        raise ValueError(f"images[{k}] is a ragged nested list (rows of different lengths), "
                         "not an image") from None
