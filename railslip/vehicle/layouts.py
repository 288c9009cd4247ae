"""Every packed array of the vehicle engine (:mod:`railslip.vehicle.engine`), named once.

Like :mod:`railslip.layouts` for the quarter model: the packers
(:mod:`railslip.vehicle.simulation`), the engine's slot constants and the
results read these layouts and nothing else. Per-axle arrays have one row per
axle (leading axle first).
"""
from railslip.layouts import Layout

VRUN = Layout(("dt", "max_time", "stop_speed", "record_every", "lock_threshold",
               "random_force_interval", "acceleration_time_constant", "design_normal_force",
               "speed_law", "speed_law_reference", "pitch_height", "conditioning",
               "cell_length"), "vehicle run parameters")
"""Numerical settings of a vehicle run; ``speed_law`` is a code of
:mod:`railslip.adhesion.curtius_kniffler`, ``pitch_height`` [m] the height of the
centre of gravity of the load-transfer model (0: static loads); ``conditioning`` 1
when the adhesion model is conditioned by the track (the recovery model), with the
rail kept in cells of ``cell_length`` [m]."""

VEHICLE = Layout(("mass", "running_resistance", "initial_speed", "disturbance_ratio",
                  "disturbance_decay", "disturbance_frequency", "viscous_growth"),
                 "vehicle parameters")
"""Shared longitudinal dynamics (SI): the vehicle's mass [kg], running resistance
c_r [N s^2/m^2] of the whole vehicle, the initial speed and the caliper disturbance."""

AXLE = Layout(("wheel_radius", "nominal_radius", "wheel_inertia", "viscous_friction",
               "static_load", "offset", "pitch_gain", "delay_steps", "lag_factor", "lag_mean",
               "max_torque"), "axle parameters")
"""One row per axle: true and nominal (what the electronics assumes) wheel radius
[m], inertia [kg m^2], B_0 [N m s], static load [N], distance behind the leading
axle [m] and its brake actuator (dead time in steps, exact lag factors, limit)."""

ESTIMATOR = Layout(("kind", "deceleration_limit", "acceleration_limit", "time_constant_up",
                    "time_constant_down", "accelerometer_bias"), "estimator parameters")
"""The reference-speed estimator (``kind`` a code of :data:`ESTIMATOR_KINDS`)."""

ESTIMATOR_KINDS = ("ideal", "fastest_axle", "accelerometer")
"""Estimator names; their index is the code in the packed array."""

TRACK = Layout(("start", "end", "level", "contaminated"), "track patch columns")
"""Rows of the track's rail condition along the line: from ``start`` to ``end``
[m] (track coordinate of an axle) the rail level is ``level``; outside every
patch the time schedule's level applies. ``contaminated`` (1/0) marks a patch
where a model conditioned by the track (the recovery model) starts degraded;
elsewhere such a model sees clean rail."""

VCHANNELS = Layout(("time_s", "speed_m_s", "speed_estimate_m_s", "speed_estimate_error_m_s",
                    "acceleration_estimate_m_s2", "distance_m", "mass_kg"),
                   "vehicle channels")
"""Channels recorded once per sample."""

AXLE_CHANNELS = Layout(("wheel_speed_rad_s", "slip_ratio", "slip_ratio_ref", "brake_torque_Nm",
                        "brake_command_Nm", "adhesion_force_N", "adhesion_coefficient",
                        "normal_force_N", "rail_level", "track_position_m",
                        "sliding_variable", "conditioning_J_m"), "axle channels")
"""Channels recorded per axle and sample (columns ``VCHANNELS.size + axle *
AXLE_CHANNELS.size + channel``)."""

VMETRICS = Layout(("stopped", "braking_time_s", "braking_distance_m", "brake_work_J",
                   "contact_work_J", "resistance_work_J", "viscous_work_J",
                   "disturbance_work_J", "random_work_J", "initial_kinetic_energy_J",
                   "final_kinetic_energy_J", "mass_change_energy_J", "estimator_max_error_m_s",
                   "estimator_rms_error_m_s", "end_time_s", "steps", "status"),
                  "vehicle metrics")
"""The vehicle's metric vector. ``mass_change_energy_J`` is the kinetic energy a
mass event adds (``(M_new - M_old) v^2 / 2``, the load taken on at speed)."""

AXLE_METRICS = Layout(("peak_slip_ratio", "slip_mae", "wheel_lock_events", "brake_work_J",
                       "contact_work_J", "mean_adhesion_coefficient", "mean_rail_level"),
                      "axle metrics")
"""Per-axle metrics (one row per axle); the means are over the braking time."""
