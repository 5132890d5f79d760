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

