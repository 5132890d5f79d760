"""The paper's Figs. 6-7: link 2's DRMM and RMM over (q2, q4) for the planar 4-link arm.

The posture family keeps link 2's and link 4's tips on y = 0: q1 = -q2/2, q3 = -(q2 + q4)/2.
Link 4's tip position is the hand task (rows ``--hand-rows``, default x y); the measured link's
tip position is the reconfiguration task (rows ``--task-rows``, default x y). The whole grid is
evaluated by one C loop per chunk (drm_reconfiguration_map).
"""
from __future__ import annotations

import argparse
import io
import time
from pathlib import Path

import numpy as np

from .. import _io
from ..api import DEFAULT_RTOL, Model, drm, rme
from ._common import progress

MASS_MODELS = {"rod": "manipulator", "paper": "manipulator_paper"}
CHUNK = 4096


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("manipulator")
    g.add_argument("--step", type=float, default=1.0, help="grid step [deg] (default 1)")
    g.add_argument("--range", nargs=2, type=float, default=(0.0, 180.0), metavar=("LO", "HI"),
                   help="open range of q2 and q4 [deg] (default 0 180: 1..179 at 1-deg steps)")
    g.add_argument("--link", default="tip2", help="measured point (default tip2: link 2's tip)")
    g.add_argument("--hand", default="tip4", help="hand point (default tip4)")
    g.add_argument("--task-rows", default="xy", help="rows of the measured link's task: x, y, z, wz... (default xy)")
    g.add_argument("--hand-rows", default="xy", help="rows of the hand task (default xy)")
    g.add_argument("--mass-model", choices=sorted(MASS_MODELS), default="rod",
                   help="rod: uniform rods (default); paper: COM at the distal joint, rod inertia")
    g.add_argument("--rtol", type=float, default=DEFAULT_RTOL, help="rank tolerance (default 1e-9)")


def grid_axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Points lo < lo + i step < hi (the open range), in degrees."""
    if not (np.isfinite(lo) and np.isfinite(hi) and np.isfinite(step)) or step <= 0 or hi <= lo:
        raise ValueError(f"bad grid: range ({lo}, {hi}) step {step}")
    count = int(np.floor((hi - lo) / step + 1e-9))
    axis = lo + step * np.arange(1, count + 1)
    return axis[axis < hi - 1e-9]


def postures(q2_deg: np.ndarray, q4_deg: np.ndarray) -> np.ndarray:
    q2, q4 = np.deg2rad(q2_deg), np.deg2rad(q4_deg)
    return np.stack([-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4], axis=-1)


def compute(model: Model, axis: np.ndarray, args, show_progress: bool = True) -> dict:
    G2, G4 = np.meshgrid(axis, axis, indexing="ij")
    Q = postures(G2.ravel(), G4.ravel())
    parts = []
    with progress(total=len(Q), desc="manipulator grid", unit="cfg", disable=not show_progress) as bar:
        for start in range(0, len(Q), CHUNK):
            parts.append(model.reconfiguration_map(Q[start:start + CHUNK], args.link, args.hand,
                                                   args.task_rows, args.hand_rows, args.rtol))
            bar.update(min(CHUNK, len(Q) - start))
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["q2_deg"], out["q4_deg"], out["Q"] = G2.ravel(), G4.ravel(), Q
    return out


def _peak(values: np.ndarray, res: dict) -> tuple[list[float], float, int]:
    i = int(np.argmax(values))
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
    _io.write_text(path, buf.getvalue())


def _ellipse_points(E, scale: float, n: int = 120) -> np.ndarray:
    """Boundary of the (x, y) ellipse {E.matrix l : |l| <= 1}, scaled, as (n, 2)."""
    t = np.linspace(0, 2 * np.pi, n)
    s = E.singular_values
    U = E.axes
    pts = np.zeros((n, 2))
    for i in range(min(E.rank, 2)):
        pts += np.outer((np.cos(t) if i == 0 else np.sin(t)) * s[i], U[:2, i])
    return scale * pts


def draw_figures(out_dir: Path, model: Model, axis: np.ndarray, res: dict, summary: dict, args) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(axis)
    written = []
    extent = [axis[0], axis[-1], axis[0], axis[-1]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, key, title in ((axes[0], "drmm", "DRMM"), (axes[1], "rmm", "RMM")):
        grid = res[key].reshape(n, n)
        im = ax.imshow(grid.T, origin="lower", extent=extent, aspect="equal", cmap="viridis")
        pk = summary[f"{key}_peak_deg"]
        ax.plot(pk[0], pk[1], "r+", ms=14, mew=2)
        right = pk[0] > 0.5 * (axis[0] + axis[-1])
        ax.annotate(f"peak ({pk[0]:g}, {pk[1]:g})", (pk[0], pk[1]), xytext=(-8 if right else 8, 8),
                    textcoords="offset points", color="w", ha="right" if right else "left")
        ax.set_xlabel("q2 [deg]")
        ax.set_ylabel("q4 [deg]")
        ax.set_title(f"{args.link} {title} ({args.mass_model} mass model)")
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(f"hand task: {args.hand} ({args.hand_rows}); measured: {args.link} ({args.task_rows})")
    _io.save_figure(fig, out_dir / "maps.png")
    written.append("maps.png")
    plt.close(fig)

    # Fig. 6: the arm at each peak with its DRME and RME at the measured point
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, key, label in ((axes[0], "drmm", "DRME"), (axes[1], "rmm", "RME")):
        q2, q4 = summary[f"{key}_peak_deg"]
        q = postures(np.array(q2), np.array(q4))
        P = model.point_positions(q)
        chain = np.vstack([[0.0, 0.0, 0.0], P])
        ax.plot(chain[:, 0], chain[:, 1], "-o", color="0.2", lw=3, ms=5)
        ax.axhline(0.0, color="0.7", lw=0.8, ls="--")
        Jj = model.jacobian(q, args.link, args.task_rows)
        Jn = model.jacobian(q, args.hand, args.hand_rows)
        E = drm(model.mass_matrix(q), Jj, Jn, args.rtol) if key == "drmm" else rme(Jj, Jn, args.rtol)
        if Jj.shape[0] >= 2 and set(args.task_rows) >= {"x", "y"} and args.task_rows[:2] == "xy":
            s_max = max(E.singular_values[0], 1e-300)
            scale = 0.15 / s_max
            pts = _ellipse_points(E, scale) + P[model.point_index(args.link), :2]
            ax.fill(pts[:, 0], pts[:, 1], alpha=0.35, color="tab:red" if key == "drmm" else "tab:blue")
            ax.plot(pts[:, 0], pts[:, 1], color="tab:red" if key == "drmm" else "tab:blue")
            ax.set_title(f"({'a' if key == 'drmm' else 'b'}) {label} at the {key.upper()} peak "
                         f"q2={q2:g}, q4={q4:g} (scaled)")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    _io.save_figure(fig, out_dir / "peaks.png")
    written.append("peaks.png")
    plt.close(fig)
    return written


def run(out: Path, args) -> dict:
    model = Model(MASS_MODELS[args.mass_model])
    for name in (args.link, args.hand):
        model.point_index(name)  # a clear error before any work
    axis = grid_axis(args.range[0], args.range[1], args.step)
    t0 = time.perf_counter()
    res = compute(model, axis, args, show_progress=not getattr(args, "quiet", False))
    elapsed = time.perf_counter() - t0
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
        "posture": "q1 = -q2/2, q3 = -(q2 + q4)/2",
        "seconds": elapsed,
    }
    d = Path(out) / "manipulator"
    write_grid_csv(d / "grid.csv", res)
    summary["figures"] = draw_figures(d, model, axis, res, summary, args)
    summary["files"] = ["grid.csv", "summary.json"] + summary["figures"]
    _io.write_json(d / "summary.json", summary)
    print(f"manipulator ({args.mass_model} mass model, {len(res['drmm'])} configurations, {elapsed:.3f} s):")
    print(f"  {args.link} DRMM peak at q2 = {drmm_pk[0]:g} deg, q4 = {drmm_pk[1]:g} deg (value {drmm_val:.6g})")
    print(f"  {args.link} RMM  peak at q2 = {rmm_pk[0]:g} deg, q4 = {rmm_pk[1]:g} deg (value {rmm_val:.6g})")
    print(f"  wrote {d}/")
    return summary
