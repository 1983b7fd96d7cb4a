"""Beam idealisation of an ATHENA topology → a plain generic case (dict) + its line mesh.

The engine knows nothing of robots: :func:`beam_case` returns ``data`` in the
generic case-file schema (:mod:`fem.case.schema`) and a
:class:`fem.mesh.topology.MeshData` holding one ``line`` cell set per body
(two-node Timoshenko beams) and one-node node sets for every joint end.

- Every body gets its OWN nodes, one at each vertex of its centre line
  (joint points included), so a joint is a connector between two coincident
  one-node sets ``<joint>@<body>`` (the engine accepts a one-node set as a
  connector end).  Bodies meet only through connectors.
- Active joints (q1…q4) are ``lock`` connectors — the paper's "kinematic
  coupling constraints which are locking the active joints" (§3) — unless named
  in ``released``, then they get their free type (prismatic / hinge).  Passive
  joints are connectors of their type, with the spec's optional springs.
- Frame bodies are clamped (all six components) on their mount nodes
  (``<body>.mounts``, :class:`geometry.structure_spec.FrameSpec`).
- Loads: ``load.tip_force`` N along the instrument axis u at the tip (node set
  ``tip``), positive towards P; gravity on every body.  ``output.tip`` = ``tip``.

To solve: ``model = build(data, mesh)`` then :func:`fem.solve.analysis.analyse`.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from fem.mesh.topology import MeshData
from geometry.structure_spec import StructureSpec
from geometry.topology import CLOSURE_TOL, Joint, Topology, topology

ALL_COMPONENTS = ["ux", "uy", "uz", "rx", "ry", "rz"]
PLACEHOLDER_MESH = "model.msh"  # the mesh travels as MeshData; a writer may save it here


def node_set_name(joint: str, body: str) -> str:
    """Name of the one-node set of ``body``'s node at ``joint`` (a connector end)."""
    return f"{joint}@{body}"


def _subdivide(
    P: np.ndarray, element_length: float, min_elements: int, name: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes ``(m, 3)`` along polyline ``P``, the node of each vertex ``(k,)``, node arcs ``(m,)``.

    Segment i gets n_i = max(min_elements, ceil(L_i / element_length)) equal elements;
    vertices are reproduced exactly (they are the joint points and zone ends).
    """
    d = np.diff(P, axis=0)
    L = np.linalg.norm(d, axis=1)
    if np.any(L <= CLOSURE_TOL):
        raise ValueError(f"body {name!r} has a zero-length segment (coincident vertices)")
    n = np.maximum(min_elements, np.ceil(L / element_length).astype(np.int64))
    seg = np.repeat(np.arange(L.size), n)  # segment of each node but the last
    start = np.concatenate([[0], np.cumsum(n)])
    t = (np.arange(seg.size) - start[seg]) / n[seg]
    nodes = np.vstack([P[seg] + t[:, None] * d[seg], P[-1:]])
    s_v = np.concatenate([[0.0], np.cumsum(L)])
    arc = np.concatenate([s_v[seg] + t * L[seg], s_v[-1:]])
    return nodes, start, arc


def _insert_at_arcs(P: np.ndarray, arcs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``P`` with a vertex added at each arc length of ``arcs`` (not already a vertex).

    Returns the new polyline and the new index of each old vertex.
    """
    s_v = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    tol = 1e-6 * max(s_v[-1], 1.0)
    new = np.array(
        sorted(a for a in np.unique(arcs) if 0 < a < s_v[-1] and np.abs(s_v - a).min() > tol)
    )
    s_all = np.concatenate([s_v, new])
    order = np.argsort(s_all, kind="stable")
    Q = np.column_stack([np.interp(s_all[order], s_v, P[:, k]) for k in range(3)])
    return Q, np.argsort(order)[: len(P)]


def _lug_zones(topo: Topology, spec: StructureSpec):
    """Centre lines and rigid joint zones of the solid layout, for the beam idealisation.

    Every non-frame body follows the centre line of :func:`geometry.solid_model.layout_solids`
    (its joint vertices moved to their boss centres along the pin axes, guides straight
    through their blocks).  Each joint end is a reference point at the joint point (the
    connector acts there, so the joint's rotation centre is the kinematic one), tied
    rigidly (kinematic coupling) to the body's nodes within ``f`` times the half extent,
    along the centre line, of its boss (radius R, width w about axis a: 0.5 |t·a| w +
    R √(1 − (t·a)²) along tangent t) or of the block it runs in.  ``f`` = 1 at locked
    joints (q1–q4, S1, S2: the solid model ties their surfaces by kinematic couplings, so
    the boss moves rigidly) and ``mesh.rigid_zone_factor`` at passive ones (default 0: the
    lug vertex alone, a rigid arm, as a distributing coupling lets the boss deform).  Frame
    bodies keep the kinematic points (they are clamped at every joint).

    Returns:
        lines: ``{body: (k, 3)}``; vertices: ``{body: (n,)}`` the index in ``lines`` of each
        vertex of the topology's polyline; zones: ``{(body, vertex index in lines): [joints,
        r_back, r_ahead]}``, the zone's extent in mm of arc length behind and ahead of it.
    """
    # no gmsh: the layout is numpy only
    from geometry.solid_model import _boss_half_extent, layout_solids

    lay = layout_solids(topo, spec, spec.solid)
    f = spec.mesh.rigid_zone_factor
    lines, vertices, zones = {}, {}, {}
    for b in topo.bodies:
        if b.role == "frame":
            lines[b.name] = b.points
            vertices[b.name] = tuple(range(len(b.points)))
            continue
        vertices[b.name] = lay.vertices[b.name]
        C = lay.centre_lines[b.name]
        lines[b.name] = C
        vmap = lay.vertices[b.name]
        for j in topo.joints:
            if b.name not in (j.body_a, j.body_b):
                continue
            i = int(vmap[int(np.argmin(np.linalg.norm(b.points - j.point, axis=1)))])
            srf = lay.surfaces[(j.name, b.name)]
            r = []
            for k in (i - 1, i + 1):
                if not 0 <= k < len(C):
                    r.append(0.0)
                    continue
                t = (C[k] - C[i]) / np.linalg.norm(C[k] - C[i])
                if srf.kind == "bore":
                    centre = srf.point + 0.5 * (srf.span[0] + srf.span[1]) * srf.axis
                    boss = min(
                        lay.bosses[b.name], key=lambda bo: np.linalg.norm(bo.centre - centre)
                    )
                    r.append(_boss_half_extent(boss, t))
                else:  # the block: the guide inside it, or the sliding body that owns it
                    own = [sl for sl in lay.sleeves[b.name] if np.allclose(sl.point, srf.point)]
                    if own:
                        r.append(own[0].half_extent(t))
                    else:
                        r.append(0.5 * (srf.span[1] - srf.span[0]) * abs(float(t @ srf.frame[0])))
            z = zones.setdefault((b.name, i), [[], 0.0, 0.0])
            z[0].append(j.name)
            # a locked joint's surface is tied by a kinematic coupling in the solid model: its
            # boss or block moves rigidly there, so it is rigid here too
            fj = 1.0 if (j.active or j.type == "lock") else f
            z[1], z[2] = max(z[1], fj * r[0]), max(z[2], fj * r[1])
    return lines, vertices, zones


def connector_entry(j: Joint, ctype: str, a: str, b: str, spec: StructureSpec) -> dict[str, Any]:
    """The case-file connector of joint ``j`` between ends ``a``, ``b`` (any idealisation)."""
    c: dict[str, Any] = {"name": j.name, "type": ctype, "a": a, "b": b, "axis": j.axis.tolist()}
    if ctype == "universal":
        c["axis_b"] = j.axis_b.tolist()
    if j.name in spec.joints and spec.joints[j.name].stiffness:
        c["stiffness"] = dict(spec.joints[j.name].stiffness)
    return c


def paper_loads(spec: StructureSpec, u: np.ndarray, **at: str) -> list[dict[str, Any]]:
    """The paper's load case (§3) as case-file loads: the tip force along the instrument axis
    ``u`` at ``nodes=`` or ``reference=`` the tip, and gravity on every body."""
    force = {"type": "force", "name": "tip force", **at}
    force["total"] = (spec.load.tip_force * np.asarray(u)).tolist()
    return [force, {"type": "gravity", "acceleration": list(spec.load.gravity)}]


def beam_case(
    case,
    spec: StructureSpec | None = None,
    *,
    released: tuple[str, ...] | list[str] = (),
) -> tuple[dict[str, Any], MeshData]:
    """Generic beam case of a validated :class:`geometry.athena_case.AthenaCase` at its pose.

    Args:
        case: the robot case (parameters and pose).
        spec: structural parameters (defaults: :class:`StructureSpec`).
        released: active joints modelled with their free type instead of locked
            (mobility checks: each released actuator should leave one free motion).

    Returns:
        (data, mesh): ``data`` validates with :func:`fem.case.schema.parse`;
        ``mesh`` is passed to :func:`fem.case.build.build_model`.
    """
    spec = spec or StructureSpec()
    topo = topology(case, spec.layout.to_layout())
    return beam_case_of(topo, spec, name=f"{case.name}-beam", released=released)


def beam_case_of(
    topo: Topology,
    spec: StructureSpec,
    *,
    name: str,
    released: tuple[str, ...] | list[str] = (),
) -> tuple[dict[str, Any], MeshData]:
    """:func:`beam_case` from an already built topology."""
    for r in released:
        if not topo.joint(r).active:
            raise ValueError(f"{r} is a passive joint; only active joints (q1…q4) are released")

    if spec.mesh.joints == "lugs":
        lines, vertices, zones = _lug_zones(topo, spec)
    else:
        lines, zones = {b.name: b.points for b in topo.bodies}, {}
        vertices = {b.name: tuple(range(len(b.points))) for b in topo.bodies}
    vmaps = {}
    chunks, cell_sets, vertex_nodes, arcs, offset = [], {}, {}, {}, 0
    for b in topo.bodies:  # one pass per body (~20), vectorised inside
        P = lines[b.name]
        s_v = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
        # zone ends become vertices (a zone ends on a node); zones of different joint points
        # of one body stop short of halfway between them (a node in one zone only)
        mine = sorted((i, z) for (bn, i), z in zones.items() if bn == b.name)
        cuts = []
        for n_, (i, z) in enumerate(mine):
            back = s_v[mine[n_ - 1][0]] if n_ else -np.inf
            ahead = s_v[mine[n_ + 1][0]] if n_ + 1 < len(mine) else np.inf
            z[1] = min(z[1], 0.45 * (s_v[i] - back))
            z[2] = min(z[2], 0.45 * (ahead - s_v[i]))
            cuts += [s_v[i] - z[1], s_v[i] + z[2]]
        P, vmap = _insert_at_arcs(P, np.array(cuts))
        vmaps[b.name] = vmap
        nodes, vert, arc = _subdivide(P, spec.mesh.element_length, spec.mesh.min_elements, b.name)
        idx = offset + np.arange(nodes.shape[0])
        cell_sets[b.name] = ("line", np.column_stack([idx[:-1], idx[1:]]))
        vertex_nodes[b.name] = idx[vert]
        arcs[b.name] = (idx, arc, s_v)
        chunks.append(nodes)
        offset += nodes.shape[0]
    points = np.vstack(chunks)
    # the topology's vertex k of a body is vertex vmap[k] of its (refined) line
    lines_vertex = {
        b.name: vertex_nodes[b.name][vmaps[b.name][np.asarray(vertices[b.name])]]
        for b in topo.bodies
    }

    def node_at(body: str, x: np.ndarray, what: str) -> int:
        verts = topo.body(body).points
        i = int(np.argmin(np.linalg.norm(verts - x, axis=1)))
        if np.linalg.norm(verts[i] - x) > CLOSURE_TOL:
            raise ValueError(f"{what} at {x} is not a vertex of body {body!r}")
        return int(lines_vertex[body][i])

    node_sets: dict[str, np.ndarray] = {}
    rps, couplings = [], []
    end_of: dict[tuple[str, str], str] = {}  # (joint, body) → connector end
    for (bn, i), (js, r_back, r_ahead) in zones.items():
        idx, arc, s_v = arcs[bn]
        # the original line's vertex i sits at arc s_v[i] (cuts were inserted around it)
        s0 = s_v[i]
        tol = 1e-6 * max(s_v[-1], 1.0)
        inside = idx[(arc >= s0 - r_back - tol) & (arc <= s0 + r_ahead + tol)]
        rp = f"rp:{node_set_name(js[0], bn)}"
        zone = f"{node_set_name(js[0], bn)}.zone"
        node_sets[zone] = inside
        point = topo.joint(js[0]).point
        rps.append({"name": rp, "at": point.tolist()})
        couplings.append({"name": zone, "type": "kinematic", "reference": rp, "nodes": zone})
        for jn in js:
            end_of[(jn, bn)] = rp

    connectors = []
    for j in topo.joints:
        ends = []
        for bn in (j.body_a, j.body_b):
            if (j.name, bn) in end_of:
                ends.append(end_of[(j.name, bn)])
                continue
            name_ = node_set_name(j.name, bn)
            node_sets[name_] = np.array([node_at(bn, j.point, j.name)])
            ends.append(name_)
        ctype = "lock" if j.active and j.name not in released else j.type
        connectors.append(connector_entry(j, ctype, ends[0], ends[1], spec))

    supports = []
    for b in topo.bodies:
        if b.role != "frame":
            continue
        v = lines_vertex[b.name]
        # joints: every vertex of a frame body is an end or a joint point (rigid frame);
        # ends: the frame member bends between its two end mounts.
        mounts = v if spec.frame.support == "joints" else v[[0, -1]]
        node_sets[f"{b.name}.mounts"] = np.asarray(mounts)
        supports.append(
            {"name": f"{b.name}.mounts", "nodes": f"{b.name}.mounts", "fix": list(ALL_COMPONENTS)}
        )

    inst = lines_vertex["instrument"]
    node_sets["tip"] = inst[[0]]  # E
    node_sets["rcm"] = inst[[1]]  # the instrument's point at the RCM (for reading only)

    parts = []
    for b in topo.bodies:
        bs = spec.bodies[b.role]
        parts.append(
            {
                "name": b.name,
                "cells": b.name,
                "material": bs.material,
                "section": bs.section.model_dump(),
                "orientation": b.orientation.tolist(),
            }
        )

    u = topo.instrument_axis
    data: dict[str, Any] = {
        "name": name,
        "description": (
            f"{topo.architecture} beam model (geometry.beam_model): "
            f"{len(topo.bodies)} bodies, {len(topo.joints)} joints"
            + (f", released: {', '.join(released)}" if released else "")
        ),
        "mesh": {"file": PLACEHOLDER_MESH},
        "parts": parts,
        **({"reference_points": rps, "couplings": couplings} if rps else {}),
        "connectors": connectors,
        "supports": supports,
        "loads": paper_loads(spec, u, nodes="tip"),
        "output": {"tip": "tip"},
    }
    return data, MeshData(points, cell_sets, node_sets, {})


def release(data: dict[str, Any], topo: Topology, joint: str) -> dict[str, Any]:
    """Copy of ``data`` with the active ``joint``'s lock turned into its free type.

    ATHENA-1 q1, q2, q3 and ATHENA-2 q1, q2 → prismatic; ATHENA-2 q3, q4 → hinge.
    """
    j = topo.joint(joint)
    if not j.active:
        raise ValueError(f"{joint} is a passive joint; only active joints (q1…q4) are released")
    out = copy.deepcopy(data)
    for c in out["connectors"]:
        if c["name"] == joint:
            c["type"] = j.type
            return out
    raise KeyError(f"no connector {joint!r} in the case")


def build(data: dict[str, Any], mesh: MeshData, path: Path | str = "generated.yaml"):
    """Validate ``data`` and build the :class:`fem.model.Model` on ``mesh``."""
    from fem.case.build import build_model
    from fem.case.schema import parse

    path = Path(path)
    return build_model(parse(data, path, {}), path, {}, mesh=mesh)


__all__ = [
    "beam_case",
    "beam_case_of",
    "build",
    "connector_entry",
    "node_set_name",
    "paper_loads",
    "release",
]
