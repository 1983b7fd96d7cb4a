"""Benchmark of the section-4 workspace scan (not a test): time and peak memory.

Usage: python benchmarks/bench_workspace.py [--dense] [--readings]

Prints, per architecture: the ball-restricted chunked scan (best of 5 and
first run, 2 threads), its tracemalloc peak (numpy reports its buffers to
tracemalloc), the process peak RSS, optionally the plain dense evaluation of
every grid point for comparison (--dense) and the counts of every reading
of the ambiguous equations (--readings).
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import time
import tracemalloc

from geometry.athena_case import load_case
from geometry.workspace import PAPER_COUNTS, scan, scan_dense


def _timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dense", action="store_true", help="also time the plain dense evaluation")
    ap.add_argument("--readings", action="store_true", help="counts for every equation reading")
    args = ap.parse_args()
    cases = [load_case("cases/athena1.yaml"), load_case("cases/athena2.yaml")]
    counts = {}
    for case in cases:
        p, g = case.params, case.grid
        res, times = _timed(lambda p=p, g=g: scan(p, g), 6)
        tracemalloc.start()
        scan(p, g)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        counts[case.architecture] = res.count
        print(
            f"{case.name}: {res.count:,} valid (paper {PAPER_COUNTS[case.architecture]:,}); "
            f"IK on {res.n_evaluated:,} of {res.n_grid:,} points; scan first {times[0]:.3f} s, "
            f"best of 5 {min(times[1:]):.3f} s; tracemalloc peak {peak / 2**20:.0f} MiB"
        )
        if args.dense:
            dres, dt = _timed(lambda p=p, g=g: scan_dense(p, g), 1)
            assert dres.count == res.count
            print(f"  plain dense evaluation of every grid point: {dt[0]:.2f} s (same count)")
        if args.readings:
            variants = {"slider_reading": ["symmetric", "printed"]}
            if case.architecture == "athena2":
                variants |= {
                    "eq10_reading": ["rail_axis", "printed"],
                    "crank_branch": ["up", "down"],
                }
            for key, values in variants.items():
                for v in values:
                    n = scan(dataclasses.replace(p, **{key: v}), g).count
                    print(f"  {key} = {v}: {n:,}")
            if case.architecture == "athena1":
                # q3 as stroke from 0 to l2max - l2min: same lengths as shifting l5 by -l2min.
                alt = dataclasses.replace(p, l5=p.l5 - p.l2min)
                print(f"  q3 limits read as [0, l2max - l2min]: {scan(alt, g).count:,}")
    print(f"ratio ATHENA-2/ATHENA-1: {counts['athena2'] / counts['athena1']:.3f} (paper 1.227)")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"process peak RSS: {rss:.0f} MiB")


if __name__ == "__main__":
    main()
