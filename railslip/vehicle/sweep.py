"""Grid sweeps of vehicle runs: any key of a vehicle configuration is an axis.

``vehicle_grid(base, {"estimator.kind": ["fastest_axle", "accelerometer"],
"track.patches[0].length": [50.0, 100.0]})`` builds the Cartesian product of the
axes over a vehicle configuration (a dict as its TOML file holds, or a path),
checks every run's configuration first (a bad value raises
:class:`railslip.config.ConfigError` naming the axis before anything runs), runs
them all in the compiled vehicle batch (:func:`run_vehicle_batch`) and returns one
row per run: the axis values, the vehicle's metrics and the per-axle metrics as
``axle<N>_<metric>`` columns.

A path is the configuration's keys with list indices: ``vehicle.axles[2].wheel_radius``,
``track.patches[0].start``, ``estimator.deceleration_limit``, ``adhesion.k_a``,
``controller.kp``, ``run.dt``. Sections a preset fills without the file naming
them (``adhesion``, ``controller``, ``events``, ``rail.levels``) are copied from
the resolved preset first, so a path can change one value of them.
"""
import copy
import itertools
import re

from ..config import ConfigError, read_toml
from ..serialize import scenario_to_config
from .config import vehicle_from_dict
from .layouts import AXLE_METRICS, VMETRICS
from .simulation import run_vehicle_batch

_PART = re.compile(r"^(\w+)(?:\[(\d+)\])?$")


def _tokens(path):
    out = []
    for part in path.split("."):
        m = _PART.match(part)
        if m is None:
            raise ConfigError(f"axis {path!r}: not a path like 'vehicle.axles[0].wheel_radius'")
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
                raise ConfigError(f"axis {path}: index {key} out of range (the base has "
                                  f"{len(node) if isinstance(node, list) else 0})")
            node = node[key]
            continue
        if key not in node or node[key] is None:
            node[key] = [] if isinstance(nxt, int) else {}
        node = node[key]
    last = tokens[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ConfigError(f"axis {path}: index {last} out of range")
    node[last] = value


def vehicle_grid(base, axes, parallel=True):
    """Run the Cartesian product of ``axes`` over the vehicle configuration ``base``.

    Parameters
    ----------
    base : dict or str
        A vehicle configuration (as parsed TOML) or the path of its file.
    axes : dict
        Parameter path -> list of values.
    parallel : bool
        Run the batch with numba's ``prange`` (both cores).

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    data = read_toml(path=base) if isinstance(base, str) else copy.deepcopy(dict(base))
    resolved = scenario_to_config(vehicle_from_dict(data, "base").base)
    names = list(axes)
    for name in names:
        head = _tokens(name)
        section = head[0]
        if section in ("adhesion", "controller", "events") and section not in data:
            data[section] = copy.deepcopy(resolved[section])
        if section == "rail" and len(head) > 1 and head[1] == "levels" and \
                "levels" not in data.get("rail", {}):
            data.setdefault("rail", {})["levels"] = dict(resolved["rail"]["levels"])
    scenarios, rows = [], []
    for values in itertools.product(*(list(axes[n]) for n in names)):
        run = copy.deepcopy(data)
        for name, value in zip(names, values):
            _set(run, _tokens(name), value, name)
        label = ", ".join(f"{n}={v!r}" for n, v in zip(names, values))
        try:
            scenarios.append(vehicle_from_dict(run, f"run {len(rows)} ({label})"))
        except ConfigError:
            raise
        rows.append(dict(zip(names, values)))
    if not scenarios:
        raise ConfigError("axes: no runs (an axis has no values)")
    counts = {s.vehicle.axle_count for s in scenarios}
    if len(counts) > 1:
        raise ConfigError(f"axes: every run needs the same axle count, got {sorted(counts)}")
    metrics, axle_metrics = run_vehicle_batch(scenarios, parallel=parallel)
    for r, row in enumerate(rows):
        for q, name in enumerate(VMETRICS):
            row[name] = metrics[r, q]
        for i in range(axle_metrics.shape[1]):
            for q, name in enumerate(AXLE_METRICS):
                row[f"axle{i + 1}_{name}"] = axle_metrics[r, i, q]
    return pd.DataFrame(rows)


def load_grid_spec(path):
    """A vehicle grid spec: ``[base]`` (a vehicle configuration) and ``[[grid]]`` tables
    with ``parameter`` and ``values``; returns ``(base, axes)`` (ConfigError if malformed)."""
    raw = read_toml(path=path)
    extra = sorted(set(raw) - {"base", "grid", "name"})
    if extra:
        raise ConfigError(f"{path}: {extra[0]}: unknown field (allowed: name, base, grid)")
    base = raw.get("base")
    if not isinstance(base, dict):
        raise ConfigError(f"{path}: base: a table (the vehicle configuration) is required")
    grid = raw.get("grid")
    if not isinstance(grid, list) or not grid:
        raise ConfigError(f"{path}: grid: at least one [[grid]] table is required")
    axes = {}
    for i, axis in enumerate(grid):
        if not isinstance(axis, dict) or set(axis) != {"parameter", "values"}:
            raise ConfigError(f"{path}: grid[{i}]: needs exactly 'parameter' and 'values'")
        name, values = axis["parameter"], axis["values"]
        if not isinstance(name, str) or not isinstance(values, list) or not values:
            raise ConfigError(f"{path}: grid[{i}]: parameter must be a path and values a "
                              f"non-empty list")
        if name in axes:
            raise ConfigError(f"{path}: grid[{i}].parameter: {name!r} is given twice")
        _tokens(name)
        axes[name] = values
    return base, axes


def write_grid(results, path):
    """Write :func:`vehicle_grid`'s table to a CSV file (9 significant digits)."""
    results.to_csv(path, index=False, float_format="%.9g")
    return path
