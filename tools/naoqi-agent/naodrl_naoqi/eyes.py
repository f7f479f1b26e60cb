"""The ball as the agent knows it, and the head that keeps it in view.

A detection (`redBallDetected`, or a zenoh ball in the robot frame) is kept in the robot
frame until the next state, whose odometry reading (one per control period) puts it in the
field frame; a field-frame ball is stored as it is. With NAOqi's detection the head follows
the ball: each detection turns HeadYaw and HeadPitch by the ball's angular offset, within
the joints' limits (`head.py`), and the ray is projected through the camera's pose as
ALMotion reports it from the joint sensors (`getPosition(camera, FRAME_ROBOT, True)`), not a
fixed height and pitch. The top camera cannot look at the feet: a ball nearer than
NEAR_M switches to the bottom camera, one farther than FAR_M back to the top one. With no
ball for `max_age` the head scans for it: yaw through `head.SCAN` at `head.HOME`'s pitch,
each position looked at with the top camera (far) and then the bottom one (near), each for
SCAN_PERIODS states (the cameras' 61 deg overlap from one position to the next).
"""

import math

from . import geometry, head, naoqi

NEAR_M, FAR_M = 0.60, 0.90
SCAN_PERIODS = 2


class Eyes:
    """The newest ball (field frame, mm) and the head's tracking."""

    def __init__(self, radius_m, max_age_s):
        self.radius = radius_m
        self.max_age_us = int(max_age_s * 1e6)
        self.pending = None  # ((x, y) mm in the robot frame, receipt us)
        self.ball = None  # ((x, y) mm in the field frame, receipt us)
        self.fresh = False
        self.stamp = None
        self.scan_at = 0  # states published while lost
        self.head_moves = 0
        self.camera = 0

    def reset(self):
        """A new episode: nothing seen yet."""
        self.pending = None
        self.ball = None
        self.fresh = False

    def see(self, p, frame, now):
        """A ball at `p` (mm) in the "robot" or "field" frame, received at `now` us."""
        if frame == "robot":
            self.pending = (p, now)
        else:
            self.pending = None
            self.ball = (p, now)
        self.fresh = True

    def on_detection(self, robot, value, now):
        """A `redBallDetected` event: point the head at the ball, project it."""
        b = naoqi.parse_ball(value)
        if b is None or b[0] == self.stamp:
            return
        self.stamp = b[0]
        camera = robot.camera_pose(b[3])
        rel = geometry.ball_on_ground(b[1], b[2], camera, self.radius)
        robot.set_head(*head.centre_on(head.angles_of_camera(camera, b[3]), b[1]),
                       head.SPEED_FRACTION)
        self.head_moves += 1
        if rel is not None:
            self.see((1000.0 * rel[0], 1000.0 * rel[1]), "robot", now)
            d = math.hypot(rel[0], rel[1])
            if (self.camera == 0 and d < NEAR_M) or (self.camera == 1 and d > FAR_M):
                self.use_camera(robot, 1 - self.camera)

    def use_camera(self, robot, camera_id):
        robot.set_camera(camera_id)
        self.camera = camera_id

    def place(self, pose):
        """The period's odometry: a robot-frame ball goes to the field frame."""
        if self.pending is not None:
            p, rx = self.pending
            self.ball = (geometry.transform_point(pose, p), rx)
            self.pending = None

    def seen(self, now):
        """(field position, age us) of a ball no older than max_age, or None."""
        if self.ball is None or now - self.ball[1] > self.max_age_us:
            return None
        return self.ball[0], now - self.ball[1]

    def search_if_lost(self, robot, now):
        """Once a state: no ball for max_age, the next scan position now and then."""
        if self.seen(now) is not None:
            self.scan_at = 0
            return
        if self.scan_at % SCAN_PERIODS == 0:
            k = self.scan_at // SCAN_PERIODS
            camera = k % 2
            if camera == 0:
                yaw = head.SCAN[(k // 2) % len(head.SCAN)]
                robot.set_head(yaw, head.HOME[1], head.SPEED_FRACTION)
            if self.camera != camera:
                self.use_camera(robot, camera)
        self.scan_at += 1
