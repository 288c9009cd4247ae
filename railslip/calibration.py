"""Calibration of the Section 7 rail level on one published case (R6).

The paper's Section 7 braking (100 -> 5 km/h in 50-60 s) implies an adhesion
coefficient near 0.08 at the operating point, far below the rig's
``mu_max(100 km/h) = 0.261``. The Section 7 rail is therefore a low-adhesion
one: its dry level (the factor on the rig rail's friction limit) is the one
calibrated value of the reproduction, fitted to PI-beam's published braking
distance and time only. The other three cases are predictions.
"""
from scipy.optimize import minimize_scalar

from . import paper
from .simulation import simulate


def calibration_error(dry_level, case=("pi", "beam"), **scenario_options):
    """Sum of squared relative errors of distance and time against Table 5 for one case."""
    from .presets import paper_section7

    result = simulate(paper_section7(*case, dry_level=dry_level, **scenario_options),
                      record=False)
    target = paper.TABLE5[case]
    m = result.metrics
    if not result.success:
        return 1e3
    return ((m["braking_distance_m"] / target["braking_distance_m"] - 1.0) ** 2
            + (m["braking_time_s"] / target["braking_time_s"] - 1.0) ** 2)


def calibrate_dry_level(case=("pi", "beam"), bounds=(0.15, 0.6), **scenario_options):
    """Dry rail level that best reproduces ``case``'s published distance and time.

    Returns
    -------
    (float, float)
        The level and the residual (sum of squared relative errors).
    """
    res = minimize_scalar(lambda c: calibration_error(c, case, **scenario_options),
                          bounds=bounds, method="bounded", options={"xatol": 1e-4})
    return float(res.x), float(res.fun)
