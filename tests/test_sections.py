"""Section library against textbook and catalogue values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fem.elements import sections
from fem.elements.sections import section_from_spec
from fem.errors import InputError

# Closed-form identities evaluated in floating point agree to round-off.
EXACT = 1e-12


def test_circle_exact() -> None:
    d = 12.0
    s = sections.circle(d)
    assert s.A == pytest.approx(math.pi * d**2 / 4, rel=EXACT)
    assert s.Iy == pytest.approx(math.pi * d**4 / 64, rel=EXACT)
    assert s.Iz == s.Iy
    assert s.J == pytest.approx(math.pi * d**4 / 32, rel=EXACT)
    # Cowper (1966) Table 1: k = 6(1+nu)/(7+6nu) = 0.8864 for nu = 0.3.
    assert s.Avy / s.A == pytest.approx(6 * 1.3 / 8.8, rel=EXACT)
    assert s.torsion_radius == s.outer_radius == d / 2
    assert s.shear_factor_y == pytest.approx(4 / 3, rel=EXACT)
    assert np.allclose(np.hypot(*s.fibres.T), d / 2)


def test_tube_exact_and_cowper_limits() -> None:
    D, t = 20.0, 2.0
    d = D - 2 * t
    s = sections.tube(D, t)
    assert s.A == pytest.approx(math.pi * (D**2 - d**2) / 4, rel=EXACT)
    assert s.Iy == pytest.approx(math.pi * (D**4 - d**4) / 64, rel=EXACT)
    assert s.J == pytest.approx(math.pi * (D**4 - d**4) / 32, rel=EXACT)
    # Jourawski at the neutral axis of a tube, in the form 4/3 (D²+Dd+d²)/(D²+d²)
    # (independent of the Q A/(I b) the code evaluates).
    assert s.shear_factor_z == pytest.approx(4 / 3 * (D**2 + D * d + d**2) / (D**2 + d**2))
    # Cowper's tube formula tends to the circle as d -> 0 and to the thin-walled
    # value 2(1+nu)/(4+3nu) as t -> 0; the residual is O(m²) resp. O(t/D), so 1e-3
    # with t/D = 1e-5 and d/D = 1e-3.
    nu = 0.3
    assert sections.tube(D, D / 2 * (1 - 1e-3)).Avy / sections.tube(
        D, D / 2 * (1 - 1e-3)
    ).A == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=1e-3)
    thin = sections.tube(D, 1e-5 * D)
    assert thin.Avz / thin.A == pytest.approx(2 * (1 + nu) / (4 + 3 * nu), rel=1e-3)
    # Thin tube: tau_max = 2 V / A.
    assert thin.shear_factor_y == pytest.approx(2.0, rel=1e-3)


def test_rectangle_convention_and_cowper() -> None:
    s = sections.rectangle(width=10.0, height=30.0, nu=0.25)
    assert s.A == 300.0
    # width along y, height along z: Iy = w h³/12 is the stiff axis.
    assert s.Iy == pytest.approx(10 * 30**3 / 12, rel=EXACT)
    assert s.Iz == pytest.approx(30 * 10**3 / 12, rel=EXACT)
    assert s.Avz / s.A == pytest.approx(10 * 1.25 / (12 + 11 * 0.25), rel=EXACT)
    assert s.shear_factor_z == 1.5
    assert {tuple(p) for p in s.fibres} == {(5, 15), (-5, 15), (-5, -15), (5, -15)}


@pytest.mark.parametrize(
    ("ratio", "beta", "alpha"),
    # Roark 7th ed. Table 10.7 / Timoshenko & Goodier §109: J = beta b t³,
    # tau_max = T / (alpha b t²), three significant digits.
    [(1.0, 0.141, 0.208), (2.0, 0.229, 0.246), (4.0, 0.281, 0.282), (10.0, 0.312, 0.312)],
)
def test_rectangle_torsion_against_table(ratio: float, beta: float, alpha: float) -> None:
    t = 4.0
    b = ratio * t
    s = sections.rectangle(width=t, height=b)
    # The tabulated coefficients are rounded to 3 digits: up to 0.5e-3 / 0.141 = 0.4 %.
    assert s.J == pytest.approx(beta * b * t**3, rel=4e-3)
    tau = 1.0 * s.torsion_radius / s.J  # tau_max per unit torque from the section
    assert tau == pytest.approx(1.0 / (alpha * b * t**2), rel=4e-3)
    # Orientation of the long side must not matter for torsion.
    assert sections.rectangle(width=b, height=t).J == pytest.approx(s.J, rel=EXACT)


def test_rectangle_torsion_thin_strip_limit() -> None:
    # b >> t: J -> b t³/3 (1 - 0.630 t/b), tau -> T t/J (Roark). 0.630 is
    # (192/pi⁵) sum 1/n⁵ to 3 digits; times t/b = 1e-3 that rounding is < 1e-6.
    j, r = sections.rectangle_torsion(1000.0, 1.0)
    assert j == pytest.approx(1000 / 3 * (1 - 0.630 / 1000), rel=1e-6)
    assert r == pytest.approx(1.0, rel=1e-12)


def test_hollow_rectangle_hand_values() -> None:
    w, h, t = 40.0, 60.0, 3.0
    s = sections.hollow_rectangle(w, h, t)
    assert s.A == pytest.approx(40 * 60 - 34 * 54, rel=EXACT)
    assert s.Iy == pytest.approx((40 * 60**3 - 34 * 54**3) / 12, rel=EXACT)
    assert s.Iz == pytest.approx((60 * 40**3 - 54 * 34**3) / 12, rel=EXACT)
    # Bredt on the mid-line 37 x 57: J = 4 Am² t / perimeter, tau = T / (2 Am t).
    am = 37 * 57
    assert s.J == pytest.approx(4 * am**2 * t / (2 * (37 + 57)), rel=EXACT)
    assert s.torsion_radius / s.J == pytest.approx(1 / (2 * am * t), rel=EXACT)
    # Shear along z: tau = V Q / (Iy 2t) with Q of the upper half about y.
    q = 40 * 30 * 15 - 34 * 27 * 13.5
    assert s.shear_factor_z == pytest.approx(q * s.A / (s.Iy * 2 * t), rel=EXACT)


def _rounded_outline(b: float, h: float, r: float, n: int = 20000) -> np.ndarray:
    """``(m, 2)`` counter-clockwise polygon of a b x h rectangle with corners of radius r."""
    t = np.linspace(0.0, np.pi / 2, n // 4)
    pts = []
    for k, (sy, sz) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        a = t + k * np.pi / 2
        pts.append(
            np.column_stack([sy * (b / 2 - r) + r * np.cos(a), sz * (h / 2 - r) + r * np.sin(a)])
        )
    return np.vstack(pts)


def _polygon_moments(P: np.ndarray, above: bool = False) -> tuple[float, float, float, float]:
    """(A, ∫z² dA, ∫y² dA, ∫z dA) of polygon P by Green's theorem; ``above``: z >= 0 only."""
    if above:  # clip to z >= 0 (the outline is convex): keep points above, add the cut chord
        P = P[P[:, 1] >= 0.0]
        P = np.vstack([P, [[P[-1, 0], 0.0], [P[0, 0], 0.0]]])
    y, z = P.T
    y1, z1 = np.roll(y, -1), np.roll(z, -1)
    c = y * z1 - y1 * z
    return (
        0.5 * c.sum(),
        (c * (z * z + z * z1 + z1 * z1)).sum() / 12.0,
        (c * (y * y + y * y1 + y1 * y1)).sum() / 12.0,
        (c * (z + z1)).sum() / 6.0,
    )


def test_hollow_rectangle_with_rounded_corners_against_polygon_integration() -> None:
    # Reference: the outline traced as a 20000-gon and integrated by Green's theorem; the
    # polygon misses (1/2) r² dθ³/12 per segment, a relative error below 1e-7 here.
    w, h, t, r = 30.0, 20.0, 3.0, 6.0
    s = sections.hollow_rectangle(w, h, t, corner_radius=r)
    outer, inner = _rounded_outline(w, h, r), _rounded_outline(w - 2 * t, h - 2 * t, r - t)
    (ao, iyo, izo, _), (ai, iyi, izi, _) = _polygon_moments(outer), _polygon_moments(inner)
    assert s.A == pytest.approx(ao - ai, rel=1e-6)
    assert s.Iy == pytest.approx(iyo - iyi, rel=1e-6)
    assert s.Iz == pytest.approx(izo - izi, rel=1e-6)
    # first moment of the half above the y axis: the shear-stress factor V Q / (I 2t)
    qo, qi = _polygon_moments(outer, above=True)[3], _polygon_moments(inner, above=True)[3]
    assert s.shear_factor_z == pytest.approx((qo - qi) * s.A / (s.Iy * 2 * t), rel=1e-6)
    # Bredt on the rounded mid-line (radius r - t/2): A_m and perimeter by the polygon
    mid = _rounded_outline(w - t, h - t, r - t / 2)
    am = _polygon_moments(mid)[0]
    perimeter = np.linalg.norm(np.diff(np.vstack([mid, mid[:1]]), axis=0), axis=1).sum()
    assert s.J == pytest.approx(4 * am**2 * t / perimeter, rel=1e-6)
    # stress points on the outline, and as far out as its corners' arcs reach
    assert np.all(np.abs(s.fibres) <= [w / 2 + 1e-12, h / 2 + 1e-12])
    assert np.max(s.fibres @ [1 / w, 1 / h]) == pytest.approx(
        np.max(outer @ [1 / w, 1 / h]), rel=1e-3
    )
    # a sharp corner is the plain box
    s0 = sections.hollow_rectangle(w, h, t, corner_radius=0.0)
    assert s0.A == pytest.approx(w * h - (w - 2 * t) * (h - 2 * t), rel=EXACT)


def test_hollow_rectangle_corner_radius_out_of_range_is_an_input_error() -> None:
    with pytest.raises(InputError, match="corner_radius"):
        sections.hollow_rectangle(30.0, 20.0, 3.0, corner_radius=11.0)


def test_thin_box_cowper_limit_is_two_webs() -> None:
    # Cowper's thin-walled box with vanishing flanges (b -> 0) is the rectangle value.
    nu = 0.3
    k = sections._cowper_thin_box(1e-9, 50.0, 1.0, 1.0, nu)
    assert k == pytest.approx(10 * (1 + nu) / (12 + 11 * nu), rel=1e-9)
    ki = sections._cowper_thin_i(1e-9, 50.0, 1.0, 1.0, nu)
    assert ki == pytest.approx(10 * (1 + nu) / (12 + 11 * nu), rel=1e-9)


def test_i_section_against_ipe100_catalogue() -> None:
    # IPE100 (EN 10365 / ArcelorMittal catalogue): h 100, b 55, tw 4.1, tf 5.7, r 7;
    # A = 10.3 cm², Iy = 171 cm⁴, Iz = 15.92 cm⁴. Our shape has no root fillets,
    # so add the four fillets by hand: area (1 - pi/4) r² each, centroid
    # 0.2234 r from both faces of the corner ((10 - 3 pi)/(12 - 3 pi) r), and
    # their own inertia is negligible (< 0.01 cm⁴).
    h, b, tw, tf, r = 100.0, 55.0, 4.1, 5.7, 7.0
    s = sections.i_section(height=h, width=b, web=tw, flange=tf)
    a_f = (1 - math.pi / 4) * r**2
    e = (10 - 3 * math.pi) / (12 - 3 * math.pi) * r
    z_f, y_f = h / 2 - tf - e, tw / 2 + e
    # Catalogue values are rounded to 3-4 digits: 0.5 % covers rounding and the
    # neglected own inertia of the fillets.
    assert s.A + 4 * a_f == pytest.approx(1030.0, rel=5e-3)
    assert s.Iy + 4 * a_f * z_f**2 == pytest.approx(171.0e4, rel=5e-3)
    assert s.Iz + 4 * a_f * y_f**2 == pytest.approx(15.92e4, rel=5e-3)
    # Without fillets the sharp-cornered shape is 4 % lighter: document, not hide.
    assert s.A == pytest.approx(1030.0, rel=0.05)
    # Exact formulas for the sharp shape.
    assert s.A == pytest.approx(2 * b * tf + (h - 2 * tf) * tw, rel=EXACT)
    assert s.J == pytest.approx((2 * b * tf**3 + (h - 2 * tf) * tw**3) / 3, rel=EXACT)
    assert s.torsion_radius == tf
    # Shear area along the web is of the order of the web area (h tw = 410 mm²).
    assert 0.7 < s.Avz / (h * tw) < 1.0
    assert {tuple(p) for p in s.fibres} == {(27.5, 50), (-27.5, 50), (-27.5, -50), (27.5, -50)}


def test_general_defaults() -> None:
    s = sections.general(A=100.0, Iy=2000.0, Iz=1000.0, J=1500.0, c_y=5.0, c_z=10.0)
    assert math.isinf(s.Avy) and math.isinf(s.Avz)
    assert s.torsion_radius == pytest.approx(math.hypot(5, 10))
    assert s.shear_factor_y == 1.5
    assert s.fibres.shape == (4, 2)
    bare = sections.general(A=100.0, Iy=2000.0, Iz=1000.0, J=1500.0, Avy=50.0)
    assert bare.fibres.shape == (0, 2)
    assert bare.shear_factor_y == 2.0  # mean stress on the shear area, A / Avy


def test_section_is_frozen() -> None:
    s = sections.circle(10.0)
    with pytest.raises(AttributeError):
        s.A = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        s.fibres[0, 0] = 0.0


def test_from_spec_matches_constructors() -> None:
    spec = {"type": "tube", "outer_diameter": 20, "wall": 2}
    assert section_from_spec(spec).J == sections.tube(20, 2).J
    s = section_from_spec(
        {"type": "i_section", "height": 100, "width": 55, "web": 4.1, "flange": 5.7, "nu": 0.33}
    )
    assert s.Avz == sections.i_section(100, 55, 4.1, 5.7, nu=0.33).Avz
    g = section_from_spec({"type": "general", "A": 10, "Iy": 5, "Iz": 6, "J": 7})
    assert g.kind == "general"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"type": "hexagon", "size": 3}, "unknown section type"),
        ({"outer_diameter": 20, "wall": 2}, "unknown section type"),
        ({"type": "tube", "outer_diameter": 20, "wal": 2}, "unknown key"),
        ({"type": "tube", "outer_diameter": 20}, "missing 'wall'"),
        ({"type": "tube", "outer_diameter": 20, "wall": 10}, "not less than the outer radius"),
        ({"type": "tube", "outer_diameter": -20, "wall": 2}, "positive"),
        ({"type": "circle", "diameter": 0}, "positive"),
        ({"type": "circle", "diameter": "ten"}, "must be a number"),
        ({"type": "circle", "diameter": True}, "must be a number"),
        ({"type": "circle", "diameter": float("nan")}, "positive and finite"),
        ({"type": "circle", "diameter": 5, "nu": 0.7}, "Poisson"),
        ({"type": "rectangle", "width": 5}, "missing 'height'"),
        ({"type": "hollow_rectangle", "width": 10, "height": 20, "wall": 5}, "no hole"),
        ({"type": "i_section", "height": 10, "width": 20, "web": 2, "flange": 5}, "no web"),
        ({"type": "i_section", "height": 100, "width": 20, "web": 20, "flange": 5}, "narrower"),
        ({"type": "general", "A": 10, "Iy": 5, "Iz": 6, "J": 7, "c_y": 3}, "both c_y and c_z"),
        ({"type": "general", "A": 10, "Iy": -5, "Iz": 6, "J": 7}, "positive"),
    ],
)
def test_bad_specs_raise_input_error(spec: dict, message: str) -> None:
    with pytest.raises(InputError, match=message) as info:
        section_from_spec(spec, where="cases/a.yaml:7 (parts[0].section)")
    assert "cases/a.yaml:7" in str(info.value)
    assert info.value.fix


def test_non_mapping_spec() -> None:
    with pytest.raises(InputError, match="mapping"):
        section_from_spec(["tube", 20, 2], where="x")  # type: ignore[arg-type]


def test_stiffness_props_keywords() -> None:
    s = sections.hollow_rectangle(20.0, 30.0, 2.0)
    assert s.stiffness_props() == {
        "A": s.A,
        "Iy": s.Iy,
        "Iz": s.Iz,
        "J": s.J,
        "Avy": s.Avy,
        "Avz": s.Avz,
    }
