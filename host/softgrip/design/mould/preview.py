"""A picture of the mould parts in their print orientation: each part's triangles projected orthographically on a
matplotlib axes, shaded by a light, far faces drawn first."""
from __future__ import annotations

import io
import math

import numpy as np

from .options import MM
from .parts import Mould
from .shapes import mesh_arrays

REFINE_MM = 3.0  # triangles at most this long, so one depth per triangle orders the faces
_COLOURS = {"body_mould": "#4c78a8", "core_lid": "#f58518", "port_pin": "#54a24b", "tray": "#b279a2"}


def _view(elev_deg: float, azim_deg: float) -> np.ndarray:
    # Rows: screen right, screen up, towards the viewer.
    e, a = math.radians(elev_deg), math.radians(azim_deg)
    towards = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    return np.array([right, np.cross(towards, right), towards])


# Draws one solid (vertices in mm) on a 2-D axes.
def _draw(ax, vertices, triangles, colour, view) -> None:
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgb
    p = vertices @ view.T
    tri = p[triangles]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    front = n[:, 2] > 0
    tri, n = tri[front], n[front]
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    light = np.array([-0.35, 0.45, 0.82])
    shade = 0.3 + 0.7 * np.clip(n @ (light / np.linalg.norm(light)), 0.0, 1.0)
    order = np.argsort(tri[:, :, 2].mean(axis=1))
    colours = np.outer(shade[order], to_rgb(colour))
    ax.add_collection(PolyCollection(tri[order, :, :2], facecolors=colours, edgecolors=colours, linewidths=0.3))
    ax.set_xlim(p[:, 0].min(), p[:, 0].max())
    ax.set_ylim(p[:, 1].min(), p[:, 1].max())
    ax.set_aspect("equal")
    ax.set_axis_off()


# PNG bytes showing every part of the mould, one panel each.
def preview_png(mould: Mould, dpi: int = 90) -> bytes:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(10, 7))
    grid = fig.add_gridspec(3, 4)
    slots = {"body_mould": grid[0, :], "core_lid": grid[1, :], "tray": grid[2, :3], "port_pin": grid[2, 3]}
    view = _view(40.0, -70.0)
    for part in mould.parts.values():
        ax = fig.add_subplot(slots.get(part.name, grid[2, 3]))
        v, t = mesh_arrays(part.printed().scale((1 / MM,) * 3).refine_to_length(REFINE_MM))
        _draw(ax, v, t, _COLOURS.get(part.name, "#888888"), view)
        size = v.max(axis=0) - v.min(axis=0)
        ax.set_title(f"{part.title}: {size[0]:.0f} x {size[1]:.0f} x {size[2]:.0f} mm", fontsize=9)
    g = mould.geometry
    fig.suptitle(f"softgrip mould, print orientation: n {g.n_airbags}, x {g.pitch / MM:g}, a {g.airbag_width / MM:g}, "
                 f"b {g.airbag_length / MM:g}, W {g.width / MM:g}, L {g.length / MM:g} mm", fontsize=10)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.92, wspace=0.05, hspace=0.25)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()
