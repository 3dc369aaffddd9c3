"""Fluid–particle coupling: unresolved CFD–DEM for the powder stages (paper §2.1, Eq. 2–4)."""
