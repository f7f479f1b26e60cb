"""The zenoh side of naodrl from outside: LCM interop with lcm-gen's Python classes, an
eclipse-zenoh session talking to `naodrl robot` and `naodrl robot-sim`, the ROS 2 Twist
payload, `naodrl record` logs read by lcm.EventLog, and the loop under loss, jitter and kills.

Every test runs on its own loopback port (the Python session listens there first, the
meeting point; the naodrl processes listen on ports of their own, connect to it and mesh by
gossip), and its `link` kills what it started, pass or fail. Keys: naodrl/robot/<id>/... and
naodrl/run/<id>/....
"""

import contextlib
import functools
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
from procs import stop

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
    assert len(files) == 5
    subprocess.run([LCM_GEN, "-p", "--ppath", str(out), *files], check=True)
    sys.path.insert(0, str(out))
    import naodrl  # noqa: E402  (generated just now)

    yield naodrl
    sys.path.remove(str(out))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def peer_conf(listen, connect=()):
    """A peer as naodrl's loopback default makes them: multicast off, multihop gossip on."""
    return {
        "mode": "peer",
        "listen": {"endpoints": list(listen)},
        "connect": {"endpoints": list(connect), "exit_on_failure": False,
                    "timeout_ms": 2000},
        "scouting": {"multicast": {"enabled": False},
                     "gossip": {"enabled": True, "multihop": True}},
        "transport": {"link": {"tx": {"lease": 1000, "keep_alive": 4}}},
    }


def listening_session(port):
    """A Python peer listening on the test's private endpoint: the meeting point."""
    conf = peer_conf([f"tcp/127.0.0.1:{port}"])
    return zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))


def joining_session(port):
    """A Python peer that joins the mesh through the meeting point, like a naodrl process."""
    conf = peer_conf(["tcp/127.0.0.1:0"], [f"tcp/127.0.0.1:{port}"])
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


def start(args, stderr_path, env=None):
    return subprocess.Popen(
        [BIN, *args], stdout=subprocess.PIPE, stderr=open(stderr_path, "wb"), env=env
    )


def now_us():
    return time.time_ns() // 1000


PY_SESSION = 0x7079  # the Python robot's session id


def robot_state(types, seq, robot, rho, gamma, phi, psi, age_us=0, seen=True,
                session=PY_SESSION):
    m = types.robot_state_t()
    m.utime = now_us()
    m.seq = seq
    m.session = session
    m.age_us = age_us
    m.robot_id = robot
    m.rho, m.gamma, m.phi, m.psi = rho, gamma, phi, psi
    m.ball_seen = seen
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
    """The kicking SrcHQ (Eq. 5 tuning) on the learners' clipped state (rho 0..800, gamma
    +-70, phi +-90, as the authors' code feeds it), snapped to the kicking action sets."""
    rho, gamma, phi = min(max(rho, 0.0), 800.0), min(max(gamma, -70.0), 70.0), min(max(phi, -90.0), 90.0)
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


class Link(contextlib.ExitStack):
    """One test's private mesh: its loopback port and endpoint, and what the test opens on
    it. Leaving it SIGKILLs the processes and closes the sessions, the latest first, however
    the test ended."""

    def __init__(self, tmp_path):
        super().__init__()
        self.tmp_path = tmp_path
        self.port = free_port()
        self.ep = f"tcp/127.0.0.1:{self.port}"
        self.env = dict(os.environ, NAODRL_ZENOH_ENDPOINT=self.ep)

    @functools.cached_property
    def dir(self):
        """The scratch directory of the processes' files (made on first use)."""
        return scratch(self.tmp_path)

    def listen(self):
        """The Python session listening on the endpoint: the meeting point."""
        s = listening_session(self.port)
        self.callback(s.close)
        return s

    def join(self):
        """A Python session joining the mesh through the meeting point."""
        s = joining_session(self.port)
        self.callback(s.close)
        return s

    def start(self, args, err, env=None):
        """`naodrl *args`, its stderr in the scratch file `err`."""
        p = start(args, self.dir / err, env)
        self.callback(stop, p, signal.SIGKILL)
        return p


@pytest.fixture
def link(tmp_path):
    """The test's Link, torn down after it."""
    with Link(tmp_path) as mesh:
        yield mesh


# ---------------------------------------------------------------- LCM interop


SAMPLES = {
    "robot_state": {
        "utime": 1_700_000_000_123_456, "seq": 42, "session": -81985529216486896,
        "age_us": 1250, "robot_id": "nao1", "rho": 812.5,
        "gamma": -12.25, "phi": 33.0, "psi": 1500.0, "ball_seen": True,
        "odometry": [10.0, -20.0, 45.0], "velocity": [80.0, -5.5, 12.0], "episode": 7,
        "done": True, "reward": [-0.5, 0.25, 50.0],
    },
    "walk_command": {
        "utime": 1_700_000_000_223_456, "seq": 43, "session": 1147797409030816545,
        "age_us": 310, "vx": 120.0, "vy": -70.0,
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
    "controller_episode": {
        "utime": 11, "run": "fmu-7", "scheme": "NeASh", "episode": 41, "steps": 87,
        "ret": -55.5, "epsilon": 0.125, "beta": 0.375, "updates": 3571, "rejected": 2,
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
    naodrl_types, link
):
    """A Python robot publishes states; the bridge answers with the HQ source's commands
    (snapped and clamped), the same as CDR Twists, and telemetry; bad states are counted."""
    from rosbags.typesys import Stores, get_typestore

    T = naodrl_types
    d, robot = link.dir, f"py{link.port}"
    s = link.listen()
    cmds = Inbox(s, f"naodrl/robot/{robot}/cmd/walk")
    twists = Inbox(s, f"ros/{robot}/cmd_vel")
    tele = Inbox(s, f"naodrl/run/{robot}/telemetry")
    token = s.liveliness().declare_token(f"naodrl/robot/{robot}/alive/robot")
    link.callback(token.undeclare)
    stats = d / "bridge.json"
    p = link.start(
        ["robot", "--robot", robot, "--endpoint", link.ep,
         "--ros2-twist", f"ros/{robot}/cmd_vel", "--telemetry-decimation", "1",
         "--stats", str(stats), "--duration", "60"],
        "bridge.err",
    )
    # Wait until the bridge's subscriber is live: resend the first state until answered.
    seq = 0
    first = None
    for _ in range(200):
        seq += 1
        s.put(f"naodrl/robot/{robot}/state", robot_state(T, seq, robot, 500, 12, -30, 1500).encode())
        first = cmds.wait_for(lambda t, b: T.walk_command_t.decode(b).vx != 0.0, 0.05)
        if first:
            break
    assert first, "the bridge never answered"
    cases = [
        (500.0, 12.0, -30.0, 1500.0),   # far branch
        (50.0, 10.0, 20.0, 1500.0),     # near branch: vy = -18, vth = -20
        (80.0, 0.0, -120.0, 900.0),     # near; phi clipped to -90 first: vy 81 -> 70, vth 90 -> 30
        (3000.0, -45.0, 170.0, 4000.0),  # far; phi clipped to 90 first: vy -9 snaps to -10
    ]
    answers = []
    for rho, gamma, phi, psi in cases:
        seq += 1
        before = len(cmds.snapshot())
        s.put(f"naodrl/robot/{robot}/state",
              robot_state(T, seq, robot, rho, gamma, phi, psi).encode())
        got = cmds.wait_for(lambda t, b, n=before: len(cmds.snapshot()) > n, 5.0)
        assert got
        c = T.walk_command_t.decode(cmds.snapshot()[before][1])
        answers.append((c.vx, c.vy, c.vtheta))
        assert c.ttl_ms == 600
    assert answers == [hq_source(r, g, p_) for r, g, p_, _ in cases]
    assert answers[2] == (120.0, 70.0, 30.0)

    # Bad inputs: a duplicate, an older one, a NaN, an out-of-range, one the robot says is
    # 5 s old, garbage.
    n_before = len(cmds.snapshot())
    s.put(f"naodrl/robot/{robot}/state", robot_state(T, seq, robot, 500, 0, 0, 1500).encode())
    s.put(f"naodrl/robot/{robot}/state", robot_state(T, seq - 2, robot, 500, 0, 0, 1500).encode())
    s.put(f"naodrl/robot/{robot}/state",
          robot_state(T, seq + 1, robot, float("nan"), 0, 0, 1500).encode())
    s.put(f"naodrl/robot/{robot}/state", robot_state(T, seq + 2, robot, 500, 400, 0, 1500).encode())
    s.put(f"naodrl/robot/{robot}/state",
          robot_state(T, seq + 3, robot, 500, 0, 0, 1500, age_us=5_000_000).encode())
    s.put(f"naodrl/robot/{robot}/state", b"\x00\x01garbage")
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
    replies = list(s.liveliness().get(f"naodrl/robot/{robot}/alive/bridge", timeout=5.0))
    assert [str(r.ok.key_expr) for r in replies] == [f"naodrl/robot/{robot}/alive/bridge"]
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


def test_killing_the_robot_makes_the_bridge_command_zero_within_its_watchdog(
    naodrl_types, link
):
    T = naodrl_types
    d, robot = link.dir, f"wd{link.port}"
    ep = link.ep
    s = link.listen()
    cmds = Inbox(s, f"naodrl/robot/{robot}/cmd/walk")
    sim = link.start(["robot-sim", "--robot", robot, "--endpoint", ep, "--realtime",
                      "--duration", "60"], "sim.err")
    link.start(["robot", "--robot", robot, "--endpoint", ep, "--timeout", "0.6",
                "--duration", "60"], "bridge.err")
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


def test_killing_the_bridge_stops_the_robot_within_its_timeout(naodrl_types, link):
    T = naodrl_types
    d, robot = link.dir, f"st{link.port}"
    ep = link.ep
    s = link.listen()
    states = Inbox(s, f"naodrl/robot/{robot}/state")
    stats = d / "sim.json"
    sim = link.start(["robot-sim", "--robot", robot, "--endpoint", ep, "--realtime",
                      "--timeout", "0.5", "--duration", "60", "--stats", str(stats)], "sim.err")
    br = link.start(["robot", "--robot", robot, "--endpoint", ep, "--duration", "60"],
                    "bridge.err")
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


def two_episodes(link, robot, sim_args):
    """robot-sim (with `sim_args`) plays two episodes against the bridge, and both end
    cleanly: robot-sim's stats and the bridge's."""
    stats, bstats = link.dir / "sim.json", link.dir / "bridge.json"
    sim = link.start(["robot-sim", "--robot", robot, "--endpoint", link.ep, *sim_args,
                      "--episodes", "2", "--duration", "40", "--stats", str(stats)], "sim.err")
    br = link.start(["robot", "--robot", robot, "--endpoint", link.ep, "--duration", "60",
                     "--stats", str(bstats)], "bridge.err")
    sim.wait(timeout=45)
    assert sim.returncode == 0
    assert stop(br) == 0
    st = json.loads(stats.read_text())
    assert st["stop"] == "done" and st["episodes"] == 2, st
    return st, json.loads(bstats.read_text())["bridge"]


def test_the_loop_runs_under_loss_and_jitter_and_never_applies_an_expired_command(link):
    link.listen()
    st, b = two_episodes(link, f"lj{link.port}", [
        "--loss", "0.2", "--jitter", "0.05", "--duplicate", "0.05", "--reorder", "0.05",
        "--timeout", "0.2"])
    assert st["expired_applied"] == 0
    assert st["applied_commands"] > 0 and st["timeouts"] > 0
    lost = st["impair_commands"]["lost"] + st["impair_states"]["lost"]
    sent = st["impair_commands"]["pushed"] + st["impair_states"]["pushed"]
    assert 0.1 < lost / sent < 0.3, (lost, sent)
    assert b["duplicates"] + b["out_of_order"] > 0


# ---------------------------------------------------------------- the recorder


def test_record_writes_an_lcm_log_that_lcm_eventlog_reads(naodrl_types, link):
    T = naodrl_types
    d, robot = link.dir, f"rec{link.port}"
    ep = link.ep
    log = d / "run.lcmlog"
    rec = link.start(["record", "--out", str(log), "--duration", "30"], "rec.err",
                     env=link.env)
    time.sleep(1.0)  # the recorder listens first: it is the meeting point
    sim = link.start(["robot-sim", "--robot", robot, "--endpoint", ep, "--episodes", "2",
                      "--duration", "25"], "sim.err")
    link.start(["robot", "--robot", robot, "--endpoint", ep, "--duration", "25",
                "--telemetry-decimation", "5"], "bridge.err")
    sim.wait(timeout=30)
    time.sleep(0.3)
    assert stop(rec) == 0
    n = int(rec.stdout.read().decode().split()[-1])
    events = list(lcm.EventLog(str(log), "r"))
    assert len(events) == n > 20
    channels = {e.channel for e in events}
    assert {f"naodrl/robot/{robot}/state", f"naodrl/robot/{robot}/cmd/walk",
            f"naodrl/run/{robot}/telemetry"} <= channels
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


def test_runner_and_controller_fmu_telemetry_reach_a_python_subscriber(
    naodrl_types, controller_fmu, link, tmp_path
):
    """`naodrl run --telemetry` and the controller FMU's `telemetry` parameter publish what
    an eclipse-zenoh client hears and lcm-gen's classes decode: one episode summary per
    episode, matching episodes.csv, and decimated step telemetry."""
    import csv

    session = link.listen()
    episodes = Inbox(session, "naodrl/run/*/episode")
    steps = Inbox(session, "naodrl/run/*/telemetry")
    out = tmp_path / "run"
    subprocess.run(
        [BIN, "run", str(ROOT / "scenarios" / "kicking-2d.toml"), "--schemes", "NeASh-SrcHQ",
         "--runs", "1", "--episodes", "20", "--telemetry", "--telemetry-decimation", "5",
         "--quiet", "--out", str(out)],
        env=link.env, check=True, timeout=120, capture_output=True,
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
    fmu_steps = Inbox(session, "naodrl/run/fmu-test/telemetry")
    subprocess.run(
        [BIN, "simulate", controller_fmu, "--stop-time", "4", "--step-size", "0.2",
         "--set", "telemetry=true", "--set", "telemetry_decimation=1",
         "--set", "run_id=fmu-test", "--out", str(tmp_path / "c.csv")],
        env=link.env, check=True, timeout=60, capture_output=True,
    )
    deadline = time.monotonic() + 10
    while len(fmu_steps.snapshot()) < 20 and time.monotonic() < deadline:
        time.sleep(0.05)
    heard = [naodrl_types.step_telemetry_t.decode(b) for _, b in fmu_steps.snapshot()]
    assert len(heard) == 20 and [h.step for h in heard] == list(range(20))


# ---------------------------------------------------------------- restarts, clocks, the ball


def session_of(T, b):
    return T.robot_state_t.decode(b).session


def test_either_side_restarted_under_loss_and_jitter_walks_again_within_a_watchdog_period(
    naodrl_types, link
):
    """Kill and restart the robot three times, then the bridge three times, under 10 % loss
    and 30 ms jitter: each new side is let in at once (its session id is new, its seq starts
    again at 1) and the robot walks within one watchdog period (0.8 s) of the new side's
    first message."""
    T = naodrl_types
    d, robot = link.dir, f"rs{link.port}"
    ep = link.ep
    s = link.listen()
    states = Inbox(s, f"naodrl/robot/{robot}/state")
    cmds = Inbox(s, f"naodrl/robot/{robot}/cmd/walk")
    watchdog = 0.8

    def sim(k):
        return link.start(["robot-sim", "--robot", robot, "--endpoint", ep, "--realtime",
                           "--loss", "0.1", "--jitter", "0.03", "--seed", str(k),
                           "--duration", "120"], f"sim{k}.err")

    def bridge(k):
        return link.start(["robot", "--robot", robot, "--endpoint", ep, "--timeout", str(watchdog),
                           "--duration", "120", "--stats", str(d / f"bridge{k}.json")],
                          f"bridge{k}.err")

    def walking_after(t0, pred=lambda m: True, timeout=10.0):
        return states.wait_for(
            lambda t, b: t > t0 and pred(T.robot_state_t.decode(b))
            and T.robot_state_t.decode(b).velocity[0] > 0.0, timeout)

    robot_proc = sim(0)
    br = bridge(0)
    assert walking_after(0.0, timeout=20), "the loop never walked"
    delays = []
    # The robot restarts: a new session, seq 1 again.
    for k in range(1, 4):
        robot_proc.send_signal(signal.SIGKILL)
        robot_proc.wait()
        killed = time.monotonic()
        seen = {session_of(T, b) for t, b in states.snapshot()}
        robot_proc = sim(k)
        first = states.wait_for(lambda t, b: t > killed and session_of(T, b) not in seen, 15)
        assert first, f"restart {k}: no state from the new robot"
        sid = session_of(T, first[1])
        walk = walking_after(first[0], lambda m: m.session == sid)
        assert walk, f"restart {k}: the new robot never walked"
        delays.append(("robot", walk[0] - first[0]))
    # The bridge restarts: the robot stops by itself, then the new bridge is let in.
    for k in range(1, 4):
        br.send_signal(signal.SIGKILL)
        br.wait()
        killed = time.monotonic()
        stopped = states.wait_for(
            lambda t, b: t > killed and T.robot_state_t.decode(b).velocity[0] == 0.0, 10)
        assert stopped, f"bridge restart {k}: the robot did not stop"
        old_sessions = {T.walk_command_t.decode(b).session for t, b in cmds.snapshot()}
        br = bridge(10 + k)
        first = cmds.wait_for(
            lambda t, b: t > stopped[0]
            and T.walk_command_t.decode(b).session not in old_sessions, 15)
        assert first, f"bridge restart {k}: no command from the new bridge"
        walk = walking_after(first[0])
        assert walk, f"bridge restart {k}: the robot never walked again"
        delays.append(("bridge", walk[0] - first[0]))
    print("restart -> walking (s):", [(w, round(x, 3)) for w, x in delays])
    # The state that shows the walk is sent one control period (0.2 s) after the
    # command that started it; a period of slack for scheduling.
    assert all(x < watchdog + 0.2 for _, x in delays), delays
    assert stop(br) == 0
    b = json.loads((d / "bridge13.json").read_text())["bridge"]
    assert b["accepted"] > 0


@pytest.mark.parametrize("skew", [10.0, -10.0])
def test_the_link_works_with_the_robots_clock_ten_seconds_off(naodrl_types, link, skew):
    robot = f"sk{link.port}"
    states = Inbox(link.listen(), f"naodrl/robot/{robot}/state")
    st, b = two_episodes(link, robot, ["--clock-skew", str(skew)])
    assert st["gate"]["expired_on_arrival"] == 0 and st["expired_applied"] == 0
    assert st["applied_commands"] > 50
    assert b["late"] == 0 and b["accepted"] > 50
    # The states really carried the skewed clock.
    t, raw = states.snapshot()[-1]
    off = naodrl_types.robot_state_t.decode(raw).utime - now_us()
    assert abs(off / 1e6 - skew) < 2.0, off


def test_without_the_ball_the_bridge_turns_to_search_counts_and_does_not_learn(
    naodrl_types, link
):
    T = naodrl_types
    d, robot = link.dir, f"bl{link.port}"
    s = link.listen()
    cmds = Inbox(s, f"naodrl/robot/{robot}/cmd/walk")
    stats = d / "bridge.json"
    p = link.start(["robot", "--robot", robot, "--endpoint", link.ep, "--learn",
                    "--search-turn", "20", "--stats", str(stats), "--duration", "60"],
                   "bridge.err")
    key = f"naodrl/robot/{robot}/state"
    seq = 0
    for _ in range(200):
        seq += 1
        s.put(key, robot_state(T, seq, robot, 500, 12, -30, 1500).encode())
        if cmds.wait_for(lambda t, b: T.walk_command_t.decode(b).vx != 0.0, 0.05):
            break
    else:
        pytest.fail("the bridge never answered")
    answers = []
    for k in range(5):
        seq += 1
        before = len(cmds.snapshot())
        # Not seen: the observation is stale (NaN here), the safe command answers.
        s.put(key, robot_state(T, seq, robot, float("nan"), 0, 0, 0, seen=False).encode())
        assert cmds.wait_for(lambda t, b, n=before: len(cmds.snapshot()) > n, 5.0)
        c = T.walk_command_t.decode(cmds.snapshot()[before][1])
        answers.append((c.vx, c.vy, c.vtheta))
    assert answers == [(0.0, 0.0, 20.0)] * 5
    # Seen again: the policy answers.
    seq += 1
    before = len(cmds.snapshot())
    s.put(key, robot_state(T, seq, robot, 500, 12, -30, 1500).encode())
    assert cmds.wait_for(lambda t, b, n=before: len(cmds.snapshot()) > n, 5.0)
    assert T.walk_command_t.decode(cmds.snapshot()[before][1]).vx > 0.0
    assert stop(p) == 0
    st = json.loads(stats.read_text())
    assert st["bridge"]["ball_lost"] == 5
    assert st["bridge"]["invalid"] == 0
    # The controller saw only the states with the ball in sight, and no update bridged
    # the five it did not act on.
    assert st["policy"]["steps"] == st["bridge"]["accepted"] - 5 > 0
    assert st["policy"]["interruptions"] == 1


# ---------------------------------------------------------------- telemetry and the mesh


def test_a_stalled_subscriber_does_not_stall_the_run(naodrl_types, link, tmp_path):
    """A subscriber whose callback never returns: the run's telemetry (every step, and the
    episode summaries) must not slow it down by more than noise."""
    args = [BIN, "run", str(ROOT / "scenarios" / "kicking-2d.toml"), "--schemes", "Ind",
            "--runs", "1", "--episodes", "1500", "--telemetry", "--telemetry-decimation", "1",
            "--quiet"]

    def timed(out):
        t0 = time.monotonic()
        subprocess.run([*args, "--out", str(out)], env=link.env, check=True, timeout=300,
                       capture_output=True)
        return time.monotonic() - t0

    session = link.listen()
    release = threading.Event()
    link.callback(release.set)  # on the way out, before the session closes on the callback
    stalled = []

    def stall(sample):
        stalled.append(1)
        release.wait(120)

    free = Inbox(session, "naodrl/run/**")
    baseline = timed(tmp_path / "a")
    assert len(free.snapshot()) > 1000
    free.sub.undeclare()
    sub = session.declare_subscriber("naodrl/run/**", stall)
    t = timed(tmp_path / "b")
    print(f"run with a free subscriber {baseline:.2f} s, with a stalled one {t:.2f} s")
    assert stalled, "the stalled subscriber heard nothing"
    assert t < 2.0 * baseline + 3.0, (baseline, t)
    release.set()
    sub.undeclare()


def test_the_others_stay_connected_when_the_first_process_leaves(naodrl_types, link):
    """`naodrl record` starts first and holds the meeting point; robot-sim and the bridge
    join it. SIGKILL the recorder: the robot keeps walking on the bridge's commands."""
    T = naodrl_types
    d, robot = link.dir, f"fl{link.port}"
    ep = link.ep
    rec = link.start(["record", "--out", str(d / "x.lcmlog"), "--duration", "60"],
                     "rec.err", env=link.env)
    time.sleep(1.0)
    link.start(["robot-sim", "--robot", robot, "--endpoint", ep, "--realtime",
                "--duration", "60", "--stats", str(d / "sim.json")], "sim.err")
    link.start(["robot", "--robot", robot, "--endpoint", ep, "--duration", "60"], "bridge.err")
    obs = link.join()
    states = Inbox(obs, f"naodrl/robot/{robot}/state")
    cmds = Inbox(obs, f"naodrl/robot/{robot}/cmd/walk")
    assert states.wait_for(lambda t, b: T.robot_state_t.decode(b).velocity[0] > 50, 20)
    time.sleep(1.0)
    rec.send_signal(signal.SIGKILL)
    rec.wait()
    killed = time.monotonic()
    # Well past the lease (1 s) and the gate's timeout (0.5 s): still walking.
    time.sleep(3.0)
    late = [T.robot_state_t.decode(b) for t, b in states.snapshot() if t > killed + 2.0]
    assert len(late) >= 3, "the robot's states no longer arrive"
    assert all(m.velocity[0] > 0 for m in late), [m.velocity for m in late]
    assert any(t > killed + 2.0 for t, b in cmds.snapshot()), "no commands after the kill"
    assert "went away" not in (d / "sim.err").read_text()


def test_the_controller_fmu_publishes_what_it_knows_of_each_episode(
    naodrl_types, controller_fmu, link, tmp_path
):
    """The FMU alone with an input CSV that ends an episode twice: one controller_episode_t
    each, with its steps and return counted, and no goal or end cause made up."""
    T = naodrl_types
    session = link.listen()
    inbox = Inbox(session, "naodrl/run/fmu-ep/controller")
    csv_path = tmp_path / "in.csv"
    rows = ["time,rho,gamma,phi,psi,reward_x,reward_y,reward_theta,done"]
    for k in range(20):
        done = "1" if k in (6, 15) else "0"
        rows.append(f"{k * 0.2:.1f},800,10,-20,1500,-1,-2,-3,{done}")
    csv_path.write_text("\n".join(rows) + "\n")
    subprocess.run(
        [BIN, "simulate", controller_fmu, "--stop-time", "4", "--step-size", "0.2",
         "--input", str(csv_path), "--set", "telemetry=true", "--set", "run_id=fmu-ep",
         "--out", str(tmp_path / "c.csv")],
        env=link.env, check=True, timeout=60, capture_output=True,
    )
    deadline = time.monotonic() + 10
    while len(inbox.snapshot()) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    got = [T.controller_episode_t.decode(b) for _, b in inbox.snapshot()]
    assert [g.episode for g in got] == [0, 1]
    assert [g.steps for g in got] == [7, 9]
    assert [g.ret for g in got] == [-14.0, -18.0]
    assert all(g.run == "fmu-ep" and g.scheme == "Ind" for g in got)
    assert got[0].epsilon == 1.0 and got[1].epsilon < 1.0
    assert got[1].updates > got[0].updates > 0 and got[1].rejected == 0
    assert not hasattr(got[0], "goal") and not hasattr(got[0], "end_cause")
