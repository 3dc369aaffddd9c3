"""surface_tension.remove_net_force: a free body of metal gets no net capillary force, by a uniform
acceleration (force ∝ ρ_f on its faces); metal touching the box's walls is left as it was."""

import numpy as np

from slmflow.flow.projection import face_density
from slmflow.flow.surface_tension import remove_net_force

RHO1, RHO2 = 4420.0, 1.0


def _faces(shape, rng):
    return [rng.normal(size=tuple(n + (a == d) for a, n in enumerate(shape))) for d in range(3)]


def _body_faces(mask, axis):
    """Faces with a body cell on either side."""
    pad = [(0, 0)] * 3
    pad[axis] = (1, 1)
    m = np.pad(mask, pad)
    lo, hi = [slice(None)] * 3, [slice(None)] * 3
    lo[axis], hi[axis] = slice(0, -1), slice(1, None)
    return m[tuple(lo)] | m[tuple(hi)]


def test_each_free_body_loses_its_net_force_as_a_uniform_acceleration():
    rng = np.random.default_rng(3)
    shape = (20, 16, 14)
    f = np.zeros(shape)
    f[3:7, 4:8, 3:6] = rng.uniform(0.2, 1.0, size=(4, 4, 3))      # two free bodies, two cells apart
    f[10:14, 4:9, 5:9] = 1.0
    f[10, 4, 5] = 0.3
    rho_f = face_density(f, RHO1, RHO2)
    F = _faces(shape, rng)
    before = [x.copy() for x in F]
    assert remove_net_force(F, f, rho_f) == 2
    for body in (np.s_[3:7, 4:8, 3:6], np.s_[10:14, 4:9, 5:9]):
        mask = np.zeros(shape, bool)
        mask[body] = True
        for a in range(3):
            on = _body_faces(mask, a)
            assert abs(F[a][on].sum()) <= 1e-12 * np.abs(before[a][on]).sum()
            accel = (before[a] - F[a])[on] / rho_f[a][on]
            np.testing.assert_allclose(accel, accel[0], rtol=1e-10)
    for a in range(3):
        off = ~(_body_faces(f > 0, a))
        np.testing.assert_array_equal(F[a][off], before[a][off])


def test_metal_on_a_wall_keeps_its_forces():
    rng = np.random.default_rng(4)
    shape = (12, 10, 9)
    f = np.zeros(shape)
    f[:, :, :3] = 1.0                                              # a plate on the floor
    f[4:8, 3:7, 3] = 0.5
    rho_f = face_density(f, RHO1, RHO2)
    F = _faces(shape, rng)
    before = [x.copy() for x in F]
    assert remove_net_force(F, f, rho_f) == 0
    for a in range(3):
        np.testing.assert_array_equal(F[a], before[a])
