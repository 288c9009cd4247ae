"""railslip: wheel-slip brake control of railway vehicles.

Implements Kim, Park, Choi and Yamazaki (2011), "Adaptive Sliding Mode Control
of Adhesion Force in Railway Rolling Stocks": adhesion models, the quarter-model
plant, PI and adaptive sliding-mode controllers, and the paper's Section 7 study.
"""
from importlib.metadata import PackageNotFoundError, version

from .actuator import Actuator
from .adhesion import (ADHESION_MODELS, AdhesionModel, BeamModel, BristleModel, DahlModel,
                       LuGreModel, get_adhesion_model)
from .controllers import ASMController, CONTROLLERS, Controller, PIController, get_controller
from .measurement import Sensors
from .observer import AdhesionObserver
from .plant import CaliperDisturbance, Vehicle
from .result import SimulationResult
from .scenario import SCENARIOS, Event, Scenario, get_scenario
from . import presets  # noqa: E402,F401  (registers the named scenarios)
from .simulation import simulate
from .batch import run_batch
from ._numba import kernel
from .components import ComponentError
from .adhesion.base import FitSpec
from .adhesion.base import register as register_adhesion_model
from .controllers.base import register as register_controller
from .serialize import scenario_from_config, scenario_to_config
from .plugins import load_plugin

try:
    __version__ = version("railslip")
except PackageNotFoundError:  # pragma: no cover
    __version__ = "0.0.0"

__all__ = ["ADHESION_MODELS", "ASMController", "Actuator", "AdhesionModel", "AdhesionObserver",
           "BeamModel", "BristleModel", "CONTROLLERS", "CaliperDisturbance", "Controller",
           "DahlModel", "Event", "LuGreModel", "PIController", "SCENARIOS", "Scenario",
           "Sensors", "SimulationResult", "Vehicle", "get_adhesion_model", "get_controller",
           "get_scenario", "run_batch", "simulate", "kernel", "ComponentError", "FitSpec",
           "register_adhesion_model", "register_controller", "scenario_from_config",
           "scenario_to_config", "load_plugin"]
