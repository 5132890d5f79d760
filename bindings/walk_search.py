"""``python -m bindings.walk_search``: the search for the nearest variant of the walking model that
walks (docs/walker.md, "The search").

    python -m bindings.walk_search --out DIR [--trials 400] [--refine 200] [--seed 1] [--duration 30]

The paper's gains, feed-forward torques, friction and sampling stay fixed; the choices the paper
does not make (the head target's lead and speed, its height, the start posture) and the
candidate mechanisms this project adds (swing-knee and swing-ankle torques phased like eq. (26),
a return spring on the ankles, a spring on the trunk pitch joint, the swap rule, the toe joint's
range) are drawn from SPACE: first ``--trials`` uniformly at random, then ``--refine`` more as
Gaussian perturbations of the best so far. Every trial simulates ``--duration`` seconds at
K_z = ``--gain``; it is ranked by (1) no fall and every physical invariant met, (2) the forward
distance walked. DIR/search.csv lists every trial (its values and outcome), DIR/search.md the best
twenty, DIR/best.json the best one's parameters (bindings.walk takes them: --from-search
DIR/best.json). Same seed, same table. ``--ablate`` runs the defaults with one choice changed at
a time instead (DIR/ablation.md).
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

from .cli import options, output
from .cli.extras import require
from .core import DrmError
from .humanoid import walker
from .humanoid.search import (ABLATE_KIND, ABLATE_LEGACY, MAX_TRIALS, MAX_WORKERS, SEARCH_KIND, SEARCH_LEGACY, SPACE,
                              OBJECTIVES, ablate, default_point, search, write)

PROG = "python -m bindings.walk_search"


def main(argv=None) -> int:
    if require("studies", PROG):
        return 2
    ap = options.Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder, replaced as a whole when the search (or the ablation) is complete")
    ap.add_argument("--trials", type=options.integer(0, MAX_TRIALS), default=400,
                    help=f"uniform random trials, 0..{MAX_TRIALS} (default 400)")
    ap.add_argument("--refine", type=options.integer(0, MAX_TRIALS), default=200,
                    help=f"refined trials around the best, 0..{MAX_TRIALS} (default 200)")
    ap.add_argument("--seed", type=options.integer(0, None), default=1, help="random seed, >= 0 (default 1)")
    ap.add_argument("--duration", type=options.finite_float(0.0, 3600.0, lo_open=True), default=30.0,
                    help="simulated seconds per trial, in (0, 3600] (default 30)")
    ap.add_argument("--gains", type=options.finite_float(0.0, walker.MAX_GAIN), nargs="+",
                    default=list(walker.PAPER_GAINS),
                    help=f"K_z of every trial, each once, in [0, {options.num(walker.MAX_GAIN)}] "
                         f"(default {' '.join(f'{g:g}' for g in walker.PAPER_GAINS)}, the paper's)")
    ap.add_argument("--objective", choices=OBJECTIVES, default="distance",
                    help="distance: rank the trials that walk by the distance walked (default); paper: by the "
                         "distance to the paper's stride (0.43 m) and speed (2.15 km/h) with the least work of "
                         "the added mechanisms, each of which may be switched off")
    ap.add_argument("--start", default=None, metavar="FILE|defaults",
                    help="a best.json of an earlier search, or 'defaults' (the walker's defaults): its point is "
                         "trial 0 and the first centre")
    ap.add_argument("--workers", type=options.integer(1, MAX_WORKERS), default=min(mp.cpu_count(), MAX_WORKERS),
                    help=f"processes, 1..{MAX_WORKERS} (default: the cores)")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--ablate", action="store_true",
                    help="instead of searching: the defaults with one choice changed at a time, --steps steps at "
                         "each of --gains (DIR/ablation.md)")
    ap.add_argument("--limits", type=Path, default=None, metavar="DIR",
                    help="instead of searching: what DIR/search.csv (a --objective paper search) says stops a longer "
                         "step, with up to 40 of its long-step trials rerun at the first of --gains, and the "
                         "fewest added mechanisms that walked, their best trials run --steps steps at each of "
                         "--gains (printed; nothing is written, --out is not needed)")
    ap.add_argument("--steps", type=options.integer(1, walker.MAX_STEPS), default=200,
                    help=f"--ablate: steps asked, 1..{walker.MAX_STEPS} (default 200)")
    a = ap.parse_args(argv)
    if a.limits is not None:
        return _limits(ap, a)
    if a.out is None:
        ap.error("the following arguments are required: --out")
    try:
        options.unique("--gains", a.gains, "gain")
    except options.OptionError as exc:
        ap.error(str(exc))
    start = None
    if a.start == "defaults" and not a.ablate:
        start = default_point(a.objective)
    elif a.start is not None and not a.ablate:
        try:
            start = json.loads(Path(a.start).read_text())["point"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            ap.error(f"argument --start: cannot read a search result from {a.start}: {exc}")
        missing = [k for k in SPACE if k not in start]
        if missing:
            ap.error(f"argument --start: {a.start} lacks {missing}")
    if not a.ablate and a.trials == 0 and start is None:
        ap.error("argument --trials: must be >= 1 without --start (the refinement starts from the best trial)")
    try:  # before any trial: a search that cannot be written is not started
        output.check_out_folder(a.out, ABLATE_KIND if a.ablate else SEARCH_KIND,
                             ABLATE_LEGACY if a.ablate else SEARCH_LEGACY)
    except output.OutputError as exc:
        ap.error(f"argument --out: {exc}")
    started = output.mark()
    try:
        if a.ablate:
            ablate(a.out, a.gains, a.steps, a.workers)
            return 0
        t0 = time.perf_counter()
        rows = search(a.trials, a.refine, a.seed, a.duration, a.gains, a.workers, progress=not a.no_progress,
                      start=start, objective=a.objective)
        meta = {"objective": a.objective, "trials": a.trials, "refine": a.refine, "seed": a.seed, "duration": a.duration, "gains": a.gains,
                "start": str(a.start) if a.start else None, "wall_s": time.perf_counter() - t0}
        files = write(a.out, rows, meta)
    except (KeyboardInterrupt, ValueError, OSError, DrmError) as exc:
        return options.run_failure(PROG, exc, a.out, started)
    best = sorted(rows, key=lambda r: -r["score"])[0]
    print(f"best: trial {best['trial']} ({best['stage']}): walked at every gain {best['walked']}, "
          f"steps {best.get('steps_per_gain')}, distance {best.get('distance_per_gain')} m")
    print(f"wrote {len(files)} files under {a.out}")
    return 0


def _limits(ap, a) -> int:
    """--limits DIR: stride_limits of DIR/search.csv and stop_sides of its long-step trials, printed"""
    from .humanoid.search import LONG_STEP_M, fewest_mechanisms, read_rows, stop_sides, stride_limits
    path = a.limits / "search.csv"
    try:
        rows = read_rows(path)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        ap.error(f"argument --limits: cannot read a paper search's table from {path}: {exc}")
    if not rows or "stride_per_gain" not in rows[0]:
        ap.error(f"argument --limits: {path} is not a --objective paper search's table")
    print("\n".join(stride_limits(rows)))
    try:
        st = stop_sides(rows, a.gains[0])
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted (nothing was written)", file=sys.stderr)
        return 130
    except (ValueError, DrmError) as exc:
        return options.fail(PROG, str(exc))
    print("\n" + "\n".join(fewest_mechanisms(rows, a.gains, a.steps)))
    print(f"\n{st['trials']} of the {st['of']} trials with a mean step >= {LONG_STEP_M:g} m, rerun at K_z = "
          f"{st['gain']:g}: joints at a stop (trials) " + ", ".join(f"{k} {v}" for k, v in st["stops"].items())
          + "; ends: " + ", ".join(f"{k} {v}" for k, v in st["ends"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
