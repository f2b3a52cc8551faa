"""Parameters of the controller, mixer and trajectory, and the factories of their cores, ROS-free.

The nodes declare these tables; the tuner and the other offline tools resolve the same tables
(``slung_model.parameters.resolve_parameters``) and call the same factories.
"""

from __future__ import annotations

from typing import Any

from slung_model.actuation import QDroneActuation
from slung_model.parameters import ParameterRangeError, ParamSpec, physical

from .controller import MODES, ControllerConfig, make_controller
from .fractional import APPROXIMATIONS, OperatorSpec
from .gains import DEFAULT_GAINS, from_flat
from .mixer import Mixer
from .shaper import SHAPERS, SWING_MODELS, impulses, shaped, swing_mode
from .terrain import TerrainFollowing, hanging_drop
from .trajectory import StepTrajectory, survey_lines_from_flat

#: The controller law; declared first because the gain parameters depend on it.
MODE_PARAMETER = ParamSpec("mode", "io", f"controller law: {', '.join(MODES)}", choices=MODES)
HEIGHT_REFERENCES = ("map", "ground")

CONTROLLER_PARAMETERS = (
    ParamSpec(
        "approximation",
        "oustaloup",
        f"fractional operator approximation: {', '.join(APPROXIMATIONS)}",
        choices=APPROXIMATIONS,
    ),
    ParamSpec(
        "approximation_order", 5, "N of Oustaloup (2N+1 pairs) / degree of CFE and Matsuda", 1, 20
    ),
    ParamSpec(
        "band_low", 1e-3, "lower band edge of the fractional approximation [rad/s]", 1e-6, 1e2
    ),
    ParamSpec(
        "band_high", 1e3, "upper band edge of the fractional approximation [rad/s]", 1.0, 1e5
    ),
    ParamSpec(
        "discretization",
        "tustin",
        "discretization of the operators: tustin | matched",
        choices=("tustin", "matched"),
    ),
    ParamSpec(
        "derivative_filter_tc",
        0.01,
        "T_v of the filtered derivative s/(T_v s+1), thesis eq. 6.7 [s]",
        1e-4,
        1.0,
    ),
    ParamSpec(
        "derivative_on",
        "measurement",
        "D term on the measurement (no kick) or on the error (eqs. 6.14-6.16)",
        choices=("measurement", "error"),
    ),
    ParamSpec(
        "derivative_dc_zero",
        ControllerConfig.derivative_dc_zero,
        "position D orders 0 < zeta < 1 realized as s * s^(zeta-1), no D output for a constant "
        "position (false: the thesis's s^zeta alone, flat at band_low^zeta below band_low)",
    ),
    ParamSpec(
        "integral_band",
        0.05,
        "x and y integrate only while |position error| < band [m]; 0 = always (z always "
        "integrates)",
        0.0,
        100.0,
    ),
    ParamSpec("hover_feedforward", True, "add (M+m) g to the thrust command"),
    *physical(
        "drone_mass",
        "payload_mass",
        "gravity",
        "kf",
        "l_roll",
        "l_pitch",
        "inertia_x",
        "inertia_y",
        "inertia_z",
    ),
    *physical("cable_length", "damping", "box_size", "sensing"),
    ParamSpec(
        "height_reference",
        "map",
        f"what a setpoint's z is: {' | '.join(HEIGHT_REFERENCES)} (ground: the antenna's, the "
        "payload box's bottom, height above the ground the EKF senses on slung/ground: terrain "
        "following)",
        choices=HEIGHT_REFERENCES,
    ),
    ParamSpec(
        "ground_timeout",
        1.0,
        "terrain following: a ground reading older than this is still flown on, counted stale [s]",
        0.01,
        60.0,
    ),
    ParamSpec(
        "max_swing",
        ControllerConfig.max_swing,
        "lqi: the planned moves hold the cable's angle under this [rad] (the payload's "
        "acceleration under g tan(max_swing))",
        0.001,
        0.5,
    ),
    ParamSpec(
        "ramp_time",
        ControllerConfig.ramp_time,
        "lqi: time the planned payload acceleration takes to change [s]",
        0.01,
        5.0,
    ),
    ParamSpec(
        "estimate_delay",
        ControllerConfig.estimate_delay,
        "lqi and terrain following: the step at t uses the newest EKF estimate (ground reading) "
        "stamped <= t - estimate_delay and, in lockstep, waits for it [s] (default: one LiDAR "
        "scan period)",
        0.0,
        5.0,
    ),
    ParamSpec(
        "estimate_timeout",
        ControllerConfig.estimate_timeout,
        "lqi: no accepted payload update for this long hands over to drone-only control [s]",
        0.01,
        60.0,
    ),
    ParamSpec(
        "handover_time",
        ControllerConfig.handover_time,
        "lqi: time the payload feedback's share takes to go from 0 to 1 or back [s]",
        0.001,
        60.0,
    ),
    ParamSpec(
        "disturbance_bandwidth",
        ControllerConfig.disturbance_bandwidth,
        "lqi: bandwidth at which the EKF's external forces (the wind) are filtered for the "
        "reference that holds the payload still under them; 0: their static equilibrium [rad/s]",
        0.0,
        100.0,
    ),
    ParamSpec(
        "velocity_bandwidth",
        ControllerConfig.velocity_bandwidth,
        "bandwidth of the drone's position/velocity filter on poses + accelerometer (lqi; every "
        "mode outdoors, on the EKF's odometry) [rad/s]",
        0.1,
        200.0,
    ),
    ParamSpec(
        "pose_wait",
        ControllerConfig.pose_wait,
        "a pose enters the drone's state filter at the first step this long after its stamp, so "
        "every layout takes the same poses in the same steps (> the mocap delay; outdoors at "
        "least estimate_delay) [s]",
        0.001,
        1.0,
    ),
    ParamSpec("max_tilt", 0.35, "SMC: limit of the roll and pitch references [rad]", 0.01, 1.5),
    ParamSpec("force_limit_xy", 10.0, "limit of the x and y position forces [N]", 0.01, 1000.0),
    ParamSpec("torque_limit", 1.0, "limit of each torque command [N m]", 0.001, 100.0),
    ParamSpec(
        "control_rate",
        1000.0,
        "control rate the operators are discretized for [Hz]",
        10.0,
        10000.0,
    ),
    ParamSpec(
        "pose_timeout",
        ControllerConfig.pose_timeout,
        "failsafe when the pose is older than this [sim s]",
        0.001,
        60.0,
    ),
    ParamSpec(
        "imu_timeout", 0.1, "failsafe when no IMU sample came for this long [sim s]", 0.001, 60.0
    ),
    ParamSpec(
        "lockstep", True, "wait for a setpoint before the first command (deterministic start)"
    ),
    ParamSpec(
        "status_rate",
        100.0,
        "rate of slung/controller/status [Hz] (1000 = every control step)",
        1.0,
        10000.0,
    ),
)


def gain_parameters(mode: str) -> list[ParamSpec]:
    """One ranged parameter per gain, defaulting to Table 6.1 (io, fo) or our SMC start (smc)."""
    specs = []
    source = {
        "io": "thesis Table 6.1",
        "fo": "thesis Table 6.1",
        "smc": "slung's hand-set SMC start",
        "lqi": "Table 6.1's IO attitude PDs, slung's hand-set LQI weights",
    }[mode]
    for name, value in DEFAULT_GAINS[mode].to_flat().items():
        kind = name.rsplit("_", 1)[1]
        high = 2.0 if kind in ("xi", "zeta") else 100.0 if kind == "boundary" else 1e4
        specs.append(
            ParamSpec(name, value, f"gain {name} ({source}, {mode.upper()} default)", 0.0, high)
        )
    return specs


def build_terrain_following(p: dict) -> TerrainFollowing | None:
    """Return the terrain following of controller parameter values (None: heights in map)."""
    if p["height_reference"] not in HEIGHT_REFERENCES:
        raise ParameterRangeError(
            f"parameter 'height_reference' must be one of {HEIGHT_REFERENCES}, got "
            f"'{p['height_reference']}'"
        )
    if p["height_reference"] == "map":
        return None
    hang = hanging_drop(p["cable_length"], p["box_size"])
    return TerrainFollowing(hang, p["cable_length"], p["estimate_delay"], p["ground_timeout"])


#: Outdoors the drone filter's bandwidth ω and its poses' wait τ keep ω τ at most this: the
#: phase its delayed corrections lose (0.5 rad, 29°) leaves the α-β loop well damped; at 15 rad/s
#: on the EKF's odometry 0.15 s late it diverged within 2 s (``velocity_bandwidth``'s default).
DELAYED_FILTER_PHASE = 0.5


def drone_filter(p: dict) -> dict[str, float]:
    """Return the drone filter's bandwidth and wait: the parameters', bounded outdoors.

    Outdoors the poses are the EKF's odometry, each in by t − ``estimate_delay`` (the lockstep
    rule): the wait is at least that, and the bandwidth at most ``DELAYED_FILTER_PHASE`` / wait.
    """
    if p["sensing"] != "outdoor":
        return {"velocity_bandwidth": p["velocity_bandwidth"], "pose_wait": p["pose_wait"]}
    wait = max(p["pose_wait"], p["estimate_delay"])
    return {
        "velocity_bandwidth": min(p["velocity_bandwidth"], DELAYED_FILTER_PHASE / wait),
        "pose_wait": wait,
    }


def build_config(p: dict) -> ControllerConfig:
    """Return the core controller configuration of parameter values."""
    spec = OperatorSpec(
        method=p["approximation"],
        wl=p["band_low"],
        wh=p["band_high"],
        order=p["approximation_order"],
        dt=1.0 / p["control_rate"],
        derivative_tc=p["derivative_filter_tc"],
        discretization=p["discretization"],
    )
    if p["approximation"] not in APPROXIMATIONS:
        raise ParameterRangeError(
            f"parameter 'approximation' must be one of {APPROXIMATIONS}, got "
            f"'{p['approximation']}'"
        )
    if not p["band_low"] < p["band_high"]:
        raise ParameterRangeError("parameter 'band_low' must be below 'band_high'")
    gains = from_flat(DEFAULT_GAINS[p["mode"]], p)
    config = ControllerConfig(
        mode=p["mode"],
        gains=gains,
        operator=spec,
        total_mass=p["drone_mass"] + p["payload_mass"],
        gravity=p["gravity"],
        hover_feedforward=p["hover_feedforward"],
        l_roll=p["l_roll"],
        l_pitch=p["l_pitch"],
        force_limit_xy=p["force_limit_xy"],
        thrust_max=4.0 * p["kf"],
        torque_limit=p["torque_limit"],
        derivative_on=p["derivative_on"],
        derivative_dc_zero=p["derivative_dc_zero"],
        integral_band=p["integral_band"],
        inertia=(p["inertia_x"], p["inertia_y"], p["inertia_z"]),
        max_tilt=p["max_tilt"],
        payload_mass=p["payload_mass"],
        cable_length=p["cable_length"],
        damping=p["damping"],
        max_swing=p["max_swing"],
        ramp_time=p["ramp_time"],
        estimate_delay=p["estimate_delay"],
        estimate_timeout=p["estimate_timeout"],
        handover_time=p["handover_time"],
        disturbance_bandwidth=p["disturbance_bandwidth"],
        **drone_filter(p),
        pose_timeout=p["pose_timeout"],
    )
    try:
        config.validate()
        make_controller(config)
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc
    return config


def controller_parameters(mode: str) -> list[ParamSpec]:
    """Return every controller parameter of ``mode`` (the law's table and its gains)."""
    if mode not in MODES:
        raise ParameterRangeError(f"parameter 'mode' must be one of {MODES}, got '{mode}'")
    return list(CONTROLLER_PARAMETERS) + gain_parameters(mode)


MIXER_PARAMETERS = (*physical("kf", "kt", "l_roll", "l_pitch"),)


def build_mixer(p: dict[str, Any]) -> Mixer:
    """Return the mixer of ``MIXER_PARAMETERS`` values."""
    try:
        return Mixer(QDroneActuation(p["kf"], p["kt"], p["l_roll"], p["l_pitch"]))
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc


TRAJECTORY_PARAMETERS = (
    ParamSpec(
        "waypoints",
        [0.0, 0.0, 0.0, 1.3],
        "flat list t x y z (s, m in map), one group per waypoint",
        -1e6,
        1e6,
    ),
    ParamSpec(
        "shaper",
        "none",
        f"input shaper of the setpoint steps against the payload's swing: {', '.join(SHAPERS)}",
        choices=SHAPERS,
    ),
    ParamSpec(
        "shaper_model",
        "free",
        "the swing frequency the shaper cancels: free (sqrt(g(M+m)/(M L)), the drone loosely "
        "held, what the IO cascade's closed loop shows) or held (sqrt(g/L), a drone held still)",
        choices=SWING_MODELS,
    ),
    *physical("cable_length", "drone_mass", "payload_mass", "damping", "gravity"),
    ParamSpec(
        "survey_lines",
        [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        "a survey's lines (slung survey plan): flat list t_on t_off number x0 y0 x1 y1 per line "
        "(s, m in map); number -1: none",
        -1e6,
        1e6,
    ),
    ParamSpec(
        "heartbeat_rate",
        1.0,
        "re-publication rate of the active setpoint [Hz, sim time]",
        0.01,
        100.0,
    ),
)


def build_trajectory(p: dict[str, Any]) -> StepTrajectory:
    """Return the setpoint schedule of ``TRAJECTORY_PARAMETERS`` values, shaped by ``shaper``."""
    try:
        survey_lines_from_flat(p["survey_lines"])  # refused here, read by the survey's tools
        steps = StepTrajectory.from_flat([float(v) for v in p["waypoints"]])
        omega, zeta = swing_mode(
            p["cable_length"],
            p["drone_mass"],
            p["payload_mass"],
            p["damping"],
            p["gravity"],
            p["shaper_model"],
        )
        return shaped(steps, impulses(p["shaper"], omega, zeta))
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc
