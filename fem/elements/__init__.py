"""Element families behind one registry, so assembly, recovery and output never branch on kind.

One :class:`Family` record per element kind holds everything the rest of the
engine needs: the meshio / VTK / Abaqus names, the DOFs per node, and the four
computations — ``stiffness(part, X)`` ``(n_cells, m, m)``, ``body_load(part, X,
a)`` ``(n_cells, m)``, ``stress(part, X, ue, a)`` → :class:`PartStress` and
``mass(part, X, degree=None)`` ``(n_cells, m, m)`` (:mod:`fem.elements.mass`), with
``X`` ``(n_cells, n_nodes, 3)`` mm.  A new element is one entry in
:data:`FAMILIES`; nothing else in ``fem/`` lists element kinds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem.elements import beam, mass, shell, solid
from fem.elements.invariants import principal_of_axial_shear, principal_stresses, von_mises
from fem.model import Part


@dataclass(frozen=True)
class PartStress:
    """Stress results of one part.

    Attributes:
        nodal: ``(n_part_nodes, 3, 3)`` stress tensor averaged at the part's nodes, MPa
            (solids; shells: the worse of top/bottom by von Mises), or None (beams).
        nodes: ``(n_part_nodes,)`` global node indices of ``nodal``.
        cell_von_mises: ``(n_cells,)`` peak von Mises per cell, MPa.
        peak_von_mises: the part's peak, MPa (from the node-averaged field for solids,
            the usual contour-plot peak; the integration-point peak is in ``qp_peak``).
        qp_peak: peak von Mises over the integration points / fibres, MPa.
        principal_range: (largest σ1, smallest σ3) of the part, MPa, from the same field as
            ``peak_von_mises`` (node-averaged tensors; beams: the fibres' axial stress with
            the shear bound of the von Mises recovery, on Mohr's circle).
        face_peaks: shells: ``{"bottom", "mid", "top"}`` peak von Mises per layer, MPa.
        end_forces: beams: ``(n_cells, 2, 6)`` section forces [N Vy Vz T My Mz] at both
            element ends, local frame, N and N·mm (:func:`fem.elements.beam.beam_end_forces`).
    """

    nodal: np.ndarray | None
    nodes: np.ndarray
    cell_von_mises: np.ndarray
    peak_von_mises: float
    qp_peak: float
    principal_range: tuple[float, float] = (0.0, 0.0)
    face_peaks: dict[str, float] | None = None
    end_forces: np.ndarray | None = None


@dataclass(frozen=True)
class Family:
    """One element family.

    Attributes:
        kind: our name (``Part.kind``).
        meshio: meshio / VTK cell type name of the cells a part is made of.
        vtk: VTK cell type id (``vtkCellType.h``).
        abaqus: the Abaqus element this family corresponds to.
        description: a few words for summaries and reports.
        n_comp: DOFs per node the element uses (3: ux uy uz; 6: … rx ry rz).
        is_solid: continuum element (3 DOFs, stress tensor at nodes).
        properties: the part properties the family needs (``Part`` fields, case-file keys).
        mass: consistent mass ``(part, X, degree=None) → (n_cells, m, m)``, tonne and
            tonne·mm², in the stiffness' DOF layout (``degree``: solid quadrature, None exact).
    """

    kind: str
    meshio: str
    vtk: int
    abaqus: str
    description: str
    n_comp: int
    is_solid: bool
    properties: tuple[str, ...]
    stiffness: Callable[[Part, np.ndarray], np.ndarray]
    body_load: Callable[[Part, np.ndarray, np.ndarray], np.ndarray]
    stress: Callable[..., PartStress]
    mass: Callable[..., np.ndarray]


def _nodal_average(cells: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Average per-cell nodal tensors ``(e, a, 3, 3)`` at the part's nodes → (nodes, (n, 3, 3))."""
    nodes, inv = np.unique(cells.ravel(), return_inverse=True)
    M = sp.csr_matrix((np.ones(inv.size), (inv, np.arange(inv.size))), shape=(nodes.size, inv.size))
    cnt = np.asarray(M.sum(axis=1)).ravel()
    avg = (M @ values.reshape(-1, 9)) / cnt[:, None]
    return nodes, avg.reshape(-1, 3, 3)


def _geo(part: Part, X: np.ndarray) -> solid.Geometry:
    return solid.geometry(part.kind, X, where=f"part {part.name!r}")


# --- solids (TET4, TET10) ---------------------------------------------------------------


def _solid_stiffness(part: Part, X: np.ndarray) -> np.ndarray:
    return solid.stiffness(_geo(part, X), part.material.E, part.material.nu)


def _solid_body_load(part: Part, X: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    return solid.body_load(_geo(part, X), part.material.density, acceleration)


def _solid_stress(part: Part, X: np.ndarray, ue: np.ndarray, acceleration=None) -> PartStress:
    m = part.material
    sig_qp = solid.stress(solid.strain(_geo(part, X), ue[..., :3]), m.E, m.nu)  # (e, q, 3, 3)
    at_nodes = solid.qp_to_nodes(part.kind, sig_qp)  # (e, a, 3, 3)
    nodes, avg = _nodal_average(part.cells, at_nodes)
    vm_qp = von_mises(sig_qp)
    return PartStress(
        avg,
        nodes,
        vm_qp.max(axis=1),
        float(von_mises(avg).max()),
        float(vm_qp.max()),
        _range(principal_stresses(avg)),
    )


def _range(principal: np.ndarray) -> tuple[float, float]:
    """(largest σ1, smallest σ3) of ``(..., 3)`` principal stresses sorted σ1 ≥ σ2 ≥ σ3."""
    return float(principal[..., 0].max()), float(principal[..., -1].min())


# --- beams ------------------------------------------------------------------------------


def _beam_stiffness(part: Part, X: np.ndarray) -> np.ndarray:
    m, s = part.material, part.section
    return beam.beam_stiffness(X, E=m.E, G=m.G, **s.stiffness_props(), orientation=part.orientation)


def beam_parts_properties(parts: list[Part]) -> dict[str, np.ndarray]:
    """Per-cell element properties ``(Σ n_cells,)`` (E, G, A, Iy, Iz, J, Avy, Avz; ``inf``
    for a rigid shear area) and ``orientation`` ``(Σ n_cells, 3)`` of several beam parts,
    cells in part order: the keywords of :func:`fem.elements.beam.beam_stiffness`."""
    counts = [p.cells.shape[0] for p in parts]

    def per_cell(values):
        return np.repeat(np.array([np.inf if v is None else v for v in values], float), counts)

    props = {
        k: per_cell([p.section.stiffness_props()[k] for p in parts])
        for k in ("A", "Iy", "Iz", "J", "Avy", "Avz")
    }
    orient = np.repeat(np.array([np.asarray(p.orientation, float) for p in parts]), counts, axis=0)
    return {
        "E": per_cell([p.material.E for p in parts]),
        "G": per_cell([p.material.G for p in parts]),
        **props,
        "orientation": orient,
    }


def beam_parts_stiffness(parts: list[Part], points: np.ndarray) -> np.ndarray:
    """Stiffness ``(Σ n_cells, 12, 12)`` of several beam parts in one vectorised call
    (cells in part order): many small parts (a robot's links) would otherwise cost one
    call each, and a few thousand DOFs are solved in milliseconds."""
    X = points[np.concatenate([p.cells for p in parts])]
    return beam.beam_stiffness(X, **beam_parts_properties(parts))


def beam_parts_body_load(
    parts: list[Part], points: np.ndarray, acceleration: np.ndarray
) -> np.ndarray:
    """Body load ``(Σ n_cells, 12)`` of several beam parts in one call (cells in part order)."""
    X = points[np.concatenate([p.cells for p in parts])]
    counts = [p.cells.shape[0] for p in parts]
    rho_a = np.repeat([p.material.density * p.section.A for p in parts], counts)
    orient = np.repeat(np.array([np.asarray(p.orientation, float) for p in parts]), counts, axis=0)
    return beam.beam_body_load(X, rho_a, acceleration, orient)


def _beam_body_load(part: Part, X: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    rho_a = part.material.density * part.section.A
    return beam.beam_body_load(X, rho_a, acceleration, part.orientation)


def _beam_stress(part: Part, X: np.ndarray, ue: np.ndarray, acceleration=None) -> PartStress:
    """Fibre von Mises at the element ends, net of the fixed-end forces of the beam's own
    weight (``acceleration``), without which a self-loaded beam's end moments are wrong."""
    m, s = part.material, part.section
    line_load = None
    if acceleration is not None:
        line_load = m.density * s.A * np.asarray(acceleration, float)
    args = dict(E=m.E, G=m.G, **s.stiffness_props(), orientation=part.orientation)
    Ue = ue.reshape(ue.shape[0], -1)
    vm = beam.beam_von_mises(X, Ue, **args, section=s, line_load=line_load)
    ends = beam.beam_end_forces(X, Ue, **args, line_load=line_load)
    return PartStress(
        None,
        np.unique(part.cells.ravel()),
        vm,
        float(vm.max()),
        float(vm.max()),
        _beam_principal(X, Ue, args, s, line_load, ends),
        end_forces=ends,
    )


def _beam_principal(X, Ue, args: dict, s, line_load, ends: np.ndarray) -> tuple[float, float]:
    """(σ1 max, σ3 min) at the element ends: each fibre's axial stress with the shear bound
    τ_max of :func:`fem.elements.beam.beam_von_mises` (conservative, as the von Mises is)."""
    N, Vy, Vz, Tq, My, Mz = np.moveaxis(ends, -1, 0)  # (n, 2)
    A = np.broadcast_to(np.asarray(s.A, float), (ends.shape[0],))[:, None]
    if s.outer_radius is not None:  # the extreme fibres of a round section, both signs
        bend = np.hypot(My / s.Iy, Mz / s.Iz) * s.outer_radius
        sigma = np.stack([N / A + bend, N / A - bend], axis=-1)
    elif s.fibres.shape[0]:
        sigma = beam.beam_fibre_stress(X, Ue, **args, section=s, line_load=line_load)
    else:
        sigma = (N / A)[..., None]
    tau = np.abs(Tq) * s.torsion_radius / s.J + np.hypot(
        s.shear_factor_y * Vy / A, s.shear_factor_z * Vz / A
    )
    s1, s3 = principal_of_axial_shear(sigma, tau[..., None])
    return float(s1.max()), float(s3.min())


# --- shells -----------------------------------------------------------------------------


def _shell_stiffness(part: Part, X: np.ndarray) -> np.ndarray:
    return shell.shell_stiffness(X, part.thickness, part.material.E, part.material.nu)


def _shell_body_load(part: Part, X: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    return shell.shell_body_load(X, part.material.density * part.thickness, acceleration)


def _shell_stress(part: Part, X: np.ndarray, ue: np.ndarray, acceleration=None) -> PartStress:
    m = part.material
    sig = shell.shell_stress(X, ue.reshape(ue.shape[0], -1), part.thickness, m.E, m.nu)
    vm_layers = von_mises(sig)  # (e, 3) bottom / mid / top
    worst = np.take_along_axis(sig, vm_layers.argmax(axis=1)[:, None, None, None], 1)[:, 0]
    cells = part.cells
    nodes, avg = _nodal_average(cells, np.repeat(worst[:, None], cells.shape[1], axis=1))
    vm = vm_layers.max(axis=1)
    faces = dict(zip(("bottom", "mid", "top"), vm_layers.max(axis=0).tolist(), strict=True))
    # σ1 / σ3 over both faces and the mid-surface of every element (the layers' extremes)
    return PartStress(
        avg, nodes, vm, float(vm.max()), float(vm.max()), _range(principal_stresses(sig)), faces
    )


_SOLID = (_solid_stiffness, _solid_body_load, _solid_stress, mass.solid_element_mass)
FAMILIES: dict[str, Family] = {
    f.kind: f
    for f in (
        Family("tet4", "tetra", 10, "C3D4", "linear tetrahedron (TET4)", 3, True, (), *_SOLID),
        Family(
            "tet10", "tetra10", 24, "C3D10", "quadratic tetrahedron (TET10)", 3, True, (), *_SOLID
        ),
        Family(
            "beam2",
            "line",
            3,
            "B31",
            "2-node Timoshenko beam",
            6,
            False,
            ("section", "orientation"),
            _beam_stiffness,
            _beam_body_load,
            _beam_stress,
            mass.beam_element_mass,
        ),
        Family(
            "tri3",
            "triangle",
            5,
            "S3",
            "3-node flat shell (Allman + DKT)",
            6,
            False,
            ("thickness",),
            _shell_stiffness,
            _shell_body_load,
            _shell_stress,
            mass.shell_element_mass,
        ),
    )
}
KIND_OF_CELL: dict[str, str] = {f.meshio: f.kind for f in FAMILIES.values()}


def family(kind: str) -> Family:
    """The registry entry of ``kind``; a clear error for an unknown kind."""
    try:
        return FAMILIES[kind]
    except KeyError:
        raise ValueError(f"unknown element kind {kind!r}; known: {', '.join(FAMILIES)}") from None


def n_comp(part: Part) -> int:
    """DOFs per node the part's element family uses (3 solids, 6 beams and shells)."""
    return family(part.kind).n_comp


def stiffness(part: Part, X: np.ndarray) -> np.ndarray:
    """Element stiffness matrices ``(n_cells, m, m)``, N/mm (m = nodes × n_comp)."""
    return family(part.kind).stiffness(part, X)


def body_load(part: Part, X: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    """Consistent element loads ``(n_cells, m)`` N of the body force ρ·a (a in mm/s²)."""
    return family(part.kind).body_load(part, X, acceleration)


def stress(
    part: Part, X: np.ndarray, ue: np.ndarray, acceleration: np.ndarray | None = None
) -> PartStress:
    """Stress recovery; ``ue`` ``(n_cells, n_nodes, n_comp)`` mm / rad.

    ``acceleration`` (gravity, mm/s²) lets beams subtract the fixed-end forces of their own
    weight.
    """
    return family(part.kind).stress(part, X, ue, acceleration)


def element_mass(part: Part, X: np.ndarray, degree: int | None = None) -> np.ndarray:
    """Consistent element mass ``(n_cells, m, m)``, tonne and tonne·mm² (m as the stiffness)."""
    return family(part.kind).mass(part, X, degree)
