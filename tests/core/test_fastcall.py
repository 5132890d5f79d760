"""bindings.core._fastcall against the general path, as a property (issue 17).

The compiled single calls must give bit for bit what the general (cffi) path gives, or decline
(None) so that the general path answers: for any array a caller may pass, of any shape, dtype,
byte order or layout, with NaN or Inf anywhere. The general path is forced by an ndarray subclass
(the compiled calls take exact ndarrays only), so each example compares the two implementations of
one promise: equal results, or the same error with the same message.

And its guards, one by one: a call whose inputs are already what C reads (C-contiguous float64
ndarrays of the right shapes) goes straight to C; anything else must come back None, so that the
general path converts, checks and names the argument. Each guard test checks that exact inputs
take the compiled call, then feeds it what its guards must send back: another dtype, another byte
order, a non-contiguous view, an ndarray subclass, NaN or Inf (found in C), a bad rtol, another
shape; and the public function's answer (the same values, or the named error). Removing any one guard fails a test here."""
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


# == the guards, one by one ==========================================================================
HUMANOID = "humanoid_r_toe"


@pytest.fixture(scope="module")
def problem():
    m = Model(HUMANOID)
    q = np.random.default_rng(3).uniform(-0.6, 0.6, m.nv)
    M = np.ascontiguousarray(m.mass_matrix(q))
    Jj = np.ascontiguousarray(m.jacobian(q, "knee_s", "xyz"))
    Jn = np.ascontiguousarray(m.jacobian(q, "head", "xyz"))
    return M, Jj, Jn


# name -> (call, the arguments' names in order)
MEASURES = {
    "svd": (lambda M, Jj, Jn, **kw: svd(Jj), ("A",)),
    "pinv": (lambda M, Jj, Jn, **kw: pinv(Jn, **kw), ("A",)),
    "nullspace_projector": (lambda M, Jj, Jn, **kw: nullspace_projector(Jn, **kw), ("B",)),
    "analyze": (lambda M, Jj, Jn, **kw: analyze(Jj, **kw), ("A",)),
    "dme": (lambda M, Jj, Jn, **kw: dme(M, Jj, **kw), ("M", "Jj")),
    "rme": (lambda M, Jj, Jn, **kw: rme(Jj, Jn, **kw), ("Jj", "Jn")),
    "drm": (lambda M, Jj, Jn, **kw: drm(M, Jj, Jn, **kw), ("M", "Jj", "Jn")),
}
ROLE = {"svd": {"A": 1}, "pinv": {"A": 2}, "nullspace_projector": {"B": 2}, "analyze": {"A": 1},
        "dme": {"M": 0, "Jj": 1}, "rme": {"Jj": 1, "Jn": 2}, "drm": {"M": 0, "Jj": 1, "Jn": 2}}


def _same(a, b):
    fa, fb = _flat(a), _flat(b)
    assert len(fa) == len(fb)
    for x, y in zip(fa, fb):
        assert x.shape == y.shape and np.array_equal(x, y)


FC = api._fastcall
R = api.DEFAULT_RTOL
# name -> the compiled call the public function tries first, on the same arguments
COMPILED = {
    "svd": lambda M, Jj, Jn, rtol=R: FC.svd(Jj),
    "pinv": lambda M, Jj, Jn, rtol=R: FC.pinv(Jn, rtol),
    "nullspace_projector": lambda M, Jj, Jn, rtol=R: FC.proj(Jn, rtol),
    "analyze": lambda M, Jj, Jn, rtol=R: FC.ellipsoid(Jj, rtol),
    "dme": lambda M, Jj, Jn, rtol=R: FC.dme(M, Jj, rtol),
    "rme": lambda M, Jj, Jn, rtol=R: FC.rme(Jj, Jn, rtol),
    "drm": lambda M, Jj, Jn, rtol=R: FC.drm(M, Jj, Jn, rtol),
}


@pytest.mark.parametrize("name", sorted(MEASURES))
def test_measure_fast_path_guards(problem, name):
    call, names = MEASURES[name]
    args = list(problem)
    fast = COMPILED[name]
    ref = call(*args)
    assert fast(*args) is not None, "exact inputs did not take the compiled call"
    _same(call(*args), ref)
    for arg in names:
        i = ROLE[name][arg]
        # another layout: a Fortran-ordered copy of the same values, same shape (C must not read it raw)
        bad = list(args)
        bad[i] = np.asfortranarray(args[i])
        if not bad[i].flags.c_contiguous:
            assert fast(*bad) is None
            _same(call(*bad), ref)
        # a strided view of the same values
        bad = list(args)
        wide = np.zeros((args[i].shape[0], 2 * args[i].shape[1]))
        wide[:, ::2] = args[i]
        bad[i] = wide[:, ::2]
        assert fast(*bad) is None
        _same(call(*bad), ref)
        # a subclass: the general path's answer, the same values
        bad = list(args)
        bad[i] = args[i].view(Sub)
        assert fast(*bad) is None
        _same(call(*bad), ref)
        # a list of lists: converted by the general path
        bad = list(args)
        bad[i] = args[i].tolist()
        assert fast(*bad) is None
        _same(call(*bad), ref)
        # float32 of the same shape: refused, named (C would read half the bytes as doubles)
        bad = list(args)
        bad[i] = args[i].astype(np.float32)
        assert fast(*bad) is None
        with pytest.raises(ValueError, match=rf"^{arg}: expected dtype float64"):
            call(*bad)
        # big-endian float64: another dtype object, refused as well
        bad = list(args)
        bad[i] = args[i].astype(">f8")
        assert fast(*bad) is None
        with pytest.raises(ValueError, match=rf"^{arg}: expected dtype float64"):
            call(*bad)
        # NaN and Inf: found in C, named here
        for v in (np.nan, np.inf):
            bad = list(args)
            bad[i] = args[i].copy()
            bad[i][-1, -1] = v
            assert fast(*bad) is None
            with pytest.raises(ValueError, match=rf"^{arg}: must be finite"):
                call(*bad)
        # another shape: the general path's shape check
        bad = list(args)
        bad[i] = np.ascontiguousarray(args[i][:, :-1])
        if len(names) > 1:
            with pytest.raises(ValueError):
                call(*bad)
        else:  # a smaller matrix is another problem: its own plan, the general path's answer
            sub = list(bad)
            sub[i] = bad[i].view(Sub)
            _same(call(*bad), call(*sub))
            _same(call(*bad), call(*sub))
    if name != "svd":
        for r in (float("nan"), 1.5, -0.1, 1.0):
            assert fast(*args, rtol=r) is None
            with pytest.raises(ValueError, match="^rtol:"):
                call(*args, rtol=r)
        # an int rtol: the general path converts it (the compiled call takes floats only)
        assert fast(*args, rtol=0) is None
        _same(call(*args, rtol=0), call(*args, rtol=0.0))
    _same(call(*args), ref)


def test_fast_dme_drm_asymmetric_m_named(problem):
    M, Jj, Jn = problem
    dme(M, Jj), drm(M, Jj, Jn)
    A = M.copy()
    A[0, 1] += 1.0
    with pytest.raises(ValueError, match="^M: must be symmetric"):
        dme(A, Jj)
    with pytest.raises(ValueError, match="^M: must be symmetric"):
        drm(A, Jj, Jn)


def test_fast_results_are_fresh(problem):
    """The fast path returns copies, not the scratch it shares with the next call."""
    M, Jj, Jn = problem
    e1 = drm(M, Jj, Jn)
    keep = e1.matrix.copy(), e1.singular_values.copy(), e1.axes.copy()
    drm(M, 2.0 * Jj, Jn)
    for x, y in zip((e1.matrix, e1.singular_values, e1.axes), keep):
        assert np.array_equal(x, y)
    U, s, V = svd(Jj)
    U2, s2, V2 = svd(2.0 * Jj)
    assert not np.shares_memory(U, U2) and not np.shares_memory(s, s2) and not np.shares_memory(V, V2)
    P1, _ = pinv(Jn)
    P2, _ = pinv(Jn)
    assert not np.shares_memory(P1, P2)


# -- the kernels' single-call path ------------------------------------------------------------------
@pytest.fixture(scope="module")
def hum():
    return Model(HUMANOID)


def _kernels(m):
    return {
        "mass_matrix": lambda q, qd: m.mass_matrix(q),
        "bias": lambda q, qd: m.bias(q, qd),
        "gravity": lambda q, qd: m.gravity(q),
        "jacobian": lambda q, qd: m.jacobian(q, "head"),
        "jacobian_rows": lambda q, qd: m.jacobian(q, "head", "xz"),
        "jacobians": lambda q, qd: m.jacobians(q),
        "jacobian_dot_qdot": lambda q, qd: m.jacobian_dot_qdot(q, qd, "toe_f"),
        "point_positions": lambda q, qd: m.point_positions(q),
        "com": lambda q, qd: m.com(q),
        "com_jacobian": lambda q, qd: m.com_jacobian(q),
        "com_jacobian_dot_qdot": lambda q, qd: m.com_jacobian_dot_qdot(q, qd),
        "dynamics": lambda q, qd: m.dynamics(q, qd),
    }


def _t(r):
    return list(r) if isinstance(r, tuple) else [r]


@pytest.mark.parametrize("name", sorted(_kernels(Model("manipulator"))))
def test_kernel_fast_path_guards(hum, name):
    f = _kernels(hum)[name]
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-1, 1, hum.nv), rng.uniform(-1, 1, hum.nv)
    ref = _t(f(q, qd))
    ref2 = _t(f(2 * q, qd))
    for a, b in zip(ref, ref2):
        assert not np.shares_memory(a, b)  # fresh results, not the context's buffers
    for a, b in zip(ref, _t(f(q, qd))):
        assert np.array_equal(a, b)
    # a strided q (every other element of a longer array): the same values
    wide = np.zeros(2 * hum.nv)
    wide[::2] = q
    for a, b in zip(ref, _t(f(wide[::2], qd))):
        assert np.array_equal(a, b)
    for a, b in zip(ref, _t(f(q.view(Sub), qd))):
        assert np.array_equal(np.asarray(a), np.asarray(b))
    with pytest.raises(ValueError, match="^q: expected dtype float64"):
        f(q.astype(np.float32), qd)
    with pytest.raises(ValueError, match="^q: expected dtype float64"):
        f(q.astype(">f8"), qd)
    with pytest.raises(ValueError, match="^q: expected shape"):
        f(q[:-1].copy(), qd)
    for v in (np.nan, np.inf, -np.inf):
        bad = q.copy()
        bad[4] = v
        with pytest.raises(ValueError, match="^q: must be finite"):
            f(bad, qd)
    if name in ("bias", "jacobian_dot_qdot", "com_jacobian_dot_qdot", "dynamics"):
        with pytest.raises(ValueError, match="^qd: expected dtype float64"):
            f(q, qd.astype(np.float32))
        with pytest.raises(ValueError, match="^qd: must be finite"):
            f(q, np.full(hum.nv, np.nan))
        wide[::2] = qd
        for a, b in zip(ref, _t(f(q, wide[::2]))):
            assert np.array_equal(a, b)


def test_single_results_are_c_ordered(hum):
    """M and J of one configuration come back C-ordered: they enter the measures' fast path as they
    are (a transposed view would be copied there first)."""
    q = np.linspace(-0.5, 0.5, hum.nv)
    M, J, Jr = hum.mass_matrix(q), hum.jacobian(q, "head"), hum.jacobian(q, "knee_s", "xyz")
    for x in (M, J, Jr, hum.com_jacobian(q), hum.point_positions(q), hum.dynamics(q, q)[0]):
        assert x.flags.c_contiguous
    _same(drm(M, Jr, J[:3]), drm(M.view(Sub), Jr, J[:3]))
    assert hum.point_positions(q).shape == (len(hum.points), 3)
