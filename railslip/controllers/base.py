"""The controller contract and the registry of named controllers.

A controller closes the loop on the slip velocity ``sigma = v - r w``: from the
measured vehicle speed, wheel speed and filtered acceleration it returns a brake
torque command each sample. Every controller carries a *design model*, the
adhesion model it was designed with: it sets the reference slip ratio for each
rail condition (the peak of its steady curve at the design speed) and, for
model-based controllers, the adhesion torque they compensate.

Adding a controller (checklist)
-------------------------------
1. Write its compiled step in a module of this package with the signature of
   :func:`.kernels.controller_step` (parameters array, state array, inputs).
2. Give it a kind code and dispatch on it in :mod:`.kernels`.
3. Write a frozen dataclass subclassing :class:`Controller` that packs its
   gains with :meth:`parameters`, decorated with ``@register("name")``.
4. Add it to the parametrised closed-loop tests in ``tests/test_controllers.py``.
"""
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Mapping, Optional

from ..adhesion import AdhesionModel, get_adhesion_model
from ..validation import check_number

CONTROLLERS = {}
STATE_SIZE = 8
"""Length of the state array every controller kernel receives."""


def register(name):
    """Class decorator that registers a controller under ``name``."""

    def deco(cls):
        cls.name = name
        CONTROLLERS[name] = cls
        return cls

    return deco


@dataclass(frozen=True)
class Controller(ABC):
    """Base of all wheel-slip controllers.

    Parameters
    ----------
    design_model : AdhesionModel or str
        Adhesion model the controller is designed with.
    reference_slip : mapping, optional
        Reference slip ratio per rail-condition name, e.g. ``{"dry": 0.1}``;
        conditions not given take the peak of the design model's steady curve at
        the design speed under that condition's rail level.
    """

    design_model: AdhesionModel = None
    reference_slip: Optional[Mapping[str, float]] = field(default=None)

    kind = -1
    name = "abstract"

    def __post_init__(self):
        if self.design_model is None:
            raise ValueError("controller.design_model is required (e.g. 'bristle')")
        if not isinstance(self.design_model, AdhesionModel):
            object.__setattr__(self, "design_model", get_adhesion_model(self.design_model))
        for cond, lam in (self.reference_slip or {}).items():
            check_number(f"controller.reference_slip.{cond}", lam, 0.0, 1.0, True, True)

    @abstractmethod
    def parameters(self, vehicle, normal_force):
        """Gains packed as a float array for the compiled step."""

    def reference_slips(self, rail_levels, design_speed, normal_force):
        """Reference slip ratio for each rail condition.

        Parameters
        ----------
        rail_levels : mapping
            Rail-condition name -> rail level [-].
        design_speed : float
            Speed at which the design model's peak is read [m/s].
        normal_force : float
            Normal force of the design [N].
        """
        given = dict(self.reference_slip or {})
        out = {}
        for cond, level in rail_levels.items():
            if cond in given:
                out[cond] = float(given[cond])
            else:
                out[cond] = self.design_model.peak(design_speed, level, normal_force)[0]
        return out

    @staticmethod
    def _check(name, value, low=0.0, strict=False):
        check_number(f"controller.{name}", value, low=low, low_open=strict)


def get_controller(controller, **params):
    """Return a controller from a registered name (with parameters) or an instance."""
    if isinstance(controller, Controller):
        return controller
    try:
        cls = CONTROLLERS[controller]
    except KeyError:
        raise ValueError(f"unknown controller {controller!r}; choose one of "
                         f"{sorted(CONTROLLERS)}") from None
    return cls(**params)
