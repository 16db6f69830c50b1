"""Every lesson notebook in a real browser: runs, renders, and every control does something.

For each notebook (copies, live widgets, fast mode): Run All, no cell error, no
"Error displaying widget", no browser console error, no widget shown twice, and every
slider and dropdown changes its figure or table when moved (and is put back).
"""

from __future__ import annotations

import pytest
from labdriver import REPORTS, check_notebook, chosen_notebooks, save_reports

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("notebook", [p.name for p in chosen_notebooks()])
def test_notebook_in_browser(notebook, lab, browser_page):
    page, console = browser_page
    report = check_notebook(page, lab, notebook, console=console)
    REPORTS.append(report)
    save_reports()
    assert not report.failures, f"{notebook}:\n  " + "\n  ".join(report.failures)
