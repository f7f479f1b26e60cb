"""From the link's velocities (mm/s, deg/s) to ALMotion.moveToward's normalised ones.

moveToward(x, y, theta) takes fractions of the walk's maximum speed per axis, in [-1, 1],
of the gait it walks: without a move config that is the *Default* gait (getMoveConfig
("Default"): MaxStepX 0.04 m, half of Max's), so the agent passes `walk_config(max)` with
every call and the maxima it normalises by are those the robot walks.

The maxima come from the robot itself: getMoveConfig("Max") gives the largest step
(MaxStepX m, MaxStepY m, MaxStepTheta rad) and MaxStepFrequency (normalised, 1.0 at Max);
a step at the top frequency lasts `step_period` s. Forward, each step carries the body one
step length: vx = MaxStepX / period. Sideways the steps alternate out and in: one foot
steps out to MaxStepY from the other (beyond the feet's rest separation `foot_separation`,
0.10 m on NAO), the next brings the other foot back in, so the body moves MaxStepY - sep
per two steps: vy = (MaxStepY - sep) / (2 period). Turning: MaxStepTheta per step. This is
a model of the documented parameters, not a measurement (NAOqi does not document the
period); `--max-speed VX,VY,VTH` sets a measured calibration instead (README "On a real
NAO"). NAO V5 and V6 under NAOqi 2.8 report the same Max (DEFAULT_MAX below).
"""

import math

# NAOqi 2.8 defaults of getMoveConfig("Max") on NAO V5 and V6.
DEFAULT_MAX = {"MaxStepX": 0.080, "MaxStepY": 0.160, "MaxStepTheta": 0.524,
               "MaxStepFrequency": 1.0}
# The parameters that set the walk's speeds: the only ones the agent passes (StepHeight and
# the torso's tilt stay the robot's Default).
SPEED_KEYS = tuple(DEFAULT_MAX)
STEP_PERIOD_S = 0.5
FOOT_SEPARATION_M = 0.10


def max_speeds(cfg, step_period=STEP_PERIOD_S, foot_separation=FOOT_SEPARATION_M):
    """(vx mm/s, vy mm/s, vtheta deg/s) at moveToward's 1.0 with move config `cfg`."""
    merged = dict(DEFAULT_MAX)
    merged.update({k: v for k, v in cfg.items() if k in DEFAULT_MAX})
    f = max(merged["MaxStepFrequency"], 1e-3)
    period = step_period / f
    vx = 1000.0 * merged["MaxStepX"] / period
    vy = 1000.0 * max(merged["MaxStepY"] - foot_separation, 1e-3) / (2.0 * period)
    vth = math.degrees(merged["MaxStepTheta"]) / period
    out = (vx, vy, vth)
    if not all(math.isfinite(v) and v > 0.0 for v in out):
        raise ValueError(f"getMoveConfig('Max') gives unusable maxima {out}")
    return out


def walk_config(cfg):
    """The move config moveToward is given: `cfg`'s speed parameters as NAOqi's list of
    [name, value] pairs."""
    merged = dict(DEFAULT_MAX)
    merged.update({k: v for k, v in cfg.items() if k in DEFAULT_MAX})
    return [[k, float(merged[k])] for k in SPEED_KEYS]


def normalise(v, vmax):
    """(vx, vy, vtheta) in link units -> moveToward's (x, y, theta), each clipped to [-1, 1]."""
    return tuple(max(-1.0, min(1.0, c / m)) for c, m in zip(v, vmax))
