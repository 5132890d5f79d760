"""Where a single call's time goes: each piece of the compiled single calls
(bindings.core._fastcall) of Model.jacobian, Model.dynamics and drm, timed alone, against the whole call,
the C call and Pinocchio's computeFrameJacobian;
and a batched call's fixed cost against the bare C loop (the last rows: ratio ours / C).

    .venv/bin/python -m bench.python_floor [--rounds 9] [--number 20000]

Every figure is the best of --rounds timeit runs of --number calls (us per call), on the paper
humanoid (humanoid_r_toe, nv 18), one configuration (warm caches: the floor, not a typical call).
"C through cffi, pointers made" is the C call through cffi with every pointer prepared beforehand
(cffi's own call cost is part of it). The pieces are timed apart, so their sum is a guide, not
an identity (each timeit loop adds a little of its own).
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
    import bindings.core as api
    from bindings.core._drm import ffi, lib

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

    print("Model.jacobian(q, 'head'): (6 x 18), one output of 108 doubles")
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

    FC = api._fastcall
    e = np.empty
    kJ = m._jac[m.points.index("head")]
    ctx = m._pool[0]
    outJ = np.empty((18, 6))
    ins = ffi.new("double *[2]", [fb("double[]", q), fb("double[]", qd)])
    pJ = ffi.new("double *[1]", [fb("double[]", outJ)])
    row("the compiled call alone (bindings.core._fastcall)", t(lambda: m._fjac["head"](q)))
    row("a Python call with jacobian's signature, doing nothing", t(lambda: nothing(m, q, "head")))
    row("C through cffi, pointers made (drm_kernel_eval)", t(lambda: lib.drm_kernel_eval(m._m, ctx.wk, kJ.k, ins, pJ)))
    row("numpy.empty((6, 18)): the result array", t(lambda: e((6, 18))))
    row("memoryview(numpy.empty((6, 18))): + a buffer export", t(lambda: memoryview(e((6, 18)))))
    row("the compiled call, a list q (declined: None)", t(lambda: m._fjac["head"](list(q)), a.number // 10))

    print("Model.dynamics(q, qd): M (324), h (18), g (18), J (2268 doubles)")
    kD = m._kern[lib.DRM_KERNEL_DYNAMICS]
    outs = [np.empty((18, 18)), np.empty(18), np.empty(18), np.empty((18, 126))]
    pD = ffi.new("double *[]", [fb("double[]", o) for o in outs])
    n = a.number // 10
    row("the whole call", t(lambda: m.dynamics(q, qd), n))
    row("the compiled call alone", t(lambda: kD.run(q, qd), n))
    row("C through cffi, pointers made (drm_kernel_eval)", t(lambda: lib.drm_kernel_eval(m._m, ctx.wk, kD.k, ins, pD), n))
    row("four numpy.empty: the result arrays", t(lambda: (e((18, 18)), e(18), e(18), e((21, 6, 18)))))
    Jc = np.ascontiguousarray(outs[3])
    row("J's transpose into C order, compiled (with its numpy.empty)", t(lambda: FC._transpose(Jc), n))
    row("J's transpose by numpy (.T.copy())", t(lambda: Jc.T.copy(), n))

    print("drm(M, J_knee, J_head): 3 inputs, 3 outputs (3x18, 3, 3x3), the Ellipsoid record")
    B.drm(M, Jj, Jn)
    nw = lib.drm_drme_batch_work_size(18, 3, 3)
    w = ffi.new("double[]", nw)
    pM, pJj, pN = fb("double[]", M), fb("double[]", Jj), fb("double[]", Jn)
    A, s_, ax = np.empty((3, 18)), np.empty(3), np.empty((3, 3))
    pA, ps, pax = fb("double[]", A), fb("double[]", s_), fb("double[]", ax)
    ell, rank = ffi.new("drm_ellipsoid *"), ffi.new("int *")
    nul = ffi.NULL
    row("the whole call", t(lambda: B.drm(M, Jj, Jn), n))
    row("the compiled call alone", t(lambda: FC.drm(M, Jj, Jn, 1e-9), n))
    row("C through cffi, pointers made (drm_drme_batch, count 1)", t(lambda: lib.drm_drme_batch(
        18, 3, 3, 1, pM, pJj, pN, nul, nul, nul, 1e-9, pA, nul, rank, ps, pax, ell, nul, w, nw), n))
    r = FC.drm(M, Jj, Jn, 1e-9)
    row("the Ellipsoid record from the compiled call's fields", t(lambda: api.Ellipsoid(*r)))
    row("three numpy.empty: the result arrays", t(lambda: (e((3, 18)), e(3), e((3, 3)))))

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
        for what, how, kr, po, ours in (
                ("jacobian_dot_qdot", "compiled", kd, pD, lambda: m.jacobian_dot_qdot(Q, QD, last)),
                ("jacobian_dot_qdot", "out=, general", kd, pD, lambda: m.jacobian_dot_qdot(Q, QD, last, out=D)),
                ("jacobian(head)", "compiled", kj, pJ, lambda: m.jacobian(Q, "head")),
                ("jacobian(head)", "out=, general", kj, pJ, lambda: m.jacobian(Q, "head", out=J))):
            c = t(lambda: lib.drm_kernel_eval_batch(m._m, ctx.wk, kr.k, N, pin_, po, failed), num)
            o = t(ours, num)
            row(f"N {N:5d} {what} ({how}): ours {o:8.1f} us, C batch {c:8.1f} us", o / c,
                f"ours - C = {o - c:.1f} us a call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
