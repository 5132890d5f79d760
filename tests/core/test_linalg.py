"""bindings/core/linalg.py (runtime/linalg.c): the SVD, the pseudo-inverse, the null-space projector
and the Cholesky factor against numpy (LAPACK), at structured, low-rank, tiny and huge matrices;
and their bad inputs: every argument mutated (tests/support/bad_inputs.py), wrong dimensions,
anything a fuzzer draws."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from bindings import DrmError, analyze, cholesky, nullspace_projector, pinv, svd
from conftest import examples, finite_floats
from support import bad_inputs
from support.bad_inputs import RTOL, Arg, Case
from support.matrices import (
    dense_matrices,
    kept_condition,
    low_rank_matrices,
    np_pinv,
    np_rank,
    nrm,
    spd_matrices,
    structured_matrices,
    zero_row_matrices,
)

EPS = np.finfo(float).eps
DRM_ERR_NOT_SPD = -4
DRM_ERR_DOMAIN = -8
DRM_ERR_OVERFLOW = -10

fast = examples(40)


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


# -- wrong dimensions, bad matrices, fuzzed inputs --------------------------------------------------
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


# -- bad inputs: every argument of every function, mutated (tests/support/bad_inputs.py) -------------
def _bad_input_cases() -> list[Case]:
    def good_mat(rng, m=3, n=5):
        return rng.standard_normal((m, n))

    def c_svd(A):
        U, s, V = svd(A)
        return (s, U @ np.diag(s) @ V.T)

    def r_svd(A):
        return (np.linalg.svd(A, compute_uv=False), A)

    def c_pinv(A):
        X, r = pinv(A, RTOL)
        return (X, float(r))

    def r_pinv(A):
        return (bad_inputs.np_pinv(A), float(np.linalg.matrix_rank(A, tol=RTOL * np.linalg.norm(A, 2))))

    def c_proj(B):
        P, r = nullspace_projector(B, RTOL)
        return (P, float(r))

    def r_proj(B):
        return (np.eye(B.shape[1]) - bad_inputs.np_pinv(B) @ B,
                float(np.linalg.matrix_rank(B, tol=RTOL * np.linalg.norm(B, 2))))

    sq = Arg("A", (True, True))
    free2 = Arg("A", (False, False))
    return [
        Case("cholesky", [sq], lambda rng: {"A": bad_inputs.spd(rng, 4)}, lambda A: (cholesky(A),),
             lambda A: (np.linalg.cholesky(A),)),
        Case("svd", [free2], lambda rng: {"A": good_mat(rng)}, c_svd, r_svd),
        Case("pinv", [free2], lambda rng: {"A": good_mat(rng)}, c_pinv, r_pinv),
        Case("nullspace_projector", [Arg("B", (False, False))], lambda rng: {"B": good_mat(rng, 2, 5)}, c_proj,
             r_proj),
    ]


BAD_INPUTS = {c.name: c for c in _bad_input_cases()}
test_every_bad_input_is_refused_or_right, test_random_bad_calls = bad_inputs.sweep_tests(BAD_INPUTS)


@pytest.mark.bad_input
def test_reference_values_survive_extreme_scales():
    """The SVD scales by a power of two first: tiny and huge matrices have exact singular values."""
    A = np.array([[3.0, 0.0], [0.0, 4.0], [0.0, 0.0]])
    for scale in (1e-300, 1e-200, 1e200, 1e300):
        s = svd(A * scale)[1]
        np.testing.assert_allclose(s, [4.0 * scale, 3.0 * scale], rtol=1e-14)
    with pytest.raises(DrmError, match="overflow"):
        svd(np.full((2, 2), 1.5e308))  # s1 = 3e308
