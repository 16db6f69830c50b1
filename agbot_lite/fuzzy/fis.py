"""Read and write MATLAB Fuzzy Logic Toolbox ``.fis`` files (Mamdani systems).

A ``.fis`` file is plain text in sections::

    [System]
    Name='fuzzy_bb_fusion'
    Type='mamdani'
    NumInputs=3
    NumOutputs=1
    NumRules=20
    AndMethod='min'
    OrMethod='max'
    ImpMethod='min'
    AggMethod='max'
    DefuzzMethod='centroid'

    [Input1]
    Name='RightCam_y'
    Range=[0 720]
    NumMFs=4
    MF1='too_far':'trimf',[75 150 225]
    ...
    [Output1]
    ...
    [Rules]
    1 4 1, 3 (1) : 1

A rule line lists one term index per input, a comma, one per output, the weight in
parentheses and the connective after the colon (1 = AND, 2 = OR).  Input index 0 means
"any", a negative index means NOT that term.

Supported: Mamdani; AND min/prod, OR max/probor, implication min, aggregation max,
centroid; the membership types of :mod:`agbot_lite.fuzzy.membership`.  Anything else
(Sugeno systems, other defuzzifiers, unknown keys with unknown meaning) raises
:class:`FisFormatError` naming the file and line.
"""

from __future__ import annotations

import re
from pathlib import Path

from agbot_lite.fuzzy.membership import MF_TYPES, MembershipFunction
from agbot_lite.fuzzy.system import FuzzySystem, Rule, Variable


class FisFormatError(ValueError):
    """A ``.fis`` file that cannot be read; the message names the file and the line."""


_SECTION = re.compile(r"^\[(System|Input(\d+)|Output(\d+)|Rules)\]$")
_KEYVAL = re.compile(r"^(\w+)\s*=\s*(.*)$")
_MF = re.compile(r"^MF(\d+)\s*=\s*'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]$")
_RULE = re.compile(r"^([^(]*)\(\s*([^)]*)\)\s*:\s*(\S+)$")
_NUMBER_SPLIT = re.compile(r"[\s,]+")


def _numbers(text: str) -> list[float]:
    text = text.strip()
    return [float(t) for t in _NUMBER_SPLIT.split(text) if t] if text else []


def _unquote(value: str) -> str:
    value = value.strip()
    if len(value) >= 2 and value[0] == value[-1] == "'":
        return value[1:-1]
    return value


def read_fis(
    path: str | Path, *, points: int | None = None, out_of_range: str = "error"
) -> FuzzySystem:
    """Read a MATLAB ``.fis`` file into a :class:`~agbot_lite.fuzzy.system.FuzzySystem`.

    ``points`` (universe samples) and ``out_of_range`` are passed to the system (the file
    does not store them).  Raises ``FileNotFoundError`` for a missing file and
    :class:`FisFormatError` (a ``ValueError``) naming the line for anything malformed.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no .fis file at {path}")
    text = path.read_text(encoding="utf-8", errors="replace")
    where = str(path)

    def fail(lineno: int, message: str):
        raise FisFormatError(f"{where}:{lineno}: {message}")

    sections: dict[str, dict] = {}
    order: list[str] = []
    current = None
    rule_lines: list[tuple[int, str]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("%") or line.startswith("#"):
            continue
        match = _SECTION.match(line)
        if match:
            current = match.group(1)
            if current in sections:
                fail(lineno, f"section [{current}] appears twice")
            sections[current] = {"_line": lineno, "_mfs": {}}
            order.append(current)
            continue
        if current is None:
            fail(lineno, f"text before the first section: {line!r}")
        if current == "Rules":
            rule_lines.append((lineno, line))
            continue
        mf = _MF.match(line)
        if mf and current != "System":
            k = int(mf.group(1))
            if k in sections[current]["_mfs"]:
                fail(lineno, f"MF{k} defined twice in [{current}]")
            try:
                params = _numbers(mf.group(4))
            except ValueError:
                fail(lineno, f"MF{k} parameters are not numbers: [{mf.group(4)}]")
            kind = mf.group(3)
            if kind not in MF_TYPES:
                fail(lineno, f"unsupported membership type {kind!r}; supported: {sorted(MF_TYPES)}")
            try:
                sections[current]["_mfs"][k] = (
                    lineno,
                    MembershipFunction(mf.group(2), kind, tuple(params)),
                )
            except ValueError as error:
                fail(lineno, str(error))
            continue
        if line.startswith("MF"):
            fail(
                lineno, f"malformed membership line (expected MFk='name':'type',[params]): {line!r}"
            )
        kv = _KEYVAL.match(line)
        if not kv:
            fail(lineno, f"expected Key=value, got {line!r}")
        sections[current][kv.group(1)] = (lineno, kv.group(2).strip())

    if "System" not in sections:
        raise FisFormatError(f"{where}: no [System] section")
    system = sections["System"]

    def get(section: dict, key: str, default=None, *, required=True):
        if key in section:
            return section[key]
        if required and default is None:
            fail(section["_line"], f"missing {key}= in this section")
        return (section["_line"], default)

    def get_int(section: dict, key: str) -> int:
        lineno, value = get(section, key)
        try:
            return int(float(value))
        except ValueError:
            fail(lineno, f"{key} must be an integer, got {value!r}")

    lineno, kind = get(system, "Type", "'mamdani'")
    if _unquote(kind).lower() != "mamdani":
        fail(lineno, f"only Mamdani systems are supported, got Type={kind}")
    methods = {}
    allowed = {
        "AndMethod": ("min", "prod"),
        "OrMethod": ("max", "probor"),
        "ImpMethod": ("min",),
        "AggMethod": ("max",),
        "DefuzzMethod": ("centroid",),
    }
    for key, options in allowed.items():
        lineno, value = get(system, key, f"'{options[0]}'")
        value = _unquote(value)
        if value not in options:
            fail(lineno, f"{key}={value!r} is not supported (supported: {list(options)})")
        methods[key] = value
    name = _unquote(get(system, "Name", "'fis'")[1])
    n_in = get_int(system, "NumInputs")
    n_out = get_int(system, "NumOutputs")
    declared_rules = get_int(system, "NumRules") if "NumRules" in system else None

    def variables(prefix: str, count: int) -> list[Variable]:
        found = sorted(int(s[len(prefix) :]) for s in sections if s.startswith(prefix))
        if found != list(range(1, count + 1)):
            fail(
                system["NumInputs" if prefix == "Input" else "NumOutputs"][0],
                f"Num{prefix}s={count} but the file has sections {prefix}{found}",
            )
        out = []
        for k in range(1, count + 1):
            section = sections[f"{prefix}{k}"]
            var_name = _unquote(get(section, "Name")[1])
            lineno, rng = get(section, "Range")
            try:
                bounds = _numbers(rng.strip().strip("[]"))
            except ValueError:
                fail(lineno, f"Range is not two numbers: {rng!r}")
            if len(bounds) != 2 or not bounds[0] < bounds[1]:
                fail(lineno, f"Range must be [lo hi] with lo < hi, got {rng!r}")
            n_mfs = get_int(section, "NumMFs")
            mfs = section["_mfs"]
            if sorted(mfs) != list(range(1, n_mfs + 1)):
                fail(
                    section["NumMFs"][0],
                    f"NumMFs={n_mfs} but [{prefix}{k}] defines MF{sorted(mfs)}",
                )
            try:
                out.append(
                    Variable(
                        var_name, (bounds[0], bounds[1]), tuple(mfs[j][1] for j in sorted(mfs))
                    )
                )
            except ValueError as error:
                fail(section["_line"], str(error))
        return out

    inputs = variables("Input", n_in)
    outputs = variables("Output", n_out)

    rules = []
    for lineno, line in rule_lines:
        match = _RULE.match(line)
        if not match:
            fail(lineno, f"malformed rule (expected 'i1 i2 ..., o1 ... (weight) : 1|2'): {line!r}")
        lhs, weight_text, conn_text = match.groups()
        comma = lhs.count(",")
        if comma > 1:
            fail(lineno, f"rule has more than one comma: {line!r}")
        try:
            if comma:
                left_text, right_text = lhs.split(",")
                left = [int(float(v)) for v in _numbers(left_text)]
                right = [int(float(v)) for v in _numbers(right_text)]
            else:  # old format without the comma: split by counts
                values = [int(float(v)) for v in _numbers(lhs)]
                left, right = values[:n_in], values[n_in:]
            weight = float(weight_text)
        except ValueError:
            fail(lineno, f"rule entries must be numbers: {line!r}")
        if len(left) != n_in or len(right) != n_out:
            fail(
                lineno,
                f"rule has {len(left)} input and {len(right)} output entries; "
                f"the system has {n_in} inputs and {n_out} outputs",
            )
        connective = {"1": "and", "2": "or"}.get(conn_text)
        if connective is None:
            fail(lineno, f"rule connective must be 1 (AND) or 2 (OR), got {conn_text!r}")
        for var, a in zip(inputs, left, strict=False):
            if abs(a) > len(var.mfs):
                fail(lineno, f"input {var.name!r} has {len(var.mfs)} terms, rule uses {a}")
        for var, c in zip(outputs, right, strict=False):
            if abs(c) > len(var.mfs):
                fail(lineno, f"output {var.name!r} has {len(var.mfs)} terms, rule uses {c}")
        try:
            rules.append(Rule(tuple(left), tuple(right), weight, connective))
        except ValueError as error:
            fail(lineno, str(error))
    if declared_rules is not None and declared_rules != len(rules):
        fail(system["NumRules"][0], f"NumRules={declared_rules} but [Rules] has {len(rules)} lines")
    try:
        return FuzzySystem(
            name,
            inputs,
            outputs,
            rules,
            and_method=methods["AndMethod"],
            or_method=methods["OrMethod"],
            points=points,
            out_of_range=out_of_range,
        )
    except ValueError as error:
        raise FisFormatError(f"{where}: {error}") from error


def _fmt(value: float) -> str:
    return f"{value:.15g}"


def fis_text(system: FuzzySystem) -> str:
    """The MATLAB ``.fis`` text of a system (what :func:`write_fis` writes)."""
    lines = [
        "[System]",
        f"Name='{system.name}'",
        "Type='mamdani'",
        "Version=2.0",
        f"NumInputs={len(system.inputs)}",
        f"NumOutputs={len(system.outputs)}",
        f"NumRules={len(system.rules)}",
        f"AndMethod='{system.and_method}'",
        f"OrMethod='{system.or_method}'",
        "ImpMethod='min'",
        "AggMethod='max'",
        "DefuzzMethod='centroid'",
    ]
    for prefix, variables in (("Input", system.inputs), ("Output", system.outputs)):
        for k, var in enumerate(variables, start=1):
            lines += [
                "",
                f"[{prefix}{k}]",
                f"Name='{var.name}'",
                f"Range=[{_fmt(var.range[0])} {_fmt(var.range[1])}]",
                f"NumMFs={len(var.mfs)}",
            ]
            for j, mf in enumerate(var.mfs, start=1):
                params = " ".join(_fmt(p) for p in mf.params)
                lines.append(f"MF{j}='{mf.name}':'{mf.kind}',[{params}]")
    lines += ["", "[Rules]"]
    for rule in system.rules:
        ants = " ".join(str(a) for a in rule.antecedents)
        cons = " ".join(str(c) for c in rule.consequents)
        lines.append(
            f"{ants}, {cons} ({_fmt(rule.weight)}) : {1 if rule.connective == 'and' else 2}"
        )
    return "\n".join(lines) + "\n"


def write_fis(system: FuzzySystem, path: str | Path) -> Path:
    """Write ``system`` as a MATLAB ``.fis`` file; return the path.

    Names containing a quote cannot be written (MATLAB has no escape for them).
    """
    for var in system.inputs + system.outputs:
        for label in [var.name] + var.term_names:
            if "'" in label:
                raise ValueError(f"name {label!r} contains a quote, which .fis cannot store")
    path = Path(path)
    path.write_text(fis_text(system), encoding="utf-8")
    return path
