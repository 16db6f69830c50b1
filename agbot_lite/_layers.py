"""The layer contract of agbot_lite: the one place that says which module may import which.

Data flows upwards: a camera frame enters at the bottom (``vision`` primitives, then the
data sources), the robot's chapters turn it into rows, weeds, evidence and confidence, and
the pipeline, widgets and commands sit on top.  A module may import modules of its own
layer's package and of any *lower* layer, never a higher one.  ``tests/test_layers.py``
walks every import of the package (AST, including lazy ``_lazy.lazy_exports`` targets and
literal ``importlib.import_module`` calls) and fails on a back-edge, on an import cycle
between files, and on an import of another package's private (underscore) module.

``LAYERS`` is read bottom to top; each entry is ``(layer name, module prefixes)``.  A prefix
is a dotted module path below ``agbot_lite`` (``"vision"`` covers ``agbot_lite.vision`` and
everything under it; ``""`` is the package ``__init__``).  Inside a layer the cycle rule keeps
imports one-way; the chapters named together in :data:`INDEPENDENT` may not import each other.

``ROBOT_SIDE`` lists the packages that run on the robot: they must import nothing from
``SIMULATOR`` (the generators with exact truth), so a detector can never read the truth.
"""

from __future__ import annotations

#: Bottom to top.  ``docs/architecture.md`` quotes this list; ``tests/test_layers.py`` enforces it.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("config", "plotting", "_lazy", "_layers", "thesis")),
    ("vision", ("vision",)),  # checks, camera, homography, boxes, vegetation, quality
    ("data", ("datasets",)),  # loaders and file formats (CRBD .crp, shared data, samples)
    ("simulator", ("synth",)),  # generators with exact ground truth, in the formats above
    ("detectors", ("rows", "weeds")),  # ch. 3 crop rows | ch. 4 weed classification
    ("evidence", ("evidence",)),  # ch. 6 Dempster-Shafer fusion (never sees an image)
    ("fuzzy", ("fuzzy",)),  # ch. 7 fuzzy box confidence
    ("pipeline", ("pipeline", "classifiers", "ablation", "reproduce", "samples")),
    ("widgets", ("widgets", "exercises")),  # notebook-facing: live controls, self-checks
    ("commands", ("commands", "cli", "__main__", "")),
)

#: Packages of one layer that must not import each other (two chapters, joined only above).
INDEPENDENT: tuple[tuple[str, ...], ...] = (("rows", "weeds"),)

#: The robot's side of the interface: imports nothing from :data:`SIMULATOR`.
ROBOT_SIDE: tuple[str, ...] = ("vision", "datasets", "rows", "weeds", "evidence", "fuzzy")

#: The simulator: generators with exact truth.
SIMULATOR: tuple[str, ...] = ("synth",)


def _matches(module: str, prefix: str) -> bool:
    if prefix == "":
        return module == ""
    return module == prefix or module.startswith(prefix + ".")


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS` of ``module`` (dotted, without the ``agbot_lite.`` prefix).

    The longest matching prefix wins.  Raises ``KeyError`` for a module no layer claims, so
    a new top-level module must be placed in the contract before it can be imported.

    Parameters
    ----------
    module : str
        Dotted module name without ``agbot_lite.`` (``""`` is the package itself).

    Returns
    -------
    int
        Index into :data:`LAYERS` (0 = bottom).
    """
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if _matches(module, prefix) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    if best is None:
        raise KeyError(f"module agbot_lite.{module} is in no layer of agbot_lite._layers.LAYERS")
    return best


def package_of(module: str) -> str:
    """The unit that owns ``module`` for same-layer and private-module checks.

    ``"rows.carolif"`` -> ``"rows"``; a top-level module is its own unit (``"pipeline"``).

    Parameters
    ----------
    module : str
        Dotted module name without ``agbot_lite.``.

    Returns
    -------
    str
        Its first component.
    """
    return module.split(".", 1)[0]


def layer_table() -> str:
    """The contract as text, top layer first (``docs/architecture.md`` quotes it verbatim)."""
    lines = []
    for name, prefixes in reversed(LAYERS):
        mods = ", ".join("agbot_lite/__init__" if p == "" else p for p in prefixes)
        lines.append(f"{name:10s} {mods}")
    return "\n".join(lines)
