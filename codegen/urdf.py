"""URDF export of a ``Robot``.

The description already follows URDF's conventions (robot.py), so the export is one to one:

- a massless root link named ``world`` stands for the fixed world (``parent=None``); loading the
  file as a fixed-base model (Pinocchio's ``buildModelFromUrdf`` without a root joint, MuJoCo's URDF
  import) reproduces our tree, with the world frame at the root link's frame;
- joints are written in the order of q, with their ``origin`` (xyz, rpy), ``axis`` and viscous
  friction as ``<dynamics damping=.../>``; a joint's range (``Joint.lower``/``upper``) is its
  ``<limit>``; an unlimited side gets a generous one (URDF requires limits; revolute rather than
  ``continuous``, which Pinocchio would turn into a (cos, sin) joint with two configuration
  variables);
- each link's inertial is in its own frame: ``<origin>`` at the centre of mass with rpy = 0, and the
  full inertia tensor about the centre of mass in the link's axes;
- a mimic joint (``Robot.mimic``) gets its ``<mimic>`` element; ``Robot.armature`` has no URDF
  element and is not written;
- gravity is not part of URDF: the model's gravity vector is written in a comment (the loaders
  default to (0, 0, -9.81)).

Numbers are printed with ``repr`` so they round-trip; there are no timestamps, so the file is
byte-identical on every regeneration.
"""
from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .robot import Robot

WORLD = "world"
REVOLUTE_LIMIT = 3.141592653589793 * 4  # [rad]; informational only
PRISMATIC_LIMIT = 100.0  # [m]
EFFORT = 1.0e6
VELOCITY = 1.0e6


def _num(x: float) -> str:
    x = float(x)
    if x == 0.0:
        return "0"  # no "-0.0"
    return repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def to_urdf(robot: Robot, world: str = WORLD) -> str:
    """The URDF text of ``robot``; the fixed world is the root link ``world``."""
    if any(link.name == world for link in robot.links):
        raise ValueError(f"a link is called {world!r}, the name of the URDF root link")
    out = [
        '<?xml version="1.0"?>',
        f"<!-- {robot.name}: written by codegen/urdf.py from the description, do not edit. -->",
        f"<!-- gravity {_vec(robot.gravity)} m/s^2 (world frame); joints in the order of q: "
        f"{' '.join(j.name for j in robot.joints)} -->",
        f"<robot name={quoteattr(robot.name)}>",
        f"  <link name={quoteattr(world)}/>",
    ]
    mimic = {mm.joint: mm for mm in robot.mimic}
    for j in robot.joints:
        link = robot.link(j.child)
        I = link.inertia
        out += [
            f"  <link name={quoteattr(link.name)}>",
            "    <inertial>",
            f'      <origin xyz="{_vec(link.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_num(link.mass)}"/>',
            f'      <inertia ixx="{_num(I[0][0])}" ixy="{_num(I[0][1])}" ixz="{_num(I[0][2])}" '
            f'iyy="{_num(I[1][1])}" iyz="{_num(I[1][2])}" izz="{_num(I[2][2])}"/>',
            "    </inertial>",
            "  </link>",
        ]
        limit = REVOLUTE_LIMIT if j.type == "revolute" else PRISMATIC_LIMIT
        lower = -limit if j.lower is None else j.lower
        upper = limit if j.upper is None else j.upper
        out += [
            f"  <joint name={quoteattr(j.name)} type={quoteattr(j.type)}>",
            f"    <parent link={quoteattr(world if j.parent is None else j.parent)}/>",
            f"    <child link={quoteattr(j.child)}/>",
            f'    <origin xyz="{_vec(j.xyz)}" rpy="{_vec(j.rpy)}"/>',
            f'    <axis xyz="{_vec(j.axis)}"/>',
            f'    <limit lower="{_num(lower)}" upper="{_num(upper)}" effort="{_num(EFFORT)}" '
            f'velocity="{_num(VELOCITY)}"/>',
            f'    <dynamics damping="{_num(j.damping)}" friction="0"/>',
        ]
        if j.name in mimic:
            mm = mimic[j.name]
            out.append(f"    <mimic joint={quoteattr(mm.source)} multiplier=\"{_num(mm.multiplier)}\" "
                       f"offset=\"{_num(mm.offset)}\"/>")
        out.append("  </joint>")
    out += ["</robot>", ""]
    return "\n".join(out)


def write_urdf(robot: Robot, path: str | os.PathLike) -> Path:
    """Write ``to_urdf(robot)`` to ``path``; returns the path."""
    p = Path(path)
    p.write_text(to_urdf(robot))
    return p
