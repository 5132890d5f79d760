"""bindings/core/measures.py (runtime/measures.c): the DME, RME and DRM measures (paper eqs. 8-24),
their ellipsoids' volume and measure, the reach and the DRMSI, against their references; and the
refusal of bad input (every argument mutated: tests/support/bad_inputs.py).

References are numpy (LAPACK), and for the DRM the full dynamics of eqs. (10)-(13): a torque built
from the hand task plus an arbitrary null-space torque l1, pushed through
M q'' + h + g + D q' = tau, must accelerate link j by exactly offset + A_j l1.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bindings import (
    DEFAULT_RTOL,
    DrmError,
    Model,
    analyze,
    dme,
    drm,
    drmsi,
    ellipsoid_volume,
    nullspace_projector,
    reach,
    rme,
)
from codegen.manipulator_model import posture
from conftest import (
    MODEL_NAMES,
    configurations,
    examples,
    finite_floats,
    generic_configurations,
    seeds,
    velocities,
)
from support import bad_inputs
from support.bad_inputs import RTOL, Arg, Case
from support.matrices import (
    dense_matrices,
    kept_condition,
    np_pinv,
    np_rank,
    nrm,
    setup_task,
    structured_matrices,
    tasks,
    unit_ball_volume,
)

NV = 4
EPS = np.finfo(float).eps
DRM_ERR_NOT_SPD = -4
DRM_ERR_DOMAIN = -8
DRM_ERR_OVERFLOW = -10

fast = examples(40)


# -- the measures' matrices at the arm's configurations ---------------------------------------------
def check_ellipsoid(e, rtol=DEFAULT_RTOL):
    """Singular values, rank, measure, volume and axes of an Ellipsoid against numpy."""
    A = e.matrix
    s_np = np.linalg.svd(A, compute_uv=False)
    np.testing.assert_allclose(e.singular_values, s_np, rtol=0, atol=1e-12 * max(s_np[0], 1e-300))
    r = e.rank
    if e.singular_values[0] > 0:
        assert r == int(np.sum(e.singular_values > rtol * e.singular_values[0]))
    else:
        assert r == 0
    prod = float(np.prod(e.singular_values[:r])) if r else 0.0
    assert e.measure == pytest.approx(prod, rel=1e-14, abs=0)
    vol = unit_ball_volume(r) * prod if r else 0.0
    assert e.volume == pytest.approx(vol, rel=1e-13, abs=0)
    # the axes are A's left singular vectors: A A^T u_i = s_i^2 u_i
    for i in range(r):
        u = e.axes[:, i]
        assert abs(np.linalg.norm(u) - 1.0) < 1e-13
        np.testing.assert_allclose(A @ (A.T @ u), e.singular_values[i] ** 2 * u, atol=1e-12 * s_np[0] ** 2)


@fast
@given(task=tasks, q=configurations())
def test_drm_defining_property(models, task, q):
    """A_j = J_j M^-1 (I - B+ B): its rows lie in B's null space, A_j B^T = 0 (and B P = 0)."""
    _, M, Jj, Jn = setup_task(models, task, q)
    e = drm(M, Jj, Jn)
    assert e.matrix.shape == Jj.shape
    B = np.linalg.solve(M, Jn.T).T  # J_n M^-1 (M is symmetric)
    E = np.linalg.solve(M, Jj.T).T
    P, rank = nullspace_projector(B)
    assert rank == e.task_rank == np_rank(B)
    cond_m = np.linalg.cond(M)
    # exactly zero but for the singular values the rank rule dropped (<= rtol * s1)
    s_b = np.linalg.svd(B, compute_uv=False)
    dropped = s_b[rank] if rank < s_b.size else 0.0
    assert nrm(B @ P) <= 1e-14 * nrm(B) + dropped
    assert nrm(e.matrix @ B.T) <= (1e-15 * cond_m * nrm(B) + dropped) * nrm(E)
    np.testing.assert_allclose(e.matrix, E @ P, rtol=0, atol=1e-15 * cond_m * kept_condition(B) * nrm(E))
    check_ellipsoid(e)


@fast
@given(task=tasks, q=generic_configurations())
def test_drm_matches_numpy_reference(models, task, q):
    _, M, Jj, Jn = setup_task(models, task, q)
    e = drm(M, Jj, Jn)
    Minv = np.linalg.inv(M)
    B = Jn @ Minv
    A_ref = Jj @ Minv @ (np.eye(NV) - np_pinv(B) @ B)
    tol = 1e-15 * kept_condition(B) * np.linalg.cond(M) * max(nrm(Jj @ Minv), 1.0)
    np.testing.assert_allclose(e.matrix, A_ref, rtol=0, atol=tol)


@fast
@given(
    task=tasks,
    q=generic_configurations(),
    qd=velocities(),
    l1=st.lists(finite_floats(-10, 10), min_size=NV, max_size=NV).map(np.array),
    rnd=st.lists(finite_floats(-5, 5), min_size=3, max_size=3).map(np.array),
)
def test_eq13_reconfiguration_from_full_dynamics(models, task, q, qd, l1, rnd):
    """Eqs. (10)-(13): tau~ = B+ (r_nd'' - J_n' q') + (I - B+ B) l1 through the full dynamics
    gives link j the acceleration offset + A_j l1, and the hand its desired acceleration."""
    name, (pj, pn), rj, rn = task
    model, M, Jj, Jn = setup_task(models, task, q)
    k = Jn.shape[0]
    rnd = rnd[:k]
    h, g = model.bias(q, qd), model.gravity(q)
    D = np.diag(model.damping)
    jdj = model.jacobian_dot_qdot(q, qd, pj, rj)
    jdn = model.jacobian_dot_qdot(q, qd, pn, rn)

    B = np.linalg.solve(M, Jn.T).T
    Bp = np_pinv(B)
    tau_tilde = Bp @ (rnd - jdn) + (np.eye(NV) - Bp @ B) @ l1
    tau = tau_tilde + h + g + D @ qd
    qdd = np.linalg.solve(M, tau - h - g - D @ qd)
    rj_dd = Jj @ qdd + jdj
    rn_dd = Jn @ qdd + jdn

    e = drm(M, Jj, Jn, jdqd_j=jdj, jdqd_n=jdn, rnd=rnd)
    assert e.offset.shape == (Jj.shape[0],)
    scale = 1.0 + nrm(rnd) + nrm(jdn) + nrm(jdj) + nrm(Jj) * nrm(qdd)
    tol = 1e-15 * kept_condition(B) * np.linalg.cond(M) * scale
    np.testing.assert_allclose(rj_dd, e.offset + e.matrix @ l1, rtol=0, atol=tol)
    # the offset of eq. (13) itself
    np.testing.assert_allclose(e.offset, jdj + np.linalg.solve(M, Jj.T).T @ Bp @ (rnd - jdn), rtol=0, atol=tol)
    # the hand: the least-squares part of its task is met exactly, all of it when B has full row rank
    np.testing.assert_allclose(rn_dd - jdn, B @ Bp @ (rnd - jdn), rtol=0, atol=tol)
    if e.task_rank == k:
        np.testing.assert_allclose(rn_dd, rnd, rtol=0, atol=tol)
    # the null-space torque never reaches the hand
    np.testing.assert_allclose(B @ (np.eye(NV) - Bp @ B) @ l1, 0.0, atol=tol)


@fast
@given(task=tasks, q=generic_configurations())
def test_rme_matches_numpy(models, task, q):
    _, _, Jj, Jn = setup_task(models, task, q)
    e = rme(Jj, Jn)
    R_ref = Jj @ (np.eye(NV) - np_pinv(Jn) @ Jn)
    np.testing.assert_allclose(e.matrix, R_ref, rtol=0, atol=1e-14 * kept_condition(Jn) * max(nrm(Jj), 1.0))
    assert e.task_rank == np_rank(Jn)
    check_ellipsoid(e)


@fast
@given(task=tasks, q=configurations())
def test_dme_matches_numpy(models, task, q):
    _, M, Jj, _ = setup_task(models, task, q)
    e = dme(M, Jj)
    E_ref = np.linalg.solve(M, Jj.T).T
    np.testing.assert_allclose(e.matrix, E_ref, rtol=0, atol=1e-15 * np.linalg.cond(M) * max(nrm(E_ref), 1.0))
    assert e.offset is None and e.task_rank is None
    check_ellipsoid(e)


def test_dme_rejects_non_spd_inertia():
    with pytest.raises(DrmError) as exc:
        dme(-np.eye(NV), np.ones((2, NV)))
    assert exc.value.status == DRM_ERR_NOT_SPD
    with pytest.raises(DrmError) as exc:
        drm(np.zeros((NV, NV)), np.ones((2, NV)), np.ones((2, NV)))
    assert exc.value.status == DRM_ERR_NOT_SPD


# -- singular configurations ------------------------------------------------------------------------
STRETCHED = [
    np.zeros(NV),
    np.array([0.7, 0.0, 0.0, 0.0]),
    np.array([-2.0, 0.0, 0.0, 0.0]),
    np.array([0.3, np.pi, 0.0, 0.0]),  # folded back on itself
    np.array([0.3, np.pi, np.pi, 0.0]),
    np.array([1.0, 0.0, np.pi, np.pi]),
    np.array(posture(0.0, 0.0)),
]


@pytest.mark.parametrize("name", MODEL_NAMES)
@pytest.mark.parametrize("q", STRETCHED, ids=[f"q{i}" for i in range(len(STRETCHED))])
def test_singular_configurations_finite_with_rank_drop(models, name, q):
    model = models[name]
    M = model.mass_matrix(q)
    qd = np.array([1.0, -2.0, 0.5, 1.5])
    for pj in ("tip1", "tip2", "tip3"):
        Jj, Jn = model.jacobian(q, pj, "xy"), model.jacobian(q, "tip4", "xy")
        jdj = model.jacobian_dot_qdot(q, qd, pj, "xy")
        jdn = model.jacobian_dot_qdot(q, qd, "tip4", "xy")
        rnd = np.array([0.5, -1.0])
        e = drm(M, Jj, Jn, jdqd_j=jdj, jdqd_n=jdn, rnd=rnd)
        r = rme(Jj, Jn)
        # every link tip lies on one line through the base: the hand's Jacobian has rank 1
        assert e.task_rank == 1 and r.task_rank == 1
        for x in (e.matrix, e.singular_values, e.offset, r.matrix, r.singular_values):
            assert np.all(np.isfinite(x))
        assert np.isfinite(e.measure) and np.isfinite(e.volume) and np.isfinite(r.measure)
        assert e.rank <= 2 and r.rank <= 2
        check_ellipsoid(e)
        check_ellipsoid(r)
        # A_j still annihilates B^T, and eq. (13) still holds with the least-squares hand task
        B = np.linalg.solve(M, Jn.T).T
        assert nrm(e.matrix @ B.T) <= 1e-12 * nrm(B) * nrm(np.linalg.solve(M, Jj.T))
        Bp = np_pinv(B)
        l1 = np.array([1.0, 2.0, -3.0, 0.5])
        qdd = np.linalg.solve(M, Bp @ (rnd - jdn) + (np.eye(NV) - Bp @ B) @ l1)
        np.testing.assert_allclose(Jj @ qdd + jdj, e.offset + e.matrix @ l1, rtol=0, atol=1e-10)
    # away from the singular set the hand task has full rank again
    q_generic = q + np.array([0.0, 0.4, -0.3, 0.5])
    Jn = model.jacobian(q_generic, "tip4", "xy")
    assert drm(model.mass_matrix(q_generic), model.jacobian(q_generic, "tip2", "xy"), Jn).task_rank == 2


def test_singular_configuration_map_is_finite(models):
    Q = np.array([posture(0.0, 0.0), posture(0.0, np.pi / 2), posture(np.pi / 2, 0.0), np.zeros(NV)])
    for model in models.values():
        out = model.reconfiguration_map(Q, "tip2", "tip4")
        for key in ("drmm", "rmm", "sv_drm", "sv_rme"):
            assert np.all(np.isfinite(out[key]))


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_zero_reconfiguration_matrix_has_rank_zero(models, name):
    # q2 = 0 with the hand task of full rank: link 2's tip cannot move while the hand stays put,
    # A_j and R_j are exactly zero (checked to 50 digits with mpmath)
    model = models[name]
    q = np.array([0.2, 0.0, 1.0, 0.0])
    M = model.mass_matrix(q)
    Jj, Jn = model.jacobian(q, "tip2", "xy"), model.jacobian(q, "tip4", "xy")
    e, r = drm(M, Jj, Jn), rme(Jj, Jn)
    assert e.task_rank == 2 and r.task_rank == 2
    assert nrm(e.matrix) < 1e-13 * nrm(np.linalg.solve(M, Jj.T))  # zero to roundoff
    assert e.rank == 0 and e.measure == 0.0
    assert r.rank == 0 and r.measure == 0.0


# -- volume, measure, reach, DRMSI ------------------------------------------------------------------
@pytest.mark.parametrize(
    "s, expected",
    [
        ([2.0], 2 * 2.0),
        ([3.0, 0.5], math.pi * 3.0 * 0.5),
        ([3.0, 2.0, 0.5], 4.0 / 3.0 * math.pi * 3.0 * 2.0 * 0.5),
        ([1.0, 1.0, 1.0, 1.0], math.pi**2 / 2),
        ([], 0.0),
    ],
)
def test_ellipsoid_volume_formulas(s, expected):
    assert ellipsoid_volume(np.array(s, dtype=float)) == pytest.approx(expected, rel=1e-15)
    if s:
        e = analyze(np.diag(s))
        assert e.rank == len(s)
        assert e.volume == pytest.approx(expected, rel=1e-14)
        assert e.measure == pytest.approx(float(np.prod(s)), rel=1e-14)


def test_rank_deficient_ellipsoid_volume_and_measure():
    # a line segment in the plane: rank 1, volume 2 s1, measure s1 (the zero singular value dropped)
    A = np.outer([0.6, 0.8], [1.0, 2.0, 2.0, 0.0])  # s1 = 3
    e = analyze(A)
    assert e.rank == 1
    assert e.measure == pytest.approx(3.0, rel=1e-14)
    assert e.volume == pytest.approx(6.0, rel=1e-14)
    np.testing.assert_allclose(np.abs(e.axes[:, 0]), [0.6, 0.8], atol=1e-14)
    # an ellipse in 3-space
    A = np.diag([2.0, 0.5, 0.0])
    e = analyze(A)
    assert (e.rank, e.measure) == (2, pytest.approx(1.0, rel=1e-14))
    assert e.volume == pytest.approx(math.pi, rel=1e-14)
    # nothing: rank 0
    e = analyze(np.zeros((2, 4)))
    assert (e.rank, e.measure, e.volume) == (0, 0.0, 0.0)


@fast
@given(As=structured_matrices())
def test_analyze_structured(As):
    A, s_true = As
    e = analyze(A)
    r = len(s_true)
    assert e.rank == r
    assert e.measure == pytest.approx(float(np.prod(s_true)) if r else 0.0, rel=1e-12)
    assert e.volume == pytest.approx(unit_ball_volume(r) * float(np.prod(s_true)) if r else 0.0, rel=1e-12)
    check_ellipsoid(e)


def test_ellipsoid_volume_rejects_negative_semi_axes():
    with pytest.raises(DrmError) as exc:
        ellipsoid_volume(np.array([1.0, -2.0]))
    assert exc.value.status == DRM_ERR_DOMAIN


@fast
@given(A=dense_matrices, seed=seeds())
def test_reach_against_numpy(A, seed):
    m = A.shape[0]
    d = np.random.default_rng(seed).standard_normal(m)
    d /= np.linalg.norm(d)
    assert reach(A, d) == pytest.approx(np.linalg.norm(A.T @ d), rel=1e-13, abs=1e-13)
    e = analyze(A)
    assert e.reach(d) == pytest.approx(reach(A, d), rel=1e-15, abs=0)
    # the largest reach is along the first principal axis, and it is s1
    if e.rank:
        assert reach(A, e.axes[:, 0]) == pytest.approx(e.singular_values[0], rel=1e-12)
        assert reach(A, d) <= e.singular_values[0] * (1 + 1e-12)


@pytest.mark.parametrize("d", [[1.0, 1.0], [0.0, 0.0], [0.5, 0.0], [1.0 + 1e-6, 0.0]])
def test_reach_rejects_non_unit_direction(d):
    with pytest.raises(DrmError) as exc:
        reach(np.eye(2), np.array(d))
    assert exc.value.status == DRM_ERR_DOMAIN


def test_reach_accepts_unit_within_tolerance():
    assert reach(np.eye(2), np.array([1.0 + 1e-12, 0.0])) == pytest.approx(1.0, rel=1e-11)


def test_vertical_reach_is_the_single_row_measure(models):
    """The paper's "DRMM to vertical motion" is ||A_j^T e_y||, the measure of the y row alone."""
    for model in models.values():
        q = np.array(posture(np.radians(118), np.radians(141)))
        M = model.mass_matrix(q)
        Jn = model.jacobian(q, "tip4", "xy")
        e_xy = drm(M, model.jacobian(q, "tip2", "xy"), Jn)
        e_y = drm(M, model.jacobian(q, "tip2", "y"), Jn)
        assert e_xy.reach(np.array([0.0, 1.0])) == pytest.approx(e_y.measure, rel=1e-12)


@fast
@given(
    vw=st.integers(1, 8).flatmap(
        lambda n: st.tuples(
            st.lists(finite_floats(0, 100), min_size=n, max_size=n),
            st.lists(finite_floats(-10, 10), min_size=n, max_size=n),
        )
    )
)
def test_drmsi_weighted_sum(vw):
    volumes, weights = (np.array(x) for x in vw)
    assert drmsi(weights, volumes) == pytest.approx(float(weights @ volumes), rel=1e-13, abs=1e-12)


def test_drmsi_errors():
    with pytest.raises(ValueError):
        drmsi(np.ones(2), np.ones(3))
    with pytest.raises(ValueError):
        drmsi(np.ones(0), np.ones(0))
    with pytest.raises(ValueError):
        drmsi(np.ones(2), np.array([1.0, np.inf]))


# -- bad inputs -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def arm_task():
    m = Model("manipulator")
    q = np.array([0.3, 0.5, 0.7, 0.9])
    return m, q, m.mass_matrix(q), m.jacobian(q, "tip2", "xy"), m.jacobian(q, "tip4", "xy")


def test_measure_shape_errors(arm_task):
    m, q, M, Jj, Jn = arm_task
    with pytest.raises(ValueError):
        drm(M[:3], Jj, Jn)  # M not square
    with pytest.raises(ValueError):
        drm(M, Jj[:, :3], Jn)
    with pytest.raises(ValueError):
        drm(M, Jj, Jn[:, :3])
    with pytest.raises(ValueError):
        drm(M, Jj, Jn, jdqd_j=np.zeros(2))  # only some of the offset's inputs
    with pytest.raises(ValueError):
        drm(M, Jj, Jn, jdqd_j=np.zeros(3), jdqd_n=np.zeros(2), rnd=np.zeros(2))
    with pytest.raises(ValueError):
        drm(M, Jj, Jn, jdqd_j=np.zeros(2), jdqd_n=np.zeros(2), rnd=np.array([0.0, np.nan]))
    with pytest.raises(ValueError):
        drm(M.astype(np.float32), Jj, Jn)
    with pytest.raises(ValueError):
        drm(M, Jj[None], Jn)
    with pytest.raises(ValueError):
        rme(Jj, Jn[:, :3])
    with pytest.raises(ValueError):
        rme(Jj, np.full_like(Jn, np.nan))
    with pytest.raises(ValueError):
        dme(M, np.ones((2, 3)))
    with pytest.raises(ValueError):
        reach(Jj, np.array([1.0, 0.0, 0.0]))
    with pytest.raises(ValueError):
        ellipsoid_volume(np.ones((2, 2)))


# -- bad inputs: every argument of every function, mutated (tests/support/bad_inputs.py) -------------
def _bad_input_cases() -> list[Case]:
    def good_mat(rng, m=3, n=5):
        return rng.standard_normal((m, n))

    def r_dme(M, Jj):
        return bad_inputs.np_ell(Jj @ np.linalg.inv(M))

    def r_rme(Jj, Jn):
        return bad_inputs.np_ell(Jj @ (np.eye(Jj.shape[1]) - bad_inputs.np_pinv(Jn) @ Jn))

    def c_drm(M, Jj, Jn, jdqd_j, jdqd_n, rnd):
        e = drm(M, Jj, Jn, RTOL, jdqd_j, jdqd_n, rnd)
        return bad_inputs.ell(e) + (e.offset,)

    def r_drm(M, Jj, Jn, jdqd_j, jdqd_n, rnd):
        Mi = np.linalg.inv(M)
        B = Jn @ Mi
        Bp = bad_inputs.np_pinv(B)
        A = Jj @ Mi @ (np.eye(M.shape[0]) - Bp @ B)
        return bad_inputs.np_ell(A) + (jdqd_j + Jj @ Mi @ Bp @ (rnd - jdqd_n),)

    def good_drm(rng):
        return {"M": bad_inputs.spd(rng, 5), "Jj": rng.standard_normal((2, 5)), "Jn": rng.standard_normal((2, 5)),
                "jdqd_j": rng.standard_normal(2), "jdqd_n": rng.standard_normal(2), "rnd": rng.standard_normal(2)}

    def good_reach(rng):
        d = rng.standard_normal(3)
        return {"A": rng.standard_normal((3, 5)), "direction": d / np.linalg.norm(d)}

    def r_volume(semi_axes):
        s = np.asarray(semi_axes)
        if np.any(s < 0):
            raise DrmError(-8, "reference: negative semi-axis")
        r = s.size
        return (math.pi ** (r / 2) / math.gamma(r / 2 + 1) * float(np.prod(s)) if r else 0.0,)

    free2 = Arg("A", (False, False))
    return [
        Case("analyze", [free2], lambda rng: {"A": good_mat(rng, 2, 5)}, lambda A: bad_inputs.ell(analyze(A, RTOL)),
             bad_inputs.np_ell),
        Case("dme", [Arg("M", (True, True)), Arg("Jj", (False, True))],
             lambda rng: {"M": bad_inputs.spd(rng, 4), "Jj": rng.standard_normal((2, 4))},
             lambda M, Jj: bad_inputs.ell(dme(M, Jj, RTOL)), r_dme),
        Case("rme", [Arg("Jj", (False, True)), Arg("Jn", (False, True))],
             lambda rng: {"Jj": rng.standard_normal((2, 5)), "Jn": rng.standard_normal((2, 5))},
             lambda Jj, Jn: bad_inputs.ell(rme(Jj, Jn, RTOL)), r_rme),
        # with the offset's vectors given, Jj's and Jn's rows are tied to their lengths
        Case("drm", [Arg("M", (True, True)), Arg("Jj", (True, True)), Arg("Jn", (True, True)),
                     Arg("jdqd_j", (True,)), Arg("jdqd_n", (True,)), Arg("rnd", (True,))],
             good_drm, c_drm, r_drm),
        Case("reach", [Arg("A", (True, False)), Arg("direction", (True,))], good_reach,
             lambda A, direction: (reach(A, direction),),
             lambda A, direction: (bad_inputs.norm(A.T @ direction),)),
        Case("ellipsoid_volume", [Arg("semi_axes", (False,), empty_ok=True)],
             lambda rng: {"semi_axes": rng.uniform(0.1, 2.0, 3)}, lambda semi_axes: (ellipsoid_volume(semi_axes),),
             r_volume),
        Case("drmsi", [Arg("weights", (True,)), Arg("volumes", (True,))],
             lambda rng: {"weights": rng.uniform(0, 1, 4), "volumes": rng.uniform(0, 2, 4)},
             lambda weights, volumes: (drmsi(weights, volumes),),
             lambda weights, volumes: (float(weights @ volumes),)),
    ]


BAD_INPUTS = {c.name: c for c in _bad_input_cases()}
test_every_bad_input_is_refused_or_right, test_random_bad_calls = bad_inputs.sweep_tests(BAD_INPUTS)


@pytest.mark.bad_input
def test_drm_needs_jn():
    with pytest.raises(ValueError):
        drm(np.eye(3), np.ones((1, 3)), None)


@pytest.mark.bad_input
@pytest.mark.parametrize("f", ["dme", "drm"])
def test_asymmetric_inertia(f):
    M = np.array([[2.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]])  # M[0, 1] != M[1, 0]
    J = np.array([[1.0, 0.0, 1.0]])
    with pytest.raises(ValueError):
        dme(M, J) if f == "dme" else drm(M, J, np.array([[0.0, 1.0, 0.0]]))


@pytest.mark.bad_input
def test_drm_offset_needs_all_three():
    M, J = np.eye(3), np.ones((1, 3))
    for extras in [(np.ones(1), None, None), (None, np.ones(1), None), (None, None, np.ones(1))]:
        with pytest.raises(ValueError):
            drm(M, J, J, RTOL, *extras)
