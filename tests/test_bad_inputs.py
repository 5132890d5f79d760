"""Bad inputs to every public function of the bindings: each gets a ValueError or a DrmError,
never a crash, a hang or a silent wrong answer.

For every function (the Model's kernels and map, the linear algebra, the measures) and every
array argument, a strategy derives from a good call a bad one:
- invalid: wrong dtypes (float32, float16, int and bool arrays, object, complex, long double,
  strings), wrong shapes on an axis that must match (non-square M, a Jacobian with the wrong
  number of columns, 1-D for 2-D, an extra axis, a scalar, empty), NaN, +Inf, -Inf, None, ragged
  lists: these must raise;
- benign: non-contiguous (strided, Fortran-order) views, read-only arrays (only read, so they
  are accepted), plain lists: these must give the right answer;
- huge: the array scaled to ~1e300, or one entry 1e308: the call may refuse (DrmError when a
  result would overflow) but whatever it returns must be finite and right.
"Right" is a numpy (LAPACK) reference for the linear algebra and the measures, and for the
kernels the same kernel on a clean C-contiguous float64 copy (other tests check the kernels'
values). Wrong model names, unknown points and rows, and bad tolerances are covered below.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bindings
from bindings import (
    DrmError,
    Model,
    analyze,
    available_models,
    cholesky,
    dme,
    drm,
    drmsi,
    ellipsoid_volume,
    measure_adjoint,
    nullspace_projector,
    pinv,
    reach,
    rme,
    svd,
)

RTOL = 1e-9
TOL = 1e-9  # normwise, relative to the largest entry of the reference

INVALID = (
    "float32", "float16", "int64", "int32", "bool", "object", "complex", "longdouble", "str",
    "drop_col", "extra_row", "ravel", "add_axis", "scalar", "empty", "nan", "inf", "-inf", "none", "ragged",
)
BENIGN = ("strided", "fortran", "readonly", "readonly_strided", "list")
HUGE = ("scale_1e300", "one_1e308")
MUTATIONS = INVALID + BENIGN + HUGE


# -- the functions under test -----------------------------------------------------------------------
@dataclass
class Arg:
    name: str
    # per axis: True if its length is tied to another argument (changing it must be refused);
    # False if the argument defines it (changing it is another valid call)
    bound: tuple
    empty_ok: bool = False


@dataclass
class Case:
    name: str
    args: list[Arg]
    good: Callable[[np.random.Generator], dict]
    call: Callable[..., tuple]
    ref: Callable[..., tuple]  # on clean float64 arguments; may raise if the call must
    extra: dict = field(default_factory=dict)


def _spd(rng, n):
    R = rng.standard_normal((n, n))
    return R @ R.T + n * np.eye(n)


def _np_measure(s, rtol=RTOL):
    r = int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0
    measure = float(np.prod(s[:r])) if r else 0.0
    volume = math.pi ** (r / 2) / math.gamma(r / 2 + 1) * float(np.prod(s[:r])) if r else 0.0
    return r, measure, volume


def _norm(v):
    """||v|| without the overflow of numpy's plain sum of squares"""
    top = float(np.max(np.abs(v))) if v.size else 0.0
    return top * float(np.linalg.norm(v / top)) if top > 0 else 0.0


def _np_pinv(A, rtol=RTOL):
    return np.linalg.pinv(A, rcond=rtol)


def _ell(e):
    return (e.matrix, e.singular_values, float(e.rank), e.measure, e.volume)


def _np_ell(A):
    s = np.linalg.svd(A, compute_uv=False)
    r, measure, volume = _np_measure(s)
    return (A, s, float(r), measure, volume)


def _kernel_cases(model: Model) -> list[Case]:
    nv = model.nv
    pt = model.points[-1]
    q = Arg("q", (True,))
    qd = Arg("qd", (True,))

    def good_q(rng):
        return {"q": rng.uniform(-np.pi, np.pi, nv)}

    def good_qqd(rng):
        return {"q": rng.uniform(-np.pi, np.pi, nv), "qd": rng.uniform(-2, 2, nv)}

    def same(f):
        # the reference of a kernel: itself on clean arguments
        return lambda **kw: f(**kw)

    def wrap(method, *fixed):
        def call(**kw):
            out = method(*kw.values(), *fixed)
            if isinstance(out, dict):
                return tuple(out.values())
            return out if isinstance(out, tuple) else (out,)

        return call

    m = model
    cases = [
        ("mass_matrix", [q], good_q, wrap(m.mass_matrix)),
        ("bias", [q, qd], good_qqd, wrap(m.bias)),
        ("gravity", [q], good_q, wrap(m.gravity)),
        ("point_positions", [q], good_q, wrap(m.point_positions)),
        ("forward_kinematics", [q], good_q, wrap(m.forward_kinematics)),
        ("link_poses", [q], good_q, wrap(m.link_poses)),
        ("jacobian", [q], good_q, wrap(m.jacobian, pt)),
        ("jacobians", [q], good_q, wrap(m.jacobians)),
        ("jacobian_dot_qdot", [q, qd], good_qqd, wrap(m.jacobian_dot_qdot, pt)),
        ("com", [q], good_q, wrap(m.com)),
        ("com_jacobian", [q], good_q, wrap(m.com_jacobian)),
        ("com_jacobian_dot_qdot", [q, qd], good_qqd, wrap(m.com_jacobian_dot_qdot)),
        ("dynamics", [q, qd], good_qqd, wrap(m.dynamics)),
    ]
    out = [Case(f"{model.name}.{name}", args, good, call, same(call)) for name, args, good, call in cases]
    if "tip2" in model.points and "tip4" in model.points:
        def map_call(Q):
            r = m.reconfiguration_map(Q, "tip2", "tip4")
            return (r["drmm"], r["rmm"], r["sv_drm"], r["sv_rme"], r["rank_drm"].astype(float))

        out.append(Case(f"{model.name}.reconfiguration_map", [Arg("Q", (False, True), empty_ok=True)],
                        lambda rng: {"Q": rng.uniform(0.3, 2.8, (5, nv))}, map_call, map_call))

        def grad_call(q):
            g = m.measure_gradient(q, "tip2", "tip4", "xy", "xy")
            return (g.grad, g.grad_volume, g.measure, g.volume, float(g.rank))

        def climb_call(q0):
            c = m.climb(q0, "tip2", "tip4", rows_j="xy", rows_n="xy", iterations=5)
            return (c.Q, c.measure, c.drift)

        # postures where link 2's DRM keeps rank 2 (the gradient exists)
        arm_q = lambda rng: {"q": np.array([-0.6, 1.2, -1.1, 1.0]) + rng.uniform(-0.05, 0.05, nv)}
        out.append(Case(f"{model.name}.measure_gradient", [Arg("q", (True,))], arm_q, grad_call, grad_call))
        out.append(Case(f"{model.name}.climb", [Arg("q0", (True,))], lambda rng: {"q0": arm_q(rng)["q"]},
                        climb_call, climb_call))
    return out


def _module_cases() -> list[Case]:
    def good_mat(rng, m=3, n=5):
        return rng.standard_normal((m, n))

    def c_adj(M, Jj, Jn):
        a = measure_adjoint(M, Jj, Jn)
        return (a["Mbar"], a["Jjbar"], a["Jnbar"], a["measure"], a["volume"])

    def c_svd(A):
        U, s, V = svd(A)
        return (s, U @ np.diag(s) @ V.T)

    def r_svd(A):
        return (np.linalg.svd(A, compute_uv=False), A)

    def c_pinv(A):
        X, r = pinv(A, RTOL)
        return (X, float(r))

    def r_pinv(A):
        return (_np_pinv(A), float(np.linalg.matrix_rank(A, tol=RTOL * np.linalg.norm(A, 2))))

    def c_proj(B):
        P, r = nullspace_projector(B, RTOL)
        return (P, float(r))

    def r_proj(B):
        return (np.eye(B.shape[1]) - _np_pinv(B) @ B, float(np.linalg.matrix_rank(B, tol=RTOL * np.linalg.norm(B, 2))))

    def r_dme(M, Jj):
        return _np_ell(Jj @ np.linalg.inv(M))

    def r_rme(Jj, Jn):
        return _np_ell(Jj @ (np.eye(Jj.shape[1]) - _np_pinv(Jn) @ Jn))

    def c_drm(M, Jj, Jn, jdqd_j, jdqd_n, rnd):
        e = drm(M, Jj, Jn, RTOL, jdqd_j, jdqd_n, rnd)
        return _ell(e) + (e.offset,)

    def r_drm(M, Jj, Jn, jdqd_j, jdqd_n, rnd):
        Mi = np.linalg.inv(M)
        B = Jn @ Mi
        Bp = _np_pinv(B)
        A = Jj @ Mi @ (np.eye(M.shape[0]) - Bp @ B)
        return _np_ell(A) + (jdqd_j + Jj @ Mi @ Bp @ (rnd - jdqd_n),)

    def good_drm(rng):
        return {"M": _spd(rng, 5), "Jj": rng.standard_normal((2, 5)), "Jn": rng.standard_normal((2, 5)),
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

    sq = Arg("A", (True, True))
    free2 = Arg("A", (False, False))
    return [
        Case("cholesky", [sq], lambda rng: {"A": _spd(rng, 4)}, lambda A: (cholesky(A),),
             lambda A: (np.linalg.cholesky(A),)),
        Case("svd", [free2], lambda rng: {"A": good_mat(rng)}, c_svd, r_svd),
        Case("pinv", [free2], lambda rng: {"A": good_mat(rng)}, c_pinv, r_pinv),
        Case("nullspace_projector", [Arg("B", (False, False))], lambda rng: {"B": good_mat(rng, 2, 5)}, c_proj,
             r_proj),
        Case("analyze", [free2], lambda rng: {"A": good_mat(rng, 2, 5)}, lambda A: _ell(analyze(A, RTOL)), _np_ell),
        Case("dme", [Arg("M", (True, True)), Arg("Jj", (False, True))],
             lambda rng: {"M": _spd(rng, 4), "Jj": rng.standard_normal((2, 4))}, lambda M, Jj: _ell(dme(M, Jj, RTOL)),
             r_dme),
        Case("rme", [Arg("Jj", (False, True)), Arg("Jn", (False, True))],
             lambda rng: {"Jj": rng.standard_normal((2, 5)), "Jn": rng.standard_normal((2, 5))},
             lambda Jj, Jn: _ell(rme(Jj, Jn, RTOL)), r_rme),
        # with the offset's vectors given, Jj's and Jn's rows are tied to their lengths
        Case("drm", [Arg("M", (True, True)), Arg("Jj", (True, True)), Arg("Jn", (True, True)),
                     Arg("jdqd_j", (True,)), Arg("jdqd_n", (True,)), Arg("rnd", (True,))],
             good_drm, c_drm, r_drm),
        Case("reach", [Arg("A", (True, False)), Arg("direction", (True,))], good_reach,
             lambda A, direction: (reach(A, direction),),
             lambda A, direction: (_norm(A.T @ direction),)),
        Case("ellipsoid_volume", [Arg("semi_axes", (False,), empty_ok=True)],
             lambda rng: {"semi_axes": rng.uniform(0.1, 2.0, 3)}, lambda semi_axes: (ellipsoid_volume(semi_axes),),
             r_volume),
        Case("measure_adjoint", [Arg("M", (True, True)), Arg("Jj", (False, True)), Arg("Jn", (False, True))],
             lambda rng: {"M": _spd(rng, 5), "Jj": rng.standard_normal((2, 5)), "Jn": rng.standard_normal((2, 5))},
             c_adj, c_adj),
        Case("drmsi", [Arg("weights", (True,)), Arg("volumes", (True,))],
             lambda rng: {"weights": rng.uniform(0, 1, 4), "volumes": rng.uniform(0, 2, 4)},
             lambda weights, volumes: (drmsi(weights, volumes),),
             lambda weights, volumes: (float(weights @ volumes),)),
    ]


def _models() -> list[Model]:
    names = ["manipulator"]
    humanoids = [n for n in available_models() if n.startswith("humanoid")]
    names += humanoids[:1]
    return [Model(n) for n in names if n in available_models()]


CASES = {c.name: c for c in _module_cases() + [k for m in _models() for k in _kernel_cases(m)]}


# -- mutations --------------------------------------------------------------------------------------
def mutate(x: np.ndarray, how: str, arg: Arg, rng: np.random.Generator):
    """(the mutated argument, whether the call must refuse it); None when ``how`` does not apply."""
    flat = int(rng.integers(0, max(x.size, 1)))
    if how in ("float32", "float16", "int64", "int32", "bool", "complex", "longdouble"):
        dtype = {"longdouble": np.longdouble, "complex": np.complex128}.get(how, how)
        if how == "longdouble" and np.dtype(np.longdouble) == np.dtype(np.float64):
            return None
        return x.astype(dtype), True
    if how == "object":
        return x.astype(object), True
    if how == "str":
        return x.astype(str), True
    if how == "drop_col":
        ax = x.ndim - 1
        if x.shape[ax] < 2:
            return None
        return np.delete(x, -1, axis=ax), bool(arg.bound[ax])
    if how == "extra_row":
        return np.concatenate([x, x[:1]], axis=0), bool(arg.bound[0])
    if how == "ravel":
        return (x.ravel(), True) if x.ndim == 2 else None
    if how == "add_axis":
        return x[None], True
    if how == "scalar":
        return 1.0, True
    if how == "empty":
        return np.zeros((0,) + x.shape[1:]), not arg.empty_ok
    if how in ("nan", "inf", "-inf"):
        y = x.copy()
        y.flat[flat] = {"nan": np.nan, "inf": np.inf, "-inf": -np.inf}[how]
        return y, True
    if how == "none":
        return None, True
    if how == "ragged":
        rows = [list(r) for r in np.atleast_2d(x)]
        rows[-1] = rows[-1] + [1.0]
        return (rows if x.ndim == 2 else rows[0][:-1] + [[1.0, 2.0]]), True
    if how == "strided":
        big = np.zeros(tuple(2 * s for s in x.shape))
        view = big[tuple(slice(None, None, 2) for _ in x.shape)]
        view[...] = x
        return view, False
    if how == "fortran":
        return (np.asfortranarray(x), False) if x.ndim == 2 else (x[::-1].copy()[::-1], False)
    if how == "readonly":
        y = x.copy()
        y.setflags(write=False)
        return y, False
    if how == "readonly_strided":
        y, _ = mutate(x, "strided", arg, rng)
        y.setflags(write=False)
        return y, False
    if how == "list":
        return x.tolist(), False
    if how == "scale_1e300":
        return x * 1e300, False
    if how == "one_1e308":
        y = x.copy()
        y.flat[flat] = 1e308
        if x.ndim == 2 and x.shape[0] == x.shape[1] and all(arg.bound):
            y.T.flat[flat] = 1e308  # M stays symmetric (an asymmetric M: test_asymmetric_inertia)
        return y, False
    raise AssertionError(how)


def _clean(v):
    return None if v is None else np.ascontiguousarray(np.asarray(v, dtype=np.float64))


def _finite(out) -> bool:
    return all(np.all(np.isfinite(np.asarray(o, dtype=float))) for o in out)


def _close(got, want, what):
    assert len(got) == len(want), what
    for i, (g, w) in enumerate(zip(got, want)):
        g, w = np.asarray(g, dtype=float), np.asarray(w, dtype=float)
        assert g.shape == w.shape, f"{what}: output {i}: shape {g.shape} != {w.shape}"
        scale = float(np.max(np.abs(w))) if w.size else 0.0
        err = float(np.max(np.abs(g - w))) if w.size else 0.0
        assert err <= TOL * scale + 1e-300, f"{what}: output {i} off by {err:.3g} (scale {scale:.3g})"


# functions that take a leading batch axis: with one array argument, x[None] is a valid batch of one
# (tests/test_batch.py checks it gives the single call's results); with several, a batch axis on one
# argument alone must still be refused
BATCHED = {"svd", "pinv", "nullspace_projector", "analyze", "dme", "rme", "drm", "mass_matrix", "bias", "gravity",
           "point_positions", "forward_kinematics", "link_poses", "jacobian", "jacobians", "jacobian_dot_qdot",
           "com", "com_jacobian", "com_jacobian_dot_qdot", "dynamics"}


def run_case(case: Case, arg_i: int, how: str, seed: int) -> str:
    if how == "add_axis" and len(case.args) == 1 and case.name.split(".")[-1] in BATCHED:
        return "n/a"
    rng = np.random.default_rng(seed)
    args = case.good(rng)
    arg = case.args[arg_i]
    m = mutate(np.asarray(args[arg.name]), how, arg, rng)
    if m is None:
        return "n/a"
    args[arg.name], must_refuse = m
    what = f"{case.name}({arg.name} {how})"
    try:
        got = case.call(**args)
    except (ValueError, DrmError):
        if how in BENIGN:
            raise AssertionError(f"{what}: a valid input was refused") from None
        return "refused"
    assert not must_refuse, f"{what}: a bad input was accepted, returning {got!r:.200}"
    assert _finite(got), f"{what}: accepted, but the result is not finite"
    try:
        want = case.ref(**{k: _clean(v) for k, v in args.items()})
    except (DrmError, np.linalg.LinAlgError, ValueError) as exc:
        if how in HUGE:
            return "accepted"  # the reference cannot say; finiteness was checked
        raise AssertionError(f"{what}: accepted where the reference refuses ({exc})") from None
    if not _finite(want):
        raise AssertionError(f"{what}: a finite result where the reference overflows")
    _close(got, want, what)
    return "accepted"


# -- the sweep: every function x argument x mutation, once ------------------------------------------
@pytest.mark.parametrize("how", MUTATIONS)
@pytest.mark.parametrize("name", sorted(CASES))
def test_every_bad_input_is_refused_or_right(name, how):
    case = CASES[name]
    for i in range(len(case.args)):
        run_case(case, i, how, seed=i + 17)


# -- the strategy: random functions, arguments, mutations, values and positions ---------------------
@st.composite
def bad_calls(draw):
    name = draw(st.sampled_from(sorted(CASES)))
    arg_i = draw(st.integers(0, len(CASES[name].args) - 1))
    how = draw(st.sampled_from(MUTATIONS))
    return name, arg_i, how, draw(st.integers(0, 2**32 - 1))


@settings(max_examples=400, deadline=None)
@given(bad_calls())
def test_random_bad_calls(call):
    name, arg_i, how, seed = call
    run_case(CASES[name], arg_i, how, seed)


def test_every_public_function_is_covered():
    public = {n for n in bindings.__dict__ if not n.startswith("_") and callable(getattr(bindings, n))}
    public -= {"DrmError", "InertiaError", "LoadError", "Ellipsoid", "Model", "available_models", "Gradient", "Climb"}  # types, and a query
    covered = {n.split(".")[-1] for n in CASES}
    assert public <= covered, f"no bad-input cases for {sorted(public - covered)}"
    methods = {n for n in dir(Model) if not n.startswith("_") and callable(getattr(Model, n))}
    methods -= {"point_index"}  # covered by the point tests below
    methods -= {"load", "from_urdf"}  # bad folders, files and options: tests/test_urdf_load.py, test_from_urdf.py
    assert methods <= covered, f"no bad-input cases for Model.{sorted(methods - covered)}"


# -- handles, names, rows, tolerances ---------------------------------------------------------------
@pytest.mark.parametrize("name", ["nope", "", None, 3, b"manipulator", "manipulator ", "Manipulator", ["manipulator"]])
def test_unknown_model_names(name):
    with pytest.raises(ValueError):
        Model(name)


@pytest.fixture(scope="module")
def arm():
    return Model("manipulator")


@pytest.mark.parametrize("point", ["nope", "", None, -1, 4, 1.0, 1.5, np.nan, True, b"tip1", ["tip1"]])
def test_unknown_points(arm, point):
    q = np.zeros(arm.nv)
    with pytest.raises(ValueError):
        arm.jacobian(q, point)
    with pytest.raises(ValueError):
        arm.jacobian_dot_qdot(q, q, point)
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), point, "tip4")
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", point)


@pytest.mark.parametrize("rows", ["q", "xq", [], [7], [-1], [0.5], [None], "", "w", ["x", 8]])
def test_bad_rows(arm, rows):
    q = np.full(arm.nv, 0.7)
    with pytest.raises(ValueError):
        arm.jacobian(q, "tip2", rows)
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", "tip4", rows_j=rows)


def test_bool_rows_are_refused(arm):
    with pytest.raises(ValueError):
        arm.jacobian(np.zeros(arm.nv), "tip2", [True])


def test_more_than_six_map_rows_are_refused(arm):
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", "tip4", rows_j=["x"] * 7)


RTOLS_BAD = [np.nan, np.inf, -np.inf, -1e-3, 1.0, 2.0, "x", 1e308]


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


@pytest.mark.parametrize("rtol", [None, [1e-9]])
def test_non_numeric_tolerances(rtol):
    with pytest.raises(ValueError):
        pinv(np.eye(2), rtol)


def test_drm_needs_jn():
    with pytest.raises(ValueError):
        drm(np.eye(3), np.ones((1, 3)), None)


@pytest.mark.parametrize("f", ["dme", "drm"])
def test_asymmetric_inertia(f):
    M = np.array([[2.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]])  # M[0, 1] != M[1, 0]
    J = np.array([[1.0, 0.0, 1.0]])
    with pytest.raises(ValueError):
        dme(M, J) if f == "dme" else drm(M, J, np.array([[0.0, 1.0, 0.0]]))


def test_drm_offset_needs_all_three():
    M, J = np.eye(3), np.ones((1, 3))
    for extras in [(np.ones(1), None, None), (None, np.ones(1), None), (None, None, np.ones(1))]:
        with pytest.raises(ValueError):
            drm(M, J, J, RTOL, *extras)


def test_overflowing_kernel_output_is_an_error(arm):
    """Finite but huge velocities: h ~ qd^2 overflows; the C side must say so, not return Inf."""
    with pytest.raises(DrmError, match="overflow"):
        arm.bias(np.full(arm.nv, 0.3), np.full(arm.nv, 1e200))
    with pytest.raises(DrmError, match="overflow"):
        arm.jacobian_dot_qdot(np.full(arm.nv, 0.3), np.full(arm.nv, 1e200), "tip4")


def test_reference_values_survive_extreme_scales():
    """The SVD scales by a power of two first: tiny and huge matrices have exact singular values."""
    A = np.array([[3.0, 0.0], [0.0, 4.0], [0.0, 0.0]])
    for scale in (1e-300, 1e-200, 1e200, 1e300):
        s = svd(A * scale)[1]
        np.testing.assert_allclose(s, [4.0 * scale, 3.0 * scale], rtol=1e-14)
    with pytest.raises(DrmError, match="overflow"):
        svd(np.full((2, 2), 1.5e308))  # s1 = 3e308


# -- the walker (bindings.walk): every argument checked before C sees it -----------------------------
walk = pytest.importorskip("bindings.humanoid.walker")
from bindings.humanoid import gait  # noqa: E402


@pytest.fixture(scope="module")
def walker():
    w = walk.Walker()
    w.reset(walk.initial_posture())
    return w


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros(walk.NV, np.float32), np.zeros(walk.NV, bool),
                                 np.full(walk.NV, np.nan), [0.0] * (walk.NV + 1), None, "tau"])
def test_walker_integrate_refuses_a_bad_torque(walker, bad):
    with pytest.raises(ValueError, match="tau"):
        walker.integrate(bad, 1e-3, 1)


@pytest.mark.parametrize("duration,nsteps", [(0.0, 1), (-1.0, 1), (math.nan, 1), (math.inf, 1), (1e-3, 0),
                                             (1e-3, 2.5), (1e-3, True), (1e-3, 10**9)])
def test_walker_integrate_refuses_bad_times(walker, duration, nsteps):
    with pytest.raises(ValueError, match="duration|nsteps"):
        walker.integrate(np.zeros(walk.NV), duration, nsteps)


@pytest.mark.parametrize("q,qd,side", [(np.zeros(3), None, 0), (np.zeros(walk.NV, np.float32), None, 0),
                                        (np.zeros(walk.NV, bool), None, 0), (walk.initial_posture(), np.zeros(5), 0),
                                        (walk.initial_posture(), None, 2), (walk.initial_posture(), None, True),
                                        (np.full(walk.NV, np.inf), None, 0)])
def test_walker_reset_refuses_bad_states(walker, q, qd, side):
    with pytest.raises(ValueError, match="q|qd|side"):
        walker.reset(q, qd, side)


def test_walker_reset_refuses_a_foot_under_the_floor(walker):
    q = walk.initial_posture()
    q[walk.IDX["tz"]] = -0.01
    with pytest.raises(ValueError, match="below the floor"):
        walker.reset(q)


@pytest.mark.parametrize("kw,name", [({"kp": [1.0]}, "kp"), ({"kp": [1.0, 2.0, "x"]}, "kp"), ({"kp": 3.0}, "kp"),
                                     ({"dt_control": 1e-300}, "dt_control"), ({"dt_control": math.nan}, "dt_control"),
                                     ({"substeps": 0}, "substeps"), ({"substeps": 2.5}, "substeps"),
                                     ({"mu": -0.1}, "mu"), ({"erp": 1.0}, "erp"), ({"swap_rule": "later"}, "swap_rule"),
                                     ({"target_mode": 7}, "target_mode"), ({"limits": 2}, "limits"),
                                     ({"lower": {"q99": 0.0}}, "lower"), ({"lower": {"q3": math.nan}}, "lower"),
                                     ({"lower": {"q3": 3.0}}, "lower"), ({"k_ankle": -1.0}, "k_ankle"),
                                     ({"fault": "oops"}, "fault"), ({"bogus": 1.0}, "bogus"), ({"amp_f5": True}, "amp_f5")])
def test_walker_refuses_bad_parameters(kw, name):
    with pytest.raises(ValueError, match=name):
        walk.Walker(**kw)


@pytest.mark.parametrize("kw,name", [({"record_every": 0}, "record_every"), ({"max_records": 0}, "max_records"),
                                     ({"steps": 0}, "steps"), ({"steps": 10**7}, "steps"), ({"gain": math.nan}, "gain"),
                                     ({"max_time": -1.0}, "max_time"), ({"drmsi_every": -1}, "drmsi_every"),
                                     ({"crouch": math.nan}, "crouch"), ({"lean_rate": 100.0}, "lean_rate")])
def test_walk_run_refuses_bad_arguments(kw, name):
    with pytest.raises(ValueError, match=name):
        gait.run(progress=False, **kw)


# the command lines (bindings.walk's among them): tests/test_cli.py


# -- the batch and out= forms -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def hum():
    return Model([n for n in available_models() if n.startswith("humanoid")][0])


def test_batch_shapes_are_checked(hum):
    n = hum.nv
    Q = np.zeros((4, n))
    for bad in (np.zeros((4, n + 1)), np.zeros((4, 2, n)), np.zeros((0,)), np.zeros((n, 4))):
        with pytest.raises(ValueError, match="q"):
            hum.mass_matrix(bad)
    for qd in (np.zeros((3, n)), np.zeros(n), np.zeros((4, n, 1))):
        with pytest.raises(ValueError, match="qd"):
            hum.bias(Q, qd)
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


def test_batches_of_none_are_empty(hum):
    n = hum.nv
    assert hum.mass_matrix(np.zeros((0, n))).shape == (0, n, n)
    M, h, g, J = hum.dynamics(np.zeros((0, n)), np.zeros((0, n)))
    assert M.shape == (0, n, n) and h.shape == (0, n) and J.shape == (0, len(hum.points), 6, n)
    e = drm(np.zeros((0, 5, 5)), np.zeros((0, 2, 5)), np.zeros((0, 2, 5)))
    assert e.matrix.shape == (0, 2, 5) and e.measure.shape == (0,)
    assert pinv(np.zeros((0, 2, 5)))[0].shape == (0, 5, 2)


def test_a_bad_batch_item_is_named(hum):
    Q = np.zeros((5, hum.nv))
    Q[3, 2] = np.nan
    with pytest.raises(ValueError, match=r"q: must be finite.*batch item 3"):
        hum.mass_matrix(Q)
    with pytest.raises(ValueError, match=r"qd: must be finite.*batch item 3"):
        hum.bias(np.zeros((5, hum.nv)), Q)
    M = np.stack([np.eye(4)] * 3)
    J = np.ones((3, 2, 4))
    J[1, 0, 0] = np.inf
    with pytest.raises(ValueError, match=r"Jj: must be finite.*batch item 1"):
        drm(M, J, np.ones((3, 2, 4)))
    M[2, 0, 1] = 1.0  # asymmetric at item 2
    with pytest.raises(ValueError, match=r"M: must be symmetric.*batch item 2"):
        dme(M, np.ones((3, 2, 4)))


@pytest.mark.parametrize("batch", [None, 3])
def test_bad_out_arrays(hum, batch):
    n = hum.nv
    lead = () if batch is None else (batch,)
    q = np.zeros(lead + (n,))
    M = hum.mass_matrix(q)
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
            hum.mass_matrix(q, out=out)
    # out aliasing the input: a buffer that holds q itself
    buf = np.zeros(lead + (n, n))
    qv = buf[..., 0, :]  # q lives in out's first row
    with pytest.raises(ValueError, match="out"):
        hum.mass_matrix(qv, out=buf)
    with pytest.raises(ValueError, match="out"):
        hum.bias(q, qv, out=buf[..., 0, :])
    h = hum.bias(q, q)
    with pytest.raises(ValueError, match="out"):
        hum.dynamics(q, q, out=(M, h, h))  # a tuple of 3
    with pytest.raises(ValueError, match="out"):
        hum.dynamics(q, q, out=(M, h, M, hum.jacobians(q)))
    with pytest.raises(ValueError, match="out"):
        hum.jacobian(q, "head", "xy", out=np.zeros(lead + (3, n)))
    A = np.ones(lead + (2, 5))
    with pytest.raises(ValueError, match="out"):
        pinv(A, out=np.zeros(lead + (2, 5)))
    with pytest.raises(ValueError, match="out"):
        nullspace_projector(A, out=np.zeros(lead + (5, 5)).T)  # not C-contiguous (batch: wrong shape)
    buf = np.ones(lead + (5, 2))
    with pytest.raises(ValueError, match="out"):
        pinv(buf.reshape(lead + (2, 5)), out=buf)  # A+ over A
    # the good form works
    assert hum.mass_matrix(q, out=np.empty_like(M)).shape == M.shape


def test_out_of_an_empty_batch(hum):
    n = hum.nv
    out = np.empty((0, n, n))
    assert hum.mass_matrix(np.zeros((0, n)), out=out) is out
