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
