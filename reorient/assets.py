"""Paths to the vendored assets (nothing is downloaded at run time; standard library only).

The assets live in the repository's top-level ``data/`` folder, which the wheel installs as the
package ``reorient.data`` (``package-dir`` in ``pyproject.toml``), so the same files are found
from an editable install, a plain ``pip install .`` and a source checkout on ``sys.path``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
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


@dataclass(frozen=True)
class YcbAsset:
    """One vendored YCB object beyond the bottle (its folder's ``provenance.json``).

    Attributes:
        kind: Its object kind name (``sugar_box``, ...).
        mesh: Watertight visual mesh, body frame O (origin at its box centre, +z its upright).
        collision_parts: Convex collision meshes (CoACD), sorted by name.
        mass: Mass from the YCB data [kg].
        upright_axis: Body axis that points up when upright.
    """

    kind: str
    mesh: Path
    collision_parts: tuple[Path, ...]
    mass: float
    upright_axis: tuple[float, float, float]


@cache
def ycb_assets() -> dict[str, YcbAsset]:
    """The vendored YCB objects beyond the bottle, by kind, in the order of their YCB ids."""
    out = {}
    for info_path in sorted(YCB_DIR.glob("*/provenance.json")):
        info = json.loads(info_path.read_text())
        kind, folder = info["kind"], info_path.parent
        out[kind] = YcbAsset(
            kind=kind,
            mesh=folder / f"{kind}.obj",
            collision_parts=tuple(sorted(folder.glob("collision_*.obj"))),
            mass=float(info["mass_kg"]),
            upright_axis=tuple(float(v) for v in info["upright_axis"]),  # type: ignore[arg-type]
        )
    return out


def bottle_collision_parts() -> list[Path]:
    """Return the convex collision parts of the bottle, sorted by name."""
    parts = sorted(BOTTLE_DIR.glob("collision_*.obj"))
    if not parts:
        raise FileNotFoundError(
            f"no collision parts in {BOTTLE_DIR}; run scripts/prepare_bottle.py"
        )
    return parts
