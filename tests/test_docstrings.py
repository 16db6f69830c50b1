"""Public functions and classes of the listed modules have numpydoc ``Parameters`` sections.

For every public function and every public class (its constructor, documented in the class
docstring as scikit-learn does) that takes parameters, the docstring has a ``Parameters``
section whose documented names are exactly the signature's names in order (``self`` excluded;
``*args`` / ``**kwargs`` may be documented as ``*args`` / ``**kwargs`` but need not be),
each on a ``name : type`` line, with ``default=`` on the line of every parameter that has a
default.  Several names may share a line (``images, gt : str or Path``).  Adding or renaming
a parameter without documenting it fails the test.
"""

from __future__ import annotations

import enum
import importlib
import inspect
import re

import pytest

#: Modules whose public API is documented to this standard (extend as modules are done).
MODULES: list[str] = [
    "agbot_lite",
    "agbot_lite.commands",
    "agbot_lite.datasets",
    "agbot_lite.evidence",
    "agbot_lite.fuzzy",
    "agbot_lite.synth",
    "agbot_lite.vision",
    "agbot_lite.weeds",
    "agbot_lite.evidence._kernels",
    "agbot_lite.evidence._sparse",
    "agbot_lite.evidence.bpa",
    "agbot_lite.evidence.discount",
    "agbot_lite.evidence.frame",
    "agbot_lite.evidence.fusion",
    "agbot_lite.evidence.mass",
    "agbot_lite.evidence.measures",
    "agbot_lite.evidence.reference",
    "agbot_lite.evidence.rules",
    "agbot_lite.fuzzy.bb_fusion",
    "agbot_lite.fuzzy.box_confidence",
    "agbot_lite.fuzzy.detection_cases",
    "agbot_lite.fuzzy.fis",
    "agbot_lite.fuzzy.membership",
    "agbot_lite.fuzzy.rig",
    "agbot_lite.fuzzy.system",
    "agbot_lite.vision.boxes",
    "agbot_lite.vision.camera",
    "agbot_lite.vision.checks",
    "agbot_lite.vision.homography",
    "agbot_lite.vision.learned_vegetation",
    "agbot_lite.vision.quality",
    "agbot_lite.vision.two_camera",
    "agbot_lite.vision.vegetation",
    "agbot_lite.weeds.detect",
    "agbot_lite.weeds.metrics",
    "agbot_lite.weeds.models",
    "agbot_lite.weeds.plant_context",
    "agbot_lite.weeds.plant_data",
    "agbot_lite.weeds.plants",
    "agbot_lite.weeds.robustness",
    "agbot_lite.weeds.train",
    "agbot_lite.weeds.video",
    "agbot_lite.datasets.crbd",
    "agbot_lite.datasets.cwfid",
    "agbot_lite.datasets.image_folder",
    "agbot_lite.datasets.samples",
    "agbot_lite.datasets.shared",
    "agbot_lite.datasets.two_camera",
    "agbot_lite.synth.checkerboard",
    "agbot_lite.synth.confusion",
    "agbot_lite.synth.field",
    "agbot_lite.synth.field_samples",
    "agbot_lite.synth.scenario",
    "agbot_lite.synth.streams",
    "agbot_lite.synth.toy",
    "agbot_lite.synth.two_camera_boxes",
    "agbot_lite.synth.two_camera_samples",
    "agbot_lite.synth.weeds",
    "agbot_lite.ablation",
    "agbot_lite.classifiers",
    "agbot_lite.pipeline",
    "agbot_lite.plotting",
    "agbot_lite.reproduce",
    "agbot_lite.commands.build_site",
    "agbot_lite.commands.classify",
    "agbot_lite.commands.common",
    "agbot_lite.commands.crbd_eval",
    "agbot_lite.commands.demo",
    "agbot_lite.commands.execute_notebooks",
    "agbot_lite.commands.info",
    "agbot_lite.commands.make_samples",
    "agbot_lite.commands.reproduce",
    "agbot_lite.commands.student_copy",
    "agbot_lite.commands.two_camera",
    "agbot_lite.commands.weeds_eval",
    "agbot_lite.commands.weeds_train",
    "agbot_lite.widgets",
    "agbot_lite.widgets.evidence",
    "agbot_lite.widgets.fuzzy",
    "agbot_lite.widgets.robot",
    "agbot_lite.widgets.rows",
    "agbot_lite.widgets.tour",
    "agbot_lite.widgets.vision",
    "agbot_lite.widgets.weeds",
    "agbot_lite._layers",
    "agbot_lite._lazy",
    "agbot_lite.cli",
    "agbot_lite.config",
    "agbot_lite.exercises",
    "agbot_lite.samples",
    "agbot_lite.thesis",
    "agbot_lite.rows",
    "agbot_lite.rows.base",
    "agbot_lite.rows._estimators",
    "agbot_lite.rows._lstsq",
    "agbot_lite.rows.baselines",
    "agbot_lite.rows.benchmark",
    "agbot_lite.rows.carolif",
    "agbot_lite.rows.cluster_rows",
    "agbot_lite.rows.clustering",
    "agbot_lite.rows.evaluate",
    "agbot_lite.rows.frontend",
    "agbot_lite.rows.geometry",
    "agbot_lite.rows.hypotheses",
    "agbot_lite.rows.joint",
    "agbot_lite.rows.perspective",
    "agbot_lite.rows.plant_score",
    "agbot_lite.rows.plausible",
    "agbot_lite.rows.refine",
    "agbot_lite.rows.spacing",
    "agbot_lite.rows.synthetic",
    "agbot_lite.rows.tracking",
    "agbot_lite.rows.variants",
    "agbot_lite.rows.video",
]

_HEADER = re.compile(r"^(?P<names>\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)"
                     r"(?:\s+:\s+(?P<type>\S.*))?$")


def _sections(doc: str) -> dict[str, list[str]]:
    """The docstring's numpydoc sections: title -> its lines (dedented, header excluded)."""
    lines = inspect.cleandoc(doc).splitlines()
    out: dict[str, list[str]] = {}
    title = None
    i = 0
    while i < len(lines):
        line = lines[i]
        underline = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if line.strip() and underline and set(underline) == {"-"} and len(underline) >= 3:
            title = line.strip()
            out[title] = []
            i += 2
            continue
        if title is not None:
            out[title].append(line)
        i += 1
    return out


def documented_parameters(doc: str | None) -> list[tuple[list[str], str | None]] | None:
    """``[(names, type text or None), ...]`` of the Parameters section, None without one."""
    section = _sections(doc or "").get("Parameters")
    if section is None:
        return None
    entries = []
    for line in section:
        if not line.strip() or line[0].isspace():
            continue  # blank or description line
        match = _HEADER.match(line.strip())
        if match is None:
            entries.append(([line.strip()], None))
            continue
        names = [n.strip() for n in match["names"].split(",")]
        entries.append((names, match["type"]))
    return entries


def parameter_problems(obj) -> list[str]:
    """Why ``obj``'s docstring does not document its signature (empty when it does)."""
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    params = [p for p in signature.parameters.values() if p.name not in ("self", "cls")]
    if all(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in params):
        return []  # nothing named to document (also a Protocol's placeholder constructor)
    entries = documented_parameters(obj.__doc__)
    if entries is None:
        return ["no Parameters section"]
    problems = []
    typed: dict[str, str | None] = {}
    order: list[str] = []
    for names, type_text in entries:
        for name in names:
            order.append(name)
            typed[name] = type_text
    wanted = [p.name for p in params
              if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    starred = {("*" if p.kind is p.VAR_POSITIONAL else "**") + p.name for p in params
               if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
    plain = [n for n in order if n not in starred]
    if plain != wanted:
        problems.append(f"documents {plain}, signature has {wanted}")
    for p in params:
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) or p.name not in typed:
            continue
        type_text = typed[p.name]
        if type_text is None:
            problems.append(f"{p.name}: no 'name : type' line")
        elif p.default is not p.empty and "default=" not in type_text:
            problems.append(f"{p.name}: has a default but no 'default=' on its line")
    return problems


def public_api(module_name: str):
    """``(qualified name, object)`` of the module's own public functions and classes.

    Enums, exceptions and typing protocols (never constructed by a caller) are left out.
    """
    module = importlib.import_module(module_name)
    for name, obj in sorted(vars(module).items()):
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if inspect.isfunction(obj):
            yield f"{module_name}.{name}", obj
        elif (inspect.isclass(obj) and not issubclass(obj, (enum.Enum, BaseException))
              and not getattr(obj, "_is_protocol", False)):
            yield f"{module_name}.{name}", obj


def _cases():
    return [pytest.param(name, obj, id=name)
            for module in MODULES for name, obj in public_api(module)]


@pytest.mark.parametrize(("name", "obj"), _cases())
def test_parameters_documented(name, obj):
    problems = parameter_problems(obj)
    assert not problems, f"{name}: " + "; ".join(problems)


def test_checker_catches_an_undocumented_parameter():
    def documented(a: int, b: float = 1.0, **kwargs) -> float:
        """Sum.

        Parameters
        ----------
        a : int
            First.
        b : float, default=1.0
            Second.
        **kwargs : dict
            Ignored.
        """
        return a + b

    def renamed(a: int, c: float = 1.0) -> float:
        return a + c

    renamed.__doc__ = documented.__doc__

    def untyped(a: int, b: float = 1.0) -> float:
        """Sum.

        Parameters
        ----------
        a
            First.
        b : float
            Second.
        """
        return a + b

    assert parameter_problems(documented) == []
    assert parameter_problems(renamed)
    assert any("no 'name : type'" in p for p in parameter_problems(untyped))
    assert any("default=" in p for p in parameter_problems(untyped))
