"""The layer contract of :mod:`agbot_lite._layers`, checked on the source (AST, no import).

Three rules, each over every ``import`` of the package (module level or inside a function,
plus the targets of ``_lazy.lazy_exports`` and literal ``importlib.import_module`` calls):

* no back-edge: a module imports only its own package or lower layers, and the robot's side
  imports nothing from the simulator;
* no import cycle between files;
* no import of another package's private (underscore) module.

``ALLOWED`` lists the violations that remain in files other engineers are changing at the
same time, each with its reason; an entry that no longer occurs fails the test too, so the
list can only shrink.
"""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import pytest

from agbot_lite._layers import (
    INDEPENDENT,
    LAYERS,
    ROBOT_SIDE,
    SIMULATOR,
    layer_of,
    layer_table,
    package_of,
)

REPO = Path(__file__).resolve().parents[1]

#: Known violations, ``rule: importer -> imported``, to remove once the owners' work lands.
ALLOWED: dict[str, str] = {
    # rows/video.py (rows-acc) scores a synthetic drive against synth.field.row_truth of the
    # un-shaken pose; the fix is that the drive carries that truth (FieldFrame) or that the
    # scoring moves above the detectors, e.g. into ablation.
    "robot reads simulator: rows.video -> synth.field": "rows-acc owns rows/video.py",
    # evidence/rules <-> evidence/fusion: evidence owns the package; the change is to move
    # the shared helper out of fusion (see the report of helper arch).
    "cycle: evidence.fusion -> evidence.rules -> evidence.fusion": "evidence owns evidence/",
}


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts[1:])  # without the leading "agbot_lite"


def _literal_targets(node: ast.Call) -> list[str]:
    """Module names a lazy-export dict or an ``import_module("...")`` call refers to."""
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
    found = []
    if name == "import_module" and node.args and isinstance(node.args[0], ast.Constant):
        found.append(node.args[0].value)
    return [t for t in found if isinstance(t, str)]


def import_graph(root: Path) -> dict[str, set[str]]:
    """``{module: {imported modules}}`` for the package ``root/agbot_lite`` (names without
    the ``agbot_lite.`` prefix; ``""`` is the package itself)."""
    files = {_module_name(p, root): p for p in sorted((root / "agbot_lite").rglob("*.py"))}
    graph: dict[str, set[str]] = {}

    def resolve(name: str) -> str | None:
        if name != "agbot_lite" and not name.startswith("agbot_lite."):
            return None
        short = name[len("agbot_lite.") :] if name != "agbot_lite" else ""
        while short not in files and "." in short:  # a name inside a module
            short = short.rsplit(".", 1)[0]
        return short if short in files else ("" if "." not in short else None)

    for module, path in files.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        is_package = path.name == "__init__.py"
        targets: set[str] = set()
        for node in ast.walk(tree):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = ["agbot_lite"] + (module.split(".") if module else [])
                    base = base if is_package else base[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    parent = ".".join(base + ([node.module] if node.module else []))
                else:
                    parent = node.module or ""
                names = [f"{parent}.{a.name}" for a in node.names] + [parent]
                # "from pkg import name": the submodule when it is one, else the package
                sub = [n for n in names[:-1] if resolve(n) == n[len("agbot_lite.") :]]
                names = sub if sub and len(sub) == len(names) - 1 else names
            elif isinstance(node, ast.Call):
                names = _literal_targets(node)
            elif isinstance(node, ast.Dict) and module.split(".")[-1] != "_lazy":
                # lazy exports: {"Name": "agbot_lite.x.y"} dicts passed to lazy_exports
                names = [
                    v.value
                    for v in node.values
                    if isinstance(v, ast.Constant)
                    and isinstance(v.value, str)
                    and v.value.startswith("agbot_lite.")
                    and " " not in v.value
                ]
            for name in names:
                target = resolve(name)
                if target is not None and target != module:
                    targets.add(target)
        graph[module] = targets
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one file (Tarjan), each as a closed
    path starting at its smallest name."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(component)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    paths = []
    for component in components:
        members = set(component)
        start = min(component)
        # shortest cycle through ``start`` inside the component (BFS), for a readable message
        previous = {start: None}
        queue = [start]
        end = None
        while queue and end is None:
            v = queue.pop(0)
            for w in sorted(graph[v] & members):
                if w == start:
                    end = v
                    break
                if w not in previous:
                    previous[w] = v
                    queue.append(w)
        path = [start]
        v = end
        while v is not None and v != start:
            path.insert(1, v)
            v = previous[v]
        paths.append(path + [start])
    return paths


def _in(module: str, packages: tuple[str, ...]) -> bool:
    return package_of(module) in packages


def violations(root: Path) -> list[str]:
    """Every broken rule of the package under ``root``, one line each."""
    graph = import_graph(root)
    found = []
    for module, targets in sorted(graph.items()):
        for target in sorted(targets):
            same_package = package_of(module) == package_of(target) and module != ""
            if not same_package:
                low, high = layer_of(target), layer_of(module)
                apart = any(
                    package_of(module) in group and package_of(target) in group
                    for group in INDEPENDENT
                )
                if low > high or apart:
                    found.append(
                        f"back-edge: {module} ({LAYERS[high][0]}) -> {target} ({LAYERS[low][0]})"
                    )
                if _in(module, ROBOT_SIDE) and _in(target, SIMULATOR):
                    found.append(f"robot reads simulator: {module} -> {target}")
                # a top-level ``agbot_lite._x`` belongs to the root package, which holds all
                if any(part.startswith("_") for part in target.split(".")[1:]):
                    found.append(f"private module: {module} -> {target}")
    for path in _cycles(graph):
        found.append("cycle: " + " -> ".join(path))
    return found


def test_every_module_has_a_layer():
    for module in import_graph(REPO):
        layer_of(module)  # raises KeyError naming the module otherwise


def test_no_back_edges_cycles_or_private_imports():
    found = violations(REPO)
    unexpected = [v for v in found if v not in ALLOWED]
    assert not unexpected, "layer contract broken (agbot_lite/_layers.py):\n" + "\n".join(
        unexpected
    )


def test_allow_list_only_shrinks():
    found = set(violations(REPO))
    stale = [v for v in ALLOWED if v not in found]
    assert not stale, "fixed, remove from ALLOWED in tests/test_layers.py:\n" + "\n".join(stale)


# ----------------------------------------------------------------------- tests of the test
def _copy_package(tmp_path: Path) -> Path:
    shutil.copytree(REPO / "agbot_lite", tmp_path / "agbot_lite")
    return tmp_path


@pytest.mark.parametrize(
    ("file", "line", "expected"),
    [
        (
            "vision/homography.py",
            "from agbot_lite.pipeline import Pipeline\n",
            "back-edge: vision.homography (vision) -> pipeline (pipeline)",
        ),
        (
            "rows/tracking.py",
            "    from agbot_lite.synth.field import FieldParams\n",
            "robot reads simulator: rows.tracking -> synth.field",
        ),
        (
            "fuzzy/system.py",
            "from agbot_lite.evidence import _kernels\n",
            "private module: fuzzy.system -> evidence._kernels",
        ),
        (
            "vision/quality.py",
            "from agbot_lite.widgets import rows as widget_rows\n",
            "back-edge: vision.quality (vision) -> widgets.rows (widgets)",
        ),
    ],
)
def test_the_test_catches_an_added_edge(tmp_path, file, line, expected):
    root = _copy_package(tmp_path)
    path = root / "agbot_lite" / file
    text = path.read_text()
    if line.startswith(" "):  # an import inside a function is found too
        text += "\n\ndef _probe():\n" + line + "    return FieldParams\n"
    else:
        text += "\n" + line
    path.write_text(text)
    assert expected in violations(root)
    assert expected not in violations(REPO)


def test_the_test_catches_a_cycle_and_lazy_targets(tmp_path):
    root = _copy_package(tmp_path)
    vision = root / "agbot_lite" / "vision"
    (vision / "ping.py").write_text("from agbot_lite.vision import pong\n")
    (vision / "pong.py").write_text(
        'import importlib\n\nimportlib.import_module("agbot_lite.vision.ping")\n'
    )
    assert "cycle: vision.ping -> vision.pong -> vision.ping" in violations(root)
    # a lazy-export dict pointing upwards is an import like any other
    (vision / "lazy.py").write_text('_EXPORTS = {"Pipeline": "agbot_lite.pipeline"}\n')
    assert "back-edge: vision.lazy (vision) -> pipeline (pipeline)" in violations(root)


def test_cycle_finder_on_a_synthetic_graph():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e"}}
    assert _cycles(graph) == [["a", "b", "c", "a"]]


def test_the_docs_quote_the_contract():
    text = (REPO / "docs" / "architecture.md").read_text()
    block = text.split("<!-- layers:begin -->", 1)[1].split("<!-- layers:end -->", 1)[0]
    assert block.strip().strip("`").strip() == layer_table()
