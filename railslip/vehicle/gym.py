"""``railslip/VehicleWSP-v0``: the braked N-axle vehicle as a Gymnasium environment.

The vehicle of :mod:`railslip.vehicle` (one body, N braked wheelsets, a track,
no speed sensor) under a learned wheel-slip-protection unit that commands every
axle's brake. Each step is one control interval advanced by
:class:`railslip.vehicle.stepping.VehicleStepper` (the vehicle engine's own
sample with the controllers' commands from outside). Registered by
``import railslip.gym`` (:data:`railslip.gym.ENVIRONMENTS`); see docs/gym.md.

Requires the ``gym`` extra: ``pip install "railslip[gym]"``.
"""
import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised without the extra
    raise ImportError("railslip.vehicle.gym needs Gymnasium >= 1.0: pip install "
                      "\"railslip[gym]\"") from exc

from ..slip import slip_ratio
from ..units import GRAVITY
from ..validation import check_number
from .model import VehicleScenario
from .stepping import (J_COMMAND, J_LOCKS, J_SLIPERR, J_TORQUE, J_WM, K_ACCEL, K_CTRL_LEVEL,
                       K_DONE, K_SLIPREF, K_STATUS, K_STOPPED, K_TEND, K_V, K_VEST,
                       VehicleControllerStepper, VehicleStepper)

VEHICLE_OBSERVATIONS = ("speed_estimate_m_s", "wheel_speed_m_s", "slip_ratio",
                        "deceleration_m_s2", "brake_torque_Nm", "brake_command_Nm",
                        "slip_ratio_ref")
"""Columns of the observation, one row per axle (leading first); all measured by or
known to the WSP. The vehicle-wide entries (speed estimate, deceleration, reference
slip) repeat on every row, so each row is that axle's whole view."""
N_VOBS = len(VEHICLE_OBSERVATIONS)

VEHICLE_SCENARIO_CHOICES = ("paper-vehicle", "all-axle-slide")
"""Named vehicle scenarios documented for the environment (any registered name works)."""


class VehicleWSPEnv(gymnasium.Env):
    """A braking run of an N-axle vehicle under a learned WSP acting on every axle.

    Parameters
    ----------
    scenario : str or VehicleScenario
        A registered vehicle scenario (``"paper-vehicle"``, the default: the
        paper's Section 7 case on 4 axles with the fastest-axle speed estimate;
        ``"all-axle-slide"``: every axle meets a long low-adhesion patch), or a
        :class:`~railslip.vehicle.model.VehicleScenario`. Its controller only gives
        the reference slips the WSP is told.
    scenario_options : dict, optional
        Options of the named scenario's factory (``estimator``, ``controller``,
        ``design_model``, ``level``, ...; see :mod:`railslip.vehicle.presets`).
    control_interval : float or None
        Time between two actions [s], a whole number of the run's ``dt`` (default
        0.01 s; ``None``: every sample).
    noise_seed : {"per-run", "base"}
        ``"per-run"`` (default): every episode draws its own seed of the random
        adhesion force and sensor noise from ``reset(seed=...)``; ``"base"``: the
        scenario's own seed every episode.
    decel_weight, slip_weight, lock_penalty : float
        Reward weights (below).
    dtype : numpy float type
        Of observations and actions (float32; float64 for exact replay).
    config : dict or str, optional
        A vehicle configuration (what ``railslip simulate`` runs as a vehicle, as a
        dict or a TOML path) instead of ``scenario``; with ``randomize`` its keys
        are drawn per episode.
    randomize : dict, optional
        The sweep spec language's ``grid`` and ``monte_carlo`` lists over ``config``'s
        keys (docs/sweeps.md, "Vehicle sweeps"), and optionally ``noise_seed``;
        ``reset(seed=...)`` seeds the draws. ``vehicle.axle_count`` cannot vary.

    Notes
    -----
    Observation: ``Box(-inf, inf, (axles, 7))``, columns :data:`VEHICLE_OBSERVATIONS`.
    Action: ``Box(-1, 1, (axles,))``, axle ``i``'s entry mapped linearly onto a
    torque command in ``[0, T_max,i]`` N m. Reward of a step of length ``h``
    (shorter at the stop), with the true speeds and slips::

        r = decel_weight * (v_start - v_end) / (g h)
            - slip_weight * sum_i (1/h) integral |lambda_i - lambda_ref| dt
            - lock_penalty * sum_i (new locks of axle i)

    The episode terminates at the stop speed (or a non-finite state) and is
    truncated at the scenario's ``max_time``; ``info["metrics"]`` and
    ``info["axle_metrics"]`` then hold :func:`~railslip.vehicle.simulate_vehicle`'s.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario="paper-vehicle", scenario_options=None, control_interval=0.01,
                 noise_seed="per-run", decel_weight=1.0, slip_weight=1.0, lock_penalty=10.0,
                 dtype=np.float32, render_mode=None, config=None, randomize=None):
        from .presets import get_vehicle_scenario

        if render_mode is not None:
            raise ValueError(f"render_mode: none is supported, got {render_mode!r}")
        self._source = None
        if config is not None or randomize is not None:
            # a vehicle configuration (dict or TOML path) and sweep axes drawn per episode
            from ..gym import _ScenarioSource

            if config is None:
                raise ValueError("randomize: needs config, a vehicle configuration (dict or "
                                 "TOML path) whose keys the axes name")
            if scenario_options:
                raise ValueError("scenario_options: not with config")
            if randomize is not None and "noise_seed" not in dict(randomize):
                randomize = {**dict(randomize), "noise_seed": noise_seed}
            self._source = _ScenarioSource(config, randomize or {"noise_seed": noise_seed},
                                           kinds=("vehicle",))
            if self._source.plan.kind != "vehicle":
                raise ValueError("config: not a vehicle configuration (give [vehicle] "
                                 "axle_count or [[vehicle.axles]], [track] or [estimator])")
            for axis in self._source.plan.axes:
                if axis == "vehicle.axle_count":
                    raise ValueError("randomize: vehicle.axle_count cannot vary: it sets the "
                                     "spaces' shapes")
            scenario = self._source.example
        if isinstance(scenario, VehicleScenario):
            if scenario_options:
                raise ValueError("scenario_options: only with a scenario name, not a "
                                 "VehicleScenario object")
            base = scenario
        elif isinstance(scenario, str):
            base = get_vehicle_scenario(scenario, **dict(scenario_options or {}))
        else:
            raise TypeError("scenario: a vehicle scenario name or a VehicleScenario, got "
                            f"{type(scenario).__name__}")
        self.base_scenario = base
        if noise_seed not in ("per-run", "base"):
            raise ValueError(f"noise_seed: 'per-run' or 'base', got {noise_seed!r}")
        self.noise_seed = noise_seed
        self.dt = float(base.dt)
        if control_interval is None:
            control_interval = self.dt
        n = int(round(control_interval / self.dt))
        if n < 1 or abs(n * self.dt - control_interval) > 1e-9 * max(1.0, control_interval):
            raise ValueError(f"control_interval: a whole number of run.dt ({self.dt} s), got "
                             f"{control_interval}")
        self.samples = n
        self.control_interval = n * self.dt
        self.weights = np.array([check_number(name, value) for name, value in (
            ("decel_weight", decel_weight), ("slip_weight", slip_weight),
            ("lock_penalty", lock_penalty))])
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float32, np.float64):
            raise ValueError(f"dtype: float32 or float64, got {self.dtype}")
        self.axle_count = base.vehicle.axle_count
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.axle_count, N_VOBS),
                                            dtype=self.dtype)
        self.action_space = spaces.Box(-1.0, 1.0, (self.axle_count,), dtype=self.dtype)
        self.scenario = None
        self.stepper = None

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        sc = self.base_scenario
        if self._source is not None:  # drawn from the configuration and its axes
            sc = self._source.draw(self.np_random)
        elif self.noise_seed == "per-run":
            sc = sc.replace(seed=int(self.np_random.integers(2 ** 63 - 1)))
        self.scenario = sc
        self.stepper = VehicleStepper(sc)
        self._mark()
        return self._observe(), self._info(False)

    def step(self, action):
        if self.stepper is None:
            raise RuntimeError("call reset() before step()")
        st = self.stepper
        a = np.clip(np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
        if a.shape != (self.axle_count,):
            raise ValueError(f"action: one value per axle ({self.axle_count}), got shape "
                             f"{np.shape(action)}")
        st.step(0.5 * (a + 1.0) * st.max_torque, self.samples)
        reward = self._reward()
        self._mark()
        xv = st.xv
        done = xv[K_DONE] != 0.0
        terminated = bool(done and (xv[K_STOPPED] != 0.0 or xv[K_STATUS] == 1))
        truncated = bool(done and not terminated)
        return self._observe(), reward, terminated, truncated, self._info(done)

    # ------------------------------------------------------------------ parts
    def _mark(self):
        st = self.stepper
        self._prev = (st.xv[K_V], st.xv[K_TEND], st.xa[:, J_SLIPERR].copy(),
                      st.xa[:, J_LOCKS].copy())

    def _reward(self):
        st = self.stepper
        v0, t0, slip_err0, locks0 = self._prev
        h = st.xv[K_TEND] - t0
        if h <= 0.0:
            return 0.0
        w = self.weights
        decel = (v0 - st.xv[K_V]) / h
        slip_error = float(np.sum(st.xa[:, J_SLIPERR] - slip_err0)) / h
        locks = float(np.sum(st.xa[:, J_LOCKS] - locks0))
        return float(w[0] * decel / GRAVITY - w[1] * slip_error - w[2] * locks)

    def _observe(self):
        st = self.stepper
        xv, xa = st.xv, st.xa
        v_est = xv[K_VEST]
        obs = np.empty((self.axle_count, N_VOBS))
        wheel = st.nominal_radius * xa[:, J_WM]
        obs[:, 0] = v_est
        obs[:, 1] = wheel
        obs[:, 2] = [slip_ratio(v_est, float(wl)) for wl in wheel]
        obs[:, 3] = -xv[K_ACCEL]
        obs[:, 4] = xa[:, J_TORQUE]
        obs[:, 5] = xa[:, J_COMMAND]
        obs[:, 6] = xv[K_SLIPREF]
        return obs.astype(self.dtype)

    def _info(self, end):
        info = {"time_s": self.stepper.time,
                "controller_rail_level": float(self.stepper.xv[K_CTRL_LEVEL])}
        if end:
            result = self.stepper.result()
            info["metrics"] = result.metrics
            info["axle_metrics"] = result.axle_metrics
        return info

    def metrics(self):
        """The vehicle's metrics of the current episode so far."""
        return self.stepper.metrics()


class VehicleControllerPolicy:
    """Each axle's registered controller (PI, ASMC, ...) as a policy of :class:`VehicleWSPEnv`.

    It reads the observation (speed estimate, measured wheel speeds, deceleration,
    reference slip) and ``info["controller_rail_level"]``, runs every axle's
    controller instance (:class:`~railslip.vehicle.stepping.VehicleControllerStepper`)
    at the environment's control interval and returns the action.

    Parameters
    ----------
    env : VehicleWSPEnv
        After ``reset``; call :meth:`reset` at the start of every episode.
    controller : Controller, optional
        Default: the scenario's own controller.
    """

    def __init__(self, env, controller=None):
        self.env = env.unwrapped
        self.controller = controller
        self._stepper = None

    def reset(self):
        sc = self.env.scenario
        if sc is None:
            raise RuntimeError("reset the environment before the policy")
        if self.controller is not None:
            sc = sc.replace(controller=self.controller)
        self._stepper = VehicleControllerStepper(sc, dt=self.env.control_interval)

    def __call__(self, observation, info):
        if self._stepper is None:
            self.reset()
        cs = self._stepper
        obs = np.asarray(observation, dtype=float)
        u = cs.command(obs[0, 0], obs[:, 1] / cs.nominal_radius, -obs[0, 3], obs[0, 6],
                       info["controller_rail_level"])
        a = 2.0 * np.clip(u, 0.0, cs.max_torque) / cs.max_torque - 1.0
        return a.astype(self.env.action_space.dtype)


__all__ = ["N_VOBS", "VEHICLE_OBSERVATIONS", "VehicleControllerPolicy", "VehicleWSPEnv"]
