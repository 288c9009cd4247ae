"""The vehicle's simulation loop: N braked axles, one body, a track, no speed sensor.

A second engine template beside :mod:`railslip.engine` (whose quarter-model
loop is untouched). :func:`railslip.dispatch.compiled` with
``template=railslip.vehicle.engine`` writes this module's source followed by
the dispatchers generated from the component registries and compiles the
functions of :data:`KERNELS` and :data:`PARALLEL_KERNELS`; all imports are
absolute for that reason. At each sample ``t_k = k dt``:

1. the time schedule gives the mass and load factors, the rail level and the
   reference slip; each axle's load is its static load times the schedule's
   factor plus the pitch load transfer (from the previous step's deceleration);
2. each axle's rail level is the track's level at that axle's track position
   (``distance - offset``) where a patch covers it, else the schedule's, times
   the friction-level law of the speed (Curtius-Kniffler or none);
3. the wheel-speed sensors, then the reference-speed estimator (ideal, fastest
   axle with deceleration limit, or accelerometer-fused) give the speed the
   controllers see; the acceleration filter runs on the estimate;
4. per axle: the design model (on the measured slip, from the estimate), the
   axle's own controller instance and its actuator;
5. per axle the adhesion model, then the coupled implicit step of body and
   wheelsets (:func:`railslip.vehicle.plant.vehicle_plant_step`);
6. energies and metrics; a record row every ``record_every`` samples.
"""
import numba
import numpy as np

from railslip._numba import kernel, nrt_free_kernel, parallel_kernel  # noqa: F401 (generated module)
from railslip.actuator import actuator_step
from railslip.adhesion.curtius_kniffler import speed_law_factor
from railslip.layouts import CONTROLLER_STATE_SLOTS, SCHEDULE, STATUS_NONFINITE, STATUS_OK, \
    STATUS_TIMEOUT
from railslip.measurement import acceleration_filter
from railslip.pneumatic import FREE_AIR_DENSITY, cylinder_step, valve_mapping
from railslip.plant import bounded_random_force, disturbance_torque
from railslip.slip import slip_ratio
from railslip.vehicle.layouts import AXLE, AXLE_CHANNELS, AXLE_METRICS, ESTIMATOR, TRACK, \
    VCHANNELS, VEHICLE, VMETRICS, VRUN
from railslip.vehicle.plant import vehicle_plant_step

# The generated dispatchers; None until compiled (see railslip.dispatch).
adhesion_step = adhesion_steady = adhesion_limit = controller_step = None

KERNELS = ("run_vehicle", "_one_vehicle", "vehicle_batch_serial")
"""Functions compiled as single-threaded kernels."""
NRT_FREE_KERNELS = ("_segment_v", "valve_channel", "_vehicle_loop")
"""Functions compiled without reference counting (:func:`railslip._numba.nrt_free_kernel`)."""
N_FWORK, N_IWORK, N_BWORK = 33, 4, 7
"""Rows of the float, int64 and bool work blocks that run_vehicle allocates; each row is
one per-axle vector of _vehicle_loop (named there, ``z = fwork[5]``, ...)."""
NRT_FREE_DISPATCH = True
"""The generated per-step dispatchers (called, not inlined, here) are compiled without
reference counting too (railslip.dispatch)."""
PARALLEL_KERNELS = ("vehicle_batch_parallel",)
"""Functions compiled with numba's parallel ``prange``."""

# ---------------------------------------------------------------- layouts
R_DT = VRUN.index("dt")
R_TMAX = VRUN.index("max_time")
R_VSTOP = VRUN.index("stop_speed")
R_RECORD_EVERY = VRUN.index("record_every")
R_LOCK = VRUN.index("lock_threshold")
R_NOISE_DT = VRUN.index("random_force_interval")
R_TAU_F = VRUN.index("acceleration_time_constant")
R_DESIGN_NORMAL = VRUN.index("design_normal_force")
R_LAW = VRUN.index("speed_law")
R_LAW_REF = VRUN.index("speed_law_reference")
R_PITCH_H = VRUN.index("pitch_height")
R_CONDITIONING = VRUN.index("conditioning")
R_CELL = VRUN.index("cell_length")
V_MASS = VEHICLE.index("mass")
V_RESIST = VEHICLE.index("running_resistance")
V_SPEED0 = VEHICLE.index("initial_speed")
V_TD_RATIO = VEHICLE.index("disturbance_ratio")
V_TD_DECAY = VEHICLE.index("disturbance_decay")
V_TD_FREQ = VEHICLE.index("disturbance_frequency")
V_BGROWTH = VEHICLE.index("viscous_growth")
X_RADIUS = AXLE.index("wheel_radius")
X_NOMINAL = AXLE.index("nominal_radius")
X_INERTIA = AXLE.index("wheel_inertia")
X_B0 = AXLE.index("viscous_friction")
X_LOAD = AXLE.index("static_load")
X_OFFSET = AXLE.index("offset")
X_PITCH = AXLE.index("pitch_gain")
X_DELAY = AXLE.index("delay_steps")
X_LAG = AXLE.index("lag_factor")
X_MEAN = AXLE.index("lag_mean")
X_TMAX = AXLE.index("max_torque")
X_ACT_KIND = AXLE.index("actuator_kind")
X_P_DEMAND = AXLE.index("demand_pressure")
X_P_SUPPLY = AXLE.index("supply_pressure")
X_P_SPRING = AXLE.index("spring_pressure")
X_C_FILL = AXLE.index("fill_conductance")
X_C_RELEASE = AXLE.index("release_conductance")
X_C_DUMP = AXLE.index("dump_conductance")
X_B_CRIT = AXLE.index("critical_ratio")
X_VOL = AXLE.index("volume_factor")
X_RHO = AXLE.index("density_factor")
X_K_T = AXLE.index("torque_gain")
X_DEADBAND = AXLE.index("deadband")
X_SLOT_STATE = AXLE.index("slot_wsp_state")
X_SLOT_HOLD = AXLE.index("slot_hold_valve")
X_SLOT_DUMP = AXLE.index("slot_dump_valve")
X_SLOT_FRACTION = AXLE.index("slot_brake_fraction")
X_WATCHDOG = AXLE.index("watchdog_limit")
X_LOCK_RESET = AXLE.index("lockout_reset")
X_SLIDE = AXLE.index("slide_threshold")
X_SLIDE_RATIO = AXLE.index("slide_ratio")
X_DUMP_FAULT = AXLE.index("dump_fault")
X_DUMP_FAULT_T = AXLE.index("dump_fault_time")
X_SENSOR_FAULT = AXLE.index("sensor_fault")
X_SENSOR_T0 = AXLE.index("sensor_fault_start")
X_SENSOR_T1 = AXLE.index("sensor_fault_end")
X_LEADER = AXLE.index("cylinder_leader")
E_KIND = ESTIMATOR.index("kind")
E_DEC = ESTIMATOR.index("deceleration_limit")
E_ACC = ESTIMATOR.index("acceleration_limit")
E_TAU_UP = ESTIMATOR.index("time_constant_up")
E_TAU_DOWN = ESTIMATOR.index("time_constant_down")
E_BIAS = ESTIMATOR.index("accelerometer_bias")
T_START = TRACK.index("start")
T_END = TRACK.index("end")
T_LEVEL = TRACK.index("level")
T_CONTAM = TRACK.index("contaminated")
S_TIME = SCHEDULE.index("time")
S_MASS = SCHEDULE.index("mass")
S_NORMAL = SCHEDULE.index("normal_force")
S_LEVEL = SCHEDULE.index("rail_level")
S_SLIPREF = SCHEDULE.index("slip_ref")
S_CTRL_LEVEL = SCHEDULE.index("controller_rail_level")
C_TIME = VCHANNELS.index("time_s")
C_SPEED = VCHANNELS.index("speed_m_s")
C_VEST = VCHANNELS.index("speed_estimate_m_s")
C_VERR = VCHANNELS.index("speed_estimate_error_m_s")
C_ACCEL = VCHANNELS.index("acceleration_estimate_m_s2")
C_DISTANCE = VCHANNELS.index("distance_m")
C_MASS = VCHANNELS.index("mass_kg")
NV = VCHANNELS.size
CLEAN_RAIL = 1e12  # conditioning [J/m] of a clean rail: the recovery weight is 1
N_AXLE_METRICS = AXLE_METRICS.size
NA = AXLE_CHANNELS.size
A_WHEEL = AXLE_CHANNELS.index("wheel_speed_rad_s")
A_SLIP = AXLE_CHANNELS.index("slip_ratio")
A_SLIPREF = AXLE_CHANNELS.index("slip_ratio_ref")
A_TORQUE = AXLE_CHANNELS.index("brake_torque_Nm")
A_COMMAND = AXLE_CHANNELS.index("brake_command_Nm")
A_FORCE = AXLE_CHANNELS.index("adhesion_force_N")
A_MU = AXLE_CHANNELS.index("adhesion_coefficient")
A_NORMAL = AXLE_CHANNELS.index("normal_force_N")
A_LEVEL = AXLE_CHANNELS.index("rail_level")
A_POS = AXLE_CHANNELS.index("track_position_m")
A_SLIDING = AXLE_CHANNELS.index("sliding_variable")
A_COND = AXLE_CHANNELS.index("conditioning_J_m")
M_STOPPED = VMETRICS.index("stopped")
M_TIME = VMETRICS.index("braking_time_s")
M_DISTANCE = VMETRICS.index("braking_distance_m")
M_WORK = VMETRICS.index("brake_work_J")
M_CONTACT = VMETRICS.index("contact_work_J")
M_RESIST = VMETRICS.index("resistance_work_J")
M_VISCOUS = VMETRICS.index("viscous_work_J")
M_DISTURB = VMETRICS.index("disturbance_work_J")
M_RANDOM = VMETRICS.index("random_work_J")
M_KE0 = VMETRICS.index("initial_kinetic_energy_J")
M_KE1 = VMETRICS.index("final_kinetic_energy_J")
M_MASS_E = VMETRICS.index("mass_change_energy_J")
M_EMAX = VMETRICS.index("estimator_max_error_m_s")
M_ERMS = VMETRICS.index("estimator_rms_error_m_s")
M_END = VMETRICS.index("end_time_s")
M_STEPS = VMETRICS.index("steps")
M_STATUS = VMETRICS.index("status")
M_AIR = VMETRICS.index("air_vented_kg")
M_FREE_AIR = VMETRICS.index("free_air_l")
A_PRESSURE = AXLE_CHANNELS.index("cylinder_pressure_Pa")
A_HOLD = AXLE_CHANNELS.index("hold_valve")
A_DUMP = AXLE_CHANNELS.index("dump_valve")
A_WSP = AXLE_CHANNELS.index("wsp_state")
A_AIR = AXLE_CHANNELS.index("air_vented_kg")
Q_PEAK = AXLE_METRICS.index("peak_slip_ratio")
Q_MAE = AXLE_METRICS.index("slip_mae")
Q_LOCKS = AXLE_METRICS.index("wheel_lock_events")
Q_WORK = AXLE_METRICS.index("brake_work_J")
Q_CONTACT = AXLE_METRICS.index("contact_work_J")
Q_MU = AXLE_METRICS.index("mean_adhesion_coefficient")
Q_LEVEL = AXLE_METRICS.index("mean_rail_level")
Q_AIR = AXLE_METRICS.index("air_vented_kg")
Q_DUMPS = AXLE_METRICS.index("dump_cycles")
Q_LONGEST_VENT = AXLE_METRICS.index("longest_vent_s")
Q_SLIDE_T = AXLE_METRICS.index("slide_time_s")
Q_RMS = AXLE_METRICS.index("rms_slip_ratio")
Q_TRIPS = AXLE_METRICS.index("watchdog_trips")
WSP_LOCKOUT = 3.0  # the wsp_state code of a lockout (layouts.WSP_STATES)


def valve_channel(i, k, dt, t, axle_p, ctrl_state, command, pressure, v_meas, w_meas,
                  lockout, vent_time, clear_time, valves, axle_metrics):
    """The WSP channel of axle ``i`` at step ``k``: valve drives, faults, watchdog.

    The drives come from a valve-driving controller's state slots, or, on the
    pneumatic actuator, from the continuous command (:func:`railslip.pneumatic.
    valve_mapping`); a dump fault overrides the dump drive; the watchdog counts the
    dump valve's continuous opening and at ``watchdog_limit`` locks the channel out
    (both drives cut: the relay valve re-applies the demand) until the slip speed has
    stayed below the slide threshold for ``lockout_reset``. Fills ``valves[i]`` with
    ``(hold_closed, dump_open, wsp_state)`` and the dump and watchdog metrics.
    """
    hold = 0.0
    dump = 0.0
    code = 0.0
    slot_hold = int(axle_p[i, X_SLOT_HOLD])
    pneumatic = axle_p[i, X_ACT_KIND] > 0.5
    if slot_hold < 0 and not pneumatic:  # an EP actuator under a continuous command
        valves[i, 0] = 0.0
        valves[i, 1] = 0.0
        valves[i, 2] = 0.0
        return
    if slot_hold >= 0:
        hold = ctrl_state[i, slot_hold]
        dump = ctrl_state[i, int(axle_p[i, X_SLOT_DUMP])]
        code = ctrl_state[i, int(axle_p[i, X_SLOT_STATE])]
    elif pneumatic:
        hold, dump, code = valve_mapping(command, pressure, axle_p[i, X_P_SPRING],
                                         axle_p[i, X_K_T], axle_p[i, X_P_DEMAND],
                                         axle_p[i, X_DEADBAND])
    fault = axle_p[i, X_DUMP_FAULT]
    if fault > 0.5 and t >= axle_p[i, X_DUMP_FAULT_T]:
        dump = 1.0 if fault < 1.5 else 0.0
    if lockout[i]:
        # released once the axle has rolled below the slide threshold long enough
        s = v_meas - w_meas
        if s < axle_p[i, X_SLIDE] + axle_p[i, X_SLIDE_RATIO] * v_meas:
            clear_time[i] += dt
        else:
            clear_time[i] = 0.0
        if clear_time[i] >= axle_p[i, X_LOCK_RESET] - 1e-9 * dt:
            lockout[i] = False
            vent_time[i] = 0.0
            if slot_hold >= 0:
                ctrl_state[i, int(axle_p[i, X_SLOT_STATE])] = 0.0
    if not lockout[i]:
        if dump > 0.5:
            if vent_time[i] == 0.0:
                axle_metrics[i, Q_DUMPS] += 1.0
            vent_time[i] += dt
            if vent_time[i] > axle_metrics[i, Q_LONGEST_VENT]:
                axle_metrics[i, Q_LONGEST_VENT] = vent_time[i]
            if vent_time[i] >= axle_p[i, X_WATCHDOG] - 1e-9 * dt:
                lockout[i] = True
                clear_time[i] = 0.0
                axle_metrics[i, Q_TRIPS] += 1.0
        else:
            vent_time[i] = 0.0
    if lockout[i]:  # both drives cut, whatever the controller or a stuck drive says
        hold = 0.0
        dump = 0.0
        code = WSP_LOCKOUT
        if slot_hold >= 0:
            ctrl_state[i, int(axle_p[i, X_SLOT_STATE])] = WSP_LOCKOUT
    valves[i, 0] = hold
    valves[i, 1] = dump
    valves[i, 2] = code


def _segment_v(schedule, t, current):
    """Index of the schedule row in force at time ``t`` (rows sorted by start time)."""
    i = current
    while i + 1 < schedule.shape[0] and schedule[i + 1, S_TIME] <= t + 1e-12:
        i += 1
    return i


def run_vehicle(run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise, wheel_noise,
                speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p,
                record, metrics, axle_metrics):
    """Simulate one braking run of the vehicle; fill the outputs; return rows recorded.

    Packed arrays follow :mod:`railslip.vehicle.layouts`: ``axle_p`` ``(n, AXLE)``,
    ``track`` ``(m, TRACK)`` sorted and disjoint, ``noise`` ``(n, K)`` random
    adhesion force per axle, ``wheel_noise`` ``(n, steps)`` or ``(n, 0)``,
    ``speed_noise`` and ``accel_noise`` per sample (or empty), ``ctrl_p``
    ``(n, P)`` one controller instance per axle. ``record`` is ``(rows, NV + n NA)``.
    """
    n = axle_p.shape[0]
    max_delay = 0
    for i in range(n):
        max_delay = max(max_delay, int(axle_p[i, X_DELAY]))
    # energy per metre of rail each axle has left on each cell (models conditioned by
    # the track only); _vehicle_loop takes the number of cells from this array
    conditioning = run_p[R_CONDITIONING] > 0.0
    n_cells = int(veh_p[V_SPEED0] * run_p[R_TMAX] / run_p[R_CELL]) + 2 if conditioning else 0
    return _vehicle_loop(run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise,
                         wheel_noise, speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p,
                         ctrl_adh_kind, ctrl_adh_p, record, metrics, axle_metrics,
                         np.zeros((N_FWORK, n)), np.zeros((N_IWORK, n), dtype=np.int64),
                         np.zeros((N_BWORK, n), dtype=np.bool_), np.zeros((n, max_delay + 1)),
                         np.zeros((n, 1)), np.zeros((n, CONTROLLER_STATE_SLOTS)), np.zeros(1),
                         np.zeros((n, 3)), np.zeros((n, n_cells)))


def _vehicle_loop(run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise, wheel_noise,
                  speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p, ctrl_adh_kind,
                  ctrl_adh_p, record, metrics, axle_metrics, fwork, iwork, bwork, act_buffer,
                  act_state, ctrl_state, filt_state, valves, deposit):
    """The loop of :func:`run_vehicle`, over the work arrays it allocates (zeroed): rows of
    ``fwork``, ``iwork`` and ``bwork`` are the per-axle vectors. Compiled without numba's
    reference counting (:func:`railslip._numba.nrt_free_kernel`): it allocates nothing.
    """
    n = axle_p.shape[0]
    dt = run_p[R_DT]
    t_max = run_p[R_TMAX]
    v_stop = run_p[R_VSTOP]
    rec_every = int(run_p[R_RECORD_EVERY])
    lock_threshold = run_p[R_LOCK]
    noise_dt = run_p[R_NOISE_DT]
    tau_f = run_p[R_TAU_F]
    design_normal = run_p[R_DESIGN_NORMAL]
    law = int(run_p[R_LAW])
    law_ref = run_p[R_LAW_REF]
    pitch_h = run_p[R_PITCH_H]
    mass0 = veh_p[V_MASS]
    est_kind = int(est_p[E_KIND])
    conditioning = run_p[R_CONDITIONING] > 0.0
    cell = run_p[R_CELL]

    v = veh_p[V_SPEED0]
    w = fwork[0]
    radius = fwork[1]
    nominal = fwork[2]
    inertia = fwork[3]
    viscous = fwork[4]
    for i in range(n):
        radius[i] = axle_p[i, X_RADIUS]
        nominal[i] = axle_p[i, X_NOMINAL]
        inertia[i] = axle_p[i, X_INERTIA]
        w[i] = v / radius[i]
    ke0 = 0.5 * mass0 * v * v
    for i in range(n):
        ke0 += 0.5 * inertia[i] * w[i] * w[i]

    z = fwork[5]
    design_z = fwork[6]
    normal = fwork[7]
    level = fwork[8]
    w_m = fwork[9]
    torque = fwork[10]
    command = fwork[11]
    s_var = fwork[12]
    t_dist = fwork[13]
    f_rand = fwork[14]
    mu_star = fwork[15]
    dmu = fwork[16]
    dz = fwork[17]
    z_t = fwork[18]
    lam = fwork[19]
    w_new = fwork[20]
    dsig = fwork[21]
    f_adh = fwork[22]
    locked_work = bwork[0]
    wheel_locked = bwork[1]
    pointer = iwork[0]
    contaminated = bwork[2]
    cell_of = iwork[1]
    z_eval = fwork[23]
    # the pneumatic cylinders and the WSP channels
    pressure = fwork[24]
    air = fwork[25]
    fraction = fwork[26]
    held_w = fwork[27]
    lockout = bwork[3]
    vent_time = fwork[28]
    clear_time = fwork[29]
    # per-axle switches, read once: the EP path under a continuous command skips them
    pneumatic = bwork[4]
    channel = bwork[5]
    sensor_fault = bwork[6]
    slot_fraction = iwork[2]
    slot_fraction[:] = -1
    slide0 = fwork[30]
    slide1 = fwork[31]
    max_torque = fwork[32]
    leader = iwork[3]
    any_pneumatic = False
    for i in range(n):
        pneumatic[i] = axle_p[i, X_ACT_KIND] > 0.5
        any_pneumatic = any_pneumatic or pneumatic[i]
        leader[i] = int(axle_p[i, X_LEADER])
        channel[i] = pneumatic[i] or axle_p[i, X_SLOT_HOLD] >= 0.0
        sensor_fault[i] = axle_p[i, X_SENSOR_FAULT] > 0.5
        slot_fraction[i] = int(axle_p[i, X_SLOT_FRACTION])
        slide0[i] = axle_p[i, X_SLIDE]
        slide1[i] = axle_p[i, X_SLIDE_RATIO]
        max_torque[i] = axle_p[i, X_TMAX]
    # energy per metre of rail each axle has left on each cell (models conditioned by
    # the track only): axle i sees what axles 0..i-1 left where it is
    n_cells = deposit.shape[1]  # int(v t_max / cell) + 2 cells (run_vehicle), or none
    for q in range(N_AXLE_METRICS):
        for i in range(n):
            axle_metrics[i, q] = 0.0

    distance = 0.0
    work_brake = work_contact = work_resist = work_visc = work_dist = work_rand = 0.0
    err_max = 0.0
    mass_energy = 0.0
    mass_prev = mass0
    err_sq = 0.0
    stopped = False
    status = STATUS_OK
    t_end = 0.0
    decel_prev = 0.0
    accel_true_prev = 0.0
    v_est = v
    seg = 0
    rows = 0
    max_rows = record.shape[0]
    n_steps = int(np.ceil(t_max / dt - 1e-9))
    mass_ref = schedule[0, S_MASS]
    normal_ref = schedule[0, S_NORMAL]
    k = 0
    for k in range(n_steps):
        t = k * dt
        seg = _segment_v(schedule, t, seg)
        mass = mass0 * schedule[seg, S_MASS] / mass_ref
        if k > 0 and mass != mass_prev:  # a mass event at speed v changes the kinetic energy
            mass_energy += 0.5 * (mass - mass_prev) * v * v
        mass_prev = mass
        load_factor = schedule[seg, S_NORMAL] / normal_ref
        sched_level = schedule[seg, S_LEVEL]
        lam_ref = schedule[seg, S_SLIPREF]
        ctrl_level = schedule[seg, S_CTRL_LEVEL]
        growth = np.exp(veh_p[V_BGROWTH] * t)
        law_factor = speed_law_factor(law, law_ref, v)

        # 1-2. loads and the rail level each axle sees
        for i in range(n):
            viscous[i] = axle_p[i, X_B0] * growth
            nf = axle_p[i, X_LOAD] * load_factor + axle_p[i, X_PITCH] * mass * decel_prev \
                * pitch_h
            normal[i] = nf if nf > 0.0 else 0.0
            pos = distance - axle_p[i, X_OFFSET]
            p = pointer[i]
            while p < track.shape[0] and track[p, T_END] <= pos:
                p += 1
            pointer[i] = p
            lev = sched_level
            contaminated[i] = False
            if p < track.shape[0] and track[p, T_START] <= pos:
                lev = track[p, T_LEVEL]
                contaminated[i] = track[p, T_CONTAM] > 0.0
            level[i] = lev * law_factor
            c = int(np.floor(pos / cell)) if conditioning and pos >= 0.0 else -1
            cell_of[i] = c if c < n_cells else -1

        # 3. sensors and the reference-speed estimator
        v_fast = 0.0
        for i in range(n):
            w_m[i] = w[i] + (wheel_noise[i, k] if wheel_noise.shape[1] > 0 else 0.0)
            if sensor_fault[i]:
                if axle_p[i, X_SENSOR_T0] <= t < axle_p[i, X_SENSOR_T1]:
                    # a dropout: zero or the last good reading
                    w_m[i] = 0.0 if axle_p[i, X_SENSOR_FAULT] < 1.5 else held_w[i]
                else:
                    held_w[i] = w_m[i]
            lin = nominal[i] * w_m[i]
            if i == 0 or lin > v_fast:
                v_fast = lin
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
            a_meas = accel_true_prev + est_p[E_BIAS] + (accel_noise[k] if accel_noise.size > 0
                                                        else 0.0)
            v_pred = v_est + a_meas * dt
            tau = est_p[E_TAU_UP] if v_fast > v_pred else est_p[E_TAU_DOWN]
            v_est = v_pred + -np.expm1(-dt / tau) * (v_fast - v_pred)
        if k == 0:
            filt_state[0] = v_est
        if tau_f > 0.0:
            accel = acceleration_filter(filt_state, v_est, tau_f, dt)
        else:
            accel = accel_true_prev
        err = v_est - v
        if abs(err) > err_max:
            err_max = abs(err)
        err_sq += dt * err * err

        # 4. per axle: design model, controller, actuator
        for i in range(n):
            if ctrl_adh_kind >= 0:
                wl_m = nominal[i] * w_m[i]
                design_z[i], design_mu, _, _ = adhesion_step(
                    ctrl_adh_kind, ctrl_adh_p, design_z[i], v_est - wl_m, wl_m, v_est,
                    design_normal, ctrl_level, dt)
            else:
                design_mu = np.nan
            if slot_fraction[i] >= 0:  # a valve-driving controller reads its brake now
                ctrl_state[i, slot_fraction[i]] = fraction[i]
            command[i], s_var[i], _ = controller_step(
                ctrl_kind, ctrl_p[i], ctrl_state[i], design_mu, dt, v_est, w_m[i], accel,
                lam_ref, ctrl_level, nominal[i], max_torque[i])
            if channel[i]:
                valve_channel(i, k, dt, t, axle_p, ctrl_state, command[i], pressure[i], v_est,
                              nominal[i] * w_m[i], lockout, vent_time, clear_time, valves,
                              axle_metrics)
            if pneumatic[i]:
                continue  # its cylinder is stepped below, once every channel has decided
            d = int(axle_p[i, X_DELAY])
            torque[i] = actuator_step(act_buffer[i, :d + 1], k, act_state[i], command[i],
                                      axle_p[i, X_TMAX], axle_p[i, X_LAG], axle_p[i, X_MEAN])
            if channel[i]:
                fraction[i] = torque[i] / max_torque[i]
            t_dist[i] = disturbance_torque(veh_p[V_TD_RATIO], veh_p[V_TD_DECAY],
                                           veh_p[V_TD_FREQ], t, torque[i])
        if any_pneumatic:
            # the cylinders through their valves; a cylinder shared by a bogie's axles (its
            # leader the first of them) holds when any of its channels holds and vents when
            # any vents
            for i in range(n):
                if not pneumatic[i] or leader[i] != i:
                    continue
                hold_c = valves[i, 0]
                dump_c = valves[i, 1]
                for jj in range(i + 1, n):
                    if leader[jj] == i:
                        hold_c = hold_c if hold_c > valves[jj, 0] else valves[jj, 0]
                        dump_c = dump_c if dump_c > valves[jj, 1] else valves[jj, 1]
                p0 = pressure[i]
                pressure[i], vented = cylinder_step(
                    p0, hold_c > 0.5, dump_c > 0.5, axle_p[i, X_P_DEMAND],
                    axle_p[i, X_P_SUPPLY], axle_p[i, X_C_FILL], axle_p[i, X_C_RELEASE],
                    axle_p[i, X_C_DUMP], axle_p[i, X_B_CRIT], axle_p[i, X_VOL],
                    axle_p[i, X_RHO], dt)
                air[i] += vented
                axle_metrics[i, Q_AIR] += vented
                for jj in range(i, n):
                    if leader[jj] != i:
                        continue
                    pressure[jj] = pressure[i]
                    lift = 0.5 * (p0 + pressure[i]) - axle_p[jj, X_P_SPRING]  # eq. P3, mean
                    torque[jj] = axle_p[jj, X_K_T] * lift if lift > 0.0 else 0.0
                    lift = pressure[i] - axle_p[jj, X_P_SPRING]
                    fraction[jj] = (axle_p[jj, X_K_T] * lift / max_torque[jj] if lift > 0.0
                                    else 0.0)
                    t_dist[jj] = disturbance_torque(veh_p[V_TD_RATIO], veh_p[V_TD_DECAY],
                                                    veh_p[V_TD_FREQ], t, torque[jj])

        # 5. adhesion per axle and the coupled plant step
        j = int(t / noise_dt + 1e-9)
        for i in range(n):
            # the random force scales with the axle's normal force (its std is given at
            # the static load), as the quarter model's
            f_rand[i] = (noise[i, j] * normal[i] / axle_p[i, X_LOAD]
                         if j < noise.shape[1] and axle_p[i, X_LOAD] > 0.0 else 0.0)
            wheel_linear = radius[i] * w[i]
            sigma = v - wheel_linear
            z_t[i] = z[i]
            z_n, mu_star[i], dmu[i], dz[i] = adhesion_step(adh_kind, adh_p, z[i], sigma,
                                                           wheel_linear, v, normal[i],
                                                           level[i], dt)
            z_eval[i] = z[i]
            if conditioning:
                # the state evolves by the model's own law (above); mu is taken at the
                # state plus what the axles ahead left on this rail cell, or clean rail
                if contaminated[i]:
                    c = cell_of[i]
                    if c >= 0:
                        for jj in range(i):
                            z_eval[i] += deposit[jj, c]
                else:
                    z_eval[i] = CLEAN_RAIL
                _, mu_star[i], dmu[i], _ = adhesion_step(adh_kind, adh_p, z_eval[i], sigma,
                                                         wheel_linear, v, normal[i],
                                                         level[i], dt)
            if f_rand[i] != 0.0:  # bounded by the contact's state (R14)
                f_rand[i] = bounded_random_force(f_rand[i], normal[i] * mu_star[i],
                                                 normal[i] * adhesion_limit(
                                                     adh_kind, adh_p, abs(sigma), level[i]))
            z[i] = z_n
            lam[i] = slip_ratio(v, wheel_linear)
        f_res = veh_p[V_RESIST] * v * v
        v_new = vehicle_plant_step(v, w, mass, inertia, radius, viscous, normal, mu_star, dmu,
                                   f_rand, f_res, torque, t_dist, dt, locked_work, w_new, dsig,
                                   f_adh)
        for i in range(n):
            z[i] = z[i] + dz[i] * dsig[i]

        if rows < max_rows and k % rec_every == 0:
            r_ = record[rows]
            r_[C_TIME] = t
            r_[C_SPEED] = v
            r_[C_VEST] = v_est
            r_[C_VERR] = err
            r_[C_ACCEL] = accel
            r_[C_DISTANCE] = distance
            r_[C_MASS] = mass
            for i in range(n):
                b = NV + i * NA
                r_[b + A_WHEEL] = w[i]
                r_[b + A_SLIP] = lam[i]
                r_[b + A_SLIPREF] = lam_ref
                r_[b + A_TORQUE] = torque[i]
                r_[b + A_COMMAND] = command[i]
                r_[b + A_FORCE] = f_adh[i] + f_rand[i]
                r_[b + A_MU] = f_adh[i] / normal[i] if normal[i] > 0.0 else 0.0
                r_[b + A_NORMAL] = normal[i]
                r_[b + A_LEVEL] = level[i]
                r_[b + A_POS] = distance - axle_p[i, X_OFFSET]
                r_[b + A_SLIDING] = s_var[i]
                r_[b + A_COND] = z_eval[i]
                r_[b + A_PRESSURE] = pressure[i]
                r_[b + A_HOLD] = valves[i, 0]
                r_[b + A_DUMP] = valves[i, 1]
                r_[b + A_WSP] = valves[i, 2]
                r_[b + A_AIR] = air[i]
            rows += 1

        # 6. energies (whole steps, trapezoidal in the speeds: the discrete balance is
        # exact while no wheel locks) and metrics (the last step up to the stop crossing)
        v_mean = 0.5 * (v + v_new)
        work_resist += dt * f_res * v_mean
        frac = 1.0
        if v_new <= v_stop:
            frac = (v - v_stop) / (v - v_new) if v > v_new else 0.0
            stopped = True
        h = frac * dt
        for i in range(n):
            w_mean = 0.5 * (w[i] + w_new[i])
            sig_mean = v_mean - radius[i] * w_mean
            wb = dt * torque[i] * w_mean
            wc = dt * f_adh[i] * sig_mean
            work_brake += wb
            work_contact += wc
            work_rand += dt * f_rand[i] * sig_mean
            work_visc += dt * viscous[i] * w_new[i] * w_mean
            work_dist += dt * t_dist[i] * w_mean
            axle_metrics[i, Q_WORK] += wb
            if conditioning and cell_of[i] >= 0:
                deposit[i, cell_of[i]] += (wc + dt * f_rand[i] * sig_mean) / cell
            axle_metrics[i, Q_CONTACT] += wc
            axle_metrics[i, Q_MAE] += h * abs(lam[i] - lam_ref)
            axle_metrics[i, Q_MU] += h * (f_adh[i] / normal[i] if normal[i] > 0.0 else 0.0)
            axle_metrics[i, Q_LEVEL] += h * level[i]
            axle_metrics[i, Q_RMS] += h * lam[i] * lam[i]
            if v - radius[i] * w[i] > slide0[i] + slide1[i] * v:
                axle_metrics[i, Q_SLIDE_T] += h
            if lam[i] > axle_metrics[i, Q_PEAK]:
                axle_metrics[i, Q_PEAK] = lam[i]
            if not wheel_locked[i] and lam[i] >= lock_threshold:
                axle_metrics[i, Q_LOCKS] += 1.0
                wheel_locked[i] = True
            elif wheel_locked[i] and lam[i] < 0.9 * lock_threshold:
                wheel_locked[i] = False
        distance += h * (v + (v + frac * (v_new - v))) * 0.5
        accel_true_prev = (v_new - v) / dt
        decel_prev = -accel_true_prev
        v = v_new
        finite = np.isfinite(v)
        for i in range(n):
            w[i] = w_new[i]
            finite = finite and np.isfinite(w[i]) and np.isfinite(z[i]) \
                and np.isfinite(mu_star[i]) and np.isfinite(command[i])
        t_end = t + h
        if not finite:
            status = STATUS_NONFINITE
            break
        if stopped:
            break
    if not stopped and status == STATUS_OK:
        status = STATUS_TIMEOUT
    ke1 = 0.5 * mass_prev * v * v
    for i in range(n):
        ke1 += 0.5 * inertia[i] * w[i] * w[i]
    metrics[M_STOPPED] = 1.0 if stopped else 0.0
    metrics[M_TIME] = t_end if stopped else np.nan
    metrics[M_DISTANCE] = distance if stopped else np.nan
    metrics[M_WORK] = work_brake
    metrics[M_CONTACT] = work_contact
    metrics[M_RESIST] = work_resist
    metrics[M_VISCOUS] = work_visc
    metrics[M_DISTURB] = work_dist
    metrics[M_RANDOM] = work_rand
    metrics[M_KE0] = ke0
    metrics[M_KE1] = ke1
    metrics[M_MASS_E] = mass_energy
    metrics[M_EMAX] = err_max
    metrics[M_ERMS] = np.sqrt(err_sq / ((k + 1) * dt))
    metrics[M_END] = t_end
    metrics[M_STEPS] = k + 1
    metrics[M_STATUS] = status
    air_total = 0.0
    for i in range(n):
        air_total += air[i]
        if t_end > 0.0:
            axle_metrics[i, Q_MAE] /= t_end
            axle_metrics[i, Q_MU] /= t_end
            axle_metrics[i, Q_LEVEL] /= t_end
            axle_metrics[i, Q_RMS] = np.sqrt(axle_metrics[i, Q_RMS] / t_end)
    metrics[M_AIR] = air_total
    metrics[M_FREE_AIR] = air_total / FREE_AIR_DENSITY * 1e3
    return rows


# ---------------------------------------------------------------- batches
# railslip.vehicle.simulation.run_vehicle_batch stacks the runs' inputs, padded to
# common shapes (padding never acts: schedule rows start at +inf, track patches
# start at +inf, noise pads are zeros); one run per iteration.

def _one_vehicle(r, run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise, wheel_noise,
                 speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p, ctrl_adh_kind, ctrl_adh_p,
                 record, metrics, axle_metrics, rows):
    rows[r] = run_vehicle(run_p[r], veh_p[r], axle_p[r], track[r], schedule[r], adh_kind[r],
                          adh_p[r], noise[r], wheel_noise[r], speed_noise[r], accel_noise[r],
                          est_p[r], ctrl_kind[r], ctrl_p[r], ctrl_adh_kind[r], ctrl_adh_p[r],
                          record[r], metrics[r], axle_metrics[r])


def vehicle_batch_parallel(run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise,
                           wheel_noise, speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p,
                           ctrl_adh_kind, ctrl_adh_p, record, metrics, axle_metrics, rows):
    """All runs of a vehicle batch, one per ``prange`` iteration."""
    for r in numba.prange(run_p.shape[0]):
        _one_vehicle(r, run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise,
                     wheel_noise, speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p,
                     ctrl_adh_kind, ctrl_adh_p, record, metrics, axle_metrics, rows)


def vehicle_batch_serial(run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise,
                         wheel_noise, speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p,
                         ctrl_adh_kind, ctrl_adh_p, record, metrics, axle_metrics, rows):
    """All runs of a vehicle batch in the calling thread."""
    for r in range(run_p.shape[0]):
        _one_vehicle(r, run_p, veh_p, axle_p, track, schedule, adh_kind, adh_p, noise,
                     wheel_noise, speed_noise, accel_noise, est_p, ctrl_kind, ctrl_p,
                     ctrl_adh_kind, ctrl_adh_p, record, metrics, axle_metrics, rows)
