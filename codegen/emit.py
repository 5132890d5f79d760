"""The collector: gathers every kernel of a model, generates them together as C, and writes the
model table and the manifest.

For a model ``<m>`` it writes, into ``<out>/<m>/``:
- ``<m>.c``, ``<m>.h``: what CasADi's CodeGenerator emits (dense inputs and outputs);
- ``<m>_model.c``, ``<m>_model.h``: a read-only ``drm_model`` table (runtime/drm_model.h) pointing at those
  kernels, so the runtime and the bindings find them by kind and point;
- ``manifest.json``: dims, kernels and their shapes, CasADi's version, hashes of the description
  and of the codegen sources;
- ``<m>.urdf``: the description as URDF (codegen/urdf.py), for Pinocchio and MuJoCo cross-checks.

No timestamps and no absolute paths go into any of them: regenerating gives identical bytes.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from . import dynamics as dyn
from .robot import Robot
from .urdf_read import reserved_model_name
from .urdf import to_urdf

# kernel kinds, shared with runtime/drm_model.h (DRM_KERNEL_*); the order is the enum's
KINDS = (
    "mass_matrix",
    "bias",
    "gravity",
    "point_positions",
    "link_poses",
    "com",
    "com_jacobian",
    "com_jacobian_dot_qdot",
    "jacobian",
    "jacobian_dot_qdot",
    "dynamics",
    "mass_jacobians",
    "jacobians",
    "mass_bias_gravity",
    "contact_dynamics",
    "mass_jacobians_dir",
    "mass_jacobians_adj",
)


# the symbols CasADi's CodeGenerator defines for a function f besides f itself: f_work, f_n_in, ...
# (and the memory functions it adds for some)
CASADI_SUFFIXES = ("work", "work_bytes", "n_in", "n_out", "name_in", "name_out", "sparsity_in", "sparsity_out",
                   "default_in", "incref", "decref", "checkout", "release", "alloc_mem", "init_mem", "free_mem",
                   "n_mem", "mem")
_ESCAPED = re.compile(r"_x[0-9a-f]{8}$")


def name_part(name: str) -> str:
    """A point's name as the tail of its kernels' C names (<m>_jac_<part>, <m>_jdqd_<part>): the name
    itself, or, for a name ending in _<one of CASADI_SUFFIXES> or in _x<8 hex digits>, the name
    followed by _x and 8 hex digits of its SHA-256.

    Injective, and no symbol of one kernel is a symbol of another: a kept name never ends in
    _x<8 hex>, an escaped one always does (and gives its name back without its last 11 characters);
    if <part> + "_" + suffix were another point's part, that part would end in _<suffix>, which a kept
    name does not and an escaped one (ending in hex digits after _x, no suffix's ending) cannot.
    generate checks the outcome (check_symbols)."""
    if _ESCAPED.search(name) or any(name.endswith("_" + s) for s in CASADI_SUFFIXES):
        return f"{name}_x{hashlib.sha256(name.encode()).hexdigest()[:8]}"
    return name


def check_symbols(robot: Robot, names: list[str]) -> None:
    """ValueError unless the model's name is not reserved and the kernels' C names and every symbol
    CasADi derives from them are distinct."""
    why = reserved_model_name(robot.name)
    if why:
        raise ValueError(f"name: {robot.name!r} is reserved ({why})")
    seen: dict[str, str] = {}
    for f in names:
        for sym in [f] + [f"{f}_{s}" for s in CASADI_SUFFIXES]:
            if sym in seen:
                raise ValueError(f"{robot.name}: kernels {seen[sym]} and {f} would both define the C symbol {sym}")
            seen[sym] = f


def check_constants(robot: Robot) -> None:
    """ValueError naming the coordinate and the field of a constant the C would hold as inf or nan
    (a mimic multiplier of 1e300 squares to inf in the damping); an unlimited joint's HUGE_VAL is
    the one infinity written."""
    with np.errstate(all="ignore"):  # the overflow is what is reported
        damping = robot.damping
    for i, j in enumerate(robot.coordinates):
        for field, v in (("damping", damping[i]), ("lower limit", robot.lower[i]), ("upper limit", robot.upper[i])):
            v = float(v)
            if math.isnan(v) or (field == "damping" and not math.isfinite(v)):
                raise ValueError(f"joint {j.name}: {field} is {v!r} (not finite) in the model's C")
    if robot.mimic:
        with np.errstate(all="ignore"):
            T, c = robot.coupling()
        bad = ~(np.isfinite(T).all(axis=1) & np.isfinite(c))
        if bad.any():
            raise ValueError(f"joint {robot.joints[int(np.argmax(bad))].name}: its mimic coupling is not finite")
    for field, v in (("total mass", robot.total_mass), ("armature", float(robot.armature or 0.0)),
                     *((f"gravity[{k}]", g) for k, g in enumerate(robot.gravity))):
        v = float(v)
        if not math.isfinite(v):
            raise ValueError(f"{robot.name}: {field} is {v!r} (not finite) in the model's C")


@dataclass
class Kernel:
    kind: str
    point: int  # index of the named point for per-point kernels, else -1
    function: ca.Function


def build_kernels(robot: Robot, loops: bool = False, folded: bool = False, traced_kinematics: bool = False
                  ) -> list[Kernel]:
    """CasADi Functions of every kernel of ``robot``, dense in and out. With ``loops``, M, h, g, the
    point Jacobians, their J' q' and the kernels that combine them are runtime/tree.c's loops instead
    (LoopFunction: nothing traced, code linear in nv, over codegen/tree.py's table), only g and the
    kinematic kernels (point positions, link poses, COM and its Jacobians: code linear in nv) are traced, and
    the gradient's kernel is the looped MASS_JACOBIANS_DIR (no MASS_JACOBIANS_ADJ). With ``folded``,
    the same as ``loops`` but M, h, g, the point Jacobians, their J' q' and the kernels that combine
    them are codegen/folded.py's per-joint C (FoldedFunction), and g and the kinematic kernels too
    unless ``traced_kinematics`` (--kernels auto's choice: those traced, as with the loops)."""
    nv = robot.nv
    m = robot.name
    q = ca.SX.sym("q", nv)
    qd = ca.SX.sym("qd", nv)
    if loops or folded:
        return _loop_kernels(robot, q, qd, folded, traced_kinematics)
    T, kin, qd_tree, coords, cols = _kinematics(robot, q, qd)

    def fn(name, ins, in_names, outs, out_names):
        return ca.Function(f"{m}_{name}", ins, [ca.densify(o) for o in outs], in_names, out_names)

    def gen(x):  # tree forces -> generalized forces
        return x if T is None else ca.mtimes(T.T, x)

    M = dyn.crba(kin)
    if T is not None:
        M = ca.mtimes([T.T, M, T])
    if robot.armature:
        M = M + robot.armature * ca.SX.eye(nv)
    h = gen(dyn.bias(kin, qd_tree))
    g = gen(dyn.gravity_forces(kin))
    points = [p.name for p in robot.points]
    P = ca.horzcat(*[kin.point_position(p) for p in points]) if points else ca.SX(3, 0)
    poses = ca.horzcat(*[ca.vertcat(kin.p[k], ca.reshape(kin.R[k], 9, 1)) for k in coords])
    jac = [cols(dyn.point_jacobian(kin, p, angular=True)) for p in points]
    jdqd = [dyn.point_jacobian_dot_qdot(kin, p, qd_tree, angular=True) for p in points]
    J_all = ca.vertcat(*jac) if jac else ca.SX(0, nv)

    ks = [
        Kernel("mass_matrix", -1, fn("mass_matrix", [q], ["q"], [M], ["M"])),
        Kernel("bias", -1, fn("bias", [q, qd], ["q", "qd"], [h], ["h"])),
        Kernel("gravity", -1, fn("gravity", [q], ["q"], [g], ["g"])),
        Kernel("point_positions", -1, fn("point_positions", [q], ["q"], [P], ["P"])),
        Kernel("link_poses", -1, fn("link_poses", [q], ["q"], [poses], ["poses"])),
        Kernel("com", -1, fn("com", [q], ["q"], [dyn.com_position(kin)], ["c"])),
        Kernel("com_jacobian", -1, fn("com_jacobian", [q], ["q"], [cols(dyn.com_jacobian(kin))], ["J"])),
        Kernel(
            "com_jacobian_dot_qdot",
            -1,
            fn("com_jacobian_dot_qdot", [q, qd], ["q", "qd"], [dyn.com_jacobian_dot_qdot(kin, qd_tree)], ["a"]),
        ),
    ]
    for i, p in enumerate(points):
        ks.append(Kernel("jacobian", i, fn(f"jac_{name_part(p)}", [q], ["q"], [jac[i]], ["J"])))
    for i, p in enumerate(points):
        ks.append(Kernel("jacobian_dot_qdot", i, fn(f"jdqd_{name_part(p)}", [q, qd], ["q", "qd"], [jdqd[i]], ["a"])))
    # one call for a controller's whole cycle: M, h, g and every point Jacobian, CSE'd together
    ks.append(
        Kernel("dynamics", -1, fn("dynamics", [q, qd], ["q", "qd"], [M, h, g, J_all], ["M", "h", "g", "J"]))
    )
    # every point's Jacobian in one call: the kinematics once instead of once per point
    ks.append(Kernel("jacobians", -1, fn("jacobians", [q], ["q"], [J_all], ["J"])))
    # the walker's dynamics at one state: M, h and g share their kinematics (and the trigonometry),
    # CSE'd together; each output is the same doubles as its own kernel's
    ks.append(
        Kernel("mass_bias_gravity", -1, fn("mass_bias_gravity", [q, qd], ["q", "qd"], [M, h, g], ["M", "h", "g"]))
    )
    # a walker's time step (models with a walker table): M, h, g and the contact points' positions
    # and linear Jacobians, CSE'd together; `point` holds the number of contact points
    if "walker" in robot.notes:
        cpts = [c["point"] for c in robot.notes["walker"]["contacts"]]
        Pc = ca.horzcat(*[kin.point_position(p) for p in cpts])
        Jc = ca.vertcat(*[cols(dyn.point_jacobian(kin, p)) for p in cpts])
        ks.append(Kernel("contact_dynamics", len(cpts),
                         fn("contact_dynamics", [q, qd], ["q", "qd"], [M, h, g, Pc, Jc], ["M", "h", "g", "P", "J"])))
    # what the measures need at one configuration, without h and g: the sweeps' kernel (a model
    # may leave it out to save compile time; drm_reconfiguration_map then calls M and J apart)
    if robot.notes.get("mass_jacobians_kernel", True):
        ks.append(Kernel("mass_jacobians", -1, fn("mass_jacobians", [q], ["q"], [M, J_all], ["M", "J"])))
    # the measures' gradients (runtime/gradient.c), CasADi's forward and reverse modes on the same
    # M and J: the directional derivatives dM[v] = sum_k v_k dM/dq_k and dJ[v] (dM/dq_k at v = e_k,
    # no nv^3 tensor), and the adjoint g = d/dq (<Mbar, M> + <Jbar, J>), the whole gradient of a
    # scalar of M and J in one call. A model may leave them out (notes["gradient_kernels"] False)
    if robot.notes.get("gradient_kernels", True):
        ks += gradient_kernels(m, q, M, J_all)
    return ks


def _kinematics(robot: Robot, q: ca.SX, qd: ca.SX):
    """(T, kin, qd_tree, coords, cols): the traced kinematics of the tree at q. For a robot with mimic
    joints the tree's joints move as T q + c: the tree is traced there, and M = T' M_tree T,
    h = T' h_tree, g = T' g_tree, J = J_tree T = cols(J_tree) (the coupling is linear, so J' q' is
    the tree's at T q'); coords are the coordinates' joints among the tree's. T is None without
    mimic joints."""
    if robot.mimic:
        Tn, cn = robot.coupling()
        T = ca.DM(Tn)
        kin = dyn.forward_kinematics(robot.tree(), ca.mtimes(T, q) + ca.DM(cn))
        return T, kin, ca.mtimes(T, qd), [robot.joints.index(j) for j in robot.coordinates], lambda x: ca.mtimes(x, T)
    return None, dyn.forward_kinematics(robot, q), qd, range(robot.nv), lambda x: x


class LoopFunction:
    """What the collector reads of a kernel's CasADi Function (its name, inputs and outputs with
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
        return ca.Sparsity.dense(*self._ins[i][1])

    def sparsity_out(self, i):
        return ca.Sparsity.dense(*self._outs[i][1])


def loop_functions(robot: Robot) -> list[tuple[str, int, LoopFunction]]:
    """(kind, point, function) of every kernel the loops compute, in build_kernels' order: M, h,
    each point's J and J' q', and the combined DYNAMICS, JACOBIANS, MASS_BIAS_GRAVITY and
    MASS_JACOBIANS, and MASS_JACOBIANS_DIR unless notes["gradient_kernels"] is False (not g alone:
    its straight-line kernel is O(nv) code and faster than the loop at every size measured,
    bench-tree in docs/measurements.md; and no MASS_JACOBIANS_ADJ: the gradient takes the forward
    mode). Each is one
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
    out += [f(f"jac_{name_part(p.name)}", "jacobian", i, [q], [("J", (6, nv))]) for i, p in enumerate(robot.points)]
    out += [f(f"jdqd_{name_part(p.name)}", "jacobian_dot_qdot", i, [q, qd], [("a", (6, 1))]) for i, p in enumerate(robot.points)]
    out += [f("dynamics", "dynamics", -1, [q, qd], [Mo, ho, go, Jo]), f("jacobians", "jacobians", -1, [q], [Jo]),
            f("mass_bias_gravity", "mass_bias_gravity", -1, [q, qd], [Mo, ho, go]),
            f("mass_jacobians", "mass_jacobians", -1, [q], [Mo, Jo])]
    # the measures' exact gradients (runtime/gradient.c) take the forward mode: nv directional calls
    if robot.notes.get("gradient_kernels", True):
        out.append(f("mass_jacobians_dir", "mass_jacobians_dir", -1, [q, ("v", (nv, 1))],
                     [("dM", (nv, nv)), ("dJ", (6 * npts, nv))]))
    return out



class FoldedFunction(LoopFunction):
    """A kernel codegen/folded.py writes as C of its own (per-joint bodies, constants folded): its
    kind and point say which; nothing is traced."""

    def __init__(self, name, ins, outs, kind, point):
        super().__init__(name, ins, outs, None)
        self.kind, self.point = kind, point


def _loop_kernels(robot: Robot, q: ca.SX, qd: ca.SX, folded: bool = False, traced_kinematics: bool = False
                  ) -> list[Kernel]:
    if "walker" in robot.notes:
        raise ValueError(f"{robot.name}: a walker model's contact kernel is straight-line; generate it with --kernels straight")
    looped = loop_functions(robot)
    if folded:
        from .folded import FOLDED_KINDS

        looped = [(kind, point, FoldedFunction(f._name, f._ins, f._outs, kind, point) if kind in FOLDED_KINDS else f)
                  for kind, point, f in looped]
    m = robot.name
    T, kin, qd_tree, coords, cols = _kinematics(robot, q, qd)
    g = dyn.gravity_forces(kin)
    if T is not None:
        g = ca.mtimes(T.T, g)
    P = ca.horzcat(*[kin.point_position(p.name) for p in robot.points]) if robot.points else ca.SX(3, 0)
    poses = ca.horzcat(*[ca.vertcat(kin.p[k], ca.reshape(kin.R[k], 9, 1)) for k in coords])

    def fn(name, ins, in_names, outs, out_names):
        return ca.Function(f"{m}_{name}", ins, [ca.densify(o) for o in outs], in_names, out_names)

    nv = robot.nv
    fold_kin = folded and not traced_kinematics
    gravity = (FoldedFunction(f"{m}_gravity", [("q", (nv, 1))], [("g", (nv, 1))], "gravity", -1) if fold_kin
               else fn("gravity", [q], ["q"], [g], ["g"]))
    traced = [
        Kernel("gravity", -1, gravity),
        Kernel("point_positions", -1, fn("point_positions", [q], ["q"], [P], ["P"])),
        Kernel("link_poses", -1, fn("link_poses", [q], ["q"], [poses], ["poses"])),
        Kernel("com", -1, fn("com", [q], ["q"], [dyn.com_position(kin)], ["c"])),
        Kernel("com_jacobian", -1, fn("com_jacobian", [q], ["q"], [cols(dyn.com_jacobian(kin))], ["J"])),
        Kernel("com_jacobian_dot_qdot", -1,
               fn("com_jacobian_dot_qdot", [q, qd], ["q", "qd"], [dyn.com_jacobian_dot_qdot(kin, qd_tree)], ["a"])),
    ]
    if fold_kin:  # the kinematic kernels folded too (the centre of mass's where there is mass)
        from .folded import KIN_KINDS

        def folded_kin(k: Kernel) -> Kernel:
            if k.kind not in KIN_KINDS or (k.kind.startswith("com") and not robot.total_mass > 0):
                return k
            f = k.function
            ins = [(f.name_in(i), _shape(f.sparsity_in(i))) for i in range(f.n_in())]
            outs = [(f.name_out(i), _shape(f.sparsity_out(i))) for i in range(f.n_out())]
            return Kernel(k.kind, k.point, FoldedFunction(f.name(), ins, outs, k.kind, k.point))

        traced = [folded_kin(k) for k in traced]
    # build_kernels' order: M, h, g, the kinematic kernels, then the rest
    return [Kernel(*x) for x in looped[:2]] + traced + [Kernel(*x) for x in looped[2:]]


def gradient_kernels(m: str, q: ca.SX, M: ca.SX, J_all: ca.SX) -> list[Kernel]:
    """The two derivative kernels of M(q) and J(q) (J_all: every point's 6-row Jacobian stacked)."""
    nv = q.shape[0]
    rows = J_all.shape[0]
    v = ca.SX.sym("v", nv)
    Mbar = ca.SX.sym("Mbar", nv, nv)
    Jbar = ca.SX.sym("Jbar", rows, nv)
    mv, jv = ca.vec(M), ca.vec(J_all)
    dM = ca.reshape(ca.jtimes(mv, q, v), nv, nv)
    dJ = ca.reshape(ca.jtimes(jv, q, v), rows, nv) if rows else ca.SX(0, nv)
    both = ca.vertcat(mv, jv)
    seed = ca.vertcat(ca.vec(Mbar), ca.vec(Jbar))
    g = ca.jtimes(both, q, seed, True)
    return [
        Kernel("mass_jacobians_dir", -1, ca.Function(f"{m}_mass_jacobians_dir", [q, v], [ca.densify(dM), ca.densify(dJ)],
                                                      ["q", "v"], ["dM", "dJ"])),
        Kernel("mass_jacobians_adj", -1, ca.Function(f"{m}_mass_jacobians_adj", [q, Mbar, Jbar], [ca.densify(g)],
                                                      ["q", "Mbar", "Jbar"], ["g"])),
    ]


def _source_digest() -> str:
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(here.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _shape(sp: ca.Sparsity) -> list[int]:
    return [int(sp.size1()), int(sp.size2())]


def manifest(robot: Robot, kernels: list[Kernel]) -> dict:
    """The folder's manifest.json: the description's part (Robot.manifest()) and what the C was
    generated with and holds (the layout, CasADi's version, codegen's own hash, every kernel)."""
    out = robot.manifest()
    out.update({
        "layout": "column-major, dense",
        "casadi_version": ca.__version__,
        "codegen_sha256": _source_digest(),
        "kernels": [
            {
                "name": k.function.name(),
                "kind": k.kind,
                "point": k.point,
                "inputs": [
                    {"name": k.function.name_in(i), "shape": _shape(k.function.sparsity_in(i))}
                    for i in range(k.function.n_in())
                ],
                "outputs": [
                    {"name": k.function.name_out(i), "shape": _shape(k.function.sparsity_out(i))}
                    for i in range(k.function.n_out())
                ],
            }
            for k in kernels
        ],
    })
    return out


# the end of every generated table header: the cffi block, the C++ guard, the include guard
_HEADER_TAIL = ("/* cffi-end */", "#ifdef __cplusplus", "}", "#endif", "#endif", "")


def _c_limit(v: float) -> str:
    """A joint limit as C: repr (round-trips), HUGE_VAL for an unlimited side."""
    if v == float("inf"):
        return "HUGE_VAL"
    if v == float("-inf"):
        return "-HUGE_VAL"
    return repr(float(v))


def _model_table(robot: Robot, kernels: list[Kernel], digest: str, loops: bool = False, folded: bool = False) -> str:
    m = robot.name
    lines = [
        f"/* The {m} model table, written by codegen/emit.py: do not edit. */",
        "#include <math.h>",
        f'#include "{m}_model.h"',
        f'#include "{m}.h"',
        *([f'#include "{m}_loops.h"'] if loops else []),
        *([f'#include "{m}_folded.h"'] if folded else []),
        "",
        f"static const char *const {m}_point_names[] = {{",
    ]
    lines += [f'  "{p.name}",' for p in robot.points] or ['  ""']
    lines += ["};", "", f"static const char *const {m}_joint_names[] = {{"]
    lines += [f'  "{j.name}",' for j in robot.coordinates]
    lines += ["};", "", f"static const double {m}_damping[{robot.nv}] = {{"]
    lines += [f"  {float(d)!r}," for d in robot.damping]
    lines += ["};", ""]
    for side, values in (("lower", robot.lower), ("upper", robot.upper)):
        lines += [f"static const double {m}_{side}[{robot.nv}] = {{"]
        lines += [f"  {_c_limit(v)}," for v in values]
        lines += ["};", ""]
    lines += [f"static const drm_kernel {m}_kernels[] = {{"]
    for k in kernels:
        f = k.function.name()
        lines.append(
            f"  {{\"{f}\", DRM_KERNEL_{k.kind.upper()}, {k.point}, {k.function.n_in()}, "
            f"{k.function.n_out()}, {f}, {f}_work}},"
        )
    lines += [
        "};",
        "",
        f"const drm_model drm_model_{m} = {{",
        f'  "{m}",',
        f"  {robot.nv},",
        f"  {len(robot.points)},",
        f"  {len(kernels)},",
        f"  {robot.total_mass!r},",
        f"  {{{', '.join(repr(float(v)) for v in robot.gravity)}}},",
        f"  {m}_joint_names,",
        f"  {m}_point_names,",
        f"  {m}_damping,",
        f"  {m}_kernels,",
        f'  "{digest}",',
        f"  {m}_lower,",
        f"  {m}_upper,",
        "  NULL",  # no tree-backed entries: every kernel here is compiled code (the loops' wrappers too)
        "};",
        "",
        f"const drm_model *drm_model_{m}_get(void) {{ return &drm_model_{m}; }}",
        "",
    ]
    return "\n".join(lines)


def _model_header(robot: Robot) -> str:
    m = robot.name
    guard = f"DRM_MODEL_{m.upper()}_H"
    return "\n".join(
        [
            f"/* The {m} model table, written by codegen/emit.py: do not edit. */",
            f"#ifndef {guard}",
            f"#define {guard}",
            '#include "drm_model.h"',
            "#ifdef __cplusplus",
            'extern "C" {',
            "#endif",
            f"/* nv = {robot.nv}; points: {', '.join(p.name for p in robot.points)} */",
            f"extern const drm_model drm_model_{m};",
            "/* cffi-begin */",
            "/* the same table through a function, for FFI layers that cannot take a const's address */",
            f"const drm_model *drm_model_{m}_get(void);",
            *_HEADER_TAIL,
        ]
    )


# runtime/walker.h's drm_walker_defaults, its fields in their order: a walker table's "defaults"
# must name each once (a field left out would be a silent 0)
WALKER_DEFAULTS = ("kp", "amp_f5", "amp_w11", "period", "mu", "dt_control", "v_d", "head_x0", "head_z", "head_y",
                   "head_min_z", "target_mode", "target_lead", "resync_at_swap", "swap_rule", "amp_f6", "period_f6",
                   "phase_f6", "amp_f7", "phase_f7", "k_ankle", "ankle_rest", "k_trunk")


def _walker_files(robot: Robot) -> tuple[str, str]:
    """The walker table (runtime/walker.h's drm_walker_model) of a model whose description has
    ``notes["walker"]`` (codegen/humanoid_model.walker_table): names resolved to indices here."""
    m = robot.name
    wt = robot.notes["walker"]
    coords = [j.name for j in robot.joints]
    points = [p.name for p in robot.points]
    ci = {n: i for i, n in enumerate(coords)}
    pi = {n: i for i, n in enumerate(points)}
    # the root: three translations, then a pitch about +y, or yaw, pitch and roll (R = Rz Ry Rx)
    root_axes = {4: [(0.0, 1.0, 0.0)], 6: [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]}
    nroot = len(wt["root"])
    if nroot not in root_axes or \
            [robot.joints[ci[n]].type for n in wt["root"]] != ["prismatic"] * 3 + ["revolute"] * (nroot - 3):
        raise ValueError(f"{m}: the walker's root must be three translations and a pitch, or three "
                         "translations and a yaw, a pitch and a roll")
    if [tuple(robot.joints[ci[n]].axis) for n in wt["root"][3:]] != root_axes[nroot]:
        raise ValueError(f"{m}: the walker's root must turn about +y (a pitch), or about +z, +y, +x in that order")
    nc = len(wt["contacts"])
    ints = lambda xs: ", ".join(str(int(x)) for x in xs)
    dbls = lambda xs: ", ".join(repr(float(x)) for x in xs)
    # the start: q0 = the sum over the named values of value x factor, a coordinate's terms added in
    # the names' order onto 0.0 (so a coordinate no value sets stays +0.0)
    start = wt["start"]
    ns = len(start)
    factor = [[0.0] * robot.nv for _ in start]
    for j, s in enumerate(start):
        for coord, f in s["factors"].items():
            if coord not in ci:
                raise ValueError(f"{m}: the walker's start value {s['name']!r} sets {coord!r}, not a coordinate")
            factor[j][ci[coord]] = float(f)
    q0 = [0.0] * robot.nv
    for j, s in enumerate(start):
        for i in range(robot.nv):
            if factor[j][i] != 0.0:
                q0[i] += factor[j][i] * float(s["value"])
    d = wt["defaults"]
    if sorted(d) != sorted(WALKER_DEFAULTS):
        raise ValueError(f"{m}: the walker's defaults must be exactly {WALKER_DEFAULTS}, got {tuple(d)}")
    enum = {"target_mode": "DRM_WALKER_TARGET_", "swap_rule": "DRM_WALKER_SWAP_"}

    def field(k: str, v) -> str:
        if k in enum:
            return enum[k] + str(v).upper()
        if isinstance(v, bool):
            return str(int(v))
        if isinstance(v, (list, tuple)):
            return "{" + dbls(v) + "}"
        return repr(float(v))

    defaults = [f"    .{k} = {field(k, d[k])}," for k in WALKER_DEFAULTS]
    names = ", ".join(f'"{s["name"]}"' for s in start)
    src = [
        f"/* The {m} walker table, written by codegen/emit.py from codegen/humanoid_model.py's",
        " * walker_table(): do not edit. */",
        f'#include "{m}_walker.h"',
        f'#include "{m}_model.h"',
        "",
        f"static const int {m}_swap_source[{robot.nv}] = {{{ints(wt['swap_source'])}}};",
        f"static const double {m}_swap_sign[{robot.nv}] = {{{dbls(wt['swap_sign'])}}};",
        f"static const int {m}_contact_point[{nc}] = {{{ints(pi[c['point']] for c in wt['contacts'])}}};",
        f"static const int {m}_contact_foot[{nc}] = {{{ints(c['foot'] for c in wt['contacts'])}}};",
        f"static const int {m}_contact_part[{nc}] = {{{ints(c['part'] for c in wt['contacts'])}}};",
        f"static const int {m}_contact_edge[{nc}] = {{{ints(c.get('edge', 0) for c in wt['contacts'])}}};",
        f"static const int {m}_actuated[{robot.nv}] = {{{ints(wt['actuated'])}}};",
        f"static const char *const {m}_start_name[{ns}] = {{{names}}};",
        f"static const double {m}_start_value[{ns}] = {{{dbls(s['value'] for s in start)}}};",
        f"/* ({robot.nv} x {ns}), column-major: column j = the factors of start value j */",
        f"static const double {m}_start_factor[{robot.nv * ns}] = {{{dbls(x for col in factor for x in col)}}};",
        f"static const double {m}_q0[{robot.nv}] = {{{dbls(q0)}}};",
        "",
        f"const drm_walker_model drm_walker_model_{m} = {{",
        f"  .model = &drm_model_{m},",
        f"  .nroot = {nroot},",
        f"  .root = {{{ints(ci[n] for n in wt['root'])}}},",
        f"  .root_origin = {{{dbls(wt['root_origin'])}}},",
        f"  .swap_source = {m}_swap_source,",
        f"  .swap_sign = {m}_swap_sign,",
        f"  .swap_point = {pi[wt['swap_point']]},",
        f"  .swap_link = {ci[wt['swap_link']]},",
        f"  .ncontacts = {nc},",
        f"  .contact_point = {m}_contact_point,",
        f"  .contact_foot = {m}_contact_foot,",
        f"  .contact_part = {m}_contact_part,",
        f"  .contact_edge = {m}_contact_edge,",
        f"  .actuated = {m}_actuated,",
        f"  .head_point = {pi[wt['head_point']]},",
        f"  .neck_point = {pi[wt['neck_point']]},",
        f"  .hip_f = {ci[wt['hip_f']]},",
        f"  .knee_f = {ci[wt['knee_f']]},",
        f"  .ankle_f = {ci[wt['ankle_f']]},",
        f"  .waist_roll = {ci[wt['waist_roll']]},",
        f"  .trunk_pitch = {ci[wt['trunk_pitch']]},",
        *([f"  .has_ankle_roll = 1,", f"  .ankle_roll_f = {ci[wt['ankle_roll_f']]},"] if "ankle_roll_f" in wt else []),
        "  .defaults = {",
        *defaults,
        "  },",
        f"  .nstart = {ns},",
        f"  .start_name = {m}_start_name,",
        f"  .start_value = {m}_start_value,",
        f"  .start_factor = {m}_start_factor,",
        f"  .q0 = {m}_q0,",
        "};",
        "",
        f"const drm_walker_model *drm_walker_model_{m}_get(void) {{ return &drm_walker_model_{m}; }}",
        "",
    ]
    guard = f"DRM_WALKER_MODEL_{m.upper()}_H"
    hdr = [
        f"/* The {m} walker table, written by codegen/emit.py: do not edit. */",
        f"#ifndef {guard}",
        f"#define {guard}",
        '#include "walker.h"',
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        f"/* nv = {robot.nv}; contacts: {', '.join(c['point'] for c in wt['contacts'])} */",
        f"extern const drm_walker_model drm_walker_model_{m};",
        "/* cffi-begin */",
        f"const drm_walker_model *drm_walker_model_{m}_get(void);",
        *_HEADER_TAIL,
    ]
    return "\n".join(src), "\n".join(hdr)


# code="auto": a rule per kernel, read from bench-scaling's runs (docs/urdf.md, "Folded kernels";
# docs/measurements.md): below AUTO_FOLDED_NV coordinates every kernel CasADi's straight-line C
# (the fastest there for M, g and the Jacobians); from AUTO_FOLDED_NV on, M, h, the Jacobians, J'q'
# and their combinations folded (faster than the loops and never nv^2 code), g and the kinematic
# kernels traced (straight-line code linear in nv, faster than both there), the gradient the loops'
CODES = ("straight", "loops", "folded", "auto")
AUTO_FOLDED_NV = 24
AUTO_RULE = (f"straight-line below nv {AUTO_FOLDED_NV}; from nv {AUTO_FOLDED_NV} on M, h, the Jacobians and "
             "their combinations folded, g and the kinematic kernels straight-line")


def kernel_code(robot: Robot, code: str) -> str:
    """"straight", "loops" or "folded" for ``code`` (CODES); "auto" takes "folded" from
    AUTO_FOLDED_NV coordinates on, for robots the folded mode takes (no walker table), with g and
    the kinematic kernels traced (generate)."""
    if code not in CODES:
        raise ValueError(f"kernels: expected one of {CODES}, got {code!r}")
    if code != "auto":
        return code
    if robot.nv < AUTO_FOLDED_NV or "walker" in robot.notes:
        return "straight"
    return "folded"


# what codegen may write for a model <m>: the folder check's list for a folder whose manifest
# predates the manifest's own list ("files")
_SUFFIXES = (".c", ".h", ".urdf", "_model.c", "_model.h", "_tree.c", "_tree.h", "_loops.c", "_loops.h", "_folded.c",
             "_folded.h",
             "_walker.c", "_walker.h")


def _own_files(man: dict) -> set[str]:
    """The files a manifest of codegen's says codegen wrote (manifest.json among them)."""
    files = man.get("files")
    own = set(files) if isinstance(files, dict) else {man["model"] + s for s in _SUFFIXES}
    return own | {"manifest.json"}


def check_target(target: Path, force: bool = False) -> dict | None:
    """ValueError unless codegen may write into ``target``: a new or empty folder, or one whose
    manifest.json codegen wrote (it names codegen's hash) and that holds no file that manifest does
    not list; with ``force`` any folder. Returns the manifest of codegen's found there (None)."""
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target}: not a folder")
    if not target.exists():
        return None
    present = sorted(p.name for p in target.iterdir())
    if not present:
        return None
    try:
        man = json.loads((target / "manifest.json").read_text())
    except (OSError, ValueError):
        man = None
    if not (isinstance(man, dict) and isinstance(man.get("codegen_sha256"), str) and isinstance(man.get("model"), str)):
        if force:
            return None
        raise ValueError(f"{target}: holds files codegen did not write (no manifest.json of codegen's); "
                         "an empty or new folder, or --force to overwrite")
    foreign = [n for n in present if n not in _own_files(man)]
    if foreign and not force:
        raise ValueError(f"{target / foreign[0]}: not written by codegen (its manifest.json does not list it); "
                         "an empty or new folder, or --force to overwrite")
    return man


def generate(robot: Robot, out_dir: str | os.PathLike, flat: bool = False, code: str = "straight",
             force: bool = False) -> Path:
    """Write the model's C, header, table and manifest into ``out_dir/<name>/`` (into ``out_dir``
    itself when ``flat``: an out-of-tree model, python -m codegen --urdf); returns it. ``code``:
    "straight" (every kernel CasADi's straight-line C), "loops" (M, h, g, the Jacobians and their
    combinations runtime/tree.c's loops over a written table: ``<m>_tree.c`` and ``<m>_loops.c``
    beside the rest; the gradient's forward mode only), "folded" (those kernels codegen/folded.py's
    per-joint C, ``<m>_folded.c``, the gradient's the loops') or "auto" (kernel_code). The folder must be
    new, empty or codegen's own (check_target; ``force`` overwrites any); the files codegen wrote
    there before and does not write now are removed. The manifest lists every other file written,
    with its SHA-256 ("files"): what Model.load checks before it compiles and what a chunked study
    ships."""
    m = robot.name
    target = Path(out_dir) if flat else Path(out_dir) / m
    old = check_target(target, force)
    check_constants(robot)
    chosen = kernel_code(robot, code)
    folded = chosen == "folded"
    loops = chosen in ("loops", "folded")  # the folded mode keeps the looped gradient kernel
    kernels = build_kernels(robot, loops=loops, folded=folded, traced_kinematics=code == "auto")
    check_symbols(robot, [k.function.name() for k in kernels])
    man = manifest(robot, kernels)
    if loops:
        man["kernel_code"] = chosen
    traced = [k for k in kernels if isinstance(k.function, ca.Function)]
    files: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{m}.c", {"with_header": True, "casadi_real": "double"})
        for k in traced:
            cg.add(k.function)
        cg.generate(tmp + os.sep)
        for name in (f"{m}.c", f"{m}.h"):
            files[name] = (Path(tmp) / name).read_bytes()
    if loops:
        from .tree import loops_source, tree_source

        from .folded import folded_source

        untraced = [k.function for k in kernels if not isinstance(k.function, ca.Function)]
        parts = [("tree", tree_source(robot, coupled=True)),
                 ("loops", loops_source(robot, [f for f in untraced if not isinstance(f, FoldedFunction)]))]
        if folded:
            parts.append(("folded", folded_source(robot, [f for f in untraced if isinstance(f, FoldedFunction)])))
        for suffix, (src, hdr) in parts:
            files[f"{m}_{suffix}.c"] = src.encode()
            files[f"{m}_{suffix}.h"] = hdr.encode()
    files[f"{m}_model.c"] = _model_table(robot, kernels, man["description_sha256"], loops, folded).encode()
    files[f"{m}_model.h"] = _model_header(robot).encode()
    if "walker" in robot.notes:
        wsrc, whdr = _walker_files(robot)
        files[f"{m}_walker.c"] = wsrc.encode()
        files[f"{m}_walker.h"] = whdr.encode()
    files[f"{m}.urdf"] = to_urdf(robot).encode()
    man["files"] = {name: hashlib.sha256(data).hexdigest() for name, data in sorted(files.items())}
    target.mkdir(parents=True, exist_ok=True)
    # stale files of codegen's: a folder regenerated straight keeps no loops, another name no old model
    stale = (_own_files(old) if old else set()) | {f"{m}_{s}{e}" for s in ("tree", "loops", "folded")
                                                   for e in (".c", ".h")}
    for name in sorted(stale - set(files) - {"manifest.json"}):
        (target / name).unlink(missing_ok=True)
    for name, data in files.items():
        (target / name).write_bytes(data)
    (target / "manifest.json").write_text(json.dumps(man, indent=2, sort_keys=True) + "\n")
    return target
