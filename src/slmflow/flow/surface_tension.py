"""Surface tension of Eq. 8 as a balanced-force continuum surface force: on every face,

    f_σ = σ κ_f (α1_R − α1_L) / Δx,

the same two-point difference the pressure gradient uses on that face, so that a pressure jump σκ across
the interface cancels it exactly and no spurious flow is driven where κ is uniform (Francois et al. 2006,
J. Comput. Phys. 213:141). κ_f is the mean of the two cells' height-function curvatures (curvature.py),
or the one cut cell's. The paper's 2ρ/(ρ1 + ρ2) weighting is left to the caller (it multiplies the face
force by the face density ratio).
"""

from __future__ import annotations

import math

from numba import njit


def capillary_dt(rho1: float, rho2: float, sigma: float, h: float) -> float:
    """This term's stable step (Brackbill et al. 1992): Δt ≤ √((ρ1 + ρ2) Δx³ / (4π σ)) [s]."""
    return math.sqrt((rho1 + rho2) * h ** 3 / (4 * math.pi * sigma))


@njit(cache=True, inline="always")
def _face_kappa(ka, kb):
    if math.isnan(ka):
        return 0.0 if math.isnan(kb) else kb
    if math.isnan(kb):
        return ka
    return 0.5 * (ka + kb)


@njit(cache=True)
def csf_face_forces(f, kappa, sigma, h, fx, fy, fz):
    """Force per volume [N/m³] on the interior faces (walls get 0); kappa NaN outside cut cells."""
    nx, ny, nz = f.shape
    fx[:] = 0.0
    fy[:] = 0.0
    fz[:] = 0.0
    s = sigma / h
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if i > 0:
                    df = f[i, j, k] - f[i - 1, j, k]
                    if df != 0.0:
                        fx[i, j, k] = s * _face_kappa(kappa[i, j, k], kappa[i - 1, j, k]) * df
                if j > 0:
                    df = f[i, j, k] - f[i, j - 1, k]
                    if df != 0.0:
                        fy[i, j, k] = s * _face_kappa(kappa[i, j, k], kappa[i, j - 1, k]) * df
                if k > 0:
                    df = f[i, j, k] - f[i, j, k - 1]
                    if df != 0.0:
                        fz[i, j, k] = s * _face_kappa(kappa[i, j, k], kappa[i, j, k - 1]) * df
