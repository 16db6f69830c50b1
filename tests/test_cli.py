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


# ---------------------------------------------------------------- make-samples keeps users' files
def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


@pytest.mark.parametrize("user_file", ["mystuff/a.txt", "MANIFEST.json", "toy/notes.txt"])
def test_make_samples_refuses_a_folder_it_did_not_write(tmp_path, capsys, user_file):
    target = tmp_path / "target"
    (target / user_file).parent.mkdir(parents=True, exist_ok=True)
    (target / user_file).write_text("the user's")
    before = _tree(target)
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert str(target) in err and "not a samples folder" in err
    assert _tree(target) == before  # nothing deleted, overwritten or added


def test_make_samples_regenerates_only_its_own_files(tmp_path, capsys):
    target = tmp_path / "target"
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    out = capsys.readouterr().out
    assert f"under {target}" in out and "data/samples" not in out
    generated = json.loads((target / "MANIFEST.json").read_text())
    assert generated and all(k.startswith("toy/") for k in generated)
    (target / "toy" / "my_notes.txt").write_text("keep me")
    (target / "mystuff").mkdir()
    (target / "mystuff" / "a.txt").write_text("keep me too")
    stale = target / "toy" / "old_generated.png"  # a file an earlier version generated
    stale.write_bytes(b"stale")
    manifest = {**generated, "toy/old_generated.png": "0" * 64}
    (target / "MANIFEST.json").write_text(json.dumps(manifest))
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    assert (target / "toy" / "my_notes.txt").read_text() == "keep me"
    assert (target / "mystuff" / "a.txt").read_text() == "keep me too"
    assert not stale.exists()  # listed by its own manifest: removed
    again = json.loads((target / "MANIFEST.json").read_text())
    assert again == generated  # the user's files are not hashed into the manifest


def test_make_samples_never_overwrites_a_file_at_a_generated_name(tmp_path, capsys):
    target = tmp_path / "target"
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    manifest = (target / "MANIFEST.json").read_text()
    name = next(iter(json.loads(manifest)))
    (target / name).unlink()
    (target / "MANIFEST.json").write_text("{}")  # the file at that name is now the user's
    (target / name).write_bytes(b"user image")
    capsys.readouterr()
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 2
    err = capsys.readouterr().err
    assert "would overwrite" in err and name in err
    assert (target / name).read_bytes() == b"user image"
