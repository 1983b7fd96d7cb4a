"""``python -m fem.compare RUN_A RUN_B [--out DIR]`` — two runs side by side in one report.

::

    python -m fem.compare reports/athena1 reports/athena2 --out reports/comparison

Reads each run's ``results.json`` and ``model.vtu`` (the output folders of
``python -m fem.run``) and writes ``report.md`` and ``report.html`` (self-contained) with

- every reference row the runs carry (the ATHENA paper's Table 1) beside both runs' values;
- the headline numbers, masses and the compliance budgets of both;
- the von Mises and displacement pictures of both redrawn at one camera (the first run's),
  one deformation scale and one colour range, so that what looks bigger is bigger;
- the conclusion the numbers support: which design is stiffer, by how much, and which
  part or joint carries the difference (from the compliance budgets, F·δ = 2U).

Nothing here knows about robots: labels come from the runs (``reference.this_robot`` or
the case name).  Exit status 2 when a folder is not a run's output.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from fem.errors import InputError
from fem.output.document import (
    Block,
    Bullets,
    Figures,
    Heading,
    Image,
    Paragraph,
    Table,
    to_html,
    to_markdown,
)
from fem.output.report import REFERENCE_COLUMNS, budget_items, num, ref_cell

EXIT_INPUT = 2


def load_run(folder: Path) -> dict[str, Any]:
    """``results.json`` of a run's output folder (and its path), or an InputError."""
    path = Path(folder) / "results.json"
    try:
        res = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(
            f"{folder} is not the output of a run ({exc.__class__.__name__}: no readable "
            "results.json)",
            str(folder),
            "give the output folders of two 'python -m fem.run' runs, e.g. reports/athena1",
        ) from None
    res["_folder"] = str(folder)
    return res


def label_of(res: dict) -> str:
    ref = res.get("reference") or {}
    return ref.get("this_robot") or res["case"]


def _k_force(res: dict) -> float | None:
    return res.get("stiffness_force_only_N_per_mm") or res.get("stiffness_N_per_mm")


def factor(a: float, b: float) -> float:
    """How many times the larger of two positive values is the smaller."""
    return max(a, b) / min(a, b)


def conclusion(A: dict, B: dict) -> list[str]:
    """What the two runs' numbers support, in sentences (no judgement they do not carry)."""
    la, lb = label_of(A), label_of(B)
    out = []
    ka, kb = _k_force(A), _k_force(B)
    if ka and kb:
        stiff, soft = (la, lb) if ka >= kb else (lb, la)
        basis = (
            "under the tip force alone"
            if A.get("stiffness_force_only_N_per_mm") and B.get("stiffness_force_only_N_per_mm")
            else "by eq. 11"
        )
        out.append(
            f"{stiff} is {factor(ka, kb):.3g} times as stiff as {soft} {basis} "
            f"(K = {num(ka)} vs {num(kb)} N/mm for {la} vs {lb})."
        )
        ke_a, ke_b = A.get("stiffness_N_per_mm"), B.get("stiffness_N_per_mm")
        if ke_a and ke_b:
            out.append(
                f"By eq. 11 (gravity on): {num(ke_a)} vs {num(ke_b)} N/mm, a factor "
                f"{factor(ke_a, ke_b):.3g}."
            )
        ref = A.get("reference") or {}
        rows = ref.get("rows", {})
        pa, pb = rows.get(la, {}), rows.get(lb, {})
        if pa.get("stiffness_N_per_mm") and pb.get("stiffness_N_per_mm"):
            kpa, kpb = pa["stiffness_N_per_mm"], pb["stiffness_N_per_mm"]
            same = (kpa >= kpb) == (ka >= kb)
            out.append(
                f"The reference ({ref.get('source', 'reference')}) has {num(kpa)} vs {num(kpb)} "
                f"N/mm: a factor {factor(kpa, kpb):.3g}, "
                + ("the same ordering." if same else "the opposite ordering.")
            )
    ba, bb = A.get("compliance_budget"), B.get("compliance_budget")
    if ba and bb:
        softer, other = (B, A) if (kb or 0) <= (ka or 0) else (A, B)
        b_soft, b_other = softer["compliance_budget"], other["compliance_budget"]
        top_name, top = budget_items(b_soft)[0]
        gap = b_soft["total_mm"] - b_other["total_mm"]
        out.append(
            f"Where {label_of(softer)} loses it: {top_name} carries {num(top['mm'])} mm of its "
            f"{num(b_soft['total_mm'])} mm along the load ({100 * top['share']:.0f} %); "
            f"{label_of(other)}'s whole displacement along the load is "
            f"{num(b_other['total_mm'])} mm, so that one "
            + ("part" if top_name.startswith("part") else "joint")
            + f" accounts for {100 * min(top['mm'] / gap, 1.0):.0f} % of the difference."
            if gap > 0
            else ""
        )
        oth_name, oth = budget_items(b_other)[0]
        out.append(
            f"In {label_of(other)} the largest share is {oth_name}'s, "
            f"{100 * oth['share']:.0f} % of {num(b_other['total_mm'])} mm."
        )
    return [s for s in out if s]


def _table1(A: dict, B: dict) -> Table:
    la, lb = label_of(A), label_of(B)
    ref = A.get("reference") or B.get("reference") or {"rows": {}, "source": ""}
    rows_ref = ref.get("rows", {})
    header = (
        "quantity",
        f"{la} (this run)",
        f"{la} (reference)",
        f"{lb} (this run)",
        f"{lb} (reference)",
    )
    others = [k for k in rows_ref if k not in (la, lb)]
    header += tuple(f"{k} (reference)" for k in others)
    ours_key = {
        "tip_displacement_mm": "tip_displacement_magnitude_mm",
        "stiffness_N_per_mm": "stiffness_N_per_mm",
        "von_mises_peak_MPa": "von_mises_peak_MPa",
    }
    rows = []
    for key, title in REFERENCE_COLUMNS:
        rows.append(
            (
                title,
                num(A.get(ours_key[key])),
                ref_cell(rows_ref.get(la, {}).get(key)),
                num(B.get(ours_key[key])),
                ref_cell(rows_ref.get(lb, {}).get(key)),
                *(ref_cell(rows_ref[k].get(key)) for k in others),
            )
        )
    extra = (
        ("stiffness, tip force alone [N/mm]", "stiffness_force_only_N_per_mm"),
        ("stiffness along the load [N/mm]", "stiffness_along_load_N_per_mm"),
        ("total mass [kg]", "total_mass_kg"),
        ("DOFs", "dofs"),
    )
    for title, key in extra:
        if A.get(key) is None and B.get(key) is None:
            continue
        fmt = (lambda v: f"{v:,}") if key == "dofs" else num
        rows.append((title, fmt(A.get(key)), "", fmt(B.get(key)), "", *("" for _ in others)))
    return Table(
        header,
        tuple(rows),
        caption=f"Beside {ref.get('source') or 'the reference'}",
        numeric=(False, *([True] * (len(header) - 1))),
    )


def _budgets(A: dict, B: dict, rows: int = 8) -> list[Block]:
    out: list[Block] = []
    for res in (A, B):
        b = res.get("compliance_budget")
        if not b:
            continue
        items = budget_items(b)[:rows]
        out.append(
            Table(
                ("part / elastic joint", "mm along the load", "share"),
                tuple((k, num(v["mm"]), f"{100 * v['share']:.1f} %") for k, v in items),
                caption=f"{label_of(res)}: compliance budget ({num(b['total_mm'])} mm along "
                "the load, tip force alone)",
                numeric=(False, True, True),
            )
        )
    return out


def _pictures(A: dict, B: dict, out: Path) -> list[Block]:
    """Both runs redrawn at the first run's camera, one deformation scale, one colour range."""
    import meshio

    from fem.output.images import Camera, auto_scale, render_results

    vtus = [Path(r["_folder"]) / "model.vtu" for r in (A, B)]
    if not all(v.is_file() for v in vtus):
        missing = ", ".join(str(v) for v in vtus if not v.is_file())
        return [Paragraph(f"No pictures: {missing} missing (runs with their model.vtu needed).")]
    scales, umax = [], []
    for v in vtus:
        m = meshio.read(v)
        U = np.asarray(m.point_data["displacement"])
        scales.append(auto_scale(m.points, U))
        umax.append(float(np.linalg.norm(U, axis=1).max()))
    scale = min(scales)  # the larger deflection at 5 % of the model, the other to scale
    vm = max(A["von_mises_peak_MPa"], B["von_mises_peak_MPa"])
    cam = Camera.of((A.get("images") or {}).get("camera"))
    pics = []
    for res, v, tag in zip((A, B), vtus, ("a_", "b_"), strict=True):
        pics.append(
            render_results(
                v,
                list(res["von_mises_peak_by_part_MPa"]),
                out,
                label_of(res),
                res.get("analysis_note", "linear static step"),
                cam,
                scale,
                vm,
                max(umax),
                tag,
            )
        )
    blocks: list[Block] = [
        Paragraph(
            f"Both drawn at the same camera, deformation x{scale:.3g}, von Mises 0–{vm:.4g} MPa "
            f"and displacement 0–{max(umax):.4g} mm."
        )
    ]
    for i in range(2):  # von Mises row, displacement row
        blocks.append(
            Figures(
                tuple(
                    Image(p[i].path.name, f"{label_of(r)}: {p[i].caption}")
                    for p, r in zip(pics, (A, B), strict=True)
                )
            )
        )
    return blocks


def compare(a: Path, b: Path, out: Path) -> dict[str, Any]:
    """Write the comparison report of runs ``a`` and ``b`` into ``out``; its summary."""
    A, B = load_run(a), load_run(b)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    la, lb = label_of(A), label_of(B)
    lines = conclusion(A, B)
    blocks: list[Block] = [
        Paragraph(f"Runs: {A['_folder']} ({A['case']}) and {B['_folder']} ({B['case']})."),
        Heading("Conclusion"),
        Bullets(tuple(lines)),
    ]
    notes = sorted({r[k] for r in (A, B) for k in ("analysis_note", "assumptions") if r.get(k)})
    if notes:
        blocks.append(Bullets(tuple(notes)))
    blocks += [Heading("Table 1 side by side"), _table1(A, B)]
    blocks += [Heading("Where the stiffness is lost"), *_budgets(A, B)]
    blocks += [Heading("Pictures"), *_pictures(A, B, out)]
    blocks.append(Heading("Per part"))
    for res in (A, B):
        rows = tuple(
            (
                n,
                num(res["mass_by_part_kg"].get(n)),
                num(vm),
                f"{100 * res['yield_utilisation_by_part'][n]:.1f} %",
            )
            for n, vm in res["von_mises_peak_by_part_MPa"].items()
        )
        blocks.append(
            Table(
                ("part", "mass [kg]", "von Mises peak [MPa]", "of yield"),
                rows,
                caption=label_of(res),
                numeric=(False, True, True, True),
            )
        )
    title = f"{la} vs {lb}"
    (out / "report.md").write_text(to_markdown(title, blocks))
    (out / "report.html").write_text(to_html(title, blocks, out))
    return {"title": title, "conclusion": lines, "out": str(out)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m fem.compare", description=__doc__.split("\n")[0])
    p.add_argument("run_a", type=Path, help="output folder of the first run")
    p.add_argument("run_b", type=Path, help="output folder of the second run")
    p.add_argument("--out", type=Path, default=Path("reports/comparison"))
    args = p.parse_args(argv)
    try:
        res = compare(args.run_a, args.run_b, args.out)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    print(res["title"])
    for line in res["conclusion"]:
        print(f"- {line}")
    print(f"\nwritten: {res['out']}/ (report.md, report.html, a_*.png, b_*.png)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
