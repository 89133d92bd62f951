"""Randomised evaluations, one-factor sweeps, and the Ray backend against the local one."""

import gzip
import json

import pytest

from reorient.cli import main
from reorient.evaluation.runner import TrialsFileWarning, evaluate, read_rows
from reorient.evaluation.sweep import format_sweep, sweep
from reorient.sim.physics import FACTORS
from reorient.sim.randomize import parse_randomization
from reorient.viz.sweep import plot_success_by_factor, plot_sweep_overview, write_sweep_plot

#: Row keys that measure wall time: they differ between any two runs.
TIMING_KEYS = {"plan_s", "wall_s", "scene_wall_s"}
SPEC = {"pad_friction": {"dist": "uniform", "low": 0.8, "high": 1.6},
        "mass_scale": {"dist": "log-uniform", "low": 0.5, "high": 2.0},
        "pose_noise_m": 0.001}  # fmt: skip


def _key(row):
    return row["mode"], row["scene"], row["object_index"]


def _without_timing(rows):
    return sorted(({k: v for k, v in r.items() if k not in TIMING_KEYS} for r in rows), key=_key)


def test_rows_record_the_drawn_factors_and_run_json_the_spec(tmp_path):
    spec = parse_randomization(SPEC)
    evaluate(["slip"], ["cuboid"], 2, seed=5, out=tmp_path, progress=False, randomization=spec)
    rows = read_rows(tmp_path / "trials.jsonl")
    assert len(rows) == 2
    for row in rows:
        drawn = spec.draw(5, row["scene"])
        for name in FACTORS:
            assert row[f"rand_{name}"] == pytest.approx(getattr(drawn, name), abs=1e-6)
    assert rows[0]["rand_pad_friction"] != rows[1]["rand_pad_friction"]
    assert json.loads((tmp_path / "run.json").read_text())["randomize"] == spec.to_json()
    # Another spec in the same folder is another run: refused.
    with pytest.raises(ValueError, match="randomize"):
        evaluate(["slip"], ["cuboid"], 2, seed=5, out=tmp_path, progress=False)


def test_sweep_runs_one_evaluation_per_value_and_resumes(tmp_path, capsys):
    out = tmp_path / "sweep"
    result = sweep("pad_friction", [0.3, 1.5], ["slip"], ["cuboid"], 1, seed=2, out=out,
                   progress=False)  # fmt: skip
    assert [p["dir"] for p in result["points"]] == ["pad_friction=0.3", "pad_friction=1.5"]
    for p in result["points"]:
        rows = read_rows(out / p["dir"] / "trials.jsonl")
        assert [r["rand_pad_friction"] for r in rows] == [p["value"]]
        s = p["results"]["slip"]["cuboid"]
        assert s["trials"] == 1 and s["successes"] == sum(r["success"] for r in rows)
        assert set(s) >= {"success_rate", "ci95", "position_error_m_median", "failures"}
    assert json.loads((out / "sweep.json").read_text()) == result
    assert set(result["below_90"]["slip"]) == {"cuboid"}
    lines = format_sweep(result).splitlines()
    assert lines[0].startswith("pad_friction: success") and len(lines) == 1 + 2 + 1
    assert lines[-1].startswith("slip below 90%: cuboid")
    assert write_sweep_plot(result, out / "sweep.png").stat().st_size > 10_000
    overview = plot_sweep_overview([result, result])  # the README's figure, two columns
    assert len(overview.axes) == 2 and overview.axes[0].get_ylabel() == "slip: success [%]"
    rows = [r for p in result["points"] for r in read_rows(out / p["dir"] / "trials.jsonl")]
    by_factor = plot_success_by_factor(rows, ["pad_friction", "mass_scale"], bins=2)
    assert sum(ax.get_visible() for ax in by_factor.axes) == 2
    capsys.readouterr()
    assert main(["report", str(out), "--markdown"]) == 0  # the README's table of a sweep
    table = capsys.readouterr().out.splitlines()
    assert table[0] == "| pad_friction | slip cuboid |" and table[2].startswith("| 0.3 | ")
    # A rerun finds every scene done and runs nothing.
    again = sweep("pad_friction", [0.3, 1.5], ["slip"], ["cuboid"], 1, seed=2, out=out,
                  progress=False)  # fmt: skip
    assert [p["results"] for p in again["points"]] == [p["results"] for p in result["points"]]
    with pytest.raises(ValueError, match="holds a sweep of pad_friction"):
        sweep("mass_scale", [1.0], ["slip"], ["cuboid"], 1, seed=2, out=out, progress=False)
    with pytest.raises(ValueError, match="valid factors"):
        sweep("gravity", [1.0], ["slip"], ["cuboid"], 1, seed=2, out=tmp_path / "g")
    with pytest.raises(ValueError, match="outside the range"):
        sweep("timestep", [0.002, 0.01], ["slip"], ["cuboid"], 1, seed=2, out=tmp_path / "t")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "--factor", "gravity", "--values", "1"], "invalid choice: 'gravity'"),
        (["sweep", "--factor", "mass_scale", "--values", "a,b"], "expected comma-separated"),
        (["sweep", "--factor", "mass_scale", "--values", "0.5,-1"],
         "mass_scale value = -1 is outside the range (0, 100]"),
        (["evaluate", "--address", "auto"],
         "--address joins a Ray cluster: it needs --backend ray"),
        (["evaluate", "--backend", "spark"], "choose from 'local', 'ray'"),
    ],
)  # fmt: skip
def test_bad_sweep_and_backend_arguments_give_one_line(tmp_path, argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and len(err.strip().splitlines()) == 1, err
    assert message in err


def test_a_malformed_randomize_file_is_refused_with_its_place(tmp_path, capsys):
    bad = tmp_path / "spec.toml"
    bad.write_text('mass_scale = { dist = "uniform", low = 2, high = 1 }\n')
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--randomize", str(bad), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert f"--randomize {bad}: [mass_scale]: low (2) must be below high (1)" in err


def test_ray_backend_rows_equal_the_local_rows(tmp_path):
    pytest.importorskip("ray")
    spec = parse_randomization(SPEC)
    args = (["slip"], ["cuboid", "cylinder"], 2)
    evaluate(*args, seed=8, out=tmp_path / "local", workers=2, progress=False,
             randomization=spec)  # fmt: skip
    evaluate(*args, seed=8, out=tmp_path / "ray", workers=2, progress=False,
             randomization=spec, backend="ray")  # fmt: skip
    local = read_rows(tmp_path / "local" / "trials.jsonl")
    ray_rows = read_rows(tmp_path / "ray" / "trials.jsonl")
    assert len(local) == 4 and _without_timing(ray_rows) == _without_timing(local)
    run = json.loads((tmp_path / "ray" / "run.json").read_text())
    assert run == json.loads((tmp_path / "local" / "run.json").read_text())


def test_gzipped_trials_are_read_when_the_plain_file_is_absent(tmp_path):
    rows = [{"mode": "slip", "scene": i, "seed": 0, "object_index": 0} for i in range(3)]
    text = "".join(json.dumps(r) + "\n" for r in rows)
    with gzip.open(tmp_path / "trials.jsonl.gz", "wt") as fh:
        fh.write(text + '{"cut')
    with pytest.warns(TrialsFileWarning, match="line 4"):
        assert read_rows(tmp_path / "trials.jsonl") == rows
    (tmp_path / "trials.jsonl").write_text(text[: text.index("\n") + 1])
    assert read_rows(tmp_path / "trials.jsonl") == rows[:1]  # the plain file wins
