"""ATHENA-1: the lightest link walls that keep the tip stiffness above a target.

    python examples/lightest_sections.py [--target 800]

Minimises the total mass over the box walls of l1, l3 and l4 (beam fidelity, in-memory
runs through fem.api) subject to K = |F|/|δ| ≥ target along the instrument, with
scipy.optimize (SLSQP; every function value is one run, ~0.1 s).  The walls stay
between 1 mm and 40 % of the smaller section side.
"""

from __future__ import annotations

import argparse
import functools

import numpy as np
from scipy.optimize import minimize

from fem import api

BODIES = ("l1", "l3", "l4")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--target", type=float, default=800.0, help="least K along the axis, N/mm")
    target = p.parse_args().target
    case = api.load("cases/athena1.yaml").with_values(
        {"structure.fidelity": "beam", "structure.solver.method": "auto"}
    )
    sides = [
        min(case.get(f"structure.bodies.{b}.section")[k] for k in ("width", "height"))
        for b in BODIES
    ]
    x0 = np.array([case.get(f"structure.bodies.{b}.section.wall") for b in BODIES], float)

    @functools.cache
    def run(x: tuple[float, ...]) -> tuple[float, float]:
        res = case.with_values(
            {f"structure.bodies.{b}.section.wall": w for b, w in zip(BODIES, x, strict=True)}
        ).run(stresses=False)
        return res["total_mass_kg"], res["tip_stiffness"]["force_over_displacement_N_per_mm"]

    sol = minimize(
        lambda x: run(tuple(x))[0],
        x0,
        method="SLSQP",
        bounds=[(1.0, 0.4 * s) for s in sides],
        constraints=[{"type": "ineq", "fun": lambda x: run(tuple(x))[1] / target - 1.0}],
        options={"ftol": 1e-6, "eps": 1e-3},
    )
    m0, k0 = run(tuple(x0))
    m, k = run(tuple(sol.x))
    print(f"start: walls {np.round(x0, 3).tolist()} mm, mass {m0:.3f} kg, K {k0:.1f} N/mm")
    print(
        f"best:  walls {np.round(sol.x, 3).tolist()} mm, mass {m:.3f} kg, K {k:.1f} N/mm "
        f"(target {target:g}; {sol.message}; {run.cache_info().currsize} runs)"
    )


if __name__ == "__main__":
    main()
