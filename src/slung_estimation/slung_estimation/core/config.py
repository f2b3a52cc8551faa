"""The EKF's parameters, its named presets and the factory of its front end, ROS-free.

The ``ekf`` node declares ``PRESET_PARAMETER``, then ``ekf_parameters(preset)``; ``slung replay``
resolves the same table and calls the same ``front_end``, which is why a replay reproduces the
node's estimates. A preset (``PRESETS``) is a named set of defaults: ``preset: outdoor`` makes
the outdoor filter's values the defaults, and a parameter given explicitly still wins.
"""

from __future__ import annotations

import dataclasses

from slung_model.dynamics import SlungParams
from slung_model.frames import LIDAR_MOUNT_OFFSET
from slung_model.parameters import ParameterRangeError, ParamSpec, physical

from .adaptive import AdaptationConfig
from .front_end import EstimatorFrontEnd
from .pendulum import PendulumFrontEnd
from .settings import EstimatorConfig, PendulumConfig

MODELS = ("slung", "disturbance", "pendulum")
#: phase bins of the ring-quantization table (``ring_error``)
RING_BINS = 20
#: the augmented filter's random walks of the unknown forces [N²/s] (drone x y z, payload x y)
DISTURBANCE_NOISE = (0.07, 0.07, 0.07, 0.014, 0.014)
#: The VLP-16 ring quantization of the detections' base-x error [ring spacings], per twentieth
#: of the ring phase: ``slung tune-ekf --ring-quantization`` on a nominal run (thesis_step seed 1,
#: 30 s; docs/estimation.md). Flat with slope −1 (the centroid stays while the box moves inside
#: a ring cell), a jump where a ring enters the box.
FITTED_RING_ERROR = [
    -0.0227, -0.0743, -0.1206, -0.1700, -0.2120, -0.2796, -0.3119, -0.1686, -0.0253, -0.0256,
    0.0214, -0.0625, 0.3803, 0.3180, 0.2701, 0.2248, 0.1713, 0.1241, 0.0709, 0.0195,
]  # fmt: skip
#: Parameters of the filter for flights the model does not describe (docs/estimation.md): the
#: augmented model; the detections' ring quantization (table, phase noise), R and W from ``slung
#: tune-ekf --ring-quantization`` on a nominal run (thesis_step seed 1, 30 s: R measured on what
#: the ring model leaves, W = 1.6e-4 × eq. 4.34's W); online, the random-walk noise scaled by the
#: innovations and the detections' R following their residuals (τ 2 s each): the disturbance
#: states, not W, carry the wind and the model error. The accelerometer's R from ``slung tune-ekf
#: --accelerometer`` on that run: it measures the drone's acceleration, so its unknown force. The
#: payload's force walks twice ``DISTURBANCE_NOISE``'s: a gust's drag on the box.
OUTDOOR = {
    "model": "disturbance",
    "disturbance_noise": [
        *DISTURBANCE_NOISE[:3],
        2.0 * DISTURBANCE_NOISE[3],
        2.0 * DISTURBANCE_NOISE[4],
    ],
    "input_noise": [8.0e-07, 8.0e-07, 8.0e-07, 2.4e-06, 2.4e-06],
    "payload_noise": [1.4e-06, 4.1e-06],
    "ring_error": FITTED_RING_ERROR,
    "ring_phase_noise": 0.04,
    "disturbance_adaptation": 2.0,
    "payload_noise_adaptation": 2.0,
    "accel_noise": [3.6e-3, 3.5e-3, 2.7e-3],
}

#: The named parameter sets of the filter: ``thesis`` (eqs. 4.28-4.34 as printed, the default)
#: and ``outdoor``.
PRESETS: dict[str, dict] = {"thesis": {}, "outdoor": OUTDOOR}
PRESET_PARAMETER = ParamSpec(
    "preset",
    "thesis",
    f"named set of defaults for the other parameters: {', '.join(PRESETS)} (thesis: the "
    "thesis's 10-state filter, R and W of eqs. 4.32/4.34; outdoor: the augmented filter with the "
    "ring model, adaptation and the accelerometer); a parameter set explicitly wins",
    choices=tuple(PRESETS),
)

_THESIS_PARAMETERS = (
    *physical("drone_mass", "payload_mass", "cable_length", "damping", "gravity", "kf"),
    *physical("ground_height", "box_size", "rpm", "sensing", "datum"),
    ParamSpec(
        "gnss_bias_sigma",
        list(EstimatorConfig.gnss_bias_sigma),
        "outdoor: sigma of the slowly varying (multipath) share of a fix's error, horizontal and "
        "vertical [m]: out of each fix's R, into the absolute positions' covariance",
        0.0,
        100.0,
        2,
    ),
    ParamSpec(
        "gnss_max_range",
        20000.0,
        "outdoor: a GNSS fix farther than this from the datum is refused [m]",
        1.0,
        2.0e7,
    ),
    ParamSpec(
        "input_noise",
        list(EstimatorConfig.input_noise),
        "W: variance of the force inputs Fdx Fdy Fdz Fpx Fpy [N^2] (thesis eq. 4.34)",
        0.0,
        1e3,
        5,
    ),
    ParamSpec(
        "pose_noise",
        list(EstimatorConfig.pose_noise),
        "R of the drone position [m^2] (eq. 4.32)",
        1e-12,
        1.0,
        3,
    ),
    ParamSpec(
        "payload_noise",
        list(EstimatorConfig.payload_noise),
        "R of the payload x, y relative position [m^2] (eq. 4.32)",
        1e-12,
        1.0,
        2,
    ),
    ParamSpec(
        "lag", EstimatorConfig.lag, "measurements wait this long for older ones [s]", 0.0, 5.0
    ),
    ParamSpec("max_step", EstimatorConfig.max_step, "longest prediction step [s]", 1e-4, 0.1),
    ParamSpec(
        "detection_timeout",
        EstimatorConfig.detection_timeout,
        "lockstep: measurements wait for their scan's LiDAR detection while the newest input is "
        "at most this much newer than the last one [s]; 0: no wait (free-running: never)",
        0.0,
        60.0,
    ),
    ParamSpec(
        "gate_probability",
        EstimatorConfig.gate_probability,
        "chi-square gate of the innovations",
        0.5,
        1.0,
    ),
    ParamSpec("lockstep", True, "reliable, deep queues (lockstep) instead of sensor-data QoS"),
    ParamSpec(
        "model",
        "slung",
        "slung: 10-state drone + payload (eq. 4.28); disturbance: those 10 states plus the "
        "unknown forces on drone and payload (15, wind and model error); pendulum: 4-state rig "
        "(eq. 4.17)",
        choices=MODELS,
    ),
    ParamSpec(
        "disturbance_noise",
        list(DISTURBANCE_NOISE),
        "model disturbance: random-walk spectral density of the unknown forces Fdx Fdy Fdz Fpx "
        "Fpy [N^2/s]",
        1e-9,
        1e3,
        5,
    ),
    ParamSpec(
        "disturbance_adaptation",
        AdaptationConfig.time_constant,
        "model disturbance: time constant of the innovation-driven scaling of disturbance_noise "
        "[s] (covariance matching on the NIS); 0: the noise stays as set",
        0.0,
        600.0,
    ),
    ParamSpec(
        "payload_noise_adaptation",
        EstimatorConfig.payload_noise_adaptation,
        "time constant with which the detections' R follows their post-fit residuals [s]; 0: R "
        "stays payload_noise",
        0.0,
        600.0,
    ),
    ParamSpec(
        "disturbance_scale_bounds",
        [AdaptationConfig.min_scale, AdaptationConfig.max_scale],
        "model disturbance: smallest and largest factor the adaptation applies to "
        "disturbance_noise",
        1e-6,
        1e6,
        2,
    ),
    ParamSpec(
        "ring_error",
        [0.0] * RING_BINS,
        "the detections' base-x error [VLP-16 ring spacings] in each of 20 bins of the ring "
        "phase (the payload's elevation inside the 2 deg ring grid), statistically linearized "
        "in the update; all zeros: not modelled (slung tune-ekf fits it from runs)",
        -2.0,
        2.0,
        RING_BINS,
    ),
    ParamSpec(
        "ring_phase_noise",
        EstimatorConfig.ring_phase_noise,
        "sigma of where the VLP-16 sees the payload in its ring grid about where ring_error's "
        "model puts it [ring spacings] (slung tune-ekf fits it)",
        0.0,
        1.0,
    ),
    ParamSpec(
        "lidar_mount_offset",
        list(LIDAR_MOUNT_OFFSET),
        "lidar origin in base_link [m] (as the vlp16 and tracker have it): places a detection "
        "in the ring grid",
        -1.0,
        1.0,
        3,
    ),
    ParamSpec(
        "accel_noise",
        [0.0, 0.0, 0.0],
        "R of the IMU's accelerometer as a measurement of the drone's acceleration in map, x y z "
        "[m^2/s^4] (it updates the drone's velocity and unknown force); all zeros: not used "
        "(the thesis filter)",
        0.0,
        100.0,
        3,
    ),
    ParamSpec(
        "accel_interval",
        EstimatorConfig.accel_interval,
        "shortest spacing of the accelerometer samples used [s] (0: every sample); at max_step "
        "they cost an update each and no prediction steps of their own",
        0.0,
        1.0,
    ),
    ParamSpec(
        "disturbance_sigma",
        EstimatorConfig.disturbance_sigma,
        "model disturbance: initial sigma of the unknown forces [N]",
        1e-6,
        100.0,
    ),
)


def ekf_parameters(preset: str = "thesis") -> tuple[ParamSpec, ...]:
    """Return the filter's parameter table with the defaults of ``preset`` (``PRESETS``)."""
    if preset not in PRESETS:
        raise ParameterRangeError(
            f"parameter 'preset' must be one of {', '.join(PRESETS)}, got '{preset}'"
        )
    values = PRESETS[preset]
    return tuple(
        dataclasses.replace(spec, default=values[spec.name]) if spec.name in values else spec
        for spec in _THESIS_PARAMETERS
    )


def ekf_table(preset: str = "thesis") -> list[ParamSpec]:
    """Return every parameter the ``ekf`` node declares, the preset first (what tools resolve)."""
    return [PRESET_PARAMETER, *ekf_parameters(preset)]


#: The table of the default preset (the thesis filter).
EKF_PARAMETERS = ekf_parameters()


def front_end(p: dict) -> EstimatorFrontEnd | PendulumFrontEnd:
    """Return the estimator front end the parameters ask for (node and replay)."""
    if p["model"] not in MODELS:
        raise ParameterRangeError(
            f"parameter 'model' must be one of {', '.join(MODELS)}, got '{p['model']}'"
        )
    config = estimator_config(p)
    if p["model"] == "pendulum":
        pendulum = PendulumConfig(config.params, gate_probability=p["gate_probability"])
        return PendulumFrontEnd(config, pendulum)
    return EstimatorFrontEnd(config)


def estimator_config(p: dict) -> EstimatorConfig:
    """Return the core configuration of the node's parameter values (node and replay)."""
    params = SlungParams.from_mapping(p)  # the model's quantities the node has
    return EstimatorConfig(
        params,
        p["kf"],
        tuple(p["input_noise"]),
        tuple(p["pose_noise"]),
        tuple(p["gnss_bias_sigma"]),
        tuple(p["payload_noise"]),
        p["max_step"],
        p["lag"],
        p["gate_probability"],
        detection_timeout=p["detection_timeout"] if p["lockstep"] else 0.0,
        scan_period=60.0 / p["rpm"],
        disturbance_noise=tuple(p["disturbance_noise"]) if p["model"] == "disturbance" else (),
        disturbance_sigma=p["disturbance_sigma"],
        adaptation=adaptation_config(p),
        payload_noise_adaptation=p["payload_noise_adaptation"],
        ring_error=tuple(p["ring_error"]),
        ring_phase_noise=p["ring_phase_noise"],
        lidar_mount_offset=tuple(p["lidar_mount_offset"]),
        accel_noise=accel_noise(p),
        accel_interval=p["accel_interval"],
        ground_height=p["ground_height"],
        box_height=p["box_size"][2],
    )


def accel_noise(p: dict) -> tuple[float, ...]:
    """Return the accelerometer's R of the parameters: () when all zeros (off).

    ``EstimatorConfig`` refuses anything else that is not three variances > 0.
    """
    values = tuple(p["accel_noise"])
    return values if any(values) else ()


def adaptation_config(p: dict) -> AdaptationConfig:
    """Return the disturbance-noise adaptation of the parameters (ordered bounds or an error)."""
    low, high = p["disturbance_scale_bounds"]
    if not low <= 1.0 <= high:
        raise ParameterRangeError(
            "parameter 'disturbance_scale_bounds' must be [min, max] with min <= 1 <= max, "
            f"got {[low, high]}"
        )
    return AdaptationConfig(p["disturbance_adaptation"], low, high)
