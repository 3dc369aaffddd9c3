"""Melt-pool flow (paper §2.2), under construction: geometric VOF advection (vof.py, plic.py), the
pressure solver (multigrid.py), height-function curvature (curvature.py), balanced-force surface tension
(surface_tension.py), MAC projection pieces (projection.py) and verification drivers (vof_cases.py,
capillary_cases.py). The flow step of the melt stage that joins them with momentum advection, implicit
viscosity, Marangoni, recoil and Darcy is not built yet (`physics.flow` is refused by the config)."""
