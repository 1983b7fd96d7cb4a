"""Charts of a run (matplotlib, Agg backend: no display): where the stiffness is lost, and
the section forces along each beam member."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem.output.images import Picture


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def budget_chart(budget: dict, path: Path, title: str, rows: int = 14) -> Picture:
    """Horizontal bars: share of the tip displacement along the load, by part and joint.

    ``budget`` is ``results.json`` → ``compliance_budget``; the largest ``rows`` items are
    drawn, the rest summed into one bar.
    """
    from fem.output.report import budget_items

    plt = _plt()
    items = budget_items(budget)
    shown = items[:rows]
    labels = [k for k, _ in shown]
    share = [100 * v["share"] for _, v in shown]
    if len(items) > rows:
        labels.append(f"{len(items) - rows} others")
        share.append(100 * sum(v["share"] for _, v in items[rows:]))
    colours = ["tab:orange" if k.startswith("joint") else "tab:blue" for k in labels]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(labels) + 1.6), dpi=110)
    y = np.arange(len(labels))[::-1]
    ax.barh(y, share, color=colours)
    for yi, s in zip(y, share, strict=True):
        ax.text(s, yi, f" {s:.1f} %", va="center", fontsize=8)
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xlabel("share of the tip displacement along the load [%]")
    ax.set_xlim(0, max(share) * 1.18 if share else 1)
    ax.set_title(
        f"{title}: compliance budget ({budget['total_mm']:.4g} mm along the load; "
        "parts blue, joints orange)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Picture(Path(path), "compliance budget: share of the tip displacement along the load")


def member_stations(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``(n_cells, 2)`` distance of each element end from the part's first node, mm.

    Along the cells in their order (a member meshed as a chain); a cell that does not start
    where the previous one ended starts a new run from the distance reached so far.
    """
    L = np.linalg.norm(points[cells[:, 1]] - points[cells[:, 0]], axis=1)
    start = np.concatenate([[0.0], np.cumsum(L)[:-1]])
    return np.stack([start, start + L], axis=1)


def section_force_chart(model, stresses: dict, path: Path, title: str) -> Picture | None:
    """N, V = |(Vy, Vz)|, M = |(My, Mz)| and T along every beam part; None without beams."""
    beams = [p for p in model.parts if stresses[p.name].end_forces is not None]
    if not beams:
        return None
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), dpi=100, sharex=False)
    names = ("N [N]", "V = |(Vy, Vz)| [N]", "M = |(My, Mz)| [N·mm]", "T [N·mm]")
    for p in beams:
        f = stresses[p.name].end_forces  # (n, 2, 6)
        s = member_stations(model.points, p.cells).ravel()
        vals = (
            f[..., 0].ravel(),
            np.hypot(f[..., 1], f[..., 2]).ravel(),
            np.hypot(f[..., 4], f[..., 5]).ravel(),
            f[..., 3].ravel(),
        )
        for ax, v in zip(axes, vals, strict=True):
            ax.plot(s, v, lw=1.2, label=p.name)
    for ax, n in zip(axes, names, strict=True):
        ax.set_ylabel(n, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="y", useOffset=False)  # 100 N, not "1e-9 + 1e2"
    axes[-1].set_xlabel("distance along the member from its first node [mm]")
    axes[0].legend(fontsize=6, ncol=4, loc="upper right")
    axes[0].set_title(f"{title}: beam section forces along each member", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Picture(Path(path), "beam section forces N, V, M, T along each member")
