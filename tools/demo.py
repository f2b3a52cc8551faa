#!/usr/bin/env python3
"""`make demo` (plant stage): the fixed-drone pendulum rig (thesis §4.3.1) swinging, from the node.

Runs the real ``slung_sim plant`` node in-process, free-running as fast as it can, with the rig of
thesis eq. 4.16 (L = 1.71 m, m = 0.65 kg, released from y0 = 0.65 m), collects ``/slung/state``
for 22 s of sim time, and writes a CSV and a figure. It prints the measured swing period next to
the exact large-amplitude period (complete elliptic integral of the first kind).
"""

from __future__ import annotations

import math
import pathlib
import sys
import time

import numpy as np
from rclpy.parameter import Parameter
from scipy.special import ellipk

from slung_msgs.msg import SlungState
from slung_ros.qos import LOCKSTEP_QOS
from slung_ros.stamps import from_time_msg
from slung_ros.testing import RosHarness
from slung_sim.nodes.plant import PlantNode

OUT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/demo")
DURATION, LENGTH, Y0 = 22.0, 1.71, 0.65


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    ros = RosHarness()
    rows: list[tuple[float, ...]] = []

    def on_state(msg: SlungState) -> None:
        rows.append(
            (
                from_time_msg(msg.header.stamp) * 1e-9,
                msg.payload_position.x,
                msg.payload_position.y,
                msg.payload_position.z,
                math.degrees(msg.swing_angle),
                msg.cable_tension,
            )
        )

    ros.probe.create_subscription(SlungState, "/slung/state", on_state, LOCKSTEP_QOS)
    overrides = {
        "fixed_drone": True,
        "lockstep": False,
        "real_time_factor": 50.0,
        "duration": DURATION,
        "cable_length": LENGTH,
        "payload_mass": 0.65,
        "initial_drone_position": [0.0, 0.0, 2.0],
        "initial_payload_offset": [0.0, Y0],
        "state_rate": 100.0,
    }
    plant = ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
        )
    )
    wall = time.monotonic()
    ros.spin_until(lambda: rows and rows[-1][0] >= DURATION - 1e-9, timeout=600.0)
    wall = time.monotonic() - wall
    counters = dict(plant.counters)
    ros.close()

    data = np.array(rows)
    csv = OUT / "pendulum_rig_state.csv"
    np.savetxt(
        csv, data, delimiter=",", header="t_s,xp_m,yp_m,zp_m,swing_deg,tension_n", comments=""
    )
    t, y = data[:, 0], data[:, 2]
    idx = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    crossings = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    measured = float(np.mean(np.diff(crossings)))
    theta0 = math.asin(Y0 / LENGTH)
    exact = 4 * math.sqrt(LENGTH / 9.81) * ellipk(math.sin(theta0 / 2) ** 2)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    axes[0].plot(t, data[:, 1], label="x_p"), axes[0].plot(t, y, label="y_p")
    axes[0].set_ylabel("payload position, map ENU [m]"), axes[0].legend(), axes[0].grid(True)
    (
        axes[1].plot(t, data[:, 4]),
        axes[1].set_ylabel("swing angle [deg]"),
        axes[1].set_xlabel("sim time [s]"),
    )
    axes[1].grid(True)
    fig.suptitle(f"Pendulum rig (thesis eq. 4.16): L={LENGTH} m, y0={Y0} m, b=0.0073")
    png = OUT / "pendulum_rig.png"
    fig.savefig(png, dpi=100)

    print(
        f"plant node: {len(rows)} states over {data[-1, 0]:.2f} s sim in {wall:.2f} s wall "
        f"(real-time factor {data[-1, 0] / wall:.1f}); counters {counters}"
    )
    print(
        f"swing period: measured {measured:.4f} s, exact large-amplitude {exact:.4f} s "
        f"({100 * (measured - exact) / exact:+.3f} %; damping b=0.0073 is on)"
    )
    print(f"wrote {csv} and {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
