"""The moments the walker's locked root coordinates supply (docs/walker.md, "What the locked roll
and yaw hide").

The walker's support root (humanoid_r_ext) is free in x, y, z and pitch only: the supporting toe
link cannot roll (about x) or yaw (about z), so whatever roll and yaw moment its motion needs is
supplied by those two locked coordinates, although the foot stands on the floor through point
contacts on one line. This module measures that moment from a time step of the walker and sets it
against what a sole of width SOLE_WIDTH could supply at the step's normal force.

The moment, for one time step of the walker (q, q' at its start, q'+ at its end, its contact forces
F_c, h = the time step): in the model with the two locked coordinates made free (LOCKED_URDF: the
humanoid_r_ext URDF with a yaw joint rz and a roll joint rx inserted between the root's
translations and its pitch, all at zero), at (q, q') with zero roll and yaw rates and accelerations,

    m_lock = [M a + h(q, q') + g(q)]_(rz, rx) - sum_c ((p_c - o) x F_c)_(z, x),   a = (q'+ - q') / h,

o the root's origin (the toe joint on the sole, where the rz and rx axes cross), p_c the contact
points. This is the generalized force the two constraints must supply so that the step is the one
the walker took (the walker's own equation of motion on the free rows, which residual_free
checks). Tangential contact forces of one sliding group are split by normal load (the C's
``force``): the walker's model cannot tell where along the sole a lateral force acts, so the yaw
moment rests on that split. The tree loops of bindings.core.Model.from_urdf evaluate the locked
model; the tests recompute m_lock with Pinocchio's RNEA on the same URDF.

What a sole could supply: the centre of pressure of each loaded sole may move SOLE_WIDTH / 2 to
either side of the foot's line, so the roll moment about the root's x axis is at most
N SOLE_WIDTH / 2 (N the feet's total normal force); twisting friction on a sole of SOLE_LENGTH x
SOLE_WIDTH under uniform pressure gives at most mu N rho (rho the mean distance of the sole's area
from its centre), an upper bound that ignores the friction the tangential force already uses.
"""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import numpy as np

from codegen import humanoid_model as H

from ..core import Model
from .walker import CONTACTS, IDX, MODEL, NV, POINTS, ROOT, TABLE, ext_model, spring_energy  # noqa: F401

SOLE_WIDTH = H.FOOT_WIDTH    # 0.09 m: the description's foot width (docs/humanoid.md, decision 5)
SOLE_LENGTH = H.FOOT_LENGTH  # 0.22 m
LOCKED = ("rz", "rx")        # the locked coordinates' names in LOCKED_URDF: yaw, then roll


def locked_urdf_text() -> str:
    """humanoid_r_ext's URDF with the yaw (rz, about z) and roll (rx, about x) joints inserted
    between the root's last translation (tz) and its pitch (ry), both through the pitch joint's
    origin: the same robot with its two locked root coordinates made free."""
    from codegen.models import MODELS
    from codegen.urdf import to_urdf

    # the description's export, the text of generated/<MODEL>/<MODEL>.urdf (which a wheel does not ship)
    s = to_urdf(MODELS[MODEL]())
    m = re.search(r'<joint name="ry" type="revolute">\s*<parent link="root_z"/>', s)
    if m is None:
        raise ValueError(f"{MODEL}'s URDF export: no pitch joint ry on root_z")
    zero = ('<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/>'
            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>')
    lim = '<limit lower="-12.566370614359172" upper="12.566370614359172" effort="1000000.0" velocity="1000000.0"/>'
    extra = (f'<link name="root_yaw">{zero}</link>\n'
             f'<joint name="rz" type="revolute"><parent link="root_z"/><child link="root_yaw"/>'
             f'<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1.0"/>{lim}</joint>\n'
             f'<link name="root_roll">{zero}</link>\n'
             f'<joint name="rx" type="revolute"><parent link="root_yaw"/><child link="root_roll"/>'
             f'<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1.0 0 0"/>{lim}</joint>\n  ')
    return s[:m.start()] + extra + '<joint name="ry" type="revolute">\n    <parent link="root_roll"/>' + s[m.end():]


def locked_urdf_path() -> Path:
    """locked_urdf_text() written once per content into the user's cache (a file: the URDF readers
    take paths)."""
    import hashlib
    import tempfile

    text = locked_urdf_text()
    d = Path(tempfile.gettempdir()) / "drm-locked-root"
    d.mkdir(parents=True, exist_ok=True)
    p = d / f"{MODEL}_locked_{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not p.exists():
        tmp = p.with_suffix(f".{id(text)}.tmp")
        tmp.write_text(text)
        tmp.replace(p)
    return p


@lru_cache(maxsize=1)
def locked_model() -> Model:
    """The locked model (LOCKED_URDF) on the runtime's tree loops, loaded once per process."""
    return Model.from_urdf(locked_urdf_path())


def _to_locked(m: Model, x: np.ndarray) -> np.ndarray:
    """(N, nv) walker coordinates -> (N, nv + 2) locked-model coordinates, zero on rz and rx."""
    names = list(m.joint_names)
    out = np.zeros((x.shape[0], len(names)))
    from .walker import NAMES
    for i, n in enumerate(NAMES):
        out[:, names.index(n)] = x[:, i]
    return out


def _origin(q: np.ndarray) -> np.ndarray:
    """(N, 3) the root's origin (the pitch joint on the sole), model world."""
    o = np.array([TABLE.root_origin[i] for i in range(3)])
    return o + q[:, ROOT[:3]]


def contact_moment(q: np.ndarray, force: np.ndarray) -> np.ndarray:
    """(N, 3) sum_c (p_c - o) x F_c about the root's origin, model world, at q (N, nv) with the
    contact forces force (N, ncontacts, 3)."""
    m = ext_model()
    ci = [POINTS.index(c) for c in CONTACTS]
    P = np.asarray(m.point_positions(q))[:, ci]  # (N, nc, 3)
    r = P - _origin(q)[:, None, :]
    return np.cross(r, force).sum(axis=1)


def locked_moments(q: np.ndarray, qd: np.ndarray, qd_end: np.ndarray, force: np.ndarray, h: float) -> np.ndarray:
    """(N, 2): the roll (about x) and yaw (about z) moment [N m] the locked coordinates supply over
    time steps from (q, qd) to the rates qd_end with contact forces ``force`` (N, nc, 3), model world,
    about the root's origin (see the module's text)."""
    q, qd, qd_end = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qd_end))
    force = np.asarray(force, dtype=float).reshape(len(q), -1, 3)
    m = locked_model()
    Q, V, A = _to_locked(m, q), _to_locked(m, qd), _to_locked(m, (qd_end - qd) / h)
    rows = [list(m.joint_names).index(n) for n in LOCKED]
    gen = np.einsum("nij,nj->ni", m.mass_matrix(Q), A) + m.bias(Q, V) + m.gravity(Q)
    cm = contact_moment(q, force)
    return np.stack([gen[:, rows[1]] - cm[:, 0], gen[:, rows[0]] - cm[:, 2]], axis=1)


def residual_free(q, qd, qd_end, force, stop_torque, tau, h: float, params: dict) -> np.ndarray:
    """(N,) the largest |row| of the walker's equation of motion on its own (free) coordinates,
    M a + h + g + D q'+ - tau - springs - stops - sum_c J_c^T F_c, from the model's kernels: ~0
    when the state, the forces and the torques are those the step used (the check that
    locked_moments reads the step right)."""
    q, qd, qd_end = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qd_end))
    force = np.asarray(force, dtype=float).reshape(len(q), -1, 3)
    m = ext_model()
    a = (qd_end - qd) / h
    lhs = np.einsum("nij,nj->ni", m.mass_matrix(q), a) + m.bias(q, qd) + m.gravity(q) + m.damping * qd_end
    ci = [POINTS.index(c) for c in CONTACTS]
    J = np.asarray(m.jacobians(q))[:, ci, :3, :]  # (N, nc, 3, nv)
    f_contact = np.einsum("ncij,nci->nj", J, force)
    springs = spring_torque(q, params)
    return np.max(np.abs(lhs - np.asarray(tau) - springs - np.asarray(stop_torque) - f_contact), axis=1)


def spring_torque(q: np.ndarray, params: dict) -> np.ndarray:
    """(N, nv) the passive springs' torque -dE/dq of walker.spring_energy: the trunk pitch spring
    and both ankles' return springs."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    f = np.zeros_like(q)
    t = int(TABLE.trunk_pitch)
    f[:, t] -= params["k_trunk"] * q[:, t]
    for j in (int(TABLE.ankle_f), int(TABLE.swap_source[TABLE.ankle_f])):
        f[:, j] -= params["k_ankle"] * (q[:, j] - params["ankle_rest"])
    return f


def mean_twist_radius(length: float = SOLE_LENGTH, width: float = SOLE_WIDTH, n: int = 400) -> float:
    """The mean distance from the centre over a length x width rectangle [m] (midpoint rule)."""
    x = (np.arange(n) + 0.5) / n - 0.5
    X, Y = np.meshgrid(x * length, x * width)
    return float(np.mean(np.hypot(X, Y)))


def capacity(force: np.ndarray, mu: float) -> np.ndarray:
    """(N, 2): the roll and yaw moment [N m] a sole SOLE_WIDTH wide could supply at the normal force
    of ``force`` (N, nc, 3): N SOLE_WIDTH / 2 and mu N mean_twist_radius() (module text)."""
    N = np.clip(np.asarray(force, dtype=float)[..., 2], 0.0, None).sum(axis=-1)
    return np.stack([N * SOLE_WIDTH / 2, mu * N * mean_twist_radius()], axis=-1)


def per_step(t: np.ndarray, moment: np.ndarray, cap: np.ndarray, swaps: np.ndarray) -> dict:
    """Per step (between consecutive swaps; before the first one counts as step 0): the largest
    |roll| and |yaw| moment, the capacity at that instant, and the time share above capacity; and
    the statistics over all samples of the run (median, 95th percentile, maximum of |moment|)."""
    t = np.asarray(t, dtype=float)
    edges = np.concatenate([[-np.inf], np.asarray(swaps, dtype=float), [np.inf]])
    k = np.searchsorted(edges, t, side="left") - 1
    steps = []
    for s in range(len(edges) - 1):
        m = k == s
        if not np.any(m):
            continue
        row = {"step": int(s)}
        for j, name in enumerate(("roll", "yaw")):
            a = np.abs(moment[m, j])
            i = int(np.argmax(a))
            row[f"{name}_max_Nm"] = float(a[i])
            row[f"{name}_capacity_at_max_Nm"] = float(cap[m][i, j])
            row[f"{name}_over_fraction"] = float(np.mean(a > cap[m, j]))
        steps.append(row)
    stats = {}
    for j, name in enumerate(("roll", "yaw")):
        a = np.abs(moment[:, j]) if len(moment) else np.zeros(0)
        stats[name] = ({"median_Nm": float(np.median(a)), "p95_Nm": float(np.percentile(a, 95)),
                        "max_Nm": float(np.max(a)), "over_capacity_fraction": float(np.mean(a > cap[:, j]))}
                       if len(a) else None)
    return {"steps": steps, "stats": stats, "sole_width_m": SOLE_WIDTH, "sole_length_m": SOLE_LENGTH,
            "twist_radius_m": mean_twist_radius()}
