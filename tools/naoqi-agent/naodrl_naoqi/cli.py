"""The agent's command line: every value checked at parse time, so that a bad one is an
argparse error (exit 2, the value named) and never a traceback from inside the loop."""

import argparse
import math
import os
import re
import sys

from . import speeds


def triple(text):
    """'A,B,C' -> three finite floats (argparse type)."""
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected three numbers A,B,C") from None
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise argparse.ArgumentTypeError(f"{text!r}: expected three numbers A,B,C, all finite")
    return v


def pair(text):
    v = triple(text + ",0") if text.count(",") == 1 else None
    if v is None:
        raise argparse.ArgumentTypeError(f"{text!r}: expected two numbers X,Y")
    return v[:2]


def positive(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0.0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return v


DESCRIPTION = "The NAOqi agent: naodrl robot's other end on a real NAO (README: On a real NAO)."


NEGATIVE = re.compile(r"-\.?\d")


class Parser(argparse.ArgumentParser):
    """argparse, where an option of one value takes one that starts with a negative number
    (`--start-pose -1500,0,0`), so that the value's own check judges it. argparse alone reads
    `-1500,0,0` as an unknown flag (it takes only a lone number such as `-1` for a value)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.one_value = set()

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        if action.option_strings and action.nargs is None:
            self.one_value.update(action.option_strings)
        return action

    def parse_known_args(self, args=None, namespace=None):
        args = list(sys.argv[1:] if args is None else args)
        joined, k = [], 0
        while k < len(args):
            word = args[k]
            if word == "--":
                joined += args[k:]
                break
            if word in self.one_value and k + 1 < len(args) and NEGATIVE.match(args[k + 1]):
                joined.append(f"{word}={args[k + 1]}")
                k += 2
            else:
                joined.append(word)
                k += 1
        return super().parse_known_args(joined, namespace)


def module_parser(module, description):
    """The parser of `python -m naodrl_naoqi.<module>`, its description's lines kept as
    written (the agent's and the stand-in's are module docstrings)."""
    return Parser(prog=f"python -m naodrl_naoqi.{module}", description=description,
                  formatter_class=argparse.RawDescriptionHelpFormatter)


def parser():
    p = module_parser("agent", DESCRIPTION)
    a = p.add_argument
    a("--url", default="tcp://nao.local:9559", help="NAOqi's URL")
    a("--robot", required=True, help="robot id: the keys naodrl/robot/<id>/...")
    a("--start-pose", type=triple, default=(-1500.0, 0.0, 0.0), metavar="X,Y,TH",
      help="where the robot stands at each episode's start, field frame (mm, mm, deg); "
           "ALMemory NaoDrl/StartPose [n, x, y, th], when written, overrides it")
    a("--target", type=pair, default=(4500.0, 0.0), metavar="X,Y",
      help="the target in the field frame, mm (kicking: the opponent goal's centre)")
    a("--ball-source", choices=("naoqi", "zenoh"), default="naoqi",
      help="naoqi: ALRedBallDetection via ALMemory redBallDetected; zenoh: --ball-key")
    a("--ball-key", default=None, help="zenoh key of JSON {x, y (mm), frame: robot|field}")
    a("--ball-max-age", type=positive, default=0.5, help="ball_seen false past this age, s")
    a("--ball-radius", type=positive, default=0.05, help="ball radius, m")
    a("--period", type=positive, default=0.2, help="control period, s")
    a("--timeout", type=positive, default=0.5,
      help="stop when no valid command came for this long, s (robot-sim's --timeout)")
    a("--poll", type=positive, default=0.01, help="loop period, s")
    a("--max-speed", type=triple, default=None, metavar="VX,VY,VTH",
      help="speeds at moveToward 1.0 (mm/s, mm/s, deg/s) instead of getMoveConfig('Max')")
    a("--step-period", type=positive, default=speeds.STEP_PERIOD_S,
      help="duration of one step at MaxStepFrequency, s")
    a("--posture-speed", type=positive, default=0.5, help="goToPosture's speed fraction")
    a("--reconnect-max", type=positive, default=2.0, help="longest reconnect back-off, s")
    a("--no-rest", action="store_true", help="do not call rest() on exit")
    a("--endpoint", default=None, help="zenoh loopback meeting endpoint (tcp/127.0.0.1:7447)")
    a("--zenoh-config", default=None, help="zenoh JSON5 configuration file")
    a("--duration", type=positive, default=None, help="stop after this many seconds")
    a("--stats", default=None, help="write the counters as JSON here on exit")
    return p


def exit_without_finalising(rc):
    """Flushes and leaves with `rc`: libqi's threads may still hold Python objects when the
    interpreter finalises, which can abort the process after all the work is done."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)
