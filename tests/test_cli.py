"""The command line: info reports the environment; errors exit non-zero."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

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


def test_info_says_when_the_samples_folder_does_not_exist(tmp_path):
    """With AGBOT_SAMPLES naming nothing, info printed "samples: <path> (0 files)" as if the
    folder were there."""
    missing = tmp_path / "no-samples"
    env = {**os.environ, "AGBOT_SAMPLES": str(missing)}
    result = subprocess.run([sys.executable, "-m", "agbot_lite", "info"], capture_output=True,
                            text=True, timeout=300, env=env)
    assert result.returncode == 0, result.stderr
    assert f"samples: {missing} does not exist" in result.stdout
    assert "make-samples" in result.stdout
    assert not missing.exists()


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
    # (its real hash: with a made-up one it is a file edited since, which is not removed)
    manifest = {**generated, "toy/old_generated.png": hashlib.sha256(b"stale").hexdigest()}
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


def _edit_one_generated_file(tmp_path, capsys, stale=False):
    """A toy samples folder with one listed file edited by hand: (folder, name, manifest)."""
    target = tmp_path / "target"
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    capsys.readouterr()
    manifest = json.loads((target / "MANIFEST.json").read_text())
    name = sorted(manifest)[0]
    if stale:  # listed by the last run, no longer generated: this run would remove it
        name = "toy/old_generated.txt"
        (target / name).write_text("generated once")
        manifest[name] = hashlib.sha256(b"generated once").hexdigest()
        (target / "MANIFEST.json").write_text(json.dumps(manifest))
    (target / name).write_bytes(b"the user's edit")
    return target, name, manifest


@pytest.mark.parametrize("stale", [False, True], ids=["regenerated", "stale"])
def test_make_samples_keeps_a_generated_file_the_user_edited(tmp_path, capsys, stale):
    target, name, manifest = _edit_one_generated_file(tmp_path, capsys, stale)
    before = _tree(target)
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert str(target / name) in err and "changed since make-samples wrote it" in err
    assert "--overwrite" in err
    assert _tree(target) == before  # the edit survives and nothing else moved either
    assert main(["make-samples", "--out", str(target), "--group", "toy", "--overwrite"]) == 0
    if stale:
        assert not (target / name).exists()
    else:
        assert (target / name).read_bytes() != b"the user's edit"
    assert json.loads((target / "MANIFEST.json").read_text()) == {
        k: v for k, v in manifest.items() if k != "toy/old_generated.txt"}


def test_make_samples_overwrite_replaces_a_file_it_did_not_write(tmp_path, capsys):
    target = tmp_path / "target"
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    generated = json.loads((target / "MANIFEST.json").read_text())
    name = sorted(generated)[0]
    (target / "MANIFEST.json").write_text("{}")  # the file at that name is now the user's
    (target / name).write_bytes(b"user file")
    assert main(["make-samples", "--out", str(target), "--group", "toy", "--overwrite"]) == 0
    assert json.loads((target / "MANIFEST.json").read_text()) == generated
    assert hashlib.sha256((target / name).read_bytes()).hexdigest() == generated[name]


def test_make_samples_twice_on_an_untouched_folder_needs_no_flag(tmp_path, capsys):
    target = tmp_path / "target"
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    first = _tree(target)
    assert main(["make-samples", "--out", str(target), "--group", "toy"]) == 0
    assert _tree(target) == first  # what the README's command does on a fresh checkout


# ---------------------------------------------------------------- one error line per bad input
SAMPLE = "data/samples/weeds/ragweed_0.png"


def run_main(argv):
    """(exit code, stderr) of ``main(argv)``, argparse's own exits included."""
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exit_:
            code = exit_.code
    return code, err.getvalue()


def _thesis_values(tmp_path, text):
    (tmp_path / "shared" / "reference").mkdir(parents=True)
    (tmp_path / "shared" / "reference" / "thesis_values.json").write_text(text)
    return str(tmp_path / "shared")


BAD_ARGUMENTS = [
    (["classify", SAMPLE, "--top", "0"], "argument --top: must be at least 1, got 0"),
    (["classify", SAMPLE, "--top", "-1"], "argument --top: must be at least 1, got -1"),
    (["demo", "--ts", "0"], "argument --ts: must be at least 1, got 0"),
    (["demo", "--seed", "-1"], "argument --seed: must be at least 0, got -1"),
    (["demo", "--frames", "1000000000"], "argument --frames: must be at most 600"),
    (["demo", "--ts", "100000"], "argument --ts: must be at most 600, got 100000"),
    (["two-camera-homography", SAMPLE, SAMPLE, "--ransac-threshold", "-1"],
     "argument --ransac-threshold: must be greater than 0, got -1"),
    (["two-camera-homography", SAMPLE, SAMPLE, "--ransac-threshold", "nan"],
     "argument --ransac-threshold: must be a finite number, got 'nan'"),
    (["two-camera-homography", SAMPLE, SAMPLE, "--pattern", "7x"],
     "argument --pattern: must be inner corners like 7x7, got '7x'"),
    (["two-camera-homography", SAMPLE, SAMPLE, "--pattern", "1000000x1000000"],
     "argument --pattern: needs 3 to 100 inner corners each way"),
    # 2x2 passed and failed inside cv2.findChessboardCorners (OpenCV needs 3x3 or more)
    (["two-camera-homography", SAMPLE, SAMPLE, "--pattern", "2x2"],
     "argument --pattern: needs 3 to 100 inner corners each way, got '2x2'"),
    (["crbd-eval", "--images", "data/samples/field", "--tmgem", "/nonexistent"],
     "--tmgem /nonexistent does not exist"),
    (["crbd-eval", "--images", "data/samples/field", "--gt", "/nonexistent"],
     "--gt /nonexistent does not exist"),
    (["crbd-eval", "--images", "data/samples/field", "--jobs", "0"],
     "argument --jobs: must be -1 (every core) or at least 1, got 0"),
    (["crbd-eval", "--images", "data/samples/field", "--seeds", "0"],
     "argument --seeds: must be at least 1, got 0"),
    (["crbd-eval", "--images", "data/samples/field", "--seeds", "100000000"],  # ran for ever
     "argument --seeds: must be at most 100, got 100000000"),
    (["execute-notebooks", "--timeout", "0"], "argument --timeout: must be at least 1"),
    (["weeds-train", "--data", "x", "--out", "m.pt", "--threads", "0"],
     "argument --threads: must be at least 1, got 0"),
    (["weeds-train", "--data", "x", "--out", "m.pt", "--threads", "100000"],  # was a segfault
     "argument --threads: must be at most"),
    (["weeds-train", "--data", "x", "--out", "m.pt", "--seed", "-1"],
     "argument --seed: must be at least 0, got -1"),
    (["weeds-train", "--data", "x", "--out", "m.pt", "--epochs", "0"],
     "argument --epochs: must be at least 1, got 0"),
]


@pytest.mark.parametrize("argv, message", BAD_ARGUMENTS,
                         ids=[" ".join(a) for a, _ in BAD_ARGUMENTS])
def test_bad_argument_is_one_error_line(argv, message):
    code, err = run_main(argv)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert message in err


@pytest.mark.parametrize("command", ["classify", "two-camera-homography"])
def test_a_folder_given_as_an_image_is_named_a_folder(tmp_path, command):
    """A folder was reported as "does not exist", which sends the user looking for a typo."""
    argv = [command, str(tmp_path)] + ([str(tmp_path)] if command != "classify" else [])
    code, err = run_main(argv)
    assert code == 2 and err.count("\n") == 1
    assert f"image {tmp_path} is a folder, not an image file" in err


def test_reproduce_names_a_malformed_thesis_values_file(tmp_path):
    shared = _thesis_values(tmp_path, '{"entropy": {\n  "example_6_5": [1, 2,\n}')
    code, err = run_main(["reproduce", "--shared", shared, "--quiet"])
    path = f"{shared}/reference/thesis_values.json"
    assert code == 2 and err.count("\n") == 1
    assert f"{path}:3:1: not valid JSON" in err


@pytest.mark.parametrize("text, entry", [
    ("{}", "'space_fusion_example_6_7'"),
    ("[1, 2]", "expected a JSON object"),
    ('{"space_fusion_example_6_7": {"distance_sums_d_i": 3}}',
     "'space_fusion_example_6_7.distance_sums_d_i.printed'"),
])
def test_reproduce_names_missing_thesis_values(tmp_path, text, entry):
    shared = _thesis_values(tmp_path, text)
    code, err = run_main(["reproduce", "--shared", shared, "--quiet"])
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert f"{shared}/reference/thesis_values.json" in err and entry in err


def test_execute_notebooks_failure_is_one_line_and_keeps_the_notebook(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell("x = 1"),
                      nbformat.v4.new_code_cell("raise ValueError('broken lesson')")]
    path = tmp_path / "broken.ipynb"
    nbformat.write(notebook, path)
    before = path.read_bytes()
    code, err = run_main(["execute-notebooks", str(path)])
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"error: {path}: cell 1 failed with ValueError: broken lesson")
    assert path.read_bytes() == before


def test_execute_notebooks_prints_nothing_of_the_kernels_log(tmp_path):
    """ipykernel 7 logs "Kernel is running over TCP without encryption ..." on stderr at
    every start: each run printed it, and a failure was that line plus the error line."""
    nbformat = pytest.importorskip("nbformat")
    good, bad = tmp_path / "good.ipynb", tmp_path / "bad.ipynb"
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")]), good)
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 / 0")]), bad)
    result = run_cli("execute-notebooks", str(good), "--timeout", "120")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    result = run_cli("execute-notebooks", str(bad), "--timeout", "120")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith(f"error: {bad}: cell 0 failed with ZeroDivisionError")


def test_execute_notebooks_kernel_imports_this_checkouts_package(tmp_path, monkeypatch):
    # the kernel starts in the notebook's folder: with an environment shared by several
    # checkouts (or a PYTHONPATH pointing elsewhere) it imported another copy of the package
    nbformat = pytest.importorskip("nbformat")
    import agbot_lite

    decoy = tmp_path / "decoy" / "agbot_lite"
    decoy.mkdir(parents=True)
    (decoy / "__init__.py").write_text("")
    monkeypatch.setenv("PYTHONPATH", str(decoy.parent))
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell("import agbot_lite; print(agbot_lite.__file__)")]
    path = tmp_path / "where.ipynb"
    nbformat.write(notebook, path)
    code, err = run_main(["execute-notebooks", str(path)])
    assert code == 0, err
    printed = nbformat.read(path, as_version=4).cells[0].outputs[0]["text"].strip()
    assert printed == str(Path(agbot_lite.__file__).resolve())  # not the decoy
    assert os.environ["PYTHONPATH"] == str(decoy.parent)  # restored


def test_execute_notebooks_checks_every_notebook_before_running_any(tmp_path):
    """A non-JSON notebook was reported without its name ("Notebook does not appear to be
    JSON"), after the notebooks before it had already been rewritten in place."""
    nbformat = pytest.importorskip("nbformat")
    good = tmp_path / "a.ipynb"
    nbformat.write(nbformat.v4.new_notebook(), good)
    before = good.read_bytes()
    broken = tmp_path / "b.ipynb"
    broken.write_text("not json")
    code, err = run_main(["execute-notebooks", str(good), str(broken)])
    assert code == 2 and err.count("\n") == 1, err
    assert f"notebook {broken} is not a readable .ipynb file" in err
    assert good.read_bytes() == before and broken.read_text() == "not json"


def test_unexpected_errors_print_one_line_and_debug_shows_the_traceback(monkeypatch):
    import agbot_lite.commands.info as info

    def broken():
        raise KeyError("boom")

    monkeypatch.setattr(info, "collect_info", broken)
    code, err = run_main(["info"])
    assert code == 2 and err == "error: KeyError: 'boom' (run with --debug for the traceback)\n"
    for argv in (["--debug", "info"], ["info", "--debug"]):
        with pytest.raises(KeyError):
            main(argv)


# ---------------------------------------------------------------- outputs never overwritten
def test_demo_refuses_to_overwrite_results_and_checks_before_work(tmp_path):
    (tmp_path / "ablation.md").write_text("my own table")
    code, err = run_main(["demo", "--frames", "2", "--out", str(tmp_path), "--quiet"])
    assert code == 2 and "already holds ablation.md" in err and "--overwrite" in err
    assert (tmp_path / "ablation.md").read_text() == "my own table"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ablation.md"]


def test_reproduce_refuses_to_overwrite_its_json(tmp_path):
    (tmp_path / "reproduce.json").write_text("mine")
    code, err = run_main(["reproduce", "--only", "ch5", "--out", str(tmp_path), "--quiet"])
    assert code == 2 and "reproduce.json" in err and "--overwrite" in err
    assert (tmp_path / "reproduce.json").read_text() == "mine"


def test_reproduce_refuses_a_repeated_chapter_naming_the_option(tmp_path):
    """``--only ch5 ch5`` printed the library's "reproduce: only must be None or ... or
    None" (the option not named) after creating --out; now one line names --only and the
    chapter, before anything is written."""
    out = tmp_path / "new"
    code, err = run_main(["reproduce", "--only", "ch5", "ch6", "ch5", "--out", str(out),
                          "--quiet"])
    assert code == 2
    assert err == "error: --only ch5 given more than once; give each chapter once\n"
    assert not out.exists()


def test_two_camera_json_is_checked_before_work(tmp_path):
    mine = tmp_path / "h.json"
    mine.write_text("mine")
    code, err = run_main(["two-camera-homography", SAMPLE, SAMPLE, "--json", str(mine)])
    assert code == 2 and f"--json {mine} already exists" in err
    assert mine.read_text() == "mine"
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    code, err = run_main(["two-camera-homography", SAMPLE, SAMPLE, "--json",
                          str(blocker / "sub" / "h.json")])
    assert code == 2 and f"{blocker} is a file, not a folder" in err


def test_two_camera_tiny_image_and_degenerate_threshold_are_one_clear_line(tmp_path):
    """A 1x1 image printed "error: error: OpenCV ... adaptiveThreshold"; --ransac-threshold
    1e6 gave "H is singular", naming neither the estimator nor the option."""
    import cv2
    import numpy as np

    pair = ["data/samples/two-camera/left.png", "data/samples/two-camera/right.png"]
    for side in (1, 3):
        tiny = tmp_path / f"tiny{side}.png"
        cv2.imwrite(str(tiny), np.zeros((side, side, 3), np.uint8))
        code, err = run_main(["two-camera-homography", str(tiny), pair[1]])
        assert code == 2 and err.count("\n") == 1, err
        assert err.startswith(f"error: left image is too small for checkerboard detection: "
                              f"{side}x{side} px"), err
    code, err = run_main(["two-camera-homography", *pair, "--ransac-threshold", "1e6"])
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("error: PROSAC (prosac) returned a singular homography with "
                          "--ransac-threshold 1e+06"), err
    assert "use a smaller --ransac-threshold" in err


def test_info_says_when_a_data_variable_names_a_file(tmp_path, monkeypatch, capsys):
    # AGBOT_SHARED pointing at a file used to read as "not set"
    from agbot_lite.commands.info import _not_found

    a_file = tmp_path / "shared.txt"
    a_file.write_text("x")
    monkeypatch.setenv("AGBOT_SHARED", str(a_file))
    expected = f"not found: AGBOT_SHARED={a_file} names a file, not a folder"
    assert _not_found("AGBOT_SHARED") == expected
    monkeypatch.setenv("AGBOT_CRBD", str(tmp_path / "missing"))
    assert "names nothing, not a folder" in _not_found("AGBOT_CRBD")
    monkeypatch.delenv("AGBOT_CRBD")
    assert _not_found("AGBOT_CRBD") == "not found (optional; set AGBOT_CRBD)"
    assert main(["info"]) == 0
    assert f"AGBOT_SHARED={a_file} names a file" in capsys.readouterr().out


def test_info_reports_padded_variables_and_a_samples_file_instead_of_failing(
        tmp_path, monkeypatch, capsys):
    """' /data/shared' read as "not set"; AGBOT_SAMPLES naming a file reported 0 samples."""
    from agbot_lite.commands.info import _not_found

    monkeypatch.setenv("AGBOT_CRBD", f"{tmp_path} ")
    assert _not_found("AGBOT_CRBD") == (f"not found: AGBOT_CRBD={str(tmp_path) + ' '!r} has "
                                        f"leading or trailing whitespace and names nothing")
    (tmp_path / "samples.txt").write_text("x")
    monkeypatch.setenv("AGBOT_SAMPLES", str(tmp_path / "samples.txt"))
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "has leading or trailing whitespace" in out
    assert "samples: NOT USABLE: environment variable AGBOT_SAMPLES=" in out
    assert main(["info", "--json"]) == 0
    samples = json.loads(capsys.readouterr().out)["samples"]
    assert samples["path"] is None and "names a file, not a folder" in samples["error"]
    # a command that needs the samples ends in one error line naming the variable
    code, err = run_main(["make-samples", "--group", "toy"])
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("error: environment variable AGBOT_SAMPLES="), err


def test_classify_says_so_when_top_asks_for_more_classes_than_the_model_has(monkeypatch, capsys):
    # a two-class weed model and --top 9 printed two lines without a word
    import agbot_lite.commands.classify as command

    asked = []

    def two_classes(image, model, top):
        asked.append(top)
        return [("grass", 0.7), ("broadleaf", 0.3)][:top]

    monkeypatch.setattr(command, "classify", two_classes)
    assert main(["classify", "leaf.png", "--top", "9"]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 2 and asked == [9]
    assert err.strip() == "note: --top 9: the model has only 2 classes; all are listed"
    assert main(["classify", "leaf.png"]) == 0  # the default 5: no note
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 2 and err == "" and asked == [9, 5]
    assert main(["classify", "leaf.png", "--top", "1"]) == 0
    out, err = capsys.readouterr()
    assert out.split()[-1] == "grass" and err == ""
