"""drm-kernels: dynamic reconfiguration manipulability (DRM) of any robot, over a C runtime.

    from bindings import Model, drm
    arm = Model("manipulator")                      # a built-in model; Model.from_urdf(path) any URDF
    M, J = arm.mass_matrix(q), arm.jacobian(q, "tip2", "xy")

The layers, each importing only those above it in this list: core (the API: numpy + cffi), cli
(what the commands share), humanoid (the paper's humanoid: measures, walker, gait), figures,
runner (chunked runs on Dask), sweep (the studies; python -m bindings.sweep), and the commands
walk.py and walk_search.py (python -m bindings.walk, python -m bindings.walk_search).
"""
from .core import (
    DEFAULT_RTOL,
    Climb,
    DrmError,
    Ellipsoid,
    Gradient,
    InertiaError,
    LoadError,
    Model,
    analyze,
    available_models,
    cholesky,
    climb,
    dme,
    drm,
    drmsi,
    ellipsoid_volume,
    measure_adjoint,
    measure_gradient,
    nullspace_projector,
    pinv,
    reach,
    rme,
    svd,
)

__all__ = [
    "DEFAULT_RTOL", "Climb", "DrmError", "Ellipsoid", "Gradient", "InertiaError", "LoadError", "Model", "analyze",
    "available_models", "cholesky", "climb", "dme", "drm", "drmsi", "ellipsoid_volume", "measure_adjoint",
    "measure_gradient", "nullspace_projector", "pinv", "reach", "rme", "svd",
]
