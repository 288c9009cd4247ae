"""Wheel-slip controllers behind one interface (PI and adaptive sliding mode)."""
from .asmc import ASMController
from .base import CONTROLLERS, Controller, get_controller, register
from .pi import PIController

__all__ = ["ASMController", "CONTROLLERS", "Controller", "PIController", "get_controller",
           "register"]
