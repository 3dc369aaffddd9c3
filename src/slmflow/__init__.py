"""slmflow: semi-coupled resolved CFD-DEM of powder-bed selective laser melting (Yu & Zhao 2021)."""

__version__ = "0.1.0"
