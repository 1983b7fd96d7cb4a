"""The robots' geometrically nonlinear tip displacement beside the linear one (issue 13,
item 4).

The paper ran "a static nonlinear step" in Abaqus; the main job's step is linear.  After
the linear solve the same solid model (the same mesh, couplings and connectors) is solved
again by :func:`fem.solve.nonlinear.solve_nonlinear`: total Lagrangian solids, the
couplings' rigid offsets and the connectors' frames turning with their reference points,
the load (30 N along the instrument and gravity) fixed in direction.  The difference
says whether the linear step the table reports is adequate for the robot under its
working load.  One load increment: at a working load the tangent of the undeformed
robot serves every iteration (one factorisation; see the solver's module).

A model the nonlinear step cannot take (beam or shell bodies: their corotational form is
missing) gets the reason instead of a number.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fem.errors import InputError, SolverError


def nonlinear_tip(model, linear, tip: str) -> dict[str, Any]:
    """``{"nonlinear": {...}}`` for results.json: the tip displacement of the nonlinear
    step and of the linear one (mm), their difference, and the solver's record.

    Args:
        model: the solved :class:`fem.model.Model`; linear: its linear
            :class:`fem.solve.analysis.Solution`; tip: the tip's reference point name.
    """
    from fem.solve.nonlinear import solve_nonlinear

    try:
        nl = solve_nonlinear(model, increments=1, tol=1e-8)
    except (InputError, SolverError) as exc:
        return {"nonlinear": {"skipped": str(exc)}}
    rp = model.reference_points[tip]
    d_nl, d_lin = nl.displacement[rp], linear.displacement[rp]
    m_nl, m_lin = float(np.linalg.norm(d_nl)), float(np.linalg.norm(d_lin))
    last = nl.history[-1]
    return {
        "nonlinear": {
            "tip_displacement_mm": d_nl.tolist(),
            "tip_displacement_linear_mm": d_lin.tolist(),
            "difference_percent": 100.0 * (m_nl - m_lin) / max(m_lin, 1e-300),
            "difference_vector_percent": 100.0
            * float(np.linalg.norm(d_nl - d_lin))
            / max(m_lin, 1e-300),
            "iterations": int(last["iterations"]),
            "factorisations": int(nl.factorisations),
            "final_residual": float(last["residuals"][-1]),
            "step": "static, nlgeom: one increment, loads fixed in direction",
        }
    }


def nonlinear_markdown(d: dict[str, Any], label: str) -> str:
    """The report's section on the result of :func:`nonlinear_tip`."""
    if "skipped" in d:
        return f"\n## Nonlinear static step ({label})\n\nNot run: {d['skipped']}\n"
    a, b = np.array(d["tip_displacement_mm"]), np.array(d["tip_displacement_linear_mm"])
    return (
        f"\n## Nonlinear static step ({label})\n\n"
        "The same solid model under the same load, geometrically nonlinear (NLGEOM: "
        "finite rotations of the solids, of the couplings' offsets and of the connectors' "
        f"frames; {d['iterations']} Newton iterations on {d['factorisations']} "
        f"factorisation(s), residual {d['final_residual']:.1e}). Tip displacement "
        f"**{np.linalg.norm(a):.6g} mm** against the linear step's {np.linalg.norm(b):.6g} "
        f"mm: **{d['difference_percent']:+.3g} %** in magnitude, "
        f"{d['difference_vector_percent']:.3g} % as a vector. The linear step the table "
        "reports is "
        + (
            "adequate at this load."
            if abs(d["difference_vector_percent"]) < 1.0
            else "not adequate at this load: use the nonlinear numbers."
        )
        + "\n"
    )
