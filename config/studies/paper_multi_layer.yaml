# The paper's multi-layer model (Yu & Zhao 2021, Table 4 and §3.4, Figs. 11-13): two layers of two 200 W
# Gaussian tracks at a hatch of 0.75 D_L, 4 um cells, the cycle pack -> melt -> cleanup -> replace ->
# layer -> melt. The CFD domain is 640 x 400 x 220 um for the first layer and grows by the 100 um layer to
# 320 um for the second (the paper's H = 320 um; src/slmflow/cycle.py); the DEM domain is 900 x 500 um.
# The second layer's tracks run back over the first's (layer_rotation_deg 180, as a bidirectional
# machine would), the part cooled to ambient between the layers. Hours per layer on 2 cores: a study for
# a cluster (workflow/profiles/slurm), not for make demo.
# Evaporation as Eq. 11 prints it (physics.evaporation_law: as_printed): the printed exponent pins the
# surface at T_LV. With the Clausius-Clapeyron exponent these tracks drill keyholes (README, 'Against the paper').
name: paper_multi_layer
description: >
  Yu & Zhao (2021) multi-layer model: two layers of two 200 W Gaussian tracks (hatch 0.75 D_L) over 100 um
  Ti-6Al-4V powder layers at 4 um cells (thermal model, melt-pool flow, resting powder).
base:
  material: Ti6Al4V
  domain: {size_um: [640, 400, 220], cell_um: 4, substrate_um: 80, powder_layer_um: 100}
  laser: {power_W: 200, radius_um: 70, distribution: gaussian, speed_m_per_s: 0.6, absorptivity: 1.0,
          absorption_model: beer_lambert}
  scan: {tracks: 2, hatch_DL: 0.75, start_um: [100, 147.5], length_um: 440, layer_rotation_deg: 180}
  physics: {evaporation: true, evaporation_law: as_printed, radiation: true, convection: true, flow: true, powder: true}
  flow: {lid: absorbing}
  cycle: {part_temperature: ambient}
  numerics: {t_end_us: 1800, checkpoint_every_us: 50}
powder:
  domain: {size_um: [900, 500, 1000], substrate_um: 80}
  pack: {layer_um: 100, seed: 1}
  roller: {layer_um: 100, speed_m_per_s: 0.1, standby_length_um: 600, seed: 2}   # a feed box 2/3 of the bed: a heap ~2 layers high
powder_layers: 0
layers: 2
