"""The paper's walking humanoid (Sections IV-V), simulated by runtime/walker.c.

    python -m bindings.walk --gain 1100 --steps 200 --out DIR

runs the hybrid C loop (3 ms zero-order-hold control periods) until ``--steps`` support swaps, a
fall, or ``--max-time``; prints stride, speed, steps walked and the fall (time and state) if any;
writes DIR/summary.json and DIR/trajectory.npz. docs/walker.md explains the model and choices.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Optional

import numpy as np

from ._drm import ffi, lib
from .api import DrmError, _check

NV = 21
NAMES = ["tx", "ty", "tz"] + [f"q{i}" for i in range(1, 19)]
IDX = {n: i for i, n in enumerate(NAMES)}
MODES = {0: "FLAT", 1: "TOE", 2: "SLIP_FLAT", 3: "SLIP_TOE"}
EVENTS = {
    1: "toe_off", 2: "heel_down", 3: "slip", 4: "stick", 5: "heel_strike", 6: "swap", 7: "heel_lift",
    8: "liftoff", 9: "collapse", 10: "failure", 11: "ds_unload",
}
MODEL = "humanoid_r_ext"


def default_params() -> dict:
    p = ffi.new("drm_walker_params *")
    lib.drm_walker_default_params(p)
    return {
        "kp": list(p.kp), "amp_f5": p.amp_f5, "amp_w11": p.amp_w11, "period": p.period, "mu": p.mu,
        "dt_control": p.dt_control, "substeps": p.substeps, "integrator": p.integrator, "v_d": p.v_d, "head_x0": p.head_x0,
        "head_z": p.head_z, "head_y": p.head_y, "head_min_z": p.head_min_z, "baumgarte": p.baumgarte,
        "t_event_tol": p.t_event_tol, "strike_ahead": p.strike_ahead, "k_toe": p.k_toe, "toe_min": p.toe_min,
        "target_mode": p.target_mode, "target_lead": p.target_lead, "resync_at_swap": p.resync_at_swap,
    }


def initial_posture(crouch: float = 0.15, hip_f: float = -0.3, knee_f: float = 0.5) -> np.ndarray:
    """The start: right foot flat, a shallow crouch with a level pelvis (q2 = -a, q3 = 2a, q4 = a),
    the floating (left) leg behind (hip q5 < 0, knee q6 > 0) with its foot off the ground, trunk,
    arms and head upright, at rest. This is the posture just after toe-off of the rear leg."""
    q = np.zeros(NV)
    q[IDX["q2"]], q[IDX["q3"]], q[IDX["q4"]] = -crouch, 2 * crouch, crouch
    q[IDX["q5"]], q[IDX["q6"]] = hip_f, knee_f
    return q


class Walker:
    """A C walker with its caller-owned buffer (kept alive by this object)."""

    def __init__(self, **params):
        self.model = getattr(lib, f"drm_model_{MODEL}_get")()
        self.params = ffi.new("drm_walker_params *")
        lib.drm_walker_default_params(self.params)
        for k, v in params.items():
            if k == "kp":
                for i in range(3):
                    self.params.kp[i] = float(v[i])
            elif k in ("substeps", "integrator", "target_mode", "resync_at_swap"):
                setattr(self.params, k, int(v))
            else:
                if not hasattr(self.params, k):
                    raise ValueError(f"unknown walker parameter {k!r}")
                setattr(self.params, k, float(v))
        n = lib.drm_walker_size(self.model)
        if n == 0:
            raise DrmError(lib.DRM_ERR_DIM, "drm_walker_size")
        self._buf = ffi.new("char[]", n)
        out = ffi.new("drm_walker **")
        _check(lib.drm_walker_init(self._buf, n, self.model, self.params, out), "drm_walker_init")
        self.w = out[0]
        self._st = ffi.new("drm_walker_state *")
        self.npoints = self.model.npoints
        self.points = [ffi.string(self.model.point_names[i]).decode() for i in range(self.npoints)]

    def reset(self, q, qd=None, mode: int = 0, side: int = 0):
        q = np.ascontiguousarray(q, dtype=np.float64)
        qd = np.zeros(NV) if qd is None else np.ascontiguousarray(qd, dtype=np.float64)
        if q.shape != (NV,) or qd.shape != (NV,):
            raise ValueError("q, qd: expected shape (21,)")
        _check(lib.drm_walker_reset(self.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", qd),
                                    mode, side), "drm_walker_reset")

    def step(self):
        _check(lib.drm_walker_step(self.w), "drm_walker_step")

    def integrate_fixed(self, tau, duration: float, nsteps: int):
        tau = np.ascontiguousarray(tau, dtype=np.float64)
        _check(lib.drm_walker_integrate_fixed(self.w, ffi.from_buffer("double[]", tau), duration, nsteps),
               "drm_walker_integrate_fixed")

    def impact(self, point: str, rows: int = 7):
        _check(lib.drm_walker_impact(self.w, self.points.index(point), rows), "drm_walker_impact")

    def state(self) -> dict:
        _check(lib.drm_walker_get_state(self.w, self._st), "drm_walker_get_state")
        s = self._st
        n = s.n_ev
        return {
            "t": s.t, "t1": s.t1, "q": np.array(list(s.q)), "qd": np.array(list(s.qd)), "mode": s.mode,
            "x_s": s.x_s, "q_swap": np.array(list(s.q_swap)), "qd_swap": np.array(list(s.qd_swap)),
            "side": s.side, "double_support": s.double_support, "steps": s.steps, "fell": bool(s.fell),
            "fall_reason": s.fall_reason, "fall_t": s.fall_t, "fall_mode": s.fall_mode,
            "lambda": np.array(list(getattr(s, "lambda"))),
            "lambda_heel": np.array(list(s.lambda_heel)), "tau": np.array(list(s.tau)), "energy": s.energy,
            "work_tau": s.work_tau, "work_damp": s.work_damp, "work_fric": s.work_fric,
            "impact_loss": s.impact_loss, "swap_snap": s.swap_snap, "ds_unload_count": s.ds_unload_count,
            "events": [(EVENTS.get(s.ev_kind[i], str(s.ev_kind[i])), s.ev_t[i], MODES[s.ev_mode[i]])
                       for i in range(n)],
        }

    def world_points(self) -> dict:
        P = np.zeros((self.npoints, 3))
        _check(lib.drm_walker_points(self.w, ffi.from_buffer("double[]", P)), "drm_walker_points")
        return dict(zip(self.points, P))


def state_name(mode: int, ds: int) -> str:
    return MODES[mode] + ("+HEEL" if ds else "")


# The waist link (link 4) turns about the hip axis, which the stance hip q4, the floating hip q5 and
# the trunk pitch q9 share: q -> q + d * WAIST_MODE turns that link alone and changes nothing else
# (M, h, g, every named point and Jacobian are invariant: tests/test_walker.py checks it), so the
# waist's angle is a cyclic coordinate and drifts freely along a gait.
WAIST_MODE = np.zeros(NV)
WAIST_MODE[[IDX["q4"], IDX["q5"]]] = 1.0
WAIST_MODE[IDX["q9"]] = -1.0


_NOT_WAIST = [i for i in range(NV) if i not in (IDX["q4"], IDX["q5"], IDX["q9"])]


def poincare_section(q, qd) -> np.ndarray:
    """The Poincare section's coordinates of a post-swap state: q and q' without the two
    symmetries of the dynamics, the forward position tx and the waist's angle (q4, q5, q9 replaced
    by q4 + q9 and q5 + q9, which WAIST_MODE leaves unchanged)."""
    def reduce(v):
        v = np.asarray(v, dtype=np.float64)
        return np.concatenate([v[_NOT_WAIST], [v[IDX["q4"]] + v[IDX["q9"]], v[IDX["q5"]] + v[IDX["q9"]]]])
    return np.concatenate([reduce(q)[1:], reduce(qd)])


def _section_gaps(sections: list, period: int) -> np.ndarray:
    """max-norm differences between post-swap sections `period` steps apart (one per pair)"""
    X = np.array(sections)
    return np.max(np.abs(X[period:] - X[:-period]), axis=1)


def poincare_limit_cycle(sections: list[np.ndarray], tol: float, period: int = 1) -> Optional[int]:
    """The first step k from which every later Poincare section (poincare_section of the state
    just after each support swap) stays within tol (max-norm) of the one `period` steps later:
    period 1, a gait whose left and right steps are mirror images; period 2, a gait cycle of a left
    and a right step that differ (in the model world, which mirrors every other step). None if
    never (or fewer than 4 comparisons after it)."""
    if period < 1:
        raise ValueError("period: need >= 1")
    if len(sections) < 4 + period:
        return None
    d = _section_gaps(sections, period)
    for k in range(len(d) - 3):
        if np.all(d[k:] < tol):
            return k + 1
    return None


_DRM_MODELS: dict = {}


def gait_drmsi(Q: np.ndarray, modes: np.ndarray, progress: bool = False,
               weights: str = "unit") -> np.ndarray:
    """DRMSI (eq. 24, head position as the prior task) at walker states Q (N x 21, model-world
    right-support coordinates): the foot-flat model (17 DOF) in FLAT and SLIP_FLAT, the toe model
    (18 DOF) in TOE and SLIP_TOE. Left support is the mirror image of right support and has the
    same measures, so the right-support models serve both. ``weights``: the a_j of
    bindings.sweep.humanoid (``unit``, or ``hundredfold`` = 100^rank_j: the paper's singular values
    scaled by 100), or ``both``: an (N, 2) array, unit then hundredfold, from one evaluation."""
    from .api import Model
    from .sweep import humanoid as HS
    if not _DRM_MODELS:
        _DRM_MODELS.update(flat=Model("humanoid_r_flat"), toe=Model("humanoid_r_toe"))
    schemes = ("unit", "hundredfold") if weights == "both" else (weights,)
    for sc in schemes:
        HS.weight(0, sc)  # an unknown scheme fails here, before any work
    out = np.empty((len(Q), len(schemes)))
    it = range(len(Q))
    if progress:
        try:
            from tqdm import tqdm
            it = tqdm(it, desc="DRMSI", unit="posture", file=sys.stderr)
        except Exception:
            pass
    for i in it:
        q, mode = Q[i], int(modes[i])
        if mode in (0, 2):
            r = HS.measure(_DRM_MODELS["flat"], q[4:], HS.DEFAULT_RTOL, "unit")
        else:
            r = HS.measure(_DRM_MODELS["toe"], q[3:], HS.DEFAULT_RTOL, "unit")
        for c, sc in enumerate(schemes):
            out[i, c] = HS.drmsi(r["links"], sc)
    return out if weights == "both" else out[:, 0]


def run(gain: float = 1100.0, steps: int = 200, max_time: Optional[float] = None, progress: bool = True,
        crouch: float = 0.15, hip_f: float = -0.3, knee_f: float = 0.5, record_every: int = 1,
        drmsi_every: int = 10, **params) -> dict:
    kp = params.pop("kp", None) or [20.0, 290.0, gain]
    w = Walker(kp=kp, **params)
    q0 = initial_posture(crouch, hip_f, knee_f)
    # the head target: the start posture's head height, x moving at v_d from the head's start
    from .api import Model
    head0 = Model(MODEL).point_positions(q0)[0]
    if "head_x0" not in params:
        w.params.head_x0 = float(head0[0])
    w = _rebuild(w, kp, params)
    w.reset(q0)
    if max_time is None:
        max_time = 3.0 * steps + 5.0
    # periods: max_time's worth, plus one per swap (with resync_at_swap a period ends at each swap)
    nper = int(math.ceil(max_time / w.params.dt_control)) + steps + 1
    rec = {k: [] for k in ("t", "q", "qd", "mode", "ds", "side", "lambda", "lambda_heel", "head", "neck", "tau",
                           "energy", "points")}
    seq, swaps = [], []
    last = None
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=steps, unit="step", file=sys.stderr)
        except Exception:  # tqdm missing: run quietly
            bar = None
    sections, swap_x = [], []
    try:
        for k in range(nper):
            w.step()
            s = w.state()
            for name, t, mode in s["events"]:
                seq.append({"t": t, "event": name, "mode": mode})
                if name == "swap":
                    swaps.append(t)
            name = state_name(s["mode"], s["double_support"])
            if name != last:
                last = name
            if k % record_every == 0 or s["fell"]:
                P = w.world_points()
                rec["t"].append(s["t"]); rec["q"].append(s["q"]); rec["qd"].append(s["qd"])
                rec["mode"].append(s["mode"]); rec["ds"].append(s["double_support"]); rec["side"].append(s["side"])
                rec["lambda"].append(s["lambda"]); rec["lambda_heel"].append(s["lambda_heel"])
                rec["head"].append(P["head"]); rec["neck"].append(P["neck"]); rec["tau"].append(s["tau"])
                rec["energy"].append(s["energy"])
                rec["points"].append(np.array([P[n] for n in w.points]))
            if any(e[0] == "swap" for e in s["events"]):
                sections.append(poincare_section(s["q_swap"], s["qd_swap"]))
                swap_x.append(float(s["q_swap"][0]))
                if bar is not None:
                    bar.update(1)
            if s["fell"] or s["steps"] >= steps or s["t"] >= max_time - 1e-12:
                break
    finally:
        if bar is not None:
            bar.close()
    s = w.state()
    P = w.world_points()
    stride = speed = None
    if len(swaps) >= 2:
        # stride: the supporting toe's forward travel per step, from the root x just after each swap
        xs = swap_x
        d = np.diff(xs)
        stride = float(np.mean(d)) if len(d) else None
        speed = float((xs[-1] - xs[0]) / (swaps[-1] - swaps[0]) * 3.6)
    lc_step, lc_period = poincare_limit_cycle(sections, 1e-3), 1
    if lc_step is None:
        lc_step, lc_period = poincare_limit_cycle(sections, 1e-3, period=2), 2
    if lc_step is None:
        lc_period = None
    summary = {
        "steps": int(s["steps"]),
        "fell": s["fell"],
        "fall": ({"t": s["fall_t"], "state": MODES[s["fall_mode"]], "reason": EVENTS.get(s["fall_reason"])}
                 if s["fell"] else None),
        "stride_m": stride,
        "speed_kmh": speed,
        "limit_cycle_step": lc_step,
        "limit_cycle_period": lc_period,
        "limit_cycle_test": ("max-norm difference < 1e-3 between post-swap states (q, q' without tx and the waist's "
                             "free angle) 1 step apart (period 1), else 2 steps apart (period 2), from that step on"),
        "limit_cycle_residual": _residual(sections, 1),
        "limit_cycle_residual_period_2": _residual(sections, 2),
        "state_sequence": seq[:2000],
        "drmsi_mean": None,
        "t_end": s["t"],
        "head_end": P["head"].tolist(),
        "impact_loss_J": s["impact_loss"],
        "swap_snap_rad": s["swap_snap"],
        "ds_unload_count": s["ds_unload_count"],
        "kp": list(kp),
        "params": {k: (list(getattr(w.params, k)) if k == "kp" else getattr(w.params, k))
                   for k in default_params()},
        "initial": {"crouch": crouch, "hip_f": hip_f, "knee_f": knee_f},
    }
    traj = {k: np.array(v) for k, v in rec.items()}
    traj["point_names"] = np.array(w.points)
    if drmsi_every > 0 and len(traj["t"]):
        idx = np.arange(0, len(traj["t"]), drmsi_every)
        traj["drmsi_t"] = traj["t"][idx]
        both = gait_drmsi(traj["q"][idx], traj["mode"][idx], progress=progress, weights="both")
        traj["drmsi"], traj["drmsi_hundredfold"] = both[:, 0], both[:, 1]
        summary["drmsi_mean"] = float(np.mean(traj["drmsi"]))
        summary["drmsi_hundredfold_mean"] = float(np.mean(traj["drmsi_hundredfold"]))
        summary["drmsi_sample_period_s"] = float(drmsi_every * w.params.dt_control * record_every)
    else:
        traj["drmsi_t"] = np.zeros(0)
        traj["drmsi"] = np.zeros(0)
        traj["drmsi_hundredfold"] = np.zeros(0)
        summary["drmsi_hundredfold_mean"] = None
    return {"summary": summary, "trajectory": traj}


def _residual(sections: list, period: int) -> Optional[float]:
    """max-norm difference between post-swap sections `period` steps apart over the last 5 steps"""
    if len(sections) < 5 + period:
        return None
    return float(np.max(_section_gaps(sections[-(5 + period):], period)))


def _rebuild(w: Walker, kp, params) -> Walker:
    """A new walker with w's (possibly updated) parameters: init copies the parameters."""
    p = {k: getattr(w.params, k) for k in default_params() if k != "kp"}
    p.update({k: v for k, v in params.items() if k != "kp"})
    return Walker(kp=kp, **p)


def write_run(out: Path, res: dict, figures: bool = True, progress: bool = False) -> list[Path]:
    """DIR/summary.json, DIR/trajectory.npz and (figures=True) the figures and animation of
    bindings.walk_figures, each written atomically."""
    from . import _io
    out = Path(out)
    written = [_io.write_json(out / "summary.json", res["summary"])]
    written.append(_io._atomic(out / "trajectory.npz", lambda f: np.savez_compressed(f, **res["trajectory"])))
    if figures:
        from . import walk_figures
        written += walk_figures.write_figures(out, res["trajectory"], res["summary"], progress=progress)
    return written


INTEGRATORS = {"euler": 1, "rk4": 0}
TARGETS = {"clock": 0, "step": 1}
TARGET_NAMES = {v: k for k, v in TARGETS.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bindings.walk", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    d = default_params()
    ap.add_argument("--gain", type=float, default=1100.0, help="K_p z (lifting) gain [N/m] (paper: 1100, 950, 900)")
    ap.add_argument("--kx", type=float, default=d["kp"][0], help="K_p x [N/m] (paper 20)")
    ap.add_argument("--ky", type=float, default=d["kp"][1], help="K_p y [N/m] (paper 290)")
    ap.add_argument("--steps", type=int, default=200, help="stop after this many support swaps")
    ap.add_argument("--out", type=Path, default=Path("walk_out"))
    ap.add_argument("--max-time", type=float, default=None, help="simulated seconds at most (default 3 s/step + 5)")
    for k, h in (("amp_f5", "tau_f5 amplitude [N m] (paper 20)"), ("amp_w11", "tau_w11 amplitude [N m] (paper 50)"),
                 ("period", "feed-forward period [s] (paper 1.85)"), ("mu", "friction coefficient (paper 0.7)"),
                 ("dt_control", "control period [s] (paper 3e-3)"), ("v_d", "head target speed [m/s]"),
                 ("head_min_z", "a head below this is a fall [m]"), ("baumgarte", "double-support drift rate [1/s]"),
                 ("strike_ahead", "heel strike counts this far in front of the supporting toe joint [m]"),
                 ("head_y", "head target y [m]"),
                 ("k_toe", "stiffness of the supporting toe joint's range stop [N m/rad] (0: a free toe joint, "
                           "the model that falls; docs/walker.md)"),
                 ("toe_min", "the supporting toe joint's range: q1 >= toe_min [rad]")):
        ap.add_argument("--" + k.replace("_", "-"), type=float, default=d[k], dest=k, help=h)
    ap.add_argument("--head-z", type=float, default=None, help=f"head target height [m] (default {d['head_z']})")
    ap.add_argument("--head-x0", type=float, default=None, help="head target x at t = 0 [m] (default: the start head x)")
    ap.add_argument("--target", choices=sorted(TARGETS), default=TARGET_NAMES[d["target_mode"]],
                    help="head target x_d: step = restarted at each swap, target_lead ahead of the head, moving at "
                         "v_d (default); clock = head_x0 + v_d t, the previous version's")
    ap.add_argument("--target-lead", type=float, default=d["target_lead"],
                    help="step target: its lead over the head at each swap [m]")
    ap.add_argument("--resync", action=argparse.BooleanOptionalAction, default=bool(d["resync_at_swap"]),
                    help="end the control period at each support swap, so the 3 ms sampling restarts at t1 "
                         "(default); --no-resync keeps one 3 ms grid from t = 0 (the previous version)")
    ap.add_argument("--integrator", choices=sorted(INTEGRATORS), default="euler",
                    help="euler: semi-implicit, damping implicit (default); rk4: classical, needs --substeps 40")
    ap.add_argument("--substeps", type=int, default=d["substeps"], help="integrator steps per control period")
    ap.add_argument("--crouch", type=float, default=0.15, help="initial crouch a: q2 = -a, q3 = 2a, q4 = a [rad]")
    ap.add_argument("--hip-f", type=float, default=-0.3, help="initial floating hip q5 [rad]")
    ap.add_argument("--knee-f", type=float, default=0.5, help="initial floating knee q6 [rad]")
    ap.add_argument("--record-every", type=int, default=1,
                    help="keep every Nth control period in trajectory.npz (1: all, ~26 MB for 200 steps)")
    ap.add_argument("--drmsi-every", type=int, default=10,
                    help="DRMSI sampled every N recorded periods (0: none)")
    ap.add_argument("--no-figures", action="store_true", help="summary and trajectory only")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    if a.steps < 1:
        ap.error("--steps: need at least 1")
    if a.drmsi_every < 0:
        ap.error("--drmsi-every: need >= 0")
    if a.record_every < 1:
        ap.error("--record-every: need >= 1")
    params = {k: getattr(a, k) for k in ("amp_f5", "amp_w11", "period", "mu", "dt_control", "v_d", "head_min_z",
                                         "baumgarte", "substeps", "strike_ahead", "head_y", "k_toe", "toe_min")}
    params["integrator"] = INTEGRATORS[a.integrator]
    params["target_mode"] = TARGETS[a.target]
    params["target_lead"] = a.target_lead
    params["resync_at_swap"] = int(a.resync)
    for k in ("head_z", "head_x0"):
        if getattr(a, k) is not None:
            params[k] = getattr(a, k)
    try:
        res = run(gain=a.gain, steps=a.steps, max_time=a.max_time, progress=not a.no_progress, crouch=a.crouch,
                  hip_f=a.hip_f, knee_f=a.knee_f, kp=[a.kx, a.ky, a.gain], drmsi_every=a.drmsi_every,
                  record_every=a.record_every, **params)
    except (DrmError, ValueError) as exc:
        print(f"walk: {exc}", file=sys.stderr)
        return 2
    s = res["summary"]
    written = write_run(a.out, res, figures=not a.no_figures, progress=not a.no_progress)
    fmt = lambda v, u: "n/a" if v is None else f"{v:.3f} {u}"
    print(f"steps walked: {s['steps']}")
    print(f"stride: {fmt(s['stride_m'], 'm')} (paper 0.43 m)   speed: {fmt(s['speed_kmh'], 'km/h')} (paper 2.15 km/h)")
    lc = ("none" if s["limit_cycle_step"] is None else
          f"{s['limit_cycle_step']} (period {s['limit_cycle_period']} step{'s' if s['limit_cycle_period'] == 2 else ''})")
    g2 = lambda v: "n/a" if v is None else f"{v:.2g}"
    print(f"limit cycle from step: {lc} (paper: 21); the last sections differ by {g2(s['limit_cycle_residual'])}"
          f" (1 step apart), {g2(s['limit_cycle_residual_period_2'])} (2 steps apart)")
    print(f"DRMSI mean: {fmt(s['drmsi_mean'], '').strip()} (unit weights); "
          f"{'n/a' if s['drmsi_hundredfold_mean'] is None else format(s['drmsi_hundredfold_mean'], '.4g')} "
          "(hundredfold: a_j = 100^rank_j)")
    if s["fell"]:
        print(f"FELL at t = {s['fall']['t']:.4f} s in state {s['fall']['state']} ({s['fall']['reason']})")
    else:
        print("no fall")
    print(f"wrote {len(written)} files under {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
