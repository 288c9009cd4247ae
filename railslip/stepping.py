"""Advance one braking run sample by sample, with the torque command given from outside.

:func:`railslip.engine.run_kernel` closes the loop itself: its controller is one of
the registered kernels. Reinforcement-learning environments (:mod:`railslip.gym`)
and co-simulation (:mod:`railslip.fmi`) need the same run with the command coming
from outside, one control sample at a time. This module holds that stepping
once:

- :func:`advance` (compiled) moves one run by ``n`` control samples with a held
  torque command; it calls the same component kernels as the engine, in the same
  order (schedule, sensors and acceleration filter, actuator, observer, caliper
  disturbance, adhesion model, plant, metrics), so a command sequence equal to
  the one a registered controller issues gives the engine's run bit for bit;
- :class:`Stepper` holds the state of one run made from a
  :class:`~railslip.scenario.Scenario` and wraps :func:`advance`;
- :func:`advance_batch` (compiled, ``prange``) moves many runs in lock step, one
  command each, for vectorised environments; :class:`BatchStepper` holds them.
- :class:`ControllerStepper` runs a registered controller on measured values
  (as a policy, or inside the controller FMU).

The state of a run is a float vector with the named layout ``X_*`` below; the
measurement of the *next* sample (what a WSP sees before it decides) is part of
it, so the sensors' filters advance exactly once per sample. The actuator's dead
time ring buffer is kept in a separate array.

Like :mod:`railslip.engine`, this module is an engine template: its loops are
plain Python compiled by :func:`railslip.dispatch.compiled` against the
dispatchers generated from the component registries (``adhesion_step``,
``adhesion_limit``), so any registered adhesion model runs here too. Its loop
body repeats the engine's sample (the engine runs the controller inside the
loop; here the command comes from outside); ``tests/test_stepping.py`` holds
the two to the same result bit for bit for every registered controller.
"""
import sys

import numba
import numpy as np

from railslip._numba import kernel, parallel_kernel  # noqa: F401 (the generated module uses them)
from railslip.actuator import actuator_step
from railslip.controllers.base import STATE_SIZE
from railslip.engine import (M_DISTANCE, M_END, M_ENERGY, M_LOCKS, M_PEAK_SLIP, M_SLIP_MAE,
                             M_STATUS, M_STEPS, M_STOPPED, M_TIME, M_WORK)
from railslip.engine import (A_DELAY, A_LAG, A_MEAN, A_TMAX, METRICS, N_METRICS, P_B0, P_BGROWTH,
                     P_INERTIA, P_RADIUS, P_RESIST, P_SPEED0, P_TD_DECAY, P_TD_FREQ,
                     P_TD_RATIO, R_DT, R_LOCK, R_NOISE_DT, R_TAU_F, R_TAU_OBS, R_TMAX,
                     R_VSTOP, S_CTRL_LEVEL, S_LEVEL, S_MASS, S_NORMAL, S_SLIPREF, S_TIME,
                     STATUS_NONFINITE, STATUS_OK, STATUS_TIMEOUT)
from railslip.measurement import acceleration_filter
from railslip.observer import observer_step
from railslip.plant import bounded_random_force, disturbance_torque, plant_step, \
    viscous_coefficient
from railslip.slip import slip_ratio

# The generated dispatchers (railslip.dispatch); None until compiled.
adhesion_step = adhesion_steady = adhesion_limit = controller_step = None

KERNELS = ("_segment", "_n_steps", "_sense", "initial_state", "advance", "state_metrics",
           "_advance_one", "_reset_one", "advance_batch_serial")
"""Functions compiled as single-threaded kernels (see :mod:`railslip.engine`)."""
PARALLEL_KERNELS = ("advance_batch",)
INLINE_DISPATCH = True
"""The generated per-step dispatchers are inlined into these loops (railslip.dispatch)."""


def _kernels():
    """This module compiled for the components registered now."""
    from railslip.dispatch import compiled

    return compiled(sys.modules["railslip.stepping"])

# ---------------------------------------------------------------- state layout
STATE = ("k", "speed", "wheel_speed", "adhesion_state", "distance", "energy", "work",
         "slip_error_integral", "peak_slip", "locks", "locked", "stopped", "status",
         "end_time", "prev_acceleration", "segment", "lag_state", "filter_state",
         "observer_state", "done",
         # the measurement of the next sample (what the WSP sees now)
         "measured_speed", "measured_wheel_speed", "acceleration_estimate", "slip_ref",
         "controller_rail_level",
         # the last sample advanced
         "brake_torque", "brake_command", "slip_ratio", "adhesion_force", "adhesion_coefficient",
         "random_force", "running_resistance", "disturbance_torque", "mass", "normal_force",
         "rail_level", "viscous", "adhesion_torque_estimate")
"""Names of the entries of a run's state vector, in order (SI units)."""
(X_K, X_V, X_W, X_Z, X_DIST, X_ENERGY, X_WORK, X_SLIPERR, X_PEAK, X_LOCKS, X_LOCKED,
 X_STOPPED, X_STATUS, X_TEND, X_PREV_ACCEL, X_SEG, X_LAG, X_FILT, X_OBS, X_DONE,
 X_VM, X_WM, X_ACCEL, X_SLIPREF, X_CTRL_LEVEL,
 X_TORQUE, X_COMMAND, X_LAMBDA, X_FADH, X_MU, X_FRAND, X_FRES, X_TDIST, X_MASS, X_NORMAL,
 X_LEVEL, X_VISCOUS, X_TA_OBS) = range(len(STATE))
N_STATE = len(STATE)


def _segment(schedule, t, current):
    i = current
    while i + 1 < schedule.shape[0] and schedule[i + 1, S_TIME] <= t + 1e-12:
        i += 1
    return i


def _n_steps(run_p):
    return int(np.ceil(run_p[R_TMAX] / run_p[R_DT] - 1e-9))


def _sense(run_p, schedule, speed_noise, wheel_noise, x, scratch):
    """Schedule and measurement of sample ``x[X_K]`` (advances the acceleration filter).

    ``scratch`` is a one-element work array (the filter's state in the kernel's form).
    """
    k = int(x[X_K])
    dt = run_p[R_DT]
    t = k * dt
    seg = _segment(schedule, t, int(x[X_SEG]))
    x[X_SEG] = seg
    x[X_SLIPREF] = schedule[seg, S_SLIPREF]
    x[X_CTRL_LEVEL] = schedule[seg, S_CTRL_LEVEL]
    v_m = x[X_V] + (speed_noise[k] if k < speed_noise.size else 0.0)
    w_m = x[X_W] + (wheel_noise[k] if k < wheel_noise.size else 0.0)
    x[X_VM] = v_m
    x[X_WM] = w_m
    tau_f = run_p[R_TAU_F]
    if tau_f > 0.0:
        scratch[0] = x[X_FILT]
        x[X_ACCEL] = acceleration_filter(scratch, v_m, tau_f, dt)
        x[X_FILT] = scratch[0]
    else:
        x[X_ACCEL] = x[X_PREV_ACCEL]


def initial_state(run_p, plant_p, schedule, speed_noise, wheel_noise, x, act_buffer):
    """Fill ``x`` and ``act_buffer`` with the state at t = 0 and the first measurement."""
    x[:] = 0.0
    act_buffer[:] = 0.0
    v = plant_p[P_SPEED0]
    x[X_V] = v
    x[X_W] = v / plant_p[P_RADIUS]
    x[X_FILT] = v
    x[X_OBS] = -plant_p[P_INERTIA] / run_p[R_TAU_OBS] * x[X_W]
    x[X_MASS] = schedule[0, S_MASS]
    x[X_NORMAL] = schedule[0, S_NORMAL]
    x[X_LEVEL] = schedule[0, S_LEVEL]
    x[X_VISCOUS] = plant_p[P_B0]
    _sense(run_p, schedule, speed_noise, wheel_noise, x, np.empty(1))


def advance(run_p, plant_p, schedule, adh_kind, adh_p, noise, speed_noise, wheel_noise, act_p,
            x, act_buffer, command, n):
    """Advance one run by up to ``n`` control samples with the torque command held.

    Parameters are those of :func:`railslip.engine.run_kernel` (from
    :func:`railslip.simulation.kernel_inputs`), then the run's state ``x``
    (layout :data:`STATE`), its dead-time buffer and the command [N m]. Stops
    early when the run ends (stop speed, non-finite state or ``max_time``;
    ``x[X_DONE]`` becomes 1). Returns the number of samples advanced.
    """
    if x[X_DONE] != 0.0:
        return 0
    dt = run_p[R_DT]
    v_stop = run_p[R_VSTOP]
    lock_threshold = run_p[R_LOCK]
    noise_dt = run_p[R_NOISE_DT]
    tau_obs = run_p[R_TAU_OBS]
    radius = plant_p[P_RADIUS]
    inertia = plant_p[P_INERTIA]
    lag_f = act_p[A_LAG]
    lag_m = act_p[A_MEAN]
    t_cap = act_p[A_TMAX]
    n_steps = _n_steps(run_p)
    one = np.empty(1)
    done = 0
    for _ in range(n):
        k = int(x[X_K])
        t = k * dt
        seg = int(x[X_SEG])
        mass = schedule[seg, S_MASS]
        normal = schedule[seg, S_NORMAL]
        level = schedule[seg, S_LEVEL]
        lam_ref = x[X_SLIPREF]
        viscous = viscous_coefficient(plant_p[P_B0], plant_p[P_BGROWTH], t)
        v = x[X_V]
        w = x[X_W]
        w_m = x[X_WM]

        # actuator, observer, disturbance (engine steps 3)
        one[0] = x[X_LAG]
        torque = actuator_step(act_buffer, k, one, command, t_cap, lag_f, lag_m)
        x[X_LAG] = one[0]
        one[0] = x[X_OBS]
        ta_obs = observer_step(one, w_m, torque, inertia, plant_p[P_B0], tau_obs, dt)
        x[X_OBS] = one[0]
        t_dist = disturbance_torque(plant_p[P_TD_RATIO], plant_p[P_TD_DECAY],
                                    plant_p[P_TD_FREQ], t, torque)

        # adhesion and plant (engine step 4)
        j = int(t / noise_dt + 1e-9)
        # the random force scales with the normal force (its std is given at t = 0)
        f_rand = noise[j] * normal / schedule[0, S_NORMAL] if j < noise.size else 0.0
        f_res = plant_p[P_RESIST] * v * v
        wheel_linear = radius * w
        sigma = v - wheel_linear
        z_new, mu_star, dmu, dz = adhesion_step(adh_kind, adh_p, x[X_Z], sigma, wheel_linear, v,
                                                normal, level, dt)
        if f_rand != 0.0:
            f_rand = bounded_random_force(f_rand, normal * mu_star, normal * adhesion_limit(
                adh_kind, adh_p, abs(sigma), level))
        v_new, w_new, dsig, f_adh, f_rand = plant_step(
            v, w, mass, inertia, radius, viscous, normal, mu_star, dmu, f_rand, f_res, torque,
            t_dist, dt)
        x[X_Z] = z_new + dz * dsig
        lam = slip_ratio(v, wheel_linear)

        x[X_TORQUE] = torque
        x[X_COMMAND] = command
        x[X_LAMBDA] = lam
        x[X_FADH] = f_adh + f_rand
        x[X_MU] = f_adh / normal if normal > 0.0 else 0.0
        x[X_FRAND] = f_rand
        x[X_FRES] = f_res
        x[X_TDIST] = t_dist
        x[X_MASS] = mass
        x[X_NORMAL] = normal
        x[X_LEVEL] = level
        x[X_VISCOUS] = viscous
        x[X_TA_OBS] = ta_obs

        # metrics over the step (engine step 5)
        frac = 1.0
        stopped = False
        if v_new <= v_stop:
            frac = (v - v_stop) / (v - v_new) if v > v_new else 0.0
            stopped = True
        h = frac * dt
        x[X_DIST] += h * (v + (v + frac * (v_new - v))) * 0.5
        x[X_ENERGY] += h * torque * torque
        x[X_WORK] += h * torque * 0.5 * (w + (w + frac * (w_new - w)))
        x[X_SLIPERR] += h * abs(lam - lam_ref)
        if lam > x[X_PEAK]:
            x[X_PEAK] = lam
        if x[X_LOCKED] == 0.0 and lam >= lock_threshold:
            x[X_LOCKS] += 1.0
            x[X_LOCKED] = 1.0
        elif x[X_LOCKED] != 0.0 and lam < 0.9 * lock_threshold:
            x[X_LOCKED] = 0.0
        x[X_PREV_ACCEL] = (v_new - v) / dt
        x[X_V] = v_new
        x[X_W] = w_new
        x[X_TEND] = t + h
        x[X_K] = k + 1
        done += 1
        if not (np.isfinite(v_new) and np.isfinite(w_new) and np.isfinite(x[X_Z])
                and np.isfinite(mu_star) and np.isfinite(command)):
            x[X_STATUS] = STATUS_NONFINITE
            x[X_DONE] = 1.0
            break
        if stopped:
            x[X_STOPPED] = 1.0
            x[X_DONE] = 1.0
            break
        if k + 1 >= n_steps:
            x[X_STATUS] = STATUS_TIMEOUT
            x[X_DONE] = 1.0
            break
        _sense(run_p, schedule, speed_noise, wheel_noise, x, one)
    return done


def state_metrics(x, metrics):
    """The metric vector of :data:`railslip.layouts.METRICS` from a run's state."""
    stopped = x[X_STOPPED] != 0.0
    t_end = x[X_TEND]
    metrics[M_STOPPED] = 1.0 if stopped else 0.0
    metrics[M_TIME] = t_end if stopped else np.nan
    metrics[M_DISTANCE] = x[X_DIST] if stopped else np.nan
    metrics[M_ENERGY] = x[X_ENERGY]
    metrics[M_WORK] = x[X_WORK]
    metrics[M_SLIP_MAE] = x[X_SLIPERR] / t_end if t_end > 0.0 else np.nan
    metrics[M_PEAK_SLIP] = x[X_PEAK]
    metrics[M_LOCKS] = x[X_LOCKS]
    metrics[M_END] = t_end
    metrics[M_STEPS] = x[X_K]
    metrics[M_STATUS] = x[X_STATUS] if x[X_DONE] != 0.0 else STATUS_OK


# ---------------------------------------------------------------- one run
class Stepper:
    """One braking run of a scenario, advanced by commands from outside.

    Parameters
    ----------
    scenario : Scenario
        What to simulate; its controller only sets the reference slips (the
        ``slip_ref`` a WSP is given), the command comes from :meth:`step`.

    Examples
    --------
    >>> st = Stepper(get_scenario("paper-section7", controller="pi", design_model="beam"))
    >>> while not st.done:
    ...     st.step(2000.0)          # N m, held for one control sample
    >>> st.metrics()["braking_distance_m"]
    """

    def __init__(self, scenario):
        from .simulation import kernel_inputs

        self.scenario = scenario
        inputs, _ = kernel_inputs(scenario, record=False)
        (self.run_p, self.plant_p, self.schedule, self.adh_kind, self.adh_p, self.noise,
         self.speed_noise, self.wheel_noise, self.act_p, *_) = inputs
        self.dt = float(self.run_p[R_DT])
        self.max_torque = float(self.act_p[A_TMAX])
        self.x = np.zeros(N_STATE)
        self.act_buffer = np.zeros(int(self.act_p[A_DELAY]) + 1)
        self.reset()

    def reset(self):
        """Back to t = 0 (the same noise: the scenario's seed)."""
        _kernels().initial_state(self.run_p, self.plant_p, self.schedule, self.speed_noise,
                                 self.wheel_noise, self.x, self.act_buffer)

    def step(self, command, samples=1):
        """Advance by ``samples`` control samples with ``command`` [N m] held.

        Returns the number of samples advanced (fewer when the run ends).
        """
        return _kernels().advance(self.run_p, self.plant_p, self.schedule, self.adh_kind,
                                  self.adh_p, self.noise, self.speed_noise, self.wheel_noise,
                                  self.act_p, self.x, self.act_buffer, float(command),
                                  int(samples))

    @property
    def done(self):
        """Whether the run has ended (stop speed reached, non-finite state or max_time)."""
        return self.x[X_DONE] != 0.0

    @property
    def time(self):
        """Time of the next sample [s] (the end time once done)."""
        return float(self.x[X_TEND]) if self.done else float(self.x[X_K]) * self.dt

    def __getitem__(self, name):
        """State entry by name (see :data:`STATE`)."""
        return float(self.x[STATE.index(name)])

    def state(self):
        """The state as a dict of named values."""
        return dict(zip(STATE, self.x.tolist()))

    def metrics(self):
        """Metrics of the run so far, as :func:`railslip.simulate` gives them at the end."""
        out = np.zeros(N_METRICS)
        _kernels().state_metrics(self.x, out)
        return dict(zip(METRICS, out.tolist()))


# ---------------------------------------------------------------- many runs in lock step
def _advance_one(i, run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                 noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, x, buf, buf_off,
                 commands, n, advanced):
    advanced[i] = advance(run_p[i], plant_p[i], schedule[sched_off[i]:sched_off[i + 1]],
                          adh_kind[i], adh_p[adh_off[i]:adh_off[i + 1]],
                          noise[noise_off[i]:noise_off[i + 1]],
                          speed_noise[sn_off[i]:sn_off[i + 1]],
                          wheel_noise[wn_off[i]:wn_off[i + 1]], act_p[i], x[i],
                          buf[buf_off[i]:buf_off[i + 1]], commands[i], n)


def _reset_one(i, run_p, plant_p, schedule, sched_off, speed_noise, sn_off, wheel_noise,
               wn_off, x, buf, buf_off):
    initial_state(run_p[i], plant_p[i], schedule[sched_off[i]:sched_off[i + 1]],
                  speed_noise[sn_off[i]:sn_off[i + 1]], wheel_noise[wn_off[i]:wn_off[i + 1]],
                  x[i], buf[buf_off[i]:buf_off[i + 1]])


def advance_batch(run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                  noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, x, buf, buf_off,
                  commands, n, advanced):
    """Advance every run of a packed batch by ``n`` samples with its own held command."""
    for i in numba.prange(x.shape[0]):
        _advance_one(i, run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                     noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, x, buf,
                     buf_off, commands, n, advanced)


def advance_batch_serial(run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                         noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, x, buf,
                         buf_off, commands, n, advanced):
    """:func:`advance_batch` in the calling thread (small batches: no thread start-up)."""
    for i in range(x.shape[0]):
        _advance_one(i, run_p, plant_p, schedule, sched_off, adh_kind, adh_p, adh_off, noise,
                     noise_off, speed_noise, sn_off, wheel_noise, wn_off, act_p, x, buf,
                     buf_off, commands, n, advanced)


class BatchStepper:
    """Many runs advanced in lock step by one compiled call per control interval.

    Parameters
    ----------
    scenarios : sequence of Scenario
        One per run; any mix of models and settings.
    parallel : bool
        Use numba's thread pool (``True``) or the calling thread (``False``, the
        default: one control interval of a run is ~10 samples, a few microseconds,
        too little work per thread wake-up on a small shared machine; see
        docs/performance.md).

    Runs are replaced one at a time with :meth:`set_scenario` (a vector
    environment's reset).
    """

    def __init__(self, scenarios, parallel=False):
        self.scenarios = list(scenarios)
        if not self.scenarios:
            raise ValueError("BatchStepper needs at least one scenario")
        self.parallel = parallel
        self._pack()
        self.x = np.zeros((self.size, N_STATE))
        self.advanced = np.zeros(self.size, dtype=np.int64)
        for i in range(self.size):
            self.reset(i)

    def _pack(self):
        from .batch import PackedBatch
        from .simulation import kernel_inputs

        if not hasattr(self, "_inputs"):
            self._inputs = [kernel_inputs(sc, record=False)[0] for sc in self.scenarios]
        self.packed = PackedBatch(self._inputs, [0] * self.size)
        delays = [int(self.packed.act_p[i, A_DELAY]) + 1 for i in range(self.size)]
        self.buf_off = np.zeros(self.size + 1, dtype=np.int64)
        np.cumsum(delays, out=self.buf_off[1:])
        old = getattr(self, "buf", None)
        old_off = getattr(self, "_old_buf_off", None)
        self.buf = np.zeros(int(self.buf_off[-1]))
        if old is not None:  # keep the buffers of the runs not replaced
            for i in range(self.size):
                a, b = old_off[i], old_off[i + 1]
                if b - a == self.buf_off[i + 1] - self.buf_off[i]:
                    self.buf[self.buf_off[i]:self.buf_off[i + 1]] = old[a:b]
        self._old_buf_off = self.buf_off.copy()
        self.dt = self.packed.run_p[:, R_DT].copy()
        self.max_torque = self.packed.act_p[:, A_TMAX].copy()

    def _replace_in_place(self, i, inputs):
        """Write run ``i``'s new inputs into the packed arrays if every length matches."""
        from .batch import _FIELDS, _RAGGED

        p = self.packed
        new = dict(zip(_FIELDS, inputs))
        if int(new["act_p"][A_DELAY]) + 1 != self.buf_off[i + 1] - self.buf_off[i]:
            return False
        for name in _RAGGED:
            off = getattr(p, name + "_off")
            if np.asarray(new[name]).shape[0] != off[i + 1] - off[i]:
                return False
        for name in _RAGGED:
            off = getattr(p, name + "_off")
            getattr(p, name)[off[i]:off[i + 1]] = new[name]
        for name in ("run_p", "plant_p", "act_p", "adh_kind", "ctrl_kind", "ctrl_adh_kind"):
            getattr(p, name)[i] = new[name]
        self.dt[i] = p.run_p[i, R_DT]
        self.max_torque[i] = p.act_p[i, A_TMAX]
        return True

    @property
    def size(self):
        return len(self.scenarios)

    def set_scenario(self, i, scenario):
        """Replace run ``i`` by a new run of ``scenario``, at t = 0.

        Its inputs are written in place when their lengths match the old run's
        (same schedule rows, noise lengths, dead time); otherwise the batch is
        repacked from the kept inputs.
        """
        from .simulation import kernel_inputs

        inputs, _ = kernel_inputs(scenario, record=False)
        self.scenarios[i] = scenario
        self._inputs[i] = inputs
        if not self._replace_in_place(i, inputs):
            self._pack()
        self.reset(i)

    def reset(self, i):
        """Run ``i`` back to t = 0."""
        p = self.packed
        _kernels()._reset_one(i, p.run_p, p.plant_p, p.schedule, p.schedule_off, p.speed_noise,
                   p.speed_noise_off, p.wheel_noise, p.wheel_noise_off, self.x, self.buf,
                   self.buf_off)

    def step(self, commands, samples=1):
        """Advance every run by ``samples`` samples with its command [N m] held.

        Runs already done do not move. Returns the samples each run advanced.
        """
        p = self.packed
        commands = np.asarray(commands, dtype=float)
        if commands.shape != (self.size,):
            commands = np.broadcast_to(commands, (self.size,))
        commands = np.ascontiguousarray(commands)
        k = _kernels()
        fn = k.advance_batch if self.parallel else k.advance_batch_serial
        fn(p.run_p, p.plant_p, p.schedule, p.schedule_off, p.adh_kind, p.adh_p, p.adh_p_off,
           p.noise, p.noise_off, p.speed_noise, p.speed_noise_off, p.wheel_noise,
           p.wheel_noise_off, p.act_p, self.x, self.buf, self.buf_off, commands,
           int(samples), self.advanced)
        return self.advanced

    @property
    def done(self):
        return self.x[:, X_DONE] != 0.0

    def metrics(self, i):
        out = np.zeros(N_METRICS)
        _kernels().state_metrics(self.x[i], out)
        return dict(zip(METRICS, out.tolist()))


# ---------------------------------------------------------------- a registered controller
class ControllerStepper:
    """A registered controller run on measured values, one sample at a time.

    The controller's own compiled step (its class's ``step``) with its own state; used as a policy of :mod:`railslip.gym` and inside the
    controller FMU of :mod:`railslip.fmi`.

    Parameters
    ----------
    scenario : Scenario
        Gives the controller, its design model, the vehicle it is tuned for,
        ``dt``, the torque limit and the schedule of reference slips.
    dt : float, optional
        Controller sample [s] (its integrators' step); default the scenario's ``dt``.
    """

    def __init__(self, scenario, dt=None):
        from railslip.simulation import check_components

        sc = scenario
        ctrl = sc.controller
        check_components(sc)  # refuses an unregistered controller or design model
        self.scenario = sc
        self.kind = ctrl.kind
        self.p = ctrl.parameters(sc.vehicle, sc.initial_normal_force)
        self.step_fn = type(ctrl).step
        design = ctrl.design_model if ctrl.uses_design_mu else None
        self.design_step = type(design).step if design is not None else None
        self.design_p = design.parameters() if design is not None else None
        self.design_normal = float(ctrl.design_normal_force(sc.initial_normal_force))
        self.dt = float(sc.dt if dt is None else dt)
        self.radius = float(sc.vehicle.wheel_radius)
        self.max_torque = float(sc.actuator.max_torque)
        self.tau_f = float(sc.sensors.acceleration_time_constant)
        self.schedule = sc.schedule()
        self.reset()

    def reset(self):
        self.state = np.zeros(STATE_SIZE)
        self.design_z = 0.0
        self.filter = np.zeros(1)
        self.filter[0] = self.scenario.initial_speed
        self._seg = 0

    def reference(self, time):
        """``(slip_ref, rail level known to the controller)`` at ``time`` [s]."""
        self._seg = int(_kernels()._segment(self.schedule, float(time), self._seg))
        row = self.schedule[self._seg]
        return float(row[S_SLIPREF]), float(row[S_CTRL_LEVEL])

    def filter_speed(self, measured_speed):
        """Advance the acceleration filter ``s/(tau_f s + 1)`` by one sample [m/s^2].

        With ``tau_f = 0`` (an ideal sensor) the caller passes the acceleration itself.
        """
        return float(acceleration_filter(self.filter, float(measured_speed), self.tau_f,
                                         self.dt))

    def command(self, speed, wheel_speed, acceleration, slip_ref, rail_level):
        """One controller sample from measured values; returns the torque command [N m].

        As in the engine, the design model (if the controller reads it) is stepped on
        the measured slip first, and its coefficient handed to the controller's step.
        """
        speed, wheel_speed = float(speed), float(wheel_speed)
        design_mu = np.nan
        if self.design_step is not None:
            wl = self.radius * wheel_speed
            self.design_z, design_mu, _, _ = self.design_step(
                self.design_p, self.design_z, speed - wl, wl, speed, self.design_normal,
                float(rail_level), self.dt)
        u, _, _ = self.step_fn(self.p, self.state, design_mu, self.dt, speed, wheel_speed,
                               float(acceleration), float(slip_ref), float(rail_level),
                               self.radius, self.max_torque)
        return float(u)


__all__ = ["BatchStepper", "ControllerStepper", "N_STATE", "STATE", "Stepper"]
