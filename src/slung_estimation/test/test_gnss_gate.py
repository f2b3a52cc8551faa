"""GNSS fixes into the EKF: what is no measurement refused, and a jump no drone makes.

The gate refuses what is no measurement, the filter's own gate a jump no drone makes, and a fix's
covariance is its R.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slung_estimation.core.front_end import EstimatorFrontEnd
from slung_estimation.core.gnss import GnssGate, GnssPosition, GnssRefusal
from slung_estimation.core.settings import EstimatorConfig
from slung_model.dynamics import SlungParams
from slung_model.geodesy import Datum

DATUM = Datum(-33.87, 151.21, 58.0)
GATE = GnssGate(DATUM, 20000.0)
SIGMA2 = [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 4e-4]
KNOWN = 2  # NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
MS = 1_000_000


def fix_at(east: float, north: float, up: float):
    latitude, longitude, height = DATUM.to_geodetic(east, north, up)
    return float(latitude), float(longitude), float(height)


def test_a_good_fix_is_its_map_position_with_its_covariance():
    got = GATE.position(5, *fix_at(3.0, -4.0, 1.5), 2, SIGMA2, KNOWN)
    assert isinstance(got, GnssPosition)
    np.testing.assert_allclose(got.position, [3.0, -4.0, 1.5], atol=1e-6)
    np.testing.assert_allclose(got.covariance, np.reshape(SIGMA2, (3, 3)))


@pytest.mark.parametrize(
    "fields, reason",
    [
        ((math.nan, 151.21, 58.0, 2, SIGMA2, KNOWN), "gnss_not_finite"),
        ((-33.87, math.inf, 58.0, 2, SIGMA2, KNOWN), "gnss_not_finite"),
        ((-133.0, 151.21, 58.0, 2, SIGMA2, KNOWN), "gnss_not_finite"),
        ((-33.87, 151.21, 58.0, -1, SIGMA2, KNOWN), "gnss_no_fix"),
        ((-33.87, 151.21, 58.0, 2, SIGMA2, 0), "gnss_bad_covariance"),
        (
            (-33.87, 151.21, 58.0, 2, [-1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4], KNOWN),
            "gnss_bad_covariance",
        ),
        ((-33.87, 151.21, 58.0, 2, [math.nan] * 9, KNOWN), "gnss_bad_covariance"),
        ((33.87, -28.79, 58.0, 2, SIGMA2, KNOWN), "gnss_far"),  # the antipode
    ],
    ids=["nan", "inf", "latitude", "no fix", "unknown cov", "negative cov", "nan cov", "antipode"],
)
def test_what_is_no_measurement_is_refused_with_its_reason(fields, reason):
    got = GATE.position(5, *fields)
    assert isinstance(got, GnssRefusal) and got.reason == reason, got


def test_a_100_m_jump_is_refused_by_the_filter_and_the_estimate_stays():
    """A hovering filter on 1 cm fixes: one fix 100 m away fails the NIS gate, the next passes."""
    params = SlungParams()
    hover = (params.drone_mass + params.payload_mass) * params.gravity / (4 * EstimatorConfig.kf)
    front = EstimatorFrontEnd(EstimatorConfig(detection_timeout=0.0, lag=0.0))
    covariance = np.reshape(SIGMA2, (3, 3))
    estimates = []
    for k in range(3000):
        t = k * MS
        estimates += front.on_imu(t, (1.0, 0.0, 0.0, 0.0))
        estimates += front.on_motor(t, np.full(4, hover))
        if k % 100 == 0:
            jump = 100.0 if k == 2000 else 0.0
            estimates += front.on_pose(t, [jump, 0.0, 1.3], covariance)
    counters = front.estimator.counters
    # 30 fixes: the first starts the filter, the jump is refused, the other 28 are taken
    assert counters["pose_rejected"] == 1 and counters["pose_accepted"] == 28
    assert max(abs(e.x[0]) for e in estimates) < 0.05
