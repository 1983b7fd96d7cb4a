"""What a geometrically nonlinear static step writes: ``results.json``, ``model.vtu``
with the nonlinear and the linear displacement, ``nlgeom.png`` and the report.

``results.json`` keys: ``case``, ``step`` (``"static, nlgeom"``), ``tip_displacement_mm``
and ``tip_displacement_linear_mm`` (mean over the tip set, or the tip reference point;
null without ``output.tip``), ``nonlinear_difference_percent`` (100 (|δ_nl| − |δ_lin|) /
|δ_lin| at the tip, or at the node of the largest displacement without a tip),
``max_displacement_mm`` and ``max_displacement_linear_mm``, ``reaction_sum_N`` (the
supports' reactions in the deformed state, f_int − f_ext), ``equilibrium_error``
(forces and moments about the deformed positions, |Σ R + Σ F| / |Σ F|), ``nlgeom``
({increments, cutbacks, factorisations, iterations, final residual, history}), ``dofs``,
``timings_s``, ``versions`` and ``warnings``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from fem.output.document import Heading, Paragraph, Table, write_step_report


def _tip(model, disp: np.ndarray, tip: str | None) -> np.ndarray | None:
    if tip is None:
        return None
    from fem.output.results import tip_nodes

    return disp[tip_nodes(model, tip)].mean(axis=0)


def nonlinear_results(name: str, nl: Any, lin: Any, tip: str | None, warnings: list) -> dict:
    """The ``results.json`` mapping of a nonlinear static step (see the module docstring)."""
    from fem.output.results import versions

    model, dm = nl.model, nl.dofmap
    d_nl, d_lin = nl.displacement, np.nan_to_num(lin.displacement)
    t_nl, t_lin = _tip(model, d_nl, tip), _tip(model, d_lin, tip)
    mag_nl, mag_lin = np.linalg.norm(d_nl, axis=1), np.linalg.norm(d_lin, axis=1)
    ref = (np.linalg.norm(t_nl), np.linalg.norm(t_lin)) if t_nl is not None else None
    if ref is None:
        k = int(np.argmax(mag_nl))
        ref = (mag_nl[k], mag_lin[k])
    f_ext = nl.f_ext  # in the deformed state (follower loads turned)
    reac = nl.reaction  # the supports' reactions in the deformed state
    node, comp = dm.node_of_dof()
    tr, rot = comp < 3, comp >= 3
    Fn, Rn = np.zeros((dm.n_nodes, 3)), np.zeros((dm.n_nodes, 3))
    Fn[node[tr], comp[tr]] = f_ext[: node.size][tr]
    Rn[node[tr], comp[tr]] = reac[: node.size][tr]
    Mn = np.zeros((dm.n_nodes, 3))  # applied and reaction moments at 6-DOF nodes
    Mn[node[rot], comp[rot] - 3] = (f_ext + reac)[: node.size][rot]
    # forces and moments balance about the deformed positions (rotational equilibrium in
    # the current configuration: what a wrong large-rotation solution would break)
    x = model.points + d_nl
    L = float(np.linalg.norm(model.points.max(axis=0) - model.points.min(axis=0))) or 1.0
    moment = np.cross(x, Fn + Rn).sum(axis=0) + Mn.sum(axis=0)
    total = np.concatenate([(Fn + Rn).sum(axis=0), moment / L])
    Ma = np.zeros((dm.n_nodes, 3))
    Ma[node[rot], comp[rot] - 3] = f_ext[: node.size][rot]
    applied = np.concatenate([Fn.sum(axis=0), (np.cross(x, Fn).sum(axis=0) + Ma.sum(axis=0)) / L])
    eq = float(np.linalg.norm(total) / max(np.linalg.norm(applied), 1e-300))
    R = Rn.sum(axis=0)
    last = nl.history[-1]
    return {
        "case": name,
        "step": "static, nlgeom",
        "tip_displacement_mm": None if t_nl is None else t_nl.tolist(),
        "tip_displacement_linear_mm": None if t_lin is None else t_lin.tolist(),
        "nonlinear_difference_percent": float(100 * (ref[0] - ref[1]) / max(ref[1], 1e-300)),
        "max_displacement_mm": float(mag_nl.max()),
        "max_displacement_linear_mm": float(mag_lin.max()),
        "reaction_sum_N": R.tolist(),
        "equilibrium_error": eq,
        "nlgeom": {
            "increments": len(nl.history),
            "cutbacks": nl.cutbacks,
            "factorisations": nl.factorisations,
            "iterations": [h["iterations"] for h in nl.history],
            "final_residual": float(last["residuals"][-1]),
            "history": nl.history,
        },
        "dofs": int(dm.n_dofs),
        "timings_s": {},
        "versions": versions(),
        "warnings": list(warnings),
    }


def write_nonlinear_vtu(path: Path, nl: Any, lin: Any) -> None:
    """``model.vtu``: ``displacement`` (nonlinear) and ``displacement_linear`` (meshio)."""
    import meshio

    from fem.elements import FAMILIES

    model = nl.model
    point_data = {
        "displacement": nl.displacement,
        "displacement_linear": np.nan_to_num(lin.displacement),
    }
    cells = [(FAMILIES[p.kind].meshio, p.cells) for p in model.parts]
    part_id = [np.full(p.cells.shape[0], i, dtype=np.int32) for i, p in enumerate(model.parts)]
    meshio.Mesh(model.points, cells, point_data=point_data, cell_data={"part_id": part_id}).write(
        path
    )


def render_nonlinear(nl: Any, lin: Any, out: Path, title: str):
    """``nlgeom.png``: the nonlinear and the linear deformed shapes side by side."""
    from fem.output.images import Picture
    from fem.output.modal import render_mode_shapes

    n = nl.displacement.shape[0]
    d_lin = np.nan_to_num(lin.displacement)
    shapes = [np.hstack([d, np.zeros((n, 3))]) for d in (nl.displacement, d_lin)]
    X = nl.model.points
    size = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))
    umax = float(np.linalg.norm(d_lin, axis=1).max())
    # true scale when the motion is visible; else one magnification for both, so that
    # the difference shows
    factor = 1.0 if umax >= 0.02 * size or umax == 0 else 0.08 * size / umax
    path = render_mode_shapes(
        nl.model, shapes, ["nonlinear (NLGEOM)", "linear"], Path(out) / "nlgeom.png", factor
    )
    caption = (
        f"{title}: the nonlinear and the linear deformed shapes at the same scale "
        f"(x{factor:.3g}) over the undeformed edges, coloured by |u|"
    )
    return Picture(path, caption)


def write_nonlinear_reports(folder: Path, res: dict, pictures: list, description: str = ""):
    """``report.md`` and ``report.html`` of a nonlinear static step."""
    blocks: list = [Paragraph(description)] if description else []
    g = res["nlgeom"]
    blocks.append(
        Paragraph(
            "Geometrically nonlinear static step (total Lagrangian, St. Venant–Kirchhoff; "
            f"loads fixed in direction): {g['increments']} increments, {g['cutbacks']} "
            f"cut-backs, Newton iterations {g['iterations']}, final residual "
            f"{g['final_residual']:.1e}; equilibrium error {res['equilibrium_error']:.1e}."
        )
    )
    rows = [
        (
            "largest displacement [mm]",
            f"{res['max_displacement_mm']:.6g}",
            f"{res['max_displacement_linear_mm']:.6g}",
        )
    ]
    if res["tip_displacement_mm"] is not None:
        rows.insert(
            0,
            (
                "tip displacement [mm]",
                str([float(f"{x:.5g}") for x in res["tip_displacement_mm"]]),
                str([float(f"{x:.5g}") for x in res["tip_displacement_linear_mm"]]),
            ),
        )
    blocks.append(Heading("Nonlinear beside linear"))
    blocks.append(
        Table(
            ("quantity", "nonlinear", "linear"),
            tuple(rows),
            caption=f"difference {res['nonlinear_difference_percent']:+.3g} % in |δ|",
            numeric=(False, True, True),
        )
    )
    return write_step_report(
        folder, f"{res['case']}: nonlinear static", blocks, pictures, res["warnings"]
    )


def nonlinear_summary(res: dict) -> str:
    """The terminal summary of a nonlinear static step."""
    g = res["nlgeom"]
    lines = [f"case                                  {res['case']} (nonlinear static step)"]
    if res["tip_displacement_mm"] is not None:
        tn = np.linalg.norm(res["tip_displacement_mm"])
        tl = np.linalg.norm(res["tip_displacement_linear_mm"])
        lines.append(f"tip displacement |δ|                  {tn:.6g} mm (linear {tl:.6g} mm)")
    lines.append(
        f"nonlinear − linear                    {res['nonlinear_difference_percent']:+.3g} %"
    )
    lines.append(f"increments / iterations               {g['increments']} / {g['iterations']}")
    lines.append(f"equilibrium error                     {res['equilibrium_error']:.2e}")
    lines += [f"warning                               {w}" for w in res["warnings"]]
    return "\n".join(lines)
