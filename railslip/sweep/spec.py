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
from dataclasses import dataclass
from typing import Any, List, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .. import __version__, presets  # noqa: F401  (registers the presets)
from .._numba import source_digest
from ..components import registry_digest
from ..config import ConfigError, config_from_dict, read_toml
from ..layouts import METRICS
from ..serialize import scenario_to_config
from ..validation import check_number


class SpecError(ValueError):
    """A sweep spec that cannot run; the message names the field."""


_PATH = re.compile(r"^[A-Za-z_]\w*(\[\d+\])?(\.[A-Za-z_]\w*(\[\d+\])?)*$")

# Most steps of one run and of dead time: one bound with `railslip simulate` (rules.py)
from ..rules import MAX_DELAY_STEPS, MAX_STEPS  # noqa: E402
MAX_SEED = 2 ** 64 - 1
"""Largest noise seed a sweep stores (``run.seed`` is a uint64 column)."""
RESERVED = frozenset({"run", "group", "sample", "status", "error", "label", "metric",
                      "runs", "failed", "mean", "p5", "p50", "p95", *METRICS})
"""Column names of the results and of the summary that an axis may not take."""


class _Strict(BaseModel):
    # strict, as the configuration sections: "10" and true are not numbers, 10.0 is
    # not a count; NaN and infinities are refused
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


def _kind(value):
    """Type of a TOML value as the spec's messages name it."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, dict):
        return "table"
    if isinstance(value, list):
        return "array"
    return type(value).__name__


def _one_kind(values):
    kinds = sorted({_kind(v) for v in values}, key=[_kind(v) for v in values].index)
    if len(kinds) > 1:
        raise ValueError(f"values: all values of an axis must have one type (a results "
                         f"column holds them), got {' and '.join(kinds)}")
    return kinds[0]


class GridAxis(_Strict):
    parameter: str
    values: List[Any] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self):
        _one_kind(self.values)
        return self


Number = Union[int, float]


class MonteCarloAxis(_Strict):
    parameter: str
    distribution: Literal["uniform", "normal", "lognormal", "choice", "integers"]
    low: Optional[Number] = None
    high: Optional[Number] = None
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
            raise ValueError(f"low: must be <= high (got {self.low} > {self.high})")
        if self.distribution == "integers":
            lo, hi = math.ceil(self.low), math.floor(self.high)
            if lo > hi:
                raise ValueError(f"low: no integer lies in [low, high] = [{self.low}, "
                                 f"{self.high}]")
            if lo < -2 ** 63 or hi > 2 ** 63 - 1:
                raise ValueError("low: integers draws lie in [-2^63, 2^63 - 1]")
        if self.distribution == "normal" and not math.isfinite(abs(self.mean)
                                                               + 6 * self.std):
            raise ValueError("std: too large: mean +- 6 std must be finite")
        if self.distribution == "lognormal" and \
                math.log(self.median) + 6 * self.sigma > math.log(np.finfo(float).max):
            raise ValueError("sigma: too large: median * exp(6 sigma) overflows (need "
                             f"ln(median) + 6 sigma <= {math.log(np.finfo(float).max):.1f})")
        if self.values is not None:
            _one_kind(self.values)
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise ValueError(f"weights: one weight per value ({len(self.values)}), got "
                                 f"{len(self.weights)}")
            if min(self.weights) < 0 or not 0 < math.fsum(self.weights) < math.inf:
                raise ValueError("weights: finite numbers >= 0 with a positive, finite sum")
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


def _where(loc):
    """``("monte_carlo", 0, "low")`` -> ``"monte_carlo[0].low"``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part not in ("int", "float"):  # members of a Union[int, float]
            out += f".{part}" if out else str(part)
    return out


def _spec_message(err):
    """One line of a pydantic error of the spec: ``<field>: <what is allowed>``."""
    first = err.errors()[0]
    loc = _where(first["loc"])
    kind = first["type"]
    if kind == "extra_forbidden":
        return f"{loc}: unknown field"
    if kind == "missing":
        return f"{loc}: required"
    if kind == "value_error":  # our validators: "<field>: <message>"
        msg = str(first.get("ctx", {}).get("error", first["msg"]))
        return f"{loc}.{msg}" if loc else msg
    msg = first["msg"]
    if any(p in ("int", "float") for p in first["loc"]):
        msg = "Input should be a finite number"
    got = first.get("input")
    if isinstance(got, (dict, list)):
        return f"{loc}: {msg}"
    return f"{loc}: {msg} (got {got!r})"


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


def _section_from_scenario(section, sc):
    """A preset's section as the configuration writes it (railslip.serialize)."""
    config = scenario_to_config(sc)
    if section == "rail.levels":
        return config["rail"]["levels"]
    return config[section]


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
            raise SpecError(f"{source}: {_spec_message(exc)}") from None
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
        for kind, axes in (("grid", self.grid), ("monte_carlo", self.monte_carlo)):
            for i, axis in enumerate(axes):
                if axis.parameter in RESERVED:
                    raise SpecError(
                        f"{source}: {kind}[{i}].parameter: {axis.parameter!r} is a column "
                        "of the results (run, group, sample, status, error, the metrics and "
                        "the summary's columns); sweep a value inside a section, e.g. "
                        "run.dt")
        self._json_axes = {a.parameter for a in self.grid if _kind(a.values[0])
                           in ("table", "array")}
        self._json_axes |= {a.parameter for a in self.monte_carlo if a.values is not None
                            and _kind(a.values[0]) in ("table", "array")}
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
            _check_size(self.base_scenario)
        except (ConfigError, ValueError) as exc:
            raise SpecError(f"{source}: {exc}") from None
        self.grid_points = list(itertools.product(*[a.values for a in self.grid]))
        self.n_groups = len(self.grid_points)
        self.total = self.n_groups * self.runs_per_group
        self._validate_axes()

    # ------------------------------------------------------------ identity
    @functools.cached_property
    def fingerprint(self):
        """Hash of everything that defines the runs (not chunking or workers).

        Includes the railslip version and a digest of the package's source, so
        results of another version (other presets, models or kernels) are never
        mixed with these.
        """
        keep = {k: v for k, v in self.raw.items()
                if k not in ("chunk_size", "description", "name")}
        keep["railslip"] = {"version": __version__, "source": source_digest(),
                            "components": registry_digest()}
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
                                  .generate_state(1, np.uint64)[0])  # 64 bits
        return out

    def column(self, parameter, value):
        """``value`` of axis ``parameter`` as stored in the results (tables as JSON text)."""
        if parameter in self._json_axes:
            return json.dumps(value, sort_keys=True, default=str)
        return value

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
            dead = check_number("actuator.dead_time", values["actuator.dead_time"], low=0)
            dt = values.get("run.dt", (data.get("run") or {}).get("dt"))
            dt = ref.dt if dt is None else dt
            try:
                dt = check_number("run.dt", dt, low=0, low_open=True)
            except ValueError:
                pass  # not snapped; the configuration check names run.dt
            else:
                if dead / dt > MAX_DELAY_STEPS:
                    raise ValueError(f"actuator.dead_time: at most {MAX_DELAY_STEPS:.0e} steps "
                                     f"of run.dt, got {dead} s / {dt} s = {dead / dt:.3g}")
                values["actuator.dead_time"] = round(dead / dt) * dt
        for p, v in values.items():
            _set(data, tokens[p], v, p)
        sc = config_to_scenario(data, "run")
        _check_size(sc)
        return sc, values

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
        """Each axis value on its own, at the extremes of each distribution, must build.

        A swept dead time is snapped to each run's ``dt``; so while another axis
        is probed, a swept dead time takes its first value (snapped too), as in
        every actual run, instead of the base's.
        """
        self._check_rail_levels()
        probes = [(f"grid[{i}].values[{k}]", axis.parameter, value)
                  for i, axis in enumerate(self.grid) for k, value in enumerate(axis.values)]
        probes += [(f"monte_carlo[{i}].{name}", axis.parameter, value)
                   for i, axis in enumerate(self.monte_carlo) for name, value in _extremes(axis)]
        # the dead time's own values first: then its first value can go with the others
        probes.sort(key=lambda p: p[1] != "actuator.dead_time")
        self._dead = None
        for where, parameter, value in probes:
            self._probe(where, parameter, value)
            if parameter == "actuator.dead_time" and self._dead is None:
                self._dead = value

    def _probe(self, where, parameter, value):
        values = {parameter: value}
        if self._dead is not None and parameter != "actuator.dead_time":
            values["actuator.dead_time"] = self._dead
        try:
            self.scenario(values)
        except (ConfigError, ValueError, TypeError, OverflowError) as exc:
            raise SpecError(f"{self.source}: {where} ({parameter} = {value!r}): "
                            f"{_strip(str(exc))}") from None

    def _check_rail_levels(self):
        """A level under rail.levels must be a condition some run uses."""
        sc = self.base_scenario
        used = {sc.initial_rail} | {e.rail for e in sc.events if e.rail}
        for axis in self.grid:
            if axis.parameter == "rail.initial" or re.fullmatch(r"events\[\d+\]\.rail",
                                                               axis.parameter):
                used |= {v for v in axis.values if isinstance(v, str)}
        for axis in self.monte_carlo:
            if axis.values is not None and (axis.parameter == "rail.initial" or re.fullmatch(
                    r"events\[\d+\]\.rail", axis.parameter)):
                used |= {v for v in axis.values if isinstance(v, str)}
        for kind, axes in (("grid", self.grid), ("monte_carlo", self.monte_carlo)):
            for i, axis in enumerate(axes):
                t = self._tokens[axis.parameter]
                if len(t) == 3 and t[:2] == ["rail", "levels"] and t[2] not in used:
                    raise SpecError(
                        f"{self.source}: {kind}[{i}].parameter: {axis.parameter}: no run uses "
                        f"the rail condition {t[2]!r} (rail.initial and the events use "
                        f"{', '.join(sorted(used))})")


def _check_size(sc):
    """Refuse a run whose arrays would not fit (``ValueError`` naming the fields)."""
    steps = sc.max_time / sc.dt
    if steps > MAX_STEPS:
        raise ValueError(f"run.max_time / run.dt: at most {MAX_STEPS:.0e} steps per run, got "
                         f"{sc.max_time} s / {sc.dt} s = {steps:.3g}")
    if sc.random_force_std > 0 and sc.max_time / sc.random_force_interval > MAX_STEPS:
        raise ValueError(f"noise.random_force_interval: at most {MAX_STEPS:.0e} random-force "
                         f"samples per run, got {sc.max_time} s / {sc.random_force_interval} s")
    if sc.actuator.dead_time / sc.dt > MAX_DELAY_STEPS:
        raise ValueError(f"actuator.dead_time: at most {MAX_DELAY_STEPS:.0e} steps of run.dt, "
                         f"got {sc.actuator.dead_time} s / {sc.dt} s")
    if sc.seed > MAX_SEED:
        raise ValueError(f"run.seed: a sweep stores seeds up to 2^64 - 1, got {sc.seed}")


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
        return int(rng.integers(math.ceil(axis.low), math.floor(axis.high), endpoint=True,
                                dtype=np.int64))
    if d == "choice":
        p = None if axis.weights is None else np.asarray(axis.weights) / sum(axis.weights)
        value = axis.values[int(rng.choice(len(axis.values), p=p))]
        return value
    if d == "normal":
        x = float(rng.normal(axis.mean, axis.std))
    else:
        with np.errstate(over="ignore"):  # beyond 6 sigma; clipped to high if given
            x = float(axis.median * np.exp(rng.normal(0.0, axis.sigma)))
    if axis.low is not None:
        x = max(x, float(axis.low))
    if axis.high is not None:
        x = min(x, float(axis.high))
    return x


def _extremes(axis):
    d = axis.distribution
    if d == "uniform":
        return [("low", axis.low), ("high", axis.high)]
    if d == "integers":
        return [("low", math.ceil(axis.low)), ("high", math.floor(axis.high))]
    if d == "choice":
        return [(f"values[{k}]", v) for k, v in enumerate(axis.values)]
    if d == "normal":
        lo = axis.low if axis.low is not None else axis.mean - 6 * axis.std
        hi = axis.high if axis.high is not None else axis.mean + 6 * axis.std
        return [("mean", axis.mean), ("low" if axis.low is not None else "mean - 6 std", lo),
                ("high" if axis.high is not None else "mean + 6 std", hi)]
    lo = axis.low if axis.low is not None else axis.median * math.exp(-6 * axis.sigma)
    hi = axis.high if axis.high is not None else axis.median * math.exp(6 * axis.sigma)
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
