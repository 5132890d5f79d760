"""The robot's constants as a C table for runtime/tree.c's looped CRBA and RNEA (issue 14, part 2).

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

Not part of ``make codegen``'s output (generated/ is unchanged): a standalone piece, measured
against the straight-line kernels in bench/README.md ("the looped CRBA and RNEA").
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .dynamics import rpy_matrix
from .robot import Robot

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


def tree_source(robot: Robot, turn_axes: bool = True, coupled: bool = False) -> tuple[str, str]:
    """(C source, header) of the robot's drm_tree table; a robot with mimic joints is refused
    (ValueError) unless ``coupled``: its table is then the tree's (every joint, armature 0) plus a
    ``drm_tree_coupling`` ``drm_tree_coupling_<m>`` (the armature on the coordinates). ``turn_axes``
    False keeps every link frame as described (general axes then take the C's Rodrigues path)."""
    if robot.mimic and not coupled:
        raise ValueError(f"{robot.name}: mimic joints ({', '.join(mm.joint for mm in robot.mimic)}) have no tree "
                         "table; generate with --mimic independent")
    full = robot
    if robot.mimic:
        robot = robot.tree()  # every joint a coordinate, armature 0
    m = robot.name
    nv = robot.nv
    links = robot.links_by_joint
    frames = [_axis_frame(j) if turn_axes else np.eye(3) for j in robot.joints]
    rows = {"parent": [], "kind": [], "placed": [], "axis": [], "rot": [], "xyz": [], "mass": [], "com": [],
            "inertia": []}
    for i, (j, link) in enumerate(zip(robot.joints, links)):
        par = robot.parent_index(i)
        # the link frames turned by A (a general revolute axis onto +z): constants re-expressed in them
        Ap, Ai = (np.eye(3) if par < 0 else frames[par]), frames[i]
        R = _clean(Ap.T @ rpy_matrix(j.rpy) @ Ai)
        I = Ai.T @ np.asarray(link.inertia, dtype=float) @ Ai
        I = (I + I.T) / 2
        kind = joint_kind(j)
        axis = j.axis
        if turn_axes and kind == KINDS["revolute"]:
            kind, axis = KINDS["z"], (0.0, 0.0, 1.0)
        rows["parent"].append(f"  {par}, /* {j.name} */")
        rows["kind"].append(f"  {kind},")
        rows["placed"].append(f"  {0 if np.array_equal(R, np.eye(3)) else 1},")
        rows["axis"].append(f"  {_doubles(axis)},")
        rows["rot"].append(f"  {_doubles(R.T.reshape(-1))},")  # column-major
        rows["xyz"].append(f"  {_doubles(Ap.T @ np.asarray(j.xyz))},")
        rows["mass"].append(f"  {float(link.mass)!r}, /* {link.name} */")
        rows["com"].append(f"  {_doubles(Ai.T @ np.asarray(link.com))},")
        rows["inertia"].append(f"  {_doubles([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])},")
    width = {"parent": 1, "kind": 1, "placed": 1, "axis": 3, "rot": 9, "xyz": 3, "mass": 1, "com": 3, "inertia": 6}
    src = [
        f"/* The {m} tree table (runtime/tree.h), written by codegen/tree.py: do not edit. */",
        f'#include "{m}_tree.h"',
        "",
    ]
    for key, lines in rows.items():
        ctype = "int" if key in ("parent", "kind", "placed") else "double"
        src += [f"static const {ctype} {m}_tree_{key}[{width[key] * nv}] = {{", *lines, "};", ""]
    # the named points on their links, offsets re-expressed in the turned frames
    npts = len(robot.points)
    plink = [robot.joint_of(p.link) for p in robot.points]
    src += [f"static const int {m}_tree_point_link[{max(npts, 1)}] = {{",
            *([f"  {k}, /* {p.name} */" for k, p in zip(plink, robot.points)] or ["  -1"]), "};", ""]
    src += [f"static const double {m}_tree_point_offset[{max(3 * npts, 1)}] = {{",
            *([f"  {_doubles(frames[k].T @ np.asarray(p.offset, dtype=float))},"
               for k, p in zip(plink, robot.points)] or ["  0.0"]), "};", ""]
    src += [
        f"const drm_tree drm_tree_{m} = {{",
        f'  "{m}",',
        f"  {nv},",
        *[f"  {m}_tree_{key}," for key in rows],
        f"  {float(robot.armature)!r},",
        f"  {{{_doubles(robot.gravity)}}}",
        "};",
        "",
        f"const drm_tree *drm_tree_{m}_get(void) {{ return &drm_tree_{m}; }}",
        "",
        f"const drm_tree_points drm_tree_points_{m} = {{{npts}, {m}_tree_point_link, {m}_tree_point_offset}};",
        "",
    ]
    if full.mimic:
        source, mult, off = coupling_arrays(full)
        src += [
            f"/* the {full.nv} coordinates: tree joint j = multiplier[j] q[source[j]] + offset[j] */",
            f"static const int {m}_tree_source[{nv}] = {{{', '.join(map(str, source))}}};",
            f"static const double {m}_tree_multiplier[{nv}] = {{{_doubles(mult)}}};",
            f"static const double {m}_tree_offset[{nv}] = {{{_doubles(off)}}};",
            "",
            f"const drm_tree_coupling drm_tree_coupling_{m} = {{{full.nv}, {m}_tree_source, {m}_tree_multiplier, "
            f"{m}_tree_offset, {float(full.armature)!r}}};",
            "",
        ]
    hdr = _c_header(f"The {m} tree table", f"DRM_TREE_{m.upper()}_H", "tree.h", [
        f"/* nv = {nv} */",
        f"extern const drm_tree drm_tree_{m};",
        f"/* points: {', '.join(p.name for p in robot.points)} */",
        f"extern const drm_tree_points drm_tree_points_{m};",
        *([f"/* coordinates: nv = {full.nv} */", f"extern const drm_tree_coupling drm_tree_coupling_{m};"]
          if full.mimic else []),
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


class LoopFunction:
    """What codegen/emit.py reads of a kernel's CasADi Function (its name, inputs and outputs with
    their dense shapes), for a kernel that runtime/tree.c's loops compute instead: nothing is traced,
    ``call`` is the C expression of its body (``arg``, ``res``, ``w`` and ``nw`` in scope)."""

    def __init__(self, name, ins, outs, call):
        self._name, self._ins, self._outs, self.call = name, ins, outs, call

    def name(self):
        return self._name

    def n_in(self):
        return len(self._ins)

    def n_out(self):
        return len(self._outs)

    def name_in(self, i):
        return self._ins[i][0]

    def name_out(self, i):
        return self._outs[i][0]

    def sparsity_in(self, i):
        import casadi as ca

        return ca.Sparsity.dense(*self._ins[i][1])

    def sparsity_out(self, i):
        import casadi as ca

        return ca.Sparsity.dense(*self._outs[i][1])


def loop_functions(robot: Robot) -> list[tuple[str, int, LoopFunction]]:
    """(kind, point, function) of every kernel the loops compute, in codegen/emit.py's order: M, h,
    each point's J and J' q', and the combined DYNAMICS, JACOBIANS, MASS_BIAS_GRAVITY and
    MASS_JACOBIANS, and MASS_JACOBIANS_DIR unless notes["gradient_kernels"] is False (not g alone:
    its straight-line kernel is O(nv) code and about 2x faster than the loop at every size
    measured, bench/README.md; and no MASS_JACOBIANS_ADJ: the gradient takes the forward mode). Each is one
    call of runtime/tree.c's drm_tree_kernel, on the coupled coordinates of a robot with mimic
    joints."""
    m, nv, npts = robot.name, robot.nv, len(robot.points)
    C = f"&drm_tree_coupling_{m}" if robot.mimic else "NULL"
    q, qd = ("q", (nv, 1)), ("qd", (nv, 1))
    Mo, ho, go, Jo = ("M", (nv, nv)), ("h", (nv, 1)), ("g", (nv, 1)), ("J", (6 * npts, nv))

    def f(name, kind, point, ins, outs):
        call = (f"drm_tree_kernel(&drm_tree_{m}, &drm_tree_points_{m}, {C}, DRM_KERNEL_{kind.upper()}, {point}, "
                "arg, res, w, nw)")
        return (kind, point, LoopFunction(f"{m}_{name}", ins, outs, call))

    out = [f("mass_matrix", "mass_matrix", -1, [q], [Mo]), f("bias", "bias", -1, [q, qd], [ho])]
    out += [f(f"jac_{p.name}", "jacobian", i, [q], [("J", (6, nv))]) for i, p in enumerate(robot.points)]
    out += [f(f"jdqd_{p.name}", "jacobian_dot_qdot", i, [q, qd], [("a", (6, 1))]) for i, p in enumerate(robot.points)]
    out += [f("dynamics", "dynamics", -1, [q, qd], [Mo, ho, go, Jo]), f("jacobians", "jacobians", -1, [q], [Jo]),
            f("mass_bias_gravity", "mass_bias_gravity", -1, [q, qd], [Mo, ho, go]),
            f("mass_jacobians", "mass_jacobians", -1, [q], [Mo, Jo])]
    # the measures' exact gradients (runtime/gradient.c) take the forward mode: nv directional calls
    if robot.notes.get("gradient_kernels", True):
        out.append(f("mass_jacobians_dir", "mass_jacobians_dir", -1, [q, ("v", (nv, 1))],
                     [("dM", (nv, nv)), ("dJ", (6 * npts, nv))]))
    return out


def loops_source(robot: Robot, functions: list[LoopFunction]) -> tuple[str, str]:
    """(C source, header) of ``<m>_loops``: each looped kernel behind CasADi's calling convention
    (drm_model.h's drm_eval_fn and drm_work_fn), so that the model table points at it as at any
    kernel. Returns 0, or 1 when the loops refuse (drm_kernel_eval then says DRM_ERR_KERNEL)."""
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


def bodies_function(robot: Robot):
    """The links' world quantities that runtime/tree.c's ``*_bodies`` calls take, as one CasADi
    Function ``<m>_tree_bodies(q) -> (S (6 x nv), B (10 x nv))`` traced from codegen/dynamics.py:
    straight-line code with the constants folded, but no nv^2 part (the recursions over the tree
    stay in the C loops), so its size grows linearly with nv."""
    import casadi as ca

    from . import dynamics as dyn

    if robot.mimic:
        raise ValueError(f"{robot.name}: mimic joints have no tree bodies function; generate with --mimic independent")
    nv = robot.nv
    q = ca.SX.sym("q", nv)
    kin = dyn.forward_kinematics(robot, q)
    S, B = [], []
    for i in range(nv):
        S.append(ca.vertcat(*dyn._motion_subspace(kin, i)))
        mass, h, I = dyn._body_inertia(kin, i)
        B.append(ca.vertcat(ca.SX(mass), h, I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
    return ca.Function(f"{robot.name}_tree_bodies", [q], [ca.densify(ca.horzcat(*S)), ca.densify(ca.horzcat(*B))],
                       ["q"], ["S", "B"])


def write_bodies(robot: Robot, out_dir) -> Path:
    """Write ``<out_dir>/<m>_tree_bodies.c`` and ``.h`` (CasADi's CodeGenerator, as codegen/emit.py
    writes the kernels); returns the .c's path."""
    import shutil
    import tempfile

    import casadi as ca

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = f"{robot.name}_tree_bodies"
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": True, "casadi_real": "double"})
        cg.add(bodies_function(robot))
        cg.generate(tmp + "/")
        for f in (f"{name}.c", f"{name}.h"):
            shutil.copyfile(Path(tmp) / f, out / f)
    return out / f"{name}.c"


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
            write_bodies(robot, args.out)
    except ValueError as exc:
        print(f"python -m codegen.tree: error: {exc}", file=sys.stderr)
        return 2
    print(f"{robot.name}: nv = {robot.nv}; wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
