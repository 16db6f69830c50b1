"""The test harness itself: a broken notebook cell, or a changed checked output, fails."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

REPO = Path(__file__).resolve().parents[1]


def _notebook(path, cells):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.cells = cells
    nbformat.write(nb, path)


def _checked_cell(source, stored_text):
    cell = nbformat.v4.new_code_cell(source, execution_count=1)
    cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=stored_text)]
    return cell


def _pytest(path):
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-c",
            str(REPO / "pyproject.toml"),
            "--rootdir",
            str(REPO),
            "-p",
            "no:randomly",
            # one probe notebook: in this process, not in a fresh pair of xdist workers
            "-n",
            "0",
            str(path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )


@pytest.mark.parametrize(
    "cells, should_pass",
    [
        ([nbformat.v4.new_code_cell("x = 1 + 1\nassert x == 2")], True),
        ([nbformat.v4.new_code_cell("raise RuntimeError('broken cell')")], False),
        ([_checked_cell("# NBVAL_CHECK_OUTPUT\nprint(round(2 / 3, 3))", "0.667\n")], True),
        ([_checked_cell("# NBVAL_CHECK_OUTPUT\nprint(round(2 / 3, 3))", "0.7\n")], False),
        ([_checked_cell("# NBVAL_CHECK_OUTPUT\nprint('took 12.5 ms')", "took 3.1 ms\n")], True),
    ],
    ids=["ok", "broken-cell", "checked-output-same", "checked-output-changed", "timing-sanitised"],
)
def test_nbval_harness(tmp_path, cells, should_pass):
    path = tmp_path / "probe.ipynb"
    _notebook(path, cells)
    result = _pytest(path)
    assert (result.returncode == 0) == should_pass, result.stdout[-2000:]


def test_nbval_waits_long_enough_for_a_cells_output(tmp_path):
    # nbval waits a fixed 5 s for a cell's output messages after the kernel's reply; the root
    # conftest raises it on every collected cell (a loaded CI machine can be slower); a
    # notebook of the repository, where that conftest applies (collected, not run)
    (tmp_path / "report_timeouts.py").write_text(
        "def pytest_collection_finish(session):\n"
        "    print('output_timeout', sorted({getattr(i, 'output_timeout', None)"
        " for i in session.items}))\n")
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0", "-p",
         "report_timeouts", "-c", str(REPO / "pyproject.toml"), "--rootdir", str(REPO),
         str(REPO / "notebooks" / "00_start_here.ipynb")],
        capture_output=True, text=True, timeout=300, cwd=REPO,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(REPO)])})
    spec = importlib.util.spec_from_file_location("root_conftest", REPO / "conftest.py")
    root = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(root)
    NBVAL_OUTPUT_TIMEOUT = root.NBVAL_OUTPUT_TIMEOUT
    assert f"output_timeout [{NBVAL_OUTPUT_TIMEOUT}]" in result.stdout, result.stdout[-2000:]
    assert NBVAL_OUTPUT_TIMEOUT >= 60


def test_processes_started_elsewhere_import_this_checkout(tmp_path):
    # nbval's kernels start in notebooks/ and subprocesses anywhere: with a venv shared
    # between checkouts they imported the other checkout's package (and read its ../shared)
    # until conftest.py put this checkout on PYTHONPATH
    code = "import agbot_lite.config as c; print(c.repo_root())"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120, cwd=tmp_path, check=True)
    assert Path(result.stdout.strip()) == REPO


def test_every_notebook_is_collected():
    notebooks = sorted((REPO / "notebooks").glob("*.ipynb"))
    assert notebooks, "no notebooks found"
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "notebooks"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )
    for nb in notebooks:
        assert f"notebooks/{nb.name}::" in result.stdout, f"{nb.name} not collected by nbval"


def test_committed_notebooks_are_executed():
    for path in sorted((REPO / "notebooks").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code" and c.source.strip()]
        assert code, f"{path.name} has no code"
        unexecuted = [i for i, c in enumerate(code) if c.execution_count is None]
        assert not unexecuted, f"{path.name}: code cells {unexecuted} are not executed"
