"""The simulation loop, written once: any controller against any plant and adhesion model.

A fixed-step sampled loop. At each sample ``t_k = k dt``:

1. the scenario's schedule gives mass, normal force, rail level and reference slip;
2. the sensors give the controller ``v``, ``w`` and the filtered acceleration;
3. the engine steps the controller's design model on the measured slip; the
   controller returns a torque command; the actuator delays, lags and clips it;
4. the adhesion model and the quarter model advance over ``[t_k, t_k + dt]``
   (:func:`railslip.plant.plant_step`), with the random adhesion force held at its
   own fixed rate, independent of ``dt``, and bounded by the contact's state
   (:func:`railslip.plant.bounded_random_force`; docs/reconstruction.md R14);
5. metrics accumulate; the state is recorded every ``record_every`` samples: the
   channels of :data:`railslip.layouts.CHANNELS`, then the adhesion model's and
   the controller's state slots (stored under the components' own names).

The run stops when the vehicle speed falls to the stop speed (the crossing is
interpolated within the step) or at ``max_time``.

How this module is compiled
---------------------------
The functions here are plain Python. They call dispatchers over the
registered components, ``adhesion_step``, ``adhesion_steady``, ``adhesion_limit``
and ``controller_step``, which :mod:`railslip.dispatch` generates from the
registries: it writes this module's source followed by the generated
dispatchers into one file named after the registries' digest, compiles the
functions listed in :data:`KERNELS` and :data:`PARALLEL_KERNELS` there with
numba (cached), and returns them (:func:`railslip.dispatch.compiled`). A
component registered later, even from a user's own file, gets a new file and
its own cached machine code. All imports here are absolute for that reason.
"""
import numba
import numpy as np

from railslip._numba import kernel, nrt_free_kernel, parallel_kernel  # noqa: F401 (generated module)
from railslip.actuator import actuator_step_at
from railslip.layouts import ACTUATOR, CHANNELS, CONTROLLER_STATE_SLOTS, METRICS, PLANT, \
    RUN, SCHEDULE, STATUS_NONFINITE, STATUS_OK, STATUS_TIMEOUT
from railslip.measurement import acceleration_filter_update
from railslip.observer import observer_update
from railslip.plant import bounded_random_force, disturbance_torque, plant_step, \
    viscous_coefficient
from railslip.slip import slip_ratio

# The generated dispatchers (see the module docstring); None until compiled.
adhesion_step = adhesion_steady = adhesion_limit = controller_step = None

KERNELS = ("run_tabled", "run_kernel", "time_tables", "_one", "batch_serial",
           "steady_array", "steady_peak")
"""Functions compiled as single-threaded kernels."""
PARALLEL_KERNELS = ("batch_parallel",)
"""Functions compiled with numba's parallel ``prange``."""
NRT_FREE_KERNELS = ("_run_loop", "_segment")
"""Functions compiled without reference counting (:func:`railslip._numba.nrt_free_kernel`)."""
INLINE_DISPATCH = True
"""The generated per-step dispatchers are inlined into these loops (railslip.dispatch)."""

# ---------------------------------------------------------------- layouts
# slot indices, generated from railslip.layouts (names written once there)
P_RADIUS = PLANT.index("wheel_radius")
P_INERTIA = PLANT.index("wheel_inertia")
P_B0 = PLANT.index("viscous_friction")
P_BGROWTH = PLANT.index("viscous_growth")
P_RESIST = PLANT.index("running_resistance")
P_TD_RATIO = PLANT.index("disturbance_ratio")
P_TD_DECAY = PLANT.index("disturbance_decay")
P_TD_FREQ = PLANT.index("disturbance_frequency")
P_SPEED0 = PLANT.index("initial_speed")
S_TIME = SCHEDULE.index("time")
S_MASS = SCHEDULE.index("mass")
S_NORMAL = SCHEDULE.index("normal_force")
S_LEVEL = SCHEDULE.index("rail_level")
S_SLIPREF = SCHEDULE.index("slip_ref")
S_CTRL_LEVEL = SCHEDULE.index("controller_rail_level")
R_DT = RUN.index("dt")
R_TMAX = RUN.index("max_time")
R_VSTOP = RUN.index("stop_speed")
R_RECORD_EVERY = RUN.index("record_every")
R_LOCK = RUN.index("lock_threshold")
R_NOISE_DT = RUN.index("random_force_interval")
R_TAU_F = RUN.index("acceleration_time_constant")
R_TAU_OBS = RUN.index("observer_time_constant")
R_DESIGN_NORMAL = RUN.index("design_normal_force")
A_DELAY = ACTUATOR.index("delay_steps")
A_LAG = ACTUATOR.index("lag_factor")
A_MEAN = ACTUATOR.index("lag_mean")
A_TMAX = ACTUATOR.index("max_torque")
M_STOPPED = METRICS.index("stopped")
M_TIME = METRICS.index("braking_time_s")
M_DISTANCE = METRICS.index("braking_distance_m")
M_ENERGY = METRICS.index("braking_energy_N2m2s")
M_WORK = METRICS.index("brake_work_J")
M_SLIP_MAE = METRICS.index("slip_mae")
M_PEAK_SLIP = METRICS.index("peak_slip_ratio")
M_LOCKS = METRICS.index("wheel_lock_events")
M_END = METRICS.index("end_time_s")
M_STEPS = METRICS.index("steps")
M_STATUS = METRICS.index("status")
C_TIME = CHANNELS.index("time_s")
C_SPEED = CHANNELS.index("speed_m_s")
C_WHEEL = CHANNELS.index("wheel_speed_rad_s")
C_SLIP = CHANNELS.index("slip_ratio")
C_SLIPREF = CHANNELS.index("slip_ratio_ref")
C_TORQUE = CHANNELS.index("brake_torque_Nm")
C_COMMAND = CHANNELS.index("brake_command_Nm")
C_FORCE = CHANNELS.index("adhesion_force_N")
C_MU = CHANNELS.index("adhesion_coefficient")
C_RANDOM = CHANNELS.index("random_force_N")
C_RESIST = CHANNELS.index("running_resistance_N")
C_DISTURB = CHANNELS.index("disturbance_torque_Nm")
C_MASS = CHANNELS.index("mass_kg")
C_NORMAL = CHANNELS.index("normal_force_N")
C_LEVEL = CHANNELS.index("rail_level")
C_DISTANCE = CHANNELS.index("distance_m")
C_SLIDING = CHANNELS.index("sliding_variable")
C_TA_HAT = CHANNELS.index("adhesion_torque_estimate_Nm")
C_ACCEL = CHANNELS.index("acceleration_estimate_m_s2")
C_VISCOUS = CHANNELS.index("viscous_Nms")
C_MU_OBS = CHANNELS.index("adhesion_coefficient_estimate")
C_ADH_STATE = CHANNELS.size                 # the adhesion model's state slot
C_CTRL_STATE = CHANNELS.size + 1            # the controller's state slots
N_METRICS = METRICS.size
# columns of the batch's time tables (time_tables)
T_VISCOUS, T_DECAY, T_SINE = 0, 1, 2
N_TABLES = 3


def _segment(schedule, t, current):
    """Index of the schedule row in force at time ``t`` (rows sorted by start time)."""
    i = current
    while i + 1 < schedule.shape[0] and schedule[i + 1, S_TIME] <= t + 1e-12:
        i += 1
    return i


def run_kernel(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise, wheel_noise,
               act_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p, record, metrics):
    """Simulate one braking run; fill ``metrics`` and ``record``; return rows recorded.

    See :func:`run_tabled` (this is it without time tables).
    """
    return run_tabled(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise,
                      wheel_noise, act_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p, record,
                      metrics, np.empty((0, N_TABLES)))


def run_tabled(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise, wheel_noise,
               act_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p, record, metrics, tables):
    """Simulate one braking run; fill ``metrics`` and ``record``; return rows recorded.

    The packed arrays follow :mod:`railslip.layouts`. ``record`` is a preallocated
    ``(rows, RECORD_WIDTH)`` array (rows may be 0 for metrics only).
    ``ctrl_adh_kind`` is the design model's kind (-1: none). ``speed_noise`` / ``wheel_noise`` are per-sample sensor noise
    (empty for ideal sensors); ``noise`` is the random adhesion force [N] held for
    ``run_p[R_NOISE_DT]`` seconds per value. ``tables`` (:func:`time_tables`) holds
    B(t), exp(-p t) and sin(2 pi f t) of the first ``tables.shape[0]`` samples, the
    same for every run of a batch; the values are those computed here otherwise,
    bit for bit.
    """
    n_delay = int(act_p[A_DELAY])
    return _run_loop(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise,
                     wheel_noise, act_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p, record,
                     metrics, tables, np.zeros(n_delay + 1), np.zeros(1), np.zeros(1),
                     np.zeros(1), np.zeros(CONTROLLER_STATE_SLOTS))


def _run_loop(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise, wheel_noise,
              act_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p, record, metrics, tables,
              act_buffer, act_state, filt_state, obs_state, ctrl_state):
    """The loop of :func:`run_tabled`, over work arrays its caller allocates (zeroed).

    Kept apart so that no array the loop touches is allocated in it: numba then
    emits no reference-count operation in the loop for the arrays the inlined
    steps receive (each is an atomic instruction; docs/performance.md).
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

    filt_state[0] = v
    obs_state[0] = -inertia / tau_obs * w
    design_normal = run_p[R_DESIGN_NORMAL]
    design_z = 0.0
    prev_accel = 0.0
    seg = 0
    rows = 0
    max_rows = record.shape[0]
    n_steps = int(np.ceil(t_max / dt - 1e-9))
    n_tabled = tables.shape[0]
    # loop invariants, computed once by the expressions the steps would use
    filtered = tau_f > 0.0  # else the true acceleration of the previous step (prev_accel)
    filt_gain = -np.expm1(-dt / tau_f) if filtered else 0.0
    obs_direct = inertia / tau_obs
    obs_input = plant_p[P_B0] - inertia / tau_obs
    obs_gain = -np.expm1(-dt / tau_obs)
    act_size = act_buffer.size
    slot = 0  # k % act_size, kept as a counter (no integer division per step)
    k = 0
    for k in range(n_steps):
        t = k * dt
        seg = _segment(schedule, t, seg)
        mass = schedule[seg, S_MASS]
        normal = schedule[seg, S_NORMAL]
        level = schedule[seg, S_LEVEL]
        lam_ref = schedule[seg, S_SLIPREF]
        ctrl_level = schedule[seg, S_CTRL_LEVEL]
        tabled = k < n_tabled
        if tabled:
            viscous = tables[k, T_VISCOUS]
        else:
            viscous = viscous_coefficient(plant_p[P_B0], plant_p[P_BGROWTH], t)

        # 2. sensors
        v_m = v + (speed_noise[k] if speed_noise.size > 0 else 0.0)
        w_m = w + (wheel_noise[k] if wheel_noise.size > 0 else 0.0)
        if filtered:
            accel = acceleration_filter_update(filt_state, v_m, tau_f, filt_gain)
        else:
            accel = prev_accel

        # 3. the design model on the measured slip, the controller and the actuator
        if ctrl_adh_kind >= 0:
            wl_m = radius * w_m
            design_z, design_mu, _, _ = adhesion_step(ctrl_adh_kind, ctrl_adh_p, design_z,
                                                      v_m - wl_m, wl_m, v_m, design_normal,
                                                      ctrl_level, dt)
        else:
            design_mu = np.nan
        command, s_var, ta_hat = controller_step(ctrl_kind, ctrl_p, ctrl_state, design_mu, dt,
                                                 v_m, w_m, accel, lam_ref, ctrl_level, radius,
                                                 t_cap)
        next_slot = slot + 1 if slot + 1 < act_size else 0  # (k + 1) % act_size
        torque = actuator_step_at(act_buffer, slot, next_slot, act_state, command, t_cap,
                                  lag_f, lag_m)
        slot = next_slot
        ta_obs = observer_update(obs_state, w_m, torque, obs_direct, obs_input, obs_gain)
        if tabled:  # disturbance_torque's product, in its order
            t_dist = plant_p[P_TD_RATIO] * torque * tables[k, T_DECAY] * tables[k, T_SINE]
        else:
            t_dist = disturbance_torque(plant_p[P_TD_RATIO], plant_p[P_TD_DECAY],
                                        plant_p[P_TD_FREQ], t, torque)

        # 4. adhesion and plant
        j = int(t / noise_dt + 1e-9)
        # the random force scales with the normal force (its std is given at t = 0)
        f_rand = noise[j] * normal / schedule[0, S_NORMAL] if j < noise.size else 0.0
        f_res = plant_p[P_RESIST] * v * v
        wheel_linear = radius * w
        sigma = v - wheel_linear
        z_t = z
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
            r_[C_TIME] = t
            r_[C_SPEED] = v
            r_[C_WHEEL] = w
            r_[C_SLIP] = lam
            r_[C_SLIPREF] = lam_ref
            r_[C_TORQUE] = torque
            r_[C_COMMAND] = command
            r_[C_FORCE] = f_adh + f_rand
            r_[C_MU] = f_adh / normal if normal > 0.0 else 0.0
            r_[C_RANDOM] = f_rand
            r_[C_RESIST] = f_res
            r_[C_DISTURB] = t_dist
            r_[C_MASS] = mass
            r_[C_NORMAL] = normal
            r_[C_LEVEL] = level
            r_[C_DISTANCE] = distance
            r_[C_SLIDING] = s_var
            r_[C_TA_HAT] = ta_hat
            r_[C_ACCEL] = accel
            r_[C_VISCOUS] = viscous
            r_[C_MU_OBS] = ta_obs / (normal * radius) if normal > 0.0 else 0.0
            r_[C_ADH_STATE] = z_t
            for q in range(CONTROLLER_STATE_SLOTS):
                r_[C_CTRL_STATE + q] = ctrl_state[q]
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
        if not filtered:
            prev_accel = (v_new - v) / dt
        v = v_new
        w = w_new
        t_end = t + h
        # (mu and the command too: a kind no component has gives NaN there)
        if not (np.isfinite(v) and np.isfinite(w) and np.isfinite(z) and np.isfinite(mu_star)
                and np.isfinite(command)):
            status = STATUS_NONFINITE
            break
        if stopped:
            break
    if not stopped and status == STATUS_OK:
        status = STATUS_TIMEOUT
    metrics[M_STOPPED] = 1.0 if stopped else 0.0
    metrics[M_TIME] = t_end if stopped else np.nan
    metrics[M_DISTANCE] = distance if stopped else np.nan
    metrics[M_ENERGY] = energy
    metrics[M_WORK] = work
    metrics[M_SLIP_MAE] = slip_err / t_end if t_end > 0.0 else np.nan
    metrics[M_PEAK_SLIP] = peak_slip
    metrics[M_LOCKS] = locks
    metrics[M_END] = t_end
    metrics[M_STEPS] = k + 1
    metrics[M_STATUS] = status
    return rows


def steady_array(kind, p, slip_ratio, speed, normal_force, rail_level):
    """Steady curve of an adhesion model over arrays of slip ratio and vehicle speed."""
    out = np.empty(slip_ratio.size)
    for i in range(slip_ratio.size):
        v = speed[i]
        out[i] = adhesion_steady(kind, p, slip_ratio[i] * v, (1.0 - slip_ratio[i]) * v, v,
                                 normal_force, rail_level)
    return out


def steady_peak(kind, p, grid, speed, normal_force, rail_level, xatol, maxiter):
    """Slip ratio and coefficient of the maximum of the steady curve at ``speed``.

    The search of :meth:`railslip.adhesion.AdhesionModel.peak`, compiled: the
    largest value on ``grid`` (slip ratios), then the bounded Brent search between
    its neighbours, step for step the algorithm of
    ``scipy.optimize.minimize_scalar(method="bounded")`` (scipy's
    ``_minimize_scalar_bounded``, the same floating-point operations in the same
    order), so it returns scipy's result bit for bit (tests/test_adhesion.py).
    Returns ``(slip_ratio_at_peak, mu_peak, converged)``.
    """
    best = 0
    best_mu = -np.inf
    for i in range(grid.size):
        lam = grid[i]
        mu = adhesion_steady(kind, p, lam * speed, (1.0 - lam) * speed, speed, normal_force,
                             rail_level)
        if np.isnan(mu):  # np.argmax: the first NaN
            best = i
            break
        if mu > best_mu or i == 0:
            best = i
            best_mu = mu
    a = grid[max(best - 1, 0)]
    b = grid[min(best + 1, grid.size - 1)]
    sqrt_eps = np.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - np.sqrt(5.0))
    fulc = a + golden_mean * (b - a)
    nfc = fulc
    xf = fulc
    rat = 0.0
    e = 0.0
    x = xf
    fx = -adhesion_steady(kind, p, x * speed, (1.0 - x) * speed, speed, normal_force, rail_level)
    num = 1
    fu = np.inf
    ffulc = fx
    fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * np.abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    flag = 0
    while np.abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if np.abs(e) > tol1:  # parabolic fit
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            pp = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                pp = -pp
            q = np.abs(q)
            r = e
            e = rat
            if (np.abs(pp) < np.abs(0.5 * q * r)) and (pp > q * (a - xf)) and (pp < q * (b - xf)):
                rat = (pp + 0.0) / q
                x = xf + rat
                if ((x - a) < tol2) or ((b - x) < tol2):
                    si = np.sign(xm - xf) + (1.0 if (xm - xf) == 0 else 0.0)
                    rat = tol1 * si
            else:
                golden = True
        if golden:  # golden-section step
            if xf >= xm:
                e = a - xf
            else:
                e = b - xf
            rat = golden_mean * e
        si = np.sign(rat) + (1.0 if rat == 0 else 0.0)
        step = np.abs(rat)
        x = xf + si * (tol1 if step < tol1 else step)  # np.maximum(|rat|, tol1)
        fu = -adhesion_steady(kind, p, x * speed, (1.0 - x) * speed, speed, normal_force,
                              rail_level)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if (fu <= fnfc) or (nfc == xf):
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif (fu <= ffulc) or (fulc == xf) or (fulc == nfc):
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * np.abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            flag = 1
            break
    if np.isnan(xf) or np.isnan(fx) or np.isnan(fu):
        flag = 2
    return xf, -fx, flag == 0


# ---------------------------------------------------------------- batches
# The batch engine (railslip.batch) packs many runs' inputs end to end with
# offsets; each iteration slices one run's inputs out and runs run_kernel.

def time_tables(run_p, plant_p):
    """B(t) = B_0 exp(b t), exp(-p t) and sin(2 pi f t) at the samples ``t = k dt`` of a batch.

    They depend on time only, not on the run, when all runs share ``dt``, ``B_0``,
    ``b``, ``p`` and ``f`` (a Monte-Carlo study varies none of them); then each run
    reads them instead of computing two exponentials and a sine per step. The
    values are computed by the same expressions as in :func:`run_tabled`
    (:func:`railslip.plant.viscous_coefficient`, :func:`railslip.plant.disturbance_torque`),
    so they are the same numbers. Returns a ``(samples, N_TABLES)`` array, with no
    rows when the runs differ in any of these.
    """
    n_runs = run_p.shape[0]
    if n_runs < 2:
        return np.empty((0, N_TABLES))
    n = 0
    for i in range(n_runs):
        if (run_p[i, R_DT] != run_p[0, R_DT] or plant_p[i, P_B0] != plant_p[0, P_B0]
                or plant_p[i, P_BGROWTH] != plant_p[0, P_BGROWTH]
                or plant_p[i, P_TD_DECAY] != plant_p[0, P_TD_DECAY]
                or plant_p[i, P_TD_FREQ] != plant_p[0, P_TD_FREQ]):
            return np.empty((0, N_TABLES))
        n = max(n, int(np.ceil(run_p[i, R_TMAX] / run_p[i, R_DT] - 1e-9)))
    dt = run_p[0, R_DT]
    b0, growth = plant_p[0, P_B0], plant_p[0, P_BGROWTH]
    decay, frequency = plant_p[0, P_TD_DECAY], plant_p[0, P_TD_FREQ]
    out = np.empty((n, N_TABLES))
    for k in range(n):
        t = k * dt
        out[k, T_VISCOUS] = viscous_coefficient(b0, growth, t)
        out[k, T_DECAY] = np.exp(-decay * t)
        out[k, T_SINE] = np.sin(2.0 * np.pi * frequency * t)
    return out


def _one(i, run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise, noise_off,
         speed_noise, sn_off, wheel_noise, wn_off, act_p, ctrl_kind, ctrl_p, ctrl_off,
         ctrl_adh_kind, ctrl_adh_p, cadh_off, record, rec_off, metrics, rows, tables):
    rows[i] = run_tabled(run_p[i], plant_p[i], schedule[sched_off[i]:sched_off[i + 1]],
                         adh_kind[i], adh_p[adh_off[i]:adh_off[i + 1]],
                         noise[noise_off[i]:noise_off[i + 1]],
                         speed_noise[sn_off[i]:sn_off[i + 1]],
                         wheel_noise[wn_off[i]:wn_off[i + 1]], act_p[i], ctrl_kind[i],
                         ctrl_p[ctrl_off[i]:ctrl_off[i + 1]], ctrl_adh_kind[i],
                         ctrl_adh_p[cadh_off[i]:cadh_off[i + 1]],
                         record[rec_off[i]:rec_off[i + 1]], metrics[i], tables)


def batch_parallel(run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                   noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, ctrl_kind,
                   ctrl_p, ctrl_off, ctrl_adh_kind, ctrl_adh_p, cadh_off, record, rec_off,
                   metrics, rows):
    """All runs of a batch, one run per ``prange`` iteration."""
    tables = time_tables(run_p, plant_p)
    for i in numba.prange(run_p.shape[0]):
        _one(i, run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
             noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, ctrl_kind, ctrl_p,
             ctrl_off, ctrl_adh_kind, ctrl_adh_p, cadh_off, record, rec_off, metrics, rows,
             tables)


def batch_serial(run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                 noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, ctrl_kind,
                 ctrl_p, ctrl_off, ctrl_adh_kind, ctrl_adh_p, cadh_off, record, rec_off,
                 metrics, rows):
    """All runs of a batch in the calling thread (releases the GIL; for worker pools)."""
    tables = time_tables(run_p, plant_p)
    for i in range(run_p.shape[0]):
        _one(i, run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
             noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, ctrl_kind, ctrl_p,
             ctrl_off, ctrl_adh_kind, ctrl_adh_p, cadh_off, record, rec_off, metrics, rows,
             tables)
