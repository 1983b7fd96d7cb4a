"""Workspace pictures (matplotlib, Agg backend): the point cloud, three slices, and both
robots on one set of axes.

Made to be compared: two robots scanned together get their slices at the same positions
(the centroid of both clouds), the cloud is coloured by the kinematic quality of each
point (the condition number of dq/dE, eq. 1–10's Jacobian, on a log scale) rather than by
its height, the near-singular points (condition above the case's threshold) are marked in
red, and the slice titles give the coverage of the required volume in per cent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from geometry.kinematics import Params, condition_number
from geometry.volumes import RequiredVolume
from geometry.workspace import ScanResult

CLOUD_POINTS = 40_000  # points drawn of a cloud (a fixed-seed sample: the same every run)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def slice_centre(results: list[ScanResult]) -> tuple[int, int, int]:
    """Grid indices of the slices: the centroid of every valid point of ``results`` (the
    same grid), so that two robots are cut at the same planes."""
    g = results[0].grid
    ijk = [r.valid_ijk for r in results if len(r.valid_ijk)]
    if not ijk:
        return tuple(s // 2 for s in g.shape)  # type: ignore[return-value]
    return tuple(int(v) for v in np.round(np.concatenate(ijk).mean(axis=0)))  # type: ignore[return-value]


def _slice_masks(result: ScanResult, centre: tuple[int, int, int]) -> list[NDArray[np.bool_]]:
    """Valid masks on the three grid slices through ``centre`` (y = c, x = c, z = c)."""
    g, ijk = result.grid, result.valid_ijk
    nx, ny, nz = g.shape
    masks = []
    for axis, (a, b) in ((1, (nx, nz)), (0, (ny, nz)), (2, (nx, ny))):
        sel = ijk[ijk[:, axis] == centre[axis]]
        m = np.zeros((a, b), bool)
        keep = [i for i in range(3) if i != axis]
        m[sel[:, keep[0]], sel[:, keep[1]]] = True
        masks.append(m)
    return masks


def sample(points: NDArray[np.float64], n: int = CLOUD_POINTS) -> NDArray[np.float64]:
    """At most ``n`` of ``points``, chosen with a fixed seed."""
    if len(points) <= n:
        return points
    rng = np.random.default_rng(0)
    return points[np.sort(rng.choice(len(points), n, replace=False))]


def plot_workspace(
    result: ScanResult,
    title: str,
    volume: RequiredVolume | None,
    cloud: Path,
    slices: Path,
    params: Params,
    threshold: float,
    centre: tuple[int, int, int] | None = None,
    coverage: float | None = None,
) -> None:
    """Write the point cloud (coloured by cond(dq/dE)) and the three slice views.

    Args:
        params: the robot's kinematic parameters (for the condition number).
        threshold: condition number above which a point counts as near-singular.
        centre: grid indices of the slices (default: this cloud's centroid);
            :func:`slice_centre` of both robots makes them comparable.
        coverage: share of the required volume that is reachable, for the titles.
    """
    plt = _plt()
    pts = result.points()
    show = sample(pts)
    cond = condition_number(params, show) if len(show) else np.zeros(0)
    bad = ~(cond <= threshold)  # NaN / inf count as singular
    fig = plt.figure(figsize=(8, 6.5), dpi=110)
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(
        show[~bad, 0],
        show[~bad, 1],
        show[~bad, 2],
        c=np.log10(cond[~bad]),
        s=0.6,
        cmap="viridis_r",
        alpha=0.6,
        vmin=0.0,
        vmax=np.log10(threshold),
    )
    if bad.any():
        ax.scatter(
            show[bad, 0],
            show[bad, 1],
            show[bad, 2],
            c="red",
            s=4,
            label=f"near-singular: cond > {threshold:g} ({int(bad.sum())} of the sample)",
        )
    ax.scatter([0], [0], [0], c="black", s=40, marker="x", label="RCM")
    ax.set(xlabel="X [mm]", ylabel="Y [mm]", zlabel="Z [mm]", title=title)
    ax.set_box_aspect(np.ptp(show, axis=0) + 1.0 if len(show) else (1, 1, 1))
    ax.legend(loc="upper left", fontsize=8)
    fig.colorbar(sc, ax=ax, shrink=0.6, label="log10 cond(dq/dE) (lower: better conditioned)")
    fig.savefig(cloud)
    plt.close(fig)

    g = result.grid
    centre = centre or slice_centre([result])
    masks = _slice_masks(result, centre)
    axes = [g.axis(i) for i in range(3)]
    names = "XYZ"
    fig, axs = plt.subplots(1, 3, figsize=(15, 5), dpi=110)
    for ax, axis, m in zip(axs, (1, 0, 2), masks, strict=True):
        u, v = [i for i in range(3) if i != axis]
        au, av = axes[u], axes[v]
        ext = (au[0] - g.step / 2, au[-1] + g.step / 2, av[0] - g.step / 2, av[-1] + g.step / 2)
        ax.imshow(m.T, origin="lower", extent=ext, cmap="Blues", vmin=0, vmax=1.4, aspect="equal")
        iu, iv = np.nonzero(m)
        if iu.size:  # near-singular points of the slice
            P = np.zeros((iu.size, 3))
            P[:, u], P[:, v], P[:, axis] = au[iu], av[iv], axes[axis][centre[axis]]
            c = condition_number(params, P)
            near = ~(c <= threshold)
            if near.any():
                ax.plot(P[near, u], P[near, v], "r.", ms=2, label=f"cond > {threshold:g}")
                ax.legend(loc="lower right", fontsize=7)
        if volume is not None:
            U, V = np.meshgrid(au, av, indexing="ij")
            Q = np.zeros((U.size, 3))
            Q[:, u], Q[:, v], Q[:, axis] = U.ravel(), V.ravel(), axes[axis][centre[axis]]
            inside = volume.contains(Q).reshape(U.shape)
            if inside.any() and not inside.all():
                ax.contour(
                    au, av, inside.T.astype(float), levels=[0.5], colors="orange", linewidths=1.5
                )
        ax.plot([0], [0], "kx")
        ax.set(
            xlabel=f"{names[u]} [mm]",
            ylabel=f"{names[v]} [mm]",
            title=f"{names[axis]} = {axes[axis][centre[axis]]:g} mm: {int(m.sum())} valid",
        )
        pad = 20.0
        if iu.size:
            ax.set_xlim(au[iu.min()] - pad, au[iu.max()] + pad)
            ax.set_ylim(av[iv.min()] - pad, av[iv.max()] + pad)
    cov = "" if coverage is None else f"; required volume {100 * coverage:.1f} % covered"
    fig.suptitle(
        f"{title}{cov} -- slices (blue: valid; red: near-singular; orange: required volume; x: RCM)"
    )
    fig.tight_layout()
    fig.savefig(slices)
    plt.close(fig)


def plot_together(
    results: list[ScanResult], labels: list[str], path: Path, volume: RequiredVolume | None = None
) -> None:
    """Both robots' clouds on the same axes: a 3-D view and the X-Z and X-Y projections."""
    plt = _plt()
    colours = ("tab:blue", "tab:orange", "tab:green")
    fig = plt.figure(figsize=(16, 5.5), dpi=100)
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    axz = fig.add_subplot(1, 3, 2)
    axy = fig.add_subplot(1, 3, 3)
    allpts = []
    for r, lab, col in zip(results, labels, colours, strict=False):
        p = sample(r.points(), 20_000)
        allpts.append(p)
        ax3.scatter(
            p[:, 0],
            p[:, 1],
            p[:, 2],
            s=0.4,
            alpha=0.35,
            color=col,
            label=f"{lab}: {r.count:,} valid points",
        )
        full = r.points()
        step = r.grid.step
        for ax, (i, j) in ((axz, (0, 2)), (axy, (0, 1))):  # the silhouette of the projection
            if not len(full):
                continue
            ei = np.arange(full[:, i].min() - step, full[:, i].max() + 2 * step, step)
            ej = np.arange(full[:, j].min() - step, full[:, j].max() + 2 * step, step)
            H, _, _ = np.histogram2d(full[:, i], full[:, j], bins=(ei, ej))
            ci, cj = 0.5 * (ei[1:] + ei[:-1]), 0.5 * (ej[1:] + ej[:-1])
            ax.contourf(
                ci, cj, (H.T > 0).astype(float), levels=[0.5, 1.5], colors=[col], alpha=0.25
            )
            ax.contour(ci, cj, (H.T > 0).astype(float), levels=[0.5], colors=[col], linewidths=1.5)
            ax.plot([], [], color=col, lw=6, alpha=0.4, label=lab)
    for ax in (axz, axy):
        ax.plot([0], [0], "kx")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    if volume is not None:
        lo, hi = volume.bounds()
        for ax, (i, j) in ((axz, (0, 2)), (axy, (0, 1))):
            ax.add_patch(
                plt.Rectangle(
                    (lo[i], lo[j]),
                    hi[i] - lo[i],
                    hi[j] - lo[j],
                    fill=False,
                    ec="red",
                    lw=1,
                    ls="--",
                    label="required volume (bounding box)",
                )
            )
    for ax in (axz, axy):
        ax.legend(fontsize=8)
    ax3.scatter([0], [0], [0], c="black", s=30, marker="x")
    P = np.concatenate(allpts) if allpts else np.zeros((1, 3))
    ax3.set_box_aspect(np.ptp(P, axis=0) + 1.0)
    ax3.set(xlabel="X [mm]", ylabel="Y [mm]", zlabel="Z [mm]")
    ax3.legend(markerscale=12, fontsize=8, loc="upper left")
    axz.set(xlabel="X [mm]", ylabel="Z [mm]", title="side view (X-Z): projected outline")
    axy.set(xlabel="X [mm]", ylabel="Y [mm]", title="top view (X-Y): projected outline")
    fig.suptitle("Workspaces on the same axes (x: RCM)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
