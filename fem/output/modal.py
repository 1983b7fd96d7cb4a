"""What a frequency step writes: ``results.json``, ``model.vtu`` with the mode shapes,
``modes.png`` and the report (``report.md`` / ``report.html``).

A frequency run has its own ``results.json`` keys (the static ones — tip displacement,
stiffness, stresses — do not apply): ``case``, ``step`` (``"frequency"``),
``frequencies_Hz`` (lowest first, zero modes included), ``modes`` (per mode: its number,
frequency, whether it is a zero mode with its description, effective mass fraction along
x, y, z and about rx, ry, rz through the centre of mass, and the residual
‖Kφ − λMφ‖/‖Kφ‖), ``effective_mass_fraction_sum`` (over the modes found, per direction),
``total_mass_tonne``, ``centre_of_mass_mm``, ``zero_modes``, ``mechanism`` (the diagnosis
text of the zero modes, or null), ``dofs``, ``unknowns``, ``elements``, ``solver``,
``timings_s``, ``versions`` and ``warnings``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from fem.output.document import Bullets, Heading, Paragraph, Table, write_step_report

DIRECTION_NAMES = ("x", "y", "z", "rx", "ry", "rz")


def modal_results(name: str, ms: Any, warnings: list[str]) -> dict:
    """The ``results.json`` mapping of a frequency step (see the module docstring)."""
    from fem.output.results import versions

    frac = np.asarray(ms.effective_mass_fraction)
    modes = []
    for i, f in enumerate(ms.frequencies_hz):
        entry = {
            "mode": i + 1,
            "frequency_Hz": float(f),
            "zero": bool(ms.zero_modes[i]),
            "effective_mass_fraction": dict(
                zip(DIRECTION_NAMES, (float(x) for x in frac[i]), strict=True)
            ),
            "residual": float(ms.residuals[i]),
        }
        if ms.zero_modes[i]:
            entry["description"] = ms.descriptions[i] if i < len(ms.descriptions) else ""
        modes.append(entry)
    n = ms.model.points.shape[0]
    return {
        "case": name,
        "step": "frequency",
        "frequencies_Hz": [float(f) for f in ms.frequencies_hz],
        "modes": modes,
        "effective_mass_fraction_sum": dict(
            zip(DIRECTION_NAMES, (float(x) for x in frac.sum(axis=0)), strict=True)
        ),
        "total_mass_tonne": float(ms.total_mass),
        "centre_of_mass_mm": [float(x) for x in ms.centre_of_mass],
        "zero_modes": int(np.count_nonzero(ms.zero_modes)),
        "mechanism": ms.mechanism,
        "dofs": int(ms.dofmap.n_dofs),
        "unknowns": int(ms.elimination.T.shape[1]),
        "elements": int(sum(p.cells.shape[0] for p in ms.model.parts)),
        "nodes": int(n),
        "solver": ms.solver,
        "timings_s": ms.timings,
        "versions": versions(),
        "warnings": list(warnings),
    }


def write_modal_vtu(path: Path, ms: Any) -> None:
    """``model.vtu``: the mesh with ``mode_1`` … ``mode_k`` (mass-normalised translations,
    mm/√tonne) and ``rotation_mode_k`` where nodes rotate, and the part id (meshio)."""
    import meshio

    from fem.elements import FAMILIES

    model = ms.model
    modes = np.nan_to_num(np.asarray(ms.modes))  # (k, n_nodes, 6)
    point_data = {}
    for i in range(modes.shape[0]):
        point_data[f"mode_{i + 1}"] = modes[i, :, :3]
        if np.any(modes[i, :, 3:]):
            point_data[f"rotation_mode_{i + 1}"] = modes[i, :, 3:]
    cells = [(FAMILIES[p.kind].meshio, p.cells) for p in model.parts]
    part_id = [np.full(p.cells.shape[0], i, dtype=np.int32) for i, p in enumerate(model.parts)]
    meshio.Mesh(model.points, cells, point_data=point_data, cell_data={"part_id": part_id}).write(
        path
    )


def render_modes(ms: Any, out: Path, title: str, n_shown: int = 4):
    """``modes.png``: the lowest elastic modes (up to ``n_shown``), each drawn deformed to
    8 % of the model size over its undeformed outline, coloured by |u|.

    Returns a :class:`fem.output.images.Picture`, or None when there is nothing to draw.
    """
    elastic = [i for i in range(len(ms.frequencies_hz)) if not ms.zero_modes[i]][:n_shown]
    if not elastic:
        return None
    labels = [f"mode {i + 1}: {ms.frequencies_hz[i]:.4g} Hz" for i in elastic]
    path = render_mode_shapes(
        ms.model, [ms.modes[i] for i in elastic], labels, Path(out) / "modes.png"
    )
    shown = ", ".join(str(i + 1) for i in elastic)
    from fem.output.images import Picture

    caption = (
        f"{title}: mode shapes {shown} (lowest elastic modes), deformed to 8 % of the model "
        "size over the undeformed edges, coloured by |u| relative to the mode's largest"
    )
    return Picture(path, caption)


def render_mode_shapes(
    model: Any, shapes: list, labels: list[str], path: Path, factor: float | None = None
) -> Path:
    """Draw each of ``shapes`` (``(n_nodes, 6)`` per node, NaN allowed) deformed to 8 % of
    the model size (or by ``factor``, the same for all) over the undeformed edges,
    coloured by |u|, titled by ``labels``, two per row, into ``path`` (PNG)."""
    from fem.output.images import _model_grid, _pyvista

    pv = _pyvista()
    X = np.asarray(model.points)
    used = np.unique(np.concatenate([p.cells.ravel() for p in model.parts]))
    size = float(np.linalg.norm(X[used].max(axis=0) - X[used].min(axis=0)))
    cols = min(2, len(shapes))
    rows = math.ceil(len(shapes) / cols)
    pl = pv.Plotter(off_screen=True, shape=(rows, cols), window_size=(700 * cols, 520 * rows))
    pl.set_background("white")
    for k, (shape, label) in enumerate(zip(shapes, labels, strict=True)):
        pl.subplot(k // cols, k % cols)
        u = np.nan_to_num(np.asarray(shape)[:, :3])
        umax = float(np.linalg.norm(u[used], axis=1).max())
        scale = factor if factor is not None else (0.08 * size / umax if umax > 0 else 1.0)
        grid = _model_grid(model)
        grid.point_data["|u|"] = np.linalg.norm(u, axis=1) / max(umax, 1e-300)
        grid.point_data["u"] = u
        pl.add_mesh(grid.extract_all_edges(), color="lightgrey", line_width=1, opacity=0.4)
        warped = grid.warp_by_vector("u", factor=scale)
        pl.add_mesh(
            warped,
            scalars="|u|",
            cmap="viridis",
            show_scalar_bar=False,
            line_width=4,
            render_lines_as_tubes=True,
        )
        pl.add_text(label, font_size=12, color="black")
        pl.view_isometric()
        pl.camera.zoom(1.0)  # a tall slender column fills the frame without clipping
    pl.screenshot(str(path))
    pl.close()
    return path


def write_modal_reports(
    folder: Path, res: dict, pictures: list, description: str = ""
) -> list[Path]:
    """``report.md`` and ``report.html`` of a frequency step."""
    blocks: list = []
    if description:
        blocks.append(Paragraph(description))
    blocks.append(
        Paragraph(
            f"Natural frequencies of the supported model (Abaqus *FREQUENCY): "
            f"{len(res['frequencies_Hz'])} lowest modes, consistent mass "
            f"{res['total_mass_tonne'] * 1000:.6g} kg, {res['unknowns']:,} unknowns."
        )
    )
    rows = []
    for m in res["modes"]:
        f = m["effective_mass_fraction"]
        rows.append(
            (
                str(m["mode"]),
                "0 (zero mode)" if m["zero"] else f"{m['frequency_Hz']:.6g}",
                *(f"{100 * f[d]:.2f}" for d in DIRECTION_NAMES),
                f"{m['residual']:.1e}",
            )
        )
    blocks.append(Heading("Frequencies and effective masses"))
    blocks.append(
        Table(
            ("mode", "f [Hz]", *(f"{d} [%]" for d in DIRECTION_NAMES), "residual"),
            tuple(rows),
            caption="effective modal mass as a per cent of the total, along x, y, z and "
            "about axes through the centre of mass; residual ‖Kφ − λMφ‖/‖Kφ‖",
            numeric=(True,) * 9,
        )
    )
    total = res["effective_mass_fraction_sum"]
    blocks.append(
        Paragraph(
            "Sum over these modes: "
            + ", ".join(f"{d} {100 * total[d]:.1f} %" for d in DIRECTION_NAMES)
            + " (a model needs enough modes for about 90 % in the directions that matter)."
        )
    )
    if res["zero_modes"]:
        zero = [m.get("description", "") for m in res["modes"] if m["zero"]]
        blocks.append(Heading("Zero modes"))
        blocks.append(Bullets(tuple(f"mode {i + 1}: {d}" for i, d in enumerate(zero))))
        if res["mechanism"]:
            blocks.append(Paragraph(res["mechanism"]))
    return write_step_report(
        folder, f"{res['case']}: natural frequencies", blocks, pictures, res["warnings"]
    )


def modal_summary(res: dict) -> str:
    """The terminal summary of a frequency step."""
    lines = [f"case                                  {res['case']} (frequency step)"]
    elastic = [m for m in res["modes"] if not m["zero"]]
    if res["zero_modes"]:
        lines.append(f"zero modes                            {res['zero_modes']}")
    for m in elastic[:6]:
        lines.append(f"mode {m['mode']:<33d}{m['frequency_Hz']:.6g} Hz")
    lines.append(f"mass                                  {res['total_mass_tonne'] * 1000:.6g} kg")
    lines.append(f"unknowns                              {res['unknowns']:,}")
    lines += [f"warning                               {w}" for w in res["warnings"]]
    return "\n".join(lines)
