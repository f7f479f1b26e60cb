"""NaoPlant at any communication step, outputs in Initialization Mode, and a NaN input, all
through fmpy as installed (no patches).

The walk keeps its 0.2 s period inside the plant: it latches the command at each walk-step
boundary. So at steps of 0.1, 0.12 or 0.4 s the plant passes through the same states as the
0.2 s run at the times both grids share, with the rewards of a step summed.
"""

from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

H = 0.2
STATE = ["rho", "gamma", "phi", "psi", "robot_x", "robot_y", "robot_theta", "ball_x", "ball_y"]
REWARDS = ["reward_x", "reward_y", "reward_theta"]


def run(plant_fmu, step, stop, inputs=None, vx=None):
    start = {"seed": 5}
    if vx is not None:
        start["vx"] = vx
    return simulate_fmu(
        plant_fmu, start_values=start, input=inputs, stop_time=stop, step_size=step,
        output_interval=step,
    )


def rows_at(r, times):
    idx = [int(np.argmin(np.abs(r["time"] - t))) for t in times]
    assert np.allclose(r["time"][idx], times, atol=1e-9)
    return r[idx]


def first_done(r):
    ends = np.flatnonzero(r["done"])
    return r["time"][ends[0]] if len(ends) else r["time"][-1]


def on_the_walk_grid(reference, r, grid):
    """The times both runs share on `grid` up to the first end, each run's rows there, and the
    states checked equal: bit for bit, as the same periods with the same commands give."""
    end = min(first_done(reference), first_done(r))
    shared = np.arange(0, end + 1e-9, grid)
    a, b = rows_at(r, shared), rows_at(reference, shared)
    for n in STATE:
        assert np.array_equal(a[n], b[n]), n
    return shared, a, b


def test_fmpy_simulate_without_a_step_size_runs_the_plant_to_300_s(plant_fmu, scratch):
    out = scratch / "plant-300.csv"
    subprocess.run(
        [str(Path(sys.executable).parent / "fmpy"), "simulate", plant_fmu, "--stop-time", "300", "--output-file", str(out)],
        check=True,
    )
    r = np.genfromtxt(out, delimiter=",", names=True)
    assert r["time"][-1] == pytest.approx(300.0)
    assert len(r) > 300  # fmpy chose a step that is not the control period
    assert np.ptp(r["rho"]) > 0.0


def test_steps_of_0_1_s_latch_the_command_at_the_walk_step_boundaries(plant_fmu):
    # A command that changes every 0.1 s: 150 mm/s on the walk-step boundaries, 0 between.
    # The walk takes only the boundary values, so it runs as a constant 150 mm/s.
    times = np.arange(0, 60.0001, 0.1)
    table = np.array(
        [(t, 150.0 if k % 2 == 0 else 0.0) for k, t in enumerate(times)],
        dtype=[("time", np.float64), ("vx", np.float64)],
    )
    reference = run(plant_fmu, H, 60.0, vx=150.0)
    r = run(plant_fmu, 0.1, 60.0, inputs=table)
    shared, a, b = on_the_walk_grid(reference, r, H)
    for n in REWARDS:
        assert np.array_equal(a[n], b[n]), n
    # Between boundaries nothing moves and no reward is earned.
    mid = rows_at(r, shared[:-1] + 0.1)
    for n in STATE:
        assert np.array_equal(mid[n], b[n][:-1]), n
    assert not np.any(mid["reward_x"])


def test_steps_of_0_4_s_run_two_walk_periods_and_sum_their_rewards(plant_fmu):
    reference = run(plant_fmu, H, 60.0, vx=150.0)
    r = run(plant_fmu, 0.4, 60.0, vx=150.0)
    shared, a, b = on_the_walk_grid(reference, r, 0.4)
    for n in REWARDS:
        pairs = [reference[n][2 * m - 1] + reference[n][2 * m] for m in range(1, len(shared))]
        assert np.allclose(a[n][1:], pairs, rtol=1e-12, atol=0), n


def test_a_step_of_0_12_s_meets_the_0_2_s_run_where_the_grids_meet(plant_fmu):
    reference = run(plant_fmu, H, 30.0, vx=120.0)
    r = run(plant_fmu, 0.12, 30.0, vx=120.0)
    shared, _, _ = on_the_walk_grid(reference, r, 0.6)
    # The rewards add up to the same total by each shared time.
    ra = np.cumsum(r["reward_x"])[[int(round(t / 0.12)) for t in shared]]
    rb = np.cumsum(reference["reward_x"])[[int(round(t / H)) for t in shared]]
    assert np.allclose(ra, rb, rtol=1e-9)


def slave(fmu, name):
    unzipped = extract(fmu)
    md = read_model_description(unzipped)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(
        guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate()
    return s, vr


def test_outputs_read_in_initialization_mode_are_the_first_row_of_a_run(plant_fmu):
    s, vr = slave(plant_fmu, "init")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setInteger([vr["seed"]], [5])
    initial = s.getReal([vr[n] for n in STATE])
    s.exitInitializationMode()
    after = s.getReal([vr[n] for n in STATE])
    s.terminate()
    s.freeInstance()
    first = run(plant_fmu, H, 1.0)[0]
    assert initial == [first[n] for n in STATE]
    assert initial == after
    assert initial[0] > 0.0  # rho is the true distance, not 0


def test_a_nan_observation_reaches_the_controller_which_rejects_the_step(controller_fmu):
    s, vr = slave(controller_fmu, "nan")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    good = {"rho": 1000.0, "gamma": 5.0, "phi": 10.0, "psi": 1500.0}
    s.setReal([vr[n] for n in good], list(good.values()))
    s.doStep(0.0, H)
    # fmi2Warning, not an exception: the value is taken and the controller's guard sees it.
    s.setReal([vr["rho"]], [float("nan")])
    s.doStep(H, H)
    assert s.getReal([vr["vx"], vr["vy"], vr["vtheta"]]) == [0.0, 0.0, 0.0]
    assert s.getInteger([vr["rejected"]]) == [1]
    s.setReal([vr["rho"]], [1000.0])
    s.doStep(2 * H, H)
    assert s.getInteger([vr["rejected"]]) == [1]
    assert s.getReal([vr["vx"]]) != [0.0]
    s.terminate()
    s.freeInstance()
