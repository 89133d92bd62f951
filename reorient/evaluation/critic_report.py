"""Training the critic (:mod:`reorient.planning.critic`) on learning records, and judging it on
records it was not trained on.

``python -m reorient train --data DIR [--data DIR ...] --out critic.joblib`` fits both heads on
the records of the folders (:func:`train`); ``python -m reorient report-critic`` measures a
critic where it has not looked (:func:`held_out_report`):

- with ``--critic FILE``: that critic on the folders' records (other seeds, other kinds: data it
  was not trained on);
- without: cross-validation on the folders' records by scene (four folds, every record of a
  scene in one fold: each scene's candidates predicted by a critic that never saw the scene,
  each scene being the random draw of its ``(seed, index)``); and by kind, each kind's records
  predicted by a critic trained on the other kinds only.

For each head (``plans``, ``succeeds``) it gives the number of examples, the positive rate, the
AUROC (the chance that a random positive is scored above a random negative), the Brier score
(mean squared error of the predicted chance) and its reliability curve (observed rate per bin of
the predicted chance).
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import roc_auc_score

from reorient.evaluation.dataset import load_columns
from reorient.evaluation.runner import read_rows
from reorient.planning.critic import (
    FEATURES,
    Critic,
    Head,
    column_features,
    plan_labels,
    success_labels,
)
from reorient.rollout.judge import EXCLUDED_LABELS

#: The critic's two heads and the record examples each is trained and judged on.
HEADS = {"plans": plan_labels, "succeeds": success_labels}
#: Bins of the predicted chance in a reliability curve.
RELIABILITY_BINS = 10
#: Folds of the cross-validation by scene (one seed only).
SCENE_FOLDS = 4


def fit_head(X: np.ndarray, y: np.ndarray, seed: int = 0) -> Head:
    """A head fitted to inputs ``X`` and labels ``y``: a gradient-boosted classifier (which takes
    a missing input, NaN, as it is), or the constant rate where ``y`` holds one class only."""
    y = np.asarray(y, dtype=bool)
    n, pos = len(y), int(y.sum())
    if pos in (0, n):
        return Head(None, float(pos / n) if n else 0.5, n, pos)
    model = HistGradientBoostingClassifier(
        max_iter=300, learning_rate=0.08, max_leaf_nodes=31, l2_regularization=1.0,
        random_state=seed,
    )  # fmt: skip
    return Head(model.fit(X, y), pos / n, n, pos)


def train_critic(cols: Mapping[str, np.ndarray], seed: int = 0, **about: Any) -> Critic:
    """Fit both heads on record columns (:func:`reorient.evaluation.dataset.load_columns`);
    ``about`` is kept with the critic."""
    heads = [
        fit_head(column_features(cols, m), y, seed) for m, y in (f(cols) for f in HEADS.values())
    ]
    return Critic(heads[0], heads[1], FEATURES, dict(about))


def load_data(folders: Sequence[str | Path]) -> dict[str, np.ndarray]:
    """The records of every folder, column by column, one after another.

    Raises:
        ValueError: No folder given, or one without learning records.
    """
    if not folders:
        raise ValueError("give a folder of learning records at least (python -m reorient dataset)")
    parts = []
    for folder in folders:
        if (
            not (Path(folder) / "candidates.jsonl").exists()
            and not (Path(folder) / "candidates.npz").exists()
        ):
            raise ValueError(
                f"{folder} holds no learning records (candidates.jsonl): make them with "
                "python -m reorient dataset --out " + str(folder)
            )
        parts.append(load_columns(folder))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def train(folders: Sequence[str | Path], out: str | Path, seed: int = 0) -> Critic:
    """Fit a critic on the records of ``folders`` and write it to ``out`` (joblib)."""
    cols = load_data(folders)
    counts = {}
    for name, labels in HEADS.items():
        mask, y = labels(cols)
        counts[name] = {"examples": int(mask.sum()), "positives": int(y.sum())}
    critic = train_critic(
        cols, seed=seed, data=[str(f) for f in folders], records=len(cols["verdict"]),
        heads=counts, kinds=sorted(set(cols["object"].tolist())),
        seeds=sorted({int(s) for s in cols["seed"]}),
    )  # fmt: skip
    critic.save(out)
    return critic


def auroc(y: np.ndarray, p: np.ndarray) -> float | None:
    """The area under the ROC curve (None when ``y`` holds one class only)."""
    y = np.asarray(y, dtype=bool)
    if y.all() or not y.any():
        return None
    return float(roc_auc_score(y, p))


def reliability(y: np.ndarray, p: np.ndarray, bins: int = RELIABILITY_BINS) -> list[dict]:
    """Per bin of the predicted chance (equal widths over [0, 1]; empty bins left out): its
    examples, mean prediction and observed rate."""
    y = np.asarray(y, dtype=float)
    which = np.minimum((np.asarray(p) * bins).astype(int), bins - 1)
    out = []
    for b in range(bins):
        sel = which == b
        if sel.any():
            out.append({"bin": b, "n": int(sel.sum()), "predicted": float(p[sel].mean()),
                        "observed": float(y[sel].mean())})  # fmt: skip
    return out


def head_metrics(y: np.ndarray, p: np.ndarray) -> dict[str, Any]:
    """Examples, positive rate, AUROC, Brier score and reliability of predictions ``p``."""
    y = np.asarray(y, dtype=bool)
    if len(y) == 0:
        return {"n": 0, "positive_rate": None, "auroc": None, "brier": None, "reliability": []}
    return {
        "n": len(y),
        "positive_rate": float(y.mean()),
        "auroc": auroc(y, p),
        "brier": float(np.mean((p - y) ** 2)),
        "reliability": reliability(y, p),
    }


def _folds(cols: Mapping[str, np.ndarray]) -> np.ndarray:
    """The cross-validation's fold of every record: its scene's index modulo ``SCENE_FOLDS``,
    so that every record of a scene (of every run seed, both grasp models) is in one fold and
    every fold holds scenes of every folder."""
    return cols["scene"].astype(int) % SCENE_FOLDS


def _out_of_group(
    cols: Mapping[str, np.ndarray], groups: np.ndarray, seed: int
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per head: its examples' labels, predictions by a head trained without their group, and
    their groups."""
    out = {}
    for name, labels in HEADS.items():
        mask, y = labels(cols)
        X = column_features(cols, mask)
        g = groups[mask]
        p = np.empty(len(y))
        for value in np.unique(g):
            test = g == value
            p[test] = fit_head(X[~test], y[~test], seed).predict(X[test])
        out[name] = (y, p, g)
    return out


def held_out_report(
    folders: Sequence[str | Path], critic: Critic | None = None, seed: int = 0
) -> dict[str, Any]:
    """The critic's held-out metrics (see the module docstring): ``split`` (how), ``heads``
    (per head :func:`head_metrics`) and, without ``critic``, ``by_kind`` (per kind and head,
    predicted by heads trained on the other kinds)."""
    cols = load_data(folders)
    report: dict[str, Any] = {"data": [str(f) for f in folders], "records": len(cols["verdict"])}
    if critic is not None:
        report["split"] = "a trained critic on these records"
        report["critic"] = critic.about
        heads = {}
        for name, labels in HEADS.items():
            mask, y = labels(cols)
            head = critic.plans if name == "plans" else critic.succeeds
            heads[name] = head_metrics(y, head.predict(column_features(cols, mask)))
        report["heads"] = heads
        return report
    report["split"] = f"cross-validated by scene ({SCENE_FOLDS} folds)"
    report["heads"] = {
        name: head_metrics(y, p)
        for name, (y, p, _) in _out_of_group(cols, _folds(cols), seed).items()
    }
    kinds = cols["object"]
    by_kind: dict[str, dict[str, Any]] = {}
    for name, (y, p, g) in _out_of_group(cols, kinds, seed).items():
        for kind in np.unique(g):
            by_kind.setdefault(str(kind), {})[name] = head_metrics(y[g == kind], p[g == kind])
    report["by_kind"] = by_kind
    return report


def _shown(path: str) -> str:
    """A data folder as a reader knows it: without the staging folder ``scripts/studies.py`` ran
    the study in (``ROOT/.studies-NAME-XXXX/``), which it then moved into place."""
    return re.sub(r"\.studies-[^/]+/", "", path)


def _cell(x: float | None, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def format_report(report: Mapping[str, Any]) -> str:
    """The report as a plain-text table (Markdown pipes)."""
    lines = [
        f"critic held out: {report['split']}; {report['records']} records from "
        + ", ".join(_shown(d) for d in report["data"]),
        "",
        "| held out | head | examples | positive rate | AUROC | Brier |",
        "|---|---|---:|---:|---:|---:|",
    ]
    rows = [("all", report["heads"])]
    rows += [(f"kind {k}", h) for k, h in sorted(report.get("by_kind", {}).items())]
    for where, heads in rows:
        for name, m in heads.items():
            lines.append(
                f"| {where} | {name} | {m['n']} | {_cell(m['positive_rate'], 2)} | "
                f"{_cell(m['auroc'])} | {_cell(m['brier'])} |"
            )
    return "\n".join(lines)


def _tried_rows(folder: str | Path) -> dict[tuple, dict]:
    """An evaluation folder's rows of objects tried, keyed by (mode, seed, scene, object)."""
    return {
        (r["mode"], r["seed"], r["scene"], r["object_index"]): dict(r)
        for r in read_rows(Path(folder) / "trials.jsonl")
        if r["failure"] not in EXCLUDED_LABELS
    }


def _side(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    tried = [int(r["grasps_tried"]) for r in rows]
    moved = [r["position_error_m"] for r in rows if r.get("pivots") and r["position_error_m"]]
    plan = [r["plan_s"] for r in rows if r.get("plan_s") is not None]
    return {
        "objects": len(rows),
        "successes": sum(bool(r["success"]) for r in rows),
        "grasps_tried_median": float(np.median(tried)) if tried else None,
        "grasps_tried_mean": float(np.mean(tried)) if tried else None,
        "plan_s_median": float(np.median(plan)) if plan else None,
        "position_error_mm_median": 1e3 * float(np.median(moved)) if moved else None,
    }


def side_by_side(base: str | Path, with_critic: str | Path) -> list[dict[str, Any]]:
    """The same scenes planned without (``base``) and with a critic (``with_critic``), per
    grasp model and object class (the objects tried in both): :func:`_side`'s counts for each
    (``without``, ``with``), and the objects that stood up only without (``lost``) or only with
    it (``won``)."""
    a, b = _tried_rows(base), _tried_rows(with_critic)
    keys = sorted(a.keys() & b.keys())
    out = []
    for mode in sorted({k[0] for k in keys}, reverse=True):  # slip first
        for kind in sorted({a[k]["object"] for k in keys}):
            ks = [k for k in keys if k[0] == mode and a[k]["object"] == kind]
            if ks:
                out.append({
                    "mode": mode, "object": kind,
                    "without": _side([a[k] for k in ks]), "with": _side([b[k] for k in ks]),
                    "lost": sum(bool(a[k]["success"] and not b[k]["success"]) for k in ks),
                    "won": sum(bool(b[k]["success"] and not a[k]["success"]) for k in ks),
                })  # fmt: skip
    return out


def format_side_by_side(
    name: str, rows: Sequence[Mapping[str, Any]], header: bool = True, times: bool = True
) -> str:
    """:func:`side_by_side`'s rows as a Markdown table (``name``: the scenes'; ``times=False``
    leaves out the planning time, which compares only between runs on the same machine in the
    same state)."""

    def pair(key: str, digits: int) -> str:
        x, y = (r[key] for r in (row["without"], row["with"]))
        return " / ".join("-" if v is None else f"{v:.{digits}f}" for v in (x, y))

    lines = []
    if header:
        plan = " plan s, median |" if times else ""
        lines += [
            "| scenes | mode | object | success without / with | grasps tried, median "
            f"without / with | mean |{plan} pos mm, median | lost / won |",
            "|---|---|---|---|---|---|" + ("---|" if times else "") + "---|---|",
        ]
    for row in rows:
        w, c = row["without"], row["with"]
        plan = f" {pair('plan_s_median', 2)} |" if times else ""
        lines.append(
            f"| {name} | {row['mode']} | {row['object']} | {w['successes']}/{w['objects']} / "
            f"{c['successes']}/{c['objects']} | {pair('grasps_tried_median', 0)} | "
            f"{pair('grasps_tried_mean', 1)} |{plan} "
            f"{pair('position_error_mm_median', 1)} | {row['lost']} / {row['won']} |"
        )
    return "\n".join(lines)


def write_report(report: Mapping[str, Any], out: str | Path) -> Path:
    """Write the report to ``out/critic_report.json``; returns its path."""
    path = Path(out) / "critic_report.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=1) + "\n")
    return path


__all__ = [
    "HEADS",
    "fit_head",
    "format_report",
    "format_side_by_side",
    "head_metrics",
    "held_out_report",
    "load_data",
    "side_by_side",
    "train",
    "train_critic",
    "write_report",
]
