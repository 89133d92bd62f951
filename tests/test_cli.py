"""The command line: one-line errors with exit status 2, a clean Ctrl-C, the demo's summary."""

import json

import pytest

import reorient.cli
from reorient.cli import main


def _fails(argv, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert len(err.strip().splitlines()) == 1, err  # one line, no usage block or traceback
    return err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["demo", "--seed", "-1"], "argument --seed: must be 0 or more, got -1"),
        (["demo", "--seed", "x"], "argument --seed: expected a whole number, got 'x'"),
        (["evaluate", "--trials", "0"], "argument --trials: must be at least 1, got 0"),
        (["evaluate", "--workers", "-2"], "argument --workers: must be 0 or more, got -2"),
        (["demo", "--mode", "stiff"], "choose from 'rigid', 'slip', 'both'"),
        (["demo", "--objects", "cuboid,sphere"], "valid: cuboid,cylinder,bottle"),
        (["demo", "--perception", "lidar"], "choose from 'truth', 'depth'"),
        (["evaluate", "--segmentation", "oracle"], "choose from 'geometric', 'render'"),
        (["demo", "--perception", "depth", "--depth-noise", "-1"], "depth noise must be >= 0 mm"),
        (["evaluate", "--path-search", "global"], "choose from 'local', 'grid'"),
    ],
)
def test_bad_arguments_give_one_line_and_status_2(argv, message, capsys):
    assert message in _fails(argv, capsys)


def test_unwritable_outputs_are_refused_before_anything_runs(capsys):
    err = _fails(["demo", "--mode", "slip", "--rrd", "/proc/no/demo.rrd"], capsys)
    assert "--rrd /proc/no/demo.rrd: cannot write there" in err
    err = _fails(["demo", "--mode", "slip", "--video", "/proc/no/demo.mp4"], capsys)
    assert "--video /proc/no/demo.mp4: cannot write there" in err
    err = _fails(["evaluate", "--objects", "cuboid", "--trials", "1", "--out", "/proc/no"], capsys)
    assert "--out /proc/no: cannot write there" in err


def test_ctrl_c_during_evaluate_says_how_to_resume(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    out.mkdir()
    row = {"mode": "rigid", "scene": 0, "seed": 0, "object_index": 0}
    (out / "trials.jsonl").write_text(json.dumps(row) + "\n")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(reorient.cli, "evaluate", interrupted)
    code = main(["evaluate", "--objects", "cuboid", "--trials", "3", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 130
    assert f"interrupted: 1 scene rollouts are saved in {out}; run the same command" in err


def test_demo_prints_a_legend_and_a_summary_line(tmp_path, capsys):
    rrd = tmp_path / "demo.rrd"
    argv = ["demo", "--mode", "slip", "--objects", "cuboid", "--seed", "1", "--rrd", str(rrd)]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["mode", "object", "edge", "upright"]
    assert all(len(line) <= reorient.cli.WIDTH for line in lines if "recording" not in line)
    assert any(line.startswith("edge: the box edge pivoted about") for line in lines)
    assert lines[-1] == "slip: 1/1 upright"
    assert any(line.startswith("open a recording with:") for line in lines)
