"""``python -m agbot_lite execute-notebooks``: run notebooks in place for committing.

Notebooks are committed executed so they read well without running.  This runs each one
top to bottom in the current environment with static widgets (so the stored copy shows a
figure where a live widget would be), drops volatile metadata (execution timestamps) and
keeps of progress bars only what a reader would see (:func:`tidy_streams`).

Which lesson size runs: ``--fast`` or ``--full`` decide for every notebook; without either,
each notebook's ``metadata.agbot.stored_mode`` (``"full"`` or ``"fast"``) decides, and a
notebook without it runs the full lesson.  The stored copies must not contain anything
derived from the reference data, so the kernels see no ``../shared`` folder and no CRBD
(``AGBOT_SHARED``/``AGBOT_CRBD`` point nowhere) unless ``--with-shared`` is given.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from agbot_lite.commands.common import CommandError, integer, read_notebook

MODES = ("full", "fast")
NO_DATA = "/nonexistent/agbot-stored-copies-use-no-reference-data"
#: The folder holding the ``agbot_lite`` package this command runs from (put first on the
#: kernel's ``PYTHONPATH``).
PACKAGE_ROOT = Path(__file__).resolve().parents[2]


def _as_terminal_shows(text: str) -> str:
    """``text`` as a terminal (and JupyterLab) shows it: on each line only what follows its
    last carriage return (a progress bar redraws itself with ``\\r``)."""
    return "\n".join(line.rsplit("\r", 1)[-1] for line in text.split("\n"))


def tidy_streams(notebook) -> int:
    """Merge each cell's outputs of one stream and keep of them what a reader would see.

    A tqdm progress bar writes one stream output per redraw (hundreds in a training cell),
    each starting with a carriage return, between the cell's printed lines; the stored
    file and a static page (``build-site``) kept every redraw.  Here the ``stdout`` (and
    the ``stderr``) outputs of a cell become one at the place of the first, up to the next
    figure or value (text printed after a figure stays after it), each line keeps the text
    after its last ``\\r``, and a stream left empty (bars with ``leave=False``) is dropped.

    Parameters
    ----------
    notebook : nbformat.NotebookNode
        Changed in place.

    Returns
    -------
    int
        How many stream outputs were removed.
    """
    removed = 0
    for cell in notebook.cells:
        if cell.get("cell_type") != "code" or not cell.get("outputs"):
            continue
        merged, first = [], {}
        for out in cell.outputs:
            if out.get("output_type") != "stream":
                first = {}  # a figure or a value between: later text stays after it
            elif out.get("name") in first:
                first[out["name"]]["text"] += out["text"]
                removed += 1
                continue
            else:
                first[out.get("name")] = out
            merged.append(out)
        kept = []
        for out in merged:
            if out.get("output_type") == "stream":
                out["text"] = _as_terminal_shows(out["text"])
                if not out["text"].strip():
                    removed += 1
                    continue
            kept.append(out)
        cell.outputs = kept
    return removed


def stored_mode(notebook) -> str:
    """The notebook's ``metadata.agbot.stored_mode``, ``"full"`` when it has none.

    Parameters
    ----------
    notebook : nbformat.NotebookNode
        A read notebook.

    Returns
    -------
    str
        ``"full"`` or ``"fast"``.

    Raises
    ------
    ValueError
        Another value in the metadata.
    """
    mode = notebook.metadata.get("agbot", {}).get("stored_mode", "full")
    if mode not in MODES:
        raise ValueError(f"metadata.agbot.stored_mode must be one of {MODES}, got {mode!r}")
    return mode


def execute_notebook(
    path: Path, timeout: int = 1800, mode: str | None = None, with_shared: bool = False
) -> tuple[float, str]:
    """Execute ``path`` in place with static widgets; return (wall time in s, mode run).

    A cell that fails (or times out) raises ``CommandError`` naming the notebook, the cell
    and the error, and the file on disk is left exactly as it was.

    Parameters
    ----------
    path : Path
        The notebook, rewritten in place.
    timeout : int, default=1800
        Seconds allowed per cell.
    mode : {"full", "fast"} or None, default=None
        Lesson size; ``None`` reads the notebook's ``metadata.agbot.stored_mode``.
    with_shared : bool, default=False
        Let the kernel find the reference data (``../shared``, ``AGBOT_CRBD``).

    Returns
    -------
    seconds : float
        Wall time of the execution, s.
    mode : str
        The lesson size run.
    """
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    notebook = read_notebook(path)
    mode = stored_mode(notebook) if mode is None else mode
    saved = {k: os.environ.get(k) for k in ("AGBOT_STATIC_WIDGETS", "AGBOT_FAST", "AGBOT_SHARED",
                                             "AGBOT_CRBD", "PYTHONPATH")}
    # the kernel imports the package this command runs from: it starts in the notebook's
    # folder, where an environment shared by several checkouts would find another one's
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_ROOT)] + [p for p in (saved["PYTHONPATH"] or "").split(os.pathsep) if p])
    os.environ["AGBOT_STATIC_WIDGETS"] = "1"
    os.environ["AGBOT_FAST"] = "1" if mode == "fast" else "0"
    if not with_shared:
        os.environ["AGBOT_SHARED"] = NO_DATA
        os.environ["AGBOT_CRBD"] = NO_DATA
    start = time.perf_counter()
    try:
        client = NotebookClient(
            notebook,
            timeout=timeout,
            kernel_name="python3",
            resources={"metadata": {"path": str(path.parent)}},
            # the kernel's own log (ipykernel 7 warns on every start that its local TCP
            # sockets are not encrypted) would print lines around this command's output
            extra_arguments=["--IPKernelApp.log_level=ERROR"],
        )
        client.execute()
    except CellExecutionError as error:
        cell = next((k for k, c in enumerate(notebook.cells) if any(
            o.get("output_type") == "error" for o in c.get("outputs", []))), None)
        where = f"cell {cell}" if cell is not None else "a cell"
        raise CommandError(f"{path}: {where} failed with {error.ename}: {error.evalue} "
                           "(notebook left unchanged)") from error
    except (CellTimeoutError, DeadKernelError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise CommandError(f"{path}: {first} (notebook left unchanged)") from error
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)
    tidy_streams(notebook)
    nbformat.write(notebook, path)
    return time.perf_counter() - start, mode


def run(args: argparse.Namespace) -> int:
    """Run the ``execute-notebooks`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    mode = None if args.fast is None else ("fast" if args.fast else "full")
    paths = args.notebooks or sorted(Path("notebooks").glob("*.ipynb"))
    if not paths:
        raise FileNotFoundError("no notebooks given and none found in ./notebooks")
    for path in paths:  # every notebook readable before the first is rewritten in place
        notebook = read_notebook(path)
        if mode is None:
            stored_mode(notebook)
    for path in paths:
        seconds, ran = execute_notebook(Path(path), args.timeout, mode, args.with_shared)
        print(f"{path}: executed in {ran} mode in {seconds:.1f} s")
    return 0


def register(subparsers) -> None:
    """Add the ``execute-notebooks`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "execute-notebooks",
        help="execute notebooks in place (static widgets) for committing",
        description=(
            "Execute notebooks in place with static widgets, for committing. Default mode: "
            "each notebook's metadata.agbot.stored_mode ('full' or 'fast'), full when it has "
            "none; --fast/--full override it for every notebook. The reference data is "
            "hidden from the kernels unless --with-shared."
        ),
    )
    parser.add_argument("notebooks", nargs="*", type=Path, help="default: notebooks/*.ipynb")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--fast",
        dest="fast",
        action="store_true",
        default=None,
        help="run the CI-sized lessons (AGBOT_FAST=1) in every notebook",
    )
    mode.add_argument(
        "--full", dest="fast", action="store_false", help="run the full lessons in every notebook"
    )
    parser.add_argument(
        "--with-shared",
        action="store_true",
        help="let the notebooks use ../shared and AGBOT_CRBD (never commit such outputs)",
    )
    parser.add_argument("--timeout", type=integer(minimum=1), default=1800,
                        help="seconds per cell, at least 1 (default 1800)")
    parser.set_defaults(func=run)
