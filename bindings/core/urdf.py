"""Model.from_urdf: a URDF read by the project's reader (codegen/urdf_read.py: its checks, fixed
joints fused, re-rooting, mimic joints) into the rigid-body tree table (codegen/tree.py, numpy), and
that table evaluated by runtime/tree.c's loops inside this extension: no C compiler, no CasADi."""
from __future__ import annotations

import os

from . import tree_model
from ._drm import ffi, lib

MIMIC_MODES = ("coupled", "independent", "refuse")


def _points(points) -> list:
    """``points`` as read_urdf takes them, [(name, link, (x, y, z))], from a mapping
    {name: link or (link, offset)} or a sequence of (name, link[, offset]); ValueError naming the
    argument otherwise."""
    if points is None:
        return []
    items = points.items() if isinstance(points, dict) else points
    out = []
    try:
        for item in items:
            if isinstance(points, dict):
                name, spec = item
                link, offset = (spec, (0.0, 0.0, 0.0)) if isinstance(spec, str) else tuple(spec)
            else:
                name, link, *rest = item
                offset = rest[0] if rest else (0.0, 0.0, 0.0)
            offset = tuple(float(x) for x in offset)
            if not (isinstance(name, str) and isinstance(link, str) and len(offset) == 3):
                raise ValueError
            out.append((name, link, offset))
    except (TypeError, ValueError):
        raise ValueError("points: expected {name: link} or {name: (link, (x, y, z))}, or [(name, link, "
                         f"(x, y, z)), ...] with the offset [m] in the link's frame; got {points!r}") from None
    return out


def read(path, root=None, mimic="coupled", armature=0.0, points=None):
    """The codegen.robot.Robot of the URDF at ``path`` (arguments as Model.from_urdf's). The reader's
    refusals are codegen.urdf_read.UrdfError (a ValueError naming the file, the element and its
    line); its doubts (a physically doubtful inertia) UrdfWarning, naming the body."""
    from codegen.urdf_read import read_urdf

    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"path: expected a URDF file's path, got {path!r}")
    if mimic not in MIMIC_MODES:
        raise ValueError(f"mimic: expected one of {MIMIC_MODES}, got {mimic!r}")
    return read_urdf(path, points=_points(points), mimic=mimic, armature=armature, root=root)


def table(robot):
    """(the ``const drm_model *`` of the robot's tree-backed table, the objects that hold its memory)."""
    return tree_model.build(robot, ffi, lib)
