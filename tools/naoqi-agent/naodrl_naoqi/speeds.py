"""From the link's velocities (mm/s, deg/s) to ALMotion.moveToward's normalised ones.

moveToward(x, y, theta) takes fractions of the walk's maximum speed per axis, in [-1, 1].
The maxima come from the robot itself: getMoveConfig("Max") gives the largest step
(MaxStepX m, MaxStepY m, MaxStepTheta rad) and MaxStepFrequency (normalised, 1.0 at Max);
a step at the top frequency lasts `step_period` s, so max speed = step / step_period. The
lateral step counts beyond the feet's rest separation (`foot_separation`, 0.10 m on NAO).
Without a robot (or to override a calibration) `--max-speed VX,VY,VTH` sets them directly.
NAO V5 and V6 under NAOqi 2.8 report the same defaults (DEFAULT_MAX below), so the same
table serves both; calibrate once per robot (README "On a real NAO").
"""

import math

# NAOqi 2.8 defaults of getMoveConfig("Max") on NAO V5 and V6.
DEFAULT_MAX = {"MaxStepX": 0.080, "MaxStepY": 0.160, "MaxStepTheta": 0.524,
               "MaxStepFrequency": 1.0}
STEP_PERIOD_S = 0.5
FOOT_SEPARATION_M = 0.10


def max_speeds(cfg, step_period=STEP_PERIOD_S, foot_separation=FOOT_SEPARATION_M):
    """(vx mm/s, vy mm/s, vtheta deg/s) at moveToward's 1.0, from getMoveConfig("Max")."""
    merged = dict(DEFAULT_MAX)
    merged.update({k: v for k, v in cfg.items() if k in DEFAULT_MAX})
    f = max(merged["MaxStepFrequency"], 1e-3)
    period = step_period / f
    vx = 1000.0 * merged["MaxStepX"] / period
    vy = 1000.0 * max(merged["MaxStepY"] - foot_separation, 1e-3) / period
    vth = math.degrees(merged["MaxStepTheta"]) / period
    out = (vx, vy, vth)
    if not all(math.isfinite(v) and v > 0.0 for v in out):
        raise ValueError(f"getMoveConfig('Max') gives unusable maxima {out}")
    return out


def normalise(v, vmax):
    """(vx, vy, vtheta) in link units -> moveToward's (x, y, theta), each clipped to [-1, 1]."""
    return tuple(max(-1.0, min(1.0, c / m)) for c, m in zip(v, vmax))
