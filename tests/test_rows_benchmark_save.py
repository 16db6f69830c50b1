"""``rows.benchmark.evaluate_folder(save_tmg=...)`` never replaces ``.tmg`` files unasked."""

from __future__ import annotations

import cv2
import pytest

from agbot_lite.datasets.crbd import read_tmg, write_crp
from agbot_lite.rows.benchmark import check_tmg_folder, evaluate_folder
from agbot_lite.rows.synthetic import row_field


def make_folder(root, n=2):
    (root / "images").mkdir(parents=True)
    (root / "gt").mkdir()
    for k in range(n):
        image, truth = row_field(spacing=70.0, offset=5.0 * k, weeds=10, seed=k)
        name = f"crop_row_{k:03d}"
        cv2.imwrite(str(root / "images" / f"{name}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        write_crp(truth, root / "gt" / f"{name}.crp")


def test_existing_tmg_files_are_kept_unless_overwrite(tmp_path):
    make_folder(tmp_path / "data")
    images, gt = tmp_path / "data" / "images", tmp_path / "data" / "gt"
    tmg = tmp_path / "tmg"
    (tmg / "sliding").mkdir(parents=True)
    (tmg / "sliding" / "crop_row_000.tmg").write_text("my rows")
    seen = []
    held = r"save_tmg .*\(sliding/crop_row_000\.tmg\); pass overwrite=True"
    with pytest.raises(FileExistsError, match=held):
        evaluate_folder(images, gt, ["sliding", "hough"], save_tmg=tmg,
                        progress=lambda items: seen.extend(items) or items)
    # refused before any scoring: nothing read, nothing written, nothing replaced
    assert seen == [] and not (tmg / "hough").exists()
    assert (tmg / "sliding" / "crop_row_000.tmg").read_text() == "my rows"

    scores = evaluate_folder(images, gt, ["sliding"], save_tmg=tmg, overwrite=True)
    assert len(scores) == 2
    assert read_tmg(tmg / "sliding" / "crop_row_000.tmg").shape == (240, 3)


def test_a_second_run_into_the_same_folder_is_refused(tmp_path):
    make_folder(tmp_path / "data", n=1)
    tmg = tmp_path / "tmg"
    tmg.mkdir()
    (tmg / "notes.txt").write_text("not a .tmg: allowed")
    evaluate_folder(tmp_path / "data" / "images", tmp_path / "data" / "gt", ["sliding"],
                    save_tmg=tmg)
    written = tmg / "sliding" / "crop_row_000.tmg"
    before = written.read_text()
    with pytest.raises(FileExistsError, match="already holds .tmg files"):
        evaluate_folder(tmp_path / "data" / "images", tmp_path / "data" / "gt", ["sliding"],
                        save_tmg=tmg)
    assert written.read_text() == before and (tmg / "notes.txt").exists()


def test_check_tmg_folder_names_the_option_and_counts_the_rest(tmp_path):
    check_tmg_folder(tmp_path / "missing")  # a folder still to be created is fine
    for k in range(5):
        (tmp_path / f"r{k}.tmg").write_text("")
    with pytest.raises(FileExistsError, match=r"--save-tmg .*r0\.tmg, r1\.tmg, r2\.tmg and 2 "
                                              r"more\); pass --overwrite"):
        check_tmg_folder(tmp_path, option="--save-tmg")
    check_tmg_folder(tmp_path, overwrite=True)
