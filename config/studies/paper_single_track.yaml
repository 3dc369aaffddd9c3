# The paper's validation single tracks (Yu & Zhao 2021, Tables 3-4): 4 um cells, CFD domain
# 720 x 400 x 220 um, an 80 um substrate, laser 150/200/300 W Gaussian and 200 W uniform at 0.6 m/s,
# absorptivity 1 (the paper's model). Bare plate (powder comes with a later version), thermal model
# only. Each case takes hours on 2 cores.
name: paper_single_track
description: >
  Yu & Zhao (2021) validation single tracks at 4 um on a bare plate (thermal model).
base:
  material: Ti6Al4V
  domain: {size_um: [720, 400, 220], cell_um: 4, substrate_um: 80}
  laser:
    power_W: 200
    radius_um: 70
    distribution: gaussian
    speed_m_per_s: 0.6
    absorptivity: 1.0
    wavelength_nm: 1070
  scan: {tracks: 1, start_um: [100, 200], length_um: 520}
  physics: {evaporation: true, radiation: true, convection: true}
  numerics: {t_end_us: 900, checkpoint_every_us: 50}
sweep:
  laser.power_W: [150, 200, 300]
  laser.distribution: [gaussian, uniform]
