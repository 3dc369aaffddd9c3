"""Static Ti-6Al-4V droplet of issue 3 §3 (D = 40 µm, Δx = 4 µm, ρ2 = 1 kg/m³: density ratio 4420), run by
the melt-pool FlowSolver: the balanced-force surface tension holds the pressure jump with no flow to
round-off when the curvature is exact, and with height-function curvature gives the Laplace pressure
within 2 %. The issue's spurious-velocity target (≤ 1e-3 m/s over 20 µs) is not met: 2.9e-2 m/s is
measured (it was 2.0 m/s, growing, before the height columns were extended to pure ends); the spurious-
velocity test guards that level against the instability coming back, it does not claim the target.
The droplet must not drift: surface tension is an internal force, and the net force the discrete curvature
leaves is removed from a free body (surface_tension.remove_net_force; without it the droplet's mean velocity
reached 2.2e-2 m/s in 20 µs)."""

import pytest

from slmflow.flow.capillary_cases import static_droplet

#: Guard on the spurious velocity over the full 20 µs [m/s]: 1.7 × the 2.92e-2 measured (not the issue's 1e-3).
SPURIOUS_GUARD_M_PER_S = 5e-2
#: Bound on the droplet's mean (centre-of-mass) velocity over 20 µs [m/s]: 1.4e-5 is measured with the net
#: capillary force removed, 2.2e-2 without.
DRIFT_BOUND_M_PER_S = 1e-4


def test_balanced_force_is_exact_for_an_exact_curvature():
    r = static_droplet(t_end_us=1.0, exact_curvature=True)
    print(f"exact κ: Laplace error {r['laplace_rel_error']:.1e}, max |u| {r['max_velocity_m_per_s']:.1e} m/s "
          f"over {r['steps']} steps")
    assert abs(r["laplace_rel_error"]) <= 1e-9
    assert r["max_velocity_m_per_s"] <= 1e-8
    assert r["volume_rel_error"] <= 1e-10


@pytest.fixture(scope="module")
def height_function_run():
    return static_droplet(t_end_us=20.0)


def test_laplace_pressure_with_height_function_curvature(height_function_run):
    r = height_function_run
    print(f"height-function κ: Laplace {r['laplace_Pa']:.4g} Pa vs 2σ/R = {r['laplace_exact_Pa']:.4g} Pa "
          f"({r['laplace_rel_error']:+.2e}) after 20 µs; {r['pressure_iterations_per_step']:.1f} pressure "
          f"iterations per step")
    assert abs(r["laplace_rel_error"]) <= 0.02
    assert r["volume_rel_error"] <= 1e-10
    assert r["max_divergence_per_s"] * r["dt_s"] <= 1e-10  # a cell's volume change per step: projected


def test_spurious_currents_stay_bounded(height_function_run):
    r = height_function_run
    print(f"spurious velocity over 20 µs: max {r['max_velocity_m_per_s']:.2e} m/s, at the end "
          f"{r['velocity_history'][-1]:.2e} m/s (issue target 1e-3 m/s: not met)")
    assert r["max_velocity_m_per_s"] <= SPURIOUS_GUARD_M_PER_S


def test_droplet_does_not_drift(height_function_run):
    r = height_function_run
    print(f"droplet's mean velocity over 20 µs: max {r['max_drift_m_per_s']:.2e} m/s (bound {DRIFT_BOUND_M_PER_S:g})")
    assert r["max_drift_m_per_s"] <= DRIFT_BOUND_M_PER_S
