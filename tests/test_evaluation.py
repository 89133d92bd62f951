"""The evaluation's files, resume behaviour, intervals and the command line."""

import json
import time
from pathlib import Path

import pytest

from reorient.cli import main
from reorient.evaluation import runner
from reorient.evaluation.report import format_summary
from reorient.evaluation.runner import TrialsFileWarning, evaluate, folder_lock, read_rows
from reorient.evaluation.stats import rate_text, summarize, wilson_interval
from reorient.geometry.footprint import footprint, polygon_gap
from reorient.rollout.recording import verify_recording
from reorient.rollout.rows import PIVOT_KEYS, ROW_KEYS
from reorient.sim.sampling import BASE_FOOTPRINT, CLEARANCE, sample_scene, scene_rng
from reorient.viz.evaluation import radial_angle_deg


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert lo == pytest.approx(0.7225, abs=1e-4) and hi == pytest.approx(1.0)
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)


def test_rate_text_prints_the_rate_and_its_wilson_interval_in_whole_percent():
    assert rate_text(30, 30) == "30/30 (100%, 89-100)"
    assert rate_text(27, 30) == "27/30 (90%, 74-97)"
    assert rate_text(0, 0) == "-"


def test_scene_draw_depends_only_on_seed_and_index():
    a = sample_scene(["cuboid", "cylinder"], scene_rng(7, 3))
    b = sample_scene(["cuboid", "cylinder"], scene_rng(7, 3))
    c = sample_scene(["cuboid", "cylinder"], scene_rng(7, 4))
    assert all((p.X_WO == q.X_WO).all() and p.spec == q.spec for p, q in zip(a, b, strict=True))
    assert not (a[0].X_WO == c[0].X_WO).all()


def test_a_crowded_draw_keeps_min_gap_between_objects_and_clearance_from_the_base():
    kinds = ["cuboid", "cylinder", "bottle", "cuboid", "sugar_box", "cylinder"]  # repeats: six
    gaps = []
    for index in range(6):
        placed = sample_scene(kinds, scene_rng(11, index), min_gap=0.005)
        assert [p.spec.kind for p in placed] == kinds
        assert placed[0].spec != placed[3].spec  # each repeat drawn on its own
        prints = [footprint(p.spec, p.X_WO) for p in placed]
        assert all(polygon_gap(fp, BASE_FOOTPRINT) >= CLEARANCE for fp in prints)
        gaps += [polygon_gap(a, b) for k, a in enumerate(prints) for b in prints[:k]]
    assert min(gaps) >= 0.005
    # The default gap draws the scenes of before the option, the same as asking for it.
    a = sample_scene(["cuboid", "cylinder"], scene_rng(7, 3))
    b = sample_scene(["cuboid", "cylinder"], scene_rng(7, 3), min_gap=CLEARANCE)
    assert all((p.X_WO == q.X_WO).all() for p, q in zip(a, b, strict=True))


@pytest.mark.parametrize(
    ("kinds", "min_gap", "message"),
    [
        (["cuboid"] * 7, CLEARANCE, r"a scene holds 1 to 6 objects, got 7"),
        ([], CLEARANCE, r"a scene holds 1 to 6 objects, got 0"),
        (["cuboid"], -0.001, r"min_gap must be a gap >= 0 m between footprints, got -0\.001"),
    ],
)
def test_the_sampler_refuses_what_it_cannot_draw(kinds, min_gap, message):
    with pytest.raises(ValueError, match=message):
        sample_scene(kinds, scene_rng(0, 0), min_gap=min_gap)


def test_a_run_folder_records_a_crowded_gap_and_refuses_another(tmp_path, capsys):
    out = tmp_path / "crowded"
    with pytest.raises(ValueError, match=r"min_gap differ"):
        evaluate(["slip"], ["cuboid"], 1, seed=0, out=out, progress=False, min_gap=0.005)
        evaluate(["slip"], ["cuboid"], 1, seed=0, out=out, progress=False)
    assert json.loads((out / "run.json").read_text())["min_gap"] == 0.005
    seven = "--objects=" + ",".join(["cuboid"] * 7)
    for bad, why in (("--min-gap=-1", "expected a gap >= 0"),
                     (seven, "7 objects listed; a scene holds at most 6")):  # fmt: skip
        with pytest.raises(SystemExit) as exit_info:
            main(["evaluate", bad, "--trials", "1", "--out", str(tmp_path / "x")])
        assert exit_info.value.code == 2 and why in capsys.readouterr().err


def test_evaluate_writes_rows_and_summary_and_resumes(tmp_path):
    out = tmp_path / "eval"
    summary = evaluate(["rigid"], ["cuboid"], 2, seed=3, out=out, progress=False)
    rows = read_rows(out / "trials.jsonl")
    assert len(rows) == 2 and [r["scene"] for r in rows] == [0, 1]
    for row in rows:
        assert set(ROW_KEYS) - set(PIVOT_KEYS) <= set(row) <= set(ROW_KEYS)
        assert row["mode"] == "rigid" and row["object"] == "cuboid" and row["seed"] == 3
    s = summary["rigid"]["cuboid"]
    assert s["trials"] == 2 and s["successes"] == sum(r["success"] for r in rows)
    assert set(s) >= {"trials", "successes", "success_rate", "ci95", "seed_score_mean",
                      "tilt_deg_median", "position_error_m_median"}  # fmt: skip
    assert json.loads((out / "summary.json").read_text())["rigid"]["cuboid"] == s
    # A killed run leaves a truncated line; the rerun ignores it and only runs the missing scene.
    with (out / "trials.jsonl").open("a") as fh:
        fh.write('{"object": "cub')
    again = evaluate(["rigid"], ["cuboid"], trials=3, seed=3, out=out, progress=False)
    rows = read_rows(out / "trials.jsonl")
    assert sorted(r["scene"] for r in rows) == [0, 1, 2]
    assert summarize(rows)["rigid"]["cuboid"]["trials"] == 3
    # The summary's wall time is that of both runs.
    assert summary["runs"] == 1 and again["runs"] == 2
    assert again["wall_s"] >= summary["wall_s"] > 0
    assert json.loads((out / "summary.json").read_text())["wall_s"] == again["wall_s"]


def _fake_scenes(monkeypatch, sleep_s: float = 0.0, stop_at: int = -1) -> list[tuple[str, int]]:
    """Replace the simulation by rows made up at once (after ``sleep_s``; Ctrl-C in call
    ``stop_at``); returns the ``(mode, scene)`` s run."""
    calls: list[tuple[str, int]] = []

    def fake(
        mode,
        objects,
        seed,
        index,
        placed=None,
        randomization=None,
        perception=None,
        initial="lying",
        path_search="grid",
        min_gap=0.02,
        critic=None,
    ):
        time.sleep(sleep_s)
        if len(calls) == stop_at:
            raise KeyboardInterrupt
        calls.append((mode, index))
        kinds = list(objects) if placed is None else [p.spec.kind for p in placed]
        return [{"object": k, "mode": mode, "object_index": j, "success": True, "failure": "",
                 "detail": f"call {len(calls)}", "sim_s": 1.0, "scene": index, "seed": seed}
                for j, k in enumerate(kinds)]  # fmt: skip

    monkeypatch.setattr(runner, "run_one_scene", fake)
    return calls


def _keys(rows):
    return [(r["mode"], r["scene"], r["object_index"]) for r in rows]


def test_read_rows_warns_about_each_unreadable_line_and_keeps_the_rest(tmp_path):
    rows = [{"mode": "slip", "scene": i, "object_index": 0, "note": "x" * 20} for i in range(4)]
    lines = [json.dumps(r) for r in rows]
    path = tmp_path / "trials.jsonl"
    # Line 2 was cut in half (by an old run that appended after it), the last line too.
    path.write_text("\n".join([lines[0], lines[1][:30], lines[2], lines[3], lines[3][:17]]))
    with pytest.warns(TrialsFileWarning, match=r"trials\.jsonl line \d: not a JSON row") as caught:
        got = read_rows(path)
    assert got == [rows[0], rows[2], rows[3]]
    messages = [str(w.message) for w in caught]
    assert messages == [
        f"{path} line 2: not a JSON row (cut short? 30 characters); skipped",
        f"{path} line 5: not a JSON row (cut short? 17 characters); skipped",
    ]
    assert read_rows(tmp_path / "missing.jsonl") == []


def test_a_resume_reruns_a_scene_whose_rows_were_cut_and_loses_none(tmp_path, monkeypatch):
    calls = _fake_scenes(monkeypatch)
    out, kinds, modes = tmp_path / "cut", ["cuboid", "cylinder", "bottle"], ["rigid", "slip"]
    evaluate(modes, kinds, 2, seed=1, out=out, progress=False)
    path = out / "trials.jsonl"
    lines = path.read_text().splitlines()
    assert len(lines) == 12 and len(calls) == 4
    # A kill cut the last scene's block (slip scene 1): its last row is missing and the one before
    # is cut in half; an old run had cut rigid scene 0's second row and appended after it.
    cut = [*lines[:1], lines[1][:40], *lines[2:10], lines[10][:25]]
    path.write_text("\n".join(cut))
    calls.clear()
    with pytest.warns(TrialsFileWarning) as caught:
        again = evaluate(modes, kinds, 2, seed=1, out=out, progress=False)
    messages = "\n".join(str(w.message) for w in caught)
    assert "line 2: not a JSON row" in messages
    assert "rigid scene 0 (rows for object indices [0, 2] of 3)" in messages
    assert "slip scene 1 (rows for object indices [0] of 3)" in messages
    assert calls == [("rigid", 0), ("slip", 1)]  # only the cut scenes, each once
    rows = read_rows(path)  # no warning: the file is clean again
    assert sorted(_keys(rows)) == sorted((m, i, j) for m in modes for i in range(2)
                                         for j in range(3))  # fmt: skip
    # The finished scenes are kept as they were; the cut ones are whole, from the rerun.
    assert path.read_text().splitlines()[:6] == [lines[i] for i in (3, 4, 5, 6, 7, 8)]
    redone = [r for r in rows if (r["mode"], r["scene"]) in calls]
    assert len(redone) == 6 and {r["detail"] for r in redone} == {"call 1", "call 2"}
    assert again["rigid"]["cuboid"]["trials"] == again["slip"]["bottle"]["trials"] == 2
    # A further rerun finds everything done and changes nothing.
    before = path.read_text()
    evaluate(modes, kinds, 2, seed=1, out=out, progress=False)
    assert path.read_text() == before and calls == [("rigid", 0), ("slip", 1)]


def test_a_resume_of_a_scene_file_run_counts_each_scene_s_objects(tmp_path, monkeypatch):
    calls = _fake_scenes(monkeypatch)
    cylinder = {"kind": "cylinder", "dimensions": [0.025, 0.12], "position": [0.5, 0.0],
                "orientation": [0.7071068, 0.7071068, 0.0, 0.0]}  # fmt: skip
    cuboid = {**cylinder, "kind": "cuboid", "dimensions": [0.05, 0.06, 0.1], "position": [0.5, 0.2]}
    scenes = tmp_path / "scenes.json"
    scenes.write_text(json.dumps({"scenes": [{"objects": [cylinder]},
                                             {"objects": [cylinder, cuboid]}]}))  # fmt: skip
    out = tmp_path / "file_run"
    evaluate(["slip"], None, None, seed=0, out=out, progress=False, scene_file=scenes)
    path = out / "trials.jsonl"
    lines = path.read_text().splitlines()
    assert _keys(read_rows(path)) == [("slip", 0, 0), ("slip", 1, 0), ("slip", 1, 1)]
    path.write_text("\n".join(lines[:2]) + "\n")  # scene 1 lost its second row
    with pytest.warns(
        TrialsFileWarning, match=r"slip scene 1 \(rows for object indices \[0\] of 2"
    ):
        evaluate(["slip"], None, None, seed=0, out=out, progress=False, scene_file=scenes)
    assert _keys(read_rows(path)) == [("slip", 0, 0), ("slip", 1, 0), ("slip", 1, 1)]
    assert calls == [("slip", 0), ("slip", 1), ("slip", 1)]


def test_the_summary_adds_up_the_wall_time_of_every_run(tmp_path, monkeypatch):
    _fake_scenes(monkeypatch, sleep_s=0.05)
    out = tmp_path / "timed"
    first = evaluate(["rigid"], ["cuboid"], 2, seed=2, out=out, progress=False)
    assert first["runs"] == 1 and first["wall_s"] >= 0.1
    path = out / "trials.jsonl"
    path.write_text(path.read_text().splitlines()[0][:10])  # a kill cut the file short
    second = evaluate(["rigid"], ["cuboid"], 2, seed=2, out=out, progress=False)
    assert second["runs"] == 2 and second["wall_s"] >= first["wall_s"] + 0.1
    assert json.loads((out / "summary.json").read_text()) == second
    # A summary written while a run was going on (then killed) counts too.
    stored = {**second, "wall_s": 100.0, "runs": 3}
    (out / "summary.json").write_text(json.dumps(stored))
    third = evaluate(["rigid"], ["cuboid"], 3, seed=2, out=out, progress=False)
    assert third["runs"] == 4 and 100.05 <= third["wall_s"] < 110
    # A rerun with nothing left to do adds neither a run nor time.
    assert evaluate(["rigid"], ["cuboid"], 3, seed=2, out=out, progress=False)["runs"] == 4


def test_an_interrupted_run_leaves_a_summary_with_its_time(tmp_path, monkeypatch):
    calls = _fake_scenes(monkeypatch, sleep_s=0.05, stop_at=2)
    out = tmp_path / "stopped"
    with pytest.raises(KeyboardInterrupt):
        evaluate(["rigid"], ["cuboid"], 4, seed=2, out=out, progress=False)
    stopped = json.loads((out / "summary.json").read_text())
    assert stopped["runs"] == 1 and stopped["rigid"]["cuboid"]["trials"] == 2
    assert stopped["wall_s"] >= 0.1
    assert calls == [("rigid", 0), ("rigid", 1)]
    _fake_scenes(monkeypatch, sleep_s=0.05)  # the resume runs the other two
    resumed = evaluate(["rigid"], ["cuboid"], 4, seed=2, out=out, progress=False)
    assert resumed["runs"] == 2 and resumed["rigid"]["cuboid"]["trials"] == 4
    assert resumed["wall_s"] >= stopped["wall_s"] + 0.1


def test_evaluate_rejects_bad_choices(tmp_path):
    with pytest.raises(ValueError, match="valid kinds"):
        evaluate(["rigid"], ["sphere"], trials=1, seed=0, out=tmp_path, progress=False)
    with pytest.raises(ValueError, match="valid modes"):
        evaluate(["stiff"], ["cuboid"], trials=1, seed=0, out=tmp_path, progress=False)


def test_demo_prints_a_row_per_object_and_writes_a_valid_recording(tmp_path, capsys):
    rrd = tmp_path / "demo.rrd"
    argv = ["demo", "--mode", "rigid", "--objects", "cuboid", "--seed", "1", "--rrd", str(rrd)]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["mode", "object", "edge", "upright"]
    assert set(lines[1]) == {"-"} and lines[2].split()[:2] == ["rigid", "cuboid"]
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


def test_a_killed_evaluation_resumes_without_repeating_or_losing_a_scene(tmp_path):
    """Kill a real ``evaluate`` process with SIGKILL after its first scene, then rerun it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "killed"
    args = ["evaluate", "--mode", "slip", "--objects", "cylinder", "--trials", "4", "--seed", "5",
            "--out", str(out), "--no-progress", "--no-plots"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "reorient", *args], env=os.environ.copy())
    path = out / "trials.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and path.read_text().count("\n") >= 1:
            proc.send_signal(signal.SIGKILL)
            break
        time.sleep(0.01)
    assert proc.wait(timeout=30) == -signal.SIGKILL, "the run ended before it could be killed"
    before = read_rows(path)
    assert 1 <= len(before) < 4
    assert main(args) == 0
    after = read_rows(path)
    assert sorted(r["scene"] for r in after) == [0, 1, 2, 3]  # each scene exactly once
    assert after[: len(before)] == before  # finished scenes kept, not rerun


def test_results_do_not_depend_on_the_number_of_workers(tmp_path):
    timing = {"plan_s", "wall_s", "scene_wall_s"}

    def rows(workers):
        out = tmp_path / f"w{workers}"
        evaluate(["slip"], ["cylinder"], 2, 4, out, workers=workers, progress=False)
        got = sorted(read_rows(out / "trials.jsonl"), key=lambda r: r["scene"])
        return [{k: v for k, v in r.items() if k not in timing} for r in got]

    assert rows(1) == rows(2)


def test_scene_file_evaluation_plots_and_report(tmp_path, capsys):
    scene = {"kind": "cylinder", "dimensions": [0.025, 0.12], "position": [0.5, 0.0],
             "orientation": [0.7071068, 0.7071068, 0.0, 0.0]}  # fmt: skip
    path = tmp_path / "scenes.json"
    path.write_text(json.dumps({"scenes": [{"objects": [scene]}]}))
    out = tmp_path / "file_run"
    assert main(["evaluate", "--mode", "slip", "--scene", str(path), "--out", str(out),
                 "--no-progress", "--markdown"]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert printed.startswith("| mode | object | trials | success | 95% CI |")
    (row,) = read_rows(out / "trials.jsonl")
    assert row["object"] == "cylinder" and row["scene"] == 0
    assert row["initial_x_m"] == pytest.approx(0.5, abs=0.01)
    assert row["initial_tilt_deg"] == pytest.approx(90.0, abs=1.0)
    assert sorted(p.name for p in (out / "plots").iterdir()) == [
        "errors.png", "failure_map.png", "radial_angle.png", "reach_map.png", "success.png",
        "success_by_gap.png", "success_by_height.png", "success_by_position.png"]  # fmt: skip
    assert json.loads((out / "run.json").read_text())["scene_file"] == "scenes.json"
    # The same folder refuses another run; report reprints the table from the rows.
    with pytest.raises(ValueError, match="holds results of a different run"):
        evaluate(["slip"], ["cuboid"], 1, 0, out, progress=False)
    assert main(["report", str(out)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split()[:3] == ["mode", "object", "trials"]
    assert table[1].split()[:3] == ["slip", "cylinder", "1"]


def test_evaluate_cli_rejects_a_malformed_scene_file_and_mixed_inputs(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text('{"scenes": [{"objects": [{"kind": "cone"}]}]}')
    for extra in ([], ["--objects", "cuboid"]):
        with pytest.raises(SystemExit) as exit_:
            main(["evaluate", "--scene", str(path), "--out", str(tmp_path / "x"), *extra])
        assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "bad.json: scenes[0].objects[0]: missing key(s) ['position', 'orientation']" in err
    assert "--objects and --scene exclude each other" in err


def test_format_summary_markdown_has_one_row_per_mode_and_class():
    rows = [
        {"mode": m, "object": k, "scene": i, "success": i % 2 == 0, "failure": "" if i % 2 == 0
         else "ik", "seed_score": 50.0, "tilt_deg": 1.0, "position_error_m": 0.001,
         "yaw_error_deg": 0.5, "sim_s": 1.0, "cycle_s": 8.0 if i % 2 == 0 else None}
        for m in ("rigid", "slip") for k in ("cuboid", "bottle") for i in range(4)
    ]  # fmt: skip
    rows.append({**rows[0], "scene": 9, "success": False, "failure": "already_upright"})
    summary = summarize(rows)
    assert summary["rigid"]["cuboid"]["trials"] == 4  # the upright one is not a trial
    assert summary["rigid"]["cuboid"]["excluded"] == {"already_upright": 1}
    assert summary["rigid"]["cuboid"]["cycle_s_median"] == 8.0  # over the executed ones
    table = format_summary(summary, markdown=True).splitlines()
    assert len(table) == 2 + 4
    assert table[2] == ("| rigid | cuboid | 4 | 2 (50.0%) | [15.0, 85.0] | 50.0 | 1.00 | 1.0 "
                        "| 0.50 | 8.0 | ik 2, already_upright 1 (excluded) |")  # fmt: skip


def test_position_and_yaw_medians_are_over_the_objects_moved():
    """A class where most objects failed before anything moved: they are 0 mm from their own
    goal, and the medians must not count them (the header says so)."""
    moved = {"mode": "slip", "object": "cuboid", "success": True, "failure": "", "sim_s": 1.0,
             "tilt_deg": 1.0, "position_error_m": 0.004, "yaw_error_deg": 2.0, "cycle_s": 5.0,
             "pivots": 1}  # fmt: skip
    still = {**moved, "success": False, "failure": "ik", "tilt_deg": 90.0, "cycle_s": None,
             "position_error_m": 0.0, "yaw_error_deg": 0.0, "pivots": 0}  # fmt: skip
    rows = [{**moved, "scene": 0}] + [{**still, "scene": i} for i in range(1, 4)]
    s = summarize(rows)["slip"]["cuboid"]
    assert s["position_error_m_median"] == 0.004 and s["yaw_error_deg_median"] == 2.0
    assert s["tilt_deg_median"] == 90.0  # over every trial
    old = [{k: v for k, v in r.items() if k != "pivots"} for r in rows]  # rows before the key
    assert summarize(old)["slip"]["cuboid"]["position_error_m_median"] == 0.004
    assert "pos mm (moved)" in format_summary(summarize(rows))


def test_the_committed_study_matches_its_rows_and_size():
    """data/results/study is what `evaluate --trials 300 --mode both` wrote: its summary is the
    summary of its rows, every class has at least 300 trials per grasp model, and the run is the
    documented one (regenerate with the command in the README)."""
    folder = Path(__file__).resolve().parents[1] / "data" / "results" / "study"
    rows = read_rows(folder / "trials.jsonl")
    stored = json.loads((folder / "summary.json").read_text())
    again = summarize(rows)
    for mode in ("rigid", "slip"):
        assert again[mode] == stored[mode]
        for kind in ("cuboid", "cylinder", "bottle"):
            assert stored[mode][kind]["trials"] >= 300
    assert json.loads((folder / "run.json").read_text())["seed"] == stored["run"]["seed"] == 0
    assert len({(r["mode"], r["scene"], r["object_index"]) for r in rows}) == len(rows)


def test_a_run_folder_refuses_a_run_that_differs_only_by_a_default(tmp_path):
    """run.json stores the path search, default included, and a folder without the key (made
    before the grid search became the default) is a local search's: a default (grid) run into
    it is refused, naming the key, and so is a local run into a grid run's folder."""
    out = tmp_path / "grid_run"
    evaluate(["slip"], ["cuboid"], 1, 0, out, progress=False)
    assert json.loads((out / "run.json").read_text())["path_search"] == "grid"
    with pytest.raises(ValueError, match="path_search differ"):
        evaluate(["slip"], ["cuboid"], 1, 0, out, progress=False, path_search="local")
    old = tmp_path / "old_run"
    evaluate(["slip"], ["cuboid"], 1, 0, old, progress=False, path_search="local")
    run = json.loads((old / "run.json").read_text())
    del run["path_search"]  # as a folder from before the key was stored
    (old / "run.json").write_text(json.dumps(run))
    with pytest.raises(ValueError, match="path_search differ"):
        evaluate(["slip"], ["cuboid"], 1, 0, old, progress=False)
    evaluate(["slip"], ["cuboid"], 1, 0, old, progress=False, path_search="local")  # resumes
    with pytest.raises(ValueError, match="valid: \\('local', 'grid'\\)"):
        evaluate(["slip"], ["cuboid"], 1, 0, tmp_path / "other", progress=False, path_search="x")


def test_a_run_folder_is_held_by_one_evaluation_at_a_time(tmp_path):
    """A second evaluate into a folder another one holds is refused, naming the holder; the
    lock goes with its holder (here released on leaving the block, as on a kill)."""
    out = tmp_path / "held"
    out.mkdir()
    with folder_lock(out), pytest.raises(ValueError, match="in use by another evaluate"):
        evaluate(["slip"], ["cuboid"], 1, 0, out, progress=False)
    evaluate(["slip"], ["cuboid"], 1, 0, out, progress=False)  # free again
    assert len(read_rows(out / "trials.jsonl")) == 1


def test_repeated_rows_are_read_once_with_a_warning(tmp_path):
    """Two runs that appended the same scene to one file (before folders were locked) are
    counted once: the first row of each (seed, scene, object, mode) is kept."""
    rows = [
        {"seed": 0, "scene": 0, "object_index": 0, "mode": "slip", "success": True},
        {"seed": 0, "scene": 0, "object_index": 1, "mode": "slip", "success": False},
        {"seed": 0, "scene": 0, "object_index": 0, "mode": "slip", "success": False},
    ]
    path = tmp_path / "trials.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    with pytest.warns(TrialsFileWarning, match="1 repeated rows"):
        got = read_rows(path)
    assert [r["success"] for r in got] == [True, False]


def test_the_radial_angle_folds_only_objects_upright_either_way():
    """A scan, upright one way only (cap or opening up), keeps its angle in [0, 180]: its up axis
    pointing at the base is 180 deg, as the bottle's; a cuboid's is folded to 0."""
    at_base = {"initial_x_m": 0.5, "initial_y_m": 0.0, "initial_heading_deg": 180.0}
    assert radial_angle_deg({**at_base, "object": "sugar_box"}) == pytest.approx(180.0)
    assert radial_angle_deg({**at_base, "object": "bottle"}) == pytest.approx(180.0)
    assert radial_angle_deg({**at_base, "object": "cuboid"}) == pytest.approx(0.0)
