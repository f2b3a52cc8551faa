"""The plant node in-process: lockstep handshake, bad commands, parameter ranges."""

from __future__ import annotations

import math

import pytest
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from slung_model.parameters import ParameterRangeError
from slung_msgs.msg import MotorCommand, SlungState
from slung_ros.qos import LOCKSTEP_QOS
from slung_ros.stamps import from_time_msg, to_time_msg
from slung_ros.testing import RosHarness
from slung_sim.nodes.plant import PlantNode


@pytest.fixture
def ros():
    harness = RosHarness()
    yield harness
    harness.close()


def make_plant(ros: RosHarness, **overrides) -> PlantNode:
    params = [Parameter(k, value=v) for k, v in overrides.items()]
    return ros.add(PlantNode(context=ros.context, parameter_overrides=params))


def command(stamp_ns: int, throttle=(0.612, 0.612, 0.612, 0.612)) -> MotorCommand:
    msg = MotorCommand(throttle=[float(u) for u in throttle])
    msg.header.stamp = to_time_msg(stamp_ns)
    return msg


class Recorder:
    def __init__(self, ros: RosHarness):
        self.clock: list[int] = []
        self.states: list[SlungState] = []
        ros.probe.create_subscription(
            Clock, "/clock", lambda m: self.clock.append(from_time_msg(m.clock)), 100
        )
        ros.probe.create_subscription(SlungState, "/slung/state", self.states.append, LOCKSTEP_QOS)
        self.commands = ros.probe.create_publisher(MotorCommand, "/slung/motor_cmd", LOCKSTEP_QOS)


def test_clock_advances_only_when_motor_commands_arrive(ros):
    plant = make_plant(ros, command_timeout=60.0, clock_rate=1000.0)
    rec = Recorder(ros)
    assert ros.wait_for_match(rec.commands)
    ros.spin_for(0.5)
    assert plant.sim.plant.step_count == 0 and set(rec.clock) <= {0}  # no command: no progress
    for k in range(5):
        rec.commands.publish(command(k * 1_000_000))
        assert ros.spin_until(lambda k=k: plant.sim.plant.step_count == k + 1, 5.0)
    ros.spin_until(lambda: rec.clock and rec.clock[-1] == 5_000_000, 5.0)
    assert rec.clock[-1] == 5_000_000  # 5 commands: exactly 5 ms of sim time
    ros.spin_for(0.3)
    assert plant.sim.plant.step_count == 5
    assert plant.counters["missed_steps"] == 0


def test_clock_goes_out_at_its_rate_and_at_the_last_step(ros):
    plant = make_plant(ros, command_timeout=60.0, clock_rate=100.0, duration=0.025)
    rec = Recorder(ros)
    assert ros.wait_for_match(rec.commands)
    for k in range(25):
        rec.commands.publish(command(k * 1_000_000))
        assert ros.spin_until(lambda k=k: plant.sim.plant.step_count == k + 1, 5.0)
    ros.spin_until(lambda: rec.clock and rec.clock[-1] == 25_000_000, 5.0)
    # 100 Hz, then the last step (t = 0 went out before the probe may have matched)
    assert [c for c in rec.clock if c > 0] == [10_000_000, 20_000_000, 25_000_000]


def test_stale_and_non_finite_commands_are_rejected_and_counted(ros):
    plant = make_plant(ros, command_timeout=60.0)
    rec = Recorder(ros)
    assert ros.wait_for_match(rec.commands)
    rec.commands.publish(command(0))
    assert ros.spin_until(lambda: plant.sim.plant.step_count == 1)
    rec.commands.publish(command(0))  # stale: for a step already taken
    rec.commands.publish(
        command(1_000_000, (0.6, math.nan, 0.6, 0.6))
    )  # NaN never reaches the motors
    assert ros.spin_until(
        lambda: plant.counters["rejected_commands"] == 1 and plant.counters["stale_commands"] == 1
    )
    assert plant.sim.plant.step_count == 1
    assert all(math.isfinite(v) for v in plant.sim.plant.state)


def test_a_missing_command_is_counted_and_the_last_one_held(ros):
    plant = make_plant(ros, command_timeout=0.05)
    rec = Recorder(ros)
    assert ros.wait_for_match(rec.commands)
    rec.commands.publish(command(0))
    assert ros.spin_until(lambda: plant.counters["missed_steps"] >= 2)
    assert plant.sim.plant.step_count >= 3


def test_state_message_carries_truth_in_map(ros):
    plant = make_plant(
        ros, command_timeout=60.0, initial_drone_position=[1.0, 2.0, 3.0], state_rate=1000.0
    )
    rec = Recorder(ros)
    assert ros.wait_for_match(rec.commands)
    rec.commands.publish(command(0))
    assert ros.spin_until(
        lambda: any(from_time_msg(s.header.stamp) == 1_000_000 for s in rec.states)
    )
    state = [s for s in rec.states if from_time_msg(s.header.stamp) == 1_000_000][0]
    assert state.header.frame_id == "map"
    assert state.drone_position.x == pytest.approx(1.0, abs=1e-4)
    assert state.payload_position.z == pytest.approx(
        3.0 - 1.0, abs=1e-4
    )  # L = 1 m below the drone
    assert state.cable_tension == pytest.approx(0.175 * 9.81, rel=1e-3)
    assert plant.sim.plant.step_count == 1


@pytest.mark.parametrize(
    "name, value",
    [
        ("cable_length", 0.0),
        ("cable_length", -1.0),
        ("payload_mass", -0.2),
        ("drone_mass", -1.0),
        ("control_rate", 0.0),
    ],
)
def test_out_of_range_parameter_stops_the_node_naming_it(ros, name, value):
    with pytest.raises(ParameterRangeError, match=name):
        PlantNode(context=ros.context, parameter_overrides=[Parameter(name, value=value)])


def test_inconsistent_initial_offset_is_named(ros):
    with pytest.raises(ParameterRangeError, match="initial_payload_offset"):
        PlantNode(
            context=ros.context,
            parameter_overrides=[Parameter("initial_payload_offset", value=[2.0, 0.0])],
        )


class _TimerNode:
    """What a scheduler asks of its node: timers (never fired here; the test calls back)."""

    def __init__(self):
        self.destroyed = []

    def create_timer(self, period, callback):
        return (period, callback)

    def destroy_timer(self, timer):
        self.destroyed.append(timer)


def test_a_gate_tick_queued_before_the_gate_closed_does_not_resend_the_first_outputs():
    """The first outputs go out once, even if a gate tick comes after the gate closed.

    The EventsExecutor can deliver a tick queued before the timer was destroyed (seen as the
    t = 0 state, IMU and wrench recorded twice in a bag).
    """
    from slung_sim.nodes.scheduling import LockstepScheduler

    node, sent = _TimerNode(), []
    scheduler = LockstepScheduler(
        node, 2.0, advance=lambda: None, finished=lambda: False, republish=lambda: sent.append(0)
    )
    scheduler._on_gate()
    scheduler._on_gate()  # the queued tick
    assert sent == [0] and len(node.destroyed) == 1
