"""The plant's parameters and the factory that turns them into a ``VehicleSimulation``, ROS-free.

The plant node declares ``PLANT_PARAMETERS`` and the offline tools (tuner, compare, sweep)
resolve the same table; both call ``build_simulation``, so one set of values gives one plant.
"""

from __future__ import annotations

import math

import numpy as np

from slung_model.actuation import QDroneActuation
from slung_model.dynamics import SlungParams, initial_state
from slung_model.parameters import ParameterRangeError, ParamSpec, physical
from slung_model.receivers import FIX_STATES
from slung_model.rotations import quaternion_from_rpy
from slung_model.terrain import TERRAIN_PARAMETERS, terrain_from_parameters

from .cable import Ground
from .gnss import GnssConfig, parse_episodes
from .plant import PlantConfig
from .simulation import SensorConfig, VehicleSimulation
from .wind import WindConfig

#: The gust stream's seed is the node's seed plus this (independent of the sensor streams).
WIND_SEED_OFFSET = 7919

#: The RTK receiver's parameters (``sensing: outdoor``; ``gnss`` has the error model).
GNSS_PARAMETERS = (
    ParamSpec("gnss_rate", GnssConfig.rate, "GNSS fix rate [Hz]", 1.0, 100.0),
    ParamSpec(
        "gnss_latency",
        GnssConfig.latency,
        "GNSS latency from a fix's epoch to its release [s]",
        0.0,
        1.0,
    ),
    ParamSpec(
        "gnss_multipath_horizontal",
        GnssConfig.multipath_horizontal,
        "GNSS multipath (Gauss-Markov) sigma east, north [m]",
        0.0,
        10.0,
    ),
    ParamSpec(
        "gnss_multipath_vertical",
        GnssConfig.multipath_vertical,
        "GNSS multipath (Gauss-Markov) sigma up [m]",
        0.0,
        10.0,
    ),
    ParamSpec(
        "gnss_multipath_time",
        GnssConfig.multipath_time,
        "GNSS multipath correlation time [s]",
        0.01,
        3600.0,
    ),
    ParamSpec(
        "gnss_state",
        GnssConfig.state,
        "GNSS fix state outside the episodes",
        choices=FIX_STATES,
    ),
    ParamSpec(
        "gnss_episodes",
        [""],
        "GNSS fix-state episodes 'STATE START END' [s], e.g. 'float 20 30' 'none 40 45' ('' none)",
    ),
)

PLANT_PARAMETERS = (
    *physical(
        "drone_mass",
        "payload_mass",
        "cable_length",
        "damping",
        "gravity",
        "kf",
        "kt",
        "l_roll",
        "l_pitch",
    ),
    *physical("inertia_x", "inertia_y", "inertia_z", *TERRAIN_PARAMETERS, "box_size"),
    *physical("sensing", "datum"),
    ParamSpec("ground_contact", True, "the payload rests on the ground, the drone crashes on it"),
    ParamSpec("ground_friction", Ground.friction, "Coulomb friction payload-ground", 0.0, 5.0),
    ParamSpec(
        "cable_restitution",
        Ground.restitution,
        "restitution of the cable's jerk when it becomes taut again (0: inelastic)",
        0.0,
        1.0,
    ),
    ParamSpec(
        "fixed_drone", False, "pendulum rig: the drone is held fixed, only the payload swings"
    ),
    ParamSpec("control_rate", 1000.0, "control / plant step rate [Hz]", 10.0, 10000.0),
    ParamSpec("substeps", 1, "RK4 steps per control period", 1, 100),
    ParamSpec("lockstep", True, "advance only on the motor command for the current step"),
    ParamSpec(
        "command_timeout",
        2.0,
        "lockstep: wall seconds to wait for a command before holding the last",
        0.001,
        600.0,
    ),
    ParamSpec("real_time_factor", 1.0, "free-running: sim seconds per wall second", 0.01, 1000.0),
    ParamSpec("duration", 0.0, "stop advancing at this sim time [s]; 0 runs forever", 0.0, 1e7),
    ParamSpec("keep_alive", False, "stay up after reaching duration (default: exit with 0)"),
    ParamSpec(
        "max_lead",
        0.0,
        "lockstep: stay at most this far [sim s] ahead of the newest state the recorder reports "
        "on slung/recorder/progress, so a recorder in another process never falls behind by "
        "more than that; 0: do not wait",
        0.0,
        60.0,
    ),
    ParamSpec(
        "wait_for_pose_subscribers",
        0,
        "lockstep: hold the first step until slung/mocap/pose and slung/imu have this many "
        "subscribers each (controller, recorder, ekf: an EKF matched late would miss the first "
        "poses and IMU samples)",
        0,
        100,
    ),
    ParamSpec(
        "wait_for_subscribers",
        0,
        "lockstep: hold the first step until slung/state has this many subscribers (a recorder)",
        0,
        100,
    ),
    ParamSpec(
        "state_rate", 100.0, "rate of slung/state [Hz] (a divisor of control_rate)", 1.0, 10000.0
    ),
    ParamSpec(
        "clock_rate",
        100.0,
        "rate of /clock [Hz] (a divisor of control_rate; Gazebo's pub_clock_frequency): the "
        "resolution of sim-time timers and of the recorder's log times; message stamps are exact",
        1.0,
        10000.0,
    ),
    ParamSpec("mocap_rate", SensorConfig.mocap_rate, "motion capture rate [Hz]", 1.0, 1000.0),
    ParamSpec(
        "mocap_delay", SensorConfig.mocap_delay, "motion capture transport delay [s]", 0.0, 1.0
    ),
    ParamSpec(
        "mocap_position_noise",
        SensorConfig.mocap_position_noise,
        "motion capture position noise 1 sigma [m]",
        0.0,
        1.0,
    ),
    ParamSpec(
        "mocap_orientation_noise",
        SensorConfig.mocap_orientation_noise,
        "motion capture orientation noise 1 sigma [rad]",
        0.0,
        1.0,
    ),
    ParamSpec(
        "imu_orientation_noise",
        SensorConfig.imu_orientation_noise,
        "IMU attitude noise 1 sigma [rad]",
        0.0,
        1.0,
    ),
    ParamSpec(
        "imu_gyro_noise", SensorConfig.imu_gyro_noise, "IMU rate noise 1 sigma [rad/s]", 0.0, 10.0
    ),
    ParamSpec(
        "imu_accel_noise",
        SensorConfig.imu_accel_noise,
        "IMU accelerometer noise 1 sigma [m/s^2]",
        0.0,
        100.0,
    ),
    ParamSpec("seed", 0, "seed of every noise stream of the plant", 0, 2**31 - 1),
    ParamSpec(
        "initial_drone_position",
        [0.0, 0.0, 1.1],
        "initial drone position in map [m]",
        -1e4,
        1e4,
        3,
    ),
    ParamSpec(
        "initial_payload_offset",
        [0.0, 0.0],
        "initial payload x, y relative to the drone [m]",
        -20.0,
        20.0,
        2,
    ),
    ParamSpec(
        "initial_payload_velocity",
        [0.0, 0.0],
        "initial payload x, y velocity relative to the drone [m/s]",
        -100.0,
        100.0,
        2,
    ),
    ParamSpec(
        "initial_attitude",
        [0.0, 0.0, 0.0],
        "initial roll, pitch, yaw (ZYX) [rad]",
        -math.pi,
        math.pi,
        3,
    ),
    ParamSpec(
        "payload_force",
        [0.0, 0.0, 0.0],
        "constant direct force on the payload in map [N]",
        -1e3,
        1e3,
        3,
    ),
    ParamSpec(
        "drone_force",
        [0.0, 0.0, 0.0],
        "constant external force on the drone in map [N]",
        -1e3,
        1e3,
        3,
    ),
    ParamSpec("wind_mean", [0.0, 0.0, 0.0], "mean wind in map [m/s]", -50.0, 50.0, 3),
    ParamSpec("wind_sigma_horizontal", 0.0, "Dryden turbulence sigma in x, y [m/s]", 0.0, 20.0),
    ParamSpec("wind_sigma_vertical", 0.0, "Dryden turbulence sigma in z [m/s]", 0.0, 20.0),
    ParamSpec("wind_length_scale", 5.0, "Dryden scale length L [m]", 0.1, 1000.0),
    ParamSpec(
        "wind_airspeed", 2.0, "Dryden frozen-turbulence reference speed V [m/s]", 0.1, 100.0
    ),
    ParamSpec(
        "wind_drone_drag",
        0.0,
        "linear drag of the drone on the relative air velocity [N s/m] (0: no wind)",
        0.0,
        100.0,
    ),
    ParamSpec(
        "wind_payload_drag",
        0.0,
        "linear drag of the payload on the relative air velocity [N s/m]",
        0.0,
        100.0,
    ),
    ParamSpec(
        "wind_drone_drag_area",
        0.0,
        "pressure drag area C_d A of the drone [m^2]: F = rho/2 C_d A |r| r on the relative air "
        "velocity r",
        0.0,
        10.0,
    ),
    ParamSpec(
        "wind_payload_drag_area",
        0.0,
        "pressure drag area C_d A of the payload [m^2] (a box face A with C_d about 1.05)",
        0.0,
        10.0,
    ),
    ParamSpec("wind_air_density", 1.225, "air density rho [kg/m^3]", 0.1, 2.0),
    *GNSS_PARAMETERS,
)


def initial_state_of(p: dict) -> np.ndarray:
    """Return the plant's initial state (17,) of parameter values.

    ``ParameterRangeError`` if the payload's offset does not fit the cable.
    """
    offset = p["initial_payload_offset"]
    if math.hypot(*offset) >= 0.99 * p["cable_length"]:
        raise ParameterRangeError(
            f"parameter 'initial_payload_offset' = {offset} must be shorter than "
            f"'cable_length' = {p['cable_length']} m"
        )
    return initial_state(
        p["initial_drone_position"],
        offset,
        payload_relative_velocity=p["initial_payload_velocity"],
        quaternion=quaternion_from_rpy(*p["initial_attitude"]),
    )


def build_simulation(p: dict) -> VehicleSimulation:
    """Return the core simulation of parameter values; ``ParameterRangeError`` if inconsistent."""
    params = SlungParams.from_mapping(p)
    terrain = terrain_from_parameters(p)
    ground = Ground(
        height=terrain.height,
        terrain=terrain,
        contact_height=0.5 * p["box_size"][2],
        friction=p["ground_friction"],
        restitution=p["cable_restitution"],
        enabled=p["ground_contact"],
    )
    config = PlantConfig(
        params,
        QDroneActuation(p["kf"], p["kt"], p["l_roll"], p["l_pitch"]),
        dt=1.0 / p["control_rate"],
        substeps=p["substeps"],
        ground=ground,
    )
    state = initial_state_of(p)
    sensors = SensorConfig(
        p["mocap_rate"],
        p["mocap_delay"],
        p["mocap_position_noise"],
        p["mocap_orientation_noise"],
        p["imu_orientation_noise"],
        p["imu_gyro_noise"],
        p["imu_accel_noise"],
        p["seed"],
    )
    wind = WindConfig(
        tuple(p["wind_mean"]),
        p["wind_sigma_horizontal"],
        p["wind_sigma_vertical"],
        p["wind_length_scale"],
        p["wind_airspeed"],
        p["wind_drone_drag"],
        p["wind_payload_drag"],
        seed=p["seed"] + WIND_SEED_OFFSET,
        drone_drag_area=p["wind_drone_drag_area"],
        payload_drag_area=p["wind_payload_drag_area"],
        air_density=p["wind_air_density"],
    )
    try:
        gnss = gnss_config(p) if p["sensing"] == "outdoor" else None
        return VehicleSimulation(
            config, state, sensors, p["payload_force"], p["drone_force"], wind, gnss
        )
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc


def gnss_config(p: dict) -> GnssConfig:
    """Return the receiver of parameter values; ``ValueError`` naming a bad episode."""
    return GnssConfig(
        p["gnss_rate"],
        p["gnss_latency"],
        p["gnss_multipath_horizontal"],
        p["gnss_multipath_vertical"],
        p["gnss_multipath_time"],
        p["gnss_state"],
        parse_episodes(e for e in p["gnss_episodes"] if e.strip()),
    )
