# VALIDATION.md Neumann reference case: k = 100 W/m/K, rho = 2500 kg/m^3, c = 1000 J/kg/K, L = 4e5 J/kg,
# melting at 1000 K with a 1 K mushy range (deviation of order 1 K / 200 K expected).
name: Neumann test metal
sources: ["VALIDATION.md, Neumann one-phase melting reference case"]
solidus_K: 999.5
liquidus_K: 1000.5
boiling_K: 5000
latent_fusion_J_per_kg: 4.0e5
latent_vaporization_J_per_kg: 4.7e6
molar_mass_kg_per_mol: 0.0446
surface_tension_N_per_m: 1.5
dsigma_dT_N_per_m_K: -2.6e-4
viscosity_liquidus_Pa_s: 0.005
viscosity_solidus_Pa_s: 1.41
attenuation_initial_per_m: 1.44e4
emissivity: 1.0
convection_W_per_m2_K: 0
density_kg_per_m3: [{upto_K: null, poly: [2500]}]
heat_capacity_J_per_kg_K: [{upto_K: null, poly: [1000]}]
conductivity_W_per_m_K: [{upto_K: null, poly: [100]}]
gas: {density_kg_per_m3: 1.0, heat_capacity_J_per_kg_K: 1000, conductivity_W_per_m_K: 1.0e-9, viscosity_Pa_s: 1.5e-5}
