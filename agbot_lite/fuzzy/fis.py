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
raises :class:`FisFormatError` naming the file and line: Sugeno systems, other
defuzzifiers, a section other than ``[System]``, ``[InputN]``, ``[OutputN]``, ``[Rules]``
(numbers written without leading zeros), a key a section does not have (see
:data:`KEYS`), a key given twice, a count or index that is not an integer or exceeds
:data:`LIMITS` (checked before anything is allocated), and text that is not UTF-8.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from agbot_lite.fuzzy.membership import MF_TYPES, MembershipFunction
from agbot_lite.fuzzy.system import FuzzySystem, Rule, Variable


class FisFormatError(ValueError):
    """A ``.fis`` file that cannot be read; the message names the file and the line."""


_SECTION = re.compile(r"^\[(System|Input([1-9]\d*)|Output([1-9]\d*)|Rules)\]$")
_ANY_SECTION = re.compile(r"^\[(.*)\]$")

#: The keys each kind of section may hold (``MFk=`` lines aside).
KEYS = {
    "System": ("Name", "Type", "Version", "NumInputs", "NumOutputs", "NumRules", "AndMethod",
               "OrMethod", "ImpMethod", "AggMethod", "DefuzzMethod"),
    "Input": ("Name", "Range", "NumMFs"),
    "Output": ("Name", "Range", "NumMFs"),
}

#: Largest counts and indices accepted (far above any hand-written system; a file beyond
#: them is a corrupt one, and refusing it before allocating keeps memory bounded).
LIMITS = {"variables": 64, "terms": 256, "rules": 100_000}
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

    Parameters
    ----------
    path : str or Path
        The ``.fis`` file (UTF-8).
    points : int or None, default=None
        Universe samples of :class:`~agbot_lite.fuzzy.system.FuzzySystem`.
    out_of_range : {"error", "clip"}, default="error"
        As :class:`~agbot_lite.fuzzy.system.FuzzySystem`.

    Returns
    -------
    FuzzySystem
        The Mamdani system of the file.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no .fis file at {path}")
    where = str(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        lineno = data.count(b"\n", 0, error.start) + 1
        column = error.start - (data.rfind(b"\n", 0, error.start) + 1) + 1
        raise FisFormatError(
            f"{where}:{lineno}: not UTF-8 text (byte 0x{data[error.start]:02x} at column "
            f"{column}; Latin-1 or Windows text?): save the file as UTF-8"
        ) from None

    def fail(lineno: int, message: str):
        raise FisFormatError(f"{where}:{lineno}: {message}")

    def integral(lineno: int, what: str, value: str, lo: int, hi: int) -> int:
        """``value`` as an int in [lo, hi]; checked before anything uses it."""
        try:
            number = float(value)
        except ValueError:
            fail(lineno, f"{what} must be an integer, got {value!r}")
        if not math.isfinite(number) or number != int(number):
            fail(lineno, f"{what} must be an integer, got {value!r}")
        if not lo <= number <= hi:
            fail(lineno, f"{what} must be from {lo} to {hi}, got {value!r}")
        return int(number)

    sections: dict[str, dict] = {}
    order: list[str] = []
    current = None
    rule_lines: list[tuple[int, str]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("%") or line.startswith("#"):
            continue
        match = _SECTION.match(line)
        if match is None and _ANY_SECTION.match(line):
            fail(lineno, f"unknown section {line}; expected [System], [Input1], [Input2], ..., "
                         "[Output1], ..., [Rules] (numbers without leading zeros)")
        if match:
            current = match.group(1)
            number = match.group(2) or match.group(3)
            if number is not None and int(number) > LIMITS["variables"]:
                fail(lineno, f"section {line}: at most {LIMITS['variables']} inputs/outputs "
                             "are supported")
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
            k = integral(lineno, "the MF number", mf.group(1), 1, LIMITS["terms"])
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
        key = kv.group(1)
        known = KEYS[current.rstrip("0123456789")]
        if key not in known:
            fail(lineno, f"unknown key {key!r} in [{current}]; allowed: {', '.join(known)}")
        if key in sections[current]:
            fail(lineno, f"{key}= given twice in [{current}] (first on line "
                         f"{sections[current][key][0]})")
        sections[current][key] = (lineno, kv.group(2).strip())

    if "System" not in sections:
        raise FisFormatError(f"{where}: no [System] section")
    system = sections["System"]

    def get(section: dict, key: str, default=None, *, required=True):
        if key in section:
            return section[key]
        if required and default is None:
            fail(section["_line"], f"missing {key}= in this section")
        return (section["_line"], default)

    def get_int(section: dict, key: str, lo: int, hi: int) -> int:
        lineno, value = get(section, key)
        return integral(lineno, key, value, lo, hi)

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
    n_in = get_int(system, "NumInputs", 1, LIMITS["variables"])
    n_out = get_int(system, "NumOutputs", 1, LIMITS["variables"])
    declared_rules = (get_int(system, "NumRules", 0, LIMITS["rules"])
                      if "NumRules" in system else None)
    if len(rule_lines) > LIMITS["rules"]:
        fail(rule_lines[LIMITS["rules"]][0], f"more than {LIMITS['rules']} rules")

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
            if not all(math.isfinite(b) for b in bounds):
                fail(lineno, f"Range must be finite, got {rng!r}")
            n_mfs = get_int(section, "NumMFs", 1, LIMITS["terms"])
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
        def indices(part: str, lineno: int = lineno) -> list[int]:
            return [integral(lineno, "a rule's term index", v, -LIMITS["terms"], LIMITS["terms"])
                    for v in _NUMBER_SPLIT.split(part.strip()) if v]

        if comma:
            left_text, right_text = lhs.split(",")
            left, right = indices(left_text), indices(right_text)
        else:  # old format without the comma: split by counts
            values = indices(lhs)
            left, right = values[:n_in], values[n_in:]
        try:
            weight = float(weight_text)
        except ValueError:
            fail(lineno, f"rule weight must be a number: {line!r}")
        if not 0 <= weight <= 1:  # also refuses nan
            fail(lineno, f"rule weight must be in [0, 1], got {weight_text.strip()!r}")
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
    # 15 digits, unless they do not read back as the same number (1/3 came back as another
    # system): then Python's shortest exact form
    short = f"{value:.15g}"
    return short if float(short) == value else repr(float(value))


def fis_text(system: FuzzySystem) -> str:
    """The MATLAB ``.fis`` text of a system (what :func:`write_fis` writes).

    Parameters
    ----------
    system : FuzzySystem
        The system.

    Returns
    -------
    str
        The file's text, sections ``[System]``, ``[InputK]``, ``[OutputK]``, ``[Rules]``.
    """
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

    Names containing a quote or a line break cannot be written (MATLAB has no escape for
    them).

    Parameters
    ----------
    system : FuzzySystem
        The system.
    path : str or Path
        Where to write (UTF-8, overwritten).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        A variable or term name contains a quote, or any name a line break.
    IsADirectoryError
        ``path`` is a folder.
    """
    # a line break was written as is, and read_fis then failed on the file
    labels = [system.name] + [label for var in system.inputs + system.outputs
                              for label in [var.name] + var.term_names]
    for k, label in enumerate(labels):
        if "\n" in label or "\r" in label:
            raise ValueError(f"name {label!r} contains a line break, which .fis cannot store")
        if k and "'" in label:
            raise ValueError(f"name {label!r} contains a quote, which .fis cannot store")
    path = Path(path)
    if path.is_dir():  # it was "[Errno 21] Is a directory"
        raise IsADirectoryError(f".fis file {path} is a folder, not a file")
    path.write_text(fis_text(system), encoding="utf-8")
    return path
