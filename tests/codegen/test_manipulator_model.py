"""codegen/manipulator_model.py: oracle tests of the generated kinematics and dynamics of the planar
4-link arm, and its builder.

Every quantity the C kernels return is checked against something computed another way:
finite differences of the kernels' own lower-order outputs (J from positions, J'q' from J, g from
the potential energy, h from M's Christoffel symbols), a closed-form planar forward kinematics,
energy balance of a passive RK4 simulation, and an independent sympy Euler-Lagrange derivation.

Equation of motion: M q'' + h + g + D q' = tau, D = diag(damping).
"""
from __future__ import annotations

import functools

import numpy as np
from support.differences import EPS, central_difference
import pytest
import sympy as sp
from hypothesis import given

from codegen import manipulator_model
from codegen.models import MODELS
from conftest import DAMPING, GRAVITY, LENGTH, MASS, MASS_MODELS, configurations, examples, velocities

NV = 4

fast = examples(25)




def potential_energy(model, q):
    """V(q) = -total_mass * g . com(q) [J]."""
    return -model.total_mass * float(model.gravity_vector @ model.com(q))


# -- a closed-form planar forward kinematics, written from scratch ----------------------------------
def planar_tips(q):
    """(4, 3) tip positions: absolute angles th_i = q1 + .. + qi, links LENGTH along them."""
    th = np.cumsum(q)
    x = np.cumsum(LENGTH * np.cos(th))
    y = np.cumsum(LENGTH * np.sin(th))
    return np.stack([x, y, np.zeros(NV)], axis=1)


def planar_coms(q, c):
    th = np.cumsum(q)
    tips = planar_tips(q)
    bases = np.vstack([np.zeros(3), tips[:-1]])
    u = np.stack([np.cos(th), np.sin(th), np.zeros(NV)], axis=1)
    return bases + c * LENGTH * u


# -- an independent Euler-Lagrange derivation in sympy ----------------------------------------------
@functools.lru_cache(maxsize=None)
def lagrangian_dynamics():
    """A numpy function (q, qd, c, I, m, l, G) -> (M, h, g) of the planar n-link arm with relative
    joint angles, COM at c*l along each link, inertia I about the COM, gravity G along -y.

    L = T - V; d/dt dL/dqd - dL/dq = M(q) qdd + h(q, qd) + g(q), split term by term:
    M_ij = d2T/dqd_i dqd_j, h_i = sum_k d2T/dqd_i dq_k qd_k - dT/dq_i, g_i = dV/dq_i."""
    q = sp.symbols(f"q1:{NV + 1}")
    qd = sp.symbols(f"qd1:{NV + 1}")
    c, I, m, l, G = sp.symbols("c I m l G", positive=True)
    th = [sum(q[: i + 1]) for i in range(NV)]
    T = sp.Integer(0)
    V = sp.Integer(0)
    base = sp.Matrix([0, 0])
    for i in range(NV):
        u = sp.Matrix([sp.cos(th[i]), sp.sin(th[i])])
        com = base + c * l * u
        v = com.jacobian(q) * sp.Matrix(qd)
        w = sum(qd[: i + 1])
        T += sp.Rational(1, 2) * m * (v.T * v)[0] + sp.Rational(1, 2) * I * w**2
        V += m * G * com[1]
        base = base + l * u
    L = T - V
    p = [sp.diff(L, qd[i]) for i in range(NV)]  # generalized momenta (V has no qd)
    M = sp.Matrix(NV, NV, lambda i, j: sp.diff(p[i], qd[j]))
    h = sp.Matrix([sum(sp.diff(p[i], q[k]) * qd[k] for k in range(NV)) - sp.diff(T, q[i]) for i in range(NV)])
    g = sp.Matrix([sp.diff(V, q[i]) for i in range(NV)])
    f = sp.lambdify([q, qd, c, I, m, l, G], [M, h, g], modules="numpy", cse=True)

    def evaluate(qv, qdv, com_fraction, inertia):
        Ms, hs, gs = f(qv, qdv, com_fraction, inertia, MASS, LENGTH, GRAVITY)
        return np.array(Ms, dtype=float), np.array(hs, dtype=float).ravel(), np.array(gs, dtype=float).ravel()

    return evaluate


def rel_err(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, np.max(np.abs(b)))


# -- the model's description ------------------------------------------------------------------------
def test_model_constants(model):
    assert model.nv == NV
    assert model.points == ["tip1", "tip2", "tip3", "tip4"]
    np.testing.assert_array_equal(model.damping, np.full(NV, DAMPING))
    np.testing.assert_array_equal(model.gravity_vector, [0.0, -GRAVITY, 0.0])
    assert model.total_mass == NV * MASS


# -- inertia ----------------------------------------------------------------------------------------
@fast
@given(q=configurations())
def test_mass_matrix_symmetric_positive_definite(models, q):
    for model in models.values():
        M = model.mass_matrix(q)
        assert M.shape == (NV, NV)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-15)
        eig = np.linalg.eigvalsh(M)
        # the last link alone bounds the smallest eigenvalue away from zero (I about its joint > 0)
        assert eig[0] > 1e-4, eig


# -- kinematics -------------------------------------------------------------------------------------
@fast
@given(q=configurations())
def test_tip_positions_closed_form(models, q):
    for model in models.values():
        P = model.point_positions(q)
        np.testing.assert_allclose(P, planar_tips(q), rtol=0, atol=1e-14)
        fk = model.forward_kinematics(q)
        assert list(fk) == model.points
        for i, name in enumerate(model.points):
            np.testing.assert_array_equal(fk[name], P[i])


@fast
@given(q=configurations())
def test_link_poses_closed_form(models, q):
    th = np.cumsum(q)
    origins = np.vstack([np.zeros(3), planar_tips(q)[:-1]])
    for model in models.values():
        T = model.link_poses(q)
        assert T.shape == (NV, 4, 4)
        for i in range(NV):
            c, s = np.cos(th[i]), np.sin(th[i])
            R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            np.testing.assert_allclose(T[i, :3, :3], R, rtol=0, atol=1e-14)
            np.testing.assert_allclose(T[i, :3, 3], origins[i], rtol=0, atol=1e-14)
            np.testing.assert_array_equal(T[i, 3], [0.0, 0.0, 0.0, 1.0])
            # the link frame maps the tip offset (LENGTH, 0, 0) onto the tip
            np.testing.assert_allclose(T[i] @ [LENGTH, 0, 0, 1], np.append(planar_tips(q)[i], 1), atol=1e-14)


@fast
@given(q=configurations())
def test_com_closed_form_and_jacobian(models, q):
    for name, model in models.items():
        c, _ = MASS_MODELS[name]
        np.testing.assert_allclose(model.com(q), planar_coms(q, c).mean(axis=0), rtol=0, atol=1e-14)
        Jc = model.com_jacobian(q)
        fd = central_difference(model.com, q).T  # (3, nv)
        np.testing.assert_allclose(Jc, fd, rtol=0, atol=1e-9)


@fast
@given(q=configurations(), qd=velocities())
def test_com_jacobian_dot_qdot_finite_difference(models, q, qd):
    for model in models.values():
        fd = (model.com_jacobian(q + EPS * qd) - model.com_jacobian(q - EPS * qd)) / (2 * EPS) @ qd
        np.testing.assert_allclose(model.com_jacobian_dot_qdot(q, qd), fd, rtol=0, atol=1e-8)


@fast
@given(q=configurations())
def test_jacobian_against_finite_differences(models, q):
    for model in models.values():
        fd = central_difference(model.point_positions, q)  # (nv, npoints, 3)
        for i, point in enumerate(model.points):
            J = model.jacobian(q, point)
            assert J.shape == (6, NV)
            np.testing.assert_allclose(J[:3], fd[:, i, :].T, rtol=0, atol=1e-9)
            # planar: no z velocity, rotation only about z at the sum of the joint rates on the path
            np.testing.assert_allclose(J[2:5], 0.0, rtol=0, atol=1e-15)
            on_path = np.array([1.0 if j <= i else 0.0 for j in range(NV)])
            np.testing.assert_array_equal(J[5], on_path)
            # columns of joints after the point's link are exactly zero
            np.testing.assert_array_equal(J[:, i + 1:], 0.0)
            # row selection
            np.testing.assert_array_equal(model.jacobian(q, point, rows="xy"), J[:2])
            np.testing.assert_array_equal(model.jacobian(q, point, rows=[0, 1, 5]), J[[0, 1, 5]])
            np.testing.assert_array_equal(model.jacobian(q, i), J)


@fast
@given(q=configurations(), qd=velocities())
def test_jacobian_dot_qdot_against_finite_differences(models, q, qd):
    for model in models.values():
        for point in model.points:
            fd = (model.jacobian(q + EPS * qd, point) - model.jacobian(q - EPS * qd, point)) / (2 * EPS) @ qd
            a = model.jacobian_dot_qdot(q, qd, point)
            assert a.shape == (6,)
            np.testing.assert_allclose(a, fd, rtol=0, atol=1e-8)
            np.testing.assert_array_equal(model.jacobian_dot_qdot(q, qd, point, rows="xy"), a[:2])


@fast
@given(q=configurations(), qd=velocities())
def test_jacobian_dot_qdot_is_the_tip_acceleration(models, q, qd):
    """With q'' = 0 the point's acceleration is J'q': d2/dt2 of x(q + t qd) at t = 0."""
    for model in models.values():
        P = [model.point_positions(q + s * EPS * 100 * qd) for s in (-1, 0, 1)]
        acc = (P[2] - 2 * P[1] + P[0]) / (EPS * 100) ** 2
        for i, point in enumerate(model.points):
            np.testing.assert_allclose(model.jacobian_dot_qdot(q, qd, point)[:3], acc[i], rtol=0, atol=2e-5)


# -- gravity and bias -------------------------------------------------------------------------------
@fast
@given(q=configurations())
def test_gravity_is_the_potential_gradient(models, q):
    for model in models.values():
        fd = central_difference(lambda x: potential_energy(model, x), q)
        np.testing.assert_allclose(model.gravity(q), fd, rtol=0, atol=1e-7)


@fast
@given(q=configurations(), qd=velocities())
def test_bias_christoffel_form(models, q, qd):
    for model in models.values():
        dM = central_difference(model.mass_matrix, q)  # dM[k, i, j] = dM_ij / dq_k
        h = np.einsum("kij,j,k->i", dM, qd, qd) - 0.5 * np.einsum("ijk,j,k->i", dM, qd, qd)
        np.testing.assert_allclose(model.bias(q, qd), h, rtol=0, atol=1e-7)
        # h is quadratic in qd and zero at rest
        np.testing.assert_allclose(model.bias(q, 2 * qd), 4 * model.bias(q, qd), rtol=1e-13, atol=1e-13)
        np.testing.assert_array_equal(model.bias(q, np.zeros(NV)), 0.0)
        # passivity: qd^T h = 1/2 qd^T M' qd
        Mdot = np.einsum("kij,k->ij", dM, qd)
        assert abs(qd @ model.bias(q, qd) - 0.5 * qd @ Mdot @ qd) < 5e-7


@fast
@given(q=configurations(), qd=velocities())
def test_dynamics_bundle_matches_single_kernels(models, q, qd):
    for model in models.values():
        M, h, g, J = model.dynamics(q, qd)
        np.testing.assert_allclose(M, model.mass_matrix(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(h, model.bias(q, qd), rtol=0, atol=1e-13)
        np.testing.assert_allclose(g, model.gravity(q), rtol=0, atol=1e-13)
        assert J.shape == (len(model.points), 6, NV)
        for i, point in enumerate(model.points):
            np.testing.assert_allclose(J[i], model.jacobian(q, point), rtol=0, atol=1e-14)


# -- the independent Lagrangian derivation ----------------------------------------------------------
@examples(20)
@given(q=configurations(), qd=velocities())
def test_against_sympy_euler_lagrange(models, q, qd):
    lag = lagrangian_dynamics()
    for name, model in models.items():
        c, inertia = MASS_MODELS[name]
        M_ref, h_ref, g_ref = lag(q, qd, c, inertia)
        assert rel_err(model.mass_matrix(q), M_ref) < 1e-12
        assert rel_err(model.bias(q, qd), h_ref) < 1e-12
        assert rel_err(model.gravity(q), g_ref) < 1e-12
        # the potential energy too (the reference's V, in closed form)
        V_ref = MASS * GRAVITY * planar_coms(q, c)[:, 1].sum()
        assert abs(potential_energy(model, q) - V_ref) < 1e-12 * max(1.0, abs(V_ref))


@pytest.mark.parametrize(
    "q, qd",
    [
        (np.zeros(NV), np.zeros(NV)),
        (np.zeros(NV), np.array([1.0, -2.0, 3.0, -0.5])),
        (np.array([np.pi / 2, 0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0, 3.0])),
        (np.array([0.1, np.pi, -np.pi, np.pi / 3]), np.array([-3.0, 3.0, -3.0, 3.0])),
    ],
)
def test_against_sympy_euler_lagrange_special_configurations(models, q, qd):
    lag = lagrangian_dynamics()
    for name, model in models.items():
        c, inertia = MASS_MODELS[name]
        M_ref, h_ref, g_ref = lag(q, qd, c, inertia)
        assert rel_err(model.mass_matrix(q), M_ref) < 1e-12
        assert rel_err(model.bias(q, qd), h_ref) < 1e-12
        assert rel_err(model.gravity(q), g_ref) < 1e-12


def test_mass_matrix_stretched_arm_by_hand(models):
    """At q = 0 the arm is a line along x: M_ij = sum over links k >= max(i, j) of
    I + m (d_ik d_jk), with d_ik the distance from joint i to link k's COM."""
    for name, model in models.items():
        c, inertia = MASS_MODELS[name]
        M = np.zeros((NV, NV))
        for k in range(NV):
            com_x = (k + c) * LENGTH
            for i in range(k + 1):
                for j in range(k + 1):
                    M[i, j] += inertia + MASS * (com_x - i * LENGTH) * (com_x - j * LENGTH)
        np.testing.assert_allclose(model.mass_matrix(np.zeros(NV)), M, rtol=1e-14, atol=1e-15)


# -- energy balance of a passive simulation ---------------------------------------------------------
def _simulate(model, q0, qd0, duration, dt, damping_on):
    """RK4 of M qdd + h + g + D qd = tau with tau = 0 (damping on) or tau = D qd (damping off);
    the state carries the dissipated energy int qd^T D qd dt. Returns the energy balance error
    E(T) - E(0) + dissipated, the dissipated energy and the initial kinetic energy."""
    D = np.diag(model.damping)

    def f(x):
        q, qd = x[:NV], x[NV:2 * NV]
        M, h, g, _ = model.dynamics(q, qd)
        tau = np.zeros(NV) if damping_on else D @ qd
        qdd = np.linalg.solve(M, tau - h - g - D @ qd)
        return np.concatenate([qd, qdd, [qd @ D @ qd if damping_on else 0.0]])

    def energy(x):
        q, qd = x[:NV], x[NV:2 * NV]
        return 0.5 * qd @ model.mass_matrix(q) @ qd + potential_energy(model, q)

    x = np.concatenate([q0, qd0, [0.0]])
    e0 = energy(x)
    for _ in range(int(round(duration / dt))):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return energy(x) - e0 + x[-1], x[-1], 0.5 * qd0 @ model.mass_matrix(q0) @ qd0


@pytest.mark.parametrize("damping_on", [True, False], ids=["damped", "conservative"])
@pytest.mark.parametrize(
    "q0, qd0",
    [
        (np.array([0.3, -0.5, 1.0, 2.0]), np.array([1.0, -2.0, 0.5, 3.0])),
        (np.array([-1.2, 0.8, -2.5, 0.4]), np.array([-3.0, 1.5, 2.0, -1.0])),
    ],
)
def test_energy_balance_rk4(models, q0, qd0, damping_on):
    for model in models.values():
        steps = (0.0025, 0.00125, 0.000625)
        runs = [_simulate(model, q0, qd0, 0.4, dt, damping_on) for dt in steps]
        errors = [abs(r[0]) for r in runs]
        _, dissipated, kinetic = runs[-1]
        if damping_on:
            assert dissipated > 0.1  # the damping really acted
        else:
            assert dissipated == 0.0
        # fourth order: halving the step shrinks the error ~16x (demand clearly better than 2nd order)
        for coarse, fine in zip(errors, errors[1:]):
            assert fine < coarse / 10.0, errors
        assert errors[-1] < 1e-6 * (kinetic + dissipated), errors


# -- the builder -----------------------------------------------------------------------------------------
def test_manipulator_builder():
    with pytest.raises(ValueError):
        manipulator_model.build("lumpy")
    custom = manipulator_model.build(manipulator_model.MassModel(0.25, 0.01))
    assert custom.name == "manipulator_custom"
    assert custom.links[0].com == (0.075, 0.0, 0.0)
    for name in ("manipulator", "manipulator_paper"):
        r = MODELS[name]()
        assert r.name == name and r.nv == 4 and r.gravity == (0.0, -9.81, 0.0)
        assert [j.damping for j in r.joints] == [2.0] * 4
    q = manipulator_model.posture(1.0, 0.5)
    assert q == [-0.5, 1.0, -0.75, 0.5]
