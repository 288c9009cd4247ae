"""Advance one vehicle run sample by sample, with per-axle torque commands from outside.

:func:`railslip.vehicle.engine.run_vehicle` closes the loop itself: every axle
runs its own instance of a registered controller. Reinforcement learning
(``railslip/VehicleWSP-v0`` in :mod:`railslip.gym`) needs the same run with the
commands coming from outside, one control interval at a time. This module is
that stepping, the vehicle's counterpart of :mod:`railslip.stepping`:

- :func:`vehicle_advance` (compiled) moves one run by ``n`` samples with one held
  torque command per axle. Its sample is the engine's (the numbered steps of
  :mod:`railslip.vehicle.engine`), split where the controllers sit: the end of a
  sample computes the *next* sample's loads, rail levels, wheel-speed sensors,
  reference-speed estimator and acceleration filter (steps 1-3,
  :func:`_vehicle_sense`), which is what a WSP sees before it decides; the next
  call applies the commands through the actuators (step 4) and does the adhesion,
  the coupled plant step and the metrics (steps 5-6). A command sequence equal to
  the one the axles' controllers issue gives :func:`~railslip.vehicle.simulate_vehicle`'s
  run bit for bit (``tests/test_vehicle_stepping.py``).
- :class:`VehicleStepper` holds the state of one run made from a
  :class:`~railslip.vehicle.model.VehicleScenario`;
- :class:`VehicleControllerStepper` runs each axle's registered controller (and
  its design model) on the measured values, exactly as the engine does.

The state of a run is two float arrays with named layouts: the vehicle's
(:data:`VSTATE`, one vector) and the axles' (:data:`ASTATE`, one row per axle,
leading axle first); the dead-time ring buffers and, for a model conditioned by
the track, the energy the axles left on each rail cell are kept in two more
arrays. There is no time-series record: the state holds the last sample.

Like :mod:`railslip.vehicle.engine`, this module is an engine template compiled
by :func:`railslip.dispatch.compiled` against the generated dispatchers
(``adhesion_step``, ``adhesion_limit``); all imports are absolute for that reason.
"""
import sys

import numpy as np

from railslip._numba import kernel, parallel_kernel  # noqa: F401 (used by the generated module)
from railslip.actuator import actuator_step
from railslip.adhesion.curtius_kniffler import speed_law_factor
from railslip.layouts import CONTROLLER_STATE_SLOTS, Layout, STATUS_NONFINITE, STATUS_OK, \
    STATUS_TIMEOUT
from railslip.measurement import acceleration_filter
from railslip.plant import bounded_random_force, disturbance_torque
from railslip.slip import slip_ratio
from railslip.vehicle.engine import (R_DT, R_TMAX, R_VSTOP, R_LOCK, R_NOISE_DT, R_TAU_F, R_LAW,
                                     R_LAW_REF, R_PITCH_H, R_CONDITIONING, R_CELL, R_DESIGN_NORMAL,
                                     V_MASS, V_RESIST, V_SPEED0, V_TD_RATIO, V_TD_DECAY, V_TD_FREQ,
                                     V_BGROWTH, X_RADIUS, X_NOMINAL, X_INERTIA, X_B0, X_LOAD,
                                     X_OFFSET, X_PITCH, X_DELAY, X_LAG, X_MEAN, X_TMAX, E_KIND,
                                     E_DEC, E_ACC, E_TAU_UP, E_TAU_DOWN, E_BIAS, T_START, T_END,
                                     T_LEVEL, T_CONTAM, S_TIME, S_MASS, S_NORMAL, S_LEVEL,
                                     S_SLIPREF, S_CTRL_LEVEL, CLEAN_RAIL, M_STOPPED, M_TIME,
                                     M_DISTANCE, M_WORK, M_CONTACT, M_RESIST, M_VISCOUS, M_DISTURB,
                                     M_RANDOM, M_KE0, M_KE1, M_MASS_E, M_EMAX, M_ERMS, M_END,
                                     M_STEPS, M_STATUS, Q_PEAK, Q_MAE, Q_LOCKS, Q_WORK, Q_CONTACT,
                                     Q_MU, Q_LEVEL, Q_RMS, Q_SLIDE_T, X_SLIDE, X_SLIDE_RATIO,
                                     X_ACT_KIND, X_DUMP_FAULT, X_SENSOR_FAULT)
from railslip.vehicle.plant import vehicle_plant_step

# The generated dispatchers; None until compiled (see railslip.dispatch).
adhesion_step = adhesion_steady = adhesion_limit = controller_step = None

KERNELS = ("_segment_vs", "_vehicle_sense", "vehicle_initial_state", "vehicle_advance",
           "vehicle_state_metrics")
"""Functions compiled as single-threaded kernels."""
PARALLEL_KERNELS = ()


def _kernels():
    """This module compiled for the components registered now."""
    from railslip.dispatch import compiled

    return compiled(template=sys.modules["railslip.vehicle.stepping"])


# ---------------------------------------------------------------- state layouts
VSTATE = Layout(("k", "speed", "distance", "brake_work", "contact_work", "resistance_work",
                 "viscous_work", "disturbance_work", "random_work", "estimator_max_error",
                 "estimator_error_sq", "mass_change_energy", "previous_mass", "stopped",
                 "status", "end_time", "previous_deceleration", "previous_acceleration",
                 "segment", "filter_state", "done", "initial_kinetic_energy",
                 # the next sample (what the WSP sees now)
                 "time", "mass", "slip_ref", "controller_rail_level", "speed_estimate",
                 "acceleration_estimate", "speed_estimate_error",
                 # the last sample advanced
                 "running_resistance"), "vehicle stepper state")
"""The vehicle's entries of a run's state (SI units)."""
ASTATE = Layout(("wheel_speed", "adhesion_state", "lag_state", "locked", "track_pointer",
                 # the next sample (what the WSP sees now)
                 "normal_force", "rail_level", "viscous", "contaminated", "cell",
                 "measured_wheel_speed",
                 # the last sample advanced
                 "brake_torque", "brake_command", "slip_ratio", "adhesion_force",
                 "adhesion_coefficient", "conditioning",
                 # sums over the run
                 "peak_slip_ratio", "slip_error_integral", "wheel_lock_events", "brake_work",
                 "contact_work", "adhesion_coefficient_integral", "rail_level_integral",
                 "slip_square_integral", "slide_time"),
                "axle stepper state")
"""Each axle's entries of a run's state (one row per axle; SI units)."""
(K_K, K_V, K_DIST, K_WB, K_WC, K_WR, K_WV, K_WD, K_WRAND, K_EMAX, K_ESQ, K_MASS_E, K_MASS_PREV,
 K_STOPPED, K_STATUS, K_TEND, K_DECEL_PREV, K_ACCEL_PREV, K_SEG, K_FILT, K_DONE, K_KE0,
 K_TIME, K_MASS, K_SLIPREF, K_CTRL_LEVEL, K_VEST, K_ACCEL, K_VERR, K_FRES) = range(VSTATE.size)
(J_W, J_Z, J_LAG, J_LOCKED, J_PTR, J_NORMAL, J_LEVEL, J_VISC, J_CONTAM, J_CELL, J_WM,
 J_TORQUE, J_COMMAND, J_LAMBDA, J_FADH, J_MU, J_COND, J_PEAK, J_SLIPERR, J_LOCKS, J_WB, J_WC,
 J_MU_INT, J_LEVEL_INT, J_SLIP_SQ, J_SLIDE_T) = range(ASTATE.size)
N_VSTATE = VSTATE.size
N_ASTATE = ASTATE.size


def _segment_vs(schedule, t, current):
    i = current
    while i + 1 < schedule.shape[0] and schedule[i + 1, S_TIME] <= t + 1e-12:
        i += 1
    return i


def _vehicle_sense(run_p, veh_p, axle_p, track, schedule, wheel_noise, speed_noise,
                   accel_noise, est_p, xv, xa, n_cells):
    """Steps 1-3 of the engine's sample ``xv[K_K]``: schedule, loads, rail levels,
    wheel-speed sensors, reference-speed estimator and acceleration filter."""
    n = axle_p.shape[0]
    k = int(xv[K_K])
    dt = run_p[R_DT]
    t = k * dt
    conditioning = run_p[R_CONDITIONING] > 0.0
    cell = run_p[R_CELL]
    mass0 = veh_p[V_MASS]
    mass_ref = schedule[0, S_MASS]
    normal_ref = schedule[0, S_NORMAL]
    seg = _segment_vs(schedule, t, int(xv[K_SEG]))
    xv[K_SEG] = seg
    v = xv[K_V]
    mass = mass0 * schedule[seg, S_MASS] / mass_ref
    if k > 0 and mass != xv[K_MASS_PREV]:  # a mass event at speed v changes the kinetic energy
        xv[K_MASS_E] += 0.5 * (mass - xv[K_MASS_PREV]) * v * v
    xv[K_MASS_PREV] = mass
    load_factor = schedule[seg, S_NORMAL] / normal_ref
    sched_level = schedule[seg, S_LEVEL]
    xv[K_TIME] = t
    xv[K_MASS] = mass
    xv[K_SLIPREF] = schedule[seg, S_SLIPREF]
    xv[K_CTRL_LEVEL] = schedule[seg, S_CTRL_LEVEL]
    growth = np.exp(veh_p[V_BGROWTH] * t)
    law_factor = speed_law_factor(int(run_p[R_LAW]), run_p[R_LAW_REF], v)
    decel_prev = xv[K_DECEL_PREV]
    distance = xv[K_DIST]

    # 1-2. loads and the rail level each axle sees
    for i in range(n):
        xa[i, J_VISC] = axle_p[i, X_B0] * growth
        nf = axle_p[i, X_LOAD] * load_factor + axle_p[i, X_PITCH] * mass * decel_prev \
            * run_p[R_PITCH_H]
        xa[i, J_NORMAL] = nf if nf > 0.0 else 0.0
        pos = distance - axle_p[i, X_OFFSET]
        p = int(xa[i, J_PTR])
        while p < track.shape[0] and track[p, T_END] <= pos:
            p += 1
        xa[i, J_PTR] = p
        lev = sched_level
        xa[i, J_CONTAM] = 0.0
        if p < track.shape[0] and track[p, T_START] <= pos:
            lev = track[p, T_LEVEL]
            xa[i, J_CONTAM] = 1.0 if track[p, T_CONTAM] > 0.0 else 0.0
        xa[i, J_LEVEL] = lev * law_factor
        c = int(np.floor(pos / cell)) if conditioning and pos >= 0.0 else -1
        xa[i, J_CELL] = c if c < n_cells else -1

    # 3. sensors and the reference-speed estimator
    est_kind = int(est_p[E_KIND])
    v_fast = 0.0
    for i in range(n):
        w_m = xa[i, J_W] + (wheel_noise[i, k] if wheel_noise.shape[1] > 0 else 0.0)
        xa[i, J_WM] = w_m
        lin = axle_p[i, X_NOMINAL] * w_m
        if i == 0 or lin > v_fast:
            v_fast = lin
    v_est = xv[K_VEST]
    if est_kind == 0:
        v_est = v + (speed_noise[k] if speed_noise.size > 0 else 0.0)
    elif k == 0:
        v_est = v_fast
    elif est_kind == 1:
        lo = v_est - est_p[E_DEC] * dt
        hi = v_est + est_p[E_ACC] * dt
        v_est = v_fast if v_fast > lo else lo
        if v_est > hi:
            v_est = hi
    else:
        a_meas = xv[K_ACCEL_PREV] + est_p[E_BIAS] + (accel_noise[k] if accel_noise.size > 0
                                                     else 0.0)
        v_pred = v_est + a_meas * dt
        tau = est_p[E_TAU_UP] if v_fast > v_pred else est_p[E_TAU_DOWN]
        v_est = v_pred + -np.expm1(-dt / tau) * (v_fast - v_pred)
    xv[K_VEST] = v_est
    if k == 0:
        xv[K_FILT] = v_est
    tau_f = run_p[R_TAU_F]
    if tau_f > 0.0:
        one = np.empty(1)
        one[0] = xv[K_FILT]
        xv[K_ACCEL] = acceleration_filter(one, v_est, tau_f, dt)
        xv[K_FILT] = one[0]
    else:
        xv[K_ACCEL] = xv[K_ACCEL_PREV]
    err = v_est - v
    xv[K_VERR] = err
    if abs(err) > xv[K_EMAX]:
        xv[K_EMAX] = abs(err)
    xv[K_ESQ] += dt * err * err


def vehicle_initial_state(run_p, veh_p, axle_p, track, schedule, wheel_noise, speed_noise,
                          accel_noise, est_p, xv, xa, act_buffer, deposit):
    """Fill the state arrays with the run at t = 0 and the first sample's measurement."""
    n = axle_p.shape[0]
    xv[:] = 0.0
    xa[:, :] = 0.0
    act_buffer[:, :] = 0.0
    deposit[:, :] = 0.0
    v = veh_p[V_SPEED0]
    xv[K_V] = v
    xv[K_VEST] = v
    xv[K_MASS_PREV] = veh_p[V_MASS]
    ke0 = 0.5 * veh_p[V_MASS] * v * v
    for i in range(n):
        xa[i, J_W] = v / axle_p[i, X_RADIUS]
    for i in range(n):
        ke0 += 0.5 * axle_p[i, X_INERTIA] * xa[i, J_W] * xa[i, J_W]
    xv[K_KE0] = ke0
    _vehicle_sense(run_p, veh_p, axle_p, track, schedule, wheel_noise, speed_noise, accel_noise,
                   est_p, xv, xa, deposit.shape[1])


def vehicle_advance(run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise, wheel_noise,
                    speed_noise, accel_noise, est_p, xv, xa, act_buffer, deposit, commands, n_max):
    """Advance one vehicle run by up to ``n_max`` samples with per-axle commands held.

    The inputs are :func:`railslip.vehicle.engine.run_vehicle`'s (from
    :func:`railslip.vehicle.simulation.vehicle_inputs`, without the controller's),
    then the state (``xv`` :data:`VSTATE`, ``xa`` ``(n, ASTATE)``), the dead-time
    buffers ``(n, max delay + 1)``, the rail cells' deposits ``(n, cells)`` and the
    torque commands ``(n,)`` [N m]. Stops early when the run ends (stop speed,
    non-finite state or ``max_time``; ``xv[K_DONE]`` becomes 1). Returns the
    number of samples advanced.
    """
    if xv[K_DONE] != 0.0:
        return 0
    n = axle_p.shape[0]
    dt = run_p[R_DT]
    v_stop = run_p[R_VSTOP]
    lock_threshold = run_p[R_LOCK]
    noise_dt = run_p[R_NOISE_DT]
    conditioning = run_p[R_CONDITIONING] > 0.0
    cell = run_p[R_CELL]
    n_steps = int(np.ceil(run_p[R_TMAX] / dt - 1e-9))
    radius = np.empty(n)
    inertia = np.empty(n)
    viscous = np.empty(n)
    normal = np.empty(n)
    w = np.empty(n)
    torque = np.empty(n)
    t_dist = np.empty(n)
    f_rand = np.zeros(n)
    mu_star = np.empty(n)
    dmu = np.empty(n)
    dz = np.empty(n)
    z = np.empty(n)
    lam = np.empty(n)
    w_new = np.empty(n)
    dsig = np.empty(n)
    f_adh = np.empty(n)
    z_eval = np.zeros(n)
    locked_work = np.zeros(n, dtype=np.bool_)
    one = np.empty(1)
    for i in range(n):
        radius[i] = axle_p[i, X_RADIUS]
        inertia[i] = axle_p[i, X_INERTIA]
    done = 0
    for _ in range(n_max):
        k = int(xv[K_K])
        t = k * dt
        v = xv[K_V]
        mass = xv[K_MASS]
        lam_ref = xv[K_SLIPREF]
        for i in range(n):
            viscous[i] = xa[i, J_VISC]
            normal[i] = xa[i, J_NORMAL]
            w[i] = xa[i, J_W]
            z[i] = xa[i, J_Z]

        # 4. per axle: the command from outside, the actuator
        for i in range(n):
            d = int(axle_p[i, X_DELAY])
            one[0] = xa[i, J_LAG]
            torque[i] = actuator_step(act_buffer[i, :d + 1], k, one, commands[i],
                                      axle_p[i, X_TMAX], axle_p[i, X_LAG], axle_p[i, X_MEAN])
            xa[i, J_LAG] = one[0]
            t_dist[i] = disturbance_torque(veh_p[V_TD_RATIO], veh_p[V_TD_DECAY],
                                           veh_p[V_TD_FREQ], t, torque[i])

        # 5. adhesion per axle and the coupled plant step
        j = int(t / noise_dt + 1e-9)
        for i in range(n):
            level = xa[i, J_LEVEL]
            f_rand[i] = (noise[i, j] * normal[i] / axle_p[i, X_LOAD]
                         if j < noise.shape[1] and axle_p[i, X_LOAD] > 0.0 else 0.0)
            wheel_linear = radius[i] * w[i]
            sigma = v - wheel_linear
            z_n, mu_star[i], dmu[i], dz[i] = adhesion_step(adh_kind, adh_p, z[i], sigma,
                                                           wheel_linear, v, normal[i], level, dt)
            z_eval[i] = z[i]
            if conditioning:
                if xa[i, J_CONTAM] != 0.0:
                    c = int(xa[i, J_CELL])
                    if c >= 0:
                        for jj in range(i):
                            z_eval[i] += deposit[jj, c]
                else:
                    z_eval[i] = CLEAN_RAIL
                _, mu_star[i], dmu[i], _ = adhesion_step(adh_kind, adh_p, z_eval[i], sigma,
                                                         wheel_linear, v, normal[i], level, dt)
            if f_rand[i] != 0.0:  # bounded by the contact's state (R14)
                f_rand[i] = bounded_random_force(f_rand[i], normal[i] * mu_star[i],
                                                 normal[i] * adhesion_limit(
                                                     adh_kind, adh_p, abs(sigma), level))
            z[i] = z_n
            lam[i] = slip_ratio(v, wheel_linear)
        f_res = veh_p[V_RESIST] * v * v
        v_new = vehicle_plant_step(v, w, mass, inertia, radius, viscous, normal, mu_star, dmu,
                                   f_rand, f_res, torque, t_dist, dt, locked_work, w_new, dsig,
                                   f_adh)
        for i in range(n):
            z[i] = z[i] + dz[i] * dsig[i]

        # 6. energies and metrics (as the engine's)
        v_mean = 0.5 * (v + v_new)
        xv[K_WR] += dt * f_res * v_mean
        frac = 1.0
        stopped = False
        if v_new <= v_stop:
            frac = (v - v_stop) / (v - v_new) if v > v_new else 0.0
            stopped = True
        h = frac * dt
        for i in range(n):
            w_mean = 0.5 * (w[i] + w_new[i])
            sig_mean = v_mean - radius[i] * w_mean
            wb = dt * torque[i] * w_mean
            wc = dt * f_adh[i] * sig_mean
            xv[K_WB] += wb
            xv[K_WC] += wc
            xv[K_WRAND] += dt * f_rand[i] * sig_mean
            xv[K_WV] += dt * viscous[i] * w_new[i] * w_mean
            xv[K_WD] += dt * t_dist[i] * w_mean
            xa[i, J_WB] += wb
            c = int(xa[i, J_CELL])
            if conditioning and c >= 0:
                deposit[i, c] += (wc + dt * f_rand[i] * sig_mean) / cell
            xa[i, J_WC] += wc
            xa[i, J_SLIPERR] += h * abs(lam[i] - lam_ref)
            mu_i = f_adh[i] / normal[i] if normal[i] > 0.0 else 0.0
            xa[i, J_MU_INT] += h * mu_i
            xa[i, J_LEVEL_INT] += h * xa[i, J_LEVEL]
            xa[i, J_SLIP_SQ] += h * lam[i] * lam[i]
            if v - radius[i] * w[i] > axle_p[i, X_SLIDE] + axle_p[i, X_SLIDE_RATIO] * v:
                xa[i, J_SLIDE_T] += h
            if lam[i] > xa[i, J_PEAK]:
                xa[i, J_PEAK] = lam[i]
            if xa[i, J_LOCKED] == 0.0 and lam[i] >= lock_threshold:
                xa[i, J_LOCKS] += 1.0
                xa[i, J_LOCKED] = 1.0
            elif xa[i, J_LOCKED] != 0.0 and lam[i] < 0.9 * lock_threshold:
                xa[i, J_LOCKED] = 0.0
            xa[i, J_TORQUE] = torque[i]
            xa[i, J_COMMAND] = commands[i]
            xa[i, J_LAMBDA] = lam[i]
            xa[i, J_FADH] = f_adh[i] + f_rand[i]
            xa[i, J_MU] = mu_i
            xa[i, J_COND] = z_eval[i]
        xv[K_DIST] += h * (v + (v + frac * (v_new - v))) * 0.5
        accel_true = (v_new - v) / dt
        xv[K_ACCEL_PREV] = accel_true
        xv[K_DECEL_PREV] = -accel_true
        xv[K_FRES] = f_res
        xv[K_V] = v_new
        finite = np.isfinite(v_new)
        for i in range(n):
            xa[i, J_W] = w_new[i]
            xa[i, J_Z] = z[i]
            finite = finite and np.isfinite(w_new[i]) and np.isfinite(z[i]) \
                and np.isfinite(mu_star[i]) and np.isfinite(commands[i])
        xv[K_TEND] = t + h
        xv[K_K] = k + 1
        done += 1
        if not finite:
            xv[K_STATUS] = STATUS_NONFINITE
            xv[K_DONE] = 1.0
            break
        if stopped:
            xv[K_STOPPED] = 1.0
            xv[K_DONE] = 1.0
            break
        if k + 1 >= n_steps:
            xv[K_STATUS] = STATUS_TIMEOUT
            xv[K_DONE] = 1.0
            break
        _vehicle_sense(run_p, veh_p, axle_p, track, schedule, wheel_noise, speed_noise,
                       accel_noise, est_p, xv, xa, deposit.shape[1])
    return done


def vehicle_state_metrics(run_p, axle_p, xv, xa, metrics, axle_metrics):
    """The metric vectors (:data:`~railslip.vehicle.layouts.VMETRICS`, one row of
    :data:`~railslip.vehicle.layouts.AXLE_METRICS` per axle) from a run's state."""
    n = axle_p.shape[0]
    stopped = xv[K_STOPPED] != 0.0
    t_end = xv[K_TEND]
    v = xv[K_V]
    ke1 = 0.5 * xv[K_MASS_PREV] * v * v
    for i in range(n):
        ke1 += 0.5 * axle_p[i, X_INERTIA] * xa[i, J_W] * xa[i, J_W]
    metrics[M_STOPPED] = 1.0 if stopped else 0.0
    metrics[M_TIME] = t_end if stopped else np.nan
    metrics[M_DISTANCE] = xv[K_DIST] if stopped else np.nan
    metrics[M_WORK] = xv[K_WB]
    metrics[M_CONTACT] = xv[K_WC]
    metrics[M_RESIST] = xv[K_WR]
    metrics[M_VISCOUS] = xv[K_WV]
    metrics[M_DISTURB] = xv[K_WD]
    metrics[M_RANDOM] = xv[K_WRAND]
    metrics[M_KE0] = xv[K_KE0]
    metrics[M_KE1] = ke1
    metrics[M_MASS_E] = xv[K_MASS_E]
    metrics[M_EMAX] = xv[K_EMAX]
    # samples whose estimate was taken: those advanced, or one more while running
    k_est = xv[K_K] if xv[K_DONE] != 0.0 else xv[K_K] + 1.0
    metrics[M_ERMS] = np.sqrt(xv[K_ESQ] / (k_est * run_p[R_DT]))
    metrics[M_END] = t_end
    metrics[M_STEPS] = xv[K_K]
    status = xv[K_STATUS] if xv[K_DONE] != 0.0 else STATUS_OK
    if xv[K_DONE] != 0.0 and not stopped and status == STATUS_OK:
        status = STATUS_TIMEOUT
    metrics[M_STATUS] = status
    for i in range(n):
        axle_metrics[i, Q_PEAK] = xa[i, J_PEAK]
        axle_metrics[i, Q_LOCKS] = xa[i, J_LOCKS]
        axle_metrics[i, Q_WORK] = xa[i, J_WB]
        axle_metrics[i, Q_CONTACT] = xa[i, J_WC]
        axle_metrics[i, Q_MAE] = xa[i, J_SLIPERR]
        axle_metrics[i, Q_MU] = xa[i, J_MU_INT]
        axle_metrics[i, Q_LEVEL] = xa[i, J_LEVEL_INT]
        axle_metrics[i, Q_SLIDE_T] = xa[i, J_SLIDE_T]
        axle_metrics[i, Q_RMS] = xa[i, J_SLIP_SQ]
        if t_end > 0.0:
            axle_metrics[i, Q_MAE] /= t_end
            axle_metrics[i, Q_MU] /= t_end
            axle_metrics[i, Q_LEVEL] /= t_end
            axle_metrics[i, Q_RMS] = np.sqrt(axle_metrics[i, Q_RMS] / t_end)


# ---------------------------------------------------------------- one run
def _refuse_channels(axle_p, controller):
    """The stepping runs the EP actuator under torque commands: no pneumatic cylinder,
    no valve-driving controller, no injected fault (simulate_vehicle runs those)."""
    if getattr(controller, "drives_valves", False):
        raise ValueError(f"controller: {controller.name!r} drives valves, which needs the "
                         f"engine's WSP channel (watchdog); use simulate_vehicle")
    for i in range(axle_p.shape[0]):
        if axle_p[i, X_ACT_KIND] > 0.5:
            raise ValueError(f"vehicle.actuator: the stepping API runs the EP actuator only; "
                             f"axle {i + 1} is pneumatic (use simulate_vehicle)")
        if axle_p[i, X_DUMP_FAULT] > 0.5 or axle_p[i, X_SENSOR_FAULT] > 0.5:
            raise ValueError(f"faults: the stepping API runs no faults; axle {i + 1} has one "
                             f"(use simulate_vehicle)")


class VehicleStepper:
    """One braking run of a vehicle scenario, advanced by per-axle commands from outside.

    Parameters
    ----------
    scenario : VehicleScenario
        What to simulate; its controller only sets the reference slips (the
        ``slip_ref`` the WSP is given) and the controllers' design data, the
        commands come from :meth:`step`.

    Examples
    --------
    >>> st = VehicleStepper(get_vehicle_scenario("paper-vehicle"))
    >>> while not st.done:
    ...     st.step([2000.0] * st.axle_count, samples=10)   # N m per axle, for 10 samples
    >>> st.metrics()["braking_distance_m"]
    """

    def __init__(self, scenario):
        from railslip.vehicle.simulation import vehicle_inputs

        self.scenario = scenario
        inputs, _ = vehicle_inputs(scenario, record=False)
        _refuse_channels(inputs[2], scenario.base.controller)
        (self.run_p, self.veh_p, self.axle_p, self.track, self.schedule, self.adh_kind,
         self.adh_p, self.noise, self.wheel_noise, self.speed_noise, self.accel_noise,
         self.est_p, *_) = inputs
        self.axle_count = int(self.axle_p.shape[0])
        self.dt = float(self.run_p[R_DT])
        self.max_torque = self.axle_p[:, X_TMAX].copy()
        self.nominal_radius = self.axle_p[:, X_NOMINAL].copy()
        self.xv = np.zeros(N_VSTATE)
        self.xa = np.zeros((self.axle_count, N_ASTATE))
        self.act_buffer = np.zeros((self.axle_count, int(self.axle_p[:, X_DELAY].max()) + 1))
        # the rail cells of a model conditioned by the track, as the engine sizes them
        n_cells = (int(self.veh_p[V_SPEED0] * self.run_p[R_TMAX] / self.run_p[R_CELL]) + 2
                   if self.run_p[R_CONDITIONING] > 0.0 else 0)
        self.deposit = np.zeros((self.axle_count, n_cells))
        self._commands = np.zeros(self.axle_count)
        self.reset()

    def reset(self):
        """Back to t = 0 (the same noise: the scenario's seed)."""
        _kernels().vehicle_initial_state(self.run_p, self.veh_p, self.axle_p, self.track,
                                         self.schedule, self.wheel_noise, self.speed_noise,
                                         self.accel_noise, self.est_p, self.xv, self.xa,
                                         self.act_buffer, self.deposit)

    def step(self, commands, samples=1):
        """Advance by ``samples`` samples with the axles' ``commands`` [N m] held.

        ``commands`` is one torque per axle (leading first) or one for all.
        Returns the number of samples advanced (fewer when the run ends).
        """
        c = np.asarray(commands, dtype=float)
        if c.ndim == 0:
            self._commands[:] = c
        elif c.shape == (self.axle_count,):
            self._commands[:] = c
        else:
            raise ValueError(f"commands: one per axle ({self.axle_count}) or one for all, got "
                             f"shape {c.shape}")
        return _kernels().vehicle_advance(
            self.run_p, self.veh_p, self.axle_p, self.track, self.schedule, self.adh_kind,
            self.adh_p, self.noise, self.wheel_noise, self.speed_noise, self.accel_noise,
            self.est_p, self.xv, self.xa, self.act_buffer, self.deposit, self._commands,
            int(samples))

    @property
    def done(self):
        """Whether the run has ended (stop speed reached, non-finite state or max_time)."""
        return self.xv[K_DONE] != 0.0

    @property
    def time(self):
        """Time of the next sample [s] (the end time once done)."""
        return float(self.xv[K_TEND]) if self.done else float(self.xv[K_TIME])

    def __getitem__(self, name):
        """A vehicle state entry (:data:`VSTATE`) as a float, or an axle entry
        (:data:`ASTATE`) as an array over the axles."""
        if name in VSTATE:
            return float(self.xv[VSTATE.index(name)])
        return self.xa[:, ASTATE.index(name)].copy()

    def state(self):
        """The state as a dict: vehicle entries as floats, axle entries as lists."""
        out = dict(zip(VSTATE, self.xv.tolist()))
        out.update({name: self.xa[:, j].tolist() for j, name in enumerate(ASTATE)})
        return out

    def measurement(self):
        """What the WSP sees now (before it decides the next commands): a dict of
        ``speed_estimate`` [m/s], ``measured_wheel_speed`` (per axle) [rad/s],
        ``acceleration_estimate`` [m/s^2], ``slip_ref`` and ``controller_rail_level``."""
        return {"speed_estimate": float(self.xv[K_VEST]),
                "measured_wheel_speed": self.xa[:, J_WM].copy(),
                "acceleration_estimate": float(self.xv[K_ACCEL]),
                "slip_ref": float(self.xv[K_SLIPREF]),
                "controller_rail_level": float(self.xv[K_CTRL_LEVEL])}

    def raw_metrics(self):
        """The metric arrays ``(VMETRICS,)`` and ``(axles, AXLE_METRICS)`` of the run so far."""
        from railslip.vehicle.layouts import AXLE_METRICS, VMETRICS

        metrics = np.zeros(VMETRICS.size)
        axle_metrics = np.zeros((self.axle_count, AXLE_METRICS.size))
        _kernels().vehicle_state_metrics(self.run_p, self.axle_p, self.xv, self.xa, metrics,
                                         axle_metrics)
        return metrics, axle_metrics

    def result(self):
        """The run so far as a :class:`~railslip.vehicle.simulation.VehicleResult`
        (metrics as :func:`~railslip.vehicle.simulate_vehicle` gives them; no series)."""
        from railslip.vehicle.layouts import AXLE_CHANNELS, VCHANNELS
        from railslip.vehicle.simulation import VehicleResult

        metrics, axle_metrics = self.raw_metrics()
        data = np.zeros((0, VCHANNELS.size + self.axle_count * AXLE_CHANNELS.size))
        return VehicleResult.from_kernel(self.scenario, data, metrics, axle_metrics)

    def metrics(self):
        """The vehicle's metrics so far (as :attr:`VehicleResult.metrics`)."""
        return self.result().metrics

    def axle_metrics(self):
        """Per-axle metrics so far (as :attr:`VehicleResult.axle_metrics`)."""
        return self.result().axle_metrics


# ---------------------------------------------------------------- the axles' controllers
class VehicleControllerStepper:
    """Each axle's instance of a registered controller, run on measured values.

    The engine's step 4 without the actuator: per axle, the design model (if the
    controller reads one) on the measured slip from the speed estimate, then the
    controller's own compiled step with that axle's parameters (designed for its
    share of the vehicle, as :func:`~railslip.vehicle.simulation.vehicle_inputs`
    packs them) and state.

    Parameters
    ----------
    scenario : VehicleScenario
        Gives the controller (``scenario.base.controller``), its design model and
        the axles' nominal radii and torque limits.
    dt : float, optional
        Controller sample [s]; default the scenario's ``dt``.
    """

    def __init__(self, scenario, dt=None):
        from railslip.vehicle.simulation import vehicle_inputs

        inputs, _ = vehicle_inputs(scenario, record=False)
        run_p, _, axle_p = inputs[0], inputs[1], inputs[2]
        ctrl = scenario.base.controller
        self.scenario = scenario
        self.p = inputs[13]
        self.step_fn = type(ctrl).step
        design = ctrl.design_model if ctrl.uses_design_mu else None
        self.design_step = type(design).step if design is not None else None
        self.design_p = inputs[15]
        self.design_normal = float(run_p[R_DESIGN_NORMAL])
        self.dt = float(run_p[R_DT] if dt is None else dt)
        self.nominal_radius = axle_p[:, X_NOMINAL].copy()
        self.max_torque = axle_p[:, X_TMAX].copy()
        self.axle_count = int(axle_p.shape[0])
        self.reset()

    def reset(self):
        """Controller states and design-model states back to zero (a new run)."""
        self.state = np.zeros((self.axle_count, CONTROLLER_STATE_SLOTS))
        self.design_z = np.zeros(self.axle_count)

    def command(self, speed_estimate, wheel_speeds, acceleration, slip_ref, rail_level):
        """One controller sample per axle; returns the torque commands [N m].

        ``speed_estimate`` [m/s] and ``acceleration`` [m/s^2] are the estimator's and
        the filter's, ``wheel_speeds`` [rad/s] the measured wheel speeds (per axle).
        """
        v = float(speed_estimate)
        accel = float(acceleration)
        slip_ref = float(slip_ref)
        level = float(rail_level)
        out = np.empty(self.axle_count)
        for i in range(self.axle_count):
            w_m = float(wheel_speeds[i])
            design_mu = np.nan
            if self.design_step is not None:
                wl_m = self.nominal_radius[i] * w_m
                self.design_z[i], design_mu, _, _ = self.design_step(
                    self.design_p, self.design_z[i], v - wl_m, wl_m, v, self.design_normal,
                    level, self.dt)
            u, _, _ = self.step_fn(self.p[i], self.state[i], design_mu, self.dt, v, w_m, accel,
                                   slip_ref, level, self.nominal_radius[i], self.max_torque[i])
            out[i] = u
        return out

    def drive(self, stepper):
        """Run ``stepper`` (a :class:`VehicleStepper`) to its end under these controllers,
        one sample at a time (the engine's closed loop); returns the stepper."""
        while not stepper.done:
            m = stepper.measurement()
            stepper.step(self.command(m["speed_estimate"], m["measured_wheel_speed"],
                                      m["acceleration_estimate"], m["slip_ref"],
                                      m["controller_rail_level"]))
        return stepper


__all__ = ["ASTATE", "VSTATE", "VehicleControllerStepper", "VehicleStepper"]
