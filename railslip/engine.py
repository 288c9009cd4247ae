"""The simulation loop, written once: any controller against any plant and adhesion model.

A fixed-step sampled loop. At each sample ``t_k = k dt``:

1. the scenario's schedule gives mass, normal force, rail level and reference slip;
2. the sensors give the controller ``v``, ``w`` and the filtered acceleration;
3. the controller returns a torque command; the actuator delays, lags and clips it;
4. the adhesion model and the quarter model advance over ``[t_k, t_k + dt]``
   (:func:`railslip.plant.plant_step`), with the random adhesion force held at its
   own fixed rate, independent of ``dt``, and bounded by the contact's state
   (:func:`railslip.plant.bounded_random_force`; docs/reconstruction.md R14);
5. metrics accumulate; the state is recorded every ``record_every`` samples.

The run stops when the vehicle speed falls to the stop speed (the crossing is
interpolated within the step) or at ``max_time``. :func:`run_kernel` is compiled
with numba; :mod:`railslip.simulation` prepares its inputs from a
:class:`railslip.scenario.Scenario`, and the batch engine calls the same kernel.
"""
import numpy as np

from ._numba import kernel
from .actuator import actuator_step
from .adhesion.kernels import adhesion_limit, adhesion_step
from .controllers.asmc import ASMC, THETA_MASS
from .controllers.base import STATE_SIZE
from .controllers.kernels import controller_step
from .measurement import acceleration_filter
from .observer import observer_step
from .plant import bounded_random_force, disturbance_torque, plant_step, viscous_coefficient
from .slip import slip_ratio

# ---------------------------------------------------------------- layouts
# plant parameters
P_RADIUS, P_INERTIA, P_B0, P_BGROWTH, P_RESIST, P_TD_RATIO, P_TD_DECAY, P_TD_FREQ, \
    P_SPEED0 = range(9)
# schedule columns
S_TIME, S_MASS, S_NORMAL, S_LEVEL, S_SLIPREF, S_CTRL_LEVEL = range(6)
# run parameters
R_DT, R_TMAX, R_VSTOP, R_RECORD_EVERY, R_LOCK, R_NOISE_DT, R_TAU_F, R_TAU_OBS = range(8)
# actuator parameters
A_DELAY, A_LAG, A_MEAN, A_TMAX = range(4)

METRICS = ("stopped", "braking_time_s", "braking_distance_m", "braking_energy_N2m2s",
           "brake_work_J", "slip_mae", "peak_slip_ratio", "wheel_lock_events", "end_time_s",
           "steps", "status")
"""Names of the metric vector :func:`run_kernel` returns, in order."""
N_METRICS = len(METRICS)
STATUS_OK, STATUS_NONFINITE, STATUS_TIMEOUT = 0, 1, 2

CHANNELS = ("time_s", "speed_m_s", "wheel_speed_rad_s", "slip_ratio", "slip_ratio_ref",
            "brake_torque_Nm", "brake_command_Nm", "adhesion_force_N",
            "adhesion_coefficient", "random_force_N", "running_resistance_N",
            "disturbance_torque_Nm", "mass_kg", "normal_force_N", "rail_level",
            "distance_m", "sliding_variable", "adhesion_torque_estimate_Nm",
            "theta_mass", "theta_viscous", "acceleration_estimate_m_s2", "viscous_Nms",
            "adhesion_coefficient_estimate", "mass_estimate_kg")
"""Names of the recorded channels, in order (SI units as the suffix says).

``mass_estimate_kg`` is the ASMC's adaptive estimate ``1 / (1/M_n + theta_hat_1)``
(0 for controllers without one)."""
N_CHANNELS = len(CHANNELS)


@kernel
def _segment(schedule, t, current):
    """Index of the schedule row in force at time ``t`` (rows sorted by start time)."""
    i = current
    while i + 1 < schedule.shape[0] and schedule[i + 1, S_TIME] <= t + 1e-12:
        i += 1
    return i


@kernel
def run_kernel(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise, wheel_noise,
               act_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p, record, metrics):
    """Simulate one braking run; fill ``metrics`` and ``record``; return rows recorded.

    ``record`` is a preallocated ``(rows, N_CHANNELS)`` array (rows may be 0 for
    metrics only). ``speed_noise`` / ``wheel_noise`` are per-sample sensor noise
    (empty for ideal sensors); ``noise`` is the random adhesion force [N] held for
    ``run_p[R_NOISE_DT]`` seconds per value.
    """
    dt = run_p[R_DT]
    t_max = run_p[R_TMAX]
    v_stop = run_p[R_VSTOP]
    rec_every = int(run_p[R_RECORD_EVERY])
    lock_threshold = run_p[R_LOCK]
    noise_dt = run_p[R_NOISE_DT]
    tau_f = run_p[R_TAU_F]
    tau_obs = run_p[R_TAU_OBS]
    radius = plant_p[P_RADIUS]
    inertia = plant_p[P_INERTIA]
    n_delay = int(act_p[A_DELAY])
    lag_f = act_p[A_LAG]
    lag_m = act_p[A_MEAN]
    t_cap = act_p[A_TMAX]

    v = plant_p[P_SPEED0]
    w = v / radius
    z = 0.0
    distance = 0.0
    energy = 0.0
    work = 0.0
    slip_err = 0.0
    peak_slip = 0.0
    locks = 0
    locked = False
    stopped = False
    status = STATUS_OK
    t_end = 0.0

    act_buffer = np.zeros(n_delay + 1)
    act_state = np.zeros(1)
    filt_state = np.zeros(1)
    filt_state[0] = v
    obs_state = np.zeros(1)
    obs_state[0] = -inertia / tau_obs * w
    ctrl_state = np.zeros(STATE_SIZE)
    prev_accel = 0.0
    seg = 0
    rows = 0
    max_rows = record.shape[0]
    n_steps = int(np.ceil(t_max / dt - 1e-9))
    k = 0
    for k in range(n_steps):
        t = k * dt
        seg = _segment(schedule, t, seg)
        mass = schedule[seg, S_MASS]
        normal = schedule[seg, S_NORMAL]
        level = schedule[seg, S_LEVEL]
        lam_ref = schedule[seg, S_SLIPREF]
        ctrl_level = schedule[seg, S_CTRL_LEVEL]
        viscous = viscous_coefficient(plant_p[P_B0], plant_p[P_BGROWTH], t)

        # 2. sensors
        v_m = v + (speed_noise[k] if speed_noise.size > 0 else 0.0)
        w_m = w + (wheel_noise[k] if wheel_noise.size > 0 else 0.0)
        if tau_f > 0.0:
            accel = acceleration_filter(filt_state, v_m, tau_f, dt)
        else:
            accel = prev_accel

        # 3. controller and actuator
        command, s_var, ta_hat = controller_step(ctrl_kind, ctrl_p, ctrl_state, ctrl_adh_kind,
                                                 ctrl_adh_p, dt, v_m, w_m, accel, lam_ref,
                                                 ctrl_level, radius, t_cap)
        torque = actuator_step(act_buffer, k, act_state, command, t_cap, lag_f, lag_m)
        ta_obs = observer_step(obs_state, w_m, torque, inertia, plant_p[P_B0], tau_obs, dt)
        t_dist = disturbance_torque(plant_p[P_TD_RATIO], plant_p[P_TD_DECAY],
                                    plant_p[P_TD_FREQ], t, torque)

        # 4. adhesion and plant
        j = int(t / noise_dt + 1e-9)
        # the random force scales with the normal force (its std is given at t = 0)
        f_rand = noise[j] * normal / schedule[0, S_NORMAL] if j < noise.size else 0.0
        f_res = plant_p[P_RESIST] * v * v
        wheel_linear = radius * w
        sigma = v - wheel_linear
        z_new, mu_star, dmu, dz = adhesion_step(adh_kind, adh_p, z, sigma, wheel_linear, v,
                                                normal, level, dt)
        if f_rand != 0.0:
            f_rand = bounded_random_force(f_rand, normal * mu_star, normal * adhesion_limit(
                adh_kind, adh_p, abs(sigma), level))
        v_new, w_new, dsig, f_adh, f_rand = plant_step(
            v, w, mass, inertia, radius, viscous, normal, mu_star, dmu, f_rand, f_res, torque,
            t_dist, dt)
        z = z_new + dz * dsig
        lam = slip_ratio(v, wheel_linear)

        if rows < max_rows and k % rec_every == 0:
            r_ = record[rows]
            r_[0] = t
            r_[1] = v
            r_[2] = w
            r_[3] = lam
            r_[4] = lam_ref
            r_[5] = torque
            r_[6] = command
            r_[7] = f_adh + f_rand
            r_[8] = f_adh / normal if normal > 0.0 else 0.0
            r_[9] = f_rand
            r_[10] = f_res
            r_[11] = t_dist
            r_[12] = mass
            r_[13] = normal
            r_[14] = level
            r_[15] = distance
            r_[16] = s_var
            r_[17] = ta_hat
            r_[18] = ctrl_state[2]
            r_[19] = ctrl_state[3]
            r_[20] = accel
            r_[21] = viscous
            r_[22] = ta_obs / (normal * radius) if normal > 0.0 else 0.0
            r_[23] = (1.0 / (1.0 / ctrl_p[6] + ctrl_state[THETA_MASS])
                      if ctrl_kind == ASMC else 0.0)
            rows += 1

        # 5. metrics over the step (the last one only up to the stop crossing)
        frac = 1.0
        if v_new <= v_stop:
            frac = (v - v_stop) / (v - v_new) if v > v_new else 0.0
            stopped = True
        h = frac * dt
        distance += h * (v + (v + frac * (v_new - v))) * 0.5
        energy += h * torque * torque
        work += h * torque * 0.5 * (w + (w + frac * (w_new - w)))
        slip_err += h * abs(lam - lam_ref)
        if lam > peak_slip:
            peak_slip = lam
        if not locked and lam >= lock_threshold:
            locks += 1
            locked = True
        elif locked and lam < 0.9 * lock_threshold:
            locked = False
        prev_accel = (v_new - v) / dt
        v = v_new
        w = w_new
        t_end = t + h
        if not (np.isfinite(v) and np.isfinite(w) and np.isfinite(z)):
            status = STATUS_NONFINITE
            break
        if stopped:
            break
    if not stopped and status == STATUS_OK:
        status = STATUS_TIMEOUT
    metrics[0] = 1.0 if stopped else 0.0
    metrics[1] = t_end if stopped else np.nan
    metrics[2] = distance if stopped else np.nan
    metrics[3] = energy
    metrics[4] = work
    metrics[5] = slip_err / t_end if t_end > 0.0 else np.nan
    metrics[6] = peak_slip
    metrics[7] = locks
    metrics[8] = t_end
    metrics[9] = k + 1
    metrics[10] = status
    return rows
