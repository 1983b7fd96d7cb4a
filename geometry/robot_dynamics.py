"""The robots' first natural frequencies and lowest buckling factor (issue 13, item 4).

Run after the main job's solve, on the **beam-fidelity model of the same robot at the
same pose** (the structure section's links, joints and frame, with ``fidelity: beam``):
1–2 thousand unknowns, so both analyses take well under a second next to a solid run of
minutes.  The beam model's tip stiffness is checked against the solid one's in
tests/test_athena_solid_model.py; its frequencies and buckling factor are those of the
same idealisation (links as beams on their centre lines, joints as connectors), stated
as such in the results and the report.

* frequencies: :func:`fem.solve.modal.frequencies`, the links' consistent mass (no motors
  or drives: their masses are not in the case), the frame's supports;
* buckling: :func:`fem.solve.buckling.buckling` under the load case (30 N along the
  instrument and gravity): λ multiplies both.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

N_MODES = 6
N_BUCKLING = 3


def beam_model_at_pose(case):
    """The :class:`fem.model.Model` of ``case`` (an :class:`AthenaCase`) at fidelity beam."""
    from fem.case.build import build_model
    from fem.case.generated import plain_case_data
    from fem.case.schema import parse
    from geometry.structure import generated_case

    s = case.structure
    structure = s.model_copy(
        update={"fidelity": "beam", "solver": s.solver.model_copy(update={"method": "auto"})}
    )
    gen = generated_case(dataclasses.replace(case, structure=structure, stiffness_map=None))
    spec = parse(plain_case_data(gen), case.path, {})
    return build_model(spec, case.path, {}, mesh=gen.mesh)


def dynamics(case) -> dict[str, Any]:
    """``{"dynamics": {...}}`` for results.json: the beam model's lowest frequencies (Hz)
    and buckling factors at the case's pose, with what they are of."""
    from fem.solve.buckling import buckling
    from fem.solve.modal import frequencies

    model = beam_model_at_pose(case)
    ms = frequencies(model, N_MODES)
    bs = buckling(model, N_BUCKLING)
    factors = [float(x) for x in bs.factors]
    return {
        "dynamics": {
            "model": "the beam-fidelity model of the same robot at the same pose (links on "
            "their centre lines, joints as connectors; link masses only, no motors or drives)",
            "frequencies_Hz": [float(f) for f in ms.frequencies_hz],
            "zero_modes": int(ms.zero_modes.sum()),
            "buckling_factors": factors,
            "lowest_buckling_factor": factors[0] if factors else None,
            "unknowns": int(ms.elimination.T.shape[1]),
        }
    }


def dynamics_markdown(d: dict[str, Any], label: str) -> str:
    """The report's section on the result of :func:`dynamics`."""
    f = ", ".join(f"{x:.4g}" for x in d["frequencies_Hz"])
    lam = d["lowest_buckling_factor"]
    buck = (
        f"Lowest buckling factor **{lam:.4g}**: the load case (the tip force and gravity) "
        f"times {lam:.4g} buckles the structure (linear buckling)"
        if lam is not None
        else "No buckling under the load case (no positive load factor)"
    )
    return (
        f"\n## Natural frequencies and buckling ({label})\n\n"
        f"From {d['model']}, {d['unknowns']:,} unknowns. First natural frequencies: "
        f"**{f} Hz**; the first bounds the bandwidth of a position loop around the "
        f"instrument. {buck}.\n"
    )


def extras_with_dynamics(case, label: str, inner=None):
    """``extras(folder, images, model, solution)`` that runs ``inner`` (the stiffness map,
    or None), then :func:`dynamics` on the beam model and the nonlinear step on the same
    beam model (``structure.nonlinear: beam``, the default), or on the run's own ``model``
    (``own``; :mod:`geometry.robot_nonlinear`) with the beam model's where that fails;
    returns (pictures, results entries, Markdown)."""

    def extras(folder: Path, images: bool, model=None, solution=None):
        from fem.solve.analysis import analyse
        from geometry.robot_nonlinear import nonlinear_markdown, nonlinear_tip

        pics, more, md = inner(folder, images) if inner is not None else ([], {}, "")
        d = dynamics(case)
        more, md = {**more, **d}, md + dynamics_markdown(d["dynamics"], label)
        # the nonlinear step, linear and nonlinear side by side: on the run's own model
        # (structure.nonlinear: own; 40 s to 2 minutes more if solid), or on the beam model
        # (beam, or where the own model's step fails: a number, with the reason)
        own = None
        if case.structure.nonlinear == "own" and model is not None:
            own = nonlinear_tip(model, solution, "tip")
            own["nonlinear"]["model"] = (
                f"the run's own {case.structure.fidelity} model ({solution.u.size:,} DOFs)"
            )
        if own is not None and "skipped" not in own["nonlinear"]:
            n = own
        else:
            beams = beam_model_at_pose(case)
            n = nonlinear_tip(beams, analyse(beams, "auto", recover_stresses=False), "tip")
            n["nonlinear"]["model"] = d["dynamics"]["model"]
            if own is not None:
                why = own["nonlinear"]["skipped"]
                n["nonlinear"]["model"] += f" (the run's own model's step failed: {why})"
        more, md = {**more, **n}, md + nonlinear_markdown(n["nonlinear"], label)
        return pics, more, md

    return extras
