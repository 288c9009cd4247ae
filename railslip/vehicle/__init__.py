"""A braked rail vehicle: N axles on one body, the track's rail condition, no speed sensor.

See docs/vehicle.md. ``simulate_vehicle(VehicleScenario(base=get_scenario(...)))``.
"""
from .model import Axle, Estimator, Patch, RailVehicle, Track, VehicleScenario, bogie_offsets
from .simulation import VehicleResult, run_vehicle_batch, simulate_vehicle

__all__ = ["Axle", "Estimator", "Patch", "RailVehicle", "Track", "VehicleResult",
           "VehicleScenario", "bogie_offsets", "run_vehicle_batch", "simulate_vehicle"]
from .presets import VEHICLE_SCENARIOS, get_vehicle_scenario, register_vehicle_scenario  # noqa

__all__ += ["VEHICLE_SCENARIOS", "get_vehicle_scenario", "register_vehicle_scenario"]
