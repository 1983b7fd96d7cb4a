"""The finite-element model as frozen data.

A :class:`Model` is nodes + parts (element blocks) + named sets + reference
points + constraints + loads.  Reference points are ordinary 6-DOF nodes
appended to ``points``; everything refers to nodes by index.  Nothing here
assembles or solves: see :mod:`fem.analysis`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

ElementKind = Literal["tet4", "tet10", "beam2", "tri3"]
ConnectorType = Literal["lock", "hinge", "cylindrical", "prismatic", "universal", "spherical"]


@dataclass(frozen=True)
class Part:
    """One element block with one material.

    Attributes:
        name: part name (used in results and diagnostics).
        kind: element kind; node order is meshio/VTK.
        cells: ``(n_cells, n_nodes_per_cell)`` node indices.
        material: a :class:`materials.Material`.
        section: beam cross-section (:class:`fem.sections.Section`), beams only.
        orientation: ``(3,)`` approximate local y axis of beams (Abaqus n1).
        thickness: shell thickness, mm, shells only.
    """

    name: str
    kind: ElementKind
    cells: np.ndarray
    material: Any
    section: Any = None
    orientation: np.ndarray | None = None
    thickness: float | None = None


@dataclass(frozen=True)
class Support:
    """Prescribed values of global components on nodes (``*BOUNDARY``)."""

    name: str
    nodes: np.ndarray
    components: tuple[int, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class KinematicCoupling:
    """RBE2 / ``*KINEMATIC COUPLING``: the nodes follow the rigid motion of the reference.

    Attributes:
        components: coupled global components (0..5); rotations apply to 6-DOF nodes.
    """

    name: str
    reference: int
    nodes: np.ndarray
    components: tuple[int, ...] = (0, 1, 2, 3, 4, 5)


@dataclass(frozen=True)
class DistributingCoupling:
    """RBE3 / ``*DISTRIBUTING COUPLING``: the reference follows the weighted mean motion.

    Attributes:
        weights: ``(n_nodes,)`` weights (uniform or tributary area).
    """

    name: str
    reference: int
    nodes: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class Connector:
    """Two-node connector between reference points ``a`` and ``b`` (``*CONNECTOR SECTION``).

    Attributes:
        type: which relative motions are free (see :mod:`fem.connectors`).
        axis: ``(3,)`` local x axis (hinge/cylinder/slot axis).
        axis_b: ``(3,)`` second axis (universal joints), or None.
        stiffness: ``{component name: N/mm or N·mm/rad}`` elastic springs on local components.
    """

    name: str
    type: ConnectorType
    a: int
    b: int
    axis: np.ndarray
    axis_b: np.ndarray | None = None
    stiffness: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Tie:
    """``*TIE`` (surface-to-surface, position tolerance, no adjustment): every slave node
    follows the point of the master surface it lies on, ``u_s = Σ_a N_a(ξ_s) u_a`` with the
    master facet's shape functions (translations; rotations too where both sides carry
    them).  Built by :func:`fem.constraints.ties.tie_projection`.

    Attributes:
        slave: ``(m,)`` slave node indices.
        master: ``(f, 3 | 6)`` master facets (TRI3 / TRI6, VTK order: solid faces or
            shell triangles).
        tolerance: largest slave-to-master distance accepted, mm.
    """

    name: str
    slave: np.ndarray
    master: np.ndarray
    tolerance: float


@dataclass(frozen=True)
class PointMass:
    """A concentrated mass on one node (``*MASS`` and ``*ROTARY INERTIA`` on a reference point).

    Gravity acts on it in the static step; the frequency step adds it to the mass matrix.

    Attributes:
        node: node index (a reference point, or any node of the model).
        mass: tonne, on each of the three translations.
        inertia: ``(3,)`` rotary inertia about the global x, y, z axes through the node,
            tonne·mm² (needs a 6-DOF node when nonzero).
        name: for messages and reports.
    """

    node: int
    mass: float
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "point mass"


@dataclass(frozen=True)
class NodalLoad:
    """Force (and moment, for 6-DOF nodes) ``total`` shared equally by ``nodes`` (``*CLOAD``).

    ``follows``: in a nonlinear step the load turns with its nodes' rotation (a follower
    load, 6-DOF nodes only); linear steps do not see the difference.
    """

    name: str
    nodes: np.ndarray
    total: np.ndarray  # (6,) fx fy fz mx my mz
    follows: bool = False


@dataclass(frozen=True)
class Gravity:
    """Body force ρ·a on every part (``*DLOAD, GRAV``); acceleration ``(3,)`` mm/s²."""

    acceleration: np.ndarray


@dataclass(frozen=True)
class SurfaceLoad:
    """Area-consistent load on facets ``(n, 3 | 6)``: a total traction or a pressure.

    ``pressure`` is positive into the surface (``*DSLOAD, P``): into a solid, and on shell
    facets against the node-order normal (the SPOS face) unless the case says otherwise;
    ``inward`` holds, per facet, the way a positive pressure pushes.  ``total`` ``(3,)``
    N is spread as a uniform traction total / area.  ``follows`` (pressure only): in a
    nonlinear step the pressure acts on the deformed facets, normal to them and on their
    present area (Abaqus' default for ``*DSLOAD, P`` under NLGEOM); otherwise it keeps
    its initial direction and area (a dead load).
    """

    name: str
    facets: np.ndarray
    total: np.ndarray | None = None
    pressure: float | None = None
    inward: np.ndarray | None = None  # (n, 3) unit normals a positive pressure pushes along
    follows: bool = False


@dataclass(frozen=True)
class LoadCase:
    """One more load case of the same model and constraints (Abaqus: a ``*STEP,
    PERTURBATION`` with its own loads), solved on the step's factorisation.

    Attributes:
        loads: its point and surface loads.
        gravity: its body force, or None.
    """

    name: str
    loads: tuple[NodalLoad | SurfaceLoad, ...] = ()
    gravity: Gravity | None = None


@dataclass(frozen=True)
class Model:
    """Complete linear static model (one step).

    Attributes:
        points: ``(n_nodes, 3)`` mm, reference points included.
        parts: element blocks.
        node_sets / facet_sets: named sets, facet sets as ``(n, 3 | 6)`` node arrays.
        reference_points: ``{name: node index}``.
    """

    points: np.ndarray
    parts: tuple[Part, ...]
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    facet_sets: dict[str, np.ndarray] = field(default_factory=dict)
    reference_points: dict[str, int] = field(default_factory=dict)
    supports: tuple[Support, ...] = ()
    kinematic_couplings: tuple[KinematicCoupling, ...] = ()
    distributing_couplings: tuple[DistributingCoupling, ...] = ()
    connectors: tuple[Connector, ...] = ()
    loads: tuple[NodalLoad | SurfaceLoad, ...] = ()
    gravity: Gravity | None = None
    load_cases: tuple[LoadCase, ...] = ()
    ties: tuple[Tie, ...] = ()
    point_masses: tuple[PointMass, ...] = ()

    def __post_init__(self) -> None:
        pts = np.asarray(self.points)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points must be (n_nodes, 3), got {pts.shape}")
        n = pts.shape[0]
        for p in self.parts:
            if p.cells.size and (p.cells.min() < 0 or p.cells.max() >= n):
                raise ValueError(f"part {p.name!r} refers to nodes outside 0..{n - 1}")
