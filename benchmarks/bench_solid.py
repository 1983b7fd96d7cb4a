"""Benchmark: TET10 cantilever assembly and solve at ~100k, ~300k and ~1M DOFs.

A script, not a timed test::

    python benchmarks/bench_solid.py                 # 100k, 300k, 1M
    python benchmarks/bench_solid.py --targets 1e5   # one size

The 100 × 10 × 10 mm block of cases/verification/cantilever.geo is meshed once per
size with gmsh (one thread, deterministic) and cached as .npz; every measurement then
runs in its own subprocess, so the peak resident memory (``ru_maxrss``) is that of
one back-end alone.  Per size it reports:

* ``fem+<backend>``: our vectorised assembly (``fem.analysis.assemble``) and the
  factorisation + solve of the clamped-root system by ``fem.solvers`` (pardiso, mixed —
  the float32 factor preconditioning CG in double —, pmg, amg — the p-coarsening, then
  smoothed aggregation —, sa — smoothed aggregation on K itself, the former amg —;
  superlu at 100k only), with
  MKL's own report of the factor (nnz, peak KiB) and the CG iterations;
* ``skfem``: scikit-fem's assembly of the same matrix (``MeshTet`` + ``ElementTetP2``
  vector basis + ``linear_elasticity``, basis set-up included), for the assembly ratio;
* ``spsolve``: scipy.sparse.linalg.spsolve on our reduced matrix (100k only: SuperLU
  fill-in makes larger sizes take too long and too much memory on this machine).

Targets (issue 2): assembly ≥ 3× faster than scikit-fem; 300k DOFs assembled and
solved in < 20 s on 2 cores; 1M DOFs solved within 16 GB.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from fem.output import jsonio

ROOT = Path(__file__).resolve().parents[1]
GEO = ROOT / "cases/verification/cantilever.geo"
CACHE = Path(os.environ.get("ATHENA_BENCH_CACHE", "/tmp/athena_bench"))
E, NU = 210_000.0, 0.3
LOAD = np.array([0.0, 0.0, -100.0])


def peak_rss_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB → GiB (Linux)


def mesh_for(target: float) -> Path:
    """Mesh the cantilever with about ``target`` DOFs (size from a power fit), cached."""
    from fem.mesh.files import load_mesh

    CACHE.mkdir(parents=True, exist_ok=True)
    out = CACHE / f"cantilever_{int(target)}.npz"
    if out.exists():
        return out
    # DOFs ≈ a h^(−b) with b drifting (surface vs volume nodes): fit on two meshes, then
    # secant steps in log-log on the last two meshes until within 10 % of the target
    hs = [1.5, 1.0]
    meshes = [load_mesh(GEO, order=2, size=h) for h in hs]
    ns = [3 * mm.points.shape[0] for mm in meshes]
    for _ in range(3):
        b, log_a = np.polyfit(-np.log(hs[-2:]), np.log(ns[-2:]), 1)
        h = float(np.exp((log_a - np.log(target)) / b))
        m = load_mesh(GEO, order=2, size=h)
        hs.append(h)
        ns.append(3 * m.points.shape[0])
        if abs(ns[-1] / target - 1) < 0.1:
            break
    np.savez(
        out,
        points=m.points,
        cells=m.cell_sets["beam"][1],
        root=m.node_sets["root"],
        tip=m.node_sets["tip"],
        size=h,
    )
    return out


def _load(path: Path):
    d = np.load(path)
    return d["points"], d["cells"], d["root"], d["tip"]


def _system(points, cells, root, tip):
    """Assemble with fem and return (assembly seconds, reduced K, f, free DOFs)."""
    from fem.model import Model, Part
    from fem.solve.analysis import assemble, build_dofmap
    from materials import Material

    mat = Material("inline", "bench steel", E, NU, 7.85e-9, 355.0, "benchmark")
    model = Model(points, (Part("beam", "tet10", cells, mat),))
    dm = build_dofmap(model)
    t = time.perf_counter()
    K, _ = assemble(model, dm)
    t_asm = time.perf_counter() - t
    n = 3 * points.shape[0]
    fixed = np.zeros(n, bool)
    fixed[(3 * root[:, None] + np.arange(3)).ravel()] = True
    free = np.nonzero(~fixed)[0]
    f = np.zeros(n)
    f[(3 * tip[:, None] + np.arange(3)).ravel()] = np.tile(LOAD / tip.size, tip.size)
    Kr = K[free][:, free].tocsr()
    Kr.sort_indices()
    return t_asm, Kr, f[free], free


def _tip_deflection(u_free, free, n_points, tip) -> float:
    u = np.zeros(3 * n_points)
    u[free] = u_free
    return float(u.reshape(-1, 3)[tip, 2].mean())


def child(mode: str, path: Path) -> dict:
    points, cells, root, tip = _load(path)
    out = {"mode": mode, "dofs": 3 * points.shape[0], "cells": cells.shape[0]}
    if mode == "skfem":
        from skfem import Basis, ElementTetP2, ElementVector, MeshTet, asm
        from skfem.models.elasticity import lame_parameters, linear_elasticity

        corners = np.unique(cells[:, :4])
        vid = np.full(points.shape[0], -1)
        vid[corners] = np.arange(corners.size)
        t = time.perf_counter()
        mesh = MeshTet(points[corners].T.copy(), vid[cells[:, :4]].T.copy())
        basis = Basis(mesh, ElementVector(ElementTetP2()))
        K = asm(linear_elasticity(*lame_parameters(E, NU)), basis)
        out["assembly_s"] = time.perf_counter() - t
        out["nnz"] = int(K.nnz)
    else:
        t_asm, K, f, free = _system(points, cells, root, tip)
        out["assembly_s"] = t_asm
        out["nnz"] = int(K.nnz)
        t = time.perf_counter()
        if mode == "spsolve":
            import scipy.sparse.linalg as spla

            x = spla.spsolve(K.tocsc(), f)
            out["factorize_s"] = time.perf_counter() - t
            out["solve_s"] = 0.0
        else:
            from fem.dofs import DofMap
            from fem.solve import solvers
            from fem.solve.analysis import rigid_body_modes

            B = P = None
            dm = DofMap.build(np.full(points.shape[0], 3))
            if mode in ("amg", "sa"):
                B = rigid_body_modes(dm, points)[free]
            if mode in ("pmg", "amg"):  # amg: p-coarsening first; sa: SA on K itself
                P = _coarse_space(dm, cells, free)
            fac = solvers.factorize(K, "amg" if mode == "sa" else mode, near_null=B, coarse=P)
            out["factorize_s"] = time.perf_counter() - t
            t = time.perf_counter()
            x = fac.solve(f)
            out["solve_s"] = time.perf_counter() - t
            out["cg_iterations"] = fac.info.get("cg_iterations")
            keys = ("nnz_factor", "factor_blocks", "peak_factor_kib", "precision", "fallback")
            for key in (*keys, "coarse_unknowns", "coarse_setup_s", "coarse_factorize_s"):
                if key in fac.info:
                    out[key] = fac.info[key]
        out["residual"] = float(np.linalg.norm(K @ x - f) / np.linalg.norm(f))
        out["tip_uz_mm"] = _tip_deflection(x, free, points.shape[0], tip)
        np.save(_solution_file(path, mode), x)  # for the difference from PARDISO's
    out["peak_rss_gib"] = peak_rss_gib()
    return out


def _coarse_space(dm, cells, free):
    """The p-multigrid prolongation for the clamped block (only supports: T selects)."""
    import types

    import scipy.sparse as sp

    from fem.model import Part
    from fem.solve.pmg import prolongation

    T = sp.csr_matrix((np.ones(free.size), (free, np.arange(free.size))), (dm.n_dofs, free.size))
    el = types.SimpleNamespace(T=T, retained=free)
    return prolongation((Part("beam", "tet10", cells, None),), dm, el)


def _solution_file(mesh: Path, mode: str) -> Path:
    return mesh.with_name(f"{mesh.stem}_x_{mode}.npy")


def _difference_from_pardiso(mesh: Path, mode: str) -> float | None:
    """max |x − x_pardiso| / max |x_pardiso| over the reduced unknowns, when both exist."""
    a, b = _solution_file(mesh, mode), _solution_file(mesh, "pardiso")
    if mode == "pardiso" or not (a.exists() and b.exists()):
        return None
    x, ref = np.load(a), np.load(b)
    return float(np.abs(x - ref).max() / np.abs(ref).max())


def run_child(mode: str, path: Path) -> dict:
    cmd = [sys.executable, __file__, "--child", mode, str(path)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return {"mode": mode, "error": (p.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def _fmt(v, digits: int = 2) -> str:
    return "" if v is None else f"{v:.{digits}f}"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--targets", nargs="*", type=float, default=[1e5, 3e5, 1e6])
    ap.add_argument("--child", nargs=2, metavar=("MODE", "MESH"), help=argparse.SUPPRESS)
    ap.add_argument("--json", type=Path, help="also write all results to this file")
    ap.add_argument("--modes", nargs="*", default=None, help="back-ends to run (default: all)")
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(args.child[0], Path(args.child[1]))))
        return
    import psutil

    print(
        f"machine: {os.cpu_count()} cores, {psutil.virtual_memory().total / 2**30:.0f} GiB, "
        f"{cpu_model()}; python {platform.python_version()}"
    )
    results = []
    for target in args.targets:
        t = time.perf_counter()
        path = mesh_for(target)
        print(
            f"\n~{target:,.0f} DOFs: mesh {path.name} ({time.perf_counter() - t:.1f} s)", flush=True
        )
        modes = ["skfem", "pardiso", "mixed", "pmg", "amg"]
        if target <= 1.5e5:
            modes += ["superlu", "spsolve"]
        if target > 5e5:
            modes.remove("skfem")  # its quadrature-point basis alone needs > 10 GB here
        if args.modes is not None:
            modes = [m for m in args.modes]
        for m in modes:  # an earlier run's solution must not enter this one's differences
            _solution_file(path, m).unlink(missing_ok=True)
        rows = {m: run_child(m, path) for m in modes}
        sk = rows.get("skfem", {}).get("assembly_s")
        sp_total = None
        if "spsolve" in rows and "error" not in rows["spsolve"]:
            sp_total = rows["spsolve"]["factorize_s"]
        cols = ["back-end", "DOFs", "assemble s", "factor s", "solve s", "asm+solve s"]
        cols += ["peak GiB", "skfem asm/ours", "spsolve/ours", "tip uz mm", "factor GiB", "CG"]
        cols += ["vs pardiso"]
        print(" | ".join(cols))
        for m, r in rows.items():
            r["target"] = target
            r["difference_from_pardiso"] = _difference_from_pardiso(path, m)
            results.append(r)
            if "error" in r:
                print(f"{m} | failed: {r['error']}")
                continue
            fs, ss = r.get("factorize_s"), r.get("solve_s")
            total = None if fs is None else r["assembly_s"] + fs + ss
            cells = [
                m if m in ("skfem", "spsolve") else f"fem+{m}",
                f"{r['dofs']:,}",
                _fmt(r["assembly_s"]),
                _fmt(fs),
                _fmt(ss),
                _fmt(total),
                _fmt(r["peak_rss_gib"]),
                _fmt(sk / r["assembly_s"] if sk and m != "skfem" else None, 1),
                _fmt(
                    sp_total / (fs + ss)
                    if sp_total and fs is not None and m != "spsolve"
                    else None,
                    1,
                ),
                _fmt(r.get("tip_uz_mm"), 5),
                _fmt(r["peak_factor_kib"] / 2**20) if "peak_factor_kib" in r else "",
                str(r.get("cg_iterations") or "") + (" (fell back)" if "fallback" in r else ""),
                f"{r['difference_from_pardiso']:.1e}" if r["difference_from_pardiso"] else "",
            ]
            print(" | ".join(cells), flush=True)
    if args.json:
        args.json.write_text(jsonio.dumps(results, indent=1))  # strict JSON (RFC 8259)


if __name__ == "__main__":
    main()
