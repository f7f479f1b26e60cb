"""A NAOqi stand-in for tests: a robot emulator at the NAOqi level, on loopback, through
the same libqi as the agent (`qi.Session().listenStandalone`).

It registers ALMotion, ALMemory, ALRobotPosture and ALRedBallDetection with the methods the
agent calls, and moves the body and the ball by NaoPlant.fmu (plant.py): every period
(0.2 s divided by `--speed`, a sped-up clock: the plant still steps 0.2 s of its time) the
walk command from moveToward (denormalised by this robot's own maxima, the speeds.py
table) is executed by the plant. What the agent sees is only what a NAO would show:
- getRobotPosition(True): odometry, which starts at an arbitrary pose and does not see the
  robot being carried: `--reset-delay` periods after an episode ends (robot still, ball
  at rest where the plant left it) the plant places robot and ball anew (the operator's
  reset), the odometry stays continuous, and `NaoDrl/StartPose` in ALMemory says where the
  robot was put ([n, x mm, y mm, theta deg]);
- redBallDetected: the ball's angular position and size in a camera whose pose in
  FRAME_ROBOT (the head tracking the ball, within NAO's head-yaw range) is carried in the
  event, as NAOqi's is, written once per period while the ball is in the field of view;
- robotHasFallen, the chest button's sensor and getPostureFamily for falls and presses,
  which tests cause through a separate `NaodrlStandIn` service (fall, press_chest) that
  the agent never calls. It also keeps the time of every motion call, for the timings.
"""

import json
import math
import signal
import sys
import threading
import time

import qi

from . import geometry, speeds
from .cli import exit_without_finalising, module_parser, triple
from .plant import Plant

CAMERA_HEIGHT_M = 0.459  # NAO's top camera when standing in StandInit
HEAD_YAW_MAX = math.radians(119.5)
HFOV, VFOV = math.radians(60.97), math.radians(47.64)
PITCH_RANGE = (math.radians(-20.0), math.radians(70.0))


def log(msg):
    print(f"naodrl-naoqi-standin: {msg}", file=sys.stderr, flush=True)


class World:
    """The emulated robot, shared by the services (calls from libqi's threads) and the
    physics thread: every access under one lock."""

    def __init__(self, args):
        self.lock = threading.Lock()
        self.a = args
        self.plant = Plant(args.fmu, args.seed)
        self.vmax = speeds.max_speeds(speeds.DEFAULT_MAX)
        self.cmd = (0.0, 0.0, 0.0)  # normalised
        self.awake = False
        self.fallen = False
        self.chest = 0.0
        self.memory = {"robotHasFallen": 0.0,
                       "Device/SubDeviceList/ChestBoard/Button/Sensor/Value": 0.0}
        self.events = []  # (monotonic s, name, args)
        self.episodes = []  # (goal, end cause, steps)
        self.steps = 0
        self.ep_steps = 0
        self.n = 1
        robot, _ = self.plant.world()
        # Odometry = inverse(offset) o field pose; it starts at an arbitrary pose.
        self.offset = geometry.compose(self.field(robot), geometry.inverse(args.odom_start))
        self.vel = (0.0, 0.0, 0.0)
        self.subscribers = set()
        self.last_step = time.monotonic()
        self.hold = 0
        self.place()

    @staticmethod
    def field(robot):
        return (robot[0] / 1000.0, robot[1] / 1000.0, math.radians(robot[2]))

    def odom(self):
        robot, _ = self.plant.world()
        return geometry.compose(geometry.inverse(self.offset), self.field(robot))

    def place(self):
        """Writes where the robot stands at an episode's start."""
        robot, _ = self.plant.world()
        self.memory["NaoDrl/StartPose"] = [float(self.n), robot[0], robot[1], robot[2]]

    def note(self, name, *args):
        self.events.append((time.monotonic(), name, list(args)))

    def walk_velocity(self):
        if not self.awake or self.fallen or self.hold:
            return (0.0, 0.0, 0.0)
        return tuple(c * m for c, m in zip(self.cmd, self.vmax))

    def step(self):
        """One period of the plant. An ended episode stays as it ended (robot still, ball
        where it stopped) for `--reset-delay` periods, the operator's reaction, then robot
        and ball are placed for the next one."""
        self.last_step = time.monotonic()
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
        """redBallDetected as NAOqi's ALRedBallDetection writes it, if the ball is seen."""
        robot, ball = self.plant.world()
        pose = (robot[0], robot[1], math.radians(robot[2]))
        b = geometry.compose(geometry.inverse(pose), (ball[0], ball[1], 0.0))
        bx, by = b[0] / 1000.0, b[1] / 1000.0
        r = self.a.ball_radius
        yaw = max(-HEAD_YAW_MAX, min(HEAD_YAW_MAX, math.atan2(by, bx)))
        cam_xy = (0.05 * math.cos(yaw), 0.05 * math.sin(yaw))
        ground = math.hypot(bx - cam_xy[0], by - cam_xy[1])
        pitch = math.atan2(CAMERA_HEIGHT_M - r, ground)
        pitch = max(PITCH_RANGE[0], min(PITCH_RANGE[1], pitch))
        cam = [cam_xy[0], cam_xy[1], CAMERA_HEIGHT_M, 0.0, pitch, yaw]
        alpha, beta, dist = geometry.angles_of((bx, by, r), cam)
        if abs(alpha) > HFOV / 2 or abs(beta) > VFOV / 2 or dist > self.a.max_range:
            return
        if not self.awake or self.fallen or not self.subscribers:
            return
        size = math.asin(min(1.0, r / max(dist, r)))
        now = time.time()
        self.memory["redBallDetected"] = [
            [int(now), int((now % 1.0) * 1e6)], [alpha, beta, size, size],
            [0.0] * 6, cam, 0]

    def stats(self):
        goals = sum(1 for e in self.episodes if e[0])
        return {"episodes": len(self.episodes), "goals": goals, "steps": self.steps,
                "episode_log": self.episodes, "events": self.events,
                "walking": self.walk_velocity() != (0.0, 0.0, 0.0), "cmd": self.cmd}


class Service:
    """What every registered service holds: the world, whose lock each call takes."""

    def __init__(self, w):
        self.w = w


class ALMotion(Service):
    @qi.bind(qi.Void, [qi.Float, qi.Float, qi.Float])
    def moveToward(self, x, y, theta):
        with self.w.lock:
            v = (x, y, theta)
            if not all(math.isfinite(c) and -1.0 <= c <= 1.0 for c in v):
                raise RuntimeError(f"ALMotion.moveToward: arguments must be in [-1, 1], got {v}")
            # The 4th argument noted: how long after the last period's step it came, s.
            self.w.note("moveToward", *v, time.monotonic() - self.w.last_step)
            if self.w.awake and not self.w.fallen:
                self.w.cmd = v

    @qi.bind(qi.Void)
    def stopMove(self):
        with self.w.lock:
            self.w.note("stopMove")
            self.w.cmd = (0.0, 0.0, 0.0)

    @qi.bind(qi.Void)
    def wakeUp(self):
        with self.w.lock:
            self.w.note("wakeUp")
            self.w.awake = True

    @qi.bind(qi.Void)
    def rest(self):
        with self.w.lock:
            self.w.note("rest")
            self.w.awake = False
            self.w.cmd = (0.0, 0.0, 0.0)

    @qi.bind(qi.Bool)
    def robotIsWakeUp(self):
        with self.w.lock:
            return self.w.awake

    @qi.bind(qi.Dynamic, [qi.String])
    def getMoveConfig(self, which):
        if which not in ("Max", "Min", "Default"):
            raise RuntimeError(f"ALMotion.getMoveConfig: unknown config {which!r}")
        return [[k, v] for k, v in speeds.DEFAULT_MAX.items()]

    @qi.bind(qi.List(qi.Float), [qi.Bool])
    def getRobotPosition(self, use_sensors):
        with self.w.lock:
            return list(self.w.odom())

    @qi.bind(qi.List(qi.Float))
    def getRobotVelocity(self):
        with self.w.lock:
            return list(self.w.vel)


class ALMemory(Service):
    @qi.bind(qi.Dynamic, [qi.String])
    def getData(self, key):
        with self.w.lock:
            if key not in self.w.memory:
                raise RuntimeError(f"ALMemory.getData: key {key!r} not found")
            return self.w.memory[key]

    @qi.bind(qi.Dynamic, [qi.List(qi.String)])
    def getListData(self, keys):
        with self.w.lock:
            return [self.w.memory.get(k) for k in keys]

    @qi.bind(qi.Void, [qi.String, qi.Dynamic])
    def insertData(self, key, value):
        with self.w.lock:
            self.w.memory[key] = value


class ALRobotPosture(Service):
    @qi.bind(qi.Bool, [qi.String, qi.Float])
    def goToPosture(self, name, speed):
        with self.w.lock:
            self.w.note("goToPosture", name)
            if name != "StandInit" or not self.w.awake:
                return False
            self.w.fallen = False
            self.w.memory["robotHasFallen"] = 0.0
            return True

    @qi.bind(qi.String)
    def getPostureFamily(self):
        with self.w.lock:
            return "LyingBack" if self.w.fallen else "Standing"


class ALRedBallDetection(Service):
    @qi.bind(qi.Void, [qi.String, qi.Int32, qi.Float])
    def subscribe(self, name, period, precision):
        with self.w.lock:
            self.w.subscribers.add(name)

    @qi.bind(qi.Void, [qi.String])
    def unsubscribe(self, name):
        with self.w.lock:
            self.w.subscribers.discard(name)


class NaodrlStandIn(Service):
    """The test's handle: what happens to the robot from outside, and what it saw."""

    @qi.bind(qi.Float)
    def fall(self):
        with self.w.lock:
            self.w.fallen = True
            self.w.cmd = (0.0, 0.0, 0.0)
            self.w.memory["robotHasFallen"] = 1.0
            self.w.note("fall")
            return time.monotonic()

    @qi.bind(qi.Float, [qi.Bool])
    def press_chest(self, down):
        with self.w.lock:
            self.w.memory["Device/SubDeviceList/ChestBoard/Button/Sensor/Value"] = \
                1.0 if down else 0.0
            self.w.note("chest", bool(down))
            return time.monotonic()

    @qi.bind(qi.String)
    def report(self):
        """The episodes and motion calls as JSON (not `stats`: every qi object has one)."""
        with self.w.lock:
            return json.dumps(self.w.stats())


def parser():
    p = module_parser("standin", __doc__)
    a = p.add_argument
    a("--listen", default="tcp://127.0.0.1:9559", help="where to listen (loopback)")
    a("--fmu", required=True, help="NaoPlant.fmu")
    a("--seed", type=int, default=1, help="the plant's seed")
    a("--speed", type=float, default=1.0, help="plant periods per 0.2 s of the wall clock")
    a("--ball-radius", type=float, default=0.05, help="m")
    a("--max-range", type=float, default=5.0, help="farthest ball the camera detects, m")
    a("--reset-delay", type=int, default=6,
      help="periods an ended episode stays as it ended before the next is placed")
    a("--odom-start", type=triple, default=(0.3, -0.2, 0.4), metavar="X,Y,TH",
      help="the odometry at boot, x m, y m, theta rad")
    a("--stats", default=None, help="write the episodes and motion calls as JSON on exit")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if not (math.isfinite(args.speed) and args.speed > 0):
        parser().error("--speed must be positive")
    world = World(args)
    session = qi.Session()
    session.listenStandalone(args.listen)
    for name, cls in (("ALMotion", ALMotion), ("ALMemory", ALMemory),
                      ("ALRobotPosture", ALRobotPosture),
                      ("ALRedBallDetection", ALRedBallDetection),
                      ("NaodrlStandIn", NaodrlStandIn)):
        session.registerService(name, cls(world))
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    period = 0.2 / args.speed
    log(f"listening on {args.listen}, plant seed {args.seed}, a period every {period:.3f} s")
    nxt = time.monotonic() + period
    while not stop.is_set():
        stop.wait(max(0.0, nxt - time.monotonic()))
        nxt += period
        with world.lock:
            world.step()
    with world.lock:
        st = world.stats()
    if args.stats:
        with open(args.stats, "w") as f:
            json.dump(st, f)
    log(f"stopped: {st['episodes']} episodes, {st['goals']} goals, {st['steps']} steps")
    session.close()
    world.plant.close()
    return 0


if __name__ == "__main__":
    exit_without_finalising(main())
