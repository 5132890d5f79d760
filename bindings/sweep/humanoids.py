"""A DRM atlas of real humanoids standing on one sole, side by side (docs/humanoids.md)."""
from __future__ import annotations

import argparse
import json
import re
import sysconfig
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..cli import options, output
from ..cli.progress import progress
from ..core import DEFAULT_RTOL, DrmError, Model, climb, dme, drm, rme
from ..humanoid.measures import WEIGHTS, weight
from . import chunked

KIND = "python -m bindings.sweep humanoids"
LEGACY = ()
UNIT = "robots"
CHUNK = 1  # robots a chunk: one robot's whole study
G = 9.81  # [m/s^2] the acceleration unit of the normalised measures
CLASSES = ("ankle", "knee", "hip", "torso", "shoulder", "elbow", "wrist", "other")
CROUCH_STEPS, CROUCH_MAX, CLIMB_STEPS = 6, 0.5, 200

# One entry a robot. file: under example-robot-data's robots/ ("builtin:" a model of this
# package); sole: the link welded to the ground, and where the description says it is the sole;
# head: the prior task's point; hand: the optional second prior task; knee/hip/ankle: the support
# leg's pitch joints (the crouch rule) and the knee point (the original link the knee joint moves,
# whose origin is on the knee's axis); reference: the SRDF and its state, or a stated posture;
# classes: (regex on the joint's original name, class), first match wins.
_LEG = (("ankle", "ankle"), ("knee", "knee"), ("hip", "hip"), ("torso|waist|chest|trunk", "torso"),
        ("shoulder", "shoulder"), ("elbow", "elbow"), ("wrist", "wrist"))
ROBOTS = {
    "talos": {
        "file": "talos_data/robots/talos_full_v2.urdf", "armature": 0.0,
        "sole": "left_sole_link", "sole_source": "talos_full_v2.urdf: link left_sole_link, fixed to "
        "leg_left_6_link by leg_left_sole_fix_joint (the sole's contact frame of the left foot)",
        "head": "head_2_link", "head_source": "head_2_link: the last link of the head chain "
        "(head_1_joint, head_2_joint)",
        "hand": "arm_left_7_link", "knee": "leg_left_4_joint", "knee_point": "leg_left_4_link",
        "hip_point": "leg_left_3_link", "ankle_point": "leg_left_5_link",
        "hip": "leg_left_3_joint", "ankle": "leg_left_5_joint", "toe": None,
        "reference": {"srdf": "talos_data/srdf/talos.srdf", "state": "half_sitting"},
        "classes": (("leg_.*_[56]_joint", "ankle"), ("leg_.*_4_joint", "knee"), ("leg_.*_[123]_joint", "hip"),
                    ("torso", "torso"), ("arm_.*_[123]_joint", "shoulder"), ("arm_.*_4_joint", "elbow"),
                    ("arm_.*_[567]_joint", "wrist")),
    },
    "icub": {
        "file": "icub_description/robots/icub.urdf", "armature": 1e-6,
        "armature_why": "neck_yaw moves the head link alone, whose inertia is ~1e-35 kg m^2: without it M's "
                        "smallest eigenvalue is ~7e-17 (numerically singular)",
        "sole": "l_sole", "sole_source": "icub.urdf: link l_sole, fixed to l_foot by l_sole_fixed_joint",
        "head": "head", "head_source": "head: the link neck_yaw moves, the head's own link",
        "hand": "l_hand", "knee": "l_knee", "knee_point": "l_lower_leg",
        "hip_point": "l_hip_1", "ankle_point": "l_ankle_1", "hip": "l_hip_pitch",
        "ankle": "l_ankle_pitch", "toe": None,
        "reference": {"srdf": "icub_description/srdf/icub.srdf", "state": "half_sitting"}, "classes": _LEG,
    },
    "romeo": {
        "file": "romeo_description/urdf/romeo.urdf", "armature": 1e-6,
        "armature_why": "its finger coordinates move no mass (M singular without it, docs/urdf.md)",
        "sole": "l_sole", "sole_source": "romeo.urdf: link l_sole, fixed to l_ankle by l_sole_joint",
        "head": "HeadRollLink", "head_source": "HeadRollLink: the last link of the head chain "
        "(NeckYaw, NeckPitch, HeadPitch, HeadRoll)",
        "hand": "l_wrist", "knee": "LKneePitch", "knee_point": "LKneePitchLink",
        "hip_point": "LHipPitchLink", "ankle_point": "LAnklePitchLink", "hip": "LHipPitch",
        "ankle": "LAnklePitch", "toe": None,
        "reference": {"srdf": "romeo_description/srdf/romeo.srdf", "state": "half_sitting"}, "classes": _LEG,
    },
    "g1": {
        "file": "g1_description/urdf/g1_29dof_rev_1_0.urdf", "armature": 0.0,
        "sole": "left_ankle_roll_link", "sole_source": "g1_29dof_rev_1_0.urdf has no sole link: the foot's "
        "own link left_ankle_roll_link (its origin is on the ankle roll axis, above the sole)",
        "head": "head_link", "head_source": "head_link: a frame fixed to torso_link (the description's head)",
        "hand": "left_rubber_hand", "knee": "left_knee_joint", "knee_point": "left_knee_link",
        "hip_point": "left_hip_pitch_link", "ankle_point": "left_ankle_pitch_link",
        "hip": "left_hip_pitch_joint", "ankle": "left_ankle_pitch_joint", "toe": None,
        "reference": {"stated": {"left_hip_pitch_joint": -0.1, "right_hip_pitch_joint": -0.1,
                                 "left_knee_joint": 0.3, "right_knee_joint": 0.3,
                                 "left_ankle_pitch_joint": -0.2, "right_ankle_pitch_joint": -0.2},
                      "why": "example-robot-data ships no SRDF for G1: Unitree's default standing angles "
                             "(hip pitch -0.1, knee 0.3, ankle pitch -0.2 rad, every other joint 0)"},
        "classes": _LEG,
    },
    "simple_humanoid": {
        "file": "simple_humanoid_description/urdf/simple_humanoid.urdf", "armature": 0.0,
        "sole": "l_ankle", "sole_source": "simple_humanoid.urdf has no sole link: the foot's link l_ankle "
        "(moved by LLEG_ANKLE_R)",
        "head": "torso", "head_source": "the description has no head: torso, its topmost link (CHEST)",
        "hand": "l_wrist", "knee": "LLEG_KNEE", "knee_point": "LLEG_LINK4",
        "hip_point": "LLEG_LINK2", "ankle_point": "LLEG_LINK5", "hip": "LLEG_HIP_P",
        "ankle": "LLEG_ANKLE_P", "toe": None,
        "reference": {"srdf": "simple_humanoid_description/srdf/simple_humanoid.srdf", "state": "half_sitting"},
        "classes": (("ANKLE", "ankle"), ("KNEE", "knee"), ("HIP", "hip"), ("WAIST|CHEST", "torso"),
                    ("SHOULDER", "shoulder"), ("ELBOW", "elbow"), ("WRIST", "wrist")),
    },
    "paper": {
        "file": "builtin:humanoid_r_flat", "toe_file": "builtin:humanoid_r_toe", "armature": 0.0,
        "sole": "ankle_s", "sole_source": "the paper's right-support model (codegen/humanoid_model.py), "
        "foot flat: the supporting foot is the ground (left support is its mirror image, the same measures)",
        "head": "head", "head_source": "the paper's head point (its prior task, eq. 25)",
        "hand": "wrist_s", "knee": "q3", "knee_point": "knee_s",
        "hip_point": "hip_s", "ankle_point": "ankle_s", "hip": "q4", "ankle": "q2", "toe": "q1",
        "reference": {"stated": {"q2": -0.05, "q3": 0.1, "q4": 0.05, "q5": 0.05, "q6": 0.1, "q7": -0.05},
                      "why": "the humanoid study's upright posture (knees bent 0.1 rad; the straight posture "
                             "is degenerate for the DRM, docs/humanoid.md)"},
        # NOTES.md's numbering: q1 the support toe, q2..q4 the support ankle, knee, hip, q5..q7 the
        # floating hip, knee, ankle, q8 its toe, q9..q11 the trunk, q12..q17 the arms, q18 the neck
        "classes": (("^q[27]$", "ankle"), ("^q[36]$", "knee"), ("^q[45]$", "hip"), ("^q(9|10|11)$", "torso"),
                    ("^q(12|15)$", "shoulder"), ("^q(13|16)$", "elbow"), ("^q(14|17)$", "wrist")),
    },
}
DEFAULT_ROBOTS = tuple(ROBOTS)
# the paper's model: a link per joint, at its distal point (bindings.humanoid.measures.LINK_TIPS,
# the hand tips left out: they are no named points), keyed by the joint that moves it
PAPER_LINKS = {"q2": "knee_s", "q3": "hip_s", "q4": "pelvis", "q5": "knee_f", "q6": "ankle_f", "q7": "ball_f",
               "q8": "toe_f", "q9": "lumbar", "q10": "thorax", "q11": "neck", "q12": "elbow_s", "q13": "wrist_s",
               "q15": "elbow_f", "q16": "wrist_f", "q1": "ankle_s"}


def robots_dir() -> Path | None:
    """example-robot-data's robots/ folder (the pip package's cmeel prefix), or None."""
    for key in ("purelib", "platlib"):
        d = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    return None


# -- options --------------------------------------------------------------------------------------
OWN = (("humanoids_robots", "--humanoids-robots"), ("humanoids_hand", "--humanoids-hand"),
       ("humanoids_crouch_steps", "--humanoids-crouch-steps"), ("humanoids_crouch_max", "--humanoids-crouch-max"),
       ("humanoids_climb_steps", "--humanoids-climb-steps"), ("humanoids_rtol", "--humanoids-rtol"))


def add_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("humanoids (an atlas of real humanoids on one sole: runs only when named)")
    g.add_argument("--humanoids-robots", nargs="+", default=None, metavar="NAME",
                   help=f"robots, from {', '.join(ROBOTS)} (default all)")
    g.add_argument("--humanoids-hand", action="store_const", const=True, default=None,
                   help="the prior task is the head and the left hand (each robot's hand point), not the head alone")
    g.add_argument("--humanoids-crouch-steps", type=options.integer(2, 100), default=None, metavar="N",
                   help=f"crouch postures, the knee bent in N equal steps from the reference (default {CROUCH_STEPS})")
    g.add_argument("--humanoids-crouch-max", type=options.finite_float(0.0, 1.5, lo_open=True), default=None,
                   metavar="RAD", help=f"the crouch's last knee bend beyond the reference [rad] (default {CROUCH_MAX})")
    g.add_argument("--humanoids-climb-steps", type=options.integer(0, 100_000), default=None, metavar="N",
                   help=f"the knee's DRMM climb's iterations at most (default {CLIMB_STEPS})")
    g.add_argument("--humanoids-rtol", type=options.finite_float(0.0, 1.0, hi_open=True), default=None,
                   help="rank tolerance, in [0, 1) (default 1e-9)")


def given(args) -> list[str]:
    return [flag for name, flag in OWN if getattr(args, name, None) is not None]


def settings(args) -> dict:
    """The study's settings from the parsed options (OptionError for a bad robot list)."""
    def get(name, default):
        v = getattr(args, name, None)
        return default if v is None else v
    robots = list(get("humanoids_robots", DEFAULT_ROBOTS))
    for r in robots:
        if r not in ROBOTS:
            raise options.OptionError("--humanoids-robots", f"unknown robot {r!r}; choose from {', '.join(ROBOTS)}")
    options.unique("--humanoids-robots", robots, "robot", key=str)
    return {"robots": robots, "hand": bool(get("humanoids_hand", False)),
            "crouch_steps": int(get("humanoids_crouch_steps", CROUCH_STEPS)),
            "crouch_max": float(get("humanoids_crouch_max", CROUCH_MAX)),
            "climb_steps": int(get("humanoids_climb_steps", CLIMB_STEPS)),
            "rtol": float(get("humanoids_rtol", DEFAULT_RTOL))}


def validate(args) -> list[str]:
    s = settings(args)
    if robots_dir() is None and any(not ROBOTS[r]["file"].startswith("builtin:") for r in s["robots"]):
        raise options.OptionError("--humanoids-robots", "example-robot-data is not installed (pip install "
                                                       "example-robot-data): only the paper robot can run")
    return []


# -- a robot --------------------------------------------------------------------------------------
def load(name: str, toe: bool = False) -> Model:
    """The robot ``name`` re-rooted at its sole (the paper's model: its support model; ``toe``: the
    toe-contact one)."""
    spec = ROBOTS[name]
    f = spec["toe_file"] if toe else spec["file"]
    if f.startswith("builtin:"):
        return Model(f[len("builtin:"):])
    with warnings.catch_warnings():  # the reader's notes on rounding-sized inertia defects
        warnings.simplefilter("ignore")
        return Model.from_urdf(robots_dir() / f, root=spec["sole"], armature=spec["armature"])


def _ident(model: Model) -> dict:
    """original joint name -> the model's coordinate name (identity for a built-in model)."""
    man = getattr(model, "manifest", None)
    if not man:
        return {n: n for n in model.joint_names}
    return dict(man["notes"]["urdf"]["names"]["joints"])


def srdf_state(path: Path, state: str) -> dict:
    """{joint: value} of an SRDF group_state (single-valued joints only: a root joint is skipped)."""
    root = ET.parse(path).getroot()
    for gs in root.iter("group_state"):
        if gs.get("name") == state:
            out = {}
            for j in gs.iter("joint"):
                vals = (j.get("value") or "").split()
                if len(vals) == 1:
                    out[j.get("name")] = float(vals[0])
            return out
    raise ValueError(f"{path}: no group_state {state!r}")


def limits(model: Model) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([model._m.lower[i] for i in range(model.nv)])
    hi = np.array([model._m.upper[i] for i in range(model.nv)])
    return lo, hi


def reference(name: str, model: Model) -> tuple[np.ndarray, str, list]:
    """(q, where it comes from, joints of the source the model has no coordinate for)."""
    spec = ROBOTS[name]
    ref = spec["reference"]
    ident = _ident(model)
    if "srdf" in ref:
        values = srdf_state(robots_dir() / ref["srdf"], ref["state"])
        source = f"SRDF {ref['srdf']}, group_state {ref['state']}"
    else:
        values, source = ref["stated"], "stated: " + ref["why"]
    q = np.zeros(model.nv)
    unused = []
    for j, v in values.items():
        k = ident.get(j)
        if k in model.joint_names:
            q[model.joint_names.index(k)] = v
        else:
            unused.append(j)
    return q, source, unused


def _axis(model: Model, q: np.ndarray, point: str, joint: str) -> np.ndarray:
    """A joint's axis in world axes: its column of ``point``'s angular Jacobian (point moved by it)."""
    return model.jacobian(q, point, "wx wy wz".split())[:, model.joint_names.index(joint)]


def crouch_series(name: str, model: Model, q0: np.ndarray, steps: int, depth: float) -> dict:
    """The crouch rule: the support knee bent beyond the reference by ``depth`` k / (steps - 1),
    k = 0..steps-1, in the direction that lowers the head; the support ankle's and hip's
    pitch set so that (a) the three pitch rotations sum to none (the trunk keeps its orientation:
    s_a da + dk + s_h dh = 0, s the sign of each axis against the knee's) and (b) the head's
    horizontal position along the sagittal direction (perpendicular to the knee's axis) stays at
    its reference value: Newton on da. Returns the postures and what held."""
    spec = ROBOTS[name]
    head = spec["head"]
    ik, ih, ia = (model.joint_names.index(_ident(model)[spec[k]]) for k in ("knee", "hip", "ankle"))
    lo, hi = limits(model)
    kname, hname, aname = (model.joint_names[i] for i in (ik, ih, ia))
    ak = _axis(model, q0, head, kname)
    s_a = float(np.sign(_axis(model, q0, head, aname) @ ak))
    s_h = float(np.sign(_axis(model, q0, head, hname) @ ak))
    sag = np.cross(ak, [0.0, 0.0, 1.0])
    sag /= np.linalg.norm(sag)
    h0 = float(sag @ model.forward_kinematics(q0)[head])

    def solve(dk):
        def posture(da):
            q = q0.copy()
            q[ik] += dk
            q[ia] += da
            q[ih] += -(s_a * da + dk) / s_h
            return q
        da = 0.0
        for _ in range(30):
            q = posture(da)
            f = float(sag @ model.forward_kinematics(q)[head]) - h0
            if abs(f) < 1e-12:
                break
            J = model.jacobian(q, head, "xyz")
            dfd = float(sag @ (J[:, ia] - J[:, ih] * s_a / s_h))
            if dfd == 0.0:
                break
            da -= f / dfd
        return posture(da)
    # the knee bends the way that lowers the head (decided at the first step)
    first = depth / (steps - 1)
    z = {sign: model.forward_kinematics(solve(sign * first))[head][2] for sign in (1.0, -1.0)}
    flex = 1.0 if z[1.0] <= z[-1.0] else -1.0
    Q = [solve(flex * depth * k / (steps - 1)) for k in range(steps)]
    err = [abs(float(sag @ model.forward_kinematics(q)[head]) - h0) for q in Q]
    ok = [bool(np.all(q >= lo) and np.all(q <= hi)) for q in Q]
    return {"knee_bend_rad": [depth * k / (steps - 1) for k in range(steps)], "knee_direction": flex,
            "Q": np.array(Q), "within_limits": ok, "head_sagittal_error_m": err,
            "signs": {"ankle": s_a, "hip": s_h}, "sagittal": sag.tolist()}


def link_points(name: str, model: Model) -> dict:
    """{point: the original name of the joint that moves its body}: a point per moving body (the
    body's own link origin; the paper's model: each link's distal point)."""
    if ROBOTS[name]["file"].startswith("builtin:"):
        return {p: j for j, p in PAPER_LINKS.items() if j in model.joint_names and p in model.points}
    man = model.manifest
    orig = {v: k for k, v in man["notes"]["urdf"]["names"]["joints"].items()}
    out = {}
    for j in man.get("tree_joints") or man["joints"]:
        if j["child"] in model.points and j["child"] not in out:
            out[j["child"]] = orig.get(j["name"], j["name"])
    return out


def classify(name: str, joint: str) -> str:
    for pat, cls in ROBOTS[name]["classes"]:
        if re.search(pat, joint, re.IGNORECASE):
            return cls
    return "other"


def scales(name: str, model: Model) -> dict:
    """The normalisation: leg length L (hip -> knee -> ankle -> sole at q = 0, the support leg's
    joint points) and mass m (what the model moves); a semi-axis s [m/s^2 per N m] becomes
    s m L (accelerations in g per torque in m g L), an RME's s [m per rad] s / L."""
    spec = ROBOTS[name]
    P = model.forward_kinematics(np.zeros(model.nv))
    hip, knee, ankle = (P[spec[k]] for k in ("hip_point", "knee_point", "ankle_point"))
    L = float(np.linalg.norm(hip - knee) + np.linalg.norm(knee - ankle) + np.linalg.norm(ankle))
    m = float(model.total_mass)
    return {"leg_length_m": L, "mass_kg": m, "drm_factor": m * L, "rme_factor": 1.0 / L}


def _prior(model: Model, q: np.ndarray, spec: dict, hand: bool) -> np.ndarray:
    Jh = model.jacobian(q, spec["head"], "xyz")
    if hand:
        Jh = np.vstack([Jh, model.jacobian(q, spec["hand"], "xyz")])
    return Jh


def _entry(e, factor: float) -> dict:
    r = int(e.rank)
    sv = [float(s) for s in e.singular_values[:r]]
    return {"rank": r, "measure": float(e.measure), "volume": float(e.volume), "singular_values": sv,
            "semi_axes": [(e.singular_values[i] * e.axes[:, i]).tolist() for i in range(r)],
            "measure_normalised": float(e.measure) * factor ** r, "volume_normalised": float(e.volume) * factor ** r}


def measure_posture(name: str, model: Model, q: np.ndarray, st: dict, links: dict, sc: dict,
                    matrices: bool = False) -> dict:
    """Every link point's DRM, RME and DME at q (the prior task: the head, and the hand if asked),
    the DRMSI (unit and hundredfold weights, raw and normalised) and each class's share."""
    spec = ROBOTS[name]
    M = model.mass_matrix(q)
    Jh = _prior(model, q, spec, st["hand"])
    P = model.forward_kinematics(q)
    rtol = st["rtol"]
    f, fr = sc["drm_factor"], sc["rme_factor"]
    table, mats = {}, {}
    for p, joint in links.items():
        if p in (spec["head"], spec["hand"] if st["hand"] else None):
            continue
        Jj = model.jacobian(q, p, "xyz")
        d = drm(M, Jj, Jh, rtol)
        table[p] = {"joint": joint, "class": classify(name, joint), "position": P[p].tolist(),
                    "drm": _entry(d, f), "dme": _entry(dme(M, Jj, rtol), f), "rme": _entry(rme(Jj, Jh, rtol), fr)}
        mats[p] = d.matrix
    drmsi = {}
    for scheme in WEIGHTS:
        for norm in ("", "_normalised"):
            drmsi[scheme + norm] = float(sum(weight(t["drm"]["rank"], scheme) * t["drm"]["volume" + norm]
                                             for t in table.values()))
            # the body's links alone: fingers, grippers, the head and sensor frames ("other") left out
            drmsi[scheme + norm + "_classed"] = float(sum(weight(t["drm"]["rank"], scheme) * t["drm"]["volume" + norm]
                                                          for t in table.values() if t["class"] != "other"))
    share = {}
    for scheme in WEIGHTS:
        tot = drmsi[scheme]
        share[scheme] = {c: (float(sum(weight(t["drm"]["rank"], scheme) * t["drm"]["volume"]
                                       for t in table.values() if t["class"] == c)) / tot if tot > 0 else 0.0)
                         for c in CLASSES}
    out = {"q": q.tolist(), "links": table, "drmsi": drmsi, "class_share": share,
           "head": P[spec["head"]].tolist()}
    if matrices:  # for the figure (left out of summary.json)
        out["matrices"] = {p: m.tolist() for p, m in mats.items()}
        out["positions"] = {p: v.tolist() for p, v in P.items()}
        out["segments"] = segments(name, model, q, P)
    return out


def segments(name: str, model: Model, q: np.ndarray, P: dict) -> list:
    """The skeleton at q as [[a, b], ...] world points: the kinematic tree's parent -> child body
    origins (bindings.figures.robot.skeleton), or the paper model's drawn segments."""
    if ROBOTS[name]["file"].startswith("builtin:"):
        from ..figures.drawing import SEGMENTS
        return [[P[a].tolist(), P[b].tolist()] for a, b in SEGMENTS if a in P and b in P]
    from ..figures.robot import skeleton
    nodes, segs = skeleton(model.manifest, model.points, model.point_positions(q), model.link_poses(q))
    return [[np.asarray(nodes[a]).tolist(), np.asarray(nodes[b]).tolist()] for a, b in segs]


def _knee(model: Model, q: np.ndarray, spec: dict, st: dict) -> dict:
    M = model.mass_matrix(q)
    d = drm(M, model.jacobian(q, spec["knee_point"], "xyz"), _prior(model, q, spec, st["hand"]), st["rtol"])
    return {"rank": int(d.rank), "drmm": float(d.measure), "singular_values": [float(s) for s in d.singular_values]}


def study_robot(name: str, st: dict) -> dict:
    """One robot's whole study (a chunk): the reference posture, the crouch series, the knee's
    ranks foot flat and on the toe, the climb. A robot that fails to load is a result saying why."""
    spec = ROBOTS[name]
    t0 = time.perf_counter()
    out = {"robot": name, "file": spec["file"], "sole": spec["sole"], "sole_source": spec["sole_source"],
           "head": spec["head"], "head_source": spec["head_source"], "armature": spec["armature"],
           "prior_task": f"{spec['head']} position" + (f" and {spec['hand']} position" if st["hand"] else "")}
    try:
        model = load(name)
    except (ValueError, OSError, DrmError) as exc:
        out["error"] = f"does not load: {str(exc).splitlines()[0]}"
        return out
    out.update(nv=model.nv, points=len(model.points), model=model.name)
    q0, source, unused = reference(name, model)
    lo, hi = limits(model)
    out["reference"] = {"source": source, "q": dict(zip(model.joint_names, q0.tolist())),
                        "within_limits": bool(np.all(q0 >= lo) and np.all(q0 <= hi)),
                        "joints_outside_limits": {n: [float(x), float(a), float(b)] for n, x, a, b in
                                                  zip(model.joint_names, q0, lo, hi) if not a <= x <= b},
                        "source_joints_not_coordinates": unused}
    links = link_points(name, model)
    sc = scales(name, model)
    out["scales"] = sc
    try:
        out["posture"] = measure_posture(name, model, q0, st, links, sc, matrices=True)
    except DrmError as exc:
        out["error"] = f"the reference posture cannot be measured: {exc}"
        return out
    cs = crouch_series(name, model, q0, st["crouch_steps"], st["crouch_max"])
    series = []
    for q in cs["Q"]:
        try:
            series.append(measure_posture(name, model, q, st, links, sc))
        except DrmError as exc:  # M not definite there: a result saying so
            series.append({"error": str(exc), "drmsi": dict.fromkeys(out["posture"]["drmsi"]), "links": {},
                           "head": model.forward_kinematics(q)[spec["head"]].tolist()})
    out["crouch"] = {"rule": crouch_series.__doc__.split("Returns")[0].strip(),
                     "knee_bend_rad": cs["knee_bend_rad"], "knee_direction": cs["knee_direction"],
                     "within_limits": cs["within_limits"], "head_sagittal_error_m": cs["head_sagittal_error_m"],
                     "head_drop_m": [series[0]["head"][2] - s["head"][2] for s in series],
                     "drmsi": {k: [s["drmsi"][k] for s in series] for k in series[0]["drmsi"]},
                     "q": cs["Q"].tolist(),
                     "knee": [{"rank": s["links"].get(spec["knee_point"], {}).get("drm", {}).get("rank"),
                               "drmm": s["links"].get(spec["knee_point"], {}).get("drm", {}).get("measure")}
                              for s in series],
                     "errors": [s.get("error") for s in series],
                     "links_drmm": {p: [s["links"].get(p, {}).get("drm", {}).get("measure") for s in series]
                                    for p in out["posture"]["links"]}}
    # the knee observation: foot flat (the sole welded) and, where there is a toe joint, on the toe
    knee = {"point": spec["knee_point"], "flat": _knee(model, q0, spec, st)}
    if spec["toe"] is None:
        knee["toe"] = None
        knee["toe_note"] = "no toe joint in the description: the toe contact cannot be modelled"
    else:
        mt = load(name, toe=True)
        qt = np.zeros(mt.nv)
        for i, j in enumerate(model.joint_names):
            qt[mt.joint_names.index(j)] = q0[i]
        knee["toe"] = _knee(mt, qt, spec, st)
        knee["toe_note"] = f"the toe joint {spec['toe']} free (passive), at 0 rad"
    out["knee"] = knee
    out["climb"] = _climb(model, q0, spec, st, name)
    out["seconds"] = time.perf_counter() - t0
    return out


def tree_twin(name: str) -> tuple[Model, str]:
    """A built-in model's twin on the runtime's tree loops, which have the climb's gradient: its
    description (codegen.humanoid_model) exported to URDF and read by Model.from_urdf, each named
    point added under the prefix returned (the same M and J to rounding: tests/sweep/test_humanoids.py)."""
    import tempfile

    from codegen import humanoid_model as HM
    from codegen.urdf import write_urdf

    model = ROBOTS[name]["file"][len("builtin:"):]
    rb = HM.build("right", "flat" if model.endswith("flat") else "toe")
    with tempfile.TemporaryDirectory() as d:
        path = write_urdf(rb, Path(d) / f"{model}.urdf")
        twin = Model.from_urdf(path, points={"p_" + p.name: (p.link, tuple(p.offset)) for p in rb.points})
    return twin, "p_"


def _climb(model: Model, q0: np.ndarray, spec: dict, st: dict, name: str = "") -> dict:
    prefix, note = "", None
    if spec["file"].startswith("builtin:"):  # the compiled built-in has no gradient kernels
        model, prefix = tree_twin(name)
        note = ("on the built-in model's twin read from its exported URDF (Model.from_urdf: the runtime's tree "
                "loops, which have the gradient; the built-in model has no gradient kernels)")
    lo, hi = limits(model)
    qs = np.clip(q0, lo, hi)
    head, knee = prefix + spec["head"], prefix + spec["knee_point"]
    held = [(head, "xyz")] + ([(prefix + spec["hand"], "xyz")] if st["hand"] else [])
    try:
        c = climb(model, qs, knee, head, held=held, rows_j="xyz", rows_n="xyz",
                  kind="drmm", iterations=st["climb_steps"], rtol=st["rtol"])
    except DrmError as exc:  # a rank change at the start: no gradient
        return {"status": str(exc), "clipped_start": bool(np.any(qs != q0))}
    qe = c.Q[-1]
    P0, P1 = model.forward_kinematics(c.Q[0])[head], model.forward_kinematics(qe)[head]
    return {"status": "ok", "note": note, "held": ", ".join(f"{p} {r}" for p, r in held), "steps": int(c.steps),
            "drmm_start": float(c.measure[0]), "drmm_end": float(c.measure[-1]),
            "max_drift_m": float(c.drift.max()), "head_moved_m": float(np.linalg.norm(P1 - P0)),
            "end_within_limits": bool(np.all(qe >= lo) and np.all(qe <= hi)),
            "joints_at_limit": [n for n, x, a, b in zip(model.joint_names, qe, lo, hi)
                                if x <= a + 1e-3 or x >= b - 1e-3],
            "clipped_start": bool(np.any(qs != q0)), "q_end": qe.tolist()}


# -- the study ------------------------------------------------------------------------------------
def _summary(results: list, st: dict, seconds: float) -> dict:
    return {
        "study": "humanoids", "settings": st, "seconds": seconds,
        "definitions": {
            "drm": "A_j = J_j M^-1 (I - B+ B), B = J_h M^-1 (eq. 15), J_j: the link point's position rows",
            "dme": "J_j M^-1 (eq. 8)", "rme": "J_j (I - J_h+ J_h)",
            "measure": "product of the nonzero singular values (DRMM, eq. 23)",
            "volume": "rank-dimensional volume: 2 s1, pi s1 s2, 4/3 pi s1 s2 s3",
            "drmsi": "eq. 24 over each robot's link points (a point per moving body), a_j = 1 (unit) or "
                     "100^rank_j (hundredfold); *_classed: the links of the seven classes only (no 'other')",
            "normalised": "a DRM/DME semi-axis s [m/s^2 per N m] times m L (accelerations in g, torques in "
                          "m g L: m the mass the model moves, L the support leg's length); an RME's s / L; "
                          "a rank-r measure or volume times the factor^r",
            "class": "the class of the joint that moves the link's body in the re-rooted tree",
        },
        "robots": {r["robot"]: r for r in results},
        "files": ["summary.json"],
    }


def _public(res: dict) -> dict:
    r = json.loads(json.dumps(res))
    if "posture" in r:
        r["posture"].pop("matrices", None)
        r["posture"].pop("positions", None)
        r["posture"].pop("segments", None)
    return r


def write(d: Path, results: list, st: dict, seconds: float) -> dict:
    """summary.json and the figures into ``d``."""
    from ..figures import humanoids as figures

    summary = _summary([_public(r) for r in results], st, seconds)
    files = []
    for r in results:
        if "error" in r:
            continue
        fig = f"posture_{r['robot']}.png"
        figures.draw_posture(d / fig, r)
        files.append(fig)
    figures.draw_drmsi(d / "drmsi_crouch.png", results)
    figures.draw_shares(d / "class_share.png", results)
    files += ["drmsi_crouch.png", "class_share.png"]
    summary["figures"] = files
    summary["files"] += files
    output.write_json(d / "summary.json", summary)
    return summary


def run(out_dir: Path, args) -> dict:
    st = settings(args)
    quiet = bool(getattr(args, "quiet", False))
    t0 = time.perf_counter()
    results = []
    with progress(total=len(st["robots"]), desc="humanoids", unit="robot", disable=quiet) as bar:
        for name in st["robots"]:
            results.append(study_robot(name, st))
            bar.update(1)
    d = Path(out_dir) / "humanoids"
    with output.staged_folder(d, KIND, LEGACY) as tmp:
        summary = write(tmp, results, st, time.perf_counter() - t0)
    report(summary, d)
    return summary


def report(summary: dict, d: Path) -> None:
    print(f"humanoids ({len(summary['robots'])} robots, {summary['seconds']:.1f} s):")
    for name, r in summary["robots"].items():
        if "error" in r:
            print(f"  {name:16s} {r['error']}")
            continue
        k, c = r["knee"], r["climb"]
        climb_txt = (f"climb {c['drmm_start']:.3g} -> {c['drmm_end']:.3g} in {c['steps']} steps"
                     if c.get("status") == "ok" else f"climb: {c['status']}")
        print(f"  {name:16s} nv {r['nv']:2d}, DRMSI {r['posture']['drmsi']['unit']:.4g} "
              f"(normalised {r['posture']['drmsi']['unit_normalised']:.4g}), knee rank {k['flat']['rank']} flat"
              f"{'' if k['toe'] is None else ', ' + str(k['toe']['rank']) + ' on the toe'}, {climb_txt}")
    print(f"  wrote {d}/")


# -- the chunked run: a robot a chunk --------------------------------------------------------------
def in_process(args) -> None:
    return None


def chunked_checks(args, given) -> None:
    """Every option of this study applies to its chunked run."""


def chunk(names: list, st: dict):
    import pyarrow as pa
    rows = [json.dumps(study_robot(n, st)) for n in names]
    return pa.Table.from_arrays([pa.array(list(names), type=pa.string()), pa.array(rows, type=pa.string())],
                                names=["robot", "result"])


def plan(args) -> chunked.Plan:
    st = settings(args)
    size = args.chunk or CHUNK
    robots = st["robots"]
    inputs = dict(st, chunk=size)
    tasks = [((s, e), chunk, (robots[s:e], st)) for s, e in chunked.spans(len(robots), size)]

    def derive(folder: Path, tables: list, elapsed: float, shown: Path | None = None) -> dict:
        import pyarrow as pa
        results = [json.loads(r) for r in pa.concat_tables(tables).column("result").to_pylist()]
        summary = write(folder, results, st, elapsed)
        report(summary, shown or folder)
        return summary
    return chunked.Plan("humanoids", KIND, inputs, tasks, derive, lambda inp: {"robots": robots[inp[0]:inp[1]]})
