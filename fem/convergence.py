"""Mesh-convergence study of any case: ``python -m fem.convergence CASE.yaml``.

::

    python -m fem.convergence cases/athena1.yaml --param structure.solid.size --values 12 9 6
    python -m fem.convergence cases/verification/cantilever.yaml --param mesh.size \
        --values 5 3.5 2.5

Each value of the mesh-size parameter (a dotted ``--set`` path) is one run of
:func:`fem.run.run`.  The stiffness K (from the tip force alone when the run gives it,
else eq. 11's) is fitted by Richardson extrapolation on the three finest levels.  The
element size h is the parameter itself (relative to the finest level): every mesh size of
a level is that value times one size field, so h scales exactly with it, and the fit
does not assume a constant refinement ratio:

    K(h) = K∞ + C h^p,   (K1 − K2) / (K2 − K3) = (h1^p − h2^p) / (h2^p − h3^p)  → p, C, K∞,

so the remaining discretisation error of a level is |K − K∞| / |K∞|.  The mean element
size (volume / elements)^(1/3) is recorded beside it (``relative_element_size``, with its
own fit ``richardson_by_element_size``) but is not the measure: on thin-walled bodies,
meshed with about one element through a wall at every level, the element count grows
like h^-2, not h^-3 (ATHENA-1: 1.2-1.5x per 1.19x step), and that measure then
understates the refinement.  Per part the von
Mises peak is classified by its log-log rate against h (:func:`classify_peak`):
*converging* when the rate falls and the last change is small, *grows with refinement*
when it keeps rising at least like h^-0.2 — the signature of a re-entrant corner (a stress
singularity, h^-0.46 at a 90° edge), where the peak means nothing.
Writes ``reports/<case>-convergence/results.json`` and ``convergence.png``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from fem.errors import InputError, SolverError
from fem.output import jsonio

# The slowest rate at which a stiffness (an energy) converges on a refined mesh of
# quadratic elements: h^(2λ) at a singular edge, λ = 0.5 at a crack, 0.5445 at a 90°
# re-entrant edge (Williams 1952; Strang & Fix, ch. 8).  An observed order well below it
# (margin 0.2) means the levels are not yet in the asymptotic range, and K∞ from them is
# not an estimate of anything.
MIN_ORDER = 0.8


def richardson(h: np.ndarray, k: np.ndarray) -> dict[str, float]:
    """Order p, limit K∞ and constant C of K = K∞ + C h^p through three points.

    Args:
        h: ``(3,)`` element sizes, coarse to fine (h1 > h2 > h3).
        k: ``(3,)`` the quantity at those sizes.

    Raises:
        ValueError: the three values are not monotone, or their order is below
            :data:`MIN_ORDER` (no asymptotic range yet).
    """
    h, k = np.asarray(h, float), np.asarray(k, float)
    d12, d23 = k[0] - k[1], k[1] - k[2]
    if d12 * d23 <= 0:
        raise ValueError("not in the asymptotic range: the changes are not monotone")
    ratio = d12 / d23

    def f(p: float) -> float:
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio

    # With uneven steps the finer change may be the larger one (a bigger step in h); the
    # sequence is asymptotic when some order p in (0, 20] explains the two changes.
    try:
        p = brentq(f, 1e-3, 20.0)
    except ValueError:
        raise ValueError(
            "not in the asymptotic range: no order p in (0, 20] fits the changes"
        ) from None
    if p < MIN_ORDER:
        raise ValueError(
            f"not in the asymptotic range: the observed order {p:.2f} is below "
            f"{MIN_ORDER} (a stiffness converges at least like h^1 on quadratic elements)"
        )
    C = d23 / (h[1] ** p - h[2] ** p)
    k_inf = k[2] - C * h[2] ** p
    return {"order": float(p), "limit": float(k_inf), "C": float(C)}


# A peak that rises at least like h^-0.2 at every refinement is taken for a singular
# corner: at a 90° re-entrant edge linear elasticity gives σ ∝ r^(λ-1) with λ = 0.5445
# (Williams 1952), so a finite-element peak there grows like h^-0.46; a peak bounded by a
# fillet or a smooth field has a log-log slope that falls to zero.
SINGULAR_SLOPE = 0.2


def classify_peak(values: list[float], h: list[float] | None = None) -> str:
    """'converging', 'grows with refinement' (a singular corner) or 'unclear'.

    ``values`` coarse to fine at element sizes ``h`` (default: halving).  The rate is the
    log-log slope s = Δ ln σ / Δ ln h of each step, so uneven steps compare fairly:
    converging when |s| falls and the last change is under 5 %, or when |s| stays under
    :data:`SINGULAR_SLOPE` with a last change under 2 %; growing when σ rises at every step
    with s ≤ -:data:`SINGULAR_SLOPE` at the last.
    """
    v = np.asarray(values, float)
    if v.size < 3 or not np.all(np.isfinite(v)) or np.any(v <= 0):
        return "unclear"
    hh = np.asarray(h, float) if h is not None else 2.0 ** -np.arange(v.size, dtype=float)
    if hh.shape != v.shape or np.any(np.diff(hh) >= 0):
        raise ValueError("element sizes must be given coarse to fine, one per value")
    slope = np.diff(np.log(v)) / np.diff(np.log(hh))
    last = abs(v[-1] - v[-2]) / v[-1]
    if (abs(slope[-1]) < abs(slope[-2]) and last < 0.05) or (
        np.all(np.abs(slope[-2:]) < SINGULAR_SLOPE) and last < 0.02
    ):
        return "converging"
    if np.all(np.diff(v) > 0) and slope[-1] <= -SINGULAR_SLOPE:
        return "grows with refinement"
    return "unclear"


def _budget_mm(budget: dict[str, Any]) -> dict[str, float]:
    """``{"part X" | "joint Y": mm along the load}`` of a run's compliance budget."""
    out = {f"part {k}": v["mm"] for k, v in budget["parts"].items()}
    out.update({f"joint {k}": v["mm"] for k, v in budget["joints"].items()})
    return out


def study(
    case: Path,
    param: str,
    values: list[float],
    quiet: bool = False,
    overrides: list[str] | None = None,
) -> dict[str, Any]:
    """Run ``case`` once per value of ``param`` (and the ``--set`` ``overrides``); results."""
    from fem.run import run

    levels = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, v in enumerate(values):
            t0 = time.perf_counter()
            sets = [*(overrides or []), f"{param}={v}"]
            res = run(case, Path(tmp) / f"level{i}", sets, images=False, quiet=True)
            k = res.get("stiffness_force_only_N_per_mm") or res["stiffness_N_per_mm"]
            vol = sum(res["mass_by_part_kg"].values())  # size only needs a relative measure
            levels.append(
                {
                    "value": v,
                    "dofs": res["dofs"],
                    "elements": res["elements"],
                    "K_N_per_mm": k,
                    "tip_displacement_mm": res["tip_displacement_magnitude_mm"],
                    "von_mises_peak_by_part_MPa": res["von_mises_peak_by_part_MPa"],
                    # where the compliance changes between levels (the parts and joints
                    # whose share of the tip displacement has not converged)
                    **(
                        {"compliance_mm": _budget_mm(res["compliance_budget"])}
                        if "compliance_budget" in res
                        else {}
                    ),
                    "wall_s": time.perf_counter() - t0,
                    **(
                        {"model_fingerprint": res["model_fingerprint"]}
                        if "model_fingerprint" in res
                        else {}
                    ),
                    "_size": (vol / res["elements"]) ** (1 / 3),
                }
            )
            if not quiet:
                print(
                    f"{param} = {v:g}: {res['dofs']:,} DOFs, K = {k:.6g} N/mm "
                    f"({levels[-1]['wall_s']:.1f} s)",
                    file=sys.stderr,
                )
    he = np.array([lv.pop("_size") for lv in levels])
    for lv, hh, hv in zip(levels, he / he[-1], np.asarray(values) / values[-1], strict=True):
        lv["relative_size"] = float(hv)  # the size field's scale: the refinement itself
        lv["relative_element_size"] = float(hh)
    return summarise(
        {"case": str(case), "parameter": param, "overrides": list(overrides or [])}, levels
    )


def summarise(head: dict[str, Any], levels: list[dict[str, Any]]) -> dict[str, Any]:
    """The study's results from its levels (coarse to fine, each with ``relative_size``).

    Richardson on the three finest levels; the von Mises peak of each part classified; when
    the runs have a compliance budget, how each part's and joint's share changed at the last
    refinement (``compliance_change_mm``, largest first: where the model has not converged).
    Also re-derives a stored study: ``summarise(res, res["levels"])``.
    """
    out: dict[str, Any] = {**{k: head[k] for k in ("case", "parameter", "overrides")}}
    out["levels"] = levels
    h = np.array([lv["relative_size"] for lv in levels])
    K = np.array([lv["K_N_per_mm"] for lv in levels])
    try:
        rich = richardson(h[-3:], K[-3:])
        rich["error_by_level"] = [float(abs(k - rich["limit"]) / abs(rich["limit"])) for k in K]
        out["richardson"] = rich
    except ValueError as exc:
        out["richardson"] = {"error": str(exc)}
    if all("relative_element_size" in lv for lv in levels):  # for the record (see the module)
        he = np.array([lv["relative_element_size"] for lv in levels])
        try:
            out["richardson_by_element_size"] = richardson(he[-3:], K[-3:])
        except ValueError as exc:
            out["richardson_by_element_size"] = {"error": str(exc)}
    if all("compliance_mm" in lv for lv in levels[-2:]) and len(levels) >= 2:
        a, b = levels[-2]["compliance_mm"], levels[-1]["compliance_mm"]
        change = {k: b[k] - a.get(k, 0.0) for k in b}
        out["compliance_change_mm"] = dict(sorted(change.items(), key=lambda kv: -abs(kv[1])))
    parts = levels[0]["von_mises_peak_by_part_MPa"]
    out["von_mises_peak_behaviour"] = {
        name: classify_peak(
            [lv["von_mises_peak_by_part_MPa"][name] for lv in levels],
            [lv["relative_size"] for lv in levels],
        )
        for name in parts
    }
    return out


def plot(res: dict[str, Any], path: Path) -> None:
    """K against relative element size, with the Richardson fit (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = np.array([lv["relative_size"] for lv in res["levels"]])
    K = np.array([lv["K_N_per_mm"] for lv in res["levels"]])
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    ax.plot(h, K, "o-", label="runs")
    r = res.get("richardson", {})
    if "limit" in r:
        hh = np.linspace(0, h.max() * 1.05, 100)
        ax.plot(
            hh, r["limit"] + r["C"] * hh ** r["order"], "--", label=f"K∞ + C h^{r['order']:.2f}"
        )
        ax.axhline(r["limit"], color="grey", lw=0.8)
        ax.annotate(f"K∞ = {r['limit']:.5g} N/mm", (0.02, r["limit"]), fontsize=9)
    ax.set(
        xlabel=f"relative element size h = {res['parameter']} / finest value",
        ylabel="K [N/mm]",
        title=f"mesh convergence: {Path(res['case']).name} ({res['parameter']})",
    )
    ax.set_xlim(left=0)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m fem.convergence", description=__doc__.split("\n")[0]
    )
    ap.add_argument("case", type=Path)
    ap.add_argument("--param", required=True, help="dotted path of the mesh size, as for --set")
    ap.add_argument("--values", type=float, nargs="+", required=True, help="coarse to fine")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="as for fem.run"
    )
    args = ap.parse_args(argv)
    try:
        if len(args.values) < 3:
            raise InputError("give three or more --values (coarse to fine) for Richardson")
        res = study(args.case, args.param, args.values, overrides=args.set)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SolverError as exc:
        print(f"solver error: {exc}", file=sys.stderr)
        return 3
    from fem.output import folder

    name = f"{args.case.stem}-convergence"
    out = args.out or Path("reports") / name
    folder.check(out, args.case)
    with folder.writing(out, args.case, name) as tmp:
        jsonio.write(tmp / "results.json", res)
        plot(res, tmp / "convergence.png")
    r = res["richardson"]
    for lv in res["levels"]:
        err = ""
        if "error_by_level" in r:
            err = f", {100 * r['error_by_level'][res['levels'].index(lv)]:.2f} % from K∞"
        k = lv["K_N_per_mm"]
        print(f"{args.param} = {lv['value']:g}: {lv['dofs']:,} DOFs, K = {k:.6g} N/mm{err}")
    if "limit" in r:
        print(f"Richardson: K∞ = {r['limit']:.6g} N/mm, observed order {r['order']:.2f}")
    else:
        print(f"Richardson: {r['error']}")
    change = res.get("compliance_change_mm")
    if change:
        top = list(change.items())[:5]
        print(
            "largest changes of the compliance budget at the last refinement: "
            + ", ".join(f"{k} {v:+.3g} mm" for k, v in top)
        )
    for part, verdict in res["von_mises_peak_behaviour"].items():
        print(f"  {part}: von Mises peak {verdict}")
    print(f"written: {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
