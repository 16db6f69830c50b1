"""Helpers shared by the command modules: argument validators and output-path checks.

Every option gets its own validator, built by :func:`integer` or :func:`real` and passed as
argparse's ``type=``; argparse then prefixes the message with the option's name
(``argument --top: must be at least 1, got 0``).  Output paths are checked *before* any work
(a long run must not be lost to an unwritable ``--json`` at the end), and an existing result
file is only replaced when the user passed ``--overwrite``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path


class CommandError(RuntimeError):
    """A failure whose message is written for the user (printed as one ``error:`` line)."""


def integer(minimum: int | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse ``type`` accepting integers in ``[minimum, maximum]`` (None: unbounded).

    Parameters
    ----------
    minimum, maximum : int or None, default=None
        Inclusive bounds; None leaves that side open.

    Returns
    -------
    callable
        ``str -> int``, raising ``argparse.ArgumentTypeError`` for bad text.
    """

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum}, got {value}")
        return value

    return parse


def real(
    minimum: float | None = None, maximum: float | None = None, *, exclusive_minimum: bool = False
) -> Callable[[str], float]:
    """An argparse ``type`` accepting finite floats in ``[minimum, maximum]``.

    ``exclusive_minimum`` makes the lower bound strict (``> minimum``).  ``nan`` and ``inf``
    are always refused: no option of the toolkit means anything with them.

    Parameters
    ----------
    minimum, maximum : float or None, default=None
        Bounds (``maximum`` inclusive); None leaves that side open.
    exclusive_minimum : bool, default=False
        Make the lower bound strict.

    Returns
    -------
    callable
        ``str -> float``, raising ``argparse.ArgumentTypeError`` for bad text.
    """

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        if minimum is not None and (value <= minimum if exclusive_minimum else value < minimum):
            relation = "greater than" if exclusive_minimum else "at least"
            raise argparse.ArgumentTypeError(f"must be {relation} {minimum:g}, got {value:g}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum:g}, got {value:g}")
        return value

    return parse


def _probe_write(folder: Path, option: str) -> None:
    """Create ``folder`` (and parents) and write/remove a temporary file in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-test-"):
            pass
    except OSError as error:
        raise PermissionError(
            f"{option}: cannot write to the output folder {folder}: {error.strerror or error}"
        ) from None


def _first_blocking_file(path: Path) -> Path | None:
    """The first ancestor of ``path`` (or ``path``'s parent chain) that is a file, if any."""
    for parent in reversed(path.parents):
        if parent.exists() and not parent.is_dir():
            return parent
    return None


def check_out_dir(
    path: str | Path,
    option: str = "--out",
    *,
    results: Iterable[str] = (),
    overwrite: bool = False,
) -> Path:
    """Create the output folder ``path`` if needed and check it can be written.

    ``results`` are the file names the command will write there: when one already exists
    and ``overwrite`` is False, a ``FileExistsError`` names it (nothing is replaced without
    ``--overwrite``).  Errors name ``option``.

    Parameters
    ----------
    path : str or Path
        The output folder (created with its parents).
    option : str, default="--out"
        The option named in the errors.
    results : iterable of str, default=()
        File names the command will write into the folder.
    overwrite : bool, default=False
        Allow replacing existing ``results``.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    NotADirectoryError
        ``path`` or a parent is a file.
    FileExistsError
        A result file exists and ``overwrite`` is False.
    PermissionError
        The folder cannot be written.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"{option} {out} exists and is not a folder")
    blocker = _first_blocking_file(out)
    if blocker is not None:
        raise NotADirectoryError(
            f"{option} {out}: cannot create the output folder, {blocker} is a file, not a folder")
    if not overwrite:
        existing = sorted(name for name in results if (out / name).exists())
        if existing:
            raise FileExistsError(
                f"{option} {out} already holds {', '.join(existing)}; pass --overwrite to "
                "replace them, or choose another folder"
            )
    _probe_write(out, f"{option} {out}")
    return out


def check_out_file(
    path: str | Path,
    option: str = "--json",
    *,
    overwrite: bool = False,
    replaceable: Callable[[Path], bool] | None = None,
    inputs: Iterable[str | Path | None] = (),
) -> Path:
    """Check that the result file ``path`` can be written, before any work.

    Creates the missing parent folders; refuses a path that is a folder, a parent that is a
    file, and an existing file unless ``overwrite``.  Commands without ``--overwrite`` pass
    ``replaceable``: an existing file is then replaced only when ``replaceable(path)`` says
    the command itself wrote it (e.g. it loads as that command's model), otherwise refused.
    A path that is one of the files the command reads, ``inputs``, is refused even with
    ``overwrite`` (``--json left.png --overwrite`` replaced the input image with the report).

    Parameters
    ----------
    path : str or Path
        The result file.
    option : str, default="--json"
        The option named in the errors.
    overwrite : bool, default=False
        Allow replacing an existing file.
    replaceable : callable or None, default=None
        ``Path -> bool``: whether an existing file was written by this command (for commands
        without ``--overwrite``).
    inputs : iterable of str or Path or None, default=()
        The files the command reads (None entries are skipped).

    Returns
    -------
    Path
        The file path.

    Raises
    ------
    IsADirectoryError
        ``path`` is a folder.
    NotADirectoryError
        A parent is a file.
    FileExistsError
        The file exists and may not be replaced, or it is one of ``inputs``.
    PermissionError
        The file is read-only or its folder cannot be written.
    """
    out = Path(path)
    if out.is_dir():
        raise IsADirectoryError(f"{option} {out} is a folder; give a file name")
    blocker = _first_blocking_file(out)
    if blocker is not None:
        raise NotADirectoryError(
            f"{option} {out}: cannot create it, {blocker} is a file, not a folder"
        )
    if out.is_file():
        for given in inputs:
            if given is not None and Path(given).is_file() and out.samefile(given):
                raise FileExistsError(
                    f"{option} {out} is an input of this command ({given}); not overwriting "
                    "it, even with --overwrite (choose another path)")
    if out.exists() and not overwrite:
        if replaceable is None:
            raise FileExistsError(
                f"{option} {out} already exists; pass --overwrite to replace it, or choose "
                "another name"
            )
        if not replaceable(out):
            raise FileExistsError(
                f"{option} {out} exists and was not written by this command; not overwriting "
                "it (choose another path)"
            )
        if not os.access(out, os.W_OK):
            raise PermissionError(f"{option} {out} exists and is read-only")
    _probe_write(out.parent, f"{option} {out}")
    return out


def print_warnings(caught: Iterable[warnings.WarningMessage]) -> None:
    """One ``warning: ...`` line on stderr per caught warning (e.g. a skipped image).

    Parameters
    ----------
    caught : iterable of warnings.WarningMessage
        From ``warnings.catch_warnings(record=True)``.
    """
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)


def check_in_dir(path: str | Path | None, option: str) -> Path | None:
    """``path`` as a Path when it is an existing folder (None passes); errors name ``option``.

    Parameters
    ----------
    path : str or Path or None
        The input folder.
    option : str
        The option named in the errors.

    Returns
    -------
    Path or None
        ``path`` as a Path (None passes through).

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist.
    NotADirectoryError
        ``path`` is not a folder.
    """
    if path is None:
        return None
    folder = Path(path)
    if not folder.exists():
        raise FileNotFoundError(f"{option} {folder} does not exist")
    if not folder.is_dir():
        raise NotADirectoryError(f"{option} {folder} is not a folder")
    return folder


def read_notebook(path: str | Path):
    """The notebook at ``path`` (nbformat 4); an error naming the file when it is not one.

    nbformat's own messages ("Notebook does not appear to be JSON: ...") do not say which
    of several files is broken.

    Parameters
    ----------
    path : str or Path
        An ``.ipynb`` file.

    Returns
    -------
    nbformat.NotebookNode
        The notebook.

    Raises
    ------
    FileNotFoundError
        ``path`` is not a file.
    ValueError
        ``path`` is not a readable notebook.
    """
    import nbformat

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"notebook {path} does not exist or is not a file")
    try:
        return nbformat.read(path, as_version=4)
    except (ValueError, KeyError, AttributeError, TypeError, nbformat.ValidationError) as error:
        # nbformat raises NotJSONError (a ValueError) for non-JSON (UnicodeDecodeError is a
        # ValueError too), KeyError/AttributeError/TypeError/ValidationError for JSON that
        # is not a notebook
        text = " ".join(str(error).split())[:120]
        raise ValueError(f"notebook {path} is not a readable .ipynb file ({text})") from None


def add_overwrite(parser: argparse.ArgumentParser, what: str) -> None:
    """The ``--overwrite`` flag, with the same wording in every command.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    what : str
        What would be replaced, for the help text.
    """
    parser.add_argument(
        "--overwrite", action="store_true", help=f"replace {what} if already there"
    )
