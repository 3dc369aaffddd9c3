# bare_plate_flow.yaml with the recoil pressure switched off (physics.recoil: false): the melt-pool flow
# with surface tension, Marangoni stress and Darcy damping only. It separates the two surface forces that
# shape the pool: Marangoni stress (dσ/dT < 0 for Ti-6Al-4V) drives the hot surface outward and widens the
# pool; recoil pushes the surface down where it is near or above boiling and deepens it. Same cases as
# bare_plate_flow.yaml otherwise, so the three tables compare row by row.
# Run it with `make demo STUDY=config/studies/bare_plate_no_recoil.yaml` (~8 min on 2 cores).
name: bare_plate_no_recoil
description: >
  Single laser tracks on a bare Ti-6Al-4V plate, laser power x energy distribution x physics (conduction
  only / with melt-pool flow: surface tension, Marangoni, Darcy; no recoil pressure), on a 400 um-wide plate.
base:
  material: Ti6Al4V
  domain: {size_um: [560, 400, 250], cell_um: 10, substrate_um: 200}
  laser:
    power_W: 200
    radius_um: 70
    distribution: gaussian
    speed_m_per_s: 0.6
    absorptivity: 0.4
  scan: {tracks: 1, start_um: [100, 200], length_um: 360}
  physics: {evaporation: true, radiation: true, convection: true, recoil: false}
  flow: {lid: absorbing}     # as bare_plate_flow.yaml (without recoil next to nothing reaches it: ≤ 1e-8 µm³)
  numerics: {t_end_us: 600, checkpoint_every_us: 100}
sweep:
  laser.power_W: [150, 200, 300]
  laser.distribution: [gaussian, uniform]
  physics.flow: [false, true]
