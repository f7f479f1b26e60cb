"""The robot side's command gate: `controller/link`'s `PeerOrder` and `RobotCommandGate`
rewritten in Python, rule for rule, so that this agent admits and expires commands as
`naodrl robot-sim` does.

- Order is kept within one bridge session (a random id new at each bridge start, its seq
  again at 1): a new session is let in at its first command, the sessions it replaced are
  remembered (16 of them) so that their stragglers cannot take over again; the bridge's
  liveliness token coming back forgets the current order (`on_bridge_appeared`).
- Time is this process's monotonic clock at receipt (us). A command lives for
  `ttl_ms * 1000 - max(age_us, 0)` us after its receipt (never negative; 0: refused on
  arrival), and with no accepted command for `timeout_s` the gate says stop.
- Non-finite velocities are refused. Every refusal is counted by its reason.
"""

import math
from collections import deque

RETIRED = 16


class PeerOrder:
    """Sessions and sequence numbers of one sender (link's peer.rs)."""

    def __init__(self):
        self.current = None
        self.retired = deque(maxlen=RETIRED)

    def check(self, session, seq):
        """One of 'next', 'new', 'restart', 'duplicate', 'out_of_order', 'stale_session'."""
        if session in self.retired:
            return "stale_session"
        if self.current is None:
            self.current = (session, seq)
            return "new"
        cur, last = self.current
        if cur == session:
            if seq == last:
                return "duplicate"
            if seq < last:
                return "out_of_order"
            self.current = (session, seq)
            return "next"
        self.retired.append(cur)
        self.current = (session, seq)
        return "restart"

    def forget(self):
        """The sender's liveliness token came back: its next message starts afresh."""
        had = self.current is not None
        self.current = None
        return had


def live_for_us(cmd):
    """How long a command stays live after its receipt, us (link's `live_for_us`)."""
    return max(int(cmd.ttl_ms) * 1000 - max(int(cmd.age_us), 0), 0)


class CommandGate:
    """Admits decoded walk commands and says, at any monotonic time, what to walk."""

    def __init__(self, timeout_s):
        self.timeout_us = int(round(timeout_s * 1e6))
        self.order = PeerOrder()
        self.last = None  # (cmd, receipt us)
        self.stats = {k: 0 for k in ("accepted", "malformed", "non_finite", "stale_seq",
                                     "stale_session", "bridge_restarts",
                                     "expired_on_arrival")}

    def on_bridge_appeared(self):
        self.order.forget()

    def on_malformed(self):
        self.stats["malformed"] += 1

    def on_command(self, cmd, now_us):
        """True if `cmd` is admitted."""
        if not all(math.isfinite(v) for v in (cmd.vx, cmd.vy, cmd.vtheta)):
            self.stats["non_finite"] += 1
            return False
        if live_for_us(cmd) == 0:
            self.stats["expired_on_arrival"] += 1
            return False
        verdict = self.order.check(cmd.session, cmd.seq)
        if verdict in ("duplicate", "out_of_order"):
            self.stats["stale_seq"] += 1
            return False
        if verdict == "stale_session":
            self.stats["stale_session"] += 1
            return False
        if verdict == "restart":
            self.stats["bridge_restarts"] += 1
        self.stats["accepted"] += 1
        self.last = (cmd, now_us)
        return True

    def state(self, now_us):
        """'idle', 'active', 'expired' or 'timed_out' (link's `GateState`)."""
        if self.last is None:
            return "idle"
        cmd, rx = self.last
        age = now_us - rx
        if age >= self.timeout_us:
            return "timed_out"
        if age > live_for_us(cmd):
            return "expired"
        return "active"

    def velocity(self, now_us):
        """(vx mm/s, vy mm/s, vtheta deg/s) to walk now: the live command's, else None."""
        if self.state(now_us) != "active":
            return None
        cmd = self.last[0]
        return (cmd.vx, cmd.vy, cmd.vtheta)

    def forget_command(self):
        """Drops the last command (the walk was stopped for a fall or an episode end): only
        a fresh command walks again."""
        self.last = None
