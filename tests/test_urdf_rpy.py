"""codegen.urdf_read.matrix_to_rpy against codegen.dynamics.rpy_matrix: the round trip holds to
rounding for every rotation, near gimbal lock (pitch -> +-pi/2) included, where the textbook
atan2 of the third row loses digits (Tiago's fused joint origins found that)."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen.dynamics import rpy_matrix
from codegen.urdf_read import matrix_to_rpy

angle = st.floats(-math.pi, math.pi, allow_nan=False)
# pitches at and near the lock, down to a distance of 1e-15 rad
near_lock = st.builds(lambda s, e: s * (math.pi / 2 - 10.0 ** -e), st.sampled_from([-1.0, 1.0]),
                      st.floats(4.0, 15.0))


def _rotation(r, p, y):
    # built without rpy_matrix's snapping of tiny entries, so the oracle is not the code under test
    cr, sr, cp, sp, cy, sy = map(np.float64, (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                                              math.cos(y), math.sin(y)))
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return Rz @ Ry @ Rx


@settings(max_examples=400, deadline=None)
@given(angle, st.one_of(st.floats(-math.pi / 2, math.pi / 2), near_lock), angle)
def test_round_trip(r, p, y):
    R = _rotation(r, p, y)
    back = rpy_matrix(matrix_to_rpy(R))
    assert np.max(np.abs(back - R)) <= 4e-15


def test_exact_lock():
    for s in (-1.0, 1.0):
        R = _rotation(0.3, s * math.pi / 2, -1.1)
        r, p, y = matrix_to_rpy(R)
        assert abs(p - s * math.pi / 2) < 1e-15
        assert np.max(np.abs(rpy_matrix((r, p, y)) - R)) <= 4e-15
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # Ry(pi/2) exactly
    assert np.array_equal(rpy_matrix(matrix_to_rpy(R)), R)
