"""Python over the C runtime: models, linear algebra and the DRM measures (see api.py)."""
from .api import (  # noqa: F401
    DEFAULT_RTOL,
    DrmError,
    Ellipsoid,
    Model,
    analyze,
    available_models,
    cholesky,
    dme,
    drm,
    drmsi,
    ellipsoid_volume,
    nullspace_projector,
    pinv,
    reach,
    rme,
    svd,
)
from .api import Climb, Gradient, climb, measure_adjoint, measure_gradient  # noqa: F401  (issue 15)
