"""A reproducible search for the nearest variant of the walking model that walks (docs/walker.md,
"The search"), and the ablation of the defaults; ``python -m bindings.walk_search`` runs them.

The paper's gains, feed-forward torques, friction and sampling stay fixed; the choices the paper
does not make (the head target's lead and speed, its height, the start posture) and the
candidate mechanisms this project adds (swing-knee and swing-ankle torques phased like eq. (26),
a return spring on the ankles, a spring on the trunk pitch joint, the swap rule, the toe joint's
range) are drawn from SPACE: first ``trials`` uniformly at random, then ``refine`` more as
Gaussian perturbations of the best so far. Every trial simulates ``duration`` seconds at each
gain; it is ranked by (1) no fall and every physical invariant met, (2) the forward distance
walked. Same seed, same table.
"""
from __future__ import annotations

import csv
import math
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np

from ..cli import output
from . import gait, walker

# name -> (low, high, where): "param" a walker parameter, "init" a start-posture argument of
# gait.run, "toe" the toe joints' lower stop; (None, None, "choice", values) a discrete choice
SPACE = {
    "target_lead": (-0.5, 3.0, "param"),
    "v_d": (0.1, 1.0, "param"),
    "head_z": (2.0, 2.25, "param"),
    "amp_f6": (0.0, 40.0, "param"),
    "phase_f6": (-math.pi, math.pi, "param"),
    "amp_f7": (-40.0, 40.0, "param"),
    "phase_f7": (-math.pi, math.pi, "param"),
    "k_ankle": (0.0, 60.0, "param"),
    "ankle_rest": (-0.6, 0.2, "param"),
    "k_trunk": (0.0, 400.0, "param"),
    "toe_min": (-1.0, -0.1, "toe"),
    "crouch": (0.0, 0.4, "init"),
    "hip_f": (-0.5, 0.3, "init"),
    "knee_f": (0.2, 1.0, "init"),
    "lean_rate": (0.0, 1.5, "init"),
    "swap_rule": (None, None, "choice", ("flat", "strike", "liftoff")),
}
MAX_TRIALS = 1_000_000
MAX_WORKERS = 256
COLUMNS = ["trial", "stage", "score", "walked", "t_end", "steps_per_gain", "distance_per_gain", "mean_step_m",
           "step_time_s", "invariants_ok"] + list(SPACE)


def _ignore_sigint() -> None:
    """Pool workers: Ctrl-C is the parent's to handle (one line, the workers terminated), not a
    traceback from every worker."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def sample(rng: np.random.Generator, center: dict | None = None, sigma: float = 0.1) -> dict:
    """One point of SPACE: uniform, or (center given) a Gaussian step of sigma times each range
    from center, clipped to the range (a discrete choice kept with probability 0.8)."""
    x = {}
    for k, spec in SPACE.items():
        if spec[2] == "choice":
            if center is not None and rng.random() < 0.8:
                x[k] = center[k]
            else:
                x[k] = spec[3][int(rng.integers(len(spec[3])))]
            continue
        lo, hi = spec[0], spec[1]
        if center is None:
            x[k] = float(rng.uniform(lo, hi))
        else:
            x[k] = float(np.clip(center[k] + sigma * (hi - lo) * rng.standard_normal(), lo, hi))
    return x


def run_kwargs(x: dict, gain: float) -> dict:
    """gait.run's keyword arguments for the point x"""
    kw = {"gain": gain}
    for k, spec in SPACE.items():
        if spec[2] in ("param", "init", "choice"):
            kw[k] = x[k]
    kw["lower"] = {"q1": x["toe_min"], "q8": x["toe_min"]}
    return kw


def _one(x: dict, gain: float, duration: float) -> dict:
    kw = run_kwargs(x, gain)
    try:
        res = gait.run(steps=walker.MAX_STEPS, max_time=duration, progress=False, drmsi_every=0,
                       record_every=50, **kw)
    except ValueError as exc:  # a start posture with a foot below the floor: not a trial
        if "below the floor" not in str(exc):
            raise
        return {"error": str(exc)}
    s = res["summary"]
    swap_q = res["trajectory"]["swap_q"]
    dist = float(swap_q[-1, walker.ROOT[0]] - swap_q[0, walker.ROOT[0]]) if len(swap_q) > 1 else 0.0
    ok = bool(s["invariants"]["all_ok"])
    walked = (not s["fell"]) and ok
    return {"score": (100.0 if walked else s["t_end"]) + max(dist, 0.0), "walked": walked, "fell": s["fell"],
            "t_end": s["t_end"], "steps": s["steps"], "distance_m": dist, "mean_step_m": s["stride_m"],
            "step_time_s": s["step_time_s"], "invariants_ok": ok}


def evaluate(args) -> dict:
    """One point at every gain: the score is the mean over the gains of (100 if it walked the
    whole duration with every invariant met, else the time it lasted) + the distance walked; the
    other columns are the first gain's, with walked_all and the worst t_end over the gains."""
    x, gains, duration = args
    runs = []
    for g in gains:
        r = _one(x, g, duration)
        if "error" in r:
            return r
        runs.append(r)
    out = dict(runs[0])
    out["score"] = float(np.mean([r["score"] for r in runs]))
    out["walked"] = all(r["walked"] for r in runs)
    out["t_end"] = min(r["t_end"] for r in runs)
    out["steps_per_gain"] = "/".join(str(r["steps"]) for r in runs)
    out["distance_per_gain"] = "/".join(f"{r['distance_m']:.2f}" for r in runs)
    return out


def search(trials: int, refine: int, seed: int, duration: float, gains: list, workers: int,
           progress: bool = True, start: dict | None = None) -> list:
    rng = np.random.default_rng(seed)
    rows = []
    gain = gains
    pool = mp.Pool(workers, initializer=_ignore_sigint) if workers > 1 else None
    mapper = pool.imap if pool else map
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=trials + refine, unit="trial", file=sys.stderr)
        except Exception:
            bar = None

    def batch(points, stage):
        out = []
        it = mapper(evaluate, [(p, gain, duration) for p in points])
        for p, r in zip(points, it):
            row = {"trial": len(rows) + len(out), "stage": stage}
            row.update({k: r.get(k) for k in COLUMNS if k in r})
            row.update(p)
            if "error" in r:
                row.update(score=-1.0, walked=False, fell=None)
            out.append(row)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(best=f"{max(x['score'] for x in rows + out):.2f}")
        return out

    try:
        if start is not None:
            rows += batch([dict(start)], "start")
        rows += batch([sample(rng) for _ in range(trials)], "random")
        done = 0
        while done < refine:
            top = sorted(rows, key=lambda r: -r["score"])[:8]
            n = min(16, refine - done)
            pts = [sample(rng, center=top[i % len(top)], sigma=0.08) for i in range(n)]
            rows += batch(pts, "refine")
            done += n
    except BaseException:
        if pool:  # Ctrl-C or an error: stop the workers now, not after the queued trials
            pool.terminate()
            pool.join()
            pool = None
        raise
    finally:
        if pool:
            pool.close()
            pool.join()
        if bar is not None:
            bar.close()
    return rows


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.3g}"
    return "" if v is None else str(v)


SEARCH_KIND = "python -m bindings.walk_search"
SEARCH_LEGACY = ("search.csv", "search.md", "best.json")  # what a run wrote before the folder marker
ABLATE_KIND = "python -m bindings.walk_search --ablate"
ABLATE_LEGACY = ("ablation.md", "ablation.json")


def write(out: Path, rows: list, meta: dict) -> list:
    """DIR/search.csv, search.md and best.json, written as a temporary sibling of DIR that
    replaces DIR when complete (bindings.cli.output.staged_folder)."""
    with output.staged_folder(out, SEARCH_KIND, SEARCH_LEGACY) as tmp:
        files = _write(tmp, rows, meta)
    return [Path(out) / Path(f).relative_to(tmp) for f in files]


def _write(out: Path, rows: list, meta: dict) -> list:
    out = Path(out)
    ranked = sorted(rows, key=lambda r: -r["score"])

    def csv_text(fh):
        import io
        s = io.StringIO()
        wr = csv.DictWriter(s, fieldnames=COLUMNS, extrasaction="ignore")
        wr.writeheader()
        for r in rows:
            wr.writerow(r)
        fh.write(s.getvalue().encode())
    files = [output.atomic_write(out / "search.csv", csv_text)]
    lines = [f"Search: {meta['trials']} random + {meta['refine']} refined trials"
             f"{' from ' + meta['start'] if meta.get('start') else ''}, seed {meta['seed']}, {meta['duration']} s each "
             f"at K_z = {', '.join(f'{g:g}' for g in meta['gains'])} ({meta['wall_s']:.0f} s wall). "
             f"{sum(1 for r in rows if r['walked'])} of {len(rows)} walked at every gain without a fall with every "
             "invariant met.",
             "", "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in ranked[:20]:
        lines.append("| " + " | ".join(_fmt(r.get(k)) for k in COLUMNS) + " |")
    files.append(output.write_text(out / "search.md", "\n".join(lines) + "\n"))
    best = ranked[0]
    files.append(output.write_json(out / "best.json", {"point": {k: best[k] for k in SPACE},
                                                    "run_kwargs": run_kwargs({k: best[k] for k in SPACE},
                                                                             meta["gains"][0]),
                                                    "outcome": {k: best.get(k) for k in COLUMNS[:10]}, "meta": meta}))
    return files


# the defaults with one choice changed at a time (python -m bindings.walk_search --ablate): what
# each candidate mechanism and choice contributes (docs/walker.md, "Swing-foot clearance")
ABLATIONS = {
    "the defaults": {},
    "no swing-knee torque (amp_f6 = 0)": {"amp_f6": 0.0},
    "no swing-ankle torque (amp_f7 = 0)": {"amp_f7": 0.0},
    "no ankle springs (k_ankle = 0)": {"k_ankle": 0.0},
    "no trunk spring (k_trunk = 0)": {"k_trunk": 0.0},
    "none of the four: the paper's controller alone": {"amp_f6": 0.0, "amp_f7": 0.0, "k_ankle": 0.0, "k_trunk": 0.0},
    "the paper's controller with the previous version's target (lead 3.8 m, v_d 2.15 km/h, z_d 2.14 m)":
        {"amp_f6": 0.0, "amp_f7": 0.0, "k_ankle": 0.0, "k_trunk": 0.0, "target_lead": 3.8, "v_d": 2.15 / 3.6,
         "head_z": 2.14},
    "swap at the first touch (swap_rule strike)": {"swap_rule": "strike"},
    "swap when the old support lifts off (swap_rule liftoff)": {"swap_rule": "liftoff"},
    "no joint stops (limits = 0)": {"limits": 0},
}


def _ablate_one(args) -> dict:
    name, change, gain, steps = args
    res = gait.run(gain=gain, steps=steps, progress=False, drmsi_every=0, record_every=50, **change)
    s = res["summary"]
    return {"variant": name, "gain": gain, "steps": s["steps"], "fell": s["fell"],
            "fall_t": s["fall"]["t"] if s["fall"] else None, "stride_m": s["stride_m"], "speed_kmh": s["speed_kmh"],
            "limit_cycle_step": s["limit_cycle_step"], "invariants_ok": s["invariants"]["all_ok"]}


def ablate(out: Path, gains: list, steps: int, workers: int) -> list:
    jobs = [(n, c, g, steps) for n, c in ABLATIONS.items() for g in gains]
    if workers > 1:
        with mp.Pool(workers, initializer=_ignore_sigint) as pool:
            rows = pool.map(_ablate_one, jobs)
    else:
        rows = [_ablate_one(j) for j in jobs]
    f = lambda v, fmt: "n/a" if v is None else format(v, fmt)  # noqa: E731
    lines = [f"The default walk with one choice changed, {steps} steps asked at K_z = "
             f"{', '.join(f'{g:g}' for g in gains)} (python -m bindings.walk_search --ablate):", "",
             "| variant | K_z | steps | fall at [s] | stride [m] | speed [km/h] | limit cycle from | invariants |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['variant']} | {r['gain']:g} | {r['steps']} | {f(r['fall_t'], '.2f') if r['fell'] else 'no fall'} "
                     f"| {f(r['stride_m'], '.3f')} | {f(r['speed_kmh'], '.2f')} | {r['limit_cycle_step'] or 'none'} | "
                     f"{'met' if r['invariants_ok'] else 'FAILED'} |")
    with output.staged_folder(out, ABLATE_KIND, ABLATE_LEGACY) as tmp:
        output.write_text(tmp / "ablation.md", "\n".join(lines) + "\n")
        output.write_json(tmp / "ablation.json", rows)
    print("\n".join(lines))
    return rows
