"""HeldPublisher: the first messages wait for the stream's readers, then go out in order."""

from __future__ import annotations

import pytest
from std_msgs.msg import Header

from slung_ros.held import HeldPublisher
from slung_ros.qos import LOCKSTEP_QOS
from slung_ros.testing import RosHarness


@pytest.fixture
def ros():
    harness = RosHarness()
    yield harness
    harness.close()


def stamped(k: int) -> Header:
    return Header(frame_id=str(k))


def stream(ros: RosHarness, readers: int, **hold) -> tuple[HeldPublisher, list[str]]:
    """Return a held publisher on ``held`` and what its one reader got."""
    publisher = ros.probe.create_publisher(Header, "held", LOCKSTEP_QOS)
    held = HeldPublisher(ros.probe, publisher, readers=readers, **hold)
    got: list[str] = []
    ros.probe.create_subscription(Header, "held", lambda m: got.append(m.frame_id), LOCKSTEP_QOS)
    assert ros.spin_until(lambda: publisher.get_subscription_count() == 1)
    return held, got


def test_held_messages_reach_a_reader_that_matched_late_in_order(ros):
    held, early = stream(ros, readers=2)
    for k in range(3):
        held.publish(stamped(k))
    ros.spin_for(0.2)
    assert early == []  # one reader of two: held
    late: list[str] = []
    ros.probe.create_subscription(Header, "held", lambda m: late.append(m.frame_id), LOCKSTEP_QOS)
    assert ros.spin_until(lambda: len(late) == 3 and len(early) == 3)
    held.publish(stamped(3))  # matched: straight through
    assert ros.spin_until(lambda: len(late) == 4)
    assert early == late == ["0", "1", "2", "3"] and held.released_unmatched == 0


def test_held_messages_go_out_after_the_hold_when_readers_never_come(ros):
    held, got = stream(ros, readers=5, hold_s=0.3)
    held.publish(stamped(0))
    held.publish(stamped(1))
    assert ros.spin_until(lambda: got == ["0", "1"])
    assert held.released_unmatched == 2


def test_no_readers_asked_for_means_no_wait(ros):
    held, got = stream(ros, readers=0)
    held.publish(stamped(0))
    assert ros.spin_until(lambda: got == ["0"])
