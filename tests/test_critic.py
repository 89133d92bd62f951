"""The learned critic: it learns what the records hold, is judged on records it has not seen, and
only orders candidates (every check still decides)."""

import json

import joblib
import numpy as np
import pytest

import reorient.planning.pivot as pivot_module
from reorient.cli import main
from reorient.evaluation.critic_report import (
    format_side_by_side,
    head_metrics,
    held_out_report,
    side_by_side,
    train,
    train_critic,
)
from reorient.evaluation.dataset import CANDIDATES_FILE, RECORD_KEYS, load_columns
from reorient.geometry.objects import ObjectSpec
from reorient.planning.critic import FEATURES, Critic, feature_matrix, load_critic
from reorient.planning.ik import PandaIK
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import check_plan, plan_pivot
from reorient.rollout.controller import settle
from reorient.sim.panda import HOME_Q
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import TABLE_Z, build_scene

KINDS = ("cuboid", "cylinder", "bottle")


def synthetic_records(seed: int, n: int = 500) -> list[dict]:
    """Records of every key whose verdict depends on the grasp's pitch and width and whose
    executed pivots succeed unless the object lies far out: a pattern a critic can learn and a
    constant cannot."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        pitch, width = rng.uniform(0, 60), rng.uniform(0.02, 0.08)
        x = rng.uniform(0.3, 0.75)
        feasible = pitch + 400 * width + rng.normal(0, 3) < 45
        r = dict.fromkeys(RECORD_KEYS, 0.0)
        r.update(
            scene=k // 6, seed=seed, mode=("rigid", "slip")[k % 2], object_index=k % 3, k=k,
            attempt=1, pivot=0, object=KINDS[k % 3], initial_x_m=x,
            initial_y_m=rng.uniform(-0.3, 0.3), initial_gap_m=None if k % 5 else 0.01,
            pitch_deg=pitch, width_m=width, rand_mass_scale=1.0, mass_kg=0.2, search="local",
            verdict="feasible" if feasible else ("ik", "plan")[k % 2], detail="",
            rolling=False, chosen=feasible, executed=feasible, branch=0,
            success=bool(x + rng.normal(0, 0.03) < 0.6) if feasible else None,
            failure=None, position_error_m=None, grasp_drift_m=None, duration_s=None,
        )  # fmt: skip
        out.append(r)
    return out


def write_records(folder, records):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / CANDIDATES_FILE).write_text("".join(json.dumps(r) + "\n" for r in records))
    return folder


def test_the_critic_learns_what_a_constant_cannot_and_is_judged_on_unseen_seeds(tmp_path):
    train_dir = write_records(tmp_path / "s0", synthetic_records(0))
    test_dir = write_records(tmp_path / "s1", synthetic_records(1))
    critic = train([train_dir], tmp_path / "critic.joblib")
    assert critic.about["heads"]["plans"]["examples"] == 500
    report = held_out_report([test_dir], load_critic(tmp_path / "critic.joblib"))
    for name in ("plans", "succeeds"):
        m = report["heads"][name]
        rate = m["positive_rate"]
        assert m["auroc"] > 0.9, name  # a constant scores 0.5
        assert m["brier"] < 0.6 * rate * (1 - rate), name  # a constant's Brier is rate(1-rate)
        assert sum(b["n"] for b in m["reliability"]) == m["n"]
    # The same data, the same critic.
    again = train_critic(load_columns(train_dir))
    rows = synthetic_records(2, 30)
    np.testing.assert_array_equal(again.scores(rows), critic.scores(rows))


def test_cross_validation_holds_out_scenes_then_kinds(tmp_path):
    folders = [write_records(tmp_path / f"s{s}", synthetic_records(s, 300)) for s in (0, 1)]
    report = held_out_report(folders)
    assert report["split"] == "cross-validated by scene (4 folds)"
    assert report["heads"]["plans"]["n"] == 600 and report["heads"]["plans"]["auroc"] > 0.9
    assert set(report["by_kind"]) == set(KINDS)
    assert sum(report["by_kind"][k]["plans"]["n"] for k in KINDS) == 600


def test_one_class_labels_give_a_constant_head_and_metrics_without_auroc(tmp_path):
    records = synthetic_records(0, 60)
    for r in records:
        r["success"] = True if r["executed"] else None
    critic = train_critic(load_columns(write_records(tmp_path, records)))
    assert critic.succeeds.model is None and critic.succeeds.rate == 1.0
    assert head_metrics(np.ones(5, bool), np.full(5, 0.9))["auroc"] is None


def test_features_read_a_plan_context_as_they_read_a_record():
    record = synthetic_records(0, 1)[0]
    record["rand_mass_scale"], record["mass_kg"] = 2.0, 0.4  # the scene's factor: 0.2 nominal
    context = {**record, "rand_mass_scale": None, "mass_kg": 0.2}
    np.testing.assert_array_equal(feature_matrix([record]), feature_matrix([context]))
    assert feature_matrix([]).shape == (0, len(FEATURES))
    gap = FEATURES.index("initial_gap_m")
    assert np.isnan(feature_matrix([{**record, "initial_gap_m": None}])[0, gap])


def test_a_bad_critic_file_is_refused_with_its_name(tmp_path, capsys):
    with pytest.raises(FileNotFoundError, match=r"nope\.joblib"):
        load_critic(tmp_path / "nope.joblib")
    joblib.dump({"not": "a critic"}, tmp_path / "dict.joblib")
    with pytest.raises(ValueError, match="not a Critic"):
        load_critic(tmp_path / "dict.joblib")
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--critic", str(tmp_path / "nope.joblib"), "--trials", "1",
              "--out", str(tmp_path / "ev"), "--no-progress"])  # fmt: skip
    assert exit_.value.code == 2 and "nope.joblib" in capsys.readouterr().err


def test_train_and_report_critic_from_the_command_line(tmp_path, capsys):
    data = write_records(tmp_path / "data", synthetic_records(0, 200))
    out = tmp_path / "c.joblib"
    assert main(["train", "--data", str(data), "--out", str(out)]) == 0
    assert isinstance(load_critic(out), Critic)
    assert main(["report-critic", "--data", str(data), "--out", str(tmp_path / "rep")]) == 0
    printed = capsys.readouterr().out
    assert "| all | plans |" in printed and "| kind bottle | succeeds |" in printed
    assert (tmp_path / "rep" / "critic_report.json").exists()
    assert (tmp_path / "rep" / "reliability.png").stat().st_size > 0
    with pytest.raises(SystemExit):
        main(["train", "--data", str(tmp_path / "empty"), "--out", str(out)])
    assert "holds no learning records" in capsys.readouterr().err


@pytest.fixture(scope="module")
def crowded_cuboid():
    """A cuboid lying with a cylinder beside it, settled: the planner's scene and checker."""
    cuboid, cylinder = ObjectSpec.cuboid(0.05, 0.06, 0.16), ObjectSpec.cylinder(0.03, 0.12)
    poses = [lying_pose(cuboid, 30, [0.5, 0.1]), lying_pose(cylinder, 0, [0.5, -0.02])]
    scene = build_scene([cuboid, cylinder], poses, slip=True)
    data = scene.make_data()
    settle(scene, data)
    return scene, data


@pytest.mark.parametrize("mode", ["slip", "rigid"])
def test_a_ranker_changes_the_order_of_trying_never_what_is_feasible(crowded_cuboid, mode):
    """A ranker that prefers the candidates the planner would try last: the plan it gives still
    passes every check, its first tried candidate is the ranker's choice, and every candidate
    tried both ways gets the same verdict."""
    scene, data = crowded_cuboid
    ik, X = PandaIK(), scene.object_pose(data, 0)
    checker = CollisionChecker(scene, data)
    args = (scene.objects[0], X, 0, ik, HOME_Q, TABLE_Z)
    plain: list[pivot_module.Candidate] = []
    plan_pivot(*args, mode=mode, checker=checker, candidates=plain)
    seen: list[list[pivot_module.Candidate]] = []

    def backwards(cands):
        seen.append(list(cands))
        return np.arange(len(cands), 0, -1) * -1.0  # the last scored highest

    ranked: list[pivot_module.Candidate] = []
    plan = plan_pivot(*args, mode=mode, checker=checker, candidates=ranked, ranker=backwards)
    check_plan(plan, checker)
    (chosen,) = [c for c in ranked if c.chosen]
    assert chosen.verdict == "feasible" and chosen.edge == plan.screw.edge_index
    first_tried = next(c for c in ranked if c.verdict != "screened")
    top = seen[0][-1]
    assert (first_tried.edge, first_tried.rank) == (top.edge, top.rank)

    sure: list[pivot_module.Candidate] = []  # every candidate likely: the planner's own order
    plan_pivot(*args, mode=mode, checker=checker, candidates=sure, ranker=lambda c: np.ones(len(c)))
    assert [(c.edge, c.rank, c.verdict) for c in sure] == [
        (c.edge, c.rank, c.verdict) for c in plain
    ]

    def key(c):
        return (c.edge, c.rank, c.search)

    before = {key(c): c.verdict for c in plain if c.verdict not in ("screened", "not_finished")}
    after = {key(c): c.verdict for c in ranked if c.verdict not in ("screened", "not_finished")}
    common = before.keys() & after.keys()
    assert all(before[k] == after[k] for k in common)


def _rows(folder, outcomes):
    """A trials.jsonl of one grasp model's objects: (kind, success, grasps tried) each."""
    folder.mkdir()
    rows = [
        {"mode": "slip", "seed": 2, "scene": k, "object_index": 0, "object": kind,
         "failure": "" if ok else "plan", "success": ok, "grasps_tried": tried, "plan_s": 0.1,
         "pivots": int(ok), "position_error_m": 0.002 if ok else None}
        for k, (kind, ok, tried) in enumerate(outcomes)
    ]  # fmt: skip
    rows.append({**rows[0], "scene": 99, "failure": "already_upright"})  # left out
    (folder / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return folder


def test_side_by_side_compares_the_same_objects_and_counts_the_flips(tmp_path):
    base = _rows(tmp_path / "a", [("cuboid", True, 3), ("cuboid", False, 9), ("bottle", True, 1)])
    with_ = _rows(tmp_path / "b", [("cuboid", False, 2), ("cuboid", True, 1), ("bottle", True, 1)])
    rows = {r["object"]: r for r in side_by_side(base, with_)}
    cuboid = rows["cuboid"]
    assert cuboid["without"]["objects"] == cuboid["with"]["objects"] == 2
    assert (cuboid["lost"], cuboid["won"]) == (1, 1)
    assert cuboid["without"]["grasps_tried_median"] == 6.0
    assert cuboid["with"]["grasps_tried_mean"] == 1.5
    assert rows["bottle"]["lost"] == rows["bottle"]["won"] == 0
    table = format_side_by_side("a", list(rows.values()))
    assert "| a | slip | cuboid | 1/2 / 1/2 | 6 / 2 |" in table
