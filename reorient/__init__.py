"""reorient: turning fallen objects upright with a Franka Panda by pivoting about an edge.

The package is layered; each subpackage imports only from those above it in this list:

- :mod:`reorient.geometry`: screw motions and ScLERP, oriented boxes, pivot edges, objects
  (numpy, scipy, pytransform3d, trimesh; never MuJoCo);
- :mod:`reorient.sim`: the Panda and the scene in MuJoCo (``MjSpec``), sampling, scene files,
  the robot's clearance above the table;
- :mod:`reorient.perception`: depth images from the scene's cameras, segmentation, object
  estimates and beliefs;
- :mod:`reorient.planning`: grasp, IK (the Panda's closed form, its grid's shortest path, and
  mink), approach paths (OMPL) and timing (ruckig), the pivot plan;
- :mod:`reorient.rollout`: the controller, the judge (every tolerance and the success test), one
  scene, the ``trials.jsonl`` row, Rerun recordings and video;
- :mod:`reorient.evaluation`: statistics, the resumable parallel runner, the rigid-vs-slip
  comparison, report tables;
- :mod:`reorient.viz`: matplotlib figures;
- :mod:`reorient.cli`: ``python -m reorient demo | evaluate | report``.

Below them, :mod:`reorient.assets` (paths to the vendored models) and :mod:`reorient.config`
(run-wide switches) use the standard library only. Importing ``reorient`` loads nothing heavy;
a subpackage is imported on first use, e.g. ``reorient.sim.build_scene``.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__version__ = "0.1.0"

#: The layers, from the bottom up.
SUBPACKAGES = ("geometry", "sim", "perception", "planning", "rollout", "evaluation", "viz")

__all__ = ["SUBPACKAGES", "__version__", *SUBPACKAGES]


def __getattr__(name: str) -> ModuleType:
    """Import a subpackage on first attribute access (``reorient.sim``), so that
    ``import reorient`` stays light."""
    if name in SUBPACKAGES:
        return importlib.import_module(f"reorient.{name}")
    raise AttributeError(f"module 'reorient' has no attribute {name!r}; subpackages: {SUBPACKAGES}")
