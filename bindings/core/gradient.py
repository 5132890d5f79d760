"""Exact gradients of the measures along q (runtime/gradient.c) and the null-space climb that
follows them while held task rows stay still (runtime/climb.c)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._drm import ffi, lib
from .arrays import DEFAULT_RTOL, choice, map_spec, task_rows, fortran, matrix2d, out_buffer, from_fortran, positive, ptr, check_rtol, work_buffer, wptr, as_input
from .errors import DrmError, check

MEASURE_KINDS = {"dmm": 0, "rmm": 1, "drmm": 2}
GRADIENT_METHODS = {"auto": 0, "reverse": 1, "forward": 2, "central": 3}





def _require_model(model) -> None:
    # a Model, by what these calls use of it (model.py imports this module, not the other way)
    if not all(hasattr(model, a) for a in ("_m", "_data", "point_index", "_rows")):
        raise ValueError(f"model: expected a bindings.Model, got {type(model).__name__}")

@dataclass
class Gradient:
    """A measure and its gradient at one posture: ``grad`` (nv,) = d(measure)/dq [measure's units
    per rad], ``grad_volume`` (nv,) the ellipsoid volume's, ``rank``, ``measure``, ``volume``."""

    grad: np.ndarray
    grad_volume: np.ndarray
    rank: int
    measure: float
    volume: float


def measure_gradient(model, q, point_j, point_n, rows_j="xyz", rows_n="xyz", kind="drmm", method="auto",
                     rtol=DEFAULT_RTOL) -> Gradient:
    """The exact gradient along q (nv,) [rad] of ``point_j``'s DMM, RMM or DRMM (``kind``) under
    the hand task on ``point_n`` (rows as ``Model.jacobian``; the DMM ignores the hand), by
    drm_measure_gradient. ``method``: "auto" (the adjoint kernel where the model has it),
    "reverse", "forward" (nv directional-derivative kernels) or "central" (central differences,
    step 1e-6 rad: the oracle). Where a rank changes within rounding the gradient does not exist:
    DrmError with status DRM_ERR_RANK_CHANGE."""
    _require_model(model)
    qa = as_input(q, "q", (model.nv,))
    k = choice(kind, MEASURE_KINDS, "kind")
    if kind != "rmm":  # the DMM and the DRMM need M
        model._need_mass()
    meth = choice(method, GRADIENT_METHODS, "method")
    spec = map_spec(model, point_j, point_n, rows_j, rows_n, rtol)
    nw = lib.drm_gradient_work_size(model._m, spec)
    work = work_buffer(nw)
    g, gv = np.zeros(model.nv), np.zeros(model.nv)
    e = ffi.new("drm_ellipsoid *")
    ctx = model._data()
    try:
        st = lib.drm_measure_gradient(model._m, ctx.wk, spec, k, meth, ptr(qa), wptr(g), wptr(gv), e,
                                      wptr(work), nw)
    finally:
        model._pool.append(ctx)
    if st == lib.DRM_ERR_NOT_FOUND and method != "central":  # the points were found by _map_spec
        raise DrmError(st, f"measure_gradient: {model.name} has no gradient kernel for method={method!r} "
                           "(a looped model, python -m codegen --kernels loops, has the forward mode only; a "
                           "model without gradient kernels has neither): method='central' differentiates "
                           "numerically, or regenerate it with --kernels straight")
    check(st, "drm_measure_gradient")
    return Gradient(g, gv, int(e.rank), float(e.measure), float(e.volume))


def _task_shapes(M, Jj, Jn, need_jn: bool = False):
    """(M, Jj, Jn or None) of one problem, checked: dtype, shape, finiteness and M's symmetry
    (drm_measure_adjoint reads M's lower triangle: an asymmetric M would be another matrix)."""
    Ma = matrix2d(M, "M")
    n = Ma.shape[0]
    if Ma.shape != (n, n):
        raise ValueError(f"M: expected a square matrix, got {Ma.shape}")
    scale = float(np.max(np.abs(Ma))) if Ma.size else 0.0
    if not np.allclose(Ma, Ma.T, rtol=0.0, atol=1e-12 * scale):
        raise ValueError("M: must be symmetric (to 1e-12 of its largest entry)")
    if need_jn and Jn is None:
        raise ValueError("Jn: the hand task's Jacobian is required")
    Ja = matrix2d(Jj, "Jj")
    if Ja.shape[1] != n:
        raise ValueError(f"Jj: expected shape (m, {n}), got {Ja.shape}")
    Na = None
    if Jn is not None:
        Na = matrix2d(Jn, "Jn")
        if Na.shape[1] != n:
            raise ValueError(f"Jn: expected shape (k, {n}), got {Na.shape}")
    return Ma, Ja, Na


def measure_adjoint(M, Jj, Jn=None, kind="drmm", rtol=DEFAULT_RTOL) -> dict:
    """The measure's partial derivatives (drm_measure_adjoint): dw = <Mbar, dM> + <Jjbar, dJj> +
    <Jnbar, dJn> for M (n, n) SPD (ignored by the RMM), Jj (m, n), Jn (k, n) (ignored by the DMM).
    Returns Mbar (n, n), Jjbar (m, n), Jnbar (k, n) or None, rank, measure, volume."""
    k_ = choice(kind, MEASURE_KINDS, "kind")
    Ma, Ja, Na = _task_shapes(M, Jj, Jn, need_jn=(kind != "dmm"))
    m, n = Ja.shape
    k = Na.shape[0] if Na is not None else 1
    Mb, Jb, Nb = out_buffer(n, n), out_buffer(m, n), out_buffer(k, n)
    e = ffi.new("drm_ellipsoid *")
    nw = lib.drm_measure_adjoint_work_size(n, m, k)
    work = work_buffer(nw)
    check(lib.drm_measure_adjoint(k_, n, m, k, ptr(fortran(Ma)), ptr(fortran(Ja)),
                                   ptr(fortran(Na)) if Na is not None else ffi.NULL, check_rtol(rtol), wptr(Mb),
                                   wptr(Jb), wptr(Nb), e, wptr(work), nw), "drm_measure_adjoint")
    return {"Mbar": from_fortran(Mb), "Jjbar": from_fortran(Jb), "Jnbar": from_fortran(Nb) if kind != "dmm" else None,
            "rank": int(e.rank), "measure": float(e.measure), "volume": float(e.volume)}




@dataclass
class Climb:
    """A null-space climb (drm_climb): ``Q`` (steps + 1, nv) the postures, row 0 the start;
    ``measure`` (steps + 1,) the measure at each; ``drift`` (steps + 1,) the held position rows'
    largest distance from where they started [m]; ``steps``."""

    Q: np.ndarray
    measure: np.ndarray
    drift: np.ndarray
    steps: int


def _held(model, held) -> list[tuple[int, int]]:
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
        out += [(p, r) for r in task_rows(item[1])]
    if not 1 <= len(out) <= lib.DRM_CLIMB_MAX_HELD:
        raise ValueError(f"held: 1..{lib.DRM_CLIMB_MAX_HELD} rows in all, got {len(out)}")
    return out




def climb(model, q0, point_j, point_n, held=None, rows_j="xyz", rows_n="xyz", kind="drmm", gain=1.0,
          max_step=0.02, min_step=1e-7, limit_margin=1e-3, iterations=500, rtol=DEFAULT_RTOL) -> Climb:
    """Climb ``point_j``'s measure (``kind``, under the hand task on ``point_n``, rows as in
    measure_gradient) from q0 (nv,) [rad, within the joint limits] by dq = gain (I - J_h+ J_h)
    grad, J_h the rows ``held`` ([(point, rows), ...]; default: point_n's rows_n) kept still,
    joint limits respected (drm_climb in runtime/climb.c; climb.h says what a step does). Steps
    are capped at max_step [rad]; a step that lowers the measure is undone and the cap halved;
    the climb stops below min_step [rad] or after ``iterations``."""
    _require_model(model)
    qa = as_input(q0, "q0", (model.nv,))
    k = choice(kind, MEASURE_KINDS, "kind")
    if kind != "rmm":
        model._need_mass()
    spec = map_spec(model, point_j, point_n, rows_j, rows_n, rtol)
    pairs = _held(model, held if held is not None else [(point_n, rows_n)])
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or not 0 <= iterations <= 10**7:
        raise ValueError(f"iterations: expected an integer 0..10^7, got {iterations!r}")
    p = ffi.new("drm_climb_params *")
    p.kind, p.nheld = k, len(pairs)
    for i, (pt, r) in enumerate(pairs):
        p.held_point[i], p.held_row[i] = pt, r
    p.gain = positive(gain, "gain")
    p.max_step = positive(max_step, "max_step")
    p.min_step = positive(min_step, "min_step", allow_zero=True)
    p.limit_margin = positive(limit_margin, "limit_margin", allow_zero=True)
    p.iterations = int(iterations)
    lo = np.array([model._m.lower[i] for i in range(model.nv)])
    hi = np.array([model._m.upper[i] for i in range(model.nv)])
    if np.any(qa < lo) or np.any(qa > hi):
        raise ValueError("q0: outside the joint limits")
    n = int(iterations) + 1
    Q, meas, drift = np.zeros((n, model.nv)), np.zeros(n), np.zeros(n)
    steps = ffi.new("int *")
    nw = lib.drm_climb_work_size(model._m, spec, p)
    work = work_buffer(nw)
    ctx = model._data()
    try:
        st = lib.drm_climb(model._m, ctx.wk, spec, p, ptr(qa), wptr(Q), wptr(meas), wptr(drift), steps,
                           wptr(work), nw)
    finally:
        model._pool.append(ctx)
    check(st, "drm_climb")
    s = int(steps[0])
    return Climb(Q[:s + 1].copy(), meas[:s + 1].copy(), drift[:s + 1].copy(), s)


