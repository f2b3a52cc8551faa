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

import numpy as np

from slung_model import dynamics
from slung_model.dynamics import SlungParams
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
    """Return the free state (FREE_SIZE floats) of a taut state: the same bodies, same motion."""
    state = np.asarray(taut, dtype=float)
    zp = float(dynamics.payload_position(state, params)[2])
    vzp = float(dynamics.payload_velocity(state, params)[2])
    return state.tolist() + [zp, vzp]


def free_derivative(
    s: Sequence[float], thrust: float, torque, drone_force, payload_force, params: SlungParams
) -> list[float]:
    """Return ẋ of a free state: both bodies fly on their own, the cable carries nothing."""
    qw, qx, qy, qz = s[10], s[11], s[12], s[13]
    zbx, zby, zbz = dynamics.body_z_axis(qw, qx, qy, qz)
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
    dquat, domega = dynamics.attitude_derivative(s, torque, params)
    return [*s[5:8], s[8], s[9], *ad, ap[0], ap[1], *dquat, *domega, s[VZP], ap[2]]


def free_rk4_step(
    s: list[float], dt: float, thrust, torque, drone_force, payload_force, params: SlungParams
) -> list[float]:
    """Return one RK4 step of the free state with the inputs held (quaternion renormalized)."""

    def f(x):
        return free_derivative(x, thrust, torque, drone_force, payload_force, params)

    half = 0.5 * dt
    k1 = f(s)
    k2 = f([x + half * k for x, k in zip(s, k1)])
    k3 = f([x + half * k for x, k in zip(s, k2)])
    k4 = f([x + dt * k for x, k in zip(s, k3)])
    new = [x + dt / 6.0 * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(s, k1, k2, k3, k4)]
    norm = math.sqrt(sum(v * v for v in new[10:14]))
    new[10:14] = [v / norm for v in new[10:14]]
    return new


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
    d = payload_relative(s)
    distance = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    n = (d[0] / distance, d[1] / distance, d[2] / distance)
    vd = (s[5], s[6], s[7])
    vp = (s[8], s[9], s[VZP])
    vn = sum(n[i] * (vp[i] - vd[i]) for i in range(3))
    if vn > 0.0:
        inv_drone = 0.0 if params.fixed_drone else 1.0 / params.drone_mass
        inv_payload = 1.0 / params.payload_mass
        impulse = (1.0 + restitution) * vn / (inv_payload + inv_drone)
        s[8], s[9], s[VZP] = (vp[i] - impulse * inv_payload * n[i] for i in range(3))
        s[5], s[6], s[7] = (vd[i] + impulse * inv_drone * n[i] for i in range(3))
        vn = -restitution * vn
    length = params.cable_length
    s[3], s[4], s[ZP] = (s[i] + length * n[j] for j, i in enumerate((0, 1, 2)))
    return vn


def taut_state(s: Sequence[float]) -> list[float]:
    """Return the taut state (17 floats) of a free state whose cable is exactly taut."""
    return list(s[: dynamics.STATE_SIZE])


def rest_on_ground(
    s: list[float], ground: Ground, dt: float, payload_force, params: SlungParams
) -> bool:
    """Keep the payload above the ground (in place); friction while it rests. True if it rests."""
    floor = ground.payload_floor_at(s[3], s[4])
    if s[ZP] > floor:
        return False
    s[ZP] = floor
    n = ground.surface.normal_at(s[3], s[4]).tolist() if not ground.flat else [0.0, 0.0, 1.0]
    v = [s[8], s[9], s[VZP]]
    away = sum(a * b for a, b in zip(v, n))
    along = [a - away * b for a, b in zip(v, n)]  # the motion along the ground
    m = params.payload_mass
    push = [payload_force[0], payload_force[1], payload_force[2] - m * params.gravity]
    normal = max(-sum(a * b for a, b in zip(push, n)), 0.0)
    speed = math.hypot(*along)
    if speed > 0.0:
        slowed = max(speed - ground.friction * normal / m * dt, 0.0)
        along = [a * slowed / speed for a in along]
    away = max(away, 0.0)  # the velocity into the ground is removed
    s[8], s[9], s[VZP] = (a + away * b for a, b in zip(along, n))
    return True
