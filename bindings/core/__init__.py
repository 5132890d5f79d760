"""The API over the C runtime: models and their kernels, linear algebra, the measures, their
gradients and the null-space climb. Needs numpy and cffi only."""
from .arrays import DEFAULT_RTOL
from .errors import DrmError, InertiaError
from .folder import LoadError
from .gradient import Climb, Gradient, climb, measure_adjoint, measure_gradient
from .linalg import cholesky, nullspace_projector, pinv, svd
from .measures import Ellipsoid, analyze, dme, drm, drmsi, ellipsoid_volume, reach, rme
from .model import Model, available_models

__all__ = [
    "DEFAULT_RTOL", "Climb", "DrmError", "Ellipsoid", "Gradient", "InertiaError", "LoadError", "Model", "analyze",
    "available_models", "cholesky", "climb", "dme", "drm", "drmsi", "ellipsoid_volume", "measure_adjoint",
    "measure_gradient", "nullspace_projector", "pinv", "reach", "rme", "svd",
]
