"""The made-up trees and the example-robot-data robots that the tree tests share
(tests/codegen/test_tree.py, tests/core/test_tree_model.py), and a module's private kernel cache."""
from __future__ import annotations

import numpy as np
import pytest

from codegen.robot import Point, Robot

# robots of example-robot-data's robots/: name -> (URDF, codegen's options)
URDFS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", []),
    "panda": ("panda_description/urdf/panda.urdf", ["--mimic", "independent"]),
}


@pytest.fixture(scope="module")
def private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("DRM_KERNELS_CACHE", str(tmp_path_factory.mktemp("drm-cache")))
    yield
    mp.undo()


def twisted(name: str):
    from codegen.robot import Joint, Link, Point, Robot

    def unit(v):
        v = np.asarray(v, dtype=float)
        return tuple(v / np.linalg.norm(v))

    def inertia(a, b, c, rpy):
        from codegen.dynamics import rpy_matrix

        R = rpy_matrix(rpy)
        return tuple(map(tuple, R @ np.diag([a, b, c]) @ R.T))

    joints = [
        Joint("j0", None, "l0", axis=unit([0.3, -0.5, 0.8]), xyz=(0.1, -0.2, 0.3), rpy=(0.2, -0.4, 0.7)),
        Joint("j1", "l0", "l1", type="prismatic", axis=unit([1, 2, -2]), xyz=(0.0, 0.25, 0.1), rpy=(0.0, 0.5, 0.0)),
        Joint("j2", "l1", "l2", axis=(0.0, -1.0, 0.0), xyz=(0.3, 0.0, 0.0)),
        Joint("j3", "l1", "l3", axis=unit([-0.2, 0.1, 0.9]), xyz=(-0.1, 0.2, 0.05), rpy=(1.1, 0.3, -0.6)),
        Joint("j4", "l3", "l4", axis=(1.0, 0.0, 0.0), xyz=(0.0, 0.0, 0.4), rpy=(0.0, 0.0, 1.5707963267948966)),
        Joint("j5", "l4", "l5", axis=unit([0.0, 0.6, -0.8]), xyz=(0.05, 0.05, 0.2)),
    ]
    links = [Link(f"l{k}", 1.0 + 0.3 * k, com=(0.05 * k, -0.02, 0.1), inertia=inertia(0.02 + 0.004 * k, 0.03, 0.025,
                                                                                       (0.3 * k, 0.1, -0.2)))
             for k in range(6)]
    return Robot(name, tuple(joints), tuple(links), (Point("tip", "l5", (0.0, 0.0, 0.1)),), armature=0.05,
                 notes={"mass_jacobians_kernel": False, "gradient_kernels": False})


def pointed(name: str) -> Robot:
    """``twisted``'s made-up tree with a point on every kind of link: after a general axis (its
    frame turned), a prismatic joint, an axis-aligned one, with offsets off every axis"""
    r = twisted(name)
    pts = (Point("tip", "l5", (0.0, 0.0, 0.1)), Point("on_l0", "l0", (0.2, -0.1, 0.05)),
           Point("on_l1", "l1", (0.0, 0.3, -0.2)), Point("on_l2", "l2", (0.1, 0.1, 0.1)),
           Point("on_l3", "l3", (-0.3, 0.05, 0.2)))
    return Robot(r.name, r.joints, r.links, pts, r.gravity, {}, armature=r.armature)  # every kernel


def pointed_mimic(name: str) -> Robot:
    """``pointed`` with j5 following j3 (q5 = -0.7 q3 + 0.3, in j3's subtree: M's cross terms between
    the two are not zero) and an armature, which the coupled M takes on its coordinates"""
    from codegen.robot import Mimic

    r = pointed(name)
    return Robot(r.name, r.joints, r.links, r.points, r.gravity, r.notes, armature=0.02,
                 mimic=(Mimic("j5", "j3", -0.7, 0.3),))
