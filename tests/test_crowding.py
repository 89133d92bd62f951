"""Crowded tables: objects lying against each other (footprints touching), pairs at a gap."""

import numpy as np
import pytest

from reorient.geometry.footprint import footprint, polygon_gap, polygon_overlap
from reorient.sim.sampling import PAIR_LAYOUTS, sample_pair, scene_rng


def test_polygon_overlap_is_the_depth_that_parts_two_outlines():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert polygon_overlap(square, square + np.array([0.75, 0.0])) == pytest.approx(0.25)
    assert polygon_overlap(square, square + np.array([1.0, 0.0])) == 0.0  # touching
    assert polygon_overlap(square, square + np.array([1.5, 0.2])) == 0.0  # apart
    assert polygon_overlap(square, 0.5 * square + 0.25) == pytest.approx(0.75)  # inside


@pytest.mark.parametrize("layout", PAIR_LAYOUTS)
@pytest.mark.parametrize("gap", [0.0, 0.01, 0.03])
def test_a_pair_lies_parallel_at_the_gap_asked_for(layout, gap):
    first, second = sample_pair(["cuboid", "cylinder"], scene_rng(3, 1), gap, layout)
    a, b = footprint(first.spec, first.X_WO), footprint(second.spec, second.X_WO)
    assert polygon_gap(a, b) == pytest.approx(gap, abs=1e-6) and polygon_overlap(a, b) < 1e-6
    up0 = first.spec.upright_axes_W(first.X_WO)[0]
    up1 = second.spec.upright_axes_W(second.X_WO)[0]
    assert abs(up0 @ up1) == pytest.approx(1.0)  # parallel long axes
    centres = second.X_WO[:3, 3] - first.X_WO[:3, 3]
    along = abs(centres[:2] @ up0[:2]) / np.linalg.norm(centres[:2])
    assert along > 0.99 if layout == "end" else along < 1e-6
    with pytest.raises(ValueError, match=r"a pair is two kinds, a layout in"):
        sample_pair(["cuboid"], scene_rng(0, 0), gap, layout)
