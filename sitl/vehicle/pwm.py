"""ArduPilot's PWM convention (us), one definition for outputs and RC channels alike.

A servo or motor output and an RC channel both span 1100..1900 us around 1500 (trim, stopped,
centred): ``SERVO_OUTPUT_RAW``, ``MAV_CMD_DO_MOTOR_TEST``'s PWM throttle, ``RC_CHANNELS``,
``RC_CHANNELS_OVERRIDE`` and the joystick's ``MANUAL_CONTROL`` mapping.
"""

from __future__ import annotations

#: The range's ends and its centre (us).
PWM_MIN, PWM_CENTRE, PWM_MAX = 1100, 1500, 1900
#: Centre to either end (us): a full deflection.
PWM_HALF_RANGE = PWM_MAX - PWM_CENTRE
