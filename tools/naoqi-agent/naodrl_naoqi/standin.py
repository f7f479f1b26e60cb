"""A NAOqi stand-in for tests: a robot emulator at the NAOqi level, on loopback, through
the same libqi as the agent (`qi.Session().listenStandalone`).

It registers ALMotion, ALMemory, ALRobotPosture, ALAutonomousLife, ALVideoDevice and
ALRedBallDetection
with the methods the agent calls, as strict as NAOqi's documentation (standin_world.py says
what each follows): unknown ALMemory keys raise "Data not found", events come through
`ALMemory.subscriber(key).signal`, moveToward without a config walks the Default gait, and
arguments are type-checked here, because libqi-python 3.1.5 does not enforce `qi.bind`'s
types (a Python service would otherwise accept calls the real one refuses).

Every period (0.2 s divided by `--speed`, a sped-up clock: the plant still steps 0.2 s of
its time) the walk is executed by NaoPlant.fmu (plant.py). The odometry starts at an
arbitrary pose and does not see the robot being carried: `--reset-delay` periods after an
episode ends the plant places robot and ball anew (the operator's reset) and, unless
`--start-key never`, `NaoDrl/StartPose` says where ([n, x mm, y mm, theta deg]). Tests cause
falls and button presses through a separate `NaodrlStandIn` service the agent never calls;
it also reports every call, event and executed speed.
"""

import json
import math
import signal
import sys
import threading
import time

import qi

from . import head
from .cli import exit_without_finalising, module_parser, triple
from .standin_world import LIFE_STATES, MOVE_CONFIGS, PARAMS, World, gait

FRAME_ROBOT = 2
CAMERAS = ("CameraTop", "CameraBottom")


def log(msg):
    print(f"naodrl-naoqi-standin: {msg}", file=sys.stderr, flush=True)


def number(name, v):
    """A finite number, as the real service's float parameter demands."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise TypeError(f"{name} must be a finite float, got {v!r}")
    return float(v)


def flag(name, v):
    if not isinstance(v, bool):
        raise TypeError(f"{name} must be a bool, got {v!r}")
    return v


def text(name, v):
    if not isinstance(v, str):
        raise TypeError(f"{name} must be a string, got {v!r}")
    return v


class Service:
    """What every registered service holds: the world, whose lock each call takes."""

    def __init__(self, w):
        self.w = w

    def enter(self, what):
        self.w.lock.acquire()
        try:
            self.w.called(what)
        except BaseException:
            self.w.lock.release()
            raise


class Locked:
    """`with Locked(service, "ALMotion.x"):` the world's lock, the call counted."""

    def __init__(self, service, what):
        self.s, self.what = service, what

    def __enter__(self):
        self.s.enter(self.what)
        return self.s.w

    def __exit__(self, *exc):
        self.s.w.lock.release()
        return False


class ALMotion(Service):
    def _move(self, x, y, theta, config):
        v = tuple(number("moveToward", c) for c in (x, y, theta))
        if not all(-1.0 <= c <= 1.0 for c in v):
            raise RuntimeError(f"ALMotion.moveToward: arguments must be in [-1, 1], got {v}")
        with Locked(self, "ALMotion.moveToward") as w:
            eff = gait(config)
            # The 4th argument noted: how long after the last period's step it came, s.
            w.note("moveToward", *v, time.monotonic() - w.last_step, config is not None)
            if w.awake and not w.fall_stage:
                w.cmd, w.gait = v, eff

    @qi.bind(qi.Void, [qi.Float, qi.Float, qi.Float], methodName="moveToward")
    def move_toward_default(self, x, y, theta):
        self._move(x, y, theta, None)

    @qi.bind(qi.Void, [qi.Float, qi.Float, qi.Float, qi.Dynamic], methodName="moveToward")
    def move_toward_config(self, x, y, theta, config):
        self._move(x, y, theta, config)

    @qi.bind(qi.Void)
    def stopMove(self):
        with Locked(self, "ALMotion.stopMove") as w:
            w.note("stopMove")
            w.cmd = (0.0, 0.0, 0.0)

    @qi.bind(qi.Void)
    def wakeUp(self):
        with Locked(self, "ALMotion.wakeUp") as w:
            w.note("wakeUp")
            w.awake = True

    @qi.bind(qi.Void)
    def rest(self):
        with Locked(self, "ALMotion.rest") as w:
            w.note("rest")
            w.awake = False
            w.cmd = (0.0, 0.0, 0.0)
            if not w.fall_stage:
                w.family = "Crouching"

    @qi.bind(qi.Bool)
    def robotIsWakeUp(self):
        with Locked(self, "ALMotion.robotIsWakeUp") as w:
            return w.awake

    @qi.bind(qi.Dynamic, [qi.String])
    def getMoveConfig(self, which):
        if which not in MOVE_CONFIGS:
            raise RuntimeError(f"ALMotion.getMoveConfig: unknown config {which!r}")
        with Locked(self, "ALMotion.getMoveConfig"):
            return [[k, v] for k, v in zip(PARAMS, MOVE_CONFIGS[which])]

    @qi.bind(qi.List(qi.Float), [qi.Bool])
    def getRobotPosition(self, use_sensors):
        flag("useSensors", use_sensors)
        with Locked(self, "ALMotion.getRobotPosition") as w:
            return list(w.odom())

    @qi.bind(qi.List(qi.Float))
    def getRobotVelocity(self):
        with Locked(self, "ALMotion.getRobotVelocity") as w:
            return list(w.vel)

    @qi.bind(qi.List(qi.Float), [qi.String, qi.Int32, qi.Bool])
    def getPosition(self, name, frame, use_sensors):
        text("name", name)
        flag("useSensorValues", use_sensors)
        if name not in CAMERAS or frame != FRAME_ROBOT:
            raise RuntimeError(f"ALMotion.getPosition: the stand-in knows {CAMERAS} in "
                               f"FRAME_ROBOT ({FRAME_ROBOT}), got {name!r}, {frame!r}")
        with Locked(self, "ALMotion.getPosition") as w:
            return w.camera(CAMERAS.index(name))

    @qi.bind(qi.List(qi.Float), [qi.Dynamic, qi.Bool])
    def getAngles(self, names, use_sensors):
        flag("useSensors", use_sensors)
        if names != ["HeadYaw", "HeadPitch"]:
            raise RuntimeError(f"ALMotion.getAngles: the stand-in has the head only, {names!r}")
        with Locked(self, "ALMotion.getAngles") as w:
            return list(w.head)

    @qi.bind(qi.Void, [qi.Dynamic, qi.Dynamic, qi.Float])
    def setAngles(self, names, angles, fraction):
        if names != ["HeadYaw", "HeadPitch"] or not isinstance(angles, list) \
                or len(angles) != 2:
            raise RuntimeError(f"ALMotion.setAngles: head joints only, got {names!r}, {angles!r}")
        yaw, pitch = (number("angle", a) for a in angles)
        fraction = number("fractionMaxSpeed", fraction)
        if not 0.0 < fraction <= 1.0:
            raise RuntimeError(f"ALMotion.setAngles: fractionMaxSpeed {fraction} not in (0, 1]")
        with Locked(self, "ALMotion.setAngles") as w:
            w.set_head(yaw, pitch, fraction)


class Subscriber:
    """What ALMemory.subscriber returns: an object whose `signal` fires with each event."""

    def __init__(self):
        self.signal = qi.Signal("(m)")


class ALMemory(Service):
    @qi.bind(qi.Dynamic, [qi.String])
    def getData(self, key):
        text("key", key)
        with Locked(self, "ALMemory.getData") as w:
            if key not in w.memory:
                raise RuntimeError(f"ALMemory::getData: Data not found: {key!r}")
            return w.memory[key]

    @qi.bind(qi.Dynamic, [qi.List(qi.String)])
    def getListData(self, keys):
        with Locked(self, "ALMemory.getListData") as w:
            for k in keys:
                if k not in w.memory:
                    raise RuntimeError(f"ALMemory::getListData: Data not found: {k!r}")
            return [w.memory[k] for k in keys]

    @qi.bind(qi.Void, [qi.String, qi.Dynamic])
    def insertData(self, key, value):
        text("key", key)
        with Locked(self, "ALMemory.insertData") as w:
            w.memory[key] = value

    @qi.bind(qi.Void, [qi.String, qi.Dynamic])
    def raiseEvent(self, key, value):
        text("key", key)
        with Locked(self, "ALMemory.raiseEvent") as w:
            w.raise_event(key, value)

    @qi.bind(qi.Object, [qi.String])
    def subscriber(self, key):
        text("key", key)
        with Locked(self, "ALMemory.subscriber") as w:
            sub = Subscriber()
            w.subscribers.setdefault(key, []).append(sub)
            return sub


class ALRobotPosture(Service):
    @qi.bind(qi.Bool, [qi.String, qi.Float])
    def goToPosture(self, name, speed):
        text("postureName", name)
        number("maxSpeedFraction", speed)
        with Locked(self, "ALRobotPosture.goToPosture") as w:
            w.note("goToPosture", name)
            if name != "StandInit" or not w.awake:
                return False
            w.stand_up()
            return True

    @qi.bind(qi.String)
    def getPostureFamily(self):
        with Locked(self, "ALRobotPosture.getPostureFamily") as w:
            return w.family


class ALAutonomousLife(Service):
    @qi.bind(qi.String)
    def getState(self):
        with Locked(self, "ALAutonomousLife.getState") as w:
            return w.life

    @qi.bind(qi.Void, [qi.String])
    def setState(self, state):
        text("state", state)
        if state not in LIFE_STATES or state == "interactive":
            raise RuntimeError(f"ALAutonomousLife.setState: cannot set {state!r} by hand")
        with Locked(self, "ALAutonomousLife.setState") as w:
            w.note("setLifeState", state)
            w.life = state


class ALVideoDevice(Service):
    @qi.bind(qi.Bool, [qi.Int32])
    def setActiveCamera(self, cid):
        if isinstance(cid, bool) or cid not in (0, 1):
            raise RuntimeError(f"ALVideoDevice.setActiveCamera: no camera {cid!r}")
        with Locked(self, "ALVideoDevice.setActiveCamera") as w:
            w.note("setActiveCamera", cid)
            w.active_camera = cid
            return True

    @qi.bind(qi.Int32)
    def getActiveCamera(self):
        with Locked(self, "ALVideoDevice.getActiveCamera") as w:
            return w.active_camera


class ALRedBallDetection(Service):
    @qi.bind(qi.Void, [qi.String, qi.Int32, qi.Float])
    def subscribe(self, name, period, precision):
        text("name", name)
        with Locked(self, "ALRedBallDetection.subscribe") as w:
            w.redball.add(name)

    @qi.bind(qi.Void, [qi.String])
    def unsubscribe(self, name):
        with Locked(self, "ALRedBallDetection.unsubscribe") as w:
            w.redball.discard(name)


class NaodrlStandIn(Service):
    """The test's handle: what happens to the robot from outside, and what it saw. Its
    calls are not counted among the robot's."""

    @qi.bind(qi.Float, [qi.Bool])
    def fall(self, quiet):
        """A fall; `quiet`: without the fall manager's events (only the posture shows it)."""
        with self.w.lock:
            self.w.fall(bool(quiet))
            return time.monotonic()

    @qi.bind(qi.Float, [qi.String, qi.Bool])
    def touch(self, event, down):
        """A head tactile sensor or a foot bumper: its ALMemory event, 1.0 or 0.0."""
        with self.w.lock:
            self.w.note("touch", event, bool(down))
            self.w.raise_event(event, 1.0 if down else 0.0)
            return time.monotonic()

    @qi.bind(qi.Float, [qi.Bool])
    def press_chest(self, down):
        with self.w.lock:
            now = time.monotonic()
            self.w.press_chest(bool(down), now)
            return now

    @qi.bind(qi.String)
    def report(self):
        """The episodes, calls and events as JSON (not `stats`: every qi object has one)."""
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
    a("--start-key", choices=("always", "never"), default="always",
      help="always: NaoDrl/StartPose written at boot and at each placement; never: no one "
           "writes it (a robot as it comes)")
    a("--stats", default=None, help="write the episodes and motion calls as JSON on exit")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if not (math.isfinite(args.speed) and args.speed > 0):
        parser().error("--speed must be positive")
    world = World(args, threading.Lock())
    session = qi.Session()
    session.listenStandalone(args.listen)
    for name, cls in (("ALMotion", ALMotion), ("ALMemory", ALMemory),
                      ("ALRobotPosture", ALRobotPosture),
                      ("ALAutonomousLife", ALAutonomousLife),
                      ("ALVideoDevice", ALVideoDevice),
                      ("ALRedBallDetection", ALRedBallDetection),
                      ("NaodrlStandIn", NaodrlStandIn)):
        session.registerService(name, cls(world))
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    period = 0.2 / args.speed
    log(f"listening on {args.listen}, plant seed {args.seed}, a period every {period:.3f} s, "
        f"head limits +-{head.HEAD_YAW_MAX:.4f} rad yaw")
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
