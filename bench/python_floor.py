"""Where a single call's time goes (issue 17): each piece of the fast paths of Model.jacobian,
Model.dynamics and drm, timed alone, against the whole call and Pinocchio's computeFrameJacobian;
and a batched call's fixed cost against the bare C loop (the last rows: ratio ours / C).

    .venv/bin/python -m bench.python_floor [--rounds 9] [--number 20000]

Every figure is the best of --rounds timeit runs of --number calls (us per call), on the paper
humanoid (humanoid_r_toe, nv 18), one configuration (warm caches: the floor, not a typical call).
"C, pointers made" is the C call through cffi with every pointer prepared beforehand: what is left
of a call when Python does nothing else. The pieces are timed apart, so their sum is a guide, not
an identity (each timeit loop adds ~0.02 us of its own).
"""
from __future__ import annotations

import argparse
import sys
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--number", type=int, default=20000)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    import bindings as B
    import bindings.api as api
    from bindings._drm import ffi, lib

    m = B.Model("humanoid_r_toe")
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-0.6, 0.6, m.nv), rng.uniform(-1.0, 1.0, m.nv)
    M = np.ascontiguousarray(m.mass_matrix(q))
    Jj = np.ascontiguousarray(m.jacobian(q, "knee_s", "xyz"))
    Jn = np.ascontiguousarray(m.jacobian(q, "head", "xyz"))
    fb = ffi.from_buffer

    def t(f, number=a.number):
        return min(timeit.repeat(f, number=number, repeat=a.rounds)) / number * 1e6

    rows = []

    def row(what, us, note=""):
        rows.append((what, us, note))
        print(f"  {what:58s} {us:7.3f}  {note}", flush=True)

    ctx = m._pool[0]
    print("Model.jacobian(q, 'head'): (6 x 18), one output of 108 doubles")
    kJ = m._jac[m.points.index("head")]
    slJ = ctx.slots.get(kJ.k) or ctx.slot(kJ)
    ins = ffi.new("double *[2]", [fb("double[]", q), fb("double[]", qd)])
    row("the whole call", t(lambda: m.jacobian(q, "head")))
    try:
        import pinocchio as pin

        pm = pin.buildModelFromUrdf(str(ROOT / "generated" / "humanoid_r_toe" / "humanoid_r_toe.urdf"))
        pd = pm.createData()
        fid = pm.getFrameId(pm.frames[-1].name)
        row("Pinocchio computeFrameJacobian (LWA, the URDF's last frame), whole", t(
            lambda: pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)))
    except ImportError:
        pass
    def nothing(self, q, point, rows=None, out=None):
        return None

    row("a Python call with jacobian's signature, doing nothing", t(lambda: nothing(m, q, "head")))
    row("the input checks (type, dtype, shape, C-contiguous)", t(
        lambda: type(q) is api._ND and q.dtype is api._F64 and q.shape == m._s1 and q.flags.c_contiguous))
    row("workspace pool pop + append", t(lambda: m._pool.append(m._pool.pop())))
    row("ffi.from_buffer of q", t(lambda: fb("double[]", q)))
    row("C, pointers made (drm_kernel_eval)", t(lambda: lib.drm_kernel_eval(m._m, ctx.wk, kJ.k, ins, slJ[1])))
    row("the result: copy of the context's buffer, transposed view", t(lambda: slJ[0][0].copy().T))
    row("alternative: np.empty + from_buffer (C writes the result)", t(lambda: fb("double[]", np.empty((18, 6)))))

    print("Model.dynamics(q, qd): M (324), h (18), g (18), J (2268 doubles)")
    kD = m._kern[lib.DRM_KERNEL_DYNAMICS]
    slD = ctx.slots.get(kD.k) or ctx.slot(kD)
    big = np.empty(kD.stores[3])
    keep = [fb("double[]", b) for b in slD[0][:3]] + [fb("double[]", big)]
    ptrs = ffi.new("double *[]", keep)  # apart from the context's: the whole call rewrites its J pointer
    n = a.number // 10
    row("the whole call", t(lambda: m.dynamics(q, qd), n))
    row("C, pointers made (drm_kernel_eval)", t(lambda: lib.drm_kernel_eval(m._m, ctx.wk, kD.k, ins, ptrs), n))
    row("two input checks + two ffi.from_buffer", t(
        lambda: (api._exact(q, m._s1), api._exact(qd, m._s1), fb("double[]", q), fb("double[]", qd))))
    row("M, h, g: three copies of the context's buffers", t(lambda: (slD[0][0].copy(), slD[0][1].copy(),
                                                                   slD[0][2].copy())))
    row("J: np.empty (18 KB) + from_buffer", t(lambda: fb("double[]", np.empty(kD.stores[3]))))
    row("J: what a copy would cost instead", t(lambda: big.copy()))
    Jt = big.T
    row("J.reshape(21, 6, 18) of the transposed view", t(lambda: Jt.reshape(21, 6, 18)))
    row("two .T views and the result tuple", t(lambda: (big.T, big.T, (1, 2, 3, 4))))

    print("drm(M, J_knee, J_head): 3 inputs, 3 outputs (3x18, 3, 3x3), the Ellipsoid record")
    B.drm(M, Jj, Jn)
    plan = api._P_DRM[(M.shape, Jj.shape, Jn.shape)]
    w = plan.new()
    pM, pJ, pN = fb("double[]", M), fb("double[]", Jj), fb("double[]", Jn)
    nul = ffi.NULL
    pA, ps, pax = w.ptrs
    n = a.number // 10
    row("the whole call", t(lambda: B.drm(M, Jj, Jn), n))
    row("C, pointers made (drm_drm_batch, count 1)", t(lambda: lib.drm_drm_batch(
        18, 3, 3, 1, pM, pJ, pN, nul, nul, nul, 1e-9, pA, nul, w.rank, ps, pax, w.ell, w.failed, w.w, w.n), n))
    row("the input checks of three arrays and rtol", t(
        lambda: (type(M) is api._ND and type(Jj) is api._ND and type(Jn) is api._ND and M.dtype is api._F64
                 and Jj.dtype is api._F64 and Jn.dtype is api._F64 and M.flags.c_contiguous
                 and Jj.flags.c_contiguous and Jn.flags.c_contiguous and 0.0 <= 1e-9 < 1.0)))
    row("the plan's lookup by the three shapes", t(lambda: api._P_DRM.get((M.shape, Jj.shape, Jn.shape))))
    row("three ffi.from_buffer", t(lambda: (fb("double[]", M), fb("double[]", Jj), fb("double[]", Jn))))
    A, s, ax = w.bufs
    row("three copies of the outputs", t(lambda: (A.copy(), s.copy(), ax.copy())))
    ell = w.ell
    row("the Ellipsoid record (rank, measure, volume read from C)", t(
        lambda: api.Ellipsoid(A, s, ax, ell.rank, ell.measure, ell.volume, None, w.rank[0])))

    print("batched calls: the fixed cost of one call against the C loop (jacobian_dot_qdot of the last point, "
          "the smallest kernel; J of the head)")
    last = m.points[-1]
    kd, kj = m._jdqd[m.points.index(last)], m._jac[m.points.index("head")]
    for N in (1, 1000, 10000):
        Q, QD = rng.uniform(-0.6, 0.6, (N, m.nv)), rng.uniform(-1.0, 1.0, (N, m.nv))
        D, J = m.jacobian_dot_qdot(Q, QD, last), m.jacobian(Q, "head")
        pin_ = ffi.new("double *[2]", [fb("double[]", Q), fb("double[]", QD)])
        pD, pJ = ffi.new("double *[1]", [fb("double[]", D)]), ffi.new("double *[1]", [fb("double[]", J.transpose(0, 2, 1))])
        failed = ffi.new("int *")
        num = max(1, a.number // 10 // N)
        for what, kr, po, ours in (("jacobian_dot_qdot", kd, pD, lambda: m.jacobian_dot_qdot(Q, QD, last, out=D)),
                                   ("jacobian(head)", kj, pJ, lambda: m.jacobian(Q, "head", out=J))):
            c = t(lambda: lib.drm_kernel_eval_batch(m._m, ctx.wk, kr.k, N, pin_, po, failed), num)
            o = t(ours, num)
            row(f"N {N:5d} {what}: ours (out=) {o:8.1f} us, C batch {c:8.1f} us", o / c,
                f"ours - C = {o - c:.1f} us a call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
