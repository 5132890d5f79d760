"""The chunked runner's throughput against workers and its per-chunk overhead.

    .venv/bin/python bench/bench_cluster.py [--reps 3] [--step 0.5] [--chunks 1024 ...] [--walk-cells 8]
        [--walk-steps 4] [--workers 0 1 2] [--humanoid-steps 1000] [--humanoid-chunks 64 256 512 2048]

For the manipulator grid (--step over the default range) at several chunk sizes, and for a walking
grid (one walk a chunk), and for the humanoid's measures: the wall time of the chunks alone
(bindings.runner.cluster.Runner.run, the chunks of each study's plan(), every result written to a
bindings.runner.store folder: compute, transfer, Parquet and manifest; the cluster's start is not
counted), best of --reps, on 0 (serial, in-process), 1 and 2 local Dask workers. The pure compute
is the study's own loop in-process (manipulator: Model.reconfiguration_map over the whole grid;
walking: the walks one after another; humanoid: its measures one after another,
bindings.sweep.humanoid.measure_item), timed alternately with the chunks. Also the local
cluster's start and stop (Runner's ``with``), which a study whose work is one chunk does not pay
(bindings.sweep.chunked.mode). Reported: throughput, efficiency (pure / (wall x workers)) and
per-chunk overhead ((wall x workers - pure) / chunks, and as a fraction of wall x workers).
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bindings.core import Model  # noqa: E402
from bindings.runner import cluster, store as _store  # noqa: E402
from bindings.sweep import chunked as _chunked, humanoid as H, manipulator as M, walking as W  # noqa: E402


def _ns(**kw):
    ns = argparse.Namespace(link=None, hand=None, task_rows=None, hand_rows=None, rtol=None, range=(0.0, 180.0),
                            mass_model="rod", max_memory=1e4, quiet=True, workers=None, scheduler=None,
                            resume=False, grid=None, walking_steps=None, walking_max_time=None,
                            walking_no_figures=True, walking_gains=None, humanoid_weights="unit",
                            humanoid_rtol=1e-9, humanoid_postures=None, humanoid_crouch_steps=16)
    for k, v in kw.items():
        setattr(ns, k, v)
    return ns


def chunk_wall(plan, runner, reps: int, pure=None) -> tuple[float, float]:
    """(best wall of the chunks, best of ``pure()``), the two taken alternately, rep after rep, so
    that a changing load on a shared machine hits both alike."""
    best, best_pure = float("inf"), float("inf")
    for _ in range(reps):
        if pure is not None:
            best_pure = min(best_pure, pure())
        d = Path(tempfile.mkdtemp(prefix="bench-cluster-"))
        try:
            keyed = [(f"bench-{i:06d}-{time.monotonic_ns()}", fn, args) for i, (_inp, fn, args) in enumerate(plan.tasks)]
            store = _store.Store(d / "s", plan.kind, plan.study, plan.inputs,
                                 [(k, plan.describe(inp)) for (k, _, _), (inp, _, _) in zip(keyed, plan.tasks)])
            store.open()
            t0 = time.perf_counter()
            runner.run(keyed, store.add, lambda k, e: (_ for _ in ()).throw(e), desc="bench chunks")
            best = min(best, time.perf_counter() - t0)
        finally:
            shutil.rmtree(d, ignore_errors=True)
    return best, best_pure


def pure_manipulator(step: float, reps: int) -> tuple[float, int]:
    a = M.own(_ns(step=step))
    axis = M.grid_axis(*a.range, step)
    G2, G4 = np.meshgrid(axis, axis, indexing="ij")
    Q = M.postures(G2.ravel(), G4.ravel())
    m = Model("manipulator")
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        m.reconfiguration_map(Q, a.link, a.hand, a.task_rows, a.hand_rows, a.rtol)
        best = min(best, time.perf_counter() - t0)
    return best, len(Q)


def pure_walking(cells: list, steps: int, reps: int) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        for c in cells:
            W.walk_cell(c, steps, None)
        best = min(best, time.perf_counter() - t0)
    return best


def pure_humanoid(steps: int, reps: int) -> tuple[float, int]:
    items = H.study_items(list(H.POSTURES), steps)
    models = {v: _chunked.builtin(m) for v, m in H.MODELS.items()}
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        for it in items:
            H.measure_item(models, it, 1e-9, "unit")
        best = min(best, time.perf_counter() - t0)
    return best, len(items)


def start_stop(workers: int, reps: int) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        with cluster.Runner(workers=workers, quiet=True):
            pass
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--step", type=float, default=0.5)
    ap.add_argument("--chunks", type=int, nargs="+", default=[1024, 4096, 16384, 65536])
    ap.add_argument("--walk-cells", type=int, default=8)
    ap.add_argument("--walk-steps", type=int, default=4)
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--humanoid-steps", type=int, default=1000)
    ap.add_argument("--humanoid-chunks", type=int, nargs="+", default=[64, 256, 512, 2048])
    a = ap.parse_args(argv)
    for w in [w for w in a.workers if w]:
        print(f"a local Dask cluster of {w} worker(s): start and stop {start_stop(w, a.reps):.2f} s (best of {a.reps})")
    pure_h, nh = pure_humanoid(a.humanoid_steps, a.reps)
    pure_m, n = pure_manipulator(a.step, a.reps)
    grid = f"gain=800:{800 + 50 * (a.walk_cells - 1)}:50"
    _axes, cells = W.parse_grid(grid)
    pure_w = pure_walking(cells, a.walk_steps, a.reps)
    pures = {"manipulator": lambda: pure_manipulator(a.step, 1)[0],
             "humanoid": lambda: pure_humanoid(a.humanoid_steps, 1)[0],
             "walking": lambda: pure_walking(cells, a.walk_steps, 1)}
    print(f"humanoid: {nh} measures (--humanoid-crouch-steps {a.humanoid_steps}), pure {pure_h:.3f} s "
          f"({1e3 * pure_h / nh:.3f} ms a measure)")
    print(f"manipulator grid: {n} postures, pure compute {pure_m:.3f} s ({1e6 * pure_m / n:.2f} us a posture); "
          f"walking grid {grid}: {len(cells)} walks of {a.walk_steps} steps, pure {pure_w:.3f} s "
          f"({pure_w / len(cells):.3f} s a walk); best of {a.reps}")
    print()
    print("| study | chunk | chunks | workers | pure [s] | wall [s] | throughput | efficiency | overhead a chunk [ms] "
          "| overhead |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for w in a.workers:
        with cluster.Runner(workers=w, quiet=True) as runner:
            rows = []
            # the floor: 289 chunks of one posture each, whose compute is nothing
            plan = M.plan(_ns(step=10.0, chunk=1))
            rows.append(("floor (1 posture)", 1, len(plan.tasks), len(plan.tasks),
                         *reversed(chunk_wall(plan, runner, a.reps, lambda: 0.0)), "chunks/s"))
            for c in a.chunks:
                plan = M.plan(_ns(step=a.step, chunk=c))
                rows.append(("manipulator", c, len(plan.tasks), n,
                             *reversed(chunk_wall(plan, runner, a.reps, pures["manipulator"])), "postures/s"))
            for c in a.humanoid_chunks:
                plan = H.plan(_ns(chunk=c, humanoid_crouch_steps=a.humanoid_steps))
                rows.append(("humanoid", c, len(plan.tasks), nh,
                             *reversed(chunk_wall(plan, runner, a.reps, pures["humanoid"])), "measures/s"))
            plan = W.plan(_ns(grid=grid, walking_steps=a.walk_steps, chunk=1))
            rows.append(("walking", 1, len(plan.tasks), len(cells),
                         *reversed(chunk_wall(plan, runner, a.reps, pures["walking"])), "walks/s"))
        for study, c, k, items, pure, wall, unit in rows:
            par = max(w, 1)
            eff = pure / (wall * par)
            over = (wall * par - pure) / k
            print(f"| {study} | {c} | {k} | {w if w else '0 (serial)'} | {pure:.3f} | {wall:.3f} | {items / wall:,.0f} {unit} | "
                  f"{100 * eff:.0f} % | {1e3 * over:.2f} | {100 * max(over * k, 0) / (wall * par):.1f} % |")
        sys.stdout.flush()
    print()
    print("efficiency: pure compute / (wall x workers) (the serial row: pure / wall); overhead a chunk: "
          "(wall x workers - pure) / chunks, the worker-time each chunk costs beyond its compute; overhead: "
          "that over wall x workers. pure: best of the in-process loop, timed alternately with the chunks")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
