"""Viscous stress of the momentum equation (paper Eq. 8, ∇·(μ(∇u + ∇uᵀ)) with μ from Eq. 14), implicit,
together with the Darcy damping of the same equation (darcy.py) as a diagonal: each step solves

    (ρ_f/Δt + D_f) u* − ∇·(μ (∇u* + ∇u*ᵀ)) = r

for the three face components at once. The full stress is kept (not the paper's ∇·(μ∇u)): with μ jumping
by 10⁹–10¹² between gas, melt and solid-like metal, the ∇uᵀ part is what makes a rigid body move rigidly.

Discretisation (MAC): τ_aa = 2μ ∂_a u_a at the cell centres, τ_ab = μ_e (∂_b u_a + ∂_a u_b) on the edges
shared by an a-face and a b-face, with μ_e the harmonic mean of the four cells round the edge; the force
on an a-face is the difference of those stresses. This operator is the gradient of the discrete viscous
dissipation Σ μ|D(u)|² (Rayleigh function), so it is symmetric positive definite, and conjugate gradients
solve it, preconditioned by exact solves of each component's lines along its own axis (the line kernels
below) and stopped on the residual in that preconditioner's norm (VISCOUS_TOL): on the solid-like hard
case of `make bench` (m) 124 iterations a flow step against 1753 with Jacobi and the 2-norm. Walls: no slip
(a tangential ghost is −u, the normal velocity on a wall face is 0 and that face is not an unknown). An
axis one cell thick is a symmetry direction (a 2-D case run as a slab): no shear across it.

Implicit means no viscous time-step limit at all: a solid-like μ = 10^7.5 Pa s costs CG iterations, not
time steps.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..jit import PARALLEL_MIN_SIZE, by_size, serial_copy
from .multigrid import cg_direction, cg_direction_serial, dot_product, dot_product_serial
from .projection import FRAMES

#: Relative residual at which the viscous solve stops, measured in the preconditioner's norm,
#: √(rᵀM⁻¹r) / √(bᵀM⁻¹b): each row's residual is divided by its own stiffness, so the rows of solid-like metal
#: (~10¹⁸ on the diagonal at μs = 10^7.5 Pa s, against ~10¹⁰ for the melt and ~10⁷ for the gas) do not
#: outweigh the rest. In the plain 2-norm of r a warm start's residual sat in those rows at 10²–10³ × ‖b‖,
#: and reaching 1e-10 took 180 iterations on a saved system of `make bench` (m) where the velocity was within
#: 1e-11 of max |u| after 120 (this norm: 116 iterations, 1.3e-11 of max |u|); on a μs = 1.41 system both
#: norms read alike.
VISCOUS_TOL = 1e-10
#: CG iteration cap for the viscous solve. At μs = 10^7.5 Pa s the 24×20×28 pool box of test_flow_solver takes
#: 66 iterations (94 with the 2-norm, 987 with Jacobi preconditioning and the 2-norm), the 5 µm track of
#: `make bench` (m) 124 a flow step on average (1753); ~9 at μs = 1.41 Pa s.
VISCOUS_MAX_ITER = 2000



@njit(cache=True, parallel=True)
def _edge_harmonic_kernel(mu, a, b, out):
    """out = the harmonic mean of μ over the four cells round each edge of the axis pair (a, b) (cells past a
    wall repeat the wall cell); out has mu's shape +1 along a and b."""
    ax0, ax1, ax2 = int(a == 0), int(a == 1), int(a == 2)
    bx0, bx1, bx2 = int(b == 0), int(b == 1), int(b == 2)
    n0, n1, n2 = mu.shape
    for p0 in prange(out.shape[0]):
        for p1 in range(out.shape[1]):
            for p2 in range(out.shape[2]):
                s = 0.0
                for da in range(2):
                    for db in range(2):
                        # the cell (p − 1 + da along a, p − 1 + db along b), clamped into the grid
                        i = min(max(p0 - ax0 + da * ax0 - bx0 + db * bx0, 0), n0 - 1)
                        j = min(max(p1 - ax1 + da * ax1 - bx1 + db * bx1, 0), n1 - 1)
                        k = min(max(p2 - ax2 + da * ax2 - bx2 + db * bx2, 0), n2 - 1)
                        s = s + 1.0 / mu[i, j, k]
                out[p0, p1, p2] = 4.0 / s


_edge_harmonic = by_size(_edge_harmonic_kernel)


def edge_viscosities(mu: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """μ on the edges along the third axis of every axis pair (a, b), a < b: the harmonic mean of the four
    cells round the edge (cells past a wall repeat the wall cell). Shape: +1 along a and b."""
    out = {}
    for a, b in ((0, 1), (0, 2), (1, 2)):
        shape = tuple(n + (ax in (a, b)) for ax, n in enumerate(mu.shape))
        out[(a, b)] = np.empty(shape)
        _edge_harmonic(mu, a, b, out[(a, b)])
    return out


def _edge(E: dict, a: int, b: int) -> np.ndarray:
    return E[(min(a, b), max(a, b))]


# Stress differences are written out in a helper inlined into the kernel (inline="always"), not called as a
# helper taking arrays: such a call costs ~90 ns in a serial loop (array reference counting), far more than
# the arithmetic (measured).

@njit(cache=True, inline="always")
def _stress_face(Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx, out, a, x, y, z, interior=False):
    """out = diag·U_a − [∇·τ]_a on the a-face (x, y, z), diag·U_a on a wall face. Arrays in their native
    (x, y, z) order; U_a, U_b, U_c and E_ab, E_ac in component a's frame (a, b, c) = FRAMES[a]. In frame
    indices (i, j, k) along (a, b, c) the face force is the difference of τ_aa across the face and of τ_ab,
    τ_ac across its edges. a is a constant where this is inlined: the unit offsets fold away. interior
    (a constant too): the caller knows the face is not a wall face along a, and the test is left out."""
    b = 1 if a == 0 else 0
    c = 1 if a == 2 else 2
    ax, ay, az = int(a == 0), int(a == 1), int(a == 2)
    bx, by, bz = int(b == 0), int(b == 1), int(b == 2)
    cx, cy, cz = int(c == 0), int(c == 1), int(c == 2)
    i = x * ax + y * ay + z * az
    j = x * bx + y * by + z * bz
    k = x * cx + y * cy + z * cz
    n0 = Ua.shape[0] * ax + Ua.shape[1] * ay + Ua.shape[2] * az - 1
    n1 = Ua.shape[0] * bx + Ua.shape[1] * by + Ua.shape[2] * bz
    n2 = Ua.shape[0] * cx + Ua.shape[1] * cy + Ua.shape[2] * cz
    u0 = Ua[x, y, z]
    if not interior and (i == 0 or i == n0):
        out[x, y, z] = diag[x, y, z] * u0
        return
    tn = 2.0 * (mu[x, y, z] * (Ua[x + ax, y + ay, z + az] - u0)
                - mu[x - ax, y - ay, z - az] * (u0 - Ua[x - ax, y - ay, z - az])) * inv_dx
    tb = 0.0
    if n1 > 1:
        if j + 1 < n1:
            tb += Eab[x + bx, y + by, z + bz] * ((Ua[x + bx, y + by, z + bz] - u0)
                                                 + (Ub[x + bx, y + by, z + bz]
                                                    - Ub[x - ax + bx, y - ay + by, z - az + bz])) * inv_dx
        else:
            tb += Eab[x + bx, y + by, z + bz] * (-2.0 * u0) * inv_dx
        if j > 0:
            tb -= Eab[x, y, z] * ((u0 - Ua[x - bx, y - by, z - bz])
                                  + (Ub[x, y, z] - Ub[x - ax, y - ay, z - az])) * inv_dx
        else:
            tb -= Eab[x, y, z] * (2.0 * u0) * inv_dx
    tp = 0.0
    tm = 0.0
    if n2 == 1:
        pass
    elif k + 1 < n2:
        tp = Eac[x + cx, y + cy, z + cz] * ((Ua[x + cx, y + cy, z + cz] - u0)
                                            + (Uc[x + cx, y + cy, z + cz]
                                               - Uc[x - ax + cx, y - ay + cy, z - az + cz])) * inv_dx
    else:
        tp = Eac[x + cx, y + cy, z + cz] * (-2.0 * u0) * inv_dx
    if n2 == 1:
        pass
    elif k > 0:
        tm = Eac[x, y, z] * ((u0 - Ua[x - cx, y - cy, z - cz]) + (Uc[x, y, z] - Uc[x - ax, y - ay, z - az])) * inv_dx
    else:
        tm = Eac[x, y, z] * (2.0 * u0) * inv_dx
    out[x, y, z] = diag[x, y, z] * u0 - (tn + tb + tp - tm) * inv_dx


# One kernel per component, each calling _stress_face with its axis as a constant, and the loops in memory
# order for every component: over transposed views in the frame's order the z faces ran 3.3× slower than
# the x faces (their innermost loop strode across y), and a kernel taking the axis as an argument ran 2×
# slower than the frame-order one (offsets and bounds no longer known at compile time).

@njit(cache=True, parallel=True)
def _stress_apply_x_kernel(out, Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx):
    """out = diag·u − [∇·τ]_x on the x faces (Ua, Ub, Uc = u, v, w; Eab, Eac = μ on the xy, xz edges)."""
    n0, n1, n2 = out.shape
    for x in prange(n0):
        for y in range(n1):
            for z in range(n2):
                _stress_face(Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx, out, 0, x, y, z)


@njit(cache=True, parallel=True)
def _stress_apply_y_kernel(out, Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx):
    """The same on the y faces (Ua, Ub, Uc = v, u, w; Eab, Eac = μ on the xy, yz edges)."""
    n0, n1, n2 = out.shape
    for x in prange(n0):
        for y in range(n1):
            for z in range(n2):
                _stress_face(Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx, out, 1, x, y, z)


@njit(cache=True, parallel=True)
def _stress_apply_z_kernel(out, Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx):
    """The same on the z faces (Ua, Ub, Uc = w, u, v; Eab, Eac = μ on the xz, yz edges). The innermost loop
    runs along z, the faces' own axis: its two wall faces are done apart, so that the loop over the others
    has no test on z (with it in the loop this kernel took 2× the time of the x faces' kernel; the same
    operations either way)."""
    n0, n1, n2 = out.shape
    for x in prange(n0):
        for y in range(n1):
            out[x, y, 0] = diag[x, y, 0] * Ua[x, y, 0]
            out[x, y, n2 - 1] = diag[x, y, n2 - 1] * Ua[x, y, n2 - 1]
            for z in range(1, n2 - 1):
                _stress_face(Ua, Ub, Uc, mu, Eab, Eac, diag, inv_dx, out, 2, x, y, z, True)


@njit(cache=True, parallel=True)
def _stress_diagonal_kernel(mu, Eab, Eac, diag, inv_dx2, out):
    """The diagonal of stress_apply's operator (for the line preconditioner) in component a's frame (the
    arrays are transposed views, FRAMES[a]; built once a step, so not worth stress_apply's memory-order
    kernels: 0.9 % of a 5 µm flow run)."""
    n0 = out.shape[0] - 1
    n1, n2 = out.shape[1], out.shape[2]
    for i in prange(n0 + 1):
        for j in range(n1):
            for k in range(n2):
                d = diag[i, j, k]
                if 0 < i < n0:
                    d += 2.0 * (mu[i, j, k] + mu[i - 1, j, k]) * inv_dx2
                    if n1 > 1:
                        d += Eab[i, j + 1, k] * (1.0 if j + 1 < n1 else 2.0) * inv_dx2
                        d += Eab[i, j, k] * (1.0 if j > 0 else 2.0) * inv_dx2
                    if n2 > 1:
                        d += Eac[i, j, k + 1] * (1.0 if k + 1 < n2 else 2.0) * inv_dx2
                        d += Eac[i, j, k] * (1.0 if k > 0 else 2.0) * inv_dx2
                out[i, j, k] = d


#: Below this size the serial twins run (jit.PARALLEL_MIN_SIZE says why).
PARALLEL_MIN_FACES = PARALLEL_MIN_SIZE
stress_apply = tuple(by_size(k) for k in (_stress_apply_x_kernel, _stress_apply_y_kernel, _stress_apply_z_kernel))
stress_diagonal = by_size(_stress_diagonal_kernel)


@njit(cache=True, parallel=True)
def _cg_advance(u, r, d, Ad, alpha):
    """One component of a CG iteration in one pass: u += α d, r −= α A d. Flat C-contiguous arrays."""
    for q in prange(u.size):
        u[q] += alpha * d[q]
        r[q] -= alpha * Ad[q]


_cg_advance_serial = serial_copy(_cg_advance)


# The preconditioner: for each face component a, the tridiagonal part of the operator along a's own axis
# (the diagonal and the τ_aa couplings −2μ_cell/Δx² between consecutive a-faces) solved exactly on every
# line (Thomas algorithm). It is a principal submatrix of the SPD operator, so SPD itself and stable without
# pivoting. What it catches that Jacobi does not: a nearly empty cell (α1 ~ 1e-6–1e-2) of cold metal has a
# mixture viscosity α1μ1 of 10–10⁵ Pa s at μs = 10^7.5 but the gas's mass, so its two a-faces moving together
# (the cell translating, no τ_aa strain) is a mode of the Jacobi-scaled operator with an eigenvalue ~1e-6–1e-3;
# on a saved system of the 10 µm 200 W track (12×16×21 cells) the eleven eigenvalues below 1e-2 were all such
# pairs of faces, and CG took 690 iterations to 1e-10 with Jacobi, 73 with the lines (10 against 8 at
# μs = 1.41). A line's wall faces are not unknowns (0). The factors are built once a solve (ViscousSolve) and
# kept in arrays of the component's shape.

@njit(cache=True, parallel=True)
def _line_factor_kernel(mu, dg, inv_dx2, cp, inv_m, lo_inv_m):
    """The Thomas factors of every line along axis 1 (faces 0 … n1 − 1, the ends walls; mu: the n1 − 1
    cells between them; dg: the operator's diagonal): 1/m_i, c_i/m_i and −a_i/m_i with m_i the pivot.
    Frame views (LINE_ORDER): the x faces as (y, x, z), the y faces as they are, the z faces as (x, z, y)."""
    n0, n1, n2 = dg.shape
    last = n1 - 1
    for p in prange(n0):
        for k in range(n2):
            cp[p, 0, k] = 0.0
        for i in range(1, last):
            for k in range(n2):
                lo = 2.0 * mu[p, i - 1, k] * inv_dx2 if i > 1 else 0.0
                up = 2.0 * mu[p, i, k] * inv_dx2 if i < last - 1 else 0.0
                w = 1.0 / (dg[p, i, k] + lo * cp[p, i - 1, k])
                inv_m[p, i, k] = w
                cp[p, i, k] = -up * w
                lo_inv_m[p, i, k] = lo * w


@njit(cache=True, parallel=True)
def _line_solve_kernel(r, cp, inv_m, lo_inv_m, z):
    """z = T⁻¹ r on the lines along axis 1 from _line_factor_kernel's factors (z = 0 on the walls), in the
    same frame views. The innermost loop runs across the lines, so their recurrences run side by side: for
    the z faces, viewed as (x, z, y), one line at a time along contiguous memory waited on its own
    recurrence and took 3.7× the time of the y faces (measured)."""
    n0, n1, n2 = r.shape
    last = n1 - 1
    for p in prange(n0):
        for k in range(n2):
            z[p, 0, k] = 0.0
            z[p, last, k] = 0.0
        for i in range(1, last):
            for k in range(n2):
                z[p, i, k] = r[p, i, k] * inv_m[p, i, k] + lo_inv_m[p, i, k] * z[p, i - 1, k]
        for i in range(last - 2, 0, -1):
            for k in range(n2):
                z[p, i, k] -= cp[p, i, k] * z[p, i + 1, k]


_line_factor = by_size(_line_factor_kernel)
_line_solve = by_size(_line_solve_kernel)
#: Per component: the axis order of the views the line kernels take (its own axis second).
LINE_ORDER = ((1, 0, 2), (0, 1, 2), (0, 2, 1))


def _flat(x: np.ndarray) -> np.ndarray:
    """A flat view of a C-contiguous array (the CG kernels write through it)."""
    if not x.flags.c_contiguous:
        raise ValueError("viscous solve: the face arrays must be C-contiguous")
    return x.reshape(-1)


class ViscousSolve:
    """(ρ_f/Δt + D_f) u − ∇·(μ(∇u + ∇uᵀ)) = r for the three face components, by CG preconditioned with
    exact solves along each component's own axis (the line kernels above).

    mu: cell viscosity [Pa s]; diag: the three face arrays ρ_f/Δt + D_f [kg m⁻³ s⁻¹]; dx: cell size [m]."""

    def __init__(self, mu: np.ndarray, diag: tuple[np.ndarray, ...], dx: float):
        self.mu, self.diag, self.dx = mu, diag, dx
        self.E = edge_viscosities(mu)
        self.full_diag = []
        for a in range(3):
            _, b, c = FRAMES[a]
            out = np.empty_like(diag[a])
            stress_diagonal(mu.transpose(FRAMES[a]), _edge(self.E, a, b).transpose(FRAMES[a]),
                            _edge(self.E, a, c).transpose(FRAMES[a]), diag[a].transpose(FRAMES[a]),
                            1.0 / dx ** 2, out.transpose(FRAMES[a]))
            self.full_diag.append(out)
        self.factors = []                  # per component: cp, 1/m, lo/m as the line kernels' views
        for a, order in enumerate(LINE_ORDER):
            views = tuple(np.empty_like(diag[a]).transpose(order) for _ in range(3))
            _line_factor(mu.transpose(order), self.full_diag[a].transpose(order), 1.0 / dx ** 2, *views)
            self.factors.append(views)
        self.iterations = 0

    def apply(self, U: tuple[np.ndarray, ...], out: tuple[np.ndarray, ...]) -> None:
        """out = A U."""
        for a in range(3):
            _, b, c = FRAMES[a]
            stress_apply[a](out[a], U[a], U[b], U[c], self.mu, _edge(self.E, a, b), _edge(self.E, a, c),
                            self.diag[a], 1.0 / self.dx)

    def precondition(self, r: tuple[np.ndarray, ...], z: tuple[np.ndarray, ...]) -> None:
        """z = M⁻¹ r: each component's tridiagonal lines along its own axis, solved exactly."""
        for a, order in enumerate(LINE_ORDER):
            _line_solve(r[a].transpose(order), *self.factors[a], z[a].transpose(order))

    def solve(self, rhs: tuple[np.ndarray, ...], U: tuple[np.ndarray, ...], tol: float = VISCOUS_TOL,
              max_iter: int = VISCOUS_MAX_ITER) -> float:
        """Solve in place (U is the warm start); returns the relative residual reached, in the
        preconditioner's norm: √(rᵀM⁻¹r) / √(bᵀM⁻¹b) (CG's natural norm; see VISCOUS_TOL). The vector
        updates of each iteration run fused, one pass per component (numpy's separate temporaries cost as
        much as the operator on a small box)."""
        big = sum(x.size for x in U) >= PARALLEL_MIN_FACES
        advance, direction, dot = (_cg_advance, cg_direction, dot_product) if big else \
            (_cg_advance_serial, cg_direction_serial, dot_product_serial)
        self.iterations = 0
        Z = tuple(np.empty_like(x) for x in U)
        self.precondition(rhs, Z)
        bnorm = np.sqrt(sum(dot(_flat(b), _flat(zb)) for b, zb in zip(rhs, Z)))
        if bnorm == 0.0:
            for x in U:
                x[:] = 0.0
            return 0.0
        AU = tuple(np.empty_like(x) for x in U)
        self.apply(U, AU)
        R = tuple(b - a for b, a in zip(rhs, AU))
        self.precondition(R, Z)
        u, r, z, A = ([_flat(x) for x in X] for X in (U, R, Z, AU))
        D = tuple(x.copy() for x in Z)
        d = [_flat(x) for x in D]
        rz = sum(dot(ri, zi) for ri, zi in zip(r, z))
        rel = np.sqrt(max(rz, 0.0)) / bnorm
        while rel > tol and self.iterations < max_iter:
            self.apply(D, AU)
            alpha = rz / sum(dot(di, ai) for di, ai in zip(d, A))
            for c in range(3):
                advance(u[c], r[c], d[c], A[c], alpha)
            self.iterations += 1
            self.precondition(R, Z)
            rz_new = sum(dot(ri, zi) for ri, zi in zip(r, z))
            rel = np.sqrt(max(rz_new, 0.0)) / bnorm
            if rel <= tol:
                break
            for c in range(3):
                direction(d[c], z[c], rz_new / rz)
            rz = rz_new
        return float(rel)
