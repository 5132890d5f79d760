"""The paper's 18-DOF humanoid (Section III, Fig. 8, Table I) as a fixed-base tree rooted at the
supporting foot's toe link.

Every choice the paper leaves open is written down in docs/humanoid.md; in short:

- World frame: x forward, y left, z up, gravity -z; the origin is on the ground under the middle of
  the pelvis in the zero posture. The zero posture is standing straight, every link frame aligned
  with the world (every joint's ``rpy`` is zero), feet parallel, arms hanging.
- Right support (``support="right"``): the supporting leg is the right one (y = -0.135); left
  support is its mirror image in the x-z plane, with every joint axis kept in the same world
  direction, so q_left = S q_right with S = -1 on the roll joints (q10, q11) and +1 elsewhere
  (``mirror_signs``). The paper's eq. (27) (tau_w11 flips sign with the supporting leg) is that S.
- Joint numbering is the paper's: q1 supporting toe (passive), q2..q4 supporting ankle, knee, hip;
  q5..q8 floating hip, knee, ankle, toe; q9 trunk pitch, q10 trunk roll, q11 waist roll; q12..q14
  the supporting-side arm (shoulder, elbow, wrist), q15..q17 the floating-side arm; q18 neck pitch.
  Link i is joint i's child (link 18, the head, has the neck as its origin).
- Every leg, arm, trunk-pitch and neck joint is a pitch joint; the trunk has two roll joints. The
  signs are anatomical and the same for both legs, so that a support swap is a pure permutation of
  coordinates (``swap_permutation``): positive = hip flexion, knee flexion, ankle plantarflexion,
  toe plantarflexion (so heel-off is q1 < 0), trunk and neck flexion, shoulder/elbow/wrist
  flexion; positive q5 swings the floating leg forward (eq. 26), positive roll (q10, q11) leans the
  upper body to the right (rotation about +x).
- Links are uniform boxes (``box_inertia``); the foot's 1.1 kg is one uniform box from heel to toe
  tip (0.22 m long, 0.09 m wide, 0.07 m tall = ankle height) cut at the toe joint 0.04 m behind
  the toe tip: 0.9 kg heel-to-ball ("foot") and 0.2 kg toe. The toe joint's axis lies on the sole.

Variants:

- ``toe`` (18 DOF, q = [q1..q18]): the supporting toe link is the world; only toe contact.
- ``flat`` (17 DOF, q = [q2..q18]): the toe joint is locked at q1 = 0, the supporting foot is the
  world.
- ``extended`` (22 DOF, q = [tx, ty, tz, ry, q1..q18]): the supporting toe link is a free body in
  the sagittal plane and beside it: it translates along world x, y, z from its nominal place and
  pitches about +y through its origin, the toe joint on the sole (prismatic and revolute root
  joints, massless intermediate links), for the walker's contacts, slipping, lift-off and impacts.
  No roll or yaw: every leg joint is a pitch joint and the pelvis only pitches relative to the
  supporting leg, so neither foot can roll or yaw relative to the other; the robot's roll and yaw
  are held by the ground (a foot twisting about the vertical or rolling about its edge is not
  modelled).
- ``free`` (24 DOF, q = [tx, ty, tz, rz, ry, rx, q1..q18]): the supporting toe link free in all six
  coordinates: the translations, then yaw about z, pitch about y and roll about x (R = Rz Ry Rx),
  nothing locked; each foot touches the ground at its sole's corners (heel and ball, inner and
  outer edge, FOOT_WIDTH apart) and its toe tip, so the ground supplies a roll or yaw moment only
  through those points' forces.
- ``free_roll`` (26 DOF, q = [tx, ty, tz, rz, ry, rx, q1, q2r, q2..q7, q7r, q8..q18]): the free
  model plus an ankle roll joint on each leg (the paper's robot has none): q2r between the
  supporting foot and its ankle pitch q2, q7r between the floating ankle pitch q7 and its foot,
  each about +x through the ankle (the pitch axis's point), the pitch joint and the roll joint
  joined by a massless link (the talus); + = the foot turns about +x relative to the shank on both
  legs, so the swap relabels q2r <-> q7r and the mirror negates them, like the trunk rolls. With
  q2r = q7r = 0 it is the free model.

The reduced models are sub-blocks of the extended one at zero root pitch: M_toe(q) =
M_ext(t, 0, q)[4:, 4:] for any t,
M_flat(q2..) = M_toe(0, q2..)[1:, 1:], and likewise g, J, J'q' and h (at any root velocity; for
the flat model at q1' = 0).
A fixed-base model has no root link, so ``Robot.total_mass`` (and the ``com`` kernel) count the
moving links only: 63.8 kg (extended), 63.6 kg (toe: without the supporting toe link), 62.7 kg
(flat: without the supporting foot and toe).
"""
from __future__ import annotations

import math

import numpy as np

from .robot import Joint, Link, Point, Robot, box_inertia

# -- Table I: length [m], mass [kg], viscous friction of the link's joint [N m s/rad] -------------
TABLE_I = {
    "head": (0.24, 4.5, 0.5),
    "upper_body": (0.41, 21.5, 10.0),
    "middle_body": (0.1, 2.0, 10.0),
    "lower_body": (0.1, 2.0, 10.0),
    "upper_arm": (0.31, 2.3, 0.03),
    "lower_arm": (0.24, 1.4, 1.0),
    "hand": (0.18, 0.4, 2.0),
    "waist": (0.27, 2.0, 10.0),
    "upper_leg": (0.38, 7.3, 10.0),
    "lower_leg": (0.40, 3.4, 10.0),
    "foot": (0.07, 1.1, 10.0),
}
HEIGHT = 1.7
TOTAL_MASS = 63.8

# -- what the paper leaves open (docs/humanoid.md) ---------------------------------------------------
ANKLE_HEIGHT = TABLE_I["foot"][0]  # 0.07: the foot's "length" is the ankle height
HIP_HALF = TABLE_I["waist"][0] / 2.0  # 0.135: the waist's 0.27 is the hip-to-hip width
HEEL_BACK = 0.05  # heel behind the ankle
BALL_FORWARD = 0.13  # toe joint ahead of the ankle
TOE_LENGTH = 0.04  # toe tip ahead of the toe joint
FOOT_LENGTH = HEEL_BACK + BALL_FORWARD + TOE_LENGTH  # 0.22
FOOT_WIDTH = 0.09
# a uniform foot box cut at the toe joint: masses in proportion to length (1.1 x 0.04 / 0.22)
TOE_MASS = round(TABLE_I["foot"][1] * TOE_LENGTH / FOOT_LENGTH, 12)  # 0.2
HEEL_MASS = round(TABLE_I["foot"][1] - TOE_MASS, 12)  # 0.9
SHOULDER_HALF = 0.19  # shoulder joints 0.19 m either side of the mid-sagittal plane
SHOULDER_DROP = 0.05  # ... and 0.05 m below the neck
HEAD_POINT = 0.12  # the "head" point: the head's centre (its COM), 0.12 m above the neck

# joint ranges [rad] (docs/humanoid.md, "Joint ranges"; the paper gives none): the walker's hard
# stops. The toe joints (passive, the same hardware on both feet) bend the toe up by at most
# -TOE_RANGE[0] relative to the foot (heel-off) and curl it down by TOE_RANGE[1]; the knees do not
# hyperextend.
TOE_RANGE = (-0.54, 0.5)
KNEE_RANGE = (0.0, 2.5)
# the ankle rolls (variant free_roll): 0.35 rad (20 degrees) either way, about a human ankle's
# inversion and eversion together; symmetric so the mirror keeps it (docs/humanoid.md)
ANKLE_ROLL_RANGE = (-0.35, 0.35)
JOINT_RANGES = {"q1": TOE_RANGE, "q8": TOE_RANGE, "q3": KNEE_RANGE, "q6": KNEE_RANGE,
                "q2r": ANKLE_ROLL_RANGE, "q7r": ANKLE_ROLL_RANGE}

# -- the walker's defaults (runtime/walker.h's drm_walker_defaults, emitted into the walker table;
# drm_walker_default_params copies them): the paper's controller (Section IV, eqs. 25-27) and, where
# the paper is silent, this project's settings (docs/walker.md, "Controller": rounded from a search)
# the lifting gains K_z the paper walks with (Section V-B), and what it reports at the first
PAPER_GAINS = (1100.0, 950.0, 900.0)
PAPER_WALK = {"stride_m": 0.43, "speed_kmh": 2.15, "limit_cycle_step": 21}
WALK_KP = (20.0, 290.0, PAPER_GAINS[0])  # K_p = diag(kx, ky, kz) on the head's position error [N/m] (eq. 25)
WALK_AMP_F5 = 20.0  # tau_f5's amplitude on the floating hip [N m] (eq. 26)
WALK_AMP_W11 = 50.0  # tau_w11's amplitude on the waist roll [N m] (eq. 27; its sign is the side's)
WALK_PERIOD = 1.85  # the period of tau_f5 and tau_w11 [s] (eqs. 26-27)
WALK_MU = 0.7  # Coulomb friction, static = kinetic (the paper's; docs/walker.md, "Contact")
WALK_DT_CONTROL = 3e-3  # the zero-order-hold control period [s] (the paper's 3 ms sampling)
WALK_V_D = 0.62  # the head target's forward speed [m/s] ("Controller": a setting, not a result)
WALK_HEAD_X0 = 0.0  # the clock target's x at t = 0, true world [m]: the origin, under the pelvis
WALK_HEAD_Y = 0.0  # the head target's y, true world [m]: the mid-sagittal plane (y_d = 0)
WALK_HEAD_Z = 2.16  # the head target's height [m]: above the head, so the target lifts ("visual lifting")
WALK_HEAD_MIN_Z = 1.0  # a head below this is a fall [m]: nothing but the feet touches the floor ("Not done")
WALK_TARGET = "step"  # x_d restarts at each swap, like eqs. (26)-(27) ("Controller": the head target)
WALK_TARGET_LEAD = 0.70  # the step target's lead over the head at each swap [m] ("Controller")
WALK_RESYNC_AT_SWAP = True  # a control period ends at a swap: a step depends only on the state after it
WALK_SWAP_RULE = "flat"  # the support passes when the landing foot is flat ("The support swap")
# the added swing-foot clearance ("Controller", "Added mechanisms"): the swing knee's and ankle's
# torques, phased like eq. (26) and with its period, and the passive ankle and trunk springs
WALK_AMP_F6 = 25.2  # the swing knee's torque amplitude [N m]
WALK_PERIOD_F6 = WALK_PERIOD  # the swing torques' period [s]: eq. (26)'s
WALK_PHASE_F6 = 0.48  # the swing knee's phase [rad]
WALK_AMP_F7 = 23.5  # the swing ankle's torque amplitude [N m]
WALK_PHASE_F7 = math.pi  # the swing ankle's phase [rad]: against the knee's cosine
WALK_K_ANKLE = 44.0  # the ankles' return spring [N m/rad]
WALK_ANKLE_REST = -0.07  # the ankles' spring rest angle [rad]
WALK_K_TRUNK = 117.0  # the trunk pitch joint's spring [N m/rad]
# the start ("Controller": a setting, at rest, right foot flat): a crouch a with a level pelvis
# (q2 = -a, q3 = 2a, q4 = a), the floating leg behind (hip q5, knee q6), its foot off the ground:
# the posture just after the rear leg's toe-off. Each named value, and the coordinates it sets
# with their factors (q0 = the sum of value x factor)
WALK_START = {
    "crouch": (0.21, {"q2": -1.0, "q3": 2.0, "q4": 1.0}),
    "hip_f": (-0.20, {"q5": 1.0}),
    "knee_f": (0.72, {"q6": 1.0}),
}

# box cross-sections (depth x, width y) of the links whose length is along z
SECTION = {
    "head": (0.18, 0.16),
    "upper_body": (0.20, 0.32),
    "middle_body": (0.18, 0.28),
    "lower_body": (0.18, 0.28),
    "upper_arm": (0.08, 0.08),
    "lower_arm": (0.07, 0.07),
    "hand": (0.08, 0.03),
    "upper_leg": (0.12, 0.12),
    "lower_leg": (0.09, 0.09),
}
WAIST_SECTION = (0.12, 0.10)  # depth x, height z of the hip-to-hip bar

X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
NY = (0.0, -1.0, 0.0)

VARIANTS = ("toe", "flat", "extended", "free", "free_roll")
# the variants whose root is free in all six coordinates, the soles' corners their contacts
FREE_VARIANTS = ("free", "free_roll")
# the contact points' parts and edges (runtime/walker.h's contact_part, contact_edge)
PARTS = ("heel", "ball", "toe")
EDGES = ("mid", "in", "out")
SUPPORTS = ("right", "left")

# the 18 paper joints: name, role, axis (in the link frames, world-aligned at zero posture)
PAPER_JOINTS = (
    ("q1", "supporting toe (passive); + = toe plantarflexion, heel-off is q1 < 0", NY),
    ("q2", "supporting ankle; + = plantarflexion (shank tilts back)", NY),
    ("q3", "supporting knee; + = flexion", NY),
    ("q4", "supporting hip; + = flexion (pelvis tilts forward on the thigh)", Y),
    ("q5", "floating hip; + = flexion (steps the leg forward, eq. 26)", NY),
    ("q6", "floating knee; + = flexion", Y),
    ("q7", "floating ankle; + = plantarflexion", Y),
    ("q8", "floating toe; + = toe plantarflexion", Y),
    ("q9", "trunk pitch (pelvis - lower body); + = forward bend", Y),
    ("q10", "trunk roll (lower - middle body); + = lean right", X),
    ("q11", "waist roll (middle - upper body); + = lean right", X),
    ("q12", "supporting-side shoulder pitch; + = flexion (arm forward)", NY),
    ("q13", "supporting-side elbow; + = flexion", NY),
    ("q14", "supporting-side wrist; + = flexion (hand forward)", NY),
    ("q15", "floating-side shoulder pitch; + = flexion", NY),
    ("q16", "floating-side elbow; + = flexion", NY),
    ("q17", "floating-side wrist; + = flexion", NY),
    ("q18", "neck pitch; + = nod forward", Y),
)
ROLL_JOINTS = ("q10", "q11")
# the ankle roll joints (variant free_roll): name, role, axis; each sits beside its leg's ankle
# pitch joint, on the foot's side of it (the child of the pitch joint's talus link on the floating
# leg, the parent of it on the supporting leg), so both measure the foot relative to the shank
ANKLE_ROLL_JOINTS = (
    ("q2r", "supporting ankle roll (free_roll); + = the foot turns about +x relative to the shank", (-1.0, 0.0, 0.0)),
    ("q7r", "floating ankle roll (free_roll); + = the foot turns about +x relative to the shank", X),
)
# a support swap's relabelling by name: each leg and arm joint trades with its twin on the other
# side (the trunk and neck keep theirs)
SWAP_PARTNER = {a: b for x, y in (("q1", "q8"), ("q2", "q7"), ("q3", "q6"), ("q4", "q5"), ("q12", "q15"),
                                  ("q13", "q16"), ("q14", "q17"), ("q2r", "q7r")) for a, b in ((x, y), (y, x))}


def _box_link(name: str, key: str, com) -> Link:
    length, mass, _ = TABLE_I[key]
    dx, dy = SECTION[key]
    return Link(name, mass, com, box_inertia(mass, (dx, dy, length)))


def _links(s: float) -> dict[str, Link]:
    """Every physical link; ``s`` = -1 (right support) or +1 (left): the supporting side's y sign."""
    L = {k: TABLE_I[k][0] for k in TABLE_I}
    heel_len = HEEL_BACK + BALL_FORWARD
    heel_mid = round(BALL_FORWARD - heel_len / 2, 12)  # the heel part's centre, ahead of the ankle
    links = {
        # the supporting foot's frame is at its toe joint (the ball, on the sole)
        "toe_s": Link("toe_s", TOE_MASS, (TOE_LENGTH / 2, 0.0, ANKLE_HEIGHT / 2),
                      box_inertia(TOE_MASS, (TOE_LENGTH, FOOT_WIDTH, ANKLE_HEIGHT))),
        "foot_s": Link("foot_s", HEEL_MASS, (-heel_len / 2, 0.0, ANKLE_HEIGHT / 2),
                       box_inertia(HEEL_MASS, (heel_len, FOOT_WIDTH, ANKLE_HEIGHT))),
        "shank_s": _box_link("shank_s", "lower_leg", (0.0, 0.0, L["lower_leg"] / 2)),
        "thigh_s": _box_link("thigh_s", "upper_leg", (0.0, 0.0, L["upper_leg"] / 2)),
        # the hip-to-hip bar; frame at the supporting hip
        "waist": Link("waist", TABLE_I["waist"][1], (0.0, -s * HIP_HALF, 0.0),
                      box_inertia(TABLE_I["waist"][1], (WAIST_SECTION[0], L["waist"], WAIST_SECTION[1]))),
        "thigh_f": _box_link("thigh_f", "upper_leg", (0.0, 0.0, -L["upper_leg"] / 2)),
        "shank_f": _box_link("shank_f", "lower_leg", (0.0, 0.0, -L["lower_leg"] / 2)),
        # the floating foot's frame is at its ankle
        "foot_f": Link("foot_f", HEEL_MASS, (heel_mid, 0.0, -ANKLE_HEIGHT / 2),
                       box_inertia(HEEL_MASS, (heel_len, FOOT_WIDTH, ANKLE_HEIGHT))),
        "toe_f": Link("toe_f", TOE_MASS, (TOE_LENGTH / 2, 0.0, ANKLE_HEIGHT / 2),
                      box_inertia(TOE_MASS, (TOE_LENGTH, FOOT_WIDTH, ANKLE_HEIGHT))),
        "lower_body": _box_link("lower_body", "lower_body", (0.0, 0.0, L["lower_body"] / 2)),
        "middle_body": _box_link("middle_body", "middle_body", (0.0, 0.0, L["middle_body"] / 2)),
        "upper_body": _box_link("upper_body", "upper_body", (0.0, 0.0, L["upper_body"] / 2)),
        "head": _box_link("head", "head", (0.0, 0.0, L["head"] / 2)),
    }
    for side in ("s", "f"):
        links[f"upper_arm_{side}"] = _box_link(f"upper_arm_{side}", "upper_arm", (0.0, 0.0, -L["upper_arm"] / 2))
        links[f"lower_arm_{side}"] = _box_link(f"lower_arm_{side}", "lower_arm", (0.0, 0.0, -L["lower_arm"] / 2))
        links[f"hand_{side}"] = _box_link(f"hand_{side}", "hand", (0.0, 0.0, -L["hand"] / 2))
    return links


def _paper_joints(s: float, root_parent, root_xyz) -> list[Joint]:
    """q1..q18; q1's parent is ``root_parent`` at ``root_xyz`` (its frame)."""
    L = {k: TABLE_I[k][0] for k in TABLE_I}
    d = {k: TABLE_I[k][2] for k in TABLE_I}
    ax = {name: axis for name, _, axis in PAPER_JOINTS}
    spec = [
        # name, parent, child, xyz in the parent frame, damping (Table I: the child link's entry)
        ("q1", root_parent, "foot_s", root_xyz, d["foot"]),
        ("q2", "foot_s", "shank_s", (-BALL_FORWARD, 0.0, ANKLE_HEIGHT), d["foot"]),
        ("q3", "shank_s", "thigh_s", (0.0, 0.0, L["lower_leg"]), d["lower_leg"]),
        ("q4", "thigh_s", "waist", (0.0, 0.0, L["upper_leg"]), d["waist"]),
        ("q5", "waist", "thigh_f", (0.0, -2 * s * HIP_HALF, 0.0), d["upper_leg"]),
        ("q6", "thigh_f", "shank_f", (0.0, 0.0, -L["upper_leg"]), d["lower_leg"]),
        ("q7", "shank_f", "foot_f", (0.0, 0.0, -L["lower_leg"]), d["foot"]),
        ("q8", "foot_f", "toe_f", (BALL_FORWARD, 0.0, -ANKLE_HEIGHT), d["foot"]),
        ("q9", "waist", "lower_body", (0.0, -s * HIP_HALF, 0.0), d["lower_body"]),
        ("q10", "lower_body", "middle_body", (0.0, 0.0, L["lower_body"]), d["middle_body"]),
        ("q11", "middle_body", "upper_body", (0.0, 0.0, L["middle_body"]), d["upper_body"]),
        ("q12", "upper_body", "upper_arm_s", (0.0, s * SHOULDER_HALF, L["upper_body"] - SHOULDER_DROP), d["upper_arm"]),
        ("q13", "upper_arm_s", "lower_arm_s", (0.0, 0.0, -L["upper_arm"]), d["lower_arm"]),
        ("q14", "lower_arm_s", "hand_s", (0.0, 0.0, -L["lower_arm"]), d["hand"]),
        ("q15", "upper_body", "upper_arm_f", (0.0, -s * SHOULDER_HALF, L["upper_body"] - SHOULDER_DROP), d["upper_arm"]),
        ("q16", "upper_arm_f", "lower_arm_f", (0.0, 0.0, -L["upper_arm"]), d["lower_arm"]),
        ("q17", "lower_arm_f", "hand_f", (0.0, 0.0, -L["lower_arm"]), d["hand"]),
        ("q18", "upper_body", "head", (0.0, 0.0, L["upper_body"]), d["head"]),
    ]
    return [Joint(n, p, c, "revolute", ax[n], xyz, damping=dmp, lower=JOINT_RANGES.get(n, (None, None))[0],
                  upper=JOINT_RANGES.get(n, (None, None))[1]) for n, p, c, xyz, dmp in spec]


def _points(variant: str, support_s: float = -1.0) -> list[Point]:
    pts = [
        Point("head", "head", (0.0, 0.0, HEAD_POINT)),
        Point("neck", "head"),
        Point("ankle_s", "shank_s"),
        Point("knee_s", "thigh_s"),
        Point("hip_s", "waist"),
        Point("pelvis", "lower_body"),
        Point("lumbar", "middle_body"),
        Point("thorax", "upper_body"),
        Point("hip_f", "thigh_f"),
        Point("knee_f", "shank_f"),
        Point("ankle_f", "foot_f"),
        Point("ball_f", "toe_f"),
        Point("heel_f", "foot_f", (-HEEL_BACK, 0.0, -ANKLE_HEIGHT)),
        Point("toe_f", "toe_f", (TOE_LENGTH, 0.0, 0.0)),
        Point("shoulder_s", "upper_arm_s"),
        Point("elbow_s", "lower_arm_s"),
        Point("wrist_s", "hand_s"),
        Point("shoulder_f", "upper_arm_f"),
        Point("elbow_f", "lower_arm_f"),
        Point("wrist_f", "hand_f"),
    ]
    if variant in ("toe", "extended") + FREE_VARIANTS:
        pts.append(Point("heel_s", "foot_s", (-(HEEL_BACK + BALL_FORWARD), 0.0, 0.0)))
    if variant in ("extended",) + FREE_VARIANTS:
        pts.append(Point("ball_s", "toe_s"))
        pts.append(Point("toe_s", "toe_s", (TOE_LENGTH, 0.0, 0.0)))
    if variant in FREE_VARIANTS:
        pts.extend(sole_corners(support_s))
    return pts


def edge_offset(edge: str, foot: str, s: float) -> float:
    """y offset [m] of a sole edge ("mid", "in" toward the mid-sagittal plane, "out" away from it)
    from the foot's centre line; ``s`` the supporting side's y sign, ``foot`` "s" or "f"."""
    side = s if foot == "s" else -s  # the y sign of that foot's side
    return {"mid": 0.0, "in": -side * FOOT_WIDTH / 2, "out": side * FOOT_WIDTH / 2}[edge]


def sole_corners(s: float) -> list[Point]:
    """The corners of both soles, heel and ball on the inner and outer edge: heel_in_s, ... ball_out_f."""
    heel = {"s": ("foot_s", -(HEEL_BACK + BALL_FORWARD), 0.0), "f": ("foot_f", -HEEL_BACK, -ANKLE_HEIGHT)}
    pts = []
    for foot in ("s", "f"):
        for edge in ("in", "out"):
            dy = edge_offset(edge, foot, s)
            link, x, z = heel[foot]
            pts.append(Point(f"heel_{edge}_{foot}", link, (x, dy, z)))
            pts.append(Point(f"ball_{edge}_{foot}", f"toe_{foot}", (0.0, dy, 0.0)))
    return pts


def support_sign(support: str) -> float:
    """y sign of the supporting side: -1 for the right foot, +1 for the left."""
    if support not in SUPPORTS:
        raise ValueError(f"support must be one of {SUPPORTS}, got {support!r}")
    return -1.0 if support == "right" else 1.0


def ball_position(support: str) -> tuple[float, float, float]:
    """World position of the supporting toe joint (on the ground) in the zero posture [m]."""
    return (BALL_FORWARD, support_sign(support) * HIP_HALF, 0.0)


def default_name(support: str, variant: str) -> str:
    short = {"toe": "toe", "flat": "flat", "extended": "ext", "free": "free", "free_roll": "froll"}[variant]
    return f"humanoid_{support[0]}_{short}"


def build(support: str = "right", variant: str = "toe", name: str | None = None) -> Robot:
    """The humanoid with ``support`` ("right" or "left") the supporting leg and ``variant`` one of
    "toe" (18 DOF), "flat" (17 DOF), "extended" (22 DOF), "free" (24 DOF) or "free_roll" (26 DOF,
    the free model with an ankle roll joint on each leg); see the module
    docstring."""
    s = support_sign(support)
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    if name is None:
        name = default_name(support, variant)
    links = _links(s)
    ball = ball_position(support)
    if variant == "toe":
        joints = _paper_joints(s, None, ball)
    elif variant == "extended":
        root = [
            Joint("tx", None, "root_x", "prismatic", X, ball),
            Joint("ty", "root_x", "root_y", "prismatic", Y),
            Joint("tz", "root_y", "root_z", "prismatic", Z),
            Joint("ry", "root_z", "toe_s", "revolute", Y),
        ]
        links["root_x"] = Link("root_x", 0.0)
        links["root_y"] = Link("root_y", 0.0)
        links["root_z"] = Link("root_z", 0.0)
        joints = root + _paper_joints(s, "toe_s", (0.0, 0.0, 0.0))
    elif variant in FREE_VARIANTS:
        root = [
            Joint("tx", None, "root_x", "prismatic", X, ball),
            Joint("ty", "root_x", "root_y", "prismatic", Y),
            Joint("tz", "root_y", "root_z", "prismatic", Z),
            Joint("rz", "root_z", "root_yaw", "revolute", Z),
            Joint("ry", "root_yaw", "root_pitch", "revolute", Y),
            Joint("rx", "root_pitch", "toe_s", "revolute", X),
        ]
        for n in ("root_x", "root_y", "root_z", "root_yaw", "root_pitch"):
            links[n] = Link(n, 0.0)
        joints = root + _paper_joints(s, "toe_s", (0.0, 0.0, 0.0))
        if variant == "free_roll":
            joints = _with_ankle_rolls(joints, links)
    else:  # flat: q1 locked at 0, the supporting foot is the world; q2 at the ankle's world place
        joints = _paper_joints(s, None, ball)[1:]
        ankle = (ball[0] - BALL_FORWARD, ball[1], ANKLE_HEIGHT)
        j2 = joints[0]
        joints[0] = Joint(j2.name, None, j2.child, j2.type, j2.axis, ankle, damping=j2.damping,
                          lower=j2.lower, upper=j2.upper)
    link_list = [links[j.child] for j in joints]  # coordinate order
    notes = {
        "paper": "Kobayashi et al., DRM of humanoid bipedal walking, Fig. 8 / Table I",
        "support": support,
        "variant": variant,
        "coordinates": [j.name for j in joints],
        "frame": "x forward, y left, z up; origin on the ground under the pelvis in the zero posture",
        "head_point": "centre of the head (its COM), 0.12 m above the neck",
        "docs": "docs/humanoid.md",
        # no grid sweeps run on the humanoid: skip the sweeps' combined kernel, a third of the C
        "mass_jacobians_kernel": False,
    }
    if variant != "toe":
        # the gradient kernels (emit.gradient_kernels) add much to a humanoid's C: only the paper's
        # toe-contact model, the one the null-space climb runs on, carries them
        notes["gradient_kernels"] = False
    if variant in ("extended",) + FREE_VARIANTS:
        notes["walker"] = walker_table(support, variant)
    return Robot(name, tuple(joints), tuple(link_list), tuple(_points(variant, s)), (0.0, 0.0, -9.81), notes)


ROOTS = {"extended": ["tx", "ty", "tz", "ry"], "free": ["tx", "ty", "tz", "rz", "ry", "rx"]}
ROOTS["free_roll"] = ROOTS["free"]


def _with_ankle_rolls(joints: list[Joint], links: dict[str, Link]) -> list[Joint]:
    """The paper's joints with an ankle roll joint on each leg (ANKLE_ROLL_JOINTS): the supporting
    foot -> q2r -> talus_s -> q2 -> shank, the floating shank -> q7 -> talus_f -> q7r -> foot, both
    at the ankle (q2's and q7's place), the talus links massless; in topological order."""
    from dataclasses import replace

    d = TABLE_I["foot"][2]
    ax = {n: a for n, _, a in ANKLE_ROLL_JOINTS}
    links["talus_s"] = Link("talus_s", 0.0)
    links["talus_f"] = Link("talus_f", 0.0)
    out = []
    for j in joints:
        if j.name == "q2":
            lo, hi = JOINT_RANGES["q2r"]
            out.append(Joint("q2r", j.parent, "talus_s", "revolute", ax["q2r"], j.xyz, damping=d, lower=lo, upper=hi))
            out.append(replace(j, parent="talus_s", xyz=(0.0, 0.0, 0.0)))
        elif j.name == "q7":
            lo, hi = JOINT_RANGES["q7r"]
            out.append(replace(j, child="talus_f"))
            out.append(Joint("q7r", "talus_f", j.child, "revolute", ax["q7r"], damping=d, lower=lo, upper=hi))
        else:
            out.append(j)
    return out


def walker_contacts(variant: str) -> list[tuple[str, int, int, int]]:
    """The walker's foot contact points (name, foot 0/1, part index, edge index): heel, ball and
    toe tip on each sole's centre line (extended), or the sole's corners and the toe tip (free)."""
    out = []
    for fi, foot in enumerate(("s", "f")):
        for pi, part in enumerate(PARTS):
            if variant in FREE_VARIANTS and part != "toe":
                out += [(f"{part}_{e}_{foot}", fi, pi, EDGES.index(e)) for e in ("in", "out")]
            else:
                out.append((f"{part}_{foot}", fi, pi, 0))
    return out


def walker_table(support: str = "right", variant: str = "extended") -> dict:
    """What runtime/walker.c needs to know about the extended model, emitted as its walker table
    (``<m>_walker.c``, runtime/walker.h's ``drm_walker_model``) so that no fact about this robot
    is restated in the C:

    - ``root``: the coordinates of the supporting toe link's pose (x, y, z translations of its
      origin, the toe joint on the sole; pitch about +y), and ``root_origin``, that origin at q = 0;
    - the support swap as a relabelling: the new joint coordinates are ``swap_sign[i] *
      q[swap_source[i]]`` (the legs' and arms' roles trade places, then the mirror S), and the new
      root pose is the floating toe link's (``swap_link``'s pose; its origin is ``swap_point``),
      mirrored;
    - the contact points of both feet (heel, ball, toe tip), the actuated coordinates (not the
      root, not the passive toe joints), and the points and joints the controller reads or
      drives (eqs. 25-27);
    - ``defaults``: the controller's and the contacts' settings (walker_defaults), and ``start``,
      the start posture's named values with the coordinates each sets (WALK_START)."""
    coords = coordinates(variant)
    ix = {n: i for i, n in enumerate(coords)}
    root = ROOTS[variant]
    source = [-1] * len(root) + [ix[SWAP_PARTNER.get(n, n)] for n in coords[len(root):]]
    passive = set(root) | {"q1", "q8"}
    return {
        "root": list(root),
        "root_origin": list(ball_position(support)),
        "swap_source": source,
        "swap_sign": [float(v) for v in mirror_signs(variant)],
        "swap_point": "ball_f",
        "swap_link": "q8",
        "contacts": [{"point": n, "foot": f, "part": p, "edge": e} for n, f, p, e in walker_contacts(variant)],
        "actuated": [0 if n in passive else 1 for n in coords],
        "head_point": "head",
        "neck_point": "neck",
        "hip_f": "q5",
        "knee_f": "q6",
        "ankle_f": "q7",
        "waist_roll": "q11",
        "trunk_pitch": "q9",
        **({"ankle_roll_f": "q7r"} if variant == "free_roll" else {}),
        "defaults": walker_defaults(),
        "start": [{"name": n, "value": v, "factors": dict(f)} for n, (v, f) in WALK_START.items()],
    }


def walker_defaults() -> dict:
    """The walker table's ``defaults`` (runtime/walker.h's drm_walker_defaults, in its field order):
    the WALK_* settings above, the enums by their members' names (DRM_WALKER_TARGET_<x>,
    DRM_WALKER_SWAP_<x>)."""
    return {
        "kp": list(WALK_KP), "amp_f5": WALK_AMP_F5, "amp_w11": WALK_AMP_W11, "period": WALK_PERIOD,
        "mu": WALK_MU, "dt_control": WALK_DT_CONTROL, "v_d": WALK_V_D, "head_x0": WALK_HEAD_X0,
        "head_z": WALK_HEAD_Z, "head_y": WALK_HEAD_Y, "head_min_z": WALK_HEAD_MIN_Z, "target_mode": WALK_TARGET,
        "target_lead": WALK_TARGET_LEAD, "resync_at_swap": WALK_RESYNC_AT_SWAP, "swap_rule": WALK_SWAP_RULE,
        "amp_f6": WALK_AMP_F6, "period_f6": WALK_PERIOD_F6, "phase_f6": WALK_PHASE_F6, "amp_f7": WALK_AMP_F7,
        "phase_f7": WALK_PHASE_F7, "k_ankle": WALK_K_ANKLE, "ankle_rest": WALK_ANKLE_REST, "k_trunk": WALK_K_TRUNK,
    }


# -- coordinate maps ----------------------------------------------------------------------------------
def coordinates(variant: str) -> list[str]:
    """Names of the generalized coordinates of a variant, in order."""
    paper = [n for n, _, _ in PAPER_JOINTS]
    if variant == "free_roll":
        paper = paper[:1] + ["q2r"] + paper[1:7] + ["q7r"] + paper[7:]
    return {"toe": paper, "flat": paper[1:], "extended": ROOTS["extended"] + paper,
            "free": ROOTS["free"] + paper, "free_roll": ROOTS["free_roll"] + paper}[variant]


def mirror_signs(variant: str = "toe") -> np.ndarray:
    """S (nv,) with q_left = S q_right for mirror-image postures (reflection y -> -y).

    The left-support model is the right one reflected in the x-z plane with every joint axis kept
    in the same world direction: reflection keeps a pitch angle and negates a roll or a yaw angle
    (and the y translation). Then M_l(Sq) = S M_r(q) S, h_l(Sq, Sq') = S h_r(q, q'), g_l(Sq) = S g_r(q), and a
    point's position and linear velocity are reflected (y -> -y) while its angular velocity, a
    pseudovector, maps by diag(-1, 1, -1)."""
    rolls = set(ROLL_JOINTS) | {n for n, _, _ in ANKLE_ROLL_JOINTS}
    return np.array([-1.0 if n in rolls or n in ("ty", "rz", "rx") else 1.0 for n in coordinates(variant)])


REFLECT_LINEAR = np.diag([1.0, -1.0, 1.0])
REFLECT_ANGULAR = np.diag([-1.0, 1.0, -1.0])


def swap_permutation() -> list[int]:
    """Index map of a support swap on q1..q18 (0-based): q_new[i] = q_old[perm[i]].

    The leg angles are anatomical and alike for both legs, so the new supporting leg's toe, ankle,
    knee and hip (q1..q4) are the old floating leg's toe, ankle, knee and hip (q8, q7, q6, q5) and
    vice versa; the arms swap (q12..q14 <-> q15..q17); the trunk and neck keep theirs. The swapped
    coordinates describe the same posture in the other support's model (right <-> left) when the new
    supporting toe link is world-aligned (flat on the ground). SWAP_PARTNER is the same map by
    name, and covers the ankle rolls."""
    old = [8, 7, 6, 5, 4, 3, 2, 1, 9, 10, 11, 15, 16, 17, 12, 13, 14, 18]
    return [i - 1 for i in old]


# role names (the supporting-side and floating-side roles trade places at a support swap)
def swap_name(name: str) -> str:
    if name.endswith("_s"):
        return name[:-2] + "_f"
    if name.endswith("_f"):
        return name[:-2] + "_s"
    return name


def box_size(link: Link) -> tuple[float, float, float]:
    """Edge lengths (x, y, z) of the uniform box whose inertia is the link's (inverts box_inertia)."""
    if link.mass == 0.0:
        return (0.0, 0.0, 0.0)
    d = np.diag(np.asarray(link.inertia)) * 12.0 / link.mass
    sq = np.array([d[1] + d[2] - d[0], d[0] + d[2] - d[1], d[0] + d[1] - d[2]]) / 2.0
    return tuple(float(v) for v in np.sqrt(np.clip(sq, 0.0, None)))


def zero_posture(variant: str = "toe") -> np.ndarray:
    return np.zeros(len(coordinates(variant)))


def crouch(a: float, trunk: float = 0.0, variant: str = "toe") -> np.ndarray:
    """A symmetric crouch: both shanks lean forward by ``a`` [rad], both thighs back by ``a``, the
    pelvis level (q2 = -a, q3 = 2a, q4 = a and the same on the floating leg, whose foot stays
    parallel to the ground), trunk pitched forward by ``trunk``."""
    q = dict.fromkeys(coordinates(variant), 0.0)
    q.update(q2=-a, q3=2 * a, q4=a, q5=a, q6=2 * a, q7=-a, q9=trunk)
    return np.array([q[n] for n in coordinates(variant)])
