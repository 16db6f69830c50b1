"""The embedded samples in ``data/samples``: where they are and the manifest that checks them.

The samples are *made* by :mod:`agbot_lite.samples` (it runs the generators, a layer above
this loader); here are the paths and ``MANIFEST.json`` (each file's SHA-256), so a test can
prove the committed files are exactly what the code makes.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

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


def sample_path(*parts: str) -> Path:
    """Path of one embedded sample file; a clear error when it has not been generated.

    Parameters
    ----------
    *parts : str
        Path components inside ``data/samples``.

    Returns
    -------
    Path
        The existing path.

    Raises
    ------
    FileNotFoundError
        The sample has not been generated.
    """
    path = samples_dir().joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(
            f"sample {'/'.join(parts)} not found in {samples_dir()}: "
            "run 'python -m agbot_lite make-samples'"
        )
    return path
