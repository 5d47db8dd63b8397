"""Snapshots of a run as PNG or SVG bytes (matplotlib, imported inside the function).

Soft discs are drawn from their boundary rings (deformed), hard discs as circles;
the periodic images of the cell's neighbours are drawn faded so the pattern reads.
"""

from __future__ import annotations

import io

import numpy as np

__all__ = ["snapshot_png", "snapshot"]


def snapshot(result, index: int, fmt: str = "png", images: int = 1) -> bytes:
    """Frame ``index`` of ``result.frames`` as ``fmt`` ("png" or "svg") bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    eps, x, F = result.frames[index]
    periodic = getattr(result.space, "periodic", True)
    if not periodic:             # a fixture: no images; the red box is the cavity (walls, plate)
        images = 0
    L = result.layout
    lat = F @ result.space.L0
    fig, ax = plt.subplots(figsize=(5, 5), dpi=110)
    bn = L.boundary_nodes()
    hp = L.hard_points()
    for n1 in range(-images, images + 1):
        for n2 in range(-images, images + 1):
            s = lat @ np.array([n1, n2])
            alpha = 1.0 if n1 == n2 == 0 else 0.35
            for b in range(L.n_soft):         # the meshed hard discs (deformable-hard) in the hard colour
                hard = b >= L.n_soft_bodies
                ax.add_patch(Polygon(x[bn[b]] + s, closed=True, fc="#636363" if hard else "#9ecae1",
                                     ec="k" if hard else "#3182bd", lw=0.5 if hard else 0.6, alpha=alpha))
            for h in range(L.n_hard):
                ax.add_patch(Circle(x[hp[h]] + s, L.hard_radii[h], fc="#636363", ec="k", lw=0.5, alpha=alpha))
    cell = np.array([[0, 0], lat[:, 0], lat[:, 0] + lat[:, 1], lat[:, 1], [0, 0]])
    ax.plot(cell[:, 0], cell[:, 1], "r-", lw=0.8)
    c = cell[:4].mean(axis=0)
    span = (1.2 if periodic else 0.6) * np.abs(lat).sum(axis=1).max()
    ax.set_xlim(c[0] - span, c[0] + span)
    ax.set_ylim(c[1] - span, c[1] + span)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(f"ε = {eps:.3f}")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def snapshot_png(result, index: int) -> bytes:
    return snapshot(result, index, "png")
