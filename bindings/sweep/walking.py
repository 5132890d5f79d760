"""The paper's walking study (Section V-B, Figs. 14-16): the humanoid walking under the visual
lifting controller with K_p = diag(20, 290, G) for the lifting gains G the paper compares
(codegen/humanoid_model.py's PAPER_GAINS: 1100, 950 and 900).

For every gain it runs runtime/walker.c through bindings.walk (the same run as
``python -m bindings.walk --gain G``), samples the DRMSI along the gait, and writes under
``<out>/walking/``: ``gain_<G>/`` (summary.json, trajectory.npz and the per-run figures of
bindings.figures.walk), ``comparison.json`` and ``comparison.md`` (one row per gain: steps, fall,
stride, speed, mean head height, mean supporting-knee angle, DRMSI mean, over the whole run and over
the window [0, t] that every run covers before any falls) and the comparison
figures ``drmsi_gains.png`` and ``neck_gains.png``. A fall is a result, reported with its time and
state, not an error. docs/walker.md says what this model does with the paper's numbers.
"""
from __future__ import annotations

import argparse
import functools
import itertools
import math
import time
from pathlib import Path

import numpy as np

from codegen import humanoid_model as H

from ..cli import options, output
from ..cli.progress import progress
from ..figures.walk import grid_figure, write_comparison, write_run
from ..humanoid import gait, search, walker
from ..runner.store import table_bytes
from . import chunked

GAINS = walker.PAPER_GAINS
PAPER = H.PAPER_WALK


SETTINGS = ("defaults", "paper_closest")  # the 4dof model's settings sets the study runs
LEGACY = ("comparison.json", "comparison.md")  # what a run wrote before the folder marker
KIND = "python -m bindings.sweep walking"
CHUNK = 1  # walking cells a chunk: one walk is long against a chunk's fixed cost (bench/README.md)
UNIT = "walks"
MAX_CELLS = 1_000_000
ENGAGE = (("grid", "--grid"),)  # the option that asks for a chunked run: the grid


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("walking")
    g.add_argument("--walking-gains", type=options.finite_float(0.0, walker.MAX_GAIN), nargs="+", default=None,
                   metavar="G", help=f"lifting gains K_z to compare, each once, in [0, {options.num(walker.MAX_GAIN)}] "
                                     f"(default {' '.join(f'{g:g}' for g in GAINS)})")
    g.add_argument("--walking-steps", type=options.integer(1, walker.MAX_STEPS), default=200,
                   help=f"support swaps per run, 1..{walker.MAX_STEPS} (default 200)")
    g.add_argument("--walking-max-time", type=options.finite_float(0.0, walker.MAX_TIME, lo_open=True), default=None,
                   help=f"simulated seconds per run at most, in (0, {options.num(walker.MAX_TIME)}] "
                        "(default 3 s per step + 5 s)")
    g.add_argument("--walking-no-figures", action="store_true", help="numbers only (no figures, no animation)")
    g.add_argument("--walking-roots", choices=walker.ROOTS, nargs="+", default=None, metavar="ROOT",
                   help="the walker models to run: 4dof (the paper's: the support root's roll and yaw locked; "
                        "its results in walking/) and 6dof (the root free in all six coordinates, the soles' "
                        f"corners the contacts; in walking/6dof/) (default: {' '.join(walker.ROOTS)})")
    g.add_argument("--walking-settings", choices=SETTINGS, nargs="+", default=None, metavar="SET",
                   help="the 4dof model's settings sets: defaults (the walker table's; in walking/) and "
                        "paper_closest (a search's point closest to the paper's stride and speed; in "
                        f"walking/paper_closest/) (default: {' '.join(SETTINGS)})")
    g.add_argument("--grid", default=None, metavar="SPEC",
                   help="a grid over walker parameters instead of the gain comparison, run chunked, e.g. "
                        "\"gain=800:1200:50,swap_rule=flat|strike\" (LO:HI:STEP includes HI; A|B|C a list)")


def validate(args) -> list[str]:
    """The checks of the options beyond each one's own, before any work (OptionError); no warnings."""
    gains = _opt(args, "walking_gains", GAINS)
    options.unique("--walking-gains", gains, "gain", why=" (each writes gain_<G>/)")
    return []


def _opt(args, name, default):
    v = getattr(args, name, None)
    return default if v is None else v


def _posture_stats(traj: dict, root: str = walker.DEFAULT_ROOT) -> dict:
    """Mean head height and mean supporting-knee angle q3 over the run (the crouch measure)."""
    if len(traj["t"]) == 0:
        return {"head_z_mean_m": None, "knee_s_mean_rad": None}
    return {"head_z_mean_m": float(np.mean(traj["head"][:, 2])),
            "knee_s_mean_rad": float(np.mean(traj["q"][:, walker.table(root).idx["q3"]]))}


def _window_stats(traj: dict, t_end: float, root: str = walker.DEFAULT_ROOT) -> dict:
    """DRMSI, head height and knee angle averaged over [0, t_end]: the window every run covers
    before any of them falls, so runs of different length are compared on the same time span."""
    m = traj["t"] <= t_end
    md = traj["drmsi_t"] <= t_end
    if not np.any(m):
        return {"drmsi_mean_common": None, "drmsi_hundredfold_mean_common": None, "head_z_mean_common_m": None,
                "knee_s_mean_common_rad": None}
    hf = traj.get("drmsi_hundredfold", np.zeros(0))
    return {"drmsi_mean_common": float(np.nanmean(traj["drmsi"][md])) if np.any(md) else None,
            "drmsi_hundredfold_mean_common": float(np.nanmean(hf[md])) if np.any(md) and len(hf) == len(md) else None,
            "head_z_mean_common_m": float(np.mean(traj["head"][m, 2])),
            "knee_s_mean_common_rad": float(np.mean(traj["q"][m, walker.table(root).idx["q3"]]))}


def _row(gain: float, s: dict, traj: dict, root: str = walker.DEFAULT_ROOT) -> dict:
    r = {"gain": gain, "steps": s["steps"], "fell": s["fell"], "fall": s["fall"], "t_end_s": s["t_end"],
         "stride_m": s["stride_m"], "speed_kmh": s["speed_kmh"], "step_time_s": s["step_time_s"],
         "double_support_fraction": s["double_support_fraction"], "limit_cycle_step": s["limit_cycle_step"],
         "limit_cycle_period": s.get("limit_cycle_period"), "limit_cycle_residual": s.get("limit_cycle_residual"),
         "limit_cycle_onsets": s.get("limit_cycle_onsets"),
         "locked_moments": (s.get("locked_moments") or {}).get("stats"),
         "drmsi_by_link": s.get("drmsi_by_link"),
         "locked_steps_over_capacity": _steps_over(s.get("locked_moments")),
         "drmsi_mean": s["drmsi_mean"], "drmsi_hundredfold_mean": s.get("drmsi_hundredfold_mean"),
         "work_by_source_J": s.get("work_by_source_J"),
         "added_work_share": (s.get("work_by_source_J") or {}).get("added_share"),
         "mechanisms_on": search.mechanisms_in(s["params"]),
         "invariants_ok": s["invariants"]["all_ok"],
         "invariants_failed": [k for k, v in s["invariants"].items() if isinstance(v, dict) and not v["ok"]],
         "step_sequence": next(iter(s["contact_states"]["step_sequences"]), None)}
    r.update(_posture_stats(traj, root))
    return r


def _fmt(v, f="{:.3f}"):
    return "n/a" if v is None else f.format(v)


def _lc(r: dict) -> str:
    if r.get("limit_cycle_step") is None:
        res = r.get("limit_cycle_residual")
        return "none" + ("" if res is None else f" (residual {res:.2g})")
    return f"{r['limit_cycle_step']} (period {r.get('limit_cycle_period')})"


def _steps_over(rep) -> dict | None:
    """How many steps' largest locked roll / yaw moment exceeds the sole's capacity at that instant."""
    if not rep or not rep.get("steps"):
        return None
    st = rep["steps"]
    return {k: sum(1 for s in st if s[f"{k}_max_Nm"] > s[f"{k}_capacity_at_max_Nm"]) for k in ("roll", "yaw")} | \
        {"steps": len(st)}


def _locked(r: dict, key: str) -> str:
    """median / 95th percentile / max of |moment| [N m], and the steps whose peak exceeds the sole's
    capacity"""
    st, ov = (r.get("locked_moments") or {}).get(key), r.get("locked_steps_over_capacity")
    if not st or not ov:
        return "n/a"
    return (f"{st['median_Nm']:.0f} / {st['p95_Nm']:.0f} / {st['max_Nm']:.0f}; over capacity "
            f"{100 * st['over_capacity_fraction']:.0f} % of the time, in {ov[key]} of {ov['steps']} steps")


def _pct(v) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _rel(v, ref) -> str:
    """v and its distance to the paper's ref, relative"""
    return "n/a" if v is None else f"{v:.3f} ({100 * (v / ref - 1):+.0f} %)"


def paper_table(sets: dict) -> str:
    """Each settings set's walks against the paper's figures: {name: rows}."""
    lines = ["Each settings set against the paper's Section V figures (K_z = 1100 / 950 / 900 per row; the distance "
             "to the paper's figure in brackets):", "",
             f"| settings | K_z [N/m] | steps (paper {200}, no fall) | stride [m] (paper {PAPER['stride_m']}) "
             f"| speed [km/h] (paper {PAPER['speed_kmh']}) | limit cycle from (paper {PAPER['limit_cycle_step']}) "
             "| added mechanisms on | added work share | invariants |", "|---|---|---|---|---|---|---|---|---|"]
    for name, rows in sets.items():
        for r in rows:
            fall = "" if not r["fell"] else f", falls at {r['fall']['t']:.2f} s"
            lc = r.get("limit_cycle_step")
            lc_s = "none" if lc is None else f"{lc} ({lc - PAPER['limit_cycle_step']:+d})"
            mech = r.get("mechanisms_on") or []
            lines.append(f"| {name} | {r['gain']:.0f} | {r['steps']}{fall} | {_rel(r['stride_m'], PAPER['stride_m'])} | "
                         f"{_rel(r['speed_kmh'], PAPER['speed_kmh'])} | {lc_s} | {len(mech)}: "
                         f"{', '.join(mech) or 'none'} | {_pct(r.get('added_work_share'))} | "
                         f"{'all met' if r.get('invariants_ok') else 'FAILED'} |")
    lines.append("")
    for name, rows in sets.items():
        order = drmsi_ordered(rows)
        lines.append(f"{name}: the paper's DRMSI ordering " + " > ".join(f"DRMSI({g:g})" for g in sorted(GAINS))
                     + f" (unit weights) {({True: 'holds', False: 'does not hold', None: 'n/a'})[order]}.")
    return "\n".join(lines) + "\n"


def _onsets(r: dict) -> str:
    """The limit cycle's first step at each tolerance, 1e-2 / 1e-3 / 1e-4 ("-": none within the run)."""
    on = r.get("limit_cycle_onsets") or {}
    return " / ".join("-" if on[k]["step"] is None else str(on[k]["step"]) for k in on) or "n/a"


def _table(rows: list) -> str:
    lines = ["| K_z [N/m] | steps | fall | stride [m] | speed [km/h] | step time [s] | double support | limit cycle from "
             "| limit cycle from, tol 1e-2 / 1e-3 / 1e-4 "
             "| mean head z [m] | mean knee q3 [rad] | DRMSI mean (unit) | DRMSI mean (hundredfold) "
             "| locked roll [N m] | locked yaw [N m] | added work share | invariants |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fall = "none" if not r["fell"] else f"t = {r['fall']['t']:.3f} s, {r['fall']['state']} ({r['fall']['reason']})"
        ds = r.get("double_support_fraction")
        inv = "all met" if r.get("invariants_ok") else "FAILED: " + ", ".join(r.get("invariants_failed") or [])
        lines.append(f"| {r['gain']:.0f} | {r['steps']} | {fall} | {_fmt(r['stride_m'])} | {_fmt(r['speed_kmh'])} | "
                     f"{_fmt(r.get('step_time_s'))} | {'n/a' if ds is None else f'{100 * ds:.0f} %'} | "
                     f"{_lc(r)} | {_onsets(r)} | {_fmt(r['head_z_mean_m'])} | "
                     f"{_fmt(r['knee_s_mean_rad'])} | {_fmt(r['drmsi_mean'], '{:.1f}')} | "
                     f"{_fmt(r.get('drmsi_hundredfold_mean'), '{:.4g}')} | {_locked(r, 'roll')} | "
                     f"{_locked(r, 'yaw')} | {_pct(r.get('added_work_share'))} | {inv} |")
    lines.append("")
    if rows and rows[0].get("common_window_s") is not None:
        lines.append(f"Over the window every run covers, t in [0, {rows[0]['common_window_s']:.3f}] s:")
        lines.append("")
        lines.append("| K_z [N/m] | mean head z [m] | mean knee q3 [rad] | DRMSI mean (unit) | DRMSI mean (hundredfold) |")
        lines.append("|---|---|---|---|---|")
        for r in rows:
            lines.append(f"| {r['gain']:.0f} | {_fmt(r['head_z_mean_common_m'])} | {_fmt(r['knee_s_mean_common_rad'])} | "
                         f"{_fmt(r['drmsi_mean_common'], '{:.1f}')} | "
                         f"{_fmt(r.get('drmsi_hundredfold_mean_common'), '{:.4g}')} |")
        lines.append("")
    for r in rows:
        if r.get("step_sequence"):
            lines.append(f"K_z = {r['gain']:.0f}, the most frequent step: {r['step_sequence']}")
    lines.append("")
    lines.append("Locked roll / yaw: the moment the support root's locked roll and yaw coordinates supply "
                 "(bindings.humanoid.balance), |M| median / 95th percentile / max over the recorded control "
                 "periods, and the steps whose largest |M| exceeds what a sole "
                 f"{H.FOOT_WIDTH:g} m wide could supply at that instant (roll N w / 2, yaw mu N rho).")
    lines.append("")
    lines.append("Added work share: the absolute work of the torques and springs this project adds to the paper's "
                 "controller (" + ", ".join(search.MECHANISMS) + ") as a share of all torque sources' absolute work "
                 "(eqs. 25-27's and theirs; gait's work_by_source_J).")
    lines.append("")
    lines.append(f"Paper (K_z = {GAINS[0]:g}): stride {PAPER['stride_m']} m, speed {PAPER['speed_kmh']} km/h, "
                 f"limit cycle after {PAPER['limit_cycle_step']} steps, 200 steps without a fall; "
                 + " > ".join(f"DRMSI({g:g})" for g in sorted(GAINS)) + ".")
    return "\n".join(lines) + "\n"


READINGS = (("unit", "unit weights"), ("hundredfold", "hundredfold weights (100^rank)"),
            ("ellipsoids_3d", "3-D ellipsoids only (unit)"), ("without_toe_links", "without links 7-8 (unit)"),
            ("toe_contact", "toe-contact samples only (unit)"),
            ("com_points", "each link at its centre of mass (unit)"))


def reading_orders(rows: list) -> dict:
    """For each reading of eq. (24) (gait.drmsi_by_link): the mean DRMSI at each gain and whether the
    paper's ordering (a lower gain, a larger DRMSI) holds."""
    out = {}
    for key, _ in READINGS:
        vals = [{"gain": r["gain"], "value": ((r.get("drmsi_by_link") or {}).get("readings") or {}).get(key, {}).get("mean")}
                for r in rows]
        out[key] = {"means": {f"{v['gain']:g}": v["value"] for v in vals},
                    "paper_order_holds": drmsi_ordered(vals, "value")}
    return out


def _link_table(rows: list) -> str:
    """DRMSI by link: each link's share of the unit DRMSI over the run and over the last complete
    step at each gain, and the paper's ordering under each reading."""
    if not rows or not all(r.get("drmsi_by_link") and r["drmsi_by_link"].get("share_run") for r in rows):
        return "DRMSI by link: n/a (no DRMSI samples)\n"
    links = rows[0]["drmsi_by_link"]["links"]
    head = " | ".join(f"{r['gain']:.0f}: run / last step" for r in rows)
    lines = ["DRMSI by link (unit weights): each link's share of the DRMSI summed over the samples, "
             "over the run and over the last complete step [%]; mean rank of its DRME over the run", "",
             f"| link | {head} | mean rank ({' / '.join(format(r['gain'], '.0f') for r in rows)}) |",
             "|---|" + "---|" * (len(rows) + 1)]
    for j, name in links.items():
        cells = []
        for r in rows:
            b = r["drmsi_by_link"]
            a, z = b["share_run"].get(j), (b.get("share_last_step") or {}).get(j)
            cells.append(f"{100 * a:.2f} / " + ("n/a" if z is None else f"{100 * z:.2f}"))
        rk = " / ".join(_fmt(r["drmsi_by_link"]["mean_rank"].get(j), "{:.2f}") for r in rows)
        lines.append(f"| {j} {name} | " + " | ".join(cells) + f" | {rk} |")
    lines += ["", "The paper's ordering DRMSI(900) > DRMSI(950) > DRMSI(1100) under each reading (mean over the "
              "defined samples):", "", "| reading | " + " | ".join(f"{r['gain']:.0f}" for r in rows) + " | holds? |",
              "|---|" + "---|" * (len(rows) + 1)]
    orders = reading_orders(rows)
    for key, label in READINGS:
        o = orders[key]
        ok = {True: "yes", False: "no", None: "n/a"}[o["paper_order_holds"]]
        lines.append(f"| {label} | " + " | ".join(_fmt(o["means"][f"{r['gain']:g}"], "{:.4g}") for r in rows)
                     + f" | {ok} |")
    lines += [""]
    return "\n".join(lines) + "\n"


def _crouch_ordered(rows: list) -> bool | None:
    """True if the mean head height falls as the lifting gain falls (a lower gain crouches more)"""
    vals = sorted((r["gain"], r["head_z_mean_m"]) for r in rows)
    if any(v is None for _, v in vals):
        return None
    return all(a[1] < b[1] for a, b in zip(vals, vals[1:]))


def drmsi_ordered(rows: list, key: str = "drmsi_mean") -> bool | None:
    """True if DRMSI (rows[i][key]) decreases as the lifting gain increases (the paper's
    finding); None if a run has no DRMSI samples."""
    vals = [(r["gain"], r[key]) for r in rows]
    if any(v is None for _, v in vals):
        return None
    vals.sort()
    return all(a[1] > b[1] for a, b in zip(vals, vals[1:]))


def run(out_dir: Path, args) -> dict:
    gains = [float(g) for g in _opt(args, "walking_gains", GAINS)]
    steps = int(_opt(args, "walking_steps", 200))
    if steps < 1:
        raise ValueError("--walking-steps: need at least 1")
    if any(not np.isfinite(g) or g < 0 for g in gains):
        raise ValueError("--walking-gains: gains must be finite and >= 0")
    validate(args)
    max_time = _opt(args, "walking_max_time", None)
    figures = not bool(getattr(args, "walking_no_figures", False))
    quiet = bool(getattr(args, "quiet", False))
    roots = list(dict.fromkeys(_opt(args, "walking_roots", walker.ROOTS)))
    sets = list(dict.fromkeys(_opt(args, "walking_settings", SETTINGS)))
    d = Path(out_dir) / "walking"
    outs, closest = {}, None
    with output.staged_folder(d, KIND, LEGACY) as tmp:
        for root in roots:
            sub = tmp if root == walker.DEFAULT_ROOT else tmp / root
            if root == walker.DEFAULT_ROOT and "defaults" not in sets:
                continue
            outs[root] = _study(sub, gains, steps, max_time, figures, quiet, root)
        if walker.DEFAULT_ROOT in roots and "paper_closest" in sets:
            closest = _study(tmp / "paper_closest", gains, steps, max_time, figures, quiet, walker.DEFAULT_ROOT,
                             settings=search.closest_kwargs)
            named = ({"defaults": outs[walker.DEFAULT_ROOT][1]} if walker.DEFAULT_ROOT in outs else {}) | \
                {"paper_closest": closest[1]}
            output.write_text(tmp / "paper.md", paper_table(named))
            output.write_json(tmp / "paper.json", {"paper": PAPER, "sets": named,
                                                   "paper_closest": {"point": dict(search.PAPER_CLOSEST),
                                                                     "command": search.PAPER_CLOSEST_COMMAND}})
    if not quiet:
        for root in outs:
            print(f"model {root} ({walker.MODELS[root]}):")
            print(_table(outs[root][1]))
        if closest is not None:
            print(paper_table(named))
    if closest is not None:
        outs["paper_closest"] = closest
    out = dict(next(iter(outs.values()))[0])
    out["models"] = {r: {"folder": "." if r == walker.DEFAULT_ROOT else r, "rows": o[1],
                         "invariants_all_ok": o[0]["invariants_all_ok"]} for r, o in outs.items()}
    if closest is not None:
        out["paper_closest"] = {"point": dict(search.PAPER_CLOSEST), "command": search.PAPER_CLOSEST_COMMAND,
                                "rows": closest[1]}
    out["invariants_all_ok"] = all(o[0]["invariants_all_ok"] for o in outs.values())
    return out


def _study(d: Path, gains: list, steps: int, max_time, figures: bool, quiet: bool,
           root: str = walker.DEFAULT_ROOT, settings=None):
    """Every gain's run (d/gain_<G>/) on the model of ``root``, the comparison and its figures,
    written into ``d``; ``settings(gain)``: gait.run's keyword arguments (default: the walker's
    defaults), whose runs keep no trajectory.npz (``python -m bindings.walk --settings paper_closest``
    writes one: the walking output stays within its size)."""
    d.mkdir(parents=True, exist_ok=True)
    rows, runs = [], {}
    t0 = time.perf_counter()
    sim_wall = 0.0
    with progress(total=len(gains), desc="walking gains", unit="gain", disable=quiet) as bar:
        for g in gains:
            t1 = time.perf_counter()
            kw = {} if settings is None else {k: v for k, v in settings(g).items() if k != "gain"}
            res = gait.run(gain=g, steps=steps, max_time=max_time, progress=not quiet, root=root, **kw)
            sim_wall += time.perf_counter() - t1
            s, traj = res["summary"], res["trajectory"]
            write_run(d / f"gain_{g:g}", res, figures=figures, progress=not quiet, trajectory=settings is None)
            rows.append(_row(g, s, traj, root))
            runs[f"{g:g}"] = (traj, s)
            bar.update(1)
    common = min(r["t_end_s"] for r in rows)
    for r, (traj, _s) in zip(rows, runs.values()):
        r["common_window_s"] = common
        r.update(_window_stats(traj, common, root))
    written = []
    if figures:
        written = [str(Path(p).relative_to(d)) for p in write_comparison(d, runs)]
    out = {"study": "walking", "root": root, "model": walker.MODELS[root], "gains": gains,
           "steps_requested": steps, "rows": rows,
           "invariants_all_ok": all(r["invariants_ok"] for r in rows),
           "crouch_increases_as_gain_drops": _crouch_ordered(rows),
           "drmsi_decreases_with_gain": drmsi_ordered(rows),
           "drmsi_decreases_with_gain_common_window": drmsi_ordered(rows, "drmsi_mean_common"),
           "drmsi_hundredfold_decreases_with_gain": drmsi_ordered(rows, "drmsi_hundredfold_mean"),
           "drmsi_hundredfold_decreases_with_gain_common_window": drmsi_ordered(rows, "drmsi_hundredfold_mean_common"),
           "common_window_s": common, "paper": PAPER,
           "wall_s": time.perf_counter() - t0, "simulate_and_sample_wall_s": sim_wall, "figures": written}
    out["drmsi_readings"] = reading_orders(rows)
    output.write_json(d / "comparison.json", out)
    output.write_text(d / "comparison.md", _table(rows) + "\n" + _link_table(rows))
    return out, rows


# -- the chunked run: a grid of walks (--grid), CHUNK cells a chunk --------------------------------
def in_process(args) -> str:
    """Without --grid (the only way to run this study chunked) the gain comparison runs here."""
    return ("the gain comparison runs in this process (a walk at each of the gains, unchunked); "
            "a grid of walks runs chunked: --grid \"gain=800:1200:50,...\"")


def chunked_checks(args, given) -> None:
    """OptionError where a chunked run refuses the options: it needs --grid, which replaces the gains."""
    if args.grid is None:
        raise options.OptionError(given[0], "the walking study runs chunked only as a grid: give --grid "
                                            "\"NAME=LO:HI:STEP,...\" (or run it without "
                                            f"{' '.join(given)})")
    if getattr(args, "walking_gains", None) is not None:
        raise options.OptionError("--walking-gains", "not with --grid (give the gains in the grid: gain=A|B|C)")
    cells = parse_grid(args.grid)[1]
    if len(cells) > MAX_CELLS:
        raise options.OptionError("--grid", f"{options.count(len(cells))} cells; at most {options.count(MAX_CELLS)}")


def _grid_names() -> dict:
    """name -> (kind, checker) of the walker parameters a grid may vary."""
    names = {"gain": ("real", lambda x: walker.in_range("gain", x, 0.0, walker.MAX_GAIN, False, False))}
    for n in ("crouch", "hip_f", "knee_f"):
        names[n] = ("real", functools.partial(lambda n, x: walker.in_range(n, x, *walker.INITIAL_RANGE, False, False), n))
    names["lean_rate"] = ("real", lambda x: walker.in_range("lean_rate", x, *walker.LEAN_RATE_RANGE, False, False))
    names["toe_min"] = ("real", lambda x: walker.in_range("toe_min", x, -math.pi, 0.0, False, True))
    for n, spec in walker.PARAM_SPEC.items():
        if spec[0] in ("real", "int", "bool", "choice"):
            names[n] = (spec[0], functools.partial(walker.check_param, n))
    return names


def _values(name: str, kind: str, text: str) -> list:
    if ":" in text:
        if kind in ("choice", "bool"):
            raise options.OptionError("--grid", f"{name}: a list A|B|C, not a range (it takes {kind} values)")
        parts = text.split(":")
        if len(parts) != 3:
            raise options.OptionError("--grid", f"{name}={text}: a range is LO:HI:STEP")
        try:
            lo, hi, step = (float(p) for p in parts)
        except ValueError:
            raise options.OptionError("--grid", f"{name}={text}: LO, HI and STEP must be numbers") from None
        if not all(map(math.isfinite, (lo, hi, step))) or step <= 0 or hi < lo:
            raise options.OptionError("--grid", f"{name}={text}: need finite LO <= HI and STEP > 0")
        span = (hi - lo) / step  # inf for 0:1e300:1e-300: refused by the count, not by int()
        if not span <= MAX_CELLS:
            raise options.OptionError("--grid", f"{name}={text}: more than {options.count(MAX_CELLS)} values")
        n = int(math.floor(span + 1e-9)) + 1
        if n > MAX_CELLS:
            raise options.OptionError("--grid", f"{name}={text}: {options.count(n)} values; at most {options.count(MAX_CELLS)}")
        vals = [round(lo + i * step, 12) for i in range(n)]
        if kind == "int":
            vals = [int(round(v)) for v in vals]
        return vals
    out = []
    for item in text.split("|"):
        item = item.strip()
        if kind == "choice":
            out.append(item)
            continue
        try:
            x = float(item)
        except ValueError:
            raise options.OptionError("--grid", f"{name}: {item!r} is not a number") from None
        out.append(int(x) if kind in ("int", "bool") and math.isfinite(x) and x == int(x) else x)
    return out


@functools.lru_cache(maxsize=64)
def parse_grid(text: str) -> tuple[tuple, list]:
    """``"gain=800:1200:50,swap_rule=flat|strike"`` -> (((name, values), ...), cells): the cells
    are the product of the values, the first parameter varying slowest. OptionError("--grid")."""
    known = _grid_names()
    axes = []
    for part in [p.strip() for p in text.split(",") if p.strip()]:
        if "=" not in part:
            raise options.OptionError("--grid", f"{part!r}: expected NAME=LO:HI:STEP or NAME=A|B|C")
        name, vals = (s.strip() for s in part.split("=", 1))
        if name not in known:
            raise options.OptionError("--grid", f"unknown walker parameter {name!r}; choose from {', '.join(sorted(known))}")
        if any(name == a for a, _ in axes):
            raise options.OptionError("--grid", f"{name} is given twice: each parameter once")
        kind, check = known[name]
        values = _values(name, kind, vals)
        if not values or len(set(map(str, values))) != len(values):
            raise options.OptionError("--grid", f"{name}: each value once")
        for v in values:
            try:
                check(v)
            except ValueError as exc:
                raise options.OptionError("--grid", str(exc)) from None
        axes.append((name, tuple(values)))
    if not axes:
        raise options.OptionError("--grid", "no parameter: expected NAME=LO:HI:STEP,...")
    cells = [dict(zip([a for a, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]
    return tuple(axes), cells


# the columns of a walking cell's row (_row, flattened for a table)
WALK_COLUMNS = (("steps", "int64"), ("fell", "bool"), ("fall_t_s", "float64"), ("fall_state", "string"),
                ("fall_reason", "string"), ("t_end_s", "float64"), ("stride_m", "float64"), ("speed_kmh", "float64"),
                ("step_time_s", "float64"), ("double_support_fraction", "float64"), ("limit_cycle_step", "int64"),
                ("limit_cycle_period", "int64"), ("limit_cycle_residual", "float64"), ("drmsi_mean", "float64"),
                ("drmsi_hundredfold_mean", "float64"), ("head_z_mean_m", "float64"), ("knee_s_mean_rad", "float64"),
                ("distance_m", "float64"), ("invariants_ok", "bool"), ("invariants_failed", "string"),
                ("step_sequence", "string"))


def walk_cell(cell: dict, steps: int, max_time) -> dict:
    """One walk at the cell's parameters (the walking study's run: DRMSI every 10 records)."""
    kw = dict(cell)
    gain = float(kw.pop("gain", walker.DEFAULTS["kp"][2]))
    if "toe_min" in kw:
        t = kw.pop("toe_min")
        kw["lower"] = {"q1": t, "q8": t}
    res = gait.run(gain=gain, steps=steps, max_time=max_time, progress=False, **kw)
    s, traj = res["summary"], res["trajectory"]
    r = _row(gain, s, traj)
    swap_q = traj["swap_q"]
    r["distance_m"] = float(swap_q[-1, walker.ROOT[0]] - swap_q[0, walker.ROOT[0]]) if len(swap_q) > 1 else 0.0
    fall = r.pop("fall")
    r["fall_t_s"] = fall["t"] if fall else None
    r["fall_state"] = fall["state"] if fall else None
    r["fall_reason"] = fall["reason"] if fall else None
    r["invariants_failed"] = " ".join(r["invariants_failed"] or [])
    return r


def _param_type(axes) -> dict:
    import pyarrow as pa
    out = {}
    for name, values in axes:
        out[name] = pa.string() if any(isinstance(v, str) for v in values) else \
            (pa.int64() if all(isinstance(v, int) for v in values) else pa.float64())
    return out


def chunk(axes: tuple, cells: list, steps: int, max_time) -> "object":
    """A pyarrow Table: one row per cell, its parameters then WALK_COLUMNS."""
    import pyarrow as pa
    rows = [walk_cell(c, steps, max_time) for c in cells]
    types = _param_type(axes)
    cols, fields = {}, []
    for name, _ in axes:
        cols[name] = pa.array([c[name] for c in cells], type=types[name])
        fields.append(pa.field(name, types[name]))
    for name, t in WALK_COLUMNS:
        typ = {"int64": pa.int64(), "bool": pa.bool_(), "float64": pa.float64(), "string": pa.string()}[t]
        cols[name] = pa.array([r.get(name) for r in rows], type=typ)
        fields.append(pa.field(name, typ))
    return pa.Table.from_arrays(list(cols.values()), schema=pa.schema(fields))


def plan(args) -> chunked.Plan:
    axes, cells = parse_grid(args.grid)
    steps = int(getattr(args, "walking_steps", None) or 200)
    max_time = getattr(args, "walking_max_time", None)
    figures = not getattr(args, "walking_no_figures", False)
    size = args.chunk or CHUNK
    inputs = {"grid": [[n, list(v)] for n, v in axes], "steps": steps, "max_time": max_time, "chunk": size}
    tasks = [((s, e), chunk, (axes, cells[s:e], steps, max_time)) for s, e in chunked.spans(len(cells), size)]

    def derive(folder: Path, tables: list, elapsed: float, shown: Path | None = None) -> dict:
        import pyarrow as pa
        t = pa.concat_tables(tables)
        output.atomic_write(folder / "grid.parquet", lambda fh: fh.write(table_bytes(t)))
        output.write_text(folder / "grid.csv", chunked.table_csv(t))
        rows = t.to_pylist()
        written = ["grid.csv", "grid.parquet"]
        if figures:
            written += grid_figure(folder, axes, rows)
        walked = [r for r in rows if not r["fell"] and r["invariants_ok"]]
        best = max(rows, key=lambda r: (not r["fell"] and r["invariants_ok"], r["distance_m"]))
        summary = {"study": "walking", "mode": "grid", "grid": {n: list(v) for n, v in axes},
                   "grid_order": [n for n, _ in axes], "cells": len(rows), "steps_requested": steps,
                   "max_time_s": max_time, "walked_without_fall_invariants_met": len(walked),
                   "invariants_failed_cells": sum(1 for r in rows if not r["invariants_ok"]),
                   "best_by_distance": best, "compute_wall_s": elapsed, "model": walker.MODEL,
                   "files": ["grid.csv", "grid.parquet", "summary.json"] + written[2:]}
        output.write_json(folder / "summary.json", summary)
        print(f"walking grid ({len(rows)} cells of {', '.join(n for n, _ in axes)}; {steps} steps asked): "
              f"{len(walked)} walked without a fall with every invariant met; wrote {shown or folder}/")
        return summary
    return chunked.Plan("walking", KIND, inputs, tasks, derive, lambda inp: {"cells": cells[inp[0]:inp[1]]})
