"""The CasADi half of codegen/tree.py: the per-robot bodies function that runtime/tree.c's
``*_bodies`` calls take (``python -m codegen.tree ... --bodies``), kept apart so that the table
itself (codegen/tree.py) needs numpy alone."""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import casadi as ca

from . import dynamics as dyn
from .robot import Robot


def bodies_function(robot: Robot):
    """The links' world quantities that runtime/tree.c's ``*_bodies`` calls take, as one CasADi
    Function ``<m>_tree_bodies(q) -> (S (6 x nv), B (10 x nv))`` traced from codegen/dynamics.py:
    straight-line code with the constants folded, but no nv^2 part (the recursions over the tree
    stay in the C loops), so its size grows linearly with nv."""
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
