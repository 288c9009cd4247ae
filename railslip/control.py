"""python-control models of the braked wheel, its actuator and its slip controllers.

Needs the optional extra ``railslip[control]`` (python-control >= 0.10).

The same equations as the compiled engine, written in python-control's
conventions: one dynamics signature ``updfcn(t, x, u, params)`` and signals
addressed by name.

* :func:`plant`: the quarter model (3)-(4) with a chosen adhesion model, as a
  :class:`control.NonlinearIOSystem`. States ``speed`` [m/s], ``wheel_speed``
  [rad/s] and, for a LuGre-family model (bristle, LuGre, Dahl), its mean
  bristle deflection ``deflection`` [m], eqs. (11)-(24); input
  ``brake_torque`` [N m]; outputs ``speed``, ``wheel_speed``, ``slip_velocity``
  [m/s], ``slip_ratio`` [-] and ``adhesion_coefficient`` [-].
* :func:`linearize`: its linearisation at an operating point (speed, slip
  ratio, rail level) as a :class:`control.StateSpace`.
* :func:`actuator`: ``exp(-T_dead s) / (T_lag s + 1)`` with the dead time as a
  Pade approximation of a stated order (the engine uses an exact delay).
* :func:`pi_controller`, :func:`asmc_controller` and :func:`closed_loop`: the
  nonlinear closed loop with PI (Sec. 7) or ASMC (33)-(49).
* :func:`loop_transfer`: the loop transfer function of the PI or ASMC slip loop
  at an operating point, from the linearised plant, and :func:`design_loop`, the
  one-state loop of :mod:`railslip.design`, the same loop as
  ``railslip.design.pi_loop`` / ``asmc_loop`` with a Pade dead time (tested to
  agree to 1e-6 in margins).

Differences from the engine (``railslip.simulate``), all stated where they
apply: continuous time (no sampling), Pade instead of an exact dead time, the
ASMC's modelled adhesion torque from its design model's *steady* curve, a
constant normal force and mass, no random force, no caliper vibration, no
sensor noise, and no wheel-lock logic (valid while the wheel turns).
"""
import numpy as np

from .actuator import Actuator
from .adhesion import AdhesionModel, get_adhesion_model
from .plant import Vehicle
from .slip import MIN_SPEED
from .validation import check_number

try:  # optional extra: railslip[control]
    import control as ct
except ImportError:  # pragma: no cover - exercised only without the extra
    ct = None

INSTALL_HINT = 'railslip.control needs python-control: pip install "railslip[control]"'

PLANT_OUTPUTS = ["speed", "wheel_speed", "slip_velocity", "slip_ratio", "adhesion_coefficient"]
"""Outputs of :func:`plant`, in order."""

def _require():
    if ct is None:
        raise ImportError(INSTALL_HINT)
    return ct


def _model(adhesion):
    return adhesion if isinstance(adhesion, AdhesionModel) else get_adhesion_model(adhesion)


def _check_order(pade_order):
    if isinstance(pade_order, bool) or not isinstance(pade_order, (int, np.integer)) \
            or not 1 <= pade_order <= 20:
        raise ValueError(f"pade_order must be a whole number in [1, 20], got {pade_order!r}")
    return int(pade_order)


# ---------------------------------------------------------------- the plant
def adhesion_coefficient(model, deflection, slip_velocity, wheel_linear_speed, speed,
                         normal_force, rail_level, quasi_static=False):
    """Adhesion coefficient mu and the deflection rate dz/dt of a model at one state.

    Parameters
    ----------
    model : AdhesionModel
        The adhesion model.
    deflection : float
        Mean bristle deflection z [m] (ignored for static models or ``quasi_static``).
    slip_velocity : float
        sigma = v - r w [m/s].
    wheel_linear_speed : float
        r w [m/s].
    speed : float
        Vehicle speed v [m/s].
    normal_force : float
        N [N].
    rail_level : float
        Friction-level factor of the rail [-].
    quasi_static : bool
        Use the steady curve (no internal state).

    Returns
    -------
    (float, float)
        ``(mu, dz_dt)``; ``dz_dt`` [m/s] is 0 for a static model.

    Notes
    -----
    LuGre family (eqs. 11, 13, 16, 22)::

        dz/dt = sigma - sigma0 |sigma| z / g(sigma) - kappa |r w| z
        mu    = sigma0 z + sigma1 dz/dt + sigma2 sigma
    """
    p = model.parameters()
    cls = type(model)
    if not model.dynamic or quasi_static:
        mu = cls.steady(p, slip_velocity, wheel_linear_speed, max(speed, MIN_SPEED),
                        normal_force, rail_level)
        return float(mu), 0.0
    mu, dz = cls.derivative(p, deflection, slip_velocity, wheel_linear_speed, speed,
                            normal_force, rail_level)
    return float(mu), float(dz)


def plant(adhesion="bristle", vehicle=None, normal_force=34.5e3, rail_level=1.0,
          quasi_static=False, name="plant"):
    """The quarter model of a braked wheel, eqs. (1)-(4), as a NonlinearIOSystem.

    ::

        J dw/dt = -B(t) w + r F_a - T_b        (3)
        M dv/dt = -F_a - F_r(v)                (4)
        F_a = mu N,  B(t) = B_0 exp(b t),  F_r = c_r v^2

    Parameters
    ----------
    adhesion : AdhesionModel or str
        The plant's adhesion model (name or instance).
    vehicle : Vehicle, optional
        Mass, wheel radius and inertia, B(t) and running resistance; default
        :class:`~railslip.plant.Vehicle`.
    normal_force : float
        N [N] (default 34.5 kN, the paper's wheel load).
    rail_level : float
        Friction-level factor of the rail [-].
    quasi_static : bool
        Replace a dynamic model's state by its steady curve (two states only).
    name : str
        The system's name in interconnections.

    Returns
    -------
    control.NonlinearIOSystem
        States ``speed``, ``wheel_speed`` (and ``deflection`` for a dynamic
        model), input ``brake_torque``, outputs :data:`PLANT_OUTPUTS`. The
        parameters ``mass``, ``normal_force``, ``rail_level`` and
        ``viscous_friction`` can be changed per call through ``params``.
    """
    ct = _require()
    model = _model(adhesion)
    vehicle = Vehicle() if vehicle is None else vehicle
    check_number("normal_force", normal_force, low=0, low_open=True)
    check_number("rail_level", rail_level, low=0, low_open=True)
    dynamic = model.dynamic and not quasi_static
    radius, inertia = vehicle.wheel_radius, vehicle.wheel_inertia
    growth, c_r = vehicle.viscous_growth, vehicle.running_resistance

    def forces(x, params):
        v, w = x[0], x[1]
        wheel_linear = radius * w
        sigma = v - wheel_linear
        mu, dz = adhesion_coefficient(model, x[2] if dynamic else 0.0, sigma, wheel_linear, v,
                                      params["normal_force"], params["rail_level"], quasi_static)
        return v, w, sigma, mu, dz

    def updfcn(t, x, u, params):
        v, w, sigma, mu, dz = forces(x, params)
        force = mu * params["normal_force"]
        viscous = params["viscous_friction"] * np.exp(growth * t)
        dw = (-viscous * w + radius * force - u[0]) / inertia          # (3)
        dv = (-force - c_r * v * v) / params["mass"]                     # (4)
        return [dv, dw, dz] if dynamic else [dv, dw]

    def outfcn(t, x, u, params):
        v, w, sigma, mu, _ = forces(x, params)
        return [v, w, sigma, sigma / max(v, MIN_SPEED), mu]

    states = ["speed", "wheel_speed"] + (["deflection"] if dynamic else [])
    params = dict(mass=vehicle.mass, normal_force=float(normal_force),
                  rail_level=float(rail_level), viscous_friction=vehicle.viscous_friction)
    return ct.nlsys(updfcn, outfcn, states=states, inputs=["brake_torque"],
                    outputs=PLANT_OUTPUTS, params=params, name=name)


def operating_point(sys, speed, slip_ratio, params=None):
    """State and brake torque that hold ``slip_ratio`` at ``speed`` on ``sys``.

    The deflection (dynamic models) is at its steady state for that slip; the
    torque makes the wheel decelerate with the vehicle, ``r dw/dt = (1 - lambda)
    dv/dt``, so the slip ratio stays constant.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A system made by :func:`plant`.
    speed : float
        Vehicle speed [m/s].
    slip_ratio : float
        Slip ratio [-].
    params : dict, optional
        Parameters of ``sys`` to change.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``(x0, u0)``.
    """
    _require()
    check_number("speed", speed, low=0, low_open=True)
    check_number("slip_ratio", slip_ratio, 0.0, 1.0, high_open=True)
    p = {**sys.params, **(params or {})}
    # r from the kinematics: the outputs at a probe state with w = 1 rad/s
    x = np.zeros(sys.nstates)
    x[0], x[1] = speed, 1.0
    probe = sys.output(0.0, x, [0.0], params=p)
    radius = (speed - probe[2])  # sigma = v - r * 1
    x[1] = (1.0 - slip_ratio) * speed / radius
    if sys.nstates == 3:  # steady internal state: dz/dt = 0 at frozen sigma and r w
        lo, hi = 0.0, 1.0
        x[2] = hi
        for _ in range(80):  # a bracket (the state may be an energy per metre, not a length)
            if sys.dynamics(0.0, x, [0.0], params=p)[2] <= 0.0:
                break
            lo, hi = hi, 2.0 * hi
            x[2] = hi
        for _ in range(200):  # dz/dt is decreasing in z: bisection
            x[2] = 0.5 * (lo + hi)
            if sys.dynamics(0.0, x, [0.0], params=p)[2] > 0.0:
                lo = x[2]
            else:
                hi = x[2]
    rates = sys.dynamics(0.0, x, [0.0], params=p)
    # r dw/dt = (1 - lambda) dv/dt with dw/dt = rates[1] - T_b / J
    inertia_inv = -(sys.dynamics(0.0, x, [1.0], params=p)[1] - rates[1])
    torque = (rates[1] - (1.0 - slip_ratio) * rates[0] / radius) / inertia_inv
    return x.copy(), np.array([torque])


def linearize(sys, speed, slip_ratio, rail_level=None, params=None):
    """Linearisation of a :func:`plant` at an operating point, as a StateSpace.

    Parameters
    ----------
    sys : control.NonlinearIOSystem or AdhesionModel or str
        A system made by :func:`plant`, or an adhesion model to make one with
        the default vehicle.
    speed : float
        Vehicle speed [m/s].
    slip_ratio : float
        Slip ratio [-].
    rail_level : float, optional
        Rail level [-] (default: the system's).
    params : dict, optional
        Other parameters of the system to change.

    Returns
    -------
    control.StateSpace
        Named like ``sys``: states, ``brake_torque`` in, :data:`PLANT_OUTPUTS` out.
        The drift of the operating point (the vehicle decelerates) is not part
        of a linearisation; the point holds the slip ratio, see
        :func:`operating_point`.
    """
    ct = _require()
    if not isinstance(sys, ct.NonlinearIOSystem):
        sys = plant(sys)
    p = dict(params or {})
    if rail_level is not None:
        p["rail_level"] = check_number("rail_level", rail_level, low=0, low_open=True)
    x0, u0 = operating_point(sys, speed, slip_ratio, p)
    return sys.linearize(x0, u0, params={**sys.params, **p}, copy_names=True,
                         name=f"{sys.name}_lin")


# ---------------------------------------------------------------- actuator
def actuator(dead_time=0.15, time_constant=0.6, pade_order=6, name="actuator"):
    """Brake actuator ``exp(-T_dead s) / (T_lag s + 1)`` with a Pade dead time.

    Parameters
    ----------
    dead_time : float or Actuator
        Dead time T_dead [s] (paper: 0.15 s), or an :class:`~railslip.actuator.Actuator`
        whose dead time and lag are taken.
    time_constant : float
        Lag T_lag [s] (paper: 0.6 s); 0 for none.
    pade_order : int
        Order of the Pade approximation of the dead time (numerator and
        denominator degree), 1-20.
    name : str
        The system's name.

    Returns
    -------
    control.StateSpace
        Input ``brake_command`` [N m], output ``brake_torque`` [N m]; the torque
        limits are not part of it (see :func:`closed_loop`).
    """
    ct = _require()
    if isinstance(dead_time, Actuator):
        dead_time, time_constant = dead_time.dead_time, dead_time.time_constant
    check_number("dead_time", dead_time, low=0)
    check_number("time_constant", time_constant, low=0)
    order = _check_order(pade_order)
    g = ct.tf([1.0], [time_constant, 1.0]) if time_constant > 0 else ct.tf([1.0], [1.0])
    if dead_time > 0:
        g = ct.tf(*ct.pade(dead_time, order)) * g
    return ct.ss(g, inputs=["brake_command"], outputs=["brake_torque"], name=name)


# ---------------------------------------------------------------- controllers
def _reference(controller, speed, rail_level, normal_force, slip_ratio_ref):
    if slip_ratio_ref is not None:
        return check_number("slip_ratio_ref", slip_ratio_ref, 0.0, 1.0, True, True)
    return controller.design_model.peak(speed, rail_level, normal_force)[0]


def pi_controller(controller, slip_ratio_ref, max_torque=8000.0, name="controller"):
    """PI slip controller (Sec. 7) as a NonlinearIOSystem.

    ``T_b = K_p e + K_i integral(e) dt`` with ``e = lambda_d v - sigma``, and the
    engine's conditional-integration anti-windup at ``0`` and ``max_torque``.

    Parameters
    ----------
    controller : PIController
        Gains K_p [N m s/m] and K_i [N m/m].
    slip_ratio_ref : float
        Reference slip ratio lambda_d [-].
    max_torque : float
        Upper torque limit [N m] of the anti-windup.
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        State ``integral`` [m]; inputs ``speed``, ``slip_velocity``; output
        ``brake_command`` [N m] (not clipped: the clip is in :func:`closed_loop`).
    """
    ct = _require()
    kp, ki = float(controller.kp), float(controller.ki)
    lam = float(slip_ratio_ref)

    def command(x, u):
        error = lam * u[0] - u[1]
        return error, kp * error + ki * x[0]

    def updfcn(t, x, u, params):
        error, cmd = command(x, u)
        if (cmd >= max_torque and error > 0.0) or (cmd <= 0.0 and error < 0.0):
            return [0.0]
        return [error]

    return ct.nlsys(updfcn, lambda t, x, u, params: [command(x, u)[1]], states=["integral"],
                    inputs=["speed", "slip_velocity"], outputs=["brake_command"], name=name)


def asmc_controller(controller, slip_ratio_ref, vehicle=None, normal_force=34.5e3,
                    rail_level=1.0, acceleration_time_constant=0.05, max_torque=8000.0,
                    name="controller"):
    """Adaptive sliding-mode controller, eqs. (33)-(49), as a NonlinearIOSystem.

    ::

        s   = e + rho integral(e) dt                                       (33)
        T_b = (J/r) [ lambda_d dv_hat/dt + (1/(r M_n) + r/J) T_a_hat - (r B_n/J) w
                      + theta_hat^T phi + rho e + D s + K sat(s / phi_b) ]  (45)
        dtheta_hat/dt = Gamma s phi,  phi = [T_a_hat / r, -r w / J]         (49)

    ``dv_hat/dt`` is the measured speed through ``s / (tau_f s + 1)``;
    ``T_a_hat = r N_n mu_d(sigma)`` from the design model's steady curve (the
    engine runs the design model's own dynamics). Anti-windup and projection of
    the estimates as in the engine.

    Parameters
    ----------
    controller : ASMController
        Gains and nominal values.
    slip_ratio_ref : float
        Reference slip ratio lambda_d [-].
    vehicle : Vehicle, optional
        Gives the nominal mass, B_n, r and J where the controller leaves them unset.
    normal_force : float
        Nominal normal force N_n [N] where the controller leaves it unset.
    rail_level : float
        Rail level known to the controller (its design model's friction level) [-].
    acceleration_time_constant : float
        tau_f [s] of the acceleration filter (reconstructed: 0.05 s), > 0.
    max_torque : float
        Upper torque limit [N m] of the anti-windup.
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        States ``integral`` [m], ``speed_lowpass`` [m/s], ``theta_mass``
        [1/kg], ``theta_viscous`` [N m s]; inputs ``speed``, ``wheel_speed``;
        output ``brake_command`` [N m].
    """
    ct = _require()
    vehicle = Vehicle() if vehicle is None else vehicle
    tau = check_number("acceleration_time_constant", acceleration_time_constant,
                       low=0, low_open=True)
    g = controller.parameter_values(vehicle, normal_force)  # the ASMC's layout, by name
    reach_d, reach_k, rho, layer = g["reaching_d"], g["reaching_k"], g["rho"], \
        g["boundary_layer"]
    gain_mass, gain_viscous = g["adaptation_mass"], g["adaptation_viscous"]
    mass_n, viscous_n, normal_n = g["nominal_mass"], g["nominal_viscous"], \
        g["nominal_normal_force"]
    radius, inertia = g["wheel_radius"], g["wheel_inertia"]
    box = (g["theta_mass_min"], g["theta_mass_max"], g["theta_viscous_min"],
           g["theta_viscous_max"])
    window = g["adaptation_window"]
    design = controller.design_model
    lam = float(slip_ratio_ref)

    def evaluate(x, u):
        v, w = u[0], u[1]
        wheel_linear = radius * w
        sigma = v - wheel_linear
        error = lam * v - sigma
        s = error + rho * x[0]                                             # (33)
        mu, _ = adhesion_coefficient(design, 0.0, sigma, wheel_linear, v, normal_n,
                                     rail_level, quasi_static=True)
        torque_a = radius * normal_n * mu
        phi = (torque_a / radius, -wheel_linear / inertia)                 # (44)
        acceleration = (v - x[1]) / tau
        switching = (np.clip(s / layer, -1.0, 1.0) if layer > 0 else float(np.sign(s)))
        bracket = (lam * acceleration + (1.0 / (radius * mass_n) + radius / inertia) * torque_a
                   - radius * viscous_n / inertia * w + x[2] * phi[0] + x[3] * phi[1]
                   + rho * error + reach_d * s + reach_k * switching)      # (45)
        return error, s, phi, inertia / radius * bracket

    def updfcn(t, x, u, params):
        error, s, phi, cmd = evaluate(x, u)
        dlow = (u[0] - x[1]) / tau
        if (cmd >= max_torque and error > 0.0) or (cmd <= 0.0 and error < 0.0):
            return [0.0, dlow, 0.0, 0.0]  # saturated: hold integral and estimates
        if window > 0.0 and abs(s) > window:
            return [error, dlow, 0.0, 0.0]  # outside the adaptation window: held
        rates = [gain_mass * s * phi[0], gain_viscous * s * phi[1]]       # (49)
        for i, (value, low, high) in enumerate(((x[2], box[0], box[1]), (x[3], box[2], box[3]))):
            if (value <= low and rates[i] < 0) or (value >= high and rates[i] > 0):
                rates[i] = 0.0  # projection on the box
        return [error, dlow, rates[0], rates[1]]

    return ct.nlsys(updfcn, lambda t, x, u, params: [evaluate(x, u)[3]],
                    states=["integral", "speed_lowpass", "theta_mass", "theta_viscous"],
                    inputs=["speed", "wheel_speed"], outputs=["brake_command"], name=name)


def closed_loop(controller, adhesion="bristle", slip_ratio_ref=None, vehicle=None,
                normal_force=34.5e3, rail_level=1.0, controller_rail_level=None,
                actuator_model=None, pade_order=6, design_speed=100 / 3.6, quasi_static=False,
                name="closed_loop"):
    """The nonlinear slip loop: controller -> clip -> actuator -> plant.

    Parameters
    ----------
    controller : PIController or ASMController
        The slip controller (its design model gives the default reference slip).
    adhesion : AdhesionModel or str
        The plant's adhesion model.
    slip_ratio_ref : float, optional
        Reference slip ratio [-]; default the peak of the design model at
        ``design_speed`` under ``controller_rail_level``.
    vehicle : Vehicle, optional
        Quarter-model parameters.
    normal_force : float
        N [N].
    rail_level : float
        Rail level of the plant [-].
    controller_rail_level : float, optional
        Rail level known to the controller [-]; default ``rail_level``.
    actuator_model : Actuator, optional
        Dead time, lag and torque limit; default :class:`~railslip.actuator.Actuator`.
    pade_order : int
        Order of the Pade approximation of the dead time.
    design_speed : float
        Speed at which the design model's peak is read [m/s].
    quasi_static : bool
        Plant adhesion from the steady curve (see :func:`plant`).
    name : str
        The system's name.

    Returns
    -------
    control.InterconnectedSystem
        No external input; outputs ``speed``, ``wheel_speed``, ``slip_velocity``,
        ``slip_ratio``, ``adhesion_coefficient``, ``brake_command``,
        ``brake_torque``. Its states start with the plant's (named
        ``plant_speed``-style by python-control: ``plant_speed``,
        ``plant_wheel_speed``, ...).
    """
    ct = _require()
    from .controllers import ASMController, PIController

    vehicle = Vehicle() if vehicle is None else vehicle
    act = Actuator() if actuator_model is None else actuator_model
    known = rail_level if controller_rail_level is None else controller_rail_level
    if not isinstance(controller, (PIController, ASMController)):
        raise TypeError(f"controller must be a PIController or ASMController, got "
                        f"{type(controller).__name__}")
    lam = _reference(controller, design_speed, known, normal_force, slip_ratio_ref)
    if isinstance(controller, PIController):
        ctrl = pi_controller(controller, lam, act.max_torque)
    else:
        ctrl = asmc_controller(controller, lam, vehicle, normal_force, known,
                               max_torque=act.max_torque)
    limit = act.max_torque
    clip = ct.nlsys(None, lambda t, x, u, params: [min(max(u[0], 0.0), limit)],
                    inputs=["brake_command"], outputs=["brake_command_clipped"], name="clip")
    act_sys = actuator(act, pade_order=pade_order)
    plant_sys = plant(adhesion, vehicle, normal_force, rail_level, quasi_static)
    return ct.interconnect(
        [plant_sys, ctrl, clip, act_sys],
        connections=[["controller.speed", "plant.speed"],
                     ["controller." + ctrl.input_labels[1], "plant." + ctrl.input_labels[1]],
                     ["clip.brake_command", "controller.brake_command"],
                     ["actuator.brake_command", "clip.brake_command_clipped"],
                     ["plant.brake_torque", "actuator.brake_torque"]],
        inplist=[], outlist=["plant." + y for y in PLANT_OUTPUTS]
        + ["controller.brake_command", "actuator.brake_torque"],
        outputs=PLANT_OUTPUTS + ["brake_command", "brake_torque"], name=name)


def initial_state(loop, speed, wheel_radius=0.43):
    """State of a :func:`closed_loop` when the brake is applied at ``speed``.

    The wheel rolls without slip (``w = v / r``), the bristles are unloaded, the
    actuator and the controller's integral and estimates are at zero, and the
    ASMC's acceleration filter holds the speed (no step at t = 0), as in the
    engine.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A system made by :func:`closed_loop`.
    speed : float
        Initial vehicle speed [m/s].
    wheel_radius : float
        r [m] of the loop's vehicle.

    Returns
    -------
    numpy.ndarray
        ``X0`` for :func:`control.input_output_response`.
    """
    check_number("speed", speed, low=0, low_open=True)
    x0 = np.zeros(loop.nstates)
    values = {"plant_speed": speed, "plant_wheel_speed": speed / wheel_radius,
              "controller_speed_lowpass": speed}
    for i, label in enumerate(loop.state_labels):
        x0[i] = values.get(label, 0.0)
    return x0


# ---------------------------------------------------------------- loop transfer functions
def design_loop(controller, natural_damping=0.0, radius=0.43, inertia=60.0, dead_time=0.15,
                time_constant=0.6, pade_order=6):
    """The loop of :mod:`railslip.design` as a python-control transfer function.

    The one-state slip plant ``(r/J) / (s + k_a)`` with the actuator of
    :func:`actuator`:

    * PI: ``L = G_a (r/J)(K_p + K_i/s) / (s + k_a)``;
    * ASMC: ``L = G_a C(s) / (s + k_a (1 - G_a))``, ``C = D_eff + rho + D_eff rho / s``,
      ``D_eff = D + K / phi_b``.

    Equal to ``railslip.design.pi_loop`` / ``asmc_loop`` called with the same
    ``pade_order``.

    Parameters
    ----------
    controller : PIController or ASMController
        Gains.
    natural_damping : float
        k_a [1/s] (0 at the adhesion peak); see ``railslip.design.natural_damping``.
    radius, inertia : float
        r [m], J [kg m^2].
    dead_time, time_constant : float
        Actuator [s].
    pade_order : int
        Order of the Pade approximation.

    Returns
    -------
    control.TransferFunction
    """
    ct = _require()
    from .controllers import ASMController, PIController

    g_a = actuator(dead_time, time_constant, pade_order)
    g_a = ct.tf(g_a)
    s = ct.tf("s")
    if isinstance(controller, PIController):
        return g_a * (radius / inertia) * (controller.kp + controller.ki / s) \
            / (s + natural_damping)
    if isinstance(controller, ASMController):
        d_eff = controller.reaching_d + (controller.reaching_k / controller.boundary_layer
                                         if controller.boundary_layer > 0 else 0.0)
        c = d_eff + controller.rho + d_eff * controller.rho / s
        num, den = g_a.num[0][0], g_a.den[0][0]
        # G_a / (s + k_a (1 - G_a)) = num / (s den + k_a (den - num)), one polynomial ratio
        inner = ct.tf(num, np.polyadd(np.polymul([1.0, 0.0], den),
                                      natural_damping * np.polysub(den, num)))
        return c * inner
    raise TypeError(f"controller must be a PIController or ASMController, got "
                    f"{type(controller).__name__}")


def loop_transfer(controller, adhesion="bristle", speed=100 / 3.6, slip_ratio=None,
                  rail_level=1.0, vehicle=None, normal_force=34.5e3, actuator_model=None,
                  pade_order=6):
    """Loop transfer function of the PI or ASMC slip loop on the linearised plant.

    The plant is :func:`linearize` of :func:`plant` at (speed, slip ratio, rail
    level), from ``brake_torque`` to ``slip_velocity``; the loop is broken at the
    controller's error ``e = lambda_d v - sigma``. For the ASMC the feed-forward
    of its modelled adhesion torque (slope ``k_ff = (J/r)(1/(r M_n) + r/J) r N_n
    dmu_d/dsigma`` of the design model) closes an inner loop, as in
    :mod:`railslip.design`.

    Parameters
    ----------
    controller : PIController or ASMController
        The controller.
    adhesion : AdhesionModel or str
        The plant's adhesion model.
    speed : float
        Vehicle speed [m/s].
    slip_ratio : float, optional
        Operating slip ratio [-]; default the plant's peak at ``speed``.
    rail_level : float
        Rail level [-] of the plant and of the controller's design model.
    vehicle : Vehicle, optional
        Quarter-model parameters.
    normal_force : float
        N [N].
    actuator_model : Actuator, optional
        Dead time and lag.
    pade_order : int
        Order of the Pade approximation.

    Returns
    -------
    control.StateSpace
        ``L(s)``; ``control.stability_margins(L)`` gives its margins.
    """
    ct = _require()
    from .controllers import ASMController, PIController

    model = _model(adhesion)
    vehicle = Vehicle() if vehicle is None else vehicle
    act = Actuator() if actuator_model is None else actuator_model
    if slip_ratio is None:
        slip_ratio = model.peak(speed, rail_level, normal_force)[0]
    lin = linearize(plant(model, vehicle, normal_force, rail_level), speed, slip_ratio)
    p_sigma = lin[PLANT_OUTPUTS.index("slip_velocity"), 0]
    path = ct.ss(actuator(act, pade_order=pade_order)) * p_sigma
    r, j = vehicle.wheel_radius, vehicle.wheel_inertia
    s = ct.tf("s")
    if isinstance(controller, PIController):
        return ct.ss(controller.kp + controller.ki / s) * path
    if isinstance(controller, ASMController):
        g = controller.parameter_values(vehicle, normal_force)
        mass_n, normal_n = g["nominal_mass"], g["nominal_normal_force"]
        h = 1e-6
        sigma = slip_ratio * speed
        slope = (adhesion_coefficient(controller.design_model, 0.0, sigma + h, speed - sigma - h,
                                      speed, normal_n, rail_level, True)[0]
                 - adhesion_coefficient(controller.design_model, 0.0, sigma - h,
                                        speed - sigma + h, speed, normal_n, rail_level,
                                        True)[0]) / (2 * h)
        k_ff = (j / r) * (1.0 / (r * mass_n) + r / j) * r * normal_n * slope  # dT_b/dsigma
        d_eff = controller.reaching_d + (controller.reaching_k / controller.boundary_layer
                                         if controller.boundary_layer > 0 else 0.0)
        c = (j / r) * (d_eff + controller.rho + d_eff * controller.rho / s)
        # T_b = k_ff sigma + C e: positive feedback of sigma through the feed-forward
        inner = ct.feedback(path, k_ff, sign=1)
        return ct.ss(c) * inner
    raise TypeError(f"controller must be a PIController or ASMController, got "
                    f"{type(controller).__name__}")


def margins(loop):
    """Crossover frequency [rad/s] and phase margin [deg] of a python-control loop.

    Thin wrapper over :func:`control.stability_margins` with the return order of
    ``railslip.design.margins``.

    Parameters
    ----------
    loop : control.LTI
        Loop transfer function.

    Returns
    -------
    (float, float)
        ``(crossover, phase_margin)``; ``nan`` when the gain never crosses 1.
    """
    ct = _require()
    _, pm, _, _, wgc, _ = ct.stability_margins(loop)
    if not np.isfinite(wgc):
        return float("nan"), float("nan")
    return float(wgc), float(pm)


# ---------------------------------------------------------------- the Section 7 loop analysis
MARGIN_COLUMNS = ["case", "operating_point", "slip_ratio", "natural_damping_1_s",
                  "crossover_rad_s", "phase_margin_exact_deg", "phase_margin_pade_deg",
                  "phase_margin_linearized_deg"]
"""Columns of :func:`section7_margins`."""


def section7_controllers():
    """The Section 7 preset's PI (beam and bristle gains) and ASMC (beam design), by case
    name, under the shipped readings (:mod:`railslip.readings`: the PI gains read as a
    tread force, T_b = r F)."""
    from . import paper, readings
    from .controllers import ASMController, PIController

    out = {f"PI-{d}": PIController(design_model=d, **dict(zip(("kp", "ki"),
                                                               readings.pi_gains(d))))
           for d in paper.PI_GAINS}
    out["ASMC"] = ASMController(design_model="beam", **paper.ASMC_GAINS)
    return out


def save_margins(rows, csv_path=None, bode_path=None, pade_order=6):
    """Write :func:`section7_margins`'s rows to ``csv_path`` and the Bode plot of the
    loops (:func:`bode_figure`) to ``bode_path`` (PNG); returns the paths written."""
    written = []
    if csv_path:
        import pandas as pd

        pd.DataFrame(rows).to_csv(csv_path, index=False, float_format="%.6g")
        written.append(csv_path)
    if bode_path:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = bode_figure(pade_order)
        fig.savefig(bode_path, dpi=100, bbox_inches="tight")
        plt.close(fig)
        written.append(bode_path)
    return written


def section7_margins(pade_order=6):
    """Margins of the paper's slip loops at the adhesion peak and at the beam reference.

    The analysis of docs/reproduction.md and docs/reconstruction.md (R8): the
    Section 7 plant (bristle model of the rig rail, dry Section 7 level) at
    100 km/h, at the plant's adhesion peak (no adhesion damping, the worst case)
    and at the beam design's reference slip (the rising side of the curve).

    Parameters
    ----------
    pade_order : int
        Order of the Pade dead time of the python-control loops.

    Returns
    -------
    list of dict
        One row per case and operating point, keys :data:`MARGIN_COLUMNS`:
        the one-state loop of :mod:`railslip.design` with the exact dead time
        (crossover and phase margin), the same loop in python-control with a
        Pade dead time, and the loop on the linearised three-state plant
        (:func:`loop_transfer`).
    """
    from . import design, paper

    _check_order(pade_order)
    speed, level = paper.SECTION7_SPEED, paper.SECTION7_DRY_LEVEL
    plant_model = paper.rig_bristle_100()
    points = {"adhesion peak": plant_model.peak(speed, level)[0],
              "beam reference": paper.design_model("beam").peak(speed, level)[0]}
    rows = []
    for case, ctrl in section7_controllers().items():
        for point, lam in points.items():
            k_a = (0.0 if point == "adhesion peak"
                   else design.natural_damping(plant_model, lam, speed, level))
            if case.startswith("PI"):
                exact = design.margins(lambda w: design.pi_loop(w, ctrl.kp, ctrl.ki,
                                                                natural_damping=k_a))
            else:
                exact = design.margins(lambda w: design.asmc_loop(
                    w, ctrl.reaching_d, ctrl.rho, ctrl.reaching_k, ctrl.boundary_layer,
                    natural_damping=k_a))
            pade = margins(design_loop(ctrl, natural_damping=k_a, pade_order=pade_order))
            full = margins(loop_transfer(ctrl, plant_model, speed, lam, level,
                                         pade_order=pade_order))
            rows.append(dict(zip(MARGIN_COLUMNS, [case, point, lam, k_a, exact[0], exact[1],
                                                  pade[1], full[1]])))
    return rows


def bode_figure(pade_order=6, omega=None):
    """Bode plot of the paper's slip loops at the adhesion peak and at the beam reference.

    Loops on the linearised Section 7 plant (:func:`loop_transfer`), drawn by
    :func:`control.bode_plot` with the crossover and phase margin of each.

    Parameters
    ----------
    pade_order : int
        Order of the Pade dead time.
    omega : array_like, optional
        Frequencies [rad/s]; default 0.05-20 rad/s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ct = _require()
    from . import paper

    _check_order(pade_order)
    speed, level = paper.SECTION7_SPEED, paper.SECTION7_DRY_LEVEL
    plant_model = paper.rig_bristle_100()
    points = {"peak": plant_model.peak(speed, level)[0],
              "beam ref.": paper.design_model("beam").peak(speed, level)[0]}
    omega = np.logspace(np.log10(0.05), np.log10(20.0), 500) if omega is None else omega
    loops, labels = [], []
    for case, ctrl in section7_controllers().items():
        for point, lam in points.items():
            loop = loop_transfer(ctrl, plant_model, speed, lam, level, pade_order=pade_order)
            wc, pm = margins(loop)
            loops.append(loop)
            labels.append(f"{case}, {point}: PM {pm:+.0f} deg at {wc:.2f} rad/s")
    cplt = ct.bode_plot(loops, omega, label=labels, title="Slip loops, Section 7 plant, "
                        "100 km/h (dry)", wrap_phase=False)
    fig = cplt.figure
    mag_ax, phase_ax = np.ravel(cplt.axes)[:2]
    mag_ax.axhline(1.0, color="0.3", lw=0.8, ls="--")
    phase_ax.axhline(-180.0, color="0.3", lw=0.8, ls="--")
    fig.set_size_inches(9, 7)
    return fig
