"""The stand-in's physics: NaoPlant.fmu (the plant every naodrl result is measured on)
through fmpy, stepped one control period at a time.

fmpy rather than a second Rust helper: the FMU is what `naodrl pack` ships and what the
Python tests already load, so the stand-in's body and ball move by the very code the
controller learned on, and nothing new is built for it. Value references are read from the
model description by name, not hard-coded.
"""

import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

REALS = ("vx", "vy", "vtheta", "robot_x", "robot_y", "robot_theta", "ball_x", "ball_y",
         "rho", "gamma", "phi", "psi", "reward_x")
BOOLS = ("done", "goal")
INTS = ("episode", "end_cause", "seed")


class Plant:
    """One kicking plant: `step(v)` advances one period with the walk command v."""

    def __init__(self, fmu_path, seed, period=0.2):
        md = read_model_description(fmu_path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.dir = extract(fmu_path)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="standin")
        self.fmu.instantiate()
        self.fmu.setInteger([self.vr["seed"]], [int(seed)])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = 0.0
        self.period = period

    def step(self, v):
        self.fmu.setReal([self.vr[k] for k in ("vx", "vy", "vtheta")], [float(x) for x in v])
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=self.period)
        self.t += self.period

    def world(self):
        """(robot x mm, y mm, theta deg), (ball x, y mm) in the field frame."""
        r = self.fmu.getReal([self.vr[k] for k in ("robot_x", "robot_y", "robot_theta",
                                                  "ball_x", "ball_y")])
        return (r[0], r[1], r[2]), (r[3], r[4])

    def reward(self):
        """The last step's reward (the three agents' are equal in kicking)."""
        return self.fmu.getReal([self.vr["reward_x"]])[0]

    def done(self):
        return bool(self.fmu.getBoolean([self.vr["done"]])[0])

    def goal(self):
        return bool(self.fmu.getBoolean([self.vr["goal"]])[0])

    def end_cause(self):
        return int(self.fmu.getInteger([self.vr["end_cause"]])[0])

    def close(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


