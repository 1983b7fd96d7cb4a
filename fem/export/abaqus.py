"""Deck blocks in Abaqus keywords: mesh, sets, materials, sections and steps (both targets
read these the same way) and the Abaqus constraint keywords.

Abaqus constraints (Abaqus Analysis User's Guide, "Coupling constraints", "Connector
elements", "Linear constraint equations"):

* kinematic coupling → ``*COUPLING`` + ``*KINEMATIC`` with its DOFs (exact: the linear
  rigid-body constraint the engine eliminates);
* distributing coupling → ``*COUPLING`` + ``*DISTRIBUTING`` on a node-based surface that
  carries each node's weight (uniform or tributary area: the engine's weights, exactly),
  ``COUPLING=CONTINUUM`` (only the nodes' translations take part, as in the engine);
* connector → ``CONN3D2`` element with ``*CONNECTOR SECTION`` of the matching connection
  type, an ``*ORIENTATION`` (the connector frame of :mod:`fem.constraints.connectors`) and
  ``*CONNECTOR ELASTICITY`` for its springs (see :func:`connector_section`);
* tie → ``*EQUATION`` per slave DOF with the weights of
  :func:`fem.constraints.ties.tie_projection` (what the engine eliminates; Abaqus' own
  ``*TIE`` would project the nodes itself).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem.constraints import connectors as conn
from fem.constraints.ties import tie_projection
from fem.errors import InputError
from fem.export import text
from fem.export.deck import Deck
from fem.export.mesh import ELEMENT_TYPES, connectivity, element_faces
from fem.loads import nodal_load, surface_load
from fem.model import NodalLoad, SurfaceLoad

# --- mesh, sets, materials, sections ------------------------------------------------------


def mesh_blocks(deck: Deck) -> None:
    """``*ELEMENT`` per part (ELSET = part name), ``*NSET`` per node set and reference
    point, ``*SURFACE`` (element faces) per facet set."""
    model, num, lab = deck.model, deck.numbering, deck.labels
    for p in model.parts:
        et = ELEMENT_TYPES[p.kind]
        name = lab.label("ELSET", p.name)
        deck.add(
            text.comment(f"part {p.name!r}: {p.cells.shape[0]:,} {p.kind} cells as {et.abaqus}"),
            f"*ELEMENT, TYPE={et.abaqus}, ELSET={name}",
            deck.table(num.element_ids(p), connectivity(p)),
        )
        deck.counts["elsets"] = deck.counts.get("elsets", 0) + 1
    sets = [(k, np.unique(v)) for k, v in model.node_sets.items()]
    sets += [(k, np.array([v])) for k, v in model.reference_points.items()]
    for name, nodes in sets:
        if nodes.size == 0:
            continue
        deck.add(f"*NSET, NSET={lab.label('NSET', name)}", text.id_lines(nodes + 1))
        deck.counts["nsets"] = deck.counts.get("nsets", 0) + 1
    if model.reference_points:
        rps = np.array(sorted(model.reference_points.values())) + 1
        deck.add(
            text.comment("all reference points (output requests)"),
            f"*NSET, NSET={lab.own('NSET', 'REFERENCE_POINTS')}",
            text.id_lines(rps),
        )
    for name, fac in model.facet_sets.items():
        f = element_faces(model, num, fac)
        ok = f.element > 0
        if not ok.any():
            deck.add(text.comment(f"facet set {name!r}: no element has these faces (nodes only)"))
            continue
        p = model.points[np.asarray(fac)[ok][:, :3]]
        nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        pos = np.einsum("ij,ij->i", nrm, f.into[ok]) > 0
        deck.add(
            text.comment(
                f"facet set {name!r}: {int(ok.sum()):,} element faces"
                + (f" ({int((~ok).sum()):,} facets are no element face)" if not ok.all() else "")
            ),
            f"*SURFACE, TYPE=ELEMENT, NAME={lab.label('SURFACE', name)}",
            deck.table(f.element[ok], _face_labels(deck, f.face[ok], f.solid[ok], pos)),
        )
        deck.counts["surfaces"] = deck.counts.get("surfaces", 0) + 1


def mass_blocks(deck: Deck) -> None:
    """The point masses: a ``MASS`` element and ``*MASS`` per mass (ELSET of its own, so
    that gravity reaches it: :func:`load_blocks` lists it with the parts), and for a
    nonzero rotary inertia a ``ROTARYI`` element with ``*ROTARY INERTIA`` (global axes:
    no ORIENTATION; I11, I22, I33, I12, I13, I23) in Abaqus.  CalculiX 2.20 has no
    ``ROTARYI`` element (its reader refuses the type): the inertia is left out with a
    warning, which changes nothing in the deck's steps (static: inertia does no work)."""
    left_out = []
    for pm in deck.model.point_masses:
        elset = _one_node_element(
            deck, pm, "mass", "MASS", "MASS", [pm.mass], f"point mass {pm.name!r}: tonne"
        )
        deck.mass_elsets.append(elset)
        if not any(pm.inertia):
            continue
        if deck.target != "abaqus":
            left_out.append(repr(pm.name))
            continue
        _one_node_element(
            deck,
            pm,
            "inertia",
            "ROTARYI",
            "ROTARY INERTIA",
            [*pm.inertia, 0.0, 0.0, 0.0],
            f"rotary inertia of {pm.name!r}: tonne*mm2 about global x, y, z",
        )
    if left_out:
        deck.warn(
            f"the rotary inertia of point mass(es) {', '.join(left_out)} is not written "
            "(CalculiX has no ROTARYI element); the deck's static steps do not use it"
        )


def _one_node_element(deck: Deck, pm, suffix: str, etype: str, kw: str, values, what: str):
    """A one-node element of type ``etype`` on the point mass's node in an element set of
    its own, with its property keyword ``*kw`` and ``values``; returns the set's label."""
    elset = deck.labels.fresh("ELSET", f"{pm.name}_{suffix}")
    (eid,) = deck.new_elements(1)
    deck.add(
        text.comment(what),
        f"*ELEMENT, TYPE={etype}, ELSET={elset}",
        f"{eid}, {pm.node + 1}",
        f"*{kw}, ELSET={elset}",
        ", ".join(deck.real(float(v)) for v in values),
    )
    deck.counts["elsets"] = deck.counts.get("elsets", 0) + 1
    return elset


def _face_labels(deck: Deck, face: np.ndarray, solid: np.ndarray, positive: np.ndarray):
    """Face identifiers: ``S1``–``S4`` on solids; shells SPOS / SNEG (Abaqus) or S2 / S1
    (CalculiX: "POS or 2", "NEG or 1")."""
    pos, neg = ("SPOS", "SNEG") if deck.target == "abaqus" else ("S2", "S1")
    shell = np.where(positive, pos, neg)
    return np.where(solid, np.char.add("S", face.astype(str)), shell).astype(object)


def _material_label(deck: Deck, m) -> str:
    """The label of material ``m``, writing its ``*MATERIAL`` the first time."""
    key = f"{m.id}|{m.name}|{m.E!r}|{m.nu!r}|{m.density!r}"
    if key not in deck.materials:
        label = deck.labels.fresh("MATERIAL", m.id if m.id != "inline" else m.name)
        deck.materials[key] = label
        deck.add(
            text.comment(f"material {m.name} ({m.id}): E MPa, nu; density tonne/mm3"),
            f"*MATERIAL, NAME={label}",
            "*ELASTIC",
            f"{deck.real(m.E)}, {deck.real(m.nu)}",
            "*DENSITY",
            deck.real(m.density),
        )
    return deck.materials[key]


def material_blocks(deck: Deck) -> None:
    """``*MATERIAL`` once per material, then each part's section."""
    beams, shells = [], []
    for p in deck.model.parts:
        mat = _material_label(deck, p.material)
        elset = deck.labels.label("ELSET", p.name)
        if p.kind in ("tet4", "tet10"):
            deck.add(f"*SOLID SECTION, ELSET={elset}, MATERIAL={mat}")
        elif p.kind == "tri3":
            shells.append(p.name)
            deck.add(
                text.comment(f"part {p.name!r}: thickness mm"),
                f"*SHELL SECTION, ELSET={elset}, MATERIAL={mat}",
                deck.real(p.thickness),
            )
        else:
            beams.append(p.name)
            if deck.target == "abaqus":
                deck.add(_abaqus_beam_section(p, elset))
            else:
                from fem.export.calculix import beam_section

                deck.add(beam_section(deck, p, elset, mat))
    if beams and deck.target == "abaqus":
        deck.warn(
            f"beam parts ({', '.join(beams)}) are written as B31 elements (Abaqus' linear, "
            "shear-flexible beam) with a general section of the same A, Iy, Iz, J, shear "
            "stiffness G*Av and orientation n1; the engine's element is the exact two-node "
            "Timoshenko beam (Przemieniecki), so the two agree only as the mesh is refined, "
            "and B31 body loads carry no fixed-end moments"
        )
    if shells and deck.target == "abaqus":
        deck.warn(
            f"shell parts ({', '.join(shells)}) are written as S3 elements (Abaqus' "
            "triangular shell), not the engine's flat Allman + DKT triangle: expect "
            "differences that shrink as the mesh is refined"
        )


def _abaqus_beam_section(p, elset: str) -> str:
    """``*BEAM GENERAL SECTION, SECTION=GENERAL``: A, I11, I12, I22, J; n1; E, G; and
    ``*TRANSVERSE SHEAR STIFFNESS`` K23, K13 (shear along local 2 = our z, along local 1 =
    our y) with no slenderness compensation (SCF = 0: the plain Timoshenko stiffness).

    Abaqus' local 1 axis is n1 projected normal to the beam, as our local y; I11 = ∫ x2²
    dA is our Iy (about local y) and I22 our Iz."""
    s, m = p.section, p.material
    n1 = np.asarray(p.orientation, float)
    r = text.real
    out = [
        text.comment(
            f"part {p.name!r}: {s.kind} section {s.dims}: A mm2, I11 = Iy, I12, I22 = Iz, "
            "J mm4; n1 (local y); E, G MPa"
        ),
        f"*BEAM GENERAL SECTION, ELSET={elset}, SECTION=GENERAL, DENSITY={r(m.density)}",
        f"{r(s.A)}, {r(s.Iy)}, 0.0, {r(s.Iz)}, {r(s.J)}",
        f"{r(n1[0])}, {r(n1[1])}, {r(n1[2])}",
        f"{r(m.E)}, {r(m.G)}",
    ]
    if np.isfinite(s.Avy) and np.isfinite(s.Avz):
        out += ["*TRANSVERSE SHEAR STIFFNESS", f"{r(m.G * s.Avz)}, {r(m.G * s.Avy)}, 0.0"]
    else:
        out.append(text.comment("no shear areas (Euler-Bernoulli): Abaqus' default applies"))
    return "\n".join(out)


# --- surface loads -----------------------------------------------------------------------


@dataclass(frozen=True)
class PressurePlan:
    """How one pressure load is written.

    Attributes:
        element / face / value: ``(n,)`` element id, face number (0: shell) and pressure
            (MPa, signed so that it pushes where the engine's pushes) per matched facet.
        solid: ``(n,)`` bool, a solid face; side: ``(n,)`` shells: push against the
            element normal (SPOS) or along it.
        surfaces: Abaqus ``[(surface label, value)]`` for ``*DSLOAD``.
        rest: the facets that are no element face, as a load of their own (written as its
            consistent nodal forces), or None.
    """

    element: np.ndarray
    face: np.ndarray
    value: np.ndarray
    solid: np.ndarray
    side: np.ndarray
    surfaces: tuple[tuple[str, float], ...]
    rest: SurfaceLoad | None


def _all_loads(deck: Deck):
    m = deck.model
    yield from m.loads
    for lc in m.load_cases:
        yield from lc.loads


def surface_loads_model_data(deck: Deck) -> None:
    """Plan every pressure load (and, for Abaqus, write its element-face surfaces, which
    are model data)."""
    model = deck.model
    deck.pressure_plans = {}
    for ld in _all_loads(deck):
        if not (isinstance(ld, SurfaceLoad) and ld.pressure is not None):
            continue
        f = element_faces(model, deck.numbering, ld.facets)
        ok = f.element > 0
        push = np.asarray(ld.inward, float)[ok]
        along = np.einsum("ij,ij->i", push, f.into[ok])
        solid = f.solid[ok]
        # a solid face: P pushes into the element; a shell: P on SPOS pushes against the
        # element normal, on SNEG along it (Abaqus: pressure pushes into the face it is on)
        value = np.where(solid & (along < 0), -ld.pressure, ld.pressure)
        side = np.where(solid, True, along < 0)
        surfaces = []
        if deck.target == "abaqus":
            for sign, sel in ((1.0, value > 0), (-1.0, value < 0)):
                if not sel.any():
                    continue
                name = deck.labels.fresh("SURFACE", f"{ld.name}_pressure")
                labels = _face_labels(deck, f.face[ok][sel], solid[sel], side[sel])
                deck.add(
                    text.comment(f"pressure {ld.name!r}: {int(sel.sum()):,} element faces"),
                    f"*SURFACE, TYPE=ELEMENT, NAME={name}",
                    deck.table(f.element[ok][sel], labels),
                )
                surfaces.append((name, sign * ld.pressure))
        rest = None
        if not ok.all():
            rest = SurfaceLoad(
                f"{ld.name} (facets off the elements)",
                np.asarray(ld.facets)[~ok],
                pressure=ld.pressure,
                inward=np.asarray(ld.inward)[~ok],
            )
        deck.pressure_plans[id(ld)] = PressurePlan(
            f.element[ok], f.face[ok], value, solid, side, tuple(surfaces), rest
        )


# --- constraints (Abaqus) ----------------------------------------------------------------


def _dof_ranges(comps) -> list[str]:
    """Components 0..5 → ``"first, last"`` lines of consecutive 1-based DOFs."""
    c = sorted(int(x) + 1 for x in comps)
    out, start = [], None
    for i, v in enumerate(c):
        if start is None:
            start = v
        if i + 1 == len(c) or c[i + 1] != v + 1:
            out.append(f"{start}, {v}")
            start = None
    return out


def constraint_blocks(deck: Deck) -> None:
    """Supports' node sets, couplings, connectors and ties in Abaqus keywords."""
    model, lab = deck.model, deck.labels
    deck.support_sets = []
    for s in model.supports:
        name = lab.fresh("NSET", f"support_{s.name}")
        deck.add(f"*NSET, NSET={name}", text.id_lines(np.unique(s.nodes) + 1))
        deck.support_sets.append((name, s))
    for kc in model.kinematic_couplings:
        nodes = np.unique(kc.nodes[kc.nodes != kc.reference])
        nset, surf = lab.fresh("NSET", f"{kc.name}_nodes"), lab.fresh("SURFACE", kc.name)
        deck.add(
            text.comment(
                f"kinematic coupling {kc.name!r}: {nodes.size:,} nodes follow the rigid motion "
                f"of node {kc.reference + 1} in DOFs {[c + 1 for c in kc.components]} "
                "(rotations where a node has them)"
            ),
            f"*NSET, NSET={nset}",
            text.id_lines(nodes + 1),
            f"*SURFACE, TYPE=NODE, NAME={surf}",
            f"{nset}, 1.0",
            f"*COUPLING, CONSTRAINT NAME={lab.fresh('CONSTRAINT', kc.name)}, "
            f"REF NODE={kc.reference + 1}, SURFACE={surf}",
            "*KINEMATIC",
            "\n".join(_dof_ranges(kc.components)),
        )
        deck.count("kinematic couplings")
    for dc in model.distributing_couplings:
        w = np.asarray(dc.weights, float)
        nodes = np.asarray(dc.nodes, np.int64)
        # corner nodes of quadratic faces have no tributary area: their weights are
        # round-off (±1e-16 of the largest), which contributes nothing; leave them out
        # rather than hand Abaqus a negative weight
        zero = np.abs(w) <= 1e-12 * np.abs(w).max()
        if np.any(w[~zero] < 0):
            deck.warn(f"distributing coupling {dc.name!r}: negative weights, written as they are")
        surf = lab.fresh("SURFACE", dc.name)
        deck.add(
            text.comment(
                f"distributing coupling {dc.name!r}: node {dc.reference + 1} follows the "
                f"weighted mean motion of {nodes.size:,} nodes; weights (node-based surface, "
                "the engine's uniform or tributary-area weights) normalised by Abaqus"
                + (
                    f"; {int(zero.sum())} node(s) with weight 0 (round-off) left out"
                    if zero.any()
                    else ""
                )
            ),
            f"*SURFACE, TYPE=NODE, NAME={surf}",
            deck.table(nodes[~zero] + 1, w[~zero]),
            f"*COUPLING, CONSTRAINT NAME={lab.fresh('CONSTRAINT', dc.name)}, "
            f"REF NODE={dc.reference + 1}, SURFACE={surf}",
            "*DISTRIBUTING, WEIGHTING METHOD=UNIFORM, COUPLING=CONTINUUM",
            "1, 6",
        )
        deck.count("distributing couplings")
    for c in model.connectors:
        deck.add(connector_section(deck, c))
        deck.count("connectors")
    for t in model.ties:
        deck.add(_tie_equations(deck, t))
        deck.count("ties")
    _overconstraint_warnings(deck)


# (translational, rotational) available components → Abaqus basic connection types
_TRANSLATIONAL = {(): "JOIN", (0,): "SLOT", (0, 1, 2): "CARTESIAN"}
_ROTATIONAL = {(): "ALIGN", (3,): "REVOLUTE", (3, 4): "UNIVERSAL"}
_ASSEMBLED = {
    ("JOIN", "REVOLUTE"): "HINGE",
    ("JOIN", "UNIVERSAL"): "UJOINT",
    ("SLOT", "REVOLUTE"): "CYLINDRICAL",
    ("SLOT", "ALIGN"): "TRANSLATOR",
    ("JOIN", "ALIGN"): "WELD",
}


def connector_types(c, points: np.ndarray) -> tuple[list[str], np.ndarray, list[int], list[int]]:
    """The Abaqus form of connector ``c``: (basic connection types, frame ``(3, 3)`` with
    columns e1 e2 e3, Abaqus component 1–6 of each of our local components ux…rz, the
    components held by ``*CONNECTOR ELASTICITY, RIGID``).

    Available components (free or sprung) choose the types: none → BEAM (rigid, exact with
    an offset); translations none / ux / all → JOIN / SLOT / CARTESIAN (JOIN and SLOT only
    when b lies where they put it: on a, or on a's local x axis); rotations none / rx /
    rx + ry → ALIGN / REVOLUTE / UNIVERSAL, all three free → no rotational type (CARDAN
    when sprung).  UNIVERSAL locks the rotation about its local 2 axis, so its frame is
    (x, −z, y).  Any other set: CARTESIAN + CARDAN with the locked components RIGID.  All
    are the engine's linearised relative motion (:func:`fem.constraints.connectors.
    relative_motion_matrix`: the frame follows node a)."""
    where = f"connector {c.name!r}"
    R = conn.connector_frame(c.axis, c.axis_b, where)
    locked, sprung = conn.components(c.type, c.stiffness, where)
    avail = [i for i in range(6) if i not in locked]
    if not avail:
        return ["BEAM"], R, [1, 2, 3, 4, 5, 6], []
    t = tuple(i for i in avail if i < 3)
    r = tuple(i for i in avail if i >= 3)
    d = R.T @ (points[c.b] - points[c.a])  # offset of b in the connector frame
    size = max(1.0, float(np.abs(points).max()))
    on = np.abs(d) <= 1e-9 * size
    rigid: list[int] = []
    trans = _TRANSLATIONAL.get(t)
    if (trans == "JOIN" and not on.all()) or (trans == "SLOT" and not on[1:].all()):
        trans = None
    if trans is None:
        trans, rigid = "CARTESIAN", [i for i in range(3) if i in locked]
    if r == (3, 4, 5):
        rot = "CARDAN" if any(i in sprung for i in r) else None
    else:
        rot = _ROTATIONAL.get(r)
        if rot is None:
            rot, rigid = "CARDAN", rigid + [i for i in range(3, 6) if i in locked]
    frame, comp = R, [1, 2, 3, 4, 5, 6]
    if rot == "UNIVERSAL":
        frame = np.column_stack([R[:, 0], -R[:, 2], R[:, 1]])
        comp = [1, 3, 2, 4, 6, 5]
    return [trans] + ([rot] if rot else []), frame, comp, rigid


def connector_section(deck: Deck, c) -> str:
    """``CONN3D2`` element, ``*ORIENTATION``, ``*CONNECTOR SECTION`` and behaviour."""
    lab = deck.labels
    types, frame, comp, rigid = connector_types(c, deck.model.points)
    _, sprung = conn.components(c.type, c.stiffness, f"connector {c.name!r}")
    (eid,) = deck.new_elements(1)
    elset, ori = lab.fresh("ELSET", f"{c.name}_connector"), lab.fresh("ORIENTATION", c.name)
    beh = lab.fresh("BEHAVIOR", c.name) if (sprung or rigid) else None
    free = conn.FREE[c.type]
    assembled = _ASSEMBLED.get(tuple(types))
    r = text.real
    out = [
        text.comment(
            f"connector {c.name!r} ({c.type}, free: {', '.join(free) or 'none'}; springs: "
            f"{c.stiffness or 'none'}): {' + '.join(types)}"
            + (f" (= {assembled})" if assembled else "")
            + f"; orientation: local 1 and 2 axes; our local ux uy uz rx ry rz are its "
            f"components {comp}"
        ),
        f"*ELEMENT, TYPE=CONN3D2, ELSET={elset}",
        f"{eid}, {c.a + 1}, {c.b + 1}",
        f"*ORIENTATION, NAME={ori}",
        ", ".join(r(v) for v in [*frame[:, 0], *frame[:, 1]]),
        f"*CONNECTOR SECTION, ELSET={elset}" + (f", BEHAVIOR={beh}" if beh else ""),
        ", ".join(types),
        ori,
    ]
    if beh:
        out.append(f"*CONNECTOR BEHAVIOR, NAME={beh}")
        for i in sprung:
            k = c.stiffness[conn.LOCAL_COMPONENTS[i]]
            out += [f"*CONNECTOR ELASTICITY, COMPONENT={comp[i]}", f"{r(k)},"]
        if rigid:
            out += ["*CONNECTOR ELASTICITY, RIGID", ", ".join(str(comp[i]) for i in rigid)]
    return "\n".join(out)


def _tie_equations(deck: Deck, t) -> str:
    """``*EQUATION`` u_s − Σ N_a u_a = 0 per slave node and component (translations; the
    rotations too where the slave and its facet's nodes all carry them)."""
    X, dm = deck.model.points, deck.dm
    pr = tie_projection(X, t.slave, t.master, t.tolerance, t.name)
    m = pr.masters.shape[0]
    blocks = [(np.arange(m), range(3))]
    six = (dm.ndof[pr.slave] == 6) & np.all(dm.ndof[pr.masters] == 6, axis=1)
    if six.any():
        blocks.append((np.flatnonzero(six), range(3, 6)))
    node, dof, coef, count = [], [], [], []
    for sel, comps in blocks:  # translations, then rotations
        nodes = np.column_stack([pr.slave[sel], pr.masters[sel]]) + 1  # dependent first
        w = np.column_stack([np.ones(sel.size), -pr.weights[sel]])
        keep = w != 0  # exact-zero weights (a slave on a vertex or an edge) carry nothing
        for c in comps:  # three components, each vectorised over the slaves
            node.append(nodes[keep])
            coef.append(w[keep])
            dof.append(np.full(int(keep.sum()), c + 1))
            count.append(keep.sum(axis=1))
    first = np.concatenate([[0], np.cumsum(np.concatenate(count))])
    body, n_eq = text.equations(
        first, np.concatenate(node), np.concatenate(dof), np.concatenate(coef), deck.width
    )
    deck.count("equations", n_eq)
    return "\n".join(
        [
            text.comment(
                f"tie {t.name!r}: {m:,} slave nodes follow the master surface, u_s = sum N_a "
                "u_a with the projection the engine eliminates (tie_projection)"
            ),
            "*EQUATION",
            body,
        ]
    )


def _overconstraint_warnings(deck: Deck) -> None:
    """Supports on DOFs a kinematic coupling or tie makes dependent: Abaqus reports an
    overconstraint where the engine writes the support as equations in the masters."""
    model = deck.model
    dependent = [
        (f"kinematic coupling {kc.name!r}", kc.nodes[kc.nodes != kc.reference])
        for kc in model.kinematic_couplings
    ]
    dependent += [(f"tie {t.name!r}", t.slave) for t in model.ties]
    for s in model.supports:
        for what, nodes in dependent:
            if np.isin(s.nodes, nodes).any():
                deck.warn(
                    f"support {s.name!r} acts on dependent nodes of {what}: Abaqus may report "
                    "an overconstraint there (the engine writes such a support as equations "
                    "in the coupling's or tie's masters)"
                )


# --- steps -------------------------------------------------------------------------------


def _cload(deck: Deck, f: np.ndarray, what: str, first: bool) -> str:
    """``*CLOAD`` of the non-zero entries of a load vector ``f`` ``(n_dofs,)``."""
    nz = np.flatnonzero(f)
    if nz.size == 0:
        return ""
    ids, dof = deck.dof_ids(nz)
    op = ", OP=NEW" if first else ""
    return "\n".join([text.comment(what), f"*CLOAD{op}", deck.table(ids, dof, f[nz])])


def load_blocks(deck: Deck, loads, gravity, new: bool) -> str:
    """Loads of one step.  ``new``: CalculiX steps after the first replace the previous
    step's loads (``OP=NEW`` on the first ``*CLOAD`` and ``*DLOAD``)."""
    dm, X, lab = deck.dm, deck.model.points, deck.labels
    out: list[str] = []
    op = {"CLOAD": new, "DLOAD": new}

    def cload(f, what):
        text_ = _cload(deck, f, what, op["CLOAD"])
        if text_:
            op["CLOAD"] = False
            out.append(text_)

    for ld in loads:
        if isinstance(ld, NodalLoad):
            n = np.unique(ld.nodes).size
            cload(
                nodal_load(dm, ld),
                f"load {ld.name!r}: total {list(map(float, ld.total))} N / N*mm shared by "
                f"{n:,} node(s): total/n each",
            )
        elif ld.pressure is None:
            cload(
                surface_load(dm, X, ld),
                f"traction {ld.name!r}: total {list(map(float, ld.total))} N as its consistent "
                "nodal forces (area-weighted shape-function integrals, as the engine applies it)",
            )
        else:
            plan = deck.pressure_plans[id(ld)]
            if deck.target == "abaqus":
                for surf, value in plan.surfaces:
                    out += [
                        text.comment(f"pressure {ld.name!r}, MPa, positive into the face"),
                        "*DSLOAD",
                        f"{surf}, P, {deck.real(value)}",
                    ]
            elif plan.element.size:
                labels = np.where(plan.solid, np.char.add("P", plan.face.astype(str)), "P")
                # CalculiX shells: P acts "in the direction of the normal" (its manual, and
                # a plate pushed with it moves along its normal), the reverse of Abaqus' P
                v = np.where(plan.solid, plan.value, np.where(plan.side, -1.0, 1.0) * ld.pressure)
                out += [
                    text.comment(f"pressure {ld.name!r}, MPa, positive into the face"),
                    "*DLOAD" + (", OP=NEW" if op["DLOAD"] else ""),
                    deck.table(plan.element, labels.astype(object), v),
                ]
                op["DLOAD"] = False
            if plan.rest is not None:
                cload(
                    surface_load(dm, X, plan.rest),
                    f"pressure {ld.name!r} on {plan.rest.facets.shape[0]:,} facets that are no "
                    "element face: its consistent nodal forces",
                )
    if gravity is not None:
        a = np.asarray(gravity.acceleration, float)
        g = float(np.linalg.norm(a))
        if g > 0:
            d = a / g
            rows = [
                f"{lab.label('ELSET', p.name)}, GRAV, {deck.real(g)}, "
                + ", ".join(deck.real(v) for v in d)
                for p in deck.model.parts
            ]
            rows += [
                f"{e}, GRAV, {deck.real(g)}, " + ", ".join(map(deck.real, d))
                for e in deck.mass_elsets
            ]
            out += [
                text.comment(f"gravity {a.tolist()} mm/s2 on every part and point mass"),
                "*DLOAD" + (", OP=NEW" if op["DLOAD"] else ""),
                *rows,
            ]
            op["DLOAD"] = False
    if op["CLOAD"]:  # a CalculiX step with no point load: clear the previous step's
        out.append("*CLOAD, OP=NEW")
    if op["DLOAD"]:
        out.append("*DLOAD, OP=NEW")
    return "\n".join(out)


def step_blocks(deck: Deck) -> None:
    """The step and one more per load case: linear static.

    Abaqus: every step is ``*STEP, PERTURBATION`` + ``*STATIC`` with its own supports and
    loads (a perturbation step's loads are its own, not carried over), as the engine
    solves each load case with the supports' prescribed values.  CalculiX: ``*STEP`` +
    ``*STATIC`` (linear without NLGEOM); the supports are model data; each later step
    replaces the loads (``OP=NEW``)."""
    model, lab = deck.model, deck.labels
    if deck.target == "calculix":
        n = model.points.shape[0] + sum(e.ids.size for e in deck.extra_nodes)
        all_nodes = lab.own("NSET", "ALL_NODES")
        deck.add(f"*NSET, NSET={all_nodes}, GENERATE", f"1, {n}, 1")
    cases = [("step", model.loads, model.gravity)]
    cases += [(lc.name, lc.loads, lc.gravity) for lc in model.load_cases]
    for i, (name, loads, gravity) in enumerate(cases):
        if deck.target == "abaqus":
            out = [
                text.comment(f"load case {name!r}" if i else "the step"),
                f"*STEP, NAME={lab.fresh('STEP', name)}, PERTURBATION",
                "*STATIC",
            ]
            bc = []
            for nset, s in deck.support_sets:
                bc += [
                    f"{nset}, {c + 1}, {c + 1}, {deck.real(v)}"
                    for c, v in zip(s.components, s.values, strict=True)
                ]
            if bc:
                out += [
                    text.comment("supports: node set, first DOF, last DOF, value mm / rad"),
                    "*BOUNDARY",
                    *bc,
                ]
            out.append(load_blocks(deck, loads, gravity, False))
            out += ["*OUTPUT, FIELD", "*NODE OUTPUT", "U, RF", "*ELEMENT OUTPUT", "S"]
            if model.reference_points:
                out += [f"*NODE PRINT, NSET={lab.own('NSET', 'REFERENCE_POINTS')}", "U"]
        else:
            out = [
                text.comment(f"load case {name!r}" if i else "the step"),
                "*STEP",
                "*STATIC",
                load_blocks(deck, loads, gravity, i > 0),
                f"*NODE PRINT, NSET={all_nodes}",
                "U",
                "*NODE FILE",
                "U",
                "*EL FILE",
                "S",
            ]
        out.append("*END STEP")
        deck.steps.append("\n".join(x for x in out if x))


def check_line_lengths(body: str) -> None:
    """Every line within :data:`fem.export.text.MAX_LINE` (a bug otherwise)."""
    long = [ln for ln in body.splitlines() if len(ln) > text.MAX_LINE]
    if long:
        raise InputError(
            f"{len(long)} deck line(s) exceed {text.MAX_LINE} characters (first: {long[0][:60]}…)",
            fix="report this: the writer must wrap them",
        )
