"""Numbered equations of the crop-row lessons: every display equation carries a tag in
reading order, and every citation of one (in a notebook, docs/, the package or the tests)
names an equation that exists and says what the lesson's equation of that number says."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest

REPO = Path(__file__).resolve().parents[1]
#: Lesson prefix -> notebook whose display equations are numbered ``prefix.1``, ``prefix.2``, ...
NUMBERED = {
    "3d": "03d_carolif_pipeline.ipynb",
    "3e": "03e_crbd_benchmark.ipynb",
    "3f": "03f_row_tracking.ipynb",
}
DISPLAY = re.compile(r"\$\$(.+?)\$\$", re.S)
TAG = re.compile(r"\\tag\{([^}]*)\}")
ENVIRONMENT = re.compile(r"\\begin\{(\w+\*?)\}")
#: "eq." or "eqs.", a lesson prefix, a dot and a number, optionally a range to a second one
#: (with or without the prefix again)
CITATION = re.compile(r"\beqs?\.\s+(\d[a-z])\.(\d+)(?:\s*[-\u2013]\s*(?:\1\.)?(\d+))?")


def _markdown(name: str) -> list[str]:
    nb = nbformat.read(REPO / "notebooks" / name, as_version=4)
    return [c.source for c in nb.cells if c.cell_type == "markdown"]


def _tags(name: str) -> list[str]:
    return [t for source in _markdown(name) for eq in DISPLAY.findall(source)
            for t in TAG.findall(eq)]


def _citations(text: str) -> list[tuple[str, int]]:
    """(prefix, number) of every equation ``text`` cites, ranges spelt out."""
    out = []
    for prefix, first, last in CITATION.findall(text):
        out += [(prefix, n) for n in range(int(first), int(last or first) + 1)]
    return out


@pytest.mark.parametrize("prefix", sorted(NUMBERED))
def test_every_display_equation_is_tagged_in_reading_order(prefix):
    name = NUMBERED[prefix]
    tags = []
    for source in _markdown(name):
        for eq in DISPLAY.findall(source):
            found = TAG.findall(eq)
            assert len(found) == 1, f"{name}: a display equation without one \\tag: {eq[:70]!r}"
            tags.append(found[0])
        # an environment outside $$ (an inline matrix, a bare \begin{align}) is displayed
        # too, and cannot carry a tag there
        outside = DISPLAY.sub("", source)
        assert not ENVIRONMENT.findall(outside), (
            f"{name}: \\begin{{{ENVIRONMENT.findall(outside)[0]}}} outside a $$ display")
    assert tags == [f"{prefix}.{i}" for i in range(1, len(tags) + 1)], (name, tags)


@pytest.mark.parametrize("prefix", sorted(NUMBERED))
def test_every_numbered_equation_is_cited_in_its_lesson(prefix):
    name = NUMBERED[prefix]
    text = "\n".join(DISPLAY.sub("", source) for source in _markdown(name))
    cited = {n for p, n in _citations(text) if p == prefix}
    assert cited >= set(range(1, len(_tags(name)) + 1)), (name, sorted(cited))


def test_every_citation_names_an_equation_that_exists():
    count = {prefix: len(_tags(name)) for prefix, name in NUMBERED.items()}
    files = [*sorted((REPO / "notebooks").glob("*.ipynb")), *sorted((REPO / "docs").glob("*.md")),
             REPO / "README.md", *sorted((REPO / "agbot_lite").rglob("*.py")),
             *sorted((REPO / "tests").glob("*.py")), *sorted((REPO / "benchmarks").glob("*.py"))]
    wrong = []
    for path in files:
        if path.suffix == ".ipynb":  # every cell's source: prose, code comments, labels
            text = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells)
        else:
            text = path.read_text(encoding="utf-8")
        wrong += [f"{path.relative_to(REPO)}: eq. {p}.{n}" for p, n in _citations(text)
                  if p in count and not 1 <= n <= count[p]]
    assert not wrong, wrong


@pytest.mark.parametrize("prefix, number, words", [
    ("3d", 6, r"\max\big(d(y_i),\ d_{\min}\big)"),  # the spacing floor of rows.joint.fit_rows
    ("3e", 4, r"\max_{q \in \mathcal{P}_p}"),  # the CRDA ceiling (docs/rows.md)
    # CRDA compares detected row i with true row s + i of the best window (crda_details)
    ("3e", 1, r"\max_{s \in \{-3, \dots, 3\}}"),
    ("3e", 1, r"u^*_{v,s+i} - u_{v,i}"),
    ("3f", 3, r"P^-_t = A P_{t-1} A^T + Q"),  # KalmanCV.predict
    # rows.tracking.process_noise
    ("3f", 5, r"q^2 \begin{bmatrix}1/4 & 1/2\\ 1/2 & 1\end{bmatrix}"),
])
def test_a_cited_number_is_the_equation_the_code_means(prefix, number, words):
    """An equation cited by number (in the package, docs/ or the lessons) says what the code
    it stands for computes."""
    eq = next((eq for source in _markdown(NUMBERED[prefix]) for eq in DISPLAY.findall(source)
              if f"\\tag{{{prefix}.{number}}}" in eq), None)
    assert eq is not None, f"no equation {prefix}.{number} in {NUMBERED[prefix]}"
    assert words in eq, (f"{prefix}.{number}", eq)
