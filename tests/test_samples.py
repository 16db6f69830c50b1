"""The committed samples are what the package's generators make: images pixel for pixel,
JSON numbers to 1e-9, every other file byte for byte."""

import json
import math

import cv2
import numpy as np
import pytest

from agbot_lite.config import samples_dir
from agbot_lite.datasets.samples import MANIFEST_NAME, read_manifest, sha256
from agbot_lite.samples import make_samples, sample_groups


def test_committed_files_match_the_manifest():
    manifest = read_manifest()
    assert manifest, "the manifest lists no files"
    on_disk = {
        p.relative_to(samples_dir()).as_posix()
        for p in samples_dir().rglob("*")
        if p.is_file() and p.name != MANIFEST_NAME and not p.name.startswith(".")
    }
    assert on_disk == set(manifest), "files on disk and in MANIFEST.json differ"
    for name, digest in manifest.items():
        assert sha256(samples_dir() / name) == digest, f"{name} changed since make-samples"


def _same_content(a, b):
    """PNG bytes may differ between zlib builds; compare decoded pixels for images.  JSON
    floats computed through BLAS (a homography) may differ in their last digit between
    processors' kernels (docs/rows.md, "cpu17"): numbers agree to 1e-9, all else exactly."""
    if a.suffix.lower() == ".png":
        return np.array_equal(
            cv2.imread(str(a), cv2.IMREAD_UNCHANGED), cv2.imread(str(b), cv2.IMREAD_UNCHANGED)
        )
    if a.suffix.lower() == ".json":
        return _same_json(json.loads(a.read_text()), json.loads(b.read_text()))
    return a.read_bytes() == b.read_bytes()


def _same_json(x, y) -> bool:
    if isinstance(x, float) or isinstance(y, float):
        return (isinstance(x, int | float) and isinstance(y, int | float)
                and not isinstance(x, bool) and not isinstance(y, bool)
                and math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12))
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(_same_json(x[k], y[k]) for k in x)
    if isinstance(x, list) and isinstance(y, list):
        return len(x) == len(y) and all(_same_json(u, v) for u, v in zip(x, y, strict=True))
    return type(x) is type(y) and x == y


def test_same_json_allows_a_last_digit_and_nothing_more():
    assert _same_json({"h": [-279.070056525467, 1]}, {"h": [-279.070056525466, 1]})
    assert not _same_json({"h": [-279.0700565]}, {"h": [-279.0700575]})  # (3.6e-9 relative)
    assert not _same_json({"h": [1.0]}, {"h": [1.0, 2.0]})
    assert not _same_json({"n": 1}, {"n": True})
    assert not _same_json({"a": "x"}, {"b": "x"})


@pytest.mark.parametrize("group", [g.name for g in sample_groups()])
def test_generator_reproduces_committed_samples(group, tmp_path):
    manifest = make_samples(tmp_path, [group])
    committed = {k: v for k, v in read_manifest().items() if k.split("/")[0] == group}
    assert set(manifest) == set(committed), f"group {group}: regenerated file list differs"
    for name in manifest:
        assert _same_content(tmp_path / name, samples_dir() / name), f"{name} differs"


def test_make_samples_rejects_unknown_groups(tmp_path):
    with pytest.raises(ValueError, match="unknown sample group"):
        make_samples(tmp_path, ["no-such-group"])


@pytest.mark.parametrize("groups", ["weeds", [], ()])
def test_make_samples_names_groups_that_are_not_a_list_of_names(groups, tmp_path):
    """"weeds" read as the groups 'w', 'e', ... ("unknown sample group(s) ['d', 'e', 's',
    'w']"), and [] wrote an empty manifest into a new folder."""
    with pytest.raises(ValueError, match=r"make_samples: groups must be a non-empty list of "
                                         r"group names such as \['weeds'\]"):
        make_samples(tmp_path / "new", groups)
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("groups, twice", [(["toy", "toy"], "'toy'"),
                                           (("weeds", "toy", "weeds", "toy"), "'toy', 'weeds'")])
def test_make_samples_names_a_group_given_twice(groups, twice, tmp_path):
    """["toy", "toy"] (--group toy --group toy) generated the group twice, silently."""
    with pytest.raises(ValueError, match=rf"make_samples: groups names {twice} more than once"):
        make_samples(tmp_path / "new", groups)
    assert not (tmp_path / "new").exists()


def test_make_samples_names_a_group_that_is_not_a_string(tmp_path):
    """[3, "x"] was a TypeError from sorting the unknown names, naming nothing."""
    with pytest.raises(ValueError, match=r"make_samples: groups must be a non-empty list of "
                                         r"group names .* got \[3, 'x'\]"):
        make_samples(tmp_path / "new", [3, "x"])


def test_make_samples_names_a_group_given_twice_on_the_command_line(tmp_path, capsys):
    from agbot_lite.cli import main

    assert main(["make-samples", "--out", str(tmp_path / "new"), "--group", "toy",
                 "--group", "toy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: make_samples: groups names 'toy' "
                                                    "more than once"), err


def test_manifest_is_valid_json_sorted():
    text = (samples_dir() / MANIFEST_NAME).read_text()
    assert list(json.loads(text)) == sorted(json.loads(text))


@pytest.mark.parametrize("parts, error, message", [
    ((), ValueError, r"sample_path needs at least one path component inside the samples "
                     r"folder, such as sample_path\('toy', 'toy_plants.png'\)"),
    # the samples folder itself came back as "a sample"
    (("",), ValueError, r"sample_path: parts\[0\] must name something inside the samples "
                        r"folder \(not empty, '\.', absolute or with '\.\.'\), got ''"),
    # "." is the samples folder itself, or the folder of the part before it
    ((".",), ValueError, r"parts\[0\] must name something inside .* got '\.'"),
    (("toy", "."), ValueError, r"parts\[1\] must name something inside .* got '\.'"),
    (("toy", " "), ValueError, r"parts\[1\] must name something inside .* got ' '"),
    # a file outside the samples folder came back as "a sample", silently
    (("/etc/passwd",), ValueError, r"parts\[0\] must name something .* got '/etc/passwd'"),
    (("..", "samples", "MANIFEST.json"), ValueError, r"parts\[0\] must name .* got '\.\.'"),
    (("toy", "../../README.md"), ValueError, r"parts\[1\] must name .* got '../../README.md'"),
    (("weeds", 3), TypeError, r"sample_path: parts\[1\] must be a str, got 3 \(int\)"),
])
def test_sample_path_names_a_component_that_is_not_a_sample(parts, error, message):
    from agbot_lite.datasets.samples import sample_path

    with pytest.raises(error, match=message):
        sample_path(*parts)


def test_sample_path_takes_files_folders_and_paths():
    from pathlib import Path

    from agbot_lite.datasets.samples import sample_path

    assert sample_path("toy", "toy_plants.png") == samples_dir() / "toy" / "toy_plants.png"
    assert sample_path(Path("toy/toy_plants.png")) == samples_dir() / "toy" / "toy_plants.png"
    assert sample_path("field", "gt").is_dir()
    with pytest.raises(FileNotFoundError, match="sample toy/nothing.png not found"):
        sample_path("toy", "nothing.png")
