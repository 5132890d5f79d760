"""A URDF to a model, ours against Pinocchio's: ``Model.from_urdf`` (the project's reader and tree
table, evaluated by the runtime's loops: no compiler, no CasADi) against
``pinocchio.buildModelFromUrdf`` (and its ``createData``) on the same files, interleaved, best of
``--rounds`` each, in one process.

    python -m bench.bench_load [--rounds 15] [--json FILE]

Each row also times our parts (the reader, the table, the Model's set-up) and says whether the
goal holds: construction within 10x Pinocchio's on every robot."""
from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

# (label, file under example-robot-data's robots/, root link or None)
ROBOTS = (
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("panda", "panda_description/urdf/panda.urdf", None),
    ("icub", "icub_description/robots/icub.urdf", None),
    ("talos_full_v2 at left_sole_link", "talos_data/robots/talos_full_v2.urdf", "left_sole_link"),
    ("tiago_dual", "tiago_data/robots/tiago_dual.urdf", None),
)
GOAL = 10.0  # ours / Pinocchio's at most


def _best(f, rounds: int) -> float:
    best = float("inf")
    for _ in range(rounds):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.bench_load", description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    a = ap.parse_args(argv)
    import pinocchio as pin

    from bindings import Model
    from bindings.core import urdf
    from oracles.pinocchio import robots_dir

    d = robots_dir()
    if d is None:
        print("bench_load: example-robot-data is not installed: nothing to load", file=sys.stderr)
        return 0
    warnings.simplefilter("ignore")  # the corpus's doubtful inertias, said once by the tests
    rows = []
    print(f"| robot | nv | points | ours [ms] | reader [ms] | table [ms] | Pinocchio [ms] | ours / Pinocchio | goal <= {GOAL:g}x |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, rel, root in ROBOTS:
        path = d / rel
        if not path.is_file():
            continue
        ours, pins, reads, tables = [], [], [], []
        for _ in range(a.rounds):  # interleaved: a slower machine moment hits both
            ours.append(_best(lambda: Model.from_urdf(path, root=root), 1))
            pins.append(_best(lambda: pin.buildModelFromUrdf(str(path)).createData(), 1))
            t = time.perf_counter()
            robot = urdf.read(path, root)
            reads.append(time.perf_counter() - t)
            tables.append(_best(lambda: urdf.table(robot), 1))
        m = Model.from_urdf(path, root=root)
        r = {"robot": label, "nv": m.nv, "points": len(m.points), "ours_ms": 1e3 * min(ours),
             "reader_ms": 1e3 * min(reads), "table_ms": 1e3 * min(tables), "pinocchio_ms": 1e3 * min(pins)}
        r["ratio"] = r["ours_ms"] / r["pinocchio_ms"]
        r["met"] = r["ratio"] <= GOAL
        rows.append(r)
        print(f"| {label} | {r['nv']} | {r['points']} | {r['ours_ms']:.1f} | {r['reader_ms']:.1f} | {r['table_ms']:.1f} "
              f"| {r['pinocchio_ms']:.1f} | {r['ratio']:.1f}x | {'met' if r['met'] else 'missed'} |")
    print(f"\nbest of {a.rounds} rounds each, interleaved; ours = Model.from_urdf (reader + table + set-up), "
          "Pinocchio = buildModelFromUrdf + createData")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"rounds": a.rounds, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
