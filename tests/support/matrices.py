"""The matrix strategies and numpy references that the linear algebra's and the measures' tests
share (tests/core/test_linalg.py, test_measures.py, test_model.py), and the arm's tasks."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from bindings import DEFAULT_RTOL
from conftest import MODEL_NAMES, finite_floats, seeds

# -- strategies -------------------------------------------------------------------------------------
def entry(bound=10.0):
    return finite_floats(-bound, bound)


shapes = st.tuples(st.integers(1, 6), st.integers(1, 6))
dense_matrices = shapes.flatmap(lambda mn: hnp.arrays(np.float64, mn, elements=entry()))


@st.composite
def low_rank_matrices(draw):
    """Products X Y of thin random factors: rank <= r < min(m, n)."""
    m, n = draw(st.integers(2, 6)), draw(st.integers(2, 6))
    r = draw(st.integers(1, min(m, n) - 1))
    X = draw(hnp.arrays(np.float64, (m, r), elements=entry()))
    Y = draw(hnp.arrays(np.float64, (r, n), elements=entry()))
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
    X = draw(hnp.arrays(np.float64, (n, n), elements=entry()))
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
