"""A synthetic two-camera checkerboard pair with its exact homography (for ch. 7 without data).

A flat board (a checkerboard on white paper) is imaged by two virtual cameras, each a
homography from board coordinates to its image: ``x_L ~ H_L b`` and ``x_R ~ H_R b``.  The
left-to-right homography is then known exactly: ``H = H_R H_L^-1``, as are the true
pixel positions of every inner corner, so an estimate can be checked to the decimal.

Images are rendered at ``supersample`` times the size and averaged down (anti-aliased
edges, like a real lens), on a blue mat like the thesis rig, with a little sensor noise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from agbot_lite.vision.checks import Interval, validate_params

MAT_BGR = (150, 80, 30)
#: Largest width or height of a synthetic pair's images, pixels (as the field's images).
MAX_SIZE = 4096


@dataclass(frozen=True)
class SyntheticPair:
    """A rendered pair: BGR uint8 images, the true left->right ``H`` and true corners.

    ``left_corners``/``right_corners`` (N, 2) px, row by row as OpenCV orders them in
    the left image; ``board_corners`` (N, 2) the same corners in board units.

    Parameters
    ----------
    left, right : numpy.ndarray
        ``(height, width, 3)`` uint8 BGR images.
    H : numpy.ndarray
        ``(3, 3)`` true left -> right homography, ``H[2, 2] = 1``.
    H_left, H_right : numpy.ndarray
        ``(3, 3)`` board pixels -> left / right image pixels.
    pattern : tuple of int
        ``(cols, rows)`` inner corners.
    board_corners : numpy.ndarray
        ``(N, 2)`` inner corners in board pixels.
    left_corners, right_corners : numpy.ndarray
        ``(N, 2)`` true corner positions in the two images, px.
    """

    left: np.ndarray
    right: np.ndarray
    H: np.ndarray
    H_left: np.ndarray
    H_right: np.ndarray
    pattern: tuple[int, int]
    board_corners: np.ndarray
    left_corners: np.ndarray
    right_corners: np.ndarray


def _check_board(pattern, square, margin) -> tuple[int, int]:
    """``pattern`` as (cols, rows) after checking the board's integers."""
    def whole(value) -> bool:
        return isinstance(value, (int, np.integer)) and not isinstance(value, bool)

    if isinstance(pattern, str) or not isinstance(pattern, Sequence) or len(pattern) != 2:
        # (3, 3, 3) was "too many values to unpack", 7 "cannot unpack non-iterable int"
        raise ValueError(f"pattern needs at least 2x2 integer inner corners (cols, rows), got "
                         f"{pattern!r}")
    cols, rows = pattern
    if not (whole(cols) and whole(rows)) or cols < 2 or rows < 2:
        # (0, 0) drew a single dark square, square=0 a blank image
        raise ValueError(f"pattern needs at least 2x2 integer inner corners, got {tuple(pattern)}")
    if not (whole(square) and whole(margin)) or square < 1 or margin < 0:
        raise ValueError(f"need integers square >= 1 and margin >= 0 px, got square={square!r}, "
                         f"margin={margin!r}")
    return int(cols), int(rows)


def board_image(
    pattern: tuple[int, int] = (7, 7), square: int = 40, margin: int = 40
) -> np.ndarray:
    """A grey checkerboard with ``pattern`` inner corners on a white margin, uint8 (H, W).

    Parameters
    ----------
    pattern : tuple of int, default=(7, 7)
        ``(cols, rows)`` inner corners.
    square : int, default=40
        Square side, board pixels.
    margin : int, default=40
        White margin, board pixels.

    Returns
    -------
    numpy.ndarray
        ``((rows + 1) * square + 2 * margin, (cols + 1) * square + 2 * margin)`` uint8.

    Raises
    ------
    ValueError
        Fewer than 2x2 inner corners (no corner OpenCV could find), ``square < 1`` or
        ``margin < 0``.
    """
    cols, rows = _check_board(pattern, square, margin)
    h = (rows + 1) * square + 2 * margin
    w = (cols + 1) * square + 2 * margin
    board = np.full((h, w), 245, np.uint8)
    for r in range(rows + 1):
        for c in range(cols + 1):
            if (r + c) % 2 == 0:
                y, x = margin + r * square, margin + c * square
                board[y : y + square, x : x + square] = 25
    return board


def inner_corners(
    pattern: tuple[int, int] = (7, 7), square: int = 40, margin: int = 40
) -> np.ndarray:
    """Board-pixel coordinates of the inner corners, row by row, shape (cols*rows, 2).

    Pixel centres are at integer coordinates, so a corner between pixels ``k-1`` and
    ``k`` lies at ``k - 0.5``.

    Parameters
    ----------
    pattern : tuple of int, default=(7, 7)
        ``(cols, rows)`` inner corners.
    square : int, default=40
        Square side, board pixels.
    margin : int, default=40
        White margin, board pixels.

    Returns
    -------
    numpy.ndarray
        ``(cols * rows, 2)`` float64 ``(x, y)``.

    Raises
    ------
    ValueError
        As :func:`board_image`.
    """
    cols, rows = _check_board(pattern, square, margin)
    xs = margin + square * np.arange(1, cols + 1) - 0.5
    ys = margin + square * np.arange(1, rows + 1) - 0.5
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def _camera(board_shape, image_size, rng, centre, scale, tilt, rotation) -> np.ndarray:
    """A board->image homography: rotate, scale, put at ``centre``, add perspective."""
    bh, bw = board_shape
    c, s = np.cos(rotation), np.sin(rotation)
    to_origin = np.array([[1, 0, -bw / 2], [0, 1, -bh / 2], [0, 0, 1]], float)
    rot = np.array([[c * scale, -s * scale, 0], [s * scale, c * scale, 0], [0, 0, 1]], float)
    persp = np.array([[1, 0, 0], [0, 1, 0], [tilt[0], tilt[1], 1]], float)
    place = np.array([[1, 0, centre[0]], [0, 1, centre[1]], [0, 0, 1]], float)
    return place @ persp @ rot @ to_origin


def _render(
    board: np.ndarray,
    H: np.ndarray,
    size: tuple[int, int],
    supersample: int,
    noise: float,
    rng: np.random.Generator,
) -> np.ndarray:
    height, width = size
    S = np.diag([supersample, supersample, 1.0])
    # pixel centres: big-image pixel (k + 0.5) * s - 0.5 corresponds to small pixel k
    shift = np.array([[1, 0, (supersample - 1) / 2], [0, 1, (supersample - 1) / 2], [0, 0, 1.0]])
    Hs = shift @ S @ H
    big = (height * supersample, width * supersample)
    grey = cv2.warpPerspective(
        board,
        Hs,
        (big[1], big[0]),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=0,
    )
    inside = cv2.warpPerspective(np.full(board.shape, 255, np.uint8), Hs, (big[1], big[0])) > 127
    image = np.empty(big + (3,), np.float32)
    image[:] = MAT_BGR
    image[inside] = grey[inside, None].astype(np.float32) * np.array([0.95, 1.0, 1.02], np.float32)
    image = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    image += rng.normal(0.0, noise, image.shape).astype(np.float32)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def synthetic_two_camera_pair(
    seed: int = 0,
    size: tuple[int, int] = (640, 360),
    pattern: tuple[int, int] = (7, 7),
    *,
    supersample: int = 4,
    noise: float = 2.0,
) -> SyntheticPair:
    """Render the board from two viewpoints that differ like the thesis rig's cameras.

    ``size`` is (width, height) of each image, pixels (width first, as everywhere in the
    package); same seed, same pixels and matrices.

    Parameters
    ----------
    seed : int, default=0
        Random seed of the viewpoints and the noise.
    size : tuple of int, default=(640, 360)
        ``(width, height)`` of each image, integer pixels (at least 160x120, at most
        :data:`MAX_SIZE` = 4096 each).
    pattern : tuple of int, default=(7, 7)
        ``(cols, rows)`` inner corners.
    supersample : int, default=4
        Rendering oversampling factor.
    noise : float, default=2.0
        Standard deviation of the sensor noise, grey levels.

    Returns
    -------
    SyntheticPair
        Images, true homographies and corners.

    Raises
    ------
    ValueError
        ``size`` not two integers from 160x120 to 4096x4096, ``pattern`` not two integers
        >= 2, ``supersample`` not an integer >= 1, ``noise`` not a finite number >= 0, or
        ``seed`` not an integer >= 0.
    """
    # 640.5 or NaN passed ">= 160" and failed in cv2.warpPerspective ("Can't parse 'dsize'")
    if isinstance(size, str) or not isinstance(size, Sequence) or len(size) != 2 or not (
            Interval(int, 160, MAX_SIZE)(size[0]) and Interval(int, 120, MAX_SIZE)(size[1])):
        raise ValueError(f"size must be (width, height), integers of at least 160x120 and at "
                         f"most {MAX_SIZE} pixels, got {size!r}")
    if isinstance(supersample, bool) or not isinstance(supersample, (int, np.integer)) \
            or supersample < 1:  # 0 failed with an IndexError deep in the renderer
        raise ValueError(f"supersample must be an integer >= 1, got {supersample!r}")
    if not Interval(float, 0)(noise):  # NaN noise was cast to grey levels, True read as 1
        raise ValueError(f"noise must be a finite grey-level std >= 0, got {noise!r}")
    # (NaN or 1.5 reached numpy's SeedSequence as a TypeError)
    validate_params("synthetic_two_camera_pair", locals(), {"seed": Interval(int, 0)})
    rng = np.random.default_rng(seed)
    board = board_image(pattern)
    width, height = size
    size = (height, width)  # the private helpers below work in array order
    fit = 0.55 * min(height / board.shape[0], width / board.shape[1])
    H_left = _camera(
        board.shape,
        size,
        rng,
        centre=(width * rng.uniform(0.40, 0.50), height * rng.uniform(0.50, 0.60)),
        scale=fit * rng.uniform(0.9, 1.0),
        tilt=(rng.uniform(-4e-4, 4e-4) / fit, rng.uniform(2e-4, 6e-4) / fit),
        rotation=rng.uniform(-0.25, -0.1),
    )
    H_right = _camera(
        board.shape,
        size,
        rng,
        centre=(width * rng.uniform(0.50, 0.60), height * rng.uniform(0.40, 0.50)),
        scale=fit * rng.uniform(1.0, 1.1),
        tilt=(rng.uniform(-4e-4, 4e-4) / fit, rng.uniform(2e-4, 6e-4) / fit),
        rotation=rng.uniform(0.1, 0.3),
    )
    left = _render(board, H_left, size, supersample, noise, rng)
    right = _render(board, H_right, size, supersample, noise, rng)
    corners = inner_corners(pattern)
    H = H_right @ np.linalg.inv(H_left)
    H = H / H[2, 2]
    left_pts = cv2.perspectiveTransform(corners[None], H_left)[0]
    right_pts = cv2.perspectiveTransform(corners[None], H_right)[0]
    return SyntheticPair(
        left, right, H, H_left, H_right, tuple(pattern), corners, left_pts, right_pts
    )
