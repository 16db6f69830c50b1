"""docs/architecture.md names what the package holds: its modules, objects and arrows exist."""
from __future__ import annotations

import importlib
import pkgutil
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TEXT = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    start = TEXT.index(title)
    end = TEXT.find("\n## ", start + len(title))
    return TEXT[start:] if end < 0 else TEXT[start:end]


def _table_rows(section: str) -> list[list[str]]:
    rows = []
    for line in section.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows[1:]  # without the header


def _resolve(dotted: str):
    """The object ``agbot_lite.<dotted>``: the longest importable module, then attributes."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module("agbot_lite." + ".".join(parts[:i]))
        except ImportError:
            continue
        for part in parts[i:]:
            obj = getattr(obj, part)  # AttributeError names what the page got wrong
        return obj
    raise ImportError(f"no module agbot_lite.{parts[0]}")


def _public_modules(package: str) -> set[str]:
    pkg = importlib.import_module(f"agbot_lite.{package}")
    return {m.name for m in pkgutil.iter_modules(pkg.__path__) if not m.name.startswith("_")}


@pytest.mark.parametrize(("layer", "package"), [("vision", "vision"), ("data", "datasets")])
def test_layer_table_lists_every_public_module(layer, package):
    """The layers whose row names modules one by one name all of them, and only real ones."""
    rows = {row[0]: row for row in _table_rows(_section("What each layer holds"))}
    cell = rows[layer][1]
    listed = {name.removeprefix(f"{package}.") for name in re.findall(r"`([\w.]+)`", cell)}
    assert listed == _public_modules(package), (
        f"the {layer!r} row lists {sorted(listed)}; agbot_lite/{package}/ holds "
        f"{sorted(_public_modules(package))}"
    )


def test_objects_table_names_their_modules():
    """Every object of 'The objects' table is found in the module its row names."""
    for names_cell, modules_cell, _ in _table_rows(_section("## The objects")):
        modules = re.findall(r"`([\w.]+)`", modules_cell)
        for name in re.findall(r"`(\w+)`", names_cell):
            homes = [m for m in modules if hasattr(_resolve(m), name)]
            assert homes, f"{name} is in none of {modules} (docs/architecture.md, The objects)"


def test_data_flow_names_resolve():
    """Every dotted package path in the camera-to-spray diagram is a real module or object."""
    block = _section("## One frame, camera to spray decision")
    block = block[block.index("```") : block.index("```", block.index("```") + 3)]
    packages = "vision|datasets|synth|rows|weeds|evidence|fuzzy|pipeline|classifiers|ablation"
    pattern = rf"\b((?:{packages})(?:\.\w+)+)\b(?!\*)"
    names = set(re.findall(pattern, block))
    assert len(names) > 15, sorted(names)
    for dotted in sorted(names):
        _resolve(dotted)
