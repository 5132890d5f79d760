"""URDF import: a URDF file -> a ``Robot`` (codegen/robot.py), with the rules of docs/urdf.md.

- Joint types: ``revolute``; ``continuous`` (a revolute joint without limits: the coordinate is the
  angle, where Pinocchio uses (cos, sin)); ``prismatic``; ``fixed`` (the child link is fused into
  its parent's body). ``floating``, ``planar`` and anything else are refused with the joint's
  name and line.
- Fusion: a link hanging from a fixed joint joins the body of its parent; mass, centre of mass
  and inertia are combined by the parallel-axis theorem; the fused link's frame stays available
  as a named point. The root link, and every link fused to it, is the fixed world: its mass does
  not enter M (Pinocchio's fixed-base model); those frames are listed in the manifest, not points.
- Mimic joints (``<mimic joint= multiplier= offset=>``): ``coupled`` (default) makes the joint
  follow its source, q_m = multiplier q + offset, not a coordinate (Pinocchio's
  ``buildModelFromUrdf(path, mimic=True)``); ``independent`` ignores the element (Pinocchio's
  default); ``refuse`` raises.
- Joint order: Pinocchio's, depth-first from the root with the children of a link visited in the
  order of their joint names (urdfdom keeps joints in a name-sorted map).
- Re-rooting (``root=LINK``): the joints on the path from the URDF's root to LINK are reversed
  (``_reroot``), then the same rules run on the tree hung from LINK; a reversed joint keeps its
  coordinate's value and sign (its axis is negated), and the q order is Pinocchio's on the
  exported (fused) URDF; ``notes["urdf"]["root"]`` maps q to the un-rooted model's.
- Names: every run of characters outside [A-Za-z0-9] becomes one ``_``, with none left at either
  end (CasADi refuses doubled underscores in its function names, and a point's name is part of
  ``<model>_jac_<point>``); a name that starts with a digit gets the prefix ``n_`` (an empty one
  becomes ``n``); a name already taken (in its kind: links and points share one namespace, joints
  another) gets ``_2``, ``_3``, ... The manifest keeps the original names.
- Axes are normalised; inertias are taken as written wherever Pinocchio takes them (a warning
  names a body whose inertia is physically doubtful, with tolerances relative to its scale).
- A coordinate that moves no mass and no inertia (a kinematics-only URDF, a link without
  ``<inertial>``) makes M singular: the robot is read (its kinematics, Jacobians, J'q' and the
  RME need no mass; ``Robot.singular_mass_matrix()`` says which coordinates and bodies), and M,
  h, g, the DME and the DRM are refused where they are asked for, unless an armature (added to
  M's diagonal) is given.

The XML is read with the standard library's expat parser rather than ``xml.etree``: ElementTree
does not keep line numbers, and every error here names the line of the element at fault.
``package://`` mesh paths are never resolved: dynamics do not read geometry.
"""
from __future__ import annotations

import hashlib
import math
import os
import re
import stat
import warnings
import xml.parsers.expat
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .robot import rpy_matrix
from .robot import Joint, Mimic, Point, RawLink, Robot

MIMIC_MODES = ("coupled", "independent", "refuse")
MOVABLE = ("revolute", "continuous", "prismatic")
REFUSED = ("floating", "planar")


class UrdfError(ValueError):
    """A URDF the reader cannot turn into a model; the message names the element (and line)."""


class UrdfWarning(UserWarning):
    """Something physically doubtful in a URDF that Pinocchio accepts (the model is built)."""


# -- a small XML tree with line numbers ---------------------------------------------------------
@dataclass
class Node:
    tag: str
    attrib: dict
    line: int
    children: list = field(default_factory=list)

    def find(self, tag: str) -> Optional["Node"]:
        for c in self.children:
            if c.tag == tag:
                return c
        return None

    def findall(self, tag: str) -> list["Node"]:
        return [c for c in self.children if c.tag == tag]


# the limits of what the reader takes, each checked before the memory it bounds is used: a URDF's
# size (the largest of example-robot-data's is under 1 MB) and a link's, joint's or robot's name
MAX_URDF_BYTES = 64 * 1024 * 1024
MAX_NAME_CHARS = 256


def read_file(path) -> bytes:
    """The bytes of a URDF file: a regular file of at most MAX_URDF_BYTES (stat first, then a read
    bounded by the limit, so a file that grows meanwhile is refused too), or UrdfError."""
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise UrdfError(f"{path}: not a regular file (a URDF is read from a file)")
        if st.st_size > MAX_URDF_BYTES:
            raise UrdfError(f"{path}: {st.st_size} bytes, more than the {MAX_URDF_BYTES} a URDF may have")
        with open(path, "rb") as fh:
            data = fh.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise UrdfError(f"{path}: {exc.strerror}") from None
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(f"{path}: more than the {MAX_URDF_BYTES} bytes a URDF may have")
    return data


def parse_xml(text: str | bytes, source: str = "<urdf>") -> Node:
    """The document's root element as a ``Node`` tree; UrdfError with the line on malformed XML."""
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Node] = []
    root: list[Node] = []

    def start(tag, attrib):
        node = Node(tag, dict(attrib), parser.CurrentLineNumber)
        if stack:
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as exc:
        raise UrdfError(f"{source}:{exc.lineno}: malformed XML: {xml.parsers.expat.ErrorString(exc.code)}") from None
    return root[0]


# -- names --------------------------------------------------------------------------------------
_BAD = re.compile(r"[^A-Za-z0-9]+")
# what a name must look like: a C identifier that CasADi also takes inside its function names
# (<model>_jac_<point>: a letter first, no leading, trailing or doubled underscore)
IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*")


def c_identifier(name: str) -> str:
    """The documented rule without collisions: every run of characters outside [A-Za-z0-9] ->
    one '_', none at either end; 'n_' before a leading digit, 'n' for an empty name."""
    s = _BAD.sub("_", name).strip("_")
    if not s:
        return "n"
    if s[0].isdigit():
        s = "n_" + s
    return s


# the headers of runtime/ (the model's C is compiled against them, its own folder first on the
# include path) and the prefixes of the runtime's and CasADi's symbols: a model name that would make
# one of the model's files shadow a runtime header ("drm" -> drm_model.h, "tree" -> tree.h) or its
# symbols meet theirs ("drm_tree" -> drm_tree_mass_matrix, "kernel" -> drm_tree_kernel: every table
# codegen writes is drm_<...>_<m>) is reserved; compared case-folded, for case-insensitive file systems
RUNTIME_HEADERS = ("climb", "drm", "drm_model", "gradient", "internal", "linalg", "map", "measures", "status",
                   "tree", "walker", "walker_internal")
RESERVED_PREFIXES = ("drm_", "casadi")
# the model names m for which a table codegen names drm_tree_<m>, drm_tree_points_<m>,
# drm_tree_coupling_<m>, drm_model_<m>(_get) or drm_walker_model_<m>(_get) is a runtime symbol
# (tests/codegen/test_urdf_read.py derives this list from runtime/*.h again)
RUNTIME_TAILS = ("bias", "bias_bodies", "check", "com", "com_jacobian", "com_jacobian_dot_qdot", "coupling",
                 "coupling_check", "dynamics", "gravity", "gravity_bodies", "jacobian", "jacobian_dot_qdot",
                 "jacobians", "joint", "kernel", "kernel_arity", "kernel_work_size", "link_poses", "loops",
                 "mass_bias_gravity", "mass_jacobians", "mass_jacobians_dir", "mass_matrix", "mass_matrix_bodies",
                 "point_positions", "points", "points_check", "work_size")


def reserved_model_name(name: str) -> str | None:
    """Why ``name`` cannot name a model's C (None: it can)."""
    low = name.lower()
    if low in RUNTIME_HEADERS:
        return f"its files would shadow the runtime's {low}.h"
    if low.startswith(RESERVED_PREFIXES):
        return f"the runtime's and CasADi's symbols begin with {' or '.join(RESERVED_PREFIXES)}"
    if name in RUNTIME_TAILS:
        return f"the model's tables drm_tree_{name}, drm_model_{name}, ... would be runtime symbols"
    return None


def model_identifier(robot_name: str) -> str:
    """The model's C name for a robot name: c_identifier, and "robot_" before one that is reserved
    (reserved_model_name; no reserved name begins with "robot_", so the result never is)."""
    s = c_identifier(robot_name)
    return f"robot_{s}" if reserved_model_name(s) else s


class Namespace:
    """Original names -> unique C identifiers; a taken identifier gets _2, _3, ..."""

    def __init__(self, reserved: Sequence[str] = ()):
        self.taken = set(reserved)
        self.map: dict[str, str] = {}

    def add(self, name: str) -> str:
        base = c_identifier(name)
        s, k = base, 2
        while s in self.taken:
            s, k = f"{base}_{k}", k + 1
        self.taken.add(s)
        self.map[name] = s
        return s


# -- small geometry -----------------------------------------------------------------------------
def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF rpy (R = Rz(y) Ry(p) Rx(r)) of a rotation matrix, accurate near gimbal lock.

    y comes from the first column (however few digits it has near the lock, p = +-pi/2, its error
    is multiplied there by cos p), and r from the second row of Rz(y)^T R = Ry(p) Rx(r), which is
    (0, cos r, -sin r) whatever p: so rpy_matrix(matrix_to_rpy(R)) reproduces R to rounding for
    every p. The textbook atan2 of the third row's two entries loses digits as cos p -> 0 (Tiago's
    composed joint origins broke the reader's 1e-12 round trip that way; tests/codegen/test_urdf_read.py)."""
    sp = -R[2, 0]
    cp = math.hypot(R[0, 0], R[1, 0])
    p = math.atan2(sp, cp)
    y = math.atan2(R[1, 0], R[0, 0])  # at the lock itself atan2(0, 0) = 0: any y is right there
    cy, sy = math.cos(y), math.sin(y)
    r = math.atan2(sy * R[0, 2] - cy * R[1, 2], cy * R[1, 1] - sy * R[0, 1])
    return (r, p, y)


@dataclass
class Frame:
    """A rigid transform: x_parent = R x_child + p."""

    R: np.ndarray
    p: np.ndarray

    @staticmethod
    def identity() -> "Frame":
        return Frame(np.eye(3), np.zeros(3))

    def __mul__(self, other: "Frame") -> "Frame":
        return Frame(self.R @ other.R, self.R @ other.p + self.p)

    def inverse(self) -> "Frame":
        return Frame(self.R.T, -self.R.T @ self.p)

    def is_identity(self) -> bool:
        return bool(np.array_equal(self.R, np.eye(3)) and not np.any(self.p))


# -- the reader ---------------------------------------------------------------------------------
@dataclass
class _Link:
    name: str
    line: int
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # about the COM, in the link frame


@dataclass
class _Joint:
    name: str
    line: int
    type: str
    parent: str
    child: str
    origin: Frame
    xyz: tuple
    rpy: tuple
    axis: np.ndarray
    lower: Optional[float]
    upper: Optional[float]
    damping: float
    mimic: Optional[tuple]  # (source, multiplier, offset, line)


# a number as XML Schema's xs:double writes it (what URDF's numbers are): no underscores (Python's
# float() takes "1_0" as 10), no hexadecimal; the non-finite ones in any case and spelling (INF,
# inf, infinity, NaN), so that the reader refuses them as not finite
_XSD_DOUBLE = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?|(?i:[+-]?inf(inity)?|nan)")


def xsd_double(text: str) -> float:
    """The value of an xs:double lexical form, or ValueError."""
    if not _XSD_DOUBLE.fullmatch(text):
        raise ValueError(f"{text!r} is not a number")
    return float(text)


class _Reader:
    def __init__(self, text, source: str):
        self.source = source
        self.root = parse_xml(text, source)

    def err(self, node_or_line, msg: str) -> UrdfError:
        line = node_or_line if isinstance(node_or_line, int) else node_or_line.line
        return UrdfError(f"{self.source}:{line}: {msg}")

    def floats(self, node: Node, attr: str, n: int, default: Sequence[float], what: str) -> tuple:
        raw = node.attrib.get(attr)
        if raw is None:
            return tuple(float(v) for v in default)
        parts = raw.split()
        try:
            vals = tuple(xsd_double(v) for v in parts)
        except ValueError:
            raise self.err(node, f"{what}: {node.tag} {attr}={raw!r} is not {n} numbers") from None
        if len(vals) != n:
            raise self.err(node, f"{what}: {node.tag} {attr}={raw!r} is not {n} numbers")
        if not all(math.isfinite(v) for v in vals):
            raise self.err(node, f"{what}: {node.tag} {attr}={raw!r} is not finite")
        return vals

    def origin(self, parent: Node, what: str) -> tuple[tuple, tuple]:
        o = parent.find("origin")
        if o is None:
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        return self.floats(o, "xyz", 3, (0, 0, 0), what), self.floats(o, "rpy", 3, (0, 0, 0), what)

    def name_of(self, node: Node, kind: str) -> str:
        name = node.attrib.get("name")
        if name is None:
            raise self.err(node, f"a {kind} without a name")
        if len(name) > MAX_NAME_CHARS:
            raise self.err(node, f"a {kind} name of {len(name)} characters, more than {MAX_NAME_CHARS}")
        return name

    def links(self) -> dict[str, _Link]:
        out: dict[str, _Link] = {}
        for node in self.root.findall("link"):
            name = self.name_of(node, "link")
            if name in out:
                raise self.err(node, f"link {name!r}: duplicate name (first on line {out[name].line})")
            what = f"link {name!r}"
            mass, com, inertia = 0.0, np.zeros(3), np.zeros((3, 3))
            inertial = node.find("inertial")
            if inertial is not None:
                xyz, rpy = self.origin(inertial, what)
                m = inertial.find("mass")
                if m is not None:
                    (mass,) = self.floats(m, "value", 1, (0.0,), what)
                if mass < 0:
                    raise self.err(m, f"{what}: negative mass {mass!r}")
                i = inertial.find("inertia")
                if i is not None:
                    v = {k: self.floats(i, k, 1, (0.0,), what)[0] for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
                    inertia = np.array(
                        [[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]]
                    )
                R = rpy_matrix(rpy)
                inertia = R @ inertia @ R.T
                com = np.array(xyz)
            out[name] = _Link(name, node.line, float(mass), com, inertia)
        return out

    def joints(self, links: dict[str, _Link]) -> dict[str, _Joint]:
        out: dict[str, _Joint] = {}
        for node in self.root.findall("joint"):
            name = self.name_of(node, "joint")
            what = f"joint {name!r}"
            if name in out:
                raise self.err(node, f"{what}: duplicate name (first on line {out[name].line})")
            jtype = node.attrib.get("type")
            if jtype in REFUSED:
                raise self.err(node, f"{what}: type {jtype!r} is not supported (a fixed-base tree of revolute, "
                               "continuous, prismatic and fixed joints only)")
            if jtype not in MOVABLE + ("fixed",):
                raise self.err(node, f"{what}: unknown joint type {jtype!r}")
            ends = {}
            for end in ("parent", "child"):
                e = node.find(end)
                if e is None or "link" not in e.attrib:
                    raise self.err(node, f"{what}: no <{end} link=...>")
                if e.attrib["link"] not in links:
                    raise self.err(e, f"{what}: {end} link {e.attrib['link']!r} is not described")
                ends[end] = e.attrib["link"]
            xyz, rpy = self.origin(node, what)
            origin = Frame(rpy_matrix(rpy), np.array(xyz))
            axis = np.array([1.0, 0.0, 0.0])
            a = node.find("axis")
            if a is not None:
                axis = np.array(self.floats(a, "xyz", 3, (1, 0, 0), what))
            lower = upper = None
            damping = 0.0
            mimic = None
            if jtype in MOVABLE:
                # scaled first: a direction written with huge numbers (1e300 1e300 0) has no finite norm
                big = float(np.max(np.abs(axis)))
                if not big > 0:
                    raise self.err(a if a is not None else node, f"{what}: zero axis")
                axis = axis / big
                axis = axis / float(np.linalg.norm(axis))
                lim = node.find("limit")
                if lim is not None and jtype != "continuous":
                    (lower,) = self.floats(lim, "lower", 1, (0.0,), what)
                    (upper,) = self.floats(lim, "upper", 1, (0.0,), what)
                    if not lower < upper:
                        lower = upper = None  # urdfdom's default 0, 0: no usable range
                dyn = node.find("dynamics")
                if dyn is not None:
                    (damping,) = self.floats(dyn, "damping", 1, (0.0,), what)
                    if damping < 0:
                        raise self.err(dyn, f"{what}: negative damping {damping!r}")
                mm = node.find("mimic")
                if mm is not None:
                    if "joint" not in mm.attrib:
                        raise self.err(mm, f"{what}: <mimic> without joint=")
                    (mult,) = self.floats(mm, "multiplier", 1, (1.0,), what)
                    (off,) = self.floats(mm, "offset", 1, (0.0,), what)
                    mimic = (mm.attrib["joint"], mult, off, mm.line)
            out[name] = _Joint(name, node.line, jtype, ends["parent"], ends["child"], origin, xyz, rpy,
                               axis, lower, upper, damping, mimic)
        return out


def _pinocchio_order(root: str, joints: dict[str, _Joint]) -> list[str]:
    """Every joint (fixed ones too), depth-first from the root, children in joint-name order."""
    by_parent: dict[str, list[_Joint]] = {}
    for j in joints.values():
        by_parent.setdefault(j.parent, []).append(j)
    order = []
    # an explicit stack (deep chains would exceed Python's recursion limit)
    todo = [iter(sorted(by_parent.get(root, []), key=lambda j: j.name))]
    while todo:
        j = next(todo[-1], None)
        if j is None:
            todo.pop()
            continue
        order.append(j.name)
        todo.append(iter(sorted(by_parent.get(j.child, []), key=lambda k: k.name)))
    return order


def _body_order(root: str, movable: list[str], joints: dict[str, _Joint], body: dict[str, str],
                J: dict[str, str]) -> list[str]:
    """The movable joints in Pinocchio's order on the fused tree (the exported URDF): depth-first
    from the root body, the joints hanging from a body (from any link fused into it) in the order
    of their exported names."""
    by_body: dict[str, list[str]] = {}
    for jn in movable:
        by_body.setdefault(body[joints[jn].parent], []).append(jn)
    order = []
    todo = [iter(sorted(by_body.get(root, []), key=lambda jn: J[jn]))]
    while todo:
        jn = next(todo[-1], None)
        if jn is None:
            todo.pop()
            continue
        order.append(jn)
        todo.append(iter(sorted(by_body.get(joints[jn].child, []), key=lambda k: J[k])))
    return order


def _reroot(root: str, new_root: str, joints: dict[str, _Joint], parent_joint: dict[str, _Joint]):
    """The tree hung from ``new_root``: every joint on the path from ``root`` to ``new_root``
    reversed. Returns (joints, path, shift): the new joint table, the reversed joints (from the new
    root up to the old one) and, for each link that became the child of a reversed movable joint,
    its original frame in its new link frame.

    A reversed joint j (parent P, child C, origin O; C's frame = P's frame * O * motion(q)) gets
    parent C and child P. URDF puts the child's frame at the joint frame, on the joint's axis, so
    P's new link frame is the joint frame at C's original frame moved by the motion, and P's
    original frame sits at O^-1 in it (``shift[P]``): P's inertial, P's other joints and P's
    point are re-expressed through it by the fusion code, as for a fused link. The axis is
    negated, so the coordinate keeps its value and sign (motion(-a, q) = motion(a, -q) = the
    inverse motion): limits, damping and mimic couplings stay as written. A reversed fixed joint
    gets the origin O^-1 (no motion: the child keeps its own frame)."""
    path = []
    link = new_root
    while link != root:
        path.append(parent_joint[link])
        link = parent_joint[link].parent
    out = dict(joints)
    shift: dict[str, Frame] = {}
    for j in path:
        if j.type == "fixed":
            inv = j.origin.inverse()
            out[j.name] = replace(j, parent=j.child, child=j.parent, origin=inv, xyz=tuple(inv.p),
                                  rpy=matrix_to_rpy(inv.R))
        else:
            out[j.name] = replace(j, parent=j.child, child=j.parent, origin=Frame.identity(),
                                  xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), axis=-j.axis)
            shift[j.parent] = j.origin.inverse()
    return out, [j.name for j in path], shift


def _fuse(parts: list[tuple[float, np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, COM, inertia about the COM) of rigidly joined parts, each given in the body frame."""
    mass = sum(m for m, _, _ in parts)
    if mass > 0:
        com = sum(m * c for m, c, _ in parts) / mass
    else:
        com = np.zeros(3)
    inertia = np.zeros((3, 3))
    for m, c, I in parts:
        d = c - com
        inertia = inertia + I + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return float(mass), com, inertia


def read_urdf(
    path: str | os.PathLike | None = None,
    *,
    text: str | bytes | None = None,
    name: Optional[str] = None,
    points: Sequence[tuple[str, str, Sequence[float]]] = (),
    mimic: str = "coupled",
    armature: float = 0.0,
    root: Optional[str] = None,
) -> Robot:
    """The ``Robot`` of a URDF file (or of ``text``).

    ``name``: the model's name (default: the URDF robot's, made a C identifier); ``points``: extra
    named points (name, link, offset in that link's frame [m]) besides the default ones (every
    link's origin, named after the link); ``mimic``: coupled | independent | refuse; ``armature``
    [kg m^2 or kg]: added to M's diagonal (opt-in regularisation of a singular M); ``root``: the
    link (its URDF name) welded to the world, the joints on the path from the URDF's root to it
    reversed (default: the URDF's root; ``notes["urdf"]["root"]`` states the mapping of q).
    Raises UrdfError naming the element (and its line) for what it cannot read."""
    rerooted = root  # ``root`` is the root link of the tree below
    if mimic not in MIMIC_MODES:
        raise UrdfError(f"mimic: expected one of {MIMIC_MODES}, got {mimic!r}")
    if rerooted is not None and not isinstance(rerooted, str):
        raise UrdfError(f"root: expected a link name, got {rerooted!r}")
    if not (isinstance(armature, (int, float)) and math.isfinite(armature) and armature >= 0):
        raise UrdfError(f"armature: expected a finite number >= 0, got {armature!r}")
    if text is None:
        if path is None:
            raise UrdfError("read_urdf: give a path or text")
        text = read_file(path)
        source = str(path)
    else:
        source = "<urdf>" if path is None else str(path)
    raw = text.encode() if isinstance(text, str) else text
    if len(raw) > MAX_URDF_BYTES:
        raise UrdfError(f"{source}: {len(raw)} bytes, more than the {MAX_URDF_BYTES} a URDF may have")
    rd = _Reader(raw, source)
    if rd.root.tag != "robot":
        raise rd.err(rd.root, f"the root element is <{rd.root.tag}>, not <robot>")
    links = rd.links()
    if not links:
        raise rd.err(rd.root, "no <link> in the robot")
    joints = rd.joints(links)

    # the tree: one parent per link, one root, no cycle
    parent_joint: dict[str, _Joint] = {}
    for j in joints.values():
        if j.child in parent_joint:
            raise rd.err(j.line, f"joint {j.name!r}: link {j.child!r} is already the child of joint "
                         f"{parent_joint[j.child].name!r}")
        parent_joint[j.child] = j
    roots = [n for n in links if n not in parent_joint]
    if not roots:
        j = min(joints.values(), key=lambda j: j.line)
        raise rd.err(j.line, f"joint {j.name!r}: the joints form a cycle (no root link)")
    if len(roots) > 1:
        raise rd.err(links[roots[1]].line, f"links {roots[:2]} are both roots (no joint has them as child)")
    root = roots[0]
    order = _pinocchio_order(root, joints)
    if len(order) != len(joints):
        stray = min((j for j in joints.values() if j.name not in set(order)), key=lambda j: j.line)
        raise rd.err(stray.line, f"joint {stray.name!r}: part of a cycle, not reachable from the root link {root!r}")
    # re-rooting: the same rules on the tree hung from the new root (the joint order too)
    urdf_root, urdf_order, reversed_joints, shift = root, order, [], {}
    if rerooted is not None and rerooted != root:
        if rerooted not in links:
            raise UrdfError(f"{source}: root: link {rerooted!r} is not a link of the file")
        joints, reversed_joints, shift = _reroot(root, rerooted, joints, parent_joint)
        root = rerooted
        order = _pinocchio_order(root, joints)

    # bodies: each link's body (the child link of its nearest movable joint, or the root = world)
    # and its frame in that body
    body: dict[str, str] = {root: root}
    in_body: dict[str, Frame] = {root: Frame.identity()}
    for jn in order:
        j = joints[jn]
        if j.type == "fixed":
            body[j.child] = body[j.parent]
            in_body[j.child] = in_body[j.parent] * j.origin
        else:  # a link below a reversed joint keeps its own frame at shift[link] in its body's
            body[j.child] = j.child
            in_body[j.child] = shift.get(j.child, Frame.identity())

    # mimic joints
    movable = [jn for jn in order if joints[jn].type != "fixed"]
    couplings: dict[str, tuple[str, float, float]] = {}
    for jn in movable:
        j = joints[jn]
        if j.mimic is None or mimic == "independent":
            continue
        if mimic == "refuse":
            raise rd.err(j.mimic[3], f"joint {jn!r}: a mimic joint (refused: --mimic refuse)")
        src = j.mimic[0]
        if src not in joints:
            raise rd.err(j.mimic[3], f"joint {jn!r}: mimics {src!r}, which is not a joint of the file")
        if joints[src].type == "fixed":
            raise rd.err(j.mimic[3], f"joint {jn!r}: mimics {src!r}, a fixed joint")
        couplings[jn] = (src, j.mimic[1], j.mimic[2])
    resolved: dict[str, tuple[str, float, float]] = {}
    for jn in couplings:
        src, mult, off = couplings[jn]
        seen = {jn}
        while src in couplings:  # a mimic of a mimic: compose the affine maps
            if src in seen:
                raise rd.err(joints[jn].line, f"joint {jn!r}: mimic joints that follow each other in a cycle")
            seen.add(src)
            s2, m2, o2 = couplings[src]
            src, mult, off = s2, mult * m2, mult * o2 + off
        resolved[jn] = (src, mult, off)

    # names
    link_ns = Namespace(reserved=("world",))
    joint_ns = Namespace()
    for ln in links:
        link_ns.add(ln)
    for jn in joints:
        joint_ns.add(jn)
    robot_name = rd.root.attrib.get("name", "robot")
    if len(robot_name) > MAX_NAME_CHARS:
        raise rd.err(rd.root, f"a robot name of {len(robot_name)} characters, more than {MAX_NAME_CHARS}")
    model_name = model_identifier(robot_name) if name is None else name
    if name is not None and (not isinstance(name, str) or len(name) > MAX_NAME_CHARS):
        raise UrdfError(f"name: expected a name of at most {MAX_NAME_CHARS} characters")
    if not IDENTIFIER.fullmatch(model_name):
        raise UrdfError(f"name: {model_name!r} is not a letter followed by letters, digits and single "
                        "underscores (none at the end)")
    why = reserved_model_name(model_name)
    if why:
        raise UrdfError(f"name: {model_name!r} is reserved ({why}); choose another with --name")
    L, J = link_ns.map, joint_ns.map
    if reversed_joints:
        # a re-rooted model has no original file to agree with: its q order is the one Pinocchio
        # gives on its own exported URDF, where the fixed joints are fused away
        movable = _body_order(root, movable, joints, body, J)

    # mass properties of the moving bodies
    parts: dict[str, list] = {}
    for ln, lk in links.items():
        f = in_body[ln]
        parts.setdefault(body[ln], []).append((lk.mass, f.R @ lk.com + f.p, f.R @ lk.inertia @ f.R.T))
    out_links, out_joints = {}, []
    for jn in movable:
        j = joints[jn]
        b = j.child
        mass, com, inertia = _fuse(parts[b])
        members = sorted(L[ln] for ln in links if body[ln] == b)
        lk = RawLink(L[b], mass, tuple(com), tuple(map(tuple, inertia)))
        for doubt in lk.doubts():
            warnings.warn(UrdfWarning(f"{source}: body {L[b]} (links {', '.join(members)}): {doubt}"), stacklevel=2)
        out_links[b] = lk
        pb = body[j.parent]
        f = in_body[j.parent]
        if f.is_identity():
            xyz, rpy = j.xyz, j.rpy
        else:  # the parent link is fused: the joint frame in the parent body's frame
            g = f * j.origin
            xyz, rpy = tuple(g.p), matrix_to_rpy(g.R)
            if not np.allclose(rpy_matrix(rpy), g.R, rtol=0, atol=1e-12):
                raise AssertionError(f"internal: rpy of joint {jn} does not round-trip")
        out_joints.append(
            Joint(
                name=J[jn],
                parent=None if pb == root else L[pb],
                child=L[b],
                type="prismatic" if j.type == "prismatic" else "revolute",
                axis=tuple(j.axis),
                xyz=xyz,
                rpy=rpy,
                damping=j.damping,
                lower=j.lower,
                upper=j.upper,
            )
        )

    # points: every link's origin in its body (the world-fixed ones are listed, not points),
    # then the user's
    out_points = []
    world_frames = {}
    for ln in links:
        f = in_body[ln]
        if body[ln] == root:
            world_frames[L[ln]] = {"xyz": list(f.p), "R": f.R.tolist()}
            continue
        out_points.append(Point(L[ln], L[body[ln]], tuple(f.p)))
    for pname, plink, offset in points:
        if plink not in links:
            raise UrdfError(f"point {pname!r}: link {plink!r} is not in the URDF")
        if body[plink] == root:
            raise UrdfError(f"point {pname!r}: link {plink!r} is fixed to the world (its Jacobian is zero)")
        if len(pname) > MAX_NAME_CHARS:
            raise UrdfError(f"point: a name of {len(pname)} characters, more than {MAX_NAME_CHARS}")
        if not IDENTIFIER.fullmatch(pname):
            raise UrdfError(f"point {pname!r}: not a letter followed by letters, digits and single "
                            "underscores (none at the end)")
        if pname in link_ns.taken:
            raise UrdfError(f"point {pname!r}: the name is taken by a link's point")
        link_ns.taken.add(pname)
        f = in_body[plink]
        out_points.append(Point(pname, L[body[plink]], tuple(f.R @ np.asarray(offset, dtype=float) + f.p)))

    notes = {
        "urdf": {
            "file": os.path.basename(source),
            "sha256": hashlib.sha256(raw).hexdigest(),
            "robot": robot_name,
            "root_link": root,
            "mimic_mode": mimic,
            "joint_order": "pinocchio: depth-first, children of a link in joint-name order",
            "names": {"links": dict(L), "joints": dict(J)},
            "joint_types": {J[jn]: joints[jn].type for jn in movable},
            "bodies": {L[ln]: L[body[ln]] for ln in links if body[ln] != root},
            "world_frames": world_frames,
            # each link fused into another body (a fixed joint's child): its frame in that body's
            # frame, position [m] and rotation, as the URDF places it (its point is the origin)
            "fused_frames": {L[ln]: {"xyz": list(in_body[ln].p), "R": in_body[ln].R.tolist()}
                             for ln in links if body[ln] != root and body[ln] != ln},
        }
    }
    if reversed_joints:
        coords = [jn for jn in movable if jn not in resolved]
        orig_coords = [jn for jn in urdf_order if joints[jn].type != "fixed" and jn not in resolved]
        notes["urdf"]["root"] = {
            "link": root,
            "urdf_root": urdf_root,
            "reversed_joints": reversed_joints,
            # q[i] = sign * q_urdf[index], q_urdf the coordinates of the model without --root
            "q_map": [{"joint": J[jn], "index": orig_coords.index(jn), "sign": 1} for jn in coords],
            # each moving link's own (original) frame in its body's frame
            "link_frames": {L[ln]: {"xyz": list(in_body[ln].p), "R": in_body[ln].R.tolist()}
                            for ln in links if body[ln] != root},
        }
    mimics = tuple(Mimic(J[jn], J[s], m, o) for jn, (s, m, o) in resolved.items())
    try:
        robot = Robot(
            name=model_name,
            joints=tuple(out_joints),
            links=tuple(out_links[joints[jn].child] for jn in movable),
            points=tuple(out_points),
            notes=notes,
            mimic=mimics,
            armature=float(armature),
        )
    except ValueError as exc:
        # the description's refusal names a joint or a link by its C name: the line of its element
        hit = re.match(r"(joint|link) (\w+):", str(exc))
        lines = {}
        if hit:
            lines = ({J[n]: j.line for n, j in joints.items()} if hit[1] == "joint"
                     else {L[n]: lk.line for n, lk in links.items()})
        at = f"{source}:{lines[hit[2]]}" if hit and hit[2] in lines else source
        raise UrdfError(f"{at}: {exc}") from None
    if robot.nv == 0:
        raise UrdfError(f"{source}: no movable joint (nothing to generate)")
    return robot
