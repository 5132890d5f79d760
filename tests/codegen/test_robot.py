"""codegen/robot.py: the robot description's validation: a valid description (its paths, mass,
damping and digest), and every bad joint, link, point and tree refused."""
from __future__ import annotations

import numpy as np
import pytest

from codegen.robot import Joint, Link, Point, Robot, box_inertia, rod_inertia


def _arm(**overrides):
    links = [Link("a", 1.0, (0.1, 0, 0), rod_inertia(1.0, 0.2)), Link("b", 1.0, (0.1, 0, 0), rod_inertia(1.0, 0.2))]
    joints = [Joint("j1", None, "a"), Joint("j2", "a", "b", xyz=(0.2, 0, 0))]
    points = [Point("tip", "b", (0.2, 0, 0))]
    kw = dict(name="arm", joints=joints, links=links, points=points)
    kw.update(overrides)
    return Robot(**kw)


def test_valid_description():
    r = _arm()
    assert r.nv == 2 and r.path("b") == [0, 1] and r.parent_index(1) == 0
    assert r.total_mass == 2.0
    np.testing.assert_array_equal(r.damping, [0.0, 0.0])
    assert r.digest() == _arm().digest()
    assert r.digest() != _arm(name="other").digest()
    assert box_inertia(12.0, (1.0, 2.0, 3.0))[0][0] == pytest.approx(13.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Joint("j", None, "a", axis=(0, 0, 2)),  # not a unit vector
        lambda: Joint("j", None, "a", axis=(0, 0, 0)),
        lambda: Joint("j", None, "a", axis=(0, np.nan, 1)),
        lambda: Joint("j", None, "a", axis=(0, 1)),
        lambda: Joint("j", None, "a", type="spherical"),
        lambda: Joint("j", None, "a", damping=-1.0),
        lambda: Joint("j", None, "a", xyz=(0, 0, np.inf)),
        lambda: Link("l", 1.0, inertia=((1, 0.1, 0), (0, 1, 0), (0, 0, 1))),  # asymmetric
        lambda: Link("l", 1.0, inertia=((1, 0, 0), (0, 1, 0), (0, 0, 3))),  # triangle inequality
        lambda: Link("l", 1.0, inertia=((-1, 0, 0), (0, 1, 0), (0, 0, 1))),  # not PSD
        lambda: Link("l", 1.0, inertia=((1, 0), (0, 1))),
        lambda: Link("l", -1.0),
        lambda: Link("l", np.nan),
        lambda: Link("l", 1.0, com=(0, 0)),
        lambda: Point("p", "a", (0, 0, np.nan)),
    ],
    ids=[
        "axis_length", "axis_zero", "axis_nan", "axis_2d", "joint_type", "damping", "xyz_inf",
        "asymmetric_inertia", "triangle_inequality", "inertia_not_psd", "inertia_shape", "negative_mass",
        "nan_mass", "com_shape", "point_nan",
    ],
)
def test_part_validation(make):
    with pytest.raises(ValueError):
        make()


@pytest.mark.parametrize(
    "overrides",
    [
        dict(joints=[Joint("j1", None, "a"), Joint("j2", "ghost", "b")]),  # parent not defined
        dict(joints=[Joint("j1", "b", "a"), Joint("j2", None, "b")]),  # parent defined later
        dict(joints=[Joint("j1", None, "a"), Joint("j2", "a", "c")]),  # child not described
        dict(joints=[Joint("j1", None, "a"), Joint("j2", None, "a")]),  # a link with two parents
        dict(joints=[Joint("j1", None, "a")]),  # a link without a joint
        dict(joints=[Joint("j1", None, "a"), Joint("j1", "a", "b")]),  # duplicate joint names
        dict(links=[Link("a", 1.0), Link("a", 1.0)]),  # duplicate link names
        dict(points=[Point("tip", "nowhere")]),
        dict(points=[Point("tip", "a"), Point("tip", "b")]),
        dict(gravity=(0, 0)),
    ],
    ids=[
        "parent_undefined", "parent_later", "child_undefined", "two_parents", "orphan_link",
        "duplicate_joint", "duplicate_link", "point_link", "duplicate_point", "gravity_shape",
    ],
)
def test_robot_validation(overrides):
    with pytest.raises(ValueError):
        _arm(**overrides)
