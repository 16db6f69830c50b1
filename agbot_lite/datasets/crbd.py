"""Crop Row Benchmark Dataset (CRBD) formats: ``.crp`` ground truth and ``.tmg`` results.

``.crp``: one line per image row, from the first row with visible crops down to the bottom
of the image, two numbers per line: ``c``, the horizontal offset (pixels) of the central crop
row from the image centre column, and ``d``, the distance (pixels) between adjacent crop rows
in that image row.  Crop row ``k`` (k = ..., -1, 0, 1, ...) lies at column
``width / 2 + c + k * d``.

``.tmg``: one line per image row (all of them), three absolute columns of three adjacent
detected crop rows.

Any folder laid out like CRBD (``images/``, ``gt/``, optionally ``tmgem/``) loads the same
way, including the synthetic samples.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")

def _is_truncated(raw: bytes) -> bool:
    """True when a JPEG's last scan has no end-of-image marker after it, or a PNG has no
    IEND chunk (other formats: False; OpenCV's own decoding decides)."""
    if raw.startswith(b"\xff\xd8"):
        # inside entropy-coded data 0xFF is always stuffed, so FFD9 after the last
        # start-of-scan (FFDA) is the real end; an EXIF thumbnail's pair comes before it
        return raw.rfind(b"\xff\xd9") < raw.rfind(b"\xff\xda")
    if raw.startswith(b"\x89PNG"):
        return b"IEND\xaeB`\x82" not in raw
    return False


def read_image_file(path: str | Path) -> np.ndarray:
    """An image file as (H, W, 3) uint8 RGB; a clear error naming the file otherwise.

    OpenCV decodes a JPEG cut in half without an error (the missing part comes out grey,
    with only a warning on stderr), which would be scored as if it were the picture; a JPEG
    or PNG whose end marker is missing is therefore refused as truncated.

    Parameters
    ----------
    path : str or Path
        A JPEG, PNG or other file OpenCV decodes.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.

    Raises
    ------
    FileNotFoundError
        No such file.
    IsADirectoryError
        ``path`` is a folder.
    ValueError
        An empty, truncated or undecodable file.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"image {path} is a folder, not an image file")
    if not path.is_file():
        raise FileNotFoundError(f"image {path} does not exist")
    data = np.fromfile(str(path), np.uint8)
    if not data.size:
        raise ValueError(f"image {path} is an empty file")
    if _is_truncated(data.tobytes()):
        raise ValueError(f"image {path} is truncated (no end-of-image marker); "
                         "re-copy or re-export it")
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"{path} is not an image OpenCV can decode")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


@dataclass(frozen=True)
class CropRowTruth:
    """Ground truth of one image in CRBD's ``.crp`` form.

    Parameters
    ----------
    offset : numpy.ndarray
        ``c`` per image row, shape ``(n,)``, pixels from the image centre column.
    spacing : numpy.ndarray
        ``d`` per image row, shape ``(n,)``, pixels between adjacent rows.
    first_row : int
        Image row (0 = top) of the first line; the last line is image row ``height - 1``.
    height : int, default=240
        Image height in pixels.
    width : int, default=320
        Image width in pixels.

    Raises
    ------
    TypeError
        ``offset`` or ``spacing`` not numbers.
    ValueError
        ``offset`` and ``spacing`` not 1-D of one length with at least one line, not
        finite, a spacing not > 0 (as :func:`read_crp`), ``height`` or ``width`` not an
        integer >= 1, ``first_row`` not an integer >= 0, or lines not ending at the bottom
        row.
    """

    offset: np.ndarray
    spacing: np.ndarray
    first_row: int
    height: int = 240
    width: int = 320

    def __post_init__(self):
        for name in ("offset", "spacing"):  # (lists too; stored as float arrays)
            value = getattr(self, name)
            array = np.asarray(value)
            if array.dtype.kind not in "iuf":
                raise TypeError(f"CropRowTruth: {name} must be numbers (pixels), got "
                                f"{value!r:.80}")
            object.__setattr__(self, name, array.astype(float, copy=False))
        _check_size(height=self.height, width=self.width)
        if (isinstance(self.first_row, bool) or not isinstance(self.first_row, int | np.integer)
                or self.first_row < 0):
            raise ValueError(f"CropRowTruth: first_row must be an integer >= 0 (an image row), "
                             f"got {self.first_row!r}")
        if self.offset.shape != self.spacing.shape or self.offset.ndim != 1:
            raise ValueError("offset and spacing must be 1-D arrays of the same length")
        if not self.offset.size:
            raise ValueError("CropRowTruth needs at least one ground-truth line")
        for name in ("offset", "spacing"):
            if not np.isfinite(getattr(self, name)).all():
                raise ValueError(f"CropRowTruth: {name} must be finite pixels, got NaN or inf")
        if not (self.spacing > 0).all():
            raise ValueError(f"CropRowTruth: the row spacing d must be > 0 pixels in every line, "
                             f"got {self.spacing.min():g}")
        if self.first_row + len(self.offset) != self.height:
            raise ValueError(
                f"{len(self.offset)} ground-truth lines starting at row {self.first_row} "
                f"do not end at the bottom of a {self.height}-row image"
            )

    @property
    def rows(self) -> np.ndarray:
        """Image row index of each line, shape (n,)."""
        return np.arange(self.first_row, self.height)

    def columns(self, k: int | np.ndarray) -> np.ndarray:
        """Column of crop row(s) ``k`` in every ground-truth image row.

        ``k`` an int gives shape (n,); an array of m ints gives shape (n, m).  ``k`` must be
        finite numbers: "1" was parsed, True read as row 1 and NaN gave NaN columns.
        """
        raw = np.asarray(k)
        if raw.dtype.kind not in "iuf" or not np.all(np.isfinite(raw)):
            raise ValueError(f"columns: k must be finite row indices (numbers), got {k!r}")
        k = raw.astype(float)
        centre = self.width / 2 + self.offset
        if k.ndim == 0:
            return centre + k * self.spacing
        return centre[:, None] + k[None, :] * self.spacing[:, None]


def _check_size(**sizes) -> None:
    """Image sizes (``height=``, ``width=``) as integers >= 1, a ValueError naming one."""
    for name, value in sizes.items():
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1 (pixels), got {value!r}")


def _read_number_lines(path: Path, n: int, layout: str) -> list[tuple[int, tuple[float, ...]]]:
    """``(line number, values)`` of every non-blank line of ``path``, each ``n`` finite
    numbers (tabs or spaces, LF or CRLF); a ``ValueError`` names the file and line."""
    try:
        text = path.read_text()
    except UnicodeDecodeError as err:  # (a binary file: the codec's message named no file)
        raise ValueError(f"{path}: not a text file ({err.reason} at byte {err.start}); "
                         f"expected {n} numbers per line ({layout})") from None
    lines = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != n:
            raise ValueError(f"{path}:{number}: expected {n} numbers ({layout}), got {line!r}")
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            raise ValueError(f"{path}:{number}: not numbers: {line!r}") from None
        if not np.isfinite(values).all():
            raise ValueError(f"{path}:{number}: values must be finite numbers, got {line!r}")
        lines.append((number, values))
    return lines


def read_crp(path: str | Path, height: int = 240, width: int = 320) -> CropRowTruth:
    """Read a ``.crp`` file (LF or CRLF, tabs or spaces); errors name the file and line.

    Every value must be finite and every spacing ``d`` positive (a NaN line would otherwise
    be scored as if it were a row, and a zero spacing puts every row on the central one).

    Parameters
    ----------
    path : str or Path
        The ``.crp`` file.
    height : int, default=240
        Image height, pixels (the lines end at its bottom row).
    width : int, default=320
        Image width, pixels.

    Returns
    -------
    CropRowTruth
        The ground truth.

    Raises
    ------
    FileNotFoundError
        No such file.
    IsADirectoryError
        ``path`` is a folder.
    ValueError
        A malformed line, no line, more lines than ``height``, a file that is not text, or
        ``height`` or ``width`` not an integer >= 1.
    """
    _check_size(height=height, width=width)
    path = Path(path)
    if path.is_dir():  # it said "does not exist"
        raise IsADirectoryError(f"ground-truth file {path} is a folder, not a file")
    if not path.is_file():
        raise FileNotFoundError(f"ground-truth file {path} does not exist")
    values = []
    for number, (c, d) in _read_number_lines(path, 2, "c d"):
        if d <= 0:
            raise ValueError(f"{path}:{number}: the row spacing d must be > 0 pixels, got {d:g}")
        values.append((c, d))
    if not values:
        raise ValueError(f"{path} holds no ground-truth lines")
    if len(values) > height:
        raise ValueError(f"{path} has {len(values)} lines, more than the image's {height} rows")
    array = np.array(values)
    return CropRowTruth(array[:, 0], array[:, 1], height - len(values), height, width)


def write_crp(truth: CropRowTruth, path: str | Path) -> None:
    """Write ``truth`` in ``.crp`` form (tab-separated, 6 decimals, LF).

    Parameters
    ----------
    truth : CropRowTruth
        The ground truth.
    path : str or Path
        The file (overwritten).
    """
    lines = [f"{c:.6f}\t{d:.6f}" for c, d in zip(truth.offset, truth.spacing, strict=True)]
    Path(path).write_text("\n".join(lines) + "\n")


def read_tmg(path: str | Path, height: int = 240) -> np.ndarray:
    """Read a ``.tmg`` file: array (height, 3) of absolute columns of three adjacent rows.

    Errors name the file and line, as :func:`read_crp`'s do; every value must be finite (a
    NaN line was scored as a row missed, silently).

    Parameters
    ----------
    path : str or Path
        The ``.tmg`` file.
    height : int, default=240
        Image height, pixels (one line per image row).

    Returns
    -------
    numpy.ndarray
        ``(height, 3)`` float64 columns, pixels.

    Raises
    ------
    FileNotFoundError
        No such file.
    IsADirectoryError
        ``path`` is a folder.
    ValueError
        A line that is not 3 finite numbers, not ``height`` lines, a file that is not
        text, or ``height`` not an integer >= 1.
    """
    # height="240" was "expected 240 lines x 3 columns, got 240 lines", 240.0 a reshape
    # TypeError: checked as read_crp checks it
    _check_size(height=height)
    path = Path(path)
    if path.is_dir():  # it said "does not exist"
        raise IsADirectoryError(f"result file {path} is a folder, not a file")
    if not path.is_file():
        raise FileNotFoundError(f"result file {path} does not exist")
    # (np.loadtxt took NaN and inf, and printed a raw "Empty input file" warning)
    lines = _read_number_lines(path, 3, "the columns of three rows")
    if len(lines) != height:
        raise ValueError(f"{path}: expected {height} lines x 3 columns, got {len(lines)} lines")
    return np.array([values for _, values in lines], dtype=float).reshape(height, 3)


#: Column written for a missing row (NaN) in a ``.tmg`` file: outside the image, so CRDA
#: scores it 0 as it does NaN, and :func:`read_tmg` (which refuses non-finite values) reads
#: it back.
MISSING_TMG_COLUMN = -1.0


def write_tmg(columns: np.ndarray, path: str | Path) -> None:
    """Write a (height, 3) array of absolute columns in ``.tmg`` form.

    Parameters
    ----------
    columns : numpy.ndarray
        ``(height, 3)`` absolute columns, pixels; NaN where a row is missing, written as
        :data:`MISSING_TMG_COLUMN` (-1: the benchmark's files hold numbers only).
    path : str or Path
        The file (overwritten; tab-terminated values, 6 decimals, LF).

    Raises
    ------
    ValueError
        ``columns`` not of shape ``(height, 3)``, or holding an infinite value.
    IsADirectoryError
        ``path`` is a folder.
    """
    columns = np.asarray(columns, dtype=float)
    if columns.ndim != 2 or columns.shape[1] != 3:
        raise ValueError(f"expected an array of shape (height, 3), got {columns.shape}")
    if np.isinf(columns).any():
        raise ValueError(f"write_tmg: columns must be finite pixels or NaN (a missing row), got "
                         f"{np.count_nonzero(np.isinf(columns))} infinite value(s)")
    path = Path(path)
    if path.is_dir():  # it was "[Errno 21] Is a directory"
        raise IsADirectoryError(f"result file {path} is a folder, not a file")
    columns = np.where(np.isnan(columns), MISSING_TMG_COLUMN, columns)
    lines = ["".join(f"{v:.6f}\t" for v in row) for row in columns]
    path.write_text("\n".join(lines) + "\n")


@dataclass(frozen=True)
class CRBDItem:
    """One image of a CRBD-format folder and the paths of its companions.

    Parameters
    ----------
    name : str
        The image's file stem.
    image_path : Path
        The image file.
    gt_path : Path or None
        Its ``.crp`` (None: none found).
    tmg_path : Path or None, default=None
        Its TMGEM ``.tmg`` result (None: none found).
    """

    name: str
    image_path: Path
    gt_path: Path | None
    tmg_path: Path | None = None

    def load_image(self) -> np.ndarray:
        """The image as uint8 RGB, shape (H, W, 3) (:func:`read_image_file`'s checks)."""
        return read_image_file(self.image_path)

    def load_truth(self, image_shape: tuple[int, ...] | None = None) -> CropRowTruth:
        """The ``.crp`` ground truth; FileNotFoundError naming the file when absent.

        ``image_shape`` (H, W[, 3]) of the already loaded image saves decoding it again.
        """
        if self.gt_path is None:
            raise FileNotFoundError(f"no ground truth .crp for image {self.image_path.name}")
        if image_shape is None:
            image_shape = self.load_image().shape
        return read_crp(self.gt_path, height=image_shape[0], width=image_shape[1])


def iter_crbd(
    images: str | Path, gt: str | Path | None = None, tmgem: str | Path | None = None
) -> Iterator[CRBDItem]:
    """Items of a CRBD-format dataset, sorted by name.

    ``images`` is either the dataset folder (holding ``images/``, ``gt/``, ``tmgem/``) or the
    images folder itself, with ``gt``/``tmgem`` given separately.  An image without a ``.crp``
    is still yielded, with ``gt_path=None``, so callers can report it and go on.

    Parameters
    ----------
    images : str or Path
        The dataset folder, or its images folder.
    gt : str or Path or None, default=None
        The ``.crp`` folder; None is ``<dataset>/gt`` when ``images`` is the dataset folder,
        else no ground truth.
    tmgem : str or Path or None, default=None
        The ``.tmg`` folder; None is ``<dataset>/tmgem`` when it exists.

    Yields
    ------
    CRBDItem
        One per image (suffixes :data:`IMAGE_SUFFIXES`), by name.

    Raises
    ------
    FileNotFoundError
        No image folder, or no image in it.
    """
    images = Path(images)
    if (images / "images").is_dir():
        root = images
        images = root / "images"
        gt = gt if gt is not None else root / "gt"
        if tmgem is None and (root / "tmgem").is_dir():
            tmgem = root / "tmgem"
    if not images.is_dir():
        raise FileNotFoundError(f"image folder {images} does not exist")
    # a folder named like an image ("x.jpg/") is not an image
    paths = sorted(p for p in images.iterdir()
                   if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if not paths:
        raise FileNotFoundError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in {images}")
    for path in paths:
        crp = Path(gt) / f"{path.stem}.crp" if gt is not None else None
        tmg = Path(tmgem) / f"{path.stem}.tmg" if tmgem is not None else None
        yield CRBDItem(
            path.stem,
            path,
            crp if crp is not None and crp.is_file() else None,
            tmg if tmg is not None and tmg.is_file() else None,
        )
