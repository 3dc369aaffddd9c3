"""Discrete element method for the powder (paper §2.1, Eq. 1): contacts, walls and roller, neighbour
lists, integrator, particle size distributions. The stages pack and layer drive it."""
