"""``python -m agbot_lite crbd-eval`` on tiny temporary CRBD-format folders."""

from __future__ import annotations

import csv
import json
import re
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


def test_crbd_eval_warns_about_images_the_fixed_settings_do_not_suit(tmp_path, capsys):
    # a 640x480 image scored CRDA 0.1 and a grey one 0, both without a word
    make_folder(tmp_path / "data", n=3, missing_gt=False)
    images = tmp_path / "data" / "images"
    big = cv2.resize(cv2.imread(str(images / "crop_row_000.png")), (640, 480))
    cv2.imwrite(str(images / "crop_row_000.png"), big)
    grey = cv2.cvtColor(cv2.imread(str(images / "crop_row_001.png")), cv2.COLOR_BGR2GRAY)
    cv2.imwrite(str(images / "crop_row_001.png"), cv2.merge([grey] * 3))
    assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "sliding"]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines()
                if line.startswith("warning:")]
    assert warnings == [
        "warning: crop_row_000.png is 640x480 pixels, but the settings are for 320x240 CRBD "
        "frames; pass --calibrate for another camera",
        "warning: crop_row_001.png has no colour (R = G = B): excess green is 0 everywhere, so "
        "no method can see a plant",
    ]  # and none for the third image, which suits them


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
    with pytest.raises(SystemExit) as exit_:
        main(["crbd-eval", "--images", images, "--gt", gt, "--seeds", "0"])
    assert exit_.value.code == 2
    assert "argument --seeds: must be at least 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:  # 1e8 seeds ran for ever
        main(["crbd-eval", "--images", images, "--gt", gt, "--seeds", "100000000"])
    assert exit_.value.code == 2
    assert "argument --seeds: must be at most 100, got 100000000" in capsys.readouterr().err


# ---------------------------------------------------------------- inputs and outputs checked first
def test_json_path_under_a_file_fails_before_any_scoring(tmp_path, capsys):
    make_folder(tmp_path / "data", n=2, missing_gt=False)
    (tmp_path / "afile").write_text("x")
    code = main(["crbd-eval", "--images", str(tmp_path / "data"),
                 "--json", str(tmp_path / "afile" / "sub" / "r.json")])
    captured = capsys.readouterr()
    assert code == 2 and captured.err.count("\n") == 1
    assert f"{tmp_path / 'afile'} is a file, not a folder" in captured.err
    assert "settings" not in captured.out and "crbd-eval" not in captured.err  # nothing scored


@pytest.mark.parametrize("target", ["images/crop_row_000.png", "gt/crop_row_001.crp"])
def test_json_that_is_an_input_is_refused_even_with_overwrite(tmp_path, capsys, target):
    """--json images/x.png --overwrite replaced that image (or a .crp) with the results."""
    make_folder(tmp_path / "data", n=2, missing_gt=False)
    victim = tmp_path / "data" / target
    before = victim.read_bytes()
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--json", str(victim),
                 "--overwrite"])
    captured = capsys.readouterr()
    assert code == 2 and captured.err.count("\n") == 1
    assert f"--json {victim} is an input of this command" in captured.err
    assert victim.read_bytes() == before and "settings" not in captured.out


def test_existing_results_are_kept_without_overwrite(tmp_path, capsys):
    make_folder(tmp_path / "data", n=2, missing_gt=False)
    images = str(tmp_path / "data")
    out = tmp_path / "r.json"
    out.write_text("my results")
    assert main(["crbd-eval", "--images", images, "--json", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err and out.read_text() == "my results"
    tmg = tmp_path / "tmg"
    (tmg / "carolif").mkdir(parents=True)
    (tmg / "carolif" / "crop_row_000.tmg").write_text("my rows")
    assert main(["crbd-eval", "--images", images, "--save-tmg", str(tmg)]) == 2
    err = capsys.readouterr().err
    assert f"--save-tmg {tmg} already holds .tmg files (carolif/crop_row_000.tmg)" in err
    assert (tmg / "carolif" / "crop_row_000.tmg").read_text() == "my rows"
    assert main(["crbd-eval", "--images", images, "--json", str(out), "--save-tmg", str(tmg),
                 "--overwrite"]) == 0
    assert json.loads(out.read_text())["summary"][0]["n_images"] == 2
    assert read_tmg(tmg / "carolif" / "crop_row_000.tmg").shape == (240, 3)


def test_save_tmg_into_an_empty_folder_keeps_the_interface(tmp_path):
    make_folder(tmp_path / "DIR", n=2, missing_gt=False)
    out = tmp_path / "OUT"
    out.mkdir()
    (out / "README.txt").write_text("not a .tmg: allowed")
    assert main(["crbd-eval", "--images", str(tmp_path / "DIR" / "images"),
                 "--gt", str(tmp_path / "DIR" / "gt"), "--method", "carolif",
                 "--method", "carolif-curved", "--save-tmg", str(out)]) == 0
    assert {p.relative_to(out).as_posix() for p in out.rglob("*.tmg")} == {
        f"{m}/crop_row_{k:03d}.tmg" for m in ("carolif", "carolif-curved") for k in range(2)}
    assert (out / "README.txt").read_text() == "not a .tmg: allowed"


def test_truncated_jpeg_is_an_error_naming_the_file(tmp_path, capsys):
    make_folder(tmp_path / "data", n=1, missing_gt=False)
    png = tmp_path / "data" / "images" / "crop_row_000.png"
    jpg = png.with_suffix(".jpg")
    cv2.imwrite(str(jpg), cv2.imread(str(png)))
    png.unlink()
    jpg.write_bytes(jpg.read_bytes()[: jpg.stat().st_size // 2])
    assert main(["crbd-eval", "--images", str(tmp_path / "data")]) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert err == (f"error: image {jpg} is truncated (no end-of-image marker); "
                   "re-copy or re-export it")


def _refused_at_line_42(reader, path, good: str, n: int, line: str, message: str) -> None:
    """``reader`` refuses a file of ``n`` good lines whose 42nd is ``line``, naming file:42."""
    lines = [good] * n
    lines[41] = line
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=message) as info:
        reader(path)
    assert str(info.value).startswith(f"{path}:42: ")


@pytest.mark.parametrize("line, message", [
    ("nan\t70.0", "values must be finite"),
    ("5.0\tinf", "values must be finite"),
    ("5.0\t0", "row spacing d must be > 0 pixels, got 0"),
    ("5.0\t-70", "row spacing d must be > 0 pixels, got -70"),
])
def test_crp_rejects_non_finite_values_and_non_positive_spacing(tmp_path, line, message):
    from agbot_lite.datasets.crbd import read_crp

    _refused_at_line_42(read_crp, tmp_path / "x.crp", "5.0\t70.0", 100, line, message)


def test_jobs_gives_the_same_scores_as_one_process(tmp_path):
    make_folder(tmp_path / "data", n=4, missing_gt=False)
    results = {}
    for jobs in ("1", "2"):
        out = tmp_path / f"r{jobs}.json"
        tmg = tmp_path / f"tmg{jobs}"
        assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "carolif",
                     "--method", "hough", "--jobs", jobs, "--json", str(out),
                     "--save-tmg", str(tmg)]) == 0
        images = json.loads(out.read_text())["images"]
        results[jobs] = [(i["name"], i["method"], i["crda"], i["iou"], i["n_rows"])
                         for i in images]
        results[jobs + "tmg"] = {p.relative_to(tmg): p.read_bytes() for p in tmg.rglob("*.tmg")}
    assert len(results["1"]) == 8
    assert results["1"] == results["2"]
    assert results["1tmg"] == results["2tmg"]


def test_crbd_eval_variant_scores_the_moved_truth(tmp_path, capsys):
    from agbot_lite.rows.variants import transform_truth, variant_by_name

    truths = make_folder(tmp_path / "data", n=1, missing_gt=False)
    tmg = tmp_path / "tmg"
    assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "sliding",
                 "--variant", "zoom-in-1.2", "--save-tmg", str(tmg)]) == 0
    printed = capsys.readouterr().out
    mean = float(printed.split("sliding")[-1].split()[1])
    # the saved rows are in the variant's frame: scored against the moved truth they give
    # the printed score, against the original truth they do not
    moved = transform_truth(truths["crop_row_000"], variant_by_name("zoom-in-1.2"))
    cols = read_tmg(tmg / "sliding" / "crop_row_000.tmg")
    cols[cols < 0] = np.nan
    assert crda(cols, moved) == pytest.approx(mean, abs=1e-4)
    assert abs(crda(cols, truths["crop_row_000"]) - mean) > 0.05
    with pytest.raises(SystemExit):
        main(["crbd-eval", "--images", str(tmp_path / "data"), "--variant", "fisheye"])
    assert "invalid choice" in capsys.readouterr().err


def test_crbd_eval_records_the_variant_and_refuses_it_with_calibrate(tmp_path, capsys):
    make_folder(tmp_path / "data", n=1, missing_gt=False)
    out = tmp_path / "r.json"
    assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "sliding",
                 "--variant", "mirror", "--json", str(out)]) == 0
    assert "variant: mirror" in capsys.readouterr().out
    assert json.loads(out.read_text())["settings"]["variant"] == "mirror"
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "sliding",
                 "--variant", "mirror", "--calibrate"])
    err = capsys.readouterr().err
    assert code != 0 and err.count("error:") == 1 and "--calibrate and --variant" in err


@pytest.mark.parametrize("line, message", [
    ("nan\tnan\tnan", "values must be finite"),
    ("100.0\tinf\t200.0", "values must be finite"),
    ("100.0\t150.0", r"expected 3 numbers .*got '100.0\\t150.0'"),
])
def test_tmg_rejects_non_finite_values_naming_file_and_line(tmp_path, line, message):
    """A .tmg full of NaN was scored silently (CRDA 0) and np.loadtxt's message named no line;
    read_tmg now checks every line as read_crp does."""
    path = tmp_path / "x.tmg"
    good = "100.000000\t150.000000\t200.000000\t"
    _refused_at_line_42(read_tmg, path, good, 240, line, message)
    path.write_text("\n".join([good] * 240) + "\n")
    assert read_tmg(path).tolist() == [[100.0, 150.0, 200.0]] * 240


def test_write_tmg_round_trips_missing_rows_through_read_tmg(tmp_path):
    # a missing row (NaN) was written as "nan", which read_tmg refuses: it is written as -1,
    # a column outside the image that CRDA scores 0 exactly as it scores NaN
    from agbot_lite.datasets.crbd import MISSING_TMG_COLUMN, CropRowTruth, write_tmg
    from agbot_lite.rows.evaluate import crda

    cols = np.tile([100.0, 150.0, 200.0], (240, 1))
    cols[:, 2] = np.nan
    write_tmg(cols, tmp_path / "x.tmg")
    back = read_tmg(tmp_path / "x.tmg")
    assert MISSING_TMG_COLUMN == -1.0 and (back[:, 2] == -1.0).all()
    np.testing.assert_array_equal(back[:, :2], cols[:, :2])
    truth = CropRowTruth(np.full(200, -10.0), np.full(200, 50.0), 40)
    assert crda(back, truth) == crda(cols, truth)
    cols[5, 0] = np.inf
    with pytest.raises(ValueError, match="write_tmg: columns must be finite"):
        write_tmg(cols, tmp_path / "y.tmg")
    assert not (tmp_path / "y.tmg").exists()


def test_empty_tmg_is_an_error_without_a_numpy_warning(tmp_path):
    import warnings

    path = tmp_path / "empty.tmg"
    path.write_text("")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # np.loadtxt warned "Empty input file" first
        with pytest.raises(ValueError, match=r"expected 240 lines x 3 columns, got 0 lines"):
            read_tmg(path)


def _tmgem_folder(root, n=2):
    """make_folder plus each image's true rows as a TMGEM .tmg result in root/tmgem."""
    from agbot_lite.datasets.crbd import write_tmg

    truths = make_folder(root, n=n, missing_gt=False)
    (root / "tmgem").mkdir()
    for name, truth in truths.items():
        cols = np.full((truth.height, 3), -1.0)
        cols[truth.first_row:] = truth.columns(np.array([-1, 0, 1]))
        write_tmg(cols, root / "tmgem" / f"{name}.tmg")
    return truths


def test_tmgem_with_an_empty_tmgem_folder_names_the_folder(tmp_path, capsys):
    """Every image was skipped for want of a .tmg, then the error blamed the ground truth
    ("no image ... has ground truth")."""
    make_folder(tmp_path / "data", n=2, missing_gt=False)
    empty = tmp_path / "results"
    empty.mkdir()
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "tmgem",
                 "--tmgem", str(empty)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.splitlines()[-1] == (f"error: no .tmg results in {empty} for the images in "
                                    f"{tmp_path / 'data'}")
    assert "ground truth" not in err


def test_tmgem_json_is_valid_json_with_null_milliseconds(tmp_path, capsys):
    """tmgem's ms and median_ms are NaN, and json.dumps wrote them as bare NaN."""
    _tmgem_folder(tmp_path / "data")
    out = tmp_path / "r.json"
    assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "tmgem",
                 "--method", "carolif", "--json", str(out)]) == 0

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    payload = json.loads(out.read_text(), parse_constant=refuse)
    summary = {s["method"]: s for s in payload["summary"]}
    assert summary["tmgem"]["median_ms"] is None and summary["tmgem"]["mean_crda"] > 0.9
    assert summary["carolif"]["median_ms"] > 0
    assert {i["ms"] is None for i in payload["images"] if i["method"] == "tmgem"} == {True}


def test_the_same_method_twice_is_refused(tmp_path, capsys):
    """--method carolif twice scored it twice and reported 'images 2' for a 1-image folder."""
    make_folder(tmp_path / "data", n=1, missing_gt=False)
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "carolif",
                 "--method", "hough", "--method", "carolif"])
    captured = capsys.readouterr()
    assert code == 2 and captured.err.count("\n") == 1
    assert captured.err == ("error: --method carolif given more than once; give each method "
                            "once\n")
    assert "settings" not in captured.out  # refused before any scoring


def test_an_image_folder_without_images_is_one_error_before_any_output(tmp_path, capsys):
    """The settings block was printed on stdout before the folder's error."""
    (tmp_path / "images").mkdir()
    (tmp_path / "images" / "notes.txt").write_text("no image here")
    (tmp_path / "gt").mkdir()
    code = main(["crbd-eval", "--images", str(tmp_path / "images"), "--gt", str(tmp_path / "gt")])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [
        f"error: no images (.jpg, .jpeg, .png, .bmp) in {tmp_path / 'images'}"]


def _break_second_crp(root):
    """make_folder(n=3) whose second .crp has a negative spacing on its line 5."""
    make_folder(root, n=3, missing_gt=False)
    crp = root / "gt" / "crop_row_001.crp"
    lines = crp.read_text().splitlines()
    lines[4] = "5.0\t-3"
    crp.write_text("\n".join(lines) + "\n")
    return crp


def test_a_bad_crp_stops_the_run_before_any_detection_or_output(tmp_path, capsys):
    """The first image was scored and its .tmg written before the second image's .crp
    stopped the run: a long folder failed late and left part of its results behind."""
    crp = _break_second_crp(tmp_path / "data")
    out = tmp_path / "tmg"
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "carolif",
                 "--save-tmg", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 2 and stdout == ""  # not even the settings
    assert err.strip().splitlines() == [
        f"error: {crp}:5: the row spacing d must be > 0 pixels, got -3"]
    assert not out.exists()  # no folder and no .tmg created


def test_evaluate_folder_reads_every_input_before_the_first_detection(tmp_path, monkeypatch):
    """The API too: a bad last image stops evaluate_folder before any detector has run."""
    from agbot_lite.rows import benchmark
    from agbot_lite.rows.benchmark import check_inputs, evaluate_folder

    make_folder(tmp_path / "data", n=3, missing_gt=False)
    bad = tmp_path / "data" / "images" / "crop_row_002.png"
    bad.write_bytes(b"not an image")
    ran = []
    monkeypatch.setattr(benchmark, "_score_item", lambda *a, **k: ran.append(a) or ([], {},
                                                                                   False, ""))
    with pytest.raises(ValueError, match=re.escape(f"{bad} is not an image OpenCV can decode")):
        check_inputs(tmp_path / "data")
    with pytest.raises(ValueError, match="not an image OpenCV can decode"):
        evaluate_folder(tmp_path / "data", save_tmg=tmp_path / "tmg")
    assert ran == [] and not (tmp_path / "tmg").exists()


def test_a_bad_tmgem_result_stops_the_run_before_any_detection(tmp_path, capsys):
    _tmgem_folder(tmp_path / "data", n=2)
    tmg = tmp_path / "data" / "tmgem" / "crop_row_001.tmg"
    tmg.write_text("1 2 3\n")  # 1 line instead of the image's height
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "carolif",
                 "--method", "tmgem"])
    stdout, err = capsys.readouterr()
    assert code == 2 and stdout == ""
    assert err.strip().splitlines()[-1].startswith(f"error: {tmg}: expected ")
    # without tmgem among the methods its results are not read, so they cannot stop the run
    assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "sliding"]) == 0


def test_a_binary_crp_or_tmg_is_an_error_naming_the_file(tmp_path, capsys):
    """A non-UTF-8 file stopped the run with the codec's message alone, no file name."""
    from agbot_lite.datasets.crbd import read_tmg

    make_folder(tmp_path / "data", n=2, missing_gt=False)
    crp = tmp_path / "data" / "gt" / "crop_row_001.crp"
    crp.write_bytes(b"\xff\xfe\x00 binary")
    assert main(["crbd-eval", "--images", str(tmp_path / "data")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"error: {crp}: not a text file (invalid start byte at byte 0); expected 2 numbers "
        "per line (c d)"]
    tmg = tmp_path / "x.tmg"
    tmg.write_bytes(b"\x80\x81")
    with pytest.raises(ValueError, match=f"^{re.escape(str(tmg))}: not a text file"):
        read_tmg(tmg)


def test_check_inputs_checks_its_arguments_before_reading_any_file(tmp_path):
    """An unknown variant was reported as the first image's error; a misspelt method was
    accepted (and its files never read)."""
    from agbot_lite.rows.benchmark import check_inputs

    make_folder(tmp_path / "data", n=1, missing_gt=False)
    with pytest.raises(ValueError, match="^unknown variant 'nosuch'"):
        check_inputs(tmp_path / "data", variant="nosuch")
    with pytest.raises(ValueError, match="^unknown method 'tmgm'"):
        check_inputs(tmp_path / "data", methods=["carolif", "tmgm"])
    with pytest.raises(TypeError, match="variant must be a Variant"):
        check_inputs(tmp_path / "data", variant=3)


def test_tmgem_without_results_fails_before_the_settings_and_any_folder(tmp_path, capsys):
    make_folder(tmp_path / "data", n=1, missing_gt=False)
    out = tmp_path / "out"
    code = main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "tmgem",
                 "--save-tmg", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 2 and stdout == "" and not out.exists()
    assert err.strip().splitlines() == [
        "error: method 'tmgem' needs its .tmg results: pass --tmgem DIR"]


def test_crbd_eval_reads_each_image_once_per_run_plus_once_before(tmp_path, monkeypatch):
    """check_paths, evaluate_folder and every further seed's run each read every input
    again: five reads an image for --seeds 2.  Now one check, then one read per run."""
    from agbot_lite.datasets.crbd import CRBDItem

    make_folder(tmp_path / "data", n=2, missing_gt=False)
    reads = []
    load = CRBDItem.load_image
    monkeypatch.setattr(CRBDItem, "load_image", lambda self: reads.append(self.name) or load(self))
    assert main(["crbd-eval", "--images", str(tmp_path / "data"), "--method", "sliding",
                 "--method", "carolif", "--seeds", "2"]) == 0
    assert sorted(reads) == sorted(["crop_row_000", "crop_row_001"] * 3)


@pytest.mark.parametrize("kwargs, error, message", [
    (dict(offset=[0.0] * 10), None, None),  # lists are read as arrays
    (dict(offset=np.full(10, np.nan)), ValueError, "offset must be finite"),
    (dict(spacing=np.full(10, np.inf)), ValueError, "spacing must be finite"),
    (dict(spacing=np.full(10, -40.0)), ValueError, "spacing d must be > 0 pixels"),
    (dict(spacing=np.zeros(10)), ValueError, "spacing d must be > 0 pixels"),
    (dict(width=0), ValueError, "width must be an integer >= 1"),
    (dict(width=320.0), ValueError, "width must be an integer >= 1"),
    (dict(height=True, first_row=-9), ValueError, "height must be an integer >= 1"),
    (dict(height=240.5, first_row=230.5), ValueError, "height must be an integer >= 1"),
    (dict(first_row=-5, height=5), ValueError, "first_row must be an integer >= 0"),
    (dict(offset=np.zeros(0), spacing=np.zeros(0), first_row=240), ValueError,
     "at least one ground-truth line"),
    (dict(offset="abcdefghij"), TypeError, "offset must be numbers"),
])
def test_crop_row_truth_refuses_what_read_crp_would_refuse(kwargs, error, message):
    # built directly (by tests, synthetic fields, variants) it took NaN offsets, zero or
    # negative spacings and sizes CRDA and the IoU then used silently; lists were an
    # AttributeError on .shape and a float height gave float image rows, an IndexError later
    from agbot_lite.datasets.crbd import CropRowTruth

    args = dict(offset=np.zeros(10), spacing=np.full(10, 40.0), first_row=230) | kwargs
    if error is None:
        truth = CropRowTruth(**args)
        assert truth.offset.dtype == float and truth.offset.shape == (10,)
        assert crda(np.tile([120.0, 160.0, 200.0], (240, 1)), truth) == 1.0
        return
    with pytest.raises(error, match=message):
        CropRowTruth(**args)


@pytest.mark.parametrize("size", [dict(width=-3), dict(width=0), dict(height=240.5),
                                  dict(height=True), dict(width="320")])
def test_read_crp_refuses_a_bad_image_size_naming_it(tmp_path, size):
    from agbot_lite.datasets.crbd import read_crp

    path = tmp_path / "x.crp"
    path.write_text("5.0\t70.0\n" * 100)
    name = next(iter(size))
    with pytest.raises(ValueError, match=rf"{name} must be an integer >= 1"):
        read_crp(path, **size)


@pytest.mark.parametrize("height", ["240", 240.0, True, 0])
def test_read_tmg_refuses_a_bad_height_naming_it(tmp_path, height):
    """height='240' was 'expected 240 lines x 3 columns, got 240 lines', 240.0 a reshape
    TypeError, True 'expected True lines'."""
    path = tmp_path / "x.tmg"
    path.write_text("100.0\t150.0\t200.0\n" * 240)
    with pytest.raises(ValueError, match=r"height must be an integer >= 1 \(pixels\)"):
        read_tmg(path, height=height)
    assert read_tmg(path, height=np.int64(240)).shape == (240, 3)


@pytest.mark.parametrize("k", ["1", True, np.nan, np.array([0, np.inf]), None])
def test_crop_row_truth_columns_refuses_a_row_index_that_is_not_a_number(k):
    """k='1' was parsed, True read as row 1 and NaN gave a column of NaN, silently."""
    from agbot_lite.datasets.crbd import CropRowTruth

    truth = CropRowTruth(np.zeros(10), np.full(10, 40.0), 230)
    with pytest.raises(ValueError, match="columns: k must be finite row indices"):
        truth.columns(k)
    np.testing.assert_allclose(truth.columns(np.int64(1)), np.full(10, 200.0))
    assert truth.columns(np.array([-1, 0, 1])).shape == (10, 3)


def test_read_crp_and_read_tmg_call_a_folder_a_folder(tmp_path):
    """A folder given as a .crp or .tmg was reported as a file that does not exist."""
    from agbot_lite.datasets.crbd import read_crp

    folder = tmp_path / "crop_row_001.crp"
    folder.mkdir()
    with pytest.raises(IsADirectoryError, match=r"ground-truth file .*crop_row_001\.crp is a "
                                                r"folder, not a file"):
        read_crp(folder)
    with pytest.raises(IsADirectoryError, match=r"result file .*crop_row_001\.crp is a folder"):
        read_tmg(folder)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_tmg(tmp_path / "missing.tmg")


def test_write_tmg_names_a_folder_given_as_the_file(tmp_path):
    """A folder as the path was a raw "[Errno 21] Is a directory"."""
    from agbot_lite.datasets.crbd import write_tmg

    with pytest.raises(IsADirectoryError, match=r"result file .* is a folder, not a file"):
        write_tmg(np.zeros((4, 3)), tmp_path)
