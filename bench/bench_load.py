"""Model construction from a URDF, ours against Pinocchio's, on example-robot-data's files,
interleaved in one process, median of ``--rounds`` each.

    python -m bench.bench_load [--rounds 15] [--json FILE]

What each side does, timed from the file's path to a model ready to evaluate:

- ours: ``Model.from_urdf(path, root=ROOT)``: the project's URDF reader (codegen/urdf_read.py: the
  XML, the joints in order, mimic joints coupled, and with ``root`` the tree re-rooted at that link,
  the joints on the way reversed), the tree table the runtime's loops evaluate, and the Model's
  set-up (its workspace, names, points). No compiler, no CasADi. The reader and the table are also
  timed alone (the set-up is the rest).
- Pinocchio: ``pinocchio.buildModelFromUrdf(path)`` (urdfdom's parser and Pinocchio's model, fixed
  base, mimic joints as free coordinates, its default) followed by ``model.createData()``.
  Pinocchio has no re-rooting: for a row with a root, its column is the same build at the URDF's
  own root, and the Talos row at the URDF's root gives our re-rooting's own cost by difference.

The rounds are interleaved (each round times every side once, the order swapped every other round)
so that a slower moment of the machine hits both. The goal: ours within 10x of Pinocchio's on every
robot, marked met or missed per row and overall."""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

# (label, file under example-robot-data's robots/, root link or None: the URDF's own)
ROBOTS = (
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("panda", "panda_description/urdf/panda.urdf", None),
    ("icub", "icub_description/robots/icub.urdf", None),
    ("tiago_dual", "tiago_description/robots/tiago_dual.urdf", None),
    ("talos_full_v2", "talos_data/robots/talos_full_v2.urdf", None),
    ("talos_full_v2 at left_sole_link", "talos_data/robots/talos_full_v2.urdf", "left_sole_link"),
)
GOAL = 10.0  # ours / Pinocchio's at most


def _time(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.bench_load", description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=15, help="timed rounds per robot (default 15); medians")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error("--rounds: at least 1")
    try:
        import pinocchio as pin
    except ImportError:
        print("bench_load: skipped: Pinocchio's Python bindings (pip pin, the [bench] extra) are not installed")
        return 0

    from bindings import Model
    from bindings.core import urdf
    from oracles.pinocchio import robots_dir

    d = robots_dir()
    if d is None:
        print("bench_load: skipped: example-robot-data is not installed: nothing to load")
        return 0
    warnings.simplefilter("ignore")  # the corpus's doubtful inertias, which the tests report
    rows, missing = [], []
    print(f"| robot | root | nv ours / Pinocchio | points | ours [ms] | reader [ms] | table [ms] | Pinocchio [ms] "
          f"| ours / Pinocchio | goal <= {GOAL:g}x |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, rel, root in ROBOTS:
        path = d / rel
        if not path.is_file():
            missing.append(f"{label} ({rel})")
            continue

        def ours():
            Model.from_urdf(path, root=root)

        def theirs():
            pin.buildModelFromUrdf(str(path)).createData()

        ours(), theirs()  # the first call's imports and caches are not construction
        t_ours, t_pin, t_read, t_table = [], [], [], []
        for r in range(a.rounds):
            if r % 2 == 0:
                t_ours.append(_time(ours))
                t_pin.append(_time(theirs))
            else:
                t_pin.append(_time(theirs))
                t_ours.append(_time(ours))
            robot = None

            def read():
                nonlocal robot
                robot = urdf.read(path, root)

            t_read.append(_time(read))
            t_table.append(_time(lambda: urdf.table(robot)))
        m = Model.from_urdf(path, root=root)
        pm = pin.buildModelFromUrdf(str(path))
        med = statistics.median
        row = {"robot": label, "urdf": rel, "root": root, "nv": m.nv, "pinocchio_nv": pm.nv, "points": len(m.points),
               "ours_ms": 1e3 * med(t_ours), "reader_ms": 1e3 * med(t_read), "table_ms": 1e3 * med(t_table),
               "pinocchio_ms": 1e3 * med(t_pin), "ours_min_ms": 1e3 * min(t_ours), "pinocchio_min_ms": 1e3 * min(t_pin)}
        row["ratio"] = row["ours_ms"] / row["pinocchio_ms"]
        row["met"] = row["ratio"] <= GOAL
        rows.append(row)
        print(f"| {label} | {root or 'the URDF root'} | {row['nv']} / {row['pinocchio_nv']} | {row['points']} "
              f"| {row['ours_ms']:.2f} | {row['reader_ms']:.2f} | {row['table_ms']:.2f} | {row['pinocchio_ms']:.2f} "
              f"| {row['ratio']:.1f}x | {'met' if row['met'] else 'missed'} |")
    print()
    if missing:
        print(f"not in this example-robot-data, so not timed: {', '.join(missing)}")
    by = {r["robot"]: r for r in rows}
    reroot = None
    if "talos_full_v2" in by and "talos_full_v2 at left_sole_link" in by:
        reroot = by["talos_full_v2 at left_sole_link"]["ours_ms"] - by["talos_full_v2"]["ours_ms"]
        print(f"re-rooting Talos at left_sole_link (ours; Pinocchio has none): {reroot:+.2f} ms over the URDF's root")
    met = bool(rows) and all(r["met"] for r in rows)
    print(f"goal (ours within {GOAL:g}x of Pinocchio on every robot): {'met' if met else 'missed'}")
    print(f"medians of {a.rounds} interleaved rounds; ours = Model.from_urdf (reader + table + set-up), "
          "Pinocchio = buildModelFromUrdf + createData at the URDF's own root (mimic joints free)")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"rounds": a.rounds, "goal_ratio": GOAL, "goal_met": met,
                                      "reroot_talos_ms": reroot, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
