"""Workspace scan of the paper's §4 and required-volume coverage.

The §4 scan evaluates the inverse kinematics at every tip position of a
regular grid (X in [0, 300], Y in [-500, 500], Z in [-350, 0] mm, 2 mm:
151 x 501 x 176 = 13,314,576 points) and counts the points where every
active joint is real and within its limits.

Speed: a tip is only reachable with 0 < l_ins = |E| < min(l_ins_max, l), a
ball around the RCM.  Per (x, y) column of the grid the z-range inside that
ball is computed analytically, so the inverse kinematics runs on the ~2 M
points of the ball instead of the 13 M of the grid; the ball is enlarged by
a rounding margin so it is a strict superset, and the exact l_ins limit is
still applied by the inverse kinematics.  The count is therefore identical
to the plain evaluation of every grid point (:func:`scan_dense`, tested).

CLI: ``python -m geometry.workspace CASE.yaml [CASE2.yaml] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from geometry.kinematics import Params, condition_number, valid_tips

PAPER_COUNTS = {"athena1": 196_817, "athena2": 241_586}
"""Valid grid points reported in the paper's §4."""
PAPER_RATIO = 1.227
"""ATHENA-2 / ATHENA-1 workspace ratio of the paper's §4 (241,586 / 196,817)."""


@dataclass(frozen=True)
class Grid:
    """Regular tip-position grid, mm: bounds are inclusive, ``step`` the spacing."""

    x: tuple[float, float] = (0.0, 300.0)
    y: tuple[float, float] = (-500.0, 500.0)
    z: tuple[float, float] = (-350.0, 0.0)
    step: float = 2.0

    def axis(self, i: int) -> NDArray[np.float64]:
        """Coordinates along axis i (0 = X, 1 = Y, 2 = Z), ``(n_i,)`` mm."""
        lo, hi = (self.x, self.y, self.z)[i]
        n = int(np.floor((hi - lo) / self.step + 1e-9)) + 1
        return lo + self.step * np.arange(n)

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(self.axis(i).size for i in range(3))  # type: ignore[return-value]

    @property
    def n_points(self) -> int:
        return int(np.prod(self.shape))


@dataclass(frozen=True)
class BoxVolume:
    """Axis-aligned box in the RCM frame, corners ``lo``, ``hi`` (mm)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def contains(self, pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.all((pts >= self.lo) & (pts <= self.hi), axis=1)

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.array(self.lo, float), np.array(self.hi, float)

    def describe(self) -> str:
        return f"box {list(self.lo)} .. {list(self.hi)} mm"


@dataclass(frozen=True)
class CylinderVolume:
    """Cylinder on an axis through the RCM: unit ``axis`` (into the body),
    radius mm, axial ``depth`` range (d0, d1) mm from the RCM."""

    axis: tuple[float, float, float]
    radius: float
    depth: tuple[float, float]

    def contains(self, pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        a = np.asarray(self.axis, float)
        t = pts @ a
        rho2 = np.einsum("ij,ij->i", pts, pts) - t * t
        return (t >= self.depth[0]) & (t <= self.depth[1]) & (rho2 <= self.radius**2)

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        a = np.asarray(self.axis, float)
        ends = np.array([self.depth[0] * a, self.depth[1] * a])
        # A disc of radius r normal to a extends r sqrt(1 - a_i^2) along axis i.
        ext = self.radius * np.sqrt(np.clip(1.0 - a * a, 0.0, None))
        return ends.min(0) - ext, ends.max(0) + ext

    def describe(self) -> str:
        axis = np.round(self.axis, 3).tolist()
        return f"cylinder axis {axis}, r = {self.radius:g} mm, depth {list(self.depth)} mm"


@dataclass(frozen=True)
class ConeVolume:
    """Cone with apex at the RCM: unit ``axis``, ``half_angle`` rad, axial ``depth`` (d0, d1) mm."""

    axis: tuple[float, float, float]
    half_angle: float
    depth: tuple[float, float]

    def contains(self, pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        a = np.asarray(self.axis, float)
        t = pts @ a
        rho2 = np.einsum("ij,ij->i", pts, pts) - t * t
        return (
            (t >= self.depth[0])
            & (t <= self.depth[1])
            & (rho2 <= (np.tan(self.half_angle) * t) ** 2)
        )

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        r = np.tan(self.half_angle) * self.depth[1]
        return CylinderVolume(self.axis, r, (0.0, self.depth[1])).bounds()

    def describe(self) -> str:
        return (
            f"cone axis {np.round(self.axis, 3).tolist()}, "
            f"half angle {np.degrees(self.half_angle):.1f} deg, "
            f"depth {list(self.depth)} mm"
        )


RequiredVolume = BoxVolume | CylinderVolume | ConeVolume


@dataclass(frozen=True)
class ScanResult:
    """Result of a workspace scan.

    count: valid grid points; n_grid: grid points; n_evaluated: points the
    IK was run on; valid_ijk: ``(count, 3)`` int32 grid indices of the
    valid points in (X, Y, Z) index order, sorted lexicographically.
    """

    count: int
    n_grid: int
    n_evaluated: int
    valid_ijk: NDArray[np.int32]
    grid: Grid

    @property
    def volume_mm3(self) -> float:
        """Workspace volume estimate, count x step^3 (mm^3)."""
        return self.count * self.grid.step**3

    def points(self) -> NDArray[np.float64]:
        """``(count, 3)`` valid tip positions, mm."""
        g = self.grid
        lo = np.array([g.x[0], g.y[0], g.z[0]])
        return lo + g.step * self.valid_ijk.astype(float)


def _ball_columns(
    grid: Grid, r_max: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Per (ix, iy) column, the z-index range [k0, k1) inside the ball |E| <= r_max.

    Returns (flat column index ix * ny + iy, k0, k1) for non-empty columns.
    The ball radius is enlarged by 1e-9 relative so the set is a strict
    superset of the exact condition |E| < r_max evaluated later.
    """
    x, y, z = (grid.axis(i) for i in range(3))
    r2 = (r_max * (1.0 + 1e-9)) ** 2
    m = r2 - (x[:, None] ** 2 + y[None, :] ** 2)
    half = np.sqrt(np.clip(m, 0.0, None)).ravel()
    # z_k = z0 + k step lies in [-half, half]  <=>
    # k in [ceil((-half - z0)/step), floor((half - z0)/step)].
    k0 = np.clip(np.ceil((-half - z[0]) / grid.step - 1e-9), 0, z.size).astype(np.int64)
    k1 = np.clip(np.floor((half - z[0]) / grid.step + 1e-9) + 1, 0, z.size).astype(np.int64)
    keep = (m.ravel() >= 0.0) & (k1 > k0)
    return np.flatnonzero(keep), k0[keep], k1[keep]


def _chunks(counts: NDArray[np.int64], chunk_points: int) -> list[slice]:
    """Split consecutive columns into slices holding about ``chunk_points`` points each."""
    csum = np.cumsum(counts)
    starts = np.unique(np.searchsorted(csum, np.arange(0, csum[-1], chunk_points), side="right"))
    stops = np.append(starts[1:], counts.size)
    return [slice(int(a), int(b)) for a, b in zip(starts, stops, strict=True) if b > a]


def _expand(grid: Grid, cols, k0, k1) -> NDArray[np.int32]:
    """Grid indices ``(n, 3)`` of all points of the given columns (vectorised np.repeat)."""
    ny = grid.shape[1]
    counts = k1 - k0
    n = int(counts.sum())
    rep = np.repeat(np.arange(cols.size), counts)
    offset = np.arange(n) - np.repeat(np.cumsum(counts) - counts, counts)
    ijk = np.empty((n, 3), np.int32)
    ijk[:, 0] = cols[rep] // ny
    ijk[:, 1] = cols[rep] % ny
    ijk[:, 2] = k0[rep] + offset
    return ijk


def _to_points(grid: Grid, ijk: NDArray[np.int32]) -> NDArray[np.float64]:
    lo = np.array([grid.x[0], grid.y[0], grid.z[0]])
    return lo + grid.step * ijk.astype(float)


def scan(
    params: Params, grid: Grid | None = None, *, chunk_points: int = 262_144, workers: int = 2
) -> ScanResult:
    """Count the valid grid points of the §4 workspace (reachable-ball restricted, chunked).

    Args:
        params: ATHENA-1 or ATHENA-2 parameters.
        grid: tip grid (default: the paper's).
        chunk_points: IK points per chunk; bounds peak memory (~0.5 kB per
            point of temporaries) and does not change the count.
        workers: threads; numpy releases the GIL in its ufuncs, so two
            threads use both cores.

    Returns:
        :class:`ScanResult`.
    """
    grid = grid or Grid()
    cols, k0, k1 = _ball_columns(grid, min(params.l_ins_max, params.l))
    if cols.size == 0:
        return ScanResult(0, grid.n_points, 0, np.empty((0, 3), np.int32), grid)

    def work(sl: slice) -> NDArray[np.int32]:
        ijk = _expand(grid, cols[sl], k0[sl], k1[sl])
        return ijk[valid_tips(params, _to_points(grid, ijk))]

    slices = _chunks(k1 - k0, chunk_points)
    if workers > 1 and len(slices) > 1:
        with ThreadPoolExecutor(workers) as pool:
            parts = list(pool.map(work, slices))
    else:
        parts = [work(sl) for sl in slices]
    valid = np.concatenate(parts)
    return ScanResult(int(valid.shape[0]), grid.n_points, int((k1 - k0).sum()), valid, grid)


def scan_dense(
    params: Params, grid: Grid | None = None, *, chunk_points: int = 1_000_000
) -> ScanResult:
    """Plain reference scan: the IK at *every* grid point (chunked), no ball restriction."""
    grid = grid or Grid()
    nx, ny, nz = grid.shape
    flat = []
    for start in range(0, grid.n_points, chunk_points):  # loop over chunks, not points
        idx = np.arange(start, min(start + chunk_points, grid.n_points))
        ijk = np.stack(np.unravel_index(idx, (nx, ny, nz)), axis=1).astype(np.int32)
        flat.append(ijk[valid_tips(params, _to_points(grid, ijk))])
    valid = np.concatenate(flat)
    return ScanResult(int(valid.shape[0]), grid.n_points, grid.n_points, valid, grid)


@dataclass(frozen=True)
class Coverage:
    """Coverage of a required volume: n_required lattice points inside it
    (on the scan grid's lattice, also beyond the grid bounds), n_covered of
    them valid, n_outside_grid of them outside the scanned box."""

    n_required: int
    n_covered: int
    n_outside_grid: int

    @property
    def fraction(self) -> float:
        return self.n_covered / self.n_required if self.n_required else float("nan")


def coverage(params: Params, volume: RequiredVolume, grid: Grid | None = None) -> Coverage:
    """Fraction of the required volume's lattice points that are valid tips."""
    grid = grid or Grid()
    lo_g = np.array([grid.x[0], grid.y[0], grid.z[0]])
    lo, hi = volume.bounds()
    k_lo = np.ceil((lo - lo_g) / grid.step - 1e-9).astype(int)
    k_hi = np.floor((hi - lo_g) / grid.step + 1e-9).astype(int)
    axes = [lo_g[i] + grid.step * np.arange(k_lo[i], k_hi[i] + 1) for i in range(3)]
    pts = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    pts = pts[volume.contains(pts)]
    hi_g = np.array([grid.x[1], grid.y[1], grid.z[1]])
    inside_grid = np.all((pts >= lo_g - 1e-9) & (pts <= hi_g + 1e-9), axis=1)
    ok = valid_tips(params, pts) if pts.size else np.zeros(0, bool)
    return Coverage(int(pts.shape[0]), int(ok.sum()), int((~inside_grid).sum()))


@dataclass(frozen=True)
class SingularityCheck:
    """Condition number of the position Jacobian over the valid points.

    max / p50 / p99 over valid points; n_above: points with cond > threshold.
    """

    threshold: float
    max: float
    p50: float
    p99: float
    n_above: int
    n_points: int

    @property
    def singularity_free(self) -> bool:
        return self.n_above == 0


def singularity_check(
    params: Params, result: ScanResult, threshold: float, chunk_points: int = 262_144
) -> SingularityCheck:
    """Evaluate :func:`~geometry.kinematics.condition_number` on every valid point (chunked)."""
    pts = result.points()
    if pts.shape[0] == 0:
        return SingularityCheck(threshold, float("nan"), float("nan"), float("nan"), 0, 0)
    cond = np.concatenate(
        [
            condition_number(params, pts[i : i + chunk_points])
            for i in range(0, pts.shape[0], chunk_points)
        ]
    )
    finite = np.where(np.isfinite(cond), cond, np.finfo(float).max)
    return SingularityCheck(
        threshold,
        float(cond.max()),
        float(np.percentile(finite, 50)),
        float(np.percentile(finite, 99)),
        int((~(cond <= threshold)).sum()),
        int(cond.size),
    )


def _slice_masks(result: ScanResult) -> tuple[tuple[int, int, int], list[NDArray[np.bool_]]]:
    """Valid masks on the three grid slices through the centroid of the valid points."""
    g, ijk = result.grid, result.valid_ijk
    centre = (
        tuple(int(v) for v in np.round(ijk.mean(axis=0)))
        if len(ijk)
        else tuple(s // 2 for s in g.shape)
    )
    nx, ny, nz = g.shape
    masks = []
    for axis, (a, b) in ((1, (nx, nz)), (0, (ny, nz)), (2, (nx, ny))):
        sel = ijk[ijk[:, axis] == centre[axis]]
        m = np.zeros((a, b), bool)
        keep = [i for i in range(3) if i != axis]
        m[sel[:, keep[0]], sel[:, keep[1]]] = True
        masks.append(m)
    return centre, masks  # type: ignore[return-value]


def _plot(
    result: ScanResult, title: str, volume: RequiredVolume | None, cloud: Path, slices: Path
) -> None:
    """Write the point-cloud PNG and the three slice views (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = result.points()
    rng = np.random.default_rng(0)  # fixed seed: the same picture every run
    show = pts[rng.choice(len(pts), min(len(pts), 40_000), replace=False)] if len(pts) else pts
    fig = plt.figure(figsize=(8, 6.5), dpi=110)
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(
        show[:, 0], show[:, 1], show[:, 2], c=show[:, 2], s=0.6, cmap="viridis", alpha=0.6
    )
    ax.scatter([0], [0], [0], c="red", s=40, marker="x", label="RCM")
    ax.set(xlabel="X [mm]", ylabel="Y [mm]", zlabel="Z [mm]", title=title)
    ax.set_box_aspect(np.ptp(show, axis=0) + 1.0 if len(show) else (1, 1, 1))
    ax.legend(loc="upper left")
    fig.colorbar(sc, ax=ax, shrink=0.6, label="Z [mm]")
    fig.savefig(cloud)
    plt.close(fig)

    g = result.grid
    centre, masks = _slice_masks(result)
    axes = [g.axis(i) for i in range(3)]
    names = "XYZ"
    fig, axs = plt.subplots(1, 3, figsize=(15, 5), dpi=110)
    for ax, axis, m in zip(axs, (1, 0, 2), masks, strict=True):
        u, v = [i for i in range(3) if i != axis]
        au, av = axes[u], axes[v]
        ext = (au[0] - g.step / 2, au[-1] + g.step / 2, av[0] - g.step / 2, av[-1] + g.step / 2)
        ax.imshow(m.T, origin="lower", extent=ext, cmap="Blues", vmin=0, vmax=1.4, aspect="equal")
        if volume is not None:
            U, V = np.meshgrid(au, av, indexing="ij")
            P = np.zeros((U.size, 3))
            P[:, u], P[:, v], P[:, axis] = U.ravel(), V.ravel(), axes[axis][centre[axis]]
            inside = volume.contains(P).reshape(U.shape)
            if inside.any() and not inside.all():
                ax.contour(
                    au, av, inside.T.astype(float), levels=[0.5], colors="orange", linewidths=1.5
                )
        ax.plot([0], [0], "rx")
        ax.set(
            xlabel=f"{names[u]} [mm]",
            ylabel=f"{names[v]} [mm]",
            title=f"{names[axis]} = {axes[axis][centre[axis]]:g} mm: {int(m.sum())} valid",
        )
        pad = 20.0
        if m.any():
            iu, iv = np.nonzero(m)
            ax.set_xlim(au[iu.min()] - pad, au[iu.max()] + pad)
            ax.set_ylim(av[iv.min()] - pad, av[iv.max()] + pad)
    fig.suptitle(f"{title} -- slices (blue: valid; orange: required volume; x: RCM)")
    fig.tight_layout()
    fig.savefig(slices)
    plt.close(fig)


def _summary(
    case, result: ScanResult, t_scan: float, sing: SingularityCheck, cov: Coverage | None
) -> dict:
    paper = PAPER_COUNTS[case.architecture]
    p = case.params
    reading = {"slider_reading": p.slider_reading}
    if hasattr(p, "eq10_reading"):
        reading |= {"eq10_reading": p.eq10_reading, "crank_branch": p.crank_branch}
    return {
        "case": case.name,
        "architecture": case.architecture,
        "readings": reading,
        "grid_points": result.n_grid,
        "evaluated_points": result.n_evaluated,
        "valid_points": result.count,
        "paper_valid_points": paper,
        "volume_cm3": result.volume_mm3 / 1e3,
        "paper_volume_cm3": paper * case.grid.step**3 / 1e3,
        "scan_time_s": t_scan,
        "singularity": {
            "threshold": sing.threshold,
            "condition_max": sing.max,
            "condition_p50": sing.p50,
            "condition_p99": sing.p99,
            "points_above_threshold": sing.n_above,
            "singularity_free": sing.singularity_free,
        },
        "required_volume": None
        if cov is None
        else {
            "description": case.required_volume.describe(),
            "points": cov.n_required,
            "covered": cov.n_covered,
            "coverage": cov.fraction,
            "points_outside_grid": cov.n_outside_grid,
        },
        "parameters_note": "link lengths: engineering assumptions (paper refs. 22-23 unavailable)",
    }


def run(args: argparse.Namespace) -> int:
    """CLI body: load every case first (InputError: exit 2, nothing written), then scan, write."""
    from fem.errors import InputError
    from geometry.athena_case import load_case

    try:
        if not 1 <= len(args.cases) <= 2:
            raise InputError(
                f"give one or two case files, got {len(args.cases)}",
                "command line",
                "e.g. cases/athena1.yaml cases/athena2.yaml",
            )
        cases = [load_case(p) for p in args.cases]
        if args.chunk < 1:
            raise InputError(
                f"--chunk must be positive, got {args.chunk}", "command line", "e.g. --chunk 262144"
            )
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    rows = []
    for case in cases:
        t0 = time.perf_counter()
        res = scan(case.params, case.grid, chunk_points=args.chunk, workers=args.workers)
        t_scan = time.perf_counter() - t0
        sing = singularity_check(case.params, res, case.singularity_threshold)
        cov = (
            coverage(case.params, case.required_volume, case.grid) if case.required_volume else None
        )
        rows.append((case, res, _summary(case, res, t_scan, sing, cov)))

    g = cases[0].grid
    print(
        "ATHENA workspace (paper section 4): grid "
        f"X[{g.x[0]:g}, {g.x[1]:g}] Y[{g.y[0]:g}, {g.y[1]:g}] Z[{g.z[0]:g}, {g.z[1]:g}] mm, "
        f"step {g.step:g} mm = {g.n_points:,} points"
    )
    print("NOTE: link lengths are engineering assumptions (paper refs. 22-23 unavailable).")
    print(
        f"{'case':<12}{'arch':<9}{'reading':<11}{'valid':>10}{'paper':>10}"
        f"{'vol [cm3]':>11}{'paper':>9}{'scan [s]':>10}"
    )
    for case, res, s in rows:
        print(
            f"{case.name:<12}{case.architecture:<9}{case.params.slider_reading:<11}{res.count:>10,}"
            f"{s['paper_valid_points']:>10,}{s['volume_cm3']:>11.1f}{s['paper_volume_cm3']:>9.1f}{s['scan_time_s']:>10.3f}"
        )
    ratio = None
    if len(rows) == 2:
        by = {c.architecture: r.count for c, r, _ in rows}
        if set(by) == {"athena1", "athena2"}:
            ratio = by["athena2"] / by["athena1"] if by["athena1"] else float("nan")
            print(f"ratio ATHENA-2/ATHENA-1: {ratio:.3f} (paper {PAPER_RATIO})")
        else:
            ratio = rows[1][1].count / rows[0][1].count if rows[0][1].count else float("nan")
            print(f"ratio {rows[1][0].name}/{rows[0][0].name}: {ratio:.3f}")
    for case, _, s in rows:
        si = s["singularity"]
        verdict = (
            "singularity-free"
            if si["singularity_free"]
            else f"NOT singularity-free: {si['points_above_threshold']:,} points above"
        )
        print(
            f"{case.name}: cond(dq/dE) median {si['condition_p50']:.1f}, "
            f"99% {si['condition_p99']:.1f}, max {si['condition_max']:.3g}; "
            f"threshold {si['threshold']:g}: {verdict} (paper: singularity-free)"
        )
        rv = s["required_volume"]
        if rv:
            print(
                f"{case.name}: required volume ({rv['description']}): "
                f"{100 * rv['coverage']:.1f} % covered ({rv['covered']:,}/{rv['points']:,} points, "
                f"{rv['points_outside_grid']:,} outside the grid)"
            )

    written = []
    for case, res, s in rows:
        # --out DIR is the output directory of a single case, the parent of one per case for two.
        if args.out is None:
            out = Path("reports") / case.name
        else:
            out = args.out if len(rows) == 1 else args.out / case.name
        out.mkdir(parents=True, exist_ok=True)
        if ratio is not None:
            s["ratio_athena2_over_athena1"] = ratio
            s["paper_ratio"] = PAPER_RATIO
        # Write into a temporary directory first and move into place, so an
        # interrupted run never leaves a half-written report.
        with tempfile.TemporaryDirectory(dir=out) as tmp:
            tmpd = Path(tmp)
            (tmpd / "workspace.json").write_text(json.dumps(s, indent=2) + "\n")
            names = ["workspace.json"]
            if not args.no_plots:
                label = "ATHENA-1" if case.architecture == "athena1" else "ATHENA-2"
                paper = s["paper_valid_points"]
                title = f"{label} ({case.name}): {res.count:,} valid points (paper {paper:,})"
                _plot(
                    res,
                    title,
                    case.required_volume,
                    tmpd / "workspace.png",
                    tmpd / "workspace_slices.png",
                )
                names += ["workspace.png", "workspace_slices.png"]
            for n in names:
                os.replace(tmpd / n, out / n)
                written.append(str(out / n))
    print("wrote " + ", ".join(written))
    return 0


def main(argv: list[str] | None = None) -> int:
    """CLI entry point; see module docstring.  Returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m geometry.workspace",
        description="Workspace scan of the ATHENA paper's §4 for one or two case files.",
    )
    parser.add_argument("cases", nargs="+", type=Path, help="case YAML files (one or two)")
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default reports/<case name>/)"
    )
    parser.add_argument(
        "--chunk", type=int, default=262_144, help="IK points per chunk (memory bound)"
    )
    parser.add_argument("--workers", type=int, default=2, help="threads (default 2)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG pictures")
    args = parser.parse_args(argv)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
