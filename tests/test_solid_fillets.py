"""Fillets at pin bosses (geometry.solid_model._junctions, _fillet) against Pappus.

A round bar of radius a standing on the end face of a coaxial pin boss meets it in a
circle: the one re-entrant edge a designer fillets.  A fillet of radius R there adds the
region between the corner and the quarter circle, area (1 - π/4) R², whose centroid sits
c = R (10 - 3π)/(12 - 3π) out from the bar's surface; by Pappus's theorem the solid of
revolution adds 2π (a + c) (1 - π/4) R² — an exact reference independent of OCC.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

gmsh = pytest.importorskip("gmsh")

from geometry.solid_model import Boss, _fillet, _fillets, _junctions  # noqa: E402

A, R_BOSS, W, H, R = 6.0, 15.0, 20.0, 30.0, 2.0


@pytest.fixture
def bar_on_boss():
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    occ = gmsh.model.occ
    boss = occ.addCylinder(0, 0, -W / 2, 0, 0, W, R_BOSS)
    bar = occ.addCylinder(0, 0, W / 2 - 1.0, 0, 0, H, A)  # 1 mm into the boss
    out, _ = occ.fuse([(3, boss)], [(3, bar)])
    occ.synchronize()
    bo = Boss("bar", np.zeros(3), np.array([0.0, 0.0, 1.0]), W, R_BOSS, 0.0)
    yield out[0][1], bo
    gmsh.finalize()


def test_the_junction_is_the_bar_circle_only(bar_on_boss):
    v, bo = bar_on_boss
    curves = _junctions(v, [bo])
    assert curves, "the bar's circle on the boss's end face is a junction"
    for c in curves:  # every junction point on the circle of radius a in the end plane
        lo, hi = gmsh.model.getParametrizationBounds(1, c)
        X = np.asarray(gmsh.model.getValue(1, c, np.linspace(lo[0], hi[0], 9))).reshape(-1, 3)
        assert np.allclose(np.hypot(X[:, 0], X[:, 1]), A, atol=1e-9)
        assert np.allclose(X[:, 2], W / 2, atol=1e-9)


def test_fillet_adds_the_pappus_volume(bar_on_boss):
    v, bo = bar_on_boss
    occ = gmsh.model.occ
    v0 = occ.getMass(3, v)
    v1, ok = _fillet(v, [bo], R)
    assert ok
    # OCC's volume integration of the blended solid is accurate to ~1e-9 relative
    assert occ.getMass(3, v1) - v0 == pytest.approx(_pappus(R), rel=1e-6)
    assert len(occ.getEntities(3)) == 1  # the copy and the input are gone


def _pappus(r: float) -> float:
    c = r * (10 - 3 * math.pi) / (12 - 3 * math.pi)
    return 2 * math.pi * (A + c) * (1 - math.pi / 4) * r * r


def test_a_fillet_wider_than_the_face_falls_back_to_half_its_radius(bar_on_boss):
    v, bo = bar_on_boss
    occ = gmsh.model.occ
    v0 = occ.getMass(3, v)
    # 9.5 mm does not fit on the 15 - 6 = 9 mm of end face around the bar; 4.75 does
    v1, got = _fillets(v, [bo], 9.5)
    assert got == [4.75]
    assert occ.getMass(3, v1) - v0 == pytest.approx(_pappus(4.75), rel=1e-6)


def test_a_blend_that_cannot_be_made_leaves_the_body_as_it_was(bar_on_boss):
    v, bo = bar_on_boss
    occ = gmsh.model.occ
    v0 = occ.getMass(3, v)
    v1, got = _fillets(v, [bo], 20.0)  # neither 20 nor 10 fits on 9 mm
    assert got == [0.0]
    assert v1 == v and occ.getMass(3, v) == pytest.approx(v0, rel=1e-12)
    assert len(occ.getEntities(3)) == 1  # no copy or broken blend left in the model
