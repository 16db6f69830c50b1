"""Access to the optional reference data beside the repository (``../shared``).

Nothing from there is ever copied into the repository; code reads it in place when
present and says clearly what is missing when it is not.
"""

from __future__ import annotations

from pathlib import Path

from agbot_lite.config import shared_dir
from agbot_lite.datasets.samples import check_parts


class SharedDataMissing(FileNotFoundError):
    """The optional reference data (or one file of it) is not on this machine."""


def require_shared(*parts: str) -> Path:
    """Path of ``<shared>/<parts...>``; raise :class:`SharedDataMissing` naming what is absent.

    >>> require_shared("reference", "thesis_values.json")  # doctest: +SKIP
    PosixPath('/.../shared/reference/thesis_values.json')

    Parameters
    ----------
    *parts : str
        Path components inside the shared folder.

    Returns
    -------
    Path
        The existing path.

    Raises
    ------
    SharedDataMissing
        No shared folder, or the path does not exist in it.
    TypeError
        A component is not a str.
    ValueError
        No component, or one that is empty, absolute or climbs out with ``..`` (the shared
        folder itself, or a file outside it, came back, silently).
    """
    parts = check_parts("require_shared", parts, "the shared folder",
                        "'reference', 'thesis_values.json'")
    root = shared_dir()
    if root is None:
        raise SharedDataMissing(
            "the reference data folder is not here: expected a 'shared' folder beside the "
            "repository, or set AGBOT_SHARED=/path/to/shared"
        )
    path = root.joinpath(*parts)
    if not path.exists():
        raise SharedDataMissing(f"{path} does not exist (looked inside the shared folder {root})")
    return path


def thesis_values() -> dict:
    """The thesis's printed and independently verified numbers (``thesis_values.json``)."""
    import json

    return json.loads(require_shared("reference", "thesis_values.json").read_text())
