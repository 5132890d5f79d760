"""bindings/core/model.py: a Model's kernels, its reconfiguration map and the refusal of bad input.

The map (drm_reconfiguration_map) on both of its kernel paths: the combined mass_jacobians kernel
(the manipulators) and separate M and J kernels (the humanoids, which do not generate it), checked
point by point against drm() and rme(); its fixed-size measures (runtime/map_fixed.c) against its
general ones, bit for bit; the paper's peaks on the arm's posture family. And bad inputs: unknown
models, points and rows, bad configurations, every argument of every kernel mutated
(tests/support/bad_inputs.py), an overflowing output.
(The kernels' values: tests/codegen/test_manipulator_model.py, test_humanoid_model.py.)"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bindings import DrmError, Model, drm, rme
from codegen.manipulator_model import posture
from conftest import MODEL_NAMES, configurations, examples, finite_floats
from support import bad_inputs
from support.bad_inputs import Arg, Case
from support.matrices import POINT_PAIRS, kept_condition, nrm

NV = 4

CASES = [
    ("manipulator", "tip2", "tip4", "xy", "xy"),
    ("humanoid_r_toe", "hip_s", "head", "xyz", "xyz"),
    ("humanoid_r_flat", "knee_s", "head", "xz", "xyz"),
]


@pytest.mark.parametrize("name,point_j,point_n,rows_j,rows_n", CASES)
def test_map_matches_pointwise(name, point_j, point_n, rows_j, rows_n):
    m = Model(name)
    rng = np.random.default_rng(3)
    Q = rng.uniform(-0.6, 0.6, (6, m.nv))
    out = m.reconfiguration_map(Q, point_j, point_n, rows_j, rows_n)
    for c, q in enumerate(Q):
        Jj, Jn = m.jacobian(q, point_j, rows_j), m.jacobian(q, point_n, rows_n)
        e, r = drm(m.mass_matrix(q), Jj, Jn), rme(Jj, Jn)
        assert out["rank_drm"][c] == e.rank and out["rank_rme"][c] == r.rank
        np.testing.assert_allclose(out["sv_drm"][c], e.singular_values, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(out["sv_rme"][c], r.singular_values, rtol=1e-12, atol=1e-15)
        assert out["drmm"][c] == pytest.approx(e.measure, rel=1e-12)
        assert out["rmm"][c] == pytest.approx(r.measure, rel=1e-12)


# -- the fixed-size path (runtime/map_fixed.c) against the general path ----------------------------
# nv 4 with two task rows on each point takes the fixed-size path. Asking for the hand's z row
# too (k = 3) takes the general path on the same problem: the planar arm's z row is exactly zero,
# and a zero column changes nothing in the general path's arithmetic (the Jacobi skips its pairs,
# the rank rule drops it, M^-1 0 = 0), so the general path's doubles are the ones the fixed path
# must reproduce bit for bit. Postures: anywhere, and the paper's family at and near its
# singularities (q2 or q4 at 0 or pi, to within 1e-300 .. 1e-4).
_near = st.sampled_from([0.0, 1e-300, -1e-200, 1e-17, -1e-12, 1e-8, 1e-4, np.pi, np.pi - 1e-9, -np.pi + 1e-15])
_family = st.tuples(_near, _near, finite_floats(-1.0, 1.0), st.booleans()).map(
    lambda t: posture(t[0] + (t[2] if t[3] else 0.0), t[1])
)


@examples(60)
@given(
    name=st.sampled_from(["manipulator", "manipulator_paper"]),
    Q=st.lists(st.one_of(configurations(), _family), min_size=1, max_size=6).map(np.array),
    rtol=st.sampled_from([1e-9, 0.0, 0.5, 1e-14]),
)
def test_fixed_path_equals_general_path(name, Q, rtol):
    m = Model(name)
    for q in Q:
        assert np.all(m.jacobian(q, "tip4", "z") == 0.0)
    fixed = m.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy", rtol)
    general = m.reconfiguration_map(Q, "tip2", "tip4", "xy", [0, 1, 2], rtol)
    for key in fixed:
        np.testing.assert_array_equal(fixed[key], general[key], err_msg=key)


@pytest.mark.parametrize("name", ["manipulator", "manipulator_paper"])
def test_fixed_path_equals_general_path_on_the_paper_grid(name):
    # the figures' grid (bench_manipulator's, 1-degree steps: 32 041 postures), where the fixed path
    # runs two configurations packed into SSE2 registers wherever both take the common branches
    vals = np.radians(np.arange(1.0, 180.0))
    q2, q4 = (a.ravel() for a in np.meshgrid(vals, vals, indexing="ij"))
    Q = np.stack([-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4], axis=1)
    m = Model(name)
    fixed = m.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy", 1e-9)
    general = m.reconfiguration_map(Q, "tip2", "tip4", "xy", [0, 1, 2], 1e-9)
    for key in fixed:
        np.testing.assert_array_equal(fixed[key], general[key], err_msg=key)


# == the map over many configurations, against the measures ===========================================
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


# == bad inputs: names, points, rows (every argument of every kernel: BAD_INPUTS below) ===============
@pytest.mark.bad_input
@pytest.mark.parametrize("name", ["nope", "", None, 3, b"manipulator", "manipulator ", "Manipulator", ["manipulator"]])
def test_unknown_model_names(name):
    with pytest.raises(ValueError):
        Model(name)


@pytest.fixture(scope="module")
def arm():
    return Model("manipulator")


@pytest.mark.bad_input
@pytest.mark.parametrize("point", ["nope", "", None, -1, 4, 1.0, 1.5, np.nan, True, b"tip1", ["tip1"]])
def test_unknown_points_are_refused(arm, point):
    q = np.zeros(arm.nv)
    with pytest.raises(ValueError):
        arm.jacobian(q, point)
    with pytest.raises(ValueError):
        arm.jacobian_dot_qdot(q, q, point)
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), point, "tip4")
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", point)


@pytest.mark.bad_input
@pytest.mark.parametrize("rows", ["q", "xq", [], [7], [-1], [0.5], [None], "", "w", ["x", 8]])
def test_bad_rows_are_refused(arm, rows):
    q = np.full(arm.nv, 0.7)
    with pytest.raises(ValueError):
        arm.jacobian(q, "tip2", rows)
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", "tip4", rows_j=rows)


@pytest.mark.bad_input
def test_bool_rows_are_refused(arm):
    with pytest.raises(ValueError):
        arm.jacobian(np.zeros(arm.nv), "tip2", [True])


@pytest.mark.bad_input
def test_more_than_six_map_rows_are_refused(arm):
    with pytest.raises(ValueError):
        arm.reconfiguration_map(np.full((2, arm.nv), 1.0), "tip2", "tip4", rows_j=["x"] * 7)


@pytest.mark.bad_input
def test_overflowing_kernel_output_is_an_error(arm):
    """Finite but huge velocities: h ~ qd^2 overflows; the C side must say so, not return Inf."""
    with pytest.raises(DrmError, match="overflow"):
        arm.bias(np.full(arm.nv, 0.3), np.full(arm.nv, 1e200))
    with pytest.raises(DrmError, match="overflow"):
        arm.jacobian_dot_qdot(np.full(arm.nv, 0.3), np.full(arm.nv, 1e200), "tip4")


# == bad inputs: the arm's kernels and map at one posture ==============================================
@pytest.fixture(scope="module")
def arm_task():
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
    # np.zeros((1, NV)) was here: since issue 17 it is a batch of one configuration (tests/core/test_arrays.py)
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
def test_model_kernels_reject_bad_q(arm_task, bad):
    m, q, *_ = arm_task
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


@pytest.mark.parametrize("point", ["tip0", "tip5", "", "TIP1", 4, -1, 1.5, True, None, b"tip1"])
def test_unknown_points(arm_task, point):
    m, q, *_ = arm_task
    for call in (
        lambda: m.jacobian(q, point),
        lambda: m.jacobian_dot_qdot(q, q, point),
        lambda: m.reconfiguration_map(np.array([q]), point, "tip4"),
        lambda: m.reconfiguration_map(np.array([q]), "tip2", point),
    ):
        with pytest.raises(ValueError):
            call()


def test_point_indices_and_numpy_integers(arm_task):
    m, q, *_ = arm_task
    np.testing.assert_array_equal(m.jacobian(q, np.int64(1)), m.jacobian(q, "tip2"))
    np.testing.assert_array_equal(m.jacobian(q, 3), m.jacobian(q, "tip4"))


@pytest.mark.parametrize("rows", ["q", "xq", [6], [-1], [], "", [0.5], ["x", "w"], [None], [[0, 1]]])
def test_bad_rows(arm_task, rows):
    m, q, *_ = arm_task
    for call in (
        lambda: m.jacobian(q, "tip1", rows=rows),
        lambda: m.jacobian_dot_qdot(q, q, "tip1", rows=rows),
        lambda: m.reconfiguration_map(np.array([q]), "tip2", "tip4", rows_j=rows),
        lambda: m.reconfiguration_map(np.array([q]), "tip2", "tip4", rows_n=rows),
    ):
        with pytest.raises(ValueError):
            call()


def test_named_rows(arm_task):
    m, q, *_ = arm_task
    J = m.jacobian(q, "tip3")
    np.testing.assert_array_equal(m.jacobian(q, "tip3", rows="wz"), J[[5]])
    np.testing.assert_array_equal(m.jacobian(q, "tip3", rows=["x", "wz"]), J[[0, 5]])
    np.testing.assert_array_equal(m.jacobian(q, "tip3", rows=np.array([1, 0])), J[[1, 0]])


def test_map_rejects_more_than_six_rows(arm_task):
    m, q, *_ = arm_task
    with pytest.raises(ValueError):
        m.reconfiguration_map(np.array([q]), "tip2", "tip4", rows_j="xyzxyzx")


def test_rows_reject_bools(arm_task):
    m, q, *_ = arm_task
    with pytest.raises(ValueError):
        m.jacobian(q, "tip1", rows=[True])


def test_rows_reject_a_bare_int(arm_task):
    m, q, *_ = arm_task
    with pytest.raises(ValueError):
        m.jacobian(q, "tip1", rows=7)


@pytest.mark.parametrize(
    "Q",
    [np.zeros(NV), np.zeros((2, NV + 1)), np.zeros((2, NV, 1)), np.zeros((2, NV), dtype=np.float32),
     np.full((2, NV), np.nan), [[0.0] * NV, [0.0] * (NV - 1)]],
    ids=["1d", "wrong_nv", "3d", "float32", "nan", "ragged"],
)
def test_map_rejects_bad_configurations(arm_task, Q):
    m, *_ = arm_task
    with pytest.raises(ValueError):
        m.reconfiguration_map(Q, "tip2", "tip4")


@pytest.mark.parametrize("name", ["nope", "", 3, None, "Manipulator"])
def test_unknown_models(name):
    with pytest.raises(ValueError):
        Model(name)


# == bad inputs: every argument of every kernel, mutated (tests/support/bad_inputs.py) ===============
def _bad_input_cases(model: Model) -> list[Case]:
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
    return out


BAD_INPUTS = {c.name: c for m in bad_inputs.models() for c in _bad_input_cases(m)}
test_every_bad_input_is_refused_or_right, test_random_bad_calls = bad_inputs.sweep_tests(BAD_INPUTS)
