"""The paper's Figs. 6-7: link 2's DRMM and RMM over (q2, q4) for the planar 4-link arm.

The posture family keeps link 2's and link 4's tips on y = 0: q1 = -q2/2, q3 = -(q2 + q4)/2.
Link 4's tip position is the hand task (rows ``--hand-rows``, default x y); the measured link's
tip position is the reconfiguration task (rows ``--task-rows``, default x y). The whole grid is
evaluated by one C loop per chunk (drm_reconfiguration_map).
"""
from __future__ import annotations

import argparse
import io
import math
import time
from pathlib import Path

import numpy as np

from ..cli import options, output
from ..core import DEFAULT_RTOL, Model
from ..figures import manipulator as figures
from ..cli.progress import progress
from . import chunked
from ..cli.options import rows_list as _rows_list
from .common import with_defaults

MASS_MODELS = {"rod": "manipulator", "paper": "manipulator_paper"}
BATCH = 4096  # postures a C call of the in-process run (the progress bar's step)
# postures a chunk of a chunked run: a setting (bench/README.md, bench-cluster): long enough that a
# chunk's fixed cost on the client stays small, though the arm's rows cost about as much to move and
# write as to compute
CHUNK = 65536
UNIT = "postures"
KIND = "python -m bindings.sweep manipulator"


POINTS = Model("manipulator").points  # the same points in both mass models
LEGACY = ("grid.csv", "summary.json", "maps.png", "peaks.png")  # what a run wrote before the folder marker
MAX_MEMORY_GB = 1.0


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The manipulator's own options; --link, --hand, --task-rows, --hand-rows and --rtol are shared
    with the robot study (_common.add_task_arguments), with this study's defaults (own())."""
    g = ap.add_argument_group("manipulator")
    g.add_argument("--step", type=options.finite_float(0.0, 360.0, lo_open=True), default=1.0,
                   help="grid step [deg], in (0, 360] (default 1)")
    g.add_argument("--range", nargs=2, type=options.finite_float(-360.0, 360.0), default=(0.0, 180.0),
                   metavar=("LO", "HI"),
                   help="open range of q2 and q4 [deg], in [-360, 360] (default 0 180: 1..179 at 1-deg steps)")
    g.add_argument("--mass-model", choices=sorted(MASS_MODELS), default="rod",
                   help="rod: uniform rods (default); paper: COM at the distal joint, rod inertia")
    g.add_argument("--max-memory", type=options.finite_float(0.0, 1e4, lo_open=True), default=MAX_MEMORY_GB,
                   metavar="GB", help=f"refuse grids estimated to need more memory [GB] (default {MAX_MEMORY_GB:g})")


def axis_count(lo: float, hi: float, step: float) -> float:
    """How many points lo + i step (i >= 1) lie strictly below hi: grid_axis's length, computed
    without making the axis (a float: it may be astronomically large)."""
    return max(math.ceil((hi - lo) / step - 1e-9) - 1, 0)


def bytes_per_posture(p: int) -> int:
    """Memory one posture of the grid takes at the peak (compute and grid.csv): the arrays (q2, q4,
    Q, drmm, rmm, p + p singular values as doubles, two int ranks) and grid.csv's row (~22
    characters a number, held as text and as bytes); ~470 B at p = 2, as measured with tracemalloc."""
    return 8 * (8 + 2 * p) + 8 + 2 * (22 * (4 + 2 * p) + 6)


def grid_axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Points lo < lo + i step < hi (the open range), in degrees."""
    if not (np.isfinite(lo) and np.isfinite(hi) and np.isfinite(step)) or step <= 0 or hi <= lo:
        raise ValueError(f"bad grid: range ({lo}, {hi}) step {step}")
    count = int(np.floor((hi - lo) / step + 1e-9))
    axis = lo + step * np.arange(1, count + 1)
    # the tolerance is a fraction of the step, as axis_count's: an absolute one would drop every
    # point of a range narrower than itself (0 1e-10) that axis_count counts
    return axis[axis < hi - 1e-9 * step]


def own(args) -> argparse.Namespace:
    """``args`` with this study's defaults for the shared task options (link 2's tip measured
    under link 4's tip, rows x y)."""
    return with_defaults(args, link="tip2", hand="tip4", task_rows="xy", hand_rows="xy", rtol=DEFAULT_RTOL)


def degenerate(model: Model, args, samples: int = 16) -> list[str]:
    """Why DRMM or RMM is identically 0 for this task (empty if neither is): evaluated at
    ``samples`` random postures of the family inside --range, then explained."""
    lo, hi = args.range
    rng = np.random.default_rng(0)
    q2, q4 = rng.uniform(lo, hi, samples), rng.uniform(lo, hi, samples)
    Q = postures(q2, q4)
    r = model.reconfiguration_map(Q, args.link, args.hand, args.task_rows, args.hand_rows, args.rtol)
    zero = [k.upper() for k in ("drmm", "rmm") if np.all(r[k] == 0.0)]
    if not zero:
        return []
    which = " and ".join(zero) + (" are" if len(zero) == 2 else " is")
    rj, rn = _rows_list(args.task_rows), _rows_list(args.hand_rows)
    if args.link == args.hand and set(rj) <= set(rn):
        return [f"--hand {args.hand} equals --link {args.link} and --task-rows {args.task_rows} are among "
                f"--hand-rows {args.hand_rows}: the measured task is in the prior task's range, {which} identically 0"]
    J = np.array([model.jacobian(q, args.link, args.task_rows) for q in Q])
    scale = max(float(np.max(np.abs(J))), 1.0)
    dead = [name for i, name in enumerate(rj) if np.max(np.abs(J[:, i, :])) <= 1e-12 * scale]
    if len(dead) == len(rj):
        rows = f"rows {' '.join(dead)} of {args.link}'s Jacobian are" if len(dead) > 1 else \
            f"row {dead[0]} of {args.link}'s Jacobian is"
        return [f"--task-rows {args.task_rows}: the {rows} 0 at every posture (the planar arm moves in x-y and "
                f"turns about z only), so {which} identically 0"]
    Jn = np.array([model.jacobian(q, args.hand, args.hand_rows) for q in Q])
    tol = 1e-9 * max(scale, float(np.max(np.abs(Jn))))
    rank = np.linalg.matrix_rank
    inside = all(rank(np.vstack([a, b]), tol=tol) == rank(b, tol=tol) for a, b in zip(J, Jn))
    if inside:
        return [f"--task-rows {args.task_rows} of --link {args.link} lie in the range of --hand-rows {args.hand_rows} "
                f"of --hand {args.hand} at every posture tried: the measured task is in the prior task's range, "
                f"{which} identically 0"]
    return [f"{which} 0 at {samples} random postures of the grid's family (rank tolerance --rtol {args.rtol:g})"]


def validate(args) -> list[str]:
    """Every check of the options that needs more than one of them, before any work: OptionError
    (an empty grid, a grid over the memory budget), or the warnings to print (a task whose measure
    is identically zero: the run goes on and says so; summary.json has the warning)."""
    args = own(args)
    for opt, name in (("--link", args.link), ("--hand", args.hand)):
        if name not in POINTS:
            raise options.OptionError(opt, f"unknown point {name!r} of the manipulator; choose from {', '.join(POINTS)}")
    lo, hi = args.range
    if not lo < hi:
        raise options.OptionError("--range", f"LO must be below HI, got {lo:g} {hi:g}")
    n = axis_count(lo, hi, args.step)
    if n < 1:
        raise options.OptionError("--step", f"--step {args.step:g} leaves no grid point strictly inside --range "
                                         f"{lo:g} {hi:g} (the range is open): use a step below {hi - lo:g}")
    if n <= 1_000_000:  # the axis itself, when it is small enough to make: what the run will use
        n = len(grid_axis(lo, hi, args.step))
        if n < 1:
            raise options.OptionError("--step", f"--step {args.step:g} leaves no grid point strictly inside "
                                             f"--range {lo:g} {hi:g} (the range is open)")
    p = min(len(_rows_list(args.task_rows)), len(POINTS))
    budget = args.max_memory * 1e9
    if n > 10**9:  # far past any --max-memory (1e4 GB is ~2e13 postures); n * n would not fit a float's range
        raise options.OptionError("--step", f"--step {args.step:g} over --range {lo:g} {hi:g} gives more than "
                                         f"{options.count(10**9)} points an axis (over 10^18 postures); the limit "
                                         f"is --max-memory {args.max_memory:g} GB "
                                         f"({options.count(budget // bytes_per_posture(p))} postures): use a larger "
                                         "--step or a smaller --range")
    need = float(n) ** 2 * bytes_per_posture(p)
    if need > budget:
        raise options.OptionError("--step", f"--step {args.step:g} over --range {lo:g} {hi:g} gives {options.count(n)} x "
                                         f"{options.count(n)} = {options.count(n * n)} postures (~{options.size(need)} at "
                                         f"~{bytes_per_posture(p)} B each); the limit is --max-memory "
                                         f"{args.max_memory:g} GB ({options.count(budget // bytes_per_posture(p))} "
                                         "postures): use a larger --step or a smaller --range")
    return degenerate(Model(MASS_MODELS[args.mass_model]), args)


def postures(q2_deg: np.ndarray, q4_deg: np.ndarray) -> np.ndarray:
    q2, q4 = np.deg2rad(q2_deg), np.deg2rad(q4_deg)
    return np.stack([-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4], axis=-1)


def compute(model: Model, axis: np.ndarray, args, show_progress: bool = True) -> dict:
    G2, G4 = np.meshgrid(axis, axis, indexing="ij")
    Q = postures(G2.ravel(), G4.ravel())
    parts = []
    with progress(total=len(Q), desc="manipulator grid", unit="cfg", disable=not show_progress) as bar:
        for start in range(0, len(Q), BATCH):
            parts.append(model.reconfiguration_map(Q[start:start + BATCH], args.link, args.hand,
                                                   args.task_rows, args.hand_rows, args.rtol))
            bar.update(min(BATCH, len(Q) - start))
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["q2_deg"], out["q4_deg"], out["Q"] = G2.ravel(), G4.ravel(), Q
    return out


def _peak(values: np.ndarray, res: dict) -> tuple[list[float] | None, float, int | None]:
    """(q2, q4) of the largest value, the value, its index; (None, 0.0, None) if every value is 0:
    a measure identically zero has no peak."""
    i = int(np.argmax(values))
    if values[i] == 0.0:
        return None, 0.0, None
    return [float(res["q2_deg"][i]), float(res["q4_deg"][i])], float(values[i]), i


def _fmt(x: float) -> str:
    return repr(float(x))


def write_grid_csv(path: Path, res: dict) -> None:
    p = res["sv_drm"].shape[1]
    cols = ["q2_deg", "q4_deg", "drmm", "rmm"] + [f"drm_sv{i + 1}" for i in range(p)] + \
        [f"rme_sv{i + 1}" for i in range(p)] + ["drm_rank", "rme_rank"]
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    for c in range(len(res["drmm"])):
        row = [_fmt(res["q2_deg"][c]), _fmt(res["q4_deg"][c]), _fmt(res["drmm"][c]), _fmt(res["rmm"][c])]
        row += [_fmt(v) for v in res["sv_drm"][c]] + [_fmt(v) for v in res["sv_rme"][c]]
        row += [str(int(res["rank_drm"][c])), str(int(res["rank_rme"][c]))]
        buf.write(",".join(row) + "\n")
    output.write_text(path, buf.getvalue())


def _say_peak(link: str, name: str, pk, val: float) -> str:
    if pk is None:
        return f"  {link} {name} is 0 at every posture of the grid: no peak (see the warning)"
    return f"  {link} {name:4s} peak at q2 = {pk[0]:g} deg, q4 = {pk[1]:g} deg (value {val:.6g})"


def run(out: Path, args) -> dict:
    """The study into ``out/manipulator``, replaced as a whole when complete; validate()'s
    warnings go into summary.json."""
    args = own(args)
    warnings = validate(args)
    model = Model(MASS_MODELS[args.mass_model])
    axis = grid_axis(args.range[0], args.range[1], args.step)
    t0 = time.perf_counter()
    res = compute(model, axis, args, show_progress=not getattr(args, "quiet", False))
    elapsed = time.perf_counter() - t0
    d = Path(out) / "manipulator"
    with output.staged_folder(d, KIND, LEGACY) as tmp:
        summary = write_outputs(tmp, model, axis, res, args, warnings, elapsed)
    report(summary, d)
    return summary


def write_outputs(folder: Path, model: Model, axis: np.ndarray, res: dict, args, warnings, elapsed: float) -> dict:
    """grid.csv, the figures and summary.json of the computed grid ``res`` into ``folder`` (the
    staged folder of run(), or a chunked store's folder: plan()); the summary."""
    drmm_pk, drmm_val, _ = _peak(res["drmm"], res)
    rmm_pk, rmm_val, _ = _peak(res["rmm"], res)
    summary = {
        "study": "manipulator",
        "model": model.name,
        "description_sha256": model.description_sha256,
        "mass_model": args.mass_model,
        "step_deg": args.step,
        "range_deg": list(args.range),
        "grid_points_per_axis": int(len(axis)),
        "configurations": int(len(res["drmm"])),
        "measured_point": args.link,
        "hand_point": args.hand,
        "task_rows": args.task_rows,
        "hand_rows": args.hand_rows,
        "rtol": args.rtol,
        "drmm_peak_deg": drmm_pk,
        "drmm_peak_value": drmm_val,
        "rmm_peak_deg": rmm_pk,
        "rmm_peak_value": rmm_val,
        "warnings": list(warnings),
        "posture": "q1 = -q2/2, q3 = -(q2 + q4)/2",
        "seconds": elapsed,
    }
    write_grid_csv(folder / "grid.csv", res)
    peaks = {k: None if summary[f"{k}_peak_deg"] is None else postures(*map(np.array, summary[f"{k}_peak_deg"]))
             for k in ("drmm", "rmm")}
    summary["figures"] = figures.draw(folder, model, axis, res, summary, args, peaks)
    summary["files"] = ["grid.csv", "summary.json"] + summary["figures"]
    output.write_json(folder / "summary.json", summary)
    return summary


def report(summary: dict, d: Path) -> None:
    print(f"manipulator ({summary['mass_model']} mass model, {summary['configurations']} configurations, "
          f"{summary['seconds']:.3f} s):")
    print(_say_peak(summary["measured_point"], "DRMM", summary["drmm_peak_deg"], summary["drmm_peak_value"]))
    print(_say_peak(summary["measured_point"], "RMM", summary["rmm_peak_deg"], summary["rmm_peak_value"]))
    print(f"  wrote {d}/")


# -- the chunked run: the grid in row-major order, CHUNK postures a chunk ----------------------------
def in_process(args) -> None:
    """The grid runs chunked whenever it is more than one chunk."""
    return None


def chunked_checks(args, given) -> None:
    """Every option of this study also applies to its chunked run."""


def chunk(model_name: str, lo: float, hi: float, step: float, start: int, stop: int, link: str, hand: str,
          task_rows: str, hand_rows: str, rtol: float):
    """Postures start..stop of the grid (row-major) and their measures, as a pyarrow Table."""
    axis = grid_axis(lo, hi, step)
    n = len(axis)
    idx = np.arange(start, stop)
    q2, q4 = axis[idx // n], axis[idx % n]
    r = chunked.builtin(model_name).reconfiguration_map(postures(q2, q4), link, hand, task_rows, hand_rows, rtol)
    return chunked.arrays_table({"q2_deg": q2, "q4_deg": q4, "drmm": r["drmm"], "rmm": r["rmm"],
                                 "sv_drm": r["sv_drm"], "sv_rme": r["sv_rme"], "rank_drm": r["rank_drm"],
                                 "rank_rme": r["rank_rme"]})


def plan(args) -> chunked.Plan:
    a = own(args)
    warnings = validate(a)
    axis = grid_axis(a.range[0], a.range[1], a.step)
    size = args.chunk or CHUNK
    model = MASS_MODELS[a.mass_model]
    inputs = {"model": model, "range": list(a.range), "step": a.step, "link": a.link, "hand": a.hand,
              "task_rows": a.task_rows, "hand_rows": a.hand_rows, "rtol": a.rtol, "chunk": size}
    tasks = [((s, e), chunk, (model, a.range[0], a.range[1], a.step, s, e, a.link, a.hand, a.task_rows,
                              a.hand_rows, a.rtol)) for s, e in chunked.spans(len(axis) ** 2, size)]

    def derive(folder: Path, tables: list, elapsed: float, shown: Path | None = None) -> dict:
        res = chunked.table_arrays(tables)
        res["Q"] = postures(res["q2_deg"], res["q4_deg"])
        summary = write_outputs(folder, chunked.builtin(model), axis, res, a, warnings, elapsed)
        report(summary, shown or folder)
        return summary
    return chunked.Plan("manipulator", KIND, inputs, tasks, derive, lambda inp: {"postures": [inp[0], inp[1]]})
