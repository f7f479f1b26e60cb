"""The NAOqi tests' rig: a stand-in, an agent and a bridge on private ports, and helpers.

Times of the stand-in's calls are its `time.monotonic()`, the machine-wide CLOCK_MONOTONIC,
so they compare with the test's. `Relay` is a TCP relay between the agent and the stand-in
whose connections a test can cut: NAOqi lost while the robot stays as it was.
"""

import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from procs import stop

qi = pytest.importorskip("qi")
zenoh = pytest.importorskip("zenoh")

ROOT = Path(__file__).resolve().parents[2]
AGENT_DIR = ROOT / "tools" / "naoqi-agent"
sys.path.insert(0, str(AGENT_DIR))

from naodrl_naoqi.link import robot_state_t, walk_command_t  # noqa: E402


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
        self.undeclare = []

    def start_standin(self, *extra):
        self.n += 1
        p = popen([sys.executable, "-m", "naodrl_naoqi.standin", "--listen", self.url,
                   "--fmu", self.fmu, "--speed", str(self.speed),
                   "--stats", str(self.d / f"standin{self.n}.json"), *extra],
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

    def start_agent(self, *extra, url=None):
        p = popen([sys.executable, "-m", "naodrl_naoqi.agent", "--url", url or self.url,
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

    def states(self):
        """A live list of (monotonic s, robot_state_t) the agent publishes from now on."""
        got = []
        sub = self.z.declare_subscriber(
            f"naodrl/robot/{self.robot}/state",
            lambda s: got.append((time.monotonic(),
                                  robot_state_t.decode(bytes(s.payload.to_bytes())))))
        self.undeclare.append(sub)
        return got

    def close(self):
        for x in self.undeclare:
            x.undeclare()
        for p in self.procs:
            stop(p)
        if self.qs:
            self.qs.close()
        self.z.close()




class FakeBridge:
    """A bridge as far as the agent can tell: the bridge's liveliness token and a walk
    command every 0.1 s (ttl 0.6 s) of `velocity`, which the test sets."""

    def __init__(self, rig, session=77):
        self.velocity = (0.0, 0.0, 0.0)
        self.session, self.seq = session, 0
        self.token = rig.z.liveliness().declare_token(f"naodrl/robot/{rig.robot}/alive/bridge")
        self.pub = rig.z.declare_publisher(f"naodrl/robot/{rig.robot}/cmd/walk")
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def send(self, v, session=None, ttl_ms=600):
        self.seq += 1
        c = walk_command_t()
        c.seq, c.session = self.seq, self.session if session is None else session
        c.vx, c.vy, c.vtheta = v
        c.ttl_ms = ttl_ms
        self.pub.put(c.encode())

    def _run(self):
        while not self.done.wait(0.1):
            self.send(self.velocity)

    def close(self):
        self.done.set()
        self.thread.join()
        self.pub.undeclare()
        self.token.undeclare()


class Relay:
    """A TCP relay on a free loopback port to `upstream` (host, port); `cut()` closes every
    connection through it (the agent's NAOqi connection lost, the robot untouched)."""

    def __init__(self, upstream):
        self.upstream = upstream
        self.server = socket.socket()
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(8)
        self.url = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.socks, self.lock = [], threading.Lock()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                a, _ = self.server.accept()
                b = socket.create_connection(self.upstream)
            except OSError:
                return
            with self.lock:
                self.socks += [a, b]
            for x, y in ((a, b), (b, a)):
                threading.Thread(target=self._pump, args=(x, y), daemon=True).start()

    @staticmethod
    def _pump(src, dst):
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                dst.sendall(data)
        except OSError:
            pass
        for x in (src, dst):
            try:
                x.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def cut(self):
        with self.lock:
            socks, self.socks = self.socks, []
        for x in socks:
            try:
                x.shutdown(socket.SHUT_RDWR)
                x.close()
            except OSError:
                pass

    def close(self):
        self.server.close()
        self.cut()
