"""NAOqi through libqi-python: one connection, the calls the agent makes, and what a lost
connection means.

Every call may raise (a closed socket is a RuntimeError in libqi-python): `Robot` turns any
failure into `NaoqiLost`, so the agent has one place to stop, log and reconnect with
back-off. Units stay NAOqi's here (m, rad); agent.py converts.
"""

import math

import qi

FALL_KEY = "robotHasFallen"
CHEST_KEY = "Device/SubDeviceList/ChestBoard/Button/Sensor/Value"
BALL_KEY = "redBallDetected"
START_KEY = "NaoDrl/StartPose"
POLL_KEYS = [FALL_KEY, CHEST_KEY, BALL_KEY, START_KEY]


class NaoqiLost(Exception):
    """The NAOqi connection failed or a call on it did."""


class Robot:
    """A connected NAOqi: ALMotion, ALMemory, ALRobotPosture and ALRedBallDetection."""

    def __init__(self, url, timeout_s=3.0):
        self.session = qi.Session()
        try:
            self.session.connect(url)
            self.motion = self.session.service("ALMotion")
            self.memory = self.session.service("ALMemory")
            self.posture = self.session.service("ALRobotPosture")
        except Exception as e:  # noqa: BLE001  (libqi raises RuntimeError and others)
            self.close()
            raise NaoqiLost(f"connecting to {url}: {e}") from e
        self.redball = None

    def call(self, what, fn, *args):
        """fn(*args), any failure as NaoqiLost naming `what`."""
        try:
            return fn(*args)
        except Exception as e:  # noqa: BLE001
            raise NaoqiLost(f"{what}: {e}") from e

    def connected(self):
        try:
            return self.session.isConnected()
        except Exception:  # noqa: BLE001
            return False

    def start_ball_detection(self, name):
        """Subscribes to ALRedBallDetection so that it writes `redBallDetected`."""
        self.redball = self.call("ALRedBallDetection", self.session.service, "ALRedBallDetection")
        self.call("ALRedBallDetection.subscribe", self.redball.subscribe, name, 200, 0.0)

    def stop_ball_detection(self, name):
        if self.redball is not None:
            self.call("ALRedBallDetection.unsubscribe", self.redball.unsubscribe, name)

    def wake_and_stand(self, speed):
        self.call("ALMotion.wakeUp", self.motion.wakeUp)
        self.call("ALRobotPosture.goToPosture", self.posture.goToPosture, "StandInit", speed)

    def move_toward(self, x, y, theta):
        self.call("ALMotion.moveToward", self.motion.moveToward, float(x), float(y), float(theta))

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

    def posture_family(self):
        return str(self.call("ALRobotPosture.getPostureFamily", self.posture.getPostureFamily))

    def poll(self):
        """The polled keys in one ALMemory.getListData call: dict key -> value (None when
        the key does not exist yet)."""
        vals = self.call("ALMemory.getListData", self.memory.getListData, POLL_KEYS)
        return dict(zip(POLL_KEYS, vals))

    def close(self):
        try:
            self.session.close()
        except Exception:  # noqa: BLE001
            pass


def parse_ball(value):
    """redBallDetected -> (stamp, (alpha, beta), size, camera 6D pose in FRAME_ROBOT), or None.

    The value is [TimeStamp[s, us], BallInfo[centerX, centerY, sizeX, sizeY],
    CameraPose_InTorsoFrame[6], CameraPose_InRobotFrame[6], Camera_Id]; an empty or
    malformed value is None (nothing seen)."""
    try:
        stamp = (int(value[0][0]), int(value[0][1]))
        info = [float(v) for v in value[1]]
        cam = [float(v) for v in value[3]]
        if len(info) < 4 or len(cam) != 6 or not all(math.isfinite(v) for v in info + cam):
            return None
        return stamp, (info[0], info[1]), 0.5 * (info[2] + info[3]), cam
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
