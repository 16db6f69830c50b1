"""docs/commands.md agrees with the commands' own --help: every option of every command is in
its row, and the two rows whose wording the help fixes say what the help says."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from agbot_lite.cli import build_parser

DOC = Path(__file__).resolve().parents[1] / "docs" / "commands.md"


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _rows() -> dict[str, str]:
    rows = {}
    for line in DOC.read_text().splitlines():
        m = re.match(r"\| `([a-z-]+)[ `]", line)
        if m:
            rows[m.group(1)] = line
    return rows


def test_every_command_and_option_is_in_its_row():
    rows = _rows()
    missing = []
    for name, sub in _subparsers().items():
        if name not in rows:
            missing.append(f"{name}: no row")
            continue
        for action in sub._actions:
            for opt in action.option_strings:
                shared = opt in ("--help", "--debug")  # every command has them (see the top)
                if opt.startswith("--") and not shared and opt not in rows[name]:
                    missing.append(f"{name} {opt}")
    assert not missing, missing


def test_execute_notebooks_and_classify_rows_say_what_the_help_says():
    rows, subs = _rows(), _subparsers()
    help_text = subs["execute-notebooks"].format_help()
    assert "stored_mode" in help_text and "stored_mode" in rows["execute-notebooks"]
    assert "full when it" in help_text and "`full` when it has none" in rows["execute-notebooks"]
    assert "default 1800" in help_text and "default 1800" in rows["execute-notebooks"]
    help_text = " ".join(subs["classify"].format_help().split())
    assert "ImageNet class names" in help_text and "ImageNet class names" in rows["classify"]
    assert "ImageNet indices" not in rows["classify"]


def _described(row: str, opt: str) -> str:
    """The row's text about ``opt``: from each mention after the synopsis to the next option."""
    synopsis_end = row.index("|", 2)  # the first cell is the synopsis
    text = row[synopsis_end:]
    parts = []
    for m in re.finditer(re.escape(f"`{opt}") + r"[` ]", text):
        rest = text[m.end():]
        nxt = re.search(r"`--[a-z]", rest)
        parts.append(rest[: nxt.start()] if nxt else rest)
    return " ".join(parts)


def test_every_numeric_default_and_range_of_the_help_is_in_the_row():
    """An option's ``default N`` and ``N to M`` range in --help are in its command's row, where
    the row describes that option (the row of two-camera-homography left out --ransac-threshold's
    default 3, weeds-train's --epochs default 40 and --threads 1 to 8)."""
    rows = _rows()
    missing = []
    for name, sub in _subparsers().items():
        for action in sub._actions:
            opt = next((o for o in action.option_strings if o.startswith("--")), None)
            if opt in (None, "--help", "--debug") or not action.help:
                continue
            help_text = " ".join(action.help.split())
            facts = [f"default {n}" for n in re.findall(r"default:? (\d+(?:\.\d+)?)\b", help_text)]
            facts += [f"{a} to {b}" for a, b in re.findall(r"\b(\d+) to (\d+)\b", help_text)]
            said = _described(rows.get(name, ""), opt)
            missing += [f"{name} {opt}: {fact}" for fact in facts if fact not in said]
    assert not missing, missing


def test_overwrite_help_reads_for_one_file_as_for_several():
    """``add_overwrite`` said "replace the --json file if they already exist" for one file."""
    for name, sub in _subparsers().items():
        for action in sub._actions:
            if "--overwrite" in action.option_strings:
                help_text = " ".join(action.help.split())
                assert "if they already exist" not in help_text, (name, help_text)


def test_every_benchmark_script_is_in_the_benchmarks_table():
    """benchmarks/README.md's table left out ``ch4_cwfid_train.py``."""
    folder = DOC.parents[1] / "benchmarks"
    table = (folder / "README.md").read_text()
    listed = set(re.findall(r"^\| `([a-z0-9_]+\.py)` \|", table, flags=re.M))
    scripts = {p.name for p in folder.glob("*.py")}
    assert scripts == listed, (sorted(scripts - listed), sorted(listed - scripts))
