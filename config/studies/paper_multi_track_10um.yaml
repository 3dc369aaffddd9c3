# The paper's multi-track validation (paper_multi_track.yaml) on 10 um cells, the two hatches the paper
# contrasts: 1.25 D_L (a discontinuity and sticking particles expected between the tracks) and 0.75 D_L
# (neither). Widths are whole 10 um cells (400 um plus the hatch, rounded up), the tracks symmetric about
# the centre line. Shorter than the paper's tracks (300 um in a 500 um long domain) so that a case takes
# about 35 min on one core: a screening run. The laser is off from 1000 us; the 80 um plate, adiabatic below,
# stays molten through until ~2000 us, so the run goes on to 3000 us for the surface to solidify (the strip
# between the tracks is still mushy then: its sections read NaN). Two more cases absorb half the power
# (a first-track pool about D_L wide, 20 min a case to 2500 us): the tracks join there too (README).
# Evaporation as Eq. 11 prints it (physics.evaporation_law: as_printed): the printed exponent pins the
# surface at T_LV. With the Clausius-Clapeyron exponent these tracks drill keyholes (README, 'Against the paper').
name: paper_multi_track_10um
description: >
  Yu & Zhao (2021) multi-track validation: two 200 W Gaussian tracks over a 100 um Ti-6Al-4V powder layer
  at 10 um cells (screening), hatch 1.25 / 0.75 D_L (thermal model, melt-pool flow, resting powder).
base:
  material: Ti6Al4V
  domain: {size_um: [500, 580, 220], cell_um: 10, substrate_um: 80, powder_layer_um: 100}
  laser: {power_W: 200, radius_um: 70, distribution: gaussian, speed_m_per_s: 0.6, absorptivity: 1.0,
          absorption_model: beer_lambert}
  scan: {tracks: 2, hatch_DL: 1.25, start_um: [100, 202.5], length_um: 300, dwell_us: 0}
  physics: {evaporation: true, evaporation_law: as_printed, radiation: true, convection: true, flow: true, powder: true}
  flow: {lid: absorbing}
  numerics: {t_end_us: 3000, checkpoint_every_us: 100}
  surface: {section_offsets_DL: [-0.357, 0.0, 0.357]}    # the paper's +-50 um sections about each track
extra_cases:
  - {scan.hatch_DL: 0.75, domain.size_um: [500, 510, 220], scan.start_um: [100, 202.5]}
  # half the power absorbed: a first-track pool about D_L wide, as the paper's hatch contrast needs
  - {laser.absorptivity: 0.5, numerics.t_end_us: 2500}
  - {laser.absorptivity: 0.5, numerics.t_end_us: 2500, scan.hatch_DL: 0.75, domain.size_um: [500, 510, 220],
     scan.start_um: [100, 202.5]}
powder:
  domain: {size_um: [1000, 680, 1000], substrate_um: 80}
  pack: {layer_um: 100, seed: 1}
  roller: {length_um: 800}     # unused (no layer stage); must cover the bed's width
powder_layers: 0
