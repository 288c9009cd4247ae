"""Dahl model, eqs. (11)-(12), normalised by the normal force.

``dz/dt = sigma - sigma0 |sigma| z / mu_c`` and ``mu = sigma0 z``: at rest it is
Coulomb friction, ``mu = mu_c sgn(sigma)``. No Stribeck effect (the paper's reason
to move on). An optional renewal term ``kappa |r w| z`` (0 by default) is shared
with the rest of the LuGre family.
"""
from dataclasses import dataclass

import numpy as np

from .._numba import kernel
from .base import AdhesionModel, register
from .dynamic import FIRST_LEVEL_PARAMETER

DAHL = 2


@kernel
def dahl_level(p, abs_slip_velocity, rail_level):
    """Friction level g = mu_c (Coulomb), scaled by the rail."""
    return rail_level * p[FIRST_LEVEL_PARAMETER]


@register("dahl")
@dataclass(frozen=True)
class DahlModel(AdhesionModel):
    """Dahl friction model, eqs. (11)-(12).

    Parameters
    ----------
    stiffness : float
        sigma0 = alpha / N [1/m].
    coulomb : float
        Coulomb coefficient mu_c = F_c / N [-].
    renewal : float
        Rolling-contact renewal kappa [1/m] (0 = the paper's eq. 11).
    """

    # illustrative defaults of the magnitude of the rig rail (reconstructed)
    stiffness: float = 355.67
    coulomb: float = 0.2
    renewal: float = 0.0

    kind = DAHL
    dynamic = True

    def __post_init__(self):
        self._check_positive("stiffness", self.stiffness)
        self._check_positive("coulomb", self.coulomb)
        self._check_nonnegative("renewal", self.renewal)

    def parameters(self):
        return np.array([self.stiffness, self.renewal, 0.0, 0.0, self.coulomb], dtype=float)
