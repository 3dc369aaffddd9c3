# Issue 3 §5: bare-plate single tracks with and without the melt-pool flow at 150, 200 and 300 W, Gaussian
# and uniform beams (the issue's 150/200/300 W Gaussian and 200 W uniform are among the twelve cases).
# The demo's scene on a plate wide enough for the 300 W flow pool (~300 um): 10 um cells, absorptivity 0.4.
# Run it with `make demo STUDY=config/studies/bare_plate_flow.yaml` (~15 min on 2 cores).
# Recoil acts at every temperature, as Eq. 8 is written (flow.recoil_onset: all, the default);
# bare_plate_recoil_boiling.yaml is the same study with recoil only above boiling. Metal thrown up to the
# top layer of cells leaves the domain (flow.lid: absorbing; the table's ejected volume).
name: bare_plate_flow
description: >
  Single laser tracks on a bare Ti-6Al-4V plate, laser power x energy distribution x physics (conduction
  only / with melt-pool flow: surface tension, Marangoni, recoil, Darcy), on a 400 um-wide plate.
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
  flow: {lid: absorbing}     # the 300 W splash leaves through the top instead of collecting under a closed lid
  numerics: {t_end_us: 600, checkpoint_every_us: 100}
sweep:
  laser.power_W: [150, 200, 300]
  laser.distribution: [gaussian, uniform]
  physics.flow: [false, true]
