"""Input validation shared by the package: clear errors instead of garbage (public API)."""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

CHANNEL_ORDERS = ("rgb", "bgr")


def check_color_image(image: np.ndarray, order: str, *, name: str = "image") -> np.ndarray:
    """Check that ``image`` is a non-empty HxWx3 uint8 array and ``order`` is 'rgb' or 'bgr'.

    Returns the image unchanged.  Raises ``TypeError`` for a non-array or a wrong dtype and
    ``ValueError`` for a wrong shape or an unknown channel order, naming what was found.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}
        The channel order.
    name : str, default="image"
        What the image is, for the error message.

    Returns
    -------
    numpy.ndarray
        ``image`` itself.
    """
    if order not in CHANNEL_ORDERS:
        raise ValueError(f"channel order must be 'rgb' or 'bgr' (say which), got {order!r}")
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{name} must be a numpy array, got {type(image).__name__}")
    if image.size == 0:
        raise ValueError(f"{name} is empty (shape {image.shape})")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(
            f"{name} must be a 3-channel colour image of shape (H, W, 3), got shape {image.shape}"
        )
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8 (0-255), got {image.dtype}")
    return image


def check_gray_image(image: np.ndarray, *, name: str = "image") -> np.ndarray:
    """Check that ``image`` is a non-empty HxW uint8 array; return it.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W)`` uint8.
    name : str, default="image"
        What the image is, for the error message.

    Returns
    -------
    numpy.ndarray
        ``image`` itself.

    Raises
    ------
    TypeError
        Not an array, or not uint8.
    ValueError
        Empty or not two-dimensional.
    """
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{name} must be a numpy array, got {type(image).__name__}")
    if image.size == 0:
        raise ValueError(f"{name} is empty (shape {image.shape})")
    if image.ndim != 2:
        raise ValueError(
            f"{name} must be a single-channel image of shape (H, W), got {image.shape}"
        )
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8 (0-255), got {image.dtype}")
    return image


def check_class_names(class_names) -> None:
    """Raise a ``ValueError`` unless ``class_names`` is a sequence of at least two distinct,
    non-empty strings (a plain string was read as its letters: "ab" meant classes 'a', 'b').

    Parameters
    ----------
    class_names : object
        The class names to check.

    Raises
    ------
    ValueError
        A string, not a sequence, fewer than two names, a name that is not a non-empty
        string, or a repeated name.
    """
    if isinstance(class_names, str | bytes) or not hasattr(class_names, "__len__"):
        raise ValueError(f"class_names must be a sequence of class names, not {class_names!r}")
    bad = [n for n in class_names if not isinstance(n, str) or not n]
    if bad:
        raise ValueError(f"class names must be non-empty strings, got {list(class_names)}")
    if len(class_names) < 2 or len(set(class_names)) != len(class_names):
        raise ValueError(f"need at least two distinct class names, got {list(class_names)}")


def to_rgb(image: np.ndarray, order: str) -> np.ndarray:
    """Validate and return an RGB view of ``image`` given its channel ``order``.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8.
    order : {"rgb", "bgr"}
        Its channel order.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8 RGB (a reversed view for ``"bgr"``, no copy).

    Raises
    ------
    TypeError, ValueError
        As :func:`check_color_image`.
    """
    check_color_image(image, order)
    return image if order == "rgb" else image[..., ::-1]


#: Largest side, px, of an image the package is asked to make (a warp's output size): a
#: camera image is well below it, and OpenCV's remap refuses sides of 32767 and more.
MAX_IMAGE_SIDE = 16384
#: Most pixels of an image the package is asked to make (64 Mpx: 192 MB as RGB uint8);
#: ``(10**6, 10**6)`` used to end in OpenCV's "Insufficient memory".
MAX_IMAGE_PIXELS = 2**26


def check_image_size(size, name: str = "size", *, minimum: int = 1) -> tuple[int, int]:
    """``size`` as ``(width, height)`` ints, each a whole number of pixels in
    ``[minimum, MAX_IMAGE_SIDE]`` and ``width * height <= MAX_IMAGE_PIXELS``.

    Integral floats (``120.0``) are taken as integers; fractions, NaN, bools and strings
    are refused (``int(120.7)`` cut a size silently).

    Parameters
    ----------
    size : tuple of int
        ``(width, height)`` px.
    name : str, default="size"
        What the size is, for the error message (e.g. ``"TopViewWarp: out_size"``).
    minimum : int, default=1
        Smallest width and height, px.

    Returns
    -------
    tuple of int
        ``(width, height)``.

    Raises
    ------
    ValueError
        Not a pair, a side that is not a whole number in ``[minimum, MAX_IMAGE_SIDE]``, or
        more than :data:`MAX_IMAGE_PIXELS` pixels.
    """
    try:
        pair = tuple(size)
    except TypeError:
        pair = ()
    if len(pair) != 2:
        raise ValueError(f"{name} must be (width, height) in pixels, got {size!r}")
    for side, v in zip(("width", "height"), pair, strict=True):
        if not (Interval(float, minimum)(v) and float(v).is_integer()):
            raise ValueError(f"{name} {side} must be a whole number of pixels >= {minimum} px, "
                             f"got {v!r}")
        if v > MAX_IMAGE_SIDE:
            raise ValueError(f"{name} {side} must be at most MAX_IMAGE_SIDE = "
                             f"{MAX_IMAGE_SIDE} px, got {v!r}")
    width, height = int(pair[0]), int(pair[1])
    if width * height > MAX_IMAGE_PIXELS:
        raise ValueError(f"{name} {width}x{height} is {width * height} pixels, more than "
                         f"MAX_IMAGE_PIXELS = {MAX_IMAGE_PIXELS}")
    return width, height


# ----------------------------------------------------------------------------- parameters
# One declarative pattern for constructor parameters (after scikit-learn's
# ``_parameter_constraints``): a class lists ``{name: constraint}`` once, and
# :func:`validate_params` checks them all with one error format naming the class, the
# parameter, what was expected and what was given.
@dataclass(frozen=True)
class Interval:
    """A real (or integer) number in an interval; ``None`` leaves a side open-ended.

    ``closed`` is ``"both"``, ``"left"``, ``"right"`` or ``"neither"``.

    Parameters
    ----------
    kind : type
        ``int`` (integers only) or ``float`` (any finite real).
    low, high : float or None, default=None
        Bounds; None leaves that side open-ended.
    closed : {"both", "left", "right", "neither"}, default="both"
        Which bounds belong to the interval.
    """

    kind: type
    low: float | None = None
    high: float | None = None
    closed: str = "both"

    def __call__(self, value: object) -> bool:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return False
        if self.kind is int and not isinstance(value, numbers.Integral):
            return False
        if not np.isfinite(float(value)):
            return False
        lo_ok = self.low is None or (
            value >= self.low if self.closed in ("both", "left") else value > self.low
        )
        hi_ok = self.high is None or (
            value <= self.high if self.closed in ("both", "right") else value < self.high
        )
        return bool(lo_ok and hi_ok)

    def __str__(self) -> str:
        what = "an integer" if self.kind is int else "a number"
        if self.low is None and self.high is None:  # "(-inf, inf)" read as if inf were allowed
            return what if self.kind is int else "a finite number"
        left = "[" if self.closed in ("both", "left") and self.low is not None else "("
        right = "]" if self.closed in ("both", "right") and self.high is not None else ")"
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        return f"{what} in {left}{low}, {high}{right}"


@dataclass(frozen=True)
class Options:
    """One of a fixed set of values.

    Parameters
    ----------
    values : tuple
        The accepted values.
    """

    values: tuple

    def __call__(self, value: object) -> bool:
        return value in self.values

    def __str__(self) -> str:
        return f"one of {list(self.values)}"


@dataclass(frozen=True)
class Check:
    """Any predicate, with the phrase the error message uses (``"a (K >= 3, 2) polygon"``).

    Parameters
    ----------
    predicate : callable
        ``value -> bool``.
    description : str
        What the predicate accepts, for the error message.
    allow_none : bool, default=False
        Also accept None.
    """

    predicate: Callable[[object], bool]
    description: str
    allow_none: bool = False

    def __call__(self, value: object) -> bool:
        return (self.allow_none and value is None) or bool(self.predicate(value))

    def __str__(self) -> str:
        return self.description + (" or None" if self.allow_none else "")


def validate_params(owner: str, params: dict[str, object], constraints: dict) -> None:
    """Raise ``ValueError`` naming ``owner`` and the first parameter breaking its constraint.

    ``constraints`` maps a parameter name to an :class:`Interval`, :class:`Options` or
    :class:`Check`; the message reads ``"Owner: name must be <constraint>, got <value>"``.

    Parameters
    ----------
    owner : str
        The class (or function) named in the message.
    params : dict of str to object
        The values by parameter name (e.g. ``locals()`` of ``__init__``).
    constraints : dict of str to Interval, Options or Check
        The constraint of every parameter to check (each must be in ``params``).

    Raises
    ------
    ValueError
        The first parameter breaking its constraint.
    """
    for name, constraint in constraints.items():
        value = params[name]
        if not constraint(value):
            raise ValueError(f"{owner}: {name} must be {constraint}, got {value!r}")
