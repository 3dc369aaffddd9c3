"""Particle size distributions: log-normal (truncated), tabulated, monodisperse, drawn with a seeded
numpy Generator (same seed → same radii, bit for bit).

Ti-6Al-4V default (paper Fig. 1a, after Panwisawas et al.): the text says "9 µm to 28 µm … mean diameter
around 36 µm". 9–28 µm cannot be diameters with a 36 µm mean, so we read them as radii: diameters
18–56 µm, mean 36 µm. ``mean_d`` is the mean of the truncated distribution (μ of ln d is solved for
it), so the sample mean is the configured one.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import ndtr


def truncated_mean(mu: float, sigma: float, d_min: float, d_max: float) -> float:
    """Mean of a log-normal (parameters μ, σ of ln d) truncated to [d_min, d_max]."""
    if sigma == 0.0:
        return math.exp(mu)
    a, b = math.log(d_min), math.log(d_max) if math.isfinite(d_max) else math.inf
    num = ndtr((b - mu - sigma ** 2) / sigma) - ndtr((a - mu - sigma ** 2) / sigma)
    den = ndtr((b - mu) / sigma) - ndtr((a - mu) / sigma)
    return math.exp(mu + 0.5 * sigma ** 2) * num / den


def lognormal_mu(mean_d: float, sigma_ln: float, d_min: float = 0.0, d_max: float = math.inf) -> float:
    """μ of ln d such that the log-normal truncated to [d_min, d_max] has mean diameter mean_d."""
    mu0 = math.log(mean_d) - 0.5 * sigma_ln ** 2
    if sigma_ln == 0.0 or (d_min <= 0.0 and not math.isfinite(d_max)):
        return mu0
    f = lambda mu: truncated_mean(mu, sigma_ln, max(d_min, 1e-300), d_max) - mean_d  # noqa: E731
    return brentq(f, mu0 - 5 * sigma_ln, mu0 + 5 * sigma_ln, xtol=1e-13)


def sample_diameters(rng: np.random.Generator, n: int, kind: str, *, mean_d: float = 0.0, sigma_ln: float = 0.0,
                     d_min: float = 0.0, d_max: float = math.inf, table_d=None, table_frac=None) -> np.ndarray:
    """n diameters [same unit as the inputs]. kind: lognormal | tabulated | monodisperse.

    lognormal: truncated to [d_min, d_max] by rejection. tabulated: number fractions per diameter bin,
    table_d the bin edges (len(table_frac) + 1), uniform within a bin."""
    if kind == "monodisperse":
        return np.full(n, float(mean_d))
    if kind == "lognormal":
        mu = lognormal_mu(mean_d, sigma_ln, d_min, d_max)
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
