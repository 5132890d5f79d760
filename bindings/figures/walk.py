"""Figures and an animation of one walking simulation (bindings.humanoid.gait.run), like the paper's
Figs. 11-16 (Kobayashi et al., Section V), and a comparison across lifting gains.

    from bindings.figures import walk as figures
    from bindings.humanoid import gait
    res = gait.run(gain=950, steps=3)
    figures.write_figures(Path("out"), res["trajectory"], res["summary"])

``write_figures(out_dir, traj, summary)`` writes, into ``out_dir``:

``fig11_states.png``
    Contact-state transitions over one step (paper Fig. 11): the supporting foot's state (FLAT,
    TOE, HEEL, AIR; ``+DS`` in double support, ``+SLIP`` while it slides; the paper's numerals in
    brackets, bindings.humanoid.walker.PAPER_STATE) at every recorded control period against time; heel
    strikes (solid), the support swap (dashed) and slips (dotted) marked, double support shaded.
    The step is the last complete one (between the last two swaps); with fewer than two swaps the
    whole run is shown, with a note.
``fig12_neck_3d.png``
    The neck trajectory in 3-D (paper Fig. 12), coloured by support side, heel strikes marked. x is
    shown relative to the mean forward progress (x - x0 - v t, a least-squares line), so a gait
    limit cycle shows as a closed loop. Drawn from the limit-cycle step (``limit_cycle_step``) if
    one was detected, else after the paper's transient (steps 0-20) when there are more steps.
``fig13_neck_planes.png``
    The neck trajectory in planes (paper Fig. 13): x-z (true x, the path), x-z with x relative to
    the fitted forward progress, y-z (the roll sway), and x-y seen from above; the transient faint,
    the periods with the supporting foot slipping marked.
``fig14_filmstrip.png``
    A film strip (paper Fig. 14): stick figures at ~10 instants over the step of Fig. 11, side
    view (x-z) above and front view (y-z) below, each with the DRM ellipsoids (DRMEs) of its links
    drawn at the links' points, projected on the view's plane. Shapes are exact; sizes are scaled
    as in bindings/humanoid/measures.py (drawn length DRAW_MAX (s1 / s_max)^(1/3)); colour = rank
    (red segment, orange ellipse, blue ellipsoid).
``fig15_drmsi.png``
    DRMSI (eq. 24, unit weights, head position as the prior task) against time, the contact state
    shaded and the support swaps marked; below, a zoom on the last few steps.
``fig16_drmsi_step.png``
    DRMSI against the phase (0..1) of each complete step, all steps overlaid, with the mean and
    +- 1 standard deviation over steps.
``fig17_locked_moments.png``
    The roll and yaw moments the locked root coordinates supply (bindings.humanoid.balance): each
    step's largest against the sole's capacity at that instant, and the last steps against time.
``walk.html``
    A self-contained animation (no network access needed: the frames are inlined as base64 PNG
    with a small inline player: play/pause, step, slider, speed, loop) of the stick figure
    walking, side and front views, with the DRMEs of a few key links (ANIM_POINTS), the neck's
    path and the current state, DRMSI and time. Frames are sampled every ``anim_dt`` seconds over
    the last ``anim_frames * anim_dt`` seconds of the run (the whole run if shorter); the static
    part is drawn once and the moving artists blitted on it (several times faster than
    FuncAnimation.to_jshtml, which redraws every frame). The page is kept below HTML_LIMIT_MB
    (frames are dropped if needed). ``walk.gif`` as well if ``gif=True``.

``write_comparison(out_dir, runs)`` (runs: gain label -> (traj, summary)) writes
``drmsi_gains.png`` (DRMSI against time and against step phase for every gain, paper Figs. 15/16),
``neck_gains.png`` (neck height against time and against x: a lower lifting gain walks more
crouched), ``fig14_gains.png`` (paper Fig. 14 (a)-(c): each gain's last complete step with its
DRMEs, one row a gain, one drawing scale) and ``drmsi_links.png`` (each link's share of the DRMSI).

From saved files: ``python -m bindings.figures.walk RUN_DIR [OUT_DIR]`` (RUN_DIR written by
``python -m bindings.walk --out RUN_DIR``).

A figure whose data are missing (a run that fell before its first step, no DRMSI samples, an empty
trajectory) is still drawn, with a note saying why it is empty or what is shown instead.

World placement of the DRMEs. ``measure()`` works on the support-rooted right-support models
(humanoid_r_flat, 17 DOF, q2..q18, with the foot flat; humanoid_r_toe, 18 DOF, q1..q18, with the
heel off; none in the other phases); their frame is the supporting toe link at q = 0, which the
walker's state moves (the toe model's base is the supporting toe link, posed by the root tx, ty,
tz, ry; the flat model's is the supporting foot, posed by the root and q1):
p_model_world = p + R (p_model - o), (R, p) the base link's pose and o its origin at q = 0. The
model world is the true world reflected in y when side == 1 (left support), so p_world =
diag(1, -1, 1) p_model_world and an ellipsoid's A matrix (rows x, y, z) is turned by R and mapped
the same way. ``model_to_world`` does this; tests/figures/test_walk.py checks it
against the recorded ``traj["points"]``.
"""
from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path
from typing import Optional

if __name__ == "__main__":  # run as a command: say in one line if its extra is missing
    from ..cli.extras import require

    if require("studies", "python -m bindings.figures.walk"):
        sys.exit(2)

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..cli import output  # noqa: E402
from ..core._drm import lib  # noqa: E402
from ..humanoid import gait  # noqa: E402
from ..humanoid import measures as HM  # noqa: E402
from ..humanoid import walker as W  # noqa: E402
from . import drawing  # noqa: E402

# contact-state labels (bindings.humanoid.walker.state_label): the supporting foot's phase, "+DS" in double
# support, "+SLIP" while a loaded supporting contact slides; their index is STATE_NAMES'
STATE_NAMES = [W.state_label(ph, ds, sl) for ph in sorted(W.PHASES) for ds in (0, 1) for sl in (0, 1)]
PAPER_STATE = {k: W.PAPER_STATE.get(k, "?") for k in STATE_NAMES}
_PHASE_COLOR = {"FLAT": "tab:green", "TOE": "tab:blue", "HEEL": "tab:orange", "AIR": "tab:red"}
STATE_COLOR = [_PHASE_COLOR[n.split("+")[0]] for n in STATE_NAMES]
SIDE_NAME = {0: "right", 1: "left"}
SIDE_COLOR = {0: "tab:blue", 1: "tab:orange"}
# events the figures name beyond the C's (bindings.humanoid.walker.EVENTS, read from walker.h): events() derives them
DERIVED_EVENTS = ("heel_strike", "release_f")
EVENT_STYLE = {  # event -> (marker colour, short label); every key a C event or a DERIVED_EVENTS one
    "heel_strike": ("k", "heel strike"), "swap": ("0.3", "swap"), "slip": ("tab:red", "slip"),
    "stick": ("tab:purple", "stick"), "release_f": ("tab:brown", "trailing foot off"), "flight": ("crimson", "flight"),
    "collapse": ("crimson", "collapse"), "failure": ("crimson", "failure"),
}
# points drawn with their DRMEs in the film strip (every link of the paper's DRMSI) and animation
FILM_POINTS = tuple(p for _, p in HM.LINK_TIPS.values())
ANIM_POINTS = ("knee_s", "hip_s", "thorax", "neck", "knee_f", "ankle_f")
EXTRA_POINTS = ("hand_tip_s", "hand_tip_f", "head_top")  # drawing-only points from measure()
MIRROR = np.array([1.0, -1.0, 1.0])
ROOT_ORIGIN = np.array([W.TABLE.root_origin[i] for i in range(3)])
HTML_LIMIT_MB = 15.0


# -- data helpers -----------------------------------------------------------------------------------
def _root_pose(q_ext, which: str = "toe") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(R, p, o): the base link of the support-rooted model ``which`` ("toe": the supporting toe
    link; "flat": the supporting foot) at walker state q_ext: its rotation R and origin p in the
    model world, and its origin o at q = 0. A point x of that model (whose world is the base link
    at q = 0) is at p + R (x - o)."""
    q_ext = np.asarray(q_ext, dtype=float)
    o = ROOT_ORIGIN
    root = W.root_of(q_ext)
    if root != W.DEFAULT_ROOT:  # the toe link's pose from the kernels: its root turns about three axes
        T = W.ext_model(root).link_poses(q_ext)[W.table(root).idx["q1" if which != "toe" else "rx"]]
        return T[:3, :3], T[:3, 3], o
    if which == "toe":
        a = q_ext[W.ROOT[3]]
        c, s_ = np.cos(a), np.sin(a)
        R = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
        return R, o + q_ext[W.ROOT[:3]], o
    T = W.ext_model().link_poses(q_ext)[W.IDX["q1"]]  # the supporting foot: the toe joint's child
    return T[:3, :3], T[:3, 3], o


def model_to_world(p, q_ext, side: int, which: str = "toe") -> np.ndarray:
    """True-world position(s) of point(s) ``p`` (..., 3) given in the frame of the support-rooted
    model ``which`` ("toe" or "flat", as measure_row chose), at walker state q_ext (nv,) with
    support ``side`` (0 right, 1 left)."""
    R, org, o = _root_pose(q_ext, which)
    w = org + (np.asarray(p, dtype=float) - o) @ R.T
    return w * MIRROR if side else w


def matrix_to_world(A, side: int, q_ext=None, which: str = "toe") -> np.ndarray:
    """An ellipsoid's matrix A (3 x n, rows x y z of the model frame) in the true world."""
    A = np.asarray(A, dtype=float)
    if q_ext is not None:
        A = _root_pose(q_ext, which)[0] @ A
    return A * MIRROR[:, None] if side else A.copy()


def measure_row(q_ext, phase: int) -> Optional[dict]:
    """bindings.humanoid.gait.gait_measure: the DRM of every link at one walker state, on the model the
    phase calls for (None on the heel alone or in the air); unit weights."""
    return gait.gait_measure(q_ext, phase)


def frame_geometry(traj: dict, i: int, points=FILM_POINTS) -> dict:
    """Everything needed to draw row i: true-world positions of all points (the recorded ones plus
    hand tips and head top), and for every point in ``points`` its DRME (world centre, world A,
    rank, largest semi-axis); the DRMSI; an error string if the DRM could not be evaluated."""
    q, phase, side = traj["q"][i], int(traj["phase"][i]), int(_side(traj)[i])
    names = [str(n) for n in traj["point_names"]]
    P = {n: np.asarray(traj["points"][i][k], dtype=float) for k, n in enumerate(names)}
    ds = int(_get(traj, "ds", np.zeros(_n(traj), int))[i])
    slip = int(_get(traj, "slip", np.zeros(_n(traj), int))[i])
    out = {"P": P, "ell": {}, "drmsi": float("nan"), "error": None, "t": float(traj["t"][i]),
           "phase": phase, "ds": ds, "slip": slip, "state": W.state_label(phase, ds, slip), "side": side}
    try:
        r = measure_row(q, phase)
    except Exception as exc:  # a singular or non-finite state (e.g. at a failure): stick figure only
        out["error"] = f"{type(exc).__name__}: {exc}"
        return out
    if r is None:
        out["error"] = f"no DRM in {W.PHASES[phase]} (the paper's DRM needs the foot flat or the toe on the ground)"
        return out
    which = gait.drm_model_for(phase)
    for n in EXTRA_POINTS:
        if n in r["positions"]:
            P[n] = model_to_world(r["positions"][n], q, side, which)
    for p in points:
        d = r["points"].get(p)
        if d is None:
            continue
        out["ell"][p] = {"c": model_to_world(d["position"], q, side, which),
                         "A": matrix_to_world(d["matrix"], side, q, which),
                         "rank": int(d["rank"]), "s1": float(d["singular_values"][0]) if d["rank"] else 0.0}
    out["drmsi"] = float(r["drmsi"])
    return out


def _get(traj: dict, key: str, default):
    v = traj.get(key)
    return default if v is None else np.asarray(v)


def _side(traj: dict) -> np.ndarray:
    return _get(traj, "side", np.zeros(len(traj.get("t", [])), int)).astype(int)


def _n(traj: dict) -> int:
    return len(traj.get("t", []))


def state_index(traj: dict) -> np.ndarray:
    """Per row: the index of its contact state in STATE_NAMES."""
    n = _n(traj)
    ph = _get(traj, "phase", np.zeros(n, int)).astype(int)
    ds = (_get(traj, "ds", np.zeros(n, int)) != 0).astype(int)
    sl = (_get(traj, "slip", np.zeros(n, int)) != 0).astype(int)
    order = sorted(W.PHASES)
    return np.array([order.index(p) for p in ph], dtype=int) * 4 + ds * 2 + sl if n else np.zeros(0, int)


def events(summary: dict, name: Optional[str] = None) -> list:
    """The run's events (summary["state_sequence"]) with the ones the figures mark renamed: a
    floating heel's touchdown is a heel strike, the floating foot's last release (no contact of
    it loaded after) is the trailing foot's lift-off."""
    out = []
    for e in summary.get("state_sequence") or []:
        ev = dict(e)
        if ev.get("event") == W.EVENTS[lib.DRM_WALKER_EV_TOUCHDOWN] and ev.get("arg") == "heel_f":
            ev["event"] = DERIVED_EVENTS[0]
        elif ev.get("event") == W.EVENTS[lib.DRM_WALKER_EV_RELEASE] and str(ev.get("arg", "")).endswith("_f"):
            ev["event"] = DERIVED_EVENTS[1]
        if name is None or ev.get("event") == name:
            out.append(ev)
    return out


def swap_times(traj: dict, summary: dict) -> np.ndarray:
    """Support-swap times: the ``swap`` events of the summary. The summary's sequence is capped
    (2000 events in bindings.humanoid.gait), so side changes of the trajectory after its last event are
    swaps it did not keep: they are added (at the period's time, within 3 ms). A side change
    whose sampling interval (t[k-1], t[k]] holds a listed swap is that swap, not another one."""
    seq = events(summary)
    ts = [float(e["t"]) for e in seq if e.get("event") == "swap"]
    n = _n(traj)
    if n > 1:
        side = _side(traj)
        ch = np.flatnonzero(np.diff(side) != 0) + 1
        t = np.asarray(traj["t"], dtype=float)
        last = max((float(e["t"]) for e in seq), default=-np.inf)
        listed = np.array(ts)
        ts += [float(t[k]) for k in ch if t[k] > last + 1e-9 and
               not np.any((listed > t[k - 1] - 1e-9) & (listed <= t[k] + 1e-9))]
    return np.array(sorted(ts))


def select_step(traj: dict, summary: dict) -> tuple[float, float, bool, str]:
    """(t_start, t_end, complete, label) of the step the one-step figures show: the last complete
    step (between the last two swaps), or the whole run when there are fewer than two swaps."""
    sw = swap_times(traj, summary)
    if len(sw) >= 2:
        return float(sw[-2]), float(sw[-1]), True, f"step {len(sw) - 1} of {len(sw) - 1} complete steps"
    t = np.asarray(traj.get("t", []), dtype=float)
    t0, t1 = (float(t[0]), float(t[-1])) if len(t) else (0.0, 0.0)
    return t0, t1, False, "whole run (fewer than two support swaps: no complete step)"


def fall_note(summary: dict) -> str:
    """'fell at t = ... s (state, reason) before the first step' and the like; '' if no fall."""
    f = summary.get("fall") if summary.get("fell") else None
    if not f:
        return ""
    steps = int(summary.get("steps") or 0)
    when = "before the first step" if steps == 0 else f"after {steps} step{'s' if steps != 1 else ''}"
    return f"fell at t = {float(f['t']):.3f} s ({f.get('state')}, {f.get('reason')}) {when}"


def _title_run(summary: dict) -> str:
    kp = summary.get("kp") or (summary.get("params") or {}).get("kp")
    g = f"K_p = diag({', '.join(f'{k:g}' for k in kp)})" if kp else "K_p = ?"
    return f"{g}, {int(summary.get('steps') or 0)} steps, t_end = {float(summary.get('t_end') or 0.0):.2f} s"


def _note(ax, text: str, loc: str = "center") -> None:
    if not text:
        return
    pos = {"center": (0.5, 0.5, "center", "center"), "top": (0.5, 0.97, "center", "top"),
           "bottom": (0.5, 0.03, "center", "bottom"), "below": (0.5, -0.13, "center", "top")}[loc]
    ax.text(pos[0], pos[1], text, transform=ax.transAxes, ha=pos[2], va=pos[3], fontsize=9, color="darkred",
            bbox=dict(boxstyle="round", fc="lightyellow", ec="darkred", alpha=0.9), zorder=20, wrap=True)


def _note3d(ax, text: str) -> None:
    if text:
        ax.text2D(0.5, 0.02, text, transform=ax.transAxes, ha="center", va="bottom", fontsize=9, color="darkred",
                  bbox=dict(boxstyle="round", fc="lightyellow", ec="darkred", alpha=0.9))


def _save(fig, path: Path, written: list, dpi: int = 120) -> None:
    output.save_figure(fig, path, dpi=dpi)
    plt.close(fig)
    written.append(Path(path))


def _rows_between(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return np.flatnonzero((t >= t0 - 1e-12) & (t <= t1 + 1e-12))


def _forward_fit(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """(x0, v) of the least-squares line x ~ x0 + v t (v = 0 with fewer than 2 samples)."""
    if len(t) < 2 or np.ptp(t) == 0:
        return (float(x[0]) if len(x) else 0.0), 0.0
    v, x0 = np.polyfit(t, x, 1)
    return float(x0), float(v)


def _by_side(x: np.ndarray, side: np.ndarray, s: int) -> np.ndarray:
    """x with the rows of the other support side set to NaN (one line per side, broken at swaps)."""
    y = np.array(x, dtype=float, copy=True)
    y[side != s] = np.nan
    return y


# -- Fig. 11: states --------------------------------------------------------------------------------
def fig_states(path: Path, traj: dict, summary: dict, written: list, dpi: int = 120) -> None:
    """The contact state at every recorded period over one step, with the paper's state numerals;
    heel strikes, double support (shaded), the support swap and slips are marked apart."""
    t = np.asarray(traj.get("t", []), dtype=float)
    fig, ax = plt.subplots(figsize=(11.5, 4.8), layout="constrained")
    t0, t1, complete, label = select_step(traj, summary)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("contact state of the supporting foot\n(the paper's numeral)")
    ax.grid(alpha=0.3)
    note = []
    if len(t):
        idx = _rows_between(t, t0, t1)
        st = state_index(traj)
        present = sorted(set(st[idx].tolist())) or [0]
        ypos = {k: n for n, k in enumerate(present)}
        ax.set_yticks(range(len(present)), [f"{STATE_NAMES[k]} ({PAPER_STATE[STATE_NAMES[k]]})" for k in present])
        ax.set_ylim(-0.6, len(present) - 0.4)
        y = np.array([ypos[k] for k in st[idx]])
        side = _side(traj)
        ax.step(t[idx], y, where="post", color="0.6", lw=1.0, zorder=1)
        for sd in (0, 1):
            m = side[idx] == sd
            if np.any(m):
                ax.plot(t[idx][m], y[m], "o", ms=3.0, color=SIDE_COLOR[sd], label=f"{SIDE_NAME[sd]} foot supporting",
                        zorder=2)
        ds = _get(traj, "ds", np.zeros(len(t), int))[idx] != 0
        if np.any(ds):
            ax.fill_between(t[idx], 0, 1, where=ds, step="post", transform=ax.get_xaxis_transform(), color="gold",
                            alpha=0.25, lw=0, label="double support")
        seen = set()
        for e in events(summary):
            te = float(e["t"])
            if not (t0 - 1e-9 <= te <= t1 + 1e-9) or e["event"] not in EVENT_STYLE:
                continue
            if e["event"] in ("slip", "stick") and not str(e.get("arg", "")).endswith("_s"):
                continue  # the supporting foot's slips only
            c, lab = EVENT_STYLE[e["event"]]
            ls = {"heel_strike": "-", "swap": "--"}.get(e["event"], ":")
            ax.axvline(te, color=c, ls=ls, lw=1.2 if ls != ":" else 0.9, zorder=0, label=lab if lab not in seen else None)
            seen.add(lab)
        ax.set_xlim(t0 - 0.01 * max(t1 - t0, 0.1), t1 + 0.01 * max(t1 - t0, 0.1))
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9, title="support, events",
                  title_fontsize=8)
    else:
        note.append("empty trajectory: no states recorded")
    if not complete:
        note.append("no complete step (fewer than two swaps): whole run shown")
    fn = fall_note(summary)
    if fn:
        note.append(fn)
    _note(ax, "\n".join(note), "below" if len(t) else "center")
    ax.set_title(f"Contact-state transitions over one step (paper Fig. 11; {label}, t = {t0:.3f}-{t1:.3f} s)\n"
                 f"{_title_run(summary)}; one marker per recorded control period", fontsize=10)
    _save(fig, path, written, dpi)


# -- Figs. 12, 13: neck ----------------------------------------------------------------------------
TRANSIENT_STEPS = 20  # the paper's Figs. 12-13 leave out steps 0-20


def _neck_window(traj: dict, summary: dict) -> tuple[np.ndarray, str]:
    """Rows for Figs. 12-13 without the transient: from the limit-cycle step on if one was
    found, else after the paper's transient (steps 0-20) if the run is longer, else all."""
    rows, which, _ = _neck_window_steps(traj, summary)
    return rows, which


def _neck_window_steps(traj: dict, summary: dict) -> tuple[np.ndarray, str, Optional[int]]:
    """_neck_window's rows and words, and the last step of the transient left out (None if none):
    the transient covers steps 0..that step."""
    n = _n(traj)
    k = summary.get("limit_cycle_step")
    sw = swap_times(traj, summary)
    t = np.asarray(traj.get("t", []), dtype=float)
    if k is not None and 0 < int(k) <= len(sw):
        ts = sw[int(k) - 1]
        return (np.flatnonzero(t >= ts), f"from step {int(k)} (limit cycle reached, t >= {ts:.2f} s)",
                int(k) - 1)
    if len(sw) > TRANSIENT_STEPS + 1:
        ts = sw[TRANSIENT_STEPS]
        return np.flatnonzero(t >= ts), (f"after the transient (steps 0-{TRANSIENT_STEPS} left out, as the paper; "
                                         f"t >= {ts:.2f} s; no limit cycle detected)"), TRANSIENT_STEPS
    return np.arange(n), "whole run (no limit cycle detected, too few steps to leave out a transient)", None


def _heel_strikes(traj: dict, summary: dict, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(times, neck positions) of the heel strikes inside the rows' time span."""
    t = np.asarray(traj["t"], dtype=float)
    if not len(rows):
        return np.zeros(0), np.zeros((0, 3))
    ta, tb = t[rows[0]], t[rows[-1]]
    hs = np.array([float(e["t"]) for e in events(summary, "heel_strike") if ta <= float(e["t"]) <= tb])
    neck = np.asarray(traj["neck"], dtype=float)
    P = np.stack([np.interp(hs, t, neck[:, a]) for a in range(3)], axis=1) if len(hs) else np.zeros((0, 3))
    return hs, P


def fig_neck_3d(path: Path, traj: dict, summary: dict, written: list, dpi: int = 120) -> None:
    fig = plt.figure(figsize=(8, 7), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    rows, which = _neck_window(traj, summary)
    ax.set_xlabel("x - (x0 + v t) [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    notes = []
    if len(rows):
        t = np.asarray(traj["t"], dtype=float)[rows]
        neck = np.asarray(traj["neck"], dtype=float)[rows]
        side = _side(traj)[rows]
        x0, v = _forward_fit(t, neck[:, 0])
        xr = neck[:, 0] - (x0 + v * t)
        for s in (0, 1):
            if np.any(side == s):
                ax.plot(_by_side(xr, side, s), neck[:, 1], neck[:, 2], color=SIDE_COLOR[s], lw=1.2,
                        label=f"{SIDE_NAME[s]} leg supporting (incl. heel-off)")
        hs, P = _heel_strikes(traj, summary, rows)
        if len(hs):
            ax.scatter(P[:, 0] - (x0 + v * hs), P[:, 1], P[:, 2], marker="v", color="k", s=30, depthshade=False,
                       label="heel strike")
        ax.scatter([xr[0]], [neck[0, 1]], [neck[0, 2]], marker="o", color="tab:green", s=30, label="start",
                   depthshade=False)
        ax.legend(loc="upper left", fontsize=8)
        fit = f"v = {v:.3f} m/s ({v * 3.6:.2f} km/h) fitted"
    else:
        notes.append("empty trajectory: no neck positions")
        fit = ""
    fn = fall_note(summary)
    if fn:
        notes.append(fn)
    _note3d(ax, "\n".join(notes))
    ax.set_title(f"Neck trajectory (origin of link 18), true world, {which}\n"
                 f"x relative to the mean forward progress ({fit}); {_title_run(summary)}", fontsize=9)
    _save(fig, path, written, dpi)


def fig_neck_planes(path: Path, traj: dict, summary: dict, written: list, dpi: int = 120) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(12, 9), layout="constrained")
    (a_xz, a_rz), (a_yz, a_xy) = axes
    for ax, xl, yl, title in ((a_xz, "x [m]", "z [m]", "side view: x-z plane (the path)"),
                              (a_rz, "x - (x0 + v t) [m]", "z [m]", "x-z plane, x relative to the forward progress"),
                              (a_yz, "y [m]", "z [m]", "front view: y-z plane (roll sway)"),
                              (a_xy, "x [m]", "y [m]", "top view: x-y plane")):
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    n = _n(traj)
    fn = fall_note(summary)
    if n:
        t = np.asarray(traj["t"], dtype=float)
        neck = np.asarray(traj["neck"], dtype=float)
        side = _side(traj)
        x0, v = _forward_fit(t, neck[:, 0])
        xr = neck[:, 0] - (x0 + v * t)
        rows, which, last = _neck_window_steps(traj, summary)
        keep = np.zeros(n, bool)
        keep[rows] = True
        if not np.all(keep):  # the transient, drawn faint
            kw = dict(color="0.75", lw=0.8, label=f"transient (steps 0-{last})" if last is not None else "transient")
            tr = np.where(~keep, 1.0, np.nan)
            a_xz.plot(neck[:, 0] * tr, neck[:, 2], **kw)
            a_rz.plot(xr * tr, neck[:, 2], **kw)
            a_yz.plot(neck[:, 1] * tr, neck[:, 2], **kw)
            a_xy.plot(neck[:, 0] * tr, neck[:, 1], **kw)
        for s in (0, 1):
            if not np.any(side[keep] == s):
                continue
            kw = dict(color=SIDE_COLOR[s], lw=1.0, label=f"{SIDE_NAME[s]} leg supporting")
            sel = np.where(keep, 1.0, np.nan)
            a_xz.plot(_by_side(neck[:, 0], side, s) * sel, neck[:, 2], **kw)
            a_rz.plot(_by_side(xr, side, s) * sel, neck[:, 2], **kw)
            a_yz.plot(_by_side(neck[:, 1], side, s) * sel, neck[:, 2], **kw)
            a_xy.plot(_by_side(neck[:, 0], side, s) * sel, neck[:, 1], **kw)
        slip = (_get(traj, "slip", np.zeros(n, int)) != 0) & keep
        if np.any(slip):
            kw = dict(marker=".", color="tab:red", ls="none", ms=3, label="supporting foot slipping")
            a_xz.plot(neck[slip, 0], neck[slip, 2], **kw)
            a_rz.plot(xr[slip], neck[slip, 2], **kw)
            a_yz.plot(neck[slip, 1], neck[slip, 2], **kw)
            a_xy.plot(neck[slip, 0], neck[slip, 1], **kw)
        hs, P = _heel_strikes(traj, summary, np.arange(n))
        if len(hs):
            kw = dict(marker="v", color="k", ls="none", ms=5, label="heel strike")
            a_xz.plot(P[:, 0], P[:, 2], **kw)
            a_rz.plot(P[:, 0] - (x0 + v * hs), P[:, 2], **kw)
            a_yz.plot(P[:, 1], P[:, 2], **kw)
            a_xy.plot(P[:, 0], P[:, 1], **kw)
        a_yz.axvline(0.0, color="0.4", ls="--", lw=0.8, label="y = 0 (mid-sagittal)")
        a_xy.axhline(0.0, color="0.4", ls="--", lw=0.8)
        a_rz.set_title(f"x-z plane, x relative to the forward progress (v = {v:.3f} m/s fitted)", fontsize=10)
        a_xz.legend(fontsize=8, loc="best")
        a_yz.legend(fontsize=8, loc="best")
        if fn:
            _note(a_xz, fn, "bottom")
    else:
        for ax in axes.flat:
            _note(ax, "empty trajectory: no neck positions" + (f"\n{fn}" if fn else ""))
    fig.suptitle(f"Neck trajectory in planes (paper Fig. 13), true world; {_title_run(summary)}"
                 + (f"\n{which}" if n else ""), fontsize=11)
    _save(fig, path, written, dpi)


# -- stick figures and DRMEs ------------------------------------------------------------------------
def _segments(P: dict):
    for a, b in drawing.SEGMENTS:
        if a in P and b in P:
            yield a, b


def draw_figure(ax, geo: dict, i: int, j: int, s_max: float, points=None, lw: float = 1.6) -> None:
    """Stick figure of one frame_geometry() on world axes (i, j), DRMEs of ``points`` (all the
    frame's) drawn at their centres with bindings.humanoid.draw_scale(s1, s_max)."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import to_rgba

    P = geo["P"]
    segs = [[P[a][[i, j]], P[b][[i, j]]] for a, b in _segments(P)]
    ax.add_collection(LineCollection(segs, colors="0.25", linewidths=lw, capstyle="round", zorder=3))
    if "head" in P:
        ax.plot(P["head"][i], P["head"][j], "s", color="tab:green", ms=4, zorder=5)
    polys, colors, centres = [], [], []
    for p, e in geo["ell"].items():
        if points is not None and p not in points:
            continue
        polys.append(drawing.projected_ellipse(e["A"], i, j, drawing.draw_scale(e["s1"], s_max)) + e["c"][[i, j]])
        colors.append(drawing.RANK_COLOR[min(e["rank"], 3)])
        centres.append(e["c"][[i, j]])
    if polys:
        ax.add_collection(PolyCollection(polys, facecolors=[to_rgba(c, 0.25) for c in colors], edgecolors="none",
                                         zorder=4))
        ax.add_collection(LineCollection(polys, colors=colors, linewidths=0.8, zorder=4))
        c = np.array(centres)
        ax.plot(c[:, 0], c[:, 1], "o", color="k", ms=1.5, ls="none", zorder=6)


def _s_max(geos, points=None) -> float:
    vals = [e["s1"] for g in geos for p, e in g["ell"].items() if (points is None or p in points) and e["rank"]]
    return max(vals, default=1.0)


def _frame_rows(t: np.ndarray, t0: float, t1: float, n: int) -> np.ndarray:
    idx = _rows_between(t, t0, t1)
    if len(idx) <= n:
        return idx
    want = np.linspace(t[idx[0]], t[idx[-1]], n)
    k = np.unique(np.clip(np.searchsorted(t, want), idx[0], idx[-1]))
    return k


def fig_filmstrip(path: Path, traj: dict, summary: dict, written: list, frames: int = 10,
                  dpi: int = 120) -> None:
    t = np.asarray(traj.get("t", []), dtype=float)
    t0, t1, complete, label = select_step(traj, summary)
    rows = _frame_rows(t, t0, t1, frames) if len(t) else np.zeros(0, int)
    ncol = max(len(rows), 1)
    # a fixed grid (no constrained layout: with 20 axes it costs more than the drawing)
    fig, axes = plt.subplots(2, ncol, figsize=(1.75 * ncol + 0.8, 8.6), squeeze=False, sharey=True,
                             gridspec_kw=dict(left=0.5 / (1.75 * ncol + 0.8) + 0.03, right=0.99, bottom=0.06,
                                              top=0.85, wspace=0.12, hspace=0.22))
    geos = [frame_geometry(traj, int(i)) for i in rows]
    s_max = _s_max(geos)
    for c, g in enumerate(geos):
        P = g["P"]
        X = np.array(list(P.values()))
        cx, cy = 0.5 * (np.nanmin(X[:, 0]) + np.nanmax(X[:, 0])), 0.5 * (np.nanmin(X[:, 1]) + np.nanmax(X[:, 1]))
        for r, (i, j, half, xl) in enumerate(((0, 2, 0.55, "x [m]"), (1, 2, 0.45, "y [m]"))):
            ax = axes[r][c]
            ax.axhline(0.0, color="0.5", lw=0.8)
            draw_figure(ax, g, i, j, s_max, lw=1.4)
            ctr = cx if i == 0 else cy
            ax.set_xlim(ctr - half, ctr + half)
            ax.set_ylim(-0.1, 1.9)
            ax.set_aspect("equal")
            ax.grid(alpha=0.2)
            ax.tick_params(labelsize=7)
            ax.xaxis.set_major_locator(plt.MaxNLocator(4))
            ax.set_xlabel(xl, fontsize=8)
            if c == 0:
                ax.set_ylabel(("side view (x-z)" if r == 0 else "front view (y-z)") + "\nz [m]", fontsize=9)
            if r == 0:
                st = f"{g['state']} ({PAPER_STATE.get(g['state'], '?')})"
                d = "DRM n/a" if g["error"] else f"DRMSI {g['drmsi']:.3g}"
                ax.set_title(f"t = {g['t']:.3f} s\n{st}, {SIDE_NAME[g['side']][0].upper()} support\n{d}", fontsize=7.5)
    if not len(rows):
        for ax in axes.flat:
            ax.set_xlabel("x [m]")
            ax.set_ylabel("z [m]")
        _note(axes[0][0], "empty trajectory: nothing to draw")
    notes = [] if complete else ["no complete step (fewer than two swaps): instants over the whole run"]
    fn = fall_note(summary)
    if fn:
        notes.append(fn)
    fig.suptitle((f"NOTE: {'; '.join(notes)}\n" if notes and len(rows) else "") +
                 f"Walking with DRMEs (paper Fig. 14): {label}, t = {t0:.3f}-{t1:.3f} s; {_title_run(summary)}\n"
                 f"DRMEs of the links' points with the head position (green) as the prior task, projected on each "
                 f"view; exact shapes, drawn size {drawing.DRAW_MAX} m x (s1 / {s_max:.3g})^(1/3);\n"
                 f"red = segment (rank 1), orange = ellipse (rank 2), blue = ellipsoid (rank 3)", fontsize=9)
    _save(fig, path, written, dpi)


# -- Figs. 15, 16: DRMSI ----------------------------------------------------------------------------
def _shade_states(ax, traj: dict, tmin: float, tmax: float) -> None:
    t = np.asarray(traj["t"], dtype=float)
    st = state_index(traj)
    m = (t >= tmin) & (t <= tmax)
    if not np.any(m):
        return
    tt = t[m]
    for k, name in enumerate(STATE_NAMES):
        w = st[m] == k
        if np.any(w):
            ax.fill_between(tt, 0, 1, where=w, step="post", transform=ax.get_xaxis_transform(),
                            color=STATE_COLOR[k], alpha=0.18, lw=0, label=name)


def _drmsi(traj: dict) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(traj.get("drmsi_t", np.zeros(0)), dtype=float).ravel()
    d = np.asarray(traj.get("drmsi", np.zeros(0)), dtype=float).ravel()
    n = min(len(t), len(d))
    return t[:n], d[:n]


def drmsi_mean(d: np.ndarray) -> tuple[Optional[float], int, int]:
    """(mean over the defined samples, their number, all samples): the DRMSI is undefined (NaN) where
    the support is on the heel alone or in the air (gait.drm_model_for names no model there), and
    a mean over those would be NaN. None if no sample is defined."""
    d = np.asarray(d, dtype=float)
    ok = np.isfinite(d)
    return (float(np.mean(d[ok])) if np.any(ok) else None), int(ok.sum()), int(len(d))


def _mean_words(d: np.ndarray) -> str:
    m, k, n = drmsi_mean(d)
    if m is None:
        return f"mean n/a: no defined sample of {n}"
    return f"mean {m:.4g}" + ("" if k == n else f" over the {k} defined samples of {n}")


def fig_drmsi(path: Path, traj: dict, summary: dict, written: list, dpi: int = 120) -> None:
    fig, (ax, az) = plt.subplots(2, 1, figsize=(11, 7.5), layout="constrained")
    td, d = _drmsi(traj)
    sw = swap_times(traj, summary)
    fn = fall_note(summary)
    for a in (ax, az):
        a.set_xlabel("time t [s]")
        a.set_ylabel("DRMSI W_DR (unit weights)")
        a.grid(alpha=0.3)
    if len(td) and _n(traj):
        # zoom: the last (up to) 3 complete steps, or the last 3 s
        z0 = float(sw[-4]) if len(sw) >= 4 else (float(sw[0]) if len(sw) >= 2 else max(td[0], td[-1] - 3.0))
        t_last = max(float(td[-1]), float(np.asarray(traj["t"])[-1]))
        z1 = t_last
        for a, (ta, tb) in ((ax, (td[0], t_last)), (az, (z0, z1))):
            _shade_states(a, traj, ta, tb)
            m = (td >= ta) & (td <= tb)
            a.plot(td[m], d[m], "-", color="k", lw=1.0, marker="." if m.sum() < 400 else None, ms=3,
                   label="DRMSI")
            s = sw[(sw >= ta) & (sw <= tb)]
            if len(s):
                a.vlines(s, 0, 1, transform=a.get_xaxis_transform(), colors="0.3", linestyles="--", lw=0.8,
                         label="support swap")
            if summary.get("fell") and summary.get("fall"):
                a.axvline(float(summary["fall"]["t"]), color="crimson", lw=1.2, label="fall")
            a.set_xlim(ta, tb if tb > ta else ta + 0.1)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9, title="state, events",
                  title_fontsize=7)
        ax.set_title(f"DRMSI over the run ({_mean_words(d)}; sampled every {np.median(np.diff(td)) if len(td) > 1 else 0:.3f} s); "
                     f"background = contact state", fontsize=10)
        az.set_title(f"zoom: t = {z0:.2f}-{z1:.2f} s (the last steps)", fontsize=10)
        if fn:
            _note(ax, fn, "top")
    else:
        why = "no DRMSI samples (empty drmsi arrays)" if _n(traj) else "empty trajectory"
        for a in (ax, az):
            _note(a, why + (f"\n{fn}" if fn else ""))
    fig.suptitle(f"DRMSI (eq. 24, head position as the prior task) against time (paper Fig. 15); "
                 f"{_title_run(summary)}", fontsize=11)
    _save(fig, path, written, dpi)


def step_phase_curves(traj: dict, summary: dict, grid: int = 101):
    """DRMSI per complete step against the step phase (0 at a swap, 1 at the next): (phase grid,
    list of (phase, drmsi) per step, array (steps x grid) of the curves interpolated on the grid)."""
    td, d = _drmsi(traj)
    sw = swap_times(traj, summary)
    ph = np.linspace(0.0, 1.0, grid)
    curves, on_grid = [], []
    for a, b in zip(sw[:-1], sw[1:]):
        m = (td >= a) & (td < b)
        if m.sum() < 2 or b <= a:
            continue
        p = (td[m] - a) / (b - a)
        curves.append((p, d[m]))
        on_grid.append(np.interp(ph, p, d[m], left=np.nan, right=np.nan))
    return ph, curves, (np.array(on_grid) if on_grid else np.zeros((0, grid)))


def fig_drmsi_step(path: Path, traj: dict, summary: dict, written: list, dpi: int = 120) -> None:
    fig, ax = plt.subplots(figsize=(9, 5), layout="constrained")
    ax.set_xlabel("step phase (0 = support swap, 1 = next swap)")
    ax.set_ylabel("DRMSI W_DR (unit weights)")
    ax.grid(alpha=0.3)
    ph, curves, G = step_phase_curves(traj, summary)
    fn = fall_note(summary)
    if curves:
        cmap = plt.get_cmap("viridis")
        for k, (p, v) in enumerate(curves):
            ax.plot(p, v, "-", color=cmap(k / max(len(curves) - 1, 1)), lw=0.7, alpha=0.6)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mu = np.nanmean(G, axis=0)
            sd = np.nanstd(G, axis=0)
        ax.fill_between(ph, mu - sd, mu + sd, color="tab:red", alpha=0.2, label="mean +- 1 s.d. over steps")
        ax.plot(ph, mu, "-", color="tab:red", lw=2.0,
                label=f"mean over {len(curves)} complete step{'s' if len(curves) != 1 else ''}")
        if len(curves) > 1:
            sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(1, len(curves)))
            fig.colorbar(sm, ax=ax, label="complete step (1 = from the 1st swap to the 2nd)")
        ax.legend(fontsize=8)
        ax.set_xlim(0, 1)
        if fn:
            _note(ax, fn, "top")
    else:
        td, _ = _drmsi(traj)
        why = ("no complete step (fewer than two support swaps)" if len(td) else "no DRMSI samples")
        _note(ax, why + (f"\n{fn}" if fn else ""))
        ax.set_xlim(0, 1)
    ax.set_title(f"DRMSI over one step, every complete step overlaid (paper Fig. 16)\n{_title_run(summary)}",
                 fontsize=10)
    _save(fig, path, written, dpi)


# -- animation --------------------------------------------------------------------------------------
def _anim_rows(t: np.ndarray, dt: float, frames: int) -> np.ndarray:
    if not len(t):
        return np.zeros(0, int)
    t_end = t[-1]
    t_start = max(t[0], t_end - dt * (frames - 1))
    want = np.arange(t_start, t_end + 1e-9, dt)[-frames:]
    k = np.unique(np.clip(np.searchsorted(t, want - 1e-9), 0, len(t) - 1))
    if k[-1] != len(t) - 1:
        k = np.append(k[1:] if len(k) >= frames else k, len(t) - 1)
    return k


def _progress(total: int, desc: str, enabled: bool):
    try:
        from tqdm import tqdm
        return tqdm(total=total, desc=desc, unit="frame", disable=not enabled, file=sys.stderr, leave=False,
                    mininterval=0.3, dynamic_ncols=True)
    except Exception:  # tqdm missing
        class _Null:
            def update(self, n=1): pass
            def close(self): pass
        return _Null()


def _build_animation(traj: dict, summary: dict, rows: np.ndarray, progress: bool, dpi: int):
    """(figure, update(k) -> moving artists, geometries) of the stick-figure animation over ``rows``."""
    bar = _progress(len(rows), "walk animation: DRMEs", progress)
    geos = []
    for i in rows:
        geos.append(frame_geometry(traj, int(i), ANIM_POINTS))
        bar.update(1)
    bar.close()
    s_max = _s_max(geos, ANIM_POINTS)
    xs = np.concatenate([[p[0] for p in g["P"].values()] for g in geos])
    ys = np.concatenate([[p[1] for p in g["P"].values()] for g in geos])
    xlo, xhi = float(np.nanmin(xs)) - 0.25, float(np.nanmax(xs)) + 0.25
    ylo, yhi = min(float(np.nanmin(ys)) - 0.2, -0.45), max(float(np.nanmax(ys)) + 0.2, 0.45)
    wx, wy = xhi - xlo, yhi - ylo
    height = 5.2
    scale = (height - 1.3) / 2.05  # [in/m]: z from -0.1 to 1.95 m fills the axes' height
    width = scale * (wx + wy) + 1.8
    if width > 14.0:  # a long walk: shrink everything
        height, width = height * 14.0 / width, 14.0
    fig, (a_s, a_f) = plt.subplots(1, 2, figsize=(max(width, 6.0), height), dpi=dpi,
                                   gridspec_kw={"width_ratios": [wx, wy]}, layout="constrained")
    for ax, (lo, hi), xl, title in ((a_s, (xlo, xhi), "x [m]", "side view (x-z)"),
                                    (a_f, (ylo, yhi), "y [m]", "front view (y-z)")):
        ax.set_xlim(lo, hi)
        ax.set_ylim(-0.1, 1.95)
        ax.set_aspect("equal")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.grid(alpha=0.2)
        ax.set_xlabel(xl)
        ax.set_ylabel("z [m]")
        ax.set_title(title, fontsize=9)
    segs = list(drawing.SEGMENTS)
    views = ((a_s, 0, 2), (a_f, 1, 2))
    art = {}  # view axis -> its moving artists
    for ax, _, _ in views:
        art[id(ax)] = {
            "segs": [ax.plot([], [], "-", color="0.25", lw=2.0, solid_capstyle="round")[0] for _ in segs],
            "head": ax.plot([], [], "s", color="tab:green", ms=5)[0],
            "fills": [ax.fill([0], [0], color="0.5", alpha=0.25, lw=0)[0] for _ in ANIM_POINTS],
            "rims": [ax.plot([], [], lw=0.9)[0] for _ in ANIM_POINTS],
        }
    trail = a_s.plot([], [], "-", color="tab:purple", lw=0.8, alpha=0.7, label="neck path")[0]
    a_s.plot([], [], "s", color="tab:green", ms=5, label="head (prior task)")
    a_s.legend(loc="upper left", fontsize=7)
    info = a_s.text(0.99, 0.98, "", transform=a_s.transAxes, ha="right", va="top", fontsize=8, family="monospace",
                    bbox=dict(boxstyle="round", fc="white", ec="0.6", alpha=0.85))
    fn = fall_note(summary)
    fig.suptitle(f"{_title_run(summary)}\nDRMEs at {', '.join(ANIM_POINTS)}\n(drawn size ~ s1^(1/3); red segment, "
                 f"orange ellipse, blue ellipsoid)" + (f"\n{fn}" if fn else ""), fontsize=8)
    neck_t = np.asarray(traj["t"], dtype=float)
    neck = np.asarray(traj["neck"], dtype=float)
    t_first = float(neck_t[rows[0]])
    moving = [trail, info] + [a for v in art.values() for a in v["segs"] + [v["head"]] + v["fills"] + v["rims"]]

    def update(k):
        g = geos[k]
        P = g["P"]
        for ax, i, j in views:
            A = art[id(ax)]
            for ln, (a, b) in zip(A["segs"], segs):
                if a in P and b in P:
                    ln.set_data([P[a][i], P[b][i]], [P[a][j], P[b][j]])
                else:
                    ln.set_data([], [])
            A["head"].set_data([P["head"][i]], [P["head"][j]])
            for f, rim, p in zip(A["fills"], A["rims"], ANIM_POINTS):
                e = g["ell"].get(p)
                if e is None:
                    f.set_xy(np.full((1, 2), np.nan))
                    rim.set_data([], [])
                    continue
                pts = drawing.projected_ellipse(e["A"], i, j, drawing.draw_scale(e["s1"], s_max), n=48) + e["c"][[i, j]]
                c = drawing.RANK_COLOR[min(e["rank"], 3)]
                f.set_xy(pts)
                f.set_color(c)
                rim.set_data(pts[:, 0], pts[:, 1])
                rim.set_color(c)
        m = (neck_t >= t_first) & (neck_t <= g["t"])
        trail.set_data(neck[m, 0], neck[m, 2])
        st = g["state"]
        d = "n/a" if g["error"] else f"{g['drmsi']:.4g}"
        info.set_text(f"t = {g['t']:7.3f} s\n{st:>14s}\n{SIDE_NAME[g['side']]} support\nDRMSI {d}")
        return moving

    return fig, update, moving, geos


def render_frames(fig, update, moving, n: int, progress: bool = False) -> list:
    """PIL images of frames 0..n-1: the static part (axes, grid, labels) is drawn once and the
    moving artists blitted on it for every frame (several times faster than a full redraw)."""
    from PIL import Image

    for a in moving:
        a.set_visible(False)
    fig.canvas.draw()  # also fixes the constrained layout
    fig.set_layout_engine("none")
    canvas = fig.canvas
    bg = canvas.copy_from_bbox(fig.bbox)
    for a in moving:
        a.set_visible(True)
    bar = _progress(n, "walk animation: frames", progress)
    frames = []
    try:
        for k in range(n):
            update(k)
            canvas.restore_region(bg)
            for a in moving:
                a.axes.draw_artist(a)
            w, h = canvas.get_width_height(physical=True)
            img = Image.frombuffer("RGBA", (w, h), bytes(canvas.buffer_rgba()), "raw", "RGBA", 0, 1)
            frames.append(img.convert("RGB"))
            bar.update(1)
    finally:
        bar.close()
    return frames


def _png_base64(img) -> str:
    import base64
    import io

    b = io.BytesIO()
    # an adaptive 256-colour palette: the frames are line drawings on white (a third of RGB's bytes)
    img.quantize(colors=256, method=2).save(b, format="PNG", optimize=False)
    return base64.b64encode(b.getvalue()).decode("ascii")


def write_animation(out_dir: Path, traj: dict, summary: dict, progress: bool = False, frames: int = 150,
                    dt: float = 0.03, gif: bool = False, dpi: int = 80) -> list[Path]:
    """walk.html (and walk.gif if ``gif``): the last ``frames * dt`` seconds of the run, one frame
    every ``dt`` seconds. The page is self-contained: frames embedded as base64 PNG data, a small
    inline player (play/pause, step, slider, speed, loop); nothing is fetched from the network."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = np.asarray(traj.get("t", []), dtype=float)
    rows = _anim_rows(t, dt, max(int(frames), 1))
    fn = fall_note(summary)
    title = f"Walking humanoid with DRMEs: {_title_run(summary)}"
    if not len(rows):
        body = "<p><b>empty trajectory: nothing to animate.</b></p>" + (f"<p>{fn}</p>" if fn else "")
        output.write_text(out_dir / "walk.html", _html_page(title, body, [], 100.0))
        return [out_dir / "walk.html"]
    fig, update, moving, geos = _build_animation(traj, summary, rows, progress, dpi)
    try:
        imgs = render_frames(fig, update, moving, len(rows), progress)
    finally:
        plt.close(fig)
    data = [_png_base64(im) for im in imgs]
    size_mb = sum(len(d) for d in data) / 1e6
    if size_mb > HTML_LIMIT_MB:  # keep the page small: drop every other frame until it fits
        step = int(np.ceil(size_mb / HTML_LIMIT_MB))
        data, imgs, rows = data[::step], imgs[::step], rows[::step]
    span = float(t[rows[-1]] - t[rows[0]])
    interval_ms = 1000.0 * (span / (len(rows) - 1) if len(rows) > 1 else dt)
    n_err = sum(1 for g in geos if g["error"])
    body = (f"<p>{_run_facts(summary, traj)}</p>\n"
            f"<p>t = {t[rows[0]]:.3f}-{t[rows[-1]]:.3f} s, {len(rows)} frames, one every "
            f"{interval_ms / 1000:.3f} s (played in real time at speed 1). Side view (x-z) and front view (y-z), "
            f"true world coordinates. DRMEs of {', '.join(ANIM_POINTS)} with the head position as the prior "
            f"task: exact shapes, drawn size {drawing.DRAW_MAX} m x (s1 / s_max)^(1/3); red = segment (rank 1), "
            f"orange = ellipse (rank 2), blue = ellipsoid (rank 3).</p>"
            + (f"<p><b>{fn}</b></p>" if fn else "")
            + (f"<p>DRM not evaluable at {n_err} frames (stick figure only).</p>" if n_err else ""))
    written = [output.write_text(out_dir / "walk.html", _html_page(title, body, data, interval_ms))]
    if gif:
        gpath = out_dir / "walk.gif"

        def save(fh):
            imgs[0].save(fh, format="GIF", save_all=True, append_images=imgs[1:], duration=int(interval_ms), loop=0)
        written.append(output.atomic_write(gpath, save))
    return written


_PLAYER = """
<div id="player">
<img id="frame" alt="animation frame" style="max-width:100%%; border:1px solid #ccc">
<div style="margin-top:0.5em">
<button id="play">pause</button> <button id="prev">&lt;</button> <button id="next">&gt;</button>
<input id="slider" type="range" min="0" max="%(last)d" value="0" style="width:50%%">
<span id="label"></span>
speed <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option></select>
<label><input id="loop" type="checkbox" checked> loop</label>
</div></div>
<script>
(function () {
  var frames = [%(frames)s];
  var interval = %(interval).3f, k = 0, playing = frames.length > 1, timer = null;
  var img = document.getElementById("frame"), slider = document.getElementById("slider");
  var label = document.getElementById("label"), play = document.getElementById("play");
  var speed = document.getElementById("speed"), loop = document.getElementById("loop");
  function show(i) {
    if (!frames.length) return;
    k = (i + frames.length) %% frames.length;
    img.src = "data:image/png;base64," + frames[k];
    slider.value = k; label.textContent = "frame " + (k + 1) + " / " + frames.length;
  }
  function tick() {
    if (k + 1 >= frames.length && !loop.checked) { setPlaying(false); return; }
    show(k + 1); timer = setTimeout(tick, interval / parseFloat(speed.value));
  }
  function setPlaying(p) {
    playing = p; play.textContent = p ? "pause" : "play";
    clearTimeout(timer); if (p) timer = setTimeout(tick, interval / parseFloat(speed.value));
  }
  play.onclick = function () { setPlaying(!playing); };
  document.getElementById("prev").onclick = function () { setPlaying(false); show(k - 1); };
  document.getElementById("next").onclick = function () { setPlaying(false); show(k + 1); };
  slider.oninput = function () { setPlaying(false); show(parseInt(slider.value, 10)); };
  show(0); setPlaying(playing);
})();
</script>
"""


def _run_facts(summary: dict, traj: dict) -> str:
    """One line of the run's numbers for the page: steps, stride, speed, mean DRMSI."""
    fmt = lambda v, f, u: "n/a" if v is None else f"{v:{f}} {u}".strip()  # noqa: E731
    td, d = _drmsi(traj)
    mean, k, n = drmsi_mean(d)
    return (f"steps walked: {int(summary.get('steps') or 0)}; stride {fmt(summary.get('stride_m'), '.3f', 'm')}; "
            f"speed {fmt(summary.get('speed_kmh'), '.2f', 'km/h')}; mean DRMSI over the run "
            f"{fmt(mean, '.4g', '')} (over the {k} defined samples of {n}; undefined with the support on the "
            f"heel alone or in the air); limit cycle from step "
            f"{fmt(summary.get('limit_cycle_step'), '', '')}")


def _html_page(title: str, body: str, frames: list, interval_ms: float) -> str:
    """A self-contained page: the text, and the player if there are frames (base64 PNG strings)."""
    import html

    player = ""
    if frames:
        player = _PLAYER % {"last": len(frames) - 1, "interval": interval_ms,
                            "frames": ",\n".join(f'"{d}"' for d in frames)}
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n"
            "<style>body { font-family: sans-serif; margin: 1em 2em; max-width: 80em; }</style>\n"
            f"</head>\n<body>\n<h2>{html.escape(title)}</h2>\n{body}\n{player}\n</body>\n</html>\n")


# -- entry points -----------------------------------------------------------------------------------
def write_figures(out_dir: Path, traj: dict, summary: dict, progress: bool = False, *, anim_frames: int = 150,
                  anim_dt: float = 0.03, film_frames: int = 10, gif: bool = False, dpi: int = 120,
                  anim_dpi: int = 80) -> list[Path]:
    """Draw Figs. 11-16 and the animation of one walking run (see the module docstring) into
    ``out_dir``; return the written paths. ``traj``/``summary``: bindings.humanoid.gait.run()'s
    "trajectory" and "summary" (or trajectory.npz / summary.json loaded back)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    traj = dict(traj)
    written: list[Path] = []
    fig_states(out_dir / "fig11_states.png", traj, summary, written, dpi)
    fig_neck_3d(out_dir / "fig12_neck_3d.png", traj, summary, written, dpi)
    fig_neck_planes(out_dir / "fig13_neck_planes.png", traj, summary, written, dpi)
    fig_filmstrip(out_dir / "fig14_filmstrip.png", traj, summary, written, frames=film_frames, dpi=dpi)
    fig_drmsi(out_dir / "fig15_drmsi.png", traj, summary, written, dpi)
    fig_drmsi_step(out_dir / "fig16_drmsi_step.png", traj, summary, written, dpi)
    fig_locked_moments(out_dir / "fig17_locked_moments.png", traj, summary, written, dpi)
    written += write_animation(out_dir, traj, summary, progress=progress, frames=anim_frames, dt=anim_dt, gif=gif,
                               dpi=anim_dpi)
    return written


def fig_locked_moments(path: Path, traj: dict, summary: dict, written: list, dpi: int = 120) -> None:
    """The roll and yaw moments the locked root coordinates supply (bindings.humanoid.balance):
    per step, the largest |moment| and the sole's capacity at that instant; and over the last
    complete steps against time, with the capacity."""
    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5), layout="constrained")
    rep = summary.get("locked_moments") or {}
    steps = rep.get("steps") or []
    m = np.asarray(traj.get("lock_moment", np.zeros((0, 2))), dtype=float).reshape(-1, 2)
    cap = np.asarray(traj.get("lock_capacity", np.zeros((0, 2))), dtype=float).reshape(-1, 2)
    t = np.asarray(traj.get("t", []), dtype=float)
    fn = fall_note(summary)
    for j, name in enumerate(("roll (about x)", "yaw (about z)")):
        key = ("roll", "yaw")[j]
        a, b = axes[j]
        a.set_xlabel("step")
        a.set_ylabel(f"locked {name} moment [N m]")
        b.set_xlabel("time t [s]")
        b.set_ylabel(f"locked {name} moment [N m]")
        for ax in (a, b):
            ax.grid(alpha=0.3)
        if steps and len(m) == len(t) and len(t):
            k = [s["step"] for s in steps]
            a.plot(k, [s[f"{key}_max_Nm"] for s in steps], ".-", color="k", lw=0.8, ms=3,
                   label="largest |moment| in the step")
            a.plot(k, [s[f"{key}_capacity_at_max_Nm"] for s in steps], ".-", color="tab:green", lw=0.8, ms=3,
                   label="what the sole could supply then")
            st = (rep.get("stats") or {}).get(key) or {}
            a.set_title(f"{name}: median |M| {st.get('median_Nm', float('nan')):.3g}, 95th pct "
                        f"{st.get('p95_Nm', float('nan')):.3g}, max {st.get('max_Nm', float('nan')):.3g} N m; "
                        f"{100 * st.get('over_capacity_fraction', 0.0):.0f} % of the time above capacity", fontsize=9)
            a.legend(fontsize=8)
            sw = swap_times(traj, summary)
            t0 = float(sw[-4]) if len(sw) >= 4 else float(t[0])
            sel = t >= t0
            b.plot(t[sel], m[sel, j], "-", color="k", lw=0.8, label="locked moment (true world)")
            b.plot(t[sel], cap[sel, j], "-", color="tab:green", lw=0.8, label="+- sole capacity")
            b.plot(t[sel], -cap[sel, j], "-", color="tab:green", lw=0.8)
            s_ = sw[(sw >= t0)]
            if len(s_):
                b.vlines(s_, 0, 1, transform=b.get_xaxis_transform(), colors="0.3", linestyles="--", lw=0.8,
                         label="support swap")
            b.set_title("the last steps", fontsize=9)
            b.legend(fontsize=8)
        else:
            for ax in (a, b):
                _note(ax, "no locked moments recorded" + (f"\n{fn}" if fn else ""))
    w, L = rep.get("sole_width_m"), rep.get("sole_length_m")
    fig.suptitle("What the locked roll and yaw of the support root supply, against a sole "
                 + (f"{w:g} m wide, {L:g} m long" if w else "") + " (roll: N w / 2; yaw: mu N rho, an upper bound); "
                 f"{_title_run(summary)}", fontsize=10)
    _save(fig, path, written, dpi)


def _gain_label(key: str, summary: dict) -> str:
    kp = summary.get("kp")
    g = f"{kp[2]:g}" if kp else str(key)
    return f"K_z = {g}"


def _grid_legend(*axes) -> None:
    """a light grid on every axis, and a legend where something was labelled"""
    for a in axes:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8)


def write_comparison(out_dir: Path, runs: dict, dpi: int = 120) -> list[Path]:
    """drmsi_gains.png and neck_gains.png for several lifting gains: ``runs`` maps a label (e.g.
    "1100") to (traj, summary). Runs are drawn in decreasing gain order."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def order(k):
        try:
            return -float(k)
        except ValueError:
            return 0.0

    keys = sorted(runs, key=order)
    colors = {k: plt.get_cmap("plasma")(0.1 + 0.75 * n / max(len(keys) - 1, 1)) for n, k in enumerate(keys)}

    # DRMSI
    fig, (ax, ap) = plt.subplots(1, 2, figsize=(13, 5), layout="constrained", gridspec_kw={"width_ratios": [1.6, 1]})
    notes_t, notes_step = [], []
    for k in keys:
        traj, summary = runs[k]
        td, d = _drmsi(traj)
        lab = _gain_label(k, summary)
        fn = fall_note(summary)
        if len(td):
            ax.plot(td, d, "-", color=colors[k], lw=1.0, label=f"{lab} ({_mean_words(d)})")
            if summary.get("fell") and summary.get("fall"):
                tf = float(summary["fall"]["t"])
                ax.plot([td[-1]], [d[-1]], "x", color=colors[k], ms=9, mew=2)
                ax.annotate(f"fall {tf:.2f} s", (td[-1], d[-1]), fontsize=7, color=colors[k],
                            textcoords="offset points", xytext=(4, 4))
        else:
            notes_t.append(f"{lab}: no DRMSI samples" + (f"\n({fn})" if fn else ""))
        ph, curves, G = step_phase_curves(traj, summary)
        if len(G):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                mu, sd = np.nanmean(G, axis=0), np.nanstd(G, axis=0)
            ap.fill_between(ph, mu - sd, mu + sd, color=colors[k], alpha=0.2)
            ap.plot(ph, mu, "-", color=colors[k], lw=1.8, label=f"{lab} ({len(curves)} steps)")
        else:
            notes_step.append(f"{lab}: no complete step" + (f"\n({fn})" if fn else ""))
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("DRMSI W_DR (unit weights)")
    ax.set_title("DRMSI against time (paper Fig. 15); x = fall", fontsize=10)
    ap.set_xlabel("step phase (0 = support swap, 1 = next swap)")
    ap.set_ylabel("DRMSI W_DR (unit weights)")
    ap.set_title("DRMSI over one step: mean +- 1 s.d. over complete steps (paper Fig. 16)", fontsize=10)
    ap.set_xlim(0, 1)
    _grid_legend(ax, ap)
    if not keys:
        notes_t.append("no runs given")
    _note(ax, "\n".join(notes_t), "top")
    _note(ap, "\n".join(notes_step), "center")
    fig.suptitle("DRMSI for several lifting gains K_p = diag(20, 290, K_z): a lower gain, a more crouched walk",
                 fontsize=11)
    _save(fig, out_dir / "drmsi_gains.png", written, dpi)

    # neck height
    fig, (az, ax2) = plt.subplots(1, 2, figsize=(13, 5), layout="constrained")
    notes = []
    for k in keys:
        traj, summary = runs[k]
        lab = _gain_label(k, summary)
        if not _n(traj):
            notes.append(f"{lab}: empty trajectory")
            continue
        t = np.asarray(traj["t"], dtype=float)
        neck = np.asarray(traj["neck"], dtype=float)
        fn = fall_note(summary)
        upright = t <= float(summary["fall"]["t"]) - 0.5 if fn else np.ones(len(t), bool)
        mz = f"mean z {np.mean(neck[upright, 2]):.3f} m" + (" until 0.5 s before the fall" if fn else "") \
            if np.any(upright) else "fell within 0.5 s"
        az.plot(t, neck[:, 2], "-", color=colors[k], lw=1.0, label=f"{lab} ({mz})")
        ax2.plot(neck[:, 0], neck[:, 2], "-", color=colors[k], lw=1.0, label=lab)
        if fn:
            az.plot([t[-1]], [neck[-1, 2]], "x", color=colors[k], ms=9, mew=2)
            ax2.plot([neck[-1, 0]], [neck[-1, 2]], "x", color=colors[k], ms=9, mew=2)
            notes.append(f"{lab}: {fn}")
    az.set_xlabel("time t [s]")
    az.set_ylabel("neck height z [m]")
    az.set_title("neck height against time; x = fall", fontsize=10)
    ax2.set_xlabel("neck x [m] (forward)")
    ax2.set_ylabel("neck height z [m]")
    ax2.set_title("neck path in the x-z plane (side view)", fontsize=10)
    _grid_legend(az, ax2)
    if not keys:
        notes.append("no runs given")
    _note(ax2, "\n".join(notes), "bottom")
    fig.suptitle("Neck trajectory for several lifting gains K_p = diag(20, 290, K_z)", fontsize=11)
    _save(fig, out_dir / "neck_gains.png", written, dpi)
    fig_filmstrip_gains(out_dir / "fig14_gains.png", {k: runs[k] for k in keys}, written, dpi=dpi)
    fig_drmsi_links(out_dir / "drmsi_links.png", {k: runs[k] for k in keys}, written, dpi=dpi)
    return written


def fig_drmsi_links(path: Path, runs: dict, written: list, dpi: int = 120) -> None:
    """drmsi_links.png: each link's share of the unit DRMSI (gait.drmsi_by_link) over the run and
    over the last complete step, one bar per gain, on a log scale (two links carry almost all)."""
    fig, axes = plt.subplots(2, 1, figsize=(12, 7.5), layout="constrained", sharex=True)
    keys = list(runs)
    width = 0.8 / max(len(keys), 1)
    cmap = plt.get_cmap("plasma")
    names = None
    for n, k in enumerate(keys):
        traj, summary = runs[k]
        b = summary.get("drmsi_by_link") or {}
        names = names or b.get("links")
        for ax, key in zip(axes, ("share_run", "share_last_step")):
            sh = b.get(key)
            if not sh:
                continue
            x = np.arange(len(sh)) + (n - (len(keys) - 1) / 2) * width
            ax.bar(x, [max(100 * v, 1e-6) for v in sh.values()], width, color=cmap(0.1 + 0.75 * n / max(len(keys) - 1, 1)),
                   label=_gain_label(k, summary))
    for ax, title in zip(axes, ("over the run", "over the last complete step")):
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 150)
        ax.set_ylabel("share of the DRMSI [%]")
        ax.set_title(f"each link's share of the unit-weight DRMSI, {title}", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        else:
            _note(ax, "no DRMSI samples")
    if names:
        axes[1].set_xticks(range(len(names)))
        axes[1].set_xticklabels([f"{j} {v}" for j, v in names.items()], rotation=40, ha="right", fontsize=8)
    fig.suptitle("DRMSI by link (eq. 24, head position as the prior task; links by the paper's numbers)", fontsize=11)
    _save(fig, path, written, dpi)


def fig_filmstrip_gains(path: Path, runs: dict, written: list, frames: int = 6, dpi: int = 120) -> None:
    """Paper Fig. 14 (a)-(c): for each gain (a row, in the order given), stick figures with their
    DRMEs at ``frames`` instants over its last complete step, side view, on one drawing scale."""
    keys = list(runs)
    rows_geo = []
    for k in keys:
        traj, summary = runs[k]
        t = np.asarray(traj.get("t", []), dtype=float)
        t0, t1, complete, label = select_step(traj, summary)
        rows = _frame_rows(t, t0, t1, frames) if len(t) else np.zeros(0, int)
        rows_geo.append(([frame_geometry(traj, int(i)) for i in rows], summary, label, complete))
    s_max = _s_max([g for geos, *_ in rows_geo for g in geos])
    ncol = max([len(g) for g, *_ in rows_geo] + [1])
    fig, axes = plt.subplots(max(len(keys), 1), ncol, figsize=(max(1.9 * ncol + 0.8, 6.0), max(3.1 * len(keys) + 0.8, 4.5)),
                             squeeze=False, sharey=True)
    if not keys:
        _note(axes[0][0], "no runs given")
    for r, (geos, summary, label, complete) in enumerate(rows_geo):
        letter = "abcdefghij"[r] if r < 10 else str(r)
        for c in range(ncol):
            ax = axes[r][c]
            if c >= len(geos):
                ax.axis("off")
                continue
            g = geos[c]
            X = np.array(list(g["P"].values()))
            cx = 0.5 * (np.nanmin(X[:, 0]) + np.nanmax(X[:, 0]))
            ax.axhline(0.0, color="0.5", lw=0.8)
            draw_figure(ax, g, 0, 2, s_max, lw=1.3)
            ax.set_xlim(cx - 0.55, cx + 0.55)
            ax.set_ylim(-0.1, 1.9)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
            ax.set_title(f"t = {g['t']:.2f} s, {g['state']}", fontsize=7.5)
            if c == 0:
                ax.set_ylabel(f"({letter}) {_gain_label(keys[r], summary)}\nz [m]", fontsize=9)
        if not geos:
            _note(axes[r][0], "no trajectory")
        elif not complete:
            _note(axes[r][0], "no complete step: instants over the whole run", "top")
    fig.suptitle("Walking with DRMEs for the lifting gains (paper Fig. 14 (a)-(c)): the last complete step of each "
                 f"run, side view;\nexact shapes, drawn size {drawing.DRAW_MAX} m x (s1 / {s_max:.3g})^(1/3), one scale for "
                 "all; red = segment, orange = ellipse, blue = ellipsoid", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    _save(fig, path, written, dpi)


def save_trajectory(fh, arrays: dict) -> None:
    """An .npz that np.load reads as it reads np.savez_compressed's, every array bit for bit, but
    smaller: members LZMA-compressed (zipfile's ZIP_LZMA, which np.load's zipfile reads) and arrays
    of two or more axes stored in Fortran order (np.load restores the layout), which puts each
    coordinate's time series together. A fixed member date keeps reruns byte-identical."""
    import io
    import zipfile

    with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_LZMA, allowZip64=True) as z:
        for name, a in arrays.items():
            a = np.asanyarray(a)
            b = io.BytesIO()
            np.lib.format.write_array(b, np.asfortranarray(a) if a.ndim >= 2 else a, allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_LZMA
            z.writestr(info, b.getvalue())


WALK_LEGACY = ("summary.json", "trajectory.npz")  # what a run wrote before the folder marker


def write_run(out: Path, res: dict, figures: bool = True, progress: bool = False, trajectory: bool = True) -> list:
    """DIR/summary.json, (trajectory=True) DIR/trajectory.npz and (figures=True) the figures and animation below,
    written into a temporary sibling of DIR that replaces DIR when complete (cli.output.staged_folder:
    an interrupted write leaves the old DIR as it was). Returns the paths under DIR."""
    out = Path(out)
    with output.staged_folder(out, "python -m bindings.walk", WALK_LEGACY) as tmp:
        written = [output.write_json(tmp / "summary.json", res["summary"])]
        if trajectory:
            written.append(output.atomic_write(tmp / "trajectory.npz", lambda f: save_trajectory(f, res["trajectory"])))
        if figures:
            written += write_figures(tmp, res["trajectory"], res["summary"], progress=progress)
    return [out / Path(p).relative_to(tmp) for p in written]


def grid_figure(folder: Path, axes: tuple, rows: list) -> list:
    """grid.png: steps walked and distance over the grid (a heatmap over the first two parameters,
    averaged over the others; a line over a single one)."""
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    names = [n for n, _ in axes]
    for ax, key, label in ((axs[0], "steps", "steps walked"), (axs[1], "distance_m", "distance [m]")):
        if len(axes) == 1:
            xs = list(axes[0][1])
            ys = [r[key] for r in rows]
            numeric = not any(isinstance(x, str) for x in xs)
            ax.plot(xs if numeric else range(len(xs)), ys, "o-")
            if not numeric:
                ax.set_xticks(range(len(xs)), xs)
            ax.set_xlabel(names[0])
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        else:
            (n0, v0), (n1, v1) = axes[0], axes[1]
            acc = np.zeros((len(v0), len(v1)))
            cnt = np.zeros_like(acc)
            i0 = {str(v): i for i, v in enumerate(v0)}
            i1 = {str(v): i for i, v in enumerate(v1)}
            for r in rows:
                i, j = i0[str(r[n0])], i1[str(r[n1])]
                acc[i, j] += r[key] or 0.0
                cnt[i, j] += 1
            im = ax.imshow((acc / np.maximum(cnt, 1)).T, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(v0)), [f"{v:g}" if not isinstance(v, str) else v for v in v0], rotation=90)
            ax.set_yticks(range(len(v1)), [f"{v:g}" if not isinstance(v, str) else v for v in v1])
            ax.set_xlabel(n0)
            ax.set_ylabel(n1)
            fig.colorbar(im, ax=ax, shrink=0.85)
            extra = f" (mean over {', '.join(names[2:])})" if len(names) > 2 else ""
            ax.set_title(label + extra, fontsize=10)
    fig.suptitle(f"walking grid: {len(rows)} cells", fontsize=10)
    output.save_figure(fig, folder / "grid.png")
    plt.close(fig)
    return ["grid.png"]


def load_run(run_dir: Path) -> tuple[dict, dict]:
    """(traj, summary) from a directory written by ``python -m bindings.walk --out DIR``."""
    import json
    run_dir = Path(run_dir)
    traj = dict(np.load(run_dir / "trajectory.npz"))
    summary = json.loads((run_dir / "summary.json").read_text())
    return traj, summary


def main(argv=None) -> int:
    """python -m bindings.figures.walk RUN_DIR [OUT_DIR]: the figures of a saved run."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m bindings.figures.walk", description=main.__doc__)
    ap.add_argument("run_dir", type=Path, help="a directory with trajectory.npz and summary.json")
    ap.add_argument("out_dir", type=Path, nargs="?", default=None, help="default: RUN_DIR/figures")
    ap.add_argument("--frames", type=int, default=150, help="animation frames (default 150)")
    ap.add_argument("--gif", action="store_true", help="also write walk.gif")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    missing = [f for f in ("trajectory.npz", "summary.json") if not (a.run_dir / f).is_file()]
    if missing:
        ap.error(f"run_dir: {a.run_dir} has no {' and no '.join(missing)} (write one with "
                 "python -m bindings.walk --out RUN_DIR)")
    try:
        traj, summary = load_run(a.run_dir)
    except (OSError, ValueError, KeyError) as e:
        ap.error(f"run_dir: {a.run_dir} cannot be read as a walk: {e}")
    t0 = time.perf_counter()
    paths = write_figures(a.out_dir or a.run_dir / "figures", traj, summary, progress=not a.no_progress,
                          anim_frames=a.frames, gif=a.gif)
    print(f"wrote {len(paths)} files in {time.perf_counter() - t0:.1f} s:")
    for p in paths:
        print(f"  {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
