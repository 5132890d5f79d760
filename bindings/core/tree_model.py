"""A tree-backed model: a ``drm_model`` table built in memory from a ``codegen.robot.Robot``, with no C
compiler and no CasADi (what Model.from_urdf evaluates).

Its every kernel is an entry with NULL ``eval`` and ``work``, which the extension's runtime evaluates
with runtime/tree.c's loops over the robot's ``drm_tree`` table (runtime/drm_model.h, "Tree-backed
models"): the table, its points and, for mimic joints, its coupling are codegen/tree.py's
``tree_arrays``, handed to C as numpy buffers (``from_buffer``, no copy). The kernels are every kind
of a generated model but the walker's contact kernel and the adjoint: MASS_MATRIX, BIAS, GRAVITY,
POINT_POSITIONS, LINK_POSES, COM, COM_JACOBIAN, COM_JACOBIAN_DOT_QDOT (not for a robot without mass:
it has no centre of mass, so the table has no such kernel and drm_find_kernel says
DRM_ERR_NOT_FOUND), JACOBIAN and JACOBIAN_DOT_QDOT of every point, DYNAMICS, JACOBIANS,
MASS_BIAS_GRAVITY, MASS_JACOBIANS and MASS_JACOBIANS_DIR, in codegen/emit.py's order and with its
names; the table's names, damping, limits, total mass, gravity and description hash are those
``python -m codegen`` would write for the same robot.
"""
from __future__ import annotations

import numpy as np

from codegen.tree import tree_arrays

# the kinds before the per-point ones (name, inputs, outputs), the centre of mass's, and those after:
# codegen/emit.py's build_kernels order (its Function names are <model>_<name>)
_HEAD = (("mass_matrix", 1, 1), ("bias", 2, 1), ("gravity", 1, 1), ("point_positions", 1, 1),
         ("link_poses", 1, 1))
_COM = (("com", 1, 1), ("com_jacobian", 1, 1), ("com_jacobian_dot_qdot", 2, 1))
_TAIL = (("dynamics", 2, 4), ("jacobians", 1, 1), ("mass_bias_gravity", 2, 3), ("mass_jacobians", 1, 2),
         ("mass_jacobians_dir", 2, 2))


def _strings(ffi, keep: list, names: list[str]):
    """``const char *`` cdata of each name, all in one buffer (kept in ``keep``)."""
    raw = [n.encode() for n in names]
    blob = ffi.new("char[]", b"\0".join(raw) + b"\0")
    keep.append(blob)
    base = ffi.cast("char *", blob)
    starts = np.concatenate([[0], np.cumsum([len(r) + 1 for r in raw])[:-1]]).astype(int) if raw else []
    return [base + int(s) for s in starts]


def build(robot, ffi, lib):
    """(the ``const drm_model *`` cdata, an object to keep alive while the table is used) of the
    tree-backed model of ``robot`` (a codegen.robot.Robot; mimic joints coupled as the robot says).
    ``ffi`` and ``lib``: the extension's (bindings.core._drm). Raises ValueError for a robot the table
    cannot hold (no joints, or more than DRM_MAX_DIM coordinates), which drm_data_init would refuse."""
    if not 1 <= robot.nv <= lib.DRM_MAX_DIM:
        raise ValueError(f"{robot.name}: nv = {robot.nv}, outside 1..{lib.DRM_MAX_DIM}")
    t = tree_arrays(robot, coupled=True)
    keep: list = [t]

    def ints(a):
        c = ffi.from_buffer("int[]", np.ascontiguousarray(a, dtype=np.intc))
        keep.append(c)
        return c

    def doubles(a):
        c = ffi.from_buffer("double[]", np.ascontiguousarray(a, dtype=np.float64))
        keep.append(c)
        return c

    tree = ffi.new("drm_tree *")
    tname = ffi.new("char[]", robot.name.encode())
    keep += [tree, tname]
    tree.name = tname
    tree.nv = t.nv
    tree.parent, tree.kind, tree.placed = ints(t.parent), ints(t.kind), ints(t.placed)
    tree.axis, tree.rot, tree.xyz = doubles(t.axis), doubles(t.rot), doubles(t.xyz)
    tree.mass, tree.com, tree.inertia = doubles(t.mass), doubles(t.com), doubles(t.inertia)
    tree.armature = t.armature
    tree.gravity = [float(x) for x in t.gravity]
    tree.frame = ffi.NULL if t.frame is None else doubles(t.frame)
    pts = ffi.new("drm_tree_points *")
    keep.append(pts)
    pts.npoints = len(t.point_link)
    pts.link, pts.offset = ints(t.point_link), doubles(t.point_offset)
    loops = ffi.new("drm_model_loops *")
    keep.append(loops)
    loops.tree = tree
    loops.points = pts
    if t.coupling is not None:
        c = t.coupling
        cpl = ffi.new("drm_tree_coupling *")
        keep.append(cpl)
        cpl.nv = c.nv
        cpl.source, cpl.joint = ints(c.source), ints(c.joint)
        cpl.multiplier, cpl.offset = doubles(c.multiplier), doubles(c.offset)
        cpl.armature = c.armature
        loops.coupling = cpl

    # the kernel list: (name, kind, point, n_in, n_out), eval and work left NULL (the loops')
    m, points = robot.name, [p.name for p in robot.points]
    kinds = list(_HEAD) + (list(_COM) if robot.total_mass > 0 else [])
    rows = [(f"{m}_{k}", k, -1, a, b) for k, a, b in kinds]
    rows += [(f"{m}_jac_{p}", "jacobian", i, 1, 1) for i, p in enumerate(points)]
    rows += [(f"{m}_jdqd_{p}", "jacobian_dot_qdot", i, 2, 1) for i, p in enumerate(points)]
    rows += [(f"{m}_{k}", k, -1, a, b) for k, a, b in _TAIL]
    knames = _strings(ffi, keep, [r[0] for r in rows])
    enum = {k: getattr(lib, f"DRM_KERNEL_{k.upper()}") for k in {r[1] for r in rows}}
    kernels = ffi.new("drm_kernel[]", [(nm, enum[k], p, a, b) for nm, (_, k, p, a, b) in zip(knames, rows)])
    jnames = ffi.new("const char *[]", _strings(ffi, keep, [j.name for j in robot.coordinates]))
    pnames = ffi.new("const char *[]", _strings(ffi, keep, points))
    sha = ffi.new("char[]", robot.digest().encode())
    name = ffi.new("char[]", m.encode())
    keep += [kernels, jnames, pnames, sha, name]
    table = ffi.new("drm_model *", {
        "name": name, "nv": robot.nv, "npoints": len(points), "nkernels": len(rows),
        "total_mass": robot.total_mass, "gravity": [float(x) for x in robot.gravity],
        "joint_names": jnames, "point_names": pnames, "damping": doubles(robot.damping),
        "kernels": kernels, "description_sha256": sha, "lower": doubles(robot.lower),
        "upper": doubles(robot.upper), "loops": loops,
    })
    keep.append(table)
    return ffi.cast("const drm_model *", table), keep
