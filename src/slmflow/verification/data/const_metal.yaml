# Constant-property test metal (k = 20 W/m/K, rho = 4000 kg/m^3, c = 500 J/kg/K, alpha = 1e-5 m^2/s), no
# latent heat, an almost non-conducting gas: the Eagar-Tsai verification case.
name: constant-property test metal
sources: ["synthetic, for verification (tests/physics/test_eagar_tsai.py)"]
solidus_K: 1299
liquidus_K: 1300
boiling_K: 5000
latent_fusion_J_per_kg: 0.0
latent_vaporization_J_per_kg: 4.7e6
molar_mass_kg_per_mol: 0.0446
surface_tension_N_per_m: 1.5
dsigma_dT_N_per_m_K: -2.6e-4
viscosity_liquidus_Pa_s: 0.005
viscosity_solidus_Pa_s: 1.41
attenuation_initial_per_m: 1.44e4
emissivity: 1.0
convection_W_per_m2_K: 0
density_kg_per_m3: [{upto_K: null, poly: [4000]}]
heat_capacity_J_per_kg_K: [{upto_K: null, poly: [500]}]
conductivity_W_per_m_K: [{upto_K: null, poly: [20]}]
gas: {density_kg_per_m3: 1.0, heat_capacity_J_per_kg_K: 1000, conductivity_W_per_m_K: 1.0e-9, viscosity_Pa_s: 1.5e-5}
