# bare_plate_flow.yaml with the recoil pressure applied only where the surface is at or above the boiling
# point T_LV (flow.recoil_onset: boiling), as the paper's section 2.2 text says ("when the temperature of
# the metal surface in the melt pool reaches the boiling temperature"); bare_plate_flow.yaml applies it at
# every temperature, as Eq. 8 is written. Same cases otherwise, so the two tables compare row by row.
# Run it with `make demo STUDY=config/studies/bare_plate_recoil_boiling.yaml` (~15 min on 2 cores).
name: bare_plate_recoil_boiling
description: >
  Single laser tracks on a bare Ti-6Al-4V plate, laser power x energy distribution x physics (conduction
  only / with melt-pool flow: surface tension, Marangoni, Darcy, and recoil pressure only where the surface
  is at or above boiling), on a 400 um-wide plate.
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
  physics: {evaporation: true, radiation: true, convection: true}
  flow: {recoil_onset: boiling, lid: absorbing}
  numerics: {t_end_us: 600, checkpoint_every_us: 100}
sweep:
  laser.power_W: [150, 200, 300]
  laser.distribution: [gaussian, uniform]
  physics.flow: [false, true]
