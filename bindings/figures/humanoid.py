"""The humanoid study's figures: a posture in three orthographic views per contact variant with
every link's DRME drawn at its point, and the DRMSI against crouch depth."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from codegen import humanoid_model as H  # noqa: E402

from ..cli import output  # noqa: E402
from ..humanoid.measures import TASK_POINT  # noqa: E402
from .drawing import DRAW_MAX, RANK_COLOR, SEGMENTS, draw_scale, projected_ellipse  # noqa: E402

VIEWS = (("front", 1, 2, "y [m]", "z [m]"), ("side", 0, 2, "x [m]", "z [m]"), ("top", 0, 1, "x [m]", "y [m]"))


def _ground_foot(P: dict, nv: int) -> dict:
    """World points of the supporting foot that are not moving points of the model."""
    ball = np.array(H.ball_position("right"))
    extra = {"ball_s": ball, "toe_s": ball + np.array([H.TOE_LENGTH, 0.0, 0.0])}
    if nv == 17:
        extra["heel_s"] = ball - np.array([H.HEEL_BACK + H.BALL_FORWARD, 0.0, 0.0])
    return {k: v for k, v in extra.items() if k not in P}


def draw_posture(path: Path, name: str, desc: str, results: dict, scheme: str) -> None:
    variants = list(results)
    s_max = max((d["singular_values"][0] for r in results.values() for d in r["points"].values() if d["rank"]),
                default=1.0)
    fig, axes = plt.subplots(len(variants), 3, figsize=(13, 1.0 + 5.0 * len(variants)), squeeze=False,
                             layout="constrained", gridspec_kw={"width_ratios": [1.0, 1.0, 1.2]})
    for row, v in enumerate(variants):
        r = results[v]
        P = {k: np.asarray(x) for k, x in r["positions"].items()}
        P.update(_ground_foot(P, r["nv"]))
        for col, (view, i, j, xl, yl) in enumerate(VIEWS):
            ax = axes[row][col]
            ax.axhline(0.0, color="0.6", lw=0.8) if view != "top" else None
            for a, b in SEGMENTS:
                if a in P and b in P:
                    ax.plot([P[a][i], P[b][i]], [P[a][j], P[b][j]], "-", color="0.25", lw=2.2,
                            solid_capstyle="round")
            h = P[TASK_POINT]
            ax.plot(h[i], h[j], "s", color="tab:green", ms=7, zorder=5)
            for p, d in r["points"].items():
                c = P[p]
                scale = draw_scale(d["singular_values"][0] if d["rank"] else 0.0, s_max)
                pts = projected_ellipse(d["matrix"], i, j, scale) + c[[i, j]]
                color = RANK_COLOR[min(d["rank"], 3)]
                ax.fill(pts[:, 0], pts[:, 1], color=color, alpha=0.25, lw=0)
                ax.plot(pts[:, 0], pts[:, 1], color=color, lw=1.0)
                ax.plot(c[i], c[j], "o", color="k", ms=2.5)
            ax.set_aspect("equal")
            xs = [p[i] for p in P.values()]
            ax.set_xlim(min(xs) - 0.2, max(xs) + 0.2)
            if view != "top":
                ax.set_ylim(-0.15, 1.8)
            ax.grid(alpha=0.25)
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
            ax.set_title(f"{v} ({r['nv']} DOF), {view} view" + (f", DRMSI {r['drmsi']:.4g}" if col == 0 else ""),
                         fontsize=10)
        knee = r["points"]["knee_s"]
        axes[row][1].annotate(f"supporting knee: rank {knee['rank']}", xy=(0.03, 0.95), va="top",
                              xycoords="axes fraction", fontsize=9, color=RANK_COLOR[min(knee["rank"], 3)])
    fig.suptitle(f"{name}: {desc}\nDRMEs with the head position (green) as the prior task; exact shapes, "
                 f"drawn size {DRAW_MAX} m x (s1 / {s_max:.3g} m/s^2 per N m)^(1/3)\n"
                 f"red = segment (rank 1), orange = ellipse (rank 2), blue = ellipsoid (rank 3); "
                 f"DRMSI weights: {scheme}", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)


def draw_crouch(path: Path, series: dict, scheme: str) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    a = np.array(series["crouch_rad"])
    for v in ("flat", "toe"):
        ax[0].plot(np.rad2deg(a), series[v]["drmsi"], "-o", ms=3, label=f"{v}")
        ax[1].plot(np.rad2deg(a), series[v]["head_z"], "-", label=f"{v}")
    ax[0].set_xlabel("crouch depth a [deg] (shanks forward a, thighs back a)")
    ax[0].set_ylabel(f"DRMSI ({scheme} weights)")
    ax[0].legend()
    ax[0].grid(alpha=0.3)
    ax[1].set_xlabel("crouch depth a [deg]")
    ax[1].set_ylabel("head height [m]")
    ax[1].grid(alpha=0.3)
    fig.suptitle("DRMSI against crouch depth (trunk upright, arms hanging)", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)
