"""Notebook conventions shared by every chapter: seeding, fast mode and paths.

Environment variables (all optional):

``AGBOT_FAST``
    ``1`` switches on the fast mode used by CI and the test suite: fewer epochs,
    fewer frames, smaller sweeps.  ``0`` (or unset) runs the full lessons.
``AGBOT_STATIC_WIDGETS``
    ``1`` makes :mod:`agbot_lite.widgets` draw one static figure with the default
    values instead of live controls (for headless execution, e.g. nbval).
    Fast mode implies it unless it is set to ``0`` explicitly.
``AGBOT_SHARED``
    Folder holding the optional reference data (``data/crbd-dev``, ``data/two-camera``,
    ``reference/``).  Default: a ``shared`` folder beside the repository.
``AGBOT_CRBD``
    A Crop Row Benchmark Dataset folder with ``images/`` and ``gt/``.  Default:
    ``<shared>/data/crbd-dev`` when present.
``AGBOT_SAMPLES``
    Where the embedded samples live.  Default: ``data/samples`` in the repository.

The folder variables (these three and ``AGBOT_CACHE``, see :func:`agbot_lite.synth.weeds.cache_dir`)
expand ``~``, and a relative path is taken from the current working directory when the
variable is read (under Jupyter that is the notebook's folder, not where ``jupyter lab`` was
started: use absolute paths there).  An empty value counts as unset.  A value naming a file,
or a value with leading or trailing whitespace that names nothing (a stray space in a shell
or ``.env`` line), is a ``ValueError`` naming the variable and showing the value's repr.
"""

from __future__ import annotations

import os
import random
import sys
from pathlib import Path

import numpy as np

#: The seed every notebook starts from unless it asks for another.
DEFAULT_SEED = 0

_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off", ""}


def _env_flag(name: str) -> bool | None:
    """Read a boolean environment variable; None when unset, error when unreadable."""
    value = os.environ.get(name)
    if value is None:
        return None
    lowered = value.strip().lower()
    if lowered in _TRUE:
        return True
    if lowered in _FALSE:
        return False
    raise ValueError(f"environment variable {name}={value!r} is not a boolean (use 1 or 0)")


def fast_mode() -> bool:
    """True when ``AGBOT_FAST`` asks for the quick CI-sized version of every lesson."""
    return bool(_env_flag("AGBOT_FAST"))


def static_widgets() -> bool:
    """True when widgets should render a static figure instead of live controls."""
    flag = _env_flag("AGBOT_STATIC_WIDGETS")
    if flag is not None:
        return flag
    return fast_mode()


def pick(full, fast):
    """Return ``fast`` in fast mode and ``full`` otherwise (epochs, frames, sweep sizes).

    Parameters
    ----------
    full : object
        The value of a full lesson.
    fast : object
        The value in fast mode.

    Returns
    -------
    object
        ``fast`` or ``full``.
    """
    return fast if fast_mode() else full


def seed_everything(seed: int = DEFAULT_SEED, *, torch: bool | None = None) -> np.random.Generator:
    """Seed Python's ``random``, NumPy's global state and (optionally) torch.

    Parameters
    ----------
    seed : int, default=DEFAULT_SEED
        Any non-negative integer (not a bool).
    torch : bool or None, default=None
        ``True`` seeds torch (importing it), ``False`` never touches it, ``None`` seeds torch
        only when it has already been imported, so light notebooks stay light.

    Returns
    -------
    numpy.random.Generator
        A fresh generator seeded with ``seed``; pass it to functions that take ``rng``.

    Raises
    ------
    ValueError
        ``seed`` not a non-negative integer, or a bool.
    TypeError
        ``torch`` not True, False or None.
    """
    # (True was taken as the seed 1)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    # torch="no" is truthy: it imported and seeded torch, the opposite of what it said
    if torch is not None and not isinstance(torch, (bool, np.bool_)):
        raise TypeError(f"torch must be True, False or None (seed torch only when it is "
                        f"already imported), got {torch!r} ({type(torch).__name__})")
    seed = int(seed)
    random.seed(seed)
    # legacy global state too: older code and some libraries still draw from it
    np.random.seed(seed % 2**32)  # noqa: NPY002
    if torch or (torch is None and "torch" in sys.modules):
        import torch as _torch

        _torch.manual_seed(seed)
    return np.random.default_rng(seed)


def package_dir() -> Path:
    """Folder of the installed ``agbot_lite`` package."""
    return Path(__file__).resolve().parent


def repo_root() -> Path:
    """The repository root (the folder holding ``agbot_lite/``, ``data/``, ``notebooks/``)."""
    return package_dir().parent


def _env_path(name: str) -> Path | None:
    """The path the environment variable ``name`` holds, ``~`` expanded and resolved against
    the current working directory; None when it is unset or empty.

    ``ValueError`` when the value has leading or trailing whitespace and names nothing: a
    stray space read as "no data here", silently.
    """
    value = os.environ.get(name)
    if not value:
        return None
    path = Path(value).expanduser()
    if value != value.strip() and not path.exists():
        stripped = value.strip()
        hint = (f" ({stripped!r} exists)" if stripped and Path(stripped).expanduser().exists()
                else "")
        raise ValueError(f"environment variable {name}={value!r} has leading or trailing "
                         f"whitespace and names nothing{hint}: remove the spaces (or unset it)")
    return path.resolve()


def env_folder(name: str, what: str) -> Path | None:
    """The folder an ``AGBOT_*`` environment variable names, or None when it is unset.

    Relative paths are resolved against the current directory; a value that names a file is
    refused (a typo there read as "no data", silently).  Shared by the folder settings here
    and by the synthetic weeds' cache (``AGBOT_CACHE``).

    Parameters
    ----------
    name : str
        The variable, e.g. ``"AGBOT_CACHE"``.
    what : str
        The folder it should name, for the message (e.g. ``"a cache folder"``).

    Returns
    -------
    Path or None
        The folder (it need not exist), or None.

    Raises
    ------
    ValueError
        The value names a file, or has stray whitespace and names nothing.
    """
    path = _env_path(name)
    if path is not None and path.exists() and not path.is_dir():
        raise ValueError(f"environment variable {name}={os.environ[name]!r} names a file, not "
                         f"a folder: point it at {what} (or unset it)")
    return path


def samples_dir() -> Path:
    """Folder of the embedded samples (``data/samples``), or ``AGBOT_SAMPLES``.

    Returns
    -------
    Path
        The folder (``AGBOT_SAMPLES`` resolved; it need not exist yet, make-samples creates
        it).

    Raises
    ------
    ValueError
        ``AGBOT_SAMPLES`` names a file, or has leading or trailing whitespace and names
        nothing.
    """
    override = env_folder("AGBOT_SAMPLES", "the samples folder")
    return override if override is not None else repo_root() / "data" / "samples"


def _folder_override(name: str) -> Path | None:
    """The folder an environment variable names; None when it names nothing that exists,
    ``ValueError`` when it names a file or is whitespace-padded and names nothing."""
    path = env_folder(name, "the data folder")
    return path if path is not None and path.is_dir() else None


def shared_dir() -> Path | None:
    """The optional reference-data folder, or None when it is not on this machine.

    ``AGBOT_SHARED`` decides when set (None if it names nothing that exists); otherwise a
    ``shared`` folder beside the repository, then ``../shared`` from the working directory.

    Returns
    -------
    Path or None
        The folder, resolved.

    Raises
    ------
    ValueError
        ``AGBOT_SHARED`` names a file, or has leading or trailing whitespace and names
        nothing.
    """
    if os.environ.get("AGBOT_SHARED"):  # an explicit choice wins, even when it does not
        return _folder_override("AGBOT_SHARED")  # exist (then: no data)
    candidates = [repo_root().parent / "shared", Path.cwd().parent / "shared"]
    for candidate in candidates:
        if candidate.is_dir():
            return candidate.resolve()
    return None


def crbd_dir() -> Path | None:
    """A CRBD-format folder (``images/`` + ``gt/``): ``AGBOT_CRBD`` or the shared dev split.

    Returns
    -------
    Path or None
        The folder; None when ``AGBOT_CRBD`` names nothing that exists, or when it is unset
        and the shared folder has no ``data/crbd-dev``.

    Raises
    ------
    ValueError
        ``AGBOT_CRBD`` (or, when it is unset, ``AGBOT_SHARED``) names a file, or has leading
        or trailing whitespace and names nothing.
    """
    if os.environ.get("AGBOT_CRBD"):
        return _folder_override("AGBOT_CRBD")
    shared = shared_dir()
    if shared is not None and (shared / "data" / "crbd-dev").is_dir():
        return shared / "data" / "crbd-dev"
    return None
