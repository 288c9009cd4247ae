"""Slip kinematics, eq. (2), and the one guard against the singularity at zero speed."""
import numpy as np

from ._numba import kernel

MIN_SPEED = 0.1
"""Speed [m/s] below which the slip ratio is evaluated as if the vehicle ran at this speed.

The slip ratio ``(v - r w) / v`` is singular at ``v = 0``. The paper stops braking
at 5 km/h (1.39 m/s), so the guard never acts in its study; it only keeps
arbitrary user scenarios finite."""


@kernel
def slip_ratio(speed, wheel_linear_speed):
    """Slip ratio lambda = (v - r w) / v, eq. (2), guarded at low speed.

    Parameters
    ----------
    speed : float
        Vehicle speed v [m/s].
    wheel_linear_speed : float
        Wheel circumferential speed r w [m/s].

    Returns
    -------
    float
        Slip ratio [-]; positive while braking.
    """
    v = speed if speed > MIN_SPEED else MIN_SPEED
    return (speed - wheel_linear_speed) / v


def slip_ratio_array(speed, wheel_linear_speed):
    """Vectorised :func:`slip_ratio` for NumPy arrays."""
    speed = np.asarray(speed, dtype=float)
    return (speed - np.asarray(wheel_linear_speed, dtype=float)) / np.maximum(speed, MIN_SPEED)
