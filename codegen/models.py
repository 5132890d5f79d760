"""Every model that ``make codegen`` writes, by name: a builder returning its ``Robot``."""
from __future__ import annotations

from . import humanoid_model, manipulator_model

MODELS = {
    "manipulator": lambda: manipulator_model.build("rod"),
    "manipulator_paper": lambda: manipulator_model.build("paper"),
    # the paper's humanoid (codegen/humanoid_model.py, docs/humanoid.md) on its right foot: toe
    # contact (18 DOF), foot flat (17 DOF), and extended: the supporting toe link free in x, y, z
    # and pitch (22 DOF), for the walker.
    # Left support is the mirror image, q_left = S q_right (humanoid_model.mirror_signs): its
    # description is humanoid_model.build("left", ...), not generated to halve the C to compile.
    "humanoid_r_toe": lambda: humanoid_model.build("right", "toe"),
    "humanoid_r_flat": lambda: humanoid_model.build("right", "flat"),
    "humanoid_r_ext": lambda: humanoid_model.build("right", "extended"),
    # ... and free: the supporting toe link free in all six coordinates, the soles' corners the
    # contacts (24 DOF), for the walker with side-to-side balance
    "humanoid_r_free": lambda: humanoid_model.build("right", "free"),
    # ... and free_roll: the free model plus an ankle roll joint on each leg (26 DOF), the least
    # addition the walker tried for side-to-side balance (docs/walker.md)
    "humanoid_r_froll": lambda: humanoid_model.build("right", "free_roll"),
}
