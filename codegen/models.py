"""Every model that ``make codegen`` writes, by name: a builder returning its ``Robot``."""
from __future__ import annotations

from . import manipulator_model

MODELS = {
    "manipulator": lambda: manipulator_model.build("rod"),
    "manipulator_paper": lambda: manipulator_model.build("paper"),
}
