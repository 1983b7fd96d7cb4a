"""Results of a run as the ``results.json`` contract (DESIGN.md) and a VTU for ParaView."""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np

from fem.analysis import Solution, resultant
from fem.case import Case
from fem.stress import von_mises


def tip_quantities(case: Case, sol: Solution) -> dict:
    """Tip displacement (mean over the set, or the reference point) and the force applied
    there; stiffness is None when no force acts at the tip (K = F/δ would mean nothing)."""
    tip = case.output.tip
    if tip is None:
        return {}
    model = sol.model
    if tip in model.reference_points:
        nodes = np.array([model.reference_points[tip]])
    else:  # build_model checked that the name resolves
        nodes = model.node_sets[tip]
    d = sol.displacement[nodes].mean(axis=0)
    F = np.zeros(3)
    for ld in case.loads:
        if ld.type == "force" and tip in (ld.reference, ld.nodes):
            F += np.asarray(ld.total, float)
    mag = float(np.linalg.norm(d))
    loaded = bool(np.any(F)) and mag > 0
    return {
        "tip": tip,
        "tip_displacement_mm": d.tolist(),
        "tip_displacement_magnitude_mm": mag,
        "load_N": F.tolist(),
        "stiffness_N_per_mm": float(np.linalg.norm(F) / mag) if loaded else None,
        "stiffness_along_load_N_per_mm": float(F @ F / (F @ d))
        if loaded and abs(F @ d) > 0
        else None,
    }


def versions() -> dict:
    import gmsh
    import meshio
    import scipy

    import fem

    v = {
        "athena-fem": fem.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "meshio": meshio.__version__,
        "gmsh": gmsh.__version__,
    }
    try:
        import pypardiso

        v["pypardiso"] = getattr(pypardiso, "__version__", "installed")
    except Exception:
        pass
    return v


def results_dict(case: Case, sol: Solution) -> dict:
    """The flat ``results.json`` mapping (values in mm, N, MPa)."""
    model = sol.model
    peaks = {name: s.peak_von_mises for name, s in sol.stresses.items()}
    yields = {p.name: p.material.yield_strength for p in model.parts}
    reac = resultant(sol.dofmap, model.points, sol.reactions)
    out = {
        "case": case.name,
        "tip_displacement_mm": None,
        "tip_displacement_magnitude_mm": None,
        "load_N": None,
        "stiffness_N_per_mm": None,
        "stiffness_along_load_N_per_mm": None,
    }
    out.update(tip_quantities(case, sol))
    out.update(
        {
            "von_mises_peak_MPa": max(peaks.values()),
            "von_mises_peak_by_part_MPa": peaks,
            "von_mises_integration_point_peak_by_part_MPa": {
                n: s.qp_peak for n, s in sol.stresses.items()
            },
            "yield_utilisation_by_part": {n: peaks[n] / yields[n] for n in peaks},
            "reaction_sum_N": reac[:3].tolist(),
            "reaction_moment_sum_Nmm": reac[3:].tolist(),
            "equilibrium_error": sol.checks["equilibrium_error"],
            "residual": sol.checks["residual"],
            "strain_energy_mJ": sol.checks["strain_energy_mJ"],
            "max_displacement_mm": float(np.nanmax(np.linalg.norm(sol.displacement, axis=1))),
            "dofs": int(sol.dofmap.n_dofs),
            "unknowns": int(sol.elimination.T.shape[1]),
            "elements": int(sum(p.cells.shape[0] for p in model.parts)),
            "elements_by_part": {p.name: int(p.cells.shape[0]) for p in model.parts},
            "timings_s": {k: round(v, 4) for k, v in sol.timings.items()},
            "solver": sol.solver,
            "versions": versions(),
        }
    )
    if model.connectors:
        out["connector_forces"] = sol.connector_forces
        out["connector_motion"] = sol.connector_motion
    return out


def write_vtu(path: Path, sol: Solution) -> None:
    """Mesh with displacement, rotation, stress tensor, von Mises and part id (meshio)."""
    import meshio

    model = sol.model
    cell_types = {"tet4": "tetra", "tet10": "tetra10", "beam2": "line", "tri3": "triangle"}
    n = model.points.shape[0]
    stress = np.zeros((n, 3, 3))
    for p in model.parts:
        s = sol.stresses[p.name]
        if s.nodal is not None:
            stress[s.nodes] = s.nodal
    cells, part_id, cell_vm = [], [], []
    for i, p in enumerate(model.parts):
        cells.append((cell_types[p.kind], p.cells))
        part_id.append(np.full(p.cells.shape[0], i, dtype=np.int32))
        cell_vm.append(sol.stresses[p.name].cell_von_mises)
    point_data = {
        "displacement": np.nan_to_num(sol.displacement),
        "rotation": np.nan_to_num(sol.rotation),
        "stress": stress.reshape(n, 9),
        "von_mises": von_mises(stress),
    }
    mesh = meshio.Mesh(
        model.points,
        cells,
        point_data=point_data,
        cell_data={"part_id": part_id, "von_mises_cell": cell_vm},
    )
    mesh.write(path)
