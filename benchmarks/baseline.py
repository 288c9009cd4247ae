"""The Section 7 plant and PI controller written the way a user would, for comparison.

The same equations as railslip's engine, from the same scenario object:

- quarter model (3)-(4): ``J dw/dt = -B(t) w + r (F_a + F_rand) - T_b - T_d``,
  ``M dv/dt = -(F_a + F_rand) - c_r v^2``, ``B(t) = B_0 exp(b t)``,
  ``T_d = d T_b exp(-p t) sin(2 pi f t)``;
- bristle adhesion (19)-(24) with the renewal term:
  ``dz/dt = sigma - sigma0 (beta + gamma |sigma|) |sigma| z / c - kappa |r w| z``,
  ``F_a = sigma0 z N``;
- PI on the slip velocity, sampled at ``dt``, conditional-integration anti-windup,
  clipped to ``[0, T_max]``; actuator dead time (a queue of samples) and lag;
- the random adhesion force held every 10 ms (railslip's own sequence, so the
  runs are comparable).

Three ways: :func:`run_solve_ivp` (a loop over control samples, ``solve_ivp``
between them: the usual way to simulate a sampled controller), :func:`run_control`
(python-control's ``input_output_response`` on the continuous closed loop, dead
time by a Pade approximation; optional, needs ``pip install control``) and
:func:`run_numpy_batch` (many runs advanced in lock step, vectorised with NumPy,
fixed step with the engine's exact updates: the "NumPy batch" alternative to
the compiled batch engine).
"""
import numpy as np
from scipy.integrate import solve_ivp

from railslip.simulation import kernel_inputs


def section7_parameters(scenario):
    """Everything the hand-written models need, read from a railslip scenario (PI, bristle)."""
    sc = scenario
    veh, adh, ctrl, act = sc.vehicle, sc.adhesion, sc.controller, sc.actuator
    refs = sc.reference_slips()
    inputs, _ = kernel_inputs(sc, record=False)
    return dict(
        M=veh.mass, M2=sc.events[0].mass if sc.events else veh.mass,
        t_switch=sc.events[0].time if sc.events else np.inf,
        J=veh.wheel_inertia, r=veh.wheel_radius, B0=veh.viscous_friction,
        b=veh.viscous_growth, cr=veh.running_resistance, N=sc.initial_normal_force,
        d=sc.disturbance.ratio, p=sc.disturbance.decay, f=sc.disturbance.frequency,
        sigma0=adh.stiffness, beta=adh.beta, gamma=adh.gamma, kappa=adh.renewal,
        level=(sc.rail_levels["dry"], sc.rail_levels["wet"]),
        lam=(refs["dry"], refs["wet"]), kp=ctrl.kp, ki=ctrl.ki,
        delay=act.delay_steps(sc.dt), T_lag=act.time_constant, T_max=act.max_torque,
        noise=inputs[5], noise_dt=sc.random_force_interval, dt=sc.dt,
        v0=sc.initial_speed, v_stop=sc.stop_speed)


def _rhs(t, x, brake_target, f_rand, P):
    v, w, z, tb = x
    wet = t >= P["t_switch"]
    M = P["M2"] if wet else P["M"]
    c = P["level"][1] if wet else P["level"][0]
    sigma = v - P["r"] * w
    dz = sigma - P["sigma0"] * (P["beta"] + P["gamma"] * abs(sigma)) * abs(sigma) * z / c \
        - P["kappa"] * abs(P["r"] * w) * z
    fa = P["sigma0"] * z * P["N"] + f_rand
    B = P["B0"] * np.exp(P["b"] * t)
    td = P["d"] * tb * np.exp(-P["p"] * t) * np.sin(2 * np.pi * P["f"] * t)
    dw = (-B * w + P["r"] * fa - tb - td) / P["J"]
    dv = (-fa - P["cr"] * v * v) / M
    dtb = (brake_target - tb) / P["T_lag"]
    return [dv, dw, dz, dtb]


def run_solve_ivp(P, t_end, method="LSODA", rtol=1e-6, atol=1e-8):
    """Sampled PI + ``solve_ivp`` between samples, up to ``t_end`` [s] or the stop speed.

    Returns ``(times, speeds)`` at the samples.
    """
    dt = P["dt"]
    x = np.array([P["v0"], P["v0"] / P["r"], 0.0, 0.0])
    integral = 0.0
    queue = [0.0] * (P["delay"] + 1)
    times, speeds = [0.0], [x[0]]
    n = int(round(t_end / dt))
    for k in range(n):
        t = k * dt
        wet = t >= P["t_switch"]
        v, w = x[0], x[1]
        e = (P["lam"][1] if wet else P["lam"][0]) * v - (v - P["r"] * w)
        u = P["kp"] * e + P["ki"] * integral
        if not ((u >= P["T_max"] and e > 0) or (u <= 0 and e < 0)):
            integral += e * dt
        queue.append(min(max(u, 0.0), P["T_max"]))
        delayed = queue.pop(0)
        j = int(t / P["noise_dt"] + 1e-9)
        f_rand = P["noise"][j] if j < P["noise"].size else 0.0
        sol = solve_ivp(_rhs, (t, t + dt), x, method=method, rtol=rtol, atol=atol,
                        args=(delayed, f_rand, P))
        x = sol.y[:, -1]
        times.append(t + dt)
        speeds.append(x[0])
        if x[0] <= P["v_stop"]:
            break
    return np.array(times), np.array(speeds)


def run_control(P, t_end, pade_order=3):
    """python-control: continuous closed loop through ``input_output_response``.

    Plant and PI are ``NonlinearIOSystem`` objects; the actuator is the dead time
    (Pade approximation of ``pade_order``) in series with the lag; the random
    force enters as an input sampled at the output times. Returns
    ``(times, speeds)``. Raises ImportError without python-control.
    """
    import control as ct

    def plant_upd(t, x, u, params):
        return _rhs(t, np.r_[x, u[0]], 0.0, u[1], P)[:3]

    def plant_out(t, x, u, params):
        return x[:2]

    plant = ct.nlsys(plant_upd, plant_out, inputs=["tb", "frand"], outputs=["v", "w"],
                     states=["v", "w", "z"], name="plant")

    def pi_upd(t, x, u, params):
        v, w = u
        e = (P["lam"][1] if t >= P["t_switch"] else P["lam"][0]) * v - (v - P["r"] * w)
        cmd = P["kp"] * e + P["ki"] * x[0]
        if (cmd >= P["T_max"] and e > 0) or (cmd <= 0 and e < 0):
            return [0.0]
        return [e]

    def pi_out(t, x, u, params):
        v, w = u
        e = (P["lam"][1] if t >= P["t_switch"] else P["lam"][0]) * v - (v - P["r"] * w)
        return [min(max(P["kp"] * e + P["ki"] * x[0], 0.0), P["T_max"])]

    pi = ct.nlsys(pi_upd, pi_out, inputs=["v", "w"], outputs=["u"], states=["ie"], name="pi")
    num, den = ct.pade(P["delay"] * P["dt"], pade_order)
    act = ct.tf2io(ct.tf(num, den) * ct.tf([1.0], [P["T_lag"], 1.0]), inputs="u",
                   outputs="tb", name="actuator")
    loop = ct.interconnect([plant, pi, act], inputs=["frand"], outputs=["v", "w", "tb"])
    T = np.arange(0.0, t_end + P["dt"] / 2, P["dt"])
    j = np.minimum((T / P["noise_dt"] + 1e-9).astype(int), P["noise"].size - 1)
    x0 = np.zeros(loop.nstates)
    x0[loop.find_state("plant_v") if hasattr(loop, "find_state") else 0] = P["v0"]
    idx_w = loop.find_state("plant_w") if hasattr(loop, "find_state") else 1
    x0[idx_w] = P["v0"] / P["r"]
    resp = ct.input_output_response(loop, T, P["noise"][j], X0=x0)
    return resp.time, resp.outputs[0]


def run_numpy_batch(P, n_runs, n_steps, seed=0):
    """``n_runs`` copies (different noise) advanced in lock step, vectorised with NumPy.

    Fixed step, exact z and lag updates, explicit mechanics (as simple as a user
    would write a NumPy batch). Returns the final speeds.
    """
    dt = P["dt"]
    rng = np.random.default_rng(seed)
    n_noise = int(n_steps * dt / P["noise_dt"]) + 2
    noise = rng.normal(0.0, 200.0, (n_noise, n_runs))
    v = np.full(n_runs, P["v0"])
    w = v / P["r"]
    z = np.zeros(n_runs)
    tb = np.zeros(n_runs)
    integral = np.zeros(n_runs)
    queue = np.zeros((P["delay"] + 1, n_runs))
    lag_f = -np.expm1(-dt / P["T_lag"])
    active = np.ones(n_runs, dtype=bool)
    for k in range(n_steps):
        t = k * dt
        wet = t >= P["t_switch"]
        lam = P["lam"][1] if wet else P["lam"][0]
        c = P["level"][1] if wet else P["level"][0]
        M = P["M2"] if wet else P["M"]
        sigma = v - P["r"] * w
        e = lam * v - sigma
        u = P["kp"] * e + P["ki"] * integral
        hold = ((u >= P["T_max"]) & (e > 0)) | ((u <= 0) & (e < 0))
        integral = np.where(hold, integral, integral + e * dt)
        slot = k % queue.shape[0]
        queue[slot] = np.clip(u, 0.0, P["T_max"])
        delayed = queue[(k + 1) % queue.shape[0]]
        tb = tb + lag_f * (delayed - tb)
        abs_s = np.abs(sigma)
        rate = P["sigma0"] * (P["beta"] + P["gamma"] * abs_s) * abs_s / c \
            + P["kappa"] * np.abs(P["r"] * w)
        decay = np.exp(-rate * dt)
        z = z * decay + sigma * np.where(rate * dt > 1e-9, (1 - decay) / np.maximum(rate, 1e-300),
                                         dt)
        fa = P["sigma0"] * z * P["N"] + noise[int(t / P["noise_dt"] + 1e-9)]
        B = P["B0"] * np.exp(P["b"] * t)
        td = P["d"] * tb * np.exp(-P["p"] * t) * np.sin(2 * np.pi * P["f"] * t)
        w_new = np.maximum(w + dt * (-B * w + P["r"] * fa - tb - td) / P["J"], 0.0)
        v_new = v + dt * (-fa - P["cr"] * v * v) / M
        active &= v_new > P["v_stop"]
        v = np.where(active, v_new, v)
        w = np.where(active, w_new, w)
    return v


def _numba_same_model():
    import numba

    @numba.njit(parallel=True, cache=False)
    def batch(v0, r, J, M, M2, t_switch, lam0, lam1, c0, c1, kp, ki, T_max, delay, lag_f,
              sigma0, beta, gamma, kappa, N, B0, b, cr, d, p, f, dt, noise_dt, noise, n_steps,
              v_stop, out):
        n_runs = out.size
        for i in numba.prange(n_runs):
            v = v0
            w = v0 / r
            z = 0.0
            tb = 0.0
            integral = 0.0
            queue = np.zeros(delay + 1)
            for k in range(n_steps):
                t = k * dt
                wet = t >= t_switch
                lam = lam1 if wet else lam0
                c = c1 if wet else c0
                m = M2 if wet else M
                sigma = v - r * w
                e = lam * v - sigma
                u = kp * e + ki * integral
                if not ((u >= T_max and e > 0) or (u <= 0 and e < 0)):
                    integral += e * dt
                queue[k % (delay + 1)] = min(max(u, 0.0), T_max)
                delayed = queue[(k + 1) % (delay + 1)]
                tb = tb + lag_f * (delayed - tb)
                abs_s = abs(sigma)
                rate = sigma0 * (beta + gamma * abs_s) * abs_s / c + kappa * abs(r * w)
                decay = np.exp(-rate * dt)
                z = z * decay + sigma * ((1 - decay) / rate if rate * dt > 1e-9 else dt)
                fa = sigma0 * z * N + noise[i, int(t / noise_dt + 1e-9)]
                B = B0 * np.exp(b * t)
                td = d * tb * np.exp(-p * t) * np.sin(2 * np.pi * f * t)
                w_new = max(w + dt * (-B * w + r * fa - tb - td) / J, 0.0)
                v_new = v + dt * (-fa - cr * v * v) / m
                if v_new <= v_stop:
                    break
                v = v_new
                w = w_new
            out[i] = v
    return batch


_NUMBA_SAME = None


def run_numba_batch(P, n_runs, n_steps, seed=0):
    """The model of :func:`run_numpy_batch`, one compiled loop per run (numba ``prange``).

    Same arithmetic as the NumPy lock-step version, so the two measure only the
    execution strategy. Returns the final speeds.
    """
    global _NUMBA_SAME
    if _NUMBA_SAME is None:
        _NUMBA_SAME = _numba_same_model()
    rng = np.random.default_rng(seed)
    n_noise = int(n_steps * P["dt"] / P["noise_dt"]) + 2
    noise = np.ascontiguousarray(rng.normal(0.0, 200.0, (n_noise, n_runs)).T)  # run-major
    out = np.zeros(n_runs)
    _NUMBA_SAME(P["v0"], P["r"], P["J"], P["M"], P["M2"], P["t_switch"], P["lam"][0],
                P["lam"][1], P["level"][0], P["level"][1], P["kp"], P["ki"], P["T_max"],
                P["delay"], -np.expm1(-P["dt"] / P["T_lag"]), P["sigma0"], P["beta"],
                P["gamma"], P["kappa"], P["N"], P["B0"], P["b"], P["cr"], P["d"], P["p"],
                P["f"], P["dt"], P["noise_dt"], noise, n_steps, P["v_stop"], out)
    return out
