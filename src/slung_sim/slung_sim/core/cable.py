"""A cable that goes slack and a ground the payload rests on, ROS-free, on Python floats.

The rigid-cable model of ``slung_model.dynamics`` holds while the cable pulls. When it would
push (tension < 0) both bodies fly free: two point masses under gravity, thrust, the external
forces and the Rayleigh damping on their relative velocity, with no tension. The cable becomes
taut again when the distance between them returns to L: the relative velocity along the cable
then changes by an impulse with restitution e (0: inelastic, the default; the radial relative
velocity v_n becomes −e v_n), which conserves momentum and dissipates

    ΔE = ½ μ v_n² (1 − e²),   μ = M m / (M + m)   (μ = m with the drone held fixed),

and the payload is put back on the sphere of radius L. The free state extends the plant's 17
rows by the payload's height and vertical velocity (rows 17, 18): ``FREE_SIZE`` rows.

The ground is the height field z = h(x, y) of ``slung_model.terrain`` (flat by default). The
payload (the centre of its box) rests at ``contact_height`` above it: it cannot go lower (its
velocity into the ground, along the upward normal n, is removed: an inelastic contact), and while
it rests Coulomb friction μ N decelerates its motion along the ground, N = −(F + m g)·n being the
push of its weight and the external force F into the ground. It lifts off when the cable pulls
it up. The drone reaching the ground under it is a crash, which ends the run. On flat ground
n = (0, 0, 1): N is the weight less the vertical force and the friction acts on the horizontal
motion.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

from slung_model import dynamics
from slung_model.dynamics import (
    SlungParams,
    advanced,
    attitude_derivative,
    body_z_axis,
    payload_vertical,
    renormalize_quaternion,
    rk4_combined,
)
from slung_model.terrain import Terrain

FREE_SIZE = dynamics.STATE_SIZE + 2
ZP, VZP = 17, 18
#: A tension below this (N) flags the cable as slack; the margin only hides round-off at zero.
SLACK_TENSION_N = -1e-6


def goes_slack(tension: float, payload_z: float, payload_floor: float) -> bool:
    """Say whether a taut cable goes slack: it would push, or the payload reached its floor.

    The one-vehicle plant's test on floats, and compiled in the batch plant's kernel.
    """
    return tension < SLACK_TENSION_N or payload_z < payload_floor


@dataclass(frozen=True)
class Ground:
    """The ground (a height field) and the payload's contact with it."""

    height: float = 0.0  # base height h₀ in map [m] (the plane's, on flat ground)
    contact_height: float = 0.075  # payload centre above the ground when resting [m]
    friction: float = 0.5  # Coulomb coefficient payload-ground
    restitution: float = 0.0  # of the cable's jerk when it becomes taut again
    enabled: bool = True
    terrain: Terrain | None = None  # slopes, mounds, a grid; None: the plane z = ``height``

    @property
    def surface(self) -> Terrain:
        """The height field h(x, y) (the plane z = ``height`` without a terrain)."""
        return self.terrain if self.terrain is not None else Terrain(self.height)

    @property
    def flat(self) -> bool:
        """Say whether the ground is one horizontal plane (its floor a constant)."""
        return self.terrain is None or self.terrain.flat

    def height_at(self, x: float, y: float) -> float:
        """Return the ground's height h(x, y) [m] (−inf without ground contact)."""
        if not self.enabled:
            return -math.inf
        if self.flat:
            return self.height if self.terrain is None else self.terrain.height
        return float(self.terrain.height_at(x, y))

    def payload_floor_at(self, x: float, y: float) -> float:
        """Return the lowest the payload's centre can be at (x, y) [m]."""
        return self.height_at(x, y) + self.contact_height

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range value."""
        checks = (
            ("ground_height", math.isfinite(self.height)),
            ("payload_contact_height", self.contact_height >= 0.0),
            ("ground_friction", self.friction >= 0.0),
            ("cable_restitution", 0.0 <= self.restitution <= 1.0),
        )
        for name, ok in checks:
            if not ok:
                raise ValueError(f"parameter '{name}' is out of range")

    @property
    def payload_floor(self) -> float:
        """The lowest the payload's centre can be on flat ground [m] (the compiled batch's)."""
        if not self.flat:
            raise ValueError("a constant payload floor needs flat ground")
        return self.height_at(0.0, 0.0) + self.contact_height


def free_state(taut: Sequence[float], params: SlungParams) -> list[float]:
    """Return the free state (FREE_SIZE rows) of a taut state: the same bodies, same motion.

    The payload's height and vertical velocity follow from the taut cable (thesis eqs.
    3.20-3.21). On floats (a list); compiled for the batch plant (an array).
    """
    zp, vzp = payload_vertical(taut, params.cable_length, math.sqrt)
    return extended(taut, zp, vzp)


def extended(taut: Sequence[float], zp: float, vzp: float) -> list[float]:
    """Return the 17 taut rows with the payload's height and vertical velocity appended."""
    return list(taut[: dynamics.STATE_SIZE]) + [zp, vzp]


def free_derivative(
    s: Sequence[float], thrust: float, torque, drone_force, payload_force, params: SlungParams
) -> tuple[float, ...]:
    """Return ẋ of a free state: both bodies fly on their own, the cable carries nothing."""
    zbx, zby, zbz = body_z_axis(s[10], s[11], s[12], s[13])
    b, g = params.damping, params.gravity
    dvx, dvy, dvz = s[8] - s[5], s[9] - s[6], s[VZP] - s[7]
    if params.fixed_drone:
        ad = (0.0, 0.0, 0.0)
    else:
        inv_m = 1.0 / params.drone_mass
        ad = (
            (thrust * zbx + drone_force[0] + b * dvx) * inv_m,
            (thrust * zby + drone_force[1] + b * dvy) * inv_m,
            (thrust * zbz + drone_force[2] + b * dvz) * inv_m - g,
        )
    inv_p = 1.0 / params.payload_mass
    ap = (
        (payload_force[0] - b * dvx) * inv_p,
        (payload_force[1] - b * dvy) * inv_p,
        (payload_force[2] - b * dvz) * inv_p - g,
    )
    dquat, domega = attitude_derivative(s, torque, params)
    return (s[5], s[6], s[7], s[8], s[9]) + ad + (ap[0], ap[1]) + dquat + domega + (s[VZP], ap[2])


def free_rk4_step(
    s: list[float], dt: float, thrust, torque, drone_force, payload_force, params: SlungParams
) -> list[float]:
    """Return one RK4 step of the free state with the inputs held (quaternion renormalized)."""
    k1 = free_derivative(s, thrust, torque, drone_force, payload_force, params)
    k2 = free_derivative(
        advanced(s, 0.5 * dt, k1), thrust, torque, drone_force, payload_force, params
    )
    k3 = free_derivative(
        advanced(s, 0.5 * dt, k2), thrust, torque, drone_force, payload_force, params
    )
    k4 = free_derivative(advanced(s, dt, k3), thrust, torque, drone_force, payload_force, params)
    return renormalize_quaternion(rk4_combined(s, dt, k1, k2, k3, k4), math.sqrt)


def free_period(
    s: list[float],
    h: float,
    substeps: int,
    thrust: float,
    torque,
    drone_force,
    payload_force,
    params: SlungParams,
    ground,
    restitution: float,
) -> tuple[list[float], bool]:
    """One control period of a slack cable: ``substeps`` RK4 steps of ``h``, the ground, the jerk.

    Returns the new free state and whether the cable is taut again (it jerked to length with
    no radial speed left, the payload below the drone). ``ground``: what ``contact_at`` reads
    (a ``Ground``; the batch kernel's flat ground as a tuple).
    """
    for _ in range(substeps):
        s = free_rk4_step(s, h, thrust, torque, drone_force, payload_force, params)
        rest_on_ground(s, ground, h, payload_force, params)
    dx, dy, dz = payload_relative(s)
    if math.sqrt(dx * dx + dy * dy + dz * dz) >= params.cable_length:
        radial = jerk(s, params, restitution)
        rest_on_ground(s, ground, 0.0, payload_force, params)
        if abs(radial) < 1e-9 and s[ZP] < s[2]:
            return s, True
    return s, False


def payload_relative(s: Sequence[float]) -> tuple[float, float, float]:
    """Return payload − drone of a free state [m]."""
    return (s[3] - s[0], s[4] - s[1], s[ZP] - s[2])


def free_swing(s: Sequence[float]) -> float:
    """Return the angle of the drone → payload line from the downward vertical [rad]."""
    dx, dy, dz = payload_relative(s)
    return math.atan2(math.hypot(dx, dy), -dz)


def free_energy(s: Sequence[float], params: SlungParams) -> float:
    """Return the kinetic + potential energy of a free state [J] (as the taut model counts it)."""
    vp = (s[8], s[9], s[VZP])
    kinetic = 0.5 * params.payload_mass * sum(v * v for v in vp)
    potential = params.gravity * params.payload_mass * s[ZP]
    if not params.fixed_drone:
        kinetic += 0.5 * params.drone_mass * (s[5] ** 2 + s[6] ** 2 + s[7] ** 2) + 0.5 * (
            params.inertia_x * s[14] ** 2
            + params.inertia_y * s[15] ** 2
            + params.inertia_z * s[16] ** 2
        )
        potential += params.gravity * params.drone_mass * s[2]
    return kinetic + potential


def jerk(s: list[float], params: SlungParams, restitution: float) -> float:
    """Apply the taut-again impulse to a free state in place; return its radial speed after.

    n is the unit vector drone → payload; v_n = n·(v_p − v_d) > 0 is the bodies separating.
    The impulse J = (1 + e) v_n / (1/m + 1/M) along −n on the payload and +n on the drone sets
    the radial relative velocity to −e v_n; the payload is then put at distance L along n.
    """
    dx, dy, dz = payload_relative(s)
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    nx, ny, nz = dx / distance, dy / distance, dz / distance
    vn = nx * (s[8] - s[5]) + ny * (s[9] - s[6]) + nz * (s[VZP] - s[7])
    if vn > 0.0:
        inv_drone = 0.0 if params.fixed_drone else 1.0 / params.drone_mass
        inv_payload = 1.0 / params.payload_mass
        impulse = (1.0 + restitution) * vn / (inv_payload + inv_drone)
        s[8] = s[8] - impulse * inv_payload * nx
        s[9] = s[9] - impulse * inv_payload * ny
        s[VZP] = s[VZP] - impulse * inv_payload * nz
        s[5] = s[5] + impulse * inv_drone * nx
        s[6] = s[6] + impulse * inv_drone * ny
        s[7] = s[7] + impulse * inv_drone * nz
        vn = -restitution * vn
    length = params.cable_length
    s[3], s[4], s[ZP] = s[0] + length * nx, s[1] + length * ny, s[2] + length * nz
    return vn


def taut_state(s: Sequence[float]) -> list[float]:
    """Return the taut state (17 floats) of a free state whose cable is exactly taut."""
    return list(s[: dynamics.STATE_SIZE])


def contact_at(ground: Ground, x: float, y: float) -> tuple[float, tuple, float]:
    """Return the payload's floor under (x, y), the ground's upward unit normal there, friction."""
    if ground.flat:
        normal = (0.0, 0.0, 1.0)
    else:
        nx, ny, nz = ground.surface.normal_at(x, y).tolist()
        normal = (nx, ny, nz)
    return ground.payload_floor_at(x, y), normal, ground.friction


def rest_on_ground(s: list[float], ground, dt: float, payload_force, params: SlungParams) -> bool:
    """Keep the payload above the ground (in place); friction while it rests. True if it rests.

    ``ground`` as ``contact_at`` reads it.
    """
    floor, n, friction = contact_at(ground, s[3], s[4])
    if s[ZP] > floor:
        return False
    s[ZP] = floor
    vx, vy, vz = s[8], s[9], s[VZP]
    away = vx * n[0] + vy * n[1] + vz * n[2]
    along = (vx - away * n[0], vy - away * n[1], vz - away * n[2])  # the motion along the ground
    m = params.payload_mass
    push_z = payload_force[2] - m * params.gravity
    normal = max(-(payload_force[0] * n[0] + payload_force[1] * n[1] + push_z * n[2]), 0.0)
    speed = math.sqrt(along[0] * along[0] + along[1] * along[1] + along[2] * along[2])
    if speed > 0.0:
        slowed = max(speed - friction * normal / m * dt, 0.0)
        along = (along[0] * slowed / speed, along[1] * slowed / speed, along[2] * slowed / speed)
    away = max(away, 0.0)  # the velocity into the ground is removed
    s[8], s[9], s[VZP] = along[0] + away * n[0], along[1] + away * n[1], along[2] + away * n[2]
    return True
