"""The robot's constants as a C table for runtime/tree.c's looped CRBA and RNEA, with numpy only.

``python -m codegen.tree MODEL --out DIR`` (a built-in model) or ``python -m codegen.tree --urdf FILE
--out DIR [--name NAME] [--mimic independent] [--root LINK] [--armature VALUE]`` writes
``DIR/<m>_tree.c`` and ``DIR/<m>_tree.h``: a ``drm_tree`` (runtime/tree.h) holding every joint's
parent, kind, axis, fixed placement and its child link's inertial data, read from the same
``Robot`` the kernels are traced from (codegen/dynamics.py), with the same folded constants
(``rpy_matrix``'s exact zeros and ones). A revolute joint about an axis other than +-x, +-y, +-z has
its link frame turned so that the axis is +z (``_axis_frame``; the link's and its children's
constants are re-expressed in the turned frame): the C then turns two columns of a rotation,
never a general Rodrigues product. No code but the table: the loops are runtime/tree.c's,
so the C written here grows linearly with nv. No timestamps or paths: the bytes are a function of
the description alone.

``tree_arrays`` gives the same table as numpy arrays, for a caller that hands it to the runtime in
memory (bindings/core/tree_model.py: a model with no C compiled); ``tree_source`` prints them. This
module needs numpy alone: what needs CasADi (the per-robot bodies function) is
codegen/tree_bodies.py, re-exported here on first use, and the looped kernels' descriptions for
the collector are codegen/emit.py's.

Not part of ``make codegen``'s output (generated/ is unchanged): a standalone piece, measured
against the straight-line kernels by bench-tree (docs/measurements.md).
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from .robot import Robot, rpy_matrix

# runtime/tree.h's enum drm_tree_joint
KINDS = {"x": 0, "y": 1, "z": 2, "-x": 3, "-y": 4, "-z": 5, "revolute": 6, "prismatic": 7}
_UNIT = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z",
         (-1.0, 0.0, 0.0): "-x", (0.0, -1.0, 0.0): "-y", (0.0, 0.0, -1.0): "-z"}


def joint_kind(joint) -> int:
    """The drm_tree_joint of a joint: the axis-aligned revolute kinds where the axis is exactly +-x, +-y or +-z."""
    if joint.type == "prismatic":
        return KINDS["prismatic"]
    return KINDS[_UNIT.get(tuple(float(a) for a in joint.axis), "revolute")]


def _axis_frame(joint) -> np.ndarray:
    """A rotation A with A e_z = the joint's axis for a revolute joint about a general axis (its link
    frame is then turned by A, so that the C turns two columns instead of a Rodrigues product), else
    the identity (the axis-aligned kinds and prismatic joints keep their frames)."""
    if joint_kind(joint) != KINDS["revolute"]:
        return np.eye(3)
    z = np.asarray(joint.axis, dtype=float)
    # x: the unit vector most nearly perpendicular to z among e_x, e_y, e_z, made perpendicular
    e = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = e - z * float(z @ e)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _clean(R: np.ndarray) -> np.ndarray:
    """rpy_matrix's exact zeros and ones, for a product of rotations"""
    R = R.copy()
    R[np.abs(R) < 1e-15] = 0.0
    R[np.abs(R - 1.0) < 1e-15] = 1.0
    R[np.abs(R + 1.0) < 1e-15] = -1.0
    return R


def _doubles(xs) -> str:
    return ", ".join(repr(float(x)) for x in xs)


def coupling_arrays(robot: Robot) -> tuple[list[int], list[float], list[float]]:
    """(source, multiplier, offset) of runtime/tree.h's drm_tree_coupling: robot.coupling()'s T and
    c, one nonzero per row of T (each tree joint follows one coordinate)."""
    T, c = robot.coupling()
    source, mult = [], []
    for j, row in enumerate(T):
        nz = np.flatnonzero(row)
        if len(nz) != 1:
            raise ValueError(f"{robot.name}: tree joint {robot.joints[j].name} follows {len(nz)} coordinates")
        source.append(int(nz[0]))
        mult.append(float(row[nz[0]]))
    return source, mult, [float(x) for x in c]


def _c_header(title: str, guard: str, include: str, lines: list[str]) -> list[str]:
    """A generated header's lines: the comment, the include guard, one include, C++ linkage."""
    return [f"/* {title}, written by codegen/tree.py: do not edit. */", f"#ifndef {guard}", f"#define {guard}",
            f'#include "{include}"', "#ifdef __cplusplus", 'extern "C" {', "#endif", *lines,
            "#ifdef __cplusplus", "}", "#endif", "#endif", ""]


@dataclass(frozen=True)
class CouplingArrays:
    """runtime/tree.h's drm_tree_coupling as arrays: tree joint j = multiplier[j] q[source[j]] +
    offset[j] for the nv coordinates q (each array (tree joints,))."""

    nv: int
    source: np.ndarray  # int32
    multiplier: np.ndarray
    offset: np.ndarray
    armature: float  # on the coordinates [kg m^2, or kg]
    joint: np.ndarray  # (nv,) int32: the tree joint that is coordinate i


@dataclass(frozen=True)
class TreeArrays:
    """runtime/tree.h's tables of one robot as numpy arrays, laid out as the C reads them: C order,
    row i joint i's (or point i's) entries, so a (3 x nv) column-major table is an (nv, 3) array;
    int32 (C's int) or float64, contiguous. Rotations column-major (row i of ``rot`` is joint i's
    9 doubles). Frames turned as ``tree_source`` prints them (``_axis_frame``)."""

    name: str
    nv: int  # the tree's joints (every joint, mimic ones too)
    parent: np.ndarray  # (nv,) int32, -1 = the world
    kind: np.ndarray  # (nv,) int32, enum drm_tree_joint
    placed: np.ndarray  # (nv,) int32, 1 where rot is not the identity
    axis: np.ndarray  # (nv, 3) unit axis in the joint frame
    rot: np.ndarray  # (nv, 9) placement rotation, parent link -> joint frame
    xyz: np.ndarray  # (nv, 3) placement translation in the parent link's frame [m]
    mass: np.ndarray  # (nv,) [kg]
    com: np.ndarray  # (nv, 3) centre of mass in the link frame [m]
    inertia: np.ndarray  # (nv, 6) about the COM: xx yy zz xy xz yz [kg m^2]
    armature: float  # the tree's (0 for a coupled robot: the coupling's is on the coordinates)
    gravity: np.ndarray  # (3,) [m/s^2]
    # (nv, 9): the rotation from each described link frame to the turned one; None: no frame turned
    frame: Optional[np.ndarray]
    point_link: np.ndarray  # (npoints,) int32, the tree joint whose child holds point i
    point_offset: np.ndarray  # (npoints, 3) in that link's (turned) frame [m]
    coupling: Optional[CouplingArrays]  # None without mimic joints


def _ints(xs) -> np.ndarray:
    return np.ascontiguousarray(xs, dtype=np.int32)


def _floats(xs, shape) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(xs, dtype=np.float64).reshape(shape))


def tree_arrays(robot: Robot, turn_axes: bool = True, coupled: bool = False) -> TreeArrays:
    """The robot's drm_tree table, its points and (``coupled``) its coupling, as numpy arrays:
    what ``tree_source`` prints, and what a caller hands to runtime/tree.c in memory. A robot with
    mimic joints is refused (ValueError) unless ``coupled``: the table is then the tree's (every
    joint, armature 0) plus the coupling (the armature on the coordinates). ``turn_axes`` False
    keeps every link frame as described (general axes then take the C's Rodrigues path)."""
    if robot.mimic and not coupled:
        raise ValueError(f"{robot.name}: mimic joints ({', '.join(mm.joint for mm in robot.mimic)}) have no tree "
                         "table; generate with --mimic independent")
    full = robot
    if robot.mimic:
        robot = robot.tree()  # every joint a coordinate, armature 0
    nv = robot.nv
    eye = np.eye(3)
    frames = [_axis_frame(j) if turn_axes else eye for j in robot.joints]
    # the joints by child link and the links by name, once (Robot's lookups scan the lists)
    of_link = {j.child: i for i, j in enumerate(robot.joints)}
    link_of = {link.name: link for link in robot.links}
    parent, kind, placed, axis, rot, xyz, mass, com, inertia = ([] for _ in range(9))
    for i, j in enumerate(robot.joints):
        link = link_of[j.child]
        par = -1 if j.parent is None else of_link[j.parent]
        # the link frames turned by A (a general revolute axis onto +z): constants re-expressed in them
        Ap, Ai = (eye if par < 0 else frames[par]), frames[i]
        R = _clean(Ap.T @ rpy_matrix(j.rpy) @ Ai)
        I = Ai.T @ np.asarray(link.inertia, dtype=float) @ Ai
        I = (I + I.T) / 2
        k = joint_kind(j)
        a = j.axis
        if turn_axes and k == KINDS["revolute"]:
            k, a = KINDS["z"], (0.0, 0.0, 1.0)
        parent.append(par)
        kind.append(k)
        placed.append(0 if np.array_equal(R, eye) else 1)
        axis.append(a)
        rot.append(R.T.reshape(-1))  # column-major
        xyz.append(Ap.T @ np.asarray(j.xyz))
        mass.append(float(link.mass))
        com.append(Ai.T @ np.asarray(link.com))
        inertia.append([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
    # the named points on their links, offsets re-expressed in the turned frames
    plink = [of_link[p.link] for p in robot.points]
    poff = [frames[k].T @ np.asarray(p.offset, dtype=float) for k, p in zip(plink, robot.points)]
    coupling = None
    if full.mimic:
        source, mult, off = coupling_arrays(full)
        coupling = CouplingArrays(full.nv, _ints(source), _floats(mult, -1), _floats(off, -1), float(full.armature),
                                  _ints([of_link[j.child] for j in full.coordinates]))
    # a turned link's pose is turned back (LINK_POSES reports the described frame): R_described =
    # R_turned A', so the table holds A' (column-major) per link
    turned = any(not np.array_equal(A, eye) for A in frames)
    frame = _floats([A.reshape(-1) for A in frames], (nv, 9)) if turned else None
    npts = len(plink)
    return TreeArrays(robot.name, nv, _ints(parent), _ints(kind), _ints(placed), _floats(axis, (nv, 3)),
                      _floats(rot, (nv, 9)), _floats(xyz, (nv, 3)), _floats(mass, -1), _floats(com, (nv, 3)),
                      _floats(inertia, (nv, 6)), float(robot.armature), _floats(robot.gravity, -1), frame,
                      _ints(plink), _floats(poff, (npts, 3)), coupling)


def tree_source(robot: Robot, turn_axes: bool = True, coupled: bool = False) -> tuple[str, str]:
    """(C source, header) of the robot's drm_tree table (``tree_arrays`` printed); a robot with mimic
    joints is refused (ValueError) unless ``coupled``: its table is then the tree's (every joint,
    armature 0) plus a ``drm_tree_coupling`` ``drm_tree_coupling_<m>`` (the armature on the
    coordinates). ``turn_axes`` False keeps every link frame as described (general axes then take
    the C's Rodrigues path)."""
    t = tree_arrays(robot, turn_axes, coupled)
    full = robot
    if robot.mimic:
        robot = robot.tree()
    m, nv = t.name, t.nv
    names = [(j.name, link.name) for j, link in zip(robot.joints, robot.links_by_joint)]
    rows = {
        "parent": [f"  {int(x)}, /* {jn} */" for x, (jn, _) in zip(t.parent, names)],
        "kind": [f"  {int(x)}," for x in t.kind],
        "placed": [f"  {int(x)}," for x in t.placed],
        "axis": [f"  {_doubles(x)}," for x in t.axis],
        "rot": [f"  {_doubles(x)}," for x in t.rot],
        "xyz": [f"  {_doubles(x)}," for x in t.xyz],
        "mass": [f"  {float(x)!r}, /* {ln} */" for x, (_, ln) in zip(t.mass, names)],
        "com": [f"  {_doubles(x)}," for x in t.com],
        "inertia": [f"  {_doubles(x)}," for x in t.inertia],
    }
    width = {"parent": 1, "kind": 1, "placed": 1, "axis": 3, "rot": 9, "xyz": 3, "mass": 1, "com": 3, "inertia": 6}
    src = [
        f"/* The {m} tree table (runtime/tree.h), written by codegen/tree.py: do not edit. */",
        f'#include "{m}_tree.h"',
        "",
    ]
    for key, lines in rows.items():
        ctype = "int" if key in ("parent", "kind", "placed") else "double"
        src += [f"static const {ctype} {m}_tree_{key}[{width[key] * nv}] = {{", *lines, "};", ""]
    npts = len(t.point_link)
    src += [f"static const int {m}_tree_point_link[{max(npts, 1)}] = {{",
            *([f"  {int(k)}, /* {p.name} */" for k, p in zip(t.point_link, robot.points)] or ["  -1"]), "};", ""]
    src += [f"static const double {m}_tree_point_offset[{max(3 * npts, 1)}] = {{",
            *([f"  {_doubles(o)}," for o in t.point_offset] or ["  0.0"]), "};", ""]
    if t.frame is not None:
        src += ["/* each link's described frame into the turned one (LINK_POSES turns the pose back) */",
                f"static const double {m}_tree_frame[{9 * nv}] = {{", *[f"  {_doubles(x)}," for x in t.frame], "};",
                ""]
    src += [
        f"const drm_tree drm_tree_{m} = {{",
        f'  "{m}",',
        f"  {nv},",
        *[f"  {m}_tree_{key}," for key in rows],
        f"  {t.armature!r},",
        f"  {{{_doubles(t.gravity)}}},",
        f"  {'NULL' if t.frame is None else f'{m}_tree_frame'}",
        "};",
        "",
        f"const drm_tree *drm_tree_{m}_get(void) {{ return &drm_tree_{m}; }}",
        "",
        f"const drm_tree_points drm_tree_points_{m} = {{{npts}, {m}_tree_point_link, {m}_tree_point_offset}};",
        "",
    ]
    c = t.coupling
    if c is not None:
        src += [
            f"/* the {c.nv} coordinates: tree joint j = multiplier[j] q[source[j]] + offset[j] */",
            f"static const int {m}_tree_source[{nv}] = {{{', '.join(str(int(x)) for x in c.source)}}};",
            f"static const double {m}_tree_multiplier[{nv}] = {{{_doubles(c.multiplier)}}};",
            f"static const double {m}_tree_offset[{nv}] = {{{_doubles(c.offset)}}};",
            "/* the tree joint of each coordinate (LINK_POSES reports its link) */",
            f"static const int {m}_tree_joint[{c.nv}] = {{{', '.join(str(int(x)) for x in c.joint)}}};",
            "",
            f"const drm_tree_coupling drm_tree_coupling_{m} = {{{c.nv}, {m}_tree_source, {m}_tree_multiplier, "
            f"{m}_tree_offset, {c.armature!r}, {m}_tree_joint}};",
            "",
        ]
    hdr = _c_header(f"The {m} tree table", f"DRM_TREE_{m.upper()}_H", "tree.h", [
        f"/* nv = {nv} */",
        f"extern const drm_tree drm_tree_{m};",
        f"/* points: {', '.join(p.name for p in robot.points)} */",
        f"extern const drm_tree_points drm_tree_points_{m};",
        *([f"/* coordinates: nv = {full.nv} */", f"extern const drm_tree_coupling drm_tree_coupling_{m};"]
          if c is not None else []),
        "/* cffi-begin */",
        f"const drm_tree *drm_tree_{m}_get(void);",
        "/* cffi-end */",
    ])
    return "\n".join(src), "\n".join(hdr)


def write_tree(robot: Robot, out_dir, turn_axes: bool = True) -> Path:
    """Write ``<out_dir>/<m>_tree.c`` and ``_tree.h``; returns the .c's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    src, hdr = tree_source(robot, turn_axes)
    (out / f"{robot.name}_tree.c").write_text(src)
    (out / f"{robot.name}_tree.h").write_text(hdr)
    return out / f"{robot.name}_tree.c"


def loops_source(robot: Robot, functions: list) -> tuple[str, str]:
    """(C source, header) of ``<m>_loops``: each looped kernel (codegen/emit.py's LoopFunction: its
    name, n_in, n_out and ``call``) behind CasADi's calling convention (drm_model.h's drm_eval_fn and
    drm_work_fn), so that the model table points at it as at any kernel. Returns 0, or 1 when the loops refuse (drm_kernel_eval then says DRM_ERR_KERNEL)."""
    m = robot.name
    C = f"&drm_tree_coupling_{m}" if robot.mimic else "NULL"
    src = [
        f"/* The {m} looped kernels (runtime/tree.c behind CasADi's calling convention), written by",
        " * codegen/tree.py: do not edit. */",
        f'#include "{m}_loops.h"',
        f'#include "{m}_tree.h"',
        "",
    ]
    hdr_lines = []
    for fn in functions:
        n = fn.name()
        src += [
            f"int {n}(const double **arg, double **res, drm_int *iw, double *w, int mem) {{",
            f"  const size_t nw = drm_tree_kernel_work_size(&drm_tree_{m}, &drm_tree_points_{m}, {C});",
            "  (void)iw;",
            "  (void)mem;",
            f"  return {fn.call} == 0 ? 0 : 1;",
            "}",
            "",
            f"int {n}_work(drm_int *sz_arg, drm_int *sz_res, drm_int *sz_iw, drm_int *sz_w) {{",
            f"  if (sz_arg) *sz_arg = {fn.n_in()};",
            f"  if (sz_res) *sz_res = {fn.n_out()};",
            "  if (sz_iw) *sz_iw = 0;",
            f"  if (sz_w) *sz_w = (drm_int)drm_tree_kernel_work_size(&drm_tree_{m}, &drm_tree_points_{m}, {C});",
            "  return 0;",
            "}",
            "",
        ]
        hdr_lines += [f"int {n}(const double **arg, double **res, drm_int *iw, double *w, int mem);",
                      f"int {n}_work(drm_int *sz_arg, drm_int *sz_res, drm_int *sz_iw, drm_int *sz_w);"]
    hdr = _c_header(f"The {m} looped kernels", f"DRM_LOOPS_{m.upper()}_H", "drm_model.h", hdr_lines)
    return "\n".join(src), "\n".join(hdr)


def __getattr__(name: str):
    """bodies_function and write_bodies, from codegen/tree_bodies.py (CasADi) when first asked for:
    importing this module imports no CasADi."""
    if name in ("bodies_function", "write_bodies"):
        from . import tree_bodies

        return getattr(tree_bodies, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m codegen.tree", description=__doc__.split("\n\n")[0])
    ap.add_argument("model", nargs="?", help="a built-in model (codegen/models.py)")
    ap.add_argument("--urdf", metavar="FILE", help="read the robot from this URDF instead")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--name", help="the URDF model's name")
    ap.add_argument("--mimic", choices=("coupled", "independent", "refuse"), default="coupled")
    ap.add_argument("--root", metavar="LINK")
    ap.add_argument("--armature", type=float, default=0.0)
    ap.add_argument("--bodies", action="store_true", help="also write <m>_tree_bodies.c (bodies_function)")
    args = ap.parse_args(argv)
    if (args.model is None) == (args.urdf is None):
        ap.error("give one built-in MODEL or --urdf FILE")
    try:
        if args.urdf is not None:
            from .urdf_read import UrdfError, read_urdf

            try:
                robot = read_urdf(args.urdf, name=args.name, mimic=args.mimic, armature=args.armature, root=args.root)
            except UrdfError as exc:
                raise ValueError(str(exc)) from exc
        else:
            from .models import MODELS

            if args.model not in MODELS:
                ap.error(f"unknown model {args.model!r}; choose from {sorted(MODELS)}")
            robot = MODELS[args.model]()
        path = write_tree(robot, args.out)
        if args.bodies:
            from .tree_bodies import write_bodies

            write_bodies(robot, args.out)
    except ValueError as exc:
        print(f"python -m codegen.tree: error: {exc}", file=sys.stderr)
        return 2
    print(f"{robot.name}: nv = {robot.nv}; wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
