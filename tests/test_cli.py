"""The command line: info reports the environment; errors exit non-zero."""

import json
import subprocess
import sys

import pytest

from agbot_lite.cli import build_parser, main


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "agbot_lite", *args], capture_output=True, text=True, timeout=300
    )


def test_info_reports_torch_and_weights():
    result = run_cli("info", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["torch"]["imports"], info["torch"]
    assert info["torch"]["version"].startswith("2.13")
    assert info["efficientnet_lite0_weights"]["present"]
    assert info["efficientnet_lite0_weights"]["bytes"] > 10_000_000
    assert info["versions"]["hdbscan"] and info["versions"]["scikit-fuzzy"]
    assert info["samples"]["files"] > 0


def test_info_text_mentions_every_library():
    result = run_cli("info")
    assert result.returncode == 0
    for name in ("numpy", "opencv-python-headless", "hdbscan", "torch", "EfficientNet-Lite0"):
        assert name in result.stdout


def test_every_command_module_registers():
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices  # noqa: SLF001
    assert {"info", "make-samples", "execute-notebooks"} <= set(commands)


def test_unknown_command_fails():
    with pytest.raises(SystemExit) as error:
        main(["no-such-command"])
    assert error.value.code != 0


def test_make_samples_unknown_group_is_a_clear_error(tmp_path, capsys):
    code = main(["make-samples", "--out", str(tmp_path), "--group", "nope"])
    assert code == 2
    assert "unknown sample group" in capsys.readouterr().err
