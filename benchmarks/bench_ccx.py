"""Benchmark: the whole ``fem.run`` against CalculiX on the same TET10 mesh (issue 12).

A script, not a timed test::

    python benchmarks/bench_ccx.py                       # mesh sizes 1.3, 0.9, 0.58 mm
    python benchmarks/bench_ccx.py --sizes 0.9 --solver pardiso

For each ``mesh.size`` of ``cases/verification/cantilever.yaml`` (the 100 × 10 × 10 mm
steel block, root clamped, 100 N tip shear; 1.3 / 0.9 / 0.58 mm give about 100k / 300k /
1M DOFs):

0. gmsh meshes the case's geometry once into ``cant_<size>.msh`` (the options ``fem.run``
   uses: TET10, that size), outside the timing; a copy of the case reads that mesh;
1. ``python -m fem.run`` end to end on that mesh file, as a user runs it: reading the mesh,
   assembly, constraints, solve, mechanism probe, recovery, ``results.json``, VTU and the
   images.  ``--with-meshing`` also times the run from the geometry (meshing included),
   which CalculiX is not asked to do;
2. ``python -m fem.export`` of the same mesh-file case to a CalculiX deck, outside the
   timing;
3. ``ccx`` on that deck (its default solver, ``OMP_NUM_THREADS`` = all cores): it reads
   the deck's mesh and solves, and that is its time.

So both codes start from the same mesh on disk and neither is charged for meshing.  Each
run is a child process; its wall time and peak resident memory come from ``os.wait4``.
The tip deflections are compared (mean uz over the tip face; ccx's .dat has 7
significant digits).  ccx must be on PATH (Debian package ``calculix-ccx``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases/verification/cantilever.yaml"


def timed(cmd: list[str], cwd: Path, env: dict | None = None) -> tuple[float, float, str]:
    """Run ``cmd``; (wall s, peak GiB of the child, its stderr tail)."""
    t = time.perf_counter()
    p = subprocess.Popen(
        cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}: {err[-2000:]}")
    return wall, usage.ru_maxrss / 2**20, err[-2000:]


def dat_tip_uz(dat: Path, tip_ids: np.ndarray) -> float:
    """Mean uz of the tip nodes from ccx's ``displacements`` block."""
    uz = {}
    for line in dat.read_text().splitlines():
        f = line.split()
        if len(f) == 4 and f[0].isdigit():
            uz[int(f[0])] = float(f[3])
    return float(np.mean([uz[i] for i in tip_ids]))


def write_mesh(size: float, work: Path) -> Path:
    """Mesh the cantilever's geometry at ``size`` (TET10, as fem.run does) into a .msh
    file and write a copy of the case that reads it; return the copy's path."""
    import gmsh
    import yaml

    from fem.mesh.gmsh import session

    case = yaml.safe_load(CASE.read_text())
    msh = work / f"cant_{size}.msh"
    with session("bench"):
        gmsh.open(str(CASE.parent / case["mesh"]["file"]))
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
        gmsh.model.mesh.generate(3)
        gmsh.option.setNumber("Mesh.Binary", 1)
        gmsh.write(str(msh))
    case["mesh"] = {"file": msh.name, "order": 2}
    path = work / f"cant_{size}.yaml"
    path.write_text(yaml.safe_dump(case, sort_keys=False))
    return path


def one(size: float, solver: str, work: Path, with_meshing: bool = False) -> dict:
    out = work / f"run_{size}"
    case = write_mesh(size, work)
    sets = ["--set", f"solver.method={solver}"]
    py = sys.executable
    row = {"mesh_size_mm": size}
    if with_meshing:  # the same run from the geometry: gmsh meshing inside the timing
        geo = ["--set", f"mesh.size={size}", *sets]
        wall, peak, _ = timed([py, "-m", "fem.run", str(CASE), "--out", str(out), *geo], ROOT)
        res = json.loads((out / "results.json").read_text())
        row.update(fem_run_with_meshing_s=round(wall, 2), with_meshing_dofs=res["dofs"])
        shutil.rmtree(out, ignore_errors=True)
    wall, peak, _ = timed([py, "-m", "fem.run", str(case), "--out", str(out), *sets], ROOT)
    res = json.loads((out / "results.json").read_text())
    row.update(
        {
            "dofs": res["dofs"],
            "solver": res["solver"]["method"],
            "cg_iterations": res["solver"].get("cg_iterations"),
            "fem_run_s": round(wall, 2),
            "fem_run_peak_gib": round(peak, 2),
            "fem_timings_s": res["timings_s"],
            "fem_tip_uz_mm": res["tip_displacement_mm"][2],
        }
    )
    deck = work / f"cant_{size}.ccx.inp"
    subprocess.run(
        [py, "-m", "fem.export", str(case), str(deck), "--format", "calculix"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    ids = _tip_node_ids(deck)
    env = {"PATH": os.environ["PATH"], "OMP_NUM_THREADS": str(os.cpu_count())}
    env["CCX_NPROC_EQUATION_SOLVER"] = str(os.cpu_count())
    wall, peak, _ = timed(["ccx", "-i", deck.name.removesuffix(".inp")], work, env)
    row.update(
        ccx_s=round(wall, 2),
        ccx_peak_gib=round(peak, 2),
        ccx_tip_uz_mm=dat_tip_uz(deck.with_suffix(".dat"), ids),
    )
    row["time_ratio_fem_over_ccx"] = round(row["fem_run_s"] / row["ccx_s"], 3)
    row["tip_difference"] = abs(row["fem_tip_uz_mm"] - row["ccx_tip_uz_mm"]) / abs(
        row["ccx_tip_uz_mm"]
    )
    for f in work.glob(f"cant_{size}.*"):
        f.unlink()  # hundreds of MB at 1M
    shutil.rmtree(out, ignore_errors=True)
    return row


def _tip_node_ids(deck: Path) -> np.ndarray:
    """Node ids of the deck's ``tip`` node set (``*NSET, NSET=tip``)."""
    ids, inside = [], False
    for line in deck.read_text().splitlines():
        if line.startswith("*"):
            head = line.upper().replace(" ", "").split(",")
            inside = head[0] == "*NSET" and "NSET=TIP" in head[1:]
            continue
        if inside:
            ids += [int(v) for v in line.replace(",", " ").split()]
    if not ids:
        raise RuntimeError(f"{deck}: no *NSET, NSET=tip")
    return np.array(ids)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", nargs="*", type=float, default=[1.3, 0.9, 0.58])
    ap.add_argument("--solver", default="auto", help="fem.run's solver.method (default auto)")
    ap.add_argument("--json", type=Path, help="also write the rows to this file")
    ap.add_argument(
        "--with-meshing", action="store_true", help="also time fem.run from the geometry"
    )
    args = ap.parse_args()
    if shutil.which("ccx") is None:
        sys.exit("ccx is not on PATH: apt-get install calculix-ccx")
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_ccx_") as tmp:
        for size in args.sizes:
            r = one(size, args.solver, Path(tmp), args.with_meshing)
            rows.append(r)
            t = r["fem_timings_s"]
            stages = ", ".join(f"{k} {v:.1f}" for k, v in t.items() if v >= 0.5)
            print(
                f"size {size} mm, {r['dofs']:,} DOFs: fem.run {r['fem_run_s']:.1f} s "
                f"({r['fem_run_peak_gib']:.2f} GiB, {r['solver']}, CG {r['cg_iterations']}); "
                f"ccx {r['ccx_s']:.1f} s ({r['ccx_peak_gib']:.2f} GiB); ratio "
                f"{r['time_ratio_fem_over_ccx']:.2f}; tip {r['fem_tip_uz_mm']:.6f} vs "
                f"{r['ccx_tip_uz_mm']:.6f} mm ({r['tip_difference']:.1e})\n  stages: {stages}"
                + (
                    f"\n  from the geometry (meshing included): {r['fem_run_with_meshing_s']:.1f} s"
                    if "fem_run_with_meshing_s" in r
                    else ""
                ),
                flush=True,
            )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
