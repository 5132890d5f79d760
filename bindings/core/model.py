"""The Model: a model table in C (a built-in generated model, a generated folder compiled on load,
or a URDF evaluated by the runtime's tree loops) and its kernels, single or batched, with
``out=`` buffers and the compiled single calls (bindings.core._fastcall).

A single configuration's kernel outputs come back C-ordered (so M and J go on into dme/rme/drm
without another copy); a batch's are transposed views of the column-major blocks C wrote. A single
call whose arrays are already what C reads goes through a compiled entry point (a fraction of
cffi's overhead: bench-python, docs/measurements.md); any other call, and any call C refuses, takes the
general path, which converts, checks and names the argument."""
from __future__ import annotations

import numpy as np

from . import _fastcall
from ._drm import ffi, lib
from . import gradient
from .arrays import (DEFAULT_RTOL, ND, as_array, as_input, check_batch, check_out, dptr, finite_error, map_spec, matrix2d, overlap, ptr,
                     task_rows, view_as, work_buffer, wptr)
from .errors import DrmError, InertiaError, check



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
        # the compiled single call (bindings.core._fastcall): output i is C's column-major (r x c) block,
        # returned as an array of shape results[i] (default (r, c), or (r,) for a vector) holding
        # its C-order transpose, or (a vector, or ``raw``: point_positions' (npoints, 3)) the block
        results = results or [(r,) if c is None else (r, c) for r, c in shapes]
        spec = tuple((r, c or 0, tuple(res), c is not None and not raw) for (r, c), res in zip(shapes, results))
        for i, (r, c) in enumerate(shapes):
            if lib.drm_kernel_out_count(model._m, k, i) != r * (c or 1):
                raise DrmError(lib.DRM_ERR_KERNEL, f"{self.label}: output {i} size")
        fk = model._fm.kernel(k, spec)
        self.run, self.batch = fk.run, fk.batch


class _Refused:
    """A kernel of the table that the Model refuses to run (M of a model without inertia), and why."""

    __slots__ = ("error",)

    def __init__(self, error: Exception):
        self.error = error


class _Context:
    """A workspace and the pointer arrays of one kernel call: one per concurrent caller."""

    __slots__ = ("buf", "wk", "ins", "outs", "failed")

    def __init__(self, model):
        n = lib.drm_data_work_size(model._m)
        if n == 0:
            raise DrmError(lib.DRM_ERR_KERNEL, f"{model.name}: work size")
        self.buf = ffi.new("double[]", n)
        self.wk = ffi.new("drm_data *")
        check(lib.drm_data_init(self.wk, model._m, self.buf, n), f"{model.name}: drm_data_init")
        self.ins = ffi.new("double *[2]")
        self.outs = ffi.new("double *[8]")
        self.failed = ffi.new("int *")


class Model:
    """A generated model (read-only table in C) with its own workspaces.

    Every kernel method takes one configuration, q (nv,) [and qd (nv,)], or a batch with a leading
    axis, Q (N, nv) [and QD (N, nv)], evaluated in one C loop with the GIL released (cffi releases
    it around every C call); each output then gains the leading axis N. ``out=`` takes an array
    (a tuple of them for ``dynamics``) of the result's shape to write into, e.g. a previous result:
    float64, writable, sharing no memory with the inputs or with each other; it is returned.

    Thread safety: threads may call one Model at once, batched or not. The general path takes a
    workspace from the Model's pool (making one when every one is in use); a compiled single call
    (bindings.core._fastcall) holds the GIL throughout, on the Model's one workspace for them; a
    compiled batch releases the GIL around its C loop, on a pooled workspace of its own."""

    def __init__(self, name: str):
        if not isinstance(name, str) or name not in available_models():
            raise ValueError(f"model: unknown model {name!r}; available: {available_models()}")
        self._setup(name, getattr(lib, f"drm_model_{name}_get")())

    @classmethod
    def load(cls, folder, opt: str = "-O2") -> "Model":
        """The model in ``folder``, written by ``python -m codegen --urdf FILE --out folder``:
        its C is compiled (with ``opt``, once per content: bindings/core/folder.py caches the library)
        and evaluated by this extension's runtime. The same API as a built-in model; ``manifest``
        holds the folder's manifest.json (joint order, original URDF names, mimic, armature)."""
        from .folder import load_table

        table, keep, man = load_table(folder, ffi, opt)
        self = cls.__new__(cls)
        self._library = keep  # the table's code lives there: keep it loaded while the Model lives
        self.manifest = man
        self._setup(man["model"], table, man.get("singular_mass_matrix"))
        return self

    @classmethod
    def from_urdf(cls, path, root=None, mimic: str = "coupled", armature: float = 0.0, points=None) -> "Model":
        """The robot of the URDF file at ``path``, read by codegen/urdf_read.py (docs/urdf.md) and
        evaluated by the runtime's tree loops: no C compiler, no CasADi, the same API as any Model.

        ``root``: the link welded to the world (default the URDF's root; e.g. a sole: the joints on
        the way are reversed, each keeping its coordinate's value and sign); ``mimic``: "coupled"
        (a mimic joint follows its source, as Pinocchio's mimic=True), "independent" (a coordinate
        of its own, Pinocchio's default) or "refuse"; ``armature`` [kg m^2, or kg]: added to M's
        diagonal, which makes M definite where a coordinate moves no mass; ``points``: extra named
        points, {name: link} or {name: (link, (x, y, z))}, the offset [m] in the link's frame.
        The points are every moving link's origin, named after the link (as a C identifier), then
        ``points``. A URDF without inertias loads: its kinematics, Jacobians, J'q' and the RME
        work, and M, h, g, the DME and the DRM raise InertiaError, naming the bodies. The model's
        description (codegen.robot.Robot) is ``description``, and ``manifest`` holds what a
        codegen folder's manifest.json says of it (joint order, the original URDF names in its
        ``notes``, mimic, armature). Raises codegen.urdf_read.UrdfError (a ValueError naming the file
        and the line) for what the reader refuses."""
        from . import urdf

        robot = urdf.read(path, root, mimic, armature, points)
        table, keep = urdf.table(robot)
        self = cls.__new__(cls)
        self._library = keep  # the table's arrays: kept while the Model lives
        self.description = robot
        self.manifest = robot.manifest()
        self._setup(robot.name, table, robot.singular_mass_matrix())
        return self

    def _setup(self, name: str, table, singular: dict | None = None) -> None:
        """The Model of a model table; ``singular``: codegen.robot.Robot.singular_mass_matrix() of
        its description (None: M is definite)."""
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
        self._refuse_without_mass(singular)
        self._kM, self._kh, self._kg = (self._kern.get(k) for k in (K.DRM_KERNEL_MASS_MATRIX, K.DRM_KERNEL_BIAS,
                                                                    K.DRM_KERNEL_GRAVITY))
        # per point; None where the table has no such kernel (a call then raises DrmError, as before)
        self._jac = [self._point_kernel(K.DRM_KERNEL_JACOBIAN, i, [(6, n)]) for i in range(npt)]
        self._jdqd = [self._point_kernel(K.DRM_KERNEL_JACOBIAN_DOT_QDOT, i, [(6, None)]) for i in range(npt)]
        # the compiled single calls, by kind and by point name (None: the general path, which raises)
        self._f = {kind: kr.run for kind, kr in self._kern.items() if type(kr) is _Kernel}
        self._fM, self._fh, self._fg = (self._f.get(k, _none) for k in (K.DRM_KERNEL_MASS_MATRIX, K.DRM_KERNEL_BIAS,
                                                                       K.DRM_KERNEL_GRAVITY))
        self._fjac = {p: kr.run for p, kr in zip(self.points, self._jac) if kr is not None}
        self._fjdqd = {p: kr.run for p, kr in zip(self.points, self._jdqd) if kr is not None}

    def _refuse_without_mass(self, singular: dict | None) -> None:
        """A model whose M is singular (bodies without inertia, no armature) refuses M, h, g and the
        combined dynamics (and so the DME and the DRM); a model without any mass its centre of mass
        too. Its kernels stay in the table: the refusal is the Model's, with the reason."""
        K = lib
        self.singular_mass_matrix = singular
        refused = {}
        if singular:
            err = InertiaError(self.name, singular)
            refused.update(dict.fromkeys((K.DRM_KERNEL_MASS_MATRIX, K.DRM_KERNEL_BIAS, K.DRM_KERNEL_GRAVITY,
                                          K.DRM_KERNEL_DYNAMICS), err))
        if self.total_mass == 0.0:
            err = InertiaError(self.name, singular, com=True)
            refused.update(dict.fromkeys((K.DRM_KERNEL_COM, K.DRM_KERNEL_COM_JACOBIAN,
                                          K.DRM_KERNEL_COM_JACOBIAN_DOT_QDOT), err))
        for kind, err in refused.items():  # also where the table has no such kernel: the reason is this
            self._kern[kind] = _Refused(err)

    def _need_mass(self) -> None:
        """InertiaError if this model refuses M (the maps and the dynamic measures' gradients need it)."""
        if self.singular_mass_matrix:
            raise InertiaError(self.name, self.singular_mass_matrix)

    def _data(self) -> "_Context":
        """A kernel data context from the pool (a new one when every one is in use); the caller
        gives it back with ``self._pool.append(ctx)``."""
        try:
            return self._pool.pop()
        except IndexError:
            return _Context(self)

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
        if type(kr) is not _Kernel:
            if kr is None:
                raise DrmError(lib.DRM_ERR_NOT_FOUND, f"{self.name}: kernel kind {kind}")
            raise kr.error
        return kr

    def _inputs(self, q, qd, n_in: int):
        """(q, qd or None, batch size or None): checked C-contiguous float64 inputs."""
        nv = self.nv
        check_batch(q, "q")
        a = as_array(q, "q")
        sh = a.shape
        if sh == (nv,):
            nb = None
        elif len(sh) == 2 and sh[1] == nv:
            nb = sh[0]
        else:
            raise ValueError(f"q: expected shape ({nv},) or (N, {nv}), got {sh}")
        if n_in == 1:
            return a, None, nb
        check_batch(qd, "qd")
        b = as_array(qd, "qd")
        if b.shape != sh:
            raise ValueError(f"qd: expected shape {sh} (as q), got {b.shape}")
        return a, b, nb

    def _run(self, kr: _Kernel, q, qd=None, out=None):
        """The kernel's outputs at q (and qd), single or batched, each shaped (rows, cols) (a
        vector: (rows,)), with a leading N for a batch; column-major results are transposed views."""
        if type(kr) is not _Kernel:
            if kr is None:
                raise DrmError(lib.DRM_ERR_NOT_FOUND, f"{self.name}: no such kernel")
            raise kr.error
        if out is None:
            check_batch(q, "q")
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
        results, stores, copies, given = [], [], [], []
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
                    chk = (a, b) + tuple(x for x in (q, qd) if isinstance(x, ND) and x is not a and x is not b)
                o = check_out(o, shape, name, chk)
                for j, prev in given:
                    if overlap(o, prev):
                        raise ValueError(f"{name}: shares memory with out[{j}]")
                given.append((i, o))
                st = o if c is None else (o.T if nb is None else o.transpose(0, 2, 1))
                res = o
                if not st.flags.c_contiguous:
                    # another layout: computed apart, then copied in
                    st = np.empty(st.shape)
                    copies.append((o, st if c is None else (st.T if nb is None else st.transpose(0, 2, 1))))
            stores.append(st)
            results.append(res)
        ctx = self._data()
        try:
            ins, outs = ctx.ins, ctx.outs
            pa = dptr(a)
            ins[0] = pa
            if b is not None:
                pb = dptr(b)
                ins[1] = pb
            keep = [dptr(s) for s in stores]
            for i, p in enumerate(keep):
                outs[i] = p
            st = lib.drm_kernel_eval_batch(self._m, ctx.wk, kr.k, count, ins, outs, ctx.failed)
            failed = ctx.failed[0]
        finally:
            self._pool.append(ctx)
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
        of ``shapes`` as C-order arrays: the raw kernel call (tests/codegen/test_emit.py compares it to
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
        pin = ffi.new("double *[]", [dptr(a) for a in ins])
        pout = ffi.new("double *[]", [dptr(o) for o in outs])
        ctx = self._data()
        try:
            st = lib.drm_kernel_eval_batch(self._m, ctx.wk, k, 1, pin, pout, ffi.NULL)
        finally:
            self._pool.append(ctx)
        check(st, f"{self.name}: {ffi.string(self._m.kernels[k].name).decode()}")
        return [o.T.copy() if o.ndim == 2 else o for o in outs]

    @staticmethod
    def _raise(st, where, named, failed):
        if st == lib.DRM_ERR_NONFINITE:
            raise finite_error(named, failed, where)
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

    _rows = staticmethod(task_rows)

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
            out = check_out(out, J.shape, "out", (np.asarray(q),))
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
            o = check_out(out, J.shape, "out", (np.asarray(q),))
            flat = view_as(o, J.shape[:-3] + (6 * npt, n))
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
            out = check_out(out, a.shape, "out", (np.asarray(q), np.asarray(qd)))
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
            flat = view_as(Jo, Jo.shape[:-3] + (6 * npt, n))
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
        self._need_mass()
        check_batch(Q, "Q")
        Qa = matrix2d(Q, "Q")
        if Qa.shape[1] != self.nv:
            raise ValueError(f"Q: expected shape (count, {self.nv}), got {Qa.shape}")
        spec = map_spec(self, point_j, point_n, rows_j, rows_n, rtol)
        count = Qa.shape[0]
        p = min(int(spec.m), self.nv)
        out = {
            "drmm": np.zeros(count),
            "rmm": np.zeros(count),
            "rank_drm": np.zeros(count, dtype=np.intc),
            "rank_rme": np.zeros(count, dtype=np.intc),
            "sv_drm": np.zeros((count, p)),
            "sv_rme": np.zeros((count, p)),
        }
        nwork = lib.drm_map_work_size(self._m, spec)
        work = work_buffer(nwork)
        failed = ffi.new("int *")
        Qc = np.ascontiguousarray(Qa)  # row c = configuration c = column c of the (nv x count) C matrix
        ctx = self._data()
        try:
            st = lib.drm_reconfiguration_map(
            self._m, ctx.wk, spec, count, ptr(Qc), wptr(out["drmm"]), wptr(out["rmm"]),
            ffi.from_buffer("int[]", out["rank_drm"], require_writable=True),
            ffi.from_buffer("int[]", out["rank_rme"], require_writable=True),
            wptr(out["sv_drm"]), wptr(out["sv_rme"]), failed, wptr(work), nwork,
            )
        finally:
            self._pool.append(ctx)
        if st != lib.DRM_OK:
            raise DrmError(st, f"reconfiguration_map at configuration {failed[0]}")
        return out

    # the gradients of the measures and the null-space climb, as methods (bindings.core.gradient)
    measure_gradient = gradient.measure_gradient
    climb = gradient.climb
