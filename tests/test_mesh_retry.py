"""A body that gmsh leaves with inverted TET10 is meshed again finer, and the run says so.

No meshing here: :func:`geometry.solid_model._mesh_once` is replaced by a stand-in that
fails the way gmsh did for ATHENA-2's holder at size factor 1.19 (two TET10 with their
corners inside out after the optimiser) until the body's size has been reduced twice.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

import geometry.solid_model as sm


def _layout(sizes):
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Lay:
        sizes: dict
        fillet_radius: dict

    return Lay(sizes=sizes, fillet_radius={"holder": 0.0, "link": 1.0})


def test_an_inverted_body_is_meshed_finer_and_noted(monkeypatch):
    seen = []

    def once(topo, lay, par, got):
        seen.append(lay.sizes["holder"])
        if len(seen) < 3:
            raise sm.BodyMeshError("holder", "2 TET10 stay inverted", inverted=True)
        return SimpleNamespace(ok=True)

    monkeypatch.setattr(sm, "_mesh_once", once)
    notes: list[str] = []
    mesh = sm.mesh_solids(None, _layout({"holder": 10.0, "link": 8.0}), notes=notes)
    assert mesh.ok
    assert seen == pytest.approx([10.0, 10.0 * sm.RETRY_SIZE, 10.0 * sm.RETRY_SIZE**2])
    (note,) = notes
    assert "'holder'" in note and f"{sm.RETRY_SIZE**2:.3g}" in note


def test_a_body_that_stays_inverted_is_an_error(monkeypatch):
    def once(topo, lay, par, got):
        raise sm.BodyMeshError("holder", "2 TET10 stay inverted", inverted=True)

    monkeypatch.setattr(sm, "_mesh_once", once)
    with pytest.raises(sm.BodyMeshError, match="inverted"):
        sm.mesh_solids(None, _layout({"holder": 10.0, "link": 8.0}))


def test_a_refused_surface_mesh_is_meshed_finer_too(monkeypatch):
    """gmsh's volume mesher refusing a body's surface mesh ("a segment and a facet
    intersect": ATHENA-1's instrument at size factor 2.2) gets the same finer retries."""
    seen = []

    def once(topo, lay, par, got):
        seen.append(lay.sizes["holder"])
        if len(seen) < 2:
            raise sm.BodyMeshError("holder", "PLC Error: a segment and a facet intersect")
        return SimpleNamespace(ok=True)

    monkeypatch.setattr(sm, "_mesh_once", once)
    notes: list[str] = []
    assert sm.mesh_solids(None, _layout({"holder": 10.0, "link": 8.0}), notes=notes).ok
    assert seen == pytest.approx([10.0, 10.0 * sm.RETRY_SIZE])
    assert len(notes) == 1 and "'holder'" in notes[0]


def test_an_unmeshable_robot_is_a_located_input_error(monkeypatch, tmp_path, capsys):
    """When every retry fails, fem.run says what failed, where (the size factor given) and
    what to do, with exit status 2 and nothing written; not a traceback."""
    from pathlib import Path

    from fem.run import EXIT_INPUT, main

    def refuse(*args, **kwargs):
        raise sm.BodyMeshError("instrument", "PLC Error: a segment and a facet intersect")

    monkeypatch.setattr(sm, "mesh_solids", refuse)
    case = Path(__file__).resolve().parents[1] / "cases" / "athena1.yaml"
    out = tmp_path / "out"
    rc = main([str(case), "--out", str(out), "--quiet", "--set", "structure.solid.size_factor=2.2"])
    err = capsys.readouterr().err
    assert rc == EXIT_INPUT
    assert "cannot be meshed" in err and "'instrument'" in err
    assert "structure.solid.size_factor=2.2" in err and "smaller structure.solid.size_factor" in err
    assert not out.exists()
