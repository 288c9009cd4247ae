"""PI wheel-slip controller on the slip-velocity error (Sec. 7).

``T_b = K_p e + K_i integral(e) dt`` with ``e = sigma_d - sigma`` and
``sigma_d = lambda_d v``. The integrator stops while the command is saturated in
the direction the error pushes it (conditional-integration anti-windup).
"""
from dataclasses import dataclass

import numpy as np

from .._numba import kernel
from .base import Controller, register

PI = 0


@kernel
def pi_step(p, state, error, dt, max_torque):
    """One PI sample; ``state[0]`` is the integral of the error [m]."""
    u = p[0] * error + p[1] * state[0]
    saturated_high = u >= max_torque and error > 0.0
    saturated_low = u <= 0.0 and error < 0.0
    if not (saturated_high or saturated_low):
        state[0] += error * dt
    return u


@register("pi")
@dataclass(frozen=True)
class PIController(Controller):
    """PI controller on the slip velocity.

    Parameters
    ----------
    kp : float
        Proportional gain [N m s/m] (paper, Table 4: 400 beam / 650 bristle).
    ki : float
        Integral gain [N m/m] (paper, Table 4: 54 beam / 27 bristle).
    """

    kp: float = 400.0
    ki: float = 54.0

    kind = PI

    def __post_init__(self):
        super().__post_init__()
        self._check("kp", self.kp)
        self._check("ki", self.ki)

    def parameters(self, vehicle, normal_force):
        return np.array([self.kp, self.ki], dtype=float)
