"""Surface tension of Eq. 8 as a balanced-force continuum surface force: on every face,

    f_σ = σ κ_f (α1_R − α1_L) / Δx,

the same two-point difference the pressure gradient uses on that face, so that a pressure jump σκ across
the interface cancels it exactly and no spurious flow is driven where κ is uniform (Francois et al. 2006,
J. Comput. Phys. 213:141). κ_f is the mean of the two cells' height-function curvatures (curvature.py),
or the one cut cell's. The paper's 2ρ/(ρ1 + ρ2) weighting is left to the caller (it multiplies the face
force by the face density ratio).

Momentum (remove_net_force): surface tension and Marangoni stress are internal forces of a closed interface,
∮ (σκn + ∇_sσ) dA = 0, so they cannot move a free body of metal as a whole. The discrete CSF breaks that
where κ is not uniform: on the static D = 40 µm droplet (verification/capillary.py) the height-function curvature leaves a net
force of ~2e-4 of Σ|f_σ|, ~500 m/s² on the droplet, which drifted at 2.2e-2 m/s after 20 µs. For every
connected body of metal that does not touch the box's walls (a droplet, spatter) the net capillary force is
removed as a uniform acceleration of the body (force ∝ ρ_f on its faces), which leaves its internal force
field otherwise as it was. Metal touching a wall (the plate, a melt pool on it) passes its net force to the
wall, as the real one does, and is left alone.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numba import njit, prange
from scipy import ndimage

from ..jit import by_size
from .terms import FaceContext
from .vof import PURE

#: Neighbours that join cut cells into one body: all 26 (bodies that touch at an edge or a corner are one).
BODY_CONNECTIVITY = np.ones((3, 3, 3), bool)


def capillary_dt(rho1: float, rho2: float, sigma: float, dx: float) -> float:
    """This term's stable step (Brackbill et al. 1992): Δt ≤ √((ρ1 + ρ2) Δx³ / (4π σ)) [s]."""
    return math.sqrt((rho1 + rho2) * dx ** 3 / (4 * math.pi * sigma))


@njit(cache=True, inline="always")
def _face_kappa(ka, kb):
    if math.isnan(ka):
        return 0.0 if math.isnan(kb) else kb
    if math.isnan(kb):
        return ka
    return 0.5 * (ka + kb)


@njit(cache=True, parallel=True)
def _csf_face_forces_kernel(f, kappa, sigma, dx, f0, f1, f2):
    """Force per volume [N/m³] on the interior faces (walls get 0); kappa NaN outside cut cells."""
    n0, n1, n2 = f.shape
    f0[:] = 0.0
    f1[:] = 0.0
    f2[:] = 0.0
    s = sigma / dx
    for i in prange(n0):
        for j in range(n1):
            for k in range(n2):
                if i > 0:
                    df = f[i, j, k] - f[i - 1, j, k]
                    if df != 0.0:
                        f0[i, j, k] = s * _face_kappa(kappa[i, j, k], kappa[i - 1, j, k]) * df
                if j > 0:
                    df = f[i, j, k] - f[i, j - 1, k]
                    if df != 0.0:
                        f1[i, j, k] = s * _face_kappa(kappa[i, j, k], kappa[i, j - 1, k]) * df
                if k > 0:
                    df = f[i, j, k] - f[i, j, k - 1]
                    if df != 0.0:
                        f2[i, j, k] = s * _face_kappa(kappa[i, j, k], kappa[i, j, k - 1]) * df


csf_face_forces = by_size(_csf_face_forces_kernel)


def remove_net_force(F: list[np.ndarray], f: np.ndarray, rho_f: tuple[np.ndarray, ...]) -> int:
    """Subtract from the capillary face forces F [N/m³] (in place) the net force of each free body of metal
    (cells with α1 > PURE, 26-connected, none on the box's outer layer of cells), as the uniform acceleration
    a = ΣF/Σρ_f over the faces of the body (faces with a body cell on either side). Returns how many bodies
    were corrected. Only the free bodies' bounding boxes are visited after the labelling."""
    labels, n = ndimage.label(f > PURE, structure=BODY_CONNECTIVITY)
    if n == 0:
        return 0
    free = np.ones(n + 1, bool)
    free[0] = False
    for a in range(3):
        for end in (0, -1):
            free[np.take(labels, end, axis=a)] = False
    boxes = ndimage.find_objects(labels)
    for body in np.flatnonzero(free):
        cells = boxes[body - 1]                       # a free body: 1 ≤ start, stop ≤ n − 1 on every axis
        for a in range(3):
            faces = list(cells)
            faces[a] = slice(cells[a].start, cells[a].stop + 1)
            lo, hi = list(faces), list(faces)
            lo[a] = slice(cells[a].start - 1, cells[a].stop)
            hi[a] = slice(cells[a].start, cells[a].stop + 1)
            on = (labels[tuple(lo)] == body) | (labels[tuple(hi)] == body)
            Fa, ra = F[a][tuple(faces)], rho_f[a][tuple(faces)]
            Fa[on] -= ra[on] * (Fa[on].sum() / ra[on].sum())
    return int(free.sum())


class SurfaceTensionForce:
    """Surface tension as a FaceForce of the flow step (terms.py): balanced-force CSF with the curvature of
    `curvature_of(f, dx, kappa)` (the height functions of curvature.py, or a verification case's exact κ)."""

    name = "surface_tension"
    capillary = True

    def __init__(self, curvature_of: Callable):
        self.curvature_of = curvature_of

    def face_forces(self, ctx: FaceContext) -> list[np.ndarray]:
        kappa = np.empty_like(ctx.f_cap)
        self.curvature_of(ctx.f_cap, ctx.dx, kappa)
        Fs = [np.zeros_like(r) for r in ctx.rho_f]
        csf_face_forces(ctx.f_cap, kappa, ctx.props.sigma, ctx.dx, *Fs)
        return Fs
