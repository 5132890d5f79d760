"""bindings/core/arrays.py and scratch.py: how every call takes its arguments and gives its results.

The batched forms (a leading axis N on every array argument, one C loop) against the single calls
they stand for, and the thread safety of one Model shared by threads (each thread its own scratch).
A batch runs, problem by problem, the same C code as a single call: the results must be the same
bits (np.array_equal, not a tolerance). The `out=` forms must write exactly what the call returns.

And the conversion of inputs (lists, strided and Fortran-order views, tolerances), and the
refusals of bad batches, bad tolerances and bad out= arrays, each naming its argument.
"""
from __future__ import annotations

import re

import threading

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bindings import (
    Model,
    analyze,
    available_models,
    cholesky,
    dme,
    drm,
    nullspace_projector,
    pinv,
    rme,
    svd,
)
from conftest import examples
from support.bad_inputs import RTOL

NV = 4

HUMANOID = "humanoid_r_toe"


@pytest.fixture(scope="module")
def hum():
    return Model(HUMANOID)


@pytest.fixture(scope="module")
def arm():
    return Model("manipulator")


def _same(a, b, what=""):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{what}: {a.shape} != {b.shape}"
    assert np.array_equal(a, b), f"{what}: differs by {np.max(np.abs(a - b))}"


def _configs(seed, count, nv, qd_scale=2.0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (count, nv)), rng.uniform(-qd_scale, qd_scale, (count, nv))


def _kernel_calls(model):
    pt = model.points[-1]
    return {
        "mass_matrix": (lambda q, qd, **kw: model.mass_matrix(q, **kw)),
        "bias": (lambda q, qd, **kw: model.bias(q, qd, **kw)),
        "gravity": (lambda q, qd, **kw: model.gravity(q, **kw)),
        "point_positions": (lambda q, qd, **kw: model.point_positions(q, **kw)),
        "jacobian": (lambda q, qd, **kw: model.jacobian(q, pt, **kw)),
        "jacobian_rows": (lambda q, qd, **kw: model.jacobian(q, pt, "xz", **kw)),
        "jacobians": (lambda q, qd, **kw: model.jacobians(q, **kw)),
        "jacobian_dot_qdot": (lambda q, qd, **kw: model.jacobian_dot_qdot(q, qd, pt, **kw)),
        "com": (lambda q, qd, **kw: model.com(q, **kw)),
        "com_jacobian": (lambda q, qd, **kw: model.com_jacobian(q, **kw)),
        "com_jacobian_dot_qdot": (lambda q, qd, **kw: model.com_jacobian_dot_qdot(q, qd, **kw)),
        "dynamics": (lambda q, qd, **kw: model.dynamics(q, qd, **kw)),
    }


KERNELS = sorted(_kernel_calls(type("stub", (), {"points": ["p"]})()))


def _as_tuple(x):
    return x if isinstance(x, tuple) else (x,)


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("model_name", ["manipulator", HUMANOID])
@examples(5)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 7))
def test_kernel_batches_are_the_single_calls(model_name, name, seed, count):
    model = Model(model_name) if model_name == "manipulator" else _HUM[0]
    f = _kernel_calls(model)[name]
    Q, QD = _configs(seed, count, model.nv)
    batch = _as_tuple(f(Q, QD))
    for c in range(count):
        one = _as_tuple(f(Q[c], QD[c]))
        for i, (b, o) in enumerate(zip(batch, one)):
            _same(b[c], o, f"{name} output {i} at {c}")


_HUM = [Model(HUMANOID)]


@pytest.mark.parametrize("name", KERNELS)
def test_kernel_batches_of_none(hum, name):
    f = _kernel_calls(hum)[name]
    Q = np.zeros((0, hum.nv))
    one = _as_tuple(f(np.zeros(hum.nv), np.zeros(hum.nv)))
    for b, o in zip(_as_tuple(f(Q, Q)), one):
        assert b.shape == (0,) + o.shape


def test_batched_poses_and_kinematics(hum):
    Q, _ = _configs(3, 4, hum.nv)
    T = hum.link_poses(Q)
    fk = hum.forward_kinematics(Q)
    for c in range(4):
        _same(T[c], hum.link_poses(Q[c]), "link_poses")
        one = hum.forward_kinematics(Q[c])
        for p in hum.points:
            _same(fk[p][c], one[p], f"forward_kinematics {p}")


@pytest.mark.parametrize("name", KERNELS)
def test_out_writes_what_the_call_returns(hum, name):
    f = _kernel_calls(hum)[name]
    for Q, QD in (_configs(5, 1, hum.nv), _configs(6, 3, hum.nv)):
        for q, qd in ((Q[0], QD[0]), (Q, QD)):
            want = _as_tuple(f(q, qd))
            # a previous result's layout is written in place; a plain C-order array is copied into
            for layout in ("result", "c_order"):
                bufs = tuple(np.full_like(w, np.nan) if layout == "result" else np.full(w.shape, np.nan) for w in want)
                out = bufs if isinstance(f(q, qd), tuple) else bufs[0]
                if layout == "c_order" and name == "dynamics":
                    out = out[:3] + (f(q, qd)[3] * np.nan,)  # J: a previous result (the layout it needs)
                got = _as_tuple(f(q, qd, out=out))
                for g, b, w in zip(got, _as_tuple(out), want):
                    assert g is b, f"{name}: out= not returned"
                    _same(g, w, f"{name} out= ({layout})")


def _spd(rng, n):
    R = rng.standard_normal((n, n))
    M = R @ R.T + n * np.eye(n)
    return (M + M.T) / 2


def _measure_problem(seed, count, n=6, m=3, k=2):
    rng = np.random.default_rng(seed)
    M = np.stack([_spd(rng, n) for _ in range(count)]) if count else np.zeros((0, n, n))
    return M, rng.standard_normal((count, m, n)), rng.standard_normal((count, k, n)), rng


def _ell_fields(e, c=None):
    pick = (lambda x: x) if c is None else (lambda x: None if x is None else x[c])
    return (pick(e.matrix), pick(e.singular_values), pick(e.axes), pick(e.rank), pick(e.measure), pick(e.volume),
            pick(e.offset), pick(e.task_rank))


def _same_ell(b, c, o, what):
    for i, (x, y) in enumerate(zip(_ell_fields(b, c), _ell_fields(o))):
        if y is None:
            assert x is None, f"{what}: field {i}"
        else:
            _same(x, y, f"{what}: field {i}")


@examples(20)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 6), n=st.integers(1, 8), m=st.integers(1, 4),
       k=st.integers(1, 4))
def test_measure_batches_are_the_single_calls(seed, count, n, m, k):
    M, Jj, Jn, rng = _measure_problem(seed, count, n, m, k)
    aj, an, rnd = rng.standard_normal((count, m)), rng.standard_normal((count, k)), rng.standard_normal((count, k))
    batches = {
        "dme": (dme(M, Jj), lambda c: dme(M[c], Jj[c])),
        "rme": (rme(Jj, Jn), lambda c: rme(Jj[c], Jn[c])),
        "drm": (drm(M, Jj, Jn), lambda c: drm(M[c], Jj[c], Jn[c])),
        "drm_offset": (drm(M, Jj, Jn, 1e-9, aj, an, rnd), lambda c: drm(M[c], Jj[c], Jn[c], 1e-9, aj[c], an[c], rnd[c])),
        "analyze": (analyze(Jj), lambda c: analyze(Jj[c])),
    }
    for name, (b, single) in batches.items():
        for c in range(count):
            _same_ell(b, c, single(c), f"{name} at {c}")
    U, s, V = svd(Jj)
    Ap, ra = pinv(Jj)
    P, rp = nullspace_projector(Jn)
    for c in range(count):
        for x, y in zip((U[c], s[c], V[c]), svd(Jj[c])):
            _same(x, y, "svd")
        _same(Ap[c], pinv(Jj[c])[0], "pinv")
        assert ra[c] == pinv(Jj[c])[1]
        _same(P[c], nullspace_projector(Jn[c])[0], "nullspace_projector")
        assert rp[c] == nullspace_projector(Jn[c])[1]


def test_measure_batches_of_none():
    M, Jj, Jn, _ = _measure_problem(1, 0)
    e = drm(M, Jj, Jn)
    assert e.matrix.shape == (0, 3, 6) and e.rank.shape == (0,) and e.task_rank.shape == (0,)
    assert svd(Jj)[1].shape == (0, 3)
    assert pinv(Jj)[0].shape == (0, 6, 3)


# -- threads ----------------------------------------------------------------------------------------
def test_two_threads_on_one_model(hum):
    """Threads share one Model: each call takes its own workspace, so every result is the one a
    lone call gives (a shared workspace would mix the threads' scratch)."""
    Q, QD = _configs(11, 400, hum.nv)
    want_M = hum.mass_matrix(Q)
    want = hum.dynamics(Q, QD)
    singles = [hum.bias(Q[c], QD[c]) for c in range(40)]
    errors = []
    barrier = threading.Barrier(3)

    def batched():
        barrier.wait()
        for _ in range(10):
            got = hum.dynamics(Q, QD)
            if not all(np.array_equal(g, w) for g, w in zip(got, want)):
                errors.append("dynamics batch")

    def single():
        barrier.wait()
        for _ in range(25):
            for c in range(40):
                if not np.array_equal(hum.bias(Q[c], QD[c]), singles[c]):
                    errors.append(f"bias {c}")
            if not np.array_equal(hum.mass_matrix(Q), want_M):
                errors.append("mass_matrix batch")

    threads = [threading.Thread(target=batched), threading.Thread(target=single), threading.Thread(target=batched)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[:5]
    assert len(hum._pool) >= 1


def test_two_threads_on_the_measures():
    M, Jj, Jn, _ = _measure_problem(5, 300)
    want = drm(M, Jj, Jn)
    errors = []

    def run():
        for _ in range(5):
            e = drm(M, Jj, Jn)
            if not np.array_equal(e.matrix, want.matrix) or not np.array_equal(e.singular_values, want.singular_values):
                errors.append("drm")

    threads = [threading.Thread(target=run) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


# == the conversion of inputs: lists, views, tolerances ================================================
@pytest.fixture(scope="module")
def arm_task():
    m = Model("manipulator")
    q = np.array([0.3, 0.5, 0.7, 0.9])
    return m, q, m.mass_matrix(q), m.jacobian(q, "tip2", "xy"), m.jacobian(q, "tip4", "xy")


def test_python_number_lists_are_converted(arm_task):
    m, q, M, *_ = arm_task
    np.testing.assert_array_equal(m.mass_matrix([0, 0, 0, 0]), m.mass_matrix(np.zeros(NV)))
    np.testing.assert_array_equal(m.mass_matrix(q.tolist()), M)
    np.testing.assert_array_equal(m.bias([0, 1, 0, 0], [1, 1, 1, 1]), m.bias(np.array([0.0, 1, 0, 0]), np.ones(NV)))
    U, s, V = svd([[3, 0], [0, 2]])
    np.testing.assert_allclose(s, [3.0, 2.0])


def test_non_contiguous_inputs_equal_contiguous(arm_task):
    m, q, M, Jj, Jn = arm_task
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


@pytest.mark.parametrize("rtol", [-0.1, 1.0, 1.5, np.nan, np.inf, -np.inf])
def test_rtol_outside_unit_interval(arm_task, rtol):
    m, q, M, Jj, Jn = arm_task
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


def test_rtol_zero_is_allowed(arm_task):
    m, q, M, Jj, Jn = arm_task
    assert drm(M, Jj, Jn, 0.0).rank == 2
    assert m.reconfiguration_map(np.array([q]), "tip2", "tip4", rtol=0.0)["rank_drm"][0] == 2


def test_rtol_none_is_a_value_error(arm_task):
    m, q, M, Jj, Jn = arm_task
    with pytest.raises(ValueError):
        drm(M, Jj, Jn, None)


RTOLS_BAD = [np.nan, np.inf, -np.inf, -1e-3, 1.0, 2.0, "x", 1e308]


@pytest.mark.bad_input
@pytest.mark.parametrize("rtol", RTOLS_BAD)
def test_bad_tolerances(arm, rtol):
    A = np.arange(6.0).reshape(2, 3) + 1.0
    M = np.eye(3) * 2.0
    calls = [lambda: pinv(A, rtol), lambda: nullspace_projector(A, rtol), lambda: analyze(A, rtol),
             lambda: dme(M, A, rtol), lambda: rme(A, A[:1], rtol), lambda: drm(M, A, A[:1], rtol),
             lambda: arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", "tip4", rtol=rtol)]
    for c in calls:
        with pytest.raises(ValueError):
            c()


@pytest.mark.bad_input
@pytest.mark.parametrize("rtol", [None, [1e-9]])
def test_non_numeric_tolerances(rtol):
    with pytest.raises(ValueError):
        pinv(np.eye(2), rtol)


# == bad batches and out= arrays ======================================================================
@pytest.fixture(scope="module")
def first_humanoid():
    return Model([n for n in available_models() if n.startswith("humanoid")][0])


@pytest.mark.bad_input
def test_batch_shapes_are_checked(first_humanoid):
    n = first_humanoid.nv
    Q = np.zeros((4, n))
    for bad in (np.zeros((4, n + 1)), np.zeros((4, 2, n)), np.zeros((0,)), np.zeros((n, 4))):
        with pytest.raises(ValueError, match="q"):
            first_humanoid.mass_matrix(bad)
    for qd in (np.zeros((3, n)), np.zeros(n), np.zeros((4, n, 1))):
        with pytest.raises(ValueError, match="qd"):
            first_humanoid.bias(Q, qd)
    M, J = np.stack([np.eye(5)] * 3), np.ones((3, 2, 5))
    with pytest.raises(ValueError, match="Jj"):
        dme(M, np.ones((2, 2, 5)))  # batch axes differ
    with pytest.raises(ValueError, match="Jn"):
        drm(M, J, np.ones((2, 5)))  # one argument batched, another not
    with pytest.raises(ValueError, match="M"):
        drm(np.ones((3, 5, 4)), J, J)
    with pytest.raises(ValueError, match="rnd"):
        drm(M, J, J, RTOL, np.zeros((3, 2)), np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="A"):
        svd(np.ones((2, 3, 4, 5)))


@pytest.mark.bad_input
def test_batches_of_none_are_empty(first_humanoid):
    n = first_humanoid.nv
    assert first_humanoid.mass_matrix(np.zeros((0, n))).shape == (0, n, n)
    M, h, g, J = first_humanoid.dynamics(np.zeros((0, n)), np.zeros((0, n)))
    assert M.shape == (0, n, n) and h.shape == (0, n) and J.shape == (0, len(first_humanoid.points), 6, n)
    e = drm(np.zeros((0, 5, 5)), np.zeros((0, 2, 5)), np.zeros((0, 2, 5)))
    assert e.matrix.shape == (0, 2, 5) and e.measure.shape == (0,)
    assert pinv(np.zeros((0, 2, 5)))[0].shape == (0, 5, 2)


@pytest.mark.bad_input
def test_a_bad_batch_item_is_named(first_humanoid):
    Q = np.zeros((5, first_humanoid.nv))
    Q[3, 2] = np.nan
    with pytest.raises(ValueError, match=r"q: must be finite.*batch item 3"):
        first_humanoid.mass_matrix(Q)
    with pytest.raises(ValueError, match=r"qd: must be finite.*batch item 3"):
        first_humanoid.bias(np.zeros((5, first_humanoid.nv)), Q)
    M = np.stack([np.eye(4)] * 3)
    J = np.ones((3, 2, 4))
    J[1, 0, 0] = np.inf
    with pytest.raises(ValueError, match=r"Jj: must be finite.*batch item 1"):
        drm(M, J, np.ones((3, 2, 4)))
    M[2, 0, 1] = 1.0  # asymmetric at item 2
    with pytest.raises(ValueError, match=r"M: must be symmetric.*batch item 2"):
        dme(M, np.ones((3, 2, 4)))


@pytest.mark.bad_input
@pytest.mark.parametrize("batch", [None, 3])
def test_bad_out_arrays(first_humanoid, batch):
    n = first_humanoid.nv
    lead = () if batch is None else (batch,)
    q = np.zeros(lead + (n,))
    M = first_humanoid.mass_matrix(q)
    ro = M.copy()
    ro.setflags(write=False)
    bad = {
        "shape": np.zeros(lead + (n, n + 1)),
        "dtype": np.zeros(lead + (n, n), dtype=np.float32),
        "read-only": ro,
        "a list": M.tolist(),
    }
    for what, out in bad.items():
        with pytest.raises(ValueError, match="out"):
            first_humanoid.mass_matrix(q, out=out)
    # out aliasing the input: a buffer that holds q itself
    buf = np.zeros(lead + (n, n))
    qv = buf[..., 0, :]  # q lives in out's first row
    with pytest.raises(ValueError, match="out"):
        first_humanoid.mass_matrix(qv, out=buf)
    with pytest.raises(ValueError, match="out"):
        first_humanoid.bias(q, qv, out=buf[..., 0, :])
    h = first_humanoid.bias(q, q)
    with pytest.raises(ValueError, match="out"):
        first_humanoid.dynamics(q, q, out=(M, h, h))  # a tuple of 3
    with pytest.raises(ValueError, match="out"):
        first_humanoid.dynamics(q, q, out=(M, h, M, first_humanoid.jacobians(q)))
    with pytest.raises(ValueError, match="out"):
        first_humanoid.jacobian(q, "head", "xy", out=np.zeros(lead + (3, n)))
    A = np.ones(lead + (2, 5))
    with pytest.raises(ValueError, match="out"):
        pinv(A, out=np.zeros(lead + (2, 5)))
    with pytest.raises(ValueError, match="out"):
        nullspace_projector(A, out=np.zeros(lead + (5, 5)).T)  # not C-contiguous (batch: wrong shape)
    buf = np.ones(lead + (5, 2))
    with pytest.raises(ValueError, match="out"):
        pinv(buf.reshape(lead + (2, 5)), out=buf)  # A+ over A
    # the good form works
    assert first_humanoid.mass_matrix(q, out=np.empty_like(M)).shape == M.shape


@pytest.mark.bad_input
@pytest.mark.parametrize("batch", [None, 3])
def test_outputs_that_overlap_each_other_are_refused_by_name(batch):
    """Every pair of a call's outputs: h written over M's row, M over the Jacobians' block, g over h;
    the outputs as they were, and nothing wrong returned. Disjoint views of one buffer are fine."""
    from bindings import Model

    arm = Model("manipulator")
    n, npt = arm.nv, len(arm.points)
    lead = () if batch is None else (batch,)
    q, qd = np.full(lead + (n,), 0.3), np.full(lead + (n,), -0.2)
    ref = arm.dynamics(q, qd)
    M, h, g, J = (np.zeros(lead + s) for s in ((n, n), (n,), (n,), (npt, 6, n)))
    flatJ = J.reshape(-1)
    cases = {
        "out[1]: shares memory with out[0]": (M, M[..., 1, :], g, J),
        "out[2]: shares memory with out[1]": (M, h, h, J),
        "out[3]: shares memory with out[0]": (flatJ[:M.size].reshape(M.shape), h, g, J),
    }
    for msg, out in cases.items():
        with pytest.raises(ValueError, match=re.escape(msg)):
            arm.dynamics(q, qd, out=out)
    # disjoint parts of one buffer: accepted, and right
    buf = np.zeros(lead + (2 * n + n * n,))
    got = arm.dynamics(q, qd, out=(buf[..., :n * n].reshape(lead + (n, n)), buf[..., n * n:n * n + n],
                                   buf[..., n * n + n:], np.zeros(lead + (npt, 6, n))))
    for a, b in zip(got, ref):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-15)


@pytest.mark.bad_input
def test_a_batch_over_the_limit_is_refused_before_it_is_copied(monkeypatch):
    """Q of more than MAX_BATCH rows: one line, from the shape alone (a broadcast view: a copy or a
    result would need memory the view does not have), for every batched path."""
    import bindings.core.arrays as arrays
    from bindings import Model

    arm = Model("manipulator")
    monkeypatch.setattr(arrays, "MAX_BATCH", 5)
    Q = np.broadcast_to(np.zeros(arm.nv), (6, arm.nv))  # strided: the copying path
    for call in (lambda: arm.mass_matrix(Q), lambda: arm.bias(Q, Q), lambda: arm.dynamics(Q, Q),
                 lambda: arm.mass_matrix(np.zeros((6, arm.nv))), lambda: arm.jacobian(Q.tolist(), "tip2"),
                 lambda: arm.reconfiguration_map(Q, "tip2", "tip4")):
        with pytest.raises(ValueError, match="a batch of 6 configurations, more than the 5"):
            call()
    assert arm.mass_matrix(np.zeros((5, arm.nv))).shape == (5, arm.nv, arm.nv)


@pytest.mark.bad_input
def test_out_of_an_empty_batch(first_humanoid):
    n = first_humanoid.nv
    out = np.empty((0, n, n))
    assert first_humanoid.mass_matrix(np.zeros((0, n)), out=out) is out
