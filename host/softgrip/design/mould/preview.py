"""Pictures of the mould: the parts in their print orientation (each part's triangles projected orthographically on
a matplotlib axes, shaded by a light, far faces drawn first) and cuts through the assembled mould."""
from __future__ import annotations

import io
import math

import numpy as np

from .options import MM
from .parts import Mould
from .shapes import mesh_arrays

REFINE_MM = 6.0  # triangles at most this long, so one depth per triangle orders the faces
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
    ax.add_collection(PolyCollection(tri[order, :, :2], facecolors=colours, edgecolors="none", antialiased=False))
    ax.set_xlim(p[:, 0].min(), p[:, 0].max())
    ax.set_ylim(p[:, 1].min(), p[:, 1].max())
    ax.set_aspect("equal")
    ax.set_axis_off()


def preview_png(mould: Mould, dpi: int = 90) -> bytes:
    """PNG bytes showing every part of the mould, one panel each (sizes in mm)."""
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


def _section(solid, axis: int, at: float):
    # Contours of the solid cut by the plane x (axis 0) or y (axis 1) = at, in (along, z) coordinates.
    if axis == 1:  # quarter turn about x: z' = y, y' = -z
        cut = solid.rotate((90.0, 0.0, 0.0)).slice(at)
        return [np.column_stack([c[:, 0], -c[:, 1]]) for c in map(np.asarray, cut.to_polygons())]
    cut = solid.rotate((0.0, -90.0, 0.0)).slice(at)  # quarter turn about y: z' = x, x' = -z
    return [np.column_stack([c[:, 1], -c[:, 0]]) for c in map(np.asarray, cut.to_polygons())]


def _fill(ax, contours, colour, dz=0.0, label=None):
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path
    if not contours:
        return
    verts, codes = [], []
    for c in contours:
        c = c / MM + (0.0, dz / MM)
        verts += list(c) + [c[0]]
        codes += [Path.MOVETO] + [Path.LINETO] * (len(c) - 1) + [Path.CLOSEPOLY]
    ax.add_patch(PathPatch(Path(verts, codes), facecolor=colour, edgecolor="k", linewidth=0.4, label=label))


def section_png(mould: Mould, dpi: int = 90) -> bytes:
    """PNG bytes of two cuts through the assembled mould with the cast silicone in it: along the finger through the
    passage and the tube socket (y = 0), and across it through airbag 2; the tray is drawn below, moved down.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    o = mould.options
    drop = -(o.shell + 4 * MM)  # the tray and base layer drawn this far below their place
    cast = {"silicone: body": (mould.body_cavity(), "#cccccc", 0.0), "silicone: base layer": (mould.base_cavity(), "#999999", drop)}
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.2), gridspec_kw={"width_ratios": [4, 1.4]})
    x_airbag = float(mould.finger.airbags[1].centre[0])
    for ax, (axis, at, title) in zip(axes, ((1, 0.0, "along the finger, y = 0 (passage, tube socket)"),
                                            (0, x_airbag, f"across, airbag 2 (x = {x_airbag / MM:g} mm)"))):
        for name, part in mould.parts.items():
            dz = drop if name == "tray" else 0.0
            _fill(ax, _section(part.solid, axis, at), _COLOURS[name], dz, part.title if axis == 1 else None)
        for name, (solid, colour, dz) in cast.items():
            _fill(ax, _section(solid, axis, at), colour, dz, name if axis == 1 else None)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x [mm]" if axis == 1 else "y [mm]")
        ax.set_ylabel("z [mm]")
        ax.tick_params(labelsize=7)
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=7, loc="lower center", ncol=6, frameon=False)
    fig.suptitle("assembled mould, cut (tray and base layer drawn below their place)", fontsize=10)
    fig.tight_layout(rect=(0.0, 0.1, 1.0, 0.95))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()
