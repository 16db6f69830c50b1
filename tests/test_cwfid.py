"""CWFID-format reading: a synthetic folder written here, and the real images when present."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from agbot_lite.datasets.cwfid import (
    PLANT_TYPES,
    crop_square,
    image_numbers,
    is_cwfid_folder,
    load_cwfid,
    plant_patches,
    plants_from_annotation,
    plants_from_yaml,
    read_cwfid_image,
    read_mask,
    square_box,
    write_synthetic_cwfid,
)


@pytest.fixture
def folder(tmp_path):
    return write_synthetic_cwfid(tmp_path / "cwfid", n_images=3, seed=1)


def test_synthetic_folder_round_trip(folder):
    assert is_cwfid_folder(folder)
    assert image_numbers(folder) == ["001", "002", "003"]
    records = load_cwfid(folder, min_area=0)
    assert len(records) == 3
    for rec in records:
        assert rec.image.shape == (192, 256, 3) and rec.image.dtype == np.uint8
        assert rec.mask.dtype == bool and rec.annotated
        # the mask file stores plant as 0: after reading, plants are True and every
        # annotated plant pixel lies inside the vegetation mask
        annotation = cv2.imread(str(folder / "annotations" / f"{rec.number}_annotation.png"))
        assert np.array_equal(rec.mask, annotation.any(axis=2))
        assert rec.plants and {p.type for p in rec.plants} <= set(PLANT_TYPES)
        for p in rec.plants:
            x, y, w, h = p.box
            assert rec.mask[y : y + h, x : x + w].any()
            # the outline spans exactly the box
            assert cv2.boundingRect(p.polygon) == p.box


def test_plants_from_annotation_colours_and_min_area():
    ann = np.zeros((50, 60, 3), np.uint8)
    ann[5:15, 5:25] = (0, 255, 0)  # crop, 200 px, box (5, 5, 20, 10)
    ann[30:34, 40:44] = (0, 0, 255)  # weed, 16 px
    plants = plants_from_annotation(ann)
    assert [(p.type, p.box, p.area) for p in plants] == [
        ("crop", (5, 5, 20, 10), 200),
        ("weed", (40, 30, 4, 4), 16),
    ]
    assert [p.label for p in plants] == [0, 1]
    assert [p.type for p in plants_from_annotation(ann, min_area=20)] == ["crop"]


def test_yaml_annotations_when_png_is_absent(folder):
    (folder / "annotations" / "001_annotation.png").unlink()
    (folder / "annotations" / "001_annotation.yaml").write_text(
        "filename: 001_image.png\nannotation:\n"
        "- type: weed\n  points:\n"
        "    x: [10.0, 60.0, 60.0, 10.0]\n    y: [20.0, 20.0, 50.0, 50.0]\n"
        "- type: crop\n  points: {x: 5.0, y: 5.0}\n"
    )
    rec = read_cwfid_image(folder, "001", min_area=0)
    assert [p.type for p in rec.plants] == ["crop", "weed"]  # one-point polygon kept at 1 px
    weed = rec.plants[1]
    assert weed.box == (10, 20, 51, 31)
    yaml_path = folder / "annotations" / "001_annotation.yaml"
    assert [p.type for p in plants_from_yaml(yaml_path, (192, 256), 10)] == ["weed"]


@pytest.mark.parametrize("points, match", [
    ("type: tree\n  points: {x: [1, 2, 3], y: [1, 2, 3]}", "tree"),
    # NaN or 1e30 became -2147483648 in the polygon (only a RuntimeWarning)
    ("type: weed\n  points: {x: [.nan, 20, 20], y: [1, 1, 30]}",
     r"entry 1 \(weed\) has a point that is not a finite number"),
    ("type: crop\n  points: {x: [1, 20, 20], y: [1, .inf, 30]}", "entry 1 .* not a finite"),
    ("type: weed\n  points: {x: [1e30, 20, 20], y: [1, 1, 30]}",
     r"entry 1 \(weed\) has a point more than one image size outside the 256x192 image"),
    ("type: weed\n  points: {x: [1, 20, 20], y: [1, 1, -193]}", "entry 1 .* outside"),
    # an OpenCV assertion in fillPoly, naming no file
    ("type: crop\n  points: {x: [], y: []}", r"entry 1 \(crop\) has no points"),
])
def test_bad_yaml_names_the_file(folder, points, match):
    (folder / "annotations" / "002_annotation.png").unlink()
    bad = folder / "annotations" / "002_annotation.yaml"
    bad.write_text(f"annotation:\n- type: crop\n  points: {{x: [5, 9, 9], y: [5, 5, 9]}}\n"
                   f"- {points}\n")
    with pytest.raises(ValueError, match=f"002_annotation.yaml.*{match}"):
        read_cwfid_image(folder, "002")


def test_yaml_polygons_may_reach_past_the_image(folder):
    """Points on or over the border (up to one image size) are kept; box and area are of
    the part inside the 256x192 image, the polygon keeps the file's points."""
    path = folder / "annotations" / "001_annotation.yaml"
    path.write_text("annotation:\n- type: weed\n  points:\n"
                    "    x: [-256, 10, 10]\n    y: [5, 5, 384]\n")
    (plant,) = plants_from_yaml(path, (192, 256))
    assert plant.box[:2] == (0, 5) and plant.box[1] + plant.box[3] == 192
    assert plant.polygon.min(axis=0).tolist() == [-256, 5]


def test_missing_and_unreadable_files_are_named(folder):
    (folder / "masks" / "002_mask.png").unlink()
    with pytest.raises(FileNotFoundError, match="002_mask.png"):
        load_cwfid(folder)
    (folder / "images" / "003_image.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match="003_image.png"):
        read_cwfid_image(folder, "003")
    (folder / "annotations" / "001_annotation.png").unlink()
    with pytest.raises(FileNotFoundError, match="001_annotation.png"):
        read_cwfid_image(folder, "001")


def test_image_numbers_are_zero_padded_and_files(folder):
    """read_cwfid_image(root, 2) said "missing CWFID file .../2_image.png" without a word
    about the padding, and a folder named 007_image.png was listed by image_numbers and
    then reported as a missing file."""
    with pytest.raises(FileNotFoundError, match=r"2_image\.png is missing \(image numbers "
                                                r"are zero-padded strings such as '002'"):
        read_cwfid_image(folder, 2)
    (folder / "images" / "007_image.png").mkdir()
    assert image_numbers(folder) == ["001", "002", "003"]
    with pytest.raises(FileNotFoundError, match=r"007_image\.png is a folder"):
        read_cwfid_image(folder, "007")
    assert len(load_cwfid(folder, min_area=0)) == 3


def test_mask_must_be_binary(tmp_path):
    path = tmp_path / "m.png"
    cv2.imwrite(str(path), np.full((4, 4), 128, np.uint8))
    with pytest.raises(ValueError, match="m.png"):
        read_mask(path)


def test_folder_without_annotations_gives_images_and_masks(tmp_path):
    root = write_synthetic_cwfid(tmp_path / "plain", n_images=2, annotations=False)
    records = load_cwfid(root)
    assert len(records) == 2 and all(not r.annotated and r.plants == () for r in records)
    assert all(r.mask.any() for r in records)
    with pytest.raises(ValueError, match="no annotated plant"):
        plant_patches(records)


def test_not_a_cwfid_folder(tmp_path):
    assert not is_cwfid_folder(tmp_path)
    with pytest.raises(FileNotFoundError, match="images"):
        load_cwfid(tmp_path)
    (tmp_path / "images").mkdir()
    with pytest.raises(ValueError, match="NNN_image.png"):
        load_cwfid(tmp_path)


def test_square_box_and_mirrored_crop():
    assert square_box((10, 20, 40, 20), margin=0.0) == (10, 10, 40)
    assert square_box((10, 20, 40, 20), margin=0.25) == (0, 0, 60)
    with pytest.raises(ValueError, match="margin"):
        square_box((0, 0, 1, 1), -0.1)
    image = np.zeros((20, 30, 3), np.uint8)
    image[:, :6] = 200  # bright strip at the left edge (columns 0-5)
    patch = crop_square(image, -5, 0, 10, 10)  # half outside: mirrored, not black
    assert patch.shape == (10, 10, 3)
    assert (patch == 200).all()  # columns -5..-1 mirror columns 5..1


@pytest.mark.parametrize("box", [(0, 0, 10), "0000", ("0", "0", "10", "10"), (0, 0, True, 5),
                                 None])
def test_square_box_refuses_a_box_that_is_not_four_numbers(box):
    """(0, 0, 10) was 'not enough values to unpack', ("0", "0", "10", "10") numpy's
    'ufunc isfinite' TypeError; True was a width of 1 px."""
    with pytest.raises(ValueError, match=r"box must be \(x, y, w, h\) with finite w > 0"):
        square_box(box)
    assert square_box(np.array([10, 20, 40, 20]), margin=0.0) == (10, 10, 40)


def test_square_box_and_crop_square_refuse_empty_boxes_and_sizes():
    """Corners passed as (x, y, w, h) -- (10, 10, 0, 0) -- gave a 1-pixel square, and a
    side or size of 0 reached cv2.resize as an OpenCV assertion."""
    for bad in ((10, 10, 0, 0), (0, 0, -5, 4), (0, 0, np.nan, 4)):
        with pytest.raises(ValueError, match="w > 0 and h > 0"):
            square_box(bad)
    with pytest.raises(ValueError, match="margin"):
        square_box((0, 0, 4, 4), np.nan)
    image = np.zeros((20, 30, 3), np.uint8)
    for side, size in ((0, 10), (10, 0), (-3, 10), (10, 2.5)):
        with pytest.raises(ValueError, match="side|size"):
            crop_square(image, 0, 0, side, size)
    with pytest.raises(ValueError, match="non-empty"):
        crop_square(np.zeros((0, 5, 3), np.uint8), 0, 0, 4, 4)


@pytest.mark.parametrize("args, name", [((0.5, 0, 10, 8), "x0"), ((0, "1", 10, 8), "y0"),
                                        ((True, 0, 10, 8), "x0"), ((0, 0, 10, "8"), "size"),
                                        ((0, 0, np.nan, 8), "side")])
def test_crop_square_corner_and_sizes_are_whole_pixels(args, name):
    """x0=0.5 and side=10.0 passed the checks and failed in the slicing with 'slice indices
    must be integers'; NaN was int()'s ValueError, naming nothing."""
    image = np.zeros((20, 30, 3), np.uint8)
    with pytest.raises(ValueError, match=rf"{name} must be an integer"):
        crop_square(image, *args)
    assert crop_square(image, 2.0, np.int64(3), 10.0, 8).shape == (8, 8, 3)


def test_patch_size_margin_and_min_area_are_checked(folder):
    """size=64.0 was an OpenCV 'dsize' error and NaN int()'s; margin=True was a margin of 1
    (three times the plant) and '0.1' numpy's isfinite TypeError; min_area=NaN kept every
    speck silently and '400' was a '<' TypeError."""
    records = load_cwfid(folder, min_area=0)
    for size in (64.0, float("nan"), "64", True):
        with pytest.raises(ValueError, match="size must be an integer >= 8 pixels"):
            plant_patches(records, size=size)
    for margin in (True, "0.1", float("nan")):
        with pytest.raises(ValueError, match="margin must be a finite number >= 0"):
            plant_patches(records, margin=margin)
    ann = cv2.imread(str(folder / "annotations" / "001_annotation.png"))
    for min_area in (float("nan"), "400", -1):
        with pytest.raises(ValueError, match="read_cwfid_image: min_area must be"):
            read_cwfid_image(folder, "001", min_area=min_area)
        with pytest.raises(ValueError, match="plants_from_annotation: min_area must be"):
            plants_from_annotation(ann, min_area)
    assert len(plant_patches(records, margin=0, size=np.int64(16))) == len(records) * 4


def test_plant_patches_labels_groups_and_size(folder):
    records = load_cwfid(folder, min_area=0)
    patches = plant_patches(records, margin=0.2, size=64)
    n = sum(len(r.plants) for r in records)
    assert patches.images.shape == (n, 64, 64, 3) and len(patches) == n
    assert list(patches.labels) == [p.label for r in records for p in r.plants]
    assert list(patches.groups) == [r.number for r in records for _ in r.plants]
    # synthetic crops are (70, 200, 70), weeds (90, 170, 90): each patch centre shows its type
    centre = patches.images[:, 32, 32]
    expected = np.where(patches.labels[:, None] == 0, (70, 200, 70), (90, 170, 90))
    assert (np.abs(centre.astype(int) - expected) <= 2).all()


# ----------------------------------------------------------------------------- real data
@pytest.fixture(scope="module")
def real(shared):
    root = shared / "data" / "cwfid"
    if not root.is_dir():
        pytest.skip(f"needs the CWFID images in {root}")
    return root


def test_real_cwfid_folder(real):
    numbers = image_numbers(real)
    assert len(numbers) == 39 and "028" not in numbers
    rec = read_cwfid_image(real, numbers[0])
    assert rec.image.shape == (966, 1296, 3)
    # false colour: the red band sits in both red and blue
    assert np.array_equal(rec.image[..., 0], rec.image[..., 2])
    assert 0.005 < rec.mask.mean() < 0.5  # plants are the minority
    # plants lie on vegetation
    for p in rec.plants:
        x, y, w, h = p.box
        assert rec.mask[y : y + h, x : x + w].mean() > 0.2


def test_real_plant_counts(real, tmp_path):
    records = load_cwfid(real)
    patches = plant_patches(records, size=32)
    counts = np.bincount(patches.labels, minlength=2)
    # the shared README's figure: 317 plants, 107 crop and 210 weed
    assert len(patches) == 317 and tuple(counts) == (107, 210)
    assert len(set(patches.groups)) == 39
    # a copy without annotations still loads images and masks
    copy = tmp_path / "noann"
    for sub in ("images", "masks"):
        (copy / sub).mkdir(parents=True)
        name = f"{records[0].number}_{sub[:-1]}.png"
        shutil.copy(real / sub / name, copy / sub / name)
    rec = load_cwfid(copy)[0]
    assert rec.plants == () and np.array_equal(rec.mask, records[0].mask)


def test_synthetic_cwfid_never_overwrites_existing_images(tmp_path):
    """Pointed at a real CWFID folder it replaced the first photos with synthetic ones."""
    root = tmp_path / "real"
    (root / "images").mkdir(parents=True)
    photo = root / "images" / "002_image.png"
    photo.write_bytes(b"a real photo")
    with pytest.raises(FileExistsError, match="002_image.png"):
        write_synthetic_cwfid(root, n_images=3)
    assert photo.read_bytes() == b"a real photo" and not (root / "masks").exists()
    write_synthetic_cwfid(root, n_images=3, overwrite=True)
    assert photo.read_bytes() != b"a real photo"


def test_write_synthetic_cwfid_refuses_bad_counts_and_sizes_before_writing(tmp_path):
    """n_images=-2 wrote nothing without a word, shape=(0, 0) failed inside OpenCV after the
    folders were made, (20, 20) wrote plants the reader dropped: one error naming the
    argument, and no folder."""
    for kwargs, name in (({"n_images": -2}, "n_images"), ({"n_images": 1.5}, "n_images"),
                         ({"shape": (0, 0)}, "shape"), ({"shape": (20, 20)}, "shape"),
                         ({"shape": (192,)}, "shape")):
        with pytest.raises(ValueError, match=rf"write_synthetic_cwfid: {name} must be"):
            write_synthetic_cwfid(tmp_path / "c", **kwargs)
        assert not (tmp_path / "c").exists()
    root = write_synthetic_cwfid(tmp_path / "c", n_images=1, shape=(152, 152))
    assert [len(r.plants) for r in load_cwfid(root)] == [4]


@pytest.mark.parametrize("kwargs, name", [
    ({"seed": True}, "seed"),  # wrote the images of seed 1
    ({"seed": -1}, "seed"),  # numpy's 'expected non-negative integer'
    ({"seed": 2.5}, "seed"),  # numpy's SeedSequence TypeError
    ({"seed": "a"}, "seed"),
    ({"annotations": "no"}, "annotations"),  # wrote the annotations
    ({"overwrite": "no"}, "overwrite"),
])
def test_write_synthetic_cwfid_checks_its_seed_and_switches(tmp_path, kwargs, name):
    with pytest.raises(ValueError, match=rf"write_synthetic_cwfid: {name} must be"):
        write_synthetic_cwfid(tmp_path / "c", n_images=1, **kwargs)
    assert not (tmp_path / "c").exists()
    root = write_synthetic_cwfid(tmp_path / "ok", n_images=1, seed=np.int64(3),
                                 annotations=np.bool_(False))
    assert not (root / "annotations").exists()
