"""A revolution cast range by range as the states arrive returns what one cast of it returns."""

from __future__ import annotations

import numpy as np

from slung_lidar.core import vlp16
from slung_lidar.core.revolution import RevolutionCaster

PERIOD_NS = 100_000_000


def swinging_states(duration_s: float, every_ns: int = 1_000_000) -> list[tuple]:
    """Return 1 kHz state rows: a drone flying a circle and tilting, its payload swinging."""
    rows = []
    for stamp in range(0, int(duration_s * 1e9) + 1, every_ns):
        t = stamp * 1e-9
        drone = (0.3 * np.cos(t), 0.3 * np.sin(t), 2.5)
        half = 0.5 * 0.08 * np.sin(3.0 * t)  # roll about x, ±4.6°
        quaternion = (np.cos(half), np.sin(half), 0.0, 0.0)
        swing = 0.2 * np.sin(2.2 * t)
        payload = (drone[0] + swing, drone[1], drone[2] - np.sqrt(1.0 - swing**2))
        rows.append((stamp, *drone, *quaternion, *payload))
    return rows


def one_cast(rows, start_ns, pattern, sensor, scene, rng):
    """Return the revolution from ``start_ns`` cast at once on every state (the reference)."""
    states = np.array(rows)
    t = (states[:, 0] - start_ns) * 1e-9
    trajectory = vlp16.interpolate_trajectory(
        t, states[:, 1:4], states[:, 4:8], states[:, 8:11], pattern.column_time
    )
    return vlp16.cast(pattern, trajectory, sensor, scene, rng)


def test_range_by_range_equals_one_cast_of_the_whole_revolution_to_the_bit():
    pattern = vlp16.scan_pattern(600.0)
    sensor, scene = vlp16.Vlp16Config(), vlp16.SceneConfig()
    rows = swinging_states(0.35)
    caster = RevolutionCaster(pattern, sensor, scene, np.random.default_rng(7), PERIOD_NS)
    scans = [scan for row in rows for scan in caster.add(row)]
    assert [start for start, _ in scans] == [0, PERIOD_NS, 2 * PERIOD_NS]
    reference_rng = np.random.default_rng(7)
    for start, scan in scans:
        whole = one_cast(rows, start, pattern, sensor, scene, reference_rng)
        assert len(scan.points) > 10_000
        assert (scan.hit == vlp16.HIT_BOX).sum() > 20  # the payload is in every revolution
        for field in vlp16.SCAN_FIELDS:
            assert np.array_equal(getattr(scan, field), getattr(whole, field)), field


def test_a_repeated_or_older_state_changes_nothing():
    pattern = vlp16.scan_pattern(600.0)
    sensor, scene = vlp16.Vlp16Config(), vlp16.SceneConfig()
    rows = swinging_states(0.12)
    caster = RevolutionCaster(pattern, sensor, scene, np.random.default_rng(3), PERIOD_NS)
    again = RevolutionCaster(pattern, sensor, scene, np.random.default_rng(3), PERIOD_NS)
    plain = [scan for row in rows for scan in caster.add(row)]
    noisy = []
    for i, row in enumerate(rows):
        noisy += again.add(row)
        noisy += again.add(row)  # a re-publication
        noisy += again.add(rows[max(0, i - 5)])  # an old one
    assert len(plain) == len(noisy) == 1
    assert np.array_equal(plain[0][1].points, noisy[0][1].points)
