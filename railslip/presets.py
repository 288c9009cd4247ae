"""Named scenario presets (the registry of :mod:`railslip.scenario`)."""
from . import paper
from .actuator import Actuator
from .controllers import ASMController, PIController
from .measurement import Sensors
from .plant import CaliperDisturbance, Vehicle
from .scenario import Event, Scenario, register_scenario


def paper_controller(controller="asmc", design_model="bristle", readings=None, dry_level=None,
                     **gains):
    """PI or ASMC with the paper's (reconstructed) gains for a design model.

    ``readings`` (:class:`railslip.readings.Readings`, default the shipped ones) decides
    the open readings of Table 4 and of the rail; ``gains`` override single values.
    """
    from .readings import SHIPPED, asmc_gains, pi_gains

    readings = SHIPPED if readings is None else readings
    model = paper.design_model(design_model, readings.creep_exponent)
    if controller == "pi":
        kp, ki = pi_gains(design_model, readings)
        return PIController(design_model=model, **{"kp": kp, "ki": ki, **gains})
    if controller == "asmc":
        return ASMController(design_model=model,
                             **{**asmc_gains(design_model, readings, dry_level), **gains})
    raise ValueError(f"controller must be 'pi' or 'asmc', got {controller!r}")


@register_scenario("paper-section7")
def paper_section7(controller="asmc", design_model="bristle", dt=1e-3, seed=0,
                   record_interval=0.0, dry_level=None, readings=None, **overrides):
    """Section 7 of the paper: brake from 100 km/h to 5 km/h on the bristle plant.

    At 25 s the mass rises from 3517 to 5276 kg and the rail turns from dry to wet
    (peak adhesion halves); the normal force stays at 34.5 kN (R5). Caliper
    disturbance, running resistance, growing viscous friction, the pneumatic
    actuator and a random adhesion force act throughout.

    Parameters
    ----------
    controller : {"pi", "asmc"} or Controller
    design_model : {"beam", "bristle"}
        The controller's design model (ignored when ``controller`` is an instance).
    dt : float
        Step [s].
    seed : int
        Seed of the random adhesion force.
    dry_level : float, optional
        Override of the calibrated dry rail level (used by the calibration).
    readings : Readings, optional
        The open readings of the paper (:mod:`railslip.readings`); default the shipped
        ones. A changed reading with ``dry_level=None`` takes the level calibrated
        under it (:func:`railslip.readings.dry_level`).
    """
    from .readings import SHIPPED, wet_ratio
    from .readings import dry_level as calibrated_level

    readings = SHIPPED if readings is None else readings
    level = calibrated_level(readings) if dry_level is None else dry_level
    ctrl = controller if not isinstance(controller, str) else paper_controller(
        controller, design_model, readings, level)
    options = dict(
        controller=ctrl,
        adhesion=paper.rig_bristle_100(readings.creep_exponent),
        vehicle=Vehicle(mass=paper.SECTION7_MASS[0], wheel_radius=paper.WHEEL_RADIUS,
                        wheel_inertia=paper.WHEEL_INERTIA, viscous_friction=0.25,
                        viscous_growth=0.01, running_resistance=0.63),
        rail_levels={"dry": level, "wet": level * (
            paper.SECTION7_WET_RATIO if readings == SHIPPED
            else wet_ratio(readings.creep_exponent, level))},
        initial_rail="dry",
        events=(Event(paper.SECTION7_SWITCH_TIME, mass=paper.SECTION7_MASS[1], rail="wet"),),
        actuator=Actuator(dead_time=0.15, time_constant=0.6, max_torque=8000.0),
        sensors=Sensors(acceleration_time_constant=0.05),
        disturbance=CaliperDisturbance(ratio=0.05, decay=4.0, frequency=5.0),
        initial_speed=paper.SECTION7_SPEED,
        stop_speed=paper.SECTION7_STOP_SPEED,
        normal_force=paper.WHEEL_LOAD,
        normal_force_follows_mass=False,
        random_force_std=paper.SECTION7_RANDOM_FORCE_STD,
        random_force_interval=paper.SECTION7_RANDOM_FORCE_INTERVAL,
        seed=seed,
        dt=dt,
        max_time=200.0,
        record_interval=record_interval,
        name=f"paper-section7/{getattr(ctrl, 'name', controller)}-{design_model}",
    )
    options.update(overrides)
    return Scenario(**options)
