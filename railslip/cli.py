"""Command-line interface: ``railslip reproduce``, ``railslip simulate`` and friends.

Every command checks its inputs before it runs or writes anything; a bad input
prints ``error: <field>: <what is allowed>`` and exits with code 2.
"""
import os
import sys
import time

import click

from .cli_errors import OneLineGroup, UserError
from .outputs import OutputError, check_out_dir, check_out_file, make_out_dir
from .validation import check_number
import numpy as np

DT_HELP = ("control sample and integration step [s], at most 0.01; the actuator dead time "
           "must be a whole number of steps")


def _console():
    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else 160)


def _make_out_dir(out_dir, option="--out"):
    """Create the output folder once there is something to write."""
    try:
        return make_out_dir(out_dir, option)
    except OutputError as exc:
        raise UserError(str(exc)) from None


def _check_out(path, option="--out", folder=True):
    """Refuse an unusable output before any work (one helper for every command)."""
    try:
        return check_out_dir(path, option) if folder else check_out_file(path, option)
    except OutputError as exc:
        raise UserError(str(exc)) from None


def _load_plugins(ctx, param, value):
    from .plugins import PluginError, load_plugins

    try:
        load_plugins(value)
    except PluginError as exc:
        raise UserError(str(exc)) from None
    return value


def _check_dt(dt, dead_time):
    """``--dt`` against the dead time of the case being run (the one rule of rules.py)."""
    from .rules import check_time_step

    try:
        return check_time_step(dt, dead_time, "--dt")
    except ValueError as exc:
        raise UserError(str(exc)) from None


@click.group(cls=OneLineGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="railslip")
@click.option("--plugin", "plugins", multiple=True, metavar="FILE", expose_value=False,
              callback=_load_plugins, is_eager=True,
              help="a Python file (or module) defining your own adhesion models or "
                   "controllers (docs/extending.md); repeatable; also RAILSLIP_PLUGINS")
def main():
    """railslip: wheel-slip brake control of railway vehicles.

    Adhesion models (beam, bristle, Dahl, LuGre), a quarter-model plant, PI and
    adaptive sliding-mode controllers, and the study of Kim et al. (2011).
    Run 'railslip COMMAND --help' for each command.
    """


@main.command(short_help="Reproduce the paper's Section 7 study (Table 5, Figs. 17-21).")
@click.option("--out", "out_dir", default="results", show_default=True,
              type=click.Path(file_okay=False), help="folder for tables, time series and figures")
@click.option("--dt", default=1e-3, show_default=True, type=float, help=DT_HELP)
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0, max=2 ** 64 - 1),
              help="seed of the random adhesion force")
@click.option("--no-plots", is_flag=True, help="skip the PNG figures")
def reproduce(out_dir, dt, seed, no_plots):
    """Reproduce the paper's Section 7 study (Table 5, Figs. 17-21).

    Runs PI and ASMC, each designed on the beam and on the bristle model, on the
    bristle plant from 100 to 5 km/h with the mass and rail change at 25 s;
    prints the metrics beside the published Table 5 and writes into OUT:
    table5.csv, timeseries_<controller>_<design>.csv (every 10 ms) and
    fig17..fig22 PNG figures.
    """
    from . import presets  # noqa: F401  (registers the presets)
    from .scenario import get_scenario

    _check_dt(dt, get_scenario("paper-section7").actuator.dead_time)
    from .reproduce import findings, relative_difference, run_cases, table5_rows, write_outputs

    _check_out(out_dir)
    con = _console()
    t0 = time.perf_counter()
    results = run_cases(dt=dt, seed=seed, record_interval=0.01,
                        progress=lambda c: con.print(f"running {c[0].upper()}-{c[1]} ..."))
    rows = table5_rows(results)
    _print_table5(con, rows, relative_difference)
    for name, ok in findings(rows).items():
        con.print(f"  [{'green' if ok else 'red'}]{'yes' if ok else 'NO '}[/] {name}")
    _make_out_dir(out_dir)
    written = write_outputs(results, out_dir, plots=not no_plots)
    con.print(f"wrote {len(written)} files to {out_dir}/ in {time.perf_counter() - t0:.1f} s")
    if not all(r["success"] for r in rows):
        raise UserError("a case did not reach the stop speed; see the table")


def _print_table5(con, rows, reldiff):
    from rich.table import Table

    table = Table(title="Section 7, 100 -> 5 km/h: reproduction vs. paper (Table 5)")
    for col in ("case", "distance [m]", "paper", "diff", "time [s]", "paper", "diff",
                "int Tb^2 dt [N2m2s]", "brake work [MJ]", "slip MAE", "peak slip"):
        table.add_column(col, justify="right")
    for r in rows:
        dd = reldiff(r["braking_distance_m"], r["paper_braking_distance_m"])
        dtm = reldiff(r["braking_time_s"], r["paper_braking_time_s"])
        table.add_row(f"{r['controller'].upper()}-{r['design_model']}",
                      f"{r['braking_distance_m']:.0f}", f"{r['paper_braking_distance_m']:.0f}",
                      f"{dd:+.1%}", f"{r['braking_time_s']:.1f}",
                      f"{r['paper_braking_time_s']:.1f}", f"{dtm:+.1%}",
                      f"{r['braking_energy_N2m2s']:.2e}", f"{r['brake_work_J'] / 1e6:.2f}",
                      f"{r['slip_mae']:.4f}", f"{r['peak_slip_ratio']:.2f}")
    con.print(table)


@main.command(short_help="Run one case defined in a TOML file.")
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for the metrics, time series and figure")
@click.option("--dt", default=None, type=float, help=DT_HELP + " (overrides the file)")
@click.option("--seed", default=None, type=click.IntRange(min=0, max=2 ** 64 - 1),
              help="overrides run.seed (0 to 2^64 - 1)")
@click.option("--no-plots", is_flag=True, help="skip the PNG figure")
def simulate(config, out_dir, dt, seed, no_plots):
    """Run one case defined in a TOML file (see docs/configuration.md, examples/).

    Writes into OUT: metrics.csv (one row), timeseries.csv (every 10 ms unless
    run.record_interval says otherwise), scenario.json (every resolved
    parameter) and summary.png.

    A vehicle configuration (with [vehicle] axle_count or [[vehicle.axles]],
    [track] or [estimator]; docs/vehicle.md, examples/vehicle-4axle.toml) runs
    the N-axle vehicle and writes metrics.csv, axle_metrics.csv, timeseries.csv
    (a column per channel and axle), scenario.json and vehicle.png.
    """
    from . import presets  # noqa: F401  (registers the presets)
    from .config import ConfigError, load_config, read_toml
    from .vehicle.config import is_vehicle_config

    try:
        if is_vehicle_config(read_toml(path=config)):  # [vehicle] axles, [track], [estimator]
            return _simulate_vehicle(config, out_dir, dt, seed, no_plots)
        scenario = load_config(config, record_interval_default=0.01)
        if dt is not None:
            _check_dt(dt, scenario.actuator.dead_time)
            scenario = scenario.replace(dt=dt)
        if seed is not None:
            scenario = scenario.replace(seed=seed)
    except ConfigError as exc:
        raise UserError(str(exc)) from None
    except ValueError as exc:
        raise UserError(str(exc)) from None
    from .simulation import simulate as run

    _check_out(out_dir)
    con = _console()
    con.print(f"simulating {scenario.name} ...")
    try:
        result = run(scenario)
    except ValueError as exc:  # the record would not fit (rules.check_record_size)
        raise UserError(str(exc)) from None
    _make_out_dir(out_dir)
    result.save(out_dir, plots=not no_plots)
    con.print(result.summary())
    con.print(f"wrote results to {out_dir}/")
    if not result.success:
        sys.exit(1)



def _simulate_vehicle(config, out_dir, dt, seed, no_plots):
    """``simulate`` of a vehicle configuration (docs/vehicle.md)."""
    from .config import ConfigError
    from .vehicle.cli import write_vehicle_outputs
    from .vehicle.config import load_vehicle_config
    from .vehicle.simulation import simulate_vehicle

    try:
        vs = load_vehicle_config(config, record_interval_default=0.01)
        if dt is not None:
            _check_dt(dt, vs.base.actuator.dead_time)  # axles' own actuators: checked below
            vs = vs.replace(dt=dt)
        if seed is not None:
            vs = vs.replace(seed=seed)
    except (ConfigError, ValueError) as exc:
        raise UserError(str(exc)) from None
    _make_out_dir(out_dir)
    con = _console()
    con.print(f"simulating {vs.name} ({vs.vehicle.axle_count} axles) ...")
    result = simulate_vehicle(vs)
    write_vehicle_outputs(result, out_dir, plots=not no_plots)
    for i, a in enumerate(result.axle_metrics):
        con.print(f"axle {i + 1}: peak slip {a['peak_slip_ratio']:.3f}, mean mu "
                  f"{a['mean_adhesion_coefficient']:.4f}, locks {a['wheel_lock_events']}")
    con.print(result.summary())
    con.print(f"wrote results to {out_dir}/")
    if not result.success:
        sys.exit(1)


@main.command("vehicle-grid", short_help="Grid sweep of a vehicle configuration to a CSV "
                                         "(a shortcut; see sweep).")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--out", "out_csv", required=True, type=click.Path(dir_okay=False),
              help="CSV of the results: one row per run (the axis values, the vehicle's and "
                   "every axle's metrics)")
def vehicle_grid_cmd(spec, out_csv):
    """Run the Cartesian product of the [[grid]] axes over the vehicle configuration in
    [base] (docs/vehicle.md): any key is an axis (vehicle.axles[2].wheel_radius,
    track.patches[0].length, estimator.kind, adhesion.k_a, ...). Every run is checked
    before any runs; the runs share the compiled vehicle batch.

    A shortcut: one CSV, in memory, grid axes only. 'railslip sweep' runs the same
    spec with Monte-Carlo axes, the resumable Parquet store and Dask."""
    from . import presets  # noqa: F401
    from .config import ConfigError
    from .vehicle.sweep import load_grid_spec, vehicle_grid, write_grid

    folder = os.path.dirname(os.path.abspath(out_csv))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise UserError(f"--out: folder {folder} does not exist or is not writable")
    try:
        base, axes = load_grid_spec(spec)
        df = vehicle_grid(base, axes)
    except (ConfigError, ValueError) as exc:
        raise UserError(str(exc)) from None
    write_grid(df, out_csv)
    _console().print(f"{len(df)} vehicle runs; wrote {out_csv}")


# ---------------------------------------------------------------- identification (issue #3)
@main.command()
@click.option("--v0", "v0", required=True, type=float,
              help="initial braking velocity [km/h]: 30, 60, 100 or 140 (the rig's truth "
                   "tables, Table 2)")
@click.option("--out", "out_csv", required=True, type=click.Path(dir_okay=False),
              help="CSV of the measured signals; the sidecar OUT.json (same name, .json) "
                   "gets the true model, its parameters and the noise")
@click.option("--truth", type=click.Choice(["bristle", "beam"]), default="bristle",
              show_default=True,
              help="adhesion model of the rig rail: the bristle fit at v0 (paper.rig_bristle) "
                   "or the beam model of Table 2 (paper.rig_beam)")
@click.option("--noise", "noise_scale", default=1.0, show_default=True, type=float,
              help="measurement noise as a multiple of the default levels (speed 0.03 m/s, "
                   "wheel speed 0.03 rad/s, brake torque 20 N m, wheel load 150 N); 0 = none")
@click.option("--speed-noise", type=float, default=None, help="std of the speed noise [m/s]")
@click.option("--wheel-speed-noise", type=float, default=None,
              help="std of the wheel-speed noise [rad/s]")
@click.option("--torque-noise", type=float, default=None, help="std of the brake-torque noise [N m]")
@click.option("--load-noise", type=float, default=None, help="std of the wheel-load noise [N]")
@click.option("--sample-rate", default=1000.0, show_default=True, type=float,
              help="logger sample rate [Hz]; 1/rate must be a whole number of 0.1 ms steps")
@click.option("--ramp-rate", default=None, type=float,
              help="brake-torque ramp rate [N m/s] (default 4800: 50 %% slip about 1.55 s "
                   "after the ramp starts, as in Fig. 12)")
@click.option("--brake-start", default=None, type=float,
              help="time the brake ramp starts [s] (default 4.5, Fig. 12)")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0, max=2 ** 64 - 1),
              help="seed of the measurement noise")
def rig(v0, out_csv, truth, noise_scale, speed_noise, wheel_speed_noise, torque_noise,
        load_noise, sample_rate, ramp_rate, brake_start, seed):
    """Run the virtual brake test rig (Sec. 5, Figs. 10-12, Table 1) once.

    A braked wheel (J = 60 kg m^2, r = 0.43 m, B = 0.25 N m s, load 34.5 kN) rolls on
    a rail wheel whose flywheels emulate the 3517 kg per wheel of the vehicle. It
    rolls, then the brake torque rises along a ramp until the slip exceeds 50 %,
    when the brake is released and the wheel spins back up. Writes the measured
    signals (columns time_s, brake_torque_Nm, normal_force_N, wheel_speed_rad_s,
    speed_m_s; noisy, at the sample rate) to OUT and the truth to OUT.json.

    Example: railslip rig --v0 100 --out rig100.csv
    """
    from .rig import RigNoise, RigSetup, run_rig

    try:
        base = RigNoise()
        check_number("--noise", noise_scale, low=0)
        noise = base.scaled(noise_scale)
        noise = RigNoise(speed=noise.speed if speed_noise is None else speed_noise,
                         wheel_speed=noise.wheel_speed if wheel_speed_noise is None
                         else wheel_speed_noise,
                         brake_torque=noise.brake_torque if torque_noise is None
                         else torque_noise,
                         normal_force=noise.normal_force if load_noise is None else load_noise)
        options = dict(initial_speed_kmh=v0, truth=truth, noise=noise, sample_rate=sample_rate,
                       seed=seed)
        if ramp_rate is not None:
            options["ramp_rate"] = ramp_rate
        if brake_start is not None:
            options["brake_start"] = brake_start
        setup = RigSetup(**options)
    except (ValueError, TypeError) as exc:
        raise UserError(_rig_option_names(str(exc))) from None
    _check_out(out_csv, folder=False)
    _check_out(os.path.splitext(out_csv)[0] + ".json", "--out (its .json sidecar)", folder=False)
    record = run_rig(setup)
    csv_path, json_path = record.write(out_csv)
    con = _console()
    v_brake = record.braking_speed_kmh
    if abs(v_brake - v0) > 0.01 * v0:
        con.print(f"warning: the wheel coasted from {v0:g} to {v_brake:.1f} km/h before the "
                  f"brake started at {record.setup.brake_start:g} s; the record (and its "
                  f"sidecar) is a {v_brake:.1f} km/h test on the {v0:g} km/h rail")
    if not np.isfinite(record.release_time):
        con.print("warning: the slip never reached the release threshold before the run ended "
                  "(the rig slowed down or the torque limit was reached first)")
    con.print(f"rig v0 = {v0:g} km/h, truth {truth}: released at "
              f"{record.release_time:.3f} s, {record.measured['time_s'].size} samples")
    con.print(f"wrote {csv_path} and {json_path}")


_RIG_OPTIONS = {"noise.speed": "--speed-noise", "noise.wheel_speed": "--wheel-speed-noise",
                "noise.brake_torque": "--torque-noise", "noise.normal_force": "--load-noise",
                "brake_start and ramp_rate": "--brake-start and --ramp-rate",
                "ramp_rate": "--ramp-rate", "brake_start": "--brake-start",
                "sample_rate": "--sample-rate", "initial_speed_kmh": "--v0", "truth": "--truth"}


def _rig_option_names(msg):
    """A RigSetup message in the rig command's option names."""
    for field, option in _RIG_OPTIONS.items():
        if msg.startswith(field) and msg[len(field):len(field) + 1] in (":", " "):
            return option + msg[len(field):]
    if msg.startswith("the built-in rig truth"):
        return "--v0: " + msg
    return msg


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--model", "models", multiple=True, default=("beam", "bristle"),
              show_default=True,
              help="model(s) to fit: beam, bristle, lugre, dahl or a plugin's model; repeat "
                   "the option for several, 'all' for every identifiable model")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for params.json, fit_errors.csv, TOML snippets and figures")
@click.option("--column", "columns", multiple=True, metavar="QUANTITY=NAME",
              help="column holding a quantity (time, brake_torque, normal_force, "
                   "wheel_speed, speed), e.g. --column speed=v_kmh; repeatable")
@click.option("--unit", "units", multiple=True, metavar="QUANTITY=UNIT",
              help="unit of a quantity: time s|ms, brake_torque 'N m'|'kN m', normal_force "
                   "N|kN, wheel_speed rad/s|rpm|m/s|km/h (circumferential), speed m/s|km/h; "
                   "e.g. --unit speed=km/h; repeatable")
@click.option("--mapping", "mapping_file", type=click.Path(dir_okay=False), default=None,
              help="TOML or JSON file with [columns] and [units] tables (options override it)")
@click.option("--wheel-inertia", default=60.0, show_default=True, type=float,
              help="inertia J of the braked wheel [kg m^2]")
@click.option("--wheel-radius", default=0.43, show_default=True, type=float,
              help="radius r of the braked wheel [m]")
@click.option("--viscous", default=0.25, show_default=True, type=float,
              help="viscous friction torque coefficient B [N m s] (Table 1)")
@click.option("--tau", default=0.05, show_default=True, type=float,
              help="time constant of the adhesion-torque observer's low-pass, eq. (27) [s]")
@click.option("--bin-width", default=0.01, show_default=True, type=float,
              help="slip-bin width of the experimental mean curve, from 0.001 to max-slip / 8")
@click.option("--max-slip", default=0.5, show_default=True, type=float,
              help="top of the fitted slip range")
@click.option("--min-slip", default=0.1, show_default=True, type=float,
              help="a record whose slip never reaches this is refused (the wheel never slips)")
@click.option("--max-evaluations", default=2000, show_default=True,
              type=click.IntRange(min=1, max=1_000_000),
              help="function evaluations allowed per least-squares start")
@click.option("--no-plots", is_flag=True, help="skip the PNG figures")
@click.option("--force", is_flag=True,
              help="fit records that fail a plausibility check (wheel load 1-500 kN, sample "
                   "interval 1e-5 to 1 s, rolling speeds that agree, a speed that falls, "
                   "mu in [0, 1]); they are refused by default, naming the likely unit mistake")
def identify(files, models, out_dir, columns, units, mapping_file, wheel_inertia, wheel_radius,
             viscous, tau, bin_width, max_slip, min_slip, max_evaluations, no_plots, force):
    """Identify adhesion models from brake-test records (Secs. 4-5, Figs. 13-15, Table 3).

    Each FILE is one braking test at one initial braking velocity v0 (read from the
    speed before the brake is applied). The adhesion-torque observer, eqs.
    (25)-(29), gives mu_hat against the slip ratio; the mean curve in slip bins
    is fitted by each model (bounded least squares), and each parameter is fitted
    against v0 across the files (eqs. 30-32; mu_max(v0) = c/(v0 + d)).

    Writes into OUT: params.json (parameters, standard deviations, errors, speed
    dependence), fit_errors.csv (Table 3: a row per model, a column per v0),
    mean_curves.csv, residuals.csv, adhesion_<model>_<v0>.toml (an [adhesion]
    table for 'railslip simulate'), fig13_fits.png, fig14_curves_beam.png,
    fig15_curves_bristle.png. A bad file stops everything before anything is
    written (exit code 2); a fit that does not converge is reported as such
    (exit code 1).

    Example: railslip identify rig30.csv rig60.csv rig100.csv rig140.csv --model all --out fit
    """
    from .identification import ColumnMapping, RecordError, identify as run_identify, \
        write_outputs
    from .identification.fitting import identifiable_models

    allowed = identifiable_models()
    for m in models:
        if m != "all" and m not in allowed:
            raise UserError(f"--model: unknown model {m!r}; allowed: {', '.join(allowed)}, all")
    chosen = list(allowed) if "all" in models else list(dict.fromkeys(models))
    try:
        for name, value in (("--wheel-inertia", wheel_inertia), ("--wheel-radius", wheel_radius),
                            ("--tau", tau), ("--min-slip", min_slip)):
            check_number(name, value, low=0, low_open=True)
        check_number("--bin-width", bin_width, low=MIN_BIN_WIDTH)
        check_number("--max-slip", max_slip, 0.0, 1.0, True, True)
        check_number("--viscous", viscous, low=0)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if bin_width * 8 > max_slip:
        raise UserError(f"--bin-width: at most max-slip / 8 = {max_slip / 8:g}, got {bin_width}")
    _check_out(out_dir)
    seen = {}
    for f in files:
        key = os.path.realpath(f)
        if key in seen:
            raise UserError(f"{f}: given twice (also as {seen[key]}); one file per braking test")
        seen[key] = f
    try:
        mapping = ColumnMapping.from_options(columns, units, mapping_file)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    try:
        result = run_identify(files, chosen, mapping, wheel_inertia=wheel_inertia,
                              viscous_friction=viscous, wheel_radius=wheel_radius,
                              time_constant=tau, bin_width=bin_width, max_slip=max_slip,
                              min_slip=min_slip, max_evaluations=max_evaluations,
                              force=force)
    except RecordError as exc:
        raise UserError(str(exc)) from None
    write_outputs(result, out_dir, plots=not no_plots)
    from rich.table import Table

    con = _console()
    for rec in result.records:
        for note in rec.settings["notes"]:
            con.print(f"note: {rec.path}: {note}")
    table = Table(title="Table 3: mean absolute error of mu against the experimental mean curve")
    table.add_column("model")
    for lab in result.labels:
        table.add_column(f"{lab} km/h", justify="right")
    table.add_column("mean", justify="right")
    for model, row in result.table3().items():
        table.add_row(model, *[f"{row[lab]:.4f}" if np.isfinite(row[lab]) else "failed"
                               for lab in result.labels],
                      f"{row['mean']:.4f}" if np.isfinite(row["mean"]) else "-")
    con.print(table)
    peaks = Table(title="mu_max (beam: parameter; others: peak of the steady curve at v0)")
    peaks.add_column("model")
    for lab in result.labels:
        peaks.add_column(f"{lab} km/h", justify="right")
    for model, fits in result.fits.items():
        peaks.add_row(model, *[f"{f.mu_max:.4f}" if f.converged else "failed" for f in fits])
    con.print(peaks)
    failed = [(m, lab, f.message) for m, fits in result.fits.items()
              for lab, f in zip(result.labels, fits) if not f.converged]
    for m, lab, msg in failed:
        con.print(f"warning: the {m} fit at {lab} km/h did not converge ({msg}); no "
                  f"parameters reported")
    for m, fits in result.fits.items():
        for lab, f in zip(result.labels, fits):
            if f.converged and f.at_bounds:
                con.print(f"note: {m} at {lab} km/h: {', '.join(f.at_bounds)} on a bound")
    con.print(f"wrote results to {out_dir}/")
    if failed:
        sys.exit(1)

MIN_BIN_WIDTH = 1e-3
"""Narrowest slip bin of ``identify`` (500 bins over slip 0-0.5; narrower ones hold noise)."""

SWEEP_EPILOG = """\b
Examples:
  railslip sweep examples/sweep-mc.toml --out results/mc.parquet
  railslip sweep examples/sweep-grid.toml --out results/grid.parquet --workers 2
  railslip sweep spec.toml --out r.parquet --scheduler tcp://10.0.0.5:8786
  railslip sweep examples/vehicle-sweep.toml --out results/vehicle.parquet
"""


@main.command(epilog=SWEEP_EPILOG)
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="Parquet file of the results, one row per run (OUT.parts/ holds the "
                   "finished chunks while the sweep runs)")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="local threads [default: all cores]; ignored with --scheduler")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="run on a Dask distributed cluster, e.g. tcp://HOST:8786")
@click.option("--chunk-size", type=click.IntRange(min=1), default=None,
              help="runs per chunk written [default: the spec's chunk_size or 100]")
@click.option("--figures", "fig_dir", default=None, type=click.Path(file_okay=False),
              help="folder for distributions.png (and heatmap.png for a 2-D grid) "
                   "[default: OUT without .parquet, plus -figures]")
@click.option("--no-plots", is_flag=True, help="skip the figures")
@click.option("--overwrite", is_flag=True,
              help="discard results of a different sweep found at OUT")
@click.option("--quiet", is_flag=True, help="no progress bar and no summary tables")
@click.option("--yes", is_flag=True,
              help="run a sweep of more than 1,000,000 runs (refused without it)")
@click.option("--progress-interval", default=10.0, show_default=True,
              type=click.FloatRange(min=0.1, max=86400),
              help="seconds between progress lines when stdout is not a terminal [s]")
def sweep(spec, out, workers, scheduler, chunk_size, fig_dir, no_plots, overwrite, quiet, yes,
          progress_interval):
    """Run a grid and/or Monte-Carlo sweep defined in SPEC (TOML; docs/sweeps.md).

    SPEC holds a base configuration (a [base] table, exactly what a 'railslip
    simulate' file holds) and axes over any of its parameters: [[grid]] tables
    (parameter, values; their Cartesian product) and [[monte_carlo]] tables
    (parameter, distribution and its parameters; 'runs' samples per grid point).
    The whole spec is checked before anything runs or is written. A [base] that
    is a vehicle configuration ([vehicle] axle_count or [[vehicle.axles]],
    [track], [estimator]) runs the N-axle vehicle: any of its keys is an axis
    (vehicle.axles[2].wheel_radius, track.patches[0].length, estimator.kind,
    ...) and the rows hold the vehicle's and every axle's metrics
    (axle1_peak_slip_ratio, ...; docs/sweeps.md, "Vehicle sweeps").

    Writes OUT (Parquet, one row per run: its inputs, status, error message and
    every metric), OUT's stem + .summary.csv (mean, p5, p50, p95 of each metric
    per group, i.e. per grid point) and + .spec.json, and the figures; prints the
    summary. Finished chunks are kept, so the same command run again after an
    interruption computes only the missing runs. Runs that fail (NaN state,
    max_time reached, a parameter combination that cannot be built) are rows
    with their status and error; they do not stop the sweep.
    """
    from .sweep import SchedulerError, SpecError, connect, load_spec

    if not str(out).endswith(".parquet"):
        raise UserError(f"--out: must be a .parquet file, got {out!r}")
    from .sweep.budget import check_cap, estimate

    try:
        plan = load_spec(spec)
        check_cap(estimate(plan, 1), yes)
    except (SpecError, ValueError) as exc:
        raise UserError(str(exc)) from None
    client = None
    if scheduler:
        try:
            client = connect(scheduler)
        except SchedulerError as exc:
            raise UserError(str(exc)) from None
    try:
        _sweep(plan, out, workers, scheduler, client, chunk_size, fig_dir, no_plots, overwrite,
               quiet, progress_interval)
    finally:
        if client is not None:
            client.close()


def _check_sweep_out(out, fig_dir, plots):
    """Refuse an unusable --out (and --figures) before a sweep computes anything."""
    folder = os.path.dirname(os.path.abspath(out))
    _check_out(out, folder=False) if os.path.isdir(folder) else _check_out(folder)
    stem = os.path.splitext(out)[0]
    parts = out + ".parts"
    if os.path.exists(parts) and not os.path.isdir(parts):
        raise UserError(f"--out: {parts} exists and is not a folder (the sweep keeps its "
                        "finished chunks there); remove it or choose another --out")
    if os.path.isdir(parts) and not os.access(parts, os.W_OK):
        raise UserError(f"--out: folder {parts} is not writable")
    for path in (stem + ".summary.csv", stem + ".spec.json"):
        if os.path.isdir(path):
            raise UserError(f"--out: {path} (written next to OUT) is a folder")
    figures = fig_dir or stem + "-figures"
    if plots and os.path.exists(figures) and not os.path.isdir(figures):
        raise UserError(f"--figures: {figures} exists and is not a folder; pass --figures DIR "
                        "or --no-plots")


def _sweep(plan, out, workers, scheduler, client, chunk_size, fig_dir, no_plots, overwrite,
           quiet, progress_interval=10.0):
    from .sweep import StoreError, print_summary, run_sweep
    from .sweep.summary import write_sweep_outputs
    from .sweep.runner import default_workers, effective_workers

    _check_sweep_out(out, fig_dir, not no_plots)
    con = _console()
    from .sweep.budget import estimate

    if scheduler:
        where = scheduler
        n = max(1, sum(client.nthreads().values())) if client is not None else 1
    else:
        n = effective_workers(workers)
        where = f"{n} local thread(s)"
        if workers is not None and workers > n:
            where += f" (--workers {workers} reduced to the {default_workers()} cores)"
    if not quiet:
        con.print(f"sweep {plan.name!r}: {plan.total} runs ({plan.n_groups} group(s) x "
                  f"{plan.runs_per_group}) on {where}")
        con.print(f"estimate: {estimate(plan, n).text(n)}")
    progress_cb, progress = None, None
    if not quiet and not con.is_terminal:  # a log: plain lines at a steady interval
        from .sweep.progress import LineProgress

        progress = LineProgress(lambda line: click.echo(line), progress_interval)
        progress_cb = progress
        progress.start()
    elif not quiet:
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, ProgressColumn,
                                   TextColumn, TimeElapsedColumn, TimeRemainingColumn)
        from rich.text import Text

        class RateColumn(ProgressColumn):
            def render(self, task):
                speed = task.finished_speed or task.speed
                return Text(f"{speed:.1f} runs/s" if speed else "- runs/s")

        progress = Progress(TextColumn("runs"), BarColumn(), MofNCompleteColumn(),
                            RateColumn(), TextColumn("elapsed"), TimeElapsedColumn(),
                            TextColumn("ETA"), TimeRemainingColumn(), console=con,
                            transient=False)
        task = progress.add_task("sweep", total=plan.total)
        state = {"first": True}

        def progress_cb(done, total):
            if state["first"]:  # runs already stored count as done, not towards the rate
                progress.update(task, completed=0, total=total - done)
                state["offset"], state["first"] = done, False
                return
            progress.update(task, completed=done - state["offset"])

        progress.start()

    def warn(msg):
        click.echo(f"warning: {msg}", err=True)

    try:
        outcome = run_sweep(plan, out, workers=workers, scheduler=client,
                            chunk_size=chunk_size, overwrite=overwrite, progress=progress_cb,
                            warn=warn)
    except StoreError as exc:
        raise UserError(str(exc)) from None
    except KeyboardInterrupt:
        if progress is not None:
            progress.stop()
        click.echo(f"interrupted: the finished chunks are kept in {out}.parts/; run the same "
                   "command again to compute only the missing runs", err=True)
        sys.exit(130)
    finally:
        if progress is not None:
            progress.stop()
    t_outputs = time.perf_counter()
    summary, figures = write_sweep_outputs(plan, outcome, out, plots=not no_plots,
                                           fig_dir=fig_dir)
    outputs_s = time.perf_counter() - t_outputs
    if not quiet:
        print_summary(con, plan, summary, outcome.counts)
    steps = float(outcome.results["steps"].fillna(0).sum())
    con.print(f"{outcome.computed} run(s) computed, {outcome.skipped} already stored, in "
              f"{outcome.wall_s:.1f} s; wrote {out}, {os.path.splitext(out)[0]}.summary.csv"
              + (f" and {len(figures)} figure(s)" if figures else ""))
    if outcome.computed and not quiet:
        con.print(f"({steps / max(outcome.wall_s, 1e-9):.3g} simulated steps/s over the "
                  "whole sweep, including the runs found stored)" if outcome.skipped else
                  f"({steps / max(outcome.wall_s, 1e-9):.3g} simulated steps/s)")
    if outcome.computed and not quiet:  # where the time went (docs/sweeps.md)
        con.print(f"time: preparing runs {outcome.prepare_s:.2f} s, kernel {outcome.kernel_s:.2f} s"
                  f" ({outcome.reruns} run(s) rerun with their whole random force), storing "
                  f"chunks {outcome.store_s:.2f} s, merge {outcome.merge_s:.2f} s, summary and "
                  f"figures {outputs_s:.2f} s")



@main.command(short_help="Phase margins and Bode plot of the paper's slip loops (python-control).")
@click.option("--pade-order", default=6, show_default=True, type=click.IntRange(1, 20),
              help="order of the Pade approximation of the actuator dead time")
@click.option("--bode", default=None, type=click.Path(dir_okay=False),
              help="write the Bode plot of the loops to this PNG file")
@click.option("--csv", "csv_path", default=None, type=click.Path(dir_okay=False),
              help="write the table to this CSV file")
def margins(pade_order, bode, csv_path):
    """Phase margins of the paper's PI and ASMC slip loops (needs railslip[control]).

    At 100 km/h on the Section 7 plant (bristle model, dry rail), at the
    adhesion peak (no adhesion damping: the worst case) and at the beam design's
    reference slip. Columns: the one-state loop of railslip.design with the
    exact dead time (crossover w_c, phase margin), the same loop in
    python-control with a Pade dead time, and the loop on the linearised plant
    (speed, wheel speed, bristle deflection). See docs/control.md.
    """
    from . import control as rc

    if rc.ct is None:
        raise UserError(rc.INSTALL_HINT)
    for opt, path in (("--bode", bode), ("--csv", csv_path)):
        folder = os.path.dirname(os.path.abspath(path)) if path else None
        if folder and not os.path.isdir(folder):
            raise UserError(f"{opt}: folder {folder} does not exist")
    rows = rc.section7_margins(pade_order)
    from rich.table import Table

    table = Table(title=f"Slip loops at 100 km/h (Pade order {pade_order})")
    for col in ("case", "operating point", "slip", "k_a [1/s]", "w_c [rad/s]", "PM exact",
                "PM Pade", "PM linearised"):
        table.add_column(col, justify="left" if col in ("case", "operating point") else "right")
    for r in rows:
        table.add_row(r["case"], r["operating_point"], f"{r['slip_ratio']:.4f}",
                      f"{r['natural_damping_1_s']:.2f}", f"{r['crossover_rad_s']:.2f}",
                      f"{r['phase_margin_exact_deg']:+.1f}", f"{r['phase_margin_pade_deg']:+.1f}",
                      f"{r['phase_margin_linearized_deg']:+.1f}")
    con = _console()
    con.print(table)
    for path in rc.save_margins(rows, csv_path, bode, pade_order):
        con.print(f"wrote {path}")


# ---------------------------------------------------------------- FMI (issue #13)
@main.command("export-fmu", short_help="Write FMI 2.0 co-simulation FMUs of the plant and controller.")
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for plant.fmu and controller.fmu")
@click.option("--part", type=click.Choice(["both", "plant", "controller"]), default="both",
              show_default=True, help="which FMU(s) to write")
@click.option("--dt", default=None, type=float, help=DT_HELP + " (overrides the file)")
def export_fmu(config, out_dir, part, dt):
    """Write FMI 2.0 co-simulation FMUs of the case in CONFIG (docs/fmi.md).

    plant.fmu: input brake_torque_command [N m]; outputs speeds (true and
    measured), slip_ratio, adhesion_force, brake_torque, distance, stopped.
    controller.fmu: inputs measured_speed, measured_wheel_speed; output
    brake_torque_command. Built with pythonfmu (pip install "railslip[fmi]"): the
    importing host needs a Python 3 with railslip installed. The communication
    step must be a whole number of run.dt.
    """
    from .fmi import export_command

    if dt is not None:  # the communication step; export_command checks it against run.dt
        try:
            check_number("--dt", dt, 0.0, 1.0, low_open=True)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    export_command(config, out_dir, part, dt, error=UserError)


# ---------------------------------------------------------------- assessment (issue #10)
@main.command(short_help="Assess WSP controllers on the EN 15595-style suite; CSV and HTML report.")
@click.option("--controller", "controllers", multiple=True, required=True, metavar="NAME",
              help="a controller to assess (repeat to compare): pi, asmc (the paper's, "
                   "bristle design), pi-beam, asmc-beam, or a registered type (conventional)")
@click.option("--suite", "suite_file", default=None, type=click.Path(dir_okay=False),
              help="suite TOML (default: the built-in suite, docs/assessment.md)")
@click.option("--criteria", "criteria_file", default=None, type=click.Path(dir_okay=False),
              help="criteria TOML (default: the built-in criteria)")
@click.option("--scenario", "scenarios", multiple=True, metavar="NAME",
              help="only this scenario (name, or a run such as low-adhesion@160); repeatable")
@click.option("--vehicle", "vehicle_file", default=None, type=click.Path(dir_okay=False),
              help="vehicle configuration TOML (docs/vehicle.md; default: the paper's "
                   "4-axle vehicle with the fastest-axle reference speed)")
@click.option("--out", "out_dir", default="assessment", show_default=True,
              type=click.Path(file_okay=False),
              help="folder for assessment.csv, criteria.csv and report.html")
@click.option("--no-report", is_flag=True, help="skip report.html (and its figures)")
def assess(controllers, suite_file, criteria_file, scenarios, vehicle_file, out_dir, no_report):
    """Run every scenario of the suite for every --controller on the vehicle and judge
    the runs against the criteria (docs/assessment.md). Writes OUT/assessment.csv (one
    row per scenario run, controller and axle, plus a vehicle row), OUT/criteria.csv
    and the self-contained OUT/report.html. Exit code 1 if a criterion failed."""
    from .assessment import run as arun
    from .config import ConfigError

    _check_out(out_dir)
    con = _console()
    try:
        prepared = arun.prepare(vehicle_file, controllers, suite_file, criteria_file,
                                scenarios)
    except (ConfigError, ValueError) as exc:
        raise UserError(str(exc)) from None
    con.print(f"assessing {', '.join(dict.fromkeys(controllers))} on "
              f"{prepared.run_count} scenario runs ...")
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, \
        TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=con, disable=not con.is_terminal) as bar:
        task = bar.add_task("scenarios", total=prepared.run_count)

        def progress(done, total, label):
            bar.update(task, completed=done, description=f"{label:<28}")
            if not con.is_terminal:
                con.print(f"  {done}/{total} {label}")

        result = arun.execute(prepared, progress)
    _print_assessment(con, result)
    _make_out_dir(out_dir)
    result.write(out_dir, report=not no_report)
    con.print(f"wrote {out_dir}/assessment.csv, criteria.csv"
              f"{'' if no_report else ', report.html'} ({result.elapsed_s:.1f} s)")
    if any(o.passed is False for o in result.outcomes):
        sys.exit(1)


def _print_assessment(con, result):
    from rich.table import Table

    table = Table(title="railslip assess: vehicle rows (assessment.csv has every axle)")
    cols = [("run", "run"), ("controller", "controller"), ("stopping_distance_m", "stop [m]"),
            ("reference_distance_m", "ref [m]"), ("distance_extension", "ext"),
            ("adhesion_utilisation", "util"), ("peak_slip_ratio", "peak slip"),
            ("wheel_lock_events", "locks"), ("dump_cycles", "dumps"),
            ("air_vented_kg", "air [kg]"), ("estimator_max_error_kmh", "v_ref err [km/h]"),
            ("passed", "result")]
    for key, head in cols:
        table.add_column(head, justify="left" if key in ("run", "controller", "passed")
                         else "right")
    df = result.table()
    for _, r in df[df["axle"] == "vehicle"].iterrows():
        cells = []
        for key, _ in cols:
            x = r[key]
            if key in ("run", "controller"):
                cells.append(str(x))
            elif key == "passed":
                failed = len(r["failed_criteria"].split(";")) if r["failed_criteria"] else 0
                cells.append({"pass": "[green]pass[/]", "FAIL": f"[red]FAIL[/] ({failed})"
                              }.get(x, "n/a"))
            elif isinstance(x, float) and np.isnan(x):
                cells.append("-")
            else:
                cells.append(f"{x:.4g}" if isinstance(x, float) else str(x))
        table.add_row(*cells)
    con.print(table)
    con.print("FAIL (n): n criteria failed; criteria.csv and report.html list them.")


if __name__ == "__main__":  # pragma: no cover
    main()
