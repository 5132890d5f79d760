"""The paper's 18-DOF humanoid (codegen/humanoid_model.py, docs/humanoid.md).

- Table I's totals: 63.8 kg, 1.7 m standing upright (head top at z = 1.70 in the zero posture).
- J_h, the head's position Jacobian, has nonzero columns exactly at q1, q2, q3, q4, q9, q10, q11,
  q18 (toe contact), the same without q1 (foot flat), plus the root translations (extended).
- The reduced models are sub-blocks of the extended one at matching coordinates.
- Left support is the mirror image of right support (q_left = S q_right), and a support swap is a
  permutation of coordinates.
- Finite-difference oracles: J from point positions and link rotations, J'q' from J along q',
  g from the potential energy, h from M's Christoffel symbols; M symmetric positive definite.
- Pinocchio (and MuJoCo for the fixed-base variants) on the exported URDF agree with the
  generated kernels on M, h, g, link placements, point positions and Jacobians to 1e-9 relative.
- The paper's observation (Section V-B): with the head position as the prior task, the supporting
  knee's DRME is a line segment with the foot flat and an ellipse with the toe in contact. This is
  geometry: the knee point moves only with the joints below it, which are the ankle (flat) or the
  ankle and the toe joint (toe), both pitch joints, so J_knee has rank 1 or 2 and rank A_j <= rank
  J_j; the test checks that the nullspace of the head task does not lower it.

The right-support models are the generated C kernels (bindings); left-support models are the
CasADi expressions of the same description evaluated in Python (emit.build_kernels).
"""
from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
from support.differences import EPS, central_difference
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import examples, finite_floats

from bindings import Model, drm
from codegen import emit
from codegen import humanoid_model as H
from codegen.urdf import to_urdf

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "generated"
NAMES = {"toe": "humanoid_r_toe", "flat": "humanoid_r_flat", "extended": "humanoid_r_ext", "free": "humanoid_r_free",
         "free_roll": "humanoid_r_froll"}
VARIANTS = tuple(NAMES)
RTOL = 1e-9

fast = examples(30)
slow = examples(15)


# -- helpers ----------------------------------------------------------------------------------------
def assert_close(a, b, rtol=RTOL, floor=1.0, what=""):
    """max |a - b| <= rtol * max(max |b|, floor): relative to the quantity's own size, absolute
    below ``floor`` (SI units: kg m^2, N m, m, m/s^2)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (what, a.shape, b.shape)
    scale = max(float(np.max(np.abs(b))) if b.size else 0.0, floor)
    err = float(np.max(np.abs(a - b))) if a.size else 0.0
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:g} x {scale:.3e}"




def vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


class CasadiModel:
    """The subset of bindings.Model's interface this file uses, evaluated from the CasADi
    Functions codegen would emit (for the left-support models, which are not generated)."""

    def __init__(self, robot):
        self.robot = robot
        self.nv = robot.nv
        self.points = [p.name for p in robot.points]
        self.joint_names = [j.name for j in robot.joints]
        self.total_mass = robot.total_mass
        self._f = {}
        for k in emit.build_kernels(robot):
            self._f[(k.kind, k.point)] = k.function

    def _call(self, kind, point, *args):
        out = self._f[(kind, point)](*args)
        return np.array(out, dtype=float)

    def mass_matrix(self, q):
        return self._call("mass_matrix", -1, q)

    def bias(self, q, qd):
        return self._call("bias", -1, q, qd).ravel()

    def gravity(self, q):
        return self._call("gravity", -1, q).ravel()

    def point_positions(self, q):
        return self._call("point_positions", -1, q).T

    def link_poses(self, q):
        raw = self._call("link_poses", -1, q)
        T = np.zeros((self.nv, 4, 4))
        T[:, :3, 3] = raw[:3].T
        T[:, :3, :3] = raw[3:].T.reshape(self.nv, 3, 3).transpose(0, 2, 1)
        T[:, 3, 3] = 1.0
        return T

    def jacobian(self, q, point):
        return self._call("jacobian", self.points.index(point), q)

    def jacobian_dot_qdot(self, q, qd, point):
        return self._call("jacobian_dot_qdot", self.points.index(point), q, qd).ravel()

    def com(self, q):
        return self._call("com", -1, q).ravel()


@functools.lru_cache(maxsize=None)
def robot(support, variant):
    return H.build(support, variant)


@functools.lru_cache(maxsize=None)
def generated(variant):
    return Model(NAMES[variant])


@functools.lru_cache(maxsize=None)
def left(variant):
    return CasadiModel(robot("left", variant))


def model_of(support, variant):
    return generated(variant) if support == "right" else left(variant)


def urdf_path(support, variant, tmp_dir: Path) -> Path:
    if support == "right":
        return GENERATED / NAMES[variant] / f"{NAMES[variant]}.urdf"
    p = tmp_dir / f"humanoid_l_{variant}.urdf"
    if not p.exists():
        p.write_text(to_urdf(robot("left", variant)))
    return p


def postures(variant, bound=0.6, tbound=0.3):
    """q within +-bound rad (and +-tbound m for the root translations)."""
    names = H.coordinates(variant)
    return st.tuples(
        *[finite_floats(-tbound, tbound) if n.startswith("t") else finite_floats(-bound, bound) for n in names]
    ).map(np.array)


def rates(nv, bound=2.0):
    return st.tuples(*[finite_floats(-bound, bound)] * nv).map(np.array)


def index_of(variant_small, variant_big):
    big = H.coordinates(variant_big)
    return [big.index(n) for n in H.coordinates(variant_small)]


# -- description, totals, reproducibility ----------------------------------------------------------
def test_table_i_totals():
    L = {k: v[0] for k, v in H.TABLE_I.items()}
    m = {k: v[1] for k, v in H.TABLE_I.items()}
    height = L["foot"] + L["lower_leg"] + L["upper_leg"] + L["lower_body"] + L["middle_body"] + L["upper_body"] + L["head"]
    assert height == pytest.approx(1.70, abs=1e-12)
    paired = ("upper_arm", "lower_arm", "hand", "upper_leg", "lower_leg", "foot")
    mass = sum(2 * m[k] if k in paired else m[k] for k in m)
    assert mass == pytest.approx(63.8, abs=1e-12)
    for support in H.SUPPORTS:
        assert robot(support, "extended").total_mass == pytest.approx(63.8, abs=1e-12)
        # fixed-base variants: the root link(s) are the world
        assert robot(support, "toe").total_mass == pytest.approx(63.8 - H.TOE_MASS, abs=1e-12)
        assert robot(support, "flat").total_mass == pytest.approx(63.8 - 1.1, abs=1e-12)
    assert H.TOE_MASS + H.HEEL_MASS == pytest.approx(1.1, abs=1e-15)
    assert H.FOOT_LENGTH == pytest.approx(0.22)


def test_damping_from_table_i():
    r = robot("right", "extended")
    d = dict(zip([j.name for j in r.joints], r.damping))
    expect = {"tx": 0, "ty": 0, "tz": 0, "ry": 0, "q1": 10, "q2": 10, "q3": 10, "q4": 10, "q5": 10, "q6": 10, "q7": 10,
              "q8": 10, "q9": 10, "q10": 10, "q11": 10, "q12": 0.03, "q13": 1.0, "q14": 2.0, "q15": 0.03,
              "q16": 1.0, "q17": 2.0, "q18": 0.5}
    assert d == pytest.approx(expect)
    expect.update(rz=0, rx=0)  # the free variant's yaw and roll: undamped, like the other root coordinates
    expect.update(q2r=10, q7r=10)  # free_roll's ankle rolls: the ankle's (Table I's foot entry)
    for v in VARIANTS:
        gm = generated(v)
        assert list(gm.damping) == pytest.approx([expect[n] for n in H.coordinates(v)])


@pytest.mark.parametrize("variant", VARIANTS)
def test_standing_upright(variant):
    for support in H.SUPPORTS:
        mdl = model_of(support, variant)
        q = np.zeros(mdl.nv)
        T = mdl.link_poses(q)
        head = T[robot(support, variant).joint_of("head")]
        top = head[:3, 3] + head[:3, :3] @ np.array([0, 0, H.TABLE_I["head"][0]])
        assert top == pytest.approx([0.0, 0.0, 1.70], abs=1e-12)
        P = dict(zip(mdl.points, mdl.point_positions(q)))
        s = H.support_sign(support)
        for name in ("heel_f", "ball_f", "toe_f", "heel_s", "ball_s", "toe_s"):
            if name in P:
                assert P[name][2] == pytest.approx(0.0, abs=1e-15), name
        assert P["ankle_s"] == pytest.approx([0.0, s * 0.135, 0.07], abs=1e-15)
        assert P["hip_f"][1] - P["hip_s"][1] == pytest.approx(-s * 0.27, abs=1e-15)
        assert P["neck"] == pytest.approx([0.0, 0.0, 1.46], abs=1e-15)
        assert P["head"] == pytest.approx([0.0, 0.0, 1.46 + H.HEAD_POINT], abs=1e-15)
        # every link frame world-aligned in the zero posture
        for Ti in T:
            assert Ti[:3, :3] == pytest.approx(np.eye(3), abs=1e-15)


@pytest.mark.parametrize("variant", VARIANTS)
def test_generated_files_match_description(variant):
    r = robot("right", variant)
    d = GENERATED / NAMES[variant]
    man = json.loads((d / "manifest.json").read_text())
    assert man["description_sha256"] == r.digest(), "generated/ is stale: run python -m codegen"
    assert (d / f"{r.name}.urdf").read_text() == to_urdf(r)
    assert generated(variant).joint_names == H.coordinates(variant)


def test_inertias_are_uniform_boxes():
    for link in robot("right", "extended").links:
        if link.mass == 0:
            continue
        I = np.asarray(link.inertia)
        assert np.all(np.linalg.eigvalsh(I) > 0), link.name
        # a uniform box: I = m/12 (b^2 + c^2, ...) recovers positive edge lengths
        d = np.diag(I) * 12 / link.mass
        sq = np.array([d[1] + d[2] - d[0], d[0] + d[2] - d[1], d[0] + d[1] - d[2]]) / 2
        assert np.all(sq > 0), link.name


# -- the head Jacobian's columns --------------------------------------------------------------------
JH_COLUMNS = {"q1", "q2", "q3", "q4", "q9", "q10", "q11", "q18"}


@pytest.mark.parametrize("variant", VARIANTS)
@fast
@given(data=st.data())
def test_head_jacobian_columns(variant, data):
    q = data.draw(postures(variant)) if data.draw(st.booleans()) else np.zeros(len(H.coordinates(variant)))
    J = generated(variant).jacobian(q, "head", rows="xyz")
    names = H.coordinates(variant)
    nonzero = {n for n, c in zip(names, J.T) if np.linalg.norm(c) > 1e-9}
    exact_zero = {n for n, c in zip(names, J.T) if not np.any(c)}
    expect = {"toe": JH_COLUMNS, "flat": JH_COLUMNS - {"q1"}, "extended": JH_COLUMNS | {"tx", "ty", "tz", "ry"},
              "free": JH_COLUMNS | {"tx", "ty", "tz", "rz", "ry", "rx"},
              # the supporting ankle roll turns the whole body above the foot; the floating one only its foot
              "free_roll": JH_COLUMNS | {"tx", "ty", "tz", "rz", "ry", "rx", "q2r"}}[variant]
    assert nonzero == expect
    assert exact_zero == set(names) - expect  # the others are structural zeros


# -- sub-blocks of the extended model ---------------------------------------------------------------
@slow
@given(q=postures("extended"), qd=rates(22))
def test_reduced_models_are_sub_blocks(q, qd):
    ext, toe, flat = generated("extended"), generated("toe"), generated("flat")
    it = index_of("toe", "extended")
    ry = H.coordinates("extended").index("ry")
    # the inertia of the joints does not depend on the root's pitch: any q
    assert_close(toe.mass_matrix(q[it]), ext.mass_matrix(q)[np.ix_(it, it)], what="M toe, any root pitch")
    # the rest with the root level and not turning: any root translation and translation velocity
    q, qd = q.copy(), qd.copy()
    q[ry] = qd[ry] = 0.0
    qt, qdt = q[it], qd[it]
    assert_close(toe.mass_matrix(qt), ext.mass_matrix(q)[np.ix_(it, it)], what="M toe")
    assert_close(toe.gravity(qt), ext.gravity(q)[it], what="g toe")
    assert_close(toe.bias(qt, qdt), ext.bias(q, qd)[it], what="h toe")
    Pt = dict(zip(toe.points, toe.point_positions(qt)))
    Pe = dict(zip(ext.points, ext.point_positions(q)))
    for p in toe.points:
        assert_close(toe.jacobian(qt, p), ext.jacobian(q, p)[:, it], what=f"J {p} toe")
        assert_close(Pt[p] + q[:3], Pe[p], what=f"position {p}")
    for p in toe.points:
        assert_close(toe.jacobian_dot_qdot(qt, qdt, p), ext.jacobian_dot_qdot(q, qd, p), what=f"J'q' {p} toe")
    # flat: the toe joint locked at q1 = 0 (and q1' = 0)
    q_f, qd_f = q.copy(), qd.copy()
    q1 = H.coordinates("extended").index("q1")
    q_f[q1] = qd_f[q1] = 0.0
    iflat = index_of("flat", "extended")
    qf, qdf = q_f[iflat], qd_f[iflat]
    assert_close(flat.mass_matrix(qf), ext.mass_matrix(q_f)[np.ix_(iflat, iflat)], what="M flat")
    assert_close(flat.gravity(qf), ext.gravity(q_f)[iflat], what="g flat")
    assert_close(flat.bias(qf, qdf), ext.bias(q_f, qd_f)[iflat], what="h flat")
    for p in flat.points:
        assert_close(flat.jacobian(qf, p), ext.jacobian(q_f, p)[:, iflat], what=f"J {p} flat")
        assert_close(flat.jacobian_dot_qdot(qf, qdf, p), ext.jacobian_dot_qdot(q_f, qd_f, p), what=f"J'q' {p} flat")


@slow
@given(q=postures("extended"), qd=rates(22))
def test_extended_is_the_free_model_without_yaw_and_roll(q, qd):
    """The 4-coordinate root is the 6-coordinate one with its yaw rz and roll rx held at 0: M, g,
    h, the points and their Jacobians of the extended model are the free model's on the shared
    coordinates (the corner points are the free model's alone)."""
    ext, free = generated("extended"), generated("free")
    names = H.coordinates("free")
    ie = [names.index(n) for n in H.coordinates("extended")]
    qf, qdf = np.zeros(free.nv), np.zeros(free.nv)
    qf[ie], qdf[ie] = q, qd
    assert_close(ext.mass_matrix(q), free.mass_matrix(qf)[np.ix_(ie, ie)], what="M")
    assert_close(ext.gravity(q), free.gravity(qf)[ie], what="g")
    assert_close(ext.bias(q, qd), free.bias(qf, qdf)[ie], what="h")
    Pe = dict(zip(ext.points, ext.point_positions(q)))
    Pf = dict(zip(free.points, free.point_positions(qf)))
    for p in ext.points:
        assert_close(Pe[p], Pf[p], what=f"position {p}")
        assert_close(ext.jacobian(q, p), free.jacobian(qf, p)[:, ie], what=f"J {p}")
    # the corners lie FOOT_WIDTH / 2 either side of the centre line, on the sole's plane
    R = free.link_poses(qf)[names.index("q1")][:3, :3]  # the supporting foot
    for part in ("heel", "ball"):
        for foot in ("s", "f"):
            d = Pf[f"{part}_out_{foot}"] - Pf[f"{part}_in_{foot}"]
            assert np.linalg.norm(d) == pytest.approx(H.FOOT_WIDTH, abs=1e-12)
    d = R.T @ (Pf["heel_out_s"] - Pf["heel_s"])
    assert_close(d, [0.0, -H.FOOT_WIDTH / 2, 0.0], what="outer heel corner, right foot frame")


def test_extended_root_rows():
    """The root translation block is the total mass; its gravity row the weight; the root pitch
    row of g is the weight's moment about the toe joint's axis (the COM behind it tips the body
    back: a positive pitch about +y)."""
    ext = generated("extended")
    q = np.zeros(ext.nv)
    assert_close(ext.mass_matrix(q)[:3, :3], 63.8 * np.eye(3), what="M_tt")
    assert_close(ext.gravity(q)[:3], [0.0, 0.0, 63.8 * 9.81], what="g_t")
    c = ext.com(q)
    ball = np.array(H.ball_position("right"))
    # g_ry = dV/d(ry) = m g d(z_com)/d(ry) = m g (x_com - x_ball) for a turn about +y at the ball
    assert_close(ext.gravity(q)[3], 63.8 * 9.81 * (ball[0] - c[0]), what="g_ry")


# -- mirror image and support swap ------------------------------------------------------------------
@pytest.mark.parametrize("variant", VARIANTS)
@slow
@given(data=st.data())
def test_left_support_is_the_mirror_image(variant, data):
    n = len(H.coordinates(variant))
    q = data.draw(postures(variant))
    qd = data.draw(rates(n))
    R, L = generated(variant), left(variant)
    S = H.mirror_signs(variant)
    qL, qdL = S * q, S * qd
    SS = np.outer(S, S)
    assert_close(L.mass_matrix(qL), SS * R.mass_matrix(q), what="M")
    assert_close(L.gravity(qL), S * R.gravity(q), what="g")
    assert_close(L.bias(qL, qdL), S * R.bias(q, qd), what="h")
    PL, PR = L.point_positions(qL), R.point_positions(q)
    assert_close(PL, PR @ H.REFLECT_LINEAR, what="positions")
    W = np.block([[H.REFLECT_LINEAR, np.zeros((3, 3))], [np.zeros((3, 3)), H.REFLECT_ANGULAR]])
    for p in R.points:
        assert_close(L.jacobian(qL, p), W @ R.jacobian(q, p) * S, what=f"J {p}")
        assert_close(L.jacobian_dot_qdot(qL, qdL, p), W @ R.jacobian_dot_qdot(q, qd, p), what=f"J'q' {p}")
    TL, TR = L.link_poses(qL), R.link_poses(q)
    P = H.REFLECT_LINEAR
    assert_close(TL[:, :3, :3], P @ TR[:, :3, :3] @ P, what="link rotations")


@slow
@given(q=postures("extended"))
def test_support_swap_is_a_permutation(q):
    """Right support -> left support at any posture: the permuted joint coordinates and, as the
    new root, the floating toe link's pose (its origin, less the left model's nominal one; its
    pitch) put every point at the same place, and the COM."""
    names = H.coordinates("extended")
    i = {n: names.index(n) for n in names}
    R, L = generated("extended"), left("extended")
    PR = dict(zip(R.points, R.point_positions(q)))
    T = R.link_poses(q)[i["q8"], :3, :3]
    pitch = np.arctan2(T[0, 2], T[0, 0])
    assert_close(T, np.array([[np.cos(pitch), 0, np.sin(pitch)], [0, 1, 0], [-np.sin(pitch), 0, np.cos(pitch)]]),
                 floor=1.0, what="the floating toe link only pitches")
    perm = H.swap_permutation()
    q_new = np.zeros_like(q)
    q_new[4:] = q[4:][perm]
    q_new[:3] = PR["ball_f"] - np.array(H.ball_position("left"))
    q_new[3] = pitch
    PL = dict(zip(L.points, L.point_positions(q_new)))
    for p in R.points:
        assert_close(PL[H.swap_name(p)], PR[p], floor=1.0, what=p)
    assert_close(L.com(q_new), R.com(q), floor=1.0, what="com")


# -- finite-difference oracles ----------------------------------------------------------------------
@pytest.mark.parametrize("variant", VARIANTS)
@slow
@given(data=st.data())
def test_finite_difference_oracles(variant, data):
    mdl = generated(variant)
    n = mdl.nv
    q = data.draw(postures(variant))
    qd = data.draw(rates(n))
    M = mdl.mass_matrix(q)
    # M symmetric positive definite
    assert_close(M, M.T, what="M symmetric")
    assert np.linalg.eigvalsh(M)[0] > 0
    # J from positions (linear rows) and from link rotations (angular rows)
    dP = central_difference(mdl.point_positions, q)  # (n, npoints, 3)
    links = [robot("right", variant).point(p).link for p in mdl.points]
    T = mdl.link_poses(q)
    dT = central_difference(mdl.link_poses, q)  # (n, nv, 4, 4)
    r = robot("right", variant)
    for k, p in enumerate(mdl.points):
        J = mdl.jacobian(q, p)
        assert_close(J[:3], dP[:, k, :].T, rtol=1e-7, floor=1.0, what=f"J {p} linear")
        li = r.joint_of(links[k])
        Rk = T[li, :3, :3]
        w = np.array([vee(dT[c, li, :3, :3] @ Rk.T) for c in range(n)]).T
        assert_close(J[3:], w, rtol=1e-7, floor=1.0, what=f"J {p} angular")
        # J'q' from J along q'
        dJ = (mdl.jacobian(q + EPS * qd, p) - mdl.jacobian(q - EPS * qd, p)) / (2 * EPS)
        assert_close(mdl.jacobian_dot_qdot(q, qd, p), dJ @ qd, rtol=1e-6, floor=1.0, what=f"J'q' {p}")
    # g from the potential energy V = -m g . com
    def V(x):
        return mdl.total_mass * 9.81 * mdl.com(x)[2]

    assert_close(mdl.gravity(q), central_difference(V, q), rtol=1e-7, floor=1.0, what="g")
    # h from the Christoffel symbols of M
    dM = central_difference(mdl.mass_matrix, q)  # dM[k] = dM/dq_k
    C = np.einsum("kij,j,k->i", dM, qd, qd) - 0.5 * np.einsum("ijk,j,k->i", dM, qd, qd)
    assert_close(mdl.bias(q, qd), C, rtol=1e-6, floor=1.0, what="h")


# -- Pinocchio and MuJoCo on the exported URDF ------------------------------------------------------
import pinocchio as pin  # noqa: E402  (a test dependency: the oracle must run, not skip)


@functools.lru_cache(maxsize=None)
def pinocchio_model(path: str, points: tuple):
    """Pinocchio's fixed-base model of the URDF, with a frame per named point."""
    model = pin.buildModelFromUrdf(path)
    for name, link, offset in points:
        body = model.frames[model.getFrameId(link)]
        placement = body.placement * pin.SE3(np.eye(3), np.asarray(offset, dtype=float))
        model.addFrame(pin.Frame(f"pt_{name}", body.parentJoint, model.getFrameId(link), placement,
                                 pin.FrameType.OP_FRAME))
    return model, model.createData()


@pytest.mark.parametrize("support", H.SUPPORTS)
@pytest.mark.parametrize("variant", VARIANTS)
@slow
@given(data=st.data())
def test_pinocchio_agrees(support, variant, data, tmp_path_factory):
    r = robot(support, variant)
    path = urdf_path(support, variant, tmp_path_factory.getbasetemp())
    model, pdata = pinocchio_model(str(path), tuple((p.name, p.link, p.offset) for p in r.points))
    assert [model.names[i] for i in range(1, model.njoints)] == H.coordinates(variant)
    assert model.nq == model.nv == r.nv
    mdl = model_of(support, variant)
    q = data.draw(postures(variant))
    qd = data.draw(rates(r.nv))
    M = pin.crba(model, pdata, q)
    M = np.triu(M) + np.triu(M, 1).T
    assert_close(mdl.mass_matrix(q), M, what="M")
    g = pin.computeGeneralizedGravity(model, pdata, q).copy()
    assert_close(mdl.gravity(q), g, what="g")
    h = pin.rnea(model, pdata, q, qd, np.zeros(r.nv)) - g
    assert_close(mdl.bias(q, qd), h, what="h")
    pin.forwardKinematics(model, pdata, q, qd, np.zeros(r.nv))
    pin.updateFramePlacements(model, pdata)
    pin.computeJointJacobians(model, pdata, q)
    T = mdl.link_poses(q)
    for i, j in enumerate(r.joints):
        oMf = pdata.oMf[model.getFrameId(j.child)]
        assert_close(T[i, :3, :3], oMf.rotation, floor=1.0, what=f"R {j.child}")
        assert_close(T[i, :3, 3], oMf.translation, floor=1.0, what=f"p {j.child}")
    P = mdl.point_positions(q)
    for k, p in enumerate(mdl.points):
        fid = model.getFrameId(f"pt_{p}")
        assert_close(P[k], pdata.oMf[fid].translation, floor=1.0, what=f"point {p}")
        Jp = pin.getFrameJacobian(model, pdata, fid, pin.LOCAL_WORLD_ALIGNED)
        assert_close(mdl.jacobian(q, p), Jp, floor=1.0, what=f"J {p}")
        a = pin.getFrameClassicalAcceleration(model, pdata, fid, pin.LOCAL_WORLD_ALIGNED)
        assert_close(mdl.jacobian_dot_qdot(q, qd, p), np.concatenate([a.linear, a.angular]), floor=1.0,
                     what=f"J'q' {p}")
    assert_close(mdl.com(q), pin.centerOfMass(model, pdata, q), floor=1.0, what="com")


@pytest.mark.parametrize("variant", ["toe", "flat"])
@slow
@given(data=st.data())
def test_mujoco_agrees(variant, data):
    """MuJoCo's own URDF import as a second oracle (fixed-base variants: MuJoCo refuses the
    extended model's massless intermediate links)."""
    import mujoco
    r = robot("right", variant)
    m = _mujoco_model(variant)
    d = mujoco.MjData(m)
    mdl = generated(variant)
    q = data.draw(postures(variant))
    qd = data.draw(rates(r.nv))
    dof = [int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in H.coordinates(variant)]
    d.qpos[dof] = q
    d.qvel[dof] = qd
    mujoco.mj_forward(m, d)
    Mfull = np.zeros((m.nv, m.nv))
    try:
        mujoco.mj_fullM(m, d, Mfull)  # MuJoCo >= 4
    except TypeError:
        mujoco.mj_fullM(m, Mfull, d.qM)
    assert_close(mdl.mass_matrix(q), Mfull[np.ix_(dof, dof)], what="M")
    assert_close(mdl.bias(q, qd) + mdl.gravity(q), d.qfrc_bias[dof], what="h + g")
    assert_close(mdl.damping, m.dof_damping[dof], what="damping")


@functools.lru_cache(maxsize=None)
def _mujoco_model(variant):
    import mujoco

    return mujoco.MjModel.from_xml_path(str(GENERATED / NAMES[variant] / f"{NAMES[variant]}.urdf"))


# -- the paper's knee observation -------------------------------------------------------------------
ABOVE_KNEE = ["q3", "q4", "q9", "q10", "q11", "q18"]  # the head's joints that do not move the knee


@fast
@given(q=postures("toe", bound=0.6))
def test_knee_drme_segment_flat_ellipse_toe(q):
    """Head position as the prior task (J_n = head Jacobian, linear rows): the supporting knee's
    DRME is a line segment (rank 1) with the foot flat and an ellipse (rank 2) with the toe in
    contact.

    Why: the knee moves only with the joints below it, q2 (flat) or q1 and q2 (toe), both pitch
    joints, so J_knee has one or two nonzero columns and rank 1 or 2 (two unless the toe joint,
    ankle and knee are collinear: a shank tilted ~62 deg back on the foot, outside +-0.6 rad).
    A_j = J_j M^-1 (I - B+ B) loses rank iff a combination of J_j's rows is one of J_n's rows; as
    J_knee's nonzero block is invertible, that happens iff the head's columns of the joints above
    the knee (q3, q4, q9, q10, q11, q18) span less than R^3. They span R^3 in every posture but
    the degenerate ones with the head straight above every one of those pitch axes (e.g. the zero
    posture), where the toe-contact DRME also collapses to a segment (checked below)."""
    toe, flat = generated("toe"), generated("flat")
    names = H.coordinates("toe")
    Jh = toe.jacobian(q, "head", rows="xyz")
    above = Jh[:, [names.index(n) for n in ABOVE_KNEE]]
    s_above = np.linalg.svd(above, compute_uv=False)
    Jk = toe.jacobian(q, "knee_s", rows="xyz")
    assert {c for c in range(toe.nv) if np.any(Jk[:, c])} == {0, 1}
    e = drm(toe.mass_matrix(q), Jk, Jh)
    if s_above[2] > 1e-6 * s_above[0]:
        assert e.rank == 2
        assert e.singular_values[1] > 1e-9 * e.singular_values[0]
    elif s_above[2] < 1e-14 * s_above[0]:
        assert e.rank == 1
    qf = q[1:]
    Jkf = flat.jacobian(qf, "knee_s", rows="xyz")
    assert {c for c in range(flat.nv) if np.any(Jkf[:, c])} == {0}
    ef = drm(flat.mass_matrix(qf), Jkf, flat.jacobian(qf, "head", rows="xyz"))
    assert ef.rank == 1
    # the segment lies along the knee's circle about the ankle: perpendicular to ankle -> knee
    P = dict(zip(flat.points, flat.point_positions(qf)))
    radial = (P["knee_s"] - P["ankle_s"]) / np.linalg.norm(P["knee_s"] - P["ankle_s"])
    assert abs(float(ef.axes[:, 0] @ radial)) < 1e-9
    assert abs(float(ef.axes[1, 0])) < 1e-12  # in the sagittal plane


def test_knee_drme_at_the_upright_posture():
    """Postures with the head on one line with every pitch axis above the knee (the zero posture,
    or a straight body tilted at the knee) are degenerate: the head's columns above the knee span
    only two directions, so even with the toe in contact the knee's DRME is a segment."""
    toe = generated("toe")
    q = np.zeros(toe.nv)
    e = drm(toe.mass_matrix(q), toe.jacobian(q, "knee_s", rows="xyz"), toe.jacobian(q, "head", rows="xyz"))
    assert e.rank == 1
    # a bent knee alone keeps knee, hip, pelvis, neck and head on one line (still degenerate);
    # bending at the hip lifts the degeneracy
    q[H.coordinates("toe").index("q3")] = 0.2
    e = drm(toe.mass_matrix(q), toe.jacobian(q, "knee_s", rows="xyz"), toe.jacobian(q, "head", rows="xyz"))
    assert e.rank == 1
    q[H.coordinates("toe").index("q4")] = 0.2
    e = drm(toe.mass_matrix(q), toe.jacobian(q, "knee_s", rows="xyz"), toe.jacobian(q, "head", rows="xyz"))
    assert e.rank == 2




def test_docs_tables_match_the_description():
    """docs/humanoid.md's frames tables are the ones scripts/make_humanoid_figure.py prints."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_humanoid_figure", ROOT / "scripts" / "make_humanoid_figure.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.tables() in (ROOT / "docs" / "humanoid.md").read_text()
    assert (ROOT / "docs" / "humanoid_zero.png").stat().st_size > 10_000
