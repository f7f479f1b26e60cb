"""The robot side's command gate: `controller/link`'s `PeerOrder` and `RobotCommandGate`
rewritten in Python, rule for rule, so that this agent admits and expires commands as
`naodrl robot-sim` does.

- Order is kept within one bridge session (a random id new at each bridge start, its seq
  again at 1); the sessions a new one replaced are remembered (16 of them) so that their
  stragglers cannot take over again.
- A newcomer never displaces a live session (one stray command of a test publisher or an
  old bridge would otherwise walk the robot and lock the real bridge out): a new session is
  let in only when there is none, when the current one's last command has lapsed, or when a
  bridge's liveliness token went away since it was let in (`on_bridge_gone`; the token
  carries no session id, so any leaving counts). The token coming back forgets the current
  session's sequence numbers only (`on_bridge_appeared`).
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

    def is_newcomer(self, session):
        """Whether `session` would open a new session: neither the current one nor one left."""
        return (self.current is not None and self.current[0] != session
                and session not in self.retired)

    def rewind(self):
        """Keeps the current session, forgets its sequence number (link's `rewind`)."""
        if self.current is not None:
            self.current = (self.current[0], -(2**63))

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


def live_for_us(cmd):
    """How long a command stays live after its receipt, us (link's `live_for_us`)."""
    return max(int(cmd.ttl_ms) * 1000 - max(int(cmd.age_us), 0), 0)


class CommandGate:
    """Admits decoded walk commands and says, at any monotonic time, what to walk."""

    def __init__(self, timeout_s):
        self.timeout_us = int(round(timeout_s * 1e6))
        self.order = PeerOrder()
        self.last = None  # (cmd, receipt us) to walk by; forget_command clears it
        self.held_until = None  # when the current session's last command lapses, us
        self.token_gone = False  # a bridge's token went away since the current session came
        self.stats = {k: 0 for k in ("accepted", "malformed", "non_finite", "stale_seq",
                                     "stale_session", "newcomers_refused", "bridge_restarts",
                                     "expired_on_arrival")}

    def on_bridge_appeared(self):
        self.order.rewind()

    def on_bridge_gone(self):
        self.token_gone = True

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
        if self.order.is_newcomer(cmd.session) and self.current_holds(now_us):
            self.stats["newcomers_refused"] += 1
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
        if verdict in ("new", "restart"):
            self.token_gone = False
        self.stats["accepted"] += 1
        self.last = (cmd, now_us)
        self.held_until = now_us + min(live_for_us(cmd), self.timeout_us)
        return True

    def current_holds(self, now_us):
        """Whether the current session still holds the robot: its last command (walked or
        not) is live and no bridge token went away since it was let in."""
        return not self.token_gone and self.held_until is not None and now_us <= self.held_until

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
