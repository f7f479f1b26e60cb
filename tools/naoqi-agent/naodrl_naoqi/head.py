"""The head: NAO's head joint limits, and where to point the head to centre the ball.

The limits are Aldebaran's for NAO V3.2-V5 (B-Human's V6 headLimits.cfg has the same):
HeadYaw +-119.5 deg; HeadPitch -38.5..+29.5 deg at yaw 0 (positive pitch looks down), the
range shrinking with yaw so that the head does not hit the shell (the table below, linear
in between). Kept free of qi so that the stand-in enforces the same table it documents.
"""

import math

HEAD_YAW_MAX = math.radians(119.5)
# (|yaw| deg, min pitch deg, max pitch deg)
PITCH_TABLE = ((0.0, -38.5, 29.5), (27.85, -38.5, 24.2), (43.3, -31.4, 21.2),
               (62.5, -24.6, 17.2), (87.5, -18.9, 11.5), (119.5, -25.7, 18.9))
# Where the head looks when no ball is seen: straight ahead, 15 deg down (the top camera
# then sees the ground from about half a metre to the horizon).
HOME = (0.0, math.radians(15.0))
# Head yaws the search for a lost ball goes through, at HOME's pitch.
SCAN = tuple(math.radians(d) for d in (0.0, 45.0, 90.0, 45.0, 0.0, -45.0, -90.0, -45.0))
# The fraction of the joints' top speed the head moves at.
SPEED_FRACTION = 0.2


def pitch_limits(yaw):
    """(min, max) HeadPitch in rad at HeadYaw `yaw` rad."""
    y = min(abs(math.degrees(yaw)), PITCH_TABLE[-1][0])
    for (y0, lo0, hi0), (y1, lo1, hi1) in zip(PITCH_TABLE, PITCH_TABLE[1:]):
        if y <= y1:
            t = (y - y0) / (y1 - y0)
            return math.radians(lo0 + t * (lo1 - lo0)), math.radians(hi0 + t * (hi1 - hi0))
    raise AssertionError("unreachable: y is clipped to the table")


def clip(yaw, pitch):
    """(yaw, pitch) moved into the joints' limits."""
    yaw = max(-HEAD_YAW_MAX, min(HEAD_YAW_MAX, yaw))
    lo, hi = pitch_limits(yaw)
    return yaw, max(lo, min(hi, pitch))


def within(yaw, pitch, tol=1e-6):
    """Whether (yaw, pitch) is inside the limits."""
    y, p = clip(yaw, pitch)
    return abs(y - yaw) <= tol and abs(p - pitch) <= tol


# How far down each camera looks at HeadPitch 0 (top, bottom: Aldebaran's V4-V6 mounts).
CAMERA_TILT = (math.radians(1.2), math.radians(39.7))


def angles_of_camera(camera, camera_id):
    """(HeadYaw, HeadPitch) from a camera's 6D pose in FRAME_ROBOT: its yaw and its pitch
    less the mount's tilt (the torso upright; one qi call fewer than getAngles)."""
    return camera[5], camera[4] - CAMERA_TILT[1 if camera_id == 1 else 0]


def centre_on(angles, center):
    """The head angles that put a detection at the image centre: the current (yaw, pitch)
    plus the detection's angular offset (alpha positive left = more yaw, beta positive down
    = more pitch), clipped to the limits."""
    yaw, pitch = angles
    alpha, beta = center
    return clip(yaw + alpha, pitch + beta)
