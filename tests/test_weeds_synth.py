"""Synthetic weeds and the image-folder loader (no torch needed)."""

from __future__ import annotations

import itertools
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pytest

from agbot_lite.datasets.image_folder import load_image_folder, load_splits, resize_square
from agbot_lite.synth.weeds import (
    SPECIES,
    RenderParams,
    make_weed_dataset,
    render_batch,
    render_scene,
    render_sequence,
    render_weed,
    write_weed_dataset,
)


def test_render_is_deterministic_and_labelled():
    a = render_weed("ragweed", 96, seed=3)
    b = render_weed("ragweed", 96, seed=3)
    c = render_weed("ragweed", 96, seed=4)
    assert a.image.shape == (96, 96, 3) and a.image.dtype == np.uint8
    assert np.array_equal(a.image, b.image)
    assert not np.array_equal(a.image, c.image)
    assert a.mask.any() and a.box is not None
    x0, y0, x1, y1 = a.box
    ys, xs = np.nonzero(a.mask)
    assert (x0, y0, x1, y1) == (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)


def test_ragweed_leaves_are_opposite_and_others_alternate():
    # opposite pairs: ragweed leaf count is even; pigweed/cocklebur are not constrained to pairs
    counts = {s: [render_weed(s, 96, seed=k).meta["n_leaves"] for k in range(20)] for s in SPECIES}
    assert all(n % 2 == 0 for n in counts["ragweed"])
    assert any(n % 2 == 1 for n in counts["pigweed"] + counts["cocklebur"])


def test_background_has_no_plant_mask():
    w = render_weed("background", 64, seed=0)
    assert not w.mask.any() and w.box is None


def test_leaf_colours_overlap_between_species():
    # colour alone must not decide: mean leaf green of the species overlaps strongly
    means = {}
    for s in SPECIES:
        vals = []
        for k in range(15):
            w = render_weed(s, 96, seed=k)
            vals.append(w.image[w.mask].mean(0))
        means[s] = np.array(vals)
    g = {s: (m[:, 1].min(), m[:, 1].max()) for s, m in means.items()}
    lo = max(v[0] for v in g.values())
    hi = min(v[1] for v in g.values())
    assert hi - lo > 20  # a shared range of green levels


def test_bad_render_arguments():
    with pytest.raises(ValueError, match="unknown species"):
        render_weed("dandelion")
    with pytest.raises(ValueError, match="at least 32"):
        render_weed("pigweed", size=10)
    with pytest.raises(ValueError, match="one non-negative count"):
        make_weed_dataset((1, 2))


def test_dataset_balanced_and_fast_enough_to_be_vectorised_drawing():
    d = make_weed_dataset(4, 64, seed=1)
    assert d.images.shape == (12, 64, 64, 3)
    assert np.bincount(d.labels).tolist() == [4, 4, 4]


def test_scene_boxes_cover_plants():
    s = render_scene(("ragweed", "pigweed"), 160, 320, 40, seed=2)
    assert len(s.boxes) == 2 and s.labels == ("ragweed", "pigweed")
    assert (s.boxes[:, 2] > s.boxes[:, 0]).all()
    assert s.boxes[0, 0] < s.boxes[1, 0]  # left to right as placed


def test_sequence_scenarios():
    q = render_sequence(6, 64, seed=0)
    assert q.frames.shape == (24, 64, 64, 3)
    pig, rag, cock = (SPECIES.index(n) for n in ("pigweed", "ragweed", "cocklebur"))
    one = q.scenario == "one weed"
    assert (q.visible[one, pig] > 0).all() and (q.visible[one, rag] == 0).all()
    two = q.scenario == "two weeds"
    assert (q.visible[two][:, [pig, rag]] > 0).any(0).all()
    leave = q.visible[q.scenario == "weed leaving view", cock]
    assert leave[0] > 0.05 and leave[-1] < 0.2 * leave[0]
    occl = q.visible[q.scenario == "partial occlusion", rag]
    assert occl[-1] < occl[0]


def test_write_and_load_folder(tmp_path):
    root = write_weed_dataset(tmp_path / "ds", sizes={"train": 3, "val": 1, "test": 2}, size=48)
    splits = load_splits(root, size=48)
    assert splits["train"].class_names == SPECIES
    assert len(splits["train"]) == 9 and len(splits["test"]) == 6
    # disjoint splits: no identical image in train and test
    tr = {im.tobytes() for im in splits["train"].images}
    assert not any(im.tobytes() in tr for im in splits["test"].images)
    # the reloaded pixels are exactly what was rendered (PNG is lossless); the train split is
    # rendered with seed 0 * 1000 + 1
    rendered = make_weed_dataset(3, 48, 1)
    for c in range(len(SPECIES)):
        np.testing.assert_array_equal(splits["train"].images[splits["train"].labels == c],
                                      rendered.images[rendered.labels == c])
    # a second call with the same arguments reuses the folder instead of rendering again
    stamp = (root / ".complete").stat().st_mtime_ns
    first_png = next((root / "train").rglob("*.png"))
    first_png.write_bytes(b"sentinel")
    again = write_weed_dataset(tmp_path / "ds", sizes={"train": 3, "val": 1, "test": 2}, size=48)
    assert again == root and (root / ".complete").stat().st_mtime_ns == stamp
    assert first_png.read_bytes() == b"sentinel"


def test_load_splits_refuses_a_later_split_with_another_class_folder(tmp_path):
    """A class folder only the test split has would be dropped without a word (labels come
    from the first split): it is an error naming the split and the folder; a missing one too."""
    root = write_weed_dataset(tmp_path / "ds", sizes={"train": 2, "val": 1, "test": 1}, size=48)
    shutil.copytree(root / "test" / SPECIES[0], root / "test" / "thistle")
    with pytest.raises(ValueError, match=r"split 'test'.*\['thistle'\].*'train' lacks"):
        load_splits(root, size=48)
    shutil.rmtree(root / "test" / "thistle")
    assert load_splits(root, size=48)["test"].class_names == SPECIES
    shutil.rmtree(root / "val" / SPECIES[1])
    with pytest.raises(ValueError, match="lacks the class folder"):
        load_splits(root, size=48)


def test_concurrent_writers_of_one_folder_leave_whole_images(tmp_path):
    """Two writers filling the same folder at once (parallel notebooks sharing the cache):
    every image is complete and right, and no partial file is left behind."""
    sizes = {"train": 4, "val": 1, "test": 1}
    with ThreadPoolExecutor(2) as pool:
        roots = list(
            pool.map(lambda _: write_weed_dataset(tmp_path / "ds", sizes=sizes, size=48), range(2))
        )
    assert roots[0] == roots[1]
    assert not [p for p in roots[0].rglob("*") if p.name.endswith(".part")]
    rendered = make_weed_dataset(4, 48, 1)
    train = load_splits(roots[0], size=48)["train"]
    for c in range(len(SPECIES)):
        np.testing.assert_array_equal(
            train.images[train.labels == c], rendered.images[rendered.labels == c]
        )


def _other_writer_between_queries(monkeypatch, root, steps, before):
    """Run ``steps[k]`` (another writer's actions) just before this process's
    ``before[k]``-th file-system query of a path under ``root``: a chosen interleaving."""
    pending = sorted(zip(before, range(len(steps)), strict=True))
    count = [0]

    def wrap(real):
        def query(self, *args, **kwargs):
            if self == root or root in self.parents:
                while pending and pending[0][0] <= count[0]:
                    steps[pending.pop(0)[1]]()
                count[0] += 1
            return real(self, *args, **kwargs)
        return query

    for name in ("exists", "is_dir", "is_file", "iterdir", "read_text"):
        monkeypatch.setattr(Path, name, wrap(getattr(Path, name)))


@pytest.mark.parametrize("phase", ["starts", "finishes"])
def test_a_writer_starting_or_finishing_meanwhile_never_makes_the_folder_foreign(
        tmp_path, monkeypatch, phase):
    """The "somebody else's folder" test of a given root must hold at every instant of a
    concurrent writer's start (mkdir, then ``.writing``) and finish (``.complete``, then
    ``.writing`` removed).  It tested ``.complete``, ``.writing`` and "any file" one after
    the other, so a writer acting in between made it raise (a race the two-writer test above
    could lose).  Here the other writer's two steps come before every pair of our queries."""
    sizes = {"train": 1, "val": 1, "test": 1}
    for i, j in itertools.combinations_with_replacement(range(9), 2):
        root = tmp_path / f"ds-{phase}-{i}-{j}"
        if phase == "starts":
            steps = [lambda r=root: r.mkdir(exist_ok=True),
                     lambda r=root: (r / ".writing").write_text("the other writer")]
        else:  # an unfinished folder of the other writer, which then completes it
            (root / "train" / SPECIES[0]).mkdir(parents=True)
            (root / ".writing").write_text("the other writer")
            (root / "train" / SPECIES[0] / "0000.png").write_bytes(b"png")
            steps = [lambda r=root: (r / ".complete").write_text("the other writer"),
                     lambda r=root: (r / ".writing").unlink()]
        with monkeypatch.context() as patch:
            _other_writer_between_queries(patch, root, steps, (i, j))
            assert write_weed_dataset(root, sizes=sizes, size=32) == root, (i, j)
        assert len(load_splits(root, size=32)["train"]) == len(SPECIES)


def test_progress_bar_counts_rendered_images_and_stays_quiet_on_a_cache_hit(tmp_path, capsys):
    """``progress=True`` reports every rendered image (3 splits x 3 classes here) on
    stderr; a second call finds the complete cache and renders, so reports, nothing."""
    sizes = {"train": 2, "val": 1, "test": 1}
    write_weed_dataset(tmp_path / "ds", sizes=sizes, size=32, progress=True)
    err = capsys.readouterr().err
    assert "rendering weeds" in err and f"{4 * len(SPECIES)}/{4 * len(SPECIES)}" in err
    write_weed_dataset(tmp_path / "ds", sizes=sizes, size=32, progress=True)
    assert "rendering weeds" not in capsys.readouterr().err


def test_loader_skips_corrupt_and_rejects_empty(tmp_path):
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        img = np.full((20, 30, 3), 100, np.uint8)
        cv2.imwrite(str(tmp_path / name / "ok.png"), img)
    (tmp_path / "a" / "broken.jpg").write_bytes(b"not an image at all")
    with pytest.warns(UserWarning, match="broken.jpg"):
        data = load_image_folder(tmp_path, size=16)
    assert data.images.shape == (2, 16, 16, 3) and data.class_names == ("a", "b")
    assert [p.name for p in data.skipped] == ["broken.jpg"]
    (tmp_path / "c").mkdir()
    with pytest.raises(ValueError, match="no readable image"), pytest.warns(UserWarning):
        load_image_folder(tmp_path)
    with pytest.raises(FileNotFoundError):
        load_image_folder(tmp_path / "nope")


def test_loader_checks_size_and_class_names_and_skips_image_named_folders(tmp_path):
    """size=0 reached cv2.resize as an OpenCV assertion; a folder named "x.png" inside a
    class folder was opened as an image (IsADirectoryError); ("a", "a") loaded one folder
    under two labels."""
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        cv2.imwrite(str(tmp_path / name / "ok.png"), np.full((20, 30, 3), 100, np.uint8))
    (tmp_path / "a" / "x.png").mkdir()
    for size in (0, -1, 2.5):
        with pytest.raises(ValueError, match="size must be an integer >= 1"):
            load_image_folder(tmp_path, size=size)
    with pytest.raises(ValueError, match=r"class_names repeat \['a'\]"):
        load_image_folder(tmp_path, class_names=("a", "a"))
    data = load_image_folder(tmp_path, size=8)
    assert data.images.shape == (2, 8, 8, 3) and not data.skipped


@pytest.mark.parametrize("size", [0, -1, 8.0, True, "8", None])
def test_resize_square_names_a_bad_size(size):
    """resize_square (also used by classify --model) gave OpenCV's 'inv_scale_x > 0'
    assertion for 0 and "Can't parse 'dsize'" for 8.0; True made a 1x1 patch."""
    with pytest.raises(ValueError, match=r"size must be an integer >= 1 px, got"):
        resize_square(np.zeros((5, 7, 3), np.uint8), size)
    with pytest.raises(ValueError, match=r"image must be a non-empty"):
        resize_square(np.zeros((0, 7, 3), np.uint8), 8)
    assert resize_square(np.zeros((5, 7, 3), np.uint8), np.int64(8)).shape == (8, 8, 3)


def test_synth_module_does_not_import_torch():
    # light modules must stay light (torch only inside agbot_lite.weeds modules)
    import subprocess

    code = (
        "import sys, agbot_lite.synth.weeds, agbot_lite.datasets.image_folder, agbot_lite.weeds;"
        "print('torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_scene_windows_balanced_and_background_avoids_plants():
    from agbot_lite.synth.weeds import BACKGROUND, scene_windows

    d = scene_windows(3, window=48, seed=0, negatives_per_scene=2)
    assert d.class_names == SPECIES + (BACKGROUND,)
    assert np.bincount(d.labels).tolist() == [3, 3, 3, 6]
    assert d.images.shape[1:] == (48, 48, 3)
    green = (d.images[..., 1].astype(int) - d.images[..., 0] > 30).mean((1, 2))
    bg = d.labels == 3
    assert green[~bg].mean() > 3 * green[bg].mean()  # species windows are centred on leaves


@pytest.mark.parametrize("text, message", [
    ("", "not a sequence-probabilities CSV"),              # was an IndexError
    ("hello\nworld\n", "not a sequence-probabilities CSV"),
    ("frame,scenario,p_a,p_b,visible_a,visible_b\n0,x,0.1\n", ":2: 3 fields, expected 6"),
    ("frame,scenario,p_a,p_b,visible_a,visible_b\n0,x,nan,0.9,1,0\n", ":2: values must be finite"),
    ("frame,scenario,p_a,p_b,visible_a,visible_b\nzero,x,0.1,0.9,1,0\n", ":2: invalid literal"),
])
def test_sequence_probabilities_csv_is_checked(tmp_path, text, message):
    """A short row came back as a (T, 1) probability array for two classes, silently."""
    from agbot_lite.weeds.video import read_sequence_probabilities

    path = tmp_path / "probs.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as error:
        read_sequence_probabilities(path)
    assert str(path) in str(error.value)
    path.write_text("frame,scenario,p_a,p_b,visible_a,visible_b\n0,x,0.1,0.9,1,0\n"
                    "1,x,0.3,0.7,0,1\n")
    good = read_sequence_probabilities(path)
    assert good["probs"].tolist() == [[0.1, 0.9], [0.3, 0.7]] and good["class_names"] == ("a", "b")


def test_scene_refuses_a_nan_plant_size():
    """plant_size=NaN drew a scene without any plant, silently."""
    from agbot_lite.synth.weeds import render_scene

    for bad in (float("nan"), 0.0, -5.0):
        with pytest.raises(ValueError, match="plant_size"):
            render_scene(plant_size=bad)


@pytest.mark.parametrize("kw", [{"height": 0}, {"width": 2.5}, {"occluders": -1}])
def test_scene_checks_its_size_and_occluders(kw):
    """A 0 or 2.5 px scene failed inside cv2.resize; occluders=-1 drew none, silently."""
    from agbot_lite.synth.weeds import render_scene

    with pytest.raises(ValueError, match=next(iter(kw))):
        render_scene(**kw)


@pytest.mark.parametrize("kw", [{"size": 0}, {"size": 2.5}, {"frames_per_scenario": 0}])
def test_sequence_checks_its_size(kw):
    from agbot_lite.synth.weeds import render_sequence

    with pytest.raises(ValueError, match=next(iter(kw))):
        render_sequence(**kw)


@pytest.mark.parametrize("kw", [{"stage": (float("nan"), 1.0)}, {"scale": (1.2, 0.8)},
                                {"scale": (-1.0, 1.0)}, {"noise": float("nan")},
                                {"shadow": 1.5}, {"offset": -0.1}])
def test_render_params_are_checked(kw):
    """NaN ranges were sampled as NaN shapes/colours; a probability of 1.5 meant 'always'."""
    from agbot_lite.synth.weeds import RenderParams

    with pytest.raises(ValueError, match=next(iter(kw))):
        RenderParams(**kw)


def test_write_weed_dataset_never_overwrites_a_folder_it_did_not_write(tmp_path):
    """Somebody's photos in the folder (0000.png is a name this function writes) are left
    alone: one clear error naming the folder; a file instead of a folder too; a size that
    is not an integer is refused before anything is written."""
    theirs = tmp_path / "photos" / "train" / SPECIES[0]
    theirs.mkdir(parents=True)
    (theirs / "0000.png").write_bytes(b"their photo")
    with pytest.raises(ValueError, match=r"photos holds files write_weed_dataset did not write"):
        write_weed_dataset(tmp_path / "photos", sizes={"train": 1, "val": 1, "test": 1}, size=32)
    assert (theirs / "0000.png").read_bytes() == b"their photo"
    (tmp_path / "a-file").write_text("x")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        write_weed_dataset(tmp_path / "a-file", sizes={"train": 1, "val": 1, "test": 1}, size=32)
    for size in (2.5, True, 16):
        with pytest.raises(ValueError, match="size must be an integer of at least 32"):
            write_weed_dataset(tmp_path / "new", sizes={"train": 1, "val": 1, "test": 1}, size=size)
        with pytest.raises(ValueError, match="size must be an integer of at least 32"):
            make_weed_dataset(1, size, 0)
    # a split of 0 images was refused by make_weed_dataset, naming n_per_class, after the
    # folder and its marker were made
    for sizes, match in [({"train": 1, "val": 0, "test": 1}, r"sizes\['val'\] \(images per "
                          r"class of the val split\) must be an integer >= 1, got 0"),
                         ({"train": 2.5}, r"sizes\['train'\] .* got 2.5"),
                         ({"train": 1, "../up": 1}, "sizes keys must be split folder names"),
                         ({}, "sizes must be a non-empty dict"),
                         ([("train", 1)], "sizes must be a non-empty dict")]:
        with pytest.raises(ValueError, match=f"write_weed_dataset: {match}"):
            write_weed_dataset(tmp_path / "new", sizes=sizes, size=32)
    assert not (tmp_path / "new").exists()
    # its own half-written folder (the marker is there) is filled in, and the marker goes
    root = write_weed_dataset(tmp_path / "ours", sizes={"train": 1, "val": 1, "test": 1}, size=32)
    (root / ".complete").unlink()
    (root / ".writing").write_text("an interrupted run")
    write_weed_dataset(root, sizes={"train": 1, "val": 1, "test": 1}, size=32)
    assert (root / ".complete").exists() and not (root / ".writing").exists()


def test_write_weed_dataset_rewriting_a_folder_removes_the_earlier_runs_images(tmp_path):
    """Writing the same folder again with fewer images and classes left the earlier run's
    images beside the new ones (train/ held 4 cocklebur images of a 2-class dataset): a
    loader read both mixed.  The images the earlier run wrote go, a file it did not write
    stays; an interrupted earlier run (only ``.writing``) is cleaned up the same way."""
    root = write_weed_dataset(tmp_path / "ds", sizes={"train": 4, "val": 1, "test": 1}, size=32)
    (root / "train" / SPECIES[0] / "notes.txt").write_text("mine")
    two = ("ragweed", "pigweed")
    write_weed_dataset(root, sizes={"train": 1, "val": 1, "test": 1}, size=32, classes=two)
    assert sorted(p.name for p in (root / "train" / "ragweed").iterdir()) == ["0000.png"]
    assert sorted(p.name for p in (root / "train" / SPECIES[0]).iterdir()) == ["notes.txt"]
    assert not (root / "val" / SPECIES[0]).exists() and not (root / ".writing").exists()
    assert len(list(root.rglob("*.png"))) == 3 * len(two)
    # an interrupted run with other settings: its marker names what it had written
    first = (root / ".complete").read_text()
    write_weed_dataset(root, sizes={"train": 3, "val": 1, "test": 1}, size=32)
    (root / ".complete").rename(root / ".writing")
    write_weed_dataset(root, sizes={"train": 1, "val": 1, "test": 1}, size=32, classes=two)
    assert (root / ".complete").read_text() == first and not (root / ".writing").exists()
    assert len(list(root.rglob("*.png"))) == 3 * len(two)


def test_render_weed_stage_must_lie_in_0_1_as_documented():
    """stage=-5 drew a "ragweed" image with no plant, 50 filled it with 242 leaves, and
    RenderParams(stage=(5, 9)) was taken: one error naming stage; the ends still draw."""
    for stage in (-5.0, 50.0, 1.01):
        with pytest.raises(ValueError, match=r"render_weed: stage must be a number in \[0, 1\]"):
            render_weed("ragweed", 32, 0, stage=stage)
    for stage in ((5, 9), (-0.1, 0.5), (0.5, 1.5)):
        with pytest.raises(ValueError, match=r"RenderParams: stage must be a range within"):
            RenderParams(stage=stage)
    assert render_weed("ragweed", 32, 0, stage=0).box is not None
    assert render_weed("ragweed", 32, 0, RenderParams(stage=(1, 1))).meta["n_leaves"] > 2


def test_make_weed_dataset_counts_accept_numpy_integers_and_refuse_the_rest_by_name():
    """np.int64(2) failed as "'numpy.int64' object is not iterable", 2.0 the same, classes=()
    as "min() arg is an empty sequence", and all-zero counts gave an empty dataset."""
    assert len(make_weed_dataset(np.int64(2), 32).labels) == 2 * len(SPECIES)
    assert len(make_weed_dataset((0, np.int32(1), 2), 32).labels) == 3
    for bad in (2.0, 0, (0, 0, 0), (1, 2), (1, 2.0, 1), -1, True):
        with pytest.raises(ValueError, match=r"make_weed_dataset: n_per_class must be .*"
                           r"one non-negative count"):
            make_weed_dataset(bad, 32)
    for classes in ((), "ragweed"):
        with pytest.raises(ValueError, match="make_weed_dataset: classes must be a non-empty"):
            make_weed_dataset(1, 32, 0, classes)


@pytest.mark.parametrize("seed", [True, 2.5, -1, float("nan")])
@pytest.mark.parametrize("render", [
    lambda seed: render_weed("ragweed", 32, seed=seed),
    lambda seed: render_batch(["ragweed"], 32, seed=seed),
    lambda seed: make_weed_dataset(1, 32, seed=seed),
])
def test_weed_renderers_name_a_bad_seed(render, seed):
    """True rendered seed 1 silently; 2.5 and NaN were numpy's "SeedSequence expects int or
    sequence of ints", -1 its "expected non-negative integer", none naming the seed."""
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, inf\)"):
        render(seed)


def test_render_weed_corn_and_render_batch_labels_are_checked():
    """corn="no" (truthy) drew the corn it refused; render_batch("ragweed") rendered the
    labels 'r', 'a', ... ("unknown species 'r'")."""
    for corn in ("no", 1, 0.5):
        with pytest.raises(ValueError, match=r"render_weed: corn must be True, False or None"):
            render_weed("ragweed", 32, 0, corn=corn)
    assert not render_weed("ragweed", 32, 0, corn=np.bool_(False)).meta["corn"]
    with pytest.raises(ValueError, match=r"render_batch: labels must be a list or tuple of "):
        render_batch("ragweed", 32)
    rng = np.random.default_rng(5)
    assert render_weed("pigweed", 32, rng).image.shape == (32, 32, 3)  # a Generator still works
    assert render_batch((), 32).shape == (0, 32, 32, 3)


def test_weed_image_size_has_an_upper_bound(tmp_path):
    """size=10**6 was accepted and failed allocating a 29 GiB array (draw_species too)."""
    from agbot_lite.synth.weeds import MAX_WEED_SIZE

    with pytest.raises(ValueError, match="size must be at most MAX_WEED_SIZE = 2048"):
        render_weed(SPECIES[0], 10**6)
    with pytest.raises(ValueError, match="size must be at most MAX_WEED_SIZE"):
        make_weed_dataset(1, MAX_WEED_SIZE + 1, 0)
    with pytest.raises(ValueError, match="size must be at most MAX_WEED_SIZE"):
        write_weed_dataset(tmp_path / "new", sizes={"train": 1, "val": 1, "test": 1},
                           size=10**6)
    assert not (tmp_path / "new").exists()
