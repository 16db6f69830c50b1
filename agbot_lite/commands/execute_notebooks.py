"""``python -m agbot_lite execute-notebooks``: run notebooks in place for committing.

Notebooks are committed executed so they read well without running.  This runs each one
top to bottom in the current environment with static widgets (so the stored copy shows a
figure where a live widget would be), and drops volatile metadata (execution timestamps).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from agbot_lite.commands.common import CommandError, integer


def execute_notebook(path: Path, timeout: int = 1800) -> float:
    """Execute ``path`` in place with static widgets; return the wall time in seconds.

    A cell that fails (or times out) raises ``RuntimeError`` naming the notebook, the cell
    and the error, and the file on disk is left exactly as it was.
    """
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    os.environ["AGBOT_STATIC_WIDGETS"] = "1"
    notebook = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    client = NotebookClient(
        notebook,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    try:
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
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)
    nbformat.write(notebook, path)
    return time.perf_counter() - start


def run(args: argparse.Namespace) -> int:
    if args.fast is not None:
        os.environ["AGBOT_FAST"] = "1" if args.fast else "0"
    paths = args.notebooks or sorted(Path("notebooks").glob("*.ipynb"))
    if not paths:
        raise FileNotFoundError("no notebooks given and none found in ./notebooks")
    for path in paths:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"notebook {path} does not exist")
        seconds = execute_notebook(path, args.timeout)
        print(f"{path}: executed in {seconds:.1f} s")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "execute-notebooks", help="execute notebooks in place (static widgets) for committing"
    )
    parser.add_argument("notebooks", nargs="*", type=Path, help="default: notebooks/*.ipynb")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--fast",
        dest="fast",
        action="store_true",
        default=None,
        help="run the CI-sized lessons (AGBOT_FAST=1)",
    )
    mode.add_argument("--full", dest="fast", action="store_false", help="run the full lessons")
    parser.add_argument("--timeout", type=integer(minimum=1), default=1800,
                        help="seconds per cell, at least 1 (default 1800)")
    parser.set_defaults(func=run)
