"""One walk of the paper's humanoid: the simulation run to a number of steps, its records, the
limit-cycle test, the contact-state statistics, the invariants and the gait's DRMSI, as the summary
and trajectory that bindings.figures.walk draws (docs/walker.md, "Outputs")."""
from __future__ import annotations

import math
import sys
from typing import Optional

import numpy as np

from ..core import DEFAULT_RTOL
from . import measures as HM
from .walker import (ADDED, DEFAULT_ROOT, DEFAULTS, EVENTS, LEAN_RATE_RANGE, MAX_GAIN, MAX_RECORDS, MAX_STEPS,
                     MAX_TIME, PHASES, START_VALUES, Walker, in_range, initial_posture, invariants, number,
                     params_dict, poincare_limit_cycle, poincare_section, section_residual, state_label,
                     root_of, support_bits, table, waist_pitch)


def drm_model_for(phase: int) -> Optional[str]:
    """The fixed-base model the paper's DRM uses in a support phase: the foot-flat model (17 DOF,
    q2..q18) with the foot flat, the toe model (18 DOF, q1..q18) with the heel off; none on the
    heel alone or with the supporting foot off the ground (docs/walker.md, "DRMSI")."""
    return {"FLAT": "flat", "TOE": "toe"}.get(PHASES.get(int(phase)))


def gait_measure(q_ext, phase: int, scheme: str = "unit", root: Optional[str] = None) -> Optional[dict]:
    """bindings.humanoid.measure_support() at one walker state (model-world right-support
    coordinates) with the model drm_model_for(phase) names; None where it names none. Left support
    is the mirror image of right support and has the same measures, so the right-support models
    serve both."""
    which = drm_model_for(phase)
    if which is None:
        return None
    q1 = table(root or root_of(q_ext)).idx["q1"]
    return HM.measure_support(which, np.asarray(q_ext, dtype=float)[q1:q1 + 18], DEFAULT_RTOL, scheme)


def gait_drmsi(Q: np.ndarray, phases: np.ndarray, progress: bool = False, weights: str = "unit",
               root: str = DEFAULT_ROOT) -> np.ndarray:
    """DRMSI (eq. 24, head position as the prior task) at walker states Q (N x nv) in phases
    (gait_measure: the foot-flat model in FLAT, the toe model in TOE, NaN elsewhere).
    ``weights``: the a_j of bindings.humanoid.measures (``unit``, or ``hundredfold`` = 100^rank_j: the
    paper's singular values scaled by 100), or ``both``: an (N, 2) array, unit then hundredfold,
    from one evaluation."""
    schemes = ("unit", "hundredfold") if weights == "both" else (weights,)
    for sc in schemes:
        HM.weight(0, sc)  # an unknown scheme fails here, before any work
    ranks, vols = gait_link_volumes(Q, phases, progress, root)
    out = drmsi_from_links(ranks, vols, schemes)
    return out if weights == "both" else out[:, 0]


LINKS = list(HM.LINK_TIPS)  # the paper's link numbers 1..17, the columns of gait_link_volumes


def gait_link_volumes(Q: np.ndarray, phases: np.ndarray, progress: bool = False,
                      root: str = DEFAULT_ROOT) -> tuple[np.ndarray, np.ndarray]:
    """Every link's DRME at walker states Q (N x nv) in phases (gait_measure's models): (ranks,
    volumes), each (N, 17) over the paper's links 1..17 (LINKS); rank -1 and volume NaN where the
    phase names no model, and for link 1 (the foot) in the foot-flat model, where it is the ground."""
    Q = np.asarray(Q, dtype=float)
    ranks = np.full((len(Q), len(LINKS)), -1, dtype=int)
    vols = np.full((len(Q), len(LINKS)), np.nan)
    which = np.array([drm_model_for(p) or "" for p in phases]) if len(Q) else np.zeros(0, dtype=str)
    q1 = table(root).idx["q1"]
    groups = [(w, np.flatnonzero(which == w)) for w in ("flat", "toe")]
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=sum(len(ix) for _, ix in groups), desc="DRMSI", unit="posture", file=sys.stderr)
        except Exception:
            pass
    # each support model's postures in batches (HM.link_volumes_many: the numbers measure gives one by one)
    for w, ix in groups:
        q18 = Q[ix, q1:q1 + 18]
        qv = q18[:, 1:] if w == "flat" else q18
        for c0 in range(0, len(ix), 256):
            links, r, v = HM.link_volumes_many(HM.support_model(w), qv[c0:c0 + 256], DEFAULT_RTOL)
            cols = [LINKS.index(j) for j in links]
            rows = ix[c0:c0 + 256]
            ranks[np.ix_(rows, cols)] = r
            vols[np.ix_(rows, cols)] = v
            if bar is not None:
                bar.update(len(rows))
    if bar is not None:
        bar.close()
    return ranks, vols


def gait_com_volumes(Q: np.ndarray, phases: np.ndarray, root: str = DEFAULT_ROOT) -> tuple[np.ndarray, np.ndarray]:
    """gait_link_volumes with each link represented by its centre of mass (measures.com_volumes_many):
    (ranks, volumes), each (N, 17) over LINKS, rank -1 and volume NaN where nothing is measured."""
    Q = np.asarray(Q, dtype=float)
    ranks = np.full((len(Q), len(LINKS)), -1, dtype=int)
    vols = np.full((len(Q), len(LINKS)), np.nan)
    which = np.array([drm_model_for(p) or "" for p in phases]) if len(Q) else np.zeros(0, dtype=str)
    q1 = table(root).idx["q1"]
    for w in ("flat", "toe"):
        ix = np.flatnonzero(which == w)
        if not len(ix):
            continue
        q18 = Q[ix, q1:q1 + 18]
        links, r, v = HM.com_volumes_many(HM.support_model(w), q18[:, 1:] if w == "flat" else q18, DEFAULT_RTOL)
        cols = [LINKS.index(j) for j in links]
        ranks[np.ix_(ix, cols)] = r
        vols[np.ix_(ix, cols)] = v
    return ranks, vols


def drmsi_from_links(ranks: np.ndarray, vols: np.ndarray, schemes=("unit",), keep=None) -> np.ndarray:
    """eq. (24) from gait_link_volumes' ranks and volumes: (N, len(schemes)), NaN where no link was
    measured; ``keep``: a boolean (N, 17) or (17,) mask of the links to sum (default all measured).
    The sums run over the links in order, as measures.drmsi_many's (the same bits)."""
    ranks, vols = np.asarray(ranks), np.asarray(vols, dtype=float)
    out = np.full((len(ranks), len(schemes)), np.nan)
    mask = np.ones(vols.shape, bool) if keep is None else np.broadcast_to(keep, vols.shape)
    for i in range(len(ranks)):
        if ranks[i].max(initial=-1) < 0:
            continue
        for c, sc in enumerate(schemes):
            total = 0.0
            for r, v, k in zip(ranks[i].tolist(), vols[i].tolist(), mask[i].tolist()):
                if r >= 0 and k:
                    total += HM.weight(r, sc) * v
            out[i, c] = total
    return out


TOE_LINKS = (7, 8)  # the floating foot and toe (their tips: the ball and the toe tip)


def _mean(x) -> Optional[float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if len(x) else None


def drmsi_by_link(t: np.ndarray, phases: np.ndarray, ranks: np.ndarray, vols: np.ndarray, swaps,
                  com: tuple | None = None) -> dict:
    """Each link's share of the unit-weight DRMSI, over the run and over the last complete step
    (sum of its volume over the step's samples / sum of the DRMSI), its mean rank, and the mean
    DRMSI under each reading of eq. (24) the paper's ordering may rest on: ``unit``,
    ``hundredfold``, ``ellipsoids_3d`` (only links whose DRME is a full ellipsoid), ``without_toe_links``
    (links 7-8 left out), ``toe_contact`` (unit, samples with the heel off only), and with ``com``
    (gait_com_volumes' ranks and volumes at the same samples) ``com_points`` (unit, each link at its
    centre of mass). Means are over the defined samples (the number is given)."""
    t = np.asarray(t, dtype=float)
    ok = ranks.max(axis=1, initial=-1) >= 0 if len(ranks) else np.zeros(0, bool)
    unit = drmsi_from_links(ranks, vols)[:, 0]
    v0 = np.where(ranks >= 0, vols, 0.0)

    def shares(m):
        tot = float(np.sum(unit[m & ok]))
        return ({str(j): float(np.sum(v0[m & ok, c]) / tot) for c, j in enumerate(LINKS)} if tot > 0 else None)

    sw = np.asarray(swaps, dtype=float)
    last = (t >= sw[-2]) & (t < sw[-1]) if len(sw) >= 2 else np.zeros(len(t), bool)
    toe = np.array([PHASES.get(int(p)) == "TOE" for p in phases], bool) if len(phases) else np.zeros(0, bool)
    readings = {
        "unit": unit,
        "hundredfold": drmsi_from_links(ranks, vols, ("hundredfold",))[:, 0],
        "ellipsoids_3d": drmsi_from_links(ranks, vols, keep=ranks == 3)[:, 0],
        "without_toe_links": drmsi_from_links(ranks, vols, keep=~np.isin(LINKS, TOE_LINKS))[:, 0],
        "toe_contact": np.where(toe, unit, np.nan),
    }
    if com is not None:
        readings["com_points"] = drmsi_from_links(*com)[:, 0]
    return {"links": {str(j): HM.LINK_TIPS[j][0] for j in LINKS},
            "share_run": shares(np.ones(len(t), bool)),
            "share_last_step": shares(last),
            "last_step_t": [float(sw[-2]), float(sw[-1])] if len(sw) >= 2 else None,
            "mean_rank": {str(j): _mean(np.where(ranks[:, c] >= 0, ranks[:, c], np.nan)) for c, j in enumerate(LINKS)},
            "readings": {k: {"mean": _mean(v), "samples": int(np.sum(np.isfinite(v)))} for k, v in readings.items()},
            "samples": int(len(t))}


class _Recorder:
    """Per control period records, at most max_records of them: when full, every other one is
    dropped and the interval doubles (memory stays bounded however long the run)."""

    def __init__(self, every: int, max_records: int):
        self.every, self.max = every, max_records
        self.rows: dict = {}
        self.k = 0

    def due(self) -> bool:
        return self.k % self.every == 0

    def add(self, row: dict):
        for key, v in row.items():
            self.rows.setdefault(key, []).append(v)
        if len(self.rows["t"]) >= self.max:
            for key in self.rows:
                self.rows[key] = self.rows[key][::2]
            self.every *= 2

    def arrays(self) -> dict:
        return {k: np.array(v) for k, v in self.rows.items()}


def _labels(phase, ds, slip_support) -> list:
    return [state_label(p, d, s) for p, d, s in zip(phase, ds, slip_support)]


def contact_state_stats(t: np.ndarray, labels: list, swaps: list) -> dict:
    """Time spent in each contact state (total and as a fraction), and the typical sequence of
    states within a step (between two swaps: the most frequent one)."""
    if len(t) < 2:
        return {"durations_s": {}, "fractions": {}, "step_sequences": {}}
    dt = np.diff(t, prepend=t[0])
    dur: dict = {}
    for lab, d in zip(labels, dt):
        dur[lab] = dur.get(lab, 0.0) + float(d)
    total = sum(dur.values()) or 1.0
    seqs: dict = {}
    bounds = [s for s in swaps]
    for a, b in zip(bounds, bounds[1:]):
        idx = [i for i in range(len(t)) if a < t[i] <= b]
        seq = []
        for i in idx:
            if not seq or seq[-1] != labels[i]:
                seq.append(labels[i])
        key = " -> ".join(seq)
        seqs[key] = seqs.get(key, 0) + 1
    top = dict(sorted(seqs.items(), key=lambda kv: -kv[1])[:5])
    return {"durations_s": dur, "fractions": {k: v / total for k, v in dur.items()}, "step_sequences": top}


LIMIT_CYCLE_TOL = 1e-3  # the limit-cycle test's tolerance (max norm of the section's difference)
LIMIT_CYCLE_TOLS = (1e-2, 1e-3, 1e-4)  # the onsets reported beside it

def _locked_moments(traj: dict, w: Walker, swap_t: list) -> Optional[dict]:
    """The roll and yaw moments the locked root coordinates supply over the last time step of
    every recorded control period, true world (bindings.humanoid.balance), with the sole's
    capacity: traj gains ``lock_moment`` and ``lock_capacity`` (N, 2: roll, yaw) [N m] and
    ``lock_residual`` (the walker's equation of motion on its free rows, ~0); the step inputs
    (q_step, qd_step, qd_step_end, side_step) leave traj. Returns balance.per_step's report."""
    from . import balance

    keys = ("q_step", "qd_step", "qd_step_end", "side_step")
    if not len(traj.get("t", [])):
        for k in keys:
            traj.pop(k, None)
        traj["lock_moment"] = traj["lock_capacity"] = np.zeros((0, 2))
        traj["lock_residual"] = np.zeros(0)
        return None
    h = w.params.dt_control / w.params.substeps
    q, qd, qde, side = (traj.pop(k) for k in keys)
    m = balance.locked_moments(q, qd, qde, traj["force"], h)
    m *= np.where(side == 1, -1.0, 1.0)[:, None]  # the mirror flips both axial components
    cap = balance.capacity(traj["force"], w.params.mu)
    traj["lock_moment"], traj["lock_capacity"] = m, cap
    traj["lock_residual"] = balance.residual_free(q, qd, qde, traj["force"], traj["stop_torque"], traj["tau"], h,
                                                  params_dict(w.params))
    out = balance.per_step(traj["t"], m, cap, np.array(swap_t))
    out["free_row_residual_max"] = float(np.max(traj["lock_residual"]))
    out["free_row_residual_median"] = float(np.median(traj["lock_residual"]))
    out["mu"] = w.params.mu
    return out


def _drop_step_inputs(traj: dict) -> None:
    """No locked coordinate (the 6dof model): the step inputs of _locked_moments leave traj unused."""
    for k in ("q_step", "qd_step", "qd_step_end", "side_step"):
        traj.pop(k, None)
    return None


def work_by_source(s: dict) -> dict:
    """Each torque source's work since reset [J] (walker.SOURCES): net and absolute (the sum over
    time steps of |its work|), and the added mechanisms' share of all sources' absolute work
    (walker.ADDED: the torques and springs this project adds to the paper's controller)."""
    net, ab = s["work_source"], s["work_source_abs"]
    total = sum(ab.values())
    added = sum(ab[k] for k in ADDED)
    return {"net": {k: float(v) for k, v in net.items()}, "abs": {k: float(v) for k, v in ab.items()},
            "added_abs": float(added), "all_abs": float(total),
            "added_share": float(added / total) if total > 0 else None}


# the start (docs/walker.md, "Start"): a setting from the search, like the parameters' defaults
START = {**START_VALUES, "lean_rate": 0.0}  # the table's posture, at rest


def run(gain: Optional[float] = None, steps: int = 200, max_time: Optional[float] = None, progress: bool = True,
        crouch: float = START["crouch"], hip_f: float = START["hip_f"], knee_f: float = START["knee_f"],
        lean_rate: float = START["lean_rate"],
        record_every: int = 1, drmsi_every: int = 10, max_records: int = MAX_RECORDS, root: str = DEFAULT_ROOT,
        **params) -> dict:
    """One walk: reset at initial_posture(crouch, hip_f, knee_f) with the supporting ankle turning
    at -lean_rate (the body leaning forward about it), step until ``steps`` swaps, a fall or
    ``max_time``; returns {"summary": ..., "trajectory": ...} (docs/walker.md, "Outputs"). ``gain``:
    K_p's z (lifting) gain [N/m], default the walker table's; its x and y gains are the table's
    unless ``kp`` says otherwise. ``root``: the model (walker.WALKER_MODELS; "4dof" the paper's locked
    roll and yaw, "6dof" the root free in all six coordinates, the soles' corners the contacts,
    "6dof_ankle_roll" the 6dof model with an ankle roll joint on each leg)."""
    T = table(root)
    NV, IDX_, NAMES, CONTACTS = T.nv, T.idx, T.names, T.contacts
    g = number("gain", DEFAULTS["kp"][2] if gain is None else gain)
    in_range("gain", g, 0.0, MAX_GAIN, False, False)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"steps: expected an integer in [1, {MAX_STEPS}], got {steps!r}")
    for name, v in (("record_every", record_every), ("max_records", max_records)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name}: expected an integer >= 1, got {v!r}")
    if isinstance(drmsi_every, bool) or not isinstance(drmsi_every, (int, np.integer)) or drmsi_every < 0:
        raise ValueError(f"drmsi_every: expected an integer >= 0, got {drmsi_every!r}")
    lr = number("lean_rate", lean_rate)
    in_range("lean_rate", lr, *LEAN_RATE_RANGE, False, False)
    kp = params.pop("kp", None) or [DEFAULTS["kp"][0], DEFAULTS["kp"][1], g]
    w = Walker(root=root, kp=kp, **params)
    if max_time is None:
        max_time = 3.0 * steps + 5.0
    mt = number("max_time", max_time)
    in_range("max_time", mt, 0.0, MAX_TIME, True, False)
    q0 = initial_posture(root=root, crouch=crouch, hip_f=hip_f, knee_f=knee_f)
    qd0 = np.zeros(NV)
    qd0[IDX_["q2"]] = -lr
    w.reset(q0, qd0)
    head0 = w.world_points()["head"]
    if "head_x0" not in params:  # the clock target starts at the head
        p2 = dict(params, kp=kp, head_x0=float(head0[0]))
        w = Walker(root=root, **p2)
        w.reset(q0, qd0)
    dt = w.params.dt_control
    nper = int(math.ceil(mt / dt)) + steps + 1
    rec = _Recorder(record_every, max_records)
    seq, swap_t, swap_states, sections, swap_x = [], [], [], [], []
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=steps, unit="step", file=sys.stderr)
        except Exception:  # tqdm missing: run quietly
            bar = None
    prev_side = 0
    min_z = math.inf
    cyclic_waist = w.params.k_trunk == 0.0 and root == DEFAULT_ROOT  # the waist's angle is a symmetry only without the trunk spring
    try:
        for k in range(nper):
            w.step()
            s = w.state()
            for name, t, arg in s["events"]:
                if len(seq) < 4000:
                    seq.append({"t": t, "event": name, "arg": CONTACTS[arg] if name in ("touchdown", "release", "slip",
                                                                                        "stick") else
                                (NAMES[arg] if name in ("stop", "stop_off") else arg)})
            swapped = any(e[0] == "swap" for e in s["events"])
            if swapped:
                swap_t.append(s["t1"])
                swap_states.append((s["q_pre_swap"], s["qd_pre_swap"], prev_side, s["q_swap"], s["qd_swap"],
                                    s["side"]))
                sections.append(poincare_section(s["q_swap"], s["qd_swap"], cyclic_waist, root))
                swap_x.append(float(s["q_swap"][T.root[0]]))
                if bar is not None:
                    bar.update(1)
            prev_side = s["side"]
            min_z = min(min_z, s["period_min_foot_z"])
            rec.k = k
            if rec.due() or s["fell"] or swapped:
                P = w.world_points()
                sup_slip = bool(support_bits(s["slip_mask"], root=root))
                rec.add({"t": s["t"], "q": s["q"], "qd": s["qd"], "side": s["side"], "phase": s["phase"],
                         "q_step": s["q_step"], "qd_step": s["qd_step"],
                         "qd_step_end": s["qd_pre_swap"] if swapped else s["qd"],
                         "side_step": s["side"] ^ 1 if swapped else s["side"],
                         "ds": s["double_support"], "slip": int(sup_slip), "contact_mask": s["contact_mask"],
                         "load_mask": s["load_mask"], "slip_mask": s["slip_mask"], "force": s["force"],
                         "tau": s["tau"], "stop_torque": s["stop_torque"], "energy": s["energy"], "work_tau": s["work_tau"],
                         "work_damp": s["work_damp"], "work_contact": s["work_contact"],
                         "min_foot_z": s["period_min_foot_z"], "head": P["head"], "neck": P["neck"],
                         "points": np.array([P[n] for n in w.points])})
            if s["fell"] or s["steps"] >= steps or s["t"] >= mt - 1e-12:
                break
    finally:
        if bar is not None:
            bar.close()
    s = w.state()
    P = w.world_points()
    traj = rec.arrays()
    locked = _locked_moments(traj, w, swap_t) if root == DEFAULT_ROOT else _drop_step_inputs(traj)
    traj["point_names"] = np.array(w.points)
    traj["contact_names"] = np.array(CONTACTS)
    traj["waist_pitch"] = waist_pitch(traj["q"], root=root) if len(traj.get("t", [])) else np.zeros(0)
    traj["swap_t"] = np.array(swap_t)
    traj["swap_q"] = np.array([x[3] for x in swap_states]).reshape(-1, NV)
    traj["swap_qd"] = np.array([x[4] for x in swap_states]).reshape(-1, NV)
    stride = speed = step_time = step_time_sd = None
    if len(swap_t) >= 2:
        d = np.diff(swap_x)
        stride = float(np.mean(d))
        speed = float((swap_x[-1] - swap_x[0]) / (swap_t[-1] - swap_t[0]) * 3.6)
        st_ = np.diff(swap_t)
        step_time, step_time_sd = float(np.mean(st_)), float(np.std(st_))
    onsets = {}
    for tol in LIMIT_CYCLE_TOLS:
        k1, per = poincare_limit_cycle(sections, tol), 1
        if k1 is None:
            k1, per = poincare_limit_cycle(sections, tol, period=2), 2
        onsets[f"{tol:g}"] = {"step": k1, "period": per if k1 is not None else None}
    lc_step, lc_period = onsets[f"{LIMIT_CYCLE_TOL:g}"]["step"], onsets[f"{LIMIT_CYCLE_TOL:g}"]["period"]
    t = traj.get("t", np.zeros(0))
    labels = _labels(traj.get("phase", []), traj.get("ds", []), traj.get("slip", []))
    inv = invariants(s, swap_states, min_z, root)
    ds_frac = float(np.mean(traj["ds"])) if len(t) else None
    summary = {
        "steps": int(s["steps"]),
        "fell": s["fell"],
        "fall": ({"t": s["fall_t"], "state": PHASES[s["fall_phase"]], "reason": EVENTS.get(s["fall_reason"])}
                 if s["fell"] else None),
        "stride_m": stride,
        "stride_note": "forward travel of the supporting toe link per support swap (one step)",
        "speed_kmh": speed,
        "step_time_s": step_time,
        "step_time_sd_s": step_time_sd,
        "limit_cycle_step": lc_step,
        "limit_cycle_period": lc_period,
        "limit_cycle_test": ("max-norm difference < 1e-3 between post-swap states (q, q' without tx"
                             + (" and the waist's free angle" if cyclic_waist else "")
                             + ") 1 step apart (period 1), else 2 steps apart (period 2), from that step on"),
        "limit_cycle_onsets": onsets,
        "limit_cycle_residual": section_residual(sections, 1),
        "limit_cycle_residual_period_2": section_residual(sections, 2),
        "contact_states": contact_state_stats(t, labels, swap_t),
        "double_support_fraction": ds_frac,
        "flight_time_s": s["flight_time"],
        "state_sequence": seq,
        "invariants": inv,
        "solver": {k: s[k] for k in ("solver_iter_max", "solver_unconverged", "solver_relaxed", "solver_restarts",
                                     "solver_local_fail", "solver_change_max")},
        "energy_ledger_J": {k: s[k] for k in ("energy", "energy0", "work_tau", "work_damp", "work_contact",
                                               "work_stab")},
        "work_by_source_J": work_by_source(s),
        "waist_pitch_range_rad": ([float(np.min(traj["waist_pitch"])), float(np.max(traj["waist_pitch"]))]
                                  if len(t) else None),
        "t_end": s["t"],
        "head_end": P["head"].tolist(),
        "head_z_mean_m": float(np.mean(traj["head"][:, 2])) if len(t) else None,
        "knee_s_mean_rad": float(np.mean(traj["q"][:, IDX_["q3"]])) if len(t) else None,
        "drmsi_mean": None,
        "drmsi_hundredfold_mean": None,
        "locked_moments": locked,
        "record_every_final": rec.every,
        "kp": list(kp),
        "params": params_dict(w.params, root),
        "root": root,
        "model": T.model_name,
        "initial": {"crouch": crouch, "hip_f": hip_f, "knee_f": knee_f, "lean_rate": lr},
    }
    if drmsi_every > 0 and len(t):
        idx = np.arange(0, len(t), drmsi_every)
        traj["drmsi_t"] = t[idx]
        ranks, vols = gait_link_volumes(traj["q"][idx], traj["phase"][idx], progress=progress, root=root)
        both = drmsi_from_links(ranks, vols, ("unit", "hundredfold"))
        traj["drmsi"], traj["drmsi_hundredfold"] = both[:, 0], both[:, 1]
        traj["drmsi_link_rank"], traj["drmsi_link_volume"] = ranks, vols
        com = gait_com_volumes(traj["q"][idx], traj["phase"][idx], root=root)
        summary["drmsi_by_link"] = drmsi_by_link(traj["drmsi_t"], traj["phase"][idx], ranks, vols, swap_t, com)
        ok = np.isfinite(both[:, 0])
        if np.any(ok):
            summary["drmsi_mean"] = float(np.mean(both[ok, 0]))
            summary["drmsi_hundredfold_mean"] = float(np.mean(both[ok, 1]))
        summary["drmsi_evaluated_fraction"] = float(np.mean(ok))
        summary["drmsi_sample_period_s"] = float(drmsi_every * dt * rec.every)
    else:
        traj["drmsi_t"] = np.zeros(0)
        traj["drmsi"] = np.zeros(0)
        traj["drmsi_hundredfold"] = np.zeros(0)
        traj["drmsi_link_rank"] = np.zeros((0, len(LINKS)), dtype=int)
        traj["drmsi_link_volume"] = np.zeros((0, len(LINKS)))
    return {"summary": summary, "trajectory": traj}


