"""Terrain following's height setpoint against the geometry of a hanging payload on a slope.

Facts checked: on the plane of a reading the drone's setpoint is the ground under the drone plus
the antenna's height, the cable and half the box; a payload swung off the vertical by θ (in
wind) is flown by the ground under it and the drop L cos θ; a reading newer than t − delay is
not used yet; before any reading the start height is held; an old reading is counted stale.
"""

from __future__ import annotations

import math

import pytest

from slung_control.core.config import CONTROLLER_PARAMETERS, build_terrain_following
from slung_control.core.terrain import GroundPlane, TerrainFollowing
from slung_model.parameters import ParameterRangeError, resolve_parameters


def following(**overrides) -> TerrainFollowing:
    values = resolve_parameters(
        CONTROLLER_PARAMETERS, {"height_reference": "ground", **overrides}, "test"
    )
    return build_terrain_following(values)


def test_the_drone_flies_the_antenna_height_above_the_plane_under_the_drone():
    follow = following(cable_length=1.2, box_size=[0.2, 0.2, 0.1], estimate_delay=0.1)
    assert follow.hang == pytest.approx(1.25)
    follow.on_ground(GroundPlane(1_000_000_000, 2.0, 0.0, 0.3, (0.1, -0.05)))
    x, y, z = follow.setpoint(1_100_000_000, (2.7, 1.0, 0.5), (2.5, 1.0), hold_z=9.0)
    ground = 0.3 + 0.1 * 0.5 - 0.05 * 1.0  # under the drone, not the setpoint ahead of it
    assert (x, y) == (2.7, 1.0) and z == pytest.approx(ground + 0.5 + 1.25)


def test_a_payload_swung_in_wind_is_flown_by_the_ground_under_it_and_its_cable_angle():
    cable, box = 1.2, [0.2, 0.2, 0.1]
    follow = following(cable_length=cable, box_size=box, estimate_delay=0.1)
    swing = math.radians(14.0)  # a 4 m/s wind on the box: downwind along +x
    offset = cable * math.sin(swing)
    follow.setpoint(1_000_000_000, (2.0, 1.0, 0.5), (2.0, 1.0), hold_z=9.0)  # flown then
    follow.on_ground(GroundPlane(1_000_000_000, 2.0 + offset, 1.0, 0.3, (0.1, -0.05)))
    x, y, z = follow.setpoint(1_100_000_000, (2.2, 1.0, 0.5), (2.1, 1.0), hold_z=9.0)
    ground = 0.3 + 0.1 * 0.1  # under the payload now: 0.1 m in x past the reading's point
    assert z == pytest.approx(ground + 0.5 + cable * math.cos(swing) + 0.5 * box[2])


def test_a_reading_is_used_only_from_its_stamp_plus_the_delay_and_before_it_the_start_holds():
    follow = following(estimate_delay=0.1)
    follow.on_ground(GroundPlane(1_000_000_000, 0.0, 0.0, 0.3, (0.0, 0.0)))
    assert follow.setpoint(1_099_000_000, (0.0, 0.0, 0.5), (0.0, 0.0), hold_z=2.0)[2] == 2.0
    assert follow.counters["steps_without_ground"] == 1
    assert follow.setpoint(1_100_000_000, (0.0, 0.0, 0.5), (0.0, 0.0), hold_z=2.0)[
        2
    ] == pytest.approx(0.3 + 0.5 + follow.hang)


def test_an_old_reading_is_still_flown_on_and_counted_stale():
    follow = following(estimate_delay=0.1, ground_timeout=0.5)
    follow.on_ground(GroundPlane(0, 0.0, 0.0, 0.0, (0.1, 0.0)))
    follow.setpoint(400_000_000, (1.0, 0.0, 0.5), (1.0, 0.0), hold_z=2.0)
    assert follow.counters["stale_ground_steps"] == 0
    z = follow.setpoint(700_000_000, (1.0, 0.0, 0.5), (1.0, 0.0), hold_z=2.0)[2]
    assert follow.counters["stale_ground_steps"] == 1 and z == pytest.approx(
        0.1 + 0.5 + follow.hang
    )


def test_heights_in_map_need_no_terrain_following_and_a_bad_reference_is_refused():
    assert following(height_reference="map") is None
    with pytest.raises(ParameterRangeError, match="height_reference"):
        following(height_reference="sea")
