"""Run a :class:`~railslip.scenario.Scenario`: prepare the kernel's inputs, wrap its outputs."""
import numpy as np

from .engine import CHANNELS, METRICS, N_CHANNELS, N_METRICS, R_RECORD_EVERY, \
    STATUS_NONFINITE, STATUS_TIMEOUT, run_kernel
from .rules import check_record_size, check_run_size
from .result import SimulationResult


def kernel_inputs(scenario, record=True):
    """Everything :func:`railslip.engine.run_kernel` needs, as arrays and scalars.

    Returns a tuple in the kernel's argument order, without the ``record`` and
    ``metrics`` output arrays; used by :func:`simulate` and the batch engine.
    """
    sc = scenario
    veh = sc.vehicle
    normal0 = sc.initial_normal_force
    dt = float(sc.dt)
    rec_every = max(1, int(round(sc.record_interval / dt))) if sc.record_interval > 0 else 1
    run_p = np.array([dt, sc.max_time, sc.stop_speed, rec_every, sc.lock_threshold,
                      sc.random_force_interval, sc.sensors.acceleration_time_constant,
                      sc.observer.time_constant])
    plant_p = np.array([veh.wheel_radius, veh.wheel_inertia, veh.viscous_friction,
                        veh.viscous_growth, veh.running_resistance, sc.disturbance.ratio,
                        sc.disturbance.decay, sc.disturbance.frequency, sc.initial_speed])
    schedule = sc.schedule()
    seeds = np.random.SeedSequence(int(sc.seed)).spawn(3)
    n_noise = int(np.ceil(sc.max_time / sc.random_force_interval)) + 1
    if sc.random_force_std > 0:
        noise = np.random.default_rng(seeds[0]).normal(0.0, sc.random_force_std, n_noise)
    else:
        noise = np.zeros(0)
    n_steps = int(np.ceil(sc.max_time / dt - 1e-9))
    speed_noise = (np.random.default_rng(seeds[1]).normal(0.0, sc.sensors.speed_noise, n_steps)
                   if sc.sensors.speed_noise > 0 else np.zeros(0))
    wheel_noise = (np.random.default_rng(seeds[2]).normal(0.0, sc.sensors.wheel_speed_noise,
                                                          n_steps)
                   if sc.sensors.wheel_speed_noise > 0 else np.zeros(0))
    lag_f, lag_m = sc.actuator.lag_factors(dt)
    act_p = np.array([sc.actuator.delay_steps(dt), lag_f, lag_m, sc.actuator.max_torque])
    ctrl = sc.controller
    ctrl_p = ctrl.parameters(veh, normal0)
    rows = (n_steps // rec_every + 1) if record else 0
    return (run_p, plant_p, schedule, sc.adhesion.kind, sc.adhesion.parameters(), noise,
            speed_noise, wheel_noise, act_p, ctrl.kind, ctrl_p, ctrl.design_model.kind,
            ctrl.design_model.parameters()), rows


def simulate(scenario, record=True):
    """Simulate one braking run.

    Parameters
    ----------
    scenario : Scenario
        What to simulate.
    record : bool
        Keep the time series (``False``: metrics only, constant memory).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Before running, if the run would exceed :data:`railslip.rules.MAX_STEPS`
        steps (``max_time / dt``); after the metrics-only first pass, if the
        record would exceed :data:`railslip.rules.MAX_RECORD_BYTES`.
    """
    sc = scenario
    check_run_size(sc.max_time, sc.dt, sc.random_force_std, sc.random_force_interval,
                   sc.actuator.dead_time)
    inputs, rows = kernel_inputs(scenario, record)
    metrics = np.zeros(N_METRICS)
    if rows > EXACT_RECORD_ROWS:
        # The worst case (max_time) can be far longer than the run: a metrics-only pass
        # (constant memory, same result) gives the run's length, then the record is
        # allocated exactly. The kernel is deterministic, so both passes agree.
        run_kernel(*inputs, np.zeros((0, N_CHANNELS)), metrics)
        rec_every = int(inputs[0][R_RECORD_EVERY])
        rows = (int(metrics[METRICS.index("steps")]) - 1) // rec_every + 1
    check_record_size(rows, N_CHANNELS)
    data = np.zeros((rows, N_CHANNELS))
    n = run_kernel(*inputs, data, metrics)
    return SimulationResult.from_kernel(scenario, data[:n], metrics)


EXACT_RECORD_ROWS = 200_000
"""Above this many worst-case rows, :func:`simulate` sizes the record from a first pass."""


__all__ = ["CHANNELS", "METRICS", "STATUS_NONFINITE", "STATUS_TIMEOUT", "kernel_inputs",
           "simulate"]
