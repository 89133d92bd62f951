"""The learning data: a record per grasp candidate, beside the same rows evaluate writes."""

import json

import numpy as np
import pytest

from reorient.cli import main
from reorient.evaluation.dataset import (
    CANDIDATES_FILE,
    RECORD_KEYS,
    load_columns,
    read_records,
)
from reorient.evaluation.runner import _resume_records, evaluate, read_rows

TIMINGS = {"wall_s", "plan_s", "scene_wall_s"}


def _rows(folder):
    return [{k: v for k, v in r.items() if k not in TIMINGS} for r in read_rows(folder)]


def test_a_dataset_run_keeps_evaluates_rows_and_records_every_candidate(tmp_path, capsys):
    plain, data = tmp_path / "plain", tmp_path / "data"
    evaluate(["rigid"], ["cuboid", "cylinder"], 1, 5, plain, progress=False)
    assert main(["dataset", "--mode", "rigid", "--objects", "cuboid,cylinder", "--trials", "1",
                 "--seed", "5", "--out", str(data), "--no-progress"]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert "candidates over 1 scene rollouts" in printed and "candidates.npz" in printed
    assert _rows(plain / "trials.jsonl") == _rows(data / "trials.jsonl")  # nothing else moved
    records = read_records(data)
    assert records and all(list(r) == list(RECORD_KEYS) for r in records)
    for row in read_rows(data / "trials.jsonl"):
        mine = [r for r in records if r["object_index"] == row["object_index"]]
        assert [r["k"] for r in mine] == list(range(len(mine)))
        executed = [r for r in mine if r["executed"]]
        assert len(executed) == row["pivots"]  # one chosen grasp per pivot executed
        assert all(r["chosen"] and r["verdict"] == "feasible" for r in executed)
        assert all(r["success"] == row["success"] for r in executed)
        assert all(r["initial_gap_m"] == row["initial_gap_m"] for r in mine)
        assert len([r for r in mine if r["verdict"] != "screened"]) == row["grasps_tried"]
    cols, from_lines = load_columns(data), load_columns_from_lines(data)
    assert cols.keys() == from_lines.keys() == set(RECORD_KEYS)
    for key, col in cols.items():
        np.testing.assert_array_equal(col, from_lines[key])
    assert cols["success"].dtype == bool and cols["duration_s"].dtype == float


def load_columns_from_lines(folder):
    (folder / "candidates.npz").rename(folder / "moved.npz")
    try:
        return load_columns(folder)
    finally:
        (folder / "moved.npz").rename(folder / "candidates.npz")


def test_a_resume_keeps_the_records_of_finished_scenes_only(tmp_path):
    path = tmp_path / CANDIDATES_FILE
    lines = [json.dumps({"mode": "slip", "scene": s, "k": k}) for s in (0, 1) for k in (0, 1)]
    path.write_text("\n".join(lines) + '\n{"mode": "slip", "sce')  # a kill cut the last line
    _resume_records(path, {("slip", 0)})
    assert [json.loads(line)["scene"] for line in path.read_text().splitlines()] == [0, 0]


def test_a_folder_with_records_is_not_resumed_without_them(tmp_path):
    evaluate(["slip"], ["cuboid"], 1, 2, tmp_path, progress=False, candidates=True)
    with pytest.raises(ValueError, match="candidates differ"):
        evaluate(["slip"], ["cuboid"], 1, 2, tmp_path, progress=False)


def test_the_records_of_a_scene_are_the_same_on_every_run(tmp_path):
    """Records are deterministic per (seed, scene), like the rows: two runs of the same scene in
    separate folders write the same records, every key but none of the timings."""
    for name in ("a", "b"):
        evaluate(["slip"], ["cuboid"], 1, 4, tmp_path / name, progress=False, candidates=True)
    a, b = read_records(tmp_path / "a"), read_records(tmp_path / "b")
    assert a and a == b
