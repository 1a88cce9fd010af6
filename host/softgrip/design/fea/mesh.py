"""Structured hexahedral mesh of the finger's half model (y >= 0) built from softgrip.plant.solid.

The grid lines along each axis are every box face coordinate of the FingerSolid (solid.planes(axis)), with
equal subdivisions between neighbouring planes so that no element is longer than the target size h; a cell
is silicone when solid.contains(cell centre). The mesh carries the node sets the solver and the outputs need:
the clamped end face, the symmetry plane, the tip end face, the cavity faces (pressure), the facing walls of
every groove and the gripping face's profile.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...plant.solid import FingerSolid

MIN_ELEMENTS_ACROSS_WALL = 1
MIN_WALL_FRACTION = 0.25   # a wall thinner than this fraction of h (or 0.5 mm) is not resolved


@dataclass
class FingerMesh:
    solid: FingerSolid
    h: float                 # target element size, m
    xs: np.ndarray           # grid lines
    ys: np.ndarray
    zs: np.ndarray
    points: np.ndarray       # (N, 3) node coordinates
    cells: np.ndarray        # (E, 8) node indices, VTK hexahedron order
    node_index: np.ndarray   # (nx+1, ny+1, nz+1) grid -> node (-1 where unused)
    pressure_faces: np.ndarray   # (F, 4) quads on cavity walls; (x_xi cross x_eta) points into the cavity
    groove_pairs: list       # per groove: (left nodes, right nodes, axis node pair)

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    def nodes_at(self, axis: int, index: int) -> np.ndarray:
        sl = [slice(None)] * 3
        sl[axis] = index
        n = self.node_index[tuple(sl)].ravel()
        return n[n >= 0]

    @property
    def fixed_nodes(self) -> np.ndarray:
        return self.nodes_at(0, 0)

    @property
    def symmetry_nodes(self) -> np.ndarray:
        return self.nodes_at(1, 0)

    @property
    def tip_nodes(self) -> np.ndarray:
        return self.nodes_at(0, len(self.xs) - 1)

    # Nodes of the gripping face (z = 0) in the symmetry plane, fixed end first.
    def gripping_profile(self) -> np.ndarray:
        n = self.node_index[:, 0, 0]
        return n[n >= 0]

    # Nodes of the symmetry-plane section (y = 0) whose x lies in the tip end block.
    def tip_block_profile(self) -> np.ndarray:
        g = self.solid.geometry
        i = np.nonzero(self.xs >= g.length - g.end_length - 1e-12)[0]
        n = self.node_index[i][:, 0, :].ravel()
        return n[n >= 0]


# Grid lines: every plane, and equal subdivisions no longer than h between neighbours.
def _refine(planes: np.ndarray, h: float) -> np.ndarray:
    out = [planes[:1]]
    for a, b in zip(planes[:-1], planes[1:]):
        k = max(1, int(np.ceil((b - a) / h - 1e-9)))
        out.append(np.linspace(a, b, k + 1)[1:])
    return np.concatenate(out)


# Raises ValueError when a wall of the design is thinner than this mesh can resolve.
def check_resolution(solid: FingerSolid, h: float) -> None:
    g = solid.geometry
    walls = {"sidewall (W - b)/2": g.sidewall, "airbag end wall (x - a - g)/2": g.wall, "top face": g.top,
             "strain-limiting layer": g.bottom}
    limit = max(0.5e-3, MIN_WALL_FRACTION * h)
    thin = [f"{k} {v * 1e3:.2f} mm" for k, v in walls.items() if v < limit * (1 - 1e-9)]
    if thin:
        raise ValueError(f"wall thinner than the mesh resolves (limit {limit * 1e3:.2f} mm at element size "
                         f"{h * 1e3:.2f} mm): {', '.join(thin)}")


# The half-model mesh of a solid at target element size h (m).
def finger_mesh(solid: FingerSolid, h: float) -> FingerMesh:
    if not h > 0:
        raise ValueError("element size must be positive")
    check_resolution(solid, h)
    xs = _refine(solid.planes(0), h)
    yp = solid.planes(1)
    ys = _refine(np.concatenate([[0.0], yp[yp > 1e-12]]), h)
    zs = _refine(solid.planes(2), h)
    cx, cy, cz = (0.5 * (v[1:] + v[:-1]) for v in (xs, ys, zs))
    centres = np.stack(np.meshgrid(cx, cy, cz, indexing="ij"), -1).reshape(-1, 3)
    keep = solid.contains(centres).reshape(len(cx), len(cy), len(cz))
    cavity = np.zeros_like(keep)
    for box in solid.cavities:
        inside = np.all((centres > np.asarray(box.lo)) & (centres < np.asarray(box.hi)), axis=1)
        cavity |= inside.reshape(keep.shape)

    ci, cj, ck = np.nonzero(keep)
    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    grid_cells = np.stack([np.ravel_multi_index((ci + a, cj + b, ck + c), (len(xs), len(ys), len(zs)))
                           for a, b, c in corners], axis=1)
    used = np.unique(grid_cells)
    node_index = -np.ones(len(xs) * len(ys) * len(zs), dtype=np.int64)
    node_index[used] = np.arange(len(used))
    cells = node_index[grid_cells]
    gi, gj, gk = np.unravel_index(used, (len(xs), len(ys), len(zs)))
    points = np.stack([xs[gi], ys[gj], zs[gk]], axis=1)
    node_index = node_index.reshape(len(xs), len(ys), len(zs))
    faces = _pressure_faces(keep, cavity, node_index)
    grooves = _groove_pairs(solid, xs, zs, node_index)
    return FingerMesh(solid, h, xs, ys, zs, points, cells, node_index, faces, grooves)


# Quads between a silicone cell and a cavity cell, ordered so that x_xi cross x_eta points into the cavity.
def _pressure_faces(keep, cavity, node_index) -> np.ndarray:
    quads = []
    for axis in range(3):
        k1, k2 = (axis + 1) % 3, (axis + 2) % 3
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        for sign, solid_side, cav_side in ((+1, lo, hi), (-1, hi, lo)):
            hit = keep[tuple(solid_side)] & cavity[tuple(cav_side)]
            idx = np.array(np.nonzero(hit))           # cell index of the silicone side (in the sliced frame)
            if idx.size == 0:
                continue
            plane = idx[axis] + 1                      # the face between the two cells
            base = idx.copy()
            base[axis] = plane
            offsets = [(0, 0), (1, 0), (1, 1), (0, 1)] if sign > 0 else [(0, 0), (0, 1), (1, 1), (1, 0)]
            q = []
            for o1, o2 in offsets:
                c = base.copy()
                c[k1] += o1
                c[k2] += o2
                q.append(node_index[c[0], c[1], c[2]])
            quads.append(np.stack(q, axis=1))
    return np.concatenate(quads) if quads else np.zeros((0, 4), dtype=np.int64)


# For each groove: its two facing walls' nodes paired at equal (y, z), and the axis nodes at its bottom (y = 0).
def _groove_pairs(solid, xs, zs, node_index) -> list:
    out = []
    for box in solid.grooves:
        il = int(np.argmin(abs(xs - box.lo[0])))
        ir = int(np.argmin(abs(xs - box.hi[0])))
        kb = int(np.argmin(abs(zs - box.lo[2])))
        left = node_index[il, :, kb:].ravel()
        right = node_index[ir, :, kb:].ravel()
        ok = (left >= 0) & (right >= 0)
        out.append((left[ok], right[ok], (node_index[il, 0, kb], node_index[ir, 0, kb])))
    return out
