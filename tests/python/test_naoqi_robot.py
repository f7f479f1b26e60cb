"""The NAOqi agent against a stand-in as strict as NAOqi's documentation (issue 25): every
fall seen, the walked speeds the assumed ones, a robot without NaoDrl/StartPose, events
rather than polls, Autonomous Life, the head, reconnects, the pose after a fall, the episode
button and a stray session. Real clock (period 0.2 s); each test on its own ports. Fault
reaction times go to `timings-*.json` in the test's scratch directory and to stdout.
"""

import json
import math
import signal
import time

from naoqi_rig import FakeBridge, Relay, Rig
from procs import stop

PERIOD = 0.2


def record(scratch, name, timings):
    (scratch / f"timings-{name}.json").write_text(json.dumps(timings, indent=1) + "\n")
    print(f"timings {name}:", timings)


def events(rig, name, after=0.0):
    return [(t, a) for t, n, a in rig.stats()["events"] if n == name and t > after]


def wait_for(pred, timeout=10.0, step=0.02):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(step)
    return None


def test_every_fall_stops_the_walk_within_a_period_and_the_next_episode_starts_where_it_stands(
        naodrl_bin, plant_fmu, scratch):
    """Three falls: two with the fall manager's events (robotHasFallen is True from the
    first on, so only its event tells the second), one without events (the posture family
    shows it). Each gets stopMove within one control period, a stand-up, and a next episode
    whose pose is where the robot stands (the stand-in's true pose), not the last start."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="fa")
    states = rig.states()
    timings = {}
    bridge = None
    try:
        rig.start_standin()
        agent = rig.start_agent()
        bridge = FakeBridge(rig)
        bridge.velocity = (60.0, 0.0, 15.0)  # a circle of 0.23 m radius: stays on the field
        for k, quiet in enumerate((False, False, True)):
            assert rig.walking_after(time.monotonic() - 0.5, timeout=20), f"fall {k}: no walk"
            time.sleep(1.5)
            t_fall = rig.ctl.fall(quiet)
            ev = rig.wait_event("stopMove", t_fall)
            assert ev, f"fall {k}: no stopMove"
            timings[f"fall{k + 1}{'_quiet' if quiet else ''}_to_stopMove_s"] = ev[0] - t_fall
            bridge.velocity = (0.0, 0.0, 0.0)
            assert rig.wait_event("goToPosture", t_fall), f"fall {k}: not stood up"
            up = wait_for(lambda: rig.stats()["family"] == "Standing")
            assert up, f"fall {k}: still lying"
            time.sleep(3 * PERIOD)
            truth = rig.stats()["true_pose"]
            last = states[-1][1]
            assert math.hypot(last.odometry[0] - truth[0], last.odometry[1] - truth[1]) < 20.0, \
                (k, list(last.odometry), truth)
            assert abs((last.odometry[2] - truth[2] + 180) % 360 - 180) < 1.0, (k, truth)
            bridge.velocity = (60.0, 0.0, 15.0)
        a = json.loads(rig.ctl.report())
        assert sum(1 for e in a["events"] if e[1] == "goToPosture") >= 4
        assert stop(agent) == 0
    finally:
        if bridge:
            bridge.close()
        record(scratch, "falls", timings)
        rig.close()
    agent = json.loads((scratch / "agent.json").read_text())
    assert agent["counters"]["falls"] == 3 and agent["counters"]["naoqi_lost"] == 0, agent
    assert all(t < PERIOD for n, t in timings.items() if "quiet" not in n), timings
    # Without events the posture is read once a period, at the next state.
    assert timings["fall3_quiet_to_stopMove_s"] < 1.5 * PERIOD, timings


def test_the_walked_speeds_are_the_commanded_ones_on_each_axis(naodrl_bin, plant_fmu, scratch):
    """moveToward carries the move config whose maxima the agent normalised by: forward,
    sideways (steps out and in) and turning, the stand-in's executed speed (its gait model,
    then the plant) is the commanded one within 5 %."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="sp")
    bridge = None
    measured = {}
    try:
        rig.start_standin()
        rig.start_agent()
        bridge = FakeBridge(rig)
        for axis, v in ((0, (100.0, 0.0, 0.0)), (1, (0.0, 40.0, 0.0)), (2, (0.0, 0.0, 20.0)),
                        (1, (0.0, -50.0, 0.0))):
            bridge.velocity = v
            t0 = time.monotonic() + 1.0  # past the plant's rate limit
            time.sleep(7.0)
            ex = [e for e in rig.stats()["executed"] if e[0] > t0]
            assert len(ex) >= 20, (v, len(ex))
            mean = sum(e[1 + axis] for e in ex) / len(ex)
            measured[str(v)] = mean
            assert abs(mean - v[axis]) <= 0.05 * abs(v[axis]), (v, mean, len(ex))
            bridge.velocity = (0.0, 0.0, 0.0)
            time.sleep(0.5)
        calls = [e for e in rig.stats()["events"] if e[1] == "moveToward"]
        assert calls and all(e[2][4] for e in calls), "a moveToward without the move config"
    finally:
        if bridge:
            bridge.close()
        print("executed speeds:", measured)
        rig.close()


def test_a_robot_without_the_start_key_walks_on_events_not_polls(naodrl_bin, plant_fmu,
                                                                  scratch):
    """A robot no one wrote NaoDrl/StartPose on (ALMemory raises "Data not found"): the agent
    walks from --start-pose without losing NAOqi. Autonomous Life is disabled before the
    robot is woken. Walking, it makes at most one ALMemory call and one odometry read per
    control period. NAOqi lost (the connection cut, the robot awake and standing): the
    agent reconnects without waking it again. At exit: rest, Autonomous Life restored."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="nk")
    relay = Relay(("127.0.0.1", int(rig.url.rsplit(":", 1)[1])))
    states = rig.states()
    timings = {}
    bridge = None
    try:
        rig.start_standin("--start-key", "never")
        t_start = time.monotonic()
        agent = rig.start_agent("--start-pose=-1200,300,30", "--reconnect-max", "0.5",
                                url=relay.url)
        bridge = FakeBridge(rig)
        assert wait_for(lambda: states, timeout=20), "no state"
        first = states[0][1]
        bridge.velocity = (50.0, 0.0, 0.0)
        ev = rig.walking_after(0.0, timeout=20)
        assert ev, "never walked without the start key"
        timings["no_start_key_start_to_walk_s"] = ev[0] - t_start
        assert list(first.odometry) == [-1200.0, 300.0, 30.0], list(first.odometry)
        names = [n for _, n, _ in rig.stats()["events"]]
        assert names.index("setLifeState") < names.index("wakeUp"), names
        # The calls of 5 s of walking.
        c0, t0 = rig.stats()["calls"], time.monotonic()
        time.sleep(5.0)
        c1, dt = rig.stats()["calls"], time.monotonic() - t0
        rate = {k: (c1.get(k, 0) - c0.get(k, 0)) / dt for k in c1}
        memory = sum(r for k, r in rate.items() if k.startswith("ALMemory."))
        timings["almemory_calls_per_s"] = memory
        timings["naoqi_calls_per_s"] = sum(rate.values())
        assert memory <= 1.1 / PERIOD, rate
        assert rate.get("ALMotion.getRobotPosition", 0) <= 1.1 / PERIOD, rate
        # NAOqi lost, the robot as it was: no second wakeUp or StandInit.
        t_cut = time.monotonic()
        relay.cut()
        again = rig.walking_after(t_cut + 0.05, timeout=15)
        assert again, "no walk after the reconnect"
        timings["reconnect_to_walk_s"] = again[0] - t_cut
        assert not events(rig, "wakeUp", t_cut) and not events(rig, "goToPosture", t_cut)
        assert stop(agent, signal.SIGTERM) == 0
        tail = [(n, a) for _, n, a in rig.stats()["events"] if n != "reset"][-3:]
        assert tail == [("stopMove", []), ("rest", []), ("setLifeState", ["solitary"])], tail
    finally:
        if bridge:
            bridge.close()
        relay.close()
        record(scratch, "start", timings)
        rig.close()
    a = json.loads((scratch / "agent.json").read_text())
    assert a["counters"]["naoqi_connects"] == 2 and a["counters"]["wake_ups"] == 1, a
    err = (scratch / "agent.err").read_text()
    assert "not woken again" in err and "Traceback" not in err


def test_the_head_keeps_a_near_ball_in_view_within_its_limits(naodrl_bin, plant_fmu,
                                                               learned_policy, scratch):
    """With the learned policy walking to the ball, the head follows it: the ball is still
    seen within 0.55 m (the top camera at its rest pitch loses it beyond 0.9 m), the head
    pitched down for it, and no setAngles ever left the joints' limits."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, speed=5.0, period=PERIOD / 5,
              policy=learned_policy, tag="hd")
    states = rig.states()
    try:
        rig.start_standin()
        rig.start_agent()
        rig.start_bridge()
        near = wait_for(lambda: [m for _, m in states if m.ball_seen and m.rho < 550.0],
                        timeout=90, step=0.2)
        st = rig.stats()
    finally:
        rig.close()
    assert near, "the ball was never seen near"
    assert st["head_limit_violations"] == 0, st["head_limit_violations"]
    a = json.loads((scratch / "agent.json").read_text())
    assert a["head_moves"] > 10, a


def test_the_episode_button_is_a_head_sensor_and_the_chest_does_nothing(naodrl_bin, plant_fmu,
                                                                       scratch):
    """The front head tactile sensor ends the episode and stops the walk within a period;
    its release starts the next. The chest button (which on NAO 2.x speaks, toggles
    Autonomous Life or shuts down) ends nothing."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="bt")
    timings = {}
    bridge = None
    try:
        rig.start_standin()
        rig.start_agent()
        bridge = FakeBridge(rig)
        bridge.velocity = (50.0, 0.0, 0.0)
        assert rig.walking_after(0.0, timeout=20)
        time.sleep(0.5)
        t = rig.ctl.press_chest(True)
        rig.ctl.press_chest(False)
        time.sleep(0.5)
        assert not events(rig, "stopMove", t), "a chest press stopped the walk"
        t = rig.ctl.touch("FrontTactilTouched", True)
        ev = rig.wait_event("stopMove", t)
        assert ev, "no stopMove at the head sensor"
        timings["head_button_to_stopMove_s"] = ev[0] - t
        t = rig.ctl.touch("FrontTactilTouched", False)
        assert rig.walking_after(t), "no walk after the release"
    finally:
        if bridge:
            bridge.close()
        record(scratch, "button", timings)
        rig.close()
    a = json.loads((scratch / "agent.json").read_text())
    assert a["counters"]["button_presses"] == 1 and a["counters"]["episodes_ended"] == 1, a
    assert timings["head_button_to_stopMove_s"] < PERIOD, timings


def test_one_stray_command_of_another_session_neither_walks_nor_locks_the_bridge_out(
        naodrl_bin, plant_fmu, scratch):
    """While the bridge's session is live, one walk command of another session id (at full
    speed) is refused; the bridge's commands go on being accepted and walk."""
    rig = Rig(scratch, naodrl_bin, plant_fmu, tag="st")
    bridge = None
    try:
        rig.start_standin()
        rig.start_agent()
        bridge = FakeBridge(rig)
        bridge.velocity = (50.0, 0.0, 0.0)
        assert rig.walking_after(0.0, timeout=20)
        time.sleep(0.5)
        t = time.monotonic()
        bridge.send((1000.0, 0.0, 0.0), session=4242, ttl_ms=500)
        time.sleep(1.5)
        stray = events(rig, "moveToward", t)
        assert all(a[0] < 0.9 for _, a in stray), stray
        assert not events(rig, "stopMove", t), "the walk stopped"
        walked = [e for e in rig.stats()["executed"] if e[0] > t + 0.5]
        assert len(walked) >= 4, "the bridge was locked out"
    finally:
        if bridge:
            bridge.close()
        rig.close()
    g = json.loads((scratch / "agent.json").read_text())["gate"]
    assert g["newcomers_refused"] == 1 and g["stale_session"] == 0, g


def test_the_gate_lets_a_new_session_in_only_when_the_current_one_is_gone():
    """gate.py, as the link's gate.rs: a newcomer is refused while the current session's
    last command is live; let in after it lapsed or after a bridge token left; a replaced
    session is never let in again."""
    from naodrl_naoqi.gate import CommandGate
    from naodrl_naoqi.link import walk_command_t

    def cmd(session, seq, vx=100.0, ttl_ms=300):
        c = walk_command_t()
        c.session, c.seq, c.vx, c.ttl_ms = session, seq, vx, ttl_ms
        return c

    ms = 1000
    g = CommandGate(0.5)
    assert g.on_command(cmd(7, 1), 0)
    assert not g.on_command(cmd(9, 1, 999.0), 100 * ms)
    assert g.velocity(100 * ms)[0] == 100.0
    g.on_bridge_appeared()  # forgets the numbers, not the session
    assert not g.on_command(cmd(9, 2, 999.0), 150 * ms)
    assert g.on_command(cmd(7, 1), 200 * ms)
    # Lapsed (300 ms after the last receipt): the newcomer is let in, 7 is stale for good.
    assert g.on_command(cmd(9, 3, 999.0), 501 * ms)
    assert not g.on_command(cmd(7, 2), 600 * ms)
    # A bridge's token left: the next newcomer is let in at once.
    g.on_bridge_gone()
    assert g.on_command(cmd(11, 1, 5.0), 601 * ms)
    assert g.velocity(602 * ms)[0] == 5.0
    assert (g.stats["newcomers_refused"], g.stats["stale_session"],
            g.stats["bridge_restarts"]) == (2, 1, 2)


def test_the_head_limits_are_the_documented_table():
    """head.py: HeadYaw +-119.5 deg; HeadPitch -38.5..29.5 deg at yaw 0, the table's rows
    exact, linear between them; tracking targets are clipped into them."""
    from naodrl_naoqi import head
    rad = math.radians
    for yaw, lo, hi in head.PITCH_TABLE:
        for s in (1, -1):
            got = head.pitch_limits(rad(s * yaw))
            assert abs(got[0] - rad(lo)) < 1e-12 and abs(got[1] - rad(hi)) < 1e-12
    mid = head.pitch_limits(rad(75.0))
    assert abs(mid[1] - rad((17.2 + 11.5) / 2)) < 1e-12
    assert head.centre_on((rad(110.0), 0.0), (rad(30.0), rad(40.0))) == (
        rad(119.5), rad(18.9))
    assert head.within(*head.HOME) and not head.within(0.0, rad(30.0))
