"""Snapshots of a run as PNG or SVG bytes (matplotlib, imported inside the function).

Soft discs are drawn from their boundary rings (deformed), hard discs as circles;
the periodic images of the cell's neighbours are drawn faded so the pattern reads.
"""

from __future__ import annotations

import io
import os
import re
from pathlib import Path

import numpy as np

__all__ = ["snapshot_png", "snapshot", "frame_name", "check_frames", "write_frames"]

#: the names ``write_frames`` gives (and the only files ``--force`` ever removes)
FRAME_RE = re.compile(r"frame_\d{3,}\.(png|svg)")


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


def frame_name(index: int, fmt: str) -> str:
    return f"frame_{index:03d}.{fmt}"


def _frames_and_others(folder: Path, ignore: Path | None = None) -> tuple[list[Path], list[str]]:
    frames, others = [], []
    for p in sorted(folder.iterdir()):
        if ignore is not None and p.name == ignore.name:
            continue
        if FRAME_RE.fullmatch(p.name) and p.is_file() and not p.is_symlink():
            frames.append(p)
        else:
            others.append(p.name + ("/" if p.is_dir() and not p.is_symlink() else ""))
    return frames, others


def check_frames(folder: Path, *, force: bool = False, _staging: Path | None = None) -> None:
    """Refuse (one line) before any work unless snapshots may go into ``folder``.

    Without ``force`` it must hold no frames yet (other files may stay beside them); with
    ``force`` it must hold nothing but frames an earlier run wrote (``frame_NNN.png|svg``),
    which the new run replaces, so no old frame of another run or format survives."""
    from ..errors import InputError, OutputError

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"--frames {str(folder)!r} is a file; give a folder")
    if not folder.exists():
        return
    frames, others = _frames_and_others(folder, _staging)
    if frames and not force:
        raise InputError(f"--frames {str(folder)!r} already holds frames ({frames[0].name}); "
                         "pass --force to replace them")
    if force and others:
        raise OutputError(f"--frames {str(folder)!r} holds {others[0]!r}, which granular simulate did not write; "
                          "--force replaces only a folder of frame_NNN.png/.svg files: move it away or give "
                          "another folder")


def write_frames(result, folder: Path, fmt: str = "png", *, force: bool = False) -> list[Path]:
    """Every frame of ``result`` as ``folder/frame_NNN.fmt``: all of them or none.

    The frames are drawn into a staging folder and moved in once all are done; with
    ``force`` the earlier frames (either format) that the new run does not rewrite are
    removed, and nothing else ever is (``check_frames``)."""
    from ..bundle.folder import merge_into, put_in_place, staged
    from ..errors import InputError

    if fmt not in ("png", "svg"):
        raise InputError(f"--frame-format = {fmt!r}; valid: png, svg")
    folder = Path(folder)
    check_frames(folder, force=force)
    target = Path(os.path.abspath(folder))
    fresh = not target.exists()
    with staged(target, inside=not fresh, what="write frames into", shown=str(folder)) as staging:
        names = []
        for i in range(len(result.frames)):
            name = frame_name(i, fmt)
            (staging / name).write_bytes(snapshot(result, i, fmt))
            names.append(name)
        if fresh:
            put_in_place(staging, target, force=False, reader=lambda doc: None, writer="granular simulate",
                         shown=str(folder))
        else:
            check_frames(folder, force=force, _staging=staging)   # again: drawing took a while
            old = _frames_and_others(target, staging)[0]
            merge_into(staging, target, force=force)
            keep = set(names)
            for p in old:
                if p.name not in keep:
                    p.unlink(missing_ok=True)
    return [folder / n for n in names]
