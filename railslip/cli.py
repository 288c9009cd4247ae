"""Command-line interface: ``railslip reproduce``, ``railslip simulate`` and friends.

Every command checks its inputs before it runs or writes anything; a bad input
prints ``error: <field>: <what is allowed>`` and exits with code 2.
"""
import json
import os
import sys
import time

import click

DT_HELP = "control sample and integration step [s]; the actuator dead time (0.15 s) must be a whole number of steps"


class UserError(click.ClickException):
    """A bad input: printed as 'error: ...' with exit code 2, no traceback."""

    exit_code = 2

    def show(self, file=None):
        click.echo(f"error: {self.format_message()}", err=True)


def _console():
    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else 160)


def _check_dt(dt):
    if not (0 < dt <= 0.01):
        raise UserError(f"--dt: must be in (0, 0.01] s, got {dt}")
    n = 0.15 / dt
    if abs(n - round(n)) > 1e-6:
        raise UserError(f"--dt: the actuator dead time 0.15 s must be a whole number of steps "
                        f"(e.g. 0.001, 0.0005, 0.00025), got {dt}")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="railslip")
def main():
    """railslip: wheel-slip brake control of railway vehicles.

    Adhesion models (beam, bristle, Dahl, LuGre), a quarter-model plant, PI and
    adaptive sliding-mode controllers, and the study of Kim et al. (2011).
    Run 'railslip COMMAND --help' for each command.
    """


@main.command()
@click.option("--out", "out_dir", default="results", show_default=True,
              type=click.Path(file_okay=False), help="folder for tables, time series and figures")
@click.option("--dt", default=1e-3, show_default=True, type=float, help=DT_HELP)
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0),
              help="seed of the random adhesion force")
@click.option("--no-plots", is_flag=True, help="skip the PNG figures")
def reproduce(out_dir, dt, seed, no_plots):
    """Reproduce the paper's Section 7 study (Table 5, Figs. 17-21).

    Runs PI and ASMC, each designed on the beam and on the bristle model, on the
    bristle plant from 100 to 5 km/h with the mass and rail change at 25 s;
    prints the metrics beside the published Table 5 and writes into OUT:
    table5.csv, timeseries_<controller>_<design>.csv (every 10 ms) and
    fig17..fig21 PNG figures.
    """
    _check_dt(dt)
    from . import paper
    from .reproduce import findings, relative_difference, run_cases, table5_rows, write_outputs

    con = _console()
    t0 = time.perf_counter()
    record = max(dt, 0.01) if dt <= 0.01 else dt
    results = run_cases(dt=dt, seed=seed, record_interval=record,
                        progress=lambda c: con.print(f"running {c[0].upper()}-{c[1]} ..."))
    rows = table5_rows(results)
    _print_table5(con, rows, relative_difference)
    for name, ok in findings(rows).items():
        con.print(f"  [{'green' if ok else 'red'}]{'yes' if ok else 'NO '}[/] {name}")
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


@main.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for the metrics, time series and figure")
@click.option("--dt", default=None, type=float, help=DT_HELP + " (overrides the file)")
@click.option("--seed", default=None, type=click.IntRange(min=0), help="overrides run.seed")
@click.option("--no-plots", is_flag=True, help="skip the PNG figure")
def simulate(config, out_dir, dt, seed, no_plots):
    """Run one case defined in a TOML file (see docs/configuration.md, examples/).

    Writes into OUT: metrics.csv (one row), timeseries.csv (every 10 ms unless
    run.record_interval says otherwise), scenario.json (every resolved
    parameter) and summary.png.
    """
    from . import presets  # noqa: F401  (registers the presets)
    from .config import ConfigError, load_config

    try:
        scenario = load_config(config)
        if dt is not None:
            _check_dt(dt)
            scenario = scenario.replace(dt=dt)
        if seed is not None:
            scenario = scenario.replace(seed=seed)
        if scenario.record_interval == 0:
            scenario = scenario.replace(record_interval=max(scenario.dt, 0.01))
    except ConfigError as exc:
        raise UserError(str(exc)) from None
    except ValueError as exc:
        raise UserError(str(exc)) from None
    from .scenario import scenario_to_dict
    from .simulation import simulate as run

    con = _console()
    con.print(f"simulating {scenario.name} ...")
    result = run(scenario)
    os.makedirs(out_dir, exist_ok=True)
    m = result.metrics
    keys = ("braking_distance_m", "braking_time_s", "braking_energy_N2m2s", "brake_work_J",
            "slip_mae", "peak_slip_ratio", "wheel_lock_events", "stopped", "end_time_s")
    with open(os.path.join(out_dir, "metrics.csv"), "w") as fh:
        fh.write(",".join(keys) + "\n")
        fh.write(",".join(f"{m[k]:.6g}" if isinstance(m[k], float) else str(m[k])
                          for k in keys) + "\n")
    result.to_csv(os.path.join(out_dir, "timeseries.csv"))
    with open(os.path.join(out_dir, "scenario.json"), "w") as fh:
        json.dump(scenario_to_dict(scenario), fh, indent=2, default=float)
    if not no_plots:
        import matplotlib

        matplotlib.use("Agg")
        fig = result.plot()
        fig.savefig(os.path.join(out_dir, "summary.png"), dpi=110)
    con.print(result.summary())
    con.print(f"wrote results to {out_dir}/")
    if not result.success:
        sys.exit(1)


if __name__ == "__main__":  # pragma: no cover
    main()
