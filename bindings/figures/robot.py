"""The robot study's figures: any robot in three orthographic views with its points' DRMEs, the
sampled measures' histograms and the null-space climb."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..cli import output  # noqa: E402
from ..cli.options import rows_list  # noqa: E402
from ..core import Model  # noqa: E402
from .drawing import DRAW_MAX, RANK_COLOR, draw_scale, projected_ellipse  # noqa: E402

VIEWS = (("front", 1, 2, "y [m]", "z [m]"), ("side", 0, 2, "x [m]", "z [m]"), ("top", 0, 1, "x [m]", "y [m]"))


def skeleton(man: dict, model_points: list, P: np.ndarray, T: np.ndarray) -> tuple[dict, list]:
    """(nodes: name -> world position, segments: (a, b) pairs) of the robot at one posture: the root
    at the world origin, each body at its origin, a segment per joint of the kinematic tree (parent
    body -> child body) and one from each body to each of its points that is off its origin."""
    pos = {p: P[i] for i, p in enumerate(model_points)}
    body_origin = {}
    for pt in man["points"]:
        if not any(pt["offset"]) and pt["link"] not in body_origin:
            body_origin[pt["link"]] = pos[pt["name"]]
    for i, j in enumerate(man["joints"]):
        body_origin.setdefault(j["child"], T[i, :3, 3])
    nodes = {"(root)": np.zeros(3)}
    nodes.update({f"body:{b}": x for b, x in body_origin.items()})
    nodes.update(pos)
    segs = []
    for j in man.get("tree_joints") or man["joints"]:
        a = "(root)" if j["parent"] is None else f"body:{j['parent']}"
        b = f"body:{j['child']}"
        if a in nodes and b in nodes:
            segs.append((a, b))
    for pt in man["points"]:
        if any(pt["offset"]) and f"body:{pt['link']}" in nodes:
            segs.append((f"body:{pt['link']}", pt["name"]))
    return nodes, segs


def _position_rows(A: np.ndarray, task_rows: str) -> np.ndarray | None:
    """A (m, n) as its x, y, z rows in world order (3, n) (a missing position row is 0: the drawn
    shape is flat along it); None if the task has no position row."""
    names = rows_list(task_rows)
    out = np.zeros((3, A.shape[1]))
    found = False
    for r, name in enumerate(names):
        if name in ("x", "y", "z"):
            out["xyz".index(name)] = A[r]
            found = True
    return out if found else None


def draw(path: Path, title: str, man: dict, model: Model, q: np.ndarray, res: dict, hand: str, link: str,
         task_rows: str) -> None:
    P = np.array([res["points"][p]["position"] for p in model.points])
    nodes, segs = skeleton(man, model.points, P, model.link_poses(q))
    xyz = np.array(list(nodes.values()))
    span = float(max(np.ptp(xyz, axis=0).max(), 0.1))
    size = 0.12 * span  # drawn length of the largest semi-axis [m]
    centre, half = 0.5 * (xyz.min(axis=0) + xyz.max(axis=0)), 0.5 * span + 1.2 * size
    pts = res["points"]
    s_max = max((d["drm"]["singular_values"][0] for d in pts.values() if d["drm"]["rank"]), default=1.0)
    fig, axes = plt.subplots(1, 3, figsize=(14, 5.4), layout="constrained")
    for ax, (view, i, j, xl, yl) in zip(axes, VIEWS):
        for a, b in segs:
            ax.plot([nodes[a][i], nodes[b][i]], [nodes[a][j], nodes[b][j]], "-", color="0.25", lw=2.2,
                    solid_capstyle="round")
        ax.plot(0.0, 0.0, "k^", ms=8, zorder=4)
        for p, d in pts.items():
            c = np.asarray(d["position"])
            r = d["drm"]["rank"]
            A3 = _position_rows(res["matrices"][p], task_rows)
            if r and A3 is not None:
                scale = draw_scale(d["drm"]["singular_values"][0], s_max) * size / DRAW_MAX
                e = projected_ellipse(A3, i, j, scale) + c[[i, j]]
                color = RANK_COLOR[min(r, 3)]
                ax.fill(e[:, 0], e[:, 1], color=color, alpha=0.22 if p != link else 0.45, lw=0)
                ax.plot(e[:, 0], e[:, 1], color=color, lw=1.0 if p != link else 2.0)
            ax.plot(c[i], c[j], "o", color="k", ms=2.5, zorder=5)
        h, lk = np.asarray(pts[hand]["position"]), np.asarray(pts[link]["position"])
        ax.plot(h[i], h[j], "s", color="tab:green", ms=8, zorder=6)
        ax.plot(lk[i], lk[j], "o", mfc="none", mec="m", ms=11, mew=2, zorder=6)
        ax.annotate(hand, (h[i], h[j]), xytext=(6, 6), textcoords="offset points", color="tab:green", fontsize=8)
        ax.annotate(link, (lk[i], lk[j]), xytext=(6, -12), textcoords="offset points", color="m", fontsize=8)
        ax.set_xlim(centre[i] - half, centre[i] + half)  # one scale in every view
        ax.set_ylim(centre[j] - half, centre[j] + half)
        ax.set_aspect("equal")
        ax.grid(alpha=0.25)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{view} view", fontsize=10)
    d = pts[link]["drm"]
    fig.suptitle(f"{title}\nDRMEs with {hand}'s task (green square) as the prior task; {link} (magenta ring): "
                 f"rank {d['rank']}, DRMM {d['measure']:.4g}\nexact shapes, drawn size {size:.3g} m x (s1 / "
                 f"{s_max:.3g})^(1/3); red = segment (rank 1), orange = ellipse (2), blue = ellipsoid (3); "
                 f"the base (triangle) at the origin", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)


def draw_samples(path: Path, s: dict, best: int, link: str, hand: str, seed: int) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for ax, key, name in ((axes[0], "drmm", "DRMM"), (axes[1], "rmm", "RMM")):
        v = s[key]
        ax.hist(v, bins=60, color="tab:blue" if key == "drmm" else "tab:gray", alpha=0.85)
        ax.axvline(v[best], color="tab:red", lw=1.5, label=f"best DRMM's posture: {v[best]:.4g}")
        ax.set_xlabel(f"{link} {name}")
        ax.set_ylabel("postures")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{link}'s DRMM and RMM with {hand}'s task as the prior task over {len(s['drmm'])} postures "
                 f"uniform in the joint limits (seed {seed})", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)




def draw_climb(path: Path, c, link: str, hand: str, name: str) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    it = np.arange(len(c.measure))
    axes[0].plot(it, c.measure, color="tab:blue", lw=1.8)
    axes[0].set_xlabel("iteration")
    axes[0].set_ylabel(f"{link} DRMM")
    axes[0].set_title(f"DRMM {c.measure[0]:.4g} -> {c.measure[-1]:.4g}", fontsize=10)
    axes[1].semilogy(it, np.maximum(c.drift, 1e-17), color="tab:gray", lw=1.2)
    axes[1].set_xlabel("iteration")
    axes[1].set_ylabel(f"{hand}'s drift [m]")
    axes[1].set_title("largest held-row distance from the start", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: climbing {link}'s DRMM in {hand}'s null space (exact gradient)", fontsize=10)
    output.save_figure(fig, path)
    plt.close(fig)
