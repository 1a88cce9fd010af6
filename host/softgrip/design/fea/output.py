"""Deformed-shape outputs of an FE analysis: a side-view PNG (the symmetry-plane section, deformed over the
undeformed outline) and a VTU of the whole finger (the half model mirrored) with the displacement field,
which ParaView opens (Warp By Vector on "displacement" shows the deformed finger)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .solver import FingerFE

_SIDE = [0, 1, 5, 4]          # VTK hexahedron corners of the y = 0 face


def _section_quads(fe: FingerFE):
    m = fe.mesh
    on_plane = np.all(m.points[m.cells[:, _SIDE], 1] == 0.0, axis=1)
    return m.cells[on_plane][:, _SIDE]


# Side view of the deformed section (mm) over the undeformed one.
def write_png(path, fe: FingerFE, u, title: str = "") -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    quads = _section_quads(fe)
    x0 = fe.mesh.points[:, [0, 2]] * 1e3
    x1 = fe.positions(u)[:, [0, 2]] * 1e3
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.add_collection(PolyCollection(x0[quads], facecolors="none", edgecolors="0.75", linewidths=0.4))
    ax.add_collection(PolyCollection(x1[quads], facecolors="tab:blue", edgecolors="k", linewidths=0.3, alpha=0.8))
    pts = np.vstack([x0, x1])
    ax.set_xlim(pts[:, 0].min() - 5, pts[:, 0].max() + 5)
    ax.set_ylim(pts[:, 1].min() - 5, pts[:, 1].max() + 5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# VTU of the whole finger (both halves) with point data "displacement" (m).
def write_vtu(path, fe: FingerFE, u) -> None:
    import meshio
    m = fe.mesh
    pts = m.points
    disp = u.reshape(-1, 3)
    mirror = np.nonzero(pts[:, 1] > 0)[0]
    index = np.arange(len(pts))
    index[mirror] = len(pts) + np.arange(len(mirror))
    all_pts = np.vstack([pts, pts[mirror] * [1, -1, 1]])
    all_disp = np.vstack([disp, disp[mirror] * [1, -1, 1]])
    mirrored = index[m.cells][:, [3, 2, 1, 0, 7, 6, 5, 4]]     # reflected cells, corners reordered upright
    cells = np.vstack([m.cells, mirrored])
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    meshio.write(str(path), meshio.Mesh(all_pts, [("hexahedron", cells)], point_data={"displacement": all_disp}))
