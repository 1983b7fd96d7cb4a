"""Results of a run as data: a frozen :class:`Results`, built from the model and the solution.

``Results.to_dict()`` is the flat ``results.json`` contract of DESIGN.md (values in
mm, N, MPa); ``to_json()`` writes it as strict JSON (RFC 8259: no NaN, no
Infinity).  Reports and summaries read a ``Results``, never the case file.
"""

from __future__ import annotations

import importlib.metadata
import platform
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from fem import plausibility
from fem.model import Model, NodalLoad
from fem.output import jsonio
from fem.solve.analysis import Solution, resultant
from fem.solve.compliance import tip_stiffness, tip_stiffness_results
from fem.solve.energy import compliance_budget

RESULT_KEYS: dict[str, tuple[str, str]] = {
    "case": ("", "case name"),
    "tip": ("", "output.tip: the reference point or node set whose displacement is the tip's"),
    "tip_displacement_mm": (
        "mm",
        "tip displacement [x, y, z] (mean over a node set); null without output.tip",
    ),
    "tip_displacement_magnitude_mm": ("mm", "|δ| of the tip"),
    "load_N": ("N", "resultant force of the loads applied at the tip"),
    "stiffness_N_per_mm": (
        "N/mm",
        "K = |F| / |δ| (the ATHENA paper's eq. 11); null when no force acts at the tip",
    ),
    "stiffness_along_load_N_per_mm": ("N/mm", "|F|² / (F·δ): stiffness along the load direction"),
    "von_mises_peak_MPa": (
        "MPa",
        "largest von Mises stress of the model (node-averaged for solids); null in a "
        "stiffness-only run (api: run(stresses=False), maps, sweeps)",
    ),
    "von_mises_peak_by_part_MPa": ("MPa", "{part: peak von Mises}"),
    "von_mises_integration_point_peak_by_part_MPa": (
        "MPa",
        "{part: peak over integration points / beam fibres} (not averaged)",
    ),
    "yield_utilisation_by_part": ("-", "{part: peak von Mises / yield strength}"),
    "principal_stress_range_by_part_MPa": (
        "MPa",
        "{part: [largest σ1, smallest σ3]} from the field of the von Mises peak (beams: the "
        "fibres' axial stress with the shear bound, Mohr's circle)",
    ),
    "shell_von_mises_by_face_MPa": (
        "MPa",
        "shell parts: {part: {bottom, mid, top}} peak von Mises per layer (bottom: −t/2 along "
        "the element normal)",
    ),
    "beam_section_force_range_by_part": (
        "N, N·mm",
        "beam parts: {part: {N, Vy, Vz, T, My, Mz: [min, max]}} over the element ends, local "
        "frame (x along the beam, y the orientation n1)",
    ),
    "reaction_sum_N": ("N", "sum of the support reactions"),
    "reaction_moment_sum_Nmm": ("N·mm", "moment of the support reactions about the origin"),
    "reaction_by_support": (
        "N, N·mm",
        "{support: [fx, fy, fz, mx, my, mz]}: reaction of each support, moment about the "
        "origin; a DOF two supports prescribe counts for the first; they add up to the sums",
    ),
    "equilibrium_error": (
        "-",
        "|Σ reactions + Σ applied loads| / |Σ applied loads| (forces, and moments / model "
        "size); must be < 1e-6",
    ),
    "residual": ("-", "|K u − f| / |f| of the reduced system; must be < 1e-6 (10·rtol on AMG)"),
    "strain_energy_mJ": ("N·mm", "strain energy ½ uᵀ K u (1 N·mm = 1 mJ)"),
    "max_displacement_mm": ("mm", "largest nodal displacement magnitude"),
    "dofs": ("", "degrees of freedom before constraint elimination"),
    "unknowns": ("", "unknowns of the reduced system the solver sees"),
    "elements": ("", "number of elements"),
    "elements_by_part": ("", "{part: number of elements}"),
    "element_type_by_part": (
        "",
        "{part: element kind}: tet4, tet10 (solids), beam2 (Timoshenko beam), tri3 (flat shell)",
    ),
    "mass_by_part_kg": ("kg", "{part: mass} from the densities"),
    "total_mass_kg": ("kg", "mass of the model"),
    "weight_by_part_N": ("N", "{part: weight at 1 g = 9.81 m/s²}"),
    "warnings": (
        "",
        "plausibility warnings (unit slips, options ignored, large displacement, stress "
        "beyond yield); [] when none",
    ),
    "timings_s": ("s", "{stage: wall time}"),
    "solver": (
        "",
        "solver used and its statistics (method, iterations, memory estimate, …; "
        "check_tolerance: the residual the self-check demanded)",
    ),
    "versions": ("", "versions of athena-fem, Python and the numerical libraries"),
    "connector_forces": (
        "N, N·mm",
        "{connector: [fx, fy, fz, mx, my, mz]}: force and moment the connector applies on end "
        "b, connector frame, moment about b (models with connectors)",
    ),
    "connector_motion": (
        "mm, rad",
        "{connector: relative motion of b with respect to a, connector frame} (models with "
        "connectors)",
    ),
    "tip_displacement_force_only_mm": (
        "mm",
        "tip displacement under the tip force alone (gravity solved separately and removed)",
    ),
    "stiffness_force_only_N_per_mm": ("N/mm", "|F| / |δ| from the tip force alone"),
    "stiffness_force_only_along_load_N_per_mm": ("N/mm", "|F|² / (F·δ) from the tip force alone"),
    "compliance_budget": (
        "mm",
        "when the tip force is the only load besides gravity: {parts: {name: {mm, share}}, joints: "
        "{...}, total_mm, tip_displacement_along_load_mm, closure_error}: the displacement along "
        "the load carried by each part and elastic joint, 2 U_i / |F| (F·δ = 2U)",
    ),
    "tip_stiffness": (
        "N/mm, N·mm/rad",
        "with output.tip (and output.tip_stiffness): {dofs (6 or 3), free_components (those "
        "no support fixes at the tip), compliance (m×m, [u θ] order; mm, rad, N, N·mm), "
        "stiffness (of the free components), symmetry_error, positive_definite, "
        "principal_translational_N_per_mm (eigenvalues of C_tt⁻¹, ascending) and _directions, "
        "principal_rotational_Nmm_per_rad and _axes, scaled_eigenvalues_N_per_mm (of S K S, "
        "rotations at length_scale_mm), direction (the tip force's), along_load_N_per_mm "
        "1/(aᵀC_tt a), force_over_displacement_N_per_mm 1/|C_tt a| (the paper's K without "
        "gravity), lateral_directions, lateral_N_per_mm, self_check {residual, "
        "equilibrium_error (per unit load), tolerance, passed}}: from unit loads at the tip on "
        "the step's factorisation; a failed self_check is a warning",
    ),
    "load_cases": (
        "mm, N, N/mm, MPa",
        "{name: {tip_displacement_mm, tip_displacement_magnitude_mm, load_N, "
        "stiffness_N_per_mm, von_mises_peak_MPa, von_mises_peak_by_part_MPa, reaction_sum_N, "
        "residual, equilibrium_error}}: the case's load_cases, each on the step's "
        "factorisation",
    ),
    "images": (
        "",
        "{files, deformation_scale, camera}: the pictures of the run and how they were drawn "
        "(runs with images)",
    ),
    # added by a generated (robot) case through its plugin
    "stiffness_map": (
        "N/mm",
        "the tip stiffness over the workspace (robot cases' workspace.stiffness_map): {case, "
        "grid, grid_points, poses, poses_ok, poses_failed, outside_workspace, values, seconds, "
        "K_axis_N_per_mm / K_force_over_displacement_N_per_mm / K_lateral_1_N_per_mm / "
        "K_lateral_2_N_per_mm / K_principal_1_N_per_mm: {min, median, max, softest_at_mm}, "
        "errors}; every pose in <case>_stiffness_map.csv",
    ),
    "dynamics": (
        "Hz",
        "robot cases: the first natural frequencies and buckling factors of the beam-fidelity "
        "model at the same pose: {model, frequencies_Hz, zero_modes, buckling_factors, "
        "lowest_buckling_factor, unknowns}",
    ),
    "nonlinear": (
        "mm, %",
        "robot cases: the beam-fidelity model at the same pose (structure.nonlinear: beam, "
        "the default, or where the own model's step fails) or the run's own model (own) "
        "solved linear and geometrically nonlinear (NLGEOM, loads fixed in direction): {model "
        "(which one, and why the beam model where the own one failed), "
        "tip_displacement_mm, tip_displacement_linear_mm, difference_percent "
        "(of the magnitudes), difference_vector_percent (|δ_nl − δ_lin| / |δ_lin|), "
        "iterations, factorisations, final_residual, step}, or {skipped: why}",
    ),
    "architecture": ("", "robot architecture of a generated case (athena1, athena2)"),
    "fidelity": ("", "idealisation of the generated model (beam, solid)"),
    "pose": ("deg, mm", "instrument pose of the structural model: psi, theta, phi, l_ins"),
    "actuators": ("mm, deg", "active joint values at the pose (q1, q2, q3, q4)"),
    "joints": ("mm", "{joint: type, active, bodies, point, axis[, axis_b]}: the joint table"),
    "reference": ("", "values to compare with: source, this_robot, rows {label: {key: value}}"),
    "assumptions": ("", "what the generated model assumes (a reader must see it)"),
    "analysis_note": ("", "how this analysis differs from the reference's"),
    "model_fingerprint": ("", "sha256 of the generated model's inputs (studies match runs by it)"),
    "solid_mesh_level": (
        "",
        "solid models: {size_factor, curved_face_elements_per_2pi, uniform_refinement}: this "
        "mesh's level (structure.solid.size_factor) and whether it is a uniform refinement of "
        "the default mesh (factors above 1.23 keep the curved faces' minimum resolution)",
    ),
    "fillet_radius_by_part_mm": (
        "mm",
        "solid models: {part: {boss (its joints): fillet radius where links and blocks run "
        "into it}}; 0 where the CAD kernel could not blend it or gmsh could not mesh the "
        "blend (a sharp corner)",
    ),
    "mesh_convergence": (
        "N/mm",
        "the case's mesh-convergence study: {study, parameter, levels, applies, this_level, "
        "K_extrapolated_N_per_mm, observed_order, discretisation_error (this mesh's |K − K∞| / "
        "K∞) or richardson (why there is no estimate), last_change (|ΔK| / K from the next "
        "coarser level), next_change (|ΔK| / K to the next finer level), "
        "von_mises_peak_behaviour}; applies false when no level is this model",
    ),
}

# The units of an entry's members where they differ from the entry's and the member's
# name does not state them (``dynamics.frequencies_Hz`` does): the report's appendix.
SUB_UNITS: dict[str, dict[str, str]] = {
    "dynamics": {
        "buckling_factors": "-",
        "lowest_buckling_factor": "-",
        "zero_modes": "",
        "unknowns": "",
        "model": "",
    },
    "tip_stiffness": {
        "direction": "",
        "dofs": "",
        "free_components": "",
        "lateral_directions": "",
        "positive_definite": "",
        "principal_rotational_axes": "",
        "principal_translational_directions": "",
        "self_check": "-",
        "symmetry_error": "-",
        "units": "",
    },
    "nonlinear": {
        "iterations": "",
        "factorisations": "",
        "final_residual": "-",
        "step": "",
        "model": "",
    },
}
"""Every key a ``results.json`` may hold: (unit, meaning); docs/results.md is generated from it."""


@dataclass(frozen=True)
class Results:
    """The ``results.json`` keys, in contract order (see ``docs/results.md``)."""

    case: str
    tip_displacement_mm: list[float] | None
    tip_displacement_magnitude_mm: float | None
    load_N: list[float] | None
    stiffness_N_per_mm: float | None
    stiffness_along_load_N_per_mm: float | None
    von_mises_peak_MPa: float | None
    von_mises_peak_by_part_MPa: dict[str, float]
    von_mises_integration_point_peak_by_part_MPa: dict[str, float]
    yield_utilisation_by_part: dict[str, float]
    reaction_sum_N: list[float]
    reaction_moment_sum_Nmm: list[float]
    equilibrium_error: float
    residual: float
    strain_energy_mJ: float
    max_displacement_mm: float
    dofs: int
    unknowns: int
    elements: int
    elements_by_part: dict[str, int]
    timings_s: dict[str, float]
    solver: dict[str, Any]
    versions: dict[str, str]
    element_type_by_part: dict[str, str] = field(default_factory=dict)
    mass_by_part_kg: dict[str, float] = field(default_factory=dict)
    total_mass_kg: float = 0.0
    weight_by_part_N: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    tip: str | None = None
    connector_forces: dict[str, list[float]] | None = None
    connector_motion: dict[str, list[float]] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    reaction_by_support: dict[str, list[float]] = field(default_factory=dict)
    principal_stress_range_by_part_MPa: dict[str, list[float]] = field(default_factory=dict)
    shell_von_mises_by_face_MPa: dict[str, dict[str, float]] | None = None
    beam_section_force_range_by_part: dict[str, dict[str, list[float]]] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The flat mapping; connector keys only when the model has connectors."""
        d = asdict(self)
        extra = d.pop("extra")
        if d["tip"] is None:
            d.pop("tip")
        for k in (
            "connector_forces",
            "connector_motion",
            "shell_von_mises_by_face_MPa",
            "beam_section_force_range_by_part",
        ):
            if d[k] is None:
                d.pop(k)
        d.update(extra)
        return d

    def to_json(self) -> str:
        """Strict JSON text (raises ValueError on a non-finite number)."""
        return jsonio.dumps(self.to_dict(), indent=2) + "\n"

    def with_extra(self, extra: dict[str, Any]) -> Results:
        """The same results with more keys (documented in RESULT_KEYS) after the contract."""
        return replace(self, extra={**self.extra, **extra})

    def with_timings(self, timings: dict[str, float]) -> Results:
        return replace(self, timings_s={k: round(v, 4) for k, v in timings.items()})


def tip_nodes(model: Model, tip: str) -> np.ndarray:
    """Nodes of ``output.tip``: a reference point or a node set (the case builder resolved it)."""
    if tip in model.reference_points:
        return np.array([model.reference_points[tip]])
    return np.asarray(model.node_sets[tip])


def tip_quantities(model: Model, sol: Solution, tip: str | None) -> dict[str, Any]:
    """Tip displacement (mean over the set, or the reference point) and the force applied
    there; stiffness is None when no force acts at the tip (K = F/δ would mean nothing)."""
    if tip is None:
        return {}
    nodes = tip_nodes(model, tip)
    d = sol.displacement[nodes].mean(axis=0)
    F = np.zeros(3)
    for ld in model.loads:
        if isinstance(ld, NodalLoad) and np.array_equal(np.sort(ld.nodes), np.sort(nodes)):
            F += ld.total[:3]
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


def force_only(model: Model, sol: Solution, tip: str | None) -> dict[str, Any]:
    """Tip response to the tip force alone (gravity removed), and the compliance budget.

    The paper's eq. 11 divides the force by the tip displacement with gravity on; gravity
    sag is not stiffness, so K is also given from the force alone (the gravity load case
    solved separately on the same factorisation, :attr:`Solution.u_gravity`). When the tip
    force is the only load besides gravity (and nothing is prescribed), Clapeyron's F·δ = 2U
    splits the displacement along the load by part and elastic joint
    (:func:`fem.solve.energy.compliance_budget`).
    """
    if tip is None:
        return {}
    nodes = tip_nodes(model, tip)
    tip_loads = [
        ld
        for ld in model.loads
        if isinstance(ld, NodalLoad) and np.array_equal(np.sort(ld.nodes), np.sort(nodes))
    ]
    F = sum((ld.total[:3] for ld in tip_loads), np.zeros(3))
    if not np.any(F):
        return {}
    u_F = sol.u if sol.u_gravity is None else sol.u - sol.u_gravity
    dofs = sol.dofmap.offset[nodes][:, None] + np.arange(3)
    d = u_F[dofs].mean(axis=0)
    out: dict[str, Any] = {
        "tip_displacement_force_only_mm": d.tolist(),
        "stiffness_force_only_N_per_mm": float(np.linalg.norm(F) / np.linalg.norm(d)),
        "stiffness_force_only_along_load_N_per_mm": float(F @ F / (F @ d)),
    }
    only_tip = len(tip_loads) == len(model.loads) and not np.any(sol.elimination.g)
    if only_tip:  # total/n on each node of a set: Σ f_i·u_i = F·mean(u), Clapeyron holds
        budget = compliance_budget(model, sol.dofmap, u_F, F)
        along = float(F @ d / np.linalg.norm(F))
        budget["tip_displacement_along_load_mm"] = along
        # Clapeyron: the shares must add up to the displacement along the load
        budget["closure_error"] = abs(budget["total_mm"] - along) / max(abs(along), 1e-300)
        out["compliance_budget"] = budget
    return out


def tip_stiffness_entry(model: Model, sol: Solution, tip: str | None) -> dict[str, Any]:
    """``{"tip_stiffness": …}`` when the run loaded the tip with unit loads, else {}."""
    if tip is None or sol.unit_responses is None:
        return {}
    nodes = tip_nodes(model, tip)
    F = sum(
        (
            ld.total[:3]
            for ld in model.loads
            if isinstance(ld, NodalLoad) and np.array_equal(np.sort(ld.nodes), np.sort(nodes))
        ),
        np.zeros(3),
    )
    X = model.points
    L = float(np.max(X.max(axis=0) - X.min(axis=0))) or 1.0
    ts = tip_stiffness(sol.unit_loads, sol.unit_responses, F if np.any(F) else None, L)
    return {"tip_stiffness": {**tip_stiffness_results(ts), "self_check": sol.unit_checks}}


def _unit_check_warnings(sol: Solution) -> list[str]:
    c = sol.unit_checks
    if c is None or c["passed"]:
        return []
    tol = c["tolerance"]
    names = ("ux", "uy", "uz", "rx", "ry", "rz")
    bad = [
        names[j]
        for j, (r, e) in enumerate(zip(c["residual"], c["equilibrium_error"], strict=True))
        if not (r < tol and e < tol)
    ]
    return [
        f"the tip stiffness is uncertain: its unit loads along {', '.join(bad)} solved to a "
        f"relative residual of {max(c['residual']):.1e} and an equilibrium error of "
        f"{max(c['equilibrium_error']):.1e} (limit {tol:.0e}; the step itself passed); the "
        "model is ill-conditioned (reference points on long lever arms, near-mechanisms)"
    ]


def load_case_results(model: Model, sol: Solution, tip: str | None) -> dict[str, Any]:
    """``{"load_cases": {name: …}}`` of the model's load cases (see RESULT_KEYS)."""
    if not sol.load_cases:
        return {}
    out = {}
    nodes = None if tip is None else tip_nodes(model, tip)
    for lc in model.load_cases:
        c = sol.load_cases[lc.name]
        peaks = {n: s.peak_von_mises for n, s in c.stresses.items()}
        entry: dict[str, Any] = {}
        if nodes is not None:
            d = c.displacement[nodes].mean(axis=0)
            F = sum(
                (
                    ld.total[:3]
                    for ld in lc.loads
                    if isinstance(ld, NodalLoad)
                    and np.array_equal(np.sort(ld.nodes), np.sort(nodes))
                ),
                np.zeros(3),
            )
            mag = float(np.linalg.norm(d))
            entry.update(
                tip_displacement_mm=d.tolist(),
                tip_displacement_magnitude_mm=mag,
                load_N=F.tolist(),
                stiffness_N_per_mm=float(np.linalg.norm(F) / mag)
                if np.any(F) and mag > 0
                else None,
            )
        reac = resultant(sol.dofmap, model.points, c.reactions)
        entry.update(
            von_mises_peak_MPa=max(peaks.values()) if peaks else None,
            von_mises_peak_by_part_MPa=peaks,
            reaction_sum_N=reac[:3].tolist(),
            residual=c.checks["residual"],
            equilibrium_error=c.checks["equilibrium_error"],
        )
        out[lc.name] = entry
    return {"load_cases": out}


def reactions_by_support(model: Model, sol: Solution) -> dict[str, list[float]]:
    """``{support: (6,)}`` force and moment about the origin of each support's reactions.

    A DOF prescribed by two supports is counted once, for the first that names it, so the
    supports' reactions add up to :attr:`Results.reaction_sum_N` and its moment.
    """
    taken = np.zeros(sol.dofmap.n_dofs, bool)
    out = {}
    for sup in model.supports:
        nodes = np.asarray(sup.nodes, np.int64)
        comps = np.asarray(sup.components, np.int64)
        ok = comps[None, :] < sol.dofmap.ndof[nodes][:, None]  # rotations: 6-DOF nodes only
        dofs = (sol.dofmap.offset[nodes][:, None] + comps[None, :])[ok]
        mine = dofs[~taken[dofs]]
        taken[mine] = True
        out[sup.name] = resultant(sol.dofmap, model.points, sol.reactions, mine).tolist()
    return out


_SECTION_FORCES = ("N", "Vy", "Vz", "T", "My", "Mz")


def beam_section_force_ranges(sol: Solution) -> dict[str, dict[str, list[float]]] | None:
    """``{beam part: {N, Vy, Vz, T, My, Mz: [min, max]}}`` over the element ends, or None."""
    out = {}
    for name, st in sol.stresses.items():
        if st.end_forces is not None:
            f = st.end_forces.reshape(-1, 6)
            out[name] = {
                k: [float(f[:, i].min()), float(f[:, i].max())]
                for i, k in enumerate(_SECTION_FORCES)
            }
    return out or None


def versions() -> dict[str, str]:
    import meshio
    import scipy

    import fem

    v = {
        "athena-fem": fem.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "meshio": meshio.__version__,
    }
    try:  # the wheel's metadata: importing gmsh only for this costs 0.1 s of a run
        v["gmsh"] = importlib.metadata.version("gmsh")
    except importlib.metadata.PackageNotFoundError:
        import gmsh

        v["gmsh"] = gmsh.__version__
    try:  # the installed distribution's version, without importing it
        v["pypardiso"] = importlib.metadata.version("pypardiso")
    except importlib.metadata.PackageNotFoundError:
        pass
    return v


def build_results(
    name: str, sol: Solution, tip: str | None = None, warnings: list[str] | None = None
) -> Results:
    """:class:`Results` of case ``name`` from the solution (``tip``: the ``output.tip`` name).

    ``warnings`` (input plausibility, ignored options) are kept, and the result's own
    plausibility warnings (large displacement, stress beyond yield) are added.
    """
    model = sol.model
    peaks = {n: s.peak_von_mises for n, s in sol.stresses.items()}
    yields = {p.name: p.material.yield_strength for p in model.parts}
    utilisation = {n: peaks[n] / yields[n] for n in peaks}
    umax = float(np.nanmax(np.linalg.norm(sol.displacement, axis=1)))
    mass = {k: 1000.0 * v for k, v in plausibility.mass_by_part(model).items()}  # tonne → kg
    reac = resultant(sol.dofmap, model.points, sol.reactions)
    tipq = {
        "tip_displacement_mm": None,
        "tip_displacement_magnitude_mm": None,
        "load_N": None,
        "stiffness_N_per_mm": None,
        "stiffness_along_load_N_per_mm": None,
        **tip_quantities(model, sol, tip),
    }
    connectors = bool(model.connectors)
    return Results(
        case=name,
        **tipq,
        von_mises_peak_MPa=max(peaks.values()) if peaks else None,
        von_mises_peak_by_part_MPa=peaks,
        von_mises_integration_point_peak_by_part_MPa={
            n: s.qp_peak for n, s in sol.stresses.items()
        },
        yield_utilisation_by_part=utilisation,
        reaction_sum_N=reac[:3].tolist(),
        reaction_moment_sum_Nmm=reac[3:].tolist(),
        equilibrium_error=sol.checks["equilibrium_error"],
        residual=sol.checks["residual"],
        strain_energy_mJ=sol.checks["strain_energy_mJ"],
        max_displacement_mm=umax,
        dofs=int(sol.dofmap.n_dofs),
        unknowns=int(sol.elimination.T.shape[1]),
        elements=int(sum(p.cells.shape[0] for p in model.parts)),
        elements_by_part={p.name: int(p.cells.shape[0]) for p in model.parts},
        timings_s={k: round(v, 4) for k, v in sol.timings.items()},
        solver=sol.solver,
        versions=versions(),
        element_type_by_part={p.name: p.kind for p in model.parts},
        mass_by_part_kg=mass,
        total_mass_kg=sum(mass.values()),
        weight_by_part_N={
            k: v * plausibility.GRAVITY_MM_S2 / 1e3 for k, v in mass.items()
        },  # kg·m/s²
        warnings=[
            *(warnings or []),
            *plausibility.result_warnings(model, umax, utilisation),
            *_unit_check_warnings(sol),
        ],
        connector_forces=sol.connector_forces if connectors else None,
        connector_motion=sol.connector_motion if connectors else None,
        extra={
            **force_only(model, sol, tip),
            **tip_stiffness_entry(model, sol, tip),
            **load_case_results(model, sol, tip),
        },
        reaction_by_support=reactions_by_support(model, sol),
        principal_stress_range_by_part_MPa={
            n: list(st.principal_range) for n, st in sol.stresses.items()
        },
        shell_von_mises_by_face_MPa={
            n: st.face_peaks for n, st in sol.stresses.items() if st.face_peaks is not None
        }
        or None,
        beam_section_force_range_by_part=beam_section_force_ranges(sol),
    )
