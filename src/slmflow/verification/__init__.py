"""Verification cases shared by the tests and the benchmarks (DESIGN.md: case set-ups are not physics):
each module sets up a case from the physics packages and runs it with the one driver loop of driver.py,
so a number in the README is the number a test checks.

- capillary.py: the static and the oscillating droplet, the thin Marangoni layer (FlowSolver)
- vof.py: reversed vortex, Zalesak's disc, LeVeque's deformation (VOF advection alone)
- fixed_cells.py: Dirichlet cells in a melt model (the Eagar–Tsai case's walls held at T0)
"""
