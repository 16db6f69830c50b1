"""Fixtures of the browser test: system Chromium, Playwright, one JupyterLab over copies.

Run explicitly (the default ``pytest`` deselects the ``browser`` marker)::

    python -m pytest -m browser tests/browser                  # all 22 notebooks
    AGBOT_BROWSER_NOTEBOOKS=00,03b python -m pytest -m browser tests/browser

``AGBOT_CHROMIUM`` points at another Chromium binary (default ``/usr/bin/chromium``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))  # labdriver lives beside this file

# faults.ipynb is the self-test's planted-fault notebook, not a lesson: nbval must not run it
collect_ignore_glob = ["*.ipynb"]

from labdriver import REPORTS, chosen_notebooks, save_reports  # noqa: E402


@pytest.fixture(scope="session")
def chromium_path() -> Path:
    path = Path(os.environ.get("AGBOT_CHROMIUM", "/usr/bin/chromium"))
    if not path.is_file():
        pytest.skip(
            f"no Chromium at {path} (Debian: apt-get install chromium; or set "
            "AGBOT_CHROMIUM): the browser test needs a system browser"
        )
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.skip("Playwright is not installed (pip install -r environment.txt)")
    return path


@pytest.fixture(scope="session")
def lab(chromium_path, tmp_path_factory):
    """JupyterLab over copies of the chosen notebooks and the self-test notebook."""
    import labdriver

    root = tmp_path_factory.mktemp("lab")
    labdriver.copy_notebooks([*chosen_notebooks(), HERE / "faults.ipynb"], root)
    env = {
        "AGBOT_STATIC_WIDGETS": "0",  # live widgets, as a student sees them
        "AGBOT_FAST": os.environ.get("AGBOT_FAST", "1"),
        # the kernels import this checkout's package, wherever the copies are
        "PYTHONPATH": os.pathsep.join(
            p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p
        ),
    }
    with labdriver.LabServer(root, env) as server:
        yield server


@pytest.fixture(scope="session")
def browser_page(lab, chromium_path):
    """One headless Chromium tab and the list of its console errors."""
    import labdriver
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = labdriver.launch_chromium(p, chromium_path)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        console: list[str] = []
        page.on("console", lambda m: console.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: console.append(f"page error: {e}"))
        yield page, console
        browser.close()


def pytest_terminal_summary(terminalreporter):
    if not REPORTS:
        return
    rows = [r.row() for r in REPORTS]
    keys = list(rows[0])
    width = {k: max(len(k), *(len(str(r[k])) for r in rows)) for k in keys}
    tr = terminalreporter
    tr.section("browser test: per notebook")
    tr.write_line(" | ".join(k.ljust(width[k]) for k in keys))
    for r in rows:
        tr.write_line(" | ".join(str(r[k]).ljust(width[k]) for k in keys))
    save_reports()
