"""Root pytest configuration, loaded for unit tests and notebooks alike.

Set before any notebook kernel starts (nbval kernels inherit this environment): every
notebook runs its CI-sized lesson (``AGBOT_FAST=1``) and draws static figures instead of
live widgets.  Export ``AGBOT_FAST=0`` to test the full lessons.

The suite runs in parallel (pytest-xdist, ``-n auto --dist loadfile`` in pyproject.toml):
one worker per core, each test file or notebook whole in one worker, in order.
``python -m pytest -n 0`` runs it serially in one process.
"""

import os
from pathlib import Path

os.environ.setdefault("AGBOT_FAST", "1")
os.environ.setdefault("AGBOT_STATIC_WIDGETS", "1")

# This checkout first on the path of every process the suite starts: nbval's kernels start
# in notebooks/ and the command tests' subprocesses elsewhere, where ``import agbot_lite``
# finds what the venv installed.  A venv shared between checkouts (a worktree or a clone
# using another checkout's .venv) holds an editable install of that other checkout, so its
# notebooks ran the other checkout's code and saw its ``../shared`` and ``out/cache``: a
# clone "without the reference data" still read it.
_REPO = str(Path(__file__).resolve().parent)
_PATH = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
if _REPO not in _PATH:
    os.environ["PYTHONPATH"] = os.pathsep.join([_REPO, *_PATH])

if os.environ.get("PYTEST_XDIST_WORKER"):
    # One thread per worker (and per notebook kernel it starts): the workers already fill
    # the cores, and torch/OpenMP, BLAS or OpenCV pools of one thread per core in every
    # worker would only fight over them.  Set before torch, numpy or cv2 is imported.
    for _var in (
        "OMP_NUM_THREADS",
        "MKL_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "OPENCV_FOR_THREADS_NUM",
    ):
        os.environ.setdefault(_var, "1")


def pytest_configure(config):
    # The browser test (tests/browser) drives one JupyterLab and one Chromium for the whole
    # session and prints its report from the main process: whenever the mark expression can
    # select it, the run stays serial.  (xdist's own pytest_configure runs after this one.)
    markexpr = (config.getoption("markexpr", "") or "").replace(" ", "")
    if "browser" in markexpr and markexpr != "notbrowser" and hasattr(config.option, "tx"):
        config.option.numprocesses = 0
        config.option.dist = "no"
        config.option.tx = []


#: Seconds nbval waits for a notebook cell's next output message once the kernel has
#: replied (nbval fixes 5 s in ``IPyNbCell.__init__``, with no option): on a loaded 2-core
#: machine a cell's figures can take longer to arrive, and the cell would fail with "Timeout
#: of 5 seconds exceeded waiting for output" although it had run.  The wait ends as soon as
#: the kernel reports idle, so a longer limit costs nothing on a cell that works.
NBVAL_OUTPUT_TIMEOUT = 120


def pytest_collection_modifyitems(config, items):
    # Notebooks first, then the test files (each group in its own order; the sort is
    # stable): the notebooks are the long units (a kernel each, up to a minute in fast
    # mode), so the many short test files come last and even out when the parallel
    # workers finish.  pyproject.toml's --no-loadscope-reorder keeps this order.
    items.sort(key=lambda item: item.path.suffix != ".ipynb")
    for item in items:
        if hasattr(item, "output_timeout"):  # an nbval notebook cell
            item.output_timeout = max(item.output_timeout, NBVAL_OUTPUT_TIMEOUT)
