"""The robots' geometrically nonlinear tip displacement beside the linear one (issue 13,
item 4).

The paper ran "a static nonlinear step" in Abaqus; the main job's step is linear.  The
robot's beam-fidelity model at the same pose (``structure.nonlinear: beam``, the
default: the one its frequencies come from, :mod:`geometry.robot_dynamics`) or the run's
own model (``own``: the solid model the table reports) is solved linear and
geometrically nonlinear by :func:`fem.solve.nonlinear.solve_nonlinear`: total
Lagrangian solids or corotational beams, the couplings' rigid offsets and the
connectors' frames turning with their reference points, the load (30 N along the
instrument and gravity) fixed in direction.  The difference says whether the linear
step the table reports is adequate for the robot under its working load.  One load
increment, from the linear solution (``start``: the linear step is solved anyway), so
the first tangent is the one there (see the solver's module).

A model the nonlinear step cannot take (a kinematic coupling on some translations only)
gets the reason instead of a number.  On the solid models the step adds 41 s
(ATHENA-1) and 116 s (ATHENA-2) at their default meshes (measured 2026-12-23), and
ATHENA-2's run of it peaked at 8.0 GiB (at size factor 1.19), past the main job's 8 GB
(issue 8), so the beam model is the default; the two models agree within 0.07 points
(README, "The solid robots take the nonlinear step")."""

from __future__ import annotations

from typing import Any

import numpy as np

from fem.errors import InputError, SolverError


def nonlinear_tip(model, linear, tip: str) -> dict[str, Any]:
    """``{"nonlinear": {...}}`` for results.json: the tip displacement of the nonlinear
    step and of the linear one (mm), their difference, and the solver's record.

    Args:
        model: the solved :class:`fem.model.Model`; linear: its linear
            :class:`fem.solve.analysis.Solution`; tip: ``output.tip`` (a reference point
            or a node set).
    """
    from fem.solve.nonlinear import solve_nonlinear

    try:
        nl = solve_nonlinear(model, increments=1, tol=1e-8, start=linear.u)
    except (InputError, SolverError) as exc:
        return {"nonlinear": {"skipped": str(exc)}}
    from fem.output.results import tip_nodes

    nodes = tip_nodes(model, tip)  # the tip's reference point (solid) or node (beam)
    d_nl = nl.displacement[nodes].mean(axis=0)
    d_lin = linear.displacement[nodes].mean(axis=0)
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
            "step": "static, nlgeom: one increment from the linear solution, loads fixed in "
            "direction",
        }
    }


def nonlinear_markdown(d: dict[str, Any], label: str) -> str:
    """The report's section on the result of :func:`nonlinear_tip`."""
    if "skipped" in d:
        return f"\n## Nonlinear static step ({label})\n\nNot run: {d['skipped']}\n"
    a, b = np.array(d["tip_displacement_mm"]), np.array(d["tip_displacement_linear_mm"])
    return (
        f"\n## Nonlinear static step ({label})\n\n"
        f"From {d.get('model', 'the model')}, under the same load, linear and geometrically "
        "nonlinear (NLGEOM: finite rotations of the elements, the couplings' offsets and the "
        f"connectors' frames turning; {d['iterations']} Newton iterations on {d['factorisations']} "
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
