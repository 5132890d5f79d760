"""Oracle tests of the C linear algebra and of the DME, RME and DRM measures (paper eqs. 8-24).

References are numpy (LAPACK) for the linear algebra, and for the DRM the full dynamics of
eqs. (10)-(13): a torque built from the hand task plus an arbitrary null-space torque l1, pushed
through M q'' + h + g + D q' = tau, must accelerate link j by exactly offset + A_j l1.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from bindings import (
    DEFAULT_RTOL,
    DrmError,
    Model,
    analyze,
    cholesky,
    dme,
    drm,
    drmsi,
    ellipsoid_volume,
    nullspace_projector,
    pinv,
    reach,
    rme,
    svd,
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

NV = 4
EPS = np.finfo(float).eps
DRM_ERR_NOT_SPD = -4
DRM_ERR_DOMAIN = -8
DRM_ERR_OVERFLOW = -10

fast = examples(40)


# -- strategies -------------------------------------------------------------------------------------
def _entry(bound=10.0):
    return finite_floats(-bound, bound)


shapes = st.tuples(st.integers(1, 6), st.integers(1, 6))
dense_matrices = shapes.flatmap(lambda mn: hnp.arrays(np.float64, mn, elements=_entry()))


@st.composite
def low_rank_matrices(draw):
    """Products X Y of thin random factors: rank <= r < min(m, n)."""
    m, n = draw(st.integers(2, 6)), draw(st.integers(2, 6))
    r = draw(st.integers(1, min(m, n) - 1))
    X = draw(hnp.arrays(np.float64, (m, r), elements=_entry()))
    Y = draw(hnp.arrays(np.float64, (r, n), elements=_entry()))
    return X @ Y, r


@st.composite
def zero_row_matrices(draw):
    A = draw(dense_matrices)
    zero = draw(st.lists(st.booleans(), min_size=A.shape[0], max_size=A.shape[0]))
    A = A.copy()
    A[np.array(zero, dtype=bool)] = 0.0
    return A


@st.composite
def structured_matrices(draw, full_rank=False, max_dim=6):
    """A = U_r diag(s) V_r^T with random orthonormal U, V and s in [0.1, 10]: exact rank r and a
    condition number (of the nonzero part) of at most 100. Returns (A, s)."""
    m, n = draw(st.integers(1, max_dim)), draw(st.integers(1, max_dim))
    p = min(m, n)
    r = p if full_rank else draw(st.integers(0, p))
    s = np.array(sorted(draw(st.lists(finite_floats(0.1, 10.0), min_size=r, max_size=r)), reverse=True))
    rng = np.random.default_rng(draw(seeds()))
    U = np.linalg.qr(rng.standard_normal((m, m)))[0]
    V = np.linalg.qr(rng.standard_normal((n, n)))[0]
    A = U[:, :r] @ np.diag(s) @ V[:, :r].T
    return A, s


@st.composite
def spd_matrices(draw):
    n = draw(st.integers(1, 6))
    X = draw(hnp.arrays(np.float64, (n, n), elements=_entry()))
    return X @ X.T + 0.1 * np.eye(n)


# (measured point j, hand point n) and the task rows of each
POINT_PAIRS = [("tip2", "tip4"), ("tip1", "tip4"), ("tip3", "tip4"), ("tip1", "tip3"), ("tip2", "tip3")]
ROWS_J = ["xy", "y", "x", [0, 1, 5]]
ROWS_N = ["xy", "y", [0, 1, 5]]
tasks = st.tuples(
    st.sampled_from(MODEL_NAMES), st.sampled_from(POINT_PAIRS), st.sampled_from(ROWS_J), st.sampled_from(ROWS_N)
)


def setup_task(models, task, q):
    name, (pj, pn), rj, rn = task
    model = models[name]
    return model, model.mass_matrix(q), model.jacobian(q, pj, rj), model.jacobian(q, pn, rn)


# -- numpy references -------------------------------------------------------------------------------
def np_pinv(A, rtol=DEFAULT_RTOL):
    return np.linalg.pinv(A, rcond=rtol)


def np_rank(A, rtol=DEFAULT_RTOL):
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0


def kept_condition(A, rtol=DEFAULT_RTOL):
    """s_1 / s_r over the singular values the rank rule keeps (1 for a zero matrix)."""
    s = np.linalg.svd(A, compute_uv=False)
    r = np_rank(A, rtol)
    return float(s[0] / s[r - 1]) if r else 1.0


def nrm(x):
    return float(np.linalg.norm(np.atleast_1d(x), 2 if np.ndim(x) == 2 else None))


def unit_ball_volume(r):
    return math.pi ** (r / 2) / math.gamma(r / 2 + 1)


# -- SVD --------------------------------------------------------------------------------------------
def check_svd(A):
    m, n = A.shape
    p = min(m, n)
    U, s, V = svd(A)
    assert U.shape == (m, p) and s.shape == (p,) and V.shape == (n, p)
    s_np = np.linalg.svd(A, compute_uv=False)
    smax = s_np[0]
    assert np.all(np.isfinite(U)) and np.all(np.isfinite(s)) and np.all(np.isfinite(V))
    assert np.all(s >= 0.0)
    assert np.all(np.diff(s) <= 0.0), s
    np.testing.assert_allclose(s, s_np, rtol=0, atol=1e-12 * smax)
    assert nrm(U @ np.diag(s) @ V.T - A) <= 1e-13 * smax
    # orthonormal columns, also where s is zero
    np.testing.assert_allclose(U.T @ U, np.eye(p), rtol=0, atol=1e-13)
    np.testing.assert_allclose(V.T @ V, np.eye(p), rtol=0, atol=1e-13)
    return U, s, V


@fast
@given(A=dense_matrices)
def test_svd_dense(A):
    check_svd(A)


@fast
@given(Ar=low_rank_matrices())
def test_svd_low_rank_product(Ar):
    A, r = Ar
    _, s, _ = check_svd(A)
    # beyond the factors' inner dimension everything is roundoff
    assert np.all(s[r:] <= 1e-13 * max(s[0], 1e-300))


@fast
@given(A=zero_row_matrices())
def test_svd_zero_rows(A):
    U, s, V = check_svd(A)
    # the left singular vectors of nonzero singular values have no weight on the zero rows
    zero = np.all(A == 0.0, axis=1)
    r = np_rank(A, 1e-12) if np.any(A) else 0
    np.testing.assert_allclose(U[zero][:, :r], 0.0, atol=1e-12)


@fast
@given(As=structured_matrices())
def test_svd_structured_singular_values(As):
    A, s_true = As
    _, s, _ = check_svd(A)
    r = len(s_true)
    np.testing.assert_allclose(s[:r], s_true, rtol=1e-13)
    assert np.all(s[r:] <= 1e-13 * max(s_true.max(initial=0.0), 1.0))


@pytest.mark.parametrize(
    "A",
    [
        np.zeros((1, 1)),
        np.zeros((3, 2)),
        np.zeros((2, 5)),
        np.eye(4),
        np.diag([3.0, 3.0, 1.0]),  # repeated singular values
        np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0], [2.0, 4.0, 6.0]]),
        np.array([[0.0, 5.0]]),
        np.array([[1.0], [-1.0], [2.0]]),
        np.array([[1.0, 1.0], [1.0, 1.0 + 1e-10]]),
    ],
    ids=["zero1x1", "zero3x2", "zero2x5", "eye4", "repeated", "rank1_3x3", "row", "column", "near_singular"],
)
def test_svd_special_matrices(A):
    check_svd(A)


@pytest.mark.parametrize("scale", [1e-300, 1e-200, 1e-160, 1e160, 1e200, 1e300])
@pytest.mark.parametrize("transpose", [False, True])
def test_svd_full_dynamic_range(scale, transpose):
    """Regression: sums of squares once overflowed beyond ~1e154 and underflowed below ~1e-154."""
    A = np.array([[3.0, 1.0], [1.0, 2.0], [0.5, -1.0]])
    A = A.T if transpose else A
    U, s, V = svd(scale * A)
    np.testing.assert_allclose(s, scale * np.linalg.svd(A, compute_uv=False), rtol=1e-13)
    np.testing.assert_allclose(U @ np.diag(s) @ V.T, scale * A, rtol=0, atol=1e-13 * scale * 4)
    np.testing.assert_allclose(U.T @ U, np.eye(2), atol=1e-13)
    np.testing.assert_allclose(V.T @ V, np.eye(2), atol=1e-13)
    # the ellipse's measure s1 s2 overflows a double beyond ~1e154: a status, not an inf
    if math.log10(scale) * 2 + math.log10(float(np.prod(np.linalg.svd(A, compute_uv=False)))) > 308:
        with pytest.raises(DrmError) as exc:
            analyze(scale * A)
        assert exc.value.status == DRM_ERR_OVERFLOW
    else:
        assert analyze(scale * A).rank == 2


# an ordinary 2 x 4 matrix (condition number 2: runtime A_j of the rod arm at posture (157, 39) deg)
# on which a one-sided Jacobi stopping at |gamma| <= eps ||g_p|| ||g_q|| never stops: after the
# first rotation |gamma| alternates between 1.03 and 1.09 times that threshold
JACOBI_CYCLE = np.frombuffer(
    bytes.fromhex(
        "fcefec452ddad53f20382c78f29bf2bf5ad41d9e97d9d7bfa0c6ed75589fb7bf"
        "3ed9a22166b8f43f21f36befff53e1bfc52dfd13338f9fbfa8ebbd037abd9dbf"
    ),
    dtype="<f8",
).reshape(2, 4)


@pytest.mark.parametrize("transpose", [False, True])
def test_svd_converges_on_rounding_level_cycle(transpose):
    """Regression: a stopping test at plain eps made drm_svd return DRM_ERR_NO_CONVERGENCE here."""
    A = JACOBI_CYCLE.T if transpose else JACOBI_CYCLE
    check_svd(A)
    np.testing.assert_allclose(analyze(A).singular_values, [1.7014663320077963, 0.8329557212092957], rtol=1e-13)


# rank 1 with a second column 1e-145 times the first: after the rotation that column's entries
# are ~1e-160 and their squares subnormal
TINY_COLUMN = np.frombuffer(
    bytes.fromhex("48d6e8a80f053e406085a3946f2b27a26f4de398381d5240b0adb65724f63ba2"), dtype="<f8"
).reshape(2, 2)


@pytest.mark.parametrize("transpose", [False, True])
def test_svd_tiny_column_keeps_unit_vectors(transpose):
    """Regression: column norms summed into subnormals once left a column of U with norm 1.21."""
    check_svd(TINY_COLUMN.T if transpose else TINY_COLUMN)


# -- pseudo-inverse and projector -------------------------------------------------------------------
def check_moore_penrose(A, Ap, tol_rel):
    """The four Penrose identities, each relative to the size of its terms."""
    na, nap = max(nrm(A), 1e-300), max(nrm(Ap), 1e-300)
    AAp, ApA = A @ Ap, Ap @ A
    assert nrm(A @ Ap @ A - A) <= tol_rel * na
    assert nrm(Ap @ A @ Ap - Ap) <= tol_rel * nap
    assert nrm(AAp.T - AAp) <= tol_rel
    assert nrm(ApA.T - ApA) <= tol_rel


@fast
@given(As=structured_matrices())
def test_pinv_structured(As):
    A, s_true = As
    Ap, rank = pinv(A)
    assert Ap.shape == A.shape[::-1]
    assert rank == len(s_true)
    check_moore_penrose(A, Ap, 1e-12)
    np.testing.assert_allclose(Ap, np_pinv(A), rtol=0, atol=1e-12 * max(nrm(Ap), 1.0))
    if len(s_true):
        assert abs(nrm(Ap) - 1.0 / s_true[-1]) <= 1e-12 / s_true[-1]


@fast
@given(A=dense_matrices)
def test_pinv_dense(A):
    Ap, rank = pinv(A)
    assert rank == np_rank(A)
    s = np.linalg.svd(A, compute_uv=False)
    kappa = kept_condition(A)
    dropped = s[rank] / s[0] if rank < s.size and s[0] > 0 else 0.0  # truncated part, <= rtol
    check_moore_penrose(A, Ap, 1e-13 * kappa + 2 * dropped * kappa)
    if kappa < 1e6 and dropped == 0.0:
        np.testing.assert_allclose(Ap, np_pinv(A), rtol=0, atol=1e-13 * kappa * max(nrm(Ap), 1.0))


def test_pinv_rank_tolerance():
    A = np.diag([1.0, 1e-6])
    assert pinv(A)[1] == 2
    Ap, rank = pinv(A, rtol=1e-3)
    assert rank == 1
    np.testing.assert_allclose(Ap, np.diag([1.0, 0.0]), atol=1e-15)
    # the boundary: sigma <= rtol * sigma_1 is zero
    assert pinv(np.diag([1.0, 0.5]), rtol=0.5)[1] == 1
    assert pinv(np.diag([1.0, 0.5]), rtol=0.4999)[1] == 2
    # rtol = 0 keeps every nonzero singular value
    assert pinv(np.diag([1.0, 1e-100]), rtol=0.0)[1] == 2
    Z, rank = pinv(np.zeros((2, 3)))
    assert rank == 0 and Z.shape == (3, 2) and np.all(Z == 0.0)


@fast
@given(B=dense_matrices)
def test_nullspace_projector(B):
    P, rank = nullspace_projector(B)
    n = B.shape[1]
    assert P.shape == (n, n)
    assert rank == np_rank(B)
    np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-13)
    np.testing.assert_allclose(P @ P, P, rtol=0, atol=1e-12)
    assert abs(np.trace(P) - (n - rank)) < 1e-12
    # B P = 0 up to what the rank rule dropped
    s = np.linalg.svd(B, compute_uv=False)
    dropped = s[rank] if rank < s.size else 0.0
    assert nrm(B @ P) <= 1e-13 * max(s[0], 1e-300) + 2 * dropped
    if kept_condition(B) < 1e6:
        np.testing.assert_allclose(P, np.eye(n) - np_pinv(B) @ B, rtol=0, atol=1e-13 * kept_condition(B) + 1e-14)


# -- Cholesky ---------------------------------------------------------------------------------------
@fast
@given(A=spd_matrices())
def test_cholesky_against_numpy(A):
    L = cholesky(A)
    L_np = np.linalg.cholesky(A)
    cond = np.linalg.cond(A)
    np.testing.assert_array_equal(np.triu(L, 1), 0.0)
    np.testing.assert_allclose(L, L_np, rtol=0, atol=1e-14 * cond * np.abs(L_np).max())
    np.testing.assert_allclose(L @ L.T, A, rtol=0, atol=1e-14 * np.abs(A).max())


@fast
@given(A=spd_matrices(), junk=finite_floats(-1e3, 1e3))
def test_cholesky_reads_only_the_lower_triangle(A, junk):
    garbage = A + np.triu(np.full(A.shape, junk), 1)
    np.testing.assert_array_equal(cholesky(garbage), cholesky(A))


@pytest.mark.parametrize(
    "A",
    [
        np.array([[1.0, 2.0], [2.0, 1.0]]),  # indefinite
        -np.eye(3),
        np.zeros((2, 2)),
        np.array([[1.0, 1.0], [1.0, 1.0]]),  # singular PSD
        np.array([[1.0, 1.0], [1.0, 1.0 + 1e-15]]),  # a pivot below 64 eps of its diagonal
        np.array([[0.0]]),
    ],
    ids=["indefinite", "negative", "zero", "singular", "tiny_pivot", "zero1x1"],
)
def test_cholesky_rejects_non_spd(A):
    with pytest.raises(DrmError) as exc:
        cholesky(A)
    assert exc.value.status == DRM_ERR_NOT_SPD


def test_cholesky_shape_errors():
    with pytest.raises(ValueError):
        cholesky(np.ones((2, 3)))
    with pytest.raises(ValueError):
        cholesky(np.array([[1.0, np.nan], [np.nan, 1.0]]))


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


# -- maps over many configurations ------------------------------------------------------------------
MAP_ROWS = [("xy", "xy"), ("y", "xy"), ([0, 1, 5], "xy"), ("xy", [0, 1, 5]), ("x", "y")]


@examples(20)
@given(
    name=st.sampled_from(MODEL_NAMES),
    pair=st.sampled_from(POINT_PAIRS),
    rows=st.sampled_from(MAP_ROWS),
    Q=st.lists(configurations(), min_size=1, max_size=5).map(np.array),
)
def test_reconfiguration_map_matches_pointwise(models, name, pair, rows, Q):
    model = models[name]
    pj, pn = pair
    rj, rn = rows
    out = model.reconfiguration_map(Q, pj, pn, rows_j=rj, rows_n=rn)
    p = min(len(model.jacobian(Q[0], pj, rj)), NV)
    assert out["sv_drm"].shape == (len(Q), p) and out["drmm"].shape == (len(Q),)
    for c, q in enumerate(Q):
        M = model.mass_matrix(q)
        Jj, Jn = model.jacobian(q, pj, rj), model.jacobian(q, pn, rn)
        e, r = drm(M, Jj, Jn), rme(Jj, Jn)
        # the map computes its matrices its own way: agreement is to rounding on the scale of
        # J_j M^-1 (DRM) and J_j (RME), not bit for bit
        for key, ell, scale in (
            ("drm", e, nrm(np.linalg.solve(M, Jj.T))),
            ("rme", r, nrm(Jj)),
        ):
            sv = out[f"sv_{key}"][c]
            measure = out["drmm" if key == "drm" else "rmm"][c]
            rank = out[f"rank_{key}"][c]
            cond = np.linalg.cond(M) * kept_condition(Jn) if key == "drm" else kept_condition(Jn)
            np.testing.assert_allclose(sv, ell.singular_values, rtol=0, atol=1e-15 * cond * max(scale, 1e-300))
            # where the rank decision is not made on roundoff, rank and measure agree too
            kept = ell.singular_values[: ell.rank]
            dropped = ell.singular_values[ell.rank:]
            if ell.rank == 0 or kept[-1] > 1e-6 * scale and np.all(dropped < 1e-12 * scale):
                assert rank == ell.rank
                np.testing.assert_allclose(measure, ell.measure, rtol=1e-12 if ell.rank else 0, atol=0)


def test_reconfiguration_map_rtol_and_empty(models):
    model = models["manipulator"]
    Q = np.array([posture(1.0, 1.0), posture(2.0, 0.5)])
    loose = model.reconfiguration_map(Q, "tip2", "tip4", rtol=0.5)
    for c, q in enumerate(Q):
        M = model.mass_matrix(q)
        e = drm(M, model.jacobian(q, "tip2", "xy"), model.jacobian(q, "tip4", "xy"), rtol=0.5)
        assert loose["rank_drm"][c] == e.rank
        assert loose["drmm"][c] == pytest.approx(e.measure, rel=1e-13)
    empty = model.reconfiguration_map(np.zeros((0, NV)), "tip2", "tip4")
    assert all(v.shape[0] == 0 for v in empty.values())


def test_reconfiguration_map_agrees_at_tiny_scale(models):
    """Regression: the map's own Jacobi path once underflowed here (rank 0, DRMM 0) where drm()
    gave rank 1 and DRMM 3.4e-234."""
    model = models["manipulator"]
    q = np.array([0.0, 1.1917924424036812e-235, 0.0, 0.0])
    out = model.reconfiguration_map(q[None], "tip2", "tip4", rows_j="x", rows_n="y")
    Jj, Jn = model.jacobian(q, "tip2", "x"), model.jacobian(q, "tip4", "y")
    e, r = drm(model.mass_matrix(q), Jj, Jn), rme(Jj, Jn)
    assert (out["rank_drm"][0], out["rank_rme"][0]) == (e.rank, r.rank)
    np.testing.assert_allclose([out["drmm"][0], out["rmm"][0]], [e.measure, r.measure], rtol=1e-13)


@pytest.fixture(scope="module")
def posture_grid():
    """The paper's posture family on a 1-degree grid of (q2, q4) in 1..179 deg."""
    deg = np.arange(1, 180)
    G2, G4 = np.meshgrid(deg, deg, indexing="ij")
    Q = np.array([posture(np.radians(a), np.radians(b)) for a, b in zip(G2.ravel(), G4.ravel())])
    return G2.ravel(), G4.ravel(), Q


def test_posture_family_keeps_tips_on_the_axis(models, posture_grid):
    _, _, Q = posture_grid
    model = models["manipulator"]
    for q in Q[::97]:
        P = model.point_positions(q)
        assert abs(P[1, 1]) < 1e-14 and abs(P[3, 1]) < 1e-14


def test_paper_peaks(models, posture_grid):
    """Section II-D: link 2's RMM peaks at (q2, q4) = (90, 90) deg and, with the mass at the link
    tips (``manipulator_paper``), its DRMM at (118, 141) deg. Task: link 2's tip in x-y, hand =
    link 4's tip in x-y, rtol = DEFAULT_RTOL."""
    G2, G4, Q = posture_grid
    rod = models["manipulator"].reconfiguration_map(Q, "tip2", "tip4", rows_j="xy", rows_n="xy")
    paper = models["manipulator_paper"].reconfiguration_map(Q, "tip2", "tip4", rows_j="xy", rows_n="xy")
    i = int(np.argmax(rod["rmm"]))
    assert (G2[i], G4[i]) == (90, 90)
    # the RMM is kinematic: the mass model does not enter
    np.testing.assert_array_equal(paper["rmm"], rod["rmm"])
    i = int(np.argmax(paper["drmm"]))
    assert (G2[i], G4[i]) == (118, 141)
    # a proper maximum: full rank everywhere on the open grid, and the peak is unique
    assert np.all(paper["rank_drm"] == 2) and np.all(rod["rank_rme"] == 2)
    assert np.sum(paper["drmm"] == paper["drmm"][i]) == 1


# -- bad inputs -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def arm():
    m = Model("manipulator")
    q = np.array([0.3, 0.5, 0.7, 0.9])
    return m, q, m.mass_matrix(q), m.jacobian(q, "tip2", "xy"), m.jacobian(q, "tip4", "xy")


BAD_VECTORS = [
    np.zeros(NV, dtype=np.float32),
    np.zeros(NV, dtype=np.int64),  # arrays must already be float64 (module docstring)
    np.zeros(NV, dtype=bool),
    np.zeros(NV, dtype=complex),
    np.zeros(NV - 1),
    np.zeros(NV + 1),
    # np.zeros((1, NV)) was here: since issue 17 it is a batch of one configuration (tests/test_batch.py)
    np.zeros((NV, 1, 1)),
    np.float64(0.0),
    np.array([0.0, np.nan, 0.0, 0.0]),
    np.array([0.0, 0.0, np.inf, 0.0]),
    np.array([-np.inf, 0.0, 0.0, 0.0]),
    [0.0, 0.0, 0.0],
    [[0.0, 0.0], [0.0, 0.0, 0.0]],
    "abcd",
    None,
    [True, False, True, False],
    np.array(["a", "b", "c", "d"]),
    np.array([0.0, 0.0, 0.0, 0.0], dtype=object),
]


@pytest.mark.parametrize("bad", BAD_VECTORS, ids=[f"bad{i}" for i in range(len(BAD_VECTORS))])
def test_model_kernels_reject_bad_q(arm, bad):
    m, q, *_ = arm
    calls = [
        lambda x: m.mass_matrix(x),
        lambda x: m.gravity(x),
        lambda x: m.bias(x, q),
        lambda x: m.bias(q, x),
        lambda x: m.jacobian(x, "tip1"),
        lambda x: m.jacobian_dot_qdot(q, x, "tip1"),
        lambda x: m.point_positions(x),
        lambda x: m.link_poses(x),
        lambda x: m.com(x),
        lambda x: m.com_jacobian(x),
        lambda x: m.dynamics(x, q),
    ]
    for call in calls:
        with pytest.raises(ValueError):
            call(bad)


def test_python_number_lists_are_converted(arm):
    m, q, M, *_ = arm
    np.testing.assert_array_equal(m.mass_matrix([0, 0, 0, 0]), m.mass_matrix(np.zeros(NV)))
    np.testing.assert_array_equal(m.mass_matrix(q.tolist()), M)
    np.testing.assert_array_equal(m.bias([0, 1, 0, 0], [1, 1, 1, 1]), m.bias(np.array([0.0, 1, 0, 0]), np.ones(NV)))
    U, s, V = svd([[3, 0], [0, 2]])
    np.testing.assert_allclose(s, [3.0, 2.0])


def test_non_contiguous_inputs_equal_contiguous(arm):
    m, q, M, Jj, Jn = arm
    wide = np.zeros(2 * NV)
    wide[::2] = q
    view = wide[::2]
    assert not view.flags.c_contiguous
    np.testing.assert_array_equal(m.mass_matrix(view), M)
    np.testing.assert_array_equal(m.jacobian(view, "tip2", "xy"), Jj)
    np.testing.assert_array_equal(m.bias(view, view[::-1]), m.bias(q, q[::-1].copy()))

    rng = np.random.default_rng(7)
    big = rng.standard_normal((5, 8))
    for A in (big[:, ::2], big[::2, 1::3], big.T, np.asfortranarray(big)):
        ref = np.ascontiguousarray(A)
        for got, want in zip(svd(A), svd(ref)):
            np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(pinv(A)[0], pinv(ref)[0])
        np.testing.assert_array_equal(nullspace_projector(A)[0], nullspace_projector(ref)[0])
        np.testing.assert_array_equal(analyze(A).matrix, ref)
        np.testing.assert_allclose(svd(A)[0] @ np.diag(svd(A)[1]) @ svd(A)[2].T, ref, atol=1e-13)

    # column-major and strided copies of the measures' inputs
    Mf, Jjf = np.asfortranarray(M), np.asfortranarray(Jj)
    wideJ = np.zeros((2, 2 * NV))
    wideJ[:, ::2] = Jn
    for got, want in [
        (drm(Mf, Jjf, wideJ[:, ::2]).matrix, drm(M, Jj, Jn).matrix),
        (rme(Jjf, wideJ[:, ::2]).matrix, rme(Jj, Jn).matrix),
        (dme(Mf, Jj[:, :]).matrix, dme(M, Jj).matrix),
    ]:
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(cholesky(Mf), cholesky(M))

    Q = rng.uniform(-3, 3, (6, NV))
    Qf = np.asfortranarray(Q)
    stride = np.zeros((12, NV))
    stride[::2] = Q
    ref = m.reconfiguration_map(Q, "tip2", "tip4")
    for Qv in (Qf, stride[::2]):
        got = m.reconfiguration_map(Qv, "tip2", "tip4")
        for key in ref:
            np.testing.assert_array_equal(got[key], ref[key])


# (2, 2, 2) was here too: since issue 17 it is a batch of two 2 x 2 matrices for all but cholesky
@pytest.mark.parametrize("shape", [(2,), (2, 2, 2, 2), ()])
def test_matrix_functions_reject_wrong_dimensions(shape):
    bad = np.ones(shape)
    for f in (svd, pinv, nullspace_projector, analyze, cholesky):
        with pytest.raises(ValueError):
            f(bad)
    with pytest.raises(ValueError):
        cholesky(np.ones((2, 2, 2)))


@pytest.mark.parametrize(
    "bad",
    [np.ones((2, 2), dtype=np.float32), np.ones((2, 2), dtype=np.int32), np.array([[1.0, np.nan]]),
     np.array([[np.inf, 1.0]]), np.zeros((0, 3)), np.zeros((3, 0)), np.zeros((1, 1025))],
    ids=["float32", "int32", "nan", "inf", "no_rows", "no_columns", "too_wide"],
)
def test_matrix_functions_reject_bad_matrices(bad):
    for f in (svd, pinv, nullspace_projector, analyze):
        with pytest.raises(ValueError):
            f(bad)


def test_measure_shape_errors(arm):
    m, q, M, Jj, Jn = arm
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


@pytest.mark.parametrize("rtol", [-0.1, 1.0, 1.5, np.nan, np.inf, -np.inf])
def test_rtol_outside_unit_interval(arm, rtol):
    m, q, M, Jj, Jn = arm
    Q = np.array([q])
    for call in (
        lambda: pinv(M, rtol),
        lambda: nullspace_projector(Jn, rtol),
        lambda: analyze(Jj, rtol),
        lambda: dme(M, Jj, rtol),
        lambda: rme(Jj, Jn, rtol),
        lambda: drm(M, Jj, Jn, rtol),
        lambda: m.reconfiguration_map(Q, "tip2", "tip4", rtol=rtol),
    ):
        with pytest.raises(ValueError):
            call()


def test_rtol_zero_is_allowed(arm):
    m, q, M, Jj, Jn = arm
    assert drm(M, Jj, Jn, 0.0).rank == 2
    assert m.reconfiguration_map(np.array([q]), "tip2", "tip4", rtol=0.0)["rank_drm"][0] == 2


def test_rtol_none_is_a_value_error(arm):
    m, q, M, Jj, Jn = arm
    with pytest.raises(ValueError):
        drm(M, Jj, Jn, None)


@pytest.mark.parametrize("point", ["tip0", "tip5", "", "TIP1", 4, -1, 1.5, True, None, b"tip1"])
def test_unknown_points(arm, point):
    m, q, *_ = arm
    for call in (
        lambda: m.jacobian(q, point),
        lambda: m.jacobian_dot_qdot(q, q, point),
        lambda: m.reconfiguration_map(np.array([q]), point, "tip4"),
        lambda: m.reconfiguration_map(np.array([q]), "tip2", point),
    ):
        with pytest.raises(ValueError):
            call()


def test_point_indices_and_numpy_integers(arm):
    m, q, *_ = arm
    np.testing.assert_array_equal(m.jacobian(q, np.int64(1)), m.jacobian(q, "tip2"))
    np.testing.assert_array_equal(m.jacobian(q, 3), m.jacobian(q, "tip4"))


@pytest.mark.parametrize("rows", ["q", "xq", [6], [-1], [], "", [0.5], ["x", "w"], [None], [[0, 1]]])
def test_bad_rows(arm, rows):
    m, q, *_ = arm
    for call in (
        lambda: m.jacobian(q, "tip1", rows=rows),
        lambda: m.jacobian_dot_qdot(q, q, "tip1", rows=rows),
        lambda: m.reconfiguration_map(np.array([q]), "tip2", "tip4", rows_j=rows),
        lambda: m.reconfiguration_map(np.array([q]), "tip2", "tip4", rows_n=rows),
    ):
        with pytest.raises(ValueError):
            call()


def test_named_rows(arm):
    m, q, *_ = arm
    J = m.jacobian(q, "tip3")
    np.testing.assert_array_equal(m.jacobian(q, "tip3", rows="wz"), J[[5]])
    np.testing.assert_array_equal(m.jacobian(q, "tip3", rows=["x", "wz"]), J[[0, 5]])
    np.testing.assert_array_equal(m.jacobian(q, "tip3", rows=np.array([1, 0])), J[[1, 0]])


def test_map_rejects_more_than_six_rows(arm):
    m, q, *_ = arm
    with pytest.raises(ValueError):
        m.reconfiguration_map(np.array([q]), "tip2", "tip4", rows_j="xyzxyzx")


def test_rows_reject_bools(arm):
    m, q, *_ = arm
    with pytest.raises(ValueError):
        m.jacobian(q, "tip1", rows=[True])


def test_rows_reject_a_bare_int(arm):
    m, q, *_ = arm
    with pytest.raises(ValueError):
        m.jacobian(q, "tip1", rows=7)


@pytest.mark.parametrize(
    "Q",
    [np.zeros(NV), np.zeros((2, NV + 1)), np.zeros((2, NV, 1)), np.zeros((2, NV), dtype=np.float32),
     np.full((2, NV), np.nan), [[0.0] * NV, [0.0] * (NV - 1)]],
    ids=["1d", "wrong_nv", "3d", "float32", "nan", "ragged"],
)
def test_map_rejects_bad_configurations(arm, Q):
    m, *_ = arm
    with pytest.raises(ValueError):
        m.reconfiguration_map(Q, "tip2", "tip4")


@pytest.mark.parametrize("name", ["nope", "", 3, None, "Manipulator"])
def test_unknown_models(name):
    with pytest.raises(ValueError):
        Model(name)


def _fuzz_arrays(dtype):
    if dtype is np.float64:
        elements = st.one_of(finite_floats(-1e3, 1e3), st.sampled_from([np.nan, np.inf, -np.inf]))
    elif dtype is np.float32:
        elements = st.floats(-1e3, 1e3, width=32)
    elif dtype is np.int64:
        elements = st.integers(-5, 5)
    else:
        elements = st.booleans()
    return hnp.arrays(dtype, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5), elements=elements)


@examples(60)
@given(
    A=st.one_of(
        st.sampled_from([np.float64, np.float32, np.int64, np.bool_]).flatmap(_fuzz_arrays),
        st.lists(st.lists(st.one_of(st.integers(-5, 5), finite_floats(-5, 5)), max_size=4), max_size=4),
    )
)
def test_fuzz_matrix_inputs_never_crash(A):
    """Whatever goes in, the result is right or a ValueError / DrmError: never a crash."""
    for f in (svd, pinv, analyze):
        try:
            out = f(A)
        except (ValueError, DrmError):
            continue
        a = np.asarray(A)
        assert a.ndim == 2 and a.size and a.dtype.kind in "fiu" and a.dtype != np.float32
        a = a.astype(float)
        assert np.all(np.isfinite(a))
        if f is svd:
            U, s, V = out
            np.testing.assert_allclose(U @ np.diag(s) @ V.T, a, atol=1e-12 * max(1.0, np.abs(a).max()))
