"""Which model of the cable the filter runs: taut, slack or resting on the ground, ROS-free.

The taut-cable model of eq. 4.28 holds only while the cable pulls. Each detection also says
which model the payload is in (``cable_state``): taut (its distance from the drone is the cable
length), slack (nearer), or resting on the ground (its bottom at the ground's height). The
filter runs ``FreeBodiesModel`` while the cable is not taut and the taut model when it is,
switched at the detection's stamp (``CableModes``); each estimate names the model it ran.

The ground is the one the LiDAR sensed under the payload at the newest detection that carried
a fit (``ground_below``: its height relative to the drone, so the drone's own height error
cancels), over terrain as over a floor; before any, the configured flat ``ground_height``. A
model once entered is left only past a wider margin (hysteresis), so a detection noisy about a
threshold does not switch the filter back and forth: slack ends only within half
``cable_state_margin`` of the cable length, resting only with the box's bottom twice
``ground_contact_margin`` above the ground (or when the drone has lifted it off).
"""

from __future__ import annotations

import math

import numpy as np

from .ekf import ExtendedKalmanFilter
from .settings import EstimatorConfig

#: The models of the cable, in ``SlungEstimate.cable_model``'s words.
TAUT, SLACK, RESTING = "taut", "slack", "resting"
#: σ of the payload's height below the drone while the cable is slack (from the last detection
#: only; the free-flight model has no vertical payload state) [m]
SLACK_HEIGHT_SIGMA = 0.05


#: A model is left only past this multiple of the margin that entered it: slack ends within
#: half ``cable_state_margin`` of the cable length, resting with the box's bottom twice
#: ``ground_contact_margin`` above the ground.
SLACK_EXIT_SHARE, RESTING_EXIT_FACTOR = 0.5, 2.0


def ground_height(config: EstimatorConfig, ground_z: float | None) -> float:
    """Return the sensed ground's height ``ground_z``, or the configured flat one without it."""
    return config.ground_height if ground_z is None else ground_z


def must_rest(drone_z: float, config: EstimatorConfig, ground_z: float | None = None) -> bool:
    """Whether the drone flies too low for the payload to hang: it rests on the ground.

    The box's bottom would be below the ground ``ground_z`` (default the configured flat one),
    less ``cable_state_margin``, on a taut cable.
    """
    ground = ground_height(config, ground_z)
    lowest = drone_z - config.params.cable_length - 0.5 * config.box_height
    return lowest < ground - config.cable_state_margin


def cable_state(
    relative: np.ndarray,
    drone_z: float,
    config: EstimatorConfig,
    ground_z: float | None = None,
    current: str = TAUT,
) -> str:
    """Return which model a detection's payload − drone offset (map axes) says holds.

    Resting: the box's bottom within ``ground_contact_margin`` of the ground ``ground_z``
    (default the configured flat one). Slack: the payload nearer the drone than the cable
    length by more than ``cable_state_margin``. Taut otherwise. From the model ``current`` the
    margins that leave it are wider (the module docstring).
    """
    ground = ground_height(config, ground_z)
    contact = config.ground_contact_margin * (RESTING_EXIT_FACTOR if current == RESTING else 1.0)
    bottom = drone_z + float(relative[2]) - 0.5 * config.box_height
    if bottom <= ground + contact:
        return RESTING
    margin = config.cable_state_margin * (SLACK_EXIT_SHARE if current == SLACK else 1.0)
    if float(np.linalg.norm(relative)) < config.params.cable_length - margin:
        return SLACK
    return TAUT


def ground_reach(drone_z: float, config: EstimatorConfig, ground_z: float | None = None) -> float:
    """Return how far from below the drone a payload resting on the ground can lie [m]."""
    ground = ground_height(config, ground_z)
    drop = drone_z - ground - 0.5 * config.box_height
    return math.sqrt(max(config.params.cable_length**2 - drop * drop, 0.0))


class CableModes:
    """The cable's models (by state), the one the filter runs and what the detections say.

    ``observe`` takes a detection's word on the cable; ``choose`` runs, on the filter, the model
    that holds now; ``payload_height`` is what an estimate says of the payload's height while
    the model has no such state.
    """

    def __init__(self, config: EstimatorConfig, models: dict):
        self.config = config
        self.models = models
        self.state = TAUT  # the model the filter runs
        self.detected = TAUT  # the model the newest detection says holds
        self.detected_height = math.nan  # the newest detection's height relative to the drone
        self.ground_z: float | None = None  # the newest sensed ground under the payload, map

    def observe(
        self, relative: np.ndarray, drone_z: float, ground_below: float = math.nan
    ) -> None:
        """Take a detection's payload − drone offset (map axes; its height may be NaN).

        ``ground_below``: the ground's height under the payload relative to the drone, as the
        LiDAR sensed it at the same scan (NaN: no fit; the last one sensed holds).
        """
        if math.isfinite(ground_below):
            self.ground_z = drone_z + ground_below
        self.detected = cable_state(relative, drone_z, self.config, self.ground_z, self.state)
        self.detected_height = float(relative[2])

    @property
    def ground(self) -> float:
        """Return the ground's height the models use [m]: the sensed one, else the configured."""
        return ground_height(self.config, self.ground_z)

    def choose(self, kf: ExtendedKalmanFilter) -> bool:
        """Run the model that holds now on ``kf``; return whether it changed.

        Resting if the drone flies too low for the payload to hang (the geometry is a hard
        fact), else what the newest detection says — but a payload seen resting is lifted off as
        soon as the drone is a cable length from where it rests (the cable tightens between two
        scans).
        """
        c, x = self.config, kf.x
        if must_rest(float(x[2]), c, self.ground):
            return self._switch(kf, RESTING)
        if self.detected == RESTING:
            drop = float(x[2]) - self.ground - 0.5 * c.box_height
            reach = math.sqrt((x[3] - x[0]) ** 2 + (x[4] - x[1]) ** 2 + drop**2)
            if reach >= c.params.cable_length - c.ground_contact_margin:
                self.detected = TAUT  # lifted off
        return self._switch(kf, self.detected)

    def _switch(self, kf: ExtendedKalmanFilter, state: str) -> bool:
        """Run the model ``state`` from now on; back to taut, the payload is put within reach.

        The free model may have let the payload's offset grow past the cable; the taut model
        cannot evaluate that, so the offset is pulled in to 0.98 L and its σ widened by the
        distance moved.
        """
        if state == self.state:
            return False
        self.state = state
        kf.model = self.models[state]
        if state == TAUT:
            self._tighten(kf.x, kf.P)
        return True

    def _tighten(self, x: np.ndarray, P: np.ndarray) -> None:
        """Widen for the cable's jerk as it tightens, and pull the payload within its reach.

        The jerk changes the velocities by what the free model could not know: the payload's up
        to the bodies' relative speed along the cable, the drone's by the same impulse over its
        mass.
        """
        params = self.config.params
        jerk = self.config.taut_jerk_sigma**2
        share = (params.payload_mass / params.drone_mass) ** 2
        for i in (5, 6, 7):
            P[i, i] += jerk * share
        P[8, 8] += jerk
        P[9, 9] += jerk
        dx, dy = x[3] - x[0], x[4] - x[1]
        reach = 0.98 * params.cable_length
        offset = math.hypot(dx, dy)
        if offset > reach:
            scale = reach / offset
            moved = offset - reach
            x[3], x[4] = x[0] + dx * scale, x[1] + dy * scale
            P[3, 3] += moved**2
            P[4, 4] += moved**2

    def payload_height(self, kf: ExtendedKalmanFilter) -> tuple[float, float] | None:
        """Return the payload's height below the drone and its σ while not taut (None: taut)."""
        if self.state == RESTING:  # the box on the ground, below the estimated drone
            ground = self.ground + 0.5 * self.config.box_height
            return ground - float(kf.x[2]), math.sqrt(kf.P[2, 2])
        if self.state == SLACK:
            known = math.isfinite(self.detected_height)
            return (
                self.detected_height if known else -self.config.params.cable_length,
                SLACK_HEIGHT_SIGMA if known else self.config.params.cable_length,
            )
        return None
