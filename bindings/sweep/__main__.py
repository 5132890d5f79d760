"""``python -m bindings.sweep [STUDY ...] [--out DIR] [options]``

Reproduces the paper's studies and writes numbers and figures under ``DIR/<study>/``
(default ``./out``). With no study named, every study that exists runs with its defaults.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

# studies in the order they run; a module that does not exist yet is skipped
STUDIES = ("manipulator", "humanoid", "walking")


def _available() -> dict:
    found = {}
    for name in STUDIES:
        try:
            found[name] = importlib.import_module(f"{__package__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__package__}.{name}":
                raise
    return found


def main(argv=None) -> int:
    studies = _available()
    ap = argparse.ArgumentParser(prog="python -m bindings.sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", nargs="*",
                    help=f"studies to run (default: all of {', '.join(studies)})")
    ap.add_argument("--out", type=Path, default=Path("out"), help="output folder (default ./out)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    for mod in studies.values():
        mod.add_arguments(ap)
    args = ap.parse_args(argv)
    names = args.study or list(studies)
    unknown = [n for n in names if n not in studies]
    if unknown:
        ap.error(f"unknown study {unknown[0]!r}; choose from {', '.join(studies)}")
    status = 0
    for name in names:
        try:
            res = studies[name].run(args.out, args)
        except ValueError as exc:
            print(f"{name}: error: {exc}", file=sys.stderr)
            return 2
        # a simulation whose physical invariants fail is no result: say so, exit 3 (as bindings.walk)
        if isinstance(res, dict) and res.get("invariants_all_ok") is False:
            print(f"{name}: a physical invariant failed (see {args.out / name}/comparison.md): "
                  "the results are not physical", file=sys.stderr)
            status = 3
    return status


if __name__ == "__main__":
    raise SystemExit(main())
