"""Dirichlet cells for verification cases of the melt model: an operator that holds chosen cells at their
initial temperature (e.g. the Eagar–Tsai case's side and bottom walls at T0, approximating a semi-infinite
body), booking the heat they take as boundary heat. Insert it after the conduction:
``model.insert_after("conduction", FixedCells(model, mask))``. Without flow: cells the flow could carry
metal through have no fixed temperature.
"""

from __future__ import annotations

import numpy as np

from ..operators import MeltState


class FixedCells:
    """Reset the masked cells' enthalpy and temperature to their values when built; their heat gain, Σ(h − h0)V,
    goes to tally.boundary."""

    name = "fixed_cells"
    terms = ("fixed_cells",)

    def __init__(self, model, mask: np.ndarray):
        if model.flow is not None:
            raise ValueError("fixed cells are for verification cases without flow")
        self.conduction = model.conduction
        self.idx = np.flatnonzero(mask.ravel())
        self.h0 = model.enthalpy.ravel()[self.idx].copy()
        self.T0 = model.T.ravel()[self.idx].copy()

    def limits(self) -> dict[str, float]:
        return {}

    def apply(self, s: MeltState, dt: float) -> None:
        hf = s.enthalpy.ravel()
        s.tally.boundary += float(np.sum(hf[self.idx] - self.h0)) * s.cell_volume
        hf[self.idx] = self.h0
        s.T.ravel()[self.idx] = self.T0
        self.conduction.prepare(s.T, self.conduction.rate)

    def sync(self, s: MeltState) -> None:
        pass
