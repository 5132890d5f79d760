"""python -m bindings.sweep humanoids: options, crouch rule, the paper's knee, DRMMs against Pinocchio."""
from __future__ import annotations

import json

import numpy as np
import pytest

from bindings.sweep import __main__ as sweep
from bindings.sweep import humanoids as H
from support.cli import one_line

PROG = "python -m bindings.sweep"
ST = {"robots": ["simple_humanoid"], "hand": False, "crouch_steps": 3, "crouch_max": 0.4, "climb_steps": 20,
      "rtol": 1e-9}
needs_erd = pytest.mark.skipif(H.robots_dir() is None, reason="example-robot-data is not installed")


def call(argv, capsys):
    try:
        rc = sweep.main(argv)
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


BAD = [
    (["humanoids", "--humanoids-robots", "asimo"], ["argument --humanoids-robots:", "unknown robot 'asimo'", "talos"]),
    (["humanoids", "--humanoids-robots", "g1", "g1"], ["argument --humanoids-robots:"]),
    (["humanoids", "--humanoids-crouch-steps", "1"], ["argument --humanoids-crouch-steps:", "[2, 100]"]),
    (["humanoids", "--humanoids-crouch-max", "0"], ["argument --humanoids-crouch-max:"]),
    (["humanoids", "--humanoids-crouch-max", "nan"], ["argument --humanoids-crouch-max:"]),
    (["humanoids", "--humanoids-climb-steps", "-1"], ["argument --humanoids-climb-steps:"]),
    (["humanoids", "--humanoids-rtol", "1"], ["argument --humanoids-rtol:", "[0, 1)"]),
    (["manipulator", "--humanoids-hand"], ["argument --humanoids-hand:", "humanoids study, which is not named"]),
]


@pytest.mark.parametrize("argv,words", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_a_bad_option_is_one_line_naming_it(argv, words, tmp_path, capsys, monkeypatch):
    def boom(*a, **k):
        raise AssertionError("the work started before the options were refused")
    monkeypatch.setattr(H, "study_robot", boom)
    rc, _, err = call(argv + ["--out", str(tmp_path / "out")], capsys)
    line = one_line(err)
    assert rc == 2, (rc, err)
    assert line.startswith(f"{PROG}: error: "), line
    for w in words:
        assert w in line, (w, line)
    assert not (tmp_path / "out").exists()


def test_the_paper_robot_knee_is_a_segment_flat_and_an_ellipse_on_the_toe():
    r = H.study_robot("paper", dict(ST, robots=["paper"]))
    assert r["knee"]["flat"]["rank"] == 1
    assert r["knee"]["toe"]["rank"] == 2
    assert r["nv"] == 17


@pytest.fixture(scope="module")
def simple():
    return H.study_robot("simple_humanoid", ST)


@needs_erd
def test_the_crouch_keeps_the_head_above_and_the_trunk_level(simple):
    model = H.load("simple_humanoid")
    c = simple["crouch"]
    assert max(c["head_sagittal_error_m"]) < 1e-9
    drop = np.array(c["head_drop_m"])
    assert drop[0] == 0.0 and np.all(np.diff(drop) > 0), drop  # the head goes down
    torso = model.joint_names.index("CHEST")
    R = [model.link_poses(np.array(q))[torso, :3, :3] for q in c["q"]]
    for Rk in R[1:]:
        assert np.abs(Rk - R[0]).max() < 1e-9  # the trunk keeps its orientation
    assert json.loads(json.dumps(H._public(simple)))["robot"] == "simple_humanoid"


# -- the oracle: the re-rooted model's M and J built by Pinocchio on the ORIGINAL URDF -------------
def oracle(urdf, model, sole: str, q: np.ndarray):
    """(M, {link: J position rows}) of ``model`` (re-rooted at ``sole``) at q, from Pinocchio on the
    original file with a free-flyer base: the sole's 6-D velocity held at zero (v_base = -Jb^-1 Jq
    C qd), the base placed so that the sole is the world frame, M = T' M_ff T + armature I and
    J = J_ff T (LOCAL_WORLD_ALIGNED); mimic joints as the manifest's couplings (C)."""
    import pinocchio as pin

    pm = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer(), mimic=False)
    pd = pm.createData()
    man = model.manifest
    notes = man["notes"]["urdf"]
    orig_joint = {v: k for k, v in notes["names"]["joints"].items()}
    orig_link = {v: k for k, v in notes["names"]["links"].items()}
    ours = {orig_joint[n]: i for i, n in enumerate(model.joint_names)}
    couplings = {orig_joint[c["joint"]]: (orig_joint[c["source"]], c["multiplier"], c["offset"])
                 for c in man.get("mimic", [])}
    C = np.zeros((pm.nv, model.nv))
    qp = pin.neutral(pm)
    for j in range(2, pm.njoints):  # joint 1 is the free flyer
        jm, name = pm.joints[j], pm.names[j]
        if name in ours:
            C[jm.idx_v, ours[name]] = 1.0
            val = q[ours[name]]
        else:
            src, mult, off = couplings[name]
            C[jm.idx_v, ours[src]] = mult
            val = mult * q[ours[src]] + off
        if jm.nq == 2:
            qp[jm.idx_q], qp[jm.idx_q + 1] = np.cos(val), np.sin(val)
        else:
            qp[jm.idx_q] = val
    sid = pm.getFrameId(sole, pin.BODY)
    pin.framesForwardKinematics(pm, pd, qp)
    qp[:7] = pin.SE3ToXYZQUAT(pd.oMf[sid].inverse())
    pin.computeJointJacobians(pm, pd, qp)
    pin.framesForwardKinematics(pm, pd, qp)
    assert np.abs(pd.oMf[sid].homogeneous - np.eye(4)).max() < 1e-12
    Js = pin.getFrameJacobian(pm, pd, sid, pin.LOCAL)
    Cq = C[6:]
    T = np.vstack([-np.linalg.solve(Js[:, :6], Js[:, 6:] @ Cq), Cq])
    Mf = pin.crba(pm, pd, qp)
    Mf = np.triu(Mf) + np.triu(Mf, 1).T
    M = T.T @ Mf @ T + man.get("armature", 0.0) * np.eye(model.nv)

    def J(point):
        fid = pm.getFrameId(orig_link.get(point, point), pin.BODY)
        return pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)[:3] @ T
    return M, J


def numpy_drmm(M, Jj, Jh, rank: int) -> float:
    """The DRMM by numpy alone: A = Jj M^-1 (I - B+ B), B = Jh M^-1; the product of its ``rank``
    largest singular values (the rank checked: a clear gap below it)."""
    Mi = np.linalg.inv(M)
    B = Jh @ Mi
    A = Jj @ Mi @ (np.eye(M.shape[0]) - np.linalg.pinv(B) @ B)
    s = np.linalg.svd(A, compute_uv=False)
    assert s[rank - 1] > 1e-6 * s[0], (rank, s)
    if rank < len(s):
        assert s[rank] < 1e-9 * s[0], (rank, s)
    return float(np.prod(s[:rank]))


def _three_links(name: str, r: dict) -> list:
    """The support knee, a hip link and a shoulder (or the first arm) link: three classes."""
    links = r["posture"]["links"]
    out = [H.ROBOTS[name]["knee_point"]]
    for cls in ("hip", "shoulder"):
        out.append(next(p for p, t in links.items() if t["class"] == cls and p not in out and t["drm"]["rank"]))
    return out


def check_robot(name: str, r: dict) -> float:
    """The study's DRMMs of three links at three postures (the reference, two crouch postures)
    against the numpy DRMM of Pinocchio's M and J on the original URDF: the worst relative error."""
    pytest.importorskip("pinocchio")
    spec = H.ROBOTS[name]
    model = H.load(name)
    urdf = H.robots_dir() / spec["file"]
    c = r["crouch"]
    postures = [(np.array(list(r["reference"]["q"].values())), {p: t["drm"] for p, t in r["posture"]["links"].items()})]
    for k in (1, len(c["q"]) - 1):
        postures.append((np.array(c["q"][k]), {p: {"measure": c["links_drmm"][p][k]} for p in c["links_drmm"]}))
    links = _three_links(name, r)
    worst = 0.0
    for q, ours in postures:
        M, J = oracle(urdf, model, spec["sole"], q)
        for p in links:
            rank = H.drm(model.mass_matrix(q), model.jacobian(q, p, "xyz"), model.jacobian(q, spec["head"], "xyz")).rank
            want = numpy_drmm(M, J(p), J(spec["head"]), int(rank))
            got = ours[p]["measure"]
            worst = max(worst, abs(got - want) / abs(want))
    return worst


@needs_erd
def test_the_simple_humanoid_drmms_are_pinocchios(simple):
    assert check_robot("simple_humanoid", simple) < 1e-9


@needs_erd
def test_the_oracle_can_fail(simple):
    """the same check with the study's numbers of another posture fails"""
    r = json.loads(json.dumps(simple))
    c = r["crouch"]
    for p in c["links_drmm"]:
        c["links_drmm"][p][1] = c["links_drmm"][p][2]
    pytest.importorskip("pinocchio")
    assert check_robot("simple_humanoid", r) > 1e-6


@pytest.mark.slow
@needs_erd
@pytest.mark.parametrize("name", ["talos", "icub", "romeo", "g1"])
def test_every_robots_drmms_are_pinocchios(name):
    r = H.study_robot(name, dict(ST, robots=[name]))
    assert check_robot(name, r) < 1e-9


@pytest.mark.slow
@needs_erd
def test_the_study_writes_one_entry_per_robot(tmp_path, capsys):
    rc, out, err = call(["humanoids", "--quiet", "--workers", "0", "--humanoids-climb-steps", "5",
                         "--humanoids-crouch-steps", "3", "--out", str(tmp_path)], capsys)
    assert rc == 0, err
    s = json.loads((tmp_path / "humanoids" / "summary.json").read_text())
    assert sorted(s["robots"]) == sorted(H.ROBOTS)
    for name, r in s["robots"].items():
        assert "error" not in r, (name, r.get("error"))
        for key in ("nv", "sole", "head", "reference", "posture", "crouch", "knee", "climb"):
            assert key in r, (name, key)
        assert len(r["crouch"]["drmsi"]["unit_normalised"]) == 3
    for f in s["figures"]:
        assert (tmp_path / "humanoids" / f).stat().st_size > 1000


def test_the_paper_robots_tree_twin_is_the_built_in_model():
    """the climb's model of the paper robot: the same M and J as the compiled built-in one"""
    twin, prefix = H.tree_twin("paper")
    built = H.load("paper")
    q = np.random.default_rng(3).uniform(-0.5, 0.5, built.nv)
    assert twin.joint_names == built.joint_names
    assert np.abs(twin.mass_matrix(q) - built.mass_matrix(q)).max() < 1e-12
    for p in built.points:
        assert np.abs(twin.jacobian(q, prefix + p) - built.jacobian(q, p)).max() < 1e-12, p
    r = H.study_robot("paper", dict(ST, robots=["paper"]))
    assert r["climb"]["status"] == "ok" and r["climb"]["drmm_end"] > r["climb"]["drmm_start"]
    assert r["climb"]["max_drift_m"] < 1e-9
