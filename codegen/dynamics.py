"""CasADi SX builders for the kinematics and dynamics of a ``Robot`` tree.

Everything is expressed in world-aligned coordinates, with spatial vectors taken at the world
origin (Featherstone's notation, angular part first): a link's spatial velocity is
``(w, v)``, where ``w`` is its angular velocity and ``v`` the velocity of the body-fixed point that
is passing through the world origin. Joint i's motion subspace is ``S_i = (z_i, o_i x z_i)`` for a
revolute joint (axis ``z_i`` through ``o_i``) and ``S_i = (0, z_i)`` for a prismatic one.

The dynamics are traced from the recursive algorithms (CRBA for M, RNEA for h and g) rather than
by differentiating a Lagrangian: the expressions stay linear in the tree's size and CasADi's
common-subexpression elimination has little left to find.

    M(q) q'' + h(q, q') + g(q) + D q' = tau

Jacobians map q' to a point's world-frame velocity ``[linear; angular]``, the convention of
Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobians; columns of joints outside the path from the
root to the point's link are exactly zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .robot import Robot, rpy_matrix


# -- small 3-D helpers on SX ------------------------------------------------------------------------
def _cross(a, b):
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def axis_rotation(axis, angle):
    """Rodrigues' rotation about a constant unit axis, with numeric coefficients folded."""
    a = np.asarray(axis, dtype=float)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    k2 = k @ k
    s, c1 = ca.sin(angle), 1 - ca.cos(angle)
    rows = []
    for r in range(3):
        row = []
        for col in range(3):
            e = 1.0 if r == col else 0.0
            row.append(e + k[r, col] * s + k2[r, col] * c1)
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


# -- forward kinematics -----------------------------------------------------------------------------
@dataclass
class Kinematics:
    """World poses of every link, and each joint's world axis and origin, at one q."""

    robot: Robot
    q: ca.SX
    R: list  # link rotations (3 x 3), indexed like the joints
    p: list  # link frame origins (3)
    z: list  # joint axes in world coordinates (3)

    def link_index(self, link: str) -> int:
        return self.robot.joint_of(link)

    def point_position(self, point: str):
        pt = self.robot.point(point)
        k = self.link_index(pt.link)
        return self.p[k] + ca.mtimes(self.R[k], ca.DM(pt.offset))

    def com(self, k: int):
        """World position of link k's centre of mass."""
        return self.p[k] + ca.mtimes(self.R[k], ca.DM(self.robot.links_by_joint[k].com))


def forward_kinematics(robot: Robot, q) -> Kinematics:
    """Link frames in the world for the generalized coordinates ``q`` (nv)."""
    R, p, z = [], [], []
    for i, j in enumerate(robot.joints):
        par = robot.parent_index(i)
        R_par = ca.SX.eye(3) if par < 0 else R[par]
        p_par = ca.SX.zeros(3) if par < 0 else p[par]
        R_joint = ca.mtimes(R_par, ca.DM(rpy_matrix(j.rpy)))
        o = p_par + ca.mtimes(R_par, ca.DM(j.xyz))
        z_i = ca.mtimes(R_joint, ca.DM(j.axis))
        if j.type == "revolute":
            R_i, p_i = ca.mtimes(R_joint, axis_rotation(j.axis, q[i])), o
        else:
            R_i, p_i = R_joint, o + z_i * q[i]
        R.append(R_i)
        p.append(p_i)
        z.append(z_i)
    return Kinematics(robot, q, R, p, z)


def _motion_subspace(kin: Kinematics, i: int):
    z = kin.z[i]
    if kin.robot.joints[i].type == "revolute":
        return z, _cross(kin.p[i], z)
    return ca.SX.zeros(3), z


# -- Jacobians --------------------------------------------------------------------------------------
def point_jacobian(kin: Kinematics, point: str, angular: bool = False):
    """J (3 x nv, or 6 x nv with angular rows under the linear ones) of a named point."""
    robot = kin.robot
    pt = robot.point(point)
    x = kin.point_position(point)
    nv = robot.nv
    lin = [ca.SX.zeros(3) for _ in range(nv)]
    ang = [ca.SX.zeros(3) for _ in range(nv)]
    for i in robot.path(pt.link):
        if robot.joints[i].type == "revolute":
            lin[i] = _cross(kin.z[i], x - kin.p[i])
            ang[i] = kin.z[i]
        else:
            lin[i] = kin.z[i]
    J = ca.horzcat(*lin)
    if angular:
        J = ca.vertcat(J, ca.horzcat(*ang))
    return J


def spatial_velocities(kin: Kinematics, qd):
    """Spatial velocities (w, v) of every link at the world origin."""
    robot = kin.robot
    W, V = [], []
    for i in range(robot.nv):
        par = robot.parent_index(i)
        w_par = ca.SX.zeros(3) if par < 0 else W[par]
        v_par = ca.SX.zeros(3) if par < 0 else V[par]
        s_w, s_v = _motion_subspace(kin, i)
        W.append(w_par + s_w * qd[i])
        V.append(v_par + s_v * qd[i])
    return W, V


def spatial_accelerations(kin: Kinematics, qd, qdd=None, gravity=None):
    """Spatial accelerations at the world origin; qdd=None means zero; gravity as a base
    acceleration of -g when given. Returns (W, V, Alpha, Alin)."""
    robot = kin.robot
    W, V = spatial_velocities(kin, qd)
    g = np.zeros(3) if gravity is None else -np.asarray(gravity, dtype=float)
    Al, Av = [], []
    for i in range(robot.nv):
        par = robot.parent_index(i)
        w_par = ca.SX.zeros(3) if par < 0 else W[par]
        v_par = ca.SX.zeros(3) if par < 0 else V[par]
        a_par = ca.SX.zeros(3) if par < 0 else Al[par]
        b_par = ca.DM(g) if par < 0 else Av[par]
        s_w, s_v = _motion_subspace(kin, i)
        # the derivative of S_i is the motion cross product of the parent's velocity with S_i
        alpha = a_par + _cross(w_par, s_w) * qd[i]
        alin = b_par + (_cross(w_par, s_v) + _cross(v_par, s_w)) * qd[i]
        if qdd is not None:
            alpha = alpha + s_w * qdd[i]
            alin = alin + s_v * qdd[i]
        Al.append(alpha)
        Av.append(alin)
    return W, V, Al, Av


def point_jacobian_dot_qdot(kin: Kinematics, point: str, qd, angular: bool = False):
    """J'(q, q') q' of a named point: its classical acceleration when q'' = 0 (3, or 6)."""
    pt = kin.robot.point(point)
    k = kin.link_index(pt.link)
    W, V, Al, Av = spatial_accelerations(kin, qd)
    x = kin.point_position(point)
    vx = V[k] + _cross(W[k], x)
    acc = Av[k] + _cross(Al[k], x) + _cross(W[k], vx)
    if angular:
        acc = ca.vertcat(acc, Al[k])
    return acc


# -- inertia ----------------------------------------------------------------------------------------
def _body_inertia(kin: Kinematics, k: int):
    """Link k's spatial inertia at the world origin as (m, h = m c, I_O)."""
    link = kin.robot.links_by_joint[k]
    m = link.mass
    c = kin.com(k)
    Rk = kin.R[k]
    Ic = ca.mtimes([Rk, ca.DM(link.inertia), Rk.T])
    I_O = Ic + m * (_dot(c, c) * ca.SX.eye(3) - ca.mtimes(c, c.T))
    return m, m * c, I_O


def _apply_inertia(m, h, I_O, w, v):
    """Spatial momentum (L about the origin, P) of velocity (w, v)."""
    return ca.mtimes(I_O, w) + _cross(h, v), m * v - _cross(h, w)


def composite_inertias(kin: Kinematics):
    """Subtree inertias (m, h, I_O) of every joint's child, summed leaf to root."""
    robot = kin.robot
    comp = [list(_body_inertia(kin, k)) for k in range(robot.nv)]
    for i in reversed(range(robot.nv)):
        par = robot.parent_index(i)
        if par >= 0:
            for a in range(3):
                comp[par][a] = comp[par][a] + comp[i][a]
    return comp


def crba(kin: Kinematics):
    """Joint-space inertia matrix M(q) (nv x nv) by the composite rigid body algorithm."""
    robot = kin.robot
    nv = robot.nv
    comp = composite_inertias(kin)
    S = [_motion_subspace(kin, i) for i in range(nv)]
    M = [[ca.SX(0) for _ in range(nv)] for _ in range(nv)]
    for i in range(nv):
        n, f = _apply_inertia(*comp[i], *S[i])
        j = i
        while j >= 0:
            mij = _dot(S[j][0], n) + _dot(S[j][1], f)
            M[i][j] = mij
            M[j][i] = mij
            j = robot.parent_index(j)
    return ca.vertcat(*[ca.horzcat(*row) for row in M])


def rnea(kin: Kinematics, qd, qdd=None, gravity=None):
    """Inverse dynamics without friction: M q'' + h + g for the given q', q'' (None = 0) and
    gravity (None = none)."""
    robot = kin.robot
    nv = robot.nv
    W, V, Al, Av = spatial_accelerations(kin, qd, qdd, gravity)
    F = []
    for k in range(nv):
        m, h, I_O = _body_inertia(kin, k)
        n_a, f_a = _apply_inertia(m, h, I_O, Al[k], Av[k])
        L, P = _apply_inertia(m, h, I_O, W[k], V[k])
        # force cross product of the velocity with the momentum
        n = n_a + _cross(W[k], L) + _cross(V[k], P)
        f = f_a + _cross(W[k], P)
        F.append([n, f])
    tau = [None] * nv
    for i in reversed(range(nv)):
        s_w, s_v = _motion_subspace(kin, i)
        tau[i] = _dot(s_w, F[i][0]) + _dot(s_v, F[i][1])
        par = robot.parent_index(i)
        if par >= 0:
            F[par][0] = F[par][0] + F[i][0]
            F[par][1] = F[par][1] + F[i][1]
    return ca.vertcat(*tau)


def bias(kin: Kinematics, qd):
    """h(q, q'): Coriolis and centrifugal generalized forces (nv)."""
    return rnea(kin, qd)


def gravity_forces(kin: Kinematics):
    """g(q): gravity generalized forces (nv)."""
    return rnea(kin, ca.SX.zeros(kin.robot.nv), None, kin.robot.gravity)


# -- whole-body centre of mass ----------------------------------------------------------------------
def com_position(kin: Kinematics):
    robot = kin.robot
    total = robot.total_mass
    acc = ca.SX.zeros(3)
    for k in range(robot.nv):
        acc = acc + robot.links_by_joint[k].mass * kin.com(k)
    return acc / total


def com_jacobian(kin: Kinematics):
    """Jacobian of the whole-body centre of mass (3 x nv), from the subtree first moments."""
    robot = kin.robot
    total = robot.total_mass
    comp = composite_inertias(kin)
    cols = []
    for i in range(robot.nv):
        m_sub, h_sub, _ = comp[i]
        if robot.joints[i].type == "revolute":
            cols.append(_cross(kin.z[i], h_sub - m_sub * kin.p[i]) / total)
        else:
            cols.append(kin.z[i] * (m_sub / total))
    return ca.horzcat(*cols)


def com_jacobian_dot_qdot(kin: Kinematics, qd):
    robot = kin.robot
    W, V, Al, Av = spatial_accelerations(kin, qd)
    acc = ca.SX.zeros(3)
    for k in range(robot.nv):
        c = kin.com(k)
        vc = V[k] + _cross(W[k], c)
        acc = acc + robot.links_by_joint[k].mass * (Av[k] + _cross(Al[k], c) + _cross(W[k], vc))
    return acc / robot.total_mass


def potential_energy(kin: Kinematics):
    g = ca.DM(kin.robot.gravity)
    return -_dot(g, com_position(kin)) * kin.robot.total_mass
