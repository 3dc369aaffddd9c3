"""Melt-pool flow (paper §2.2): the flow step (solver.py, its order written there) and its terms — implicit
viscosity with Darcy damping (viscosity.py, darcy.py), momentum advection (momentum_advection.py), surface
tension (surface_tension.py, curvature.py), Marangoni (marangoni.py), recoil (recoil.py), the pressure
solve (multigrid.py, projection.py), VOF advection (vof.py, plic.py) and the energy it carries
(energy_advection.py); melt_flow.py runs it on the melt stage's active region (active_region.py),
with metal leaving as gas through an absorbing lid (lid.py) or as vapour (vapour.py; both by
metal_removal.py). The verification cases that drive it are in slmflow.verification."""
