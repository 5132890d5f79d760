"""bindings.core._fastcall against the general path, as a property (issue 17).

The compiled single calls must give bit for bit what the general (cffi) path gives, or decline
(None) so that the general path answers: for any array a caller may pass, of any shape, dtype,
byte order or layout, with NaN or Inf anywhere. The general path is forced by an ndarray subclass
(the compiled calls take exact ndarrays only), so each example compares the two implementations of
one promise: equal results, or the same error with the same message."""
from __future__ import annotations

import gc

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bindings.core as api
from bindings import Model, analyze, dme, drm, nullspace_projector, pinv, rme, svd


class Sub(np.ndarray):
    pass


def _general(x):
    return x.view(Sub) if isinstance(x, np.ndarray) else x


def _flat(r):
    if isinstance(r, tuple):
        return [np.asarray(x) for x in r]
    if isinstance(r, np.ndarray):
        return [r]
    return [r.matrix, r.singular_values, r.axes, np.asarray(r.rank), np.asarray(r.measure), np.asarray(r.volume),
            np.asarray(-1 if r.task_rank is None else r.task_rank)]


def _outcome(f, *args):
    try:
        return "ok", _flat(f(*args))
    except (ValueError, api.DrmError) as e:
        return type(e).__name__, str(e)


def _agree(f, args):
    """f on args (the compiled call where it applies) against f with every array a subclass view."""
    a = _outcome(f, *args)
    b = _outcome(f, *[_general(x) for x in args])
    assert a[0] == b[0], (a, b)
    if a[0] != "ok":
        assert a[1] == b[1]
        return
    assert len(a[1]) == len(b[1])
    for x, y in zip(a[1], b[1]):
        assert x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True)
        assert x.strides == y.strides  # the same layout: C order, or the same transposed views
        assert type(x) is np.ndarray


@st.composite
def arrays(draw, shape):
    """An array of about ``shape`` (sometimes another), in a dtype, byte order and layout a caller
    might pass, maybe with a NaN or Inf."""
    if draw(st.integers(0, 9)) == 0:  # another shape
        shape = tuple(max(0, d + draw(st.integers(-1, 1))) for d in shape)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    x = rng.uniform(-1.0, 1.0, shape)
    kind = draw(st.sampled_from(["c", "c", "c", "f", "strided", "f4", ">f8", "i8", "readonly"]))
    if draw(st.integers(0, 5)) == 0 and x.size:
        x.flat[draw(st.integers(0, x.size - 1))] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    if kind == "f":
        x = np.asfortranarray(x)
    elif kind == "strided" and x.ndim:
        w = np.zeros(shape[:-1] + (2 * shape[-1],))
        w[..., ::2] = x
        x = w[..., ::2]
    elif kind in ("f4", ">f8"):
        x = x.astype(kind)
    elif kind == "i8":  # an int array cannot hold the NaN
        x = np.nan_to_num(x, posinf=1.0, neginf=-1.0).astype(kind)
    elif kind == "readonly":
        x.setflags(write=False)
    return x


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def task():
    m = Model("humanoid_r_toe")
    q = np.random.default_rng(9).uniform(-0.6, 0.6, m.nv)
    return m.mass_matrix(q), m.jacobian(q, "knee_s", "xyz"), m.jacobian(q, "head", "xyz")


@SETTINGS
@given(data=st.data(), m=st.integers(0, 5), n=st.integers(0, 7), rtol=st.sampled_from([1e-9, 0.5, 0, 1.0]))
def test_matrix_measures_agree(data, m, n, rtol):
    A = data.draw(arrays((m, n)))
    _agree(svd, [A])
    for f in (pinv, nullspace_projector, analyze):
        _agree(lambda a, f=f: f(a, rtol=rtol), [A])


@SETTINGS
@given(data=st.data(), which=st.sampled_from(["M", "Jj", "Jn"]), rtol=st.sampled_from([1e-9, 0.3]))
def test_task_measures_agree(task, data, which, rtol):
    M, Jj, Jn = task
    args = {"M": M, "Jj": Jj, "Jn": Jn}
    args[which] = data.draw(arrays(args[which].shape))
    if which == "M" and data.draw(st.booleans()):
        args["M"] = np.ascontiguousarray(M + 1e-3 * np.eye(len(M))[::-1])  # not symmetric: refused, named
    _agree(lambda M, Jj: dme(M, Jj, rtol=rtol), [args["M"], args["Jj"]])
    _agree(lambda Jj, Jn: rme(Jj, Jn, rtol=rtol), [args["Jj"], args["Jn"]])
    _agree(lambda M, Jj, Jn: drm(M, Jj, Jn, rtol=rtol), [args["M"], args["Jj"], args["Jn"]])


@pytest.fixture(scope="module")
def models():
    return [Model("manipulator"), Model("humanoid_r_toe")]


@SETTINGS
@given(data=st.data(), which=st.integers(0, 1))
def test_kernels_agree(models, data, which):
    m = models[which]
    q = data.draw(arrays((m.nv,)))
    qd = data.draw(arrays((m.nv,)))
    p = m.points[data.draw(st.integers(0, len(m.points) - 1))]
    for f in (m.mass_matrix, m.gravity, m.point_positions, m.com, m.com_jacobian, m.jacobians,
              lambda q: m.jacobian(q, p), lambda q: m.jacobian(q, p, "xz")):
        _agree(f, [q])
    for f in (m.bias, m.com_jacobian_dot_qdot, m.dynamics, lambda q, qd: m.jacobian_dot_qdot(q, qd, p)):
        _agree(f, [q, qd])


def test_a_kernel_outlives_its_model():
    """A compiled call keeps the table (and its workspace) alive: the Model may go first."""
    m = Model("humanoid_r_toe")
    q = np.linspace(-0.4, 0.4, m.nv)
    ref = m.jacobian(q, "head")
    f = m._fjac["head"]
    del m
    gc.collect()
    assert np.array_equal(f(q), ref)


def test_compiled_results_are_fresh_c_arrays():
    m = Model("humanoid_r_toe")
    q = np.linspace(-0.4, 0.4, m.nv)
    for r in (m.mass_matrix(q), m.jacobian(q, "head"), m.jacobians(q), *m.dynamics(q, q)):
        assert type(r) is np.ndarray and r.dtype == np.float64 and r.flags.c_contiguous and r.flags.writeable
        assert r.flags.owndata
    a, b = m.dynamics(q, q), m.dynamics(q, q)
    for x, y in zip(a, b):
        assert not np.shares_memory(x, y)


@settings(max_examples=200, deadline=None)
@given(r=st.integers(0, 9), c=st.integers(0, 9), seed=st.integers(0, 2**32 - 1))
def test_the_transpose_at_every_small_shape(r, c, seed):
    """The compiled calls' transpose (2 x 2 blocks, then the odd row and column) against numpy's,
    at every parity of rows and columns: C's (r x c) column-major block is X (c, r) in C order."""
    X = np.random.default_rng(seed).standard_normal((c, r))
    T = api._fastcall._transpose(X)
    assert T.shape == (r, c) and T.flags.c_contiguous and np.array_equal(T, X.T)


@SETTINGS
@given(data=st.data(), which=st.integers(0, 1), N=st.integers(0, 4))
def test_batched_kernels_agree(models, data, which, N):
    """The compiled batch (N exact configurations, the GIL released) against the general path."""
    m = models[which]
    Q = data.draw(arrays((N, m.nv)))
    QD = data.draw(arrays((N, m.nv)))
    p = m.points[data.draw(st.integers(0, len(m.points) - 1))]
    for f in (m.mass_matrix, m.gravity, m.point_positions, m.com_jacobian, m.jacobians, m.link_poses,
              lambda Q: m.jacobian(Q, p, "xz")):
        _agree(f, [Q])
    for f in (m.bias, m.dynamics, lambda Q, QD: m.jacobian_dot_qdot(Q, QD, p)):
        _agree(f, [Q, QD])


def test_batched_results_are_the_general_paths_views():
    """A compiled batch returns what the general path returns: the same values, shapes and strides
    (matrices as transposed views of C's column-major blocks)."""
    m = Model("humanoid_r_toe")
    Q = np.random.default_rng(2).uniform(-0.5, 0.5, (5, m.nv))
    assert m._kM.batch(Q) is not None  # the compiled batch takes exact inputs
    for a, b in zip(_flat(m.dynamics(Q, Q)), _flat(m.dynamics(Q.view(Sub), Q.view(Sub)))):
        assert a.shape == b.shape and a.strides == b.strides and np.array_equal(a, b)
