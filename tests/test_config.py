"""Notebook conventions: seeding, fast mode, static widgets, paths."""

import random
import re

import numpy as np
import pytest

from agbot_lite import config


def test_seed_everything_makes_runs_repeatable():
    rng_a = config.seed_everything(7)
    draws_a = (
        random.random(),
        np.random.rand(),  # noqa: NPY002
        rng_a.normal(),
    )
    rng_b = config.seed_everything(7)
    draws_b = (
        random.random(),
        np.random.rand(),  # noqa: NPY002
        rng_b.normal(),
    )
    assert draws_a == draws_b
    config.seed_everything(8)
    assert random.random() != draws_a[0]


def test_seed_everything_seeds_torch_when_asked():
    torch = pytest.importorskip("torch")
    config.seed_everything(3, torch=True)
    a = torch.rand(3)
    config.seed_everything(3, torch=True)
    assert torch.equal(a, torch.rand(3))


@pytest.mark.parametrize("bad", [-1, 1.5, "0", True])  # True was the seed 1
def test_seed_everything_rejects_bad_seeds(bad):
    with pytest.raises(ValueError, match="seed"):
        config.seed_everything(bad)


@pytest.mark.parametrize("bad", ["no", "False", 0, 1, 0.0, []])
def test_seed_everything_torch_must_be_a_bool_or_none(bad):
    """torch="no" is truthy: it imported and seeded torch, the opposite of what it said."""
    with pytest.raises(TypeError, match=r"torch must be True, False or None .* got "
                                        + re.escape(repr(bad))):
        config.seed_everything(1, torch=bad)
    for good in (False, None, np.bool_(False)):
        assert config.seed_everything(1, torch=good).integers(10) == \
            np.random.default_rng(1).integers(10)


def test_fast_mode_and_pick(monkeypatch):
    monkeypatch.setenv("AGBOT_FAST", "1")
    assert config.fast_mode() and config.pick(full=100, fast=5) == 5
    monkeypatch.setenv("AGBOT_FAST", "0")
    assert not config.fast_mode() and config.pick(full=100, fast=5) == 100
    monkeypatch.setenv("AGBOT_FAST", "maybe")
    with pytest.raises(ValueError, match="AGBOT_FAST"):
        config.fast_mode()


def test_static_widgets_follow_fast_mode_unless_set(monkeypatch):
    monkeypatch.delenv("AGBOT_STATIC_WIDGETS", raising=False)
    monkeypatch.setenv("AGBOT_FAST", "1")
    assert config.static_widgets()
    monkeypatch.setenv("AGBOT_STATIC_WIDGETS", "0")
    assert not config.static_widgets()


def test_paths_point_into_the_repository(monkeypatch, tmp_path):
    assert (config.repo_root() / "agbot_lite" / "config.py").is_file()
    assert config.samples_dir() == config.repo_root() / "data" / "samples"
    monkeypatch.setenv("AGBOT_SAMPLES", str(tmp_path))
    assert config.samples_dir() == tmp_path.resolve()


def test_shared_dir_honours_override(monkeypatch, tmp_path):
    monkeypatch.setenv("AGBOT_SHARED", str(tmp_path))
    assert config.shared_dir() == tmp_path.resolve()
    (tmp_path / "data" / "crbd-dev").mkdir(parents=True)
    monkeypatch.delenv("AGBOT_CRBD", raising=False)
    assert config.crbd_dir() == tmp_path.resolve() / "data" / "crbd-dev"
    monkeypatch.setenv("AGBOT_SHARED", str(tmp_path / "absent"))
    assert config.shared_dir() is None and config.crbd_dir() is None


@pytest.mark.parametrize("variable, read", [("AGBOT_SHARED", config.shared_dir),
                                             ("AGBOT_CRBD", config.crbd_dir)])
def test_a_folder_variable_naming_a_file_is_an_error(variable, read, monkeypatch, tmp_path):
    """A file was read as "no data on this machine", silently."""
    (tmp_path / "notes.txt").write_text("x")
    monkeypatch.setenv(variable, str(tmp_path / "notes.txt"))
    with pytest.raises(ValueError, match=f"{variable}=.*notes.txt' names a file, not a folder"):
        read()
    monkeypatch.setenv(variable, str(tmp_path / "absent"))  # nothing there: no data
    assert read() is None
    monkeypatch.setenv(variable, str(tmp_path))
    assert read() == tmp_path.resolve()


def _cache_dir():
    from agbot_lite.synth.weeds import cache_dir

    return cache_dir()


FOLDER_VARIABLES = [("AGBOT_SHARED", config.shared_dir), ("AGBOT_CRBD", config.crbd_dir),
                    ("AGBOT_SAMPLES", config.samples_dir), ("AGBOT_CACHE", _cache_dir)]


@pytest.mark.parametrize("variable, read", FOLDER_VARIABLES)
def test_a_whitespace_padded_folder_variable_is_an_error(variable, read, monkeypatch, tmp_path):
    """' /data/shared' (a stray space in a shell or .env line) read as "no data here", and
    AGBOT_CACHE created a folder named with the space, silently."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(variable, f" {tmp_path} ")
    with pytest.raises(ValueError, match=rf"environment variable {variable}=' .*' has leading "
                                         rf"or trailing whitespace and names nothing \('.*' "
                                         rf"exists\): remove the spaces"):
        read()
    for blank in ("  ", "\t"):
        monkeypatch.setenv(variable, blank)
        message = re.escape(f"{variable}={blank!r} has leading or trailing")
        with pytest.raises(ValueError, match=message):
            read()
    (tmp_path / "odd ").mkdir()  # a padded name that exists is a real (if odd) folder
    monkeypatch.setenv(variable, str(tmp_path / "odd "))
    assert read() == tmp_path.resolve() / "odd "
    monkeypatch.setenv(variable, str(tmp_path))
    assert read() == tmp_path.resolve()


@pytest.mark.parametrize("variable, read", FOLDER_VARIABLES)
def test_a_relative_folder_variable_is_taken_from_the_working_directory(variable, read,
                                                                        monkeypatch, tmp_path):
    """As documented in agbot_lite.config: resolved against the current directory."""
    (tmp_path / "here" / "data").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "here")
    monkeypatch.setenv(variable, "data")
    assert read() == (tmp_path / "here" / "data").resolve()
    monkeypatch.setenv(variable, "../here/./data")
    assert read() == (tmp_path / "here" / "data").resolve()


@pytest.mark.parametrize("variable, read", [("AGBOT_SAMPLES", config.samples_dir),
                                             ("AGBOT_CACHE", _cache_dir)])
def test_samples_and_cache_variables_naming_a_file_are_an_error(variable, read, monkeypatch,
                                                                tmp_path):
    """AGBOT_SAMPLES naming a file failed later as "sample ... not found in notes.txt"."""
    (tmp_path / "notes.txt").write_text("x")
    monkeypatch.setenv(variable, str(tmp_path / "notes.txt"))
    with pytest.raises(ValueError, match=f"{variable}=.*notes.txt' names a file, not a folder"):
        read()
    monkeypatch.setenv(variable, str(tmp_path / "new"))  # not there yet: it is created later
    assert read() == tmp_path.resolve() / "new"


def test_require_shared_names_what_is_missing(monkeypatch, tmp_path):
    from agbot_lite.datasets.shared import SharedDataMissing, require_shared

    monkeypatch.setenv("AGBOT_SHARED", str(tmp_path))
    with pytest.raises(SharedDataMissing, match="nothing.txt"):
        require_shared("nothing.txt")


@pytest.mark.parametrize("parts, error, message", [
    ((), ValueError, r"require_shared needs at least one path component inside the shared "
                     r"folder, such as require_shared\('reference', 'thesis_values.json'\)"),
    (("",), ValueError, r"require_shared: parts\[0\] must name something inside the shared "
                        r"folder \(not empty, '\.', absolute or with '\.\.'\), got ''"),
    (("reference", "."), ValueError, r"parts\[1\] must name something .* got '\.'"),
    (("/etc/passwd",), ValueError, r"parts\[0\] must name something .* got '/etc/passwd'"),
    (("reference", ".."), ValueError, r"parts\[1\] must name something .* got '\.\.'"),
    (("reference", None), TypeError, r"require_shared: parts\[1\] must be a str, got None"),
])
def test_require_shared_names_a_component_outside_the_shared_folder(parts, error, message,
                                                                    monkeypatch, tmp_path):
    """() and "" returned the shared folder itself, "/etc/passwd" a file outside it."""
    from agbot_lite.datasets.shared import require_shared

    (tmp_path / "reference").mkdir()
    (tmp_path / "reference" / "values.json").write_text("{}")
    monkeypatch.setenv("AGBOT_SHARED", str(tmp_path))
    with pytest.raises(error, match=message):
        require_shared(*parts)
    assert require_shared("reference", "values.json") == tmp_path.resolve() / "reference" / \
        "values.json"
