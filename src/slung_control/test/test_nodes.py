"""Controller and mixer nodes in-process: lockstep stamps, failsafe, rejection of bad input."""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped, WrenchStamped
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu
import yaml

from slung_control.core.config import build_config
from slung_control.core.controller import make_controller
from slung_control.core.gains import SMC_GAINS
from slung_control.nodes.controller import ControllerNode
from slung_control.nodes.mixer import MixerNode
from slung_model.parameters import ParameterRangeError
from slung_msgs.msg import ControllerStatus, MotorCommand
from slung_ros.qos import LOCKSTEP_QOS, SETPOINT_QOS
from slung_ros.stamps import from_time_msg, to_time_msg
from slung_ros.testing import RosHarness


@pytest.fixture
def ros():
    harness = RosHarness()
    yield harness
    harness.close()


def pose(stamp_ns, x=0.0, y=0.0, z=1.1):
    msg = PoseStamped()
    msg.header.stamp = to_time_msg(stamp_ns)
    msg.header.frame_id = "map"
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    msg.pose.orientation.w = 1.0
    return msg


def imu(stamp_ns, qw=1.0):
    msg = Imu()
    msg.header.stamp = to_time_msg(stamp_ns)
    msg.orientation.w = qw
    return msg


class ControllerRig:
    def __init__(self, ros: RosHarness, **params):
        params.setdefault("use_sim_time", True)  # no /clock here: the IMU watchdog stays quiet
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = ros.add(ControllerNode(context=ros.context, parameter_overrides=overrides))
        self.wrenches: list[WrenchStamped] = []
        self.status: list[ControllerStatus] = []
        ros.probe.create_subscription(
            WrenchStamped, "/slung/wrench_cmd", self.wrenches.append, LOCKSTEP_QOS
        )
        ros.probe.create_subscription(
            ControllerStatus, "/slung/controller/status", self.status.append, LOCKSTEP_QOS
        )
        self.pose = ros.probe.create_publisher(PoseStamped, "/slung/mocap/pose", LOCKSTEP_QOS)
        self.imu = ros.probe.create_publisher(Imu, "/slung/imu", LOCKSTEP_QOS)
        self.setpoint = ros.probe.create_publisher(PoseStamped, "/slung/setpoint", SETPOINT_QOS)
        for pub in (self.pose, self.imu, self.setpoint):
            assert ros.wait_for_match(pub)
        self.ros = ros

    def step(self, stamp_ns, with_pose=True):
        if with_pose:
            self.pose.publish(pose(stamp_ns))
        count, status = len(self.wrenches), len(self.status)
        self.imu.publish(imu(stamp_ns))
        assert self.ros.spin_until(lambda: len(self.wrenches) > count, 5.0)
        if self.node.p["status_rate"] >= 1000.0:
            assert self.ros.spin_until(lambda: len(self.status) > status, 5.0)
        return self.wrenches[-1]


def test_controller_answers_each_imu_sample_with_a_wrench_of_the_same_stamp(ros):
    rig = ControllerRig(ros, status_rate=1000.0)
    rig.setpoint.publish(pose(0, z=1.3))
    for k in range(5):
        wrench = rig.step(k * 1_000_000)
        assert from_time_msg(wrench.header.stamp) == k * 1_000_000
    assert wrench.wrench.force.z > 1.275 * 9.81  # below the setpoint: climbs
    assert not rig.status[-1].failsafe and rig.status[-1].mode == "io"


def test_a_repeated_imu_sample_gets_the_same_command_without_a_second_control_step(ros):
    # the plant re-sends its outputs when no command came in time (start-up): the law must not
    # advance twice for one instant, or its integrators and memories run one step ahead
    rig = ControllerRig(ros)
    rig.setpoint.publish(pose(0, z=1.3))
    first = rig.step(0)
    again = rig.step(0)
    later = rig.step(1_000_000)
    assert again.wrench == first.wrench and rig.node.counters["repeated_imu"] == 1
    # the same inputs through the node's own controller once per stamp give the same command
    reference = make_controller(build_config(rig.node.p))
    for _stamp in (0, 1_000_000):
        out = reference.step((0.0, 0.0, 1.3), [0.0, 0.0, 1.1], [1.0, 0.0, 0.0, 0.0], [0.0] * 3)
    assert later.wrench.force.z == pytest.approx(float(out.thrust), abs=1e-12)
    assert rig.node.counters["commands"] == 2
    rig.imu.publish(imu(0))  # older than the last answered: dropped
    assert ros.spin_until(lambda: rig.node.counters["stale_imu"] == 1)


def test_stale_pose_gives_failsafe_and_fresh_pose_recovers(ros):
    rig = ControllerRig(ros, status_rate=1000.0, pose_timeout=0.05)
    rig.setpoint.publish(pose(0, z=1.3))
    rig.step(0)
    stale = rig.step(200_000_000, with_pose=False)  # pose now 0.2 s old
    assert stale.wrench.force.z == pytest.approx(1.275 * 9.81) and rig.status[-1].failsafe
    assert rig.node.counters["failsafe_entries"] == 1
    rig.step(201_000_000)
    assert not rig.status[-1].failsafe


def test_controller_waits_for_a_setpoint_in_lockstep(ros):
    rig = ControllerRig(ros)
    rig.pose.publish(pose(0))
    rig.imu.publish(imu(0))
    ros.spin_for(0.3)
    assert rig.wrenches == [] and rig.node.counters["waiting_for_setpoint"] == 1


def test_controller_rejects_non_finite_and_non_unit_imu(ros):
    rig = ControllerRig(ros)
    rig.setpoint.publish(pose(0, z=1.3))
    rig.imu.publish(imu(0, qw=math.nan))
    rig.imu.publish(imu(1_000_000, qw=2.0))
    assert ros.spin_until(lambda: rig.node.counters["rejected_imu"] == 2)
    assert rig.wrenches == []


def test_controller_mode_out_of_range_is_named(ros):
    with pytest.raises(ParameterRangeError, match="mode"):
        ControllerNode(context=ros.context, parameter_overrides=[Parameter("mode", value="pid")])
    with pytest.raises(ParameterRangeError, match="x_kp"):
        ControllerNode(context=ros.context, parameter_overrides=[Parameter("x_kp", value=-1.0)])


def wrench(stamp_ns, thrust, tx=0.0):
    msg = WrenchStamped()
    msg.header.stamp = to_time_msg(stamp_ns)
    msg.wrench.force.z = thrust
    msg.wrench.torque.x = tx
    return msg


def test_mixer_forwards_the_stamp_and_never_sends_nan(ros):
    node = ros.add(MixerNode(context=ros.context))
    commands: list[MotorCommand] = []
    ros.probe.create_subscription(MotorCommand, "/slung/motor_cmd", commands.append, LOCKSTEP_QOS)
    pub = ros.probe.create_publisher(WrenchStamped, "/slung/wrench_cmd", LOCKSTEP_QOS)
    assert ros.wait_for_match(pub)
    pub.publish(wrench(7_000_000, 12.5))
    assert ros.spin_until(lambda: len(commands) == 1)
    assert from_time_msg(commands[0].header.stamp) == 7_000_000
    assert list(commands[0].throttle) == pytest.approx([12.5 / 4 / 5.11] * 4)
    pub.publish(wrench(8_000_000, math.nan))
    pub.publish(wrench(9_000_000, 12.5, tx=math.inf))
    assert ros.spin_until(lambda: node.counters["rejected"] == 2)
    ros.spin_for(0.2)
    assert len(commands) == 1
    pub.publish(wrench(10_000_000, 100.0))
    assert ros.spin_until(lambda: len(commands) == 2)
    assert commands[1].saturated and max(commands[1].throttle) == 1.0


# --- mode smc and gains files of `slung tune` ---------------------------------------------


def test_smc_node_climbs_towards_the_setpoint(ros):
    rig = ControllerRig(ros, mode="smc", status_rate=1000.0)
    rig.setpoint.publish(pose(0, z=1.3))
    for k in range(5):
        wrench = rig.step(k * 1_000_000)
    assert wrench.wrench.force.z > 1.275 * 9.81
    assert rig.status[-1].mode == "smc" and not rig.status[-1].failsafe


def test_params_file_with_tuned_gains_is_loaded(ros, tmp_path):
    gains = dict(SMC_GAINS.to_flat(), x_lam=0.61, attitude_boundary=0.27)
    path = tmp_path / "gains.yaml"
    path.write_text(
        yaml.safe_dump({"/**/controller": {"ros__parameters": {"mode": "smc", **gains}}})
    )
    node = ros.add(
        ControllerNode(
            context=ros.context,
            cli_args=["--ros-args", "--params-file", str(path)],
            parameter_overrides=[Parameter("use_sim_time", value=True)],
        )
    )
    assert node.config.mode == "smc"
    assert node.config.gains.x.lam == 0.61 and node.config.gains.attitude_boundary == 0.27


def test_negative_boundary_width_stops_the_node_naming_it(ros):
    with pytest.raises(ParameterRangeError, match="attitude_boundary"):
        ControllerNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("mode", value="smc"),
                Parameter("attitude_boundary", value=-0.1),
            ],
        )


def test_a_plan_longer_than_any_dds_history_reaches_a_controller_started_after_it(ros):
    """30 minutes at 50 Hz: 90,000 setpoints, where Fast DDS hands a late joiner at most 5000."""
    from slung_control.nodes.trajectory import TrajectoryNode

    n = 90_000
    flat = [v for k in range(n) for v in (0.02 * k, 0.001 * k, -0.001 * k, 1.0 + 1e-5 * k)]
    overrides = [Parameter("waypoints", value=flat), Parameter("use_sim_time", value=True)]
    ros.add(TrajectoryNode(context=ros.context, parameter_overrides=overrides))
    rig = ControllerRig(ros)  # created after the plan went out: a late joiner
    assert ros.spin_until(lambda: rig.node.setpoint_count == n, 60.0)
    stamp = 1_234 * 20_000_000  # waypoint 1234 holds from its time on, until the next
    assert rig.node.setpoint_at(stamp + 19_000_000) == pytest.approx(
        (1.234, -1.234, 1.0 + 1234e-5)
    )
