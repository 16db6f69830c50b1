"""The embedded samples in ``data/samples``: where they are and the manifest that checks them.

The samples are *made* by :mod:`agbot_lite.samples` (it runs the generators, a layer above
this loader); here are the paths and ``MANIFEST.json`` (each file's SHA-256), so a test can
prove the committed files are exactly what the code makes.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path, PurePath

from agbot_lite.config import samples_dir

MANIFEST_NAME = "MANIFEST.json"

#: Marker file of a folder written by :func:`make_samples` (the only kind it writes into).
MARKER_NAME = ".agbot-samples"


def sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    str
        64 hex digits.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_manifest(root: Path | None = None) -> dict[str, str]:
    """The manifest of ``root`` (default ``data/samples``) as ``{relative path: sha256}``.

    Parameters
    ----------
    root : Path or None, default=None
        The samples folder; None is ``data/samples``.

    Returns
    -------
    dict of str to str
        ``{relative path: sha256}``.

    Raises
    ------
    FileNotFoundError
        No ``MANIFEST.json`` in ``root``.
    """
    root = Path(root) if root is not None else samples_dir()
    path = root / MANIFEST_NAME
    if not path.exists():
        raise FileNotFoundError(
            f"{path} is missing: run 'python -m agbot_lite make-samples' to create the samples"
        )
    return json.loads(path.read_text())


def check_parts(owner: str, parts: tuple, folder: str, example: str) -> tuple[str, ...]:
    """``parts`` as strings, checked to name something inside ``folder`` (for messages).

    Parameters
    ----------
    owner : str
        The function named in the message.
    parts : tuple
        Path components: at least one, each a str or path-like, none empty, ``.``,
        absolute or ``..``.
    folder : str
        The folder they are relative to, for the message.
    example : str
        Good components, for the message (e.g. ``"'toy', 'toy_plants.png'"``).

    Returns
    -------
    tuple of str
        The components.

    Raises
    ------
    TypeError
        A component is not a str (or path-like).
    ValueError
        No component, or one that is empty, ``.``, absolute or climbs out with ``..``.
    """
    if not parts:
        raise ValueError(f"{owner} needs at least one path component inside {folder}, such as "
                         f"{owner}({example})")
    for k, part in enumerate(parts):
        if not isinstance(part, (str, os.PathLike)) or isinstance(os.fspath(part), bytes):
            raise TypeError(f"{owner}: parts[{k}] must be a str, got {part!r} "
                            f"({type(part).__name__})")
    texts = tuple(os.fspath(part) for part in parts)
    for k, text in enumerate(texts):
        pure = PurePath(text)
        # ("." has no parts: it names the folder itself, or the folder of the part before)
        if not text.strip() or not pure.parts or pure.is_absolute() or ".." in pure.parts:
            raise ValueError(f"{owner}: parts[{k}] must name something inside {folder} (not "
                             f"empty, '.', absolute or with '..'), got {text!r}")
    return texts


def sample_path(*parts: str) -> Path:
    """Path of one embedded sample file; a clear error when it has not been generated.

    Parameters
    ----------
    *parts : str
        Path components inside ``data/samples`` (at least one; not empty, absolute or
        ``..``).

    Returns
    -------
    Path
        The existing path.

    Raises
    ------
    FileNotFoundError
        The sample has not been generated.
    TypeError
        A component is not a str.
    ValueError
        No component, or one that is empty, absolute or climbs out with ``..``: the
        samples folder itself, or a file outside it, came back as "a sample", silently.
    """
    parts = check_parts("sample_path", parts, "the samples folder", "'toy', 'toy_plants.png'")
    path = samples_dir().joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(
            f"sample {'/'.join(parts)} not found in {samples_dir()}: "
            "run 'python -m agbot_lite make-samples'"
        )
    return path
