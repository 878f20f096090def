"""Session-wide test setup.

pymavlink keeps one process-wide ``mavutil.mavlink`` module, MAVLink 1 or 2 according to the
MAVLINK20 environment variable at the moment a dialect is loaded, while ``mavwp`` asks
``mavutil.mavlink20()`` (the variable now). The installed pytest plugin imports pymavlink
before any test, and the ground client and the fake vehicle ask for MAVLink 2, so without
this the two can disagree depending on test order. Choose MAVLink 2 once, and load it.
"""

import os

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # after the environment variable, on purpose

mavutil.set_dialect("ardupilotmega")
