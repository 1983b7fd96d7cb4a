"""Benchmark: the main job, ``python -m fem.run cases/athena*.yaml``, end to end.

A script, not a timed test::

    python benchmarks/bench_athena.py                       # both robots, beam and solid
    python benchmarks/bench_athena.py --fidelity beam       # one fidelity

Each run is ``fem.run`` in its own subprocess (geometry, mesh, assembly, solve, results,
images, exactly as a user runs it), so its wall time and peak resident memory
(``ru_maxrss`` of that child) are those of one run alone; the per-stage timings come from
its ``results.json``.  The beam model is also timed in process (case → topology → beam
case → model → solve → results), the cost a sweep pays per variant.

Targets (issue 8): each solid case end to end < 5 min on 2 cores at the default mesh,
peak memory < 8 GB; the beam model of a case < 1 s in process.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ("athena1", "athena2")


def child_run(case: str, fidelity: str, out: Path) -> dict:
    """One ``fem.run`` in a subprocess; wall time, child peak RSS and the results."""
    cmd = [
        sys.executable,
        "-m",
        "fem.run",
        str(ROOT / "cases" / f"{case}.yaml"),
        "--out",
        str(out),
        "--quiet",
        "--set",
        f"structure.fidelity={fidelity}",
    ]
    t0 = time.perf_counter()
    # a fresh wrapper per run, so RUSAGE_CHILDREN is this run's peak alone
    wrapper = (
        "import resource, subprocess, sys, json; r = subprocess.run(sys.argv[1:]); "
        "print(json.dumps({'rc': r.returncode, "
        "'rss_kib': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))"
    )
    p = subprocess.run(
        [sys.executable, "-c", wrapper, *cmd], capture_output=True, text=True, cwd=ROOT
    )
    wall = time.perf_counter() - t0
    info = json.loads(p.stdout.strip().splitlines()[-1])
    if info["rc"] != 0:
        raise SystemExit(f"{case} {fidelity} failed:\n{p.stdout}\n{p.stderr}")
    res = json.loads((out / "results.json").read_text())
    return {"wall_s": wall, "peak_gib": info["rss_kib"] / 2**20, "results": res}


def beam_in_process(case: str, repeat: int = 5) -> float:
    """Best wall time of the beam model in process, s (imports and first-call set-up excluded)."""
    from fem.output.results import build_results
    from fem.solve.analysis import analyse
    from geometry.athena_case import load_case
    from geometry.beam_model import build
    from geometry.structure import generated_case

    best = float("inf")
    for _ in range(repeat + 1):  # the first run warms up PARDISO and the imports
        t0 = time.perf_counter()
        c = load_case(ROOT / "cases" / f"{case}.yaml")
        c = dataclasses.replace(c, structure=c.structure.model_copy(update={"fidelity": "beam"}))
        gen = generated_case(c)
        sol = analyse(build(gen.data, gen.mesh))
        build_results(case, sol, "tip")
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fidelity", choices=["beam", "solid", "both"], default="both")
    args = ap.parse_args(argv)
    fids = ["beam", "solid"] if args.fidelity == "both" else [args.fidelity]
    print(
        f"machine: {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"{platform.processor() or platform.machine()}"
    )
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in CASES:
            for fid in fids:
                r = child_run(case, fid, Path(tmp) / f"{case}_{fid}")
                res = r["results"]
                t = res["timings_s"]
                rows.append(
                    (
                        case,
                        fid,
                        res["dofs"],
                        r["wall_s"],
                        r["peak_gib"],
                        t.get("geometry", 0) + t.get("mesh", 0) + t.get("write model", 0),
                        t.get("assemble", 0),
                        t.get("factorize", 0) + t.get("solve", 0),
                        t.get("images", 0),
                        res["stiffness_N_per_mm"],
                        res["stiffness_force_only_N_per_mm"],
                    )
                )
    print(
        "| case | fidelity | DOFs | end to end s | peak GiB | geometry+mesh s | assemble s | "
        "factorize+solve s | images s | K eq. 11 N/mm | K force only N/mm |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(
            f"| {r[0]} | {r[1]} | {r[2]:,} | {r[3]:.1f} | {r[4]:.2f} | {r[5]:.2f} | {r[6]:.2f} "
            f"| {r[7]:.2f} | {r[8]:.2f} | {r[9]:.4g} | {r[10]:.4g} |"
        )
    if "beam" in fids:
        for case in CASES:
            print(
                f"{case}: beam model in process {beam_in_process(case) * 1000:.0f} ms (best of 5)"
            )
    peak_self = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    print(f"(this script's own peak: {peak_self:.2f} GiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
