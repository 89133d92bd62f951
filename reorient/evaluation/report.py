"""Text and Markdown tables of an evaluation: the results table, the targets, the comparison."""

from __future__ import annotations

from typing import Any

from reorient.evaluation.compare import Comparison
from reorient.evaluation.stats import check_targets
from reorient.planning.pivot import PIVOT_MODES


def format_summary(summary: dict[str, Any], markdown: bool = False) -> str:
    """A table of a summary: one row per mode and object class.

    Columns: trials, successes and rate with its Wilson 95% interval, the seed report's score
    (mean), median tilt [deg] over all trials, position error [mm] and yaw error [deg] over the
    objects moved (an executed pivot; one never moved is 0 from its own goal), the median robot
    time per executed object [s], failure counts (and objects left out of the trials, e.g.
    ``already_upright 2 (excluded)``).

    Args:
        summary: As returned by :func:`summarize` or :func:`evaluate`.
        markdown: A Markdown table (for the README) instead of aligned plain text.
    """
    head = ["mode", "object", "trials", "success", "95% CI", "score", "tilt deg",
            "pos mm (moved)", "yaw deg (moved)", "cycle s", "failures"]  # fmt: skip
    body = []
    for mode in [m for m in PIVOT_MODES if m in summary]:
        for kind, s in summary[mode].items():
            lo, hi = s["ci95"]
            fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items()))
            excluded = ", ".join(
                f"{k} {v} (excluded)" for k, v in sorted(s.get("excluded", {}).items())
            )
            fails = ", ".join(x for x in (fails, excluded) if x)

            def num(key: str, scale: float = 1.0, digits: int = 2, s: dict = s) -> str:
                v = s.get(key)
                return "-" if v is None else f"{scale * v:.{digits}f}"

            body.append([
                mode, kind, str(s["trials"]),
                f"{s['successes']} ({100 * (s['success_rate'] or 0.0):.1f}%)",
                f"[{100 * lo:.1f}, {100 * hi:.1f}]", num("seed_score_mean", digits=1),
                num("tilt_deg_median"), num("position_error_m_median", 1e3, 1),
                num("yaw_error_deg_median"), num("cycle_s_median", digits=1), fails or "-",
            ])  # fmt: skip
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in body])
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    left = {0, 1, len(head) - 1}
    return "\n".join(
        "  ".join(c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in
                  enumerate(zip(r, widths, strict=True))).rstrip()
        for r in [head, *body]
    )  # fmt: skip


def format_targets(summary: dict[str, Any], mode: str = "slip") -> str:
    """:func:`check_targets` as a text table, with the margin of every missed target."""
    lines = [f"{'object':9} {'target':24} {'limit':>8} {'measured':>9}  verdict"]
    for t in check_targets(summary, mode):
        scale, unit = (1e3, " mm") if t["target"].startswith("position") else (1.0, "")
        v = t["measured"]
        shown = "-" if v is None else f"{scale * v:.4g}{unit}"
        verdict = "met" if t["met"] else "MISSED"
        if not t["met"] and v is not None:
            verdict += f" by {scale * abs(v - t['limit']):.3g}{unit}"
        lines.append(
            f"{t['object']:9} {t['target']:24} {scale * t['limit']:>8.4g} {shown:>9}  {verdict}"
        )
    return "\n".join(lines)


def _fmt(x: float | None, scale: float = 1.0, digits: int = 1) -> str:
    return "-" if x is None else f"{scale * x:.{digits}f}"


def format_comparison(cmp: Comparison, max_poses: int = 12) -> str:
    """A plain-text table of a comparison, then the poses only one mode solves.

    Columns: paired poses, success rate and its Wilson 95% interval, plannable fraction, executed
    pivots, hand clearance over the executed pivots (median, minimum, median at the end of the
    pivot) [mm], median wrist (joint 7) rotation [deg], median of each path's smallest
    manipulability, failures. Poses are listed as ``scene/object_index kind`` (at most
    ``max_poses`` per mode, then a count).
    """
    lines = [
        f"{'object':9} {'mode':6} {'poses':>5} {'success':>7} {'95% CI':>14} {'plannable':>9} "
        f"{'exec':>4}  {'clearance [mm]':>17} {'wrist':>6} {'manip':>6}  failures",
        f"{'':9} {'':6} {'':>5} {'':>7} {'':>14} {'':>9} {'':>4}  {'med':>5} {'min':>5} "
        f"{'end':>5} {'[deg]':>6} {'min':>6}",
    ]
    for s in cmp.stats:
        lo, hi = s.ci95
        fails = ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "-"
        lines.append(
            f"{s.object:9} {s.mode:6} {s.trials:5d} {100 * s.success_rate:6.1f}% "
            f"[{100 * lo:5.1f}, {100 * hi:5.1f}] {100 * s.plannable_fraction:8.1f}% "
            f"{s.executed:4d}  {_fmt(s.clearance_median_m, 1e3):>5} "
            f"{_fmt(s.clearance_min_m, 1e3):>5} {_fmt(s.clearance_end_median_m, 1e3):>5} "
            f"{_fmt(s.wrist_rotation_median_deg):>6} "
            f"{_fmt(s.manipulability_median, 1.0, 3):>6}  {fails}"
        )
    unpaired = f", {cmp.unpaired} unpaired rows left out" if cmp.unpaired else ""
    lines.append(f"{cmp.pairs} paired poses{unpaired}")
    for mode in cmp.modes:
        poses = cmp.only[mode]
        listed = ", ".join(f"{sc}/{i} {kind}" for _, sc, i, kind in poses[:max_poses])
        more = f", ... ({len(poses) - max_poses} more)" if len(poses) > max_poses else ""
        lines.append(f"only {mode} solves {len(poses)}: {listed or '-'}{more}")
    return "\n".join(lines)
