"""Argument checks and conversions before a pointer crosses into C, and the raising of a C status
with the argument named.

Every array argument must be a real float64 array (float32, ints, bools or objects are refused,
not converted silently), of the exact shape stated, and finite; non-contiguous arrays are copied.
A violation raises ``ValueError`` naming the argument."""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from ._drm import ffi, lib
from .errors import DrmError

DEFAULT_RTOL = 1e-9  # the rank tolerance every call defaults to: sigma <= rtol sigma_1 counts as zero
# the most configurations one batched call of a Model takes (larger studies go in chunks: a chunked
# run's are thousands); checked on the argument's shape, before it is converted or copied
MAX_BATCH = 10_000_000


def check_batch(x, name: str) -> None:
    """ValueError if ``x`` (an array, or anything with a shape or a length) holds more than MAX_BATCH
    configurations on its leading axis; nothing is converted or copied to know."""
    shape = getattr(x, "shape", None)
    n = shape[0] if isinstance(shape, tuple) and len(shape) >= 2 else None
    if n is None and isinstance(x, (list, tuple)) and x and isinstance(x[0], (list, tuple, np.ndarray)):
        n = len(x)
    if n is not None and n > MAX_BATCH:
        raise ValueError(f"{name}: a batch of {n} configurations, more than the {MAX_BATCH} one call takes "
                         "(split it into chunks)")

def as_input(x, name: str, shape: Sequence[int], finite: bool = True) -> np.ndarray:
    """A C-contiguous float64 copy-or-view of ``x`` with exactly ``shape``, or ValueError."""
    if isinstance(x, np.ndarray):
        if x.dtype != np.float64:
            raise ValueError(f"{name}: expected dtype float64, got {x.dtype}")
        arr = x
    else:
        try:
            arr = np.asarray(x)
        except Exception as exc:  # ragged lists and the like
            raise ValueError(f"{name}: not an array of numbers ({exc})") from None
        if arr.dtype.kind not in "fiu" or arr.dtype.kind == "b":
            raise ValueError(f"{name}: expected real numbers, got dtype {arr.dtype}")
        if arr.dtype.kind == "f" and arr.dtype != np.float64:
            raise ValueError(f"{name}: expected dtype float64, got {arr.dtype}")
        arr = arr.astype(np.float64)
    if tuple(arr.shape) != tuple(shape):
        raise ValueError(f"{name}: expected shape {tuple(shape)}, got {tuple(arr.shape)}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (no NaN or Inf)")
    return np.ascontiguousarray(arr)


def fortran(a: np.ndarray) -> np.ndarray:
    """A C-contiguous buffer holding ``a`` column-major (that is, ``a.T`` in C order)."""
    return np.ascontiguousarray(a.T, dtype=np.float64)


def out_buffer(rows: int, cols: int) -> np.ndarray:
    """A zeroed (cols, rows) C-order buffer: C writes a column-major (rows x cols) matrix into it;
    ``from_fortran`` turns it into the (rows, cols) result."""
    return np.zeros((cols, rows), dtype=np.float64)


def from_fortran(buf: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(buf.T)


def ptr(a: np.ndarray):
    if not a.flags.c_contiguous or a.dtype != np.float64:
        raise AssertionError("internal: pointer to a non-contiguous or non-float64 array")
    # a typed from_buffer keeps the array alive for as long as the cdata is (a cast would not)
    return ffi.from_buffer("double[]", a, require_writable=False)


def wptr(a: np.ndarray):
    return ffi.from_buffer("double[]", a, require_writable=True)


def work_buffer(count: int) -> np.ndarray:
    if count == 0:
        raise ValueError("dimensions out of range")
    return np.empty(count, dtype=np.float64)


def check_rtol(rtol) -> float:
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.integer, np.floating)):
        raise ValueError(f"rtol: expected a number in [0, 1), got {rtol!r}")
    r = float(rtol)
    if not (np.isfinite(r) and 0.0 <= r < 1.0):
        raise ValueError(f"rtol: must lie in [0, 1), got {rtol!r}")
    return r


def matrix2d(a, name: str) -> np.ndarray:
    arr = np.asarray(a) if not isinstance(a, np.ndarray) else a
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D matrix, got {arr.ndim}-D")
    return as_input(a, name, arr.shape)

# -- fast argument checks ---------------------------------------------------------------------------
F64 = np.dtype(np.float64)
ND = np.ndarray
_fb = ffi.from_buffer

def coerce(x, name: str) -> np.ndarray:
    """``x`` as a float64 ndarray (not shape-checked, not copied if it is one): the dtype rules of
    as_input."""
    if isinstance(x, np.ndarray):
        if x.dtype != np.float64:
            raise ValueError(f"{name}: expected dtype float64, got {x.dtype}")
        return x
    try:
        arr = np.asarray(x)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{name}: not an array of numbers ({exc})") from None
    if arr.dtype.kind not in "fiu" or arr.dtype.kind == "b":
        raise ValueError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    if arr.dtype.kind == "f" and arr.dtype != np.float64:
        raise ValueError(f"{name}: expected dtype float64, got {arr.dtype}")
    return arr.astype(np.float64)


def as_array(x, name: str) -> np.ndarray:
    """A C-contiguous float64 array of ``x`` (a view when it is one already), any shape; the caller
    checks the shape and C checks finiteness (finite_error names the argument)."""
    if type(x) is np.ndarray and x.dtype is F64 and x.flags.c_contiguous:
        return x
    return np.ascontiguousarray(coerce(x, name))


def finite_error(named, failed: int = -1, where: str = "") -> Exception:
    """The ValueError naming the first non-finite argument of ``named`` ((name, array) pairs), at
    batch item ``failed`` if >= 0; a DrmError if none is (the C side found another cause)."""
    for name, a in named:
        if a is None:
            continue
        item = a[failed] if failed >= 0 and a.ndim > 0 and a.shape[0] > failed and failed < len(a) else a
        if not np.all(np.isfinite(item)):
            at = f" (batch item {failed})" if failed >= 0 else ""
            return ValueError(f"{name}: must be finite (no NaN or Inf){at}")
    return DrmError(lib.DRM_ERR_NONFINITE, where)


def rtol_fast(rtol) -> float:
    if type(rtol) is float and 0.0 <= rtol < 1.0:
        return rtol
    return check_rtol(rtol)


# work buffers of the module functions, per (function, dims): a pool, so concurrent calls each get
# their own (list.pop and list.append are atomic)
def dptr(a):
    return ffi.from_buffer("double[]", a)


def batch_of(arrays, names, core_ndims):
    """The batch size shared by ``arrays`` (None for single problems): every array has its core
    ndim, or one more, the same leading length for all."""
    nb = None
    for a, name, nd in zip(arrays, names, core_ndims):
        if a.ndim == nd + 1:
            b = a.shape[0]
        elif a.ndim == nd:
            b = None
        else:
            raise ValueError(f"{name}: expected {nd}-D, or {nd + 1}-D with a leading batch axis, got {a.ndim}-D")
        if a is arrays[0]:
            nb = b
        elif b != nb:
            raise ValueError(f"{name}: batch axis {b} does not match {names[0]}'s {nb}"
                             if (b is not None and nb is not None) else
                             f"{name}: every argument needs the same leading batch axis (or none)")
    return nb


def view_as(a: np.ndarray, shape):
    """A view of ``a`` with ``shape``, or None when that needs a copy."""
    try:
        return np.reshape(a, shape, copy=False)
    except ValueError:
        return None


def check_out(out, shape, name: str, inputs=()) -> np.ndarray:
    """``out`` as a writable C-contiguous float64 array of ``shape`` that shares no memory with the
    inputs, or ValueError."""
    if not isinstance(out, np.ndarray):
        raise ValueError(f"{name}: expected a numpy array, got {type(out).__name__}")
    if out.dtype != np.float64:
        raise ValueError(f"{name}: expected dtype float64, got {out.dtype}")
    if out.shape != tuple(shape):
        raise ValueError(f"{name}: expected shape {tuple(shape)}, got {out.shape}")
    if not out.flags.writeable:
        raise ValueError(f"{name}: not writable")
    for a in inputs:
        if a is not None and np.may_share_memory(out, a):
            raise ValueError(f"{name}: shares memory with an input")
    return out

def overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two arrays share memory: numpy's bounds test, then its exact one (an overlap it
    cannot decide within its work bound counts as one)."""
    if not np.may_share_memory(a, b):
        return False
    try:
        return bool(np.shares_memory(a, b, max_work=1 << 20))
    except np.exceptions.TooHardError:
        return True


def matrix_batch(A, name: str):
    """(array, batch size or None, rows, cols) of a matrix argument: (m, n), or (N, m, n)."""
    a = as_array(A, name)
    nd = a.ndim
    if nd == 2:
        return a, None, a.shape[0], a.shape[1]
    if nd == 3:
        return a, a.shape[0], a.shape[1], a.shape[2]
    raise ValueError(f"{name}: expected a 2-D matrix (or 3-D: a batch of them), got {nd}-D")


def lead(nb):
    return () if nb is None else (nb,)


def raise_status(st, fn: str, named, failed: int, nb):
    """Raise for a batch call's status: named errors for non-finite inputs and an asymmetric M."""
    f = failed if nb is not None else -1
    if st == lib.DRM_ERR_NONFINITE:
        raise finite_error(named, f, fn)
    if st == lib.DRM_ERR_DOMAIN and fn in ("drm_dme_batch", "drm_drme_batch"):
        at = f" (batch item {failed})" if f >= 0 else ""
        raise ValueError(f"M: must be symmetric (to 1e-12 of its largest entry){at}")
    if st == lib.DRM_ERR_OVERLAP:
        raise ValueError("out: shares memory with an input")
    raise DrmError(st, fn + (f" at batch item {failed}" if f >= 0 else ""))


def nonempty(name, m, n):
    if m == 0 or n == 0:
        raise ValueError(f"{name}: dimensions out of range (an empty matrix)")

def check_out_c(out, shape, *inputs):
    o = check_out(out, shape, "out", inputs)
    if not o.flags.c_contiguous:
        raise ValueError("out: must be C-contiguous")
    return o

def choice(value, table: dict, name: str) -> int:
    if not isinstance(value, str) or value not in table:
        raise ValueError(f"{name}: expected one of {sorted(table)}, got {value!r}")
    return table[value]


def positive(x, name: str, allow_zero: bool = False) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: expected a number, got {x!r}")
    v = float(x)
    if not np.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise ValueError(f"{name}: must be finite and {'>= 0' if allow_zero else '> 0'}, got {x!r}")
    return v



ROWS = {"x": 0, "y": 1, "z": 2, "wx": 3, "wy": 4, "wz": 5}


def task_rows(rows) -> Optional[list[int]]:
    """Rows of a point's 6-row Jacobian [vx vy vz wx wy wz] as indices 0..5, from names ("xy", "wz",
    ["x", "wz"]) or indices; None stays None."""
    if rows is None:
        return None
    if isinstance(rows, str):
        rows = [rows] if rows in ROWS else list(rows)
    elif isinstance(rows, (int, np.integer)) and not isinstance(rows, bool):
        rows = [rows]
    try:
        rows = list(rows)
    except TypeError:
        raise ValueError(f"rows: expected names such as 'xy' or indices 0..5, got {rows!r}") from None
    out = []
    for r in rows:
        if isinstance(r, (bool, np.bool_)):
            raise ValueError(f"rows: {r!r} is a bool, not a row 0..5")
        if isinstance(r, str):
            if r not in ROWS:
                raise ValueError(f"rows: unknown row {r!r}; use {sorted(ROWS)} or 0..5")
            out.append(ROWS[r])
        elif isinstance(r, (int, np.integer)) and 0 <= r <= 5:
            out.append(int(r))
        else:
            raise ValueError(f"rows: {r!r} is not a row 0..5")
    if not out:
        raise ValueError("rows: no rows selected")
    return out


def map_spec(model, point_j, point_n, rows_j, rows_n, rtol):
    """The drm_map_spec of point_j's task under the hand task on point_n (rows as task_rows takes
    them, at most 6 each) with rank tolerance rtol."""
    rj, rn = task_rows(rows_j), task_rows(rows_n)
    for name, rows in (("rows_j", rj), ("rows_n", rn)):
        if len(rows) > 6:
            raise ValueError(f"{name}: at most 6 rows of a point's 6-row Jacobian, got {len(rows)}")
    spec = ffi.new("drm_map_spec *")
    spec.point_j, spec.point_n = model.point_index(point_j), model.point_index(point_n)
    spec.m, spec.k = len(rj), len(rn)
    for i, r in enumerate(rj):
        spec.rows_j[i] = r
    for i, r in enumerate(rn):
        spec.rows_n[i] = r
    spec.rtol = check_rtol(rtol)
    return spec
