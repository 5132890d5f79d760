"""The bad-input machinery (no tests here): every public function of the bindings gets, for a bad
input, a ValueError or a DrmError, never a crash, a hang or a silent wrong answer.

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
values).

The case tables live beside the other tests of each function's module (tests/core/test_linalg.py,
test_measures.py, test_gradient.py, test_model.py: each a ``BAD_INPUTS`` table, name -> Case, and
the two tests ``sweep_tests`` makes of it), with the module's other bad-input tests (wrong model
names, unknown points and rows, bad tolerances, the walker's arguments, ...);
tests/project/test_bad_input_coverage.py checks that together they cover every public function and
Model method.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bindings import DrmError, Model, available_models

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


def spd(rng, n):
    R = rng.standard_normal((n, n))
    return R @ R.T + n * np.eye(n)


def np_measure(s, rtol=RTOL):
    r = int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0
    measure = float(np.prod(s[:r])) if r else 0.0
    volume = math.pi ** (r / 2) / math.gamma(r / 2 + 1) * float(np.prod(s[:r])) if r else 0.0
    return r, measure, volume


def norm(v):
    """||v|| without the overflow of numpy's plain sum of squares"""
    top = float(np.max(np.abs(v))) if v.size else 0.0
    return top * float(np.linalg.norm(v / top)) if top > 0 else 0.0


def np_pinv(A, rtol=RTOL):
    return np.linalg.pinv(A, rcond=rtol)


def ell(e):
    return (e.matrix, e.singular_values, float(e.rank), e.measure, e.volume)


def np_ell(A):
    s = np.linalg.svd(A, compute_uv=False)
    r, measure, volume = np_measure(s)
    return (A, s, float(r), measure, volume)



def models() -> list[Model]:
    names = ["manipulator"]
    humanoids = [n for n in available_models() if n.startswith("humanoid")]
    names += humanoids[:1]
    return [Model(n) for n in names if n in available_models()]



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
# (tests/core/test_arrays.py checks it gives the single call's results); with several, a batch axis on one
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



def sweep_tests(cases: dict, random_examples: int = 400):
    """The two tests of a table of cases (name -> Case): every function x argument x mutation once,
    and ``random_examples`` random functions, arguments, mutations, values and positions."""

    @pytest.mark.bad_input
    @pytest.mark.parametrize("how", MUTATIONS)
    @pytest.mark.parametrize("name", sorted(cases))
    def test_every_bad_input_is_refused_or_right(name, how):
        case = cases[name]
        for i in range(len(case.args)):
            run_case(case, i, how, seed=i + 17)

    @st.composite
    def bad_calls(draw):
        name = draw(st.sampled_from(sorted(cases)))
        arg_i = draw(st.integers(0, len(cases[name].args) - 1))
        how = draw(st.sampled_from(MUTATIONS))
        return name, arg_i, how, draw(st.integers(0, 2**32 - 1))

    @pytest.mark.bad_input
    @settings(max_examples=random_examples, deadline=None)
    @given(bad_calls())
    def test_random_bad_calls(call):
        name, arg_i, how, seed = call
        run_case(cases[name], arg_i, how, seed)

    return test_every_bad_input_is_refused_or_right, test_random_bad_calls
