"""Randomisation specs: a distribution per physics factor, drawn per scene from (seed, scene) alone.

A spec is a TOML or JSON file (``--randomize FILE``) with one entry per factor of
:data:`reorient.sim.physics.FACTORS`; a factor left out keeps its nominal value
(:class:`~reorient.sim.physics.Physics`). An entry is a number (fixed) or a table::

    # examples/randomize_isaaclab.toml
    table_friction = 0.8                                          # fixed
    pad_friction = { dist = "uniform", low = 0.7, high = 1.3 }
    mass_scale = { dist = "uniform", low = 0.4, high = 1.6 }
    actuator_gain_scale = { dist = "log-uniform", low = 0.3, high = 3.0 }
    timestep = { dist = "fixed", value = 0.002 }

(in JSON: ``{"pad_friction": {"dist": "uniform", "low": 0.7, "high": 1.3}, ...}``). ``uniform``
draws from ``[low, high)``; ``log-uniform`` draws ``exp`` of a uniform over ``[log low, log
high)`` (``low > 0``); ``fixed`` takes ``value``. Every value must lie in its factor's range
(:data:`reorient.sim.physics.FACTOR_RANGES`). A malformed spec is refused with its place
(:class:`RandomizationError`: the file, the factor, the key).

Determinism: factor ``k`` (its position in ``FACTORS``) of scene ``i`` of a run with seed ``S``
is drawn from ``np.random.default_rng([S, i, 1, k])``, and the planner's pose noise from
``np.random.default_rng([S, i, 2])``: a scene's factors do not depend on the other factors'
distributions, on the number of scenes or workers, or on the scene layout (drawn from
``[S, i]``, :func:`reorient.sim.sampling.scene_rng`), and both grasp models see the same ones.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from reorient.sim.physics import FACTORS, Physics, PoseNoise, in_range, range_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # the same parser, released as tomli before it joined the standard library
    import tomli as tomllib

#: The distributions a factor can have.
DISTRIBUTIONS = ("fixed", "uniform", "log-uniform")
#: Third entry of the seed of a scene's factor draws and of its pose noise.
FACTOR_STREAM, NOISE_STREAM = 1, 2
_KEYS = {"fixed": ("dist", "value"), "uniform": ("dist", "low", "high"),
         "log-uniform": ("dist", "low", "high")}  # fmt: skip


class RandomizationError(ValueError):
    """A randomisation spec that cannot be used; the message names the file and the place."""


@dataclass(frozen=True)
class Distribution:
    """A factor's distribution: ``fixed`` at ``low`` (= ``high``), or ``uniform`` or
    ``log-uniform`` over ``[low, high)``."""

    dist: str
    low: float
    high: float

    @classmethod
    def fixed(cls, value: float) -> Distribution:
        return cls("fixed", float(value), float(value))

    def draw(self, rng: np.random.Generator) -> float:
        """One value (a fixed distribution draws nothing from ``rng``)."""
        if self.dist == "fixed":
            return self.low
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))
        return float(np.exp(rng.uniform(math.log(self.low), math.log(self.high))))

    def to_json(self) -> dict[str, Any]:
        if self.dist == "fixed":
            return {"dist": "fixed", "value": self.low}
        return {"dist": self.dist, "low": self.low, "high": self.high}


@dataclass(frozen=True)
class Randomization:
    """A distribution for every factor (nominal values fixed where the spec says nothing).

    ``Randomization()`` is the nominal scene: every factor fixed at its :class:`Physics` default.
    """

    factors: tuple[tuple[str, Distribution], ...] = tuple(
        (name, Distribution.fixed(getattr(Physics(), name))) for name in FACTORS
    )

    def __getitem__(self, name: str) -> Distribution:
        return dict(self.factors)[name]

    @property
    def randomized(self) -> list[str]:
        """The factors that are not fixed."""
        return [name for name, d in self.factors if d.dist != "fixed"]

    def with_fixed(self, name: str, value: float) -> Randomization:
        """This spec with ``name`` fixed at ``value`` (a sweep's level).

        Raises:
            RandomizationError: For an unknown factor or a value outside its range.
        """
        _check_name(name, "factor")
        _check_value(name, float(value), f"{name} value")
        return replace(
            self,
            factors=tuple(
                (n, Distribution.fixed(value) if n == name else d) for n, d in self.factors
            ),
        )

    def draw(self, seed: int, scene: int) -> Physics:
        """The factors of scene ``scene`` of a run with ``seed`` (see the module docstring)."""
        values = {
            name: d.draw(np.random.default_rng([int(seed), int(scene), FACTOR_STREAM, k]))
            for k, (name, d) in enumerate(self.factors)
        }
        return Physics(**values)

    def pose_noise(self, physics: Physics, seed: int, scene: int) -> PoseNoise | None:
        """The planner's pose noise for scene ``scene`` (None when ``physics`` has none)."""
        if not physics.has_pose_noise:
            return None
        return PoseNoise(physics, np.random.default_rng([int(seed), int(scene), NOISE_STREAM]))

    def to_json(self) -> dict[str, Any]:
        """Every factor's distribution, as stored in ``run.json`` (``randomize``)."""
        return {name: d.to_json() for name, d in self.factors}


def _check_name(name: str, what: str, where: str = "") -> None:
    if name not in FACTORS:
        raise RandomizationError(
            f"{where}unknown {what} {name!r}; valid factors: {', '.join(FACTORS)}"
        )


def _check_value(name: str, value: float, place: str) -> None:
    if not in_range(name, value):
        raise RandomizationError(f"{place} = {value:g} is outside the range {range_text(name)}")


def _number(value: Any, place: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RandomizationError(f"{place}: expected a number, got {value!r}")
    return float(value)


def parse_randomization(spec: Mapping[str, Any], source: str = "spec") -> Randomization:
    """A :class:`Randomization` from a parsed spec (a mapping factor -> number or table).

    Args:
        spec: The parsed TOML or JSON.
        source: Where it came from, for messages (a file name).

    Raises:
        RandomizationError: Naming ``source``, the factor and the key of the first problem.
    """
    if not isinstance(spec, Mapping):
        raise RandomizationError(
            f"{source}: expected a table of factors, got {type(spec).__name__}"
        )
    out = dict(Randomization().factors)
    for name, entry in spec.items():
        _check_name(name, "factor", f"{source}: ")
        place = f"{source}: [{name}]"
        if not isinstance(entry, Mapping):
            value = _number(entry, place)
            _check_value(name, value, place)
            out[name] = Distribution.fixed(value)
            continue
        dist = entry.get("dist")
        if dist not in DISTRIBUTIONS:
            raise RandomizationError(
                f"{place} dist: {dist!r} is not a distribution; valid: {', '.join(DISTRIBUTIONS)}"
            )
        keys = _KEYS[dist]
        extra, missing = sorted(set(entry) - set(keys)), [k for k in keys if k not in entry]
        if extra or missing:
            what = [f"unknown key(s) {extra}"] if extra else []
            what += [f"missing key(s) {missing}"] if missing else []
            raise RandomizationError(f"{place}: {' and '.join(what)}; a {dist} entry has {keys}")
        if dist == "fixed":
            value = _number(entry["value"], f"{place} value")
            _check_value(name, value, f"{place} value")
            out[name] = Distribution.fixed(value)
            continue
        low, high = _number(entry["low"], f"{place} low"), _number(entry["high"], f"{place} high")
        _check_value(name, low, f"{place} low")
        _check_value(name, high, f"{place} high")
        if not low < high:
            raise RandomizationError(f"{place}: low ({low:g}) must be below high ({high:g})")
        if dist == "log-uniform" and low <= 0.0:
            raise RandomizationError(f"{place} low: log-uniform needs low > 0, got {low:g}")
        out[name] = Distribution(dist, low, high)
    return Randomization(tuple((name, out[name]) for name in FACTORS))


def load_randomization(path: str | Path) -> Randomization:
    """Read a spec file: ``.toml`` or ``.json`` (by its suffix).

    Raises:
        RandomizationError: If the file cannot be read, is not valid TOML or JSON (with the
            parser's line and column), or holds a malformed spec (:func:`parse_randomization`).
    """
    path = Path(path)
    if path.suffix not in (".toml", ".json"):
        raise RandomizationError(f"{path}: a randomisation spec is a .toml or .json file")
    try:
        text = path.read_text()
    except OSError as err:
        raise RandomizationError(f"{path}: cannot read it ({err.strerror or err})") from None
    try:
        spec = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as err:
        kind = "TOML" if path.suffix == ".toml" else "JSON"
        raise RandomizationError(f"{path}: not valid {kind}: {err}") from None
    return parse_randomization(spec, str(path))
