"""Melt-pool flow (paper §2.2): the pieces built so far — geometric VOF advection (vof.py, plic.py) and
the variable-coefficient pressure multigrid (multigrid.py). The flow step that joins them with momentum,
surface forces and Darcy damping is not built yet (`physics.flow` is refused by the config)."""
