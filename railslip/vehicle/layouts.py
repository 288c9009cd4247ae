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
               "max_torque",
               # the pneumatic brake cylinder and its WSP valves (railslip.pneumatic)
               "actuator_kind", "demand_pressure", "supply_pressure", "spring_pressure",
               "fill_conductance", "release_conductance", "dump_conductance",
               "critical_ratio", "volume_factor", "density_factor", "torque_gain",
               "deadband",
               # where a valve-driving controller keeps its valves (-1: none)
               "slot_wsp_state", "slot_hold_valve", "slot_dump_valve", "slot_brake_fraction",
               # the channel's watchdog and the slide threshold of the metrics
               "watchdog_limit", "lockout_reset", "slide_threshold", "slide_ratio",
               # faults (codes of FAULT_KINDS)
               "dump_fault", "dump_fault_time", "sensor_fault", "sensor_fault_start",
               "sensor_fault_end",
               # the axle whose cylinder this axle's brake shares (itself: its own)
               "cylinder_leader"), "axle parameters")
"""One row per axle: true and nominal (what the electronics assumes) wheel radius
[m], inertia [kg m^2], B_0 [N m s], static load [N], distance behind the leading
axle [m] and its brake actuator: the EP actuator's dead time in steps, exact lag
factors and limit; ``actuator_kind`` (a code of :data:`ACTUATOR_KINDS`) and the
pneumatic cylinder's pressures [Pa gauge], ISO 6358 conductances [m^3/(s Pa)],
critical ratio, ``R T / V``, ``rho_0 sqrt(T_0/T)``, torque gain [N m/Pa] and the
continuous command's deadband [Pa]; the state slots of a valve-driving controller
(``-1`` when it has none); the watchdog's limit and reset time [s]; the slide
threshold ``slide_threshold + slide_ratio v`` [m/s] of the metrics; the faults;
``cylinder_leader``, the first axle of the group that shares one cylinder (per-bogie
cylinders), or the axle itself."""

ACTUATOR_KINDS = ("ep", "pneumatic")
"""Actuator names; their index is ``actuator_kind``."""

DUMP_FAULTS = ("none", "stuck_open", "stuck_closed")
"""Dump valve faults (``dump_fault``): from ``dump_fault_time`` on, the valve's drive is
stuck energised (open) or the valve is stuck closed."""

SENSOR_FAULTS = ("none", "zero", "hold")
"""Speed-sensor faults (``sensor_fault``): from ``sensor_fault_start`` to
``sensor_fault_end`` the axle's wheel-speed reading is 0 or holds its last value."""

WSP_STATES = ("apply", "hold", "vent", "lockout")
"""Codes of the ``wsp_state`` channel."""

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
                        "sliding_variable", "conditioning_J_m", "cylinder_pressure_Pa",
                        "hold_valve", "dump_valve", "wsp_state", "air_vented_kg"),
                       "axle channels")
"""Channels recorded per axle and sample (columns ``VCHANNELS.size + axle *
AXLE_CHANNELS.size + channel``). ``cylinder_pressure_Pa`` is gauge (0 on the EP
actuator); ``hold_valve`` 1 = closed (supply cut), ``dump_valve`` 1 = open (venting),
as applied (after faults and the watchdog); ``wsp_state`` a code of
:data:`WSP_STATES`; ``air_vented_kg`` cumulative."""

VMETRICS = Layout(("stopped", "braking_time_s", "braking_distance_m", "brake_work_J",
                   "contact_work_J", "resistance_work_J", "viscous_work_J",
                   "disturbance_work_J", "random_work_J", "initial_kinetic_energy_J",
                   "final_kinetic_energy_J", "mass_change_energy_J", "estimator_max_error_m_s",
                   "estimator_rms_error_m_s", "end_time_s", "steps", "status",
                   "air_vented_kg", "free_air_l"),
                  "vehicle metrics")
"""The vehicle's metric vector. ``mass_change_energy_J`` is the kinetic energy a
mass event adds (``(M_new - M_old) v^2 / 2``, the load taken on at speed).
``air_vented_kg`` is the air every cylinder vented, ``free_air_l`` its volume as free
air at 1.013 bar and 15 C [L]."""

AXLE_METRICS = Layout(("peak_slip_ratio", "slip_mae", "wheel_lock_events", "brake_work_J",
                       "contact_work_J", "mean_adhesion_coefficient", "mean_rail_level",
                       "air_vented_kg", "dump_cycles", "longest_vent_s", "slide_time_s",
                       "rms_slip_ratio", "watchdog_trips"),
                      "axle metrics")
"""Per-axle metrics (one row per axle); the means are over the braking time.
``dump_cycles`` counts the dump valve's openings, ``longest_vent_s`` is its longest
continuous opening, ``slide_time_s`` the time with the slip speed above the slide
threshold, ``watchdog_trips`` the watchdog's lockouts (docs/actuation.md)."""
