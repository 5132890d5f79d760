"""The exceptions of the API and the one check every C status goes through."""
from __future__ import annotations

from ._drm import ffi, lib


class DrmError(RuntimeError):
    """A C call returned a status other than DRM_OK."""

    def __init__(self, status: int, where: str):
        self.status = int(status)
        msg = ffi.string(lib.drm_status_message(status)).decode()
        super().__init__(f"{where}: {msg} (status {status})")


def check(status: int, where: str) -> None:
    if status != lib.DRM_OK:
        raise DrmError(status, where)


class InertiaError(ValueError):
    """A quantity that needs mass asked of a model without it: M (and h, g, the DME, the DRM) of a
    model whose M is singular, or the centre of mass of a model without any mass. The message names
    the coordinates and the bodies, and the armature that makes M definite."""

    def __init__(self, model: str, singular: dict | None, com: bool = False):
        self.model, self.singular = model, singular
        works = "kinematics, the Jacobians, J'q' and the RME work without mass"
        if com:
            msg = f"{model}: no body has mass: its centre of mass is undefined ({works})"
        else:
            coords = ", ".join(singular["coordinates"])
            bodies = ", ".join(singular["bodies"]) or "none alone"
            msg = (f"{model}: M is singular: coordinates {coords} move no mass and no inertia (bodies without "
                   f"inertia: {bodies}); M, h, g, the DME and the DRM need mass on them, or an armature on M's "
                   f"diagonal: Model.from_urdf(path, armature=1e-6) or python -m codegen --armature 1e-6 "
                   f"({works})")
        super().__init__(msg)
