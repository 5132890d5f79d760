"""The paper's planar 4-link manipulator (Section II-D, Figs. 5-7).

Four revolute joints about z, relative angles q1..q4, each link 0.3 m long along its frame's x
axis, 1.0 kg, with 2.0 N m s/rad of viscous friction in its joint. The arm moves in the vertical
x-y plane with gravity along -y (the paper's "vertical" is y; gravity does not enter the DRM).
Named points: ``tip1``..``tip4``, the distal end of each link (``tip4`` is the hand).

The paper does not say how a link's mass is distributed, so it is a parameter here:

- ``rod`` (default): a uniform slender rod, centre of mass at mid-link, I = m l^2 / 12 about it;
- ``paper``: the centre of mass at the distal joint with the rod's inertia m l^2 / 12 about it.
  This is the model that reproduces the paper's DRMM peak of link 2 at (q2, q4) = (118, 141) deg
  on a 1-degree grid (see README). Physically it is a rod of length l centred on the link's tip.

Any other distribution can be given as ``MassModel(com_fraction, inertia)``.
"""
from __future__ import annotations

from dataclasses import dataclass

from .robot import Joint, Link, Point, Robot

LENGTH = 0.3  # [m]
MASS = 1.0  # [kg]
DAMPING = 2.0  # [N m s/rad]
N_LINKS = 4


@dataclass(frozen=True)
class MassModel:
    """A link's mass distribution: COM at ``com_fraction`` of the link from its joint, and the
    rotational inertia about the COM (about z; the rod's axis is x) [kg m^2]."""

    com_fraction: float
    inertia: float


MASS_MODELS = {
    "rod": MassModel(0.5, MASS * LENGTH**2 / 12.0),
    "paper": MassModel(1.0, MASS * LENGTH**2 / 12.0),
}


def build(mass_model: str | MassModel = "rod", name: str | None = None) -> Robot:
    if isinstance(mass_model, str):
        if mass_model not in MASS_MODELS:
            raise ValueError(f"unknown mass model {mass_model!r}; choose from {sorted(MASS_MODELS)}")
        key, mm = mass_model, MASS_MODELS[mass_model]
    else:
        key, mm = "custom", mass_model
    if name is None:
        name = "manipulator" if key == "rod" else f"manipulator_{key}"
    links, joints, points = [], [], []
    for i in range(1, N_LINKS + 1):
        links.append(
            Link(
                name=f"link{i}",
                mass=MASS,
                com=(mm.com_fraction * LENGTH, 0.0, 0.0),
                # a body in the x-y plane spun about z: Iyy = Izz, Ixx = 0 (a line along x)
                inertia=((0.0, 0.0, 0.0), (0.0, mm.inertia, 0.0), (0.0, 0.0, mm.inertia)),
            )
        )
        joints.append(
            Joint(
                name=f"q{i}",
                parent=None if i == 1 else f"link{i - 1}",
                child=f"link{i}",
                type="revolute",
                axis=(0.0, 0.0, 1.0),
                xyz=(0.0 if i == 1 else LENGTH, 0.0, 0.0),
                damping=DAMPING,
            )
        )
        points.append(Point(f"tip{i}", f"link{i}", (LENGTH, 0.0, 0.0)))
    return Robot(
        name=name,
        joints=tuple(joints),
        links=tuple(links),
        points=tuple(points),
        gravity=(0.0, -9.81, 0.0),
        notes={"mass_model": key, "com_fraction": mm.com_fraction, "inertia": mm.inertia},
    )


def posture(q2: float, q4: float):
    """The paper's posture family: link 2's and link 4's tips on y = 0 [rad]."""
    return [-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4]
