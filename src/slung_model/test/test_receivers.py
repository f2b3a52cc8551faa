"""The receiver's figures as readers take them: a fix's NMEA GGA quality."""

from __future__ import annotations

from slung_model.receivers import gga_quality


def test_a_fixs_gga_quality_follows_its_status_and_sigma():
    """NMEA GGA: 4 RTK fixed, 5 float, 2 SBAS, 1 single, 0 none (NavSatFix tells only 'RTK')."""
    assert gga_quality(2, 0.01) == 4
    assert gga_quality(2, 0.3) == 5
    assert gga_quality(1, 0.5) == 2
    assert gga_quality(0, 1.5) == 1
    assert gga_quality(-1, 0.0) == 0
