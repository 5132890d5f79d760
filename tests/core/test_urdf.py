"""Model.from_urdf (bindings/core/urdf.py, bindings/core/tree_model.py): a URDF to a model with no
compiler and no CasADi. Oracles: Pinocchio on the original URDF files (M, h, g, every point's
position, Jacobian and J'q', the COM), Pinocchio on the re-rooted model's own URDF with the links'
relative poses against the original, the same robot's codegen folder, finite differences; and the
refusals, each naming its argument."""
from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from bindings import DrmError, InertiaError, Model, drm

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-12
URDFS = {  # name -> (file under robots/, Pinocchio's mimic, from_urdf's keywords)
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False, {}),
    "panda": ("panda_description/urdf/panda.urdf", True, {}),
    "panda_independent": ("panda_description/urdf/panda.urdf", False, {"mimic": "independent"}),
    "icub": ("icub_description/robots/icub.urdf", False, {}),
}


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():  # the corpus's doubtful inertias (the reader says them once)
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("name", sorted(URDFS))
def test_against_pinocchio_on_the_original_urdf(robots, name):
    from oracles.pinocchio import compare

    rel, pin_mimic, kw = URDFS[name]
    m = Model.from_urdf(robots / rel, **kw)
    err = compare(m, robots / rel, pin_mimic, np.random.default_rng(3), trials=4)
    assert max(err.values()) <= TOL, err


def test_a_rerooted_humanoid_against_pinocchio(robots, tmp_path):
    """Talos on its left sole: the kernels against Pinocchio on the model's own URDF, and the links'
    poses relative to each other against Pinocchio on the original file."""
    from codegen.urdf import write_urdf
    from oracles.reroot import compare_exported, relative_pose_errors

    urdf = robots / "talos_data/robots/talos_full_v2.urdf"
    m = Model.from_urdf(urdf, root="left_sole_link")
    exported = write_urdf(m.description, tmp_path / "talos.urdf")
    rng = np.random.default_rng(4)
    err = compare_exported(m, exported, True, rng)
    assert max(err.values()) <= TOL, err
    assert relative_pose_errors(m.manifest, urdf, exported, True, rng) <= 1e-12
    # the sole is the world: its frame never moves, and the model stands on it
    assert "left_sole_link" not in m.points and m.manifest["notes"]["urdf"]["root"]["link"] == "left_sole_link"


def test_the_same_numbers_as_the_codegen_folder(robots, tmp_path, monkeypatch):
    """UR5 by from_urdf and by codegen's looped folder (compiled and loaded): every kernel, and the
    measures and the gradient on them, to rounding."""
    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    urdf = robots / "ur_description/urdf/ur5_robot.urdf"
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), "--kernels", "loops", "--out",
                    str(tmp_path / "ur5")], cwd=ROOT, check=True, capture_output=True)
    a, b = Model.from_urdf(urdf), Model.load(tmp_path / "ur5", opt="-O1")
    assert (a.name, a.nv, a.points, a.joint_names) == (b.name, b.nv, b.points, b.joint_names)
    assert a.description_sha256 == b.description_sha256 and a.manifest["joints"] == b.manifest["joints"]
    rng = np.random.default_rng(5)
    Q, QD = rng.uniform(-2, 2, (6, a.nv)), rng.uniform(-2, 2, (6, a.nv))
    for f in ("mass_matrix", "gravity", "point_positions", "link_poses", "com", "com_jacobian", "jacobians"):
        assert np.max(np.abs(getattr(a, f)(Q) - getattr(b, f)(Q))) <= TOL, f
    for f in ("bias", "com_jacobian_dot_qdot"):
        assert np.max(np.abs(getattr(a, f)(Q, QD) - getattr(b, f)(Q, QD))) <= TOL, f
    for p in a.points:
        assert np.max(np.abs(a.jacobian_dot_qdot(Q[0], QD[0], p) - b.jacobian_dot_qdot(Q[0], QD[0], p))) <= TOL
    ea = drm(a.mass_matrix(Q[1]), a.jacobian(Q[1], "forearm_link", "xyz"), a.jacobian(Q[1], "tool0", "xyz"))
    eb = drm(b.mass_matrix(Q[1]), b.jacobian(Q[1], "forearm_link", "xyz"), b.jacobian(Q[1], "tool0", "xyz"))
    assert ea.rank == eb.rank and ea.measure == pytest.approx(eb.measure, rel=1e-11)
    ga = a.measure_gradient(Q[1], "forearm_link", "tool0")
    assert np.allclose(ga.grad, b.measure_gradient(Q[1], "forearm_link", "tool0").grad, rtol=1e-10, atol=0)
    gc = a.measure_gradient(Q[1], "forearm_link", "tool0", method="central")  # the forward mode, not a copy
    assert np.allclose(ga.grad, gc.grad, rtol=1e-5, atol=1e-6 * np.max(np.abs(gc.grad)))
    with pytest.raises(DrmError, match="no gradient kernel for method='reverse'"):
        a.measure_gradient(Q[1], "forearm_link", "tool0", method="reverse")


def test_built_without_casadi_or_a_compiler(robots, tmp_path):
    """A fresh interpreter in which CasADi cannot be imported and no C compiler is on PATH."""
    code = ("import sys; sys.modules['casadi'] = None\n"
            "import numpy as np\nfrom bindings import Model\n"
            f"m = Model.from_urdf({str(robots / 'panda_description/urdf/panda.urdf')!r})\n"
            "M = m.mass_matrix(np.full(m.nv, 0.1)); assert M.shape == (m.nv, m.nv)\n"
            "assert 'casadi' not in {k for k, v in sys.modules.items() if v is not None}\n"
            "print(m.nv)")
    env = dict(os.environ, PATH=str(tmp_path), CC="/nonexistent/cc")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "8"


KINEMATIC = """<robot name="k"><link name="base"/><link name="a"/><link name="b"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0" rpy="0.1 0 0"/>
<axis xyz="0 1 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


def test_a_kinematics_only_urdf(tmp_path):
    """No <inertial> anywhere: the kinematics against finite differences, J'q' against the
    Jacobian's, the RME; M, h, g, the dynamics, the COM, the map and the DRMM gradient refused by
    name; an armature makes M = armature I."""
    from bindings import rme

    (tmp_path / "k.urdf").write_text(KINEMATIC)
    m = Model.from_urdf(tmp_path / "k.urdf")
    q, qd, eps = np.array([0.2, -0.4]), np.array([0.7, 0.3]), 1e-6
    fd = np.column_stack([(m.forward_kinematics(q + eps * e)["b"] - m.forward_kinematics(q - eps * e)["b"]) / (2 * eps)
                          for e in np.eye(2)])
    assert np.max(np.abs(m.jacobian(q, "b")[:3] - fd)) < 1e-9
    Jd = np.stack([(m.jacobian(q + eps * e, "b") - m.jacobian(q - eps * e, "b")) / (2 * eps) for e in np.eye(2)])
    assert np.max(np.abs(m.jacobian_dot_qdot(q, qd, "b") - np.einsum("k,krn,n->r", qd, Jd, qd))) < 1e-8
    assert rme(m.jacobian(q, "b", "xyz"), m.jacobian(q, "b", "x")).rank == 1  # two coordinates, one held
    for call in (lambda: m.mass_matrix(q), lambda: m.bias(q, qd), lambda: m.gravity(q), lambda: m.dynamics(q, qd),
                 lambda: m.reconfiguration_map(q[None], "b", "a", "xy", "xy"),
                 lambda: m.measure_gradient(q, "b", "a", "xy", "xy")):
        with pytest.raises(InertiaError, match=r"coordinates j1, j2 .*bodies without inertia: a, b.*armature"):
            call()
    with pytest.raises(InertiaError, match="no body has mass"):
        m.com(q)
    ma = Model.from_urdf(tmp_path / "k.urdf", armature=0.01)
    assert np.array_equal(ma.mass_matrix(q), 0.01 * np.eye(2)) and not np.any(ma.bias(q, qd))


def test_extra_points_and_batches(robots):
    urdf = robots / "ur_description/urdf/ur5_robot.urdf"
    m = Model.from_urdf(urdf, points={"tip": ("tool0", (0.0, 0.0, 0.1)), "wrist": "wrist_3_link"})
    assert m.points[-2:] == ["tip", "wrist"]
    q = np.full(m.nv, 0.3)
    T = m.link_poses(q)[m.joint_names.index("wrist_3_joint")]
    tool = m.forward_kinematics(q)["tool0"]
    assert np.max(np.abs(m.forward_kinematics(q)["wrist"] - T[:3, 3])) < 1e-14
    assert np.linalg.norm(m.forward_kinematics(q)["tip"] - tool) == pytest.approx(0.1, abs=1e-14)
    Q = np.random.default_rng(6).uniform(-1, 1, (5, m.nv))
    M = m.mass_matrix(Q)
    assert M.shape == (5, m.nv, m.nv) and all(np.array_equal(M[i], m.mass_matrix(Q[i])) for i in range(5))
    out = np.empty((m.nv, m.nv))
    assert m.mass_matrix(Q[0], out=out) is out and np.array_equal(out, M[0])


@pytest.mark.parametrize("kw,match", [
    ({"path": 3}, "path: expected a URDF file's path"),
    ({"path": "nope.urdf"}, "nope.urdf"),
    ({"root": "no_such_link"}, "root: link 'no_such_link' is not a link"),
    ({"root": 7}, "root: expected a link name"),
    ({"mimic": "sometimes"}, "mimic: expected one of"),
    ({"armature": -1.0}, "armature: expected a finite number >= 0"),
    ({"armature": float("nan")}, "armature: expected a finite number >= 0"),
    ({"points": 5}, "points: expected"),
    ({"points": {"p": ("tool0", (1.0, 2.0))}}, "points: expected"),
    ({"points": {"p": "no_link"}}, "point 'p': link 'no_link' is not in the URDF"),
    ({"points": {"base_link": "tool0"}}, "the name is taken"),
])
def test_bad_arguments_are_named(robots, kw, match):
    kw = dict(kw)
    path = kw.pop("path", robots / "ur_description/urdf/ur5_robot.urdf")
    with pytest.raises(ValueError, match=match):
        Model.from_urdf(path, **kw)


def test_a_malformed_file_names_its_line(tmp_path):
    f = tmp_path / "bad.urdf"
    f.write_text('<robot name="r">\n<link name="a"/>\n<joint name="j" type="spherical"><parent link="a"/>'
                 '<child link="a"/></joint>\n</robot>\n')
    with pytest.raises(ValueError, match=r"bad\.urdf:3: .*joint 'j'"):
        Model.from_urdf(f)
