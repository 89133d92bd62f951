"""Paths to the vendored assets in ``data/`` (nothing is downloaded at run time)."""

from __future__ import annotations

from pathlib import Path

#: Repository data folder. The package is used from a source checkout (``pip install -e .``).
DATA_DIR = Path(__file__).resolve().parents[1] / "data"

#: MuJoCo Menagerie Franka Panda (Apache-2.0), unmodified.
PANDA_DIR = DATA_DIR / "franka_emika_panda"
PANDA_XML = PANDA_DIR / "panda.xml"

#: YCB 006_mustard_bottle (CC BY 4.0): watertight visual mesh and CoACD collision parts.
BOTTLE_DIR = DATA_DIR / "ycb_mustard_bottle"
BOTTLE_MESH = BOTTLE_DIR / "mustard_bottle.obj"
BOTTLE_MASS = 0.435  # [kg], from the `manipulation` package's hydroelastic SDF of the bottle.


def bottle_collision_parts() -> list[Path]:
    """Return the convex collision parts of the bottle, sorted by name."""
    parts = sorted(BOTTLE_DIR.glob("collision_*.obj"))
    if not parts:
        raise FileNotFoundError(
            f"no collision parts in {BOTTLE_DIR}; run scripts/prepare_bottle.py"
        )
    return parts


def load_bottle_mesh():  # -> trimesh.Trimesh (import kept local: trimesh is slow to import)
    """Load the bottle's watertight visual mesh in its body frame O (origin at the box centre)."""
    import trimesh

    return trimesh.load(BOTTLE_MESH, force="mesh", process=False)
