"""The humanoids atlas' figures: each robot's posture with its DRMEs, DRMSI against crouch depth, the class-share heat table."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..cli import output  # noqa: E402
from .drawing import DRAW_MAX, RANK_COLOR, draw_scale, projected_ellipse  # noqa: E402

VIEWS = (("front", 1, 2, "y [m]", "z [m]"), ("side", 0, 2, "x [m]", "z [m]"))
CLASSES = ("ankle", "knee", "hip", "torso", "shoulder", "elbow", "wrist", "other")


def draw_posture(path: Path, r: dict) -> None:
    """The reference posture: every named point, the link points' DRMEs (exact shapes, drawn size
    DRAW_MAX (s1 / s1_max)^(1/3)), the sole (triangle), the head (square) and the knee (ring)."""
    post = r["posture"]
    P = {p: np.asarray(v) for p, v in post["positions"].items()}
    xyz = np.array(list(P.values()) + [np.zeros(3)])
    span = float(max(np.ptp(xyz, axis=0).max(), 0.1))
    centre, half = 0.5 * (xyz.min(axis=0) + xyz.max(axis=0)), 0.5 * span + 0.15 * span
    links = post["links"]
    s_max = max((t["drm"]["singular_values"][0] for t in links.values() if t["drm"]["rank"]), default=1.0)
    fig, axes = plt.subplots(1, 2, figsize=(10, 6), layout="constrained")
    for ax, (view, i, j, xl, yl) in zip(axes, VIEWS):
        pts = np.array(list(P.values()))
        ax.plot(pts[:, i], pts[:, j], ".", color="0.55", ms=3)
        for p, t in links.items():
            c = np.asarray(t["position"])
            rank = t["drm"]["rank"]
            if rank:
                A = np.asarray(post["matrices"][p])
                scale = draw_scale(t["drm"]["singular_values"][0], s_max) * (0.12 * span) / DRAW_MAX
                e = projected_ellipse(A, i, j, scale) + c[[i, j]]
                color = RANK_COLOR[min(rank, 3)]
                ax.fill(e[:, 0], e[:, 1], color=color, alpha=0.25, lw=0)
                ax.plot(e[:, 0], e[:, 1], color=color, lw=0.8)
            ax.plot(c[i], c[j], "o", color="k", ms=2.5)
        ax.plot(0.0, 0.0, "k^", ms=9)
        h = np.asarray(post["head"])
        ax.plot(h[i], h[j], "s", color="tab:green", ms=8)
        k = P.get(r["knee"]["point"])
        if k is not None:
            ax.plot(k[i], k[j], "o", mfc="none", mec="m", ms=11, mew=2)
        ax.set_xlim(centre[i] - half, centre[i] + half)
        ax.set_ylim(centre[j] - half, centre[j] + half)
        ax.set_aspect("equal")
        ax.grid(alpha=0.25)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{view} view", fontsize=10)
    kf = r["knee"]["flat"]
    fig.suptitle(f"{r['robot']} (nv {r['nv']}) on {r['sole']} at {r['reference']['source'][:70]}\n"
                 f"prior task: {r['prior_task']} (green square); knee {r['knee']['point']} (ring): rank "
                 f"{kf['rank']}, DRMM {kf['drmm']:.3g}; DRMSI {post['drmsi']['unit']:.3g}\n"
                 "red segment rank 1, orange ellipse 2, blue ellipsoid 3; sole (triangle) at the origin", fontsize=9)
    output.save_figure(fig, path)
    plt.close(fig)


def draw_drmsi(path: Path, results: list) -> None:
    """The normalised DRMSI (unit weights; every link, and the classed links only) against the knee bend."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for ax, key in zip(axes, ("unit_normalised", "unit_normalised_classed")):
        for r in results:
            if "error" in r:
                continue
            c = r["crouch"]
            y = np.asarray(c["drmsi"][key], dtype=float)
            ax.semilogy(c["knee_bend_rad"], np.maximum(y, 1e-300), "o-", ms=3, label=r["robot"])
        ax.set_xlabel("knee bent beyond the reference posture [rad]")
        ax.set_ylabel("normalised DRMSI, unit weights" + (", the classed links only" if "classed" in key else ", every link"))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle("DRMSI against crouch depth (head held above the sole, trunk orientation kept); "
                 "normalised: accelerations in g, torques in m g L", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)


def draw_shares(path: Path, results: list) -> None:
    """Heat table: each link class's share of the (unit-weight) DRMSI at the reference posture."""
    rows = [r for r in results if "error" not in r]
    S = np.array([[r["posture"]["class_share"]["unit"].get(c, 0.0) for c in CLASSES] for r in rows]) \
        if rows else np.zeros((0, len(CLASSES)))
    fig, ax = plt.subplots(figsize=(9, 0.6 * max(len(rows), 1) + 1.6), layout="constrained")
    im = ax.imshow(S, cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto")
    ax.set_xticks(range(len(CLASSES)), CLASSES)
    ax.set_yticks(range(len(rows)), [r["robot"] for r in rows])
    for a in range(S.shape[0]):
        for b in range(S.shape[1]):
            ax.text(b, a, f"{S[a, b]:.2f}", ha="center", va="center", fontsize=8,
                    color="w" if S[a, b] < 0.5 else "k")
    fig.colorbar(im, ax=ax, label="share of the DRMSI (unit weights)")
    ax.set_title("each link class's share of the DRMSI at the reference posture", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)
