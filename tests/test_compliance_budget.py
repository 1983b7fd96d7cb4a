"""Compliance budget and the force-only stiffness (fem/solve/energy.py, results.force_only)
against closed forms: a Timoshenko cantilever cut in two parts joined by a compliant
joint, loaded at its tip, with and without gravity.

Cantilever of length L, tip force F, two halves A (root) and B (tip), a rotational spring
k_r at mid-span (a `lock` connector with a spring on its ry component):
  U_A = F²/2 · [7 L³ / (24 E I) + (L/2) / (G Av)],  U_B = F²/2 · [L³ / (24 E I) + (L/2) / (G Av)],
  U_joint = M² / (2 k_r) with M = F L / 2.
The exact two-node Timoshenko element reproduces these at its nodes, so the shares must
match to round-off; their sum must equal the tip displacement (Clapeyron, F·δ = 2U).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import box_tet4, material, to_tet10

from fem.case.build import build_model
from fem.case.schema import parse
from fem.elements import solid
from fem.elements.sections import circle
from fem.mesh.topology import MeshData
from fem.model import Model, Part
from fem.output.results import build_results
from fem.solve.analysis import analyse, build_dofmap
from fem.solve.energy import energy_by_part
from materials import get_material

L, D, F, KR, N_HALF = 400.0, 20.0, 50.0, 2.0e7, 8


def _cantilever(gravity: bool) -> dict:
    xa = np.linspace(0.0, L / 2, N_HALF + 1)
    xb = np.linspace(L / 2, L, N_HALF + 1)
    pts = np.zeros((2 * N_HALF + 2, 3))
    pts[:, 0] = np.concatenate([xa, xb])
    a = np.arange(N_HALF + 1)
    b = N_HALF + 1 + np.arange(N_HALF + 1)
    mesh = MeshData(
        pts,
        {
            "A": ("line", np.column_stack([a[:-1], a[1:]])),
            "B": ("line", np.column_stack([b[:-1], b[1:]])),
        },
        {"root": a[:1], "ja": a[-1:], "jb": b[:1], "tip": b[-1:]},
        {},
    )
    part = {
        "material": "steel-s355",
        "section": {"type": "circle", "diameter": D},
        "orientation": [0, 0, 1],
    }
    data = {
        "name": "split_cantilever",
        "mesh": {"file": "none.msh"},
        "parts": [{"name": "A", "cells": "A", **part}, {"name": "B", "cells": "B", **part}],
        "connectors": [
            {
                "name": "J",
                "type": "lock",
                "a": "ja",
                "b": "jb",
                "axis": [1, 0, 0],
                "stiffness": {"ry": KR},
            }
        ],
        "supports": [{"nodes": "root", "fix": ["ux", "uy", "uz", "rx", "ry", "rz"]}],
        "loads": [{"type": "force", "nodes": "tip", "total": [0, 0, -F]}],
        "output": {"tip": "tip"},
    }
    if gravity:
        data["loads"].append({"type": "gravity", "acceleration": [0, 0, -9810]})
    path = Path("split.yaml")
    model = build_model(parse(data, path, {}), path, {}, mesh=mesh)
    return build_results("split", analyse(model), "tip").to_dict()


def _expected() -> dict[str, float]:
    m = get_material("steel-s355")
    s = circle(D, m.nu)
    bend = {"A": 7 * L**3 / 24, "B": L**3 / 24}
    U = {k: F**2 / 2 * (v / (m.E * s.Iy) + (L / 2) / (m.G * s.Avz)) for k, v in bend.items()}
    U["J"] = (F * L / 2) ** 2 / (2 * KR)
    return U


@pytest.mark.parametrize("gravity", [False, True])
def test_budget_shares_match_the_closed_form(gravity):
    res = _cantilever(gravity)
    b = res["compliance_budget"]
    U = _expected()
    total = sum(U.values())
    assert b["parts"]["A"]["mm"] == pytest.approx(2 * U["A"] / F, rel=1e-9)
    assert b["parts"]["B"]["mm"] == pytest.approx(2 * U["B"] / F, rel=1e-9)
    assert b["joints"]["J"]["mm"] == pytest.approx(2 * U["J"] / F, rel=1e-9)
    assert b["parts"]["A"]["share"] == pytest.approx(U["A"] / total, rel=1e-9)
    # Clapeyron: the shares add up to the tip deflection under the force alone
    delta = 2 * total / F
    assert b["total_mm"] == pytest.approx(delta, rel=1e-9)
    assert b["tip_displacement_along_load_mm"] == pytest.approx(delta, rel=1e-9)
    assert b["closure_error"] < 1e-9
    assert res["stiffness_force_only_N_per_mm"] == pytest.approx(F / delta, rel=1e-9)


def test_gravity_changes_eq11_but_not_the_force_only_stiffness():
    plain, heavy = _cantilever(False), _cantilever(True)
    assert plain["stiffness_force_only_N_per_mm"] == pytest.approx(
        heavy["stiffness_force_only_N_per_mm"], rel=1e-12
    )
    assert plain["stiffness_N_per_mm"] == pytest.approx(plain["stiffness_force_only_N_per_mm"])
    # the beam's own weight adds sag along the load: eq. 11's K drops
    assert heavy["stiffness_N_per_mm"] < 0.999 * heavy["stiffness_force_only_N_per_mm"]


def test_budget_closes_on_a_node_set_tip(tmp_path):
    # the TET10 cantilever's tip is a face node set loaded with total/n per node: the work
    # Σ f_i·u_i is F·mean(u), so Clapeyron still closes the budget on the mean displacement
    import shutil

    from fem.run import run

    src = Path(__file__).resolve().parents[1] / "cases" / "verification"
    for f in ("cantilever.yaml", "cantilever.geo"):
        shutil.copy(src / f, tmp_path / f)
    res = run(
        tmp_path / "cantilever.yaml", tmp_path / "o", ["mesh.size=5"], images=False, quiet=True
    )
    b = res["compliance_budget"]
    assert b["closure_error"] < 1e-9
    assert b["parts"]["beam"]["share"] == pytest.approx(1.0, abs=1e-12)
    assert b["tip_displacement_along_load_mm"] == pytest.approx(
        -res["tip_displacement_mm"][2], rel=1e-12
    )


@pytest.mark.parametrize("kind", ["tet4", "tet10"])
def test_solid_part_energy_equals_the_element_matrices_quadratic_form(kind):
    """Solid parts' energy comes from ½ Σ_q dV ε:σ (no element matrices); the reference is
    ½ Σ_e u_eᵀ K_e u_e with the element stiffness matrices, on a random displacement."""
    pts, cells = box_tet4((3, 2, 2), (3.0, 2.0, 2.0), distort=0.2)
    if kind == "tet10":
        pts, cells = to_tet10(pts, cells)
    mat = material()
    model = Model(pts, (Part("block", kind, cells, mat),))
    dm = build_dofmap(model)
    u = np.random.default_rng(4).standard_normal(dm.n_dofs)
    ke = solid.stiffness(solid.geometry(kind, pts[cells]), mat.E, mat.nu)
    ue = u[dm.element_dofs(cells, 3)]
    ref = 0.5 * np.einsum("ei,eij,ej->", ue, ke, ue)
    assert energy_by_part(model, dm, u)["block"] == pytest.approx(ref, rel=1e-12)
