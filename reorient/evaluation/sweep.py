"""One-factor sweeps: an evaluation per value of one physics factor, and their success curves.

``sweep(factor, values, ...)`` runs :func:`reorient.evaluation.runner.evaluate` once per value,
into ``DIR/<factor>=<value>/`` (each resumable on its own, and refusing to mix runs through its
``run.json``), with ``factor`` fixed at the value and every other factor as the base
randomisation says (nominal, or drawn per scene from a ``--randomize`` spec). ``DIR/sweep.json``
gathers, per value, grasp model and object class: trials, successes, the success rate with its
Wilson 95% interval, the median position error and robot cycle time, and the failure counts;
``below_90`` lists per mode and class the values where success falls below 90%.

The scenes of every value are the same (drawn from ``(seed, scene)``), except where the factor
itself changes them (``size_scale`` scales the sampled primitives).
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from reorient.evaluation.runner import BACKENDS, evaluate, load_ray_backend
from reorient.perception.perceive import PerceptionConfig
from reorient.planning.ik import DEFAULT_PATH_SEARCH
from reorient.planning.pivot import PIVOT_MODES
from reorient.sim.physics import FACTOR_UNITS, FACTORS
from reorient.sim.randomize import Randomization
from reorient.sim.sampling import CLEARANCE

#: The success rate below which a grasp model is said to fall at a value (``below_90``).
SWEEP_THRESHOLD = 0.9
#: Per class and mode, the keys of a summary kept in ``sweep.json``.
POINT_KEYS = ("trials", "successes", "success_rate", "ci95", "position_error_m_median",
              "cycle_s_median", "failures")  # fmt: skip


def value_folder(factor: str, value: float) -> str:
    """The folder of one value, e.g. ``pad_friction=0.3``."""
    return f"{factor}={value:g}"


@contextlib.contextmanager
def _backend_session(backend: str, workers: int, address: str | None) -> Iterator[None]:
    """One Ray instance for all the values of a sweep (evaluate reuses an initialised Ray)."""
    if backend != "ray":
        yield
        return
    with load_ray_backend().session(workers, address):
        yield


def sweep(
    factor: str,
    values: Sequence[float],
    modes: Sequence[str],
    objects: Sequence[str],
    trials: int,
    seed: int,
    out: str | Path,
    workers: int = 1,
    progress: bool = True,
    randomization: Randomization | None = None,
    backend: str = "local",
    address: str | None = None,
    perception: PerceptionConfig | None = None,
    initial: str = "lying",
    path_search: str = DEFAULT_PATH_SEARCH,
    min_gap: float = CLEARANCE,
    critic: str | Path | None = None,
) -> dict[str, Any]:
    """Evaluate every value of ``factor`` and write ``out/sweep.json``.

    Args:
        factor: One of :data:`reorient.sim.physics.FACTORS`.
        values: Its values, each within its range; their order is kept.
        modes, objects, trials, seed, workers, progress, backend, address, perception, initial,
            path_search, min_gap, critic: As for :func:`reorient.evaluation.runner.evaluate`,
            for each value.
        out: The sweep's folder.
        randomization: The base spec of the other factors (None: nominal).

    Returns:
        The contents of ``sweep.json``.

    Raises:
        ValueError: For an unknown factor (valid ones listed), a value out of its range, no or
            repeated values, or a folder that holds a sweep of another factor; and whatever
            :func:`evaluate` refuses.
    """
    if factor not in FACTORS:
        raise ValueError(f"Unknown factor {factor!r}; valid factors: {', '.join(FACTORS)}")
    values = [float(v) for v in values]
    if not values or len(set(values)) != len(values):
        raise ValueError(f"give one or more distinct values for {factor}, got {values}")
    if backend not in BACKENDS:
        raise ValueError(f"Unknown backend {backend!r}; valid backends: {BACKENDS}")
    base = randomization or Randomization()
    specs = [base.with_fixed(factor, v) for v in values]  # checks every value before any runs
    folder = Path(out)
    path = _sweep_file(folder, factor)
    t0 = time.perf_counter()
    points = []
    with _backend_session(backend, workers, address):
        for value, spec in zip(values, specs, strict=True):
            name = value_folder(factor, value)
            summary = evaluate(
                modes, objects, trials, seed, folder / name, workers=workers, progress=progress,
                randomization=spec, backend=backend, address=address, perception=perception,
                initial=initial, path_search=path_search, min_gap=min_gap, critic=critic,
            )  # fmt: skip
            points.append({"value": value, "dir": name, "wall_s": summary["wall_s"],
                           "results": _point_results(summary)})  # fmt: skip
    out_json = {
        "factor": factor,
        "unit": FACTOR_UNITS[factor],
        "values": values,
        "modes": list(modes),
        "objects": list(objects),
        "trials": trials,
        "seed": seed,
        "randomize": base.to_json(),
        "threshold": SWEEP_THRESHOLD,
        "below_90": _below(points),
        "wall_s": round(sum(p["wall_s"] or 0.0 for p in points), 2),
        "this_run_wall_s": round(time.perf_counter() - t0, 2),
        "points": points,
    }
    path.write_text(json.dumps(out_json, indent=2) + "\n")
    return out_json


def _sweep_file(folder: Path, factor: str) -> Path:
    """``folder/sweep.json`` (the folder made), refusing a folder that holds another factor's."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "sweep.json"
    if path.exists():
        old = json.loads(path.read_text()).get("factor")
        if old != factor:
            raise ValueError(
                f"{folder} holds a sweep of {old}, not {factor}; choose another output folder"
            )
    return path


def _point_results(summary: dict[str, Any]) -> dict[str, dict[str, dict[str, Any]]]:
    """One value's results in ``sweep.json``: ``POINT_KEYS`` of each mode and class."""
    return {
        mode: {kind: {k: s[k] for k in POINT_KEYS} for kind, s in summary[mode].items()}
        for mode in PIVOT_MODES
        if mode in summary
    }


def _below(points: list[dict[str, Any]]) -> dict[str, dict[str, list[float]]]:
    """Per mode and class, the values where success falls below ``SWEEP_THRESHOLD``."""
    below: dict[str, dict[str, list[float]]] = {}
    for p in points:
        for mode, kinds in p["results"].items():
            for kind, s in kinds.items():
                lst = below.setdefault(mode, {}).setdefault(kind, [])
                if s["success_rate"] is not None and s["success_rate"] < SWEEP_THRESHOLD:
                    lst.append(p["value"])
    return below


def format_sweep(result: dict[str, Any], markdown: bool = False) -> str:
    """A table of a sweep: one row per value, per grasp model and class the success rate with its
    Wilson 95% interval and the median position error [mm]; then, per model, the values where
    a class falls below the threshold. ``markdown``: the same as a Markdown table (for the
    README)."""
    factor, unit = result["factor"], result["unit"]
    cols = [
        (mode, kind) for mode, kinds in result["points"][0]["results"].items() for kind in kinds
    ]
    cell = {}
    for p in result["points"]:
        for mode, kind in cols:
            s = p["results"].get(mode, {}).get(kind)
            cell[p["value"], mode, kind] = s
    name = f"{factor}{f' [{unit}]' if unit and unit != 'x' else ''}"

    def rate(s: dict | None, interval: bool) -> str:
        if s is None or s["success_rate"] is None:
            return "-"
        lo, hi = s["ci95"]
        ci = f" [{100 * lo:.0f}, {100 * hi:.0f}]" if interval else ""
        return f"{100 * s['success_rate']:.0f}%{ci}"

    def pos(s: dict | None) -> str:
        v = None if s is None else s["position_error_m_median"]
        return "-" if v is None else f"{1e3 * v:.1f}"

    values = [p["value"] for p in result["points"]]
    falls = []
    for mode, kinds in result["below_90"].items():
        text = "; ".join(
            f"{kind} at {', '.join(f'{v:g}' for v in vals)}" if vals else f"{kind} never"
            for kind, vals in kinds.items()
        )
        falls.append(f"{mode} below {100 * result['threshold']:.0f}%: {text}")
    if markdown:
        head = [name, *(f"{m} {k}" for m, k in cols)]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for v in values:
            cells = [f"{rate(cell[v, m, k], True)}, {pos(cell[v, m, k])} mm" for m, k in cols]
            lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
        return "\n".join([*lines, "", *(f"- {f}" for f in falls)])
    lines = [f"{name}: success (95% CI), median position error"]
    for v in values:
        cells = [f"{m} {k} {rate(cell[v, m, k], True)} {pos(cell[v, m, k])} mm" for m, k in cols]
        lines.append(f"{v:>8g}  " + "; ".join(cells))
    return "\n".join(lines + falls)
