"""The task options that the manipulator and robot studies share (``--hand``, ``--link``,
``--task-rows``, ``--hand-rows``, ``--rtol``; each study resolves its own defaults and checks the
points against its own model)."""
from __future__ import annotations

import argparse

from ..cli import options
from ..core import DEFAULT_RTOL


def add_task_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("the task (shared by the manipulator and robot studies)")
    g.add_argument("--hand", default=None, metavar="POINT",
                   help="the prior (hand) task's point: manipulator: tip1..tip4 (default tip4); "
                        "robot: a point of --model (required)")
    g.add_argument("--link", default=None, metavar="POINT",
                   help="the measured point: manipulator: tip1..tip4 (default tip2: link 2's tip); "
                        "robot: a point of --model (required)")
    g.add_argument("--task-rows", type=options.task_rows, default=None,
                   help="rows of the measured point's task: x, y, z, wx, wy, wz, each once "
                        "(default xy for manipulator, xyz for robot)")
    g.add_argument("--hand-rows", type=options.task_rows, default=None,
                   help="rows of the hand task (default xy for manipulator, xyz for robot)")
    g.add_argument("--rtol", type=options.finite_float(0.0, 1.0, hi_open=True), default=DEFAULT_RTOL,
                   help="rank tolerance, in [0, 1) (default 1e-9)")


def with_defaults(args, **defaults) -> argparse.Namespace:
    """A copy of ``args`` with each of ``defaults`` filled in where the option was not given (None):
    the studies share the options but not their defaults."""
    ns = argparse.Namespace(**vars(args))
    for k, v in defaults.items():
        if getattr(ns, k, None) is None:
            setattr(ns, k, v)
    return ns
