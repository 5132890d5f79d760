"""The batched forms (a leading axis N on every array argument, one C loop) against the single
calls they stand for, and the thread safety of one Model shared by threads.

A batch runs, problem by problem, the same C code as a single call: the results must be the same
bits (np.array_equal, not a tolerance). The `out=` forms must write exactly what the call returns.
"""
from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bindings import Model, analyze, dme, drm, nullspace_projector, pinv, rme, svd

from conftest import examples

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


def test_the_humanoid_measure_is_the_per_point_calls(hum):
    """bindings.humanoid.measures.measure (batched) against the single-call loop it replaced."""
    from bindings.humanoid import measures as HM

    q = HM.H.crouch(0.3, 0.1, "toe")
    res = HM.measure(hum, q, 1e-9, "unit")
    ev = HM.Evaluation(hum, q)
    Jn = ev.J[HM.TASK_POINT][:3]
    for p, d in res["points"].items():
        e = drm(ev.M, np.ascontiguousarray(ev.J[p][:3]), Jn, 1e-9)
        assert d["rank"] == e.rank
        assert d["drmm"] == e.measure and d["volume"] == e.volume
        _same(d["matrix"], e.matrix, p)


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


@pytest.mark.parametrize("which", ["toe", "flat"])
def test_drmsi_many_is_measure_by_measure(which):
    from bindings.humanoid import measures as HM

    model = HM.support_model(which)
    rng = np.random.default_rng(17)
    Q = np.array([HM.H.crouch(a, t, which) for a, t in zip(rng.uniform(0.05, 0.6, 5), rng.uniform(-0.2, 0.3, 5))])
    Q = Q + rng.uniform(-0.05, 0.05, Q.shape)
    got = HM.drmsi_many(model, Q, 1e-9, ("unit", "hundredfold"), chunk=2)
    for i, q in enumerate(Q):
        links = HM.measure(model, q, 1e-9, "unit")["links"]
        assert got[i, 0] == HM.drmsi(links, "unit")
        assert got[i, 1] == HM.drmsi(links, "hundredfold")


def test_gait_drmsi_is_gait_measure_by_gait_measure():
    from bindings.humanoid import measures as HM
    from bindings.humanoid import gait, walker as walk

    rng = np.random.default_rng(3)
    phases = np.array([p for p in walk.PHASES][:4] * 2)
    q0 = np.zeros(walk.ext_model().nv)
    Q = q0 + rng.uniform(-0.2, 0.2, (len(phases), q0.size))
    got = gait.gait_drmsi(Q, phases, weights="both")
    for i in range(len(Q)):
        r = gait.gait_measure(Q[i], phases[i])
        if r is None:
            assert np.all(np.isnan(got[i]))
        else:
            assert got[i, 0] == HM.drmsi(r["links"], "unit") and got[i, 1] == HM.drmsi(r["links"], "hundredfold")
