"""A reproducible search for the nearest variant of the walking model that walks (docs/walker.md,
"The search"), and the ablation of the defaults; ``python -m bindings.walk_search`` runs them.

The paper's gains, feed-forward torques, friction and sampling stay fixed; the choices the paper
does not make (the head target's lead and speed, its height, the start posture) and the
candidate mechanisms this project adds (swing-knee and swing-ankle torques phased like eq. (26),
a return spring on the ankles, a spring on the trunk pitch joint, the swap rule, the toe joint's
range) are drawn from SPACE: first ``trials`` uniformly at random, then ``refine`` more as
Gaussian perturbations of the best so far. Every trial simulates ``duration`` seconds at each
gain; it is ranked by OBJECTIVES: "distance", (1) no fall and every physical invariant met, (2)
the forward distance walked; or "paper", (1) the same, (2) the closest to the paper's stride and
speed with the least work of the added mechanisms (each of which may then also be switched off).
Same seed, same table.
"""
from __future__ import annotations

import csv
import math
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np

from ..cli import output
from codegen.humanoid_model import PAPER_WALK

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
# the added mechanisms, each as the parameters that switch it off (the "paper" objective draws an
# on/off choice for each: fewer mechanisms are preferred)
MECHANISMS = {"swing_knee": {"amp_f6": 0.0}, "swing_ankle": {"amp_f7": 0.0}, "ankle_spring": {"k_ankle": 0.0},
              "trunk_spring": {"k_trunk": 0.0}}
# the "paper" objective's penalty of a walk that lasted: relative distances to the paper's stride and
# speed, the added mechanisms' share of all torque sources' absolute work, each mechanism switched on
PAPER_WEIGHTS = {"stride": 1.0, "speed": 1.0, "added_share": 0.5, "mechanism": 0.05}
OBJECTIVES = ("distance", "paper")
MAX_TRIALS = 1_000_000
MAX_WORKERS = 256
OUTCOME = ["trial", "stage", "score", "walked", "t_end", "steps_per_gain", "distance_per_gain", "mean_step_m",
           "step_time_s", "invariants_ok"]
# the "paper" objective's columns: per gain, and (what limits a longer step) over the gains: the fall
# reasons, the largest fraction of time a loaded contact slid, the closest approach to a joint stop
# (max_stop_overrun: < 0 short of it), the largest friction ratio |p_t| / (mu p_n)
PAPER_OUTCOME = ["stride_per_gain", "speed_per_gain", "added_share", "mechanisms_on", "penalty", "fall_reasons",
                 "slip_fraction", "stop_approach_rad", "friction_ratio"]


def space(objective: str = "distance") -> dict:
    """the points a search of that objective draws: SPACE, and for "paper" an on/off choice per
    added mechanism (MECHANISMS) after it"""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective: expected one of {OBJECTIVES}, got {objective!r}")
    if objective == "distance":
        return dict(SPACE)
    return {**SPACE, **{f"{m}_on": (None, None, "choice", (1, 0)) for m in MECHANISMS}}


def columns(objective: str = "distance") -> list:
    return OUTCOME + (PAPER_OUTCOME if objective == "paper" else []) + list(space(objective))


def _ignore_sigint() -> None:
    """Pool workers: Ctrl-C is the parent's to handle (one line, the workers terminated), not a
    traceback from every worker."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def sample(rng: np.random.Generator, center: dict | None = None, sigma: float = 0.1, objective: str = "distance") -> dict:
    """One point of space(objective): uniform, or (center given) a Gaussian step of sigma times
    each range from center, clipped to the range (a discrete choice kept with probability 0.8)."""
    x = {}
    for k, spec in space(objective).items():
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
    for m, off in MECHANISMS.items():
        if x.get(f"{m}_on", 1) == 0:
            kw.update(off)
    return kw


def default_point(objective: str = "distance") -> dict:
    """the walker table's defaults and gait.START as a point of space(objective) (every mechanism on):
    what ``--start defaults`` starts a search from"""
    d = walker.DEFAULTS
    x = {}
    for k, spec in space(objective).items():
        if k.endswith("_on"):
            x[k] = 1
        elif k == "swap_rule":
            x[k] = {v: n for n, v in walker.SWAP_RULES.items()}[int(d["swap_rule"])]
        elif k == "toe_min":
            x[k] = float(d["lower"]["q1"])
        elif spec[2] == "init":
            x[k] = float(gait.START[k])
        else:
            x[k] = float(d[k])
    return x


# the walking study's second settings set, "closest to the paper" (docs/walker.md, "Closest to the
# paper"): the best point of this "paper" search, as it wrote it in best.json; a setting, not a result
PAPER_CLOSEST_COMMAND = ("python -m bindings.walk_search --objective paper --start defaults --out DIR --trials 500 "
                         "--refine 3000 --seed 5 --duration 20")
PAPER_CLOSEST = {
    "target_lead": 0.5450415344495825,
    "v_d": 0.8813267503886858,
    "head_z": 2.2213300678216124,
    "amp_f6": 13.976007732719689,
    "phase_f6": 0.3515929085903164,
    "amp_f7": 23.97163338369354,
    "phase_f7": 3.117549226937505,
    "k_ankle": 49.383631108781174,
    "ankle_rest": 0.039230252324761426,
    "k_trunk": 204.27481424417502,
    "toe_min": -0.6476582793514265,
    "crouch": 0.07519673609220064,
    "hip_f": -0.1332702038153283,
    "knee_f": 0.6915861182093257,
    "lean_rate": 0.0,
    "swap_rule": "flat",
    "swing_knee_on": 1,
    "swing_ankle_on": 1,
    "ankle_spring_on": 1,
    "trunk_spring_on": 1,
}


def closest_kwargs(gain: float) -> dict:
    """gait.run's keyword arguments of the "closest to the paper" settings at that gain"""
    return run_kwargs(PAPER_CLOSEST, gain)


def mechanisms_in(params: dict) -> list:
    """the added mechanisms a walker's parameters (gait's summary "params") have on"""
    return [m for m, off in MECHANISMS.items() if any(params[k] != v for k, v in off.items())]


def mechanisms_on(x: dict) -> int:
    """how many of the added mechanisms the point x keeps on (a mechanism without a switch is on)"""
    return sum(1 for m in MECHANISMS if x.get(f"{m}_on", 1) != 0)


def paper_penalty(stride, speed, added_share, n_on: int):
    """the "paper" objective's penalty (PAPER_WEIGHTS; None without a stride or a speed)"""
    if stride is None or speed is None:
        return None
    w = PAPER_WEIGHTS
    return (w["stride"] * abs(stride / PAPER_WALK["stride_m"] - 1.0) + w["speed"] * abs(speed / PAPER_WALK["speed_kmh"] - 1.0)
            + w["added_share"] * (added_share or 0.0) + w["mechanism"] * n_on)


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
    share = s["work_by_source_J"]["added_share"]
    inv = s["invariants"]
    slip = sum(v for k, v in s["contact_states"]["fractions"].items() if "SLIP" in k)
    return {"score": (100.0 if walked else s["t_end"]) + max(dist, 0.0), "walked": walked, "fell": s["fell"],
            "t_end": s["t_end"], "steps": s["steps"], "distance_m": dist, "mean_step_m": s["stride_m"],
            "step_time_s": s["step_time_s"], "invariants_ok": ok, "speed_kmh": s["speed_kmh"],
            "added_share": share, "penalty": paper_penalty(s["stride_m"], s["speed_kmh"], share, mechanisms_on(x)),
            "fall_reason": s["fall"]["reason"] if s["fell"] else "", "slip_fraction": float(slip),
            "stop_approach_rad": inv["max_stop_overrun_rad"]["value"], "friction_ratio": inv["max_friction_ratio"]["value"]}


def evaluate(args) -> dict:
    """One point at every gain: the score is the mean over the gains of (100 if it walked the
    whole duration with every invariant met, else the time it lasted) + the distance walked; the
    other columns are the first gain's, with walked_all and the worst t_end over the gains."""
    x, gains, duration, objective = args
    runs = []
    for g in gains:
        r = _one(x, g, duration)
        if "error" in r:
            return r
        if objective == "paper":  # a walk that lasted: 100 less ten times its penalty; else the time it lasted
            r["score"] = 100.0 - 10.0 * r["penalty"] if r["walked"] and r["penalty"] is not None else r["t_end"]
        runs.append(r)
    out = dict(runs[0])
    out["score"] = float(np.mean([r["score"] for r in runs]))
    if objective == "paper":
        f = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
        out["stride_per_gain"] = "/".join(f(r["mean_step_m"]) for r in runs)
        out["speed_per_gain"] = "/".join(f(r["speed_kmh"]) for r in runs)
        shares = [r["added_share"] for r in runs if r["added_share"] is not None]
        out["added_share"] = float(np.mean(shares)) if shares else None
        out["mechanisms_on"] = mechanisms_on(x)
        out["fall_reasons"] = "/".join(r["fall_reason"] or "-" for r in runs)
        out["slip_fraction"] = max(r["slip_fraction"] for r in runs)
        out["stop_approach_rad"] = max(r["stop_approach_rad"] for r in runs)
        out["friction_ratio"] = max(r["friction_ratio"] for r in runs)
        pens = [r["penalty"] for r in runs]
        out["penalty"] = float(np.mean(pens)) if all(p is not None for p in pens) else None
    out["walked"] = all(r["walked"] for r in runs)
    out["t_end"] = min(r["t_end"] for r in runs)
    out["steps_per_gain"] = "/".join(str(r["steps"]) for r in runs)
    out["distance_per_gain"] = "/".join(f"{r['distance_m']:.2f}" for r in runs)
    return out


def search(trials: int, refine: int, seed: int, duration: float, gains: list, workers: int,
           progress: bool = True, start: dict | None = None, objective: str = "distance") -> list:
    sp = space(objective)
    cols = columns(objective)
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
        it = mapper(evaluate, [(p, gain, duration, objective) for p in points])
        for p, r in zip(points, it):
            row = {"trial": len(rows) + len(out), "stage": stage}
            row.update({k: r.get(k) for k in cols if k in r})
            row.update(p)
            if "error" in r:
                row.update(score=-1.0, walked=False, fell=None)
            out.append(row)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(best=f"{max(x['score'] for x in rows + out):.2f}")
        return out

    try:
        if start is not None:  # a switch the start lacks (a "distance" search's point) is on
            rows += batch([{k: start.get(k, 1) if k.endswith("_on") else start[k] for k in sp}], "start")
        rows += batch([sample(rng, objective=objective) for _ in range(trials)], "random")
        done = 0
        while done < refine:
            top = sorted(rows, key=lambda r: -r["score"])[:8]
            n = min(16, refine - done)
            pts = [sample(rng, center=top[i % len(top)], sigma=0.08, objective=objective) for i in range(n)]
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


LONG_STEP_M = 0.25  # stride_limits: a trial's step counts as long from here (the defaults walk 0.14-0.16 m)


def _strides(r: dict) -> list:
    return [float(v) for v in str(r.get("stride_per_gain") or "").split("/") if v not in ("", "-")]


def stride_limits(rows: list) -> list:
    """What the trials of a "paper" search say about what stops a longer step: the longest mean
    step of the trials that walked at every gain, and for the trials whose mean step at some gain
    was at least LONG_STEP_M, how they ended (fall reasons), how far they came to a joint stop, how
    much they slid and whether friction reached its cone."""
    walked = [r for r in rows if r.get("walked")]
    best = max(walked, key=lambda r: min(_strides(r) or [0.0]), default=None)
    out = [f"What stops a longer step ({len(rows)} trials):", ""]
    if best is not None:
        out.append(f"- walked at every gain: {len(walked)}; the longest mean step among them (its shortest over "
                   f"the gains): {min(_strides(best)):.3f} m (trial {best['trial']}, {best['stride_per_gain']} m)")
    longs = [r for r in rows if max(_strides(r) or [0.0]) >= LONG_STEP_M and (r.get("steps_per_gain") or "")]
    out.append(f"- trials with a mean step >= {LONG_STEP_M:g} m at some gain: {len(longs)}, of which walked at every "
               f"gain: {sum(1 for r in longs if r.get('walked'))}")
    if longs:
        reasons = {}
        for r in longs:
            for x in str(r.get("fall_reasons") or "").split("/"):
                reasons[x] = reasons.get(x, 0) + 1
        out.append("- how their walks ended, over the gains (\"-\": no fall): "
                   + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])))
        stop = np.array([float(r["stop_approach_rad"]) for r in longs if r.get("stop_approach_rad") is not None])
        slip = np.array([float(r["slip_fraction"]) for r in longs if r.get("slip_fraction") is not None])
        fr = np.array([float(r["friction_ratio"]) for r in longs if r.get("friction_ratio") is not None])
        if len(stop):
            out.append(f"- closest approach to a joint stop (max_stop_overrun, < 0 short of it): median {np.median(stop):.3f} "
                       f"rad, {int(np.sum(stop > 0))} of {len(stop)} reached a stop")
        if len(slip):
            out.append(f"- time a loaded contact slid (largest over the gains): median {100 * np.median(slip):.1f} %, "
                       f"max {100 * np.max(slip):.1f} %")
        if len(fr):
            out.append(f"- friction at its cone (|p_t| = mu p_n) at some step: {int(np.sum(fr > 1 - 1e-9))} of {len(fr)}")
    return out


def read_rows(path: Path, objective: str = "paper") -> list:
    """A search.csv written by a search of that objective, its values typed back (the points'
    numbers as floats, the switches as ints, walked as a bool)"""
    sp = space(objective)
    rows = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            r = dict(r)
            r["walked"] = r.get("walked") == "True"
            r["stride_per_gain"] = (r.get("stride_per_gain") or "").replace("n/a", "-")
            for k in ("stop_approach_rad", "slip_fraction", "friction_ratio"):
                r[k] = float(r[k]) if r.get(k) not in (None, "") else None
            r["point"] = None if not r.get("steps_per_gain") else {
                k: (r[k] if sp[k][2] == "choice" and not k.endswith("_on") else int(r[k]) if k.endswith("_on")
                    else float(r[k])) for k in sp}
            rows.append(r)
    return rows


def stop_sides(rows: list, gain: float, n: int = 40, seed: int = 0) -> dict:
    """Up to n of the trials whose mean step reached LONG_STEP_M (drawn with seed), rerun at that
    gain with every control period recorded: in how many each joint with a stop reached its lower
    or its upper stop (within 0.002 rad), and how each ended."""
    longs = [r for r in rows if r.get("point") and max(_strides(r) or [0.0]) >= LONG_STEP_M]
    rng = np.random.default_rng(seed)
    pick = [longs[i] for i in rng.choice(len(longs), min(n, len(longs)), replace=False)] if longs else []
    idx = walker.table(walker.DEFAULT_ROOT).idx
    counts, ends = {}, {}
    for r in pick:
        kw = run_kwargs(r["point"], gain)
        kw.pop("gain")
        res = gait.run(gain=gain, steps=walker.MAX_STEPS, max_time=20.0, progress=False, drmsi_every=0, **kw)
        q, p = res["trajectory"]["q"], res["summary"]["params"]
        for j in ("q1", "q3", "q6", "q8"):
            lo, hi = p["lower"][j], p["upper"][j]
            for side, hit in (("lower", q[:, idx[j]].min() <= lo + 0.002), ("upper", q[:, idx[j]].max() >= hi - 0.002)):
                if hit:
                    counts[f"{j} {side}"] = counts.get(f"{j} {side}", 0) + 1
        e = (res["summary"]["fall"] or {}).get("reason") or "no fall"
        ends[e] = ends.get(e, 0) + 1
    return {"trials": len(pick), "of": len(longs), "gain": gain, "stops": dict(sorted(counts.items())), "ends": ends}


def fewest_mechanisms(rows: list, gains: list, steps: int = 200) -> list:
    """The trials that walked at every gain with the fewest added mechanisms on: for each set of
    mechanisms switched off, how many, and the best of them (by score) walked ``steps`` steps at
    each gain (lines of text)."""
    walked = [r for r in rows if r.get("walked") and r.get("point")]
    if not walked:
        return ["No trial walked at every gain."]
    least = min(mechanisms_on(r["point"]) for r in walked)
    groups = {}
    for r in walked:
        if mechanisms_on(r["point"]) == least:
            off = tuple(m for m in MECHANISMS if r["point"].get(f"{m}_on", 1) == 0)
            groups.setdefault(off, []).append(r)
    out = [f"The fewest added mechanisms among the {len(walked)} trials that walked at every gain: {least} of "
           f"{len(MECHANISMS)}"]
    for off, rs in sorted(groups.items()):
        b = max(rs, key=lambda r: float(r["score"]))
        cells = []
        for g in gains:
            kw = run_kwargs(b["point"], g)
            kw.pop("gain")
            s = gait.run(gain=g, steps=steps, progress=False, drmsi_every=0, record_every=50, **kw)["summary"]
            fell = f"falls at {s['fall']['t']:.2f} s" if s["fell"] else "no fall"
            st = "n/a" if s["stride_m"] is None else f"{s['stride_m']:.3f} m"
            cells.append(f"K_z {g:g}: {s['steps']} steps, {fell}, {st}, added work share "
                         f"{100 * (s['work_by_source_J']['added_share'] or 0):.1f} %, invariants "
                         f"{'met' if s['invariants']['all_ok'] else 'FAILED'}")
        out.append(f"- off: {', '.join(off) or 'none'}: {len(rs)} trials; the best (trial {b['trial']}) for {steps} "
                   f"steps: " + "; ".join(cells))
    return out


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
    objective = meta.get("objective", "distance")
    sp, cols = space(objective), columns(objective)
    ranked = sorted(rows, key=lambda r: -r["score"])

    def csv_text(fh):
        import io
        s = io.StringIO()
        wr = csv.DictWriter(s, fieldnames=cols, extrasaction="ignore")
        wr.writeheader()
        for r in rows:
            wr.writerow(r)
        fh.write(s.getvalue().encode())
    files = [output.atomic_write(out / "search.csv", csv_text)]
    lines = [f"Search: {meta['trials']} random + {meta['refine']} refined trials"
             f"{' from ' + meta['start'] if meta.get('start') else ''}, seed {meta['seed']}, {meta['duration']} s each "
             f"at K_z = {', '.join(f'{g:g}' for g in meta['gains'])} ({meta['wall_s']:.0f} s wall). "
             f"{sum(1 for r in rows if r['walked'])} of {len(rows)} walked at every gain without a fall with every "
             "invariant met." + (" Ranked by the paper objective: 100 - 10 x (|stride / 0.43 - 1| + |speed / 2.15 - 1| "
                                 f"+ {PAPER_WEIGHTS['added_share']:g} x the added mechanisms' work share + "
                                 f"{PAPER_WEIGHTS['mechanism']:g} per mechanism on), averaged over the gains."
                                 if objective == "paper" else ""),
             "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in ranked[:20]:
        lines.append("| " + " | ".join(_fmt(r.get(k)) for k in cols) + " |")
    if objective == "paper":
        lines += ["", *stride_limits(rows)]
    files.append(output.write_text(out / "search.md", "\n".join(lines) + "\n"))
    best = ranked[0]
    point = {k: best[k] for k in sp}
    files.append(output.write_json(out / "best.json", {"point": point, "run_kwargs": run_kwargs(point, meta["gains"][0]),
                                                    "outcome": {k: best.get(k) for k in cols[:len(cols) - len(sp)]},
                                                    "meta": meta}))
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
