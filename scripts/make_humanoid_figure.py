"""Draw the humanoid in its zero posture (docs/humanoid_zero.png) and print the frames tables of
docs/humanoid.md, both from the description in codegen/humanoid_model.py (no C needed).

    python scripts/make_humanoid_figure.py            # writes docs/humanoid_zero.png
    python scripts/make_humanoid_figure.py --tables   # prints the Markdown tables
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from codegen import humanoid_model as H  # noqa: E402
from codegen.robot import rpy_matrix  # noqa: E402


def rotation(axis, angle):
    a = np.asarray(axis, dtype=float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def link_frames(robot, q):
    """World (R, p) of every link, and world (axis, origin) of every joint, by name."""
    frames, joints = {}, {}
    for i, j in enumerate(robot.joints):
        Rp, pp = (np.eye(3), np.zeros(3)) if j.parent is None else frames[j.parent]
        Rj = Rp @ rpy_matrix(j.rpy)
        o = pp + Rp @ np.array(j.xyz)
        z = Rj @ np.array(j.axis)
        if j.type == "revolute":
            frames[j.child] = (Rj @ rotation(j.axis, q[i]), o)
        else:
            frames[j.child] = (Rj, o + z * q[i])
        joints[j.name] = (z, o)
    return frames, joints


def box_corners(link, R, p):
    size = np.array(H.box_size(link))
    c = np.array(link.com)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return p + (R @ (c + 0.5 * signs * size).T).T


def _column_labels(ax, where: dict, i: int, j: int, x_text: float, color: str, ha: str) -> None:
    """One label per distinct (i, j) position, listing every name there, written in a column at
    x_text with a leader line; labels pushed apart vertically so that they do not overlap."""
    groups: dict = {}
    for name, x in where.items():
        groups.setdefault((round(float(x[i]), 6), round(float(x[j]), 6)), []).append(name)
    items = sorted(groups.items(), key=lambda kv: kv[0][1])
    y_prev = -np.inf
    for (xi, xj), names in items:
        y = max(xj, y_prev + 0.045)
        y_prev = y
        ax.annotate(", ".join(names), (xi, xj), xytext=(x_text, y), textcoords="data", fontsize=7, color=color,
                    ha=ha, va="center", arrowprops=dict(arrowstyle="-", color=color, lw=0.4, alpha=0.6))


EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
VIEWS = (("front (looking along -x)", 1, 2, "y [m]", "z [m]", 0),
         ("side (looking along +y)", 0, 2, "x [m]", "z [m]", 1),
         ("top (looking along -z)", 0, 1, "x [m]", "y [m]", 2))


def draw(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot = H.build("right", "extended")
    q = np.zeros(robot.nv)
    frames, joints = link_frames(robot, q)
    points = {}
    for pt in robot.points:
        R, p = frames[pt.link]
        points[pt.name] = p + R @ np.array(pt.offset)
    com = sum(l.mass * (frames[l.name][1] + frames[l.name][0] @ np.array(l.com)) for l in robot.links) / robot.total_mass
    fig, axes = plt.subplots(1, 3, figsize=(16, 8.5), layout="constrained",
                             gridspec_kw={"width_ratios": [1.0, 1.2, 1.1]})
    colors = {"s": "tab:red", "f": "tab:blue"}
    for ax, (title, i, j, xl, yl, normal) in zip(axes, VIEWS):
        for link in robot.links:
            if link.mass == 0:
                continue
            R, p = frames[link.name]
            C = box_corners(link, R, p)
            side = link.name[-1] if link.name[-2:] in ("_s", "_f") else None
            col = colors.get(side, "0.35")
            for a, b in EDGES:
                ax.plot([C[a, i], C[b, i]], [C[a, j], C[b, j]], "-", color=col, lw=0.8, alpha=0.7)
            c = p + R @ np.array(link.com)
            ax.plot(c[i], c[j], "+", color=col, ms=6, mew=1.2)
        for name, x in points.items():
            ax.plot(x[i], x[j], "o", color="k", ms=3, zorder=5)
        if normal == 1:  # side view: the named points, coincident ones grouped, in a column at the left
            _column_labels(ax, points, i, j, x_text=-0.33, color="0.2", ha="left")
        # joint axes: a short arrow when the axis lies in the view plane, a symbol when it is normal
        for name, (z, o) in joints.items():
            if not name.startswith("q"):
                continue
            zn = z[normal] * (1 if normal != 1 else -1)  # out of the page: +x, -y, +z
            if abs(zn) > 0.5:
                ax.plot(o[i], o[j], marker="$\\odot$" if zn > 0 else "$\\otimes$", color="tab:green", ms=11)
            else:
                ax.annotate("", xy=(o[i] + 0.06 * z[i], o[j] + 0.06 * z[j]), xytext=(o[i], o[j]),
                            arrowprops=dict(arrowstyle="->", color="tab:green", lw=1.2))
            if normal == 0 and name in H.ROLL_JOINTS:
                ax.annotate(f"{name} (+x)", (o[i], o[j]), xytext=(10, 4), textcoords="offset points", fontsize=8,
                            color="tab:green", fontweight="bold")
        if normal == 1:  # pitch joints, coincident ones grouped, in a column at the right
            pitch = {f"{n} ({'+' if z[1] > 0 else '-'}y)": o for n, (z, o) in joints.items()
                     if n.startswith("q") and abs(z[1]) > 0.5}
            _column_labels(ax, pitch, i, j, x_text=0.24, color="tab:green", ha="left")
        ax.plot(com[i], com[j], "*", color="tab:purple", ms=12, zorder=6)
        if normal != 2:
            ax.axhline(0.0, color="0.5", lw=1.0)
        ax.set_aspect("equal")
        ax.grid(alpha=0.25)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
    axes[0].set_xlim(-0.45, 0.45)
    axes[1].set_xlim(-0.36, 0.62)
    fig.suptitle("The humanoid in its zero posture, right support (red: supporting side, blue: floating side); "
                 "boxes = the uniform boxes of the inertias, + = link COM, * = whole-body COM "
                 f"({com[0]:.3f}, {com[1]:.3f}, {com[2]:.3f}) m;\n"
                 "green: joint axes (arrow in the view plane; \u2299 out of / \u2297 into the page), "
                 "every leg/arm/trunk-pitch/neck joint about \u00b1y, q10 and q11 about +x; "
                 "dots = named points. Head top z = 1.70 m.", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _f(x, nd=4):
    x = round(float(x), 12)  # 0.85 - 0.38 - 0.40 - 0.07 is 5.6e-17 in floating point
    return f"{x:.{nd}g}" if x != 0 else "0"


def _v(v, nd=4):
    return "(" + ", ".join(_f(float(x), nd) for x in v) + ")"


def tables() -> str:
    robot = H.build("right", "extended")
    frames, joints = link_frames(robot, np.zeros(robot.nv))
    role = {n: r for n, r, _ in H.PAPER_JOINTS}
    out = ["| joint | parent -> child | origin in parent frame [m] | axis | world origin at q = 0 [m] | d [N m s/rad] | meaning |",
           "|---|---|---|---|---|---|---|"]
    for j in robot.joints:
        z, o = joints[j.name]
        meaning = role.get(j.name, "root pitch about +y through the toe joint (extended variant only)" if j.name == "ry"
                           else f"root translation along {j.name[1]} (prismatic; extended variant only)")
        if j.lower is not None or j.upper is not None:
            meaning += f"; range [{_f(j.lower) if j.lower is not None else '-inf'}, " \
                       f"{_f(j.upper) if j.upper is not None else 'inf'}] rad (a hard stop in the walker)"
        out.append(f"| {j.name} | {j.parent or 'world'} -> {j.child} | {_v(j.xyz)} | {_v(j.axis)} | {_v(o)} | "
                   f"{_f(j.damping)} | {meaning} |")
    out += ["", "| link | mass [kg] | COM in link frame [m] | COM in world at q = 0 [m] | box x, y, z [m] | "
            "I_xx, I_yy, I_zz about COM [kg m^2] |", "|---|---|---|---|---|---|"]
    for link in robot.links:
        if link.mass == 0:
            out.append(f"| {link.name} | 0 | - | - | - | massless (extended variant's intermediate link) |")
            continue
        R, p = frames[link.name]
        c = p + R @ np.array(link.com)
        I = np.diag(np.asarray(link.inertia))
        out.append(f"| {link.name} | {_f(link.mass)} | {_v(link.com)} | {_v(c)} | {_v(H.box_size(link))} | "
                   f"{_v(I, 4)} |")
    out += ["", "| point | link | offset in link frame [m] | world at q = 0 [m] | variants |", "|---|---|---|---|---|"]
    names = {v: {p.name for p in H.build("right", v).points} for v in H.VARIANTS}
    for pt in robot.points:
        R, p = frames[pt.link]
        x = p + R @ np.array(pt.offset)
        vs = ", ".join(v for v in H.VARIANTS if pt.name in names[v])
        out.append(f"| {pt.name} | {pt.link} | {_v(pt.offset)} | {_v(x)} | {vs} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", action="store_true", help="print the Markdown tables instead")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "humanoid_zero.png")
    args = ap.parse_args(argv)
    if args.tables:
        print(tables())
        return 0
    draw(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
