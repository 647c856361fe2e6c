"""Run folders appear only when complete; tables are flushed row by row."""

import json

import numpy as np
import pytest

from deafem.results import RunFolder


def test_partial_until_commit(tmp_path):
    f = RunFolder(tmp_path / "run")
    t = f.table("data.csv", ["a_m", "b_N"])
    t.append({"a_m": 1.0, "b_N": 2.0})
    # flushed: a killed run keeps its rows
    assert (tmp_path / "run.partial" / "data.csv").read_text().splitlines() == ["a_m,b_N", "1.0,2.0"]
    assert not (tmp_path / "run").exists()
    f.write_json("summary.json", {"x": np.float64(1.5), "bad": float("nan"), "arr": np.arange(2)})
    f.commit()
    assert (tmp_path / "run" / "data.csv").exists() and not (tmp_path / "run.partial").exists()
    assert json.loads((tmp_path / "run" / "summary.json").read_text()) == {"x": 1.5, "bad": None, "arr": [0, 1]}


def test_rows_must_match_columns(tmp_path):
    t = RunFolder(tmp_path / "r").table("d.csv", ["a"])
    with pytest.raises(KeyError, match="missing"):
        t.append({"b": 1})
