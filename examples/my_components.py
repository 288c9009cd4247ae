"""A user's own adhesion model and controller, in one file outside railslip.

Load it with ``railslip --plugin examples/my_components.py simulate ...`` or, in
Python, ``import`` it (or ``railslip.load_plugin("examples/my_components.py")``).
docs/extending.md walks through it.
"""
from dataclasses import dataclass

import numpy as np

import railslip
from railslip import FitSpec, kernel


# ---------------------------------------------------------------- adhesion model
@kernel
def burckhardt_mu(p, slip_velocity, speed, rail_level):
    """mu = c [c1 (1 - exp(-c2 lambda)) - c3 lambda] (Burckhardt) and d mu / d sigma [s/m].

    The rail level c scales the whole curve (its peak moves down, not sideways).
    """
    c1, c2, c3 = p[0] * rail_level, p[1], p[2] * rail_level
    v = speed if speed > 0.1 else 0.1  # slip ratio needs a speed (as eq. 2)
    lam = abs(slip_velocity) / v
    sign = 1.0 if slip_velocity >= 0.0 else -1.0
    mu = c1 * (1.0 - np.exp(-c2 * lam)) - c3 * lam
    dmu_dlam = c1 * c2 * np.exp(-c2 * lam) - c3
    return sign * mu, dmu_dlam / v


@kernel
def burckhardt_step(p, z, slip_velocity, wheel_linear_speed, speed, normal_force, rail_level,
                    dt):
    """Contract step of a static model: no state, so z is returned unchanged."""
    mu, dmu = burckhardt_mu(p, slip_velocity, speed, rail_level)
    return z, mu, dmu, 0.0


@kernel
def burckhardt_steady(p, slip_velocity, wheel_linear_speed, speed, normal_force, rail_level):
    """Steady state of a static model: the curve itself."""
    mu, _ = burckhardt_mu(p, slip_velocity, speed, rail_level)
    return mu


@kernel
def burckhardt_limit(p, abs_slip_velocity, rail_level):
    """Friction limit: the most the curve transmits, c c1 (bounds the random force)."""
    return p[0] * rail_level


@railslip.register_adhesion_model("burckhardt")
@dataclass(frozen=True)
class BurckhardtModel(railslip.AdhesionModel):
    """Burckhardt's static creep curve (defaults: his wet-cobblestone set)."""

    c1: float = 0.4004
    c2: float = 33.708
    c3: float = 0.1204

    parameter_names = ("c1", "c2", "c3")
    state_names = ()
    step = burckhardt_step
    steady = burckhardt_steady
    limit = burckhardt_limit
    fit = FitSpec(free=("c1", "c2", "c3"), lower=(0.01, 1.0, 0.0), upper=(2.0, 500.0, 2.0))

    def __post_init__(self):
        self._check_positive("c1", self.c1)
        self._check_positive("c2", self.c2)
        self._check_nonnegative("c3", self.c3)

    @classmethod
    def fit_starts(cls, mu_peak, slope, normal_force, fixed):
        return [[mu_peak, max(slope / mu_peak, 1.0), 0.05]]


# ---------------------------------------------------------------- controller
@kernel
def feedforward_step(p, state, design_mu, dt, speed, wheel_speed, acceleration, slip_ref,
                     rail_level, radius, max_torque):
    """T_b = r N_n mu_design + kp e: the design model's adhesion torque plus a P term."""
    error = slip_ref * speed - (speed - radius * wheel_speed)
    torque_a = radius * p[1] * design_mu
    state[0] += 1.0  # samples taken (a state channel, recorded as "samples")
    return torque_a + p[0] * error, error, torque_a


@railslip.register_controller("feedforward")
@dataclass(frozen=True)
class FeedforwardController(railslip.Controller):
    """Adhesion-torque feed-forward from the design model plus proportional slip feedback."""

    kp: float = 2000.0
    nominal_normal_force: float = 34.5e3

    parameter_names = ("kp", "nominal_normal_force")
    state_names = ("samples",)
    step = feedforward_step
    uses_design_mu = True

    def __post_init__(self):
        super().__post_init__()
        self._check("kp", self.kp)
        self._check("nominal_normal_force", self.nominal_normal_force, strict=True)

    def design_normal_force(self, normal_force):
        return self.nominal_normal_force
