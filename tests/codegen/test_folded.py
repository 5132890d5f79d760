"""The folded kernels (codegen/folded.py, ``--kernels folded``) against Pinocchio on the original
example-robot-data URDFs, against the other modes' kernels, and the shape of the C they write."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from codegen import emit
from codegen.folded import folded_source
from codegen.robot import Joint, Link, Point, Robot

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-12  # max |a - b| / max(max |b|, 1), oracles/pinocchio.py's measure

# name -> (URDF under example-robot-data's robots/, codegen options, how Pinocchio reads it:
# mimic True = coupled like ours, False = its default (a coupled model is then projected))
URDFS = {
    "double_pendulum_continuous": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", [], True),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", [], True),  # fixed joints fused into their bodies
    "panda_coupled": ("panda_description/urdf/panda.urdf", [], True),  # a mimic finger
    "icub_reduced": ("icub_description/robots/icub_reduced.urdf", [], True),
    "talos": ("talos_data/robots/talos_full_v2.urdf", ["--mimic", "independent"], False),  # nv 44
    # Pinocchio 4.1's mimic=True refuses this file: compared through the manifest's couplings
    "talos_coupled": ("talos_data/robots/talos_full_v2.urdf", [], False),
    # --kernels auto from nv 24: M, h, the Jacobians folded, g and the kinematics traced
    "icub_reduced_auto": ("icub_description/robots/icub_reduced.urdf", ["--kernels", "auto"], True),
}
FAST = {"double_pendulum_continuous", "ur5"}


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("DRM_KERNELS_CACHE", str(tmp_path_factory.mktemp("drm-cache")))
    yield
    mp.undo()


def _generate(urdf: Path, opts: list, out: Path) -> None:
    """codegen --urdf, --kernels folded unless opts say otherwise"""
    mode = [] if "--kernels" in opts else ["--kernels", "folded"]
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), *opts, *mode, "--out", str(out)],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("name", [n if n in FAST else pytest.param(n, marks=pytest.mark.slow) for n in URDFS])
def test_folded_kernels_against_pinocchio(name, robots, tmp_path):
    """M, h, g, every point's J (alone and stacked) and J'q', the positions and the COM at random
    (q, qd), against Pinocchio on the original file; the combined call's outputs are its parts'."""
    pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    from bindings import Model
    from oracles.pinocchio import compare

    rel, opts, pin_mimic = URDFS[name]
    _generate(robots / rel, opts, tmp_path)
    model = Model.load(tmp_path, opt="-O1")
    assert model.manifest["kernel_code"] == "folded"
    errors = compare(model, robots / rel, pin_mimic, np.random.default_rng(11), trials=3)
    assert set(errors) >= {"M", "h", "g", "P", "J", "Jdqd", "com"}
    for key, err in errors.items():
        assert err <= TOL, f"{name}: {key} differs from Pinocchio by {err:.3g}"
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)
    M, h, g, J = model.dynamics(q, qd)
    np.testing.assert_allclose(M, model.mass_matrix(q), rtol=0, atol=1e-13 * max(1.0, np.abs(M).max()))
    np.testing.assert_allclose(h, model.bias(q, qd), rtol=0, atol=1e-13 * max(1.0, np.abs(h).max()))
    np.testing.assert_allclose(g, model.gravity(q), rtol=0, atol=1e-13 * max(1.0, np.abs(g).max()))
    np.testing.assert_allclose(J, model.jacobians(q), rtol=0, atol=1e-13)


def _limb_tree(limbs: int, depth: int = 6, massless: int = -1, armature: float = 0.0) -> Robot:
    """``limbs`` chains of ``depth`` joints on the world, axes cycling through x, y, z, -y and one
    general axis, placements with zeros and a general rotation, a point at each limb's end; limb
    ``massless`` without mass or inertia; ``armature`` on M's diagonal."""
    axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (0.6, 0.0, 0.8)]
    links, joints, points = [], [], []
    for b in range(limbs):
        parent = None
        for k in range(depth):
            name = f"l{b}_{k}"
            if b == massless:
                links.append(Link(name, 0.0))
            else:
                links.append(Link(name, 1.0 + 0.1 * k, (0.0, 0.0, 0.1 * k),
                                  ((0.02, 0.0, 0.001 * b), (0.0, 0.025, 0.0), (0.001 * b, 0.0, 0.03))))
            joints.append(Joint(f"j{b}_{k}", parent, name, "revolute", axes[(b + k) % len(axes)],
                                (0.05 * b, 0.0, 0.2), (0.0, 0.3 * (k == 2), 0.0)))
            parent = name
        points.append(Point(f"tip{b}", parent, (0.0, 0.0, 0.1)))
    return Robot(f"limbs{limbs}", tuple(joints), tuple(links), tuple(points), gravity=(0.0, 0.0, -9.81),
                 armature=armature)


def _part(src: str, name: str) -> str:
    """the static function ``name`` of a folded source"""
    start = src.index(f"static void {name}(")
    return src[start:src.index("\n}\n", start)]


def test_folded_c_grows_linearly_with_the_bodies():
    """C bytes per joint of trees of 2, 4 and 8 limbs of depth 6 (nv 12, 24, 48): within 10 % of
    each other, and every revolute joint turns by one sine and one cosine in the kinematics"""
    per_joint = []
    for limbs in (2, 4, 8):
        robot = _limb_tree(limbs)
        fns = [k.function for k in emit.build_kernels(robot, folded=True)
               if isinstance(k.function, emit.FoldedFunction)]
        src, _ = folded_source(robot, fns)
        per_joint.append(len(src) / robot.nv)
        fk = _part(src, f"{robot.name}_part_fk")
        assert len(re.findall(r"\bsin\(", fk)) == robot.nv and len(re.findall(r"\bcos\(", fk)) == robot.nv
        assert len(re.findall(r"\bsin\(", src)) == robot.nv  # the kinematics once, shared by every kernel
    assert max(per_joint) <= 1.1 * min(per_joint), per_joint


def test_constants_are_folded():
    """A link without mass adds nothing and a zero placement multiplies nothing: the links'
    inertias of the same tree with one of its two limbs massless are less than 0.6 times as long,
    and no product by 0.0 or 1.0 is written anywhere."""
    robot = _limb_tree(2)
    fns = [k.function for k in emit.build_kernels(robot, folded=True) if isinstance(k.function, emit.FoldedFunction)]
    src, _ = folded_source(robot, fns)
    assert not re.search(r"[^0-9.e]0\.0 \*|\* 0\.0\b|[^0-9.e]1\.0 \*|\* 1\.0\b", src)
    src_light, _ = folded_source(_limb_tree(2, massless=0), fns)
    assert len(_part(src_light, "limbs2_part_inertias")) < 0.6 * len(_part(src, "limbs2_part_inertias"))


def _mimic_mid(name: str) -> Robot:
    """support/trees.py's ``pointed`` with j2, a joint in the middle of the order, following j0: the
    coordinates after it are not the tree joints of the same index"""
    from codegen.robot import Mimic
    from support.trees import pointed

    r = pointed(name)
    return Robot(r.name, r.joints, r.links, r.points, r.gravity, r.notes, armature=0.02,
                 mimic=(Mimic("j2", "j0", 1.3, -0.2),))


@pytest.mark.parametrize("name", ["limbs", "pointed", "pointed_mimic", "mimic_mid"])
def test_folded_equals_loops(name, tmp_path):
    """Every kernel of the folded mode against runtime/tree.c's loops on the same table: a tree with
    general axes, placed rotations, a massless limb and an armature; support/trees.py's made-up tree
    with a prismatic joint and points on every kind of link, and the same with a mimic joint (last,
    and in the middle of the joints' order)."""
    from bindings import Model
    from support.trees import pointed, pointed_mimic

    robot = {"limbs": lambda: _limb_tree(3, massless=1, armature=0.01), "pointed": lambda: pointed("pointed"),
             "pointed_mimic": lambda: pointed_mimic("pointed_mimic"), "mimic_mid": lambda: _mimic_mid("mimic_mid")}[name]()
    for code in ("folded", "loops"):
        emit.generate(robot, tmp_path / code, flat=True, code=code)
    fo, lo = Model.load(tmp_path / "folded", opt="-O1"), Model.load(tmp_path / "loops", opt="-O1")
    assert fo.manifest["kernel_code"] == "folded"
    rng = np.random.default_rng(3)

    def same(a, b):
        a, b = np.asarray(a), np.asarray(b)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()))

    for _ in range(3):
        q, qd = rng.uniform(-2, 2, robot.nv), rng.uniform(-2, 2, robot.nv)
        for a, b in zip(fo.dynamics(q, qd), lo.dynamics(q, qd)):
            same(a, b)
        same(fo.mass_matrix(q), lo.mass_matrix(q))
        same(fo.bias(q, qd), lo.bias(q, qd))
        same(fo.gravity(q), lo.gravity(q))
        same(fo.jacobians(q), lo.jacobians(q))
        same(fo.point_positions(q), lo.point_positions(q))
        same(fo.link_poses(q), lo.link_poses(q))
        same(fo.com(q), lo.com(q))
        same(fo.com_jacobian(q), lo.com_jacobian(q))
        same(fo.com_jacobian_dot_qdot(q, qd), lo.com_jacobian_dot_qdot(q, qd))
        for i in range(len(robot.points)):
            same(fo.jacobian(q, i), lo.jacobian(q, i))
            same(fo.jacobian_dot_qdot(q, qd, i), lo.jacobian_dot_qdot(q, qd, i))


def test_folded_source_is_reproducible():
    robot = _limb_tree(2)
    a = emit.build_kernels(robot, folded=True)
    fns = [k.function for k in a if isinstance(k.function, emit.FoldedFunction)]
    assert folded_source(robot, fns) == folded_source(_limb_tree(2), fns)
