"""The stand-in's robot: body and ball by NaoPlant.fmu, and what NAOqi documents around them.

Shared by the services (calls from libqi's threads) and the physics thread: every access
under one lock. What it holds to, each from NAOqi's documentation:
- the walk: moveToward without a move config walks the *Default* gait (MaxStepX 0.04 m,
  MaxStepY 0.14 m, MaxStepTheta 0.349 rad); with one, the given parameters over Default,
  each clipped to Min..Max. Executed speed per axis: forward one step length per step,
  sideways (MaxStepY - 0.10 m feet separation) per two steps (out, then in), turning one
  step angle per step, a step lasting 0.5 s / MaxStepFrequency; the plant then executes it
  (its own clipping, rate limits and speed noise);
- falls: the fall manager raises `ALMotion/RobotIsFalling` when a fall starts, cuts the
  stiffness (not awake), and one period later `robotHasFallen`, whose value is True (the
  key does not exist before the first fall); the posture family is "LyingBack" until
  goToPosture("StandInit") stands the woken robot up;
- the head: HeadYaw and HeadPitch move towards setAngles' targets at the fraction of their
  top speeds (473.7, 412.2 deg/s) given, inside the yaw-dependent limits (head.py); the top
  camera sits 58.71 mm ahead of and 63.64 mm above HeadPitch, tilted 1.2 deg down, HeadYaw
  126.5 mm above the torso, the bottom one 50.71 mm ahead and 17.74 mm above, tilted 39.7
  deg; the ball is seen (redBallDetected, an event) by the active camera (ALVideoDevice's,
  the top one at boot) only inside its 60.97 x 47.64 deg field of view;
- Autonomous Life: "solitary" at boot; while it is not "disabled" and the robot is awake, it
  turns the head about (basic awareness) against whatever the agent asked;
- the chest button as on NAO 2.x: a press speaks the IP, a double press toggles Autonomous
  Life, a 3 s hold shuts the robot down (every call fails afterwards);
- buttons (head tactile sensors, foot bumpers): ALMemory events, 1.0 on touch, 0.0 on
  release.
"""

import math
import time

from . import geometry, head
from .plant import Plant

STEP_PERIOD_S = 0.5
FOOT_SEPARATION_M = 0.10
PARAMS = ("MaxStepX", "MaxStepY", "MaxStepTheta", "MaxStepFrequency", "StepHeight",
          "TorsoWx", "TorsoWy")
MOVE_CONFIGS = {
    "Default": (0.040, 0.140, 0.349, 1.0, 0.020, 0.0, 0.0),
    "Min": (0.001, 0.101, 0.001, 0.0, 0.005, -0.122, -0.122),
    "Max": (0.080, 0.160, 0.524, 1.0, 0.040, 0.122, 0.122),
}
HEAD_SPEED = (math.radians(473.7), math.radians(412.2))  # rad/s at fraction 1.0
TORSO_HEIGHT_M = 0.315  # the NAOqi walk's torso height (the top camera 0.505 m up at pitch 0)
NECK_M = 0.1265
# Top and bottom camera: ahead of and above HeadPitch (m), tilt down (rad).
CAMERA_MOUNTS = ((0.05871, 0.06364, math.radians(1.2)), (0.05071, 0.01774, math.radians(39.7)))
HFOV, VFOV = math.radians(60.97), math.radians(47.64)
FALLEN_KEY = "robotHasFallen"
FALLING_KEY = "ALMotion/RobotIsFalling"
CHEST_KEY = "Device/SubDeviceList/ChestBoard/Button/Sensor/Value"
START_KEY = "NaoDrl/StartPose"
LIFE_STATES = ("solitary", "interactive", "disabled", "safeguard")


class ShutDown(RuntimeError):
    """The robot was shut down by a 3 s chest hold."""


def gait(config):
    """The move config in effect: Default, then `config`'s pairs, each clipped to Min..Max.
    Raises on what NAOqi would refuse (not a list of [name, number] pairs, unknown names)."""
    eff = dict(zip(PARAMS, MOVE_CONFIGS["Default"]))
    if config is None:
        return eff
    if not isinstance(config, list):
        raise TypeError(f"move config must be a list of [name, value] pairs, got {config!r}")
    for pair in config:
        if not (isinstance(pair, list) and len(pair) == 2 and isinstance(pair[0], str)
                and isinstance(pair[1], (int, float)) and not isinstance(pair[1], bool)
                and math.isfinite(pair[1])):
            raise TypeError(f"move config entry must be [name, number], got {pair!r}")
        if pair[0] not in eff:
            raise ValueError(f"unknown move config parameter {pair[0]!r}")
        i = PARAMS.index(pair[0])
        lo, hi = MOVE_CONFIGS["Min"][i], MOVE_CONFIGS["Max"][i]
        eff[pair[0]] = max(lo, min(hi, float(pair[1])))
    return eff


def walked_speeds(cmd, eff):
    """(vx mm/s, vy mm/s, vtheta deg/s) walked at normalised `cmd` with gait `eff`."""
    period = STEP_PERIOD_S / max(eff["MaxStepFrequency"], 1e-3)
    vx = cmd[0] * eff["MaxStepX"] / period
    vy = cmd[1] * (eff["MaxStepY"] - FOOT_SEPARATION_M) / (2.0 * period)
    vth = cmd[2] * eff["MaxStepTheta"] / period
    return (1000.0 * vx, 1000.0 * vy, math.degrees(vth))


class World:
    """The emulated robot."""

    def __init__(self, args, lock):
        self.lock = lock
        self.a = args
        self.plant = Plant(args.fmu, args.seed)
        self.cmd = (0.0, 0.0, 0.0)  # normalised
        self.gait = gait(None)
        self.awake = False
        self.family = "Crouching"
        self.fall_stage = None  # None, "falling" (events raised next period) or "fallen"
        self.shut_down = False
        self.life = "solitary"
        self.head = [0.0, 0.0]
        self.head_target = [0.0, 0.0]
        self.head_fraction = 0.0
        self.active_camera = 0
        self.chest_down_t = None
        self.chest_release_t = -1e9
        self.memory = {CHEST_KEY: 0.0}
        self.subscribers = {}  # key -> [objects with a qi.Signal `signal`]
        self.events = []  # (monotonic s, name, args)
        self.calls = {}  # "Service.method" -> count
        self.executed = []  # (monotonic s, vx, vy, vtheta) of each walking period
        self.head_limit_violations = 0
        self.episodes = []
        self.steps = 0
        self.ep_steps = 0
        self.n = 1
        robot, _ = self.plant.world()
        # Odometry = inverse(offset) o field pose; it starts at an arbitrary pose.
        self.offset = geometry.compose(self.field(robot), geometry.inverse(args.odom_start))
        self.vel = (0.0, 0.0, 0.0)
        self.redball = set()
        self.last_step = time.monotonic()
        self.hold = 0
        self.place()

    # ------------------------------------------------------------ bookkeeping
    def called(self, what):
        """Every service call counts; after a shutdown every call fails."""
        self.calls[what] = self.calls.get(what, 0) + 1
        if self.shut_down:
            raise ShutDown(f"{what}: the robot is shut down")

    def note(self, name, *args):
        self.events.append((time.monotonic(), name, list(args)))

    def raise_event(self, key, value):
        """ALMemory.raiseEvent: the value stored, every subscriber's signal fired."""
        self.memory[key] = value
        for sub in self.subscribers.get(key, []):
            sub.signal(value)

    @staticmethod
    def field(robot):
        return (robot[0] / 1000.0, robot[1] / 1000.0, math.radians(robot[2]))

    def odom(self):
        robot, _ = self.plant.world()
        return geometry.compose(geometry.inverse(self.offset), self.field(robot))

    def true_pose(self):
        """The robot's field pose (mm, mm, deg): what the agent should believe."""
        robot, _ = self.plant.world()
        return list(robot)

    def place(self):
        """The operator's placement tool writes where the robot stands at an episode's
        start (unless `--start-key never`: a robot no one wrote the key on)."""
        if self.a.start_key == "always":
            robot, _ = self.plant.world()
            self.memory[START_KEY] = [float(self.n), robot[0], robot[1], robot[2]]

    # ------------------------------------------------------------ the body
    def walk_velocity(self):
        if not self.awake or self.fall_stage or self.hold or self.family != "Standing":
            return (0.0, 0.0, 0.0)
        return walked_speeds(self.cmd, self.gait)

    def fall(self, quiet):
        """A fall starts: the fall manager stops the walk and cuts the stiffness."""
        self.fall_stage = "falling"
        self.cmd = (0.0, 0.0, 0.0)
        self.awake = False
        self.family = "LyingBack"
        self.note("fall", bool(quiet))
        if not quiet:
            self.raise_event(FALLING_KEY, True)
        else:
            self.fall_stage = "fallen"

    def stand_up(self):
        self.fall_stage = None
        self.family = "Standing"

    def camera(self, cid=None):
        """A camera's (the active one's) 6D pose in FRAME_ROBOT from the head's angles."""
        yaw, pitch = self.head
        ahead, up, tilt = CAMERA_MOUNTS[self.active_camera if cid is None else cid]
        # HeadPitch turns the offset about y (positive down), HeadYaw about z.
        fx = ahead * math.cos(pitch) + up * math.sin(pitch)
        fz = -ahead * math.sin(pitch) + up * math.cos(pitch)
        return [fx * math.cos(yaw), fx * math.sin(yaw), TORSO_HEIGHT_M + NECK_M + fz,
                0.0, pitch + tilt, yaw]

    def set_head(self, yaw, pitch, fraction):
        if not head.within(yaw, pitch):
            self.head_limit_violations += 1
        self.head_target = list(head.clip(yaw, pitch))
        self.head_fraction = fraction

    def move_head(self, dt):
        if self.life != "disabled" and self.awake:
            # Basic awareness: Autonomous Life looks about, against the agent's targets.
            self.head_target = [0.6 * math.sin(0.7 * self.steps), 0.1]
            self.head_fraction = 0.3
        if not self.awake:
            return
        for i in (0, 1):
            step = HEAD_SPEED[i] * self.head_fraction * dt
            d = self.head_target[i] - self.head[i]
            self.head[i] += max(-step, min(step, d))
        self.head = list(head.clip(*self.head))

    # ------------------------------------------------------------ buttons
    def press_chest(self, down, now):
        self.memory[CHEST_KEY] = 1.0 if down else 0.0
        self.note("chest", bool(down))
        if down:
            self.chest_down_t = now
            return
        self.chest_down_t = None
        if now - self.chest_release_t < 0.5:
            self.life = "solitary" if self.life == "disabled" else "disabled"
            self.note("life_toggled", self.life)
        else:
            self.note("say", "My internet address is 127.0.0.1")
        self.chest_release_t = now

    def check_chest_hold(self, now):
        if self.chest_down_t is not None and now - self.chest_down_t >= 3.0:
            self.note("shutdown")
            self.shut_down = True
            self.awake = False
            self.cmd = (0.0, 0.0, 0.0)

    # ------------------------------------------------------------ one period
    def step(self):
        """One period of the plant. An ended episode stays as it ended (robot still, ball
        where it stopped) for `--reset-delay` periods, the operator's reaction, then robot
        and ball are placed for the next one."""
        now = time.monotonic()
        self.last_step = now
        self.check_chest_hold(now)
        if self.fall_stage == "falling":
            self.fall_stage = "fallen"
            self.raise_event(FALLEN_KEY, True)
        self.move_head(self.plant.period)
        if self.hold > 0:
            self.hold -= 1
            if self.hold == 0:
                self.reset()
            self.see()
            return
        before = self.odom()
        v = self.walk_velocity()
        self.plant.step(v)
        self.steps += 1
        self.ep_steps += 1
        after = self.odom()
        d = geometry.compose(geometry.inverse(before), after)
        p = self.plant.period
        self.vel = (d[0] / p, d[1] / p, d[2] / p)
        if v != (0.0, 0.0, 0.0):
            self.executed.append((now, 1000.0 * self.vel[0], 1000.0 * self.vel[1],
                                  math.degrees(self.vel[2])))
            del self.executed[:-400]
        if self.plant.done():
            _, ball = self.plant.world()
            self.episodes.append((self.plant.goal(), self.plant.end_cause(), self.ep_steps,
                                  self.plant.reward(), ball[0], ball[1]))
            self.ep_steps = 0
            self.vel = (0.0, 0.0, 0.0)
            self.hold = self.a.reset_delay
            if self.hold == 0:
                self.reset()
        self.see()

    def reset(self):
        """The plant's next episode; the odometry does not see the robot carried."""
        odom = self.odom()
        self.plant.step((0.0, 0.0, 0.0))  # the plant draws the next episode
        robot, _ = self.plant.world()
        self.offset = geometry.compose(self.field(robot), geometry.inverse(odom))
        self.n += 1
        self.note("reset", self.n)
        self.place()

    def see(self):
        """redBallDetected as ALRedBallDetection raises it, if the camera sees the ball."""
        if not self.redball or self.fall_stage or self.shut_down:
            return
        robot, ball = self.plant.world()
        pose = (robot[0], robot[1], math.radians(robot[2]))
        b = geometry.compose(geometry.inverse(pose), (ball[0], ball[1], 0.0))
        r = self.a.ball_radius
        cam = self.camera()
        alpha, beta, dist = geometry.angles_of((b[0] / 1000.0, b[1] / 1000.0, r), cam)
        if abs(alpha) > HFOV / 2 or abs(beta) > VFOV / 2 or dist > self.a.max_range:
            return
        size = math.asin(min(1.0, r / max(dist, r)))
        now = time.time()
        self.raise_event("redBallDetected", [
            [int(now), int((now % 1.0) * 1e6)], [alpha, beta, size, size], list(cam),
            list(cam), self.active_camera])

    def stats(self):
        goals = sum(1 for e in self.episodes if e[0])
        return {"episodes": len(self.episodes), "goals": goals, "steps": self.steps,
                "episode_log": self.episodes, "events": self.events, "calls": self.calls,
                "executed": self.executed, "head": self.head, "life": self.life,
                "head_limit_violations": self.head_limit_violations,
                "true_pose": self.true_pose(), "true_ball": list(self.plant.world()[1]),
                "active_camera": self.active_camera, "family": self.family, "awake": self.awake,
                "walking": self.walk_velocity() != (0.0, 0.0, 0.0), "cmd": self.cmd}
