"""Compiled dispatch over the registered adhesion models by kind code.

The simulation engine calls :func:`adhesion_step`; it is the one place where a
new model's kernel is wired in (see the checklist in :mod:`.base`).
"""
import numpy as np

from .._numba import kernel
from .beam import BEAM, beam_step
from .bristle import BRISTLE, bristle_level, bristle_stiffness_factor
from .dahl import DAHL, dahl_level
from .dynamic import family_step, family_steady
from .lugre import lugre_level


@kernel
def adhesion_level(kind, p, abs_slip_velocity, rail_level):
    """Friction level g(|sigma|) of a LuGre-family model."""
    if kind == BRISTLE:
        return bristle_level(p, abs_slip_velocity, rail_level)
    if kind == DAHL:
        return dahl_level(p, abs_slip_velocity, rail_level)
    return lugre_level(p, abs_slip_velocity, rail_level)


@kernel
def adhesion_step(kind, p, z, slip_velocity, wheel_linear_speed, speed, normal_force,
                  rail_level, dt):
    """Advance a model over ``dt`` with frozen inputs.

    Returns ``(z_new, mu, dmu_dsigma, dz_dsigma)``; static models return ``z``
    unchanged and ``dz_dsigma = 0``.
    """
    if kind == BEAM:
        mu, dmu = beam_step(p, slip_velocity, speed, normal_force, rail_level)
        return z, mu, dmu, 0.0
    level = adhesion_level(kind, p, abs(slip_velocity), rail_level)
    factor = bristle_stiffness_factor(p, rail_level) if kind == BRISTLE else 1.0
    return family_step(p, level, z, slip_velocity, wheel_linear_speed, dt, factor)


@kernel
def adhesion_steady(kind, p, slip_velocity, wheel_linear_speed, speed, normal_force,
                    rail_level):
    """Steady-state mu at constant slip velocity and wheel speed."""
    if kind == BEAM:
        mu, _ = beam_step(p, slip_velocity, speed, normal_force, rail_level)
        return mu
    level = adhesion_level(kind, p, abs(slip_velocity), rail_level)
    factor = bristle_stiffness_factor(p, rail_level) if kind == BRISTLE else 1.0
    return family_steady(p, level, slip_velocity, wheel_linear_speed, factor)


@kernel
def adhesion_limit(kind, p, abs_slip_velocity, rail_level):
    """Friction limit [-]: the largest coefficient the contact can transmit at this slip velocity.

    The sliding friction of the footprint: ``mu_d`` of eq. (7) for the beam, the level
    ``g(|sigma|)`` for the LuGre family (R14 of docs/reconstruction.md).
    """
    if kind == BEAM:
        return p[0] * rail_level * np.exp(-p[2] * abs_slip_velocity)
    return adhesion_level(kind, p, abs_slip_velocity, rail_level)


@kernel
def steady_array(kind, p, slip_ratio, speed, normal_force, rail_level):
    """Steady curve over arrays of slip ratio and vehicle speed."""
    out = np.empty(slip_ratio.size)
    for i in range(slip_ratio.size):
        v = speed[i]
        out[i] = adhesion_steady(kind, p, slip_ratio[i] * v, (1.0 - slip_ratio[i]) * v, v,
                                 normal_force, rail_level)
    return out
