"""Shared fixtures. Headless plotting, offscreen rendering and single-threaded BLAS, set before
anything imports them."""

import os
import re
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from reorient.config import select_offscreen_gl  # noqa: E402  (standard library only)

# Offscreen rendering (EGL) without a display: MuJoCo reads MUJOCO_GL once, when first imported.
select_offscreen_gl()


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, fresh for each test."""
    return np.random.default_rng(20261213)


def rrd_entities(path: Path) -> set[str]:
    """The entity paths of a Rerun recording, from ``rerun rrd stats``."""
    rerun = Path(sys.executable).parent / "rerun"
    out = subprocess.run(
        [str(rerun if rerun.exists() else "rerun"), "rrd", "stats", str(path)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    section = out.split("Num chunks per entity", 1)[1].split("\n\n", 1)[0]
    return set(re.findall(r"^(/\S+):", section, flags=re.M))


@pytest.fixture
def entities():
    """:func:`rrd_entities`, for tests."""
    return rrd_entities
