"""What an RTK GNSS receiver of the u-blox ZED-F9P class is specified to do, ROS-free.

Shared by the simulated receiver (``slung_sim.core.gnss``: its truth) and the EKF (what it
trusts): datasheet-level figures, per map axis. RTK fixed is about 1 cm + 1 ppm horizontal CEP
and twice that vertical; 1 cm CEP is 0.85 cm per axis (CEP = 1.1774 σ), split here between white
noise and a slowly varying multipath (a Gauss-Markov process of time constant
``MULTIPATH_TIME``). Float is decimetres with a bias of the same order held over the episode,
single metres.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The fix states, best first, with NMEA GGA's quality indicator of each (0: no fix).
FIX_STATES = ("fixed", "float", "single", "none")
GGA_QUALITY = {"fixed": 4, "float": 5, "single": 1, "none": 0}


@dataclass(frozen=True)
class FixAccuracy:
    """One fix state's errors [m, 1σ]: white noise, and (float) the bias drawn on entering it."""

    horizontal: float
    vertical: float
    bias_horizontal: float = 0.0
    bias_vertical: float = 0.0


ACCURACY = {
    "fixed": FixAccuracy(0.006, 0.012),
    "float": FixAccuracy(0.2, 0.4, 0.2, 0.4),
    "single": FixAccuracy(1.0, 2.0, 1.0, 2.0),
}

#: The multipath's stationary σ [m] (horizontal per axis, vertical) and time constant [s].
MULTIPATH_SIGMA = (0.006, 0.012)
MULTIPATH_TIME = 30.0

#: A fix's horizontal σ [m] below which an RTK solution is fixed, above it float: between the two
#: states' σ (about 1 cm and 20 cm), as NavSatFix itself tells only "RTK" (STATUS_GBAS_FIX).
RTK_FIXED_BELOW = 0.05

#: sensor_msgs/NavSatStatus: STATUS_NO_FIX, STATUS_FIX, STATUS_SBAS_FIX, STATUS_GBAS_FIX.
NAVSAT_NO_FIX, NAVSAT_FIX, NAVSAT_SBAS_FIX, NAVSAT_GBAS_FIX = -1, 0, 1, 2


def gga_quality(status: int, horizontal_sigma: float) -> int:
    """Return NMEA GGA's fix quality of a NavSatFix's status and horizontal σ [m].

    4 RTK fixed, 5 RTK float (``RTK_FIXED_BELOW``), 2 SBAS (differential), 1 single, 0 none.
    """
    if status >= NAVSAT_GBAS_FIX:
        return GGA_QUALITY["fixed"] if horizontal_sigma < RTK_FIXED_BELOW else GGA_QUALITY["float"]
    if status == NAVSAT_SBAS_FIX:
        return 2
    return GGA_QUALITY["single"] if status == NAVSAT_FIX else GGA_QUALITY["none"]
