"""Stiffness maps over the workspace (issue 10, items 5 and 7).

References:
- A map point is the structural model of the case at that pose: it must equal a single
  run of the case at the same pose (fem.api), to rounding.
- The inverse kinematics decides what is outside the workspace (§4's joint limits):
  those grid points are counted, not solved.
- A pose whose structural model cannot be built stays in the map with its error.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from fem import api
from geometry import stiffness_map as sm
from geometry.kinematics import tip_from_pose

ROOT = Path(__file__).resolve().parents[1]
ATHENA1 = ROOT / "cases/athena1.yaml"
ATHENA2 = ROOT / "cases/athena2.yaml"
# at this tip the five-bar cannot reach the instrument axis (3.4° from its base axis,
# outside its [5°, 95°] range), although the joint limits of §4 allow it
FIVE_BAR_OUT = [0.0, 100.0, -150.0]


def single_run(case: Path, row: dict) -> dict:
    return (
        api.load(case)
        .with_values(
            {
                **sm.MAP_DEFAULTS,
                "pose.psi": row["psi_deg"],
                "pose.theta": row["theta_deg"],
                "pose.l_ins": row["l_ins_mm"],
            }
        )
        .run(stresses=False)
        .results
    )


@pytest.mark.parametrize("case", [ATHENA1, ATHENA2], ids=["athena1", "athena2"])
def test_a_map_point_equals_a_single_run_at_that_pose(case):
    tips = tip_from_pose(np.radians([170.0, 200.0]), np.radians([25.0, 35.0]), [180.0, 220.0])
    m = sm.stiffness_map(case, tips=tips, progress=False)
    assert [r["status"] for r in m.rows] == ["ok", "ok"], [r["error"] for r in m.rows]
    for row in m.rows:
        t = single_run(case, row)["tip_stiffness"]
        assert row["K_axis_N_per_mm"] == pytest.approx(t["along_load_N_per_mm"], rel=1e-9)
        assert row["K_force_over_displacement_N_per_mm"] == pytest.approx(
            t["force_over_displacement_N_per_mm"], rel=1e-9
        )
        assert [row["K_lateral_1_N_per_mm"], row["K_lateral_2_N_per_mm"]] == pytest.approx(
            t["lateral_N_per_mm"], rel=1e-9
        )
        eig = [row[f"eig_{i}_N_per_mm"] for i in range(1, 7)]
        # the map solves with SuperLU (picked by size), the single run with the case's
        # PARDISO: two backward-stable solvers on a compliance whose scaled eigenvalues
        # span 1.4e4, so they agree to cond × their residuals, not to round-off
        # (measured 3.3e-9 with numpy 2.4.6, scipy 1.17.1, MKL 2026.2)
        assert eig == pytest.approx(t["scaled_eigenvalues_N_per_mm"], rel=1e-8)
        # the map's axis is the instrument's: the case's tip force acts along it, from the
        # tip towards the RCM (eq. 5: E = −l_ins u)
        u = -np.array([row["x_mm"], row["y_mm"], row["z_mm"]]) / row["l_ins_mm"]
        np.testing.assert_allclose(t["direction"], u, atol=1e-12)


def test_outside_poses_are_counted_and_failed_models_are_marked():
    tips = np.array([[100.0, 0.0, -200.0], FIVE_BAR_OUT, [0.0, 0.0, -900.0], [250.0, 0, -10]])
    m = sm.stiffness_map(ATHENA1, tips=tips, progress=False)
    assert m.unreachable == 2  # 900 mm deep and 10 mm below the RCM: out of the limits
    status = {tuple(r[k] for k in ("x_mm", "y_mm", "z_mm")): r for r in m.rows}
    ok, bad = status[(100.0, 0.0, -200.0)], status[tuple(FIVE_BAR_OUT)]
    assert ok["status"] == "ok" and ok["K_axis_N_per_mm"] > 0
    assert bad["status"] == "error" and "five-bar cannot reach" in bad["error"]
    assert bad["K_axis_N_per_mm"] is None
    s = m.summary()
    assert (s["poses_ok"], s["poses_failed"], s["outside_workspace"]) == (1, 1, 2)
    assert s["grid_points"] == 4


def test_map_folder_has_the_table_and_the_pictures(tmp_path):
    rc = sm.main(
        [str(ATHENA1), "--step", "60", "--serial", "--quiet", "--out", str(tmp_path / "m")]
    )
    assert rc == 0
    out = tmp_path / "m"
    with (out / "athena1_stiffness_map.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows and set(sm.COLUMNS) == set(rows[0])
    # every row is a grid point of the case's box at the step
    g = sm.map_grid(
        sm._base_case(str(ATHENA1.resolve()), tuple(sorted(sm.MAP_DEFAULTS.items()))), 60
    )
    for r in rows:
        i = (float(r["x_mm"]) - g.x[0]) / 60
        assert math.isclose(i, round(i), abs_tol=1e-9)
    for name in ("athena1_stiffness_slices.png", "athena1_stiffness_cloud.png"):
        assert (out / name).stat().st_size > 20_000
    assert not list(tmp_path.glob(".stiffness-map-*"))  # the temporary folder is gone


def test_bad_case_value_exits_2_and_writes_nothing(tmp_path):
    rc = sm.main(
        [
            str(ATHENA1),
            "--serial",
            "--set",
            "structure.bodies.l1.section.wal=2",
            "--out",
            str(tmp_path / "m"),
        ]
    )
    assert rc == 2 and not (tmp_path / "m").exists()
