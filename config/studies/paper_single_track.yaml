# The paper's validation single tracks (Yu & Zhao 2021, Tables 3-4, §3.2-3.3): 4 um cells, CFD domain
# 720 x 400 x 220 um, an 80 um substrate under a 100 um powder layer, laser 150/200/300 W Gaussian and
# 200 W uniform at 0.6 m/s, absorptivity 1 (the paper's model), with the melt-pool flow and the powder.
# The powder moves with the melt (physics.particle_motion: Eq. 5 and the DEM). Each case takes hours on 2 cores:
# a study to run on a cluster (workflow/profiles/slurm), not in make demo.
# Evaporation as Eq. 11 prints it (physics.evaporation_law: as_printed): the printed exponent pins the
# surface at T_LV. With the Clausius-Clapeyron exponent these tracks drill keyholes (README, 'Against the paper').
name: paper_single_track
description: >
  Yu & Zhao (2021) validation single tracks at 4 um over a 100 um Ti-6Al-4V powder layer (thermal model,
  melt-pool flow, powder moved by the melt).
base:
  material: Ti6Al4V
  domain: {size_um: [720, 400, 220], cell_um: 4, substrate_um: 80, powder_layer_um: 100}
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
  numerics: {t_end_us: 900, checkpoint_every_us: 50}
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
