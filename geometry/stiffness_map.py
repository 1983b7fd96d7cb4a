"""Tip stiffness over the workspace: the 6×6 tip stiffness at every pose of a tip grid.

For each grid point the instrument pose (ψ, θ, l_ins) follows from the tip position
(eq. 5 inverted, :func:`geometry.kinematics.pose_from_tip`); points outside the
workspace (inverse kinematics out of the joint limits, §4) are counted but not
solved.  At each reachable pose the structural model of the case (beam fidelity by
default: milliseconds a pose) is built and solved for six unit loads at the tip on one
factorisation (:mod:`fem.solve.compliance`), without stress recovery; every solve
passes the residual and equilibrium self-checks.  A pose whose model cannot be built
or solved is kept with its error, never dropped.

Per pose the map gives the stiffness along the instrument axis 1/(aᵀC a), the paper's
K = |F|/|δ| of a force along it (gravity excluded), the two lateral stiffnesses (the
horizontal normal to the axis, and the one normal to both), the principal translational
stiffnesses, and the eigenvalues of the 6×6 stiffness scaled by the model size.

``python -m geometry.stiffness_map CASE.yaml [CASE2.yaml] [--step MM] [--out DIR]
[--scheduler ADDRESS] [--workers N]`` writes ``stiffness_map.csv``, ``stiffness_map.json``
and the pictures; the poses run in batches on Dask (:mod:`fem.parallel`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fem import casefile
from fem.errors import InputError

COLUMNS = (
    "x_mm",
    "y_mm",
    "z_mm",
    "psi_deg",
    "theta_deg",
    "l_ins_mm",
    "status",
    "K_axis_N_per_mm",
    "K_force_over_displacement_N_per_mm",
    "K_lateral_1_N_per_mm",
    "K_lateral_2_N_per_mm",
    "K_principal_1_N_per_mm",
    "K_principal_2_N_per_mm",
    "K_principal_3_N_per_mm",
    *(f"eig_{i}_N_per_mm" for i in range(1, 7)),
    "dofs",
    "error",
)
"""One row per grid point that is inside the workspace (status ``ok`` or ``error``)."""

MAP_DEFAULTS = {"structure.fidelity": "beam", "structure.solver.method": "auto"}
"""What a map changes in the case unless told otherwise: beam models (fast), and the
solver picked by size (SuperLU below 20,000 unknowns; the case's pardiso is for solids)."""

BATCH = 20  # poses per Dask task: a task costs ~1 ms of scheduling, a beam pose ~40 ms


@dataclass(frozen=True)
class MapGrid:
    """Tip grid of a map (mm): ranges ``(2,)`` per axis and the spacing."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float]
    step: float

    def axes(self) -> list[np.ndarray]:
        return [
            np.arange(lo, hi + 1e-9 * self.step, self.step) for lo, hi in (self.x, self.y, self.z)
        ]

    def points(self) -> np.ndarray:
        """``(n, 3)`` every grid point, x fastest."""
        ax = self.axes()
        Z, Y, X = np.meshgrid(ax[2], ax[1], ax[0], indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])


def map_grid(case, step: float | None = None) -> MapGrid:
    """The case's §4 grid box at ``step`` (default: the case's ``workspace.grid`` box at 10×
    its step, at least 20 mm: the 2 mm scan grid would be 10⁷ poses)."""
    g = case.grid
    s = step if step is not None else max(20.0, 10 * g.step)
    if not s > 0:
        raise InputError(f"map step {s} must be > 0 mm", fix="e.g. --step 25")
    return MapGrid(tuple(g.x), tuple(g.y), tuple(g.z), float(s))


# --- one pose -------------------------------------------------------------------------


_BASE: dict[tuple, Any] = {}  # per process: the validated case of (path, overrides)


def _base_case(path: str, values: tuple[tuple[str, Any], ...]):
    """The validated robot case with ``values`` set, cached per process (a Dask worker
    validates it once, not once a pose)."""
    key = (path, values)
    if key not in _BASE:
        from geometry.athena_case import case_from_data

        data, lines = casefile.read(Path(path))
        for k, v in values:
            casefile.set_value(data, k, v, lines, f"map: {k}={v!r}")
        _BASE[key] = case_from_data(data, Path(path), lines)
    return _BASE[key]


def pose_row(base, tip: np.ndarray) -> dict[str, Any]:
    """The map row of one reachable tip ``(3,)`` mm of the robot case ``base``."""
    from fem.api import tip_unit_loads
    from fem.case.build import build_model
    from fem.case.generated import plain_case_data
    from fem.case.schema import parse
    from fem.output.results import tip_stiffness_entry
    from fem.solve.analysis import analyse
    from geometry.athena_case import Pose
    from geometry.kinematics import pose_from_tip
    from geometry.structure import generated_case

    psi, theta, l_ins = (float(v[0]) for v in pose_from_tip(tip))
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(
        x_mm=float(tip[0]),
        y_mm=float(tip[1]),
        z_mm=float(tip[2]),
        psi_deg=math.degrees(psi),
        theta_deg=math.degrees(theta),
        l_ins_mm=l_ins,
        error="",
    )
    try:
        case = dataclasses.replace(base, pose=Pose(psi, theta, base.pose.phi, l_ins))
        try:
            gen = generated_case(case)
        except ValueError as exc:  # a layout the geometry refuses at this pose
            raise InputError(f"the structural model cannot be built: {exc}") from None
        plain = plain_case_data(gen)
        # gravity moves the tip but does not change its stiffness (linear): left out
        plain["loads"] = [ld for ld in plain["loads"] if ld["type"] != "gravity"]
        spec = parse(plain, base.path, {})
        model = build_model(spec, base.path, {}, mesh=gen.mesh)
        # the solve of a run without its stresses and reports (the same numbers as
        # fem.api's run at this pose: tests/test_stiffness_map.py)
        sol = analyse(
            model,
            spec.solver.method,
            None,
            spec.solver.rtol,
            unit_loads=tip_unit_loads(model, spec),
            recover_stresses=False,
        )
        t = tip_stiffness_entry(model, sol, spec.output.tip).get("tip_stiffness")
    except Exception as exc:  # recorded, never raised: one bad pose must not stop a map
        row.update(status="error", error=f"{exc.__class__.__name__}: {exc}")
        return row
    if t is None:
        row.update(status="error", error="the model has no 6-DOF tip")
        return row
    row.update(
        status="ok",
        K_axis_N_per_mm=t["along_load_N_per_mm"],
        K_force_over_displacement_N_per_mm=t["force_over_displacement_N_per_mm"],
        K_lateral_1_N_per_mm=t["lateral_N_per_mm"][0],
        K_lateral_2_N_per_mm=t["lateral_N_per_mm"][1],
        dofs=int(sol.dofmap.n_dofs),
    )
    for i, v in enumerate(t["principal_translational_N_per_mm"], 1):
        row[f"K_principal_{i}_N_per_mm"] = v
    for i, v in enumerate(t.get("scaled_eigenvalues_N_per_mm") or [], 1):
        row[f"eig_{i}_N_per_mm"] = v
    return row


def pose_rows(path: str, values: tuple[tuple[str, Any], ...], tips: np.ndarray) -> list[dict]:
    """Rows of a batch of tips ``(k, 3)`` (the Dask task of a map)."""
    try:
        base = _base_case(path, values)
    except InputError as exc:  # the case itself is bad: every row says so
        rows = []
        for t in np.atleast_2d(tips):
            r = dict.fromkeys(COLUMNS)
            r.update(x_mm=float(t[0]), y_mm=float(t[1]), z_mm=float(t[2]), status="error")
            r["error"] = f"InputError: {exc}"
            rows.append(r)
        return rows
    return [pose_row(base, t) for t in np.atleast_2d(tips)]


# --- the map --------------------------------------------------------------------------


@dataclass(frozen=True)
class StiffnessMap:
    """A map: its grid, the rows of the reachable points, and the count of the others."""

    case: str
    architecture: str
    grid: MapGrid
    rows: list[dict[str, Any]]
    unreachable: int
    values: dict[str, Any]
    seconds: float
    workers: int

    def column(self, name: str) -> np.ndarray:
        """``(n_rows,)`` floats (NaN where a pose failed)."""
        return np.array([np.nan if r[name] is None else r[name] for r in self.rows], float)

    @property
    def ok(self) -> np.ndarray:
        return np.array([r["status"] == "ok" for r in self.rows], bool)

    def summary(self) -> dict[str, Any]:
        ok = self.ok
        out: dict[str, Any] = {
            "case": self.case,
            "architecture": self.architecture,
            "grid": dataclasses.asdict(self.grid),
            "grid_points": int(len(self.rows) + self.unreachable),
            "poses": len(self.rows),
            "poses_ok": int(ok.sum()),
            "poses_failed": int((~ok).sum()),
            "outside_workspace": self.unreachable,
            "values": self.values,
            "seconds": round(self.seconds, 3),
            "workers": self.workers,
        }
        for name in (
            "K_axis_N_per_mm",
            "K_force_over_displacement_N_per_mm",
            "K_lateral_1_N_per_mm",
            "K_lateral_2_N_per_mm",
            "K_principal_1_N_per_mm",
        ):
            v = self.column(name)[ok]
            if v.size:
                i_min = int(np.argmin(v))
                r = [row for row, k in zip(self.rows, ok, strict=True) if k][i_min]
                out[name] = {
                    "min": float(v.min()),
                    "median": float(np.median(v)),
                    "max": float(v.max()),
                    "softest_at_mm": [r["x_mm"], r["y_mm"], r["z_mm"]],
                }
        errors = sorted({r["error"] for r in self.rows if r["status"] != "ok"})
        out["errors"] = errors[:20]
        return out


def reachable_tips(case, grid: MapGrid) -> tuple[np.ndarray, int]:
    """``(n, 3)`` grid tips inside the workspace (§4's joint limits), and how many are not."""
    from geometry.kinematics import valid_tips

    pts = grid.points()
    ok = valid_tips(case.params, pts)
    return pts[ok], int((~ok).sum())


def stiffness_map(
    path: str | Path,
    step: float | None = None,
    values: Mapping[str, Any] | None = None,
    tips: np.ndarray | None = None,
    client=None,
    progress: bool = True,
    batch: int = BATCH,
) -> StiffnessMap:
    """The stiffness map of the robot case at ``path``.

    Args:
        step: grid spacing, mm (default :func:`map_grid`).
        values: ``{dotted path: value}`` set in the case first (after MAP_DEFAULTS).
        tips: ``(n, 3)`` tips to use instead of the grid (mm); unreachable ones are counted.
        client: a ``dask.distributed.Client`` (None: run serially in this process).
        progress: a progress line with the ETA on stderr.
    """
    import time

    from fem.parallel import map_batches
    from geometry.kinematics import valid_tips

    path = str(Path(path).resolve())
    vals = {**MAP_DEFAULTS, **(values or {})}
    frozen = tuple(sorted(vals.items()))
    base = _base_case(path, frozen)
    grid = map_grid(base, step)
    if tips is None:
        pts, unreachable = reachable_tips(base, grid)
    else:
        tips = np.atleast_2d(np.asarray(tips, float))
        ok = valid_tips(base.params, tips)
        pts, unreachable = tips[ok], int((~ok).sum())
    t0 = time.perf_counter()
    batches = [pts[i : i + batch] for i in range(0, len(pts), batch)]
    rows: list[dict] = []
    label = f"stiffness map {base.name}"
    for out in map_batches(
        pose_rows,
        [(path, frozen, b) for b in batches],
        client,
        progress,
        label,
        [len(b) for b in batches],
    ):
        rows.extend(out)
    workers = 1 if client is None else len(client.scheduler_info().get("workers", {}))
    return StiffnessMap(
        base.name,
        base.architecture,
        grid,
        rows,
        unreachable,
        vals,
        time.perf_counter() - t0,
        workers,
    )


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    """Rows as CSV (floats with 10 significant digits; empty cells for None)."""
    import csv

    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow(
                [
                    ""
                    if r.get(c) is None
                    else (f"{r[c]:.10g}" if isinstance(r[c], float) else r[c])
                    for c in columns
                ]
            )
