"""The fluid force and torque on each resolved particle (paper Eq. 5, §2.3 step 7) and their reaction on
the fluid.

Eq. 5 sums the fluid's momentum terms over the particle's cells, F_p = Σ_j (−∇p + ∇·τ)_j V_j (its μρ_f∇²u
is μ∇²u by units; VALIDATION.md). With the particles held by the penalization (penalization.py), the
momentum balance of the fictitious fluid inside the particle gives that sum as (Shirgaonkar et al. 2009;
Kempe & Fröhlich 2012)

    F_p = Σ_c w_pc e_c Δx³  +  Σ_c f_pc ρ_c [(ū_cⁿ⁺¹ − ū_cⁿ)/Δt − g] Δx³,

- e_c = ½ D_c [(u_{c−½} − V_c) + (u_{c+½} − V_c)] per axis: the cell's share of the damping force of its two
  faces (penalization.py), the force the fluid loses to the particles. w_pc = f_pc/φ_c splits it among the
  particles that share the cell, so Σ_p of the first sum is exactly what the fluid lost (Newton's third
  law, to round-off: a test).
- the second sum is the rate of change of the momentum of the fluid inside the particle (its cells'
  fractions f_pc, cell-centred velocities ū, and ρ_c the density of the fluid under the particle:
  inner_fluid_density) less its weight: it removes the fictitious
  fluid's inertia, which is what makes the explicit coupling stable at density ratios near 1 (Kempe &
  Fröhlich), and its weight. Inside a particle the fluid is gas (α1 = 0 under φ_p), so this term is small
  unless melt has filled the particle's cut cells; the buoyancy then comes from −∇p across the particle
  in the first sum.

Torques take the same sums with the arm r_c − X_p. u are the face velocities after the projection, before
the advection (flow/solver.py keeps them): the velocity the damping acted on.

The sums also give each particle's drag stiffness C_p [kg/s] for the implicit update of its velocity
(motion.py): how fast the force changes with the particle's velocity, from the faces of its cells
(particle_sums), plus Stokes 6π μ̄ r with μ̄ the largest viscosity in its cells; rotation likewise, with
⅔ |r_c|² and 8π μ̄ r³.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def exchange_density(D: np.ndarray, U: tuple[np.ndarray, ...], V: tuple[np.ndarray, ...] | None) -> list[np.ndarray]:
    """e_c per axis (w, v, u) on a box [N m⁻³] (module docstring); the box's wall faces take no share (the
    wall holds u = 0 there, no damping acts)."""
    out = []
    for a in range(3):
        u = U[a]
        n = u.shape[a] - 1
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a], hi[a] = slice(0, n), slice(1, n + 1)
        Vc = 0.0 if V is None else V[a]
        ulo, uhi = u[tuple(lo)] - Vc, u[tuple(hi)] - Vc
        # the box's wall faces (index 0 and n along a) are not damped
        first = [slice(None)] * 3
        last = [slice(None)] * 3
        first[a], last[a] = 0, n - 1
        ulo = np.array(ulo, copy=True)
        uhi = np.array(uhi, copy=True)
        ulo[tuple(first)] = 0.0
        uhi[tuple(last)] = 0.0
        out.append(0.5 * D * (ulo + uhi))
    return out


def inner_fluid_density(alpha: np.ndarray, phi: np.ndarray, rho1: float, rho2: float) -> np.ndarray:
    """Density of the fluid under the particles in each cell [kg/m³]: gas, unless melt fills more of the cell
    than the particles leave it (α1 + φ_p > 1), then that excess of melt."""
    with np.errstate(invalid="ignore", divide="ignore"):
        melt = np.where(phi > 0.0, np.clip((alpha + phi - 1.0) / phi, 0.0, 1.0), 0.0)
    return rho2 + (rho1 - rho2) * melt


def inner_density(rho: np.ndarray, U1: tuple[np.ndarray, ...], U0: tuple[np.ndarray, ...], dt: float,
                  gravity: float) -> list[np.ndarray]:
    """ρ_c [(ū_cⁿ⁺¹ − ū_cⁿ)/Δt − g_a] per axis on a box [N m⁻³]; gravity [m/s²] acts along −axis 0."""
    out = []
    for a in range(3):
        n = U1[a].shape[a] - 1
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a], hi[a] = slice(0, n), slice(1, n + 1)
        lo, hi = tuple(lo), tuple(hi)
        du = 0.5 * ((U1[a][lo] + U1[a][hi]) - (U0[a][lo] + U0[a][hi]))
        q = rho * du / dt
        if a == 0:
            q = q + rho * gravity
        out.append(q)
    return out


@njit(cache=True)
def particle_sums(offsets, cells, fracs, which, phi, ny, nx, z0, y0, x0, bz, by, bx, e0, e1, e2, q0, q1, q2,
                  mu, rho, D, D_darcy, pos, rad, dx, dt, F, Tq, C, Cr):
    """Per member k of `which` (member indices into the CSR offsets/cells/fracs; pos, rad and the outputs
    indexed like `which`): the force F (x, y, z) [N], torque Tq [N m] and drag stiffnesses C [kg/s],
    Cr [kg m²/s] from the box fields (origin z0, y0, x0 and shape bz, by, bx on the (nz, ny, nx) grid).
    Cells outside the box add nothing.

    Stiffness: a face beside the particle's cell c is pulled towards its velocity V_c with the particle's
    share w D_c/2 of the penalization, and held by the face's own inertia, damping and Darcy, diag_f =
    ρ_f/Δt + D_f + D_Darcy,f; the force its half takes from the particle changes with V_c as
    −½ w D_c (1 − w D_f/diag_f). Inside a particle that is ≈ ρ_f/Δt (the fictitious fluid follows it); where
    the face's other cell is solid metal (the plate, the part) it is ≈ ½ D_c D_Darcy/(D_c + D_Darcy), which
    is what makes a particle touching solid metal stiff. Plus Stokes 6π μ̄ r for the liquid it touches."""
    V = dx * dx * dx
    for m in range(which.size):
        k = which[m]
        px, py, pz = pos[m, 0], pos[m, 1], pos[m, 2]
        fx = fy = fz = 0.0
        tx = ty = tz = 0.0
        mumax = 0.0
        cd = 0.0
        cr = 0.0
        for j in range(offsets[k], offsets[k + 1]):
            c = cells[j]
            iz = c // (ny * nx)
            rem = c - iz * ny * nx
            iy = rem // nx
            ix = rem - iy * nx
            lz, ly, lx = iz - z0, iy - y0, ix - x0
            if lz < 0 or ly < 0 or lx < 0 or lz >= bz or ly >= by or lx >= bx:
                continue
            f = fracs[j]
            ph = phi[c]
            w = f / ph if ph > 0.0 else 0.0
            gx = (w * e2[lz, ly, lx] + f * q2[lz, ly, lx]) * V
            gy = (w * e1[lz, ly, lx] + f * q1[lz, ly, lx]) * V
            gz = (w * e0[lz, ly, lx] + f * q0[lz, ly, lx]) * V
            rx = (ix + 0.5) * dx - px
            ry = (iy + 0.5) * dx - py
            rz = (iz + 0.5) * dx - pz
            fx += gx
            fy += gy
            fz += gz
            tx += ry * gz - rz * gy
            ty += rz * gx - rx * gz
            tz += rx * gy - ry * gx
            mumax = max(mumax, mu[lz, ly, lx])
            Dc = D[lz, ly, lx]
            s = 0.0
            for a in range(3):
                for side in (-1, 1):
                    nz_, ny_, nx_ = lz, ly, lx
                    if a == 0:
                        nz_ += side
                        inside = 0 <= nz_ < bz
                    elif a == 1:
                        ny_ += side
                        inside = 0 <= ny_ < by
                    else:
                        nx_ += side
                        inside = 0 <= nx_ < bx
                    if not inside:
                        continue              # a wall face of the box: u = 0 there, no damping acts
                    Df = 0.5 * (Dc + D[nz_, ny_, nx_])
                    diag = (0.5 * (rho[lz, ly, lx] + rho[nz_, ny_, nx_]) / dt + Df
                            + 0.5 * (D_darcy[lz, ly, lx] + D_darcy[nz_, ny_, nx_]))
                    s += 0.5 * w * Dc * (1.0 - w * Df / diag)
            cd += s * V
            cr += s * V * (rx * rx + ry * ry + rz * rz)
        r = rad[m]
        F[m, 0], F[m, 1], F[m, 2] = fx, fy, fz
        Tq[m, 0], Tq[m, 1], Tq[m, 2] = tx, ty, tz
        C[m] = 6.0 * math.pi * mumax * r + cd
        Cr[m] = 8.0 * math.pi * mumax * r ** 3 + 2.0 / 3.0 * cr
