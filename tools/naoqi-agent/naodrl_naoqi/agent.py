"""The NAOqi agent: `naodrl robot`'s other end on a real NAO.

One loop, polling every `--poll` s (10 ms), owns every NAOqi call:
- commands from zenoh go through the gate (`gate.py`, the link's rules); a live command
  is sent as `ALMotion.moveToward` normalised by the robot's maxima (`speeds.py`) each time
  it changes; no live command (expired, timed out after `--timeout`, none yet), the bridge's
  token gone, a fall or a chest-button press -> `stopMove()` at the next poll;
- every control period (`--period`, 0.2 s; the step waits for a fresh ball detection up to
  half a period more, so that the command answers the newest image) it reads odometry and the
  ball and publishes `robot_state_t`;
- NAOqi lost -> the walk is considered stopped, nothing is published (the bridge's watchdog
  sees the silence), and the agent reconnects with doubling back-off (`--reconnect-max`),
  saying so on stderr; the next episode starts afresh after it;
- SIGINT/SIGTERM -> stopMove and rest(), then exit 0.
"""

import json
import math
import queue
import random
import signal
import sys
import time
from pathlib import Path

from . import geometry, naoqi, speeds
from .cli import exit_without_finalising, parser
from .gate import CommandGate
from .link import Link, open_session, robot_state_t, walk_command_t

WHO = "naodrl-naoqi-agent"
INT32_MAX = 2**31 - 1


def log(msg):
    print(f"{WHO}: {msg}", file=sys.stderr, flush=True)


def mono_us():
    return time.monotonic_ns() // 1000


class Agent:
    """The loop's state; `run()` until a signal or `--duration`."""

    def __init__(self, args, link):
        self.a = args
        self.link = link
        self.gate = CommandGate(args.timeout)
        self.session = 0
        while self.session == 0:
            self.session = random.getrandbits(63) * random.choice((1, -1))
        self.seq = 0
        self.episode = 0
        self.sent_in_episode = 0
        self.robot = None
        self.next_connect = 0.0
        self.backoff = 0.1
        self.vmax = None
        self.moving = None  # last moveToward (x, y, theta), None when stopped
        self.halt = None  # None, "fallen" or "chest"
        self.start = None  # (n or None, field pose mm/rad)
        self.odom0 = None
        self.ball = None  # (x, y mm field, receipt us)
        self.ball_stamp = None
        self.fresh_ball = False
        self.next_step = 0
        self.prev_fall = None
        self.prev_chest = 0.0
        self.bridge_up = False
        self.bridges = 0
        self.stop_flag = False
        self.due = False
        self.c = {k: 0 for k in ("states", "move_toward", "stop_move", "naoqi_connects",
                                 "naoqi_lost", "falls", "chest_presses", "episodes_ended",
                                 "bridge_gone", "ball_msgs_bad", "cmd_malformed")}

    # ------------------------------------------------------------ NAOqi connection
    def connect(self):
        now = time.monotonic()
        if now < self.next_connect:
            return
        try:
            r = naoqi.Robot(self.a.url)
            r.wake_and_stand(self.a.posture_speed)
            if self.a.max_speed:
                self.vmax = self.a.max_speed
            else:
                self.vmax = speeds.max_speeds(r.move_config_max(), self.a.step_period)
            if self.a.ball_source == "naoqi":
                r.start_ball_detection(WHO)
            self.robot = r
        except (naoqi.NaoqiLost, ValueError) as e:
            self.next_connect = now + self.backoff
            log(f"NAOqi at {self.a.url} not reached ({e}); retrying in {self.backoff:.1f} s")
            self.backoff = min(self.backoff * 2, self.a.reconnect_max)
            return
        self.c["naoqi_connects"] += 1
        self.backoff = 0.1
        self.moving = None
        self.halt = None
        self.prev_fall = None
        self.ball = None
        self.ball_stamp = None
        log(f"NAOqi up at {self.a.url}: awake, StandInit; moveToward 1.0 = "
            f"{self.vmax[0]:.0f} mm/s, {self.vmax[1]:.0f} mm/s, {self.vmax[2]:.0f} deg/s")
        try:
            # NAOqi may go again between the handshake and the first poll: reconnect, as
            # anywhere else, rather than let the loss escape the loop.
            self.new_episode(self.robot.poll().get(naoqi.START_KEY),
                             ended=self.sent_in_episode > 0)
        except naoqi.NaoqiLost as e:
            self.lost(e)

    def lost(self, e):
        self.c["naoqi_lost"] += 1
        log(f"NAOqi lost ({e}); the walk is stopped for us, reconnecting")
        if self.robot:
            self.robot.close()
        self.robot = None
        self.moving = None
        self.next_connect = time.monotonic() + self.backoff

    # ------------------------------------------------------------ walking
    def stop_walk(self, why):
        if self.moving is not None:
            self.robot.stop_move()
            self.c["stop_move"] += 1
            self.moving = None
            log(f"stopMove ({why})")

    def apply(self, now):
        v = self.gate.velocity(now)
        if v is None or self.halt or not self.bridge_up:
            why = ("halted: " + self.halt) if self.halt else (
                "bridge gone" if not self.bridge_up else self.gate.state(now))
            self.stop_walk(why)
            return
        x = speeds.normalise(v, self.vmax)
        if x != self.moving:
            self.robot.move_toward(*x)
            self.c["move_toward"] += 1
            self.moving = x

    # ------------------------------------------------------------ episodes
    def new_episode(self, start_value, ended):
        """The robot stands where an episode starts: re-zero the odometry there. If the
        episode under way had states, a done state closes it first."""
        if ended:
            self.publish(done=True)
            self.episode += 1
            self.c["episodes_ended"] += 1
        self.sent_in_episode = 0
        parsed = naoqi.parse_start(start_value) if start_value is not None else None
        if parsed:
            self.start = parsed
        else:
            x, y, th = self.a.start_pose
            self.start = (None, (x, y, math.radians(th)))
        self.odom0 = self.robot.odometry()
        self.gate.forget_command()
        self.ball = None

    def halt_episode(self, halt, counter, why):
        """A fall or a chest press: stop where the robot stands and close the episode with a
        done state; nothing walks until `halt` is cleared."""
        self.c[counter] += 1
        self.halt = halt
        self.stop_walk(why)
        self.publish(done=True)
        self.episode += 1
        self.c["episodes_ended"] += 1
        self.sent_in_episode = 0

    def pose(self):
        """The robot's field pose (mm, mm, rad) from odometry since the episode's start."""
        o = self.robot.odometry()
        mm = lambda p: (1000.0 * p[0], 1000.0 * p[1], p[2])  # noqa: E731
        return geometry.field_pose(self.start[1], mm(self.odom0), mm(o))

    # ------------------------------------------------------------ sensing
    def poll_naoqi(self, now):
        v = self.robot.poll()
        fall = v.get(naoqi.FALL_KEY)
        fallen = bool(fall) and fall != self.prev_fall and self.prev_fall is not None
        self.prev_fall = fall
        if fallen and self.halt != "fallen":
            self.halt_episode("fallen", "falls", "robotHasFallen")
        try:
            chest = float(v.get(naoqi.CHEST_KEY) or 0.0)
        except (TypeError, ValueError):
            chest = 0.0
        if chest > 0.5 >= self.prev_chest and self.halt is None:
            self.halt_episode("chest", "chest_presses", "chest button")
        if self.halt == "chest" and chest <= 0.5:
            self.halt = None
            self.new_episode(v.get(naoqi.START_KEY), ended=False)
        self.prev_chest = chest
        if self.halt == "fallen":
            self.recover()
            return
        sv = v.get(naoqi.START_KEY)
        sp = naoqi.parse_start(sv) if sv is not None else None
        if sp and self.start and sp[0] != self.start[0]:
            self.stop_walk("a new episode was placed")
            self.new_episode(sv, ended=self.sent_in_episode > 0)
        if self.a.ball_source == "naoqi":
            ball = naoqi.parse_ball(v.get(naoqi.BALL_KEY))
            if ball and ball[0] != self.ball_stamp:
                self.ball_stamp = ball[0]
                rel = geometry.ball_on_ground(ball[1], ball[2], ball[3], self.a.ball_radius)
                if rel is not None:
                    self.see_ball((1000.0 * rel[0], 1000.0 * rel[1]), "robot", now)

    def see_ball(self, p, frame, now):
        pose = self.pose()
        self.ball = (geometry.transform_point(pose, p) if frame == "robot" else p, now)
        self.fresh_ball = True

    def recover(self):
        """After a fall: get up (goToPosture from lying is NAO's stand-up), then a new
        episode from the start pose."""
        self.robot.wake_and_stand(self.a.posture_speed)
        if self.robot.posture_family() == "Standing":
            log("standing again after the fall")
            self.halt = None
            self.prev_fall = self.robot.poll().get(naoqi.FALL_KEY)
            self.new_episode(self.robot.poll().get(naoqi.START_KEY), ended=False)

    def on_ball_msg(self, payload, now):
        try:
            m = json.loads(payload)
            x, y = float(m["x"]), float(m["y"])
            frame = m.get("frame", "robot")
            if frame not in ("robot", "field") or not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(frame)
        except (ValueError, KeyError, TypeError):
            self.c["ball_msgs_bad"] += 1
            return
        if self.robot is not None and self.halt is None:
            self.see_ball((x, y), frame, now)

    # ------------------------------------------------------------ the state
    def publish(self, done=False):
        if self.robot is None:
            return
        now = mono_us()
        pose = self.pose()
        seen = self.ball is not None and now - self.ball[1] <= self.a.ball_max_age * 1e6
        rho = gamma = phi = psi = 0.0
        age = 0
        if seen:
            rho, gamma, phi, psi = geometry.observation(pose, self.ball[0], self.a.target)
            age = min(now - self.ball[1], INT32_MAX)
        vel = self.robot.velocity()
        self.seq += 1
        m = robot_state_t()
        m.utime = time.time_ns() // 1000
        m.seq, m.session, m.age_us = self.seq, self.session, int(age)
        m.robot_id = self.a.robot
        m.rho, m.gamma, m.phi, m.psi, m.ball_seen = rho, gamma, phi, psi, bool(seen)
        m.odometry = [pose[0], pose[1], geometry.wrap_deg(math.degrees(pose[2]))]
        m.velocity = [1000.0 * vel[0], 1000.0 * vel[1], math.degrees(vel[2])]
        m.episode, m.done = self.episode, bool(done)
        # The task's reward is the bridge's business (README "On a real NAO").
        m.reward = [0.0, 0.0, 0.0]
        self.link.publish(m)
        self.c["states"] += 1
        self.sent_in_episode += 1

    # ------------------------------------------------------------ the loop
    def handle(self, item):
        kind, payload, rx = item
        if kind == "cmd":
            try:
                cmd = walk_command_t.decode(payload)
            except Exception:  # noqa: BLE001  (lcm-gen raises ValueError, struct.error)
                self.gate.on_malformed()
                self.c["cmd_malformed"] += 1
                return
            self.gate.on_command(cmd, rx)
        elif kind == "bridge_up":
            # Tokens are counted: a restarted bridge's token may come before its old
            # self's goes away (a hung bridge's leaves only with its lease).
            self.bridges += 1
            self.bridge_up = True
            self.gate.on_bridge_appeared()
        elif kind == "bridge_gone":
            self.bridges = max(0, self.bridges - 1)
            self.bridge_up = self.bridges > 0
            self.c["bridge_gone"] += 1
            log("a bridge's token went away" + ("" if self.bridge_up else "; none is left"))
        elif kind == "ball":
            self.on_ball_msg(payload, rx)

    def drain(self):
        while True:
            try:
                item = self.link.inbox.get_nowait()
            except queue.Empty:
                return
            self.handle(item)

    def wait(self, until):
        """Sleeps until monotonic `until`, but a command (or any link event) that comes
        meanwhile is acted on at once: the walk answers the bridge within a qi call, not a
        poll period, later."""
        while True:
            left = until - time.monotonic()
            if left <= 0.0:
                return
            try:
                item = self.link.inbox.get(timeout=left)
            except queue.Empty:
                return
            self.handle(item)
            self.drain()
            if self.robot is not None:
                try:
                    self.apply(mono_us())
                except naoqi.NaoqiLost as e:
                    self.lost(e)

    def tick(self):
        self.drain()
        if self.robot is None:
            self.connect()
            return
        try:
            now = mono_us()
            self.poll_naoqi(now)
            self.apply(now)
            if self.halt is None:
                self.control_step(now)
        except naoqi.NaoqiLost as e:
            self.lost(e)

    def control_step(self, now):
        """One state per period on a fixed schedule (`next_step` += period), each sent at
        the first fresh ball image within half a period of its slot (or at the slot's end
        without one): the state carries the newest image, the schedule keeps the period."""
        period = int(self.a.period * 1e6)
        if self.next_step == 0 or now > self.next_step + 2 * period:
            self.next_step = now
        opened = now >= self.next_step - period // 2
        if opened and (self.fresh_ball or now >= self.next_step + period // 2):
            self.next_step += period
            self.fresh_ball = False
            self.publish()
        else:
            # The slot is open, waiting for the next image: look again soon.
            self.due = opened

    def run(self, duration):
        end = None if duration is None else time.monotonic() + duration
        while not self.stop_flag and (end is None or time.monotonic() < end):
            t0 = time.monotonic()
            self.due = False
            self.tick()
            self.wait(t0 + (self.a.poll / 5 if self.due else self.a.poll))

    def shutdown(self):
        """stopMove and rest(), whatever state NAOqi is in: errors are logged, not raised."""
        if self.robot is None:
            return
        for what, fn in (("stopMove", self.robot.stop_move),
                         ("unsubscribe", lambda: self.robot.stop_ball_detection(WHO)),
                         ("rest", None if self.a.no_rest else self.robot.rest)):
            if fn is None:
                continue
            try:
                fn()
            except naoqi.NaoqiLost as e:
                log(f"{what} at exit failed: {e}")
        self.robot.close()

    def stats(self):
        return {"robot": self.a.robot, "session": self.session, "episode": self.episode,
                "seq": self.seq, "counters": self.c, "gate": self.gate.stats}


def main(argv=None):
    args = parser().parse_args(argv)
    if args.ball_source == "zenoh" and not args.ball_key:
        parser().error("--ball-source zenoh needs --ball-key")
    try:
        session = open_session(args.endpoint, args.zenoh_config)
        link = Link(session, args.robot, args.ball_key if args.ball_source == "zenoh" else None)
    except Exception as e:  # noqa: BLE001  (a bad id is ValueError, zenoh's are ZError)
        log(f"cannot open the zenoh link: {e}")
        return 2
    agent = Agent(args, link)

    def on_signal(signum, _frame):
        agent.stop_flag = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    log(f"robot {args.robot}: state on {link.keys['state']}, commands on {link.keys['cmd']}, "
        f"NAOqi at {args.url}")
    try:
        agent.run(args.duration)
    finally:
        agent.shutdown()
        if args.stats:
            Path(args.stats).write_text(json.dumps(agent.stats(), indent=1) + "\n")
        link.close()
        session.close()
        log("stopped: " + json.dumps(agent.c))
    return 0


if __name__ == "__main__":
    exit_without_finalising(main())
