# A coarse process map on a bare Ti-6Al-4V plate: laser power x scan speed, with melt-pool flow (surface
# tension, Marangoni, Darcy, recoil from boiling; absorbing lid), 10 um cells. Each case is classified as
# lack of fusion, conduction or keyhole mode (metrics/regime.py) and drawn in figures/process_map.png.
# Run it with `make demo STUDY=config/studies/process_map.yaml` (measured time in the README).
name: process_map
description: >
  Single tracks on a bare Ti-6Al-4V plate, laser power x scan speed, with melt-pool flow (recoil only
  where the surface reaches boiling), classified into lack of fusion, conduction and keyhole mode by
  stated criteria (depth against a 50 um layer, depth/width against 0.5).
base:
  material: Ti6Al4V
  domain: {size_um: [560, 300, 300], cell_um: 10, substrate_um: 200}
  laser: {power_W: 200, radius_um: 70, distribution: gaussian, speed_m_per_s: 0.6, absorptivity: 0.4}
  scan: {tracks: 1, start_um: [100, 150], length_um: 360}
  physics: {flow: true, evaporation: true, radiation: true, convection: true}
  flow: {recoil_onset: boiling, lid: absorbing}
  numerics: {t_end_us: 400, checkpoint_every_us: 100}
sweep:
  laser.power_W: [100, 200, 300]
  laser.speed_m_per_s: [1.0, 1.5, 2.0]
