"""The humanoids atlas' figures: postures with their DRMEs, DRMSI against crouch depth, class shares."""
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
    """The reference posture: the skeleton, every named point, the link points' DRMEs (exact shapes, drawn size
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
        for a, b in post.get("segments", []):
            ax.plot([a[i], b[i]], [a[j], b[j]], "-", color="0.3", lw=1.8, solid_capstyle="round")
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
                 "red segment rank 1, orange ellipse 2, blue ellipsoid 3; the world origin (triangle): the sole's frame",
                 fontsize=9)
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
            if "classed" in key:  # relative to the reference posture's: the trend, robot by robot
                ax.plot(c["knee_bend_rad"], y / y[0], "o-", ms=3, label=r["robot"])
            else:
                ax.semilogy(c["knee_bend_rad"], np.maximum(y, 1e-300), "o-", ms=3, label=r["robot"])
        ax.set_xlabel("knee bent beyond the reference posture [rad]")
        ax.set_ylabel("DRMSI / the reference's (classed links, normalised)" if "classed" in key
                      else "normalised DRMSI, unit weights, every link")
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
    rest = 1.0 - S[:, -1:] if len(S) else S[:, -1:]
    body = np.divide(S[:, :-1], rest, out=np.zeros_like(S[:, :-1]), where=rest > 0)
    fig, axes = plt.subplots(1, 2, figsize=(15, 0.6 * max(len(rows), 1) + 1.8), layout="constrained")
    for ax, T, cols, title in ((axes[0], S, CLASSES, "of the DRMSI over every link"),
                               (axes[1], body, CLASSES[:-1], "of the DRMSI over the classed links ('other' left out)")):
        im = ax.imshow(T, cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto")
        ax.set_xticks(range(len(cols)), cols)
        ax.set_yticks(range(len(rows)), [r["robot"] for r in rows])
        for a in range(T.shape[0]):
            for b in range(T.shape[1]):
                ax.text(b, a, f"{T[a, b]:.2f}", ha="center", va="center", fontsize=8,
                        color="w" if T[a, b] < 0.5 else "k")
        ax.set_title(f"each link class's share {title}", fontsize=10)
    fig.colorbar(im, ax=axes, label="share (unit weights, reference posture)")
    output.save_figure(fig, path)
    plt.close(fig)
