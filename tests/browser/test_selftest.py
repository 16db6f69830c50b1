"""A test of the browser test: faults.ipynb plants five faults, each must be flagged.

The notebook also has one healthy slider, which must pass (no false alarm).
"""

from __future__ import annotations

import pytest
from labdriver import check_notebook

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def faults(lab, browser_page):
    page, console = browser_page
    return check_notebook(page, lab, "faults.ipynb", console=console)


def control(report, label):
    (found,) = [c for c in report.controls if c.label == label]
    return found


def test_cell_error_is_flagged(faults):
    assert [e for _, e in faults.cell_errors] == ["ZeroDivisionError: division by zero"]


def test_missing_widget_model_is_flagged(faults):
    assert any("model not found" in e for e in faults.widget_errors), faults.widget_errors
    assert any("widget model not found" in e for e in faults.console_errors)


def test_exception_during_redraw_is_flagged(faults):
    errors = control(faults, "raises").errors
    assert any("planted redraw fault" in e for e in errors), errors


def test_slider_that_changes_nothing_is_flagged(faults):
    c = control(faults, "changes nothing")
    assert not c.changed and c.errors == [] and c.restored
    assert any(
        "'changes nothing'" in f and f.endswith(")") and "changes nothing (tried" in f
        for f in faults.failures
    )


def test_slider_with_no_figure_is_flagged(faults):
    c = control(faults, "no figure")
    assert any("no output" in e for e in c.errors)
    assert any(cell == 4 for _, cell in faults.widgets_without_output)


def test_healthy_slider_passes_and_is_restored(faults):
    c = control(faults, "healthy")
    assert c.changed and c.errors == [] and c.restored
    assert not any("'healthy'" in f for f in faults.failures)
    assert faults.duplicate_widgets == []
