"""Draw the README's sweep figure from committed sweeps: success against each factor, per grasp
model and object class (``reorient.viz.sweep.plot_sweep_overview``).

Usage::

    .venv/bin/python scripts/make_sweep_figure.py data/results/sweeps --out docs/sweeps.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from reorient.viz.sweep import plot_sweep_overview

#: The order of the columns (factors not swept are skipped).
ORDER = ("pad_friction", "table_friction", "mass_scale", "size_scale", "actuator_gain_scale")


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("sweeps", type=Path, help="folder holding one sweep folder per factor")
    p.add_argument("--out", type=Path, default=Path("docs/sweeps.png"), help="PNG to write")
    args = p.parse_args()
    found = {f.parent.name: json.loads(f.read_text()) for f in args.sweeps.glob("*/sweep.json")}
    if not found:
        p.error(f"no */sweep.json under {args.sweeps}")
    results = [found[k] for k in ORDER if k in found] + [
        v for k, v in sorted(found.items()) if k not in ORDER
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot_sweep_overview(results).savefig(args.out, dpi=110)
    print(f"wrote {args.out} ({', '.join(r['factor'] for r in results)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
