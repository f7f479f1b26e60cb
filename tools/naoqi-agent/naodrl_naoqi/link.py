"""The agent's zenoh side: the keys, the session and the wire types of `controller/link`.

- Keys: `naodrl/robot/<id>/state` (robot_state_t, published), `.../cmd/walk`
  (walk_command_t, subscribed), liveliness tokens `.../alive/robot` (declared) and
  `.../alive/bridge` (watched).
- Payloads are LCM, through the lcm-gen 1.5.3 classes of `controller/link/lcm/*.lcm` that
  `tools/naoqi-agent/gen-lcm` writes into `lcmgen/` (setup runs it; a test compares them
  with a fresh generation).
- The session is naodrl's loopback default (`controller/link/src/session.rs`): a peer that
  listens on the meeting endpoint if it is free, else on a port of its own and connects to
  it; multicast off, multihop gossip on, 1 s lease. `--zenoh-config FILE` replaces it.
- Zenoh's callbacks run on zenoh's threads: they only put (kind, payload, receipt time)
  into a queue; the agent's loop does the rest, so no lock is shared with NAOqi calls.
"""

import json
import queue
import time

import zenoh

from .lcmgen.naodrl import robot_state_t, walk_command_t  # noqa: F401  (re-exported)

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
FORBIDDEN = set("/*$?#")


def check_id(robot):
    """The robot id is one chunk of a key (link's `keys::check_id`)."""
    if not robot or any(c in FORBIDDEN or c.isspace() for c in robot):
        raise ValueError(f"robot id {robot!r} must be non-empty, without / * $ ? # or spaces")
    return robot


def keys(robot):
    """The robot's key expressions."""
    base = f"naodrl/robot/{check_id(robot)}"
    return {"state": f"{base}/state", "cmd": f"{base}/cmd/walk",
            "alive_robot": f"{base}/alive/robot", "alive_bridge": f"{base}/alive/bridge"}


def peer_config(listen, connect, lease_ms=1000):
    """A zenoh peer configured as naodrl's loopback default."""
    return {
        "mode": "peer",
        "listen": {"endpoints": list(listen), "exit_on_failure": True},
        "connect": {"endpoints": list(connect), "exit_on_failure": False, "timeout_ms": 2000,
                    "retry": {"period_init_ms": 100, "period_max_ms": 1000,
                              "period_increase_factor": 2.0}},
        "scouting": {"multicast": {"enabled": False},
                     "gossip": {"enabled": True, "multihop": True}},
        "transport": {"link": {"tx": {"lease": lease_ms, "keep_alive": 4}}},
    }


def open_session(endpoint=None, config_file=None):
    """Opens the session: the file's configuration, else the loopback default on `endpoint`."""
    if config_file:
        return zenoh.open(zenoh.Config.from_file(str(config_file)))
    ep = endpoint or DEFAULT_ENDPOINT
    try:
        return zenoh.open(zenoh.Config.from_json5(json.dumps(peer_config([ep], []))))
    except zenoh.ZError:
        conf = peer_config(["tcp/127.0.0.1:0"], [ep])
        return zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))


class Link:
    """The declared publisher, subscribers and token of one robot; events in `self.inbox`."""

    def __init__(self, session, robot, ball_key=None):
        self.session = session
        self.keys = keys(robot)
        self.inbox = queue.Queue()
        self.publisher = session.declare_publisher(
            self.keys["state"], congestion_control=zenoh.CongestionControl.DROP,
            priority=zenoh.Priority.REAL_TIME, express=True)
        self._cmd = session.declare_subscriber(
            self.keys["cmd"], lambda s: self._put("cmd", s))
        self._bridge = session.liveliness().declare_subscriber(
            self.keys["alive_bridge"], self._on_bridge, history=True)
        self._ball = None
        if ball_key:
            self._ball = session.declare_subscriber(ball_key, lambda s: self._put("ball", s))
        self.token = session.liveliness().declare_token(self.keys["alive_robot"])

    def _put(self, kind, sample):
        self.inbox.put((kind, bytes(sample.payload.to_bytes()), time.monotonic_ns() // 1000))

    def _on_bridge(self, sample):
        kind = "bridge_up" if sample.kind == zenoh.SampleKind.PUT else "bridge_gone"
        self.inbox.put((kind, b"", time.monotonic_ns() // 1000))

    def publish(self, state):
        self.publisher.put(state.encode())

    def close(self):
        for x in (self.token, self._cmd, self._bridge, self._ball, self.publisher):
            if x is not None:
                try:
                    x.undeclare()
                except Exception:  # noqa: BLE001  (already gone with the session)
                    pass
