"""``python -m agbot_lite crbd-eval`` on tiny temporary CRBD-format folders."""

from __future__ import annotations

import csv
import json
import shutil

import cv2
import numpy as np
import pytest

from agbot_lite.cli import main
from agbot_lite.datasets.crbd import read_tmg, write_crp
from agbot_lite.rows.evaluate import crda
from agbot_lite.rows.synthetic import row_field


def make_folder(root, n=3, missing_gt=True):
    (root / "images").mkdir(parents=True)
    (root / "gt").mkdir()
    truths = {}
    for k in range(n):
        image, truth = row_field(spacing=70.0, offset=5.0 * k, weeds=10, seed=k)
        name = f"crop_row_{k:03d}"
        cv2.imwrite(str(root / "images" / f"{name}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        if not (missing_gt and k == n - 1):
            write_crp(truth, root / "gt" / f"{name}.crp")
            truths[name] = truth
    return truths


def test_crbd_eval_reports_missing_gt_and_writes_json_and_tmg(tmp_path, capsys):
    truths = make_folder(tmp_path / "data")
    out = tmp_path / "out.json"
    tmg = tmp_path / "tmg"
    code = main(["crbd-eval", "--images", str(tmp_path / "data" / "images"),
                 "--gt", str(tmp_path / "data" / "gt"), "--method", "carolif",
                 "--method", "sliding", "--json", str(out), "--save-tmg", str(tmg)])
    captured = capsys.readouterr()
    assert code == 0
    assert "crop_row_002" in captured.err and "no ground truth" in captured.err
    assert "settings (same for every image)" in captured.out
    assert "carolif" in captured.out and "sliding" in captured.out
    payload = json.loads(out.read_text())
    assert payload["skipped"] == ["crop_row_002"]
    images = payload["images"]
    assert {(i["name"], i["method"]) for i in images} == {
        (n, m) for n in truths for m in ("carolif", "sliding")}
    # the saved .tmg files score exactly what the command reported
    for entry in images:
        cols = read_tmg(tmg / entry["method"] / f"{entry['name']}.tmg")
        assert crda(cols, truths[entry["name"]]) == pytest.approx(entry["crda"], abs=1e-4)
    summary = {s["method"]: s for s in payload["summary"]}
    assert summary["carolif"]["n_images"] == 2
    assert 0 <= summary["carolif"]["mean_crda"] <= 1


def test_calibrate_uses_the_first_ground_truth_for_a_synthetic_camera(tmp_path, capsys):
    field = pytest.importorskip("agbot_lite.synth.field")
    (tmp_path / "images").mkdir()
    (tmp_path / "gt").mkdir()
    for k in range(3):
        frame = field.render_field("easy", seed=k)
        cv2.imwrite(str(tmp_path / "images" / f"easy_{k}.png"),
                    cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR))
        write_crp(frame.truth, tmp_path / "gt" / f"easy_{k}.crp")
    means = {}
    for flag in ([], ["--calibrate"]):
        out = tmp_path / f"r{len(flag)}.json"
        assert main(["crbd-eval", "--images", str(tmp_path), "--json", str(out), *flag]) == 0
        means[bool(flag)] = json.loads(out.read_text())["summary"][0]["mean_crda"]
    # the joint model from the image's own rows makes the uncalibrated CRBD settings nearly as
    # good on these easy frames; calibrating must not make them worse
    assert means[True] > 0.9 and means[True] >= means[False] - 1e-6
    assert "boundary_points" in capsys.readouterr().out


def test_crbd_eval_without_any_ground_truth_is_an_error(tmp_path, capsys):
    make_folder(tmp_path / "data", n=1)  # its only image lacks a .crp
    code = main(["crbd-eval", "--images", str(tmp_path / "data")])
    assert code == 2 and "nothing scored" in capsys.readouterr().err


def test_crbd_eval_tmgem_on_shared_images(crbd, tmp_path, capsys):
    rows = csv.DictReader((crbd / "index.csv").open())
    index = {r["image"]: float(r["tmgem_crda"]) for r in rows}
    names = sorted(index)[:3]
    for sub in ("images", "gt", "tmgem"):
        (tmp_path / sub).mkdir()
    for name in names:
        image = next((crbd / "images").glob(f"{name}.*"))
        shutil.copy(image, tmp_path / "images" / image.name)
        shutil.copy(crbd / "gt" / f"{name}.crp", tmp_path / "gt")
        shutil.copy(crbd / "tmgem" / f"{name}.tmg", tmp_path / "tmgem")
    out = tmp_path / "r.json"
    assert main(["crbd-eval", "--images", str(tmp_path), "--method", "tmgem",
                 "--json", str(out)]) == 0
    got = {i["name"]: i["crda"] for i in json.loads(out.read_text())["images"]}
    assert np.allclose([got[n] for n in names], [index[n] for n in names], atol=1e-3)


def test_seeds_prints_the_spread_of_the_mean_crda_over_ransac_seeds(tmp_path, capsys):
    from agbot_lite.rows.benchmark import evaluate_folder, summarize

    make_folder(tmp_path / "data", n=2, missing_gt=False)
    images, gt = str(tmp_path / "data" / "images"), str(tmp_path / "data" / "gt")
    code = main(["crbd-eval", "--images", images, "--gt", gt, "--method", "carolif",
                 "--method", "hough", "--seeds", "3"])
    out = capsys.readouterr().out
    assert code == 0
    assert "mean CRDA over 3 RANSAC seeds" in out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("carolif ")
                and "+-" in ln)
    assert not any("hough" in ln and "+-" in ln for ln in out.splitlines())  # deterministic
    # the printed mean is the mean of the three seeds' mean CRDA (random_state 0, 10, 20)
    means = [summarize(evaluate_folder(images, gt, ["carolif"],
                                       settings={"random_state": 10 * s}))[0].mean_crda
             for s in range(3)]
    assert float(line.split()[1]) == pytest.approx(np.mean(means), abs=1e-4)
    assert main(["crbd-eval", "--images", images, "--gt", gt, "--seeds", "0"]) != 0
    assert "--seeds must be at least 1" in capsys.readouterr().err
