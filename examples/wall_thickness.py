"""ATHENA-1: link tube wall thickness against tip stiffness and mass (beam fidelity).

    python examples/wall_thickness.py [--out reports/examples]

Every carriage-to-apex (l1) and carriage-to-slider (l3) link gets the same box wall;
each variant is one in-memory run of the case (fem.api), ~0.1 s.  Writes
wall_thickness.csv and wall_thickness.png.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from fem import api


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("reports/examples"))
    out = p.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    case = api.load("cases/athena1.yaml").with_values(
        {"structure.fidelity": "beam", "structure.solver.method": "auto"}
    )
    rows = []
    for wall in np.arange(1.0, 8.01, 0.5):
        res = case.with_values(
            {"structure.bodies.l1.section.wall": wall, "structure.bodies.l3.section.wall": wall}
        ).run(stresses=False)
        t = res["tip_stiffness"]
        rows.append(
            (
                wall,
                t["force_over_displacement_N_per_mm"],
                min(t["lateral_N_per_mm"]),
                res["total_mass_kg"],
            )
        )
        print(
            f"wall {wall:4.1f} mm: K {rows[-1][1]:7.1f} N/mm, lateral {rows[-1][2]:5.2f} N/mm, "
            f"mass {rows[-1][3]:6.2f} kg"
        )
    with (out / "wall_thickness.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["wall_mm", "K_axial_N_per_mm", "K_lateral_min_N_per_mm", "mass_kg"])
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = np.array(rows)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(a[:, 0], a[:, 1], "o-", label="K = |F|/|δ| along the instrument")
    ax.set(
        xlabel="l1 / l3 box wall [mm]",
        ylabel="tip stiffness [N/mm]",
        title="ATHENA-1 (beam model): link wall against stiffness and mass",
    )
    ax2 = ax.twinx()
    ax2.plot(a[:, 0], a[:, 3], "s--", c="tab:red", label="total mass")
    ax2.set_ylabel("mass [kg]")
    fig.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "wall_thickness.png", dpi=110)
    print(f"written: {out}/wall_thickness.csv, wall_thickness.png")


if __name__ == "__main__":
    main()
