"""The paper's humanoid (Section V-B, Fig. 14): DRM ellipsoids of its links with the head position
as the prior task, at a few postures, with the supporting foot flat (17 DOF) and on its toe
(18 DOF).

For every posture and contact variant, with B = J_h M^-1 (J_h: the head point's position
Jacobian, 3 x n) and, for each measured point j, A_j = J_j M^-1 (I - B+ B) (J_j: the point's
position Jacobian), it reports the DRME's singular values, rank, DRMM w_j (product of the nonzero
singular values, eq. 23) and volume V_j (the rank-dimensional volume: 2 s1 for a segment,
pi s1 s2 for an ellipse, 4/3 pi s1 s2 s3 for an ellipsoid), and the DRMSI W = sum_j a_j V_j
(eq. 24) over the links j = 1..n-1, each represented by its distal point (the knee for the
supporting shank, the hand tip for a hand, ...; see LINK_TIPS). The weights a_j are explicit:
``unit`` (a_j = 1, the default) or ``hundredfold`` (a_j = 100^rank_j: every singular value scaled
by 100, the paper's "singular-values increase a hundredfold").

The model is the right-support humanoid (codegen/humanoid_model.py; left support is its mirror
image and has the same measures). Outputs under ``<out>/humanoid/``: ``summary.json``, one figure
per posture (``posture_<name>.png``: three orthographic views per contact variant, DRMEs drawn
at their points, scaled) and ``drmsi_crouch.png`` (DRMSI against crouch depth in both variants).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from codegen import humanoid_model as H

from ..cli import options, output
from ..core import DEFAULT_RTOL, Model
from ..figures import humanoid as figures
# the measures live in the library (bindings/humanoid/measures.py); the study draws and tabulates them
from ..humanoid.measures import MODELS, TASK_POINT, WEIGHTS, measure, weight
from ..cli.progress import progress
from . import chunked

def _q(**kw) -> np.ndarray:
    """A right-support posture in toe coordinates q1..q18 [rad] from keyword angles."""
    q = np.zeros(18)
    for k, v in kw.items():
        q[int(k[1:]) - 1] = v
    return q


def crouch(a: float, trunk: float = 0.0) -> np.ndarray:
    """Both shanks forward by a, thighs back by a, pelvis level, feet flat; trunk pitched."""
    return H.crouch(a, trunk, "toe")


# name -> (description, q1..q18); postures with q1 = 0 are evaluated in both contact variants
POSTURES = {
    "upright": ("standing, knees bent 0.1 rad (the exact zero posture is degenerate for the DRM, "
                "docs/humanoid.md)", crouch(0.05)),
    "crouched": ("shanks 0.35 rad forward, thighs 0.35 rad back, trunk 0.15 rad forward",
                 crouch(0.35, 0.15)),
    "midstance": ("single support, floating leg swinging forward, arms swinging, waist rolled over "
                  "the supporting foot",
                  _q(q2=-0.1, q3=0.15, q4=0.05, q5=0.4, q6=0.9, q7=-0.2, q11=0.05, q12=0.3, q13=0.2,
                     q15=-0.3, q16=0.2)),
    "toe_off": ("heel-off: supporting heel raised 0.3 rad about the toe joint, floating leg forward "
                "before heel strike",
                _q(q1=-0.3, q2=0.2, q3=0.2, q4=0.1, q5=0.4, q6=0.15, q7=-0.15, q12=0.3, q15=-0.3)),
}


LEGACY = ("summary.json", "drmsi_crouch.png")  # what a run wrote before the folder marker
MAX_CROUCH_STEPS = 10_000
# measures a chunk of a chunked run (a posture in one contact variant each): a setting
# (bench/README.md, bench-cluster), long enough that a chunk's fixed cost stays a few percent
CHUNK = 1024
UNIT = "measures"


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("humanoid")
    g.add_argument("--humanoid-weights", choices=WEIGHTS, default="unit",
                   help="DRMSI weights a_j: unit (a_j = 1, default) or hundredfold (a_j = 100^rank_j)")
    g.add_argument("--humanoid-postures", nargs="+", choices=sorted(POSTURES), default=None,
                   metavar="NAME", help=f"postures to draw (default all: {', '.join(POSTURES)})")
    g.add_argument("--humanoid-rtol", type=options.finite_float(0.0, 1.0, hi_open=True), default=DEFAULT_RTOL,
                   help="rank tolerance of the DRM, in [0, 1) (default 1e-9)")
    g.add_argument("--humanoid-crouch-steps", type=options.integer(2, MAX_CROUCH_STEPS), default=16,
                   help=f"crouch depths in the DRMSI series, 2..{MAX_CROUCH_STEPS} (default 16)")


def validate(args) -> list[str]:
    """The checks of the options beyond each one's own, before any work (OptionError); no warnings."""
    names = _opt(args, "humanoid_postures", None)
    if names:
        options.unique("--humanoid-postures", names, "posture", key=str)
    return []


def _opt(args, name, default):
    v = getattr(args, name, None)
    return default if v is None else v


def _public(res: dict) -> dict:
    """The JSON-able part of one measure() result."""
    pts = {p: {k: v for k, v in d.items() if k != "matrix"} for p, d in res["points"].items()}
    return {k: (pts if k == "points" else v) for k, v in res.items() if k != "positions"}


# -- the study --------------------------------------------------------------------------------------
KIND = "python -m bindings.sweep humanoid"


def study_options(args) -> tuple:
    """(scheme, rtol, posture names, crouch steps) of the parsed options; ValueError for bad ones."""
    scheme = _opt(args, "humanoid_weights", "unit")
    weight(0, scheme)  # a clear error before any work
    rtol = float(_opt(args, "humanoid_rtol", DEFAULT_RTOL))
    names = list(_opt(args, "humanoid_postures", list(POSTURES)))
    steps = int(_opt(args, "humanoid_crouch_steps", 16))
    if steps < 2:
        raise ValueError("--humanoid-crouch-steps: need at least 2")
    return scheme, rtol, names, steps


def run(out_dir: Path, args) -> dict:
    scheme, rtol, names, steps = study_options(args)
    quiet = bool(getattr(args, "quiet", False))
    models = {v: Model(m) for v, m in MODELS.items()}
    d = Path(out_dir) / "humanoid"
    with output.staged_folder(d, KIND, LEGACY) as tmp:
        summary = _study(tmp, models, names, scheme, rtol, steps, quiet)
    report(summary, d)
    return summary


def report(summary: dict, d: Path) -> None:
    names, scheme = list(summary["postures"]), summary["weights"]
    print(f"humanoid ({len(names)} postures, weights {scheme}, {summary['seconds']:.2f} s):")
    for name, e in summary["postures"].items():
        parts = ", ".join(f"{v}: DRMSI {r['drmsi']:.4g}, knee rank {e['knee_s_rank'][v]}"
                          for v, r in e["variants"].items())
        print(f"  {name:10s} {parts}")
    print(f"  paper's knee observation holds: {summary['paper_check']['holds']}")
    print(f"  wrote {d}/")


def crouch_depths(steps: int) -> list:
    return np.linspace(0.05, 0.6, steps).tolist()


def study_items(names: list, steps: int) -> list:
    """The study's measures in the order it makes them: (kind, posture, variant, crouch depth),
    every posture in each contact variant that applies, then the crouch series (flat, then toe).
    The chunked study (plan()) cuts this list into chunks."""
    items = []
    for name in names:
        q = POSTURES[name][1]
        for v in MODELS:
            if v == "flat" and q[0] != 0.0:
                continue  # heel off: only the toe contact applies
            items.append(("posture", name, v, None))
    for v in MODELS:
        items += [("crouch", None, v, a) for a in crouch_depths(steps)]
    return items


def measure_item(models: dict, item: tuple, rtol: float, scheme: str) -> dict:
    """One item of study_items(): a posture's full measure() result, or a crouch depth's DRMSI and
    head height ({"drmsi", "head_z"}: all the series keeps)."""
    kind, name, v, a = item
    q = POSTURES[name][1] if kind == "posture" else crouch(a)
    r = measure(models[v], q if v == "toe" else q[1:], rtol, scheme)
    if kind == "posture":
        return r
    return {"drmsi": r["drmsi"], "head_z": r["positions"][TASK_POINT][2]}


def _study(d: Path, models: dict, names: list, scheme: str, rtol: float, steps: int, quiet: bool,
           measured: list | None = None) -> dict:
    """Every posture, the crouch series and their figures, written into ``d``; the summary.
    ``measured``: measure_item() of every study_items() entry, in order, computed elsewhere (the
    chunked study); None: computed here."""
    t0 = time.perf_counter()
    summary = {
        "study": "humanoid",
        "models": {v: {"name": m.name, "nv": m.nv, "description_sha256": m.description_sha256}
                   for v, m in models.items()},
        "support": "right (left support is the mirror image: the same measures)",
        "prior_task": "head position (point 'head', the head's centre), linear rows x y z",
        "measured": "position rows x y z of every named point but the head, and both hand tips",
        "drmsi": "sum over links j = 1..n-1 (flat: 2..n-1) of a_j V_j, link j represented by LINK_TIPS[j]",
        "weights": scheme,
        "weights_rule": "unit: a_j = 1; hundredfold: a_j = 100^rank_j (singular values x 100)",
        "volume": "rank-dimensional volume: 2 s1 (segment), pi s1 s2 (ellipse), 4/3 pi s1 s2 s3",
        "units": "semi-axes in m/s^2 per unit torque norm (N m)",
        "rtol": rtol,
        "postures": {},
        "figures": [],
    }
    items = study_items(names, steps)
    if measured is None:  # in this process, one measure after another
        measured = []
        with progress(total=len(items), desc="humanoid DRM", unit="posture", disable=quiet) as bar:
            for item in items:
                measured.append(measure_item(models, item, rtol, scheme))
                bar.update(1)
    if len(measured) != len(items):
        raise ValueError(f"humanoid: {len(measured)} measures for {len(items)} items")
    posture_results: dict = {}
    series = {"crouch_rad": crouch_depths(steps), "flat": {"drmsi": [], "head_z": []},
              "toe": {"drmsi": [], "head_z": []}}
    for (kind, name, v, _a), r in zip(items, measured):
        if kind == "posture":
            posture_results.setdefault(name, {})[v] = r
        else:
            series[v]["drmsi"].append(r["drmsi"])
            series[v]["head_z"].append(r["head_z"])
    for name in names:
        desc, q = POSTURES[name]
        results = posture_results[name]
        entry = {"description": desc, "q_deg": {f"q{i + 1}": float(np.rad2deg(x)) for i, x in enumerate(q)},
                 "variants": {v: _public(r) for v, r in results.items()}}
        entry["knee_s_rank"] = {v: r["points"]["knee_s"]["rank"] for v, r in results.items()}
        summary["postures"][name] = entry
        fig = f"posture_{name}.png"
        figures.draw_posture(d / fig, name, desc, results, scheme)
        summary["figures"].append(fig)
    # DRMSI against crouch depth
    summary["crouch_series"] = series
    figures.draw_crouch(d / "drmsi_crouch.png", series, scheme)
    summary["figures"].append("drmsi_crouch.png")
    ks = [e["knee_s_rank"] for e in summary["postures"].values()]
    summary["paper_check"] = {
        "claim": "knee DRME: a line segment with the foot flat, an ellipse with the toe in contact",
        "knee_rank_flat": [k["flat"] for k in ks if "flat" in k],
        "knee_rank_toe": [k["toe"] for k in ks],
        "holds": all(k.get("flat", 1) == 1 and k["toe"] == 2 for k in ks),
        "crouch_drmsi_increases": {v: bool(np.all(np.diff(series[v]["drmsi"]) > 0)) for v in ("flat", "toe")},
    }
    summary["seconds"] = time.perf_counter() - t0
    summary["files"] = ["summary.json"] + summary["figures"]
    output.write_json(d / "summary.json", summary)
    return summary


# -- the chunked run: study_items() in order, CHUNK measures a chunk --------------------------------
def in_process(args) -> None:
    """The study runs chunked whenever it is more than one chunk."""
    return None


def chunked_checks(args, given) -> None:
    """Every option of this study also applies to its chunked run."""


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def chunk(items: list, rtol: float, scheme: str):
    """A pyarrow Table, one row per item of study_items(): ``drmsi``, ``head_z`` and, for a
    posture, ``measure``: its whole measure() result as JSON (floats as repr: they read back to the
    same bits; the figures need the DRM matrices and positions)."""
    import json
    import pyarrow as pa
    models = {v: chunked.builtin(m) for v, m in MODELS.items()}
    drmsi, head, meas = [], [], []
    for item in items:
        r = measure_item(models, item, rtol, scheme)
        if item[0] == "posture":
            drmsi.append(r["drmsi"])
            head.append(r["positions"][TASK_POINT][2])
            meas.append(json.dumps(_jsonable(r), allow_nan=True))
        else:
            drmsi.append(r["drmsi"])
            head.append(r["head_z"])
            meas.append(None)
    return pa.Table.from_arrays([pa.array([i[0] for i in items], type=pa.string()),
                                 pa.array(drmsi, type=pa.float64()), pa.array(head, type=pa.float64()),
                                 pa.array(meas, type=pa.string())], names=["kind", "drmsi", "head_z", "measure"])


def measures_of(tables: list) -> list:
    """chunk()'s tables, in order, as the list _study takes."""
    import json
    import pyarrow as pa
    out = []
    for row in pa.concat_tables(tables).to_pylist():
        if row["kind"] == "posture":
            r = json.loads(row["measure"])
            for pt in r["points"].values():
                pt["matrix"] = np.array(pt["matrix"], dtype=float)
            out.append(r)
        else:
            out.append({"drmsi": row["drmsi"], "head_z": row["head_z"]})
    return out


def _item_text(item) -> str:
    kind, name, v, a = item
    return f"{name} ({v})" if kind == "posture" else f"crouch {a!r} ({v})"


def plan(args) -> chunked.Plan:
    scheme, rtol, names, steps = study_options(args)
    items = study_items(names, steps)
    size = args.chunk or CHUNK
    inputs = {"postures": names, "crouch_steps": steps, "weights": scheme, "rtol": rtol,
              "models": dict(MODELS), "chunk": size}
    tasks = [((s, e), chunk, (items[s:e], rtol, scheme)) for s, e in chunked.spans(len(items), size)]

    def derive(folder: Path, tables: list, elapsed: float, shown: Path | None = None) -> dict:
        models = {v: chunked.builtin(m) for v, m in MODELS.items()}
        summary = _study(folder, models, names, scheme, rtol, steps, True, measured=measures_of(tables))
        summary["seconds"] = elapsed
        output.write_json(folder / "summary.json", summary)
        report(summary, shown or folder)
        return summary
    return chunked.Plan("humanoid", KIND, inputs, tasks, derive,
                        lambda inp: {"measures": [inp[0], inp[1]], "first": _item_text(items[inp[0]]),
                                     "last": _item_text(items[inp[1] - 1])})
