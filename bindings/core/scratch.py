"""The scratch of the module functions (linalg, measures): pooled work buffers per function and
dimensions, so concurrent calls each get their own, and the single calls' output buffers."""
from __future__ import annotations

import numpy as np

from ._drm import ffi

_fb = ffi.from_buffer

ELLIPSOID_DTYPE = np.dtype([("rank", np.intc), ("measure", np.float64), ("volume", np.float64)], align=True)
if ELLIPSOID_DTYPE.itemsize != ffi.sizeof("drm_ellipsoid"):
    raise ImportError("drm_ellipsoid's layout is not the numpy dtype's")



# work buffers per (function, dims): a pool, so concurrent calls each get their own (list.pop
# and list.append are atomic)
_WORK: dict = {}


class Scratch:
    """The scratch of one module-function call: its work buffer, and the failed-at, rank and
    ellipsoid outputs of a single (unbatched) call."""

    __slots__ = ("w", "n", "failed", "rank", "ell", "bufs", "ptrs")

    def __init__(self, n: int):
        self.bufs = self.ptrs = None
        self.w = ffi.new("double[]", n)
        self.n = n
        self.failed = ffi.new("int *")
        self.rank = ffi.new("int *")
        self.ell = ffi.new("drm_ellipsoid *")


def take_work(key, size_fn, *dims) -> Scratch:
    pool = _WORK.get(key)
    if pool is None:
        pool = _WORK.setdefault(key, [])
    try:
        return pool.pop()
    except IndexError:
        n = size_fn(*dims)
        if n == 0:
            raise ValueError("dimensions out of range") from None
        return Scratch(n)


def out_arrays(w: Scratch, nb, shapes):
    """(arrays, pointers) for a call's outputs: fresh arrays for a batch; for a single problem the
    scratch's own (C writes there, the caller returns copies)."""
    if nb is not None:
        arrs = [np.empty((nb,) + s) for s in shapes]
        return arrs, [_fb("double[]", a) for a in arrs]
    if w.bufs is None:
        w.bufs = [np.empty(s) for s in shapes]
        w.ptrs = [_fb("double[]", a) for a in w.bufs]
    return w.bufs, w.ptrs


def give_work(key, w: Scratch) -> None:
    _WORK[key].append(w)



def ellipsoid_out(nb, w: Scratch):
    return w.ell if nb is None else ffi.new("drm_ellipsoid[]", nb)


def rank_ptr(nb, w: Scratch, ranks):
    return w.rank if nb is None else _fb("int[]", ranks)

