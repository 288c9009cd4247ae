"""Simulation results as objects with labelled series (like python-control's TimeResponseData)."""
from dataclasses import dataclass, field

from .engine import CHANNELS, METRICS, STATUS_NONFINITE, STATUS_OK, STATUS_TIMEOUT

TIMESERIES_COLUMNS = ("time_s", "speed_kmh", "wheel_speed_kmh", "slip_ratio", "slip_ratio_ref",
                      "brake_torque_Nm", "brake_command_Nm", "adhesion_force_N",
                      "adhesion_coefficient", "mass_kg", "normal_force_N", "rail_level",
                      "distance_m", "running_resistance_N", "disturbance_torque_Nm",
                      "random_force_N", "sliding_variable", "adhesion_torque_estimate_Nm",
                      "theta_mass", "theta_viscous", "mass_estimate_kg")
"""Columns of the CSV time series written by :meth:`SimulationResult.to_csv`."""

_MESSAGES = {STATUS_OK: "stopped at the stop speed",
             STATUS_NONFINITE: "a state became NaN or infinite",
             STATUS_TIMEOUT: "max_time reached before the stop speed"}


@dataclass
class SimulationResult:
    """Outcome of one run.

    Attributes
    ----------
    scenario : Scenario
        The inputs that produced it.
    metrics : dict
        Braking distance [m], time [s], energy integral(T_b^2 dt) [N^2 m^2 s], brake work
        integral(T_b w dt) [J], mean |slip - reference| [-], peak slip ratio, wheel-lock
        events, and the run's bookkeeping (see :data:`railslip.engine.METRICS`).
    series : dict
        Channel name -> array (SI, see :data:`railslip.engine.CHANNELS`); empty
        when run with ``record=False``.
    success : bool
        Whether the run reached the stop speed with finite states.
    message : str
        What ended the run.
    """

    scenario: object
    metrics: dict
    series: dict = field(default_factory=dict)
    success: bool = True
    message: str = ""

    @classmethod
    def from_kernel(cls, scenario, data, metrics):
        status = int(metrics[METRICS.index("status")])
        mdict = {name: float(metrics[i]) for i, name in enumerate(METRICS)}
        mdict["stopped"] = bool(mdict["stopped"])
        mdict["wheel_lock_events"] = int(mdict["wheel_lock_events"])
        mdict["steps"] = int(mdict["steps"])
        mdict["status"] = status
        series = {name: data[:, i].copy() for i, name in enumerate(CHANNELS)}
        return cls(scenario, mdict, series, status == STATUS_OK, _MESSAGES[status])

    def __getitem__(self, name):
        return self.series[name]

    @property
    def time(self):
        """Sample times [s]."""
        return self.series["time_s"]

    def to_pandas(self):
        """Time series as a :class:`pandas.DataFrame` indexed by time [s], SI and km/h columns."""
        import pandas as pd

        df = pd.DataFrame({k: v for k, v in self.series.items()})
        radius = self.scenario.vehicle.wheel_radius
        df["speed_kmh"] = df["speed_m_s"] * 3.6
        df["wheel_speed_kmh"] = df["wheel_speed_rad_s"] * radius * 3.6
        return df.set_index("time_s", drop=False)

    def to_csv(self, path):
        """Write the time series with the columns of :data:`TIMESERIES_COLUMNS`."""
        df = self.to_pandas()
        df.loc[:, list(TIMESERIES_COLUMNS)].to_csv(path, index=False, float_format="%.6g")

    def plot(self, ax=None):
        """Plot speeds, slip and brake torque against time; returns the figure."""
        from .plotting import plot_result

        return plot_result(self, ax=ax)

    def summary(self):
        """One-line text summary of the metrics."""
        m = self.metrics
        return (f"{self.scenario.name}: distance {m['braking_distance_m']:.1f} m, "
                f"time {m['braking_time_s']:.2f} s, slip MAE {m['slip_mae']:.4f}, "
                f"{self.message}")
