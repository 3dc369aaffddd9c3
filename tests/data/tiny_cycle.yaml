# The build cycle in miniature (workflow tests): two tracks a layer, two layers, thermal model only, on a
# small hand-sized bed. Coarse (10 um cells) so that the whole chain runs in a minute or two.
name: tiny_cycle
description: Workflow test of the build cycle (pack, melt, cleanup, replace, layer, melt).
base:
  material: Ti6Al4V
  domain: {size_um: [240, 160, 260], cell_um: 10, substrate_um: 120, powder_layer_um: 60}
  laser: {power_W: 100, radius_um: 40, speed_m_per_s: 1.0, absorptivity: 0.4}
  scan: {tracks: 2, hatch_um: 60, start_um: [40, 50], length_um: 160, dwell_us: 20, layer_rotation_deg: 180}
  physics: {powder: true}
  numerics: {t_end_us: 1000, checkpoint_every_us: 100}
powder:
  domain: {size_um: [240, 160, 500], substrate_um: 60}
  psd: {kind: monodisperse, mean_diameter_um: 30}
  pack: {layer_um: 60, seed: 1}
  roller: {layer_um: 60, speed_m_per_s: 0.3, standby_length_um: 100, seed: 2}
powder_layers: 0
layers: 2
