"""The process regime's stated criteria (metrics/regime.py), case by case, in their order."""

import math

from slmflow.metrics.regime import classify

ARGS = dict(layer_um=50.0, keyhole_depth_to_width=0.5, min_continuity=0.9)


def test_each_regime_by_its_criterion():
    assert classify(30.0, 100.0, math.nan, **ARGS) == "lack_of_fusion"        # shallower than the layer
    assert classify(math.nan, 0.0, math.nan, **ARGS) == "lack_of_fusion"      # nothing melted
    assert classify(60.0, 140.0, math.nan, **ARGS) == "conduction"            # D/W 0.43, bare plate
    assert classify(80.0, 140.0, math.nan, **ARGS) == "keyhole"               # D/W 0.57
    assert classify(60.0, 140.0, 0.7, **ARGS) == "balling"                    # a broken powder track
    assert classify(60.0, 140.0, 0.95, **ARGS) == "conduction"


def test_order_and_domain_bound():
    assert classify(30.0, 40.0, 0.5, **ARGS) == "lack_of_fusion"             # too shallow comes first
    assert classify(80.0, 140.0, 0.5, **ARGS) == "balling"                   # a broken track before keyhole
    assert classify(80.0, 140.0, math.nan, domain_bound=True, **ARGS) == "domain_bound"
