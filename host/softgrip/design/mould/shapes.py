"""Solids for the mould parts as manifold3d meshes in the finger frame (m), and the topology report every
written part is held to."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold

from ...plant.solid import Box

SEGMENTS = 48  # facets around a round hole or pin


def box(lo, hi) -> Manifold:
    """The axis-aligned box between two corners (m)."""
    return Manifold.cube(tuple(float(v) for v in np.subtract(hi, lo))).translate(tuple(float(v) for v in lo))


def solid_of(b: Box) -> Manifold:
    """A Box of softgrip.plant.solid as a solid."""
    return box(b.lo, b.hi)


def drafted_box(b: Box, slope: float, root_low: bool) -> Manifold:
    """The box with its two x faces leaning by `slope` (tan of the draft angle) about mid-height, widest at the root
    face (z of lo when root_low, else z of hi): the section at mid-height and the volume are the box's.
    """
    if slope == 0.0:
        return solid_of(b)
    zmid = 0.5 * (b.lo[2] + b.hi[2])
    points = []
    for z in (b.lo[2], b.hi[2]):
        grow = slope * ((zmid - z) if root_low else (z - zmid))
        for x in (b.lo[0] - grow, b.hi[0] + grow):
            for y in (b.lo[1], b.hi[1]):
                points.append((x, y, z))
    return Manifold.hull_points(points)


def draft_growth(b: Box, slope: float) -> float:
    """Half the extra width (m) of a drafted box at its root (and half the width it loses at its tip)."""
    return slope * 0.5 * (b.hi[2] - b.lo[2])


def rod_x(x0: float, x1: float, d: float, y: float, z: float) -> Manifold:
    """A round rod of diameter d along x from x0 to x1, its axis at (y, z); all in m."""
    return Manifold.cylinder(x1 - x0, d / 2.0, -1.0, SEGMENTS).rotate((0.0, 90.0, 0.0)).translate((x0, y, z))


def rod_z(z0: float, z1: float, d: float, x: float, y: float) -> Manifold:
    """A round rod of diameter d along z from z0 to z1, its axis at (x, y); all in m."""
    return Manifold.cylinder(z1 - z0, d / 2.0, -1.0, SEGMENTS).translate((x, y, z0))


def mesh_arrays(solid: Manifold) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) and triangles (M, 3) of a solid (vertices in the solid's unit)."""
    mesh = solid.to_mesh()
    return np.asarray(mesh.vert_properties[:, :3], dtype=float), np.asarray(mesh.tri_verts, dtype=np.int64)


@dataclass(frozen=True)
class Topology:
    """What a triangle surface is: closed, consistently oriented, its signed volume (unit^3) and its number of shells.
    """
    closed: bool      # every edge borders exactly two triangles
    oriented: bool    # every edge is walked once each way (consistent winding)
    volume: float     # signed volume of the surface; positive when the normals point out
    shells: int       # connected pieces (0: not counted)

    @property
    def solid(self) -> bool:
        """True for one closed, oriented shell of positive volume."""
        return self.closed and self.oriented and self.volume > 0.0 and self.shells in (0, 1)


def topology(vertices: np.ndarray, triangles: np.ndarray, count_shells: bool = True) -> Topology:
    """Topology of a triangle surface given as indexed triangles (vertices already merged)."""
    t = np.asarray(triangles, dtype=np.int64)
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = int(t.max()) + 1 if len(t) else 1
    lo, hi = directed.min(axis=1), directed.max(axis=1)
    _, counts = np.unique(lo * n + hi, return_counts=True)
    closed = bool(len(t)) and bool(np.all(counts == 2))
    _, dcounts = np.unique(directed[:, 0] * n + directed[:, 1], return_counts=True)
    oriented = closed and bool(np.all(dcounts == 1))
    v = np.asarray(vertices, dtype=float)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    return Topology(closed, oriented, volume, _shells(len(v), directed) if count_shells else 0)


def _shells(n_vertices: int, edges: np.ndarray) -> int:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n_vertices, n_vertices))
    used = np.zeros(n_vertices, dtype=bool)
    used[edges.ravel()] = True
    _, labels = connected_components(graph, directed=False)
    return len(np.unique(labels[used]))


def merge_soup(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merges the corners of a triangle soup (as read from an STL) into indexed vertices."""
    flat = np.asarray(corners).reshape(-1, 3)
    unique, index = np.unique(flat, axis=0, return_inverse=True)
    return unique, index.reshape(-1, 3)
