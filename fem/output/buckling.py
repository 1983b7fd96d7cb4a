"""What a buckling step writes: ``results.json``, ``model.vtu`` with the preload and the
buckling modes, ``buckling_modes.png`` and the report (``report.md`` / ``report.html``).

A buckling run has its own ``results.json`` keys: ``case``, ``step`` (``"buckling"``),
``buckling_factors`` (the lowest positive load factors λ, ascending: the critical load is
λ × the case's loads, gravity included), ``lowest_buckling_factor`` (or null: no
buckling under this load), ``modes`` (per mode: its number, factor and residual
‖(K + λK_σ)φ‖/‖Kφ‖), ``preload`` (the static step's ``residual``, ``equilibrium_error``
and largest displacement, mm), ``dofs``, ``unknowns``, ``elements``, ``solver``,
``timings_s``, ``versions`` and ``warnings``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from fem.output.document import Heading, Paragraph, Table, write_step_report


def buckling_results(name: str, bs: Any, warnings: list[str]) -> dict:
    """The ``results.json`` mapping of a buckling step (see the module docstring)."""
    from fem.output.results import versions

    pre = bs.preload
    factors = [float(x) for x in bs.factors]
    return {
        "case": name,
        "step": "buckling",
        "buckling_factors": factors,
        "lowest_buckling_factor": factors[0] if factors else None,
        "modes": [
            {"mode": i + 1, "factor": f, "residual": float(r)}
            for i, (f, r) in enumerate(zip(factors, bs.residuals, strict=True))
        ],
        "preload": {
            "residual": float(pre.checks["residual"]),
            "equilibrium_error": float(pre.checks["equilibrium_error"]),
            "max_displacement_mm": float(np.nanmax(np.linalg.norm(pre.displacement, axis=1))),
        },
        "dofs": int(bs.dofmap.n_dofs),
        "unknowns": int(bs.elimination.T.shape[1]),
        "elements": int(sum(p.cells.shape[0] for p in bs.model.parts)),
        "solver": {**bs.solver, "preload": pre.solver.get("method")},
        "timings_s": bs.timings,
        "versions": versions(),
        "warnings": list(warnings),
    }


def write_buckling_vtu(path: Path, bs: Any) -> None:
    """``model.vtu``: the mesh with the preload's ``displacement`` and ``buckling_mode_1``
    … ``buckling_mode_k`` (largest translation 1 mm), and the part id (meshio)."""
    import meshio

    from fem.elements import FAMILIES

    model = bs.model
    point_data = {"displacement": np.nan_to_num(bs.preload.displacement)}
    for i in range(bs.factors.size):
        point_data[f"buckling_mode_{i + 1}"] = np.nan_to_num(bs.modes[i, :, :3])
    cells = [(FAMILIES[p.kind].meshio, p.cells) for p in model.parts]
    part_id = [np.full(p.cells.shape[0], i, dtype=np.int32) for i, p in enumerate(model.parts)]
    meshio.Mesh(model.points, cells, point_data=point_data, cell_data={"part_id": part_id}).write(
        path
    )


def render_buckling_modes(bs: Any, out: Path, title: str, n_shown: int = 4):
    """``buckling_modes.png``: the lowest modes (up to ``n_shown``) with their factors, or
    None when there is none."""
    from fem.output.images import Picture
    from fem.output.modal import render_mode_shapes

    k = min(n_shown, bs.factors.size)
    if k == 0:
        return None
    labels = [f"buckling mode {i + 1}: factor {bs.factors[i]:.4g}" for i in range(k)]
    path = render_mode_shapes(
        bs.model, [bs.modes[i] for i in range(k)], labels, Path(out) / "buckling_modes.png"
    )
    caption = (
        f"{title}: buckling modes 1–{k} (linear buckling about the case's loads), deformed "
        "to 8 % of the model size over the undeformed edges, coloured by |u|"
    )
    return Picture(path, caption)


def write_buckling_reports(
    folder: Path, res: dict, pictures: list, description: str = ""
) -> list[Path]:
    """``report.md`` and ``report.html`` of a buckling step."""
    blocks: list = []
    if description:
        blocks.append(Paragraph(description))
    lowest = res["lowest_buckling_factor"]
    blocks.append(
        Paragraph(
            "Linear buckling (Abaqus *BUCKLE) about the static state of the case's loads: "
            "the critical load is the factor times the applied loads (gravity included). "
            + (
                f"Lowest factor {lowest:.6g}."
                if lowest is not None
                else "No positive factor: the loads stiffen every mode or stress none "
                "(no buckling)."
            )
        )
    )
    rows = tuple(
        (str(m["mode"]), f"{m['factor']:.6g}", f"{m['residual']:.1e}") for m in res["modes"]
    )
    if rows:
        blocks.append(Heading("Load factors"))
        blocks.append(
            Table(
                ("mode", "load factor", "residual"),
                rows,
                caption="residual ‖(K + λK_σ)φ‖/‖Kφ‖",
                numeric=(True, True, True),
            )
        )
    p = res["preload"]
    blocks.append(
        Paragraph(
            f"Preload: residual {p['residual']:.1e}, equilibrium error "
            f"{p['equilibrium_error']:.1e}, largest displacement {p['max_displacement_mm']:.4g} mm."
        )
    )
    return write_step_report(
        folder, f"{res['case']}: linear buckling", blocks, pictures, res["warnings"]
    )


def buckling_summary(res: dict) -> str:
    """The terminal summary of a buckling step."""
    lines = [f"case                                  {res['case']} (buckling step)"]
    if not res["modes"]:
        lines.append(
            "buckling                              none (the loads stiffen every mode "
            "or stress none)"
        )
    for m in res["modes"][:6]:
        lines.append(f"buckling mode {m['mode']:<24d}factor {m['factor']:.6g}")
    lines.append(f"unknowns                              {res['unknowns']:,}")
    lines += [f"warning                               {w}" for w in res["warnings"]]
    return "\n".join(lines)
