"""Statistics of an evaluation: Wilson intervals, per-class summaries, the study's targets."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from reorient.geometry.objects import ALL_KINDS
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.judge import EXCLUDED_LABELS
from reorient.rollout.results import EST_KEYS
from reorient.rollout.rows import TrialRow

#: The targets of the full study for the slip grasp model, per object class: binary
#: success rate, the lower end of its 95% interval, and the median final errors.
TARGETS = {
    "success_rate": 0.98,
    "ci95_low": 0.96,
    "tilt_deg_median": 1.0,
    "position_error_m_median": 0.002,
    "yaw_error_deg_median": 3.0,
}
#: An estimated up axis within this of the true one is right [deg] (a bottle seen the wrong way
#: round is about 180 deg off).
UP_RIGHT_DEG = 30.0


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95% by default).

    .. math:: \\frac{\\hat p + \\frac{z^2}{2n} \\pm z \\sqrt{\\frac{\\hat p (1 - \\hat p)}{n}
        + \\frac{z^2}{4n^2}}}{1 + \\frac{z^2}{n}}
    """
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate_text(successes: int, trials: int) -> str:
    """A success rate for a table: ``k/n (p%, lo-hi)`` with its 95% Wilson interval in whole
    percent, ``-`` for no trials."""
    if trials == 0:
        return "-"
    lo, hi = wilson_interval(successes, trials)
    return f"{successes}/{trials} ({100 * successes / trials:.0f}%, {100 * lo:.0f}-{100 * hi:.0f})"


def summarize(rows: Sequence[TrialRow], wall_s: float | None = None) -> dict[str, Any]:
    """``{mode: {object: {trials, successes, success_rate, ci95, ...}}, wall_s, sim_s}``.

    Rows labelled with one of :data:`reorient.rollout.judge.EXCLUDED_LABELS` (an object upright
    before anything moved) are not trials: ``excluded`` counts them by label, and they are in no
    other number. ``cycle_s_median`` is the median robot time per object over the executed ones;
    ``position_error_m_median`` and ``yaw_error_deg_median`` are over the objects the robot moved
    (an executed pivot), ``tilt_deg_median`` over every trial. ``limit_violations`` counts the
    trials whose executed motions broke one of the Panda's published limits (``limits_ok``).

    With depth perception (rows with ``est_*`` values) each class also gets the medians of the
    estimate errors (``est_center_error_m_median``, ...), ``est_up_right_rate`` (the fraction of
    estimates whose up axis, a bottle's cap direction, is within ``UP_RIGHT_DEG`` of the truth)
    and ``perceived_success_rate`` (how often the robot's own check after its pivot said
    upright), with ``perceived_agreement`` (how often that check agreed with the final
    judgement).
    """
    out: dict[str, Any] = {}
    for mode in sorted({r["mode"] for r in rows}):
        out[mode] = {}
        for kind in [k for k in ALL_KINDS if any(r["object"] == k for r in rows)]:
            mine = [r for r in rows if r["mode"] == mode and r["object"] == kind]
            sel = [r for r in mine if r["failure"] not in EXCLUDED_LABELS]
            n, k = len(sel), sum(bool(r["success"]) for r in sel)

            def med(key: str, sel: list = sel) -> float | None:
                vals = [r[key] for r in sel if r.get(key) is not None]
                return round(float(np.median(vals)), 6) if vals else None

            moved = [r for r in sel if _moved(r)]

            lo, hi = wilson_interval(k, n)
            scores = [v for r in sel if (v := r.get("seed_score")) is not None]
            out[mode][kind] = {
                "trials": n,
                "successes": k,
                "success_rate": round(k / n, 4) if n else None,
                "ci95": [round(lo, 4), round(hi, 4)],
                "seed_score_mean": round(float(np.mean(scores)), 3) if scores else None,
                "tilt_deg_median": med("tilt_deg"),
                "position_error_m_median": med("position_error_m", moved),
                "yaw_error_deg_median": med("yaw_error_deg", moved),
                "failures": dict(Counter(r["failure"] for r in sel if not r["success"])),
                "cycle_s_median": med("cycle_s"),
                "limit_violations": sum(r.get("limits_ok") is False for r in sel),
                "excluded": dict(Counter(r["failure"] for r in mine if r not in sel)),
            }
            ups = [v for r in sel if (v := r.get("est_up_error_deg")) is not None]
            if ups:
                checks = [r for r in sel if r.get("perceived_success") is not None]
                out[mode][kind].update(
                    {f"{key}_median": med(key) for key in EST_KEYS}
                    | {
                        "est_up_right_rate": round(
                            float(np.mean(np.array(ups) <= UP_RIGHT_DEG)), 4
                        ),
                        "perceived_success_rate": _rate(r["perceived_success"] for r in checks),
                        "perceived_agreement": _rate(
                            r["perceived_success"] == r["success"] for r in checks
                        ),
                    }
                )
    out["wall_s"] = round(wall_s, 2) if wall_s is not None else None
    out["sim_s"] = round(sum(r["sim_s"] for r in rows), 2)
    out["scenes"] = len({(r["mode"], r["scene"]) for r in rows})
    return out


def _moved(row: TrialRow) -> bool:
    """Whether the robot moved the object: a pivot was executed (rows from before ``pivots``
    was a key: it has a cycle time). One never moved is at its own goal, 0 mm and 0 deg from it,
    which says nothing of the pivots."""
    pivots = row.get("pivots")
    return bool(pivots) if pivots is not None else row.get("cycle_s") is not None


def _rate(flags: Iterable[bool | None]) -> float | None:
    values = [bool(f) for f in flags]
    return round(sum(values) / len(values), 4) if values else None


def check_targets(summary: dict[str, Any], mode: str = "slip") -> list[dict[str, Any]]:
    """Each of ``TARGETS`` for each object class of ``mode``: the measured value and whether it
    meets the target (rates: at least the target; errors: at most the target).

    Returns:
        Rows ``{object, target, limit, measured, met}``.

    Raises:
        ValueError: If the summary holds no results for ``mode``.
    """
    if mode not in summary:
        modes = [m for m in PIVOT_MODES if m in summary]
        raise ValueError(f"the summary holds no {mode!r} results; it holds {modes}")
    out = []
    for kind, s in summary[mode].items():
        for key, limit in TARGETS.items():
            value = s["ci95"][0] if key == "ci95_low" else s.get(key)
            at_least = key in ("success_rate", "ci95_low")
            met = value is not None and (value >= limit if at_least else value <= limit)
            out.append({"object": kind, "target": key, "limit": limit, "measured": value,
                        "met": bool(met)})  # fmt: skip
    return out
