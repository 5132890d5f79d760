"""A study for any robot: ``python -m bindings.sweep robot --model DIR --hand POINT --link POINT
[--posture Q | --samples N [--seed S]]``, DIR a folder written by ``python -m codegen --urdf FILE
--out DIR`` (docs/robot-study.md).

At one posture, for every named point j of the model (the link origins and fused frames the
folder's manifest lists), with the hand point's task (rows ``--hand-rows``, default x y z: its
position) as the prior task:

- the DME (eq. 8): matrix J_j M^-1;
- the RME (kinematic): matrix J_j (I - J_h+ J_h);
- the DRM (eq. 15): A_j = J_j M^-1 (I - B+ B), B = J_h M^-1,

each with its rank, measure (product of the nonzero singular values), rank-dimensional volume,
singular values, principal axes and semi-axes (J_j: rows ``--task-rows`` of the point's Jacobian,
default x y z). The posture is ``--posture`` (nv values [rad, or m for a prismatic coordinate], or
a .npy/.json file), else the centre of the sampling box (below): the middle of each joint's limits,
0 for an unlimited joint.

With ``--samples N``: N postures drawn uniformly from the sampling box (each coordinate in its
limits; an unlimited side: a 2 pi wide interval, [-pi, pi] for a joint with no limits), seeded by
``--seed``; ``--link``'s DRMM (and RMM) at each by Model.reconfiguration_map (the C loop), its
distribution, and the best posture (the largest DRMM), measured as above.

Outputs under ``<out>/robot/``: ``summary.json``, ``posture.png`` (three orthographic views of the
robot, segments between the body origins along the kinematic tree, the DRMEs drawn at their
points), and with ``--samples`` also ``samples.png`` (histograms), ``best.png`` (the best posture,
drawn as posture.png is) and ``samples.npz`` (every posture and its values); no posture.png then.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ..cli import options, output
from ..core import DEFAULT_RTOL, Model, dme, drm, rme
from ..core.folder import OPTS, LoadError, cache_dir, checked_sources, read_manifest
from ..figures import robot as figures
from ..cli.progress import progress
from ..cli.options import rows_list
from . import chunked
from .common import with_defaults

KIND = "python -m bindings.sweep robot"
LEGACY = ()  # no run wrote this folder before the folder marker
MAX_SAMPLES = 1_000_000  # ~8 nv bytes a posture held at once (Q), plus the values
BATCH = 4096  # postures a C call of the in-process run (the progress bar's step)
# postures a chunk of a chunked run: a setting (bench/README.md, bench-cluster), long enough that a
# chunk's fixed cost on the client stays a few percent
CHUNK = 65536
UNIT = "postures"
ROWS_DEFAULT = "xyz"
# this study's own options (--hand, --link, --task-rows, --hand-rows, --rtol are shared: _common)
OWN = (("model", "--model"), ("posture", "--posture"), ("samples", "--samples"), ("seed", "--seed"),
       ("robot_opt", "--robot-opt"), ("climb", "--climb"), ("climb_steps", "--climb-steps"))
CLIMB_STEPS = 400


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("robot (any robot: runs only when named)")
    g.add_argument("--model", type=Path, default=None, metavar="DIR",
                   help="the model folder, written by python -m codegen --urdf FILE --out DIR (required)")
    g.add_argument("--posture", default=None, metavar="Q",
                   help="the posture: nv comma-separated values [rad; m for a prismatic coordinate] in the "
                        "model's joint order, or a .npy or .json file holding them (default: the middle of "
                        "each joint's limits, 0 for an unlimited joint)")
    g.add_argument("--samples", type=options.integer(1, MAX_SAMPLES), default=None, metavar="N",
                   help=f"instead of one posture: N random postures, uniform in the joint limits, 1..{MAX_SAMPLES}")
    g.add_argument("--seed", type=options.integer(0), default=None,
                   help="the seed of --samples (default 0)")
    g.add_argument("--robot-opt", choices=[o[1:] for o in OPTS], default=None,
                   help="the C compiler's optimisation for the model's library (default O2; O1 compiles faster)")
    g.add_argument("--climb", action="store_const", const=True, default=None,
                   help="from the posture (or the best sample), climb --link's DRMM by the exact gradient in "
                        "the hand task's null space, the hand held still, joint limits respected "
                        "(bindings.core.climb): writes climb.png, climb_before.png, climb_after.png, climb.npz")
    g.add_argument("--climb-steps", type=options.integer(1, 100_000), default=None, metavar="N",
                   help=f"the climb's iterations at most (default {CLIMB_STEPS})")


def given(args) -> list[str]:
    """The options of this study that were given (the sweep refuses them when robot is not named)."""
    return [opt for name, opt in OWN if getattr(args, name, None) is not None]


def own(args) -> argparse.Namespace:
    return with_defaults(args, task_rows=ROWS_DEFAULT, hand_rows=ROWS_DEFAULT, rtol=DEFAULT_RTOL, seed=0,
                         robot_opt="O2", quiet=False, climb=False, climb_steps=CLIMB_STEPS)


# -- the model folder's joints and their ranges ------------------------------------------------------
def sampling_box(man: dict) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi), each (nv,), in the manifest's joint order: a joint's limits; an unlimited side
    2 pi from the other; no limits: [-pi, pi] (radians, or metres for a prismatic coordinate)."""
    lo, hi = [], []
    limits = man.get("limits") or {}
    for j in man["joints"]:
        a, b = (limits.get(j["name"]) or [None, None])
        a = None if a is None or not math.isfinite(a) else float(a)
        b = None if b is None or not math.isfinite(b) else float(b)
        if a is None and b is None:
            a, b = -math.pi, math.pi
        elif a is None:
            a = b - 2 * math.pi
        elif b is None:
            b = a + 2 * math.pi
        lo.append(a)
        hi.append(b)
    return np.array(lo), np.array(hi)


def _limited(man: dict) -> list[bool]:
    limits = man.get("limits") or {}
    return [j["name"] in limits for j in man["joints"]]


def parse_posture(text: str, man: dict) -> np.ndarray:
    """The posture of ``--posture`` (values or a .npy/.json file), checked: nv finite values, each
    within its joint's limits (an unlimited joint takes any finite value). OptionError if not."""
    nv = int(man["nv"])
    names = [j["name"] for j in man["joints"]]
    if text.lower().endswith((".npy", ".json")):
        path = Path(text)
        try:
            if text.lower().endswith(".npy"):
                raw = np.load(path, allow_pickle=False)
            else:
                raw = json.loads(path.read_text())
                if isinstance(raw, dict):
                    if "q" not in raw:
                        raise options.OptionError("--posture", f"{text}: a JSON object needs the key \"q\" (a list of "
                                                            f"{nv} numbers)")
                    raw = raw["q"]
        except OSError as exc:
            raise options.OptionError("--posture", f"cannot read {text}: {exc.strerror or exc}") from None
        except ValueError as exc:  # not JSON, not a .npy
            raise options.OptionError("--posture", f"{text}: not a posture file ({exc})") from None
        try:
            q = np.asarray(raw, dtype=np.float64)
        except (TypeError, ValueError):
            raise options.OptionError("--posture", f"{text}: expected {nv} numbers") from None
        if q.ndim != 1:
            raise options.OptionError("--posture", f"{text}: expected a list of {nv} numbers, got shape {q.shape}")
    else:
        parts = [p.strip() for p in text.split(",")]
        try:
            q = np.array([float(p) for p in parts])
        except ValueError:
            raise options.OptionError("--posture", f"expected {nv} comma-separated numbers or a .npy/.json file, "
                                                f"got {text!r}") from None
    if q.shape != (nv,):
        raise options.OptionError("--posture", f"expected {nv} values (the coordinates of {man['model']}: "
                                            f"{', '.join(names)}), got {q.size}")
    bad = [names[i] for i in range(nv) if not math.isfinite(q[i])]
    if bad:
        raise options.OptionError("--posture", f"must be finite: {bad[0]} is {q[names.index(bad[0])]!r}")
    lo, hi = sampling_box(man)
    for i, lim in enumerate(_limited(man)):
        if lim and not (lo[i] <= q[i] <= hi[i]):
            raise options.OptionError("--posture", f"{names[i]} = {q[i]:g} is outside its limits "
                                                f"[{lo[i]:g}, {hi[i]:g}]")
    return q


def validate(args) -> list[str]:
    """Every check before any work (no compile): OptionError naming the option, or the warnings."""
    a = own(args)
    if a.model is None:
        raise options.OptionError("--model", "the robot study needs --model DIR, a folder written by "
                                          "python -m codegen --urdf FILE --out DIR")
    try:
        _, man = read_manifest(a.model)
        points = [p["name"] for p in man["points"]]
        for j in man["joints"]:  # a joint without a name is a broken folder: say so here, not mid-run
            j["name"]
    except LoadError as exc:
        raise options.OptionError("--model", str(exc)) from None
    except (KeyError, TypeError) as exc:
        raise options.OptionError("--model", f"{a.model}/manifest.json: no points or joints ({exc})") from None
    if len(man["joints"]) != man["nv"]:
        raise options.OptionError("--model", f"{a.model}/manifest.json: {len(man['joints'])} joints for nv = {man['nv']}")
    for opt, name in (("--hand", a.hand), ("--link", a.link)):
        if name is None:
            raise options.OptionError(opt, f"the robot study needs {opt} POINT; the points of {man['model']} are "
                                        f"{', '.join(points)}")
        if name not in points:
            raise options.OptionError(opt, f"unknown point {name!r} of {man['model']}; its points are "
                                        f"{', '.join(points)}")
    if a.link == a.hand:
        raise options.OptionError("--link", f"{a.link} is also --hand: the measured point must differ from the hand "
                                         "(its DRM would be 0 by construction)")
    if a.posture is not None and a.samples is not None:
        raise options.OptionError("--posture", "give --posture or --samples, not both")
    if a.posture is not None:
        parse_posture(a.posture, man)
    warnings = []
    if getattr(args, "seed", None) is not None and a.samples is None:
        warnings.append("--seed is used only with --samples: ignored")
    return warnings


# -- the measures ------------------------------------------------------------------------------------
def _entry(e) -> dict:
    r = int(e.rank)
    out = {
        "rank": r,
        "measure": float(e.measure),
        "volume": float(e.volume),
        "singular_values": [float(s) for s in e.singular_values],
        "axes": [e.axes[:, i].tolist() for i in range(r)],
        "semi_axes": [(e.singular_values[i] * e.axes[:, i]).tolist() for i in range(r)],
    }
    if e.task_rank is not None:
        out["task_rank"] = int(e.task_rank)
    return out


def measure(model: Model, q: np.ndarray, hand: str, task_rows: str, hand_rows: str, rtol: float) -> dict:
    """Every point's DME, RME and DRM at q with ``hand``'s task as the prior task; positions of the
    points; the matrices A_j (for drawing, not in summary.json)."""
    M = model.mass_matrix(q)
    Jh = model.jacobian(q, hand, hand_rows)
    P = model.point_positions(q)
    points, matrices = {}, {}
    for i, p in enumerate(model.points):
        Jj = model.jacobian(q, p, task_rows)
        d = drm(M, Jj, Jh, rtol)
        points[p] = {"position": P[i].tolist(), "dme": _entry(dme(M, Jj, rtol)), "rme": _entry(rme(Jj, Jh, rtol)),
                     "drm": _entry(d)}
        matrices[p] = d.matrix
    return {"points": points, "matrices": matrices, "task_rank": points[hand]["drm"]["task_rank"]}


def sample(model: Model, count: int, seed: int, lo: np.ndarray, hi: np.ndarray, link: str, hand: str,
           task_rows: str, hand_rows: str, rtol: float, quiet: bool) -> dict:
    """``count`` postures uniform in [lo, hi] (numpy's default_rng(seed), one (count, nv) draw) and
    ``link``'s DRMM and RMM at each, by the C loop in chunks; the time it took."""
    rng = np.random.default_rng(seed)
    Q = lo + (hi - lo) * rng.random((count, model.nv))
    parts = []
    t0 = time.perf_counter()
    with progress(total=count, desc="robot samples", unit="posture", disable=quiet) as bar:
        for s in range(0, count, BATCH):
            parts.append(model.reconfiguration_map(Q[s:s + BATCH], link, hand, task_rows, hand_rows, rtol))
            bar.update(min(BATCH, count - s))
    seconds = time.perf_counter() - t0
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["Q"], out["seconds"] = Q, seconds
    return out


def _stats(v: np.ndarray) -> dict:
    qs = np.quantile(v, [0.05, 0.25, 0.5, 0.75, 0.95])
    return {"min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()), "std": float(v.std()),
            "p05": float(qs[0]), "p25": float(qs[1]), "median": float(qs[2]), "p75": float(qs[3]),
            "p95": float(qs[4]), "zero_count": int(np.count_nonzero(v == 0.0))}


# -- the study ---------------------------------------------------------------------------------------
def _public(res: dict) -> dict:
    return {k: v for k, v in res.items() if k != "matrices"}


def run(out_dir: Path, args) -> dict:
    validate(args)
    a = own(args)
    t0 = time.perf_counter()
    model = Model.load(a.model, opt="-" + a.robot_opt)
    compile_s = time.perf_counter() - t0
    d = Path(out_dir) / "robot"
    with output.staged_folder(d, KIND, LEGACY) as tmp:
        summary = _study(tmp, model, a, compile_s)
    _say(summary, d)
    return summary


def _study(d: Path, model: Model, a, compile_s: float, samples: dict | None = None) -> dict:
    """The study into ``d``; ``samples``: sample()'s result computed elsewhere (the chunked run,
    plan()), else computed here."""
    man = model.manifest
    if model.joint_names != [j["name"] for j in man["joints"]]:
        raise ValueError(f"--model: {a.model}: the compiled joints differ from manifest.json")
    lo, hi = sampling_box(man)
    t0 = time.perf_counter()
    summary = {
        "study": "robot",
        "model": {"folder": str(a.model), "name": model.name, "nv": model.nv, "joints": model.joint_names,
                  "points": model.points, "description_sha256": model.description_sha256,
                  "urdf_robot": (man.get("notes") or {}).get("urdf", {}).get("robot"),
                  "compile_opt": "-" + a.robot_opt, "load_seconds": compile_s},
        "hand": a.hand, "link": a.link, "hand_rows": a.hand_rows, "task_rows": a.task_rows, "rtol": a.rtol,
        "prior_task": f"{a.hand}, rows {' '.join(rows_list(a.hand_rows))}",
        "definitions": {
            "dme": "J_j M^-1 (eq. 8)", "rme": "J_j (I - J_h+ J_h)", "drm": "A_j = J_j M^-1 (I - B+ B), B = J_h M^-1",
            "measure": "product of the nonzero singular values (DRMM, eq. 23, for the DRM)",
            "volume": "rank-dimensional volume: 2 s1, pi s1 s2, 4/3 pi s1 s2 s3, ...",
            "axes": "unit principal axes (rank of them) in the task rows' coordinates (world-aligned); "
                    "semi_axes = singular value x axis",
            "units": "DRM/DME: task acceleration per unit torque norm (m/s^2 per N m for position rows); "
                     "RME: task velocity per unit joint-velocity norm",
        },
        "ranges": {n: [float(x), float(y)] for n, x, y in zip(model.joint_names, lo, hi)},
        "range_rule": "a joint's limits; an unlimited side 2 pi from the other; no limits: [-pi, pi] "
                      "(rad, or m for a prismatic coordinate)",
        "warnings": [],
    }
    if a.samples is not None:
        s = samples if samples is not None else \
            sample(model, a.samples, a.seed, lo, hi, a.link, a.hand, a.task_rows, a.hand_rows, a.rtol, a.quiet)
        best = int(np.argmax(s["drmm"]))
        q = s["Q"][best]
        summary["mode"] = "samples"
        summary["samples"] = {
            "count": int(a.samples), "seed": int(a.seed),
            "distribution": "uniform in ranges, numpy.random.default_rng(seed).random((count, nv))",
            "method": f"Model.reconfiguration_map (one C loop per chunk of {BATCH} postures)",
            "seconds": s["seconds"], "seconds_per_posture": s["seconds"] / a.samples,
            "drmm": _stats(s["drmm"]), "rmm": _stats(s["rmm"]),
            "rank_drm_counts": {str(r): int(c) for r, c in zip(*np.unique(s["rank_drm"], return_counts=True))},
        }
        summary["best"] = {"index": best, "q": q.tolist(), "drmm": float(s["drmm"][best]),
                           "rmm": float(s["rmm"][best]), "rank": int(s["rank_drm"][best])}
        if s["drmm"][best] == 0.0:
            summary["warnings"].append(f"{a.link}'s DRMM is 0 at every sampled posture: no best posture "
                                       "(the one drawn is the first)")
        summary["posture"] = {"source": f"the best of {a.samples} samples (seed {a.seed})", "q": q.tolist()}
        _write_npz(d / "samples.npz", s)
        figures.draw_samples(d / "samples.png", s, best, a.link, a.hand, a.seed)
        figure, title = "best.png", f"{model.name}: the best of {a.samples} postures (seed {a.seed})"
        files = ["samples.npz", "samples.png"]
    else:
        if a.posture is not None:
            q = parse_posture(a.posture, man)
            source = f"--posture {a.posture}"
        else:
            q = 0.5 * (lo + hi)
            source = "default: the middle of each joint's limits (0 for an unlimited joint)"
        summary["mode"] = "posture"
        summary["posture"] = {"source": source, "q": q.tolist()}
        figure, title = "posture.png", f"{model.name} at {source}"
        files = []
    summary["posture"]["q_by_joint"] = dict(zip(model.joint_names, q.tolist()))
    res = measure(model, q, a.hand, a.task_rows, a.hand_rows, a.rtol)
    summary["task_rank"] = res["task_rank"]
    summary["points"] = _public(res)["points"]
    summary["link_drm"] = {k: res["points"][a.link]["drm"][k] for k in ("rank", "measure", "volume")}
    if res["points"][a.link]["drm"]["rank"] == 0:
        summary["warnings"].append(f"{a.link}'s DRM is rank 0 at the posture: it cannot move without moving "
                                   f"{a.hand}'s task (or does not move at all)")
    figures.draw(d / figure, title, man, model, q, res, a.hand, a.link, a.task_rows)
    if a.climb:
        files += _climb(d, summary, man, model, q, a)
    summary["figures"] = [f for f in files + [figure] if f.endswith(".png")]
    summary["files"] = ["summary.json"] + files + [figure]
    summary["seconds"] = time.perf_counter() - t0
    output.write_json(d / "summary.json", summary)
    return summary


def _climb(d: Path, summary: dict, man: dict, model: Model, q0: np.ndarray, a) -> list[str]:
    """--climb: the null-space climb of --link's DRMM from q0 with the hand's task held; its
    figures and summary entry; the files written."""
    from ..core import DrmError, climb

    # a start on a joint limit is fine; one a rounding outside it is put back
    lo = np.array([model._m.lower[i] for i in range(model.nv)])
    hi = np.array([model._m.upper[i] for i in range(model.nv)])
    q0 = np.clip(q0, lo, hi)
    t0 = time.perf_counter()
    status = "ok"
    try:
        c = climb(model, q0, a.link, a.hand, rows_j=a.task_rows, rows_n=a.hand_rows, kind="drmm",
                  iterations=a.climb_steps, rtol=a.rtol)
    except DrmError as exc:  # a rank change on the way: report where it started instead
        status = str(exc)
        c = None
    seconds = time.perf_counter() - t0
    if c is None:
        summary["warnings"].append(f"climb stopped at once: {status}")
        summary["climb"] = {"status": status}
        return []
    qe = c.Q[-1]
    before = measure(model, c.Q[0], a.hand, a.task_rows, a.hand_rows, a.rtol)
    after = measure(model, qe, a.hand, a.task_rows, a.hand_rows, a.rtol)
    P0, P1 = model.forward_kinematics(c.Q[0])[a.hand], model.forward_kinematics(qe)[a.hand]
    at_limit = [n for n, x, l, h in zip(model.joint_names, qe, lo, hi) if x <= l + 1e-3 or x >= h - 1e-3]
    summary["climb"] = {
        "status": status, "method": "bindings.core.climb (runtime/climb.c): dq = k (I - J_h+ J_h) grad DRMM, "
                                    "exact gradient (runtime/gradient.c), gain 1, steps <= 0.02 rad",
        "held": f"{a.hand}, rows {' '.join(rows_list(a.hand_rows))}", "steps": int(c.steps),
        "drmm_start": float(c.measure[0]), "drmm_end": float(c.measure[-1]),
        "gain_percent": float(100 * (c.measure[-1] / c.measure[0] - 1)) if c.measure[0] > 0 else None,
        "max_drift_m": float(c.drift.max()), "hand_moved_m": float(np.linalg.norm(P1 - P0)),
        "q_start": c.Q[0].tolist(), "q_end": qe.tolist(), "joints_at_limit": at_limit, "seconds": seconds,
    }
    output.atomic_write(d / "climb.npz", lambda fh: np.savez_compressed(fh, Q=c.Q, drmm=c.measure, drift=c.drift))
    figures.draw_climb(d / "climb.png", c, a.link, a.hand, model.name)
    figures.draw(d / "climb_before.png", f"{model.name}: the climb's start", man, model, c.Q[0], before, a.hand, a.link,
         a.task_rows)
    figures.draw(d / "climb_after.png", f"{model.name}: after {c.steps} steps of the climb", man, model, qe, after, a.hand,
         a.link, a.task_rows)
    return ["climb.npz", "climb.png", "climb_before.png", "climb_after.png"]


def _write_npz(path: Path, s: dict) -> None:
    keys = ("Q", "drmm", "rmm", "rank_drm", "rank_rme", "sv_drm", "sv_rme")
    output.atomic_write(path, lambda fh: np.savez_compressed(fh, **{k: s[k] for k in keys}))


def _say(summary: dict, d: Path) -> None:
    m = summary["model"]
    print(f"robot ({m['name']}, nv {m['nv']}, {summary['mode']}: {summary['posture']['source']}, "
          f"{summary['seconds']:.2f} s, model load {m['load_seconds']:.1f} s):")
    if summary["mode"] == "samples":
        s = summary["samples"]
        print(f"  {summary['link']} DRMM over {s['count']} postures: median {s['drmm']['median']:.4g}, "
              f"max {s['drmm']['max']:.4g} ({s['seconds_per_posture'] * 1e6:.1f} us a posture)")
    for kind in ("dme", "rme", "drm"):
        e = summary["points"][summary["link"]][kind]
        print(f"  {summary['link']} {kind.upper():3s}: rank {e['rank']}, measure {e['measure']:.4g}, "
              f"volume {e['volume']:.4g}")
    if "steps" in summary.get("climb", {}):
        c = summary["climb"]
        print(f"  climb: {summary['link']} DRMM {c['drmm_start']:.4g} -> {c['drmm_end']:.4g} in {c['steps']} steps, "
              f"{summary['hand']} drift {c['max_drift_m']:.2g} m, at a limit: {', '.join(c['joints_at_limit']) or '-'}")
    for w in summary["warnings"]:
        print(f"  warning: {w}")
    print(f"  wrote {d}/")


# -- the chunked run: --samples postures, CHUNK a chunk, the model shipped to the workers ----------
def in_process(args) -> str | None:
    """One posture (no --samples) runs here; samples run chunked when they are more than one chunk."""
    return None if getattr(args, "samples", None) is not None else \
        "one posture (no --samples): runs in this process, unchunked"


def chunked_checks(args, given) -> None:
    """OptionError where a chunked run refuses the options: it needs --samples."""
    if getattr(args, "samples", None) is None:
        raise options.OptionError(given[0], "the robot study runs chunked only with --samples N")


def model_sources(folder) -> dict:
    """The files of a model folder a worker needs to build it: manifest.json and every file it lists
    (codegen's "files", each checked against its SHA-256: the looped kernels' too), {name: bytes},
    and their hash."""
    d, man = read_manifest(folder)
    files = {"manifest.json": (d / "manifest.json").read_bytes(), **checked_sources(d, man)}
    h = hashlib.sha256()
    for k in sorted(files):
        h.update(k.encode() + b"\0" + files[k] + b"\0")
    return {"sha256": h.hexdigest(), "files": files}


_LOADED: dict = {}


def shipped_model(sources: dict, opt: str):
    """The Model of shipped sources, on a worker: written once to the cache under their hash (a
    temporary folder renamed into place), compiled once (bindings.core.folder), kept for the process."""
    key = (sources["sha256"], opt)
    if key not in _LOADED:
        d = cache_dir() / "shipped" / sources["sha256"][:32]
        if not (d / "manifest.json").is_file():
            d.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=".ship-", dir=d.parent))
            for name, data in sources["files"].items():
                (tmp / name).write_bytes(data)
            try:
                os.rename(tmp, d)
            except OSError:  # another process of this machine was first: the same files
                import shutil
                shutil.rmtree(tmp, ignore_errors=True)
        _LOADED[key] = Model.load(d, opt=opt)
    return _LOADED[key]


def chunk(sources: dict, opt: str, seed: int, lo, hi, start: int, stop: int, link: str, hand: str,
                task_rows: str, hand_rows: str, rtol: float):
    """Postures start..stop of the study's stream (default_rng(seed).random((count, nv)), one
    64-bit draw a value: the generator is advanced start * nv draws) and their measures."""
    model = shipped_model(sources, opt)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    rng = np.random.default_rng(seed)
    rng.bit_generator.advance(start * model.nv)
    Q = lo + (hi - lo) * rng.random((stop - start, model.nv))
    r = model.reconfiguration_map(Q, link, hand, task_rows, hand_rows, rtol)
    return chunked.arrays_table({"Q": Q, "drmm": r["drmm"], "rmm": r["rmm"], "rank_drm": r["rank_drm"],
                                 "rank_rme": r["rank_rme"], "sv_drm": r["sv_drm"], "sv_rme": r["sv_rme"]})


def plan(args) -> chunked.Plan:
    validate(args)
    a = own(args)
    src = model_sources(a.model)
    _, man = read_manifest(a.model)
    lo, hi = sampling_box(man)
    size = args.chunk or CHUNK
    opt = "-" + a.robot_opt
    inputs = {"model_sources_sha256": src["sha256"], "samples": a.samples, "seed": a.seed, "link": a.link,
              "hand": a.hand, "task_rows": a.task_rows, "hand_rows": a.hand_rows, "rtol": a.rtol, "opt": opt,
              "chunk": size}
    tasks = [((s, e), chunk, (src, opt, a.seed, lo.tolist(), hi.tolist(), s, e, a.link, a.hand, a.task_rows,
                              a.hand_rows, a.rtol)) for s, e in chunked.spans(a.samples, size)]

    def derive(folder: Path, tables: list, elapsed: float, shown: Path | None = None) -> dict:
        s = chunked.table_arrays(tables)
        s["seconds"] = elapsed
        t0 = time.perf_counter()
        model = Model.load(a.model, opt=opt)
        summary = _study(folder, model, a, time.perf_counter() - t0, samples=s)
        summary["samples"]["method"] = (f"Model.reconfiguration_map in chunks of {size} postures "
                                        "(bindings.sweep.robot.plan; seconds: the chunks' wall time)")
        output.write_json(folder / "summary.json", summary)
        _say(summary, shown or folder)
        return summary
    return chunked.Plan("robot", KIND, inputs, tasks, derive, lambda inp: {"postures": [inp[0], inp[1]]})
