"""agbot_lite.thesis: the quoted printed numbers are read-only, and every use still reads them."""

from __future__ import annotations

from collections.abc import Mapping

import pytest

from agbot_lite import thesis
from agbot_lite.thesis import PRINTED, TABLE_6_8_PRECISION, TABLE_6_8_RECALL


def _walk(value, path="PRINTED"):
    """Every (path, container) at every level of a table."""
    yield path, value
    if isinstance(value, Mapping):
        for key, item in value.items():
            yield from _walk(item, f"{path}[{key!r}]")
    elif isinstance(value, tuple):
        for k, item in enumerate(value):
            yield from _walk(item, f"{path}[{k}]")


@pytest.mark.parametrize("name", ["PRINTED", "TABLE_6_8_PRECISION", "TABLE_6_8_RECALL",
                                  "SPECIES", "CAMERAS"])
def test_every_table_is_read_only_at_every_level(name):
    for path, value in _walk(getattr(thesis, name), name):
        assert not isinstance(value, (dict, list, set)), f"{path} is a mutable {type(value)}"


def test_an_assignment_to_a_quoted_value_is_a_type_error():
    """PRINTED["table3_2"]["hough"] = 0.9 in one cell changed "the thesis" for every later
    comparison (and the test that checks the quotes), silently."""
    with pytest.raises(TypeError, match="does not support item assignment"):
        PRINTED["table3_2"]["hough"] = 0.9
    with pytest.raises(TypeError, match="does not support item assignment"):
        PRINTED["new"] = {}
    with pytest.raises(TypeError, match="does not support item assignment"):
        TABLE_6_8_RECALL["pigweed"] = 1.0
    with pytest.raises(TypeError, match="does not support item assignment"):
        PRINTED["ex6_7"]["sensors"][0]["A"] = 1.0
    with pytest.raises(AttributeError, match="append"):
        PRINTED["ex6_7"]["d"].append(0.0)
    assert PRINTED["table3_2"]["hough"] == 0.58 and TABLE_6_8_RECALL["pigweed"] == 0.89


def test_the_read_only_tables_work_where_dicts_did():
    from agbot_lite.classifiers import ThesisConfusionClassifier
    from agbot_lite.evidence import MassFunction, bpa_from_classifier
    from agbot_lite.reproduce import compare

    assert TABLE_6_8_PRECISION == {"cocklebur": 0.94, "pigweed": 0.94, "ragweed": 0.96}
    copy = dict(PRINTED["table7_1"])  # an editable copy, as the module docstring says
    copy["ransac"] = 0.0
    assert PRINTED["table7_1"]["ransac"] == 1.715
    m = bpa_from_classifier({"ragweed": 1.0}, thesis.SPECIES, TABLE_6_8_PRECISION,
                            TABLE_6_8_RECALL)
    assert m["ragweed"] == pytest.approx(PRINTED["eq6_29"]["bpa"]["ragweed"], abs=1e-4)
    assert MassFunction("ABC", PRINTED["ex6_7"]["sensors"][0])["A"] == 0.41
    # a mapping, not only a dict: the recall table itself was refused as "not a dict"
    assert ThesisConfusionClassifier(recall=TABLE_6_8_RECALL).recall == dict(TABLE_6_8_RECALL)
    # reproduce compares and prints the read-only tables as it did the dicts
    row = compare("s", "table 7.1", dict(PRINTED["table7_1"]), PRINTED["table7_1"], 1e-9)
    assert row.status == "matched" and row.printed.startswith("{least_squares: 1.621")
    assert compare("s", "d", list(PRINTED["ex6_7"]["d"]), PRINTED["ex6_7"]["d"]).status \
        == "matched"
