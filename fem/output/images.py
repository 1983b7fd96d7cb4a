"""Off-screen pictures of a model and its solution (pyvista/VTK through EGL, no X server).

Three pictures per run:

- ``von_mises.png``: von Mises stress on the deformed shape (the scale factor in the
  title), the peak marked where it is; solids show their node-averaged field, shells the
  worse of their faces, beams the fibre peak at the element ends — each exactly the field
  whose peak ``results.json`` reports, so the colour bar's top is the title's peak;
- ``displacement.png``: displacement magnitude on the deformed shape;
- ``parts.png``: every part in its own colour, with the boundary conditions drawn where
  they act: supports, loads (arrows), reference points with their couplings, and every
  connector at its place with its type and axis.  ``fem.run --check`` draws only this.

The result pictures are drawn from ``model.vtu`` (:mod:`fem.output.vtu`), so a
comparison of two runs (:mod:`fem.compare`) redraws them at one camera, one deformation
scale and one colour range.  The camera (``output.camera``) is fitted to the model by
default: isometric, or for a flat model 30° above its plane so that its deflection
shows; a fixed camera draws two designs at the same place and scale.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fem.model import Model, NodalLoad, SurfaceLoad

WINDOW = (1600, 1000)
# the colour bar and its labels lie inside [BAR_X, BAR_X + BAR_W] of the width: the
# tests check that nothing is drawn in the last columns, i.e. that nothing is clipped
BAR_X, BAR_W = 0.86, 0.12
FLAT = 0.05  # a model whose smallest extent is under 5 % of its largest is drawn as a plate
ELEVATION_DEG = 30.0
SOLID_CELLS = (10, 24)  # VTK tetra, quadratic tetra
CONNECTOR_COLOURS = {
    "hinge": "tab:blue",
    "cylindrical": "tab:cyan",
    "prismatic": "tab:green",
    "universal": "tab:purple",
    "spherical": "tab:orange",
    "lock": "black",
}
COLOUR_NAMES = {k: v.removeprefix("tab:") for k, v in CONNECTOR_COLOURS.items()}


@dataclass(frozen=True)
class Camera:
    """Where the pictures are seen from (``output.camera`` of the case file)."""

    view: str = "auto"
    position: tuple[float, float, float] | None = None
    focal_point: tuple[float, float, float] | None = None
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    parallel_scale: float | None = None

    @classmethod
    def of(cls, spec: Any) -> Camera:
        """From a :class:`fem.case.schema.CameraSpec`, a mapping, or None (fitted)."""
        if spec is None:
            return cls()
        d = spec if isinstance(spec, dict) else spec.model_dump()
        tup = {k: tuple(v) for k, v in d.items() if isinstance(v, list | tuple)}
        return cls(**{**d, **tup})


def _pyvista():
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    # a real import waits for fem.run's warm-up import to finish; pyvista's lazy attribute
    # lookup would see the half-imported module and fail ("no attribute 'Plotter'")
    import pyvista.plotting

    pv.OFF_SCREEN = True
    return pv


def _plotter():
    pv = _pyvista()
    pl = pv.Plotter(off_screen=True, window_size=WINDOW)
    pl.set_background("white")
    return pl


def flat_normal(points: np.ndarray) -> np.ndarray | None:
    """The normal of a flat model (unit axis of its smallest principal extent), else None."""
    X = np.asarray(points, float)
    d = X - X.mean(axis=0)
    _, s, vt = np.linalg.svd(d[:: max(1, len(d) // 20000)], full_matrices=False)
    return vt[2] if s[2] < FLAT * s[0] else None


def place_camera(pl, cam: Camera, points: np.ndarray) -> None:
    """Point the plotter's camera: fixed, a named view, or fitted to the model's shape."""
    if cam.position is not None:
        pl.camera_position = [cam.position, cam.focal_point, cam.up]
    elif cam.view == "xy":
        pl.view_xy()
    elif cam.view == "xz":
        pl.view_xz()
    elif cam.view == "yz":
        pl.view_yz()
    else:
        n = flat_normal(points) if cam.view == "auto" else None
        if n is None:
            pl.view_isometric()
        else:  # a plate: look 30° down onto it along its in-plane diagonal
            X = np.asarray(points, float)
            centre = X.mean(axis=0)
            ext = X.max(axis=0) - X.min(axis=0)
            diag = ext - (ext @ n) * n
            diag /= np.linalg.norm(diag)
            e = np.radians(ELEVATION_DEG)
            if n[2] < 0:
                n = -n
            direction = np.cos(e) * diag + np.sin(e) * n
            pl.camera_position = [centre + direction, centre, n]
            pl.reset_camera()
    if cam.parallel_scale is not None:
        pl.enable_parallel_projection()
        pl.camera.parallel_scale = cam.parallel_scale
    elif cam.position is None:
        pl.reset_camera()


def outside_view(pl, points: np.ndarray) -> bool:
    """Whether a corner of ``points``' bounding box falls outside the picture (a fixed
    camera that does not show the whole model: the caption says so)."""
    X = np.asarray(points, float)
    lo, hi = X.min(axis=0), X.max(axis=0)
    ren = pl.renderer
    w, h = pl.window_size
    for corner in np.array(np.meshgrid(*zip(lo, hi, strict=True))).T.reshape(-1, 3):
        ren.SetWorldPoint(*corner, 1.0)  # 8 corners, not nodes
        ren.WorldToDisplay()
        x, y, _ = ren.GetDisplayPoint()
        if not (0 <= x <= w and 0 <= y <= h):
            return True
    return False


CLIPPED = " The model extends beyond this fixed camera's view (output.camera)."


def _bar(title: str, fmt: str = "%.4g") -> dict:
    return {
        "title": title,
        "color": "black",
        "vertical": True,
        "position_x": BAR_X,
        "position_y": 0.12,
        "width": BAR_W,
        "height": 0.72,
        "fmt": fmt,
        "n_labels": 6,
        "title_font_size": 18,
        "label_font_size": 16,
    }


def auto_scale(points: np.ndarray, displacement: np.ndarray) -> float:
    """Deformation scale so the largest displacement shows as 5 % of the model size."""
    X = np.asarray(points, float)
    size = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))
    umax = float(np.nanmax(np.linalg.norm(displacement, axis=1)))
    return 0.05 * size / umax if umax > 0 else 1.0


@dataclass(frozen=True)
class Picture:
    path: Path
    caption: str


def _split(grid):
    """The solid cells and the rest (shells, beams) of a grid, each possibly empty."""
    types = np.asarray(grid.celltypes)
    solid = np.isin(types, SOLID_CELLS)
    ids = np.arange(grid.n_cells)
    return grid.extract_cells(ids[solid]), grid.extract_cells(ids[~solid])


def peak_of(grid, part_names: Sequence[str]) -> tuple[float, np.ndarray, str]:
    """(peak von Mises, where, part) over the parts: the nodal field of solids, the cell
    values of shells and beams (the fields whose peaks results.json reports)."""
    pid = np.asarray(grid.cell_data["part_id"])
    types = np.asarray(grid.celltypes)
    best = (-1.0, np.zeros(3), "")
    for i, name in enumerate(part_names):  # a loop over parts, not elements
        cells = np.nonzero(pid == i)[0]
        if not cells.size:
            continue
        sub = grid.extract_cells(cells)
        if np.isin(types[cells[0]], SOLID_CELLS):
            vm = np.asarray(sub.point_data["von_mises"])
            j = int(np.argmax(vm))
            val, at = float(vm[j]), np.asarray(sub.points[j])
        else:
            cv = np.asarray(sub.cell_data["von_mises_cell"])
            j = int(np.argmax(cv))
            val, at = float(cv[j]), np.asarray(sub.extract_cells([j]).points).mean(axis=0)
        if val > best[0]:
            best = (val, at, name)
    return best


def render_results(
    vtu,
    part_names: Sequence[str],
    out_dir: Path,
    title: str,
    note: str = "linear static step",
    camera: Camera | None = None,
    scale: float | None = None,
    vm_range: float | None = None,
    u_range: float | None = None,
    prefix: str = "",
) -> list[Picture]:
    """``von_mises.png`` and ``displacement.png`` of the solution in ``vtu``.

    Args:
        vtu: the ``model.vtu`` file, or its ``meshio.Mesh``
            (:func:`fem.output.vtu.vtu_mesh`; no file read).
        part_names: the model's parts in order (``part_id`` of the VTU's cells).
        scale: deformation scale (default :func:`auto_scale`).
        vm_range, u_range: top of the colour bars (default: this model's peaks), so that
            two models can be drawn on one colour scale.
        prefix: file name prefix (``prefix + "von_mises.png"``).
    """
    pv = _pyvista()
    camera = camera or Camera()
    grid = pv.read(str(vtu)) if isinstance(vtu, (str, Path)) else pv.from_meshio(vtu)
    U = np.asarray(grid.point_data["displacement"])
    scale = auto_scale(grid.points, U) if scale is None else scale
    ref_points = np.array(grid.points)
    grid.points = ref_points + scale * U
    umag = np.linalg.norm(U, axis=1)
    grid.point_data["displacement [mm]"] = umag
    peak, where, part = peak_of(grid, part_names)
    solid, other = _split(grid)
    if solid.n_cells:  # the outer surface once for both pictures, not once per render
        solid = solid.extract_surface(nonlinear_subdivision=1, algorithm="dataset_surface")
    undeformed = grid.copy()
    undeformed.points = ref_points
    edges = undeformed.extract_surface(
        nonlinear_subdivision=0, algorithm="dataset_surface"
    ).extract_feature_edges(
        feature_angle=30.0, boundary_edges=True, non_manifold_edges=True, manifold_edges=False
    )
    types = set(np.asarray(grid.celltypes).tolist())
    layer = "; shells: the worse of their two faces" if 5 in types else ""
    ulim = float(umag.max()) if u_range is None else u_range
    vlim = peak if vm_range is None else vm_range
    out = []
    for field, fname, cmap, lim in (
        ("von Mises [MPa]", "von_mises.png", "jet", vlim),
        ("displacement [mm]", "displacement.png", "viridis", ulim),
    ):
        pl = _plotter()
        bar = _bar(field)
        for sub, point_field, cell_field in (
            (solid, "von_mises", None),
            (other, None, "von_mises_cell"),
        ):
            if not sub.n_cells:
                continue
            if field.startswith("displacement"):
                scalars, pref = "displacement [mm]", "point"
            elif point_field:
                scalars, pref = point_field, "point"
            else:
                scalars, pref = cell_field, "cell"
            pl.add_mesh(
                sub,
                scalars=scalars,
                preference=pref,
                cmap=cmap,
                clim=(0.0, lim if lim > 0 else 1.0),
                show_scalar_bar=False,
                line_width=8,
                render_lines_as_tubes=True,  # beams stay visible at any zoom
            )
        pl.add_scalar_bar(**bar)
        if edges.n_cells:
            pl.add_mesh(edges, color="grey", line_width=1, opacity=0.5)
        if field.startswith("von"):
            text = f"peak {peak:.4g} MPa in part {part!r} (marked)"
            if vm_range is not None:
                text += f"; colour scale 0–{vm_range:.4g} MPa shared"
            pl.add_points(
                np.array([where]), color="black", point_size=18, render_points_as_spheres=True
            )
            pl.add_point_labels(
                np.array([where]),
                [f"peak {peak:.4g} MPa"],
                font_size=16,
                text_color="black",
                shape_color="white",
                shape_opacity=0.8,
                always_visible=True,
                show_points=False,
            )
        else:
            text = f"max {float(umag.max()):.4g} mm"
            if u_range is not None:
                text += f"; colour scale 0–{u_range:.4g} mm shared"
        pl.add_text(
            f"{title}: {field}\n{text}\n{note}; deformation x{scale:.3g}{layer}",
            font_size=11,
            color="black",
            position="upper_left",
        )
        place_camera(pl, camera, ref_points)
        pl.show_axes()
        path = Path(out_dir) / f"{prefix}{fname}"
        pl.screenshot(str(path))
        clipped = outside_view(pl, grid.points)
        pl.close()
        cap = f"{field} on the deformed shape (x{scale:.3g}; {note}): {text}." + (
            CLIPPED if clipped else ""
        )
        out.append(Picture(path, cap))
    return out


def _label(pl, at: np.ndarray, text: str, colour: str, size: int) -> None:
    """A text at a 3-D point, drawn over the model so that it is never hidden."""
    pl.add_point_labels(
        np.asarray(at, float)[None],
        [text],
        font_size=size,
        text_color=colour,
        show_points=False,
        always_visible=True,
        shape_opacity=0.6,
    )


def _model_grid(model: Model):
    from fem.elements import FAMILIES

    pv = _pyvista()
    cells, types, pid = [], [], []
    for i, p in enumerate(model.parts):
        k = p.cells.shape[1]
        cells.append(np.hstack([np.full((p.cells.shape[0], 1), k), p.cells]).ravel())
        types.append(np.full(p.cells.shape[0], FAMILIES[p.kind].vtk, dtype=np.uint8))
        pid.append(np.full(p.cells.shape[0], i))
    grid = pv.UnstructuredGrid(np.concatenate(cells), np.concatenate(types), model.points)
    grid.cell_data["part"] = np.concatenate(pid)
    return grid


def render_parts(
    model: Model,
    out_dir: Path,
    title: str,
    camera: Camera | None = None,
    note: str = "",
    fname: str = "parts.png",
    labels: bool = True,
) -> Picture:
    """``parts.png``: parts in colour, with supports, loads, couplings and connectors."""
    pv = _pyvista()
    import matplotlib

    pl = _plotter()
    grid = _model_grid(model)
    X = np.asarray(model.points)
    used = np.unique(np.concatenate([p.cells.ravel() for p in model.parts]))
    size = float(np.linalg.norm(X[used].max(axis=0) - X[used].min(axis=0)))
    cmap = matplotlib.colormaps["tab20"]
    n = len(model.parts)
    for i, p in enumerate(model.parts):
        sub = grid.extract_cells(np.nonzero(np.asarray(grid.cell_data["part"]) == i)[0])
        pl.add_mesh(
            sub,
            color=cmap(i % 20)[:3],
            line_width=8,
            render_lines_as_tubes=True,
            label=p.name,
            # see-through solids, so that the joints inside their bores show
            opacity=0.55 if model.connectors and p.kind.startswith("tet") else 1.0,
        )
    counts = []
    # supports: dark red squares on their nodes
    for s in model.supports:
        pts = X[np.asarray(s.nodes)]
        pl.add_points(pts, color="darkred", point_size=9)
        if labels:
            _label(pl, pts.mean(axis=0), f"support {s.name}", "darkred", 12)
    counts.append(f"{len(model.supports)} supports")
    # loads: one arrow per load at its point of action, 12 % of the model long
    arrows = []
    for ld in model.loads:
        if isinstance(ld, NodalLoad):
            at, F = X[np.asarray(ld.nodes)].mean(axis=0), np.asarray(ld.total[:3], float)
        elif isinstance(ld, SurfaceLoad):
            fac = np.asarray(ld.facets)[:, :3]
            at = X[fac].mean(axis=(0, 1))
            if ld.total is not None:
                F = np.asarray(ld.total, float)
            else:  # a pressure: the arrow along the mean inward normal, labelled in MPa
                F = np.sign(ld.pressure) * np.asarray(ld.inward).mean(axis=0)
        else:
            continue
        mag = float(np.linalg.norm(F))
        if mag == 0:
            continue
        d = F / mag
        value = (
            f"{mag:.4g} N"
            if not isinstance(ld, SurfaceLoad) or ld.total is not None
            else (f"{ld.pressure:.4g} MPa")
        )
        arrows.append((at - 0.12 * size * d, d, f"{ld.name}: {value}"))
    for start, d, text in arrows:
        pl.add_mesh(
            pv.Arrow(
                start=start,
                direction=d,
                scale=0.12 * size,
                tip_length=0.3,
                shaft_radius=0.03,
                tip_radius=0.08,
            ),
            color="red",
        )
        if labels:
            _label(pl, start, text, "red", 12)
    counts.append(f"{len(arrows)} loads")
    # couplings: reference point and a spider to (at most 24 of) its nodes
    ends = [  # (reference point, node) index pairs, per coupling
        np.stack(
            np.broadcast_arrays(c.reference, np.asarray(c.nodes)[:: max(1, len(c.nodes) // 24)]), 1
        )
        for c in (*model.kinematic_couplings, *model.distributing_couplings)
    ]
    if ends:
        pairs = np.concatenate(ends)  # (n, 2)
        lines = np.hstack([np.full((len(pairs), 1), 2), np.arange(2 * len(pairs)).reshape(-1, 2)])
        segs = X[pairs.ravel()]
        pl.add_mesh(pv.PolyData(segs, lines=lines.ravel()), color="dimgrey", line_width=1)
    rps = np.array(list(model.reference_points.values()), dtype=int)
    if rps.size:
        pl.add_points(X[rps], color="black", point_size=10, render_points_as_spheres=True)
    n_cpl = len(model.kinematic_couplings) + len(model.distributing_couplings)
    counts.append(f"{n_cpl} couplings ({len(model.distributing_couplings)} distributing)")
    # connectors: an arrow along the axis, coloured by type, labelled by name and type
    for c in model.connectors:
        at = 0.5 * (X[c.a] + X[c.b])
        colour = CONNECTOR_COLOURS.get(c.type, "black")
        ax = np.asarray(c.axis, float)
        ax = ax / np.linalg.norm(ax)
        pl.add_mesh(
            pv.Arrow(
                start=at - 0.04 * size * ax,
                direction=ax,
                scale=0.08 * size,
                shaft_radius=0.04,
                tip_radius=0.1,
            ),
            color=colour,
        )
        if labels:
            _label(pl, at, c.name, colour, 10)
    # ties: the slave nodes in orange (their master surface is the part beside them)
    for t in model.ties:
        pts = X[np.asarray(t.slave)]
        pl.add_points(pts, color="darkorange", point_size=6)
        if labels:
            _label(pl, pts.mean(axis=0), f"tie {t.name}", "darkorange", 10)
    if model.ties:
        counts.append(f"{len(model.ties)} ties")
    kinds = sorted({c.type for c in model.connectors})
    counts.append(
        f"{len(model.connectors)} connectors"
        + (f" ({', '.join(f'{k} {COLOUR_NAMES[k]}' for k in kinds)})" if kinds else "")
    )
    if model.gravity is not None:
        g = np.asarray(model.gravity.acceleration, float)
        along = np.round(g / np.linalg.norm(g), 3).tolist()
        counts.append(f"gravity {np.linalg.norm(g) / 9810.0:.3g} g along {along}")
    if n <= 30:
        w, h = 0.12, min(0.024 * n, 0.8)
        legend = pl.add_legend(bcolor="white", face="rectangle", size=(w, h))
        # placed by hand: pyvista 0.49's map_loc_to_pos puts x = 1 - height - border
        legend.SetPosition(1.0 - w - 0.01, 0.95 - h)
        legend.SetPosition2(w, h)
    pl.add_text(
        f"{title}: parts and boundary conditions\n"
        + ", ".join(counts)
        + (f"\n{note}" if note else ""),
        font_size=11,
        color="black",
        position="upper_left",
    )
    place_camera(pl, camera or Camera(), X[used])
    pl.show_axes()
    path = Path(out_dir) / fname
    pl.screenshot(str(path))
    clipped = outside_view(pl, X[used])
    pl.close()
    legend = (
        "arrows: loads (red), connector axes (by type); dots: supports (dark red), "
        "reference points (black) with their couplings (grey)"
        + (", tie slave nodes (orange)" if model.ties else "")
    )
    cap = f"parts and boundary conditions: {', '.join(counts)}; {legend}."
    return Picture(path, cap + (CLIPPED if clipped else ""))
