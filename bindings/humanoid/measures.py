"""The paper's humanoid measured: the DRM ellipsoid (DRME) of every link with the head position as
the prior task, at one posture of a fixed-base support model, and the DRMSI over the links (eq. 24).
The posture study (bindings.sweep.humanoid), the gait's DRMSI (bindings.humanoid.gait) and the
figures read it.

With B = J_h M^-1 (J_h: the head point's position Jacobian, 3 x n) and, for each measured point j,
A_j = J_j M^-1 (I - B+ B) (J_j: the point's position Jacobian): the DRME's singular values, rank,
DRMM w_j (eq. 23) and volume V_j (the rank-dimensional volume); the DRMSI W = sum_j a_j V_j over the
links j = 1..n-1, each represented by its distal point (LINK_TIPS), with explicit weights a_j:
``unit`` (a_j = 1) or ``hundredfold`` (a_j = 100^rank_j: every singular value scaled by 100).
"""
from __future__ import annotations

import numpy as np

from codegen import humanoid_model as H

from ..core import DEFAULT_RTOL, Model, drm

MODELS = {"flat": "humanoid_r_flat", "toe": "humanoid_r_toe"}
TASK_POINT = "head"

# paper link number -> (label, the link's distal point): a named point or a hand tip
LINK_TIPS = {
    1: ("supporting foot", "ankle_s"),
    2: ("supporting shank", "knee_s"),
    3: ("supporting thigh", "hip_s"),
    4: ("waist", "pelvis"),
    5: ("floating thigh", "knee_f"),
    6: ("floating shank", "ankle_f"),
    7: ("floating foot", "ball_f"),
    8: ("floating toe", "toe_f"),
    9: ("lower body", "lumbar"),
    10: ("middle body", "thorax"),
    11: ("upper body", "neck"),
    12: ("supporting-side upper arm", "elbow_s"),
    13: ("supporting-side lower arm", "wrist_s"),
    14: ("supporting-side hand", "hand_tip_s"),
    15: ("floating-side upper arm", "elbow_f"),
    16: ("floating-side lower arm", "wrist_f"),
    17: ("floating-side hand", "hand_tip_f"),
}
HAND_LENGTH = H.TABLE_I["hand"][0]  # the hand tip is 0.18 m from the wrist along the hand's -z
HEAD_LENGTH = H.TABLE_I["head"][0]


WEIGHTS = ("unit", "hundredfold")



_SUPPORT_MODELS: dict = {}


def support_model(which: str) -> Model:
    """The right-support fixed-base model ``which`` ("flat": the foot flat, 17 DOF, q2..q18;
    "toe": the heel off, 18 DOF, q1..q18), loaded once per process."""
    if which not in MODELS:
        raise ValueError(f"unknown support model {which!r}; choose from {tuple(MODELS)}")
    if which not in _SUPPORT_MODELS:
        _SUPPORT_MODELS[which] = Model(MODELS[which])
    return _SUPPORT_MODELS[which]


def measure_support(which: str, q18, rtol: float = DEFAULT_RTOL, scheme: str = "unit") -> dict:
    """measure() on support_model(which) at the paper's joint angles q18 = q1..q18 (the foot-flat
    model drops q1, the toe joint, which its foot holds at 0)."""
    q18 = np.asarray(q18, dtype=float)
    if q18.shape != (18,):
        raise ValueError(f"q18: expected the 18 joint angles q1..q18, got shape {q18.shape}")
    return measure(support_model(which), q18[1:] if which == "flat" else q18, rtol, scheme)


def weight(rank: int, scheme: str) -> float:
    if scheme == "unit":
        return 1.0
    if scheme == "hundredfold":
        return 100.0 ** rank
    raise ValueError(f"unknown weights {scheme!r}; choose from {WEIGHTS}")


def drmsi(links: dict, scheme: str) -> float:
    """eq. (24): W_DR = sum_j a_j V_DR,j over measure()'s ``links``, with the a_j of ``scheme``
    (any scheme, whatever the one the links were measured with: only ranks and volumes are used)."""
    total = 0.0
    for L in links.values():
        total += weight(L["rank"], scheme) * L["volume"]
    return total


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


class Evaluation:
    """Positions and Jacobians (6 x n) of every named point of one model at one q, plus the hand
    tips (q14's and q17's links, the hands) and the head top (drawing only)."""

    def __init__(self, model: Model, q: np.ndarray):
        self.model, self.q = model, q
        self.M = model.mass_matrix(q)
        self.P = dict(zip(model.points, model.point_positions(q)))
        # every point's Jacobian in one kernel call (the same bits as the per-point kernels)
        self.J = dict(zip(model.points, model.jacobians(q)))
        # hand tips: rigidly on the hand, whose frame origin is the wrist point
        T = model.link_poses(q)
        link = {n: T[model.joint_names.index(n), :3, :3] for n in ("q14", "q17", "q18")}
        for side, joint in (("s", "q14"), ("f", "q17")):
            Jw = self.J[f"wrist_{side}"]
            r = link[joint] @ np.array([0.0, 0.0, -HAND_LENGTH])
            self.P[f"hand_tip_{side}"] = self.P[f"wrist_{side}"] + r
            self.J[f"hand_tip_{side}"] = np.vstack([Jw[:3] - _skew(r) @ Jw[3:], Jw[3:]])
        self.P["head_top"] = self.P["neck"] + link["q18"] @ np.array([0.0, 0.0, HEAD_LENGTH])


def _hand_tip_jacobians(model: Model, J: dict, T: np.ndarray) -> None:
    """Add the hand tips' Jacobians to J (point -> (6, n)) from the link poses T (n, 4, 4), with
    Evaluation's expressions (the same bits)."""
    for side, joint in (("s", "q14"), ("f", "q17")):
        Jw = J[f"wrist_{side}"]
        r = T[model.joint_names.index(joint), :3, :3] @ np.array([0.0, 0.0, -HAND_LENGTH])
        J[f"hand_tip_{side}"] = np.vstack([Jw[:3] - _skew(r) @ Jw[3:], Jw[3:]])


def drmsi_many(model: Model, Q: np.ndarray, rtol: float = DEFAULT_RTOL, schemes=("unit",),
               chunk: int = 256) -> np.ndarray:
    """The DRMSI of measure() at every row of Q (count, nv), for each weight scheme: (count,
    len(schemes)). The same numbers as drmsi(measure(model, q, rtol, s)["links"], s) row by row
    (the same C per point, the same sums in the same order), with the kernels and the DRMs batched
    (``chunk`` postures per C call)."""
    for sc in schemes:
        weight(0, sc)
    _, ranks, vols = link_volumes_many(model, Q, rtol, chunk)
    out = np.zeros((len(ranks), len(schemes)))
    for i in range(len(ranks)):
        for c, sc in enumerate(schemes):
            total = 0.0
            for r, v in zip(ranks[i], vols[i]):
                total += weight(int(r), sc) * float(v)
            out[i, c] = total
    return out


def link_volumes_many(model: Model, Q: np.ndarray, rtol: float = DEFAULT_RTOL, chunk: int = 256):
    """Every link's DRME at every row of Q (count, nv): (links, ranks, volumes), ``links`` the paper's
    link numbers the model measures (LINK_TIPS; the foot-flat model has no link 1), ranks and
    volumes (count, len(links)) as measure()'s ``links`` give them one posture at a time."""
    Q = np.ascontiguousarray(np.asarray(Q, dtype=float))
    count, n = Q.shape[0], model.nv
    points = [p for p in model.points if p != TASK_POINT] + ["hand_tip_s", "hand_tip_f"]
    first = 1 if n == 18 else 2
    links = [(j, points.index(p)) for j, (_, p) in LINK_TIPS.items() if j >= first]
    ranks_out = np.zeros((count, len(links)), dtype=int)
    vols_out = np.zeros((count, len(links)))
    for c0 in range(0, count, chunk):
        Qc = Q[c0:c0 + chunk]
        s = len(Qc)
        M = model.mass_matrix(Qc)
        Jall = model.jacobians(Qc)
        T = model.link_poses(Qc)
        Jj = np.empty((s, len(points), 3, n))
        for i in range(s):
            J = dict(zip(model.points, Jall[i]))
            _hand_tip_jacobians(model, J, T[i])
            for k, p in enumerate(points):
                Jj[i, k] = J[p][:3]
        P = len(points)
        e = drm(np.broadcast_to(M[:, None], (s, P, n, n)).reshape(s * P, n, n), Jj.reshape(s * P, 3, n),
                np.broadcast_to(Jall[:, model.points.index(TASK_POINT), None, :3], (s, P, 3, n)).reshape(s * P, 3, n),
                rtol)
        ranks = e.rank.reshape(s, P)
        vols = e.volume.reshape(s, P)
        cols = [k for _, k in links]
        ranks_out[c0:c0 + s] = ranks[:, cols]
        vols_out[c0:c0 + s] = vols[:, cols]
    return [j for j, _ in links], ranks_out, vols_out


# paper link number -> the description's link (LINK_TIPS' links, measured at their centres of mass)
LINK_BODIES = {1: "foot_s", 2: "shank_s", 3: "thigh_s", 4: "waist", 5: "thigh_f", 6: "shank_f", 7: "foot_f",
               8: "toe_f", 9: "lower_body", 10: "middle_body", 11: "upper_body", 12: "upper_arm_s",
               13: "lower_arm_s", 14: "hand_s", 15: "upper_arm_f", 16: "lower_arm_f", 17: "hand_f"}
_COM_PLANS: dict = {}


def _com_plan(model: Model) -> list:
    """For each measured link of the support model (link 1 only with the toe joint): (paper link
    number, the joint whose child it is, a named point on it, that point's offset and the link's
    centre of mass, both in the link's frame), from the humanoid's description."""
    key = model.nv
    if key not in _COM_PLANS:
        which = "toe" if model.nv == 18 else "flat"
        desc = H.build("right", which)
        com = {link.name: np.array(link.com, dtype=float) for link in desc.links}
        joint_of = {j.child: j.name for j in desc.joints}
        on = {}
        for p in desc.points:  # the first named point on each link
            on.setdefault(p.link, (p.name, np.array(p.offset, dtype=float)))
        first = 1 if model.nv == 18 else 2
        _COM_PLANS[key] = [(j, joint_of[b], *on[b], com[b]) for j, b in LINK_BODIES.items() if j >= first]
    return _COM_PLANS[key]


def com_jacobians(model: Model, q: np.ndarray) -> dict:
    """{paper link number: (position (3,), position Jacobian (3, n))} of each measured link's centre
    of mass at q: a named point's Jacobian on that link moved to the centre of mass (J_c = J_p -
    [R (c - o)]x J_w, R the link's rotation, o the point's offset, c the COM, both in the link's frame)."""
    q = np.asarray(q, dtype=float)
    T = model.link_poses(q)
    J = dict(zip(model.points, model.jacobians(q)))
    P = dict(zip(model.points, model.point_positions(q)))
    out = {}
    for j, joint, point, off, c in _com_plan(model):
        R = T[model.joint_names.index(joint), :3, :3]
        r = R @ (c - off)
        Jp = J[point]
        out[j] = (P[point] + r, Jp[:3] - _skew(r) @ Jp[3:])
    return out


def com_volumes_many(model: Model, Q: np.ndarray, rtol: float = DEFAULT_RTOL) -> tuple[list, np.ndarray, np.ndarray]:
    """link_volumes_many with each link represented by its centre of mass instead of its distal
    point: (links, ranks, volumes), the same head-position prior task."""
    Q = np.ascontiguousarray(np.asarray(Q, dtype=float))
    plan = _com_plan(model)
    links = [j for j, *_ in plan]
    n = model.nv
    ranks_out = np.zeros((len(Q), len(links)), dtype=int)
    vols_out = np.zeros((len(Q), len(links)))
    for i, q in enumerate(Q):
        cj = com_jacobians(model, q)
        M = model.mass_matrix(q)
        Jh = model.jacobians(q)[model.points.index(TASK_POINT)][:3]
        Jj = np.stack([cj[j][1] for j in links])
        e = drm(np.broadcast_to(M, (len(links), n, n)), Jj, np.broadcast_to(Jh, (len(links), 3, n)), rtol)
        ranks_out[i] = e.rank
        vols_out[i] = e.volume
    return links, ranks_out, vols_out


def measure(model: Model, q: np.ndarray, rtol: float, scheme: str) -> dict:
    """DRM of every measured point of ``model`` at ``q`` with the head position as the prior task."""
    ev = Evaluation(model, q)
    points = [p for p in model.points if p != TASK_POINT] + ["hand_tip_s", "hand_tip_f"]
    # every point's DRM in one batched call: the same C, so the same bits, as one drm() per point
    count, n = len(points), model.nv
    Jj = np.stack([ev.J[p][:3] for p in points])
    Ms = np.broadcast_to(ev.M, (count, n, n))
    Jn = np.broadcast_to(ev.J[TASK_POINT][:3], (count, 3, n))
    e = drm(Ms, Jj, Jn, rtol)
    ranks, sv, axes = e.rank.tolist(), e.singular_values.tolist(), e.axes.transpose(0, 2, 1).tolist()
    drmm, volume = e.measure.tolist(), e.volume.tolist()
    task_rank = int(e.task_rank[-1])
    out = {}
    for i, p in enumerate(points):
        r = ranks[i]
        out[p] = {
            "position": ev.P[p].tolist(),
            "rank": r,
            "singular_values": sv[i][:r],
            "axes": axes[i][:r],
            "drmm": drmm[i],
            "volume": volume[i],
            "matrix": e.matrix[i],
        }
    first = 1 if model.nv == 18 else 2  # with the foot flat, link 1 (the foot) is the ground
    links = {}
    for j, (label, p) in LINK_TIPS.items():
        if j < first:
            continue
        links[str(j)] = {"link": label, "point": p, "weight": weight(out[p]["rank"], scheme), "rank": out[p]["rank"],
                         "volume": out[p]["volume"], "drmm": out[p]["drmm"]}
    return {"nv": model.nv, "task_rank": int(task_rank), "points": out, "links": links, "drmsi": drmsi(links, scheme),
            "positions": {k: v.tolist() for k, v in ev.P.items()}}
