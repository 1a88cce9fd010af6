"""Large-deformation hyperelastic finite elements of the finger's half model (scikit-fem Q1 hexahedra).

Total Lagrangian; Q1/P0 mean-dilatation treatment of the near-incompressibility (kappa = kappa_ratio * mu);
the gas pressure is a follower load on the deformed cavity walls (its load stiffness is assembled, so Newton
converges quadratically); the fixed end face is clamped and y = 0 is a symmetry plane. Newton's method at a
prescribed pressure, or at a prescribed cavity volume with the pressure an unknown (which passes the
pressure's limit points); a step that turns an element inside out is cut in half.
scikit-fem gives the mesh, the reference basis, its quadrature and the Jacobians; the element loops are
vectorised numpy; the linear systems go to SuperLU (scipy).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, ElementHex1, MeshHex

from .material import _det, inv3, stress, stress_and_tangent, to_voigt
from .mesh import FingerMesh

SKFEM_ORDER = [0, 3, 1, 4, 2, 7, 5, 6]     # VTK hexahedron corners -> scikit-fem's MeshHex corners
import os
_DEBUG = bool(os.environ.get("SOFTGRIP_FE_DEBUG"))
_G = 0.5 + np.array([-0.5, 0.5]) / np.sqrt(3.0)
_FACE_QP = [(xi, eta) for xi in _G for eta in _G]


class ConvergenceError(RuntimeError):
    """Newton could not reach the requested load even with the smallest load step."""


@dataclass
class State:
    u: np.ndarray          # (3 N,) nodal displacements, dof = 3 node + component
    pressure: float        # Pa


def _skew(v):
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


# Sparse pattern of blocks of dofs: (rows, cols) of every local entry and where it lands in the CSR data.
def _pattern(blocks: np.ndarray, n: int):
    rows = np.repeat(blocks, blocks.shape[1], axis=1).ravel()
    cols = np.tile(blocks, (1, blocks.shape[1])).ravel()
    return rows, cols


class FingerFE:
    def __init__(self, mesh: FingerMesh, law, kappa_ratio: float = 1000.0):
        self.mesh, self.law = mesh, law
        self.kappa = kappa_ratio * law.shear_modulus
        sk = MeshHex(mesh.points.T.copy(), mesh.cells[:, SKFEM_ORDER].T.copy())
        basis = Basis(sk, ElementHex1(), intorder=3)
        self.enodes = basis.element_dofs.T                                       # (E, 8)
        self.grad = np.stack([basis.basis[a][0].grad for a in range(8)], 0).transpose(2, 3, 0, 1)  # (E,q,8,3)
        self.dx = np.asarray(basis.dx)                                            # (E, q)
        self.vol0 = self.dx.sum(1)
        self.ndof = 3 * mesh.n_nodes
        self.edofs = (3 * self.enodes[:, :, None] + np.arange(3)).reshape(len(self.enodes), 24)
        faces = mesh.pressure_faces
        self.fdofs = (3 * faces[:, :, None] + np.arange(3)).reshape(len(faces), 12)
        er, ec = _pattern(self.edofs, self.ndof)
        fr, fc = _pattern(self.fdofs, self.ndof)
        rows, cols = np.concatenate([er, fr]), np.concatenate([ec, fc])
        key = rows * self.ndof + cols
        uniq, self._slot = np.unique(key, return_inverse=True)
        self._rows, self._cols = uniq // self.ndof, uniq % self.ndof
        self._n_elem_entries = len(er)
        fixed = np.zeros(self.ndof, dtype=bool)
        fixed[(3 * mesh.fixed_nodes[:, None] + np.arange(3)).ravel()] = True
        fixed[3 * mesh.symmetry_nodes + 1] = True
        self.fixed = fixed

    # Current coordinates (N, 3).
    def positions(self, u):
        return self.mesh.points + u.reshape(-1, 3)

    # Mixed u-p (Q1/P0) residual at displacement u, element pressures pe and gas pressure p, with the
    # element pressures condensed out: returns (r, K, volume, c, g) where r = f_int - f_ext + (kappa/V) c g is
    # the condensed force residual, K the condensed tangent, c = int J dV - V - V pe/kappa the elements'
    # volume-constraint residual and g = d(int J dV)/du per element (E, 24).
    def residual(self, u, p, pe=None, tangent=True):
        ue = u.reshape(-1, 3)[self.enodes]                                        # (E, 8, 3)
        G, dx = self.grad, self.dx
        F = np.eye(3) + np.einsum("eai,eqaj->eqij", ue, G)
        J = _det(F)
        if not np.all(J > 0):
            raise FloatingPointError("an element turned inside out")
        jv = (J * dx).sum(1)
        if pe is None:
            pe = self.kappa * (jv / self.vol0 - 1.0)
        c = jv - self.vol0 - self.vol0 * pe / self.kappa
        C = np.einsum("eqki,eqkj->eqij", F, F)
        if tangent:
            S, D = stress_and_tangent(self.law, C, pe[:, None])
        else:
            S, D = to_voigt(stress(self.law, C, pe[:, None])), None
        FG = np.einsum("eqiI,eqaJ->eqIJai", F, G)                                 # F_iI dN_a/dX_J
        B = np.stack([FG[:, :, 0, 0], FG[:, :, 1, 1], FG[:, :, 2, 2], FG[:, :, 0, 1] + FG[:, :, 1, 0],
                      FG[:, :, 1, 2] + FG[:, :, 2, 1], FG[:, :, 0, 2] + FG[:, :, 2, 0]], 2)
        B = B.reshape(B.shape[0], B.shape[1], 6, 24)
        fint = np.einsum("eqvk,eqv->ek", B, S * dx[..., None])
        finv = inv3(F)
        gvol = (G @ (finv * (J * dx)[..., None, None])).sum(1).reshape(-1, 24)   # J F^-T : grad N, integrated
        r = np.zeros(self.ndof)
        np.add.at(r, self.edofs, fint + (self.kappa * c / self.vol0)[:, None] * gvol)
        fext, kf, volume = self._pressure(u, p, tangent)
        np.add.at(r, self.fdofs, -fext)
        if not tangent:
            return r, None, volume, c, gvol
        ke = np.zeros((len(B), 24, 24))
        Sm = np.zeros(S.shape[:-1] + (3, 3))
        for v, (i, j) in enumerate([(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)]):
            Sm[..., i, j] = Sm[..., j, i] = S[..., v]
        for q in range(B.shape[1]):
            bq = B[:, q]
            ke += bq.transpose(0, 2, 1) @ ((D[:, q] * dx[:, q, None, None]) @ bq)
        geo = ((G @ (Sm * dx[..., None, None])) @ G.transpose(0, 1, 3, 2)).sum(1)
        ke += np.einsum("eab,ij->eaibj", geo, np.eye(3)).reshape(-1, 24, 24)
        ke += (self.kappa / self.vol0)[:, None, None] * gvol[:, :, None] * gvol[:, None, :]
        data = np.bincount(self._slot, weights=np.concatenate([ke.ravel(), kf.ravel()]), minlength=len(self._rows))
        K = sp.csr_matrix((data, (self._rows, self._cols)), shape=(self.ndof, self.ndof))
        return r, K, volume, c, gvol

    # Follower pressure on the cavity faces: nodal forces, their load stiffness (d residual / du) and the
    # enclosed half-cavity volume (the clamped plane x = 0 and the symmetry plane y = 0 close it).
    def _pressure(self, u, p, tangent):
        xq = self.positions(u)[self.mesh.pressure_faces]                         # (F, 4, 3)
        f = np.zeros(xq.shape)
        k = np.zeros((len(xq), 4, 3, 4, 3)) if tangent else None
        volume = 0.0
        for xi, eta in _FACE_QP:
            n = np.array([(1 - xi) * (1 - eta), xi * (1 - eta), xi * eta, (1 - xi) * eta])
            dxi = np.array([-(1 - eta), 1 - eta, eta, -eta])
            deta = np.array([-(1 - xi), -xi, xi, 1 - xi])
            x_xi = np.einsum("a,fai->fi", dxi, xq)
            x_eta = np.einsum("a,fai->fi", deta, xq)
            normal = np.cross(x_xi, x_eta)                                        # into the cavity
            f -= 0.25 * p * n[None, :, None] * normal[:, None, :]
            volume -= 0.25 / 3.0 * np.einsum("fi,fi->", np.einsum("a,fai->fi", n, xq), normal)
            if tangent:
                blk = deta[None, :, None, None] * _skew(x_xi)[:, None] - dxi[None, :, None, None] * _skew(x_eta)[:, None]
                k += 0.25 * p * np.einsum("a,fbij->faibj", n, blk)
        return f.reshape(-1, 12), (k.reshape(-1, 12, 12) if tangent else None), volume

    # Newton's method at pressure p from the guess u (extra_fixed: more dofs held at their guess value).
    # Slender soft fingers make the residual norm jump on the stretch a rotation step leaves behind, so
    # convergence is judged on the step: max |du| below tol_u times the element size, or the energy norm
    # |du . r| below 1e-16 of the first iteration's; a full step that turns an element inside out is halved.
    # Returns (u, pe, iterations) or raises ConvergenceError.
    def newton(self, u, pe, p, extra_fixed=None, max_iter=12, tol_u=1e-5):
        u, pe, _, it = self._newton(u, pe, p, None, extra_fixed, max_iter, tol_u)
        return u, pe, it

    # Newton's method with the half-cavity volume prescribed (volume) and the gas pressure an unknown (p is
    # its guess): the bordered system [K -q; -q^T 0] [du; dp] = -[r; V - volume], q = dV/du, solved with one
    # factorisation of K (two right-hand sides). Passes limit points of the pressure. Returns (u, pe, p, its).
    def newton_volume(self, u, pe, p, volume, max_iter=12, tol_u=1e-5):
        return self._newton(u, pe, p, volume, None, max_iter, tol_u)

    def _newton(self, u, pe, p, volume, extra_fixed, max_iter, tol_u):
        free = ~self.fixed
        if extra_fixed is not None:
            free[extra_fixed] = False
        e_ref, last = None, None
        size = self.mesh.h
        it = 0
        while it < max_iter:
            it += 1
            try:
                r, K, vol, c, g = self.residual(u, p, pe)
            except FloatingPointError as exc:
                if last is None or last[5] < 1e-2:
                    raise ConvergenceError(str(exc)) from None
                u0, pe0, p0, du, dpe, dp, alpha = last       # back off along the last step
                alpha *= 0.5
                u, pe, p = u0 + alpha * du, pe0 + alpha * dpe, p0 + alpha * dp
                last = (u0, pe0, p0, du, dpe, dp, alpha)
                continue
            du = np.zeros_like(u)
            dp = 0.0
            try:
                lu = spla.splu(K[free][:, free].tocsc(), permc_spec="NATURAL")
                du[free] = lu.solve(-r[free])
                if volume is not None:                       # bordered solve: K b = q, dp from the constraint
                    q = self.volume_gradient(u)[free]
                    b = lu.solve(q)
                    dp = (volume - vol - q @ du[free]) / (q @ b)
                    du[free] += dp * b
            except RuntimeError as exc:                      # singular tangent
                raise ConvergenceError(f"singular tangent ({exc})") from None
            energy = abs(float(du @ r))
            e_ref = energy if e_ref is None else e_ref
            step = float(np.max(np.abs(du)))
            if _DEBUG:
                print(f"  newton {it} |r| {np.linalg.norm(r[free]):.3e} |du| {step:.3e} E {energy:.3e}"
                      f" p {p:.1f} dp {dp:.3e}", flush=True)
            if not np.isfinite(step) or step > 0.5 * self.mesh.solid.geometry.length:
                raise ConvergenceError("Newton diverged")
            dpe = self.kappa / self.vol0 * (np.einsum("ek,ek->e", g, du[self.edofs]) + c)
            last = (u, pe, p, du, dpe, dp, 1.0)
            u, pe, p = u + du, pe + dpe, p + dp
            small_dp = volume is None or abs(dp) <= 1e-6 * max(abs(p), 1e3)
            if (step <= tol_u * size or energy <= 1e-16 * e_ref) and small_dp:
                try:
                    self.residual(u, p, pe, tangent=False)
                    return u, pe, p, it
                except FloatingPointError:
                    continue
        at = f"{p / 1e3:.2f} kPa" if volume is None else f"volume {2 * volume * 1e6:.3f} cm^3"
        raise ConvergenceError(f"Newton did not converge in {max_iter} iterations at {at}")

    # dV/du of the half-cavity volume (ndof,): the follower load of a unit pressure.
    def volume_gradient(self, u):
        f, _, _ = self._pressure(u, 1.0, False)
        q = np.zeros(self.ndof)
        np.add.at(q, self.fdofs, f)
        return q

    # Smallest det F over all quadrature points at displacement u.
    def min_jacobian(self, u) -> float:
        ue = u.reshape(-1, 3)[self.enodes]
        return float(_det(np.eye(3) + np.einsum("eai,eqaj->eqij", ue, self.grad)).min())

    def _load_scale(self, p):
        return max(abs(p), 1.0) * self.mesh.solid.geometry.airbag_length * self.mesh.solid.geometry.airbag_depth
