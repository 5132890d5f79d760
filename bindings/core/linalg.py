"""Linear algebra over the C runtime: Cholesky, the Jacobi SVD, pseudo-inverse and null-space
projector with explicit rank tolerances, single matrices or batches with a leading axis."""
from __future__ import annotations

import numpy as np

from . import _fastcall
from ._drm import ffi, lib
from .scratch import give_work, out_arrays, take_work
from .arrays import (DEFAULT_RTOL, from_fortran, check_out_c, fortran, lead, matrix_batch, matrix2d, nonempty, out_buffer, ptr,
                     rtol_fast, raise_status, wptr)
from .errors import check

_fb = ffi.from_buffer
_fc_svd, _fc_pinv, _fc_proj = _fastcall.svd, _fastcall.pinv, _fastcall.proj


def cholesky(A) -> np.ndarray:
    """Lower-triangular L with A = L L^T; A (n, n) symmetric positive definite."""
    a = matrix2d(A, "A")
    n = a.shape[0]
    if a.shape != (n, n):
        raise ValueError(f"A: expected a square matrix, got {a.shape}")
    L = out_buffer(n, n)
    check(lib.drm_cholesky(n, ptr(fortran(a)), wptr(L)), "drm_cholesky")
    return from_fortran(L)



def svd(A):
    """Thin SVD by one-sided Jacobi: (U (m, p), s (p,), V (n, p)) with A = U diag(s) V^T;
    A (N, m, n) gives each with a leading N."""
    r = _fc_svd(A)
    if r is not None:
        return r
    a, nb, m, n = matrix_batch(A, "A")
    nonempty("A", m, n)
    p = min(m, n)
    key = ("svd", m, n)
    w = take_work(key, lib.drm_svd_batch_work_size, m, n)
    (U, s, V), (pU, ps, pV) = out_arrays(w, nb, ((m, p), (p,), (n, p)))
    st = lib.drm_svd_batch(m, n, 1 if nb is None else nb, _fb("double[]", a), pU, ps, pV, w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        U, s, V = U.copy(), s.copy(), V.copy()
    give_work(key, w)
    if st:
        raise_status(st, "drm_svd_batch", (("A", a),), failed, nb)
    return U, s, V


# pinv and nullspace_projector have the same shape but different C calls and outputs; they are
# kept apart on purpose: one shared helper costs a single call an extra frame and the unpacking of
# its arguments, a visible part of their overhead over C (bench-python, docs/measurements.md).
def pinv(A, rtol=DEFAULT_RTOL, out=None):
    """(A+ (n, m), rank) with singular values <= rtol * s_max treated as zero; A (N, m, n) gives
    (N, n, m) and ranks (N,). ``out``: an array for A+ (float64, A+'s shape, writable, C-contiguous)."""
    if out is None:
        r = _fc_pinv(A, rtol)
        if r is not None:
            return r
    a, nb, m, n = matrix_batch(A, "A")
    nonempty("A", m, n)
    r = rtol_fast(rtol)
    Ap = np.empty(lead(nb) + (n, m)) if out is None else check_out_c(out, lead(nb) + (n, m), a)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("pinv", m, n)
    w = take_work(key, lib.drm_pinv_batch_work_size, m, n)
    st = lib.drm_pinv_batch(m, n, 1 if nb is None else nb, _fb("double[]", a), r, _fb("double[]", Ap),
                            w.rank if nb is None else _fb("int[]", ranks), w.failed, w.w, w.n)
    failed, rank = w.failed[0], w.rank[0]
    give_work(key, w)
    if st:
        raise_status(st, "drm_pinv_batch", (("A", a),), failed, nb)
    return Ap, (int(rank) if nb is None else ranks)


def nullspace_projector(B, rtol=DEFAULT_RTOL, out=None):
    """(I - B+ B (n, n), rank of B); B (N, k, n) gives (N, n, n) and ranks (N,). ``out``: as pinv's."""
    if out is None:
        r = _fc_proj(B, rtol)
        if r is not None:
            return r
    b, nb, k, n = matrix_batch(B, "B")
    nonempty("B", k, n)
    r = rtol_fast(rtol)
    P = np.empty(lead(nb) + (n, n)) if out is None else check_out_c(out, lead(nb) + (n, n), b)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("proj", k, n)
    w = take_work(key, lib.drm_nullspace_projector_batch_work_size, k, n)
    st = lib.drm_nullspace_projector_batch(k, n, 1 if nb is None else nb, _fb("double[]", b), r, _fb("double[]", P),
                                           w.rank if nb is None else _fb("int[]", ranks), w.failed, w.w, w.n)
    failed, rank = w.failed[0], w.rank[0]
    give_work(key, w)
    if st:
        raise_status(st, "drm_nullspace_projector_batch", (("B", b),), failed, nb)
    return P, (int(rank) if nb is None else ranks)


