"""Paths to the vendored assets (nothing is downloaded at run time; standard library only).

The assets live in the repository's top-level ``data/`` folder, which the wheel installs as the
package ``reorient.data`` (``package-dir`` in ``pyproject.toml``), so the same files are found
from an editable install, a plain ``pip install .`` and a source checkout on ``sys.path``.
"""

from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path


def _data_dir() -> Path:
    """The folder holding ``franka_emika_panda/`` and ``ycb_mustard_bottle/``.

    ``reorient.data`` holds no Python file (a namespace package), so its one location is read
    from its import spec (``importlib.resources.files`` would give a ``MultiplexedPath``).
    """
    spec = find_spec("reorient.data")
    if spec is not None and spec.submodule_search_locations:  # installed, editable or not
        return Path(next(iter(spec.submodule_search_locations)))
    # A checkout used from sys.path without installing: data/ beside the package folder.
    return Path(__file__).resolve().parents[1] / "data"


#: Folder of the vendored assets.
DATA_DIR = _data_dir()

#: MuJoCo Menagerie Franka Panda (Apache-2.0), unmodified.
PANDA_DIR = DATA_DIR / "franka_emika_panda"
PANDA_XML = PANDA_DIR / "panda.xml"

#: YCB 006_mustard_bottle (CC BY 4.0): watertight visual mesh and CoACD collision parts.
BOTTLE_DIR = DATA_DIR / "ycb_mustard_bottle"
BOTTLE_MESH = BOTTLE_DIR / "mustard_bottle.obj"
BOTTLE_MASS = 0.435  # [kg], from the `manipulation` package's hydroelastic SDF of the bottle.


#: More YCB objects (CC BY 4.0), one folder per YCB id (``scripts/prepare_ycb.py``).
YCB_DIR = DATA_DIR / "ycb"


def bottle_collision_parts() -> list[Path]:
    """Return the convex collision parts of the bottle, sorted by name."""
    parts = sorted(BOTTLE_DIR.glob("collision_*.obj"))
    if not parts:
        raise FileNotFoundError(
            f"no collision parts in {BOTTLE_DIR}; run scripts/prepare_bottle.py"
        )
    return parts
