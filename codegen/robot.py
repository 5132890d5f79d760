"""A small robot description: a kinematic tree of joints, links and named points.

Conventions (the same as URDF, so a description exports to URDF one to one):
- every joint moves one child link relative to its parent link (``None`` = the fixed world);
- the joint frame is the parent frame composed with ``origin`` (translation ``xyz``, then
  rotation ``rpy`` = Rz(yaw) Ry(pitch) Rx(roll)); the child frame is the joint frame moved by
  the joint: a rotation of ``q`` about ``axis`` (revolute) or a translation of ``q`` along it
  (prismatic);
- link inertial data are in the link frame: mass [kg], centre of mass [m], and the rotational
  inertia about the centre of mass [kg m^2] (3 x 3, symmetric);
- joints are listed in the order of the generalized coordinates q, and every joint's parent link
  is the world or the child of an earlier joint (a topological order).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields  # noqa: F401 (asdict: the oracle of _plain)
from typing import Optional, Sequence

import numpy as np

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


def _vec3(x) -> Vec3:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"expected 3 finite numbers, got {x!r}")
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True)
class Link:
    name: str
    mass: float
    com: Vec3 = (0.0, 0.0, 0.0)
    inertia: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def __post_init__(self):
        object.__setattr__(self, "com", _vec3(self.com))
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError(f"link {self.name}: inertia must be a finite 3 x 3 matrix")
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-15):
            raise ValueError(f"link {self.name}: inertia must be symmetric")
        if not (self.mass >= 0 and np.isfinite(self.mass)):
            raise ValueError(f"link {self.name}: mass must be finite and >= 0")
        eig = np.linalg.eigvalsh(inertia)
        if eig[0] < -1e-15:
            raise ValueError(f"link {self.name}: inertia must be positive semidefinite")
        # principal moments of a real body satisfy the triangle inequality
        if eig[2] > eig[0] + eig[1] + 1e-12:
            raise ValueError(f"link {self.name}: inertia violates the triangle inequality")
        object.__setattr__(self, "inertia", tuple(tuple(float(v) for v in row) for row in inertia))


class RawLink(Link):
    """A link read from a URDF: the inertia is taken as written wherever Pinocchio takes it.

    Finite, symmetric (relative to the inertia's scale) and mass >= 0 are still required; a
    non-positive-semidefinite inertia or one breaking the triangle inequality is accepted, with
    a warning naming the link (codegen/urdf_read.py), because Pinocchio computes with it too.
    The built-in models keep Link's strict checks."""

    def __post_init__(self):
        object.__setattr__(self, "com", _vec3(self.com))
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError(f"link {self.name}: inertia must be a finite 3 x 3 matrix")
        scale = max(float(np.max(np.abs(inertia))), 1e-300)
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * scale):
            raise ValueError(f"link {self.name}: inertia must be symmetric")
        if not (self.mass >= 0 and np.isfinite(self.mass)):
            raise ValueError(f"link {self.name}: mass must be finite and >= 0")
        inertia = (inertia + inertia.T) / 2
        object.__setattr__(self, "inertia", tuple(tuple(float(v) for v in row) for row in inertia))

    def doubts(self) -> list[str]:
        """What is physically doubtful about this link's inertia (tolerances relative to its scale)."""
        inertia = np.asarray(self.inertia)
        eig = np.linalg.eigvalsh(inertia)
        tol = 1e-9 * max(float(eig[-1]), 0.0)
        out = []
        if eig[0] < -tol:
            out.append(f"inertia not positive semidefinite (smallest principal moment {eig[0]:.3g})")
        elif eig[2] > eig[0] + eig[1] + tol:
            out.append(f"principal moments {eig[0]:.3g}, {eig[1]:.3g}, {eig[2]:.3g} break the triangle inequality")
        return out


@dataclass(frozen=True)
class Mimic:
    """Joint ``joint`` is not a coordinate: it moves as ``multiplier * q[source] + offset``
    (URDF's ``<mimic>``; ``source`` is a coordinate, never another mimic joint)."""

    joint: str
    source: str
    multiplier: float = 1.0
    offset: float = 0.0

    def __post_init__(self):
        for f in ("multiplier", "offset"):
            v = getattr(self, f)
            if not np.isfinite(v):
                raise ValueError(f"mimic joint {self.joint}: {f} must be finite")
            object.__setattr__(self, f, float(v))


@dataclass(frozen=True)
class Joint:
    name: str
    parent: Optional[str]
    child: str
    type: str = "revolute"
    axis: Vec3 = (0.0, 0.0, 1.0)
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    damping: float = 0.0
    # the joint's range [rad or m]: a hard stop where the simulator honours limits (runtime/walker.c);
    # None = unlimited on that side
    lower: Optional[float] = None
    upper: Optional[float] = None

    def __post_init__(self):
        if self.type not in ("revolute", "prismatic"):
            raise ValueError(f"joint {self.name}: type must be revolute or prismatic")
        for side in ("lower", "upper"):
            v = getattr(self, side)
            if v is not None:
                if not np.isfinite(v):
                    raise ValueError(f"joint {self.name}: {side} limit must be finite or None")
                object.__setattr__(self, side, float(v))
        if self.lower is not None and self.upper is not None and not self.lower < self.upper:
            raise ValueError(f"joint {self.name}: lower limit must be below the upper one")
        axis = np.asarray(_vec3(self.axis))
        norm = np.linalg.norm(axis)
        if not abs(norm - 1.0) < 1e-12:
            raise ValueError(f"joint {self.name}: axis must be a unit vector")
        object.__setattr__(self, "axis", _vec3(axis))
        object.__setattr__(self, "xyz", _vec3(self.xyz))
        object.__setattr__(self, "rpy", _vec3(self.rpy))
        if not (self.damping >= 0 and np.isfinite(self.damping)):
            raise ValueError(f"joint {self.name}: damping must be finite and >= 0")


@dataclass(frozen=True)
class Point:
    """A named point fixed in a link (offset in the link frame) [m]."""

    name: str
    link: str
    offset: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "offset", _vec3(self.offset))


@dataclass(frozen=True)
class Robot:
    name: str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    points: tuple[Point, ...] = ()
    gravity: Vec3 = (0.0, 0.0, -9.81)
    notes: dict = field(default_factory=dict)
    # joints that follow another joint (URDF <mimic>): in the tree, not coordinates
    mimic: tuple[Mimic, ...] = ()
    # rotor inertia added to every diagonal entry of M [kg m^2, or kg for a prismatic coordinate]
    armature: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "mimic", tuple(self.mimic))
        if not (np.isfinite(self.armature) and self.armature >= 0):
            raise ValueError("armature must be finite and >= 0")
        object.__setattr__(self, "armature", float(self.armature))
        object.__setattr__(self, "links", tuple(self.links))
        object.__setattr__(self, "points", tuple(self.points))
        object.__setattr__(self, "gravity", _vec3(self.gravity))
        names = [link.name for link in self.links]
        if len(set(names)) != len(names):
            raise ValueError("link names must be unique")
        if len({j.name for j in self.joints}) != len(self.joints):
            raise ValueError("joint names must be unique")
        if len({p.name for p in self.points}) != len(self.points):
            raise ValueError("point names must be unique")
        seen: set[str] = set()
        children = set()
        for j in self.joints:
            if j.parent is not None and j.parent not in seen:
                raise ValueError(f"joint {j.name}: parent {j.parent} is not the child of an earlier joint")
            if j.child not in names:
                raise ValueError(f"joint {j.name}: child link {j.child} is not described")
            if j.child in children:
                raise ValueError(f"link {j.child} is the child of two joints")
            children.add(j.child)
            seen.add(j.child)
        if set(names) != children:
            raise ValueError(f"links without a joint: {sorted(set(names) - children)}")
        for p in self.points:
            if p.link not in names:
                raise ValueError(f"point {p.name}: link {p.link} is not described")
        joint_names = {j.name for j in self.joints}
        mimics = {mm.joint for mm in self.mimic}
        if len(mimics) != len(self.mimic):
            raise ValueError("a joint mimics two joints")
        for mm in self.mimic:
            if mm.joint not in joint_names or mm.source not in joint_names:
                raise ValueError(f"mimic joint {mm.joint}: joint or source {mm.source} is not described")
            if mm.source in mimics:
                raise ValueError(f"mimic joint {mm.joint}: its source {mm.source} is a mimic joint too")

    # -- queries ---------------------------------------------------------------------------------
    @property
    def coordinates(self) -> tuple[Joint, ...]:
        """The joints that are generalized coordinates (every joint but the mimic ones), in order."""
        if not self.mimic:
            return self.joints
        mimics = {mm.joint for mm in self.mimic}
        return tuple(j for j in self.joints if j.name not in mimics)

    @property
    def nv(self) -> int:
        return len(self.coordinates)

    def tree(self) -> "Robot":
        """The same kinematic tree with every joint a coordinate (mimic couplings dropped)."""
        return Robot(self.name, self.joints, self.links, self.points, self.gravity, self.notes)

    def coupling(self) -> tuple[np.ndarray, np.ndarray]:
        """(T, c): the tree's joint values are T q + c for the coordinates q; T is
        (len(joints) x nv), c (len(joints))."""
        ci = {j.name: i for i, j in enumerate(self.coordinates)}
        mm = {m.joint: m for m in self.mimic}
        T = np.zeros((len(self.joints), self.nv))
        c = np.zeros(len(self.joints))
        for r, j in enumerate(self.joints):
            if j.name in mm:
                T[r, ci[mm[j.name].source]] = mm[j.name].multiplier
                c[r] = mm[j.name].offset
            else:
                T[r, ci[j.name]] = 1.0
        return T, c

    def massless_coordinates(self) -> list[str]:
        """Coordinates whose moving bodies (the subtrees of the joint and of its mimic joints) have
        zero mass and zero inertia: their column of M is zero, M is singular."""
        tree = self.tree()
        moved: dict[str, set[int]] = {j.name: {i} for i, j in enumerate(self.joints)}
        for mm in self.mimic:
            moved[mm.source] |= moved.pop(mm.joint)
        # a joint's subtree "has inertia" if its child link or any link below it does
        loaded = [link.mass > 0 or bool(np.any(np.asarray(link.inertia))) for link in tree.links_by_joint]
        for i in reversed(range(len(self.joints))):  # children come after their parents
            par = tree.parent_index(i)
            if par >= 0 and loaded[i]:
                loaded[par] = True
        return [j.name for j in self.coordinates if not any(loaded[i] for i in moved[j.name])]

    def singular_mass_matrix(self) -> Optional[dict]:
        """None when M is positive definite; else why it is singular: {"coordinates": those that
        move no mass and no inertia, "bodies": the moving bodies without inertia}. An armature
        (added to M's diagonal) makes M definite again, so a robot with one is never singular."""
        if self.armature:
            return None
        dead = self.massless_coordinates()
        if not dead:
            return None
        bodies = [link.name for link in self.tree().links_by_joint
                  if link.mass == 0 and not np.any(np.asarray(link.inertia))]
        return {"coordinates": dead, "bodies": bodies}

    def link(self, name: str) -> Link:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(name)

    def point(self, name: str) -> Point:
        for p in self.points:
            if p.name == name:
                return p
        raise KeyError(f"no point {name!r}; points are {[p.name for p in self.points]}")

    def joint_of(self, link: str) -> int:
        """Index of the joint whose child is ``link``."""
        for i, j in enumerate(self.joints):
            if j.child == link:
                return i
        raise KeyError(link)

    def parent_index(self, i: int) -> int:
        """Index of joint i's parent joint, or -1 when its parent is the world."""
        parent = self.joints[i].parent
        return -1 if parent is None else self.joint_of(parent)

    def path(self, link: str) -> list[int]:
        """Indices of the joints from the root to ``link`` (root first)."""
        out = []
        i = self.joint_of(link)
        while i >= 0:
            out.append(i)
            i = self.parent_index(i)
        return out[::-1]

    @property
    def links_by_joint(self) -> list[Link]:
        """The links in coordinate order: entry i is joint i's child."""
        return [self.link(j.child) for j in self.joints]

    @property
    def damping(self) -> np.ndarray:
        """D's diagonal (nv); a mimic joint's damping d adds multiplier^2 d to its source's
        (T' diag(d) T stays diagonal: each mimic joint follows one coordinate)."""
        if not self.mimic:
            return np.array([j.damping for j in self.joints])
        T, _ = self.coupling()
        return (T * T).T @ np.array([j.damping for j in self.joints])

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits (nv), -inf where a joint has none."""
        return np.array([-np.inf if j.lower is None else j.lower for j in self.coordinates])

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits (nv), +inf where a joint has none."""
        return np.array([np.inf if j.upper is None else j.upper for j in self.coordinates])

    @property
    def total_mass(self) -> float:
        return float(sum(link.mass for link in self.links))

    def to_dict(self) -> dict:
        d = _plain(self)
        # fields added for URDF robots appear only when used: the built-in models' digests stay
        for key in ("mimic", "armature"):
            if not d[key]:
                del d[key]
        return d

    def manifest(self) -> dict:
        """The description's part of a model folder's manifest.json (codegen/emit.py adds the
        kernels): names, joints, points, limits, notes, and the keys of URDF robots only where
        they apply, so the built-in models' manifests stay as they are."""
        out = {
            "model": self.name,
            "nv": self.nv,
            "description_sha256": self.digest(),
            "gravity": list(self.gravity),
            "total_mass": self.total_mass,
            "joints": [
                {"name": j.name, "type": j.type, "parent": j.parent, "child": j.child, "damping": float(d)}
                for j, d in zip(self.coordinates, self.damping)
            ],
            "points": [{"name": p.name, "link": p.link, "offset": list(p.offset)} for p in self.points],
            "limits": {j.name: [j.lower, j.upper] for j in self.coordinates
                       if j.lower is not None or j.upper is not None},
            "notes": self.notes,
        }
        if self.mimic:
            out["mimic"] = [{"joint": mm.joint, "source": mm.source, "multiplier": mm.multiplier,
                             "offset": mm.offset} for mm in self.mimic]
            out["tree_joints"] = [{"name": j.name, "type": j.type, "parent": j.parent, "child": j.child}
                                  for j in self.joints]
        if self.armature:
            out["armature"] = self.armature
        singular = self.singular_mass_matrix()
        if singular:  # M, h, g and the dynamic measures of this model are refused (bindings.core.model)
            out["singular_mass_matrix"] = singular
        return out

    def digest(self) -> str:
        """SHA-256 of the description (its every number, printed to round-trip); computed once per
        Robot (it is frozen), as the manifest and the model table both ask for it."""
        cached = self.__dict__.get("_digest")
        if cached is None:
            text = json.dumps(self.to_dict(), sort_keys=True, default=repr)
            cached = hashlib.sha256(text.encode()).hexdigest()
            object.__setattr__(self, "_digest", cached)
        return cached


_FIELDS: dict = {}
_SCALARS = (float, int, str, bool, type(None))


def _plain(obj):
    """dataclasses.asdict's values without its copies: dataclasses as dicts of their fields, tuples
    and lists as lists, dicts as dicts, anything else as it is (the same JSON, a few times faster:
    a robot of a hundred links is read in tens of milliseconds, and its digest is part of that)."""
    tp = type(obj)
    if tp in _SCALARS:
        return obj
    if tp is list or tp is tuple:
        return [_plain(v) for v in obj]
    if tp is dict:
        return {k: _plain(v) for k, v in obj.items()}
    names = _FIELDS.get(tp)
    if names is None and hasattr(tp, "__dataclass_fields__"):
        names = _FIELDS[tp] = tuple(f.name for f in fields(obj))
    if names is not None:
        return {n: _plain(getattr(obj, n)) for n in names}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    return obj


_RPY: dict = {}


def rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    key = tuple(float(v) for v in rpy)
    R = _RPY.get(key)
    if R is None:  # a URDF repeats a few placements many times
        R = _RPY[key] = _rpy_matrix(*key)
        if len(_RPY) > 4096:
            _RPY.clear()
    return R.copy()


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    out = rz @ ry @ rx
    # exact zeros and ones keep the traced expressions sparse
    out[np.abs(out) < 1e-15] = 0.0
    out[np.abs(out - 1.0) < 1e-15] = 1.0
    out[np.abs(out + 1.0) < 1e-15] = -1.0
    return out


def rod_inertia(mass: float, length: float, axis: int = 0) -> Mat3:
    """Inertia of a uniform slender rod about its centre, lying along ``axis`` (0 = x)."""
    i = mass * length**2 / 12.0
    d = [i, i, i]
    d[axis] = 0.0
    return tuple(tuple(d[r] if r == c else 0.0 for c in range(3)) for r in range(3))


def box_inertia(mass: float, size: Sequence[float]) -> Mat3:
    """Inertia of a uniform box of edge lengths ``size`` (x, y, z) about its centre."""
    a, b, c = (float(s) for s in size)
    d = [mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0, mass * (a * a + b * b) / 12.0]
    return tuple(tuple(d[r] if r == k else 0.0 for k in range(3)) for r in range(3))
