"""Shared fixtures. Headless plotting, offscreen rendering and single-threaded BLAS, set before
anything imports them."""

import os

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
