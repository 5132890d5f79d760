"""The numpy-facing API over the C runtime.

Every array argument is checked before a pointer crosses into C: it must be a real float64 array
(float32, ints, bools or objects are refused, not converted silently), of the exact shape stated,
and finite. Non-contiguous arrays are copied. A violation raises ``ValueError`` naming the
argument; a C status other than DRM_OK raises ``DrmError`` carrying the C message.

Matrices are returned with numpy's usual indexing. A single configuration's kernel outputs come
back C-ordered (so M and J go on into dme/rme/drm without another copy); a batch's are transposed
views of the column-major blocks C wrote; the measures' are C-order arrays (their batch functions
in C read and write row-major). A single call whose arrays are already what C reads (numpy.ndarray,
float64, C-contiguous, the right shapes) goes through a compiled entry point (bindings._fastcall,
about 0.2-0.3 us of overhead instead of cffi's microsecond); any other call, and any call C
refuses, takes the general path below, which converts, checks and names the argument. Every kernel method and the measures dme, rme, drm,
analyze, svd, pinv and nullspace_projector also take a batch: a leading axis N on every array
argument, evaluated in one C loop (cffi API mode calls C with the GIL released, so threads can run
batches in parallel). Finiteness is checked in C, where the data is read anyway; a NaN or Inf
still raises ValueError naming the argument (and the batch item).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from . import _fastcall
from ._drm import ffi, lib

DEFAULT_RTOL = 1e-9

ROWS = {"x": 0, "y": 1, "z": 2, "wx": 3, "wy": 4, "wz": 5}


class DrmError(RuntimeError):
    """A C call returned a status other than DRM_OK."""

    def __init__(self, status: int, where: str):
        self.status = int(status)
        msg = ffi.string(lib.drm_status_message(status)).decode()
        super().__init__(f"{where}: {msg} (status {status})")


def _check(status: int, where: str) -> None:
    if status != lib.DRM_OK:
        raise DrmError(status, where)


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


def _fortran(a: np.ndarray) -> np.ndarray:
    """A C-contiguous buffer holding ``a`` column-major (that is, ``a.T`` in C order)."""
    return np.ascontiguousarray(a.T, dtype=np.float64)


def _out(rows: int, cols: int) -> np.ndarray:
    """A zeroed (cols, rows) C-order buffer: C writes a column-major (rows x cols) matrix into it;
    ``_back`` turns it into the (rows, cols) result."""
    return np.zeros((cols, rows), dtype=np.float64)


def _back(buf: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(buf.T)


def _ptr(a: np.ndarray):
    if not a.flags.c_contiguous or a.dtype != np.float64:
        raise AssertionError("internal: pointer to a non-contiguous or non-float64 array")
    # a typed from_buffer keeps the array alive for as long as the cdata is (a cast would not)
    return ffi.from_buffer("double[]", a, require_writable=False)


def _wptr(a: np.ndarray):
    return ffi.from_buffer("double[]", a, require_writable=True)


def _work(count: int) -> np.ndarray:
    if count == 0:
        raise ValueError("dimensions out of range")
    return np.empty(count, dtype=np.float64)


def _rtol(rtol) -> float:
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.integer, np.floating)):
        raise ValueError(f"rtol: expected a number in [0, 1), got {rtol!r}")
    r = float(rtol)
    if not (np.isfinite(r) and 0.0 <= r < 1.0):
        raise ValueError(f"rtol: must lie in [0, 1), got {rtol!r}")
    return r


def _matrix(a, name: str) -> np.ndarray:
    arr = np.asarray(a) if not isinstance(a, np.ndarray) else a
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D matrix, got {arr.ndim}-D")
    return as_input(a, name, arr.shape)


# -- fast argument checks ---------------------------------------------------------------------------
_F64 = np.dtype(np.float64)
_ND = np.ndarray
_fb = ffi.from_buffer



_ELL = np.dtype([("rank", np.intc), ("measure", np.float64), ("volume", np.float64)], align=True)
if _ELL.itemsize != ffi.sizeof("drm_ellipsoid"):
    raise ImportError("drm_ellipsoid's layout is not the numpy dtype's")


def _coerce(x, name: str) -> np.ndarray:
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


def _arr(x, name: str) -> np.ndarray:
    """A C-contiguous float64 array of ``x`` (a view when it is one already), any shape; the caller
    checks the shape and C checks finiteness (_finite_error names the argument)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.flags.c_contiguous:
        return x
    return np.ascontiguousarray(_coerce(x, name))


def _finite_error(named, failed: int = -1, where: str = "") -> Exception:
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


def _rtol_fast(rtol) -> float:
    if type(rtol) is float and 0.0 <= rtol < 1.0:
        return rtol
    return _rtol(rtol)


# work buffers of the module functions, per (function, dims): a pool, so concurrent calls each get
# their own (list.pop and list.append are atomic)
_WORK: dict = {}


class _Scratch:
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


def _take_work(key, size_fn, *dims) -> _Scratch:
    pool = _WORK.get(key)
    if pool is None:
        pool = _WORK.setdefault(key, [])
    try:
        return pool.pop()
    except IndexError:
        n = size_fn(*dims)
        if n == 0:
            raise ValueError("dimensions out of range") from None
        return _Scratch(n)


def _outs(w: _Scratch, nb, shapes):
    """(arrays, pointers) for a call's outputs: fresh arrays for a batch; for a single problem the
    scratch's own (C writes there, the caller returns copies)."""
    if nb is not None:
        arrs = [np.empty((nb,) + s) for s in shapes]
        return arrs, [_fb("double[]", a) for a in arrs]
    if w.bufs is None:
        w.bufs = [np.empty(s) for s in shapes]
        w.ptrs = [_fb("double[]", a) for a in w.bufs]
    return w.bufs, w.ptrs


def _give_work(key, w: _Scratch) -> None:
    _WORK[key].append(w)


# the measures' compiled single calls (bindings._fastcall): None means the general path
_fc_svd, _fc_pinv, _fc_proj, _fc_ellipsoid = _fastcall.svd, _fastcall.pinv, _fastcall.proj, _fastcall.ellipsoid
_fc_dme, _fc_rme, _fc_drm = _fastcall.dme, _fastcall.rme, _fastcall.drm


def _dp(a):
    return ffi.from_buffer("double[]", a)


def _batch_of(arrays, names, core_ndims):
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


def _view_as(a: np.ndarray, shape):
    """A view of ``a`` with ``shape``, or None when that needs a copy."""
    try:
        return np.reshape(a, shape, copy=False)
    except ValueError:
        return None


def _check_out(out, shape, name: str, inputs=()) -> np.ndarray:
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


# -- the models -------------------------------------------------------------------------------------
def available_models() -> list[str]:
    return sorted(
        name[len("drm_model_"):-len("_get")] for name in dir(lib) if name.startswith("drm_model_") and name.endswith("_get")
    )


def _none(*args):
    """The compiled call of a kernel the table lacks: always the general path (which raises)."""
    return None


class _Kernel:
    """One kernel of a model: its index, inputs and each output's (rows, cols) (cols None: a vector)."""

    __slots__ = ("k", "n_in", "shapes", "label", "run", "batch")

    def __init__(self, model, kind: int, point: int, shapes, results=None, raw=False):
        k = lib.drm_find_kernel(model._m, kind, point)
        if k < 0:
            raise DrmError(k, f"{model.name}: kernel kind {kind}")
        self.k = k
        self.n_in = int(model._m.kernels[k].n_in)
        self.shapes = shapes
        self.label = f"{model.name}: {ffi.string(model._m.kernels[k].name).decode()}"
        # the compiled single call (bindings._fastcall): output i is C's column-major (r x c) block,
        # returned as an array of shape results[i] (default (r, c), or (r,) for a vector) holding
        # its C-order transpose, or (a vector, or ``raw``: point_positions' (npoints, 3)) the block
        results = results or [(r,) if c is None else (r, c) for r, c in shapes]
        spec = tuple((r, c or 0, tuple(res), c is not None and not raw) for (r, c), res in zip(shapes, results))
        for i, (r, c) in enumerate(shapes):
            if lib.drm_kernel_out_count(model._m, k, i) != r * (c or 1):
                raise DrmError(lib.DRM_ERR_KERNEL, f"{self.label}: output {i} size")
        fk = model._fm.kernel(k, spec)
        self.run, self.batch = fk.run, fk.batch


class _Context:
    """A workspace and the pointer arrays of one kernel call: one per concurrent caller."""

    __slots__ = ("buf", "wk", "ins", "outs", "failed")

    def __init__(self, model):
        n = lib.drm_data_work_size(model._m)
        if n == 0:
            raise DrmError(lib.DRM_ERR_KERNEL, f"{model.name}: work size")
        self.buf = ffi.new("double[]", n)
        self.wk = ffi.new("drm_data *")
        _check(lib.drm_data_init(self.wk, model._m, self.buf, n), f"{model.name}: drm_data_init")
        self.ins = ffi.new("double *[2]")
        self.outs = ffi.new("double *[8]")
        self.failed = ffi.new("int *")


class Model:
    """A generated model (read-only table in C) with its own workspaces.

    Every kernel method takes one configuration, q (nv,) [and qd (nv,)], or a batch with a leading
    axis, Q (N, nv) [and QD (N, nv)], evaluated in one C loop with the GIL released (cffi releases
    it around every C call); each output then gains the leading axis N. ``out=`` takes an array
    (a tuple of them for ``dynamics``) of the result's shape to write into, e.g. a previous result:
    float64, writable, sharing no memory with the inputs; it is returned.

    Thread safety: threads may call one Model at once, batched or not. The general path takes a
    workspace from the Model's pool (making one when every one is in use); a compiled single call
    (bindings._fastcall) holds the GIL throughout, on the Model's one workspace for them; a
    compiled batch releases the GIL around its C loop, on a pooled workspace of its own."""

    def __init__(self, name: str):
        if not isinstance(name, str) or name not in available_models():
            raise ValueError(f"model: unknown model {name!r}; available: {available_models()}")
        self._setup(name, getattr(lib, f"drm_model_{name}_get")())

    @classmethod
    def load(cls, folder, opt: str = "-O2") -> "Model":
        """The model in ``folder``, written by ``python -m codegen --urdf FILE --out folder``:
        its C is compiled (with ``opt``, once per content: bindings/_load.py caches the library)
        and evaluated by this extension's runtime. The same API as a built-in model; ``manifest``
        holds the folder's manifest.json (joint order, original URDF names, mimic, armature)."""
        from ._load import load_table

        table, keep, man = load_table(folder, ffi, opt)
        self = cls.__new__(cls)
        self._library = keep  # the table's code lives there: keep it loaded while the Model lives
        self.manifest = man
        self._setup(man["model"], table)
        return self

    def _setup(self, name: str, table) -> None:
        self.name = name
        self._m = table
        self._pool = [_Context(self)]
        # the compiled single calls' workspace (their own: they run with the GIL held, one at a time);
        # it keeps the table, and a loaded model's library, alive while a compiled call may use them
        self._fm = _fastcall.Model(int(ffi.cast("uintptr_t", table)), (table, getattr(self, "_library", None)))
        self.nv = int(self._m.nv)
        self.points = [ffi.string(self._m.point_names[i]).decode() for i in range(self._m.npoints)]
        self._point_ix = {p: i for i, p in enumerate(self.points)}
        self.joint_names = [ffi.string(self._m.joint_names[i]).decode() for i in range(self.nv)]
        self.damping = np.array([self._m.damping[i] for i in range(self.nv)])
        self.gravity_vector = np.array([self._m.gravity[i] for i in range(3)])
        self.total_mass = float(self._m.total_mass)
        self.description_sha256 = ffi.string(self._m.description_sha256).decode()
        n, npt = self.nv, len(self.points)
        K = lib
        self._kern = {}
        for kind, shapes in (
            (K.DRM_KERNEL_MASS_MATRIX, [(n, n)]), (K.DRM_KERNEL_BIAS, [(n, None)]), (K.DRM_KERNEL_GRAVITY, [(n, None)]),
            (K.DRM_KERNEL_POINT_POSITIONS, [(3, npt)]), (K.DRM_KERNEL_LINK_POSES, [(12, n)]),
            (K.DRM_KERNEL_COM, [(3, None)]), (K.DRM_KERNEL_COM_JACOBIAN, [(3, n)]),
            (K.DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, [(3, None)]), (K.DRM_KERNEL_JACOBIANS, [(6 * npt, n)]),
            (K.DRM_KERNEL_DYNAMICS, [(n, n), (n, None), (n, None), (6 * npt, n)]),
        ):
            if lib.drm_find_kernel(self._m, kind, -1) >= 0:
                # the compiled call's results: point_positions as C wrote it ((npoints, 3) in C
                # order), the Jacobians as (npoints, 6, nv)
                res = {K.DRM_KERNEL_JACOBIANS: [(npt, 6, n)], K.DRM_KERNEL_POINT_POSITIONS: [(npt, 3)],
                       K.DRM_KERNEL_DYNAMICS: [(n, n), (n,), (n,), (npt, 6, n)]}.get(kind)
                self._kern[kind] = _Kernel(self, kind, -1, shapes, res, raw=kind == K.DRM_KERNEL_POINT_POSITIONS)
        self._kM, self._kh, self._kg = (self._kern.get(k) for k in (K.DRM_KERNEL_MASS_MATRIX, K.DRM_KERNEL_BIAS,
                                                                    K.DRM_KERNEL_GRAVITY))
        # per point; None where the table has no such kernel (a call then raises DrmError, as before)
        self._jac = [self._point_kernel(K.DRM_KERNEL_JACOBIAN, i, [(6, n)]) for i in range(npt)]
        self._jdqd = [self._point_kernel(K.DRM_KERNEL_JACOBIAN_DOT_QDOT, i, [(6, None)]) for i in range(npt)]
        # the compiled single calls, by kind and by point name (None: the general path, which raises)
        self._f = {kind: kr.run for kind, kr in self._kern.items()}
        self._fM, self._fh, self._fg = (self._f.get(k, _none) for k in (K.DRM_KERNEL_MASS_MATRIX, K.DRM_KERNEL_BIAS,
                                                                       K.DRM_KERNEL_GRAVITY))
        self._fjac = {p: kr.run for p, kr in zip(self.points, self._jac) if kr is not None}
        self._fjdqd = {p: kr.run for p, kr in zip(self.points, self._jdqd) if kr is not None}

    def _point_kernel(self, kind: int, point: int, shapes):
        return _Kernel(self, kind, point, shapes) if lib.drm_find_kernel(self._m, kind, point) >= 0 else None

    def __repr__(self) -> str:
        return f"Model({self.name!r}, nv={self.nv}, points={self.points})"

    # kernel plumbing
    def point_index(self, point) -> int:
        i = self._point_ix.get(point) if isinstance(point, str) else None
        if i is not None:
            return i
        if isinstance(point, (int, np.integer)) and not isinstance(point, bool):
            if 0 <= point < len(self.points):
                return int(point)
            raise ValueError(f"point: index {point} out of range 0..{len(self.points) - 1}")
        raise ValueError(f"point: unknown point {point!r}; points are {self.points}")

    def _kernel(self, kind: int) -> _Kernel:
        kr = self._kern.get(kind)
        if kr is None:
            raise DrmError(lib.DRM_ERR_NOT_FOUND, f"{self.name}: kernel kind {kind}")
        return kr

    def _inputs(self, q, qd, n_in: int):
        """(q, qd or None, batch size or None): checked C-contiguous float64 inputs."""
        nv = self.nv
        a = _arr(q, "q")
        sh = a.shape
        if sh == (nv,):
            nb = None
        elif len(sh) == 2 and sh[1] == nv:
            nb = sh[0]
        else:
            raise ValueError(f"q: expected shape ({nv},) or (N, {nv}), got {sh}")
        if n_in == 1:
            return a, None, nb
        b = _arr(qd, "qd")
        if b.shape != sh:
            raise ValueError(f"qd: expected shape {sh} (as q), got {b.shape}")
        return a, b, nb

    def _run(self, kr: _Kernel, q, qd=None, out=None):
        """The kernel's outputs at q (and qd), single or batched, each shaped (rows, cols) (a
        vector: (rows,)), with a leading N for a batch; column-major results are transposed views."""
        if kr is None:
            raise DrmError(lib.DRM_ERR_NOT_FOUND, f"{self.name}: no such kernel")
        if out is None:
            # the compiled batch (exact (N, nv) inputs, N >= 1; the GIL released around its C loop):
            # C's storage of each output, made the views below make
            st = kr.batch(q) if kr.n_in == 1 else kr.batch(q, qd)
            if st is not None:
                res = [x if c is None else x.transpose(0, 2, 1) for x, (_, c) in zip(st, kr.shapes)]
                return res[0] if len(res) == 1 else tuple(res)
        a, b, nb = self._inputs(q, qd, kr.n_in)
        count = 1 if nb is None else nb
        shapes = kr.shapes
        single = len(shapes) == 1
        if out is not None and single:
            out = (out,)
        elif out is not None and (not isinstance(out, tuple) or len(out) != len(shapes)):
            raise ValueError(f"out: expected a tuple of {len(shapes)} arrays")
        results, stores, copies = [], [], []
        chk = None
        for i, (r, c) in enumerate(shapes):
            name = "out" if single else f"out[{i}]"
            # C writes column-major (r x c) blocks: C-order (c, r) storage, its transpose the result
            shape = ((r,) if c is None else (r, c)) if nb is None else ((nb, r) if c is None else (nb, r, c))
            o = None if out is None else out[i]
            if o is None:
                st = np.empty((r,) if c is None else (c, r)) if nb is None else np.empty((nb, r) if c is None else (nb, c, r))
                res = st if c is None else (st.T if nb is None else st.transpose(0, 2, 1))
            else:
                # the caller's arrays too: a strided one was copied, but an out over it is still refused
                if chk is None:
                    # the arrays C reads, and the caller's own where a strided one was copied
                    chk = (a, b) + tuple(x for x in (q, qd) if isinstance(x, _ND) and x is not a and x is not b)
                o = _check_out(o, shape, name, chk)
                st = o if c is None else (o.T if nb is None else o.transpose(0, 2, 1))
                res = o
                if not st.flags.c_contiguous:
                    # another layout: computed apart, then copied in
                    st = np.empty(st.shape)
                    copies.append((o, st if c is None else (st.T if nb is None else st.transpose(0, 2, 1))))
            stores.append(st)
            results.append(res)
        pool = self._pool
        try:
            ctx = pool.pop()
        except IndexError:
            ctx = _Context(self)
        try:
            ins, outs = ctx.ins, ctx.outs
            pa = _dp(a)
            ins[0] = pa
            if b is not None:
                pb = _dp(b)
                ins[1] = pb
            keep = [_dp(s) for s in stores]
            for i, p in enumerate(keep):
                outs[i] = p
            st = lib.drm_kernel_eval_batch(self._m, ctx.wk, kr.k, count, ins, outs, ctx.failed)
            failed = ctx.failed[0]
        finally:
            pool.append(ctx)
        if st != 0:
            self._raise(st, kr.label, (("q", a), ("qd", b)), failed if nb is not None else -1)
        for o, res in copies:
            o[...] = res
        if nb is None and out is None:
            # one configuration's results in C order, as the compiled single call returns them
            results = [np.ascontiguousarray(r) for r in results]
        return results[0] if single else tuple(results)

    def _eval(self, kind: int, point: int, inputs: list, shapes: list) -> list:
        """The kernel of ``kind`` (and ``point``) at inputs [q] or [q, qd] (nv,) each, with outputs
        of ``shapes`` as C-order arrays: the raw kernel call (tests/test_codegen.py compares it to
        CasADi)."""
        k = lib.drm_find_kernel(self._m, kind, point)
        if k < 0:
            raise DrmError(k, f"{self.name}: kernel kind {kind}")
        nv, npt = self.nv, len(self.points)
        # every input is (nv,) but the adjoint kernel's weights: M's (nv nv) and every J's (6 np nv)
        sizes = ([nv, nv * nv, 6 * npt * nv] if kind == lib.DRM_KERNEL_MASS_JACOBIANS_ADJ else [nv, nv])
        ins = [as_input(x, ("q", "qd")[i] if sizes[i] == nv else f"in[{i}]", (sizes[i],))
               for i, x in enumerate(inputs)]
        outs = [np.zeros(s[::-1]) for s in shapes]  # column-major = transposed C order
        pin = ffi.new("double *[]", [_dp(a) for a in ins])
        pout = ffi.new("double *[]", [_dp(o) for o in outs])
        ctx = self._pool.pop() if self._pool else _Context(self)
        try:
            st = lib.drm_kernel_eval_batch(self._m, ctx.wk, k, 1, pin, pout, ffi.NULL)
        finally:
            self._pool.append(ctx)
        _check(st, f"{self.name}: {ffi.string(self._m.kernels[k].name).decode()}")
        return [o.T.copy() if o.ndim == 2 else o for o in outs]

    @staticmethod
    def _raise(st, where, named, failed):
        if st == lib.DRM_ERR_NONFINITE:
            raise _finite_error(named, failed, where)
        if st == lib.DRM_ERR_OVERLAP:
            raise ValueError("out: shares memory with an input or another output")
        at = f" at batch item {failed}" if failed >= 0 else ""
        raise DrmError(st, where + at)

    # each method first tries its compiled single call (exact inputs, no out): None sends it on to
    # the general path, _run, which converts, checks and raises
    def mass_matrix(self, q, out=None) -> np.ndarray:
        """M(q): (nv, nv) joint-space inertia [kg m^2]; Q (N, nv) -> (N, nv, nv)."""
        if out is None:
            r = self._fM(q)
            if r is not None:
                return r
        return self._run(self._kM, q, None, out)

    def bias(self, q, qd, out=None) -> np.ndarray:
        """h(q, q'): (nv,) Coriolis and centrifugal forces; (N, nv) for a batch."""
        if out is None:
            r = self._fh(q, qd)
            if r is not None:
                return r
        return self._run(self._kh, q, qd, out)

    def gravity(self, q, out=None) -> np.ndarray:
        """g(q): (nv,) gravity forces (M q'' + h + g + D q' = tau); (N, nv) for a batch."""
        if out is None:
            r = self._fg(q)
            if r is not None:
                return r
        return self._run(self._kg, q, None, out)

    def forward_kinematics(self, q) -> dict[str, np.ndarray]:
        """World positions (3,) of every named point [m] ((N, 3) for a batch)."""
        P = self.point_positions(q)
        return {name: P[..., i, :] for i, name in enumerate(self.points)}

    def point_positions(self, q, out=None) -> np.ndarray:
        """(npoints, 3) world positions of the named points, in ``self.points`` order [m];
        (N, npoints, 3) for a batch."""
        # C's column-major (3 x npoints) is the C-order (npoints, 3) result: no transpose
        kr = self._kernel(lib.DRM_KERNEL_POINT_POSITIONS)
        if out is None:
            r = kr.run(q)
            if r is not None:
                return r
            P = self._run(kr, q).swapaxes(-1, -2)
            return P if P.ndim == 3 else np.ascontiguousarray(P)
        if not isinstance(out, np.ndarray):
            raise ValueError(f"out: expected a numpy array, got {type(out).__name__}")
        self._run(kr, q, None, out.swapaxes(-1, -2))
        return out

    def link_poses(self, q) -> np.ndarray:
        """(nv, 4, 4) world poses of joint i's child link (homogeneous transforms); (N, nv, 4, 4)."""
        raw = self._run(self._kernel(lib.DRM_KERNEL_LINK_POSES), q)
        raw = raw if raw.ndim == 3 else raw[None]
        T = np.zeros((raw.shape[0], self.nv, 4, 4))
        T[:, :, :3, 3] = raw[:, :3].transpose(0, 2, 1)
        # R stored column-major
        T[:, :, :3, :3] = raw[:, 3:].transpose(0, 2, 1).reshape(raw.shape[0], self.nv, 3, 3).transpose(0, 1, 3, 2)
        T[:, :, 3, 3] = 1.0
        return T if np.ndim(q) == 2 else T[0]

    @staticmethod
    def _rows(rows) -> Optional[list[int]]:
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

    _ROW_CACHE: dict = {}

    @classmethod
    def _row_index(cls, rows):
        """_rows(rows) as an index: a slice (a view) for consecutive rows, else the list; cached per
        hashable ``rows``."""
        try:
            return cls._ROW_CACHE[rows]
        except (KeyError, TypeError):
            pass
        r = cls._rows(rows)
        ix = slice(r[0], r[-1] + 1) if r == list(range(r[0], r[-1] + 1)) else r
        try:
            if len(cls._ROW_CACHE) < 256 and not isinstance(rows, np.ndarray):
                cls._ROW_CACHE[rows] = ix
        except TypeError:
            pass
        return ix

    def jacobian(self, q, point, rows=None, out=None) -> np.ndarray:
        """J of a named point: (6, nv) rows [vx vy vz wx wy wz] in world-aligned axes at the point,
        or only ``rows`` (e.g. "xy" or [0, 1]); (N, 6, nv) for a batch. With ``rows``, ``out`` has
        the selected rows' shape."""
        if out is None and type(point) is str:
            f = self._fjac.get(point)
            if f is not None:
                J = f(q)
                if J is not None:
                    return J if rows is None else J[self._row_index(rows)]
        i = self._point_ix.get(point) if type(point) is str else None
        kr = self._jac[self.point_index(point) if i is None else i]
        if rows is None:
            return self._run(kr, q, None, out)
        ix = self._row_index(rows)
        J = self._run(kr, q)[..., ix, :]
        if out is not None:
            out = _check_out(out, J.shape, "out", (np.asarray(q),))
            out[...] = J
            return out
        return J

    def jacobians(self, q, out=None) -> np.ndarray:
        """Every named point's Jacobian in one call: (npoints, 6, nv), point i = ``points[i]``;
        (N, npoints, 6, nv) for a batch."""
        n, npt = self.nv, len(self.points)
        kr = self._kernel(lib.DRM_KERNEL_JACOBIANS)
        if out is None:
            J = kr.run(q)
            if J is not None:
                return J
        if out is not None:
            J = self.jacobians(q)
            o = _check_out(out, J.shape, "out", (np.asarray(q),))
            flat = _view_as(o, J.shape[:-3] + (6 * npt, n))
            if flat is None:
                o[...] = J  # a layout C cannot write: copied
                return o
            self._run(kr, q, None, flat)
            return o
        J = self._run(kr, q)
        return J.reshape(J.shape[:-2] + (npt, 6, n))

    def jacobian_dot_qdot(self, q, qd, point, rows=None, out=None) -> np.ndarray:
        """J'(q, q') q' of a named point (6,), or only ``rows``; (N, 6) for a batch."""
        if out is None and type(point) is str:
            f = self._fjdqd.get(point)
            if f is not None:
                a = f(q, qd)
                if a is not None:
                    return a if rows is None else a[self._row_index(rows)]
        i = self._point_ix.get(point) if type(point) is str else None
        kr = self._jdqd[self.point_index(point) if i is None else i]
        if rows is None:
            return self._run(kr, q, qd, out)
        a = self._run(kr, q, qd)[..., self._row_index(rows)]
        if out is not None:
            out = _check_out(out, a.shape, "out", (np.asarray(q), np.asarray(qd)))
            out[...] = a
            return out
        return a

    def com(self, q, out=None) -> np.ndarray:
        """Whole-body centre of mass (3,) [m], world; (N, 3) for a batch."""
        kr = self._kernel(lib.DRM_KERNEL_COM)
        if out is None:
            r = kr.run(q)
            if r is not None:
                return r
        return self._run(kr, q, None, out)

    def com_jacobian(self, q, out=None) -> np.ndarray:
        """dc/dq (3, nv); (N, 3, nv) for a batch."""
        kr = self._kernel(lib.DRM_KERNEL_COM_JACOBIAN)
        if out is None:
            r = kr.run(q)
            if r is not None:
                return r
        return self._run(kr, q, None, out)

    def com_jacobian_dot_qdot(self, q, qd, out=None) -> np.ndarray:
        """Jc' q' (3,); (N, 3) for a batch."""
        kr = self._kernel(lib.DRM_KERNEL_COM_JACOBIAN_DOT_QDOT)
        if out is None:
            r = kr.run(q, qd)
            if r is not None:
                return r
        return self._run(kr, q, qd, out)

    def dynamics(self, q, qd, out=None):
        """(M, h, g, J) in one call; J is (npoints, 6, nv); each with a leading N for a batch.
        ``out``: a tuple (M, h, g, J) of arrays of those shapes (e.g. a previous result)."""
        n, npt = self.nv, len(self.points)
        if out is not None:
            if not isinstance(out, tuple) or len(out) != 4:
                raise ValueError("out: expected a tuple (M, h, g, J) of 4 arrays")
            Jo = out[3]
            if not isinstance(Jo, np.ndarray) or Jo.shape[-3:] != (npt, 6, n):
                raise ValueError(f"out[3]: expected shape (..., {npt}, 6, {n}), got "
                                 f"{getattr(Jo, 'shape', type(Jo).__name__)}")
            flat = _view_as(Jo, Jo.shape[:-3] + (6 * npt, n))
            if flat is None:
                raise ValueError("out[3]: a layout that cannot be written in place; pass a previous result")
            M, h, g, _ = self._run(self._kernel(lib.DRM_KERNEL_DYNAMICS), q, qd, out[:3] + (flat,))
            return M, h, g, Jo
        kr = self._kernel(lib.DRM_KERNEL_DYNAMICS)
        r = kr.run(q, qd)
        if r is not None:
            return r
        M, h, g, J = self._run(kr, q, qd)
        return M, h, g, J.reshape(J.shape[:-2] + (npt, 6, n))

    def reconfiguration_map(self, Q, point_j, point_n, rows_j="xy", rows_n="xy", rtol=DEFAULT_RTOL) -> dict:
        """DRMM and RMM of ``point_j`` under the hand task on ``point_n`` at every row of Q
        (count, nv), computed in one C loop. Returns arrays drmm, rmm (count,), rank_drm, rank_rme
        (count,) and sv_drm, sv_rme (count, min(m, nv))."""
        Qa = _matrix(Q, "Q")
        if Qa.shape[1] != self.nv:
            raise ValueError(f"Q: expected shape (count, {self.nv}), got {Qa.shape}")
        rj, rn = self._rows(rows_j), self._rows(rows_n)
        for name, rows in (("rows_j", rj), ("rows_n", rn)):
            if len(rows) > 6:
                raise ValueError(f"{name}: at most 6 rows of a point's 6-row Jacobian, got {len(rows)}")
        spec = ffi.new("drm_map_spec *")
        spec.point_j, spec.point_n = self.point_index(point_j), self.point_index(point_n)
        spec.m, spec.k = len(rj), len(rn)
        for i, r in enumerate(rj):
            spec.rows_j[i] = r
        for i, r in enumerate(rn):
            spec.rows_n[i] = r
        spec.rtol = _rtol(rtol)
        count = Qa.shape[0]
        p = min(len(rj), self.nv)
        out = {
            "drmm": np.zeros(count),
            "rmm": np.zeros(count),
            "rank_drm": np.zeros(count, dtype=np.intc),
            "rank_rme": np.zeros(count, dtype=np.intc),
            "sv_drm": np.zeros((count, p)),
            "sv_rme": np.zeros((count, p)),
        }
        nwork = lib.drm_map_work_size(self._m, spec)
        work = _work(nwork)
        failed = ffi.new("int *")
        Qc = np.ascontiguousarray(Qa)  # row c = configuration c = column c of the (nv x count) C matrix
        pool = self._pool
        try:
            ctx = pool.pop()
        except IndexError:
            ctx = _Context(self)
        try:
            st = lib.drm_reconfiguration_map(
            self._m, ctx.wk, spec, count, _ptr(Qc), _wptr(out["drmm"]), _wptr(out["rmm"]),
            ffi.from_buffer("int[]", out["rank_drm"], require_writable=True),
            ffi.from_buffer("int[]", out["rank_rme"], require_writable=True),
            _wptr(out["sv_drm"]), _wptr(out["sv_rme"]), failed, _wptr(work), nwork,
            )
        finally:
            pool.append(ctx)
        if st != lib.DRM_OK:
            raise DrmError(st, f"reconfiguration_map at configuration {failed[0]}")
        return out




# -- linear algebra ---------------------------------------------------------------------------------
def cholesky(A) -> np.ndarray:
    """Lower-triangular L with A = L L^T; A (n, n) symmetric positive definite."""
    a = _matrix(A, "A")
    n = a.shape[0]
    if a.shape != (n, n):
        raise ValueError(f"A: expected a square matrix, got {a.shape}")
    L = _out(n, n)
    _check(lib.drm_cholesky(n, _ptr(_fortran(a)), _wptr(L)), "drm_cholesky")
    return _back(L)


def _mat2(A, name: str):
    """(array, batch size or None, rows, cols) of a matrix argument: (m, n), or (N, m, n)."""
    a = _arr(A, name)
    nd = a.ndim
    if nd == 2:
        return a, None, a.shape[0], a.shape[1]
    if nd == 3:
        return a, a.shape[0], a.shape[1], a.shape[2]
    raise ValueError(f"{name}: expected a 2-D matrix (or 3-D: a batch of them), got {nd}-D")


def _lead(nb):
    return () if nb is None else (nb,)


def _status(st, fn: str, named, failed: int, nb):
    """Raise for a batch call's status: named errors for non-finite inputs and an asymmetric M."""
    f = failed if nb is not None else -1
    if st == lib.DRM_ERR_NONFINITE:
        raise _finite_error(named, f, fn)
    if st == lib.DRM_ERR_DOMAIN and fn in ("drm_dme_batch", "drm_drme_batch"):
        at = f" (batch item {failed})" if f >= 0 else ""
        raise ValueError(f"M: must be symmetric (to 1e-12 of its largest entry){at}")
    if st == lib.DRM_ERR_OVERLAP:
        raise ValueError("out: shares memory with an input")
    raise DrmError(st, fn + (f" at batch item {failed}" if f >= 0 else ""))


def _nonempty(name, m, n):
    if m == 0 or n == 0:
        raise ValueError(f"{name}: dimensions out of range (an empty matrix)")


def svd(A):
    """Thin SVD by one-sided Jacobi: (U (m, p), s (p,), V (n, p)) with A = U diag(s) V^T;
    A (N, m, n) gives each with a leading N."""
    r = _fc_svd(A)
    if r is not None:
        return r
    a, nb, m, n = _mat2(A, "A")
    _nonempty("A", m, n)
    p = min(m, n)
    key = ("svd", m, n)
    w = _take_work(key, lib.drm_svd_batch_work_size, m, n)
    (U, s, V), (pU, ps, pV) = _outs(w, nb, ((m, p), (p,), (n, p)))
    st = lib.drm_svd_batch(m, n, 1 if nb is None else nb, _fb("double[]", a), pU, ps, pV, w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        U, s, V = U.copy(), s.copy(), V.copy()
    _give_work(key, w)
    if st:
        _status(st, "drm_svd_batch", (("A", a),), failed, nb)
    return U, s, V


# pinv and nullspace_projector have the same shape but different C calls and outputs; they are
# kept apart on purpose: one shared helper measured 0.1-0.4 us more a single call (an extra frame
# and the unpacking of its arguments), which is a tenth to a quarter of their overhead over C.
def pinv(A, rtol=DEFAULT_RTOL, out=None):
    """(A+ (n, m), rank) with singular values <= rtol * s_max treated as zero; A (N, m, n) gives
    (N, n, m) and ranks (N,). ``out``: an array for A+ (float64, A+'s shape, writable, C-contiguous)."""
    if out is None:
        r = _fc_pinv(A, rtol)
        if r is not None:
            return r
    a, nb, m, n = _mat2(A, "A")
    _nonempty("A", m, n)
    r = _rtol_fast(rtol)
    Ap = np.empty(_lead(nb) + (n, m)) if out is None else _check_out_c(out, _lead(nb) + (n, m), a)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("pinv", m, n)
    w = _take_work(key, lib.drm_pinv_batch_work_size, m, n)
    st = lib.drm_pinv_batch(m, n, 1 if nb is None else nb, _fb("double[]", a), r, _fb("double[]", Ap),
                            w.rank if nb is None else _fb("int[]", ranks), w.failed, w.w, w.n)
    failed, rank = w.failed[0], w.rank[0]
    _give_work(key, w)
    if st:
        _status(st, "drm_pinv_batch", (("A", a),), failed, nb)
    return Ap, (int(rank) if nb is None else ranks)


def nullspace_projector(B, rtol=DEFAULT_RTOL, out=None):
    """(I - B+ B (n, n), rank of B); B (N, k, n) gives (N, n, n) and ranks (N,). ``out``: as pinv's."""
    if out is None:
        r = _fc_proj(B, rtol)
        if r is not None:
            return r
    b, nb, k, n = _mat2(B, "B")
    _nonempty("B", k, n)
    r = _rtol_fast(rtol)
    P = np.empty(_lead(nb) + (n, n)) if out is None else _check_out_c(out, _lead(nb) + (n, n), b)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("proj", k, n)
    w = _take_work(key, lib.drm_nullspace_projector_batch_work_size, k, n)
    st = lib.drm_nullspace_projector_batch(k, n, 1 if nb is None else nb, _fb("double[]", b), r, _fb("double[]", P),
                                           w.rank if nb is None else _fb("int[]", ranks), w.failed, w.w, w.n)
    failed, rank = w.failed[0], w.rank[0]
    _give_work(key, w)
    if st:
        _status(st, "drm_nullspace_projector_batch", (("B", b),), failed, nb)
    return P, (int(rank) if nb is None else ranks)


def _check_out_c(out, shape, *inputs):
    o = _check_out(out, shape, "out", inputs)
    if not o.flags.c_contiguous:
        raise ValueError("out: must be C-contiguous")
    return o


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


def _ell_out(nb, w: _Scratch):
    return w.ell if nb is None else ffi.new("drm_ellipsoid[]", nb)


def _rank_ptr(nb, w: _Scratch, ranks):
    return w.rank if nb is None else _fb("int[]", ranks)


def _ellipsoid(A, s, axes, ell, nb, offset=None, task=None) -> Ellipsoid:
    """The Ellipsoid of a call: ``ell`` the C struct(s), ``task`` the task rank (an int, or the
    batch's array)."""
    if nb is None:
        e = ell[0]
        return Ellipsoid(A, s, axes, e.rank, e.measure, e.volume, offset, task)
    rec = np.frombuffer(ffi.buffer(ell), dtype=_ELL) if nb else np.zeros(0, dtype=_ELL)
    return Ellipsoid(A, s, axes, rec["rank"].astype(int), rec["measure"].copy(), rec["volume"].copy(), offset,
                     None if task is None else task.astype(int))





def analyze(A, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Singular values, principal axes, rank, measure and volume of a measure's matrix A (m, n),
    or of each of A (N, m, n)."""
    r = _fc_ellipsoid(A, rtol)
    if r is not None:
        return Ellipsoid(*r)
    a, nb, m, n = _mat2(A, "A")
    _nonempty("A", m, n)
    r = _rtol_fast(rtol)
    p = min(m, n)
    key = ("ell", m, n)
    w = _take_work(key, lib.drm_ellipsoid_batch_work_size, m, n)
    (s, axes), (ps, pax) = _outs(w, nb, ((p,), (m, p)))
    ell = _ell_out(nb, w)
    st = lib.drm_ellipsoid_batch(m, n, 1 if nb is None else nb, _fb("double[]", a), r, ps, pax, ell, w.failed, w.w,
                                 w.n)
    failed = w.failed[0]
    if nb is None:
        s, axes = s.copy(), axes.copy()
    e = _ellipsoid(a.copy(), s, axes, ell, nb) if st == 0 else None
    _give_work(key, w)
    if st:
        _status(st, "drm_ellipsoid_batch", (("A", a),), failed, nb)
    return e


def _task_args(M, Jj, Jn, need_jn: bool = False):
    """(M, Jj, Jn or None, batch, n, m, k) checked for shapes (C checks values and M's symmetry)."""
    if need_jn and Jn is None:
        raise ValueError("Jn: the hand task's Jacobian is required")
    if (type(M) is _ND and type(Jj) is _ND and type(Jn) is _ND and M.dtype is _F64 and Jj.dtype is _F64
            and Jn.dtype is _F64 and M.ndim == 2 and Jj.ndim == 2 and Jn.ndim == 2 and M.flags.c_contiguous
            and Jj.flags.c_contiguous and Jn.flags.c_contiguous):
        Ma, Ja, Na = M, Jj, Jn  # already what C reads (the common case)
    else:
        Ma = _arr(M, "M")
        Ja = _arr(Jj, "Jj")
        Na = None if Jn is None else _arr(Jn, "Jn")
    if Ma.ndim == 2 and Ja.ndim == 2 and (Na is None or Na.ndim == 2):
        nb = None
    else:
        arrays = (Ma, Ja) if Na is None else (Ma, Ja, Na)
        nb = _batch_of(arrays, ("M", "Jj", "Jn"), (2, 2, 2))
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
    r = _rtol_fast(rtol)
    p = min(m, n)
    key = ("dme", n, m)
    w = _take_work(key, lib.drm_dme_batch_work_size, n, m)
    (E, s, axes), (pE, ps, pax) = _outs(w, nb, ((m, n), (p,), (m, p)))
    ell = _ell_out(nb, w)
    st = lib.drm_dme_batch(n, m, 1 if nb is None else nb, _fb("double[]", Ma), _fb("double[]", Ja), r, pE, ps, pax,
                           ell, w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        E, s, axes = E.copy(), s.copy(), axes.copy()
    e = _ellipsoid(E, s, axes, ell, nb) if st == 0 else None
    _give_work(key, w)
    if st:
        _status(st, "drm_dme_batch", (("M", Ma), ("Jj", Ja)), failed, nb)
    return e


def rme(Jj, Jn, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Reconfiguration manipulability: matrix J_j (I - J_n+ J_n); Jj (m, n), Jn (k, n); or
    batches (N, m, n), (N, k, n)."""
    r = _fc_rme(Jj, Jn, rtol)
    if r is not None:
        return Ellipsoid(*r)
    Ja = _arr(Jj, "Jj")
    Na = _arr(Jn, "Jn")
    nb = None if Ja.ndim == 2 and Na.ndim == 2 else _batch_of((Ja, Na), ("Jj", "Jn"), (2, 2))
    m, n = Ja.shape[-2:]
    if Na.shape[-1] != n:
        raise ValueError(f"Jn: expected shape (k, {n}), got {Na.shape}")
    k = Na.shape[-2]
    if n == 0 or m == 0 or k == 0:
        raise ValueError("Jj, Jn: dimensions out of range (an empty matrix)")
    r = _rtol_fast(rtol)
    p = min(m, n)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("rme", n, m, k)
    w = _take_work(key, lib.drm_rme_batch_work_size, n, m, k)
    (R, s, axes), (pR, ps, pax) = _outs(w, nb, ((m, n), (p,), (m, p)))
    ell = _ell_out(nb, w)
    st = lib.drm_rme_batch(n, m, k, 1 if nb is None else nb, _fb("double[]", Ja), _fb("double[]", Na), r, pR,
                           _rank_ptr(nb, w, ranks), ps, pax, ell, w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        R, s, axes = R.copy(), s.copy(), axes.copy()
    e = _ellipsoid(R, s, axes, ell, nb, None, w.rank[0] if nb is None else ranks) if st == 0 else None
    _give_work(key, w)
    if st:
        _status(st, "drm_rme_batch", (("Jj", Ja), ("Jn", Na)), failed, nb)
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
    r = _rtol_fast(rtol)
    p = min(m, n)
    L = _lead(nb)
    if jdqd_j is None and jdqd_n is None and rnd is None:
        offset = None
        pj = pn = pr = po = ffi.NULL
        named = (("M", Ma), ("Jj", Ja), ("Jn", Na))
    else:
        extras = (jdqd_j, jdqd_n, rnd)
        if any(x is None for x in extras):
            raise ValueError("jdqd_j, jdqd_n, rnd: give all three for the offset, or none")
        aj, an, ar = (_arr(x, nm) for x, nm in zip(extras, ("jdqd_j", "jdqd_n", "rnd")))
        for x, nm, d in ((aj, "jdqd_j", m), (an, "jdqd_n", k), (ar, "rnd", k)):
            if x.shape != L + (d,):
                raise ValueError(f"{nm}: expected shape {L + (d,)}, got {x.shape}")
        named = (("M", Ma), ("Jj", Ja), ("Jn", Na), ("jdqd_j", aj), ("jdqd_n", an), ("rnd", ar))
        offset = np.empty(L + (m,))
        pj, pn, pr, po = _fb("double[]", aj), _fb("double[]", an), _fb("double[]", ar), _fb("double[]", offset)
    ranks = None if nb is None else np.empty(nb, dtype=np.intc)
    key = ("drm", n, m, k)
    w = _take_work(key, lib.drm_drme_batch_work_size, n, m, k)
    (A, s, axes), (pA, ps, pax) = _outs(w, nb, ((m, n), (p,), (m, p)))
    ell = _ell_out(nb, w)
    st = lib.drm_drme_batch(n, m, k, 1 if nb is None else nb, _fb("double[]", Ma), _fb("double[]", Ja),
                           _fb("double[]", Na), pj, pn, pr, r, pA, po, _rank_ptr(nb, w, ranks), ps, pax, ell,
                           w.failed, w.w, w.n)
    failed = w.failed[0]
    if nb is None:
        A, s, axes = A.copy(), s.copy(), axes.copy()
    e = _ellipsoid(A, s, axes, ell, nb, offset, w.rank[0] if nb is None else ranks) if st == 0 else None
    _give_work(key, w)
    if st:
        _status(st, "drm_drme_batch", named, failed, nb)
    return e


def reach(A, direction) -> float:
    """||A^T d|| for a unit direction d (m,): the ellipsoid's extent along d."""
    a = _matrix(A, "A")
    m, n = a.shape
    d = as_input(direction, "direction", (m,))
    out = ffi.new("double *")
    _check(lib.drm_reach(m, n, _ptr(_fortran(a)), _ptr(d), out), "drm_reach")
    return float(out[0])


def ellipsoid_volume(semi_axes) -> float:
    s = np.asarray(semi_axes)
    if s.ndim != 1:
        raise ValueError("semi_axes: expected a 1-D array")
    s = as_input(semi_axes, "semi_axes", s.shape)
    out = ffi.new("double *")
    _check(lib.drm_ellipsoid_volume(len(s), _ptr(s) if len(s) else ffi.NULL, out), "drm_ellipsoid_volume")
    return float(out[0])


def drmsi(weights, volumes) -> float:
    """DRMSI, eq. (24): sum of a_j V_j."""
    v = np.asarray(volumes)
    if v.ndim != 1 or v.size == 0:
        raise ValueError("volumes: expected a non-empty 1-D array")
    va = as_input(volumes, "volumes", v.shape)
    wa = as_input(weights, "weights", v.shape)
    out = ffi.new("double *")
    _check(lib.drm_drmsi(len(va), _ptr(wa), _ptr(va), out), "drm_drmsi")
    return float(out[0])


# == gradients of the measures and the null-space climb (issue 15) ===================================
# Kept in one section at the end of the module: runtime/gradient.c and runtime/climb.c underneath.
MEASURE_KINDS = {"dmm": 0, "rmm": 1, "drmm": 2}
GRADIENT_METHODS = {"auto": 0, "reverse": 1, "forward": 2, "central": 3}


def _choice(value, table: dict, name: str) -> int:
    if not isinstance(value, str) or value not in table:
        raise ValueError(f"{name}: expected one of {sorted(table)}, got {value!r}")
    return table[value]


def _map_spec(model: Model, point_j, point_n, rows_j, rows_n, rtol):
    rj, rn = model._rows(rows_j), model._rows(rows_n)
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
    spec.rtol = _rtol(rtol)
    return spec


@dataclass
class Gradient:
    """A measure and its gradient at one posture: ``grad`` (nv,) = d(measure)/dq [measure's units
    per rad], ``grad_volume`` (nv,) the ellipsoid volume's, ``rank``, ``measure``, ``volume``."""

    grad: np.ndarray
    grad_volume: np.ndarray
    rank: int
    measure: float
    volume: float


def measure_gradient(model: Model, q, point_j, point_n, rows_j="xyz", rows_n="xyz", kind="drmm", method="auto",
                     rtol=DEFAULT_RTOL) -> Gradient:
    """The exact gradient along q (nv,) [rad] of ``point_j``'s DMM, RMM or DRMM (``kind``) under
    the hand task on ``point_n`` (rows as ``Model.jacobian``; the DMM ignores the hand), by
    drm_measure_gradient. ``method``: "auto" (the adjoint kernel where the model has it),
    "reverse", "forward" (nv directional-derivative kernels) or "central" (central differences,
    step 1e-6 rad: the oracle). Where a rank changes within rounding the gradient does not exist:
    DrmError with status DRM_ERR_RANK_CHANGE."""
    if not isinstance(model, Model):
        raise ValueError(f"model: expected a bindings.Model, got {type(model).__name__}")
    qa = as_input(q, "q", (model.nv,))
    k = _choice(kind, MEASURE_KINDS, "kind")
    meth = _choice(method, GRADIENT_METHODS, "method")
    spec = _map_spec(model, point_j, point_n, rows_j, rows_n, rtol)
    nw = lib.drm_gradient_work_size(model._m, spec)
    work = _work(nw)
    g, gv = np.zeros(model.nv), np.zeros(model.nv)
    e = ffi.new("drm_ellipsoid *")
    ctx = model._pool.pop() if model._pool else _Context(model)
    try:
        st = lib.drm_measure_gradient(model._m, ctx.wk, spec, k, meth, _ptr(qa), _wptr(g), _wptr(gv), e,
                                      _wptr(work), nw)
    finally:
        model._pool.append(ctx)
    if st == lib.DRM_ERR_NOT_FOUND and method != "central":  # the points were found by _map_spec
        raise DrmError(st, f"measure_gradient: {model.name} has no gradient kernel for method={method!r} "
                           "(a looped model, python -m codegen --kernels loops, has the forward mode only; a "
                           "model without gradient kernels has neither): method='central' differentiates "
                           "numerically, or regenerate it with --kernels straight")
    _check(st, "drm_measure_gradient")
    return Gradient(g, gv, int(e.rank), float(e.measure), float(e.volume))


def _task_shapes(M, Jj, Jn, need_jn: bool = False):
    """(M, Jj, Jn or None) of one problem, checked: dtype, shape, finiteness and M's symmetry
    (drm_measure_adjoint reads M's lower triangle: an asymmetric M would be another matrix)."""
    Ma = _matrix(M, "M")
    n = Ma.shape[0]
    if Ma.shape != (n, n):
        raise ValueError(f"M: expected a square matrix, got {Ma.shape}")
    scale = float(np.max(np.abs(Ma))) if Ma.size else 0.0
    if not np.allclose(Ma, Ma.T, rtol=0.0, atol=1e-12 * scale):
        raise ValueError("M: must be symmetric (to 1e-12 of its largest entry)")
    if need_jn and Jn is None:
        raise ValueError("Jn: the hand task's Jacobian is required")
    Ja = _matrix(Jj, "Jj")
    if Ja.shape[1] != n:
        raise ValueError(f"Jj: expected shape (m, {n}), got {Ja.shape}")
    Na = None
    if Jn is not None:
        Na = _matrix(Jn, "Jn")
        if Na.shape[1] != n:
            raise ValueError(f"Jn: expected shape (k, {n}), got {Na.shape}")
    return Ma, Ja, Na


def measure_adjoint(M, Jj, Jn=None, kind="drmm", rtol=DEFAULT_RTOL) -> dict:
    """The measure's partial derivatives (drm_measure_adjoint): dw = <Mbar, dM> + <Jjbar, dJj> +
    <Jnbar, dJn> for M (n, n) SPD (ignored by the RMM), Jj (m, n), Jn (k, n) (ignored by the DMM).
    Returns Mbar (n, n), Jjbar (m, n), Jnbar (k, n) or None, rank, measure, volume."""
    k_ = _choice(kind, MEASURE_KINDS, "kind")
    Ma, Ja, Na = _task_shapes(M, Jj, Jn, need_jn=(kind != "dmm"))
    m, n = Ja.shape
    k = Na.shape[0] if Na is not None else 1
    Mb, Jb, Nb = _out(n, n), _out(m, n), _out(k, n)
    e = ffi.new("drm_ellipsoid *")
    nw = lib.drm_measure_adjoint_work_size(n, m, k)
    work = _work(nw)
    _check(lib.drm_measure_adjoint(k_, n, m, k, _ptr(_fortran(Ma)), _ptr(_fortran(Ja)),
                                   _ptr(_fortran(Na)) if Na is not None else ffi.NULL, _rtol(rtol), _wptr(Mb),
                                   _wptr(Jb), _wptr(Nb), e, _wptr(work), nw), "drm_measure_adjoint")
    return {"Mbar": _back(Mb), "Jjbar": _back(Jb), "Jnbar": _back(Nb) if kind != "dmm" else None,
            "rank": int(e.rank), "measure": float(e.measure), "volume": float(e.volume)}


Model.measure_gradient = measure_gradient


@dataclass
class Climb:
    """A null-space climb (drm_climb): ``Q`` (steps + 1, nv) the postures, row 0 the start;
    ``measure`` (steps + 1,) the measure at each; ``drift`` (steps + 1,) the held position rows'
    largest distance from where they started [m]; ``steps``."""

    Q: np.ndarray
    measure: np.ndarray
    drift: np.ndarray
    steps: int


def _held(model: Model, held) -> list[tuple[int, int]]:
    """[(point, row), ...] from [(point, rows), ...] (rows as Model.jacobian's, e.g. "xyz")."""
    if isinstance(held, tuple) and len(held) == 2 and not isinstance(held[0], tuple):
        held = [held]
    try:
        pairs = list(held)
    except TypeError:
        raise ValueError(f"held: expected [(point, rows), ...], got {held!r}") from None
    out = []
    for item in pairs:
        if not isinstance(item, (tuple, list)) or len(item) != 2:
            raise ValueError(f"held: expected (point, rows) pairs, got {item!r}")
        p = model.point_index(item[0])
        out += [(p, r) for r in model._rows(item[1])]
    if not 1 <= len(out) <= lib.DRM_CLIMB_MAX_HELD:
        raise ValueError(f"held: 1..{lib.DRM_CLIMB_MAX_HELD} rows in all, got {len(out)}")
    return out


def _positive(x, name: str, allow_zero: bool = False) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: expected a number, got {x!r}")
    v = float(x)
    if not np.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise ValueError(f"{name}: must be finite and {'>= 0' if allow_zero else '> 0'}, got {x!r}")
    return v


def climb(model: Model, q0, point_j, point_n, held=None, rows_j="xyz", rows_n="xyz", kind="drmm", gain=1.0,
          max_step=0.02, min_step=1e-7, limit_margin=1e-3, iterations=500, rtol=DEFAULT_RTOL) -> Climb:
    """Climb ``point_j``'s measure (``kind``, under the hand task on ``point_n``, rows as in
    measure_gradient) from q0 (nv,) [rad, within the joint limits] by dq = gain (I - J_h+ J_h)
    grad, J_h the rows ``held`` ([(point, rows), ...]; default: point_n's rows_n) kept still,
    joint limits respected (drm_climb in runtime/climb.c; drm.h says what a step does). Steps
    are capped at max_step [rad]; a step that lowers the measure is undone and the cap halved;
    the climb stops below min_step [rad] or after ``iterations``."""
    if not isinstance(model, Model):
        raise ValueError(f"model: expected a bindings.Model, got {type(model).__name__}")
    qa = as_input(q0, "q0", (model.nv,))
    k = _choice(kind, MEASURE_KINDS, "kind")
    spec = _map_spec(model, point_j, point_n, rows_j, rows_n, rtol)
    pairs = _held(model, held if held is not None else [(point_n, rows_n)])
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or not 0 <= iterations <= 10**7:
        raise ValueError(f"iterations: expected an integer 0..10^7, got {iterations!r}")
    p = ffi.new("drm_climb_params *")
    p.kind, p.nheld = k, len(pairs)
    for i, (pt, r) in enumerate(pairs):
        p.held_point[i], p.held_row[i] = pt, r
    p.gain = _positive(gain, "gain")
    p.max_step = _positive(max_step, "max_step")
    p.min_step = _positive(min_step, "min_step", allow_zero=True)
    p.limit_margin = _positive(limit_margin, "limit_margin", allow_zero=True)
    p.iterations = int(iterations)
    lo = np.array([model._m.lower[i] for i in range(model.nv)])
    hi = np.array([model._m.upper[i] for i in range(model.nv)])
    if np.any(qa < lo) or np.any(qa > hi):
        raise ValueError("q0: outside the joint limits")
    n = int(iterations) + 1
    Q, meas, drift = np.zeros((n, model.nv)), np.zeros(n), np.zeros(n)
    steps = ffi.new("int *")
    nw = lib.drm_climb_work_size(model._m, spec, p)
    work = _work(nw)
    ctx = model._pool.pop() if model._pool else _Context(model)
    try:
        st = lib.drm_climb(model._m, ctx.wk, spec, p, _ptr(qa), _wptr(Q), _wptr(meas), _wptr(drift), steps,
                           _wptr(work), nw)
    finally:
        model._pool.append(ctx)
    _check(st, "drm_climb")
    s = int(steps[0])
    return Climb(Q[:s + 1].copy(), meas[:s + 1].copy(), drift[:s + 1].copy(), s)


Model.climb = climb
