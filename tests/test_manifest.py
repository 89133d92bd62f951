"""Provenance of the committed results: ``manifest.json`` and ``scripts/studies.py``, the one
table of every committed result and its command (nothing here runs a study)."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from reorient.evaluation.manifest import (
    PACKAGES,
    code_commit,
    cpu_model,
    package_versions,
    write_manifest,
)

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "studies.py"
RESULTS = REPO / "data" / "results"


def _studies(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], cwd=REPO, capture_output=True, text=True
    )


def _load_studies_module():
    spec = importlib.util.spec_from_file_location("studies_script", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look the module up while the class is made
    spec.loader.exec_module(module)
    return module


def test_write_manifest_writes_every_key_with_its_type(tmp_path):
    path = tmp_path / "deep" / "manifest.json"
    written = write_manifest(path, ["python", "-m", "reorient", "evaluate"], 12.5)
    assert json.loads(path.read_text()) == written
    assert written["command"] == ["python", "-m", "reorient", "evaluate"]
    assert isinstance(written["commit"], str) and len(written["commit"]) == 40
    assert isinstance(written["dirty"], bool)
    assert isinstance(written["wall_s"], float) and written["wall_s"] == 12.5
    assert isinstance(written["started"], str) and written["started"].endswith("+00:00")
    packages = written["packages"]
    assert {"mujoco", "numpy", "python"} <= set(packages) <= {*PACKAGES, "python"}
    assert all(isinstance(v, str) and v for v in packages.values())
    assert packages == package_versions()
    cpu = written["cpu"]
    assert cpu["model"] == cpu_model() and isinstance(cpu["model"], str) and cpu["model"]
    assert isinstance(cpu["usable_cores"], int) and cpu["usable_cores"] >= 1


def test_write_manifest_takes_the_start_state_and_extra_keys(tmp_path):
    code = {"commit": "0" * 40, "dirty": True}
    out = write_manifest(tmp_path / "m.json", ("a", 1), 3, started="2026-01-01T00:00:00+00:00",
                         code=code, extra={"outputs": ["x"]})  # fmt: skip
    assert out["command"] == ["a", "1"] and out["wall_s"] == 3.0
    assert (out["commit"], out["dirty"], out["outputs"]) == ("0" * 40, True, ["x"])
    assert out["started"] == "2026-01-01T00:00:00+00:00"
    with pytest.raises(ValueError, match="wall_s"):
        write_manifest(tmp_path / "n.json", ["a"], 1.0, extra={"wall_s": 2})


def test_code_commit_is_dirty_for_code_changes_but_not_for_results(tmp_path):
    def git(*args):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
                       cwd=tmp_path, check=True, capture_output=True)  # fmt: skip

    (tmp_path / "data" / "results").mkdir(parents=True)
    (tmp_path / "code.py").write_text("a = 1\n")
    (tmp_path / "data" / "results" / "r.json").write_text("{}\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-q", "-m", "c")
    sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True,
                         text=True, check=True).stdout.strip()  # fmt: skip
    assert code_commit(tmp_path) == {"commit": sha, "dirty": False}
    (tmp_path / "data" / "results" / "r.json").write_text('{"new": 1}\n')
    (tmp_path / "untracked.py").write_text("")
    assert code_commit(tmp_path / "data")["dirty"] is False  # from a subfolder too
    (tmp_path / "code.py").write_text("a = 2\n")
    assert code_commit(tmp_path)["dirty"] is True
    assert code_commit(tmp_path.parent / "nowhere") == {"commit": None, "dirty": None}


def test_list_names_every_committed_result():
    done = _studies("--list")
    assert done.returncode == 0, done.stderr
    listed = {
        out
        for line in done.stdout.splitlines()
        if line.strip().startswith("outputs:")
        for out in line.split(":", 1)[1].split()
    }
    # Everything in data/results but staging folders and the manifests beside single files.
    present = {
        f"data/results/{p.name}"
        for p in RESULTS.iterdir()
        if not p.name.startswith(".") and not p.name.endswith(".manifest.json")
    }
    assert present, "no committed results found"
    assert present - listed == set(), "committed results that scripts/studies.py does not make"
    assert listed - present == set(), "studies.py entries with nothing committed"
    commands = [ln for ln in done.stdout.splitlines() if ln.strip().startswith("command:")]
    assert len(commands) == len({ln for ln in done.stdout.splitlines() if not ln[:1].isspace()})


def test_unknown_only_names_exit_2_with_the_valid_ones():
    done = _studies("--only", "study,bogus")
    assert done.returncode == 2
    assert done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "bogus" in done.stderr
    for name in ("study", "perception", "any_object", "upside_down", "sweeps", "benchmark"):
        assert name in done.stderr


def test_dry_run_prints_the_command_and_runs_nothing(tmp_path):
    done = _studies("--dry-run", "--only", "upside_down", "--workers", "3", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "scripts/upside_down.py --trials 30 --seed 0 --json" in done.stdout
    assert "upside_down.manifest.json" in done.stdout
    assert "benchmark" not in done.stdout
    assert list(tmp_path.iterdir()) == []
    sweeps = _studies("--dry-run", "--only", "sweeps", "--workers", "3")
    assert "env WORKERS=3 PY=" in sweeps.stdout and "bash scripts/sweeps.sh" in sweeps.stdout


def test_a_study_lands_with_its_manifests_only_when_it_succeeds(tmp_path, capsys):
    studies = _load_studies_module()
    writes = (
        "import pathlib, sys; r = pathlib.Path(sys.argv[1]); (r / 'a').mkdir();"
        "(r / 'a' / 'rows.txt').write_text('new'); (r / 'b.json').write_text('[]')"
    )
    good = studies.Study("fake", ("a", "b.json"), f"{{py}} -c {writes!r} {{root}}", "test")
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "rows.txt").write_text("old")
    (tmp_path / "a" / "stale.txt").write_text("old")
    wall = studies.run_study(good, tmp_path, workers=2)
    assert wall > 0
    assert (tmp_path / "a" / "rows.txt").read_text() == "new"
    assert not (tmp_path / "a" / "stale.txt").exists()  # the folder is replaced, not merged
    folder = json.loads((tmp_path / "a" / "manifest.json").read_text())
    beside = json.loads((tmp_path / "b.manifest.json").read_text())
    assert folder == beside
    assert folder["command"][-1] == studies.shown(tmp_path)  # the final folder, not the stage
    assert folder["outputs"] == [studies.shown(tmp_path / "a"), studies.shown(tmp_path / "b.json")]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b.json", "b.manifest.json"]

    half = writes.replace("(r / 'b.json')", "sys.exit(3); (r / 'b.json')")
    failing = studies.Study("failing", ("a", "b.json"), f"{{py}} -c {half!r} {{root}}", "test")
    with pytest.raises(studies.StudyFailed, match="exit status 3") as failed:
        studies.run_study(failing, tmp_path, workers=2)
    assert failed.value.status == 3
    missing = studies.Study("missing", ("a", "b.json"), "{py} -c pass", "test")
    with pytest.raises(studies.StudyFailed, match=r"did not write a, b\.json"):
        studies.run_study(missing, tmp_path, workers=2)
    assert (tmp_path / "a" / "rows.txt").read_text() == "new"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b.json", "b.manifest.json"]
