"""The sweep specification: a base configuration plus grid and Monte-Carlo axes.

A spec is a TOML file (format in docs/sweeps.md)::

    name = "mc"
    seed = 2011                 # seeds the Monte-Carlo draws and the per-run noise seeds
    runs = 1000                 # Monte-Carlo samples per grid point

    [base]                      # exactly what a `railslip simulate` file holds
    preset = "paper-section7"

    [[grid]]                    # Cartesian product of all grid axes
    parameter = "preset_options.controller"
    values = ["pi", "asmc"]

    [[monte_carlo]]             # drawn independently for every sample
    parameter = "vehicle.mass"
    distribution = "uniform"
    low = 3000.0
    high = 4000.0

A parameter is a path into the base configuration's keys (``run.initial_speed_kmh``,
``events[0].mass``, ``rail.levels.wet``, ``controller.kp``,
``controller.reference_slip.dry``, ...). Sections a preset fills in without the
file naming them (its events, rail levels, adhesion model and controller) are
copied from the resolved preset first, so a path can change one value of them.

Run ``i`` of grid point ``g`` and sample ``j`` has index ``g * runs + j``. Its
Monte-Carlo draws and its noise seed come from ``SeedSequence([seed, j, .])``
only: results do not depend on workers or chunking, and all grid points see
the same samples (common random numbers, so grid points compare pairwise).
"""
import copy
import functools
import hashlib
import itertools
import json
import math
import re
from dataclasses import asdict, dataclass, fields
from typing import Any, List, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .. import presets  # noqa: F401  (registers the presets)
from ..config import ConfigError, _pydantic_message, config_from_dict, read_toml


class SpecError(ValueError):
    """A sweep spec that cannot run; the message names the field."""


_PATH = re.compile(r"^[A-Za-z_]\w*(\[\d+\])?(\.[A-Za-z_]\w*(\[\d+\])?)*$")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class GridAxis(_Strict):
    parameter: str
    values: List[Any] = Field(min_length=1)


class MonteCarloAxis(_Strict):
    parameter: str
    distribution: Literal["uniform", "normal", "lognormal", "choice", "integers"]
    low: Optional[float] = None
    high: Optional[float] = None
    mean: Optional[float] = None
    std: Optional[float] = Field(None, ge=0)
    median: Optional[float] = Field(None, gt=0)
    sigma: Optional[float] = Field(None, ge=0)
    values: Optional[List[Any]] = Field(None, min_length=1)
    weights: Optional[List[float]] = None

    @model_validator(mode="after")
    def _check(self):
        need = {"uniform": ("low", "high"), "normal": ("mean", "std"),
                "lognormal": ("median", "sigma"), "choice": ("values",),
                "integers": ("low", "high")}[self.distribution]
        allowed = set(need) | {"parameter", "distribution"}
        if self.distribution in ("normal", "lognormal"):
            allowed |= {"low", "high"}  # optional truncation (values are clipped)
        if self.distribution == "choice":
            allowed |= {"weights"}
        for name in need:
            if getattr(self, name) is None:
                raise ValueError(f"{name}: required for distribution {self.distribution!r}")
        for name in type(self).model_fields:
            if name not in allowed and getattr(self, name) is not None:
                raise ValueError(f"{name}: not used by distribution {self.distribution!r} "
                                 f"(uses {', '.join(sorted(allowed - {'parameter', 'distribution'}))})")
        if self.low is not None and self.high is not None and not self.low <= self.high:
            raise ValueError(f"low must be <= high (got {self.low} > {self.high})")
        if self.weights is not None:
            if len(self.weights) != len(self.values) or min(self.weights) < 0 \
                    or sum(self.weights) <= 0:
                raise ValueError("weights: one non-negative weight per value, not all 0")
        return self


class SweepSection(_Strict):
    name: Optional[str] = None
    description: Optional[str] = None
    seed: int = Field(0, ge=0, le=2**63 - 1)
    runs: int = Field(1, ge=1, le=10_000_000, description="Monte-Carlo samples per grid point")
    noise_seed: Optional[Literal["per-run", "base"]] = None
    chunk_size: Optional[int] = Field(None, ge=1, le=100_000)
    base: dict
    grid: List[GridAxis] = []
    monte_carlo: List[MonteCarloAxis] = []


# --------------------------------------------------------------------- paths
def parse_path(path):
    """``"events[0].mass"`` -> ``["events", 0, "mass"]``."""
    if not _PATH.match(path):
        raise ValueError(f"not a parameter path like 'vehicle.mass' or 'events[0].time': "
                         f"{path!r}")
    out = []
    for part in path.split("."):
        m = re.match(r"^(\w+)(?:\[(\d+)\])?$", part)
        out.append(m.group(1))
        if m.group(2) is not None:
            out.append(int(m.group(2)))
    return out


def _set(data, tokens, value, path):
    node = data
    for i, key in enumerate(tokens[:-1]):
        nxt = tokens[i + 1]
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise ValueError(f"{path}: index {key} out of range (the base has {size})")
            node = node[key]
            continue
        if not isinstance(node, dict):
            raise ValueError(f"{path}: {key!r} is not a table")
        if key not in node or node[key] is None:
            node[key] = [] if isinstance(nxt, int) else {}
        elif isinstance(node[key], str) and not isinstance(nxt, int):
            node[key] = {"model": node[key]}  # design_model = "beam" -> a table
        node = node[key]
    last = tokens[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ValueError(f"{path}: index {last} out of range")
    elif not isinstance(node, dict):
        raise ValueError(f"{path}: parent is not a table")
    node[last] = value


def _section_of(tokens):
    """Section a preset fills that this path edits inside, or None."""
    head = tokens[0]
    if head in ("events", "controller", "adhesion"):
        return head
    if head == "rail" and len(tokens) > 1 and tokens[1] == "levels":
        return "rail.levels"
    return None


def _plain(value):
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def _section_from_scenario(section, sc):
    if section == "events":
        return [{k: v for k, v in asdict(e).items() if v is not None} for e in sc.events]
    if section == "rail.levels":
        return dict(sc.rail_levels)
    if section == "adhesion":
        return _plain(sc.adhesion.to_dict())
    ctrl = sc.controller
    out = {"type": ctrl.name}
    for f in fields(ctrl):
        value = getattr(ctrl, f.name)
        if f.name == "design_model":
            out["design_model"] = _plain(value.to_dict())
        elif value is not None:
            out[f.name] = _plain(value)
    return out


def config_to_scenario(data, source="base"):
    """Build a Scenario from a configuration as a dict (raises :class:`ConfigError`)."""
    return config_from_dict(data, source)


# --------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class Run:
    """One run of a sweep: its index, grid point, sample and parameter values."""

    index: int
    group: int
    sample: int
    values: dict


class SweepPlan:
    """A validated spec, able to list its runs and build any run's scenario.

    Parameters
    ----------
    raw : dict
        The spec as parsed from TOML.
    source : str
        Name used in error messages.
    """

    def __init__(self, raw, source="<spec>"):
        self.raw = copy.deepcopy(raw)
        self.source = source
        try:
            self.spec = SweepSection(**raw)
        except ValidationError as exc:
            raise SpecError(f"{source}: {_pydantic_message(exc)}") from None
        self.base = self.spec.base
        self.runs_per_group = self.spec.runs
        self.grid = self.spec.grid
        self.monte_carlo = self.spec.monte_carlo
        self.axes = [a.parameter for a in self.grid] + [a.parameter for a in self.monte_carlo]
        self._tokens = {}
        for kind, axes in (("grid", self.grid), ("monte_carlo", self.monte_carlo)):
            for i, axis in enumerate(axes):
                try:
                    self._tokens[axis.parameter] = parse_path(axis.parameter)
                except ValueError as exc:
                    raise SpecError(f"{source}: {kind}[{i}].parameter: {exc}") from None
        if len(set(self.axes)) != len(self.axes):
            dup = sorted({p for p in self.axes if self.axes.count(p) > 1})
            raise SpecError(f"{source}: parameter {dup[0]!r} is on more than one axis")
        self.noise_seed = self.spec.noise_seed or (
            "per-run" if self.runs_per_group > 1 else "base")
        if self.noise_seed == "per-run" and "run.seed" in self.axes:
            raise SpecError(f"{source}: noise_seed = 'per-run' conflicts with an axis on "
                            "run.seed; set noise_seed = 'base'")
        self._cache = {}
        try:
            self.base_scenario = config_to_scenario(copy.deepcopy(self.base), "base")
        except ConfigError as exc:
            raise SpecError(f"{source}: {exc}") from None
        self.grid_points = list(itertools.product(*[a.values for a in self.grid]))
        self.n_groups = len(self.grid_points)
        self.total = self.n_groups * self.runs_per_group
        self._validate_axes()

    # ------------------------------------------------------------ identity
    @functools.cached_property
    def fingerprint(self):
        """Hash of everything that defines the runs (not chunking or workers)."""
        keep = {k: v for k, v in self.raw.items()
                if k not in ("chunk_size", "description", "name")}
        text = json.dumps(keep, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def name(self):
        return self.spec.name or "sweep"

    # ------------------------------------------------------------ runs
    def group_values(self, group):
        return dict(zip([a.parameter for a in self.grid], self.grid_points[group]))

    def sample_values(self, sample):
        """Monte-Carlo draws of sample ``sample`` (independent of everything else)."""
        rng = np.random.default_rng(np.random.SeedSequence([self.spec.seed, sample, 0]))
        out = {}
        for axis in self.monte_carlo:
            out[axis.parameter] = _draw(axis, rng)
        if self.noise_seed == "per-run":
            out["run.seed"] = int(np.random.SeedSequence([self.spec.seed, sample, 1])
                                  .generate_state(1, np.uint32)[0])
        return out

    def run(self, index):
        """The :class:`Run` with global index ``index``."""
        if not 0 <= index < self.total:
            raise IndexError(index)
        group, sample = divmod(int(index), self.runs_per_group)
        values = self.group_values(group)
        values.update(self.sample_values(sample))
        return Run(int(index), group, sample, values)

    def scenario(self, values):
        """Scenario of a run with these parameter values; returns ``(scenario, values)``.

        ``values`` comes back with what was actually used (the dead time snapped
        to a whole number of steps). Raises :class:`ConfigError` or ``ValueError``.
        """
        values = dict(values)
        data = copy.deepcopy(self.base)
        tokens = {p: self._tokens.get(p) or parse_path(p) for p in values}
        need = sorted({s for p, t in tokens.items() if (s := _section_of(t)) is not None
                       and not _present(data, s)})
        if need or "actuator.dead_time" in values:
            # What a preset fills in depends only on the preset and its options.
            pre = copy.deepcopy(data)
            for p, v in values.items():
                if tokens[p][0] in ("preset", "preset_options"):
                    _set(pre, tokens[p], v, p)
            ref = self._reference(pre)
            for s in need:
                _set(data, s.split("."), copy.deepcopy(_section_from_scenario(s, ref)), s)
        if "actuator.dead_time" in values:
            dt = values.get("run.dt", data.get("run", {}).get("dt")) or ref.dt
            steps = round(float(values["actuator.dead_time"]) / float(dt))
            values["actuator.dead_time"] = steps * float(dt)
        for p, v in values.items():
            _set(data, tokens[p], v, p)
        return config_to_scenario(data, "run"), values

    def _reference(self, data):
        """Scenario of a base-like configuration, cached (grid points repeat)."""
        key = json.dumps(data, sort_keys=True, default=str)
        if key not in self._cache:
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = config_to_scenario(data, "run")
        return self._cache[key]

    # ------------------------------------------------------------ validation
    def _validate_axes(self):
        """Each axis value on its own, at the extremes of each distribution, must build."""
        for i, axis in enumerate(self.grid):
            for k, value in enumerate(axis.values):
                self._probe(f"grid[{i}].values[{k}]", axis.parameter, value)
        for i, axis in enumerate(self.monte_carlo):
            for name, value in _extremes(axis):
                self._probe(f"monte_carlo[{i}].{name}", axis.parameter, value)

    def _probe(self, where, parameter, value):
        try:
            self.scenario({parameter: value})
        except (ConfigError, ValueError, TypeError) as exc:
            raise SpecError(f"{self.source}: {where} ({parameter} = {value!r}): "
                            f"{_strip(str(exc))}") from None


def _strip(msg):
    return msg[len("run: "):] if msg.startswith("run: ") else msg


def _present(data, section):
    node = data
    for key in section.split("."):
        if not isinstance(node, dict) or node.get(key) is None:
            return False
        node = node[key]
    return True


def _draw(axis, rng):
    d = axis.distribution
    if d == "uniform":
        return float(rng.uniform(axis.low, axis.high))
    if d == "integers":
        return int(rng.integers(math.ceil(axis.low), math.floor(axis.high), endpoint=True))
    if d == "choice":
        p = None if axis.weights is None else np.asarray(axis.weights) / sum(axis.weights)
        value = axis.values[int(rng.choice(len(axis.values), p=p))]
        return value
    if d == "normal":
        x = float(rng.normal(axis.mean, axis.std))
    else:
        x = float(axis.median * np.exp(rng.normal(0.0, axis.sigma)))
    if axis.low is not None:
        x = max(x, axis.low)
    if axis.high is not None:
        x = min(x, axis.high)
    return x


def _extremes(axis):
    d = axis.distribution
    if d in ("uniform", "integers"):
        return [("low", axis.low), ("high", axis.high)]
    if d == "choice":
        return [(f"values[{k}]", v) for k, v in enumerate(axis.values)]
    if d == "normal":
        lo = axis.low if axis.low is not None else axis.mean - 6 * axis.std
        hi = axis.high if axis.high is not None else axis.mean + 6 * axis.std
        return [("mean", axis.mean), ("low" if axis.low is not None else "mean - 6 std", lo),
                ("high" if axis.high is not None else "mean + 6 std", hi)]
    lo = axis.low if axis.low is not None else axis.median * np.exp(-6 * axis.sigma)
    hi = axis.high if axis.high is not None else axis.median * np.exp(6 * axis.sigma)
    return [("median", axis.median), ("low" if axis.low is not None else "median e^-6sigma", lo),
            ("high" if axis.high is not None else "median e^6sigma", hi)]


def parse_spec(text, source="<spec>"):
    """Parse and validate a sweep spec from TOML text (raises :class:`SpecError`)."""
    return SweepPlan(read_toml(text, source, error=SpecError), source)


def load_spec(path):
    """Read and validate a sweep spec file; returns a :class:`SweepPlan`."""
    return SweepPlan(read_toml(path=path, error=SpecError), str(path))


@functools.lru_cache(maxsize=8)
def plan_from_json(text, source="<spec>"):
    """A :class:`SweepPlan` from its raw spec as JSON (cached per process, for workers)."""
    return SweepPlan(json.loads(text), source)
