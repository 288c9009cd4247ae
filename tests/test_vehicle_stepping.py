"""railslip.vehicle.stepping: a vehicle run advanced from outside equals the engine's run."""
import dataclasses

import numpy as np
import pytest

import railslip  # noqa: F401  (registers the scenario presets)
from railslip import CONTROLLERS, get_controller
from railslip.measurement import Sensors
from railslip.vehicle import Estimator, get_vehicle_scenario, simulate_vehicle
from railslip.vehicle.stepping import ASTATE, VSTATE, VehicleControllerStepper, VehicleStepper


def _same(a, b):
    return a == b or (np.isnan(a) and np.isnan(b))


def _assert_identical(vs):
    """The axles' own controllers driving the stepper give simulate_vehicle's metrics,
    every vehicle and axle metric bit for bit."""
    ref = simulate_vehicle(vs, record=False)
    got = VehicleControllerStepper(vs).drive(VehicleStepper(vs)).result()
    for key, value in ref.metrics.items():
        assert _same(got.metrics[key], value), key
    for i, axle in enumerate(ref.axle_metrics):
        for key, value in axle.items():
            assert got.axle_metrics[i][key] == value, (i, key)
    assert got.success == ref.success and got.message == ref.message
    return ref


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_stepper_driven_by_each_controller_equals_simulate_vehicle(name):
    """Every registered controller on the paper's vehicle (fastest-axle estimate, random
    adhesion force, the mass event and wet rail at 25 s)."""
    vs = get_vehicle_scenario("paper-vehicle", controller="pi", design_model="beam").replace(
        controller=get_controller(name, design_model="beam"), max_time=40.0)
    if getattr(CONTROLLERS[name], "drives_valves", False):  # needs the engine's WSP channel
        with pytest.raises(ValueError, match="drives valves"):
            VehicleStepper(vs)
        return
    ref = _assert_identical(vs)
    assert ref.metrics["steps"] > 25_000  # past the events at 25 s


@pytest.mark.parametrize("name, options", [
    ("paper-vehicle", dict()),                                   # ASMC on the bristle design
    ("all-axle-slide", dict(estimator="fastest_axle")),          # every axle locks
    ("all-axle-slide", dict(estimator="accelerometer")),
    ("conditioned-patch", dict()),                               # rail cells, clean rail
], ids=lambda x: x if isinstance(x, str) else "-".join(x.values()) or "default")
def test_stepper_equals_simulate_vehicle_on_the_presets(name, options):
    ref = _assert_identical(get_vehicle_scenario(name, **options))
    assert ref.success


def test_stepper_with_noise_pitch_and_accelerometer_noise():
    """Wheel-speed and speed-sensor noise, accelerometer noise and bias, load transfer,
    and an ideal acceleration filter: each noise array read at the engine's sample."""
    vs = get_vehicle_scenario("all-axle-slide", estimator="accelerometer", seed=5)
    vs = vs.replace(vehicle=dataclasses.replace(vs.vehicle, pitch_height=1.6),
                    estimator=Estimator("accelerometer", accelerometer_noise=0.05,
                                        accelerometer_bias=0.02),
                    sensors=Sensors(acceleration_time_constant=0.0, wheel_speed_noise=0.05))
    _assert_identical(vs)
    ideal = vs.replace(estimator=Estimator("ideal"),
                       sensors=Sensors(speed_noise=0.02, wheel_speed_noise=0.05))
    _assert_identical(ideal)


def test_held_samples_timeout_and_reset():
    vs = get_vehicle_scenario("paper-vehicle").replace(max_time=0.5)
    st = VehicleStepper(vs)
    assert st.axle_count == 4 and not st.done
    assert st.step([0.0, 1000.0, 2000.0, 3000.0], samples=10) == 10
    assert st.time == pytest.approx(0.01)
    np.testing.assert_array_equal(st["brake_command"], [0.0, 1000.0, 2000.0, 3000.0])
    assert st.step(500.0, samples=10_000) == 490          # one command for all, to max_time
    assert st.done and st.step(500.0) == 0
    m = st.metrics()
    assert m["status"] == 2 and not m["stopped"] and m["steps"] == 500
    assert np.isnan(m["braking_distance_m"])
    assert st["speed"] < vs.base.initial_speed
    assert set(st.state()) == set(VSTATE) | set(ASTATE)
    # the axles braked harder lost more wheel speed
    assert np.all(np.diff(st["wheel_speed"]) < 0.0)
    st.reset()
    assert not st.done and st["speed"] == vs.base.initial_speed and st.time == 0.0
    with pytest.raises(ValueError, match="commands: one per axle"):
        st.step([1.0, 2.0])


def test_zero_commands_coast():
    """No command on any axle: no brake work, the speed falls by the running
    resistance and the viscous losses only, until max_time."""
    vs = get_vehicle_scenario("paper-vehicle").replace(max_time=3.0)
    st = VehicleStepper(vs)
    while not st.done:
        st.step(0.0, samples=7)
    m = st.metrics()
    assert m["status"] == 2 and m["steps"] == 3000
    assert m["brake_work_J"] == 0.0
    # no brake: the speed falls as under running resistance alone, dv/dt = -c_r v^2 / M_e
    # (v = v0 / (1 + c_r v0 t / M_e), M_e with the wheelsets' J / r^2), a little more by
    # the wheels' viscous friction
    v0, c_r = vs.base.initial_speed, vs.vehicle.running_resistance
    mass = vs.vehicle.mass + sum(a["wheel_inertia"] / a["wheel_radius"] ** 2
                                 for a in map(vs.axle_values, range(4)))
    drop = v0 - st["speed"]
    drop_resistance = v0 - v0 / (1.0 + c_r * v0 * 3.0 / mass)
    assert drop_resistance <= drop < 1.1 * drop_resistance
