"""bindings/core/gradient.py: the exact gradients of the measures (runtime/gradient.c) against their
oracles, issue 15, and the refusal of bad input (every argument mutated: tests/support/bad_inputs.py):

- central differences of the measure, Richardson-extrapolated, on the 4-link arm, the paper's
  humanoid (humanoid_r_toe) and two corpus robots (Panda; Talos rooted at its left sole):
  agreement to 1e-7 relative (normwise) where the measure is smooth;
- a sympy derivation for the 4-link arm: M(q) from the Lagrangian and the tips' Jacobians from
  forward kinematics, differentiated symbolically, and the DRMM's derivative through the closed
  form w = sqrt(det(A A^T)), B+ = B^T (B B^T)^-1 (nothing shared with the C but the posture);
- the gradient is zero along the directions the measure does not depend on (hypothesis);
- the adjoint (reverse) and directional (forward) kernels agree; the rank-change status;
- the null-space climb (runtime/climb.c) holds its task and ends at the sweep's DRMM peak.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bindings import DrmError, Model, dme, drm, measure_adjoint, measure_gradient, rme
from bindings.core._drm import lib
from support import bad_inputs
from support.bad_inputs import Arg, Case

DEG = np.pi / 180
KINDS = ("dmm", "rmm", "drmm")


def measure(model, q, pj, pn, rj, rn, kind, rtol=1e-9):
    M = model.mass_matrix(q)
    Jj, Jn = model.jacobian(q, pj, rj), model.jacobian(q, pn, rn)
    if kind == "dmm":
        return dme(M, Jj, rtol).measure
    if kind == "rmm":
        return rme(Jj, Jn, rtol).measure
    return drm(M, Jj, Jn, rtol).measure


def richardson(f, q, h=1e-3):
    """df/dq by central differences at h and h/2, extrapolated: error O(h^4)."""
    g = np.zeros(len(q))
    for i in range(len(q)):
        e = np.zeros(len(q))
        e[i] = 1.0

        def d(s):
            return (f(q + s * e) - f(q - s * e)) / (2 * s)

        g[i] = (4 * d(h / 2) - d(h)) / 3
    return g


def rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def limits(model):
    lo = np.array([model._m.lower[i] for i in range(model.nv)])
    hi = np.array([model._m.upper[i] for i in range(model.nv)])
    return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)


def postures(model, count, seed, shrink=0.8):
    lo, hi = limits(model)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * shrink
    rng = np.random.default_rng(seed)
    return [mid + half * rng.uniform(-1, 1, model.nv) for _ in range(count)]


# -- the models -------------------------------------------------------------------------------------
def _corpus_model(tmp_path_factory, urdf: str, name: str, extra=()):
    from oracles.pinocchio import robots_dir

    base = robots_dir()
    if base is None or not (base / urdf).exists():
        pytest.skip(f"example-robot-data's {urdf} is not installed")
    from codegen.__main__ import main as codegen_main

    out = tmp_path_factory.mktemp(name)
    codegen_main(["--urdf", str(base / urdf), "--out", str(out), *extra])
    return Model.load(out, opt="-O1")


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    return _corpus_model(tmp_path_factory, "panda_description/urdf/panda.urdf", "panda")


@pytest.fixture(scope="module")
def talos(tmp_path_factory):
    # rooted at a foot (--root), as a humanoid stands on it: 32 joints, 58 points. Its straight-line
    # C (8.7 MB) took ~15 min to compile at -O1 and was opt-in; codegen's default now gives it the
    # looped kernels (nv >= 24), seconds to compile, whose exact gradient is the forward mode
    return _corpus_model(tmp_path_factory, "talos_data/robots/talos_reduced.urdf", "talos",
                         ["--root", "left_sole_link"])


# (model fixture or built-in name, measured point, hand point, rows)
ARM = ("manipulator", "tip2", "tip4", "xy")
HUMANOID = ("humanoid_r_toe", "knee_s", "head", "xyz")
PANDA = ("panda", "panda_link4", "panda_hand", "xyz")
TALOS = ("talos", "arm_left_4_link", "arm_left_7_link", "xyz")


def _get(request, name):
    return request.getfixturevalue(name) if name in ("panda", "talos") else Model(name)


@pytest.mark.parametrize("case", [ARM, HUMANOID, pytest.param(PANDA, marks=pytest.mark.slow),
                                  pytest.param(TALOS, marks=pytest.mark.slow)], ids=lambda c: c[0])
@pytest.mark.parametrize("kind", KINDS)
def test_gradient_matches_richardson_differences(request, case, kind):
    name, pj, pn, rows = case
    model = _get(request, name)
    # the adjoint where the model has it (a looped or folded model, Talos here, has the forward mode only)
    exact = "reverse" if lib.drm_find_kernel(model._m, lib.DRM_KERNEL_MASS_JACOBIANS_ADJ, -1) >= 0 else "forward"
    assert exact == "reverse" or model.manifest["kernel_code"] in ("loops", "folded")
    checked = 0
    for q in postures(model, 3, seed=7):
        try:
            ex = measure_gradient(model, q, pj, pn, rows, rows, kind, exact)
        except DrmError as e:  # a rank change within rounding: no gradient to compare
            assert e.status == lib.DRM_ERR_RANK_CHANGE
            continue
        f = functools.partial(lambda x: measure(model, x, pj, pn, rows, rows, kind))
        fd = richardson(f, q)
        assert ex.measure == pytest.approx(f(q), rel=1e-12)
        assert rel(ex.grad, fd) < 1e-7, (kind, q, ex.grad, fd)
        fw = measure_gradient(model, q, pj, pn, rows, rows, kind, "forward")
        assert rel(fw.grad, ex.grad) < 1e-11
        # the ellipsoid volume: c_r w, its gradient c_r grad w
        np.testing.assert_allclose(ex.grad_volume, ex.grad * ex.volume / ex.measure, rtol=1e-14, atol=0)
        checked += 1
    assert checked >= 2


def test_central_method_is_the_oracle():
    model = Model("manipulator")
    q = np.array([-0.6, 1.2, -1.1, 1.0])
    a = measure_gradient(model, q, "tip2", "tip4", "xy", "xy", "drmm", "reverse")
    c = measure_gradient(model, q, "tip2", "tip4", "xy", "xy", "drmm", "central")
    assert rel(c.grad, a.grad) < 1e-6
    assert c.measure == pytest.approx(a.measure, rel=1e-13)


# -- sympy: the 4-link arm derived independently -----------------------------------------------------
@functools.lru_cache(maxsize=None)
def _sympy_arm(com_fraction=0.5):
    import sympy as sp

    q = sp.symbols("q1:5")
    l, m, c = sp.Rational(3, 10), 1, sp.nsimplify(com_fraction)
    inertia = sp.Rational(1, 12) * m * l**2
    qd = sp.symbols("qd1:5")
    th = [sum(q[: i + 1]) for i in range(4)]
    joints = [sp.Matrix([0, 0])]
    for i in range(4):
        joints.append(joints[-1] + l * sp.Matrix([sp.cos(th[i]), sp.sin(th[i])]))
    T = 0
    for i in range(4):
        com = joints[i] + c * l * sp.Matrix([sp.cos(th[i]), sp.sin(th[i])])
        v = com.jacobian(q) * sp.Matrix(qd)
        w = sum(qd[: i + 1])
        T += sp.Rational(1, 2) * m * (v.T * v)[0] + sp.Rational(1, 2) * inertia * w**2
    M = sp.Matrix(4, 4, lambda i, j: sp.diff(T, qd[i], qd[j]))
    J2, J4 = joints[2].jacobian(q), joints[4].jacobian(q)
    parts = {"M": M, "J2": J2, "J4": J4}
    for k in range(4):
        parts[f"dM{k}"], parts[f"dJ2{k}"], parts[f"dJ4{k}"] = M.diff(q[k]), J2.diff(q[k]), J4.diff(q[k])
    return {k: sp.lambdify([q], sp.simplify(v), "numpy") for k, v in parts.items()}


def _closed_form_drmm_gradient(f, q):
    """DRMM = sqrt(det(A A^T)) with A = J2 Mi (I - B^T (B B^T)^-1 B), B = J4 Mi, and its
    derivative by the product rule on that closed form."""
    M, J2, J4 = (np.array(f[k](q), dtype=float) for k in ("M", "J2", "J4"))
    Mi = np.linalg.inv(M)
    B = J4 @ Mi
    C = np.linalg.inv(B @ B.T)
    P = np.eye(4) - B.T @ C @ B
    A = J2 @ Mi @ P
    G = A @ A.T
    w = np.sqrt(np.linalg.det(G))
    grad = np.zeros(4)
    for k in range(4):
        dM, dJ2, dJ4 = (np.array(f[f"{x}{k}"](q), dtype=float) for x in ("dM", "dJ2", "dJ4"))
        dMi = -Mi @ dM @ Mi
        dB = dJ4 @ Mi + J4 @ dMi
        dC = -C @ (dB @ B.T + B @ dB.T) @ C
        dP = -(dB.T @ C @ B + B.T @ dC @ B + B.T @ C @ dB)
        dA = dJ2 @ Mi @ P + J2 @ dMi @ P + J2 @ Mi @ dP
        dG = dA @ A.T + A @ dA.T
        grad[k] = 0.5 * w * np.trace(np.linalg.solve(G, dG))
    return w, grad


@pytest.mark.slow
@pytest.mark.parametrize("name,com", [("manipulator", 0.5), ("manipulator_paper", 1.0)])
def test_arm_gradient_matches_sympy(name, com):
    f = _sympy_arm(com)
    model = Model(name)
    for q in postures(model, 4, seed=3):
        w, g = _closed_form_drmm_gradient(f, q)
        ex = measure_gradient(model, q, "tip2", "tip4", "xy", "xy", "drmm")
        assert ex.measure == pytest.approx(w, rel=1e-11)
        assert rel(ex.grad, g) < 1e-12


# -- directions the measure does not depend on -----------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4), st.sampled_from(KINDS))
def test_arm_base_rotation_does_not_change_the_measure(q, kind):
    """Turning the whole planar arm about its base (q1) turns every task vector with it: M does
    not change and the singular values of the x y rows do not; so d(measure)/dq1 = 0."""
    model = Model("manipulator")
    try:
        g = measure_gradient(model, np.array(q), "tip2", "tip4", "xy", "xy", kind)
    except DrmError as e:
        assert e.status == lib.DRM_ERR_RANK_CHANGE
        return
    # rounding against the measure's own scale (per rad): at a stationary posture grad is all noise
    assert abs(g.grad[0]) <= 1e-12 * (np.abs(g.grad).max() + g.measure)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10**6), st.sampled_from(KINDS))
def test_humanoid_toe_pitch_does_not_change_the_measure(seed, kind):
    """humanoid_r_toe's first coordinate pitches the whole body about the toe's y axis: with all
    three position rows, the measures are invariant to it (M does not depend on it either)."""
    model = Model("humanoid_r_toe")
    q = postures(model, 1, seed)[0]
    try:
        g = measure_gradient(model, q, "knee_s", "head", "xyz", "xyz", kind)
    except DrmError as e:
        assert e.status == lib.DRM_ERR_RANK_CHANGE
        return
    assert abs(g.grad[0]) <= 1e-9 * np.abs(g.grad).max()


@pytest.mark.slow
@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10**6))
def test_panda_rmm_ignores_the_joints_past_both_points(panda, seed):
    """The RMM of panda_link4 under panda_link6's task reads J_4 and J_6 only: joints 7 and the
    finger move neither, and joint 1 turns both about z (xyz rows: invariant)."""
    q = postures(panda, 1, seed)[0]
    try:
        g = measure_gradient(panda, q, "panda_link4", "panda_link6", "xyz", "xyz", "rmm")
    except DrmError as e:
        assert e.status == lib.DRM_ERR_RANK_CHANGE
        return
    scale = np.abs(g.grad).max()
    assert np.all(np.abs(g.grad[[0, 6, 7]]) <= 1e-10 * scale)


# -- the adjoint's own properties ----------------------------------------------------------------------
def test_adjoint_is_the_measures_derivative_in_its_inputs():
    rng = np.random.default_rng(5)
    n, m, k = 6, 3, 2
    R = rng.standard_normal((n, n))
    M = R @ R.T + n * np.eye(n)
    Jj, Jn = rng.standard_normal((m, n)), rng.standard_normal((k, n))
    dM = rng.standard_normal((n, n))
    dM = dM + dM.T
    dJj, dJn = rng.standard_normal((m, n)), rng.standard_normal((k, n))
    funcs = {"dmm": lambda M, Jj, Jn: dme(M, Jj).measure, "rmm": lambda M, Jj, Jn: rme(Jj, Jn).measure,
             "drmm": lambda M, Jj, Jn: drm(M, Jj, Jn).measure}
    for kind, f in funcs.items():
        a = measure_adjoint(M, Jj, Jn, kind)
        want = np.sum(a["Mbar"] * dM) + np.sum(a["Jjbar"] * dJj) + (np.sum(a["Jnbar"] * dJn) if kind != "dmm" else 0)
        h = 1e-4
        d = lambda s: (f(M + s * dM, Jj + s * dJj, Jn + s * dJn) - f(M - s * dM, Jj - s * dJj, Jn - s * dJn)) / (2 * s)
        got = (4 * d(h / 2) - d(h)) / 3
        assert want == pytest.approx(got, rel=1e-8), kind
        np.testing.assert_allclose(a["Mbar"], a["Mbar"].T, atol=1e-15 * np.abs(a["Mbar"]).max())
        if kind == "rmm":
            assert not np.any(a["Mbar"])


def test_rank_change_within_rounding_is_refused():
    """With rtol at link 2's s2 / s1 the rank is ambiguous: the gradient does not exist."""
    model = Model("manipulator")
    q = np.array([-0.6, 1.2, -1.1, 1.0])
    M, J2, J4 = model.mass_matrix(q), model.jacobian(q, "tip2", "xy"), model.jacobian(q, "tip4", "xy")
    s = drm(M, J2, J4).singular_values
    for rtol in (s[1] / s[0], 2 * s[1] / s[0], 0.5 * s[1] / s[0]):
        with pytest.raises(DrmError) as err:
            measure_adjoint(M, J2, J4, "drmm", rtol)
        assert err.value.status == lib.DRM_ERR_RANK_CHANGE
        with pytest.raises(DrmError) as err:
            measure_gradient(model, q, "tip2", "tip4", "xy", "xy", "drmm", rtol=rtol)
        assert err.value.status == lib.DRM_ERR_RANK_CHANGE
    # far from it either side: rank 2 or rank 1, each with its gradient
    assert measure_adjoint(M, J2, J4, "drmm", 0.1 * s[1] / s[0])["rank"] == 2
    Jj = np.array([[1.0, 0, 0, 0], [0, 1e-3, 0, 0]])
    assert measure_adjoint(np.eye(4), Jj, None, "dmm", 1e-2)["rank"] == 1
    assert measure_adjoint(np.eye(4), Jj, None, "dmm", 1e-4)["rank"] == 2
    for rtol in (1e-3, 3e-3, 3e-4):
        with pytest.raises(DrmError):
            measure_adjoint(np.eye(4), Jj, None, "dmm", rtol)


def test_rank_zero_has_a_zero_gradient():
    """The hand's own DRM is 0 (it cannot move without moving the hand): w = 0, gradient 0."""
    model = Model("manipulator")
    g = measure_gradient(model, np.array([-0.6, 1.2, -1.1, 1.0]), "tip4", "tip4", "xy", "xy", "drmm")
    assert g.rank == 0 and g.measure == 0.0 and not np.any(g.grad)


# -- the climb --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["manipulator", "manipulator_paper"])
def test_arm_climb_from_the_rmm_peak_ends_at_the_sweeps_drmm_peak(name):
    """The sweep's posture family is the arm with link 2's and link 4's tips on y = 0: holding
    those two rows, the climb of link 2's DRMM (hand task tip4 x y) from the RMM peak (90, 90)
    must end within one grid step (1 deg) of the sweep's DRMM peak on that grid."""

    model = Model(name)
    q2 = np.arange(1, 180) * DEG
    Q2, Q4 = np.meshgrid(q2, q2, indexing="ij")
    Q = np.stack([-Q2 / 2, Q2, -(Q2 + Q4) / 2, Q4], -1).reshape(-1, 4)
    r = model.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy")
    best = np.unravel_index(np.argmax(r["drmm"]), Q2.shape)
    peak = np.array([q2[best[0]], q2[best[1]]]) / DEG
    q0 = np.array([-45, 90, -90, 90]) * DEG
    c = model.climb(q0, "tip2", "tip4", held=[("tip4", "y"), ("tip2", "y")], rows_j="xy", rows_n="xy",
                    max_step=0.05, iterations=2000)
    end = c.Q[-1]
    assert np.all(np.diff(c.measure) >= 0)
    assert c.measure[-1] >= r["drmm"].max()
    assert np.all(np.abs(end[[1, 3]] / DEG - peak) <= 1.0), (end / DEG, peak)
    assert c.drift.max() < 1e-12
    assert abs(end[0] + end[1] / 2) < 1e-9  # still in the family: q1 = -q2 / 2


@pytest.mark.slow
def test_climb_respects_joint_limits_and_holds_the_hand(panda):
    lo, hi = limits(panda)
    q0 = 0.5 * (lo + hi)
    c = panda.climb(q0, "panda_link4", "panda_hand", iterations=300)
    assert c.measure[-1] > c.measure[0]
    assert np.all(c.Q >= lo - 1e-15) and np.all(c.Q <= hi + 1e-15)
    assert c.drift.max() < 1e-9
    P0, P1 = panda.forward_kinematics(c.Q[0])["panda_hand"], panda.forward_kinematics(c.Q[-1])["panda_hand"]
    assert np.linalg.norm(P1 - P0) < 1e-9


# -- bad inputs: every argument of every function, mutated (tests/support/bad_inputs.py) -------------
def _bad_input_cases() -> list[Case]:
    def c_adj(M, Jj, Jn):
        a = measure_adjoint(M, Jj, Jn)
        return (a["Mbar"], a["Jjbar"], a["Jnbar"], a["measure"], a["volume"])

    out = [Case("measure_adjoint", [Arg("M", (True, True)), Arg("Jj", (False, True)), Arg("Jn", (False, True))],
                lambda rng: {"M": bad_inputs.spd(rng, 5), "Jj": rng.standard_normal((2, 5)),
                             "Jn": rng.standard_normal((2, 5))},
                c_adj, c_adj)]
    for m in bad_inputs.models():
        if not ("tip2" in m.points and "tip4" in m.points):
            continue
        nv = m.nv

        def grad_call(q, m=m):
            g = m.measure_gradient(q, "tip2", "tip4", "xy", "xy")
            return (g.grad, g.grad_volume, g.measure, g.volume, float(g.rank))

        def climb_call(q0, m=m):
            c = m.climb(q0, "tip2", "tip4", rows_j="xy", rows_n="xy", iterations=5)
            return (c.Q, c.measure, c.drift)

        # postures where link 2's DRM keeps rank 2 (the gradient exists)
        def arm_q(rng, nv=nv):
            return {"q": np.array([-0.6, 1.2, -1.1, 1.0]) + rng.uniform(-0.05, 0.05, nv)}

        out.append(Case(f"{m.name}.measure_gradient", [Arg("q", (True,))], arm_q, grad_call, grad_call))
        out.append(Case(f"{m.name}.climb", [Arg("q0", (True,))], lambda rng, arm_q=arm_q: {"q0": arm_q(rng)["q"]},
                        climb_call, climb_call))
    return out


BAD_INPUTS = {c.name: c for c in _bad_input_cases()}
test_every_bad_input_is_refused_or_right, test_random_bad_calls = bad_inputs.sweep_tests(BAD_INPUTS)
