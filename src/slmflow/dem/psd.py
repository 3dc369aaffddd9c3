"""Particle size distributions: log-normal (truncated), tabulated, monodisperse, drawn with a seeded
numpy Generator (same seed → same radii, bit for bit).

Ti-6Al-4V default (paper Fig. 1a, after Panwisawas et al.): the text says "9 µm to 28 µm … mean diameter
around 36 µm". 9–28 µm cannot be diameters with a 36 µm mean, so we read them as radii: diameters
18–56 µm, mean 36 µm. The log-normal's σ_ln is chosen so that ±2σ spans roughly that range.
"""

from __future__ import annotations

import math

import numpy as np


def lognormal_mu(mean_d: float, sigma_ln: float) -> float:
    """μ of ln d for an (untruncated) log-normal with the given mean diameter: mean = exp(μ + σ²/2)."""
    return math.log(mean_d) - 0.5 * sigma_ln ** 2


def sample_diameters(rng: np.random.Generator, n: int, kind: str, *, mean_d: float = 0.0, sigma_ln: float = 0.0,
                     d_min: float = 0.0, d_max: float = math.inf, table_d=None, table_frac=None) -> np.ndarray:
    """n diameters [same unit as the inputs]. kind: lognormal | tabulated | monodisperse.

    lognormal: truncated to [d_min, d_max] by rejection. tabulated: number fractions per diameter bin,
    table_d the bin edges (len(table_frac) + 1), uniform within a bin."""
    if kind == "monodisperse":
        return np.full(n, float(mean_d))
    if kind == "lognormal":
        mu = lognormal_mu(mean_d, sigma_ln)
        out = np.empty(0)
        while out.size < n:
            d = rng.lognormal(mu, sigma_ln, size=2 * (n - out.size) + 16)
            out = np.concatenate([out, d[(d >= d_min) & (d <= d_max)]])
        return out[:n]
    if kind == "tabulated":
        edges = np.asarray(table_d, float)
        frac = np.asarray(table_frac, float)
        bins = rng.choice(frac.size, size=n, p=frac / frac.sum())
        return edges[bins] + rng.random(n) * (edges[bins + 1] - edges[bins])
    raise ValueError(f"psd kind {kind!r}: allowed lognormal, tabulated, monodisperse")
