"""Compiled dispatch over the registered controllers by kind code."""
from .._numba import kernel
from .asmc import asmc_step
from .pi import PI, pi_step
from .ramp import RAMP, ramp_step


@kernel
def controller_step(kind, p, state, adh_kind, adh_p, dt, speed, wheel_speed, acceleration,
                    slip_ref, rail_level, radius, max_torque):
    """One controller sample: ``(command [N m], sliding variable, T_a estimate [N m])``.

    ``speed`` [m/s], ``wheel_speed`` [rad/s] and ``acceleration`` [m/s^2] are the
    measured values; ``slip_ref`` the reference slip ratio in force.
    """
    if kind == PI:
        error = slip_ref * speed - (speed - radius * wheel_speed)
        return pi_step(p, state, error, dt, max_torque), error, 0.0
    if kind == RAMP:
        return ramp_step(p, state, dt, speed, wheel_speed, radius, max_torque), 0.0, 0.0
    return asmc_step(p, state, adh_kind, adh_p, dt, speed, wheel_speed, acceleration,
                     slip_ref, rail_level, max_torque)
