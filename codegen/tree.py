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


def tree_source(robot: Robot, turn_axes: bool = True) -> tuple[str, str]:
    """(C source, header) of the robot's drm_tree table; a robot with mimic joints is refused
    (ValueError): the looped algorithms take every joint as a coordinate. ``turn_axes`` False keeps
    every link frame as described (general axes then take the C's Rodrigues path)."""
    if robot.mimic:
        raise ValueError(f"{robot.name}: mimic joints ({', '.join(mm.joint for mm in robot.mimic)}) have no tree "
                         "table; generate with --mimic independent")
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
    ]
    guard = f"DRM_TREE_{m.upper()}_H"
    hdr = [
        f"/* The {m} tree table, written by codegen/tree.py: do not edit. */",
        f"#ifndef {guard}",
        f"#define {guard}",
        '#include "tree.h"',
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        f"/* nv = {nv} */",
        f"extern const drm_tree drm_tree_{m};",
        "/* cffi-begin */",
        f"const drm_tree *drm_tree_{m}_get(void);",
        "/* cffi-end */",
        "#ifdef __cplusplus",
        "}",
        "#endif",
        "#endif",
        "",
    ]
    return "\n".join(src), "\n".join(hdr)


def write_tree(robot: Robot, out_dir, turn_axes: bool = True) -> Path:
    """Write ``<out_dir>/<m>_tree.c`` and ``_tree.h``; returns the .c's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    src, hdr = tree_source(robot, turn_axes)
    (out / f"{robot.name}_tree.c").write_text(src)
    (out / f"{robot.name}_tree.h").write_text(hdr)
    return out / f"{robot.name}_tree.c"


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
