"""The evaluation's files, resume behaviour, intervals and the command line."""

import json

import pytest

from reorient.cli import main
from reorient.evaluation import TRIAL_KEYS, evaluate, read_rows, summarize, wilson_interval
from reorient.recording import verify_recording
from reorient.sampling import sample_scene, scene_rng


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert lo == pytest.approx(0.7225, abs=1e-4) and hi == pytest.approx(1.0)
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)


def test_scene_draw_depends_only_on_seed_and_index():
    a = sample_scene(["cuboid", "cylinder"], scene_rng(7, 3))
    b = sample_scene(["cuboid", "cylinder"], scene_rng(7, 3))
    c = sample_scene(["cuboid", "cylinder"], scene_rng(7, 4))
    assert all((p.X_WO == q.X_WO).all() and p.spec == q.spec for p, q in zip(a, b, strict=True))
    assert not (a[0].X_WO == c[0].X_WO).all()


def test_evaluate_writes_rows_and_summary_and_resumes(tmp_path):
    out = tmp_path / "eval"
    summary = evaluate(["rigid"], ["cuboid"], trials=2, seed=3, out=out, progress=False)
    rows = read_rows(out / "trials.jsonl")
    assert len(rows) == 2 and [r["scene"] for r in rows] == [0, 1]
    for row in rows:
        assert set(TRIAL_KEYS) <= set(row)
        assert row["mode"] == "rigid" and row["object"] == "cuboid" and row["seed"] == 3
    s = summary["rigid"]["cuboid"]
    assert s["trials"] == 2 and s["successes"] == sum(r["success"] for r in rows)
    assert set(s) >= {"trials", "successes", "success_rate", "ci95", "seed_score_mean",
                      "tilt_deg_median", "position_error_m_median"}  # fmt: skip
    assert json.loads((out / "summary.json").read_text())["rigid"]["cuboid"] == s
    # A killed run leaves a truncated line; the rerun ignores it and only runs the missing scene.
    with (out / "trials.jsonl").open("a") as fh:
        fh.write('{"object": "cub')
    evaluate(["rigid"], ["cuboid"], trials=3, seed=3, out=out, progress=False)
    rows = read_rows(out / "trials.jsonl")
    assert sorted(r["scene"] for r in rows) == [0, 1, 2]
    assert summarize(rows)["rigid"]["cuboid"]["trials"] == 3


def test_evaluate_rejects_bad_choices(tmp_path):
    with pytest.raises(ValueError, match="valid kinds"):
        evaluate(["rigid"], ["sphere"], trials=1, seed=0, out=tmp_path, progress=False)
    with pytest.raises(ValueError, match="valid modes"):
        evaluate(["stiff"], ["cuboid"], trials=1, seed=0, out=tmp_path, progress=False)


def test_demo_prints_a_row_per_object_and_writes_a_valid_recording(tmp_path, capsys):
    rrd = tmp_path / "demo.rrd"
    assert main(["demo", "--objects", "cuboid", "--seed", "1", "--rrd", str(rrd)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[:4] == ["mode", "object", "edge", "success"]
    assert out.splitlines()[1].split()[:2] == ["rigid", "cuboid"]
    verify_recording(rrd)


def test_cli_rejects_bad_input_with_the_valid_choices(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["demo", "--objects", "cuboid,sphere"])
    assert exit_.value.code == 2
    assert "valid: cuboid,cylinder,bottle" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["demo", "--mode", "stiff"])
    assert exit_.value.code == 2
    assert "choose from 'rigid', 'slip', 'both'" in capsys.readouterr().err
