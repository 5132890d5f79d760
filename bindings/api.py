"""The numpy-facing API over the C runtime.

Every array argument is checked before a pointer crosses into C: it must be a real float64 array
(float32, ints, bools or objects are refused, not converted silently), of the exact shape stated,
and finite. Non-contiguous arrays are copied. A violation raises ``ValueError`` naming the
argument; a C status other than DRM_OK raises ``DrmError`` carrying the C message.

Matrices are returned as ordinary (row-major) numpy arrays; the C side is column-major and the
conversion happens here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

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


# -- the models -------------------------------------------------------------------------------------
def available_models() -> list[str]:
    return sorted(
        name[len("drm_model_"):-len("_get")] for name in dir(lib) if name.startswith("drm_model_") and name.endswith("_get")
    )


class Model:
    """A generated model (read-only table in C) with its own workspace.

    Not thread-safe: use one Model per thread (they share the read-only table)."""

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
        nbytes = lib.drm_work_size(self._m)
        if nbytes == 0:
            raise DrmError(lib.DRM_ERR_KERNEL, f"{name}: work size")
        self._buf = ffi.new("char[]", nbytes)
        self._wk = ffi.new("drm_work *")
        _check(lib.drm_work_init(self._wk, self._m, self._buf, nbytes), f"{name}: drm_work_init")
        self.nv = int(self._m.nv)
        self.points = [ffi.string(self._m.point_names[i]).decode() for i in range(self._m.npoints)]
        self.joint_names = [ffi.string(self._m.joint_names[i]).decode() for i in range(self.nv)]
        self.damping = np.array([self._m.damping[i] for i in range(self.nv)])
        self.gravity_vector = np.array([self._m.gravity[i] for i in range(3)])
        self.total_mass = float(self._m.total_mass)
        self.description_sha256 = ffi.string(self._m.description_sha256).decode()

    def __repr__(self) -> str:
        return f"Model({self.name!r}, nv={self.nv}, points={self.points})"

    # kernel plumbing
    def point_index(self, point) -> int:
        if isinstance(point, (int, np.integer)) and not isinstance(point, bool):
            if 0 <= point < len(self.points):
                return int(point)
            raise ValueError(f"point: index {point} out of range 0..{len(self.points) - 1}")
        if isinstance(point, str) and point in self.points:
            return self.points.index(point)
        raise ValueError(f"point: unknown point {point!r}; points are {self.points}")

    def _eval(self, kind: int, point: int, inputs: list[np.ndarray], shapes: list[tuple]) -> list[np.ndarray]:
        k = lib.drm_find_kernel(self._m, kind, point)
        if k < 0:
            raise DrmError(k, f"{self.name}: kernel kind {kind}")
        outs = [np.zeros(s[::-1], dtype=np.float64) for s in shapes]  # column-major = transposed C order
        ins = ffi.new("double *[]", [_ptr(a) for a in inputs])
        outp = ffi.new("double *[]", [_wptr(o) for o in outs])
        _check(lib.drm_kernel_eval(self._m, self._wk, k, ffi.cast("const double *const *", ins), outp),
               f"{self.name}: {ffi.string(self._m.kernels[k].name).decode()}")
        return [o.T.copy() if o.ndim == 2 else o for o in outs]

    def _q(self, q, name="q"):
        return as_input(q, name, (self.nv,))

    def mass_matrix(self, q) -> np.ndarray:
        """M(q): (nv, nv) joint-space inertia [kg m^2]."""
        return self._eval(lib.DRM_KERNEL_MASS_MATRIX, -1, [self._q(q)], [(self.nv, self.nv)])[0]

    def bias(self, q, qd) -> np.ndarray:
        """h(q, q'): (nv,) Coriolis and centrifugal forces."""
        return self._eval(lib.DRM_KERNEL_BIAS, -1, [self._q(q), self._q(qd, "qd")], [(self.nv,)])[0]

    def gravity(self, q) -> np.ndarray:
        """g(q): (nv,) gravity forces (M q'' + h + g + D q' = tau)."""
        return self._eval(lib.DRM_KERNEL_GRAVITY, -1, [self._q(q)], [(self.nv,)])[0]

    def forward_kinematics(self, q) -> dict[str, np.ndarray]:
        """World positions (3,) of every named point [m]."""
        P = self.point_positions(q)
        return {name: P[i] for i, name in enumerate(self.points)}

    def point_positions(self, q) -> np.ndarray:
        """(npoints, 3) world positions of the named points, in ``self.points`` order [m]."""
        P = self._eval(lib.DRM_KERNEL_POINT_POSITIONS, -1, [self._q(q)], [(3, len(self.points))])[0]
        return P.T.copy()

    def link_poses(self, q) -> np.ndarray:
        """(nv, 4, 4) world poses of joint i's child link (homogeneous transforms)."""
        raw = self._eval(lib.DRM_KERNEL_LINK_POSES, -1, [self._q(q)], [(12, self.nv)])[0]
        T = np.zeros((self.nv, 4, 4))
        T[:, :3, 3] = raw[:3].T
        T[:, :3, :3] = raw[3:].T.reshape(self.nv, 3, 3).transpose(0, 2, 1)  # R stored column-major
        T[:, 3, 3] = 1.0
        return T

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

    def jacobian(self, q, point, rows=None) -> np.ndarray:
        """J of a named point: (6, nv) rows [vx vy vz wx wy wz] in world-aligned axes at the point,
        or only ``rows`` (e.g. "xy" or [0, 1])."""
        i = self.point_index(point)
        J = self._eval(lib.DRM_KERNEL_JACOBIAN, i, [self._q(q)], [(6, self.nv)])[0]
        r = self._rows(rows)
        return J if r is None else J[r]

    def jacobians(self, q) -> np.ndarray:
        """Every named point's Jacobian in one call: (npoints, 6, nv), point i = ``points[i]``."""
        n, npt = self.nv, len(self.points)
        J = self._eval(lib.DRM_KERNEL_JACOBIANS, -1, [self._q(q)], [(6 * npt, n)])[0]
        return J.reshape(npt, 6, n)

    def jacobian_dot_qdot(self, q, qd, point, rows=None) -> np.ndarray:
        """J'(q, q') q' of a named point (6,), or only ``rows``."""
        i = self.point_index(point)
        a = self._eval(lib.DRM_KERNEL_JACOBIAN_DOT_QDOT, i, [self._q(q), self._q(qd, "qd")], [(6,)])[0]
        r = self._rows(rows)
        return a if r is None else a[r]

    def com(self, q) -> np.ndarray:
        return self._eval(lib.DRM_KERNEL_COM, -1, [self._q(q)], [(3,)])[0]

    def com_jacobian(self, q) -> np.ndarray:
        return self._eval(lib.DRM_KERNEL_COM_JACOBIAN, -1, [self._q(q)], [(3, self.nv)])[0]

    def com_jacobian_dot_qdot(self, q, qd) -> np.ndarray:
        return self._eval(lib.DRM_KERNEL_COM_JACOBIAN_DOT_QDOT, -1, [self._q(q), self._q(qd, "qd")], [(3,)])[0]

    def dynamics(self, q, qd):
        """(M, h, g, J) in one call; J is (npoints, 6, nv)."""
        n, npt = self.nv, len(self.points)
        M, h, g, J = self._eval(
            lib.DRM_KERNEL_DYNAMICS, -1, [self._q(q), self._q(qd, "qd")], [(n, n), (n,), (n,), (6 * npt, n)]
        )
        return M, h, g, J.reshape(npt, 6, n)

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
        nwork = lib.drm_map_work(self._m, spec)
        work = _work(nwork)
        failed = ffi.new("int *")
        Qc = np.ascontiguousarray(Qa)  # row c = configuration c = column c of the (nv x count) C matrix
        st = lib.drm_reconfiguration_map(
            self._m, self._wk, spec, count, _ptr(Qc), _wptr(out["drmm"]), _wptr(out["rmm"]),
            ffi.from_buffer("int[]", out["rank_drm"], require_writable=True),
            ffi.from_buffer("int[]", out["rank_rme"], require_writable=True),
            _wptr(out["sv_drm"]), _wptr(out["sv_rme"]), failed, _wptr(work), nwork,
        )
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


def svd(A):
    """Thin SVD by one-sided Jacobi: (U (m, p), s (p,), V (n, p)) with A = U diag(s) V^T."""
    a = _matrix(A, "A")
    m, n = a.shape
    p = min(m, n)
    U, s, V = _out(m, p), np.zeros(p), _out(n, p)
    nw = lib.drm_svd_work(m, n)
    work = _work(nw)
    _check(lib.drm_svd(m, n, _ptr(_fortran(a)), _wptr(U), _wptr(s), _wptr(V), _wptr(work), nw), "drm_svd")
    return _back(U), s, _back(V)


def pinv(A, rtol=DEFAULT_RTOL):
    """(A+ (n, m), rank) with singular values <= rtol * s_max treated as zero."""
    a = _matrix(A, "A")
    m, n = a.shape
    Ap = _out(n, m)
    rank = ffi.new("int *")
    nw = lib.drm_pinv_work(m, n)
    work = _work(nw)
    _check(lib.drm_pinv(m, n, _ptr(_fortran(a)), _rtol(rtol), _wptr(Ap), rank, _wptr(work), nw), "drm_pinv")
    return _back(Ap), int(rank[0])


def nullspace_projector(B, rtol=DEFAULT_RTOL):
    """(I - B+ B (n, n), rank of B)."""
    b = _matrix(B, "B")
    k, n = b.shape
    P = _out(n, n)
    rank = ffi.new("int *")
    nw = lib.drm_nullspace_projector_work(k, n)
    work = _work(nw)
    _check(lib.drm_nullspace_projector(k, n, _ptr(_fortran(b)), _rtol(rtol), _wptr(P), rank, _wptr(work), nw),
           "drm_nullspace_projector")
    return _back(P), int(rank[0])


# -- measures ---------------------------------------------------------------------------------------
@dataclass
class Ellipsoid:
    """A manipulability ellipsoid from its matrix (m, n): the semi-axes are
    ``singular_values[i] * axes[:, i]`` for i < rank."""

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


def analyze(A, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Singular values, principal axes, rank, measure and volume of a measure's matrix A (m, n)."""
    a = _matrix(A, "A")
    m, n = a.shape
    p = min(m, n)
    s, axes = np.zeros(p), _out(m, p)
    e = ffi.new("drm_ellipsoid *")
    nw = lib.drm_ellipsoid_work(m, n)
    work = _work(nw)
    _check(lib.drm_ellipsoid_analyze(m, n, _ptr(_fortran(a)), _rtol(rtol), _wptr(s), _wptr(axes), e, _wptr(work), nw),
           "drm_ellipsoid_analyze")
    return Ellipsoid(a.copy(), s, _back(axes), int(e.rank), float(e.measure), float(e.volume))


def _task_shapes(M, Jj, Jn, need_jn: bool = False):
    Ma = _matrix(M, "M")
    n = Ma.shape[0]
    if Ma.shape != (n, n):
        raise ValueError(f"M: expected a square matrix, got {Ma.shape}")
    # the C side reads M's lower triangle only: an asymmetric M would silently be another matrix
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


def dme(M, Jj, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Dynamic manipulability, eq. (8): matrix J_j M^-1; M (n, n) SPD, Jj (m, n)."""
    Ma, Ja, _ = _task_shapes(M, Jj, None)
    m, n = Ja.shape
    E = _out(m, n)
    nw = lib.drm_dme_work(n, m)
    work = _work(nw)
    _check(lib.drm_dme_matrix(n, m, _ptr(_fortran(Ma)), _ptr(_fortran(Ja)), _wptr(E), _wptr(work), nw),
           "drm_dme_matrix")
    return analyze(_back(E), rtol)


def rme(Jj, Jn, rtol=DEFAULT_RTOL) -> Ellipsoid:
    """Reconfiguration manipulability: matrix J_j (I - J_n+ J_n); Jj (m, n), Jn (k, n)."""
    Ja = _matrix(Jj, "Jj")
    m, n = Ja.shape
    Na = _matrix(Jn, "Jn")
    if Na.shape[1] != n:
        raise ValueError(f"Jn: expected shape (k, {n}), got {Na.shape}")
    k = Na.shape[0]
    R = _out(m, n)
    rank = ffi.new("int *")
    nw = lib.drm_rme_work(n, m, k)
    work = _work(nw)
    _check(lib.drm_rme_matrix(n, m, k, _ptr(_fortran(Ja)), _ptr(_fortran(Na)), _rtol(rtol), _wptr(R), rank,
                              _wptr(work), nw), "drm_rme_matrix")
    out = analyze(_back(R), rtol)
    out.task_rank = int(rank[0])
    return out


def drm(M, Jj, Jn, rtol=DEFAULT_RTOL, jdqd_j=None, jdqd_n=None, rnd=None) -> Ellipsoid:
    """Dynamic reconfiguration manipulability, eq. (15): A_j = J_j M^-1 (I - B+ B), B = J_n M^-1.

    M (n, n) SPD; Jj (m, n) the measured link's task Jacobian; Jn (k, n) the hand's. Give all of
    jdqd_j (m,) = J_j' q', jdqd_n (k,) = J_n' q' and rnd (k,) = the hand's desired acceleration to
    get eq. (13)'s offset o, with r_j'' = o + A_j l1."""
    Ma, Ja, Na = _task_shapes(M, Jj, Jn, need_jn=True)
    m, n = Ja.shape
    k = Na.shape[0]
    extras = (jdqd_j, jdqd_n, rnd)
    want_offset = any(x is not None for x in extras)
    if want_offset and any(x is None for x in extras):
        raise ValueError("jdqd_j, jdqd_n, rnd: give all three for the offset, or none")
    A = _out(m, n)
    offset = np.zeros(m) if want_offset else None
    if want_offset:
        aj = as_input(jdqd_j, "jdqd_j", (m,))
        an = as_input(jdqd_n, "jdqd_n", (k,))
        ar = as_input(rnd, "rnd", (k,))
        pj, pn, pr, po = _ptr(aj), _ptr(an), _ptr(ar), _wptr(offset)
    else:
        pj = pn = pr = po = ffi.NULL
    rank = ffi.new("int *")
    nw = lib.drm_drm_work(n, m, k)
    work = _work(nw)
    _check(lib.drm_drm_matrix(n, m, k, _ptr(_fortran(Ma)), _ptr(_fortran(Ja)), _ptr(_fortran(Na)), pj, pn, pr,
                              _rtol(rtol), _wptr(A), po, rank, _wptr(work), nw), "drm_drm_matrix")
    out = analyze(_back(A), rtol)
    out.offset = offset
    out.task_rank = int(rank[0])
    return out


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
    qa = model._q(q)
    k = _choice(kind, MEASURE_KINDS, "kind")
    meth = _choice(method, GRADIENT_METHODS, "method")
    spec = _map_spec(model, point_j, point_n, rows_j, rows_n, rtol)
    nw = lib.drm_gradient_work(model._m, spec)
    work = _work(nw)
    g, gv = np.zeros(model.nv), np.zeros(model.nv)
    e = ffi.new("drm_ellipsoid *")
    _check(lib.drm_measure_gradient(model._m, model._wk, spec, k, meth, _ptr(qa), _wptr(g), _wptr(gv), e,
                                    _wptr(work), nw), "drm_measure_gradient")
    return Gradient(g, gv, int(e.rank), float(e.measure), float(e.volume))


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
    nw = lib.drm_measure_adjoint_work(n, m, k)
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
    qa = model._q(q0, "q0")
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
    nw = lib.drm_climb_work(model._m, spec, p)
    work = _work(nw)
    _check(lib.drm_climb(model._m, model._wk, spec, p, _ptr(qa), _wptr(Q), _wptr(meas), _wptr(drift), steps,
                         _wptr(work), nw), "drm_climb")
    s = int(steps[0])
    return Climb(Q[:s + 1].copy(), meas[:s + 1].copy(), drift[:s + 1].copy(), s)


Model.climb = climb
