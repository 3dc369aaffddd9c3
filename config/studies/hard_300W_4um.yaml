# Issue 3 §4 hard case: a 300 W Gaussian track on a bare Ti-6Al-4V plate at the paper's 4 um cells, the
# surface far above boiling and a recoil-driven depression (density ratio 4420:1, recoil as Eq. 8 at every
# temperature). 480 x 400 x 240 um = 720 k cells, 60 um of gas over the plate; metal thrown up to the top
# layer leaves the domain and is booked (flow.lid: absorbing), so the metal volume closes as
# final + ejected = initial (ejected counts the vapour too). One case of 125 us, 2129 steps: 14 min on one
# thread (the studies' setting) at fd83e16 (2258 steps, 18 min at 6bf2ca8; 2271 steps, 25 min at 5bba486):
#   make demo STUDY=config/studies/hard_300W_4um.yaml
name: hard_300W_4um
description: >
  Stability hard case: 300 W Gaussian single track at 4 um cells on a bare Ti-6Al-4V plate with the
  melt-pool flow (surface tension, Marangoni, recoil, Darcy), run for 125 us.
base:
  material: Ti6Al4V
  domain: {size_um: [480, 400, 240], cell_um: 4, substrate_um: 180}
  laser:
    power_W: 300
    radius_um: 70
    distribution: gaussian
    speed_m_per_s: 0.6
    absorptivity: 0.4
  scan: {tracks: 1, start_um: [100, 200], length_um: 300}
  physics: {evaporation: true, radiation: true, convection: true, flow: true}
  flow: {lid: absorbing}
  numerics: {t_end_us: 125, checkpoint_every_us: 25}
sweep:
  laser.distribution: [gaussian]
