# The paper's multi-track validation (Yu & Zhao 2021, Table 4 and §3.4, Figs. 9-10): two 200 W Gaussian
# tracks at 0.6 m/s over a 100 um Ti-6Al-4V powder layer at 4 um, hatch 1.25, 1.0 and 0.75 D_L (D_L =
# 140 um). The CFD domain is 720 um long and as wide as one track's 400 um plus the hatch (the paper's 576
# and 512 um for 1.25 and 1.0 D_L; our widths are whole 4 um cells); the tracks lie symmetric about its
# centre line. The bed is packed once on the paper's largest DEM domain (1000 x 680 um), so every case
# melts the same powder; particles not wholly inside a case's grid are carried through. Hours per case on
# 2 cores: a study for a cluster (workflow/profiles/slurm), not for make demo. The paper expects the
# 1.25 D_L case to leave a discontinuity and sticking particles between the tracks, 0.75 D_L neither.
# Evaporation as Eq. 11 prints it (physics.evaporation_law: as_printed): the printed exponent pins the
# surface at T_LV. With the Clausius-Clapeyron exponent these tracks drill keyholes (README, 'Against the paper').
name: paper_multi_track
description: >
  Yu & Zhao (2021) multi-track validation: two 200 W Gaussian tracks over a 100 um Ti-6Al-4V powder layer
  at 4 um cells, hatch 1.25 / 1.0 / 0.75 D_L (thermal model, melt-pool flow, resting powder).
base:
  material: Ti6Al4V
  domain: {size_um: [720, 576, 220], cell_um: 4, substrate_um: 80, powder_layer_um: 100}
  laser: {power_W: 200, radius_um: 70, distribution: gaussian, speed_m_per_s: 0.6, absorptivity: 1.0,
          absorption_model: beer_lambert}
  scan: {tracks: 2, hatch_DL: 1.25, start_um: [100, 200.5], length_um: 520, dwell_us: 0}
  physics: {evaporation: true, evaporation_law: as_printed, radiation: true, convection: true, flow: true, powder: true}
  flow: {lid: absorbing}
  numerics: {t_end_us: 2000, checkpoint_every_us: 50}
  surface: {section_offsets_DL: [-0.357, 0.0, 0.357]}    # the paper's +-50 um sections about each track
extra_cases:
  - {scan.hatch_DL: 1.0, domain.size_um: [720, 540, 220], scan.start_um: [100, 200]}
  - {scan.hatch_DL: 0.75, domain.size_um: [720, 508, 220], scan.start_um: [100, 201.5]}
powder:
  domain: {size_um: [1000, 680, 1000], substrate_um: 80}
  pack: {layer_um: 100, seed: 1}
  roller: {length_um: 800}     # unused (no layer stage); must cover the bed's width
powder_layers: 0
