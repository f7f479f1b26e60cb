"""NAOqi through libqi-python: one connection, the calls the agent makes, and what a lost
connection means.

Every call may raise (a closed socket is a RuntimeError in libqi-python): `Robot` turns any
failure into `NaoqiLost`, so the agent has one place to stop, log and reconnect with
back-off. Units stay NAOqi's here (m, rad); agent.py converts.

Events come by ALMemory subscribers (`ALMemory.subscriber(key).signal`), not by polling:
falls (`ALMotion/RobotIsFalling` when the fall starts, `robotHasFallen` when it ends, whose
value is always True, so only the event says that another fall happened), the episode
button and the red ball. Their callbacks run on libqi's threads and only hand
(kind, value) to `sink`, the agent's inbox.
"""

import math

import qi

FALLING_EVENT = "ALMotion/RobotIsFalling"
FALLEN_EVENT = "robotHasFallen"
BALL_EVENT = "redBallDetected"
START_KEY = "NaoDrl/StartPose"
# The episode buttons: documented ALMemory events, 1.0 on touch and 0.0 on release. The
# chest button is not among them: on NAO 2.x a press speaks the IP, a double press toggles
# Autonomous Life and a 3 s hold shuts the robot down.
BUTTONS = {"front-head": "FrontTactilTouched", "middle-head": "MiddleTactilTouched",
           "rear-head": "RearTactilTouched", "left-bumper": "LeftBumperPressed",
           "right-bumper": "RightBumperPressed"}
CAMERAS = ("CameraTop", "CameraBottom")
FRAME_ROBOT = 2
HEAD = ["HeadYaw", "HeadPitch"]


class NaoqiLost(Exception):
    """The NAOqi connection failed or a call on it did."""


class Robot:
    """A connected NAOqi: ALMotion, ALMemory, ALRobotPosture, ALAutonomousLife (if there)
    and ALRedBallDetection, with the subscribers' callbacks feeding `sink(kind, value)`."""

    def __init__(self, url, sink):
        self.session = qi.Session()
        self.sink = sink
        self.subscribers = []  # kept: a dropped subscriber object stops its signal
        try:
            self.session.connect(url)
            self.motion = self.session.service("ALMotion")
            self.memory = self.session.service("ALMemory")
            self.posture = self.session.service("ALRobotPosture")
        except Exception as e:  # noqa: BLE001  (libqi raises RuntimeError and others)
            self.close()
            raise NaoqiLost(f"connecting to {url}: {e}") from e
        try:
            self.life = self.session.service("ALAutonomousLife")
        except Exception:  # noqa: BLE001  (NAOqi 1.x has none: nothing to disable)
            self.life = None
        try:
            self.video = self.session.service("ALVideoDevice")
        except Exception:  # noqa: BLE001  (without it the top camera stays active)
            self.video = None
        self.redball = None

    def call(self, what, fn, *args):
        """fn(*args), any failure as NaoqiLost naming `what`."""
        try:
            return fn(*args)
        except Exception as e:  # noqa: BLE001
            raise NaoqiLost(f"{what}: {e}") from e

    def subscribe(self, key, kind):
        """`key`'s events as (kind, value) into the sink."""
        sub = self.call(f"ALMemory.subscriber({key})", self.memory.subscriber, key)
        self.call(f"connect {key}", sub.signal.connect, lambda value: self.sink(kind, value))
        self.subscribers.append(sub)

    def read_key(self, key):
        """ALMemory's value of `key`, or None when it does not exist ("Data not found");
        NaoqiLost when the connection failed."""
        try:
            return self.memory.getData(key)
        except Exception as e:  # noqa: BLE001
            if "not found" in str(e).lower():
                return None
            raise NaoqiLost(f"ALMemory.getData({key}): {e}") from e

    def life_state(self):
        """ALAutonomousLife's state, or None without the service."""
        if self.life is None:
            return None
        return str(self.call("ALAutonomousLife.getState", self.life.getState))

    def set_life(self, state):
        self.call("ALAutonomousLife.setState", self.life.setState, state)

    def start_ball_detection(self, name):
        """Subscribes to ALRedBallDetection so that it raises `redBallDetected`."""
        self.redball = self.call("ALRedBallDetection", self.session.service, "ALRedBallDetection")
        self.call("ALRedBallDetection.subscribe", self.redball.subscribe, name, 200, 0.0)

    def stop_ball_detection(self, name):
        if self.redball is not None:
            self.call("ALRedBallDetection.unsubscribe", self.redball.unsubscribe, name)

    def awake_and_standing(self):
        return bool(self.call("ALMotion.robotIsWakeUp", self.motion.robotIsWakeUp)) \
            and self.posture_family() == "Standing"

    def wake_and_stand(self, speed):
        self.call("ALMotion.wakeUp", self.motion.wakeUp)
        return bool(self.call("ALRobotPosture.goToPosture", self.posture.goToPosture,
                              "StandInit", float(speed)))

    def move_toward(self, x, y, theta, config):
        self.call("ALMotion.moveToward", self.motion.moveToward, float(x), float(y),
                  float(theta), config)

    def stop_move(self):
        self.call("ALMotion.stopMove", self.motion.stopMove)

    def rest(self):
        self.call("ALMotion.rest", self.motion.rest)

    def move_config_max(self):
        """getMoveConfig("Max") as a dict name -> value."""
        cfg = self.call("ALMotion.getMoveConfig", self.motion.getMoveConfig, "Max")
        return {str(k): float(v) for k, v in cfg}

    def odometry(self):
        """getRobotPosition(True): (x m, y m, theta rad) in the odometry frame."""
        p = self.call("ALMotion.getRobotPosition", self.motion.getRobotPosition, True)
        return (float(p[0]), float(p[1]), float(p[2]))

    def velocity(self):
        """getRobotVelocity(): (vx m/s, vy m/s, vtheta rad/s) as executed."""
        v = self.call("ALMotion.getRobotVelocity", self.motion.getRobotVelocity)
        return (float(v[0]), float(v[1]), float(v[2]))

    def camera_pose(self, camera_id):
        """The camera's 6D pose in FRAME_ROBOT from the joint sensors, now."""
        name = CAMERAS[camera_id] if camera_id in (0, 1) else CAMERAS[0]
        p = self.call("ALMotion.getPosition", self.motion.getPosition, name, FRAME_ROBOT, True)
        return [float(v) for v in p]

    def set_head(self, yaw, pitch, fraction):
        self.call("ALMotion.setAngles", self.motion.setAngles, HEAD,
                  [float(yaw), float(pitch)], float(fraction))

    def set_camera(self, camera_id):
        """Makes camera 0 (top) or 1 (bottom) the one ALRedBallDetection sees with."""
        if self.video is not None:
            self.call("ALVideoDevice.setActiveCamera", self.video.setActiveCamera, camera_id)

    def posture_family(self):
        return str(self.call("ALRobotPosture.getPostureFamily", self.posture.getPostureFamily))

    def close(self):
        self.subscribers = []
        try:
            self.session.close()
        except Exception:  # noqa: BLE001
            pass


def parse_ball(value):
    """redBallDetected -> (stamp, (alpha, beta), size, camera id), or None.

    The value is [TimeStamp[s, us], BallInfo[centerX, centerY, sizeX, sizeY],
    CameraPose_InTorsoFrame[6], CameraPose_InRobotFrame[6], Camera_Id]; an empty or
    malformed value is None (nothing seen). The camera's pose is taken from ALMotion
    (`Robot.camera_pose`), not from the event."""
    try:
        stamp = (int(value[0][0]), int(value[0][1]))
        info = [float(v) for v in value[1]]
        cam_id = int(value[4]) if len(value) > 4 else 0
        if len(info) < 4 or not all(math.isfinite(v) for v in info):
            return None
        return stamp, (info[0], info[1]), 0.5 * (info[2] + info[3]), cam_id
    except (TypeError, ValueError, IndexError):
        return None


def parse_start(value):
    """NaoDrl/StartPose = [n, x mm, y mm, theta deg] -> (n, (x, y, theta rad)), or None."""
    try:
        n, x, y, th = (float(v) for v in value)
        if not all(math.isfinite(v) for v in (n, x, y, th)):
            return None
        return int(n), (x, y, math.radians(th))
    except (TypeError, ValueError):
        return None
