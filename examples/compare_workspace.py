"""ATHENA-1 against ATHENA-2 over the whole workspace: tip stiffness maps on Dask.

python examples/compare_workspace.py [--step 25] [--scheduler tcp://host:8786]
"""

import argparse
from pathlib import Path

from fem.parallel import cluster
from geometry.stiffness_map import plot_compared, stiffness_map, write_map

if __name__ == "__main__":  # Dask's local workers are processes: they import this file
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--step", type=float, default=25.0)
    p.add_argument("--scheduler", default=None)
    a = p.parse_args()
    out = Path("reports/examples")
    out.mkdir(parents=True, exist_ok=True)
    with cluster(a.scheduler) as client:
        maps = [
            stiffness_map(f"cases/{c}.yaml", a.step, client=client) for c in ("athena1", "athena2")
        ]
    for m, label in zip(maps, ("ATHENA-1", "ATHENA-2"), strict=True):
        write_map(m, out, label)
        print(label, {k: v for k, v in m.summary()["K_axis_N_per_mm"].items()})
    plot_compared(maps, out / "stiffness_maps_compared.png", ["ATHENA-1", "ATHENA-2"])
