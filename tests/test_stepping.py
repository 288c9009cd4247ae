"""railslip.stepping: a run advanced from outside equals the engine's run."""
import numpy as np
import pytest

from railslip import CONTROLLERS, get_controller, simulate
from railslip.presets import paper_section7
from railslip.stepping import (STATE, X_ACCEL, X_CTRL_LEVEL, X_SLIPREF, X_VM, X_WM,
                               BatchStepper, ControllerStepper, Stepper)

METRIC_KEYS = ("braking_distance_m", "braking_time_s", "braking_energy_N2m2s", "brake_work_J",
               "slip_mae", "peak_slip_ratio", "wheel_lock_events", "steps", "status")


def _drive(scenario):
    """The scenario's own controller, run on the stepper's measurements."""
    st, ctl = Stepper(scenario), ControllerStepper(scenario)
    x = st.x
    while not st.done:
        st.step(ctl.command(x[X_VM], x[X_WM], x[X_ACCEL], x[X_SLIPREF], x[X_CTRL_LEVEL]))
    return st


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_stepper_driven_by_controller_equals_simulate(name):
    """Every registered controller: the same stop, bit for bit (the same kernels, in order)."""
    base = paper_section7("pi", "beam", seed=4)
    sc = base.replace(controller=get_controller(name, design_model="beam"), max_time=80.0)
    ref = simulate(sc, record=False).metrics
    got = _drive(sc).metrics()
    for key in METRIC_KEYS:
        assert got[key] == ref[key] or (np.isnan(got[key]) and np.isnan(ref[key])), key


def test_stepper_with_sensor_noise_and_ideal_filter():
    from railslip.measurement import Sensors

    sc = paper_section7("asmc", "bristle").replace(
        sensors=Sensors(acceleration_time_constant=0.0, speed_noise=0.01,
                        wheel_speed_noise=0.02), seed=7)
    ref = simulate(sc, record=False).metrics
    got = _drive(sc).metrics()
    assert got["braking_distance_m"] == ref["braking_distance_m"]
    assert got["slip_mae"] == ref["slip_mae"]


def test_timeout_and_held_samples():
    sc = paper_section7("pi", "beam").replace(max_time=0.5)
    st = Stepper(sc)
    assert st.step(100.0, samples=10) == 10
    assert st.time == pytest.approx(0.01)
    assert st.step(100.0, samples=10_000) == 490  # ends at max_time
    assert st.done and st.metrics()["status"] == 2 and st.metrics()["stopped"] == 0.0
    assert st.step(100.0) == 0
    assert st["speed"] < sc.initial_speed
    assert set(st.state()) == set(STATE)
    st.reset()
    assert not st.done and st["speed"] == sc.initial_speed


def test_batch_stepper_equals_single_steppers():
    scenarios = [paper_section7("pi", "beam", seed=s).replace(max_time=3.0) for s in range(3)]
    commands = np.array([1000.0, 3000.0, 6000.0])
    for parallel in (False, True):
        batch = BatchStepper(scenarios, parallel=parallel)
        singles = [Stepper(sc) for sc in scenarios]
        for _ in range(50):
            batch.step(commands, 10)
            for st, u in zip(singles, commands):
                st.step(u, 10)
        for i, st in enumerate(singles):
            np.testing.assert_array_equal(batch.x[i], st.x)
    # replacing one run keeps the others
    before = batch.x[0].copy()
    batch.set_scenario(1, scenarios[2].replace(seed=9))
    np.testing.assert_array_equal(batch.x[0], before)
    assert batch.x[1, STATE.index("k")] == 0


def test_batch_set_scenario_in_place_and_repacked():
    """A replaced run equals a fresh single run, whether its inputs fit in place or not."""
    scenarios = [paper_section7("pi", "beam", seed=s).replace(max_time=3.0) for s in range(3)]
    batch = BatchStepper(scenarios)
    batch.step(2000.0, 100)
    same_shape = scenarios[0].replace(seed=11, initial_speed=20.0)
    other_shape = scenarios[0].replace(max_time=2.0, events=())  # shorter noise, one segment
    for new in (same_shape, other_shape):
        packed_before = batch.packed
        batch.set_scenario(1, new)
        assert (batch.packed is packed_before) == (new is same_shape)
        single = Stepper(new)
        for _ in range(30):
            batch.step(np.array([2000.0, 4000.0, 1000.0]), 10)
            single.step(4000.0, 10)
        np.testing.assert_array_equal(batch.x[1], single.x)
    ref = Stepper(scenarios[2])
    ref.step(2000.0, 100)
    for _ in range(60):
        ref.step(1000.0, 10)
    np.testing.assert_array_equal(batch.x[2], ref.x)
