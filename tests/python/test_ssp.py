"""The closed loop as an SSP file (`naodrl export-ssp`), run by fmpy's SSP master.

fmpy's `simulate_ssp` reads the ParameterBindings of the SSD but does not apply them. The file
carries the scheme anyway: the FMUs inside it hold the scenario's values as their own start
values (modelDescription.xml and resources/start-values.txt, applied by the binaries at
instantiation). So fmpy runs the file as it comes, unpatched and with no `parameter_set`.

Under fmpy's Jacobi master, each component steps on the other's outputs of the previous step,
so the plant gets each command one control period late; episodes and learning go on.
"""

import math
import os
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

import fmpy.ssp.simulation as ssp_simulation
from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, ns, read_ssd, validate_tree

from conftest import ROOT

STOP_TIME = 600.0
STEP = 0.2
DEC = 29.0  # NeASh-SrcHQ's dec in scenarios/kicking-2d.toml
MAX_EPISODES = 2000  # the scenario's episodes, the controller's max_episodes
# On the authors' plant DRL-Ind scores almost nothing in its first hundreds of episodes; under
# fmpy's Jacobi master (one step of delay) NeASh-SrcHQ scores from its source: 1 of its first 20
# at this seed (about 21 % over 1000 episodes under our master).
FIRST_EPISODES = 20
FIRST_GOALS = 1


@pytest.fixture(scope="module")
def ssp(naodrl_bin, tmp_path_factory):
    """The exported file."""
    base = os.environ.get("NAODRL_SCRATCH")
    out = (Path(base) if base else tmp_path_factory.mktemp("ssp")) / "loop.ssp"
    subprocess.run(
        [
            str(naodrl_bin),
            "export-ssp",
            str(ROOT / "scenarios" / "kicking-2d.toml"),
            "--scheme",
            "NeASh-SrcHQ",
            "--out",
            str(out),
        ],
        check=True,
    )
    return str(out)


def bound_parameters(path):
    """The SSD's ParameterBindings as fmpy's `parameter_set`: "component.name" = value."""
    ssd = read_ssd(path)  # validates SystemStructure.ssd against the SSP 1.0 schema
    merged = ParameterSet(name="bindings")
    for component in find_components(ssd.system):
        for binding in component.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    merged.parameters.append(
                        Parameter(name=f"{component.name}.{p.name}", type=p.type, value=p.value)
                    )
    return merged


def test_the_ssp_holds_the_ssd_and_both_fmus_and_validates(ssp):
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
        assert {"SystemStructure.ssd", "resources/DrlController.fmu", "resources/NaoPlant.fmu"} <= names
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    # The inline ParameterSets are only laxly checked by the SSD schema: check them against
    # the SSV schema too.
    sets = root.findall(".//ssd:ParameterValues/ssv:ParameterSet", namespaces=ns)
    assert len(sets) == 2
    for s in sets:
        validate_tree(etree.ElementTree(s).getroot(), "SystemStructureParameterValues.xsd")
    ssd = read_ssd(ssp)
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    plant_out = ["rho", "gamma", "phi", "psi", "reward_x", "reward_y", "reward_theta", "done", "truncated", "rolling"]
    expected = {("plant", n, "controller", n) for n in plant_out}
    expected |= {("controller", n, "plant", n) for n in ["vx", "vy", "vtheta"]}
    assert conns == expected
    params = {p.name: (p.type, p.value) for p in bound_parameters(ssp).parameters}
    assert params["controller.scheme"] == ("Enumeration", "NeASh")
    assert params["controller.dec"] == ("Real", "29.0")
    assert params["plant.noise"] == ("Real", "0.01")
    assert "controller.policy_out" not in params


def test_the_fmus_inside_carry_the_scheme_as_their_own_start_values(ssp):
    with zipfile.ZipFile(ssp) as z:
        with zipfile.ZipFile(z.open("resources/DrlController.fmu")) as fmu:
            own = fmu.read("resources/start-values.txt").decode()
            md = etree.fromstring(fmu.read("modelDescription.xml"))
    assert 'scheme = "NeASh"\n' in own and "dec = 29.0\n" in own, own
    scheme = md.find(".//ScalarVariable[@name='scheme']/Enumeration")
    assert scheme.get("declaredType") == "Scheme"
    items = {i.get("name"): i.get("value") for i in md.iterfind(".//SimpleType[@name='Scheme']//Item")}
    assert scheme.get("start") == items["NeASh"]
    assert md.find(".//ScalarVariable[@name='dec']/Real").get("start") == "29.0"


def test_fmpy_runs_the_loop_unpatched_as_the_chosen_scheme(ssp):
    r = ssp_simulation.simulate_ssp(ssp, stop_time=STOP_TIME, step_size=STEP)
    assert len(r) == pytest.approx(STOP_TIME / STEP, abs=1)

    # The loop is closed: every row, each input holds the output it is connected to.
    for name in ["rho", "gamma", "phi", "psi", "reward_x", "done", "rolling"]:
        assert np.array_equal(r[f"controller.{name}"], r[f"plant.{name}"]), name
    for name in ["vx", "vy", "vtheta"]:
        assert np.array_equal(r[f"plant.{name}"], r[f"controller.{name}"]), name
    assert np.ptp(r["plant.rho"]) > 100.0  # the robot moves relative to the ball
    assert np.count_nonzero(r["controller.vx"]) > len(r) // 2

    # Episodes complete, and the controller counts the same ones (it sees done a step late).
    plant_episodes = int(r["plant.episode"][-1])
    ctrl_episodes = r["controller.episode"].astype(int)
    assert plant_episodes >= 10, plant_episodes
    assert plant_episodes - 1 <= ctrl_episodes[-1] <= plant_episodes
    assert np.all(np.diff(r["plant.episode"]) >= 0)
    assert int(np.count_nonzero(r["plant.done"])) == pytest.approx(plant_episodes, abs=1)

    # Learning: one SARSA update per step but the first of each episode and the periods of a
    # kicked ball's roll (the authors' roll-out: an action is chosen, nothing learned), none
    # rejected.
    updates = r["controller.updates"].astype(int)
    rolling = int(np.count_nonzero(r["plant.rolling"]))
    assert rolling > plant_episodes, rolling  # every push rolls for several periods
    assert np.all(np.diff(updates) >= 0)
    assert len(r) - rolling - 2 * plant_episodes - 2 <= updates[-1] <= len(r) - rolling, (
        updates[-1], len(r), rolling)
    assert r["controller.rejected"][-1] == 0

    # The scheme's parameters reached the controller: NeASh's beta (the default scheme, Ind,
    # has none) and both schedules decay as exp(-dec episode / max_episodes) with dec = 29.
    decay = np.exp(-DEC * ctrl_episodes / MAX_EPISODES)
    assert np.allclose(r["controller.beta"], decay, rtol=1e-12)
    eps = r["controller.epsilon"]
    assert eps[-1] < eps[1] and math.isclose(eps[-1] / eps[1], decay[-1] / decay[1], rel_tol=1e-9)

    # NeASh-SrcHQ scores from its source in its first episodes, as `naodrl run` does (DRL-Ind,
    # the default scheme, starts from random actions and does not).
    ends = r["plant.done"].astype(bool)
    first = r["plant.goal"][ends][:FIRST_EPISODES].astype(bool)
    assert len(first) == FIRST_EPISODES
    assert first.sum() >= FIRST_GOALS, first
