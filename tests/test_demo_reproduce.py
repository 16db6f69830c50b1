"""The ``demo`` and ``reproduce`` commands: bad input, outputs, statuses."""

from __future__ import annotations

import json

import pytest

from agbot_lite.cli import main
from agbot_lite.reproduce import Row, compare, reproduce, status_counts

ALLOWED = {"matched", "matched verified", "documented slip", "reported", "skipped",
           "not available"}


@pytest.mark.parametrize("argv, message", [
    (["demo", "--fault", "broken"], "invalid choice"),
    (["demo", "--frames", "0"], "at least 1"),
    (["demo", "--frames", "many"], "integer"),
])
def test_demo_rejects_bad_arguments(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code != 0
    assert message in capsys.readouterr().err


def test_demo_rejects_an_unwritable_folder(tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    assert main(["demo", "--frames", "2", "--out", str(blocker / "sub"), "--quiet"]) == 2
    assert "output folder" in capsys.readouterr().err
    assert main(["demo", "--frames", "2", "--out", str(blocker), "--quiet"]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_demo_writes_table_and_figures(tmp_path, capsys):
    assert main(["demo", "--frames", "6", "--fault", "occluded", "--out", str(tmp_path),
                 "--quiet"]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"ablation.md", "ablation.json", "frame.png", "timeline.png", "ablation.png"} <= names
    table = json.loads((tmp_path / "ablation.json").read_text())
    assert set(table["measures"]) == {"occluded", "none"}
    stages = [r["stage"] for r in table["table"]]
    assert stages[0].startswith("single camera raw") and "+ fuzzy weighting" in stages
    for row in table["table"]:
        for key, value in row.items():
            if key.endswith(("species", "spray", "herbicide")):
                assert 0.0 <= value <= 1.0
    assert "| stage |" in (tmp_path / "ablation.md").read_text()


def test_compare_statuses():
    assert compare("s", "x", 1.0004, 1.0, 1e-3).status == "matched"
    assert compare("s", "x", 2.0, 1.0, 1e-3, verified=2.0, slip="why").status == "matched verified"
    assert compare("s", "x", 2.0, 1.0, 1e-3, slip="why").status == "documented slip"
    assert compare("s", "x", 3.0, 1.0, 1e-3, verified=2.0).status == "MISMATCH"
    # a NaN or negative tolerance made every row a MISMATCH with reason "tol nan"
    for tol in (float("nan"), -1.0, "1e-3"):
        with pytest.raises(ValueError, match="s / x: tolerance must be a finite number"):
            compare("s", "x", 1.0, 1.0, tol)
    assert compare("s", "x", {"A": 0.5}, {"A": 0.5, "B": 0.0}, 1e-6).status == "matched"


def test_reproduce_without_shared_data():
    rows, info = reproduce(None, only=("ch5", "ch6", "ch7"))
    assert all(isinstance(r, Row) for r in rows)
    counts = status_counts(rows)
    assert set(counts) <= ALLOWED, counts
    assert counts["matched"] >= 15
    assert counts.get("skipped", 0) >= 2  # what needs ../shared says so
    assert info["values"].startswith("quoted")
    by_item = {r.item: r for r in rows}
    assert by_item["eq. 6.29-6.30 BPA of a 100 % ragweed output"].status == "matched"
    assert by_item["example 6.7 entropies (eq. 6.11)"].status == "documented slip"


@pytest.mark.parametrize("only", [
    ("ch8",),        # returned no rows, silently (format_rows then failed on max())
    (),              # ran every chapter, as None does
    "ch5",           # a string: its chapters were found by substring ("ch5" in "ch5")
    ("ch5", "ch5"),  # the progress callback's total counted ch5 twice
    (5,),
])
def test_reproduce_names_a_bad_only(only, monkeypatch):
    import agbot_lite.reproduce as module

    def no_run(*args, **kwargs):
        raise AssertionError("a chapter ran before only was checked")

    for name in ("rows_quality", "rows_evidence", "rows_crop_rows", "rows_weeds", "rows_fuzzy"):
        monkeypatch.setattr(module, name, no_run)
    with pytest.raises(ValueError, match=r"reproduce: only must be a non-empty tuple of "
                                         r"distinct chapters from \['ch3', .*\] or None, got"):
        reproduce(None, only=only)


def test_reproduce_with_shared_data(shared):
    rows, info = reproduce(shared, only=("ch5", "ch6", "ch7"))
    counts = status_counts(rows)
    assert set(counts) <= ALLOWED, [r for r in rows if r.status not in ALLOWED]
    assert info["values"] == "thesis_values.json"
    by_item = {r.item: r for r in rows}
    assert by_item["quoted printed values agree with thesis_values.json"].status == "matched"
    assert by_item["example 6.7 entropies (eq. 6.11)"].status == "matched verified"
    assert by_item["example 6.8 cumulative T1..T4 (table 6.6)"].status == "matched verified"


def test_reproduce_command_bad_shared(tmp_path, capsys):
    assert main(["reproduce", "--shared", str(tmp_path / "nowhere"), "--quiet"]) == 2
    assert "--shared" in capsys.readouterr().err


def test_reproduce_command_writes_json(tmp_path, capsys):
    code = main(["reproduce", "--only", "ch5", "ch6", "--out", str(tmp_path), "--quiet"])
    assert code == 0
    data = json.loads((tmp_path / "reproduce.json").read_text())
    assert data["counts"].get("MISMATCH", 0) == 0 and len(data["rows"]) > 20
    assert "printed" in capsys.readouterr().out


def test_reproduce_crop_rows_without_shared_data():
    rows, _ = reproduce(None, only=("ch3",))
    assert {r.status for r in rows} <= ALLOWED
    items = [r.item for r in rows]
    assert any(i.startswith("table 3.2 mean IoU, carolif") for i in items)
    table34 = [r for r in rows if r.item.startswith("table 3.4")]
    assert len(table34) == 2
    warp, plain = (float(r.computed.split("/")[0]) for r in table34)
    assert warp > plain  # the top view's value, measured (table 3.4)
