"""The paper's walking study (Section V-B, Figs. 14-16): the humanoid walking under the visual
lifting controller with K_p = diag(20, 290, G) for the lifting gains G = 1100, 950 and 900.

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
import time
from pathlib import Path

import numpy as np

from ..cli import options, output
from ..figures.walk import write_comparison, write_run
from ..humanoid import gait, walker
from ..cli.progress import progress

GAINS = (1100.0, 950.0, 900.0)
PAPER = {"stride_m": 0.43, "speed_kmh": 2.15, "limit_cycle_step": 21}


LEGACY = ("comparison.json", "comparison.md")  # what a run wrote before the folder marker


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("walking")
    g.add_argument("--walking-gains", type=options.finite_float(0.0, walker.MAX_GAIN), nargs="+", default=None,
                   metavar="G", help=f"lifting gains K_z to compare, each once, in [0, {options.num(walker.MAX_GAIN)}] "
                                     "(default 1100 950 900)")
    g.add_argument("--walking-steps", type=options.integer(1, walker.MAX_STEPS), default=200,
                   help=f"support swaps per run, 1..{walker.MAX_STEPS} (default 200)")
    g.add_argument("--walking-max-time", type=options.finite_float(0.0, walker.MAX_TIME, lo_open=True), default=None,
                   help=f"simulated seconds per run at most, in (0, {options.num(walker.MAX_TIME)}] "
                        "(default 3 s per step + 5 s)")
    g.add_argument("--walking-no-figures", action="store_true", help="numbers only (no figures, no animation)")


def validate(args) -> list[str]:
    """The checks of the options beyond each one's own, before any work (OptionError); no warnings."""
    gains = _opt(args, "walking_gains", GAINS)
    options.unique("--walking-gains", gains, "gain", why=" (each writes gain_<G>/)")
    return []


def _opt(args, name, default):
    v = getattr(args, name, None)
    return default if v is None else v


def _posture_stats(traj: dict) -> dict:
    """Mean head height and mean supporting-knee angle q3 over the run (the crouch measure)."""
    if len(traj["t"]) == 0:
        return {"head_z_mean_m": None, "knee_s_mean_rad": None}
    return {"head_z_mean_m": float(np.mean(traj["head"][:, 2])),
            "knee_s_mean_rad": float(np.mean(traj["q"][:, walker.IDX["q3"]]))}


def _window_stats(traj: dict, t_end: float) -> dict:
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
            "knee_s_mean_common_rad": float(np.mean(traj["q"][m, walker.IDX["q3"]]))}


def _row(gain: float, s: dict, traj: dict) -> dict:
    r = {"gain": gain, "steps": s["steps"], "fell": s["fell"], "fall": s["fall"], "t_end_s": s["t_end"],
         "stride_m": s["stride_m"], "speed_kmh": s["speed_kmh"], "step_time_s": s["step_time_s"],
         "double_support_fraction": s["double_support_fraction"], "limit_cycle_step": s["limit_cycle_step"],
         "limit_cycle_period": s.get("limit_cycle_period"), "limit_cycle_residual": s.get("limit_cycle_residual"),
         "drmsi_mean": s["drmsi_mean"], "drmsi_hundredfold_mean": s.get("drmsi_hundredfold_mean"),
         "invariants_ok": s["invariants"]["all_ok"],
         "invariants_failed": [k for k, v in s["invariants"].items() if isinstance(v, dict) and not v["ok"]],
         "step_sequence": next(iter(s["contact_states"]["step_sequences"]), None)}
    r.update(_posture_stats(traj))
    return r


def _fmt(v, f="{:.3f}"):
    return "n/a" if v is None else f.format(v)


def _lc(r: dict) -> str:
    if r.get("limit_cycle_step") is None:
        res = r.get("limit_cycle_residual")
        return "none" + ("" if res is None else f" (residual {res:.2g})")
    return f"{r['limit_cycle_step']} (period {r.get('limit_cycle_period')})"


def _table(rows: list) -> str:
    lines = ["| K_z [N/m] | steps | fall | stride [m] | speed [km/h] | step time [s] | double support | limit cycle from "
             "| mean head z [m] | mean knee q3 [rad] | DRMSI mean (unit) | DRMSI mean (hundredfold) | invariants |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fall = "none" if not r["fell"] else f"t = {r['fall']['t']:.3f} s, {r['fall']['state']} ({r['fall']['reason']})"
        ds = r.get("double_support_fraction")
        inv = "all met" if r.get("invariants_ok") else "FAILED: " + ", ".join(r.get("invariants_failed") or [])
        lines.append(f"| {r['gain']:.0f} | {r['steps']} | {fall} | {_fmt(r['stride_m'])} | {_fmt(r['speed_kmh'])} | "
                     f"{_fmt(r.get('step_time_s'))} | {'n/a' if ds is None else f'{100 * ds:.0f} %'} | "
                     f"{_lc(r)} | {_fmt(r['head_z_mean_m'])} | "
                     f"{_fmt(r['knee_s_mean_rad'])} | {_fmt(r['drmsi_mean'], '{:.1f}')} | "
                     f"{_fmt(r.get('drmsi_hundredfold_mean'), '{:.4g}')} | {inv} |")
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
    lines.append(f"Paper (K_z = 1100): stride {PAPER['stride_m']} m, speed {PAPER['speed_kmh']} km/h, limit cycle "
                 f"after {PAPER['limit_cycle_step']} steps, 200 steps without a fall; DRMSI(900) > DRMSI(950) > "
                 "DRMSI(1100).")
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
    d = Path(out_dir) / "walking"
    with output.staged_folder(d, "python -m bindings.sweep walking", LEGACY) as tmp:
        out, rows = _study(tmp, gains, steps, max_time, figures, quiet)
    if not quiet:
        print(_table(rows))
    return out


def _study(d: Path, gains: list, steps: int, max_time, figures: bool, quiet: bool):
    """Every gain's run (d/gain_<G>/), the comparison and its figures, written into ``d``."""
    rows, runs = [], {}
    t0 = time.perf_counter()
    sim_wall = 0.0
    with progress(total=len(gains), desc="walking gains", unit="gain", disable=quiet) as bar:
        for g in gains:
            t1 = time.perf_counter()
            res = gait.run(gain=g, steps=steps, max_time=max_time, progress=not quiet)
            sim_wall += time.perf_counter() - t1
            s, traj = res["summary"], res["trajectory"]
            write_run(d / f"gain_{g:g}", res, figures=figures, progress=not quiet)
            rows.append(_row(g, s, traj))
            runs[f"{g:g}"] = (traj, s)
            bar.update(1)
    common = min(r["t_end_s"] for r in rows)
    for r, (traj, _s) in zip(rows, runs.values()):
        r["common_window_s"] = common
        r.update(_window_stats(traj, common))
    written = []
    if figures:
        written = [str(Path(p).relative_to(d)) for p in write_comparison(d, runs)]
    out = {"study": "walking", "gains": gains, "steps_requested": steps, "rows": rows,
           "invariants_all_ok": all(r["invariants_ok"] for r in rows),
           "crouch_increases_as_gain_drops": _crouch_ordered(rows),
           "drmsi_decreases_with_gain": drmsi_ordered(rows),
           "drmsi_decreases_with_gain_common_window": drmsi_ordered(rows, "drmsi_mean_common"),
           "drmsi_hundredfold_decreases_with_gain": drmsi_ordered(rows, "drmsi_hundredfold_mean"),
           "drmsi_hundredfold_decreases_with_gain_common_window": drmsi_ordered(rows, "drmsi_hundredfold_mean_common"),
           "common_window_s": common, "paper": PAPER,
           "wall_s": time.perf_counter() - t0, "simulate_and_sample_wall_s": sim_wall, "figures": written}
    output.write_json(d / "comparison.json", out)
    output.write_text(d / "comparison.md", _table(rows))
    return out, rows
