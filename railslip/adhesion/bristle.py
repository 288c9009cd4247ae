"""The paper's dynamic bristle model, eqs. (19)-(24), with a rolling-contact term.

Eq. (19) ``dF_a/dx = alpha (1 - h(sigma) F_a)`` with ``F_a = alpha z`` (20) gives
``dz/dt = sigma (1 - alpha h(sigma) z)`` (22), and (23)-(24) linearise the Stribeck
term so that ``h(sigma) = beta + gamma sigma``. Normalised by the normal force
(``mu = F_a / N``, ``sigma0 = alpha / N``, ``beta_N = beta N``, ``gamma_N = gamma N``)
and with the renewal term ``- kappa |r w| z`` (docs/reconstruction.md, R4)::

    dz/dt = sigma - sigma0 (beta + gamma |sigma|) |sigma| z - kappa |r w| z
    mu    = sigma0 z

Steady state: ``mu = sigma / ((beta + gamma |sigma|) |sigma| + (kappa / sigma0) |r w|)``;
with ``kappa = 0`` it is ``1 / h(sigma)``, the paper's eq. (22) at rest.
"""
from dataclasses import dataclass

import numpy as np

from .._numba import kernel
from ..validation import check_number
from .base import CREEP_EXPONENT, AdhesionModel, register
from .dynamic import FIRST_LEVEL_PARAMETER

BRISTLE = 1


@kernel
def bristle_stiffness_factor(p, rail_level):
    """Creep-stiffness factor c^n of the rail (n = creep exponent, p[6]; R6)."""
    n = p[6]
    if n == 1.0:
        return rail_level
    return rail_level ** n if n != 0.0 else 1.0


@kernel
def bristle_level(p, abs_slip_velocity, rail_level):
    """Friction level g = 1 / h(sigma), h = beta + gamma |sigma| (eq. 24), scaled by the rail."""
    return rail_level / (p[FIRST_LEVEL_PARAMETER] + p[FIRST_LEVEL_PARAMETER + 1] * abs_slip_velocity)


@register("bristle")
@dataclass(frozen=True)
class BristleModel(AdhesionModel):
    """Dynamic bristle model of the paper, eqs. (19)-(24), normalised by N.

    Parameters
    ----------
    stiffness : float
        sigma0 = alpha / N, bristle stiffness per unit normal force [1/m].
    beta : float
        Constant part of h, eq. (24), times N [-]; ``1 / beta`` is the static level.
    gamma : float
        Slope of h with the slip velocity, eq. (24), times N [s/m].
    renewal : float
        Rolling-contact renewal kappa [1/m]; ``1 / kappa`` is the relaxation length.
        ``0`` gives the paper's eq. (22) as printed.
    creep_exponent : float
        n of the rail's effect on the creep stiffness [-]: on a rail of level c the
        stiffness sigma0 is ``c^n sigma0`` (the level itself scales the friction
        limit 1/h). ``0``: the rail changes the friction limit only; ``1``: the
        whole creep curve scales by c (its shape in slip is kept). Default 1
        (docs/reconstruction.md, R6: Polach's reduction of the creep slope on
        contaminated rails).
    """

    # defaults: the rig rail at 100 km/h (docs/reconstruction.md R4, derived)
    stiffness: float = 355.67
    beta: float = 1.98259
    gamma: float = 0.204677
    renewal: float = 100.0
    creep_exponent: float = CREEP_EXPONENT

    kind = BRISTLE
    dynamic = True

    def __post_init__(self):
        self._check_positive("stiffness", self.stiffness)
        self._check_positive("beta", self.beta)
        self._check_nonnegative("gamma", self.gamma)
        self._check_nonnegative("renewal", self.renewal)
        check_number("creep_exponent", self.creep_exponent, 0.0, 3.0)

    def parameters(self):
        return np.array([self.stiffness, self.renewal, 0.0, 0.0, self.beta, self.gamma,
                         self.creep_exponent], dtype=float)

    def closed_form_steady_state(self, slip_velocity, wheel_linear_speed, rail_level=1.0):
        """Closed-form steady state of the bristle model [-] (see module docstring)."""
        s = np.asarray(slip_velocity, float)
        h = (self.beta + self.gamma * np.abs(s)) / rail_level
        stiffness = self.stiffness * rail_level ** self.creep_exponent
        den = h * np.abs(s) + self.renewal / stiffness * np.abs(wheel_linear_speed)
        return np.divide(s, den, out=np.zeros_like(s * den), where=den > 0)
