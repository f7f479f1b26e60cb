"""The two FMUs from outside, through fmpy: validation, each FMU simulated alone, misuse of the
FMI calling sequence, instances stepped from two threads, and `naodrl simulate` against fmpy's
simulate_fmu.
"""

import math
import subprocess
import threading

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

H = 0.2  # control period (s)


# ---------------------------------------------------------------- helpers


def enumeration_items(md):
    """Enumeration variable name -> {item name: value}, from the model description."""
    return {
        v.name: {i.name: int(i.value) for i in v.declaredType.items}
        for v in md.modelVariables
        if v.type == "Enumeration"
    }


def item(fmu, variable, name):
    """The Integer value fmpy must set for item `name` of an Enumeration variable."""
    return enumeration_items(read_model_description(fmu))[variable][name]


class Slave:
    """An FMU2Slave of an extracted FMU with its value references by name."""

    def __init__(self, unzipdir, name="slave"):
        md = read_model_description(unzipdir)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.items = enumeration_items(md)
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()

    def start(self, reals=None, integers=None, strings=None, enums=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for k, v in (enums or {}).items():
            self.fmu.setInteger([self.vr[k]], [self.items[k].get(v, 0)])
        for k, v in (reals or {}).items():
            self.fmu.setReal([self.vr[k]], [v])
        for k, v in (integers or {}).items():
            self.fmu.setInteger([self.vr[k]], [v])
        for k, v in (strings or {}).items():
            self.fmu.setString([self.vr[k]], [v])
        self.fmu.exitInitializationMode()
        return self

    def reals(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set_reals(self, names, values):
        self.fmu.setReal([self.vr[n] for n in names], list(values))

    def close(self):
        self.fmu.freeInstance()


OBS = ["rho", "gamma", "phi", "psi", "reward_x", "reward_y", "reward_theta"]
CMD = ["vx", "vy", "vtheta"]


@pytest.fixture(scope="module")
def unzipped(controller_fmu, plant_fmu, tmp_path_factory):
    """Both FMUs extracted once: {'controller': dir, 'plant': dir}."""
    root = tmp_path_factory.mktemp("unzipped")
    return {
        "controller": extract(controller_fmu, unzipdir=str(root / "c")),
        "plant": extract(plant_fmu, unzipdir=str(root / "p")),
    }


def synthetic_inputs(steps, done_every):
    """Observations of a robot walking at a ball, a done pulse every `done_every` steps."""
    dtype = [("time", np.float64)] + [(n, np.float64) for n in OBS] + [("done", np.bool_)]
    rows = []
    for k in range(steps):
        done = k % done_every == done_every - 1
        rho = 1000.0 - 30.0 * (k % done_every)
        gamma = 25.0 * math.sin(0.37 * k)
        phi = 60.0 * math.cos(0.11 * k)
        reward = 80.0 if done else -(rho / 2000 + abs(phi) / 90 + abs(gamma) / 90)
        rows.append((k * H, rho, gamma, phi, 1500.0, reward, reward, reward, done))
    return np.array(rows, dtype=dtype)


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize("which", ["controller_fmu", "plant_fmu"])
def test_fmpy_validate_finds_no_problems(which, request):
    path = request.getfixturevalue(which)
    assert validate_fmu(path) == []


# ---------------------------------------------------------------- each FMU alone


def test_plant_alone_walks_at_the_ball_and_runs_episodes(plant_fmu):
    r = simulate_fmu(
        plant_fmu,
        start_values={"vx": 100.0, "seed": 1},
        stop_time=60.0,
        step_size=H,
        output_interval=H,
    )
    assert len(r) == 301
    done = np.nonzero(r["done"])[0]
    assert len(done) >= 3, "walking straight on should end an episode every ~10 s"
    # Walking at the ball: rho falls by about vx H per step once the walk is up to speed.
    first = r["rho"][: done[0]]
    assert np.all(np.diff(first[:15]) < 0), first[:15]
    assert first[0] - first[10] > 150.0
    for k in done:
        # done lasts one step; the next step is a fresh episode with zero rewards.
        assert not r["done"][k + 1]
        assert r["reward_x"][k + 1] == 0.0
        assert r["episode_time"][k + 1] == 0.0
        assert r["episode"][k + 1] == r["episode"][k] + 1
        assert 900.0 < r["rho"][k + 1] < 1100.0  # the start annulus, within perception noise
        assert r["episode_steps"][k] == round(r["episode_time"][k] / H)
        assert r["end_cause"][k] != 0
    # episode advances only at episode starts.
    assert r["episode"][-1] == len(done) - (1 if done[-1] == len(r) - 1 else 0)


def test_controller_alone_commands_in_range_counts_episodes_and_decays_epsilon(controller_fmu):
    inputs = synthetic_inputs(300, done_every=25)
    eps0, dec, max_ep = 0.8, 30.0, 20
    r = simulate_fmu(
        controller_fmu,
        start_values={
            "scheme": item(controller_fmu, "scheme", "NeASh"),
            "epsilon0": eps0,
            "dec": dec,
            "max_episodes": max_ep,
            "seed": 4,
        },
        input=inputs,
        stop_time=299 * H,
        step_size=H,
        output_interval=H,
    )
    assert len(r) == 300
    assert np.all((0 <= r["vx"]) & (r["vx"] <= 120))
    assert np.all((-70 <= r["vy"]) & (r["vy"] <= 70))
    assert np.all((-30 <= r["vtheta"]) & (r["vtheta"] <= 30))
    # Row k shows the step that read input row k-1.
    pulses = np.cumsum(inputs["done"])
    assert np.array_equal(r["episode"][1:], pulses[:-1])
    assert r["episode"][-1] == 11
    expected = eps0 * np.exp(-dec * r["episode"] / max_ep)
    assert np.allclose(r["epsilon"], expected, rtol=1e-12, atol=0)
    # The done step returns the zero command; learning happened in between.
    after_done = np.nonzero(inputs["done"][:-1])[0] + 1
    assert np.all(r["vx"][after_done] == 0) and np.all(r["vtheta"][after_done] == 0)
    assert r["updates"][-1] > 250
    assert np.all(r["rejected"] == 0)
    assert len(np.unique(r["vtheta"])) > 3, "the commands never varied"


# ---------------------------------------------------------------- misuse


def fresh_plant_steps(unzipdir):
    """A fresh instance in this process still works: three steps at vx = 100."""
    p = Slave(unzipdir, "fresh").start(integers={"seed": 2})
    rho = []
    for k in range(3):
        p.set_reals(CMD, [100.0, 0.0, 0.0])
        p.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        rho.append(p.reals(["rho"])[0])
    p.fmu.terminate()
    p.close()
    assert 900 < rho[0] < 1100 and rho[2] < rho[0]


def misuse_cases():
    def step_before_exit(s):
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)

    def enter_twice(s):
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.enterInitializationMode()

    def set_output(s):
        s.start()
        s.set_reals(["rho"], [5.0])

    def unknown_reference_get(s):
        s.start()
        s.fmu.getReal([9999])

    def unknown_reference_set(s):
        s.start()
        s.fmu.setReal([9999], [1.0])

    def nan_parameter(s):
        s.start(reals={"noise": float("nan")})

    def step_after_terminate(s):
        s.start()
        s.fmu.terminate()
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)

    def negative_step_size(s):
        s.start()
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=-0.2)

    def bad_task(s):
        s.start(enums={"task": "golf"})  # no such item: the value 0 is out of range

    return [
        step_before_exit,
        enter_twice,
        set_output,
        unknown_reference_get,
        unknown_reference_set,
        nan_parameter,
        step_after_terminate,
        negative_step_size,
        bad_task,
    ]


@pytest.mark.parametrize("case", misuse_cases(), ids=lambda f: f.__name__)
def test_misuse_raises_and_the_process_lives_on(case, unzipped):
    s = Slave(unzipped["plant"], case.__name__)
    try:
        with pytest.raises(FMICallException):
            case(s)
    finally:
        s.close()
    fresh_plant_steps(unzipped["plant"])


# ---------------------------------------------------------------- threads


def closed_loop(dirs, seed, steps, out):
    """Controller against plant for `steps` steps; appends every signal to `out`."""
    c = Slave(dirs["controller"], f"c{seed}").start(
        integers={"seed": seed, "max_episodes": 30}, enums={"scheme": "NeASh"}
    )
    p = Slave(dirs["plant"], f"p{seed}").start(integers={"seed": seed + 100})
    done_vr = p.vr["done"]
    for k in range(steps):
        obs = p.reals(OBS)
        done = p.fmu.getBoolean([done_vr])
        c.set_reals(OBS, obs)
        c.fmu.setBoolean([c.vr["done"]], done)
        c.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        cmd = c.reals(CMD + ["epsilon"])
        p.set_reals(CMD, cmd[:3])
        p.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        out.append(tuple(obs) + tuple(done) + tuple(cmd))
    c.fmu.terminate()
    p.fmu.terminate()
    c.close()
    p.close()


def test_two_loops_in_two_threads_equal_the_loops_run_one_after_the_other(unzipped):
    steps = 400
    sequential = {1: [], 2: []}
    for seed in sequential:
        closed_loop(unzipped, seed, steps, sequential[seed])
    threaded = {1: [], 2: []}
    threads = [
        threading.Thread(target=closed_loop, args=(unzipped, seed, steps, threaded[seed]))
        for seed in threaded
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(threaded[1]) == len(threaded[2]) == steps
    assert threaded == sequential
    assert sequential[1] != sequential[2], "the two seeds gave one loop"
    assert sum(row[7] for row in sequential[1]) >= 2, "no episode ended in 400 steps"


# ---------------------------------------------------------------- naodrl simulate vs fmpy


def read_naodrl_csv(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=np.float64)


def assert_same_columns(ours, theirs):
    # naodrl writes the outputs in modelDescription order, fmpy groups them by type.
    names = theirs.dtype.names
    assert sorted(ours.dtype.names) == sorted(names)
    assert len(ours) == len(theirs)
    for n in names:
        a = ours[n]
        b = theirs[n].astype(np.float64)
        assert np.array_equal(a, b), f"column {n} differs first at row {np.argmax(a != b)}"


def test_naodrl_simulate_of_the_plant_matches_fmpy_to_the_last_digit(
    plant_fmu, naodrl_bin, scratch
):
    steps = 301  # 60 s
    dtype = [("time", np.float64), ("vx", np.float64), ("vy", np.float64), ("vtheta", np.float64)]
    t = np.arange(steps) * H
    inputs = np.array(
        [(t[k], 60 + 60 * math.sin(0.05 * k), 30 * math.cos(0.13 * k), 20 * math.sin(0.3 * k))
         for k in range(steps)],
        dtype=dtype,
    )
    csv = scratch / "plant-input.csv"
    with open(csv, "w") as f:
        f.write("time,vx,vy,vtheta\n")
        for row in inputs:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    out = scratch / "plant-naodrl.csv"
    subprocess.run(
        [str(naodrl_bin), "simulate", plant_fmu, "--stop-time", "60", "--step-size", "0.2",
         "--input", str(csv), "--set", "seed=3", "--out", str(out)],
        check=True,
    )
    theirs = simulate_fmu(
        plant_fmu,
        start_values={"seed": 3},
        input=inputs,
        stop_time=60.0,
        step_size=H,
        output_interval=H,
    )
    ours = read_naodrl_csv(out)
    assert_same_columns(ours, theirs)
    assert theirs["done"].sum() >= 1


def test_naodrl_simulate_of_the_controller_matches_fmpy(controller_fmu, naodrl_bin, scratch):
    inputs = synthetic_inputs(200, done_every=30)
    csv = scratch / "controller-input.csv"
    with open(csv, "w") as f:
        f.write(",".join(inputs.dtype.names) + "\n")
        for row in inputs:
            f.write(",".join(str(x).lower() if isinstance(x, np.bool_) else repr(float(x))
                             for x in row) + "\n")
    out = scratch / "controller-naodrl.csv"
    stop = repr(199 * H)
    subprocess.run(
        [str(naodrl_bin), "simulate", controller_fmu, "--stop-time", stop, "--step-size", "0.2",
         "--input", str(csv), "--set", "seed=9", "--set", "scheme=CoSh", "--out", str(out)],
        check=True,
    )
    theirs = simulate_fmu(
        controller_fmu,
        start_values={"seed": 9, "scheme": item(controller_fmu, "scheme", "CoSh")},
        input=inputs,
        stop_time=199 * H,
        step_size=H,
        output_interval=H,
    )
    assert_same_columns(read_naodrl_csv(out), theirs)
