"""The process regime of a track, by stated criteria (a process map's colour), applied in this order:

1. ``lack_of_fusion``: the pool's depth (below the substrate top) is below the layer it must melt through
   (surface.regime_layer_um; by default REFERENCE_LAYER_UM on a bare plate, and one cell on a powder bed,
   where the pool has melted through the powder when it reaches into the substrate): the track does not bond;
2. ``balling``: a powder track present over less than surface.min_continuity of its section (balling or a
   broken track); not defined on a bare plate, where no track stands above the plate;
3. ``keyhole``: depth / width above surface.keyhole_depth_to_width (0.5 by default: the pool deeper than
   its half-width, King et al. 2014, J. Mater. Process. Technol. 214:2915);
4. ``conduction`` otherwise.

A pool bounded by the domain (metrics.domain_bound) has no regime of its own: ``domain_bound``.
"""

from __future__ import annotations

import math

#: The regimes in the order of the map's legend.
REGIMES = ("lack_of_fusion", "conduction", "keyhole", "balling", "domain_bound")
#: The layer a bare-plate track is taken to melt through when the scene has no powder layer [µm]: a common
#: LPBF layer thickness for Ti-6Al-4V (30–60 µm).
REFERENCE_LAYER_UM = 50.0


def classify(depth_um: float, width_um: float, continuity: float, layer_um: float, keyhole_depth_to_width: float,
             min_continuity: float, domain_bound: bool = False) -> str:
    """The regime of one track (module docstring)."""
    if domain_bound:
        return "domain_bound"
    if not depth_um >= layer_um:                       # NaN depth (nothing melted) is lack of fusion too
        return "lack_of_fusion"
    if math.isfinite(continuity) and continuity < min_continuity:
        return "balling"
    if width_um > 0 and depth_um / width_um > keyhole_depth_to_width:
        return "keyhole"
    return "conduction"
