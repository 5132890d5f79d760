"""The manipulator study's figures (the paper's Figs. 6-7): the DRMM and RMM maps over (q2, q4)
and the arm at each peak with its DRME and RME."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..cli import output  # noqa: E402
from ..core import Model, drm, rme  # noqa: E402


def _ellipse_points(E, scale: float, n: int = 120) -> np.ndarray:
    """Boundary of the (x, y) ellipse {E.matrix l : |l| <= 1}, scaled, as (n, 2)."""
    t = np.linspace(0, 2 * np.pi, n)
    s = E.singular_values
    U = E.axes
    pts = np.zeros((n, 2))
    for i in range(min(E.rank, 2)):
        pts += np.outer((np.cos(t) if i == 0 else np.sin(t)) * s[i], U[:2, i])
    return scale * pts


def draw(out_dir: Path, model: Model, axis: np.ndarray, res: dict, summary: dict, args, peak_postures: dict) -> list[str]:
    """maps.png (link's DRMM and RMM over (q2, q4), peaks marked) and peaks.png (the arm at each peak with
    its DRME and RME, Fig. 6); ``peak_postures``: "drmm"/"rmm" -> the peak's q (nv,), or None."""
    n = len(axis)
    written = []
    extent = [axis[0], axis[-1], axis[0], axis[-1]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, key, title in ((axes[0], "drmm", "DRMM"), (axes[1], "rmm", "RMM")):
        grid = res[key].reshape(n, n)
        im = ax.imshow(grid.T, origin="lower", extent=extent, aspect="equal", cmap="viridis")
        pk = summary[f"{key}_peak_deg"]
        if pk is not None:
            ax.plot(pk[0], pk[1], "r+", ms=14, mew=2)
            right = pk[0] > 0.5 * (axis[0] + axis[-1])
            ax.annotate(f"peak ({pk[0]:g}, {pk[1]:g})", (pk[0], pk[1]), xytext=(-8 if right else 8, 8),
                        textcoords="offset points", color="w", ha="right" if right else "left")
        ax.set_xlabel("q2 [deg]")
        ax.set_ylabel("q4 [deg]")
        ax.set_title(f"{args.link} {title} ({args.mass_model} mass model)" +
                     (", identically 0" if pk is None else ""))
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(f"hand task: {args.hand} ({args.hand_rows}); measured: {args.link} ({args.task_rows})")
    output.save_figure(fig, out_dir / "maps.png")
    written.append("maps.png")
    plt.close(fig)

    # Fig. 6: the arm at each peak with its DRME and RME at the measured point
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, key, label in ((axes[0], "drmm", "DRME"), (axes[1], "rmm", "RME")):
        if summary[f"{key}_peak_deg"] is None:
            ax.text(0.5, 0.5, f"{key.upper()} is identically 0: no peak", ha="center", va="center",
                    transform=ax.transAxes)
            ax.set_axis_off()
            continue
        q2, q4 = summary[f"{key}_peak_deg"]
        q = peak_postures[key]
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
    output.save_figure(fig, out_dir / "peaks.png")
    written.append("peaks.png")
    plt.close(fig)
    return written
