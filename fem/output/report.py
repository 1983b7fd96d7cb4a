"""``report.md`` and ``report.html``: the run a designer reads, from one list of blocks.

:func:`report_blocks` turns the results (and, when the run has them, the model's inputs
and the case file's parameters) into :mod:`fem.output.document` blocks; both files are
renderings of the same blocks, so they agree to the digit.  Sections: the headline
numbers and the reference (the ATHENA paper's Table 1) side by side, the pictures, the
compliance budget, stresses per part (principal stresses, shell faces, beam section
forces), reactions per support and connector forces, the self-checks, the inputs, the
timings, and every ``results.json`` value as written (an appendix).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from fem.output.document import (
    Block,
    Bullets,
    Details,
    Heading,
    Image,
    Paragraph,
    Table,
    to_html,
    to_markdown,
)
from fem.output.results import RESULT_KEYS, SUB_UNITS, Results

# the self-check thresholds of fem.solve.analysis (DESIGN.md "Every run checks ...")
EQUILIBRIUM_LIMIT = 1e-6


def num(v: Any, spec: str = ".4g") -> str:
    """A number as reports show it ('–' for none)."""
    return "–" if v is None else format(v, spec)


def _vec(v: list[float] | None, spec: str = ".4g") -> str:
    return "–" if v is None else "[" + ", ".join(format(x, spec) for x in v) + "]"


def _dir(v: list[float]) -> str:
    """A unit direction to three decimals (no −0, no 1e-16 noise)."""
    return "[" + ", ".join(f"{round(x, 3) + 0.0:.3f}" for x in v) + "]"


def ref_cell(v: Any) -> str:
    """A reference value as its source gives it (no rounding): a number, or a range 'a–b'."""
    if isinstance(v, list):
        return "–".join(f"{x:g}" for x in v)
    return "–" if v is None else f"{v:g}"


REFERENCE_COLUMNS = (
    ("tip_displacement_mm", "displacement [mm]"),
    ("stiffness_N_per_mm", "stiffness K = F/δ [N/mm]"),
    ("von_mises_peak_MPa", "von Mises peak [MPa]"),
)


def reference_table(res: dict) -> Table:
    """This run beside the reference rows (e.g. the ATHENA paper's Table 1)."""
    ref = res["reference"]
    ours = {
        "tip_displacement_mm": res["tip_displacement_magnitude_mm"],
        "stiffness_N_per_mm": res["stiffness_N_per_mm"],
        "von_mises_peak_MPa": res["von_mises_peak_MPa"],
    }
    rows = [(f"this run ({res['case']}), eq. 11", *(num(ours[k]) for k, _ in REFERENCE_COLUMNS))]
    if res.get("stiffness_force_only_N_per_mm") is not None:
        d = res["tip_displacement_force_only_mm"]
        rows.append(
            (
                "this run, tip force alone",
                num(sum(x * x for x in d) ** 0.5),
                num(res["stiffness_force_only_N_per_mm"]),
                "",
            )
        )
    for label, vals in ref["rows"].items():
        mark = " (the same robot)" if label == ref.get("this_robot") else ""
        rows.append((f"{label}{mark}", *(ref_cell(vals.get(k)) for k, _ in REFERENCE_COLUMNS)))
    return Table(
        ("", *(t for _, t in REFERENCE_COLUMNS)),
        tuple(rows),
        caption=f"Beside {ref['source']}",
        numeric=(False, True, True, True),
    )


def budget_items(b: dict) -> list[tuple[str, dict]]:
    """Parts and elastic joints of a compliance budget, largest share first."""
    items = [(f"part {k}", v) for k, v in b["parts"].items()]
    items += [(f"joint {k}", v) for k, v in b["joints"].items()]
    return sorted(items, key=lambda kv: -kv[1]["mm"])


def budget_table(b: dict, rows: int = 12) -> Table:
    """Where the stiffness is lost: share of the tip displacement along the load."""
    items = budget_items(b)
    out = [(k, f"{v['mm']:.4g}", f"{100 * v['share']:.1f} %") for k, v in items[:rows]]
    if len(items) > rows:
        rest = items[rows:]
        mm = sum(v["mm"] for _, v in rest)
        share = sum(v["share"] for _, v in rest)
        out.append((f"{len(rest)} others", f"{mm:.4g}", f"{100 * share:.1f} %"))
    return Table(
        ("part / elastic joint", "mm along the load", "share"),
        tuple(out),
        caption=(
            f"Compliance budget (tip force alone; F·δ = 2U): {b['total_mm']:.4g} mm along the "
            f"load, closure {b['closure_error']:.1e}"
        ),
        numeric=(False, True, True),
    )


def tip_stiffness_table(t: dict) -> Table:
    """The tip stiffness from the unit loads: along the load, lateral, principal."""
    rows = []
    if "along_load_N_per_mm" in t:
        rows += [
            ("along the load 1/(aᵀC a) [N/mm]", num(t["along_load_N_per_mm"])),
            (
                "|F|/|δ| of the force alone, 1/|C a| [N/mm]",
                num(t["force_over_displacement_N_per_mm"]),
            ),
            *(
                (f"lateral, along {_dir(d)} [N/mm]", num(k))
                for d, k in zip(t["lateral_directions"], t["lateral_N_per_mm"], strict=True)
            ),
        ]
    rows += [
        (f"principal {i + 1}, along {_dir(d)} [N/mm]", num(k))
        for i, (k, d) in enumerate(
            zip(
                t["principal_translational_N_per_mm"],
                t["principal_translational_directions"],
                strict=True,
            )
        )
    ]
    if "principal_rotational_Nmm_per_rad" in t:
        rows += [
            (f"rotational {i + 1}, about {_dir(d)} [N·mm/rad]", num(k))
            for i, (k, d) in enumerate(
                zip(
                    t["principal_rotational_Nmm_per_rad"],
                    t["principal_rotational_axes"],
                    strict=True,
                )
            )
        ]
    caption = (
        f"Tip stiffness from {t['dofs']} unit loads on the step's factorisation ({t['dofs']}×"
        f"{t['dofs']} compliance C, symmetry error {t['symmetry_error']:.1e}, "
        f"{'positive definite' if t['positive_definite'] else 'NOT positive definite'}; "
        "rotations free under a force: principal values of C_tt⁻¹)"
    )
    c = t.get("self_check")
    if c and not c["passed"]:
        caption += (
            f". UNCERTAIN: the unit loads solved only to a residual of {max(c['residual']):.1e}"
            f" / equilibrium {max(c['equilibrium_error']):.1e} (limit {c['tolerance']:.0e})"
        )
    return Table(("stiffness", "value"), tuple(rows), caption=caption, numeric=(False, True))


def load_case_table(cases: dict) -> Table:
    """One row per load case of the run."""
    rows = tuple(
        (
            name,
            num(c.get("tip_displacement_magnitude_mm")),
            num(c.get("stiffness_N_per_mm")),
            num(c.get("von_mises_peak_MPa")),
            f"{c['residual']:.1e} / {c['equilibrium_error']:.1e}",
        )
        for name, c in cases.items()
    )
    return Table(
        (
            "load case",
            "tip |δ| [mm]",
            "K = F/δ [N/mm]",
            "peak von Mises [MPa]",
            "residual / equilibrium",
        ),
        rows,
        caption="Load cases, each solved on the step's factorisation",
        numeric=(False, True, True, True, True),
    )


def stiffness_map_table(m: dict) -> Table:
    """Stiffness over the workspace (a plugin's map): range of each quantity."""
    names = {
        "K_axis_N_per_mm": "along the instrument axis",
        "K_force_over_displacement_N_per_mm": "|F|/|δ| of an axial force",
        "K_lateral_1_N_per_mm": "lateral (horizontal)",
        "K_lateral_2_N_per_mm": "lateral (second)",
        "K_principal_1_N_per_mm": "softest principal",
    }
    rows = tuple(
        (
            label,
            num(m[k]["min"]),
            num(m[k]["median"]),
            num(m[k]["max"]),
            _vec(m[k]["softest_at_mm"]),
        )
        for k, label in names.items()
        if k in m
    )
    return Table(
        ("tip stiffness [N/mm]", "min", "median", "max", "softest at [mm]"),
        rows,
        caption=(
            f"Tip stiffness over the workspace: {m['poses_ok']} poses of a "
            f"{m['grid']['step']:g} mm grid solved "
            f"({m['values'].get('structure.fidelity', '')} model), "
            f"{m['poses_failed']} failed (their models could not be built or solved; marked "
            f"in the pictures), {m['outside_workspace']} grid points outside the workspace; "
            f"{m['seconds']:.1f} s"
        ),
        numeric=(False, True, True, True, False),
    )


def _headline(res: dict) -> Table:
    load = None if res["load_N"] is None else sum(x * x for x in res["load_N"]) ** 0.5
    rows = [
        ("tip displacement δ [mm]", num(res["tip_displacement_magnitude_mm"])),
        ("tip displacement [x, y, z] [mm]", _vec(res["tip_displacement_mm"])),
        ("tip load F [N]", num(load)),
        ("stiffness K = F/δ [N/mm] (eq. 11)", num(res["stiffness_N_per_mm"])),
        ("stiffness along the load F²/(F·δ) [N/mm]", num(res["stiffness_along_load_N_per_mm"])),
    ]
    if res.get("stiffness_force_only_N_per_mm") is not None:
        d = res["tip_displacement_force_only_mm"]
        rows += [
            ("tip displacement, force alone [mm]", num(sum(x * x for x in d) ** 0.5)),
            ("stiffness K, force alone [N/mm]", num(res["stiffness_force_only_N_per_mm"])),
            (
                "stiffness along the load, force alone [N/mm]",
                num(res["stiffness_force_only_along_load_N_per_mm"]),
            ),
        ]
    rows += [
        ("peak von Mises [MPa]", num(res["von_mises_peak_MPa"])),
        ("largest displacement [mm]", num(res["max_displacement_mm"])),
        ("total mass [kg]", num(res["total_mass_kg"])),
        (
            "DOFs / unknowns / elements",
            f"{res['dofs']:,} / {res['unknowns']:,} / {res['elements']:,}",
        ),
        ("solver", str(res["solver"].get("method"))),
    ]
    return Table(("quantity", "value"), tuple(rows), numeric=(False, True))


def _parts_table(res: dict) -> Table:
    rows = []
    for name, vm in res["von_mises_peak_by_part_MPa"].items():
        s1, s3 = res["principal_stress_range_by_part_MPa"].get(name, (None, None))
        rows.append(
            (
                name,
                res["element_type_by_part"][name],
                f"{res['elements_by_part'][name]:,}",
                num(res["mass_by_part_kg"][name]),
                num(res["weight_by_part_N"][name]),
                num(vm),
                num(res["von_mises_integration_point_peak_by_part_MPa"][name]),
                num(s1),
                num(s3),
                f"{res['yield_utilisation_by_part'][name] * 100:.1f} %",
            )
        )
    rows.append(
        (
            "total",
            "",
            f"{res['elements']:,}",
            num(res["total_mass_kg"]),
            num(sum(res["weight_by_part_N"].values())),
            num(res["von_mises_peak_MPa"]),
            "",
            "",
            "",
            "",
        )
    )
    return Table(
        (
            "part",
            "element",
            "elements",
            "mass [kg]",
            "weight [N]",
            "von Mises peak [MPa]",
            "integration-point peak [MPa]",
            "σ1 max [MPa]",
            "σ3 min [MPa]",
            "of yield",
        ),
        tuple(rows),
        caption="Per part (von Mises and principal stresses node-averaged for solids, the "
        "worse shell face, beam fibres at the element ends)",
        numeric=(False, False, *([True] * 8)),
    )


def _stress_blocks(res: dict) -> list[Block]:
    out: list[Block] = [_parts_table(res)]
    faces = res.get("shell_von_mises_by_face_MPa")
    if faces:
        out.append(
            Table(
                ("shell part", "bottom face [MPa]", "mid-surface [MPa]", "top face [MPa]"),
                tuple(
                    (n, num(f["bottom"]), num(f["mid"]), num(f["top"])) for n, f in faces.items()
                ),
                caption="Shell von Mises peak per layer (bottom: −t/2 along the element normal)",
                numeric=(False, True, True, True),
            )
        )
    beams = res.get("beam_section_force_range_by_part")
    if beams:
        keys = ("N", "Vy", "Vz", "T", "My", "Mz")
        out.append(
            Table(
                ("beam part", "N [N]", "Vy [N]", "Vz [N]", "T [N·mm]", "My [N·mm]", "Mz [N·mm]"),
                tuple(
                    (n, *(f"{num(f[k][0])} … {num(f[k][1])}" for k in keys))
                    for n, f in beams.items()
                ),
                caption="Beam section forces, min … max over the element ends (local frame: x "
                "along the beam, y the orientation n1)",
                numeric=(False, *([True] * 6)),
            )
        )
    return out


def _joint_blocks(res: dict, types: dict[str, str]) -> list[Block]:
    out: list[Block] = []
    reac = res.get("reaction_by_support") or {}
    if reac:
        out.append(
            Table(
                ("support", "fx fy fz [N]", "mx my mz [N·mm] (about the origin)"),
                (
                    *((n, _vec(v[:3]), _vec(v[3:])) for n, v in reac.items()),
                    ("sum", _vec(res["reaction_sum_N"]), _vec(res["reaction_moment_sum_Nmm"])),
                ),
                caption="Reactions per support",
            )
        )
    joints = res.get("joints") or {}
    if joints:  # a generated model's joint table (the robot's joints by their paper names)
        out.append(
            Table(
                ("joint", "type", "bodies", "at [mm]", "axis"),
                tuple(
                    (
                        name,
                        j["type"] + (" (active, locked)" if j.get("active") else ""),
                        " – ".join(j.get("bodies", [])),
                        _vec(j.get("point_mm"), ".6g"),
                        _vec(j.get("axis"), ".4f")
                        + (f", {_vec(j['axis_b'], '.4f')}" if "axis_b" in j else ""),
                    )
                    for name, j in joints.items()
                ),
                caption="Joints",
            )
        )
    forces = res.get("connector_forces")
    if forces:
        rows = []
        for name, f in forces.items():
            j = joints.get(name, {})
            kind = j.get("type") or types.get(name, "")
            if j.get("active"):
                kind += " (active, locked)"
            rows.append((name, kind, _vec(f[:3]), _vec(f[3:])))
        out.append(
            Table(
                ("connector", "type", "fx fy fz [N]", "mx my mz [N·mm]"),
                tuple(rows),
                caption="Connector forces (connector frame, on end b, moment about b)",
            )
        )
    motion = res.get("connector_motion")
    if motion:
        out.append(
            Details(
                "Connector relative motion (b with respect to a, connector frame)",
                (
                    Table(
                        ("connector", "ux uy uz [mm]", "rx ry rz [rad]"),
                        tuple((n, _vec(m[:3]), _vec(m[3:])) for n, m in motion.items()),
                    ),
                ),
            )
        )
    return out


def _checks(res: dict) -> list[Block]:
    residual_limit = res["solver"].get("check_tolerance", EQUILIBRIUM_LIMIT)
    rows = [
        (
            "equilibrium |Σ reactions + Σ loads| / |Σ loads|",
            f"{res['equilibrium_error']:.2e}",
            f"< {EQUILIBRIUM_LIMIT:g}",
            "passed" if res["equilibrium_error"] < EQUILIBRIUM_LIMIT else "FAILED",
        ),
        (
            "residual |K u − f| / |f|",
            f"{res['residual']:.2e}",
            f"< {residual_limit:g}",
            "passed" if res["residual"] < residual_limit else "FAILED",
        ),
    ]
    b = res.get("compliance_budget")
    if b:
        rows.append(
            (
                # Clapeyron's F·δ = 2U holds to the accuracy of the solve: the residual's limit
                "compliance budget closure (Σ 2U_i/F vs δ along F)",
                f"{b['closure_error']:.2e}",
                f"< {residual_limit:g}",
                "passed" if b["closure_error"] < residual_limit else "FAILED",
            )
        )
    out: list[Block] = [
        Table(("self-check", "value", "limit", ""), tuple(rows), caption="Self-checks"),
        Paragraph(
            "The model was checked for mechanisms before the solve (a near-singular reduced "
            "matrix stops the run and names the part or joint that can move)."
        ),
    ]
    if res["warnings"]:
        out += [Heading("Warnings", 3), Bullets(tuple(res["warnings"]))]
    return out


def _input_blocks(inputs: dict, parameters: list[tuple[str, str, str, str]]) -> list[Block]:
    out: list[Block] = []
    parts = inputs.get("parts", [])
    if parts:
        out.append(
            Table(
                (
                    "part",
                    "element",
                    "elements",
                    "nodes",
                    "material",
                    "E [MPa]",
                    "ν",
                    "density [t/mm³]",
                    "yield [MPa]",
                    "section / thickness",
                    "source",
                ),
                tuple(
                    (
                        p["part"],
                        p["element"],
                        f"{p['elements']:,}",
                        f"{p['nodes']:,}",
                        p["material"],
                        num(p["E_MPa"]),
                        num(p["nu"]),
                        num(p["density_t_per_mm3"]),
                        num(p["yield_MPa"]),
                        p["section"]
                        or (f"t = {p['thickness_mm']:g} mm" if p["thickness_mm"] else ""),
                        p["source"],
                    )
                    for p in parts
                ),
                caption="Parts, elements and materials",
            )
        )
    tables = (
        (
            "loads",
            ("load", "type", "applied to", "total [N | MPa | mm/s²]"),
            lambda r: (
                r["load"],
                r["type"],
                f"{r['nodes']} nodes"
                if "nodes" in r
                else (f"{r['facets']} facets" if "facets" in r else "every part"),
                _vec(r["total"]) if isinstance(r["total"], list) else num(r["total"]),
            ),
        ),
        (
            "supports",
            ("support", "nodes", "prescribed"),
            lambda r: (r["support"], str(r["nodes"]), r["fixed"]),
        ),
        (
            "connectors",
            ("connector", "type", "at [mm]", "axis", "bearing stiffness"),
            lambda r: (
                r["connector"],
                r["type"],
                _vec(r["at_mm"], ".6g"),
                _vec(r["axis"], ".4f"),
                ", ".join(f"{k} {v:g}" for k, v in r["stiffness"].items()) or "rigid",
            ),
        ),
        (
            "couplings",
            ("coupling", "type", "nodes", "reference point [mm]"),
            lambda r: (
                r["coupling"],
                r["type"],
                str(r["nodes"]),
                _vec(r["reference_point_mm"], ".6g"),
            ),
        ),
        (
            "ties",
            ("tie", "slave nodes", "master facets", "tolerance [mm]"),
            lambda r: (
                r["tie"],
                str(r["slave_nodes"]),
                str(r["master_facets"]),
                num(r["tolerance_mm"]),
            ),
        ),
    )
    for key, header, row in tables:
        items = inputs.get(key, [])
        if not items:
            continue
        t = Table(header, tuple(row(r) for r in items), caption=key.capitalize())
        out.append(t if len(items) <= 40 else Details(f"{key.capitalize()} ({len(items)})", (t,)))
    if parameters:
        out.append(
            Details(
                f"Case-file parameters ({len(parameters)}), with their comments",
                (Table(("key", "value", "comment", "from"), tuple(parameters)),),
            )
        )
    return out


def _flatten(v: Any, key: str = "") -> list[tuple[str, str]]:
    if isinstance(v, dict) and v:
        return [kv for k, x in v.items() for kv in _flatten(x, f"{key}.{k}" if key else str(k))]
    return [(key, json.dumps(v, ensure_ascii=False))]


# name endings that state a unit (``frequencies_Hz``, ``K_axis_N_per_mm``), compound first
_UNIT_SUFFIXES = (
    ("_N_per_mm", "N/mm"),
    ("_Nmm_per_rad", "N·mm/rad"),
    ("_Nmm", "N·mm"),
    ("_mJ", "mJ"),
    ("_mm", "mm"),
    ("_MPa", "MPa"),
    ("_Hz", "Hz"),
    ("_percent", "%"),
    ("_kg", "kg"),
    ("_N", "N"),
    ("_s", "s"),
    ("_deg", "°"),
    ("_rad", "rad"),
)


_UNIT_OF_SUFFIX = dict(_UNIT_SUFFIXES)


def _named_unit(name: str) -> str | None:
    if f"_{name}" in _UNIT_OF_SUFFIX:  # a key that is a unit (``parts.l4.mm``)
        return _UNIT_OF_SUFFIX[f"_{name}"]
    return next((u for suf, u in _UNIT_SUFFIXES if name.endswith(suf) and name != suf), None)


def _row_units(flat: list[tuple[str, str]], family: str, family_unit: str) -> list[str]:
    """The unit of each flattened key of the results entry ``family``: the one
    :data:`fem.output.results.SUB_UNITS` gives its member, else the one the nearest name
    below the entry states (``dynamics.frequencies_Hz``,
    ``stiffness_map.K_axis_N_per_mm.min``), else the entry's units (a nested value's
    parts share them: ``connector_forces.R1R``, "N, N·mm")."""
    sub = SUB_UNITS.get(family, {})
    out = []
    for key, _ in flat:
        parts = key.split(".")[1:]
        named = next((u for c in reversed(parts) if (u := _named_unit(c))), None)
        out.append(sub.get(parts[0], named) if parts and parts[0] in sub else named)
    return [family_unit if u is None else u for u in out]


def appendix(res: dict) -> Details:
    """Every ``results.json`` value exactly as written (the contract, with its units: a
    nested value's own where its name states it)."""
    rows = []
    for k, v in res.items():
        flat = _flatten(v, k)
        units = _row_units(flat, k, RESULT_KEYS.get(k, ("", ""))[0])
        rows += [(key, value, u) for (key, value), u in zip(flat, units, strict=True)]
    return Details(
        f"Every results.json value ({len(rows)})",
        (Table(("key", "value", "unit"), tuple(rows)),),
    )


def report_blocks(
    results: Results | dict,
    images: list[tuple[str, str]],
    description: str = "",
    extra: str = "",
    inputs: dict | None = None,
    parameters: list[tuple[str, str, str, str]] | None = None,
) -> list[Block]:
    """The report of one run as blocks (``images``: ``(file, caption)`` beside the report)."""
    res = results.to_dict() if isinstance(results, Results) else results
    out: list[Block] = []
    if description:
        out.append(Paragraph(description.strip()))
    notes = [res[k] for k in ("analysis_note", "assumptions") if res.get(k)]
    if notes:
        out.append(Bullets(tuple(notes)))
    out += [Heading("Results"), _headline(res)]
    if res.get("reference"):
        out.append(reference_table(res))
    if "compliance_budget" in res:
        out.append(budget_table(res["compliance_budget"]))
    if "tip_stiffness" in res:
        out.append(tip_stiffness_table(res["tip_stiffness"]))
    if res.get("load_cases"):
        out.append(load_case_table(res["load_cases"]))
    if res.get("stiffness_map"):
        out.append(stiffness_map_table(res["stiffness_map"]))
    conv = res.get("mesh_convergence")
    if conv:
        out.append(convergence_paragraph(conv))
    if extra:
        out.append(Paragraph(extra.strip()))
    if images:
        out.append(Heading("Pictures"))
        out += [Image(f, c) for f, c in images]
    out += [Heading("Stresses"), *_stress_blocks(res)]
    types = {c["connector"]: c["type"] for c in (inputs or {}).get("connectors", [])}
    joint_blocks = _joint_blocks(res, types)
    if joint_blocks:
        out += [Heading("Supports and joints"), *joint_blocks]
    out += [Heading("Self-checks"), *_checks(res)]
    if inputs or parameters:
        out += [Heading("Inputs"), *_input_blocks(inputs or {}, parameters or [])]
    out += [
        Heading("Timings"),
        Table(
            ("stage", "wall time [s]"),
            tuple((k, f"{v:.2f}") for k, v in res["timings_s"].items()),
            numeric=(False, True),
        ),
        Paragraph("Versions: " + ", ".join(f"{k} {v}" for k, v in res["versions"].items())),
        Heading("Appendix"),
        appendix(res),
    ]
    return out


def convergence_paragraph(conv: dict) -> Paragraph:
    """What the case's mesh-convergence study says of this mesh."""
    if not conv.get("applies"):
        return Paragraph(f"Mesh convergence: {conv.get('reason', 'no study for this model')}.")
    text = f"Mesh convergence ({conv['study']}): "
    if "discretisation_error" in conv:
        text += (
            f"K∞ = {conv['K_extrapolated_N_per_mm']:.5g} N/mm by Richardson extrapolation "
            f"(observed order {conv['observed_order']:.2f}); this mesh is "
            f"{100 * conv['discretisation_error']:.2f} % from it"
        )
    else:
        text += f"no Richardson estimate ({conv.get('richardson', '')})"
    if "last_change" in conv:
        text += f"; K changed {100 * conv['last_change']:.2f} % from the next coarser level"
    if "next_change" in conv:
        text += f" and changes {100 * conv['next_change']:.2f} % on the next finer one"
    return Paragraph(text + ".")


def write_reports(
    folder: Path,
    results: Results,
    images: list[tuple[str, str]],
    description: str = "",
    extra: str = "",
    inputs: dict | None = None,
    parameters: list[tuple[str, str, str, str]] | None = None,
) -> list[Path]:
    """Write ``report.md`` and ``report.html`` (images embedded) into ``folder``."""
    blocks = report_blocks(results, images, description, extra, inputs, parameters)
    title = f"{results.case}: structural analysis"
    md, page = Path(folder) / "report.md", Path(folder) / "report.html"
    md.write_text(to_markdown(title, blocks))
    page.write_text(to_html(title, blocks, Path(folder)))
    return [md, page]
