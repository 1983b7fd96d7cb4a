"""The ATHENA plugin of ``fem.run``: a robot case file → a generic case the engine solves.

Registered in ``pyproject.toml`` under the entry-point group
``athena_fem.architectures`` (``athena1``, ``athena2``), so that ``python -m fem.run
cases/athena1.yaml`` works while ``fem/`` never imports ``geometry/``.  The flow
(DESIGN.md "ATHENA case files and structural models"): validate the case (kinematics,
pose, structure) → topology at the pose (:mod:`geometry.topology`) → the idealisation
the case asks for (:mod:`geometry.beam_model`) → :class:`fem.case.generated.GeneratedCase`
with the paper's Table 1 as the reference every report shows beside our numbers.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from fem import casefile
from fem.case.generated import GeneratedCase
from fem.errors import InputError
from geometry.athena_case import AthenaCase, case_from_data
from geometry.beam_model import beam_case_of
from geometry.topology import Topology, topology

PAPER_TABLE1: dict[str, dict[str, Any]] = {
    "ATHENA-1": {
        "tip_displacement_mm": 0.23,
        "stiffness_N_per_mm": 130.43,
        "von_mises_peak_MPa": 15.29,
    },
    "ATHENA-2": {
        "tip_displacement_mm": 3.96,
        "stiffness_N_per_mm": 7.58,
        "von_mises_peak_MPa": 197.29,
    },
    "commercial robots": {
        "tip_displacement_mm": [0.2, 0.5],
        "stiffness_N_per_mm": [5.0, 10.0],
        "von_mises_peak_MPa": [30.0, 65.0],
    },
}
"""The paper's Table 1 (FEM results, Abaqus static nonlinear step; commercial ranges)."""

LABEL = {"athena1": "ATHENA-1", "athena2": "ATHENA-2"}

# One fixed camera for both robots (parallel projection, half the picture 700 mm high),
# looking from the front right and above at the middle of the robots' silhouette (the
# default ATHENA-1 and ATHENA-2 beam models, 578 mm half-height in this view, plus room
# for the titles): the same for every design, so that two runs' pictures can be laid side
# by side at one scale.  Not fitted to the case on purpose: a longer link shows longer.
_FOCUS = (-222.0, -105.0, 350.0)
_VIEW = (1.0, -1.2, 0.6)
ROBOT_CAMERA: dict[str, Any] = {
    "focal_point": list(_FOCUS),
    "position": [
        f + 3000.0 * v / math.dist((0, 0, 0), _VIEW) for f, v in zip(_FOCUS, _VIEW, strict=True)
    ],
    "up": [0.0, 0.0, 1.0],
    "parallel_scale": 700.0,
}

ASSUMPTIONS = (
    "link lengths, sections, materials and the joint layout are engineering assumptions "
    "(the paper's refs. 22-23 with the CAD data are unavailable); nothing was tuned to Table 1"
)
LINEAR_NOTE = "linear static step (the paper ran a static nonlinear step in Abaqus)"


def _joint_table(topo: Topology) -> dict[str, dict[str, Any]]:
    return {
        j.name: {
            "type": j.type,
            "active": j.active,
            "bodies": [j.body_a, j.body_b],
            "point_mm": np.round(j.point, 6).tolist(),
            "axis": np.round(j.axis, 9).tolist(),
            **({"axis_b": np.round(j.axis_b, 9).tolist()} if j.axis_b is not None else {}),
        }
        for j in topo.joints
    }


def model_fingerprint(case: AthenaCase) -> str:
    """sha256 of everything the structural model depends on (not the case's name or path).

    Kinematic parameters, pose and the structure section, with the solid section's
    ``convergence_study`` (a pointer to results, not an input), the solver and the choice
    of the nonlinear step's model (how it is analysed, not what) left out.
    """

    def plain(v: Any) -> Any:
        if isinstance(v, float):
            return float(f"{v:.12g}")  # degrees → radians → degrees must not change it
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [plain(x) for x in v]
        return v

    structure = case.structure.model_dump(mode="json")
    structure["solid"].pop("convergence_study", None)
    structure.pop("solver", None)  # how it is solved, not what
    structure.pop("nonlinear", None)  # which model the report's nonlinear step runs on
    doc = {
        "architecture": case.architecture,
        "params": dataclasses.asdict(case.params),
        "pose": dataclasses.asdict(case.pose),
        "structure": structure,
    }
    text = json.dumps(plain(doc), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def mesh_convergence(case: AthenaCase, fingerprint: str) -> dict[str, Any] | None:
    """The case's mesh-convergence study (``structure.solid.convergence_study``), if any.

    A study file that does not exist gives ``applies: false`` with the reason.

    Raises:
        InputError: the study file named by the case is not a study.
    """
    ref = case.structure.solid.convergence_study
    if case.structure.fidelity != "solid" or ref is None:
        return None
    path = (case.path.parent / ref).resolve()
    where = f"{case.path} (structure.solid.convergence_study)"
    if not path.is_file():  # a case file copied elsewhere: say so, do not stop the run
        return {"study": ref, "applies": False, "reason": f"no study file at {path}"}
    try:
        study = json.loads(path.read_text())
        levels = study["levels"]
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(
            f"the mesh-convergence study {ref} cannot be read ({exc.__class__.__name__})",
            where,
            f"run python -m fem.convergence {case.path.name} --param structure.solid."
            "size_factor --values 1.19 1 0.84 --out <folder>, or remove the key",
        ) from None
    mine = [i for i, lv in enumerate(levels) if lv.get("model_fingerprint") == fingerprint]
    out: dict[str, Any] = {
        "study": ref,
        "parameter": study.get("parameter"),
        "levels": [
            {k: lv.get(k) for k in ("value", "dofs", "K_N_per_mm", "relative_size")}
            for lv in levels
        ],
        "applies": bool(mine),
    }
    if not mine:
        out["reason"] = "no level of the study is this model (fingerprints differ)"
        return out
    out["this_level"] = i = mine[0]
    if i > 0:  # the error scale when Richardson has no credible estimate
        k0, k1 = levels[i - 1]["K_N_per_mm"], levels[i]["K_N_per_mm"]
        out["last_change"] = abs(k1 - k0) / abs(k1)
    if i + 1 < len(levels):  # and what a finer mesh still changes
        k1, k2 = levels[i]["K_N_per_mm"], levels[i + 1]["K_N_per_mm"]
        out["next_change"] = abs(k2 - k1) / abs(k1)
    rich = study.get("richardson", {})
    if "limit" in rich:
        out["K_extrapolated_N_per_mm"] = rich["limit"]
        out["observed_order"] = rich["order"]
        out["discretisation_error"] = rich["error_by_level"][mine[0]]
    else:
        out["richardson"] = rich.get("error", "no estimate")
    out["von_mises_peak_behaviour"] = study.get("von_mises_peak_behaviour", {})
    return out


def _fillet_summary(fillets: dict[str, dict[str, float]], ratio: float) -> str:
    """One line: how many boss junctions got their fillet, and the bodies that did not."""
    if ratio <= 0:
        return "none (structure.solid.fillet_ratio 0): every boss junction is a sharp corner"
    got = [(bn, r) for bn, bosses in fillets.items() for r in bosses.values()]
    done = sum(r > 0 for _, r in got)
    sharp = sorted({bn for bn, r in got if r <= 0})
    line = f"{done} of {len(got)} boss junctions filleted ({ratio:g} x the section)"
    if sharp:
        line += (
            "; sharp (OCC could not blend them or gmsh could not mesh the blends; peaks there "
            f"are corner values): {', '.join(sharp)}"
        )
    return line


def generated_case(case: AthenaCase) -> GeneratedCase:
    """The generic case of a validated robot case (its ``structure`` section decides how)."""
    spec = case.structure
    topo = topology(case, spec.layout.to_layout())
    warnings: list[str] = []
    if spec.fidelity == "solid":
        from geometry.solid_model import (
            _curvature_elements,
            solid_case_of,  # gmsh: only when asked for
            uniform_refinement,
        )

        fillets: dict[str, dict[str, float]] = {}
        mesh_notes: list[str] = []
        data, mesh = solid_case_of(
            topo, spec, name=case.name, params=spec.solid, fillets=fillets, notes=mesh_notes
        )
        warnings += mesh_notes
        level = {
            "size_factor": spec.solid.size_factor,
            "curved_face_elements_per_2pi": _curvature_elements(spec.solid),
            "uniform_refinement": uniform_refinement(spec.solid),
        }
        if not level["uniform_refinement"]:
            warnings.append(
                f"structure.solid.size_factor {spec.solid.size_factor:g} coarsens the bodies but "
                f"not their curved faces (kept at {level['curved_face_elements_per_2pi']:g} "
                "elements per 2π): this level is no uniform refinement of the default mesh, "
                "so leave it out of a Richardson estimate (use factors ≤ 1.23, e.g. 1.19 1 0.84)"
            )
    else:
        data, mesh = beam_case_of(topo, spec, name=case.name)
    data["solver"] = spec.solver.model_dump()
    data["output"]["camera"] = ROBOT_CAMERA
    label = LABEL[case.architecture]
    data["description"] = (
        f"{label} structural model at psi {math.degrees(case.pose.psi):g}°, theta "
        f"{math.degrees(case.pose.theta):g}°, l_ins {case.pose.l_ins:g} mm "
        f"(fidelity {spec.fidelity}); {LINEAR_NOTE}. Generated from {case.path.name}; "
        f"{ASSUMPTIONS}."
    )
    q = topo.q
    q3_unit = "mm" if case.architecture == "athena1" else "deg"
    q3 = q[2] if case.architecture == "athena1" else math.degrees(q[2])
    results = {
        "architecture": case.architecture,
        "fidelity": spec.fidelity,
        "pose": {
            "psi_deg": math.degrees(case.pose.psi),
            "theta_deg": math.degrees(case.pose.theta),
            "phi_deg": math.degrees(case.pose.phi),
            "l_ins_mm": case.pose.l_ins,
        },
        "actuators": {
            "q1_mm": q[0],
            "q2_mm": q[1],
            f"q3_{q3_unit}": q3,
            "q4_deg": math.degrees(q[3]),
        },
        "joints": _joint_table(topo),
        "reference": {
            "source": "Pisla et al., ATHENA paper, Table 1 (Abaqus, static nonlinear step)",
            "this_robot": label,
            "rows": PAPER_TABLE1,
        },
        "assumptions": ASSUMPTIONS,
        "analysis_note": LINEAR_NOTE,
        "model_fingerprint": model_fingerprint(case),
    }
    if spec.fidelity == "solid":
        results["fillet_radius_by_part_mm"] = fillets
        results["solid_mesh_level"] = level
    conv = mesh_convergence(case, results["model_fingerprint"])
    if conv is not None:
        results["mesh_convergence"] = conv
    summary = [
        ("robot", f"{label}, fidelity {spec.fidelity}"),
        ("actuators", f"q1 {q[0]:.2f} mm, q2 {q[1]:.2f} mm, q3 {q3:.2f} {q3_unit}"),
        ("note", LINEAR_NOTE),
        ("note", ASSUMPTIONS),
    ]
    if spec.fidelity == "solid":
        summary.append(("fillets", _fillet_summary(fillets, spec.solid.fillet_ratio)))
    if conv is not None and "discretisation_error" in conv:
        summary.append(
            (
                "mesh convergence",
                f"K∞ {conv['K_extrapolated_N_per_mm']:.4g} N/mm (Richardson, observed order "
                f"{conv['observed_order']:.2f}, {conv['study']}): this mesh "
                f"{100 * conv['discretisation_error']:.2f} % from it",
            )
        )
    elif conv is not None:
        why = conv.get("reason") or f"no Richardson estimate: {conv.get('richardson', '')}"
        if "last_change" in conv:
            why += f"; K changed {100 * conv['last_change']:.2f} % from the coarser level"
        if "next_change" in conv:
            why += f", and changes {100 * conv['next_change']:.2f} % on the next finer one"
        summary.append(("mesh convergence", why))
    from geometry.robot_dynamics import extras_with_dynamics

    inner = map_extras(case) if case.stiffness_map is not None else None
    extras = extras_with_dynamics(case, label, inner)
    return GeneratedCase(
        data, mesh, results=results, summary=summary, warnings=warnings, extras=extras
    )


def map_extras(case: AthenaCase):
    """The main job's stiffness map (``workspace.stiffness_map``), run after its solve:
    ``extras(folder, images)`` of :class:`fem.case.generated.GeneratedCase`."""
    spec = case.stiffness_map

    def extras(folder: Path, images: bool):
        from geometry.stiffness_map import (
            COLUMNS,
            plot_cloud,
            plot_slices,
            stiffness_map,
            write_csv,
        )

        s = case.structure
        structure = s.model_copy(
            update={
                "fidelity": spec.fidelity,
                "solver": s.solver.model_copy(update={"method": "auto"}),
            }
        )
        base = dataclasses.replace(case, structure=structure)
        values = {"structure.fidelity": spec.fidelity, "structure.solver.method": "auto"}
        m = stiffness_map(case.path, spec.step, values, progress=False, base=base)
        label = LABEL[case.architecture]
        write_csv(folder / f"{m.case}_stiffness_map.csv", m.rows, COLUMNS)
        pics = []
        if images:
            for f, cap in (
                (plot_slices, "tip stiffness over the workspace: axial and lateral, three planes"),
                (plot_cloud, "tip stiffness over the workspace: every solved pose"),
            ):
                path = f(
                    m, folder / f"{m.case}_stiffness_{f.__name__.removeprefix('plot_')}.png", label
                )
                pics.append((path.name, f"{cap} ({spec.fidelity} model, {spec.step:g} mm grid)"))
        return pics, {"stiffness_map": m.summary()}, ""

    return extras


def build(path: Path, data: dict[str, Any], lines: dict) -> GeneratedCase:
    """Entry point (``athena_fem.architectures``): read data of a robot case file."""
    from geometry.solid_model import MeshingError  # (gmsh is imported when meshing)

    case = case_from_data(data, Path(path), lines)
    try:
        return generated_case(case)
    except MeshingError as exc:  # gmsh could not mesh a body, even finer
        body = getattr(exc, "body", None)
        raise InputError(
            "the solid model cannot be meshed" + (f" (body {body!r})" if body else "") + f": {exc}",
            # the size factor's line, or its section's when the file leaves it at 1
            casefile.where(Path(path), lines, ("structure", "solid", "size_factor")),
            "give a smaller structure.solid.size_factor (the default is 1; a finer mesh is a "
            "different mesh), or run the beam model (structure.fidelity: beam)",
        ) from None
    except ValueError as exc:  # a layout the validators let through but geometry refuses
        raise InputError(
            f"the structural model cannot be built: {exc}",
            casefile.where(Path(path), lines, ("structure",)),
            "check the structure section (docs/case-file.md, docs/athena-model.md)",
        ) from None
