"""Committed results that cannot go stale: the first scene of each committed study, replayed.

Each committed study's folder holds ``run.json`` (the arguments that define its scenes) and
``trials.jsonl``. Its scene 0 is run again here with those arguments and compared with the
committed rows key by key: labels, counts and choices exactly; continuous values within a
tolerance; wall-clock timings not at all, nor keys that rows have gained since the study was made.

The tolerances are what the pinned environment reproduces on another CPU (the studies made on an
Intel Xeon, replayed on an AMD EPYC, and back): the same labels, and continuous values within
15 um and 0.007 deg without perception; with the depth camera within 0.7 mm, 0.3 deg and 0.4% (a
bottle's registration: numpy's vector kernels differ in the last bits between the two CPUs, and
the fit of the noisy points turns that into tenths of a millimetre).
A change that moves results fails here until the studies are regenerated (``make studies``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from reorient.evaluation.runner import read_rows, run_one_scene
from reorient.perception.perceive import PerceptionConfig
from reorient.sim.randomize import parse_randomization
from reorient.sim.sampling import CLEARANCE

RESULTS = Path(__file__).resolve().parents[1] / "data" / "results"
#: The committed studies replayed (folder, grasp models of scene 0 to replay).
STUDIES = (
    ("study", ("rigid", "slip")),
    ("study_local", ("rigid", "slip")),
    ("randomized", ("rigid", "slip")),
    ("any_object/boxes", ("rigid", "slip")),
    ("perception", ("slip",)),
    ("any_object_depth/boxes", ("slip",)),
    ("unknown_object/boxes", ("slip",)),
)
#: Keys that are wall-clock measurements of the machine, not results.
TIMINGS = {"wall_s", "plan_s", "scene_wall_s"}
#: Tolerance of continuous values by unit (the key's suffix), absolute; others relative.
ABS_TOL = {"_m": 5e-5, "_deg": 0.02}
REL_TOL = 1e-3
#: The same for a study planned from the depth camera (see the module docstring).
PERCEPTION_ABS_TOL = {"_m": 2e-3, "_deg": 0.5}
PERCEPTION_REL_TOL = 1e-2


def _replay(folder: Path, mode: str) -> list[dict]:
    run = json.loads((folder / "run.json").read_text())
    perception = run.get("perception")
    rows = run_one_scene(
        mode,
        run["objects"],
        run["seed"],
        0,
        randomization=parse_randomization(run["randomize"]),
        perception=None if perception is None else PerceptionConfig(**perception),
        initial=run.get("initial", "lying"),
        path_search=run.get("path_search", "local"),
        min_gap=run.get("min_gap", CLEARANCE),
    )
    return [json.loads(json.dumps(r)) for r in rows]  # as written to trials.jsonl


def _same(
    key: str, a: object, b: object, abs_tol: dict[str, float] = ABS_TOL, rel_tol: float = REL_TOL
) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return a is b
        x, y = float(a), float(b)  # type: ignore[arg-type]
        if math.isnan(x) or math.isnan(y):
            return math.isnan(x) and math.isnan(y)
        tol = next((t for suffix, t in abs_tol.items() if key.endswith(suffix)), 0.0)
        return math.isclose(x, y, rel_tol=rel_tol, abs_tol=tol)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(
            _same(key, x, y, abs_tol, rel_tol) for x, y in zip(a, b, strict=True)
        )
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(
            _same(f"{key}.{k}", a[k], b[k], abs_tol, rel_tol) for k in a
        )
    return a == b


@pytest.mark.parametrize(("name", "modes"), STUDIES)
def test_the_first_scene_of_a_committed_study_replays_as_committed(name, modes):
    folder = RESULTS / name
    committed = [
        r for r in read_rows(folder / "trials.jsonl") if r["scene"] == 0 and r["mode"] in modes
    ]
    assert committed, f"{folder} has no rows of scene 0"
    perceived = json.loads((folder / "run.json").read_text()).get("perception") is not None
    tol = (PERCEPTION_ABS_TOL, PERCEPTION_REL_TOL) if perceived else (ABS_TOL, REL_TOL)
    for mode in modes:
        want = sorted((r for r in committed if r["mode"] == mode), key=lambda r: r["object_index"])
        got = _replay(folder, mode)
        assert len(got) == len(want)
        for w, g in zip(want, got, strict=True):
            keys = set(w) - TIMINGS  # a key added to the rows since is not compared
            moved = sorted(k for k in keys if not _same(k, w.get(k), g.get(k), *tol))
            assert not moved, (
                f"{name} scene 0 {mode} object {w['object_index']}: "
                + "; ".join(f"{k} committed {w.get(k)!r}, now {g.get(k)!r}" for k in moved)
                + " (regenerate the studies: make studies)"
            )
