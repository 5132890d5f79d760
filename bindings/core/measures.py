"""The manipulability measures (DME, RME, DRM: eqs. 8, 15), an ellipsoid's singular values, axes,
rank, measure and volume, its reach along a direction, and the DRMSI (eq. 24)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import _fastcall
from ._drm import ffi, lib
from .scratch import ELLIPSOID_DTYPE, ellipsoid_out, give_work, out_arrays, rank_ptr, take_work
from .arrays import (DEFAULT_RTOL, F64, ND, as_array, batch_of, fortran, lead, matrix_batch, matrix2d, nonempty, ptr,
                     rtol_fast, raise_status, as_input)
from .errors import check

_fb = ffi.from_buffer
_fc_ellipsoid, _fc_dme, _fc_rme, _fc_drm = _fastcall.ellipsoid, _fastcall.dme, _fastcall.rme, _fastcall.drm


# -- measures ---------------------------------------------------------------------------------------
@dataclass
class Ellipsoid:
    """A manipulability ellipsoid from its matrix (m, n): the semi-axes are
    ``singular_values[i] * axes[:, i]`` for i < rank. From a batched call every field has a leading
    batch axis N (rank, measure, volume, task_rank: arrays (N,))."""

    matrix: np.ndarray
    singular_values: np.ndarray
    axes: np.ndarray
    rank: int
    measure: float
    volume: float
    offset: Optional[np.ndarray] = None  # eq. (13)'s offset (DRM only, when asked)
    task_rank: Optional[int] = None  # rank of B = J_n M^-1 (DRM) or of J_n (RME)

    def reach(self, direction) -> float:
        return reach(self.matrix, direction)


def _ellipsoid(A, s, axes, ell, nb, offset=None, task=None) -> Ellipsoid:
    """The Ellipsoid of a call: ``ell`` the C struct(s), ``task`` the task rank (an int, or the
    batch's array)."""
    if nb is None:
        e = ell[0]
        return Ellipsoid(A, s, axes, e.rank, e.measure, e.volume, offset, task)
    rec = np.frombuffer(ffi.buffer(ell), dtype=ELLIPSOID_DTYPE) if nb else np.zeros(0, dtype=ELLIPSOID_DTYPE)
    return Ellipsoid(A, s, axes, rec["rank"].astype(int), rec["measure"].copy(), rec["volume"].copy(), offset,
                     None if task is None else task.astype(int))





def analyze(A, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Singular values, principal axes, rank, measure and volume of a measure's matrix A (m, n),
    or of each of A (N, m, n)."""
    r = _fc_ellipsoid(A, rtol)
    if r is not None:
        return Ellipsoid(*r)
    a, nb, m, n = matrix_batch(A, "A")
    nonempty("A", m, n)
    r = rtol_fast(rtol)
    p = min(m, n)
    key = ("ell", m, n)
    w = take_work(key, lib.drm_ellipsoid_batch_work_size, m, n)
    (s, axes), (ps, pax) = out_arrays(w, nb, ((p,), (m, p)))
    ell = ellipsoid_out(nb, w)
    st = lib.drm_ellipsoid_batch(m, n, 1 if nb is None else nb, _fb("double[]", a), r, ps, pax, ell, w.failed, w.w,
                                 w.n)
    failed = w.failed[0]
    if nb is None:
        s, axes = s.copy(), axes.copy()
    e = _ellipsoid(a.copy(), s, axes, ell, nb) if st == 0 else None
    give_work(key, w)
    if st:
        raise_status(st, "drm_ellipsoid_batch", (("A", a),), failed, nb)
    return e


def _task_args(M, Jj, Jn, need_jn: bool = False):
    """(M, Jj, Jn or None, batch, n, m, k) checked for shapes (C checks values and M's symmetry)."""
    if need_jn and Jn is None:
        raise ValueError("Jn: the hand task's Jacobian is required")
    if (type(M) is ND and type(Jj) is ND and type(Jn) is ND and M.dtype is F64 and Jj.dtype is F64
            and Jn.dtype is F64 and M.ndim == 2 and Jj.ndim == 2 and Jn.ndim == 2 and M.flags.c_contiguous
            and Jj.flags.c_contiguous and Jn.flags.c_contiguous):
        Ma, Ja, Na = M, Jj, Jn  # already what C reads (the common case)
    else:
        Ma = as_array(M, "M")
        Ja = as_array(Jj, "Jj")
        Na = None if Jn is None else as_array(Jn, "Jn")
    if Ma.ndim == 2 and Ja.ndim == 2 and (Na is None or Na.ndim == 2):
        nb = None
    else:
        arrays = (Ma, Ja) if Na is None else (Ma, Ja, Na)
        nb = batch_of(arrays, ("M", "Jj", "Jn"), (2, 2, 2))
    ms, js = Ma.shape, Ja.shape
    n = ms[-1]
    if ms[-2] != n:
        raise ValueError(f"M: expected a square matrix, got {ms}")
    if js[-1] != n:
        raise ValueError(f"Jj: expected shape (m, {n}), got {js}")
    if Na is not None and Na.shape[-1] != n:
        raise ValueError(f"Jn: expected shape (k, {n}), got {Na.shape}")
    m = js[-2]
    k = 0 if Na is None else Na.shape[-2]
    if n == 0 or m == 0 or (Na is not None and k == 0):
        raise ValueError("M, Jj, Jn: dimensions out of range (an empty matrix)")
    return Ma, Ja, Na, nb, n, m, k


def dme(M, Jj, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Dynamic manipulability, eq. (8): matrix J_j M^-1; M (n, n) SPD, Jj (m, n); or batches
    M (N, n, n), Jj (N, m, n)."""
    r = _fc_dme(M, Jj, rtol)
    if r is not None:
        return Ellipsoid(*r)
    Ma, Ja, _, nb, n, m, _k = _task_args(M, Jj, None)
    r = rtol_fast(rtol)
    p = min(m, n)
    key = ("dme", n, m)
    w = take_work(key, lib.drm_dme_batch_work_size, n, m)
    (E, s, axes), (pE, ps, pax) = out_arrays(w, nb, ((m, n), (p,), (m, p)))
    ell = ellipsoid_out(nb, w)
    st = lib.drm_dme_batch(n, m, 1 if nb is None else nb, _fb("double[]", Ma), _fb("double[]", Ja), r, pE, ps, pax,
                           ell, w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        E, s, axes = E.copy(), s.copy(), axes.copy()
    e = _ellipsoid(E, s, axes, ell, nb) if st == 0 else None
    give_work(key, w)
    if st:
        raise_status(st, "drm_dme_batch", (("M", Ma), ("Jj", Ja)), failed, nb)
    return e


def rme(Jj, Jn, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Reconfiguration manipulability: matrix J_j (I - J_n+ J_n); Jj (m, n), Jn (k, n); or
    batches (N, m, n), (N, k, n)."""
    r = _fc_rme(Jj, Jn, rtol)
    if r is not None:
        return Ellipsoid(*r)
    Ja = as_array(Jj, "Jj")
    Na = as_array(Jn, "Jn")
    nb = None if Ja.ndim == 2 and Na.ndim == 2 else batch_of((Ja, Na), ("Jj", "Jn"), (2, 2))
    m, n = Ja.shape[-2:]
    if Na.shape[-1] != n:
        raise ValueError(f"Jn: expected shape (k, {n}), got {Na.shape}")
    k = Na.shape[-2]
    if n == 0 or m == 0 or k == 0:
        raise ValueError("Jj, Jn: dimensions out of range (an empty matrix)")
    r = rtol_fast(rtol)
    p = min(m, n)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("rme", n, m, k)
    w = take_work(key, lib.drm_rme_batch_work_size, n, m, k)
    (R, s, axes), (pR, ps, pax) = out_arrays(w, nb, ((m, n), (p,), (m, p)))
    ell = ellipsoid_out(nb, w)
    st = lib.drm_rme_batch(n, m, k, 1 if nb is None else nb, _fb("double[]", Ja), _fb("double[]", Na), r, pR,
                           rank_ptr(nb, w, ranks), ps, pax, ell, w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        R, s, axes = R.copy(), s.copy(), axes.copy()
    e = _ellipsoid(R, s, axes, ell, nb, None, w.rank[0] if nb is None else ranks) if st == 0 else None
    give_work(key, w)
    if st:
        raise_status(st, "drm_rme_batch", (("Jj", Ja), ("Jn", Na)), failed, nb)
    return e


def drm(M, Jj, Jn, rtol=DEFAULT_RTOL, jdqd_j=None, jdqd_n=None, rnd=None) -> Ellipsoid:
    """Dynamic reconfiguration manipulability, eq. (15): A_j = J_j M^-1 (I - B+ B), B = J_n M^-1.

    M (n, n) SPD; Jj (m, n) the measured link's task Jacobian; Jn (k, n) the hand's. Give all of
    jdqd_j (m,) = J_j' q', jdqd_n (k,) = J_n' q' and rnd (k,) = the hand's desired acceleration to
    get eq. (13)'s offset o, with r_j'' = o + A_j l1. Batches: every argument with a leading N."""
    if jdqd_j is None and jdqd_n is None and rnd is None:
        r = _fc_drm(M, Jj, Jn, rtol)
        if r is not None:
            return Ellipsoid(*r)
    Ma, Ja, Na, nb, n, m, k = _task_args(M, Jj, Jn, need_jn=True)
    r = rtol_fast(rtol)
    p = min(m, n)
    L = lead(nb)
    if jdqd_j is None and jdqd_n is None and rnd is None:
        offset = None
        pj = pn = pr = po = ffi.NULL
        named = (("M", Ma), ("Jj", Ja), ("Jn", Na))
    else:
        extras = (jdqd_j, jdqd_n, rnd)
        if any(x is None for x in extras):
            raise ValueError("jdqd_j, jdqd_n, rnd: give all three for the offset, or none")
        aj, an, ar = (as_array(x, nm) for x, nm in zip(extras, ("jdqd_j", "jdqd_n", "rnd")))
        for x, nm, d in ((aj, "jdqd_j", m), (an, "jdqd_n", k), (ar, "rnd", k)):
            if x.shape != L + (d,):
                raise ValueError(f"{nm}: expected shape {L + (d,)}, got {x.shape}")
        named = (("M", Ma), ("Jj", Ja), ("Jn", Na), ("jdqd_j", aj), ("jdqd_n", an), ("rnd", ar))
        offset = np.empty(L + (m,))
        pj, pn, pr, po = _fb("double[]", aj), _fb("double[]", an), _fb("double[]", ar), _fb("double[]", offset)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("drm", n, m, k)
    w = take_work(key, lib.drm_drme_batch_work_size, n, m, k)
    (A, s, axes), (pA, ps, pax) = out_arrays(w, nb, ((m, n), (p,), (m, p)))
    ell = ellipsoid_out(nb, w)
    st = lib.drm_drme_batch(n, m, k, 1 if nb is None else nb, _fb("double[]", Ma), _fb("double[]", Ja),
                           _fb("double[]", Na), pj, pn, pr, r, pA, po, rank_ptr(nb, w, ranks), ps, pax, ell,
                           w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        A, s, axes = A.copy(), s.copy(), axes.copy()
    e = _ellipsoid(A, s, axes, ell, nb, offset, w.rank[0] if nb is None else ranks) if st == 0 else None
    give_work(key, w)
    if st:
        raise_status(st, "drm_drme_batch", named, failed, nb)
    return e


def reach(A, direction) -> float:
    """||A^T d|| for a unit direction d (m,): the ellipsoid's extent along d."""
    a = matrix2d(A, "A")
    m, n = a.shape
    d = as_input(direction, "direction", (m,))
    out = ffi.new("double *")
    check(lib.drm_reach(m, n, ptr(fortran(a)), ptr(d), out), "drm_reach")
    return float(out[0])


def ellipsoid_volume(semi_axes) -> float:
    s = np.asarray(semi_axes)
    if s.ndim != 1:
        raise ValueError("semi_axes: expected a 1-D array")
    s = as_input(semi_axes, "semi_axes", s.shape)
    out = ffi.new("double *")
    check(lib.drm_ellipsoid_volume(len(s), ptr(s) if len(s) else ffi.NULL, out), "drm_ellipsoid_volume")
    return float(out[0])


def drmsi(weights, volumes) -> float:
    """DRMSI, eq. (24): sum of a_j V_j."""
    v = np.asarray(volumes)
    if v.ndim != 1 or v.size == 0:
        raise ValueError("volumes: expected a non-empty 1-D array")
    va = as_input(volumes, "volumes", v.shape)
    wa = as_input(weights, "weights", v.shape)
    out = ffi.new("double *")
    check(lib.drm_drmsi(len(va), ptr(wa), ptr(va), out), "drm_drmsi")
    return float(out[0])


