"""``python -m fem.run CASE.yaml [--out DIR] [--set key=value ...]`` — the main job.

Writes ``results.json``, ``model.vtu``, PNG images and ``report.md`` into
``reports/<case name>/`` (or ``--out``) and prints a summary.  Bad input exits
with status 2 and a message saying what, where and what to do; the output
folder is written to a temporary sibling first and moved into place only when
everything succeeded, so a failed run leaves nothing half-written.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from fem import casefile
from fem.errors import InputError, SolverError
from fem.output import jsonio

EXIT_INPUT = 2
EXIT_SOLVER = 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT: what a shell reports for a program stopped by Ctrl-C


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m fem.run", description=__doc__.split("\n")[0])
    p.add_argument("case", type=Path, help="case file (YAML)")
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default reports/<case name>)"
    )
    casefile.add_set_argument(p, "mesh.size=3")
    p.add_argument("--no-images", action="store_true", help="skip the PNG images")
    p.add_argument(
        "--check",
        action="store_true",
        help="mesh the model and draw it with its boundary conditions (parts.png); no solve",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def summary_table(res: dict) -> str:
    """A short fixed-width summary for the terminal."""

    def fmt(v, spec):
        return "-" if v is None else format(v, spec)

    rows = [
        ("case", res["case"]),
        ("DOFs / elements", f"{res['dofs']:,} / {res['elements']:,}"),
        ("solver", res["solver"].get("method", "?")),
        ("tip displacement |δ|", f"{fmt(res['tip_displacement_magnitude_mm'], '.5g')} mm"),
        (
            "tip load |F|",
            "-" if res["load_N"] is None else f"{sum(x * x for x in res['load_N']) ** 0.5:.5g} N",
        ),
        ("stiffness K = |F|/|δ|", f"{fmt(res['stiffness_N_per_mm'], '.5g')} N/mm"),
        ("peak von Mises", f"{res['von_mises_peak_MPa']:.4g} MPa"),
    ]
    rows += [
        (
            f"  {k} ({res['element_type_by_part'][k]}, {res['mass_by_part_kg'][k]:.4g} kg)",
            f"{v:.4g} MPa ({res['yield_utilisation_by_part'][k] * 100:.1f} % of yield)",
        )
        for k, v in res["von_mises_peak_by_part_MPa"].items()
    ]
    rows += [
        ("total mass", f"{res['total_mass_kg']:.4g} kg"),
        ("equilibrium error", f"{res['equilibrium_error']:.2e}"),
        ("residual", f"{res['residual']:.2e}"),
    ]
    if "stiffness_force_only_N_per_mm" in res:
        rows.append(("K from the force alone", f"{res['stiffness_force_only_N_per_mm']:.5g} N/mm"))
    t = res.get("tip_stiffness")
    if t and "along_load_N_per_mm" in t:
        lat = " / ".join(f"{k:.4g}" for k in t["lateral_N_per_mm"])
        rows.append(
            (
                "tip stiffness (unit loads)",
                f"{t['along_load_N_per_mm']:.5g} N/mm along the load, lateral {lat} N/mm",
            )
        )
    m = res.get("stiffness_map")
    if m and "K_axis_N_per_mm" in m:
        k = m["K_axis_N_per_mm"]
        rows.append(
            (
                "stiffness map",
                f"{m['poses_ok']} poses ({m['poses_failed']} failed): K along the axis "
                f"{k['min']:.4g}-{k['max']:.4g} N/mm, median {k['median']:.4g}",
            )
        )
    d = res.get("dynamics")
    if d:
        lam = d["lowest_buckling_factor"]
        rows.append(
            (
                "frequencies (beam model)",
                ", ".join(f"{f:.4g}" for f in d["frequencies_Hz"][:3])
                + " Hz; lowest buckling factor "
                + ("none" if lam is None else f"{lam:.4g}"),
            )
        )
    nl = res.get("nonlinear")
    # the record says which model it came from: a beam-fidelity one, or the run's own
    which = "beam model" if "beam-fidelity" in (nl or {}).get("model", "") else "this model"
    if nl and "difference_percent" in nl:
        rows.append(
            (
                f"nonlinear step ({which})",
                f"tip {np.linalg.norm(nl['tip_displacement_mm']):.6g} mm, "
                f"{nl['difference_percent']:+.3g} % from the linear step "
                f"({nl['difference_vector_percent']:.3g} % as a vector)",
            )
        )
    elif nl:
        rows.append((f"nonlinear step ({which})", f"not run: {nl['skipped']}"))
    if "compliance_budget" in res:
        b = res["compliance_budget"]
        top = sorted([*b["parts"].items(), *b["joints"].items()], key=lambda kv: -kv[1]["share"])[
            :3
        ]
        rows.append(
            (
                "compliance budget",
                ", ".join(f"{k} {100 * v['share']:.0f} %" for k, v in top)
                + " of the tip displacement along the load",
            )
        )
    ref = res.get("reference")
    if ref:
        for label, vals in ref["rows"].items():
            cells = []
            for key, unit in (
                ("tip_displacement_mm", "mm"),
                ("stiffness_N_per_mm", "N/mm"),
                ("von_mises_peak_MPa", "MPa"),
            ):
                v = vals.get(key)
                cells.append("-".join(f"{x:g}" for x in v) if isinstance(v, list) else f"{v:g}")
                cells[-1] += f" {unit}"
            rows.append((f"paper Table 1: {label}", ", ".join(cells)))
    rows += [tuple(r) for r in res.get("summary", [])]
    rows += [("warning", w) for w in res["warnings"]]
    w = max(len(r[0]) for r in rows)
    return "\n".join(f"{a:<{w}}  {b}" for a, b in rows)


def check_summary(name: str, model, warnings: list[str]) -> dict:
    """What ``--check`` reports of a model it did not solve: sizes, parts, conditions."""
    from fem.solve.analysis import build_dofmap

    return {
        "case": name,
        "solved": False,
        "nodes": int(model.points.shape[0]),
        "dofs": int(build_dofmap(model).n_dofs),
        "elements_by_part": {p.name: int(p.cells.shape[0]) for p in model.parts},
        "element_type_by_part": {p.name: p.kind for p in model.parts},
        "supports": [s.name for s in model.supports],
        "loads": [ld.name for ld in model.loads] + (["gravity"] if model.gravity else []),
        "couplings": len(model.kinematic_couplings) + len(model.distributing_couplings),
        "connectors": {c.name: c.type for c in model.connectors},
        "warnings": warnings,
    }


def check_table(res: dict) -> str:
    """The terminal lines of a ``--check`` run."""
    rows = [
        ("case", f"{res['case']} (model check: not solved)"),
        ("nodes / DOFs", f"{res['nodes']:,} / {res['dofs']:,}"),
        *(
            (f"  {k} ({res['element_type_by_part'][k]})", f"{v:,} elements")
            for k, v in res["elements_by_part"].items()
        ),
        ("supports", ", ".join(res["supports"]) or "none"),
        ("loads", ", ".join(res["loads"]) or "none"),
        ("couplings / connectors", f"{res['couplings']} / {len(res['connectors'])}"),
        *(("warning", w) for w in res["warnings"]),
    ]
    w = max(len(r[0]) for r in rows)
    return "\n".join(f"{a:<{w}}  {b}" for a, b in rows)


def _import_renderers() -> None:
    """Import pyvista's plotting and matplotlib (1.3 s of bytecode on a cold start)."""
    try:
        import matplotlib.pyplot  # noqa: F401
        import pyvista.plotting  # noqa: F401
    except Exception:  # the images stage reports a missing or broken renderer itself
        pass


def _warm_renderers() -> None:
    """Import the renderers in a background thread while the model is solved.

    The solve is mostly compiled code that releases the GIL (PARDISO, sparse products), so
    the imports overlap it instead of adding to the images stage; Python's import lock
    makes the images stage wait for a half-done import rather than repeat it.
    """
    import threading

    if "pyvista.plotting" not in sys.modules:
        threading.Thread(target=_import_renderers, name="import-renderers", daemon=True).start()


def run(
    case_path: Path,
    out: Path | None = None,
    overrides: list[str] | None = None,
    images: bool = True,
    quiet: bool = False,
    check: bool = False,
) -> dict:
    """Run one case end to end; return the results mapping. Raises InputError/SolverError.

    A case with ``architecture:`` is generated by its plugin (``fem.case.generated``),
    written as a plain case into the output and solved from there, so the written
    ``model.yaml`` reruns to the same numbers.  ``check``: build and draw the model
    (``parts.png``) without solving; the mapping then holds the model's statistics.
    """
    return run_case(case_path, out, overrides, images, quiet, check)[0]


def run_case(
    case_path: Path,
    out: Path | None = None,
    overrides: list[str] | None = None,
    images: bool = True,
    quiet: bool = False,
    check: bool = False,
    data: dict | None = None,
    lines=None,
):
    """:func:`run`, returning ``(results mapping, Solution | None, Model | None)``;
    ``data``/``lines``: the case's mapping and line table when it is not read from
    ``case_path`` (the Python API's variants)."""
    from fem import casefile, plausibility
    from fem.api import tip_unit_loads
    from fem.case import generated
    from fem.case.build import build_model, mesh_warnings
    from fem.case.schema import load_case, parse
    from fem.output import folder
    from fem.output.images import Camera, auto_scale, render_parts, render_results
    from fem.output.inputs import model_inputs, parameter_rows
    from fem.output.plots import budget_chart, section_force_chart
    from fem.output.report import write_reports
    from fem.output.results import build_results
    from fem.output.vtu import vtu_mesh
    from fem.progress import Timer
    from fem.solve.analysis import analyse

    timer = Timer(None if quiet else sys.stderr)
    case_path = Path(case_path)
    gen = build = None
    with timer.stage("read case"):
        if data is None:
            data, lines = casefile.read(case_path)
        if overrides:
            data = casefile.apply_overrides(data, overrides, lines)
        lines0 = lines  # the case file's own lines (and --set marks), for the report
        if isinstance(data, dict) and "architecture" in data:
            build = generated.builder(
                data["architecture"], casefile.where(case_path, lines, ("architecture",))
            )
        else:
            case = parse(data, case_path, lines)
    if build is not None:
        with timer.stage("geometry", f"architecture {data['architecture']}"):
            gen = build(case_path, data, lines)
        name = gen.data["name"]
    else:
        name = case.name
    out = Path(out) if out is not None else Path("reports") / name
    folder.check(out, case_path)  # refuse a folder a run may not write before any work
    with folder.writing(out, case_path, name) as tmp:
        source = case_path
        if gen is not None:
            with timer.stage("write model"):
                header = (
                    f"# Generated by athena-fem from {case_path.name} (architecture "
                    f"{data['architecture']}): a plain case. 'python -m fem.run model.yaml' "
                    "reproduces the results\n# of that run without the robot plugin.\n"
                )
                source = generated.write_plain_case(gen, tmp, header)
                case, lines = load_case(source)
        with timer.stage("mesh"):
            model = build_model(case, source, lines)
        notes = (gen.warnings if gen else []) + mesh_warnings(case)
        notes += plausibility.input_warnings(model)
        for note in notes:
            timer.warn(note)
        gen_results = gen.results if gen is not None else {}
        analysis_note = gen_results.get("analysis_note", "linear static step")
        camera = Camera.of(case.output.camera)
        if check:
            with timer.stage("images", "parts and boundary conditions"):
                render_parts(model, tmp, name, camera, f"{analysis_note}; model check: not solved")
            stats = check_summary(name, model, notes)
            jsonio.write(tmp / "check.json", stats)
            written = sorted(p.name for p in tmp.iterdir())
            stats = {**stats, "output_dir": str(out), "files_written": written, "summary": []}
            return stats, None, model
        if case.step.type in ("frequency", "buckling") or case.step.nlgeom:
            step = {"frequency": _frequency_step, "buckling": _buckling_step}.get(
                case.step.type, _nonlinear_step
            )
            d = step(case, model, tmp, name, notes, timer, images, camera)
            written = sorted(p.name for p in tmp.iterdir())
            return (
                {**d, "output_dir": str(out), "files_written": written, "summary": []},
                None,
                model,
            )
        if images and case.output.images:  # not during assembly: that holds the GIL
            timer.on_stage("factorize", _warm_renderers)
        sol = analyse(
            model,
            case.solver.method,
            timer,
            case.solver.rtol,
            unit_loads=tip_unit_loads(model, case),
            unit_loads_optional=case.output.tip_stiffness is None,
        )
        res = build_results(name, sol, case.output.tip, notes)
        for note in res.warnings[len(notes) :]:
            timer.warn(note)
        if gen is not None:
            res = res.with_extra(gen.results)
        pictures = []
        draw = images and case.output.images
        with timer.stage("write vtu", "beside the images" if draw else ""):
            mesh = vtu_mesh(sol)
            # meshio's writing is mostly zlib, which releases the GIL: it runs in a thread
            # while the images render (at 220k DOFs this stage went from 0.53 s to 0.01 s,
            # the images' from 1.62 s to 1.66 s)
            writer = ThreadPoolExecutor(1, thread_name_prefix="write-vtu")
            vtu_written = writer.submit(mesh.write, tmp / "model.vtu")
        try:
            if draw:
                with timer.stage("images"):
                    scale = case.output.deformation_scale or auto_scale(
                        model.points, np.nan_to_num(sol.displacement)
                    )
                    pictures = render_results(
                        mesh,
                        [p.name for p in model.parts],
                        tmp,
                        name,
                        analysis_note,
                        camera,
                        scale,
                    )
                    pictures.append(render_parts(model, tmp, name, camera, analysis_note))
                    res_now = res.to_dict()
                    if "compliance_budget" in res_now:
                        pictures.append(
                            budget_chart(res_now["compliance_budget"], tmp / "budget.png", name)
                        )
                    chart = section_force_chart(
                        model, sol.stresses, tmp / "section_forces.png", name
                    )
                    if chart is not None:
                        pictures.append(chart)
                res = res.with_extra(
                    {
                        "images": {
                            "files": [p.path.name for p in pictures],
                            "deformation_scale": scale,
                            "camera": dataclasses.asdict(camera),
                        }
                    }
                )
        finally:  # the VTU is complete (or its error raised) before the folder is kept
            with timer.stage("write vtu"):
                try:
                    vtu_written.result()
                finally:
                    writer.shutdown()
        extra_md = gen.report if gen is not None else ""
        captions = [(p.path.name, p.caption) for p in pictures]
        if gen is not None and gen.extras is not None:
            with timer.stage(
                "more analysis", "the plugin's (stiffness map, frequencies, nonlinear step)"
            ):
                pics, more, md = gen.extras(tmp, images and case.output.images, model, sol)
            captions += pics
            res = res.with_extra(more)
            extra_md += md
        res = res.with_timings(timer.timings)
        (tmp / "results.json").write_text(res.to_json())
        write_reports(
            tmp,
            res,
            captions,
            case.description,
            extra_md,
            model_inputs(model),
            parameter_rows(case_path, data, lines0),
        )
        written = sorted(p.name for p in tmp.iterdir())  # the run's own files, not a user's
    summary = gen.summary if gen is not None else []
    d = {**res.to_dict(), "output_dir": str(out), "files_written": written, "summary": summary}
    return d, sol, model


def _finish_step(
    case, model, tmp: Path, name: str, timer, images, camera, res: dict, outputs
) -> dict:
    """The common tail of the frequency, buckling and nonlinear steps: ``model.vtu``, the
    step's picture and ``parts.png``, ``results.json`` with the timings, the report.

    Args:
        res: the step's results mapping (its ``*_results``).
        outputs: ``(write_vtu(path), draw() → Picture | None, images stage note, parts.png
            note, write_reports(folder, res, pictures, description))``.
    """
    from fem.output.images import render_parts

    write_vtu, draw, stage_note, parts_note, write_reports = outputs
    with timer.stage("write vtu"):
        write_vtu(tmp / "model.vtu")
    pictures = []
    if images and case.output.images:
        with timer.stage("images", stage_note):
            pic = draw()
            pictures = [pic] if pic is not None else []
            pictures.append(render_parts(model, tmp, name, camera, parts_note))
    res["timings_s"] = dict(timer.timings)
    jsonio.write(tmp / "results.json", res)
    write_reports(tmp, res, pictures, case.description)
    return res


def _frequency_step(case, model, tmp: Path, name: str, notes, timer, images, camera) -> dict:
    """A frequency step (``step: {type: frequency, modes: N}``): the modes, then
    ``results.json``, ``model.vtu`` (mode shapes), ``modes.png``, ``parts.png`` and the
    report into ``tmp``; returns the results mapping."""
    from fem.output.modal import modal_results, render_modes, write_modal_reports, write_modal_vtu
    from fem.solve.modal import frequencies

    if model.loads or model.gravity is not None or model.load_cases:
        notes = [*notes, "frequency step: the case's loads are not used (free vibration)"]
        timer.warn(notes[-1])
    ms = frequencies(model, case.step.modes, solver=case.solver.method, timer=timer)
    outputs = (
        lambda path: write_modal_vtu(path, ms),
        lambda: render_modes(ms, tmp, name),
        "mode shapes",
        "frequency step",
        write_modal_reports,
    )
    res = modal_results(name, ms, notes)
    return _finish_step(case, model, tmp, name, timer, images, camera, res, outputs)


def _buckling_step(case, model, tmp: Path, name: str, notes, timer, images, camera) -> dict:
    """A buckling step (``step: {type: buckling, modes: N}``): the preload, the load
    factors and modes, then ``results.json``, ``model.vtu``, ``buckling_modes.png``,
    ``parts.png`` and the report into ``tmp``; returns the results mapping."""
    from fem.output.buckling import (
        buckling_results,
        render_buckling_modes,
        write_buckling_reports,
        write_buckling_vtu,
    )
    from fem.solve.buckling import buckling

    if model.load_cases:
        notes = [*notes, "buckling step: the load cases are not used (the step's loads are)"]
        timer.warn(notes[-1])
    bs = buckling(model, case.step.modes, solver=case.solver.method, timer=timer)
    if bs.factors.size == 0:
        notes = [
            *notes,
            "buckling: no positive load factor (the loads stiffen every mode or stress none)",
        ]
        timer.warn(notes[-1])
    outputs = (
        lambda path: write_buckling_vtu(path, bs),
        lambda: render_buckling_modes(bs, tmp, name),
        "buckling modes",
        "buckling step",
        write_buckling_reports,
    )
    res = buckling_results(name, bs, notes)
    return _finish_step(case, model, tmp, name, timer, images, camera, res, outputs)


def _nonlinear_step(case, model, tmp: Path, name: str, notes, timer, images, camera) -> dict:
    """A geometrically nonlinear static step (``step: {nlgeom: true}``): the linear step
    for comparison, then Newton–Raphson; ``results.json``, ``model.vtu``, ``nlgeom.png``,
    ``parts.png`` and the report into ``tmp``; returns the results mapping."""
    from fem.output.nonlinear import (
        nonlinear_results,
        render_nonlinear,
        write_nonlinear_reports,
        write_nonlinear_vtu,
    )
    from fem.solve.analysis import analyse
    from fem.solve.nonlinear import solve_nonlinear

    lin = analyse(model, case.solver.method, timer, case.solver.rtol, recover_stresses=False)
    with timer.stage("nlgeom", f"{case.step.increments} increments"):
        nl = solve_nonlinear(
            model,
            case.step.increments,
            case.step.tolerance,
            start=lin.u,
            log=lambda line: timer.say(f"  {line}"),  # each iteration, as it ends (Abaqus' .sta)
        )
    for h in nl.history:
        timer.say(
            f"  t = {h['t']:.4g}: {h['iterations']} iterations, residuals "
            + " ".join(f"{r:.1e}" for r in h["residuals"])
        )
    outputs = (
        lambda path: write_nonlinear_vtu(path, nl, lin),
        lambda: render_nonlinear(nl, lin, tmp, name),
        "deformed shape",
        "nonlinear static step",
        write_nonlinear_reports,
    )
    res = nonlinear_results(name, nl, lin, case.output.tip, notes)
    return _finish_step(case, model, tmp, name, timer, images, camera, res, outputs)


def located(exc: InputError, case: Path, out: Path | None = None) -> str:
    """The message of ``exc``, naming the case file when it names no file of the run (a
    mechanism or a constraint conflict names parts and joints, a bad --set its text), at
    the line of the first entry it names by name (a support, coupling, connector …)."""
    text = str(exc)
    if str(case) in text or (out is not None and str(out) in text):
        return text
    if exc.where:
        return str(InputError(exc.what, f"{case}: {exc.where}", exc.fix))
    return str(InputError(exc.what, named_entry_line(exc.what, Path(case)) or str(case), exc.fix))


_NAMED_SECTIONS = ("supports", "couplings", "connectors", "ties", "reference_points", "parts")


def named_entry_line(message: str, case: Path) -> str | None:
    """``file:line (section[i])`` of the first case-file entry ``message`` names in quotes
    (``'push'``, or an unnamed ``support[2]``), or None (nothing named, a generated case)."""
    import re

    from fem import casefile

    try:
        data, lines = casefile.read(case)
    except InputError:
        return None
    if not isinstance(data, dict):
        return None
    for name in re.findall(r"'([^']+)'", message):
        m = re.fullmatch(r"support\[(\d+)\].*", name)
        if m and int(m.group(1)) < len(data.get("supports") or []):
            return casefile.where(case, lines, ("supports", int(m.group(1))))
        for section in _NAMED_SECTIONS:
            items = data.get(section)
            for i, item in enumerate(items if isinstance(items, list) else []):
                if isinstance(item, dict) and item.get("name") == name:
                    return casefile.where(case, lines, (section, i, "name"))
    return None


def main(argv: list[str] | None = None) -> int:
    """The CLI; returns the exit status: 0 done, 2 bad input (:data:`EXIT_INPUT`), 3 a failed
    solver self-check (:data:`EXIT_SOLVER`), 130 interrupted (:data:`EXIT_INTERRUPTED`).
    On every status but 0 nothing is written: the output folder is as it was before."""
    args = _parser().parse_args(argv)
    try:
        res = run(args.case, args.out, args.overrides, not args.no_images, args.quiet, args.check)
    except InputError as exc:
        print(f"error: {located(exc, args.case, args.out)}", file=sys.stderr)
        return EXIT_INPUT
    except SolverError as exc:
        print(f"solver error: {exc}", file=sys.stderr)
        return EXIT_SOLVER
    except MemoryError:  # numpy or scipy could not allocate: nothing was written
        print(
            "solver error: out of memory (nothing written)\n  -> give solver: mixed or amg, a "
            "coarser mesh (mesh.size), or free memory",
            file=sys.stderr,
        )
        return EXIT_SOLVER
    except KeyboardInterrupt:  # Ctrl-C: folder.writing has removed its temporary folder
        print("interrupted: nothing written (the output folder is as it was)", file=sys.stderr)
        return EXIT_INTERRUPTED
    if res.get("step") == "frequency":
        from fem.output.modal import modal_summary

        print(modal_summary(res))
    elif res.get("step") == "buckling":
        from fem.output.buckling import buckling_summary

        print(buckling_summary(res))
    elif res.get("step") == "static, nlgeom":
        from fem.output.nonlinear import nonlinear_summary

        print(nonlinear_summary(res))
    else:
        print(check_table(res) if args.check else summary_table(res))
    files = ", ".join(res["files_written"])
    print(f"\nwritten: {res['output_dir']}/ ({files})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
