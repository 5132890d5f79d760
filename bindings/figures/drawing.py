"""What every figure draws with: the humanoid's skeleton segments, the colour of a DRME by its rank,
and the scale and projection that draw an ellipsoid's exact shape at a visible size."""
from __future__ import annotations

import numpy as np

RANK_COLOR = {0: "0.5", 1: "tab:red", 2: "tab:orange", 3: "tab:blue"}

SEGMENTS = (
    ("toe_s", "ball_s"), ("ball_s", "heel_s"), ("heel_s", "ankle_s"), ("ankle_s", "ball_s"),
    ("ankle_s", "knee_s"), ("knee_s", "hip_s"), ("hip_s", "hip_f"),
    ("hip_f", "knee_f"), ("knee_f", "ankle_f"), ("ankle_f", "heel_f"), ("heel_f", "ball_f"),
    ("ball_f", "ankle_f"), ("ball_f", "toe_f"),
    ("pelvis", "lumbar"), ("lumbar", "thorax"), ("thorax", "neck"), ("neck", "head_top"),
    ("shoulder_s", "shoulder_f"), ("shoulder_s", "elbow_s"), ("elbow_s", "wrist_s"), ("wrist_s", "hand_tip_s"),
    ("shoulder_f", "elbow_f"), ("elbow_f", "wrist_f"), ("wrist_f", "hand_tip_f"),
)


DRAW_MAX = 0.12  # [m] drawn length of the largest semi-axis in a figure
DRAW_POWER = 1.0 / 3.0  # drawn size ~ s1^(1/3): the arms' DRMEs are ~100x the trunk's


def draw_scale(s1: float, s_max: float) -> float:
    """Factor applied to a DRME whose largest semi-axis is s1: its shape is exact, its drawn size
    DRAW_MAX (s1 / s_max)^DRAW_POWER, so small and large ellipsoids are both visible."""
    if s1 <= 0.0:
        return 0.0
    return DRAW_MAX * (s1 / s_max) ** DRAW_POWER / s1


def projected_ellipse(A: np.ndarray, i: int, j: int, scale: float, n: int = 72) -> np.ndarray:
    """Boundary of the projection of {A l : |l| <= 1} on world axes (i, j), scaled: (n, 2)."""
    Ap = A[[i, j]]
    G = Ap @ Ap.T
    lam, U = np.linalg.eigh(G)
    lam = np.clip(lam, 0.0, None)
    t = np.linspace(0.0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    return scale * (U @ (np.sqrt(lam)[:, None] * circle)).T
