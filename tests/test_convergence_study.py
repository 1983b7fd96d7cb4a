"""fem/convergence.py: Richardson extrapolation against functions with a known limit and
order, the peak classification, and a real study of the TET10 cantilever against beam
theory."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from fem.convergence import classify_peak, main, richardson

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("p", [1.0, 2.0, 3.7])
def test_richardson_recovers_limit_and_order_with_uneven_ratios(p):
    h = np.array([2.3, 1.4, 1.0])  # refinement ratios 1.64 and 1.4: not constant
    k = 5.0 + 0.7 * h**p
    r = richardson(h, k)
    assert r["order"] == pytest.approx(p, rel=1e-8)
    assert r["limit"] == pytest.approx(5.0, rel=1e-10)
    assert r["C"] == pytest.approx(0.7, rel=1e-8)


def test_richardson_refuses_a_pre_asymptotic_sequence():
    with pytest.raises(ValueError, match="asymptotic"):
        richardson(np.array([2.0, 1.5, 1.0]), np.array([1.0, 1.1, 1.3]))  # growing changes
    # changes that barely fall (ATHENA-1's levels 1, 0.84, 0.71 of 2026-12-19: 3.0 then
    # 2.7 N/mm) fit p = 0.31: below any rate a stiffness converges at, so no estimate
    h = np.array([1.0, 0.84, 0.71])
    with pytest.raises(ValueError, match=r"order 0\.3"):
        richardson(h, 900.0 + 50.0 * h**0.31)


def test_peak_classification():
    # a converging peak (changes shrink geometrically) and a corner singularity
    # (σ ∝ h^-0.45 at a re-entrant corner: grows at every refinement by a steady factor)
    h = np.array([4.0, 2.0, 1.0])
    assert classify_peak(list(100 + h**2)) == "converging"
    assert classify_peak(list(100 * h**-0.45)) == "grows with refinement"
    # uneven steps (a small one, then a large one): the rate per log h decides, not the raw
    # change; the same two fields at h = 1, 0.95, 0.7
    h = np.array([1.0, 0.95, 0.7])
    assert classify_peak(list(100 * h**-0.45), list(h)) == "grows with refinement"
    assert classify_peak(list(100 + 2 * h**2), list(h)) == "converging"
    # a peak that creeps up ~1 % per level at a rate (slope -0.1) no corner has is bounded;
    # the same rate with a 3.6 % last step is not decided
    h2 = np.array([1.0, 0.95, 0.85])
    assert classify_peak(list(100 * h2**-0.1), list(h2)) == "converging"
    assert classify_peak(list(100 * h**-0.1), list(h)) == "unclear"
    with pytest.raises(ValueError, match="coarse to fine"):
        classify_peak([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])


def test_cantilever_study_converges_to_beam_theory(tmp_path, capsys):
    src = ROOT / "cases" / "verification"
    for f in ("cantilever.yaml", "cantilever.geo"):
        shutil.copy(src / f, tmp_path / f)
    case = tmp_path / "cantilever.yaml"
    out = tmp_path / "study"
    # 4 mm and finer: at 6 mm the 10 mm block is two elements across and gmsh does not
    # scale the mesh with the parameter any more (not a member of the similar family)
    args = [str(case), "--param", "mesh.size", "--values", "4", "2.8", "2", "--out", str(out)]
    assert main(args) == 0
    res = json.loads((out / "results.json").read_text())
    K = [lv["K_N_per_mm"] for lv in res["levels"]]
    assert K[0] > K[1] > K[2]  # TET10 converges from the stiff side
    r = res["richardson"]
    # energy converges at twice the displacement order: TET10 compliance ~ h^4 asymptotically
    assert 2.5 < r["order"] < 5.0
    # Timoshenko beam (cantilever.yaml): δ = 0.191933 mm at 100 N; the clamped root also
    # stops the Poisson contraction, which the case file bounds at ~1.5 % stiffer
    assert r["limit"] == pytest.approx(100 / 0.191933, rel=0.015)
    assert r["error_by_level"][-1] < r["error_by_level"][0]
    assert (out / "convergence.png").stat().st_size > 10_000
    # one part, no joint: its share of the budget is the whole tip displacement along the
    # load at every level, so its change at the last refinement is the change of F/K
    ((name, change),) = res["compliance_change_mm"].items()
    assert name == "part beam"
    # (each level's budget closes on its δ to < 1e-6, asserted below: so the change to 2e-6 δ)
    assert change == pytest.approx(100 / K[2] - 100 / K[1], abs=2e-6 * 100 / K[2])
