"""The NAOqi agent (tools/naoqi-agent) closed loop: `naodrl robot` <-> zenoh <-> the agent
<-> libqi <-> the NAOqi stand-in, whose body and ball move by NaoPlant.fmu.

Everything is real: qi from PyPI on loopback, eclipse-zenoh, the naodrl binary, the packed
FMU. Times of the stand-in's motion calls are its `time.monotonic()`, the machine-wide
CLOCK_MONOTONIC, so they compare with this process's. Each test uses its own ports and kills
what it started in a finally block.
"""

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from procs import stop

ROOT = Path(__file__).resolve().parents[2]
AGENT_DIR = ROOT / "tools" / "naoqi-agent"
sys.path.insert(0, str(AGENT_DIR))

qi = pytest.importorskip("qi")
zenoh = pytest.importorskip("zenoh")

from naodrl_naoqi import geometry, speeds  # noqa: E402
from naodrl_naoqi.link import walk_command_t  # noqa: E402

EPISODES = 60  # per robot in the goal-rate comparison
SPEED = 10.0  # stand-in periods per 0.2 s of wall clock in that comparison


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def meeting_point(port):
    """This test's zenoh peer, listening on the private endpoint everyone else joins."""
    conf = {"mode": "peer", "listen": {"endpoints": [f"tcp/127.0.0.1:{port}"]},
            "scouting": {"multicast": {"enabled": False},
                         "gossip": {"enabled": True, "multihop": True}},
            "transport": {"link": {"tx": {"lease": 1000, "keep_alive": 4}}}}
    return zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))


def py_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(AGENT_DIR) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def popen(cmd, err):
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=open(err, "wb"),
                            env=py_env())


class Rig:
    """A stand-in, an agent and a bridge on private ports; `standin()` is the test's qi
    handle on the stand-in's NaodrlStandIn service."""

    def __init__(self, d, naodrl_bin, plant_fmu, speed=1.0, period=0.2, timeout=0.5,
                 policy=None, tag="r"):
        self.d, self.bin, self.fmu, self.speed = d, str(naodrl_bin), plant_fmu, speed
        self.zport, self.qport = free_port(), free_port()
        self.robot = f"{tag}{self.zport}"
        self.ep = f"tcp/127.0.0.1:{self.zport}"
        self.url = f"tcp://127.0.0.1:{self.qport}"
        self.period, self.timeout, self.policy = period, timeout, policy
        self.z = meeting_point(self.zport)
        self.procs, self.qs, self.n = [], None, 0

    def start_standin(self):
        self.n += 1
        p = popen([sys.executable, "-m", "naodrl_naoqi.standin", "--listen", self.url,
                   "--fmu", self.fmu, "--speed", str(self.speed),
                   "--stats", str(self.d / f"standin{self.n}.json")],
                  self.d / f"standin{self.n}.err")
        self.procs.append(p)
        end = time.monotonic() + 20
        while True:
            try:
                s = qi.Session()
                s.connect(self.url)
                self.qs = s
                self.ctl = s.service("NaodrlStandIn")
                return p
            except RuntimeError:
                if time.monotonic() > end or p.poll() is not None:
                    raise AssertionError("the stand-in did not come up")
                time.sleep(0.05)

    def start_agent(self, *extra):
        p = popen([sys.executable, "-m", "naodrl_naoqi.agent", "--url", self.url,
                   "--robot", self.robot, "--endpoint", self.ep, "--period", str(self.period),
                   "--timeout", str(self.timeout), "--stats", str(self.d / "agent.json"),
                   *extra], self.d / "agent.err")
        self.procs.append(p)
        return p

    def start_bridge(self, k=0, extra=()):
        cmd = [self.bin, "robot", "--robot", self.robot, "--endpoint", self.ep,
               "--stats", str(self.d / f"bridge{k}.json"), *extra]
        if self.policy:
            cmd += ["--policy", str(self.policy)]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                             stderr=open(self.d / f"bridge{k}.err", "wb"))
        self.procs.append(p)
        return p

    def stats(self):
        return json.loads(self.ctl.report())

    def wait_event(self, name, after, pred=lambda a: True, timeout=10.0):
        """The stand-in's first `name` call after monotonic time `after`, or None."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                for t, n, a in self.stats()["events"]:
                    if n == name and t > after and pred(a):
                        return t, a
            except RuntimeError:
                pass
            time.sleep(0.02)
        return None

    def walking_after(self, after, timeout=10.0):
        return self.wait_event("moveToward", after, lambda a: a[0] > 0.0, timeout)

    def close(self):
        for p in self.procs:
            stop(p)
        if self.qs:
            self.qs.close()
        self.z.close()


@pytest.fixture(scope="module")
def learned_policy(naodrl_bin, tmp_path_factory):
    """A NeASh-SrcHQ policy learned on the eq2 kicking plant (robot-sim's default), 1000
    episodes of the main job's runner: about a second."""
    out = tmp_path_factory.mktemp("learned")
    subprocess.run([str(naodrl_bin), "run", str(ROOT / "scenarios" / "kicking-2d-eq2.toml"),
                    "--schemes", "NeASh-SrcHQ", "--runs", "1", "--episodes", "1000",
                    "--quiet", "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
    return out / "policies" / "NeASh-SrcHQ-run-0.policy"


def rate(goals, n):
    p = goals / n
    return p, math.sqrt(max(p * (1 - p), 1e-12) / n)


# ---------------------------------------------------------------- pieces


def test_the_agents_lcm_classes_are_lcm_gens_output_for_the_current_types(tmp_path):
    """The agent's lcmgen/naodrl/ (written by tools/naoqi-agent/gen-lcm at setup) is lcm-gen's
    output for the link's .lcm files as they are now, unedited."""
    lcm_gen = str(Path(sys.executable).parent / "lcm-gen")
    files = [str(ROOT / "controller" / "link" / "lcm" / f)
             for f in ("robot_state_t.lcm", "walk_command_t.lcm")]
    subprocess.run([lcm_gen, "-p", "--ppath", str(tmp_path), *files], check=True)
    for name in ("__init__.py", "robot_state_t.py", "walk_command_t.py"):
        fresh = (tmp_path / "naodrl" / name).read_text()
        assert (AGENT_DIR / "naodrl_naoqi" / "lcmgen" / "naodrl" / name).read_text() == fresh


def test_the_observation_is_the_plants_and_the_ball_ray_inverts(plant_fmu):
    """geometry.observation of the FMU's own robot and ball poses gives the FMU's rho,
    gamma, phi, psi (up to its 0.25 % perception noise); the ball's angles as the stand-in
    makes them give back its ground position; speeds normalise and clip."""
    from naodrl_naoqi.plant import Plant
    plant = Plant(plant_fmu, seed=3)
    vr = plant.vr
    try:
        for k in range(60):
            plant.step((100.0, 20.0 * math.sin(k / 5), 10.0 * math.cos(k / 7)))
            (rx, ry, rt), ball = plant.world()
            obs = geometry.observation((rx, ry, math.radians(rt)), ball, (4500.0, 0.0))
            fmu = plant.fmu.getReal([vr[n] for n in ("rho", "gamma", "phi", "psi")])
            for mine, theirs in zip(obs, fmu):
                assert abs(mine - theirs) <= 0.003 * abs(mine) + 1e-9, (k, obs, fmu)
    finally:
        plant.close()
    cam = [0.04, 0.03, 0.459, 0.0, 0.5, 0.3]
    for bx, by in [(1.0, 0.2), (0.3, -0.1), (2.5, 1.0), (0.08, 0.0)]:
        a, b, dist = geometry.angles_of((bx, by, 0.05), cam)
        x, y = geometry.ball_on_ground((a, b), math.asin(0.05 / dist), cam, 0.05)
        assert abs(x - bx) < 1e-9 and abs(y - by) < 1e-9
    vmax = speeds.max_speeds({"MaxStepX": 0.08, "MaxStepY": 0.16, "MaxStepTheta": 0.524})
    assert speeds.normalise((80.0, -500.0, 30.0), vmax) == pytest.approx(
        (0.5, -1.0, 30.0 / vmax[2]))
    with pytest.raises(ValueError):
        speeds.max_speeds({"MaxStepX": float("nan")})


def test_negative_values_reach_the_options_own_checks():
    """`--start-pose -1500,0,0` is a value, not an unknown flag: argparse alone takes only a
    lone number such as -1 for one. A wrong negative value gets the option's own message."""
    from naodrl_naoqi import agent, standin
    a = agent.parser().parse_args(["--robot", "x", "--start-pose", "-1500,200,-30",
                                   "--target", "-4500,0", "--max-speed", "-1,2,3"])
    assert a.start_pose == (-1500.0, 200.0, -30.0) and a.target == (-4500.0, 0.0)
    assert a.max_speed == (-1.0, 2.0, 3.0)
    s = standin.parser().parse_args(["--fmu", "p.fmu", "--odom-start", "-0.3,-0.2,-.4",
                                     "--seed", "-3"])
    assert s.odom_start == (-0.3, -0.2, -0.4) and s.seed == -3
    for bad, word in ((["--start-pose", "-1500,0"], "three numbers"),
                      (["--target", "-4500"], "two numbers"),
                      (["--period", "-0.2"], "positive")):
        r = subprocess.run([sys.executable, "-m", "naodrl_naoqi.agent", "--robot", "x"] + bad,
                           capture_output=True, text=True, env=py_env(), timeout=30)
        assert r.returncode == 2 and word in r.stderr, (bad, r.stderr)
        assert "expected one argument" not in r.stderr


def test_bad_arguments_are_refused_and_an_absent_naoqi_is_retried(tmp_path):
    """Bad CLI values: exit 2 with the value named. No NAOqi at the URL: the agent says so,
    backs off, keeps running, and leaves cleanly at SIGTERM."""
    base = [sys.executable, "-m", "naodrl_naoqi.agent"]
    for bad, word in ((["--robot", "a/b"], "robot id"),
                      (["--robot", "x", "--start-pose", "1,2"], "three numbers"),
                      (["--robot", "x", "--period", "-1"], "positive"),
                      (["--robot", "x", "--ball-source", "zenoh"], "--ball-key")):
        r = subprocess.run(base + bad + ["--endpoint", f"tcp/127.0.0.1:{free_port()}"],
                           capture_output=True, text=True, env=py_env(), timeout=30)
        assert r.returncode == 2, (bad, r.returncode, r.stderr)
        assert word in r.stderr, (bad, r.stderr)
        assert "Traceback" not in r.stderr
    port = free_port()
    p = popen(base + ["--robot", "x", "--url", f"tcp://127.0.0.1:{free_port()}",
                      "--endpoint", f"tcp/127.0.0.1:{port}", "--reconnect-max", "0.4"],
              tmp_path / "agent.err")
    try:
        time.sleep(3.0)
        assert p.poll() is None, "the agent died without NAOqi"
        assert stop(p, signal.SIGTERM) == 0
        err = (tmp_path / "agent.err").read_text()
        assert err.count("not reached") >= 4, err
        assert "retrying in 0.4 s" in err and "Traceback" not in err
    finally:
        stop(p, signal.SIGKILL)


# ---------------------------------------------------------------- closed loop


def test_the_stand_in_scores_as_robot_sim_does(naodrl_bin, plant_fmu, learned_policy,
                                               scratch):
    """The same learned policy, EPISODES episodes each: through the agent and the stand-in
    (sped up SPEED times: the agent's period scaled alike, its logic unchanged) and against
    robot-sim (lock-step); the goal rates agree within 2 standard errors of their
    difference. The agent woke the robot and stood it up first, and rested it at exit."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, speed=SPEED, period=0.2 / SPEED,
              policy=learned_policy, tag="gr")
    try:
        t0 = time.monotonic()
        rig.start_standin()
        agent = rig.start_agent()
        rig.start_bridge()
        end = time.monotonic() + 600
        while rig.stats()["episodes"] < EPISODES:
            assert time.monotonic() < end, rig.stats()["episodes"]
            assert agent.poll() is None, (scratch / "agent.err").read_text()
            time.sleep(0.5)
        wall = time.monotonic() - t0
        log = rig.stats()["episode_log"][:EPISODES]
        assert stop(agent) == 0
        # The agent's calls: the stand-in's own episode resets are logged beside them, and
        # one may fall after the agent's last call.
        ev = [n for _, n, _ in rig.stats()["events"] if n != "reset"]
        assert ev[:2] == ["wakeUp", "goToPosture"] and ev[-2:] == ["stopMove", "rest"], \
            (ev[:3], ev[-3:])
        a = json.loads((scratch / "agent.json").read_text())
        assert a["counters"]["naoqi_lost"] == 0 and a["gate"]["accepted"] > 100
    finally:
        rig.close()
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    z = meeting_point(port)
    sim = subprocess.Popen([str(naodrl_bin), "robot-sim", "--robot", "rs", "--endpoint", ep,
                            "--episodes", str(EPISODES), "--stats", str(scratch / "sim.json")],
                           stdout=subprocess.DEVNULL, stderr=open(scratch / "sim.err", "wb"))
    br = subprocess.Popen([str(naodrl_bin), "robot", "--robot", "rs", "--endpoint", ep,
                           "--policy", str(learned_policy)],
                          stdout=subprocess.DEVNULL, stderr=open(scratch / "br.err", "wb"))
    try:
        assert sim.wait(timeout=300) == 0
    finally:
        stop(br)
        stop(sim, signal.SIGKILL)
        z.close()
    s = json.loads((scratch / "sim.json").read_text())
    ps, ses = rate(sum(1 for e in log if e[0]), EPISODES)
    pr, ser = rate(s["goals"], s["episodes"])
    se = math.hypot(ses, ser)
    result = {"episodes": EPISODES, "standin": [ps, ses], "robot_sim": [pr, ser],
              "diff": ps - pr, "se_diff": se, "standin_wall_s": wall,
              "standin_mean_steps": sum(e[2] for e in log) / EPISODES,
              "robot_sim_mean_steps": sum(e["steps"] for e in s["episode_log"]) / EPISODES,
              "standin_log": log, "robot_sim_log": [[e["goal"], e["steps"]]
                                                    for e in s["episode_log"]]}
    (scratch / "goal-rates.json").write_text(json.dumps(result, indent=1) + "\n")
    print("goal rates:", result)
    assert s["episodes"] == EPISODES
    assert abs(ps - pr) <= 2 * se, result


def test_learning_through_the_agent_gets_the_plants_kick_rewards_from_the_bridge(
        naodrl_bin, plant_fmu, learned_policy, scratch):
    """`naodrl robot --learn --task-reward kicking` with the agent, which reports no reward:
    the bridge judges each kick from the states by the plant's own code (`step_outcome`,
    `push_reward`). Every kick it judged is an episode the plant ended with a push, found by
    where the ball came to rest, and the judged reward is the plant's for that push."""
    # Half the goal-rate test's speed: the judge must see every state around a push, and at
    # 50 periods a second a loaded machine made the agent skip some.
    speed = SPEED / 2
    rig = Rig(scratch, naodrl_bin, plant_fmu, speed=speed, period=0.2 / speed,
              policy=learned_policy, tag="lj")
    try:
        rig.start_standin()
        agent = rig.start_agent()
        bridge = rig.start_bridge(extra=["--learn", "--task-reward", "kicking"])
        end = time.monotonic() + 300
        while rig.stats()["episodes"] < 16:
            assert time.monotonic() < end and agent.poll() is None and bridge.poll() is None
            time.sleep(0.5)
        assert stop(bridge) == 0
        plant_log = rig.stats()["episode_log"]
    finally:
        rig.close()
    b = json.loads((scratch / "bridge0.json").read_text())
    kicks = b["judge"]["kicks"]
    pushes = [e for e in plant_log if e[1] in (1, 2, 3)]  # goal, wide, stopped
    assert len(kicks) >= 8 and len(pushes) >= len(kicks) - 1, (len(kicks), len(pushes))
    for k in kicks:
        near = [e for e in pushes if math.hypot(e[4] - k["ball"][0], e[5] - k["ball"][1]) < 1.0]
        assert len(near) == 1, (k, pushes)
        e = near[0]
        assert e[0] == k["goal"], (k, e)
        assert abs(e[3] - k["reward"]) <= 1e-3 * max(1.0, abs(e[3])), (k, e)
    p = b["policy"]
    assert p["steps"] > 100 and p["held"] >= 4 * len(kicks) and p["terminals"] >= len(kicks)
    assert b["learning"] is True


def test_faults_stop_the_walk_in_time_and_the_loop_recovers(naodrl_bin, plant_fmu, scratch):
    """At the real clock (period 0.2 s, agent timeout 0.5 s): malformed and NaN commands are
    counted and change nothing; a fall and a chest press stop the walk within one control
    period; the bridge killed -> stopMove within the agent's timeout; the stand-in killed
    and restarted -> the agent reconnects and walks again; SIGINT -> stopMove, rest."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="ft")
    timings = {}
    try:
        standin = rig.start_standin()
        agent = rig.start_agent("--reconnect-max", "1.0")
        bridge = rig.start_bridge()
        assert rig.walking_after(0.0, timeout=20), "never walked"
        # Malformed and non-finite commands on the command key.
        pub = rig.z.declare_publisher(f"naodrl/robot/{rig.robot}/cmd/walk")
        for junk in (b"", b"\x00" * 12, b"not lcm at all", os.urandom(80), b"\xff" * 60):
            pub.put(junk)
        nan = walk_command_t()
        nan.seq, nan.session, nan.vx, nan.vy, nan.vtheta, nan.ttl_ms = 1, 99, math.nan, 0, 0, 600
        pub.put(nan.encode())
        t = time.monotonic()
        time.sleep(0.5)
        assert rig.walking_after(t), "the junk stopped the loop"
        # A fall: stopMove within one control period, then up again and walking.
        t_fall = rig.ctl.fall()
        ev = rig.wait_event("stopMove", t_fall)
        assert ev, "no stopMove after the fall"
        timings["fall_to_stopMove_s"] = ev[0] - t_fall
        assert rig.wait_event("goToPosture", t_fall), "the agent did not stand up again"
        assert rig.walking_after(ev[0]), "no walk after the fall"
        # The chest button.
        time.sleep(0.5)
        t_press = rig.ctl.press_chest(True)
        ev = rig.wait_event("stopMove", t_press)
        assert ev, "no stopMove after the chest press"
        timings["chest_to_stopMove_s"] = ev[0] - t_press
        time.sleep(0.3)
        t_release = rig.ctl.press_chest(False)
        assert rig.walking_after(t_release), "no walk after the release"
        # The bridge hung (SIGSTOP: its token outlives it by the 1 s lease): the agent's
        # own timeout stops the walk.
        time.sleep(0.5)
        bridge.send_signal(signal.SIGSTOP)
        t_hang = time.monotonic()
        ev = rig.wait_event("stopMove", t_hang)
        assert ev, "no stopMove after the bridge hung"
        timings["bridge_hang_to_stopMove_s"] = ev[0] - t_hang
        bridge.send_signal(signal.SIGKILL)
        bridge.wait()
        bridge = rig.start_bridge(1)
        assert rig.walking_after(ev[0], timeout=15), "no walk with the new bridge"
        # The bridge killed: its token goes with its closed socket, the walk stops.
        time.sleep(0.5)
        bridge.send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        bridge.wait()
        ev = rig.wait_event("stopMove", t_kill)
        assert ev, "no stopMove after the bridge was killed"
        timings["bridge_kill_to_stopMove_s"] = ev[0] - t_kill
        bridge = rig.start_bridge(2)
        assert rig.walking_after(ev[0], timeout=15), "no walk with the new bridge"
        # The stand-in killed and restarted on the same port.
        time.sleep(0.5)
        standin.send_signal(signal.SIGKILL)
        standin.wait()
        rig.qs.close()
        time.sleep(1.0)
        t_restart = time.monotonic()
        standin = rig.start_standin()
        ev = rig.walking_after(0.0, timeout=20)
        assert ev, "no walk after the stand-in restarted"
        timings["standin_restart_to_walk_s"] = ev[0] - t_restart
        assert agent.poll() is None
        assert stop(agent) == 0
        names = [n for _, n, _ in rig.stats()["events"]]
        assert names[:2] == ["wakeUp", "goToPosture"] and names[-2:] == ["stopMove", "rest"]
        a = json.loads((scratch / "agent.json").read_text())
        c, g = a["counters"], a["gate"]
        assert c["cmd_malformed"] == 5 and g["malformed"] == 5, a
        assert g["non_finite"] == 1 and c["bridge_gone"] >= 2, a
        assert c["falls"] == 1 and c["chest_presses"] == 1, a
        assert c["naoqi_lost"] >= 1 and c["naoqi_connects"] == 2, a
        err = (scratch / "agent.err").read_text()
        assert "NAOqi lost" in err and "Traceback" not in err
    finally:
        (scratch / "timings.json").write_text(json.dumps(timings, indent=1) + "\n")
        print("timings:", timings)
        rig.close()
    assert timings["fall_to_stopMove_s"] < 0.2, timings
    assert timings["chest_to_stopMove_s"] < 0.2, timings
    # Gate timeout 0.5 s from the last command's receipt (before the hang), a 10 ms poll.
    assert timings["bridge_hang_to_stopMove_s"] < 0.5 + 0.05, timings
    assert timings["bridge_kill_to_stopMove_s"] < 0.5 + 0.05, timings
    # Back-off at most 1 s, then wakeUp, StandInit and the next control period.
    assert timings["standin_restart_to_walk_s"] < 1.0 + 1.0, timings


def test_a_ball_from_zenoh_is_seen_then_ages_out(naodrl_bin, plant_fmu, scratch):
    """`--ball-source zenoh`: a ball published in the robot frame is in the state (rho,
    gamma as sent, ball_seen, its age in age_us); junk ball messages are counted; once the
    ball stops coming, ball_seen turns false after --ball-max-age."""
    from naodrl_naoqi.link import robot_state_t
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="zb")
    key = f"naodrl/robot/{rig.robot}/ball"
    got = []
    sub = rig.z.declare_subscriber(
        f"naodrl/robot/{rig.robot}/state",
        lambda s: got.append((time.monotonic(), robot_state_t.decode(bytes(s.payload.to_bytes())))))
    try:
        rig.start_standin()
        agent = rig.start_agent("--ball-source", "zenoh", "--ball-key", key,
                                "--ball-max-age", "0.4")
        pub = rig.z.declare_publisher(key)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            pub.put(json.dumps({"x": 1000.0, "y": 0.0, "frame": "robot"}))
            time.sleep(0.05)
        for junk in ("{", json.dumps({"x": "a", "y": 0}), json.dumps({"x": 1, "y": 2,
                                                                       "frame": "moon"})):
            pub.put(junk)
        t_last = time.monotonic()
        time.sleep(1.0)
        assert stop(agent) == 0
    finally:
        sub.undeclare()
        rig.close()
    seen = [(t, m) for t, m in got if m.ball_seen]
    assert len(seen) >= 8, len(got)
    for t, m in seen[2:]:
        assert abs(m.rho - 1000.0) < 1.0 and abs(m.gamma) < 0.1, (m.rho, m.gamma)
        # While balls come every 50 ms the observation is fresh; after the last one it ages
        # until --ball-max-age (0.4 s) and no further.
        fresh = 100_000 if t < t_last - 0.1 else 400_000
        assert 0 <= m.age_us < fresh, (t - t_last, m.age_us)
    late = [m for t, m in got if t > t_last + 0.4 + 0.25]
    assert late and not any(m.ball_seen for m in late)
    a = json.loads((scratch / "agent.json").read_text())
    assert a["counters"]["ball_msgs_bad"] == 3, a
