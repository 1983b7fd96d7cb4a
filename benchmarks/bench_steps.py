"""Benchmark: what the analysis steps beyond linear statics cost (issue 13, item 6).

A script, not a timed test::

    python benchmarks/bench_steps.py                 # cantilever at mesh.size 0.9 (~300k DOFs)
    python benchmarks/bench_steps.py --size 1.3      # ~100k DOFs

Two measurements, each against the linear static step it is meant to be compared with:

1. **Ten natural frequencies of a 300k-DOF model.**  ``python -m fem.run`` on
   ``cases/verification/cantilever.yaml`` (the 100 × 10 × 10 mm TET10 block) at the
   given ``mesh.size``, images off, three ways, each a child process: the static step as
   ``auto`` runs it (p-multigrid CG at this size), the static step with ``solver:
   pardiso`` (the direct factorisation the frequency step also uses), and ``step:
   {type: frequency, modes: 10}``.  Reported: the solve stages from ``results.json``
   (``factorize`` + ``solve``, or ``factorize`` + ``eigensolve``) and the wall time.
2. **The nonlinear step of the ATHENA load case.**  In process, on each robot's
   beam-fidelity model at the load-case pose (the model the main job's nonlinear
   number comes from; the solid models' step is timed by hand, README): the
   linear :func:`fem.solve.analysis.analyse` against
   :func:`fem.solve.nonlinear.solve_nonlinear` (one increment, from the linear solution
   as the runs start it), as wall time and as the factorisations and iterations the
   nonlinear one needed.

Targets (issue 13): ten modes of a 300k-DOF model in under 1.5 × a static solve; a
nonlinear step at most five linear solves for the ATHENA load case.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

from bench_ccx import timed  # the child-process timer (wall, peak GiB)

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases/verification/cantilever.yaml"


def frequency_against_static(size: float, workdir: Path) -> dict:
    """Rows for the static (auto, pardiso) and frequency runs at ``mesh.size = size``."""
    runs = {
        "static, auto": [],
        "static, pardiso": ["--set", "solver.method=pardiso"],
        "frequency, 10 modes": ["--set", "step.type=frequency", "--set", "step.modes=10"],
    }
    rows = {}
    for name, extra in runs.items():
        out = workdir / name.replace(", ", "_").replace(" ", "_")
        cmd = [
            "python", "-m", "fem.run", str(CASE), "--quiet", "--out", str(out),
            "--set", f"mesh.size={size}", "--set", "output.images=false", *extra,
        ]  # fmt: skip
        wall, peak, _ = timed(cmd, ROOT)
        res = json.loads((out / "results.json").read_text())
        t = res["timings_s"]
        solve = t.get("factorize", 0.0) + t.get("solve", 0.0) + t.get("eigensolve", 0.0)
        rows[name] = {
            "dofs": res.get("dofs") or res.get("unknowns"),
            "solve_s": round(solve, 2),
            "wall_s": round(wall, 2),
            "peak_GiB": round(peak, 2),
            "stages_s": {k: round(v, 2) for k, v in t.items()},
        }
    return rows


def nonlinear_against_linear(case_file: Path) -> dict:
    """The beam-fidelity ATHENA model: linear analyse against the nonlinear step."""
    from fem.solve.analysis import analyse
    from fem.solve.nonlinear import solve_nonlinear
    from geometry.athena_case import load_case
    from geometry.robot_dynamics import beam_model_at_pose

    model = beam_model_at_pose(load_case(case_file))
    analyse(model, "auto", recover_stresses=False)  # warm-up: imports, first factorisation
    t = time.perf_counter()
    lin = analyse(model, "auto", recover_stresses=False)
    linear = time.perf_counter() - t
    t = time.perf_counter()
    nl = solve_nonlinear(model, increments=1, tol=1e-8, start=lin.u)  # as the runs do
    nonlinear = time.perf_counter() - t
    return {
        "dofs": int(nl.u.size),
        "linear_s": round(linear, 3),
        "nonlinear_s": round(nonlinear, 3),
        "ratio": round(nonlinear / linear, 2),
        "factorisations": int(nl.factorisations),
        "iterations": [int(h["iterations"]) for h in nl.history],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=float, default=0.9, help="mesh.size of the cantilever, mm")
    ap.add_argument("--out", type=Path, default=None, help="write the rows as JSON here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        freq = frequency_against_static(args.size, Path(tmp))
    robots = {
        name: nonlinear_against_linear(ROOT / "cases" / f"{name}.yaml")
        for name in ("athena1", "athena2")
    }
    report = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "frequency_vs_static": freq,
        "nonlinear_vs_linear_beam_models": robots,
    }
    print(json.dumps(report, indent=2))
    f, sa, sp = (freq[k] for k in ("frequency, 10 modes", "static, auto", "static, pardiso"))
    print(
        f"\nten modes: solve {f['solve_s']} s = {f['solve_s'] / sp['solve_s']:.2f} × the direct "
        f"static solve ({sp['solve_s']} s), {f['solve_s'] / sa['solve_s']:.2f} × auto's "
        f"({sa['solve_s']} s); wall {f['wall_s']} s against {sp['wall_s']} s and {sa['wall_s']} s"
    )
    for name, r in robots.items():
        print(
            f"{name} beam model: nonlinear {r['nonlinear_s']} s = {r['ratio']} × the linear "
            f"analyse, {r['factorisations']} factorisation(s), iterations {r['iterations']}"
        )
    if args.out:
        args.out.write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
