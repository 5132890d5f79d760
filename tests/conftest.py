"""Shared hypothesis strategies, fixtures and profiles for the test suite (every folder of tests/).

The tests are laid out like the sources (tests/core/ for bindings/core/, tests/codegen/ for
codegen/, ..., tests/project/ for what the repository promises as a whole), in folders without an
``__init__.py``, imported by pytest's ``--import-mode=importlib`` (pyproject.toml), so that two
test files may share a name. Their shared helpers are the package ``support`` and the Pinocchio
oracles ``oracles``, both under tests/, which this file puts on ``sys.path``: after importing the
checkout's own ``bindings`` and ``codegen``, so that a folder named like them (tests/codegen/)
never stands in for them, however pytest was started.

Profiles: ``ci`` (the default: no deadline, modest example counts, derandomized so a run is
reproducible) and ``dev`` (random, and every test's example count times ten through
``examples``). Choose one with ``HYPOTHESIS_PROFILE=dev``.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

settings.register_profile(
    "ci",
    deadline=None,
    max_examples=30,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, max_examples=300, suppress_health_check=[HealthCheck.too_slow])
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)
EXAMPLE_SCALE = 10 if PROFILE == "dev" else 1


def examples(n: int) -> settings:
    """Per-test settings: n examples under ``ci`` (kept small so the suite stays fast), 10 n
    under ``dev``."""
    return settings(max_examples=n * EXAMPLE_SCALE, deadline=None)


MODEL_NAMES = ("manipulator", "manipulator_paper")

# the paper's arm, written down independently of codegen (Section II-D)
LENGTH = 0.3
MASS = 1.0
DAMPING = 2.0
GRAVITY = 9.81
# mass model -> (centre of mass as a fraction of the link, inertia about the COM)
MASS_MODELS = {
    "manipulator": (0.5, MASS * LENGTH**2 / 12.0),
    "manipulator_paper": (1.0, MASS * LENGTH**2 / 12.0),
}


def _import_bindings(retries: int = 5):
    """The cffi extension may be rebuilt concurrently by another process: retry an import that
    fails transiently."""
    last = None
    for _ in range(retries):
        try:
            import bindings  # noqa: F401

            return bindings
        except ImportError as exc:  # pragma: no cover - only while a rebuild is in flight
            last = exc
            time.sleep(1.0)
    raise last


_import_bindings()
import codegen  # noqa: E402,F401 -- the real one, before tests/ (which holds a tests/codegen/ folder) is on sys.path

TESTS = str(Path(__file__).resolve().parent)
if TESTS not in sys.path:
    sys.path.insert(0, TESTS)  # support, oracles and this file (``from conftest import examples``)


# -- strategies -------------------------------------------------------------------------------------
def finite_floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


def configurations(nv: int = 4, bound: float = np.pi) -> st.SearchStrategy[np.ndarray]:
    """Joint positions q (nv,) with |q_i| <= bound [rad] (exact zeros are common)."""
    return st.lists(finite_floats(-bound, bound), min_size=nv, max_size=nv).map(np.array)


def velocities(nv: int = 4, bound: float = 3.0) -> st.SearchStrategy[np.ndarray]:
    """Joint velocities q' (nv,) with |q'_i| <= bound [rad/s]."""
    return st.lists(finite_floats(-bound, bound), min_size=nv, max_size=nv).map(np.array)


def generic_configurations(nv: int = 4, margin: float = 0.15) -> st.SearchStrategy[np.ndarray]:
    """Configurations at least ``margin`` rad away from the arm's singular set (q2, q3, q4 not
    near 0 or +-pi), where the task Jacobians keep full rank with a modest condition number."""

    def ok(q):
        rel = np.abs(np.asarray(q[1:]))
        return bool(np.all((rel > margin) & (rel < np.pi - margin)))

    return configurations(nv).filter(ok)


def seeds() -> st.SearchStrategy[int]:
    return st.integers(0, 2**32 - 1)


# -- fixtures ---------------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def models():
    from bindings import Model

    return {name: Model(name) for name in MODEL_NAMES}


@pytest.fixture(scope="session", params=MODEL_NAMES)
def model(request, models):
    return models[request.param]


@pytest.fixture(scope="module")
def robots():
    """example-robot-data's robots/ folder (the URDF corpus), or the test is skipped."""
    from oracles.pinocchio import robots_dir

    d = robots_dir()
    if d is None:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    return d
