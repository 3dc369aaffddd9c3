# The paper's single tracks (paper_single_track.yaml) on 10 um cells: the same bed, domain, beam, scan and
# physics; only the cell size differs. A mean particle spans 3.6 cells and the thinnest 1.8, so this is a
# screening run, not the paper's resolution: about 35 minutes a case on one core (the 4 um study takes
# ~15 h a case). Its tables are the coarse Fig. 7 table in the README.
# 2500 us, not the paper's 900: the 80 um plate, adiabatic below as in the paper (its 3.1), is still molten
# through under the whole track at 900 us, so no section could be measured; by 2500 us 68-100 % of each
# section's window has solidified (README, 'Against the paper').
# Evaporation as Eq. 11 prints it (physics.evaporation_law: as_printed): the printed exponent pins the
# surface at T_LV. With the Clausius-Clapeyron exponent these tracks drill keyholes (README, 'Against the paper').
name: paper_single_track_10um
description: >
  Yu & Zhao (2021) validation single tracks at 10 um (screening) over a 100 um Ti-6Al-4V powder layer (thermal model,
  melt-pool flow, powder moved by the melt).
base:
  material: Ti6Al4V
  domain: {size_um: [720, 400, 220], cell_um: 10, substrate_um: 80, powder_layer_um: 100}
  laser:
    power_W: 200
    radius_um: 70
    distribution: gaussian
    speed_m_per_s: 0.6
    absorptivity: 1.0
    absorption_model: beer_lambert   # Eq. 13 as the paper writes it (γ by temperature)
    wavelength_nm: 1070
  scan: {tracks: 1, start_um: [100, 200], length_um: 520}
  physics: {evaporation: true, evaporation_law: as_printed, radiation: true, convection: true, flow: true, powder: true, particle_motion: true}
  flow: {lid: absorbing}
  numerics: {t_end_us: 2500, checkpoint_every_us: 100}
  surface: {section_offsets_um: [-50.0, 0.0, 50.0]}   # the paper's sections C-C, D-D, E-E (y = 150, 200, 250 um)
sweep:
  laser.power_W: [150, 200, 300]
extra_cases:
  - {laser.distribution: uniform}
# The bed (paper §3.1): packed on the DEM's substrate, 100 um thick, over the CFD domain's x-y extent.
powder:
  domain: {size_um: [720, 400, 1000], substrate_um: 80}
  pack: {layer_um: 100, seed: 1}
powder_layers: 0
