"""``python -m agbot_lite student-copy --out DIR``: the notebooks without solutions or outputs.

Every notebook of ``notebooks/`` is written to ``DIR`` with the cells tagged ``solution``
removed (nbconvert's ``TagRemovePreprocessor``), every output cleared
(``ClearOutputPreprocessor``) and the saved widget state dropped, plus a ``README.md`` for
students.  ``DIR`` must not exist or be empty: the command never overwrites files it did
not create.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from agbot_lite.commands.common import check_in_dir

SOLUTION_TAG = "solution"

STUDENT_README = """\
# agbot_lite: student notebooks

These are the course notebooks with the worked solutions removed and no stored outputs.

* Open them with the repository's JupyterLab, from the repository root:
  `.venv/bin/jupyter lab --ServerApp.root_dir=. {out}/00_start_here.ipynb`
  (the notebooks import the `agbot_lite` package installed in `.venv`).
* Run each notebook top to bottom (Run > Run All Cells); every exercise has a placeholder
  (`answer = None`) or a function that raises `NotImplementedError` until you write it.
* A cell that calls `check(...)` prints whether your answer is right and, when it is not, what
  looks wrong (shape, sign, units, too large or too small). It never prints the answer.
* Slow laptop? Start JupyterLab with `AGBOT_FAST=1` in front: the lessons shrink, the code is
  the same.
"""


def require_empty_folder(out: Path) -> Path:
    """``out`` as a Path if it does not exist or is an empty folder; a clear error otherwise.

    Parameters
    ----------
    out : Path
        The target folder.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    NotADirectoryError
        ``out`` is a file.
    ValueError
        ``out`` is a folder that is not empty.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        raise ValueError(
            f"--out {out} is not empty; give a new or empty folder (nothing is overwritten)"
        )
    return out


def strip_notebook(notebook):
    """A copy of ``notebook`` without ``solution`` cells, outputs or saved widget state.

    Parameters
    ----------
    notebook : nbformat.NotebookNode
        A read notebook (not changed).

    Returns
    -------
    nbformat.NotebookNode
        The stripped copy.
    """
    import copy

    from nbconvert.preprocessors import ClearOutputPreprocessor, TagRemovePreprocessor

    notebook = copy.deepcopy(notebook)
    resources: dict = {}
    remove = TagRemovePreprocessor(remove_cell_tags={SOLUTION_TAG}, enabled=True)
    notebook, resources = remove.preprocess(notebook, resources)
    notebook, resources = ClearOutputPreprocessor(enabled=True).preprocess(notebook, resources)
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)
    # the saved widget state is an output too (slider values, progress bars' final text)
    notebook.metadata.pop("widgets", None)
    return notebook


def write_student_copy(out: Path, notebooks: list[Path]) -> list[Path]:
    """Write the stripped ``notebooks`` and a README into ``out``; return the paths written.

    Parameters
    ----------
    out : Path
        Target folder; it must not exist or be empty.
    notebooks : list of Path
        The ``.ipynb`` files to copy.

    Returns
    -------
    list of Path
        The notebooks written, then ``README.md``.

    Raises
    ------
    NotADirectoryError, ValueError
        As :func:`require_empty_folder`.
    FileNotFoundError
        No notebook given, or one that does not exist.
    ValueError
        A file that is not a notebook, or two notebooks with the same file name.
    """
    import nbformat

    from agbot_lite.commands.common import read_notebook

    out = require_empty_folder(out)
    if not notebooks:
        raise FileNotFoundError("no notebooks to copy")
    names = [Path(p).name for p in notebooks]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:  # one would overwrite the other in --out
        raise ValueError(f"two notebooks to copy share the file name(s) {repeated}")
    # every notebook read (and checked) before --out is created: a bad one leaves nothing
    stripped = [strip_notebook(read_notebook(path)) for path in notebooks]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:  # a parent that is a file, no permission
        raise OSError(f"--out {out} cannot be created ({error.strerror or error})") from error
    written = []
    for path, notebook in zip(notebooks, stripped, strict=True):
        target = out / Path(path).name
        nbformat.write(notebook, target)
        written.append(target)
    readme = out / "README.md"
    readme.write_text(STUDENT_README.format(out=out))
    written.append(readme)
    return written


def run(args: argparse.Namespace) -> int:
    """Run the ``student-copy`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    require_empty_folder(args.out)  # the output first, as for the other commands
    if args.notebooks and args.source is not None:  # --source was silently ignored
        raise ValueError("give --source DIR or NOTEBOOK files, not both")
    if args.notebooks:
        notebooks = args.notebooks
    else:
        source = Path("notebooks") if args.source is None else args.source
        check_in_dir(source, "--source")
        notebooks = sorted(Path(source).glob("*.ipynb"))
        if not notebooks:
            raise FileNotFoundError(f"--source {source} holds no .ipynb notebooks")
    written = write_student_copy(args.out, [Path(p) for p in notebooks])
    print(f"wrote {len(written) - 1} student notebooks and README.md to {args.out}")
    return 0


def register(subparsers) -> None:
    """Add the ``student-copy`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "student-copy",
        help="write the notebooks without solution cells and outputs, for students",
        description=(
            "Write every notebook without the cells tagged 'solution' and without outputs, "
            "plus a README for students, into a new or empty folder."
        ),
    )
    parser.add_argument("--out", type=Path, required=True, help="new or empty folder to write")
    parser.add_argument(
        "--source",
        type=Path,
        default=None,
        help="folder of notebooks (default: notebooks); not with NOTEBOOK files",
    )
    parser.add_argument(
        "notebooks", nargs="*", type=Path, metavar="NOTEBOOK",
        help="default: all of --source/*.ipynb",
    )
    parser.set_defaults(func=run)
