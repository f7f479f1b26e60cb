"""The zenoh side of naodrl from outside: LCM interop with lcm-gen's Python classes, an
eclipse-zenoh session talking to `naodrl robot` and `naodrl robot-sim`, the ROS 2 Twist
payload, `naodrl record` logs read by lcm.EventLog, and the loop under loss, jitter and kills.

Every test runs on its own loopback port (the Python session listens there first, so the
naodrl processes connect to it as clients and it hears everything), and kills what it
started in a finally block.
"""

import glob
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("NAODRL_BIN", str(ROOT / "target" / "release" / "naodrl"))
LCM_GEN = str(Path(sys.executable).parent / "lcm-gen")

zenoh = pytest.importorskip("zenoh")
lcm = pytest.importorskip("lcm")


# ---------------------------------------------------------------- helpers


@pytest.fixture(scope="module")
def naodrl_types(tmp_path_factory):
    """The lcm-gen Python classes of controller/link/lcm/*.lcm, as a module namespace."""
    out = tmp_path_factory.mktemp("lcmgen")
    files = sorted(glob.glob(str(ROOT / "controller" / "link" / "lcm" / "*.lcm")))
    assert len(files) == 4
    subprocess.run([LCM_GEN, "-p", "--ppath", str(out), *files], check=True)
    sys.path.insert(0, str(out))
    import naodrl  # noqa: E402  (generated just now)

    yield naodrl
    sys.path.remove(str(out))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening_session(port):
    """A Python peer listening on the test's private endpoint: the meeting point."""
    conf = {
        "mode": "peer",
        "listen": {"endpoints": [f"tcp/127.0.0.1:{port}"]},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }
    return zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))


class Inbox:
    """Collects (arrival time, payload bytes) of one key expression."""

    def __init__(self, session, key):
        self.items = []
        self.lock = threading.Lock()
        self.sub = session.declare_subscriber(key, self._on)

    def _on(self, sample):
        with self.lock:
            self.items.append((time.monotonic(), bytes(sample.payload.to_bytes())))

    def snapshot(self):
        with self.lock:
            return list(self.items)

    def wait_for(self, pred, timeout):
        """The first item (after those already seen) satisfying pred, or None."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for t, b in self.snapshot():
                if pred(t, b):
                    return t, b
            time.sleep(0.01)
        return None


def start(args, stderr_path):
    return subprocess.Popen(
        [BIN, *args], stdout=subprocess.PIPE, stderr=open(stderr_path, "wb")
    )


def stop(proc, sig=signal.SIGINT, timeout=10):
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def now_us():
    return time.time_ns() // 1000


def robot_state(types, seq, robot, rho, gamma, phi, psi, utime=None):
    m = types.robot_state_t()
    m.utime = now_us() if utime is None else utime
    m.seq = seq
    m.robot_id = robot
    m.rho, m.gamma, m.phi, m.psi = rho, gamma, phi, psi
    m.ball_seen = True
    m.odometry = [0.0, 0.0, 0.0]
    m.velocity = [0.0, 0.0, 0.0]
    m.episode = 0
    m.done = False
    m.reward = [0.0, 0.0, 0.0]
    return m


def snap(v, lo, hi, n):
    """drl's ActionSet: clip into [lo, hi], then the nearest of n evenly spaced values."""
    step = (hi - lo) / (n - 1)
    v = min(max(v, lo), hi)
    return lo + round((v - lo) / step) * step


def hq_source(rho, gamma, phi):
    """The kicking SrcHQ (Eq. 5 tuning), snapped to the kicking action sets."""
    if rho < 100.0:
        raw = (120.0, -0.9 * phi, -phi)
    else:
        raw = (120.0, -0.1 * phi, gamma)
    return (
        snap(raw[0], 0.0, 120.0, 16),
        snap(raw[1], -70.0, 70.0, 15),
        snap(raw[2], -30.0, 30.0, 17),
    )


def scratch(tmp_path):
    base = os.environ.get("NAODRL_SCRATCH")
    if base:
        d = Path(base) / "link" / tmp_path.name
        d.mkdir(parents=True, exist_ok=True)
        return d
    return tmp_path


# ---------------------------------------------------------------- LCM interop


SAMPLES = {
    "robot_state": {
        "utime": 1_700_000_000_123_456, "seq": 42, "robot_id": "nao1", "rho": 812.5,
        "gamma": -12.25, "phi": 33.0, "psi": 1500.0, "ball_seen": True,
        "odometry": [10.0, -20.0, 45.0], "velocity": [80.0, -5.5, 12.0], "episode": 7,
        "done": True, "reward": [-0.5, 0.25, 50.0],
    },
    "walk_command": {
        "utime": 1_700_000_000_223_456, "seq": 43, "vx": 120.0, "vy": -70.0,
        "vtheta": 0.1, "ttl_ms": 600,
    },
    "step_telemetry": {
        "utime": -5, "episode": 12, "step": 99, "scheme": "DRL-NeASh",
        "state": [1.0, 2.5, -3.0, 1e-300], "action": [120.0, 0.0, -30.0],
        "reward": [-1.0, -1.0, -1.0], "epsilon": 0.25, "beta": 0.125,
    },
    "episode_summary": {
        "utime": 9, "run": "r1", "scheme": "CRL", "run_index": -3, "episode": 1999,
        "steps": 77, "ret": -41.5, "end_cause": "goal", "goal": True, "speed_pct": 12.5,
        "fault_pct": 3.0, "fitness": 54.75, "epsilon": 0.01, "beta": 0.0,
    },
}

# lcm-gen's member names are the .lcm names; the array sizes n_* are members too.
SIZES = {"step_telemetry": {"n_state": "state", "n_action": "action", "n_reward": "reward"}}


def lcm_class(types, kind):
    return getattr(types, kind + "_t")


def fill(obj, kind, values):
    for name, v in values.items():
        setattr(obj, name, v)
    for n, arr in SIZES.get(kind, {}).items():
        setattr(obj, n, len(values[arr]))
    return obj


@pytest.mark.parametrize("kind", sorted(SAMPLES))
def test_python_decodes_what_rust_encoded(naodrl_types, kind):
    values = SAMPLES[kind]
    out = subprocess.run(
        [BIN, "msg", "encode", kind], input=json.dumps(values).encode(),
        capture_output=True, check=True,
    ).stdout
    cls = lcm_class(naodrl_types, kind)
    assert out[:8] == cls._get_packed_fingerprint()
    m = cls.decode(out)
    for name, v in values.items():
        got = getattr(m, name)
        assert (list(got) if isinstance(got, (list, tuple)) else got) == v, name
    # And lcm-gen's own encoding of the same values is byte-identical.
    assert fill(cls(), kind, values).encode() == out


@pytest.mark.parametrize("kind", sorted(SAMPLES))
def test_rust_decodes_what_python_encoded(naodrl_types, kind):
    values = dict(SAMPLES[kind])
    # Other values than the Rust side's sample, so that nothing is echoed by chance.
    for name, v in values.items():
        if isinstance(v, float):
            values[name] = v * -3.0 + 0.5
        elif isinstance(v, bool):
            values[name] = not v
        elif isinstance(v, int):
            values[name] = v + 1
        elif isinstance(v, str):
            values[name] = v + "-py"
        elif isinstance(v, list):
            values[name] = [x * 2.0 - 1.0 for x in v]
    data = fill(lcm_class(naodrl_types, kind)(), kind, values).encode()
    out = subprocess.run(
        [BIN, "msg", "decode", kind], input=data, capture_output=True, check=True
    ).stdout
    assert json.loads(out) == values
    # A corrupted fingerprint is refused.
    bad = bytes([data[0] ^ 1]) + data[1:]
    r = subprocess.run([BIN, "msg", "decode", kind], input=bad, capture_output=True)
    assert r.returncode != 0


# ---------------------------------------------------------------- the bridge over zenoh


def test_python_drives_the_bridge_and_hears_commands_twist_and_telemetry(
    naodrl_types, tmp_path
):
    """A Python robot publishes states; the bridge answers with the HQ source's commands
    (snapped and clamped), the same as CDR Twists, and telemetry; bad states are counted."""
    from rosbags.typesys import Stores, get_typestore

    T = naodrl_types
    port, d = free_port(), scratch(tmp_path)
    robot = f"py{port}"
    s = listening_session(port)
    cmds = Inbox(s, f"naodrl/{robot}/cmd/walk")
    twists = Inbox(s, f"ros/{robot}/cmd_vel")
    tele = Inbox(s, f"naodrl/{robot}/telemetry")
    token = s.liveliness().declare_token(f"naodrl/{robot}/alive/robot")
    stats = d / "bridge.json"
    p = start(
        ["robot", "--robot", robot, "--endpoint", f"tcp/127.0.0.1:{port}",
         "--ros2-twist", f"ros/{robot}/cmd_vel", "--telemetry-decimation", "1",
         "--stats", str(stats), "--duration", "60"],
        d / "bridge.err",
    )
    try:
        # Wait until the bridge's subscriber is live: resend the first state until answered.
        seq = 0
        first = None
        for _ in range(200):
            seq += 1
            s.put(f"naodrl/{robot}/state", robot_state(T, seq, robot, 500, 12, -30, 1500).encode())
            first = cmds.wait_for(lambda t, b: T.walk_command_t.decode(b).vx != 0.0, 0.05)
            if first:
                break
        assert first, "the bridge never answered"
        cases = [
            (500.0, 12.0, -30.0, 1500.0),   # far branch
            (50.0, 10.0, 20.0, 1500.0),     # near branch: vy = -18, vth = -20
            (80.0, 0.0, -120.0, 900.0),     # near, clipped: vy 108 -> 70, vth 120 -> 30
            (3000.0, -45.0, 170.0, 4000.0),  # far, clipped turn
        ]
        answers = []
        for rho, gamma, phi, psi in cases:
            seq += 1
            before = len(cmds.snapshot())
            s.put(f"naodrl/{robot}/state",
                  robot_state(T, seq, robot, rho, gamma, phi, psi).encode())
            got = cmds.wait_for(lambda t, b, n=before: len(cmds.snapshot()) > n, 5.0)
            assert got
            c = T.walk_command_t.decode(cmds.snapshot()[before][1])
            answers.append((c.vx, c.vy, c.vtheta))
            assert c.ttl_ms == 600
        assert answers == [hq_source(r, g, p_) for r, g, p_, _ in cases]
        assert answers[2] == (120.0, 70.0, 30.0)

        # Bad inputs: a duplicate, an older one, a NaN, an out-of-range, a late one, garbage.
        n_before = len(cmds.snapshot())
        s.put(f"naodrl/{robot}/state", robot_state(T, seq, robot, 500, 0, 0, 1500).encode())
        s.put(f"naodrl/{robot}/state", robot_state(T, seq - 2, robot, 500, 0, 0, 1500).encode())
        s.put(f"naodrl/{robot}/state",
              robot_state(T, seq + 1, robot, float("nan"), 0, 0, 1500).encode())
        s.put(f"naodrl/{robot}/state", robot_state(T, seq + 2, robot, 500, 400, 0, 1500).encode())
        s.put(f"naodrl/{robot}/state",
              robot_state(T, seq + 3, robot, 500, 0, 0, 1500, utime=now_us() - 5_000_000).encode())
        s.put(f"naodrl/{robot}/state", b"\x00\x01garbage")
        time.sleep(0.3)
        # No answer to any of them (the watchdog is 0.8 s away).
        assert len(cmds.snapshot()) == n_before

        # The Twists: one per command, in SI units, as ROS 2 decodes them.
        ts = get_typestore(Stores.ROS2_HUMBLE)
        tw = [ts.deserialize_cdr(b, "geometry_msgs/msg/Twist") for _, b in twists.snapshot()]
        want = [(vx / 1000.0, vy / 1000.0, math.radians(vth)) for vx, vy, vth in answers]
        got_tw = [(t.linear.x, t.linear.y, t.angular.z) for t in tw]
        assert all(
            any(all(abs(a - b) < 1e-12 for a, b in zip(w, g)) for g in got_tw) for w in want
        )
        assert all(t.linear.z == 0.0 and t.angular.x == 0.0 for t in tw)

        # Telemetry: every accepted step (decimation 1), decodable with lcm-gen's class.
        steps = [T.step_telemetry_t.decode(b) for _, b in tele.snapshot()]
        by_state = {tuple(m.state): m for m in steps}
        for (rho, gamma, phi, psi), a in zip(cases, answers):
            m = by_state[(rho, gamma, phi, psi)]
            assert tuple(m.action) == hq_source(rho, gamma, phi)
            assert m.scheme == "SrcHQ" and m.n_reward == 3
        # Presence: the bridge's liveliness token is visible.
        replies = list(s.liveliness().get(f"naodrl/{robot}/alive/bridge", timeout=5.0))
        assert [str(r.ok.key_expr) for r in replies] == [f"naodrl/{robot}/alive/bridge"]
        assert stop(p) == 0
        st = json.loads(stats.read_text())
        b = st["bridge"]
        assert (b["duplicates"], b["out_of_order"], b["invalid"], b["late"], b["malformed"]) == (
            1, 1, 2, 1, 1)
        assert b["clamped"] == 0  # the snapped actions lie inside the walk's limits
        assert st["robot_presence"]["appeared"] >= 1
        # The signal's last word is a zero command.
        last = T.walk_command_t.decode(cmds.snapshot()[-1][1])
        assert (last.vx, last.vy, last.vtheta) == (0.0, 0.0, 0.0)
    finally:
        stop(p, signal.SIGKILL)
        token.undeclare()
        s.close()


def test_killing_the_robot_makes_the_bridge_command_zero_within_its_watchdog(
    naodrl_types, tmp_path
):
    T = naodrl_types
    port, d = free_port(), scratch(tmp_path)
    robot = f"wd{port}"
    ep = f"tcp/127.0.0.1:{port}"
    s = listening_session(port)
    cmds = Inbox(s, f"naodrl/{robot}/cmd/walk")
    sim = start(["robot-sim", "--robot", robot, "--endpoint", ep, "--realtime",
                 "--duration", "60"], d / "sim.err")
    br = start(["robot", "--robot", robot, "--endpoint", ep, "--timeout", "0.6",
                "--duration", "60"], d / "bridge.err")
    try:
        assert cmds.wait_for(lambda t, b: T.walk_command_t.decode(b).vx > 0, 15), "no loop"
        time.sleep(0.5)
        sim.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        sim.wait()
        z = cmds.wait_for(
            lambda t, b: t > killed and T.walk_command_t.decode(b).vx == 0.0, 5.0)
        assert z, "no zero command after the robot died"
        # Watchdog 0.6 s after the last state (<= 0.2 s before the kill), 0.4 s of slack.
        assert z[0] - killed < 0.6 + 0.4, z[0] - killed
        # ... and it said so.
        time.sleep(0.2)
        assert "no fresh state for 0.6 s" in (d / "bridge.err").read_text()
    finally:
        stop(sim, signal.SIGKILL)
        stop(br, signal.SIGKILL)
        s.close()


def test_killing_the_bridge_stops_the_robot_within_its_timeout(naodrl_types, tmp_path):
    T = naodrl_types
    port, d = free_port(), scratch(tmp_path)
    robot = f"st{port}"
    ep = f"tcp/127.0.0.1:{port}"
    s = listening_session(port)
    states = Inbox(s, f"naodrl/{robot}/state")
    stats = d / "sim.json"
    sim = start(["robot-sim", "--robot", robot, "--endpoint", ep, "--realtime",
                 "--timeout", "0.5", "--duration", "60", "--stats", str(stats)], d / "sim.err")
    br = start(["robot", "--robot", robot, "--endpoint", ep, "--duration", "60"],
               d / "bridge.err")
    try:
        walking = states.wait_for(
            lambda t, b: T.robot_state_t.decode(b).velocity[0] > 50.0, 15)
        assert walking, "the robot never walked"
        br.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        br.wait()
        # Gate timeout 0.5 s, then the walk decelerates by at most its rate limit (40 mm/s
        # per 0.2 s period: 3 periods from 120 mm/s), plus a period of phase and slack.
        still = states.wait_for(
            lambda t, b: t > killed
            and list(T.robot_state_t.decode(b).velocity) == [0.0, 0.0, 0.0],
            5.0,
        )
        assert still, "the robot kept walking"
        assert still[0] - killed < 0.5 + 0.6 + 0.2 + 0.5, still[0] - killed
        # Odometry stops changing from then on.
        time.sleep(0.6)
        later = [T.robot_state_t.decode(b) for t, b in states.snapshot() if t > still[0]]
        assert len(later) >= 2
        assert all(list(m.odometry) == list(later[0].odometry) for m in later)
        assert stop(sim) == 0
        st = json.loads(stats.read_text())
        assert st["timeouts"] >= 3 and st["expired_applied"] == 0
        assert st["bridge_presence"]["appeared"] >= 1
    finally:
        stop(sim, signal.SIGKILL)
        stop(br, signal.SIGKILL)
        s.close()


def test_the_loop_runs_under_loss_and_jitter_and_never_applies_an_expired_command(tmp_path):
    port, d = free_port(), scratch(tmp_path)
    robot = f"lj{port}"
    ep = f"tcp/127.0.0.1:{port}"
    stats = d / "sim.json"
    s = listening_session(port)
    sim = start(["robot-sim", "--robot", robot, "--endpoint", ep, "--loss", "0.2",
                 "--jitter", "0.05", "--duplicate", "0.05", "--reorder", "0.05",
                 "--timeout", "0.2", "--episodes", "2", "--duration", "40",
                 "--stats", str(stats)], d / "sim.err")
    bstats = d / "bridge.json"
    br = start(["robot", "--robot", robot, "--endpoint", ep, "--duration", "60",
                "--stats", str(bstats)], d / "bridge.err")
    try:
        sim.wait(timeout=45)
        assert sim.returncode == 0
        assert stop(br) == 0
        st = json.loads(stats.read_text())
        assert st["stop"] == "done" and st["episodes"] == 2, st
        assert st["expired_applied"] == 0
        assert st["applied_commands"] > 0 and st["timeouts"] > 0
        lost = st["impair_commands"]["lost"] + st["impair_states"]["lost"]
        sent = st["impair_commands"]["pushed"] + st["impair_states"]["pushed"]
        assert 0.1 < lost / sent < 0.3, (lost, sent)
        b = json.loads(bstats.read_text())["bridge"]
        assert b["duplicates"] + b["out_of_order"] > 0
    finally:
        stop(sim, signal.SIGKILL)
        stop(br, signal.SIGKILL)
        s.close()


# ---------------------------------------------------------------- the recorder


def test_record_writes_an_lcm_log_that_lcm_eventlog_reads(naodrl_types, tmp_path):
    T = naodrl_types
    port, d = free_port(), scratch(tmp_path)
    robot = f"rec{port}"
    ep = f"tcp/127.0.0.1:{port}"
    log = d / "run.lcmlog"
    env = dict(os.environ, NAODRL_ZENOH_ENDPOINT=ep)
    rec = subprocess.Popen([BIN, "record", "--out", str(log), "--duration", "30"],
                           stdout=subprocess.PIPE, stderr=open(d / "rec.err", "wb"), env=env)
    sim = br = None
    try:
        time.sleep(1.0)  # the recorder listens first: it is the meeting point
        sim = start(["robot-sim", "--robot", robot, "--endpoint", ep, "--episodes", "2",
                     "--duration", "25"], d / "sim.err")
        br = start(["robot", "--robot", robot, "--endpoint", ep, "--duration", "25",
                    "--telemetry-decimation", "5"], d / "bridge.err")
        sim.wait(timeout=30)
        time.sleep(0.3)
        assert stop(rec) == 0
        n = int(rec.stdout.read().decode().split()[-1])
        events = list(lcm.EventLog(str(log), "r"))
        assert len(events) == n > 20
        channels = {e.channel for e in events}
        assert {f"naodrl/{robot}/state", f"naodrl/{robot}/cmd/walk",
                f"naodrl/{robot}/telemetry"} <= channels
        decoders = {"state": T.robot_state_t, "walk": T.walk_command_t,
                    "telemetry": T.step_telemetry_t}
        for e in events:
            kind = e.channel.rsplit("/", 1)[-1]
            if kind in decoders:
                m = decoders[kind].decode(e.data)
                if kind == "state":
                    assert m.robot_id == robot
        times = [e.timestamp for e in events]
        assert times == sorted(times)
    finally:
        for p in (sim, br, rec):
            if p is not None:
                stop(p, signal.SIGKILL)


def test_runner_and_controller_fmu_telemetry_reach_a_python_subscriber(
    naodrl_types, controller_fmu, tmp_path
):
    """`naodrl run --telemetry` and the controller FMU's `telemetry` parameter publish what
    an eclipse-zenoh client hears and lcm-gen's classes decode: one episode summary per
    episode, matching episodes.csv, and decimated step telemetry."""
    import csv

    port = free_port()
    session = listening_session(port)
    try:
        episodes = Inbox(session, "naodrl/*/episode")
        steps = Inbox(session, "naodrl/*/telemetry")
        env = dict(os.environ, NAODRL_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{port}")
        out = tmp_path / "run"
        subprocess.run(
            [BIN, "run", str(ROOT / "scenarios" / "kicking-2d.toml"), "--schemes", "NeASh-SrcHQ",
             "--runs", "1", "--episodes", "20", "--telemetry", "--telemetry-decimation", "5",
             "--quiet", "--out", str(out)],
            env=env, check=True, timeout=120, capture_output=True,
        )
        deadline = time.monotonic() + 10
        while len(episodes.snapshot()) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        got = [naodrl_types.episode_summary_t.decode(b) for _, b in episodes.snapshot()]
        rows = list(csv.DictReader(open(out / "episodes.csv")))
        assert [g.episode for g in got] == list(range(20))
        assert all(g.scheme == "NeASh-SrcHQ" and g.run == "kicking-2d" for g in got)
        assert [g.steps for g in got] == [int(r["steps"]) for r in rows]
        assert [g.goal for g in got] == [r["goal"] == "true" for r in rows]
        total = sum(int(r["steps"]) for r in rows)
        tele = [naodrl_types.step_telemetry_t.decode(b) for _, b in steps.snapshot()]
        # Every 5th communication step (one more per episode: the done step).
        assert abs(len(tele) - (total + 20) / 5) <= 2, (len(tele), total)
        assert all(t.n_state == 4 and t.n_action == 3 and t.n_reward == 3 for t in tele)
        assert all(0.0 <= t.epsilon <= 1.0 for t in tele)

        # The controller FMU alone, telemetry on: every step published under its run id.
        fmu_steps = Inbox(session, "naodrl/fmu-test/telemetry")
        subprocess.run(
            [BIN, "simulate", controller_fmu, "--stop-time", "4", "--step-size", "0.2",
             "--set", "telemetry=true", "--set", "telemetry_decimation=1",
             "--set", "run_id=fmu-test", "--out", str(tmp_path / "c.csv")],
            env=env, check=True, timeout=60, capture_output=True,
        )
        deadline = time.monotonic() + 10
        while len(fmu_steps.snapshot()) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        heard = [naodrl_types.step_telemetry_t.decode(b) for _, b in fmu_steps.snapshot()]
        assert len(heard) == 20 and [h.step for h in heard] == list(range(20))
    finally:
        session.close()
