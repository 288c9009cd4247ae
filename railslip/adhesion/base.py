"""The adhesion-model contract and the registry of named models.

Every model gives the adhesion coefficient ``mu`` for a slip velocity
``sigma = v - r w`` [m/s], a wheel circumferential speed ``r w`` [m/s], a vehicle
speed ``v`` [m/s], a normal force ``N`` [N] and a rail level ``c`` [-] (1 on the
reference rail; the rail condition scales the friction limit, and for the beam and
bristle models the creep stiffness by ``c^n``, n = ``creep_exponent``).

Adding a model (checklist)
--------------------------
1. Write its compiled kernel(s) in a module of this package: the friction level
   ``g(|sigma|)`` for a member of the LuGre family (see :mod:`.dynamic`), or a
   ``mu_and_slope`` function for a static model (see :mod:`.beam`).
2. Give it a kind code and dispatch on it in :mod:`.kernels`.
3. Write a frozen dataclass subclassing :class:`AdhesionModel` with
   ``kind``, ``dynamic`` and :meth:`parameters`, decorated with ``@register("name")``.
4. Add it to the parametrised tests in ``tests/test_adhesion.py`` (steady state
   against the closed form; time-stepping converges to it).
"""
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass

import numpy as np

from ..validation import check_number

CREEP_EXPONENT = 1.0
"""Default creep exponent n of the beam and bristle models: on a rail of level c the
creep stiffness is c^n times the reference rail's (docs/reconstruction.md, R6)."""

ADHESION_MODELS = {}
"""Registry: model name -> class."""


def register(name):
    """Class decorator that registers an adhesion model under ``name``."""

    def deco(cls):
        cls.name = name
        ADHESION_MODELS[name] = cls
        return cls

    return deco


@dataclass(frozen=True)
class AdhesionModel(ABC):
    """Base class of all adhesion models (parameters only; physics in kernels)."""

    kind = -1
    dynamic = False
    name = "abstract"

    @abstractmethod
    def parameters(self):
        """Parameters packed as a float array for the compiled kernels."""

    # ------------------------------------------------------------------ checks
    @staticmethod
    def _check_positive(field, value):
        check_number(field, value, low=0, low_open=True)

    @staticmethod
    def _check_nonnegative(field, value):
        check_number(field, value, low=0)

    # ------------------------------------------------------------------ API
    def to_dict(self):
        """Parameters by name, with the model's registered name."""
        return {"model": self.name, **asdict(self)}

    def steady_state(self, slip_ratio, speed, rail_level=1.0, normal_force=34.5e3):
        """Steady-state adhesion coefficient mu(slip_ratio, speed) [-].

        Parameters
        ----------
        slip_ratio : array_like
            Slip ratio lambda [-].
        speed : array_like
            Vehicle speed v [m/s] (broadcast against ``slip_ratio``).
        rail_level : float
            Friction-level factor of the rail [-] (1 = reference rail).
        normal_force : float
            Normal force N [N] (the beam model's shape depends on it).

        Returns
        -------
        numpy.ndarray
            mu at constant slip velocity ``lambda v`` and wheel speed ``(1 - lambda) v``.
        """
        from .kernels import steady_array

        lam, v = np.broadcast_arrays(np.asarray(slip_ratio, float), np.asarray(speed, float))
        out = steady_array(self.kind, self.parameters(), lam.ravel().copy(), v.ravel().copy(),
                           float(normal_force), float(rail_level))
        return out.reshape(lam.shape)

    def peak(self, speed, rail_level=1.0, normal_force=34.5e3, max_slip=1.0):
        """Slip ratio and coefficient of the maximum of the steady curve at ``speed``.

        Returns
        -------
        (float, float)
            ``(slip_ratio_at_peak, mu_peak)``.
        """
        from scipy.optimize import minimize_scalar

        grid = np.linspace(1e-4, max_slip, 2001)
        mu = self.steady_state(grid, speed, rail_level, normal_force)
        i = int(np.argmax(mu))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(
            lambda x: -float(self.steady_state(x, speed, rail_level, normal_force)),
            bounds=(lo, hi), method="bounded", options={"xatol": 1e-7})
        return float(res.x), float(-res.fun)


def get_adhesion_model(model, **params):
    """Return an adhesion model from a registered name (with parameters) or an instance."""
    if isinstance(model, AdhesionModel):
        if params:
            raise TypeError("parameters are given with a model name, not with an instance")
        return model
    try:
        cls = ADHESION_MODELS[model]
    except KeyError:
        raise ValueError(f"unknown adhesion model {model!r}; choose one of "
                         f"{sorted(ADHESION_MODELS)}") from None
    return cls(**params)
