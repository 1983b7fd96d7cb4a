"""Reactions per support, principal stresses, shell faces and beam section forces.

References: the tensor's own eigen-decomposition, the statics of the L-frame
(cases/verification/frame.yaml: member 1 along x, a = 400, member 2 along y, b = 300,
100 N down at the free corner), and Navier's simply supported plate (Timoshenko &
Woinowsky-Krieger, Table 8, ν = 0.3: M_x = M_y = 0.0479 q a² at the centre).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fem.elements.invariants import principal_of_axial_shear, principal_stresses, von_mises
from fem.elements.sections import tube
from fem.run import run

CASES = Path(__file__).resolve().parents[1] / "cases" / "verification"


def test_principal_stresses_are_the_eigenvalues_of_a_rotated_tensor():
    rng = np.random.default_rng(7)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    sigma = Q @ np.diag([3.0, 1.0, -2.0]) @ Q.T
    assert principal_stresses(sigma) == pytest.approx([3.0, 1.0, -2.0], abs=1e-12)
    # a beam fibre: σ and τ on Mohr's circle, the same as the 3-D tensor [[σ τ 0][τ 0 0][0 0 0]]
    s1, s3 = principal_of_axial_shear(np.array(40.0), np.array(30.0))
    full = principal_stresses(np.array([[40.0, 30.0, 0], [30.0, 0, 0], [0, 0, 0]]))
    assert (float(s1), float(s3)) == pytest.approx((full[0], full[2]), abs=1e-12)
    assert von_mises(np.diag([3.0, 1.0, -2.0])) == pytest.approx(np.sqrt(19.0))


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    return run(CASES / "frame.yaml", tmp_path_factory.mktemp("frame"), images=False, quiet=True)


def test_reaction_of_each_support_is_the_statics_of_the_frame(frame):
    # the base carries the 100 N and the moment of the corner load about the origin:
    # M = -(r × F) with r = (400, 300, 0), F = (0, 0, -100)
    r, F = np.array([400.0, 300.0, 0.0]), np.array([0.0, 0.0, -100.0])
    expected = np.concatenate([-F, -np.cross(r, F)])
    got = np.array(frame["reaction_by_support"]["base"])
    assert got == pytest.approx(expected, abs=1e-6 * 40000)
    assert got[:3] == pytest.approx(frame["reaction_sum_N"], abs=1e-9)


def test_beam_section_forces_are_the_frames_shear_torsion_and_moments(frame):
    f = frame["beam_section_force_range_by_part"]["frame"]
    amax = {k: max(abs(v[0]), abs(v[1])) for k, v in f.items()}
    P, a, b = 100.0, 400.0, 300.0
    assert amax["N"] == pytest.approx(0.0, abs=1e-6)
    assert max(amax["Vy"], amax["Vz"]) == pytest.approx(P, rel=1e-9)
    assert amax["T"] == pytest.approx(P * b, rel=1e-9)  # member 1 twisted by member 2
    assert max(amax["My"], amax["Mz"]) == pytest.approx(P * a, rel=1e-9)  # at the base


def test_beam_principal_stress_at_the_base_of_the_frame(frame):
    # member 1 at the base: bending σ = P a r / I, shear bound τ = T r / J + f V / A
    s = tube(20.0, 2.0)
    P, a, b = 100.0, 400.0, 300.0
    sigma = P * a * s.outer_radius / s.Iy
    tau = P * b * s.torsion_radius / s.J + s.shear_factor_y * P / s.A
    s1 = sigma / 2 + np.hypot(sigma / 2, tau)
    hi, lo = frame["principal_stress_range_by_part_MPa"]["frame"]
    assert hi == pytest.approx(s1, rel=1e-9)
    assert lo == pytest.approx(-s1, rel=1e-9)  # the opposite fibre, same shear


def test_plate_faces_and_principal_stress_against_navier(tmp_path):
    res = run(CASES / "plate.yaml", tmp_path / "plate", images=False, quiet=True)
    faces = res["shell_von_mises_by_face_MPa"]["plate"]
    # pure bending of a flat plate: the faces mirror each other, the mid-surface is free
    assert faces["bottom"] == pytest.approx(faces["top"], rel=1e-9)
    assert faces["mid"] < 1e-9 * faces["top"]
    assert max(faces.values()) == pytest.approx(res["von_mises_peak_MPa"], rel=1e-12)
    q, a, t = 0.01, 100.0, 1.0
    sigma_centre = 6 * 0.0479 * q * a**2 / t**2  # 28.74 MPa
    # 20 x 20 DKT elements: the centroid nearest the centre is 1.8 mm off it, where the
    # moment is within 0.2 % of its peak; 1.5 % covers that and the table's 3 digits
    hi, lo = res["principal_stress_range_by_part_MPa"]["plate"]
    assert hi == pytest.approx(sigma_centre, rel=0.015)
    assert lo == pytest.approx(-sigma_centre, rel=0.015)
