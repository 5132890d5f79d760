"""A tree-backed model: a ``drm_model`` table built in memory from a ``codegen.robot.Robot``, with no C
compiler and no CasADi.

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

This module imports nothing of ``bindings``: the caller hands it the extension's ``ffi`` and ``lib``.
Where that ``ffi`` does not know runtime/tree.h's structs (its cdef holds drm_model.h, which only
names them), they are laid out by an ABI-level FFI of tree.h's own cffi block, read from the
runtime's headers (bindings/_runtime/ in a wheel, runtime/ in a checkout, as the loader finds them),
and handed over by address.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from cffi import FFI

from codegen.tree import tree_arrays

# the kinds before the per-point ones (name, inputs, outputs), the centre of mass's, and those after:
# codegen/emit.py's build_kernels order (its Function names are <model>_<name>)
_HEAD = (("mass_matrix", 1, 1), ("bias", 2, 1), ("gravity", 1, 1), ("point_positions", 1, 1),
         ("link_poses", 1, 1))
_COM = (("com", 1, 1), ("com_jacobian", 1, 1), ("com_jacobian_dot_qdot", 2, 1))
_TAIL = (("dynamics", 2, 4), ("jacobians", 1, 1), ("mass_bias_gravity", 2, 3), ("mass_jacobians", 1, 2),
         ("mass_jacobians_dir", 2, 2))


def _runtime_header(name: str) -> Path:
    here = Path(__file__).resolve().parent
    for d in (here / "_runtime", here.parent / "runtime"):
        if (d / name).is_file():
            return d / name
    raise FileNotFoundError(f"{name}: not in bindings/_runtime/ nor runtime/ (an incomplete installation)")


@functools.lru_cache(maxsize=None)
def _abi_tables() -> FFI:
    """An FFI that lays out runtime/tree.h's structs, from the header's cffi block (declarations only;
    its #define lines dropped, as bindings/_build.py does)."""
    text = _runtime_header("tree.h").read_text()
    block = text.split("/* cffi-begin */", 1)[1].split("/* cffi-end */", 1)[0]
    f = FFI()
    f.cdef("\n".join(line for line in block.splitlines() if not line.lstrip().startswith("#")))
    return f


def _tables_ffi(ffi):
    """The FFI to lay runtime/tree.h's structs out with: the extension's own where its cdef has them."""
    try:
        ffi.sizeof("drm_tree")
        return ffi
    except ffi.error:
        return _abi_tables()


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
    ``ffi`` and ``lib``: the extension's (bindings._drm). Raises ValueError for a robot the table
    cannot hold (no joints, or more than DRM_MAX_DIM coordinates), which drm_data_init would refuse."""
    if not 1 <= robot.nv <= lib.DRM_MAX_DIM:
        raise ValueError(f"{robot.name}: nv = {robot.nv}, outside 1..{lib.DRM_MAX_DIM}")
    t = tree_arrays(robot, coupled=True)
    tf = _tables_ffi(ffi)
    keep: list = [t]

    def ints(f, a):
        c = f.from_buffer("int[]", np.ascontiguousarray(a, dtype=np.intc))
        keep.append(c)
        return c

    def doubles(f, a):
        c = f.from_buffer("double[]", np.ascontiguousarray(a, dtype=np.float64))
        keep.append(c)
        return c

    def address(cdata, ctype):
        """cdata (of tf) as a pointer of the extension's ffi"""
        return cdata if tf is ffi else ffi.cast(ctype, int(tf.cast("uintptr_t", cdata)))

    tree = tf.new("drm_tree *")
    tname = tf.new("char[]", robot.name.encode())
    keep += [tree, tname]
    tree.name = tname
    tree.nv = t.nv
    tree.parent, tree.kind, tree.placed = ints(tf, t.parent), ints(tf, t.kind), ints(tf, t.placed)
    tree.axis, tree.rot, tree.xyz = doubles(tf, t.axis), doubles(tf, t.rot), doubles(tf, t.xyz)
    tree.mass, tree.com, tree.inertia = doubles(tf, t.mass), doubles(tf, t.com), doubles(tf, t.inertia)
    tree.armature = t.armature
    tree.gravity = [float(x) for x in t.gravity]
    tree.frame = tf.NULL if t.frame is None else doubles(tf, t.frame)
    pts = tf.new("drm_tree_points *")
    keep.append(pts)
    pts.npoints = len(t.point_link)
    pts.link, pts.offset = ints(tf, t.point_link), doubles(tf, t.point_offset)
    loops = ffi.new("drm_model_loops *")
    keep.append(loops)
    loops.tree = address(tree, "const struct drm_tree *")
    loops.points = address(pts, "const struct drm_tree_points *")
    if t.coupling is not None:
        c = t.coupling
        cpl = tf.new("drm_tree_coupling *")
        keep.append(cpl)
        cpl.nv = c.nv
        cpl.source, cpl.joint = ints(tf, c.source), ints(tf, c.joint)
        cpl.multiplier, cpl.offset = doubles(tf, c.multiplier), doubles(tf, c.offset)
        cpl.armature = c.armature
        loops.coupling = address(cpl, "const struct drm_tree_coupling *")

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
        "joint_names": jnames, "point_names": pnames, "damping": doubles(ffi, robot.damping),
        "kernels": kernels, "description_sha256": sha, "lower": doubles(ffi, robot.lower),
        "upper": doubles(ffi, robot.upper), "loops": loops,
    })
    keep.append(table)
    return ffi.cast("const drm_model *", table), keep
