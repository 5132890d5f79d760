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
from dataclasses import asdict, dataclass, field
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

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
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

    # -- queries ---------------------------------------------------------------------------------
    @property
    def nv(self) -> int:
        return len(self.joints)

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
        return np.array([j.damping for j in self.joints])

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits (nv), -inf where a joint has none."""
        return np.array([-np.inf if j.lower is None else j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits (nv), +inf where a joint has none."""
        return np.array([np.inf if j.upper is None else j.upper for j in self.joints])

    @property
    def total_mass(self) -> float:
        return float(sum(link.mass for link in self.links))

    def to_dict(self) -> dict:
        return asdict(self)

    def digest(self) -> str:
        """SHA-256 of the description (its every number, printed to round-trip)."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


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
