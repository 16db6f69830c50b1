"""Image degradations of §4.5: Gaussian and salt-and-pepper noise, linear motion blur.

All functions take and return (H, W, 3) uint8 RGB images (or (N, H, W, 3) batches for
the ``*_batch`` helpers) and never change the input.

Motion blur is a convolution with a line kernel of length ``L = fraction * width``
pixels (the thesis's "10 %, 25 %, 40 %" levels read as blur length relative to the image
width).  A line kernel's frequency response is a sinc with *zeros*: those spatial
frequencies are multiplied by 0 and are gone.  An unsharp mask, ``(1 + a) I - a G*I``,
only multiplies every frequency by a finite gain; it cannot bring back what was zeroed,
and as ``L`` grows more and lower frequencies fall in the nulls (the first is at
``1/L`` cycles per pixel), which is why sharpening fails for strong blur.
"""

from __future__ import annotations

import cv2
import numpy as np

from agbot_lite.vision.checks import Interval, check_color_image, validate_params


def _noise_rng(rng, owner: str) -> np.random.Generator:
    """``rng`` as a Generator: a Generator itself, or an integer seed >= 0 (not a bool)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if not Interval(int, 0)(rng):  # True was seed 1, -1 and 2.5 numpy's own errors
        raise ValueError(f"{owner}: rng must be a numpy Generator or an integer seed >= 0, "
                         f"got {rng!r}")
    return np.random.default_rng(rng)


def gaussian_noise(
    image: np.ndarray, sigma: float, rng: np.random.Generator | int = 0
) -> np.ndarray:
    """Add zero-mean Gaussian noise of standard deviation ``sigma`` grey levels, clip to 0-255.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    sigma : float
        Standard deviation in grey levels (>= 0).
    rng : numpy.random.Generator or int, default=0
        Generator or seed.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8.

    Raises
    ------
    ValueError
        ``sigma`` not a finite number >= 0, or ``rng`` neither a Generator nor an integer
        seed >= 0.
    """
    check_color_image(image, "rgb")
    if not Interval(float, 0)(sigma):  # ("10" was numpy's 'ufunc isfinite' TypeError)
        raise ValueError(f"sigma must be a finite number >= 0, got {sigma!r}")
    rng = _noise_rng(rng, "gaussian_noise")
    noisy = image.astype(np.float32) + rng.normal(0, sigma, image.shape).astype(np.float32)
    return np.clip(np.round(noisy), 0, 255).astype(np.uint8)


def salt_and_pepper(
    image: np.ndarray, amount: float, rng: np.random.Generator | int = 0
) -> np.ndarray:
    """Set a fraction ``amount`` (0-1) of pixels to black or white (half each), all channels.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    amount : float
        Fraction of pixels, in [0, 1].
    rng : numpy.random.Generator or int, default=0
        Generator or seed.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8.

    Raises
    ------
    ValueError
        ``amount`` not a number in [0, 1], or ``rng`` neither a Generator nor an integer
        seed >= 0.
    """
    check_color_image(image, "rgb")
    if not Interval(float, 0, 1)(amount):  # (True was every pixel, "0.1" a '<=' TypeError)
        raise ValueError(f"amount must be a number in [0, 1], got {amount!r}")
    rng = _noise_rng(rng, "salt_and_pepper")
    out = image.copy()
    u = rng.random(image.shape[:2])
    out[u < amount / 2] = 0
    out[(u >= amount / 2) & (u < amount)] = 255
    return out


def motion_kernel(length: int, angle_deg: float = 0.0) -> np.ndarray:
    """Normalised line kernel (length x length) float32 at ``angle_deg`` (0 = horizontal).

    Parameters
    ----------
    length : int
        Blur length in pixels, a whole number >= 1.
    angle_deg : float, default=0.0
        Direction, degrees (0 = horizontal).

    Returns
    -------
    numpy.ndarray
        ``(length, length)`` float32 summing to 1.

    Raises
    ------
    ValueError
        ``length`` not a whole number >= 1, or ``angle_deg`` not a finite number (NaN gave
        an all-NaN kernel).
    """
    validate_params("motion_kernel", {"angle_deg": angle_deg}, {"angle_deg": Interval(float)})
    # 2.7 was cut to a 2-pixel kernel, NaN failed inside int()
    if not (Interval(float, 1)(length) and float(length).is_integer()):
        raise ValueError(f"blur length must be an integer >= 1 pixel, got {length!r}")
    length = int(length)
    k = np.zeros((length, length), np.float32)
    k[length // 2, :] = 1.0
    if angle_deg:
        m = cv2.getRotationMatrix2D(((length - 1) / 2, (length - 1) / 2), angle_deg, 1.0)
        k = cv2.warpAffine(k, m, (length, length), flags=cv2.INTER_LINEAR)
    return k / k.sum()


def motion_blur(image: np.ndarray, fraction: float, angle_deg: float = 0.0) -> np.ndarray:
    """Linear motion blur of length ``fraction * width`` pixels (e.g. 0.10, 0.25, 0.40).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    fraction : float
        Blur length as a fraction of the image width, in [0, 1] (a length of at most one
        pixel returns a copy).
    angle_deg : float, default=0.0
        Direction, degrees (0 = horizontal).

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8.

    Raises
    ------
    ValueError
        ``fraction`` outside [0, 1], or ``angle_deg`` not a finite number (NaN gave a white
        image).
    """
    check_color_image(image, "rgb")
    validate_params("motion_blur", {"angle_deg": angle_deg}, {"angle_deg": Interval(float)})
    if not 0 <= fraction <= 1:
        raise ValueError(f"blur fraction must be in [0, 1], got {fraction}")
    length = int(round(fraction * image.shape[1]))
    if length <= 1:
        return image.copy()
    return cv2.filter2D(
        image, -1, motion_kernel(length, angle_deg), borderType=cv2.BORDER_REFLECT_101
    )


def unsharp_mask(image: np.ndarray, sigma: float = 2.0, amount: float = 1.5) -> np.ndarray:
    """Sharpen: ``(1 + amount) * I - amount * GaussianBlur(I, sigma)``, clipped to 0-255.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    sigma : float, default=2.0
        Gaussian blur standard deviation, px (> 0, at most the image's larger side).
    amount : float, default=1.5
        Sharpening gain (>= 0).

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8.

    Raises
    ------
    ValueError
        ``sigma <= 0``, ``sigma`` above the image's larger side, or ``amount < 0``.
    """
    check_color_image(image, "rgb")
    if not (np.isfinite(sigma) and np.isfinite(amount)) or sigma <= 0 or amount < 0:
        raise ValueError(f"need sigma > 0 and amount >= 0, got sigma={sigma}, amount={amount}")
    side = max(image.shape[:2])
    if sigma > side:
        # OpenCV's kernel has about 6 sigma taps: sigma=1e9 was killed for memory
        raise ValueError(f"sigma must be at most the image's larger side, {side} px, got "
                         f"{sigma:g}")
    blurred = cv2.GaussianBlur(image, (0, 0), sigma)
    return cv2.addWeighted(image, 1 + amount, blurred, -amount, 0)


def kernel_response(length: int, n: int = 257) -> tuple[np.ndarray, np.ndarray]:
    """|frequency response| of a horizontal line kernel: (frequencies in cycles/px, gain).

    Equal to ``|sin(pi f L) / (L sin(pi f))|``; zero at ``f = k / L``.

    Parameters
    ----------
    length : int
        Kernel length ``L`` in pixels.
    n : int, default=257
        Frequencies sampled on [0, 0.5] cycles/px.

    Returns
    -------
    frequencies : numpy.ndarray
        ``(n,)`` cycles/px.
    gain : numpy.ndarray
        ``(n,)`` in [0, 1].

    Raises
    ------
    ValueError
        ``length < 1`` or ``n < 2``.
    """
    if isinstance(length, bool) or int(length) != length or length < 1:
        raise ValueError(f"blur length must be an integer >= 1 pixel, got {length}")
    if isinstance(n, bool) or int(n) != n or n < 2:
        raise ValueError(f"n (frequencies sampled) must be an integer >= 2, got {n}")
    f = np.linspace(0, 0.5, int(n))
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.abs(np.sin(np.pi * f * length) / (length * np.sin(np.pi * f)))
    g[0] = 1.0
    return f, g


def apply_batch(fn, images: np.ndarray, *args, seed: int = 0, **kwargs) -> np.ndarray:
    """Apply a degradation to every image of an (N, H, W, 3) batch (noise seeded per image).

    Parameters
    ----------
    fn : callable
        A degradation of this module (``image, level, ...`` -> image).
    images : numpy.ndarray
        ``(N, H, W, 3)`` uint8 RGB.
    *args
        Passed to ``fn`` after the image (e.g. the level).
    seed : int, default=0
        Image ``k`` gets ``rng=seed + k`` (noise functions only).
    **kwargs
        Passed to ``fn``.

    Returns
    -------
    numpy.ndarray
        ``(N, H, W, 3)`` uint8.

    Raises
    ------
    TypeError
        ``images`` is not a numpy array.
    ValueError
        ``seed`` not an integer >= 0, ``images`` not 4-D, or an empty batch (``N = 0``):
        refused rather than returned empty, since nothing would check ``fn``'s arguments
        and a score over no images (:func:`accuracy_curve`) means nothing.
    """
    if not isinstance(images, np.ndarray):
        raise TypeError(f"images must be a numpy array (N, H, W, 3), got "
                        f"{type(images).__name__}")
    if images.ndim != 4:
        raise ValueError(f"expected an (N, H, W, 3) batch, got shape {images.shape}")
    if not Interval(int, 0)(seed):  # (True was seed 1, -1 numpy's "expected non-negative")
        raise ValueError(f"apply_batch: seed must be an integer >= 0, got {seed!r}")
    if len(images) == 0:  # was numpy's "need at least one array to stack"
        raise ValueError(f"images is an empty batch (shape {images.shape}); apply_batch needs "
                         "at least one image")
    noisy = fn in (gaussian_noise, salt_and_pepper)
    out = []
    for k, im in enumerate(images):
        out.append(fn(im, *args, rng=seed + k, **kwargs) if noisy else fn(im, *args, **kwargs))
    return np.stack(out)


def accuracy_curve(
    classifier, images: np.ndarray, labels: np.ndarray, fn, levels, **kwargs
) -> np.ndarray:
    """Test accuracy of ``classifier`` (with ``score``) for each degradation level.

    Parameters
    ----------
    classifier : object
        Has ``score(images, labels) -> float``.
    images : numpy.ndarray
        ``(N, H, W, 3)`` uint8 RGB.
    labels : numpy.ndarray
        ``(N,)`` int.
    fn : callable
        The degradation (see :func:`apply_batch`).
    levels : iterable of float
        The degradation levels.
    **kwargs
        Passed to :func:`apply_batch` (``seed``) and ``fn``.

    Returns
    -------
    numpy.ndarray
        ``(len(levels),)`` accuracies in [0, 1].
    """
    return np.array(
        [classifier.score(apply_batch(fn, images, level, **kwargs), labels) for level in levels]
    )
