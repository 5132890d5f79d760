"""The Python API per call: ours single and batched against Pinocchio's Python bindings
and against the bare C, at the paper humanoid's sizes (humanoid_r_toe, nv 18).

    .venv/bin/python -m bench.bench_python --c-bin bench/bin/bench_kernels_humanoid [--rounds 9] [--ms 20] [--batch 1000]

- "ours" is one call of bindings' numpy API on one configuration (inputs C-contiguous float64, as a
  caller's arrays usually are; every check the API promises runs); "batched" is one call on
  --batch configurations, divided by --batch.
- "Pinocchio" is its Python bindings (pip `pin`) on the exported URDF with a frame per named point
  (as tests/codegen/test_humanoid_model.py builds it): crba, nonLinearEffects on a zero-gravity copy of the model
  (= h), computeGeneralizedGravity, computeFrameJacobian(..., LOCAL_WORLD_ALIGNED); for "dynamics"
  the five calls that give what ours returns (crba, both nonLinearEffects-based terms,
  computeJointJacobians and getFrameJacobian for each of the 21 points).
- "C" for the kernels is bench/bench_kernels.c's loop (compiled with the humanoid, `make
  bench-python` builds it) calling drm_kernel_eval, the checked call the batched path runs per
  configuration; its "direct" column (the CasADi function alone) is printed too. For the measures,
  whose C time depends on the values (Jacobi sweeps), it is the C batch function (drm_drme_batch,
  ...) per problem on the same distribution of inputs as ours.
- "C batch" is the C batch function itself (drm_kernel_eval_batch, drm_drme_batch, ...) over
  --batch configurations in one cffi call, into preallocated outputs: the bare C loop of a batch.

Every figure is the best (and median) over --rounds rounds; a round times every item once, ours
and Pinocchio's and one run of the C program in turn, the order reversed on odd rounds, so a noisy
phase of the shared machine hits all sides alike. Each Python figure is a loop over 16
configurations calibrated to about --ms ms; it includes the loop's own cost per call.
Goals: per-call overhead (ours - C) <= 2 us for every kernel method and measure; single calls no
slower than Pinocchio's Python calls for M, h, g, J; batched within 10 % of C for N >= 1000.
"""
from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MODEL = "humanoid_r_toe"
POINT_J, POINT_N = "knee_s", "head"


def _loop(f, args, target_s):
    """Seconds per call of f(*args[i % 16]) over a loop calibrated to target_s."""
    n = 16
    while True:
        t0 = time.perf_counter()
        for i in range(n):
            f(*args[i & 15])
        dt = time.perf_counter() - t0
        if dt >= target_s or n >= 1 << 24:
            return dt / n
        n = max(2 * n, int(n * 1.2 * target_s / max(dt, 1e-9)))


def run_c(binary: str, ms: float) -> dict:
    """bench_kernels' figures (ns, median of its reps) by name: kernels' eval and direct, runtime."""
    out = subprocess.run([binary, MODEL, "--reps", "3", "--ms", str(ms), "--rows", "xyz", "--point-j", POINT_J,
                          "--point-n", POINT_N], capture_output=True, text=True, check=True).stdout
    res = {}
    for line in out.splitlines():
        m = re.match(r"^\s+(\S.*?)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*$", line)
        if m:
            res[m.group(1)] = float(m.group(2))
            res[m.group(1) + " direct"] = float(m.group(4))
            continue
        m = re.match(r"^\s+(\S.*?)\s+([\d.]+)\s+([\d.]+)\s*$", line)
        if m:
            res[m.group(1)] = float(m.group(2))
    return res


def pinocchio_setup():
    try:
        import pinocchio as pin
    except ImportError:
        return None
    man = json.loads((ROOT / "generated" / MODEL / "manifest.json").read_text())
    model = pin.buildModelFromUrdf(str(ROOT / "generated" / MODEL / f"{MODEL}.urdf"))
    for p in man["points"]:
        body = model.frames[model.getFrameId(p["link"])]
        placement = body.placement * pin.SE3(np.eye(3), np.asarray(p["offset"], dtype=float))
        model.addFrame(pin.Frame(f"pt_{p['name']}", body.parentJoint, model.getFrameId(p["link"]), placement,
                                 pin.FrameType.OP_FRAME))
    zero_g = pin.Model(model)
    zero_g.gravity.linear[:] = 0.0
    return pin, model, model.createData(), zero_g, zero_g.createData(), man


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--c-bin", default=str(ROOT / "bench" / "bin" / "bench_kernels_humanoid"))
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--ms", type=float, default=20.0)
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--out", default=str(ROOT / "bench" / "bin" / "python.json"))
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    import bindings as B

    m = B.Model(MODEL)
    nv = m.nv
    rng = np.random.default_rng(0)
    qs = [rng.uniform(-0.6, 0.6, nv) for _ in range(16)]
    qds = [rng.uniform(-1.0, 1.0, nv) for _ in range(16)]
    Q, QD = rng.uniform(-0.6, 0.6, (a.batch, nv)), rng.uniform(-1.0, 1.0, (a.batch, nv))
    Ms = [m.mass_matrix(q) for q in qs]
    Ms_c = [np.ascontiguousarray(M) for M in Ms]
    Jj = [np.ascontiguousarray(m.jacobian(q, POINT_J, "xyz")) for q in qs]
    Jn = [np.ascontiguousarray(m.jacobian(q, POINT_N, "xyz")) for q in qs]
    MB = np.ascontiguousarray(m.mass_matrix(Q))
    JjB = np.ascontiguousarray(m.jacobian(Q, POINT_J, "xyz"))
    JnB = np.ascontiguousarray(m.jacobian(Q, POINT_N, "xyz"))
    pt = [(q,) for q in qs]
    pqd = list(zip(qs, qds))
    last = m.points[-1]

    # name -> (ours single, ours batched (or None), C figure names summed)
    K = f"{MODEL}_"
    items = {
        "M  mass_matrix": (lambda q: m.mass_matrix(q), pt, lambda: m.mass_matrix(Q), [K + "mass_matrix"]),
        "h  bias": (lambda q, qd: m.bias(q, qd), pqd, lambda: m.bias(Q, QD), [K + "bias"]),
        "g  gravity": (lambda q: m.gravity(q), pt, lambda: m.gravity(Q), [K + "gravity"]),
        "J  jacobian(head)": (lambda q: m.jacobian(q, "head"), pt, lambda: m.jacobian(Q, "head"), [K + "jac_head"]),
        "J  jacobian(head, 'xyz')": (lambda q: m.jacobian(q, "head", "xyz"), pt, None, [K + "jac_head"]),
        "jacobians": (lambda q: m.jacobians(q), pt, lambda: m.jacobians(Q), [K + "jacobians"]),
        "jacobian_dot_qdot": (lambda q, qd: m.jacobian_dot_qdot(q, qd, last), pqd,
                              lambda: m.jacobian_dot_qdot(Q, QD, last), [K + f"jdqd_{last}"]),
        "point_positions": (lambda q: m.point_positions(q), pt, lambda: m.point_positions(Q),
                            [K + "point_positions"]),
        "com": (lambda q: m.com(q), pt, lambda: m.com(Q), [K + "com"]),
        "com_jacobian": (lambda q: m.com_jacobian(q), pt, lambda: m.com_jacobian(Q), [K + "com_jacobian"]),
        "com_jacobian_dot_qdot": (lambda q, qd: m.com_jacobian_dot_qdot(q, qd), pqd,
                                  lambda: m.com_jacobian_dot_qdot(Q, QD), [K + "com_jacobian_dot_qdot"]),
        "dynamics": (lambda q, qd: m.dynamics(q, qd), pqd, lambda: m.dynamics(Q, QD), [K + "dynamics"]),
        "drm(M, J_knee, J_head)": (lambda M, J1, J2: B.drm(M, J1, J2), list(zip(Ms_c, Jj, Jn)),
                                   lambda: B.drm(MB, JjB, JnB), ["drm_drme_matrix", "drm_ellipsoid_analyze 3x18 (A_j)"]),
        "drm, M as mass_matrix returns it": (lambda M, J1, J2: B.drm(M, J1, J2), list(zip(Ms, Jj, Jn)), None,
                                             ["drm_drme_matrix", "drm_ellipsoid_analyze 3x18 (A_j)"]),
        "dme(M, J_knee)": (lambda M, J1: B.dme(M, J1), list(zip(Ms_c, Jj)), lambda: B.dme(MB, JjB),
                           ["drm_dme_matrix", "drm_ellipsoid_analyze 3x18 (A_j)"]),
        "rme(J_knee, J_head)": (lambda J1, J2: B.rme(J1, J2), list(zip(Jj, Jn)), lambda: B.rme(JjB, JnB),
                                ["drm_rme_matrix", "drm_ellipsoid_analyze 3x18 (A_j)"]),
        "analyze(3x18)": (lambda J1: B.analyze(J1), [(j,) for j in Jj], lambda: B.analyze(JjB),
                          ["drm_ellipsoid_analyze 3x18 (A_j)"]),
        "svd(3x18)": (lambda J1: B.svd(J1), [(j,) for j in Jj], lambda: B.svd(JjB), ["drm_svd 3x18 (A_j)"]),
        "pinv(3x18)": (lambda J1: B.pinv(J1), [(j,) for j in Jn], lambda: B.pinv(JnB), ["drm_pinv 3x18 (J_n)"]),
        "nullspace_projector(3x18)": (lambda J1: B.nullspace_projector(J1), [(j,) for j in Jn],
                                      lambda: B.nullspace_projector(JnB), ["drm_nullspace_projector 3x18 (J_n)"]),
    }
    # the bare C loop of a batch: one cffi call of the C batch function on prebuilt pointers into
    # preallocated outputs (no Python per configuration, no allocation)
    from bindings.core._drm import ffi, lib

    fb = ffi.from_buffer
    keep = []

    def c_kernel(kr, two):
        ctx = m._pool[0]
        outs = [np.empty((a.batch,) + ((r,) if c is None else (c, r))) for r, c in kr.shapes]
        pin_ = ffi.new("double *[2]", [fb("double[]", Q), fb("double[]", QD)])
        pout = ffi.new("double *[]", [fb("double[]", o) for o in outs])
        failed = ffi.new("int *")
        keep.extend([outs, pin_, pout, failed])
        return lambda: lib.drm_kernel_eval_batch(m._m, ctx.wk, kr.k, a.batch, pin_, pout, failed)

    def c_measure(fn, key, size_fn, dims, args):
        from bindings.core import scratch

        w = scratch.take_work(("bench", *key), size_fn, *dims)
        ell = ffi.new("drm_ellipsoid[]", a.batch)
        ptrs = [fb("double[]", x) if isinstance(x, np.ndarray) and x.dtype == np.float64 else
                (fb("int[]", x) if isinstance(x, np.ndarray) else x) for x in args]
        keep.extend([w, ell, ptrs, args])
        ptrs = [ell if x == "ell" else x for x in ptrs]
        return lambda: fn(*ptrs, w.failed, w.w, w.n)

    N = a.batch
    E = np.empty
    rk = np.empty(N, dtype=np.intc)
    cb = {
        "M  mass_matrix": c_kernel(m._kM, False), "h  bias": c_kernel(m._kh, True), "g  gravity": c_kernel(m._kg, False),
        "J  jacobian(head)": c_kernel(m._jac[m.points.index("head")], False),
        "jacobians": c_kernel(m._kern[lib.DRM_KERNEL_JACOBIANS], False),
        "jacobian_dot_qdot": c_kernel(m._jdqd[m.points.index(last)], True),
        "point_positions": c_kernel(m._kern[lib.DRM_KERNEL_POINT_POSITIONS], False),
        "com": c_kernel(m._kern[lib.DRM_KERNEL_COM], False),
        "com_jacobian": c_kernel(m._kern[lib.DRM_KERNEL_COM_JACOBIAN], False),
        "com_jacobian_dot_qdot": c_kernel(m._kern[lib.DRM_KERNEL_COM_JACOBIAN_DOT_QDOT], True),
        "dynamics": c_kernel(m._kern[lib.DRM_KERNEL_DYNAMICS], True),
        "drm(M, J_knee, J_head)": c_measure(lib.drm_drme_batch, ("drm", nv, 3, 3), lib.drm_drme_batch_work_size, (nv, 3, 3),
                                            [nv, 3, 3, N, MB, JjB, JnB, ffi.NULL, ffi.NULL, ffi.NULL, 1e-9,
                                             E((N, 3, nv)), ffi.NULL, rk, E((N, 3)), E((N, 3, 3)), "ell"]),
        "dme(M, J_knee)": c_measure(lib.drm_dme_batch, ("dme", nv, 3), lib.drm_dme_batch_work_size, (nv, 3),
                                    [nv, 3, N, MB, JjB, 1e-9, E((N, 3, nv)), E((N, 3)), E((N, 3, 3)), "ell"]),
        "rme(J_knee, J_head)": c_measure(lib.drm_rme_batch, ("rme", nv, 3, 3), lib.drm_rme_batch_work_size, (nv, 3, 3),
                                         [nv, 3, 3, N, JjB, JnB, 1e-9, E((N, 3, nv)), rk, E((N, 3)), E((N, 3, 3)),
                                          "ell"]),
        "analyze(3x18)": c_measure(lib.drm_ellipsoid_batch, ("ell", 3, nv), lib.drm_ellipsoid_batch_work_size, (3, nv),
                                   [3, nv, N, JjB, 1e-9, E((N, 3)), E((N, 3, 3)), "ell"]),
        "svd(3x18)": c_measure(lib.drm_svd_batch, ("svd", 3, nv), lib.drm_svd_batch_work_size, (3, nv),
                               [3, nv, N, JjB, E((N, 3, 3)), E((N, 3)), E((N, nv, 3))]),
        "pinv(3x18)": c_measure(lib.drm_pinv_batch, ("pinv", 3, nv), lib.drm_pinv_batch_work_size, (3, nv),
                                [3, nv, N, JnB, 1e-9, E((N, nv, 3)), rk]),
        "nullspace_projector(3x18)": c_measure(lib.drm_nullspace_projector_batch, ("proj", 3, nv),
                                               lib.drm_nullspace_projector_batch_work_size, (3, nv),
                                               [3, nv, N, JnB, 1e-9, E((N, nv, nv)), rk]),
    }
    # ours batched into reused buffers (out=): the kernels
    prev = {name: items[name][2]() for name in cb if name in items and items[name][2] is not None}
    outb = {
        "M  mass_matrix": lambda: m.mass_matrix(Q, out=prev["M  mass_matrix"]),
        "h  bias": lambda: m.bias(Q, QD, out=prev["h  bias"]),
        "g  gravity": lambda: m.gravity(Q, out=prev["g  gravity"]),
        "J  jacobian(head)": lambda: m.jacobian(Q, "head", out=prev["J  jacobian(head)"]),
        "jacobians": lambda: m.jacobians(Q, out=prev["jacobians"]),
        "jacobian_dot_qdot": lambda: m.jacobian_dot_qdot(Q, QD, last, out=prev["jacobian_dot_qdot"]),
        "point_positions": lambda: m.point_positions(Q, out=prev["point_positions"]),
        "com": lambda: m.com(Q, out=prev["com"]),
        "com_jacobian": lambda: m.com_jacobian(Q, out=prev["com_jacobian"]),
        "com_jacobian_dot_qdot": lambda: m.com_jacobian_dot_qdot(Q, QD, out=prev["com_jacobian_dot_qdot"]),
        "dynamics": lambda: m.dynamics(Q, QD, out=prev["dynamics"]),
        "pinv(3x18)": lambda: B.pinv(JnB, out=prev["pinv(3x18)"][0]),
        "nullspace_projector(3x18)": lambda: B.nullspace_projector(JnB, out=prev["nullspace_projector(3x18)"][0]),
    }
    for name, f in cb.items():
        if f() != 0:
            raise RuntimeError(f"bench_python: the bare C batch of {name} failed")

    pins = {}
    P = pinocchio_setup()
    if P is not None:
        pin, pm, pd, pm0, pd0, man = P
        fid_head = pm.getFrameId("pt_head")
        fids = [pm.getFrameId(f"pt_{p}") for p in m.points]
        LWA = pin.LOCAL_WORLD_ALIGNED

        def pin_dyn(q, qd):
            M = pin.crba(pm, pd, q)
            h = pin.nonLinearEffects(pm0, pd0, q, qd)
            g = pin.computeGeneralizedGravity(pm, pd, q)
            pin.computeJointJacobians(pm, pd, q)
            return M, h, g, [pin.getFrameJacobian(pm, pd, f, LWA) for f in fids]

        pins = {
            "M  mass_matrix": ("crba", lambda q: pin.crba(pm, pd, q), pt),
            "h  bias": ("nonLinearEffects (zero-gravity model)", lambda q, qd: pin.nonLinearEffects(pm0, pd0, q, qd),
                        pqd),
            "g  gravity": ("computeGeneralizedGravity", lambda q: pin.computeGeneralizedGravity(pm, pd, q), pt),
            "J  jacobian(head)": ("computeFrameJacobian LWA",
                                  lambda q: pin.computeFrameJacobian(pm, pd, q, fid_head, LWA), pt),
            "dynamics": ("crba + nle + gravity + computeJointJacobians + 21 getFrameJacobian", pin_dyn, pqd),
        }
        # the check before any timing: the same quantities
        q, qd = qs[3], qds[3]
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        diffs = {"M": np.max(np.abs(m.mass_matrix(q) - Mp)),
                 "h": np.max(np.abs(m.bias(q, qd) - pin.nonLinearEffects(pm0, pd0, q, qd))),
                 "g": np.max(np.abs(m.gravity(q) - pin.computeGeneralizedGravity(pm, pd, q))),
                 "J": np.max(np.abs(m.jacobian(q, "head") - pin.computeFrameJacobian(pm, pd, q, fid_head, LWA)))}
        print("check against Pinocchio, max |ours - theirs|: "
              + ", ".join(f"{k} {v:.1e}" for k, v in diffs.items()))
        if max(diffs.values()) > 1e-9:
            print("bench_python: ours and Pinocchio's differ: not the same quantities", file=sys.stderr)
            return 1
    else:
        print("Pinocchio's Python bindings (pin) are not installed: its column is empty")

    have_c = Path(a.c_bin).exists()
    if not have_c:
        print(f"no {a.c_bin} (make bench-python builds it): the C column is empty")
    target = a.ms / 1e3
    ours, batched, batched_out, cbatch, theirs, cres = {}, {}, {}, {}, {}, []
    names = list(items)
    for r in range(a.rounds):
        order = names if r % 2 == 0 else names[::-1]
        for name in order:
            f, args, fbat, _ = items[name]
            ours.setdefault(name, []).append(_loop(f, args, target))
            if name in pins:
                theirs.setdefault(name, []).append(_loop(pins[name][1], pins[name][2], target))
            for tab, fn in ((batched, fbat), (batched_out, outb.get(name)), (cbatch, cb.get(name))):
                if fn is None:
                    continue
                # as many calls as fill --ms: a fixed count would time a short batch for so little
                # that its first, colder call weighs in the figure
                t0 = time.perf_counter()
                fn()
                reps = max(5, int(target / max(time.perf_counter() - t0, 1e-7)))
                t0 = time.perf_counter()
                for _ in range(reps):
                    fn()
                tab.setdefault(name, []).append((time.perf_counter() - t0) / reps / a.batch)
        if have_c:
            cres.append(run_c(a.c_bin, a.ms / 4))
        print(f"  round {r + 1}/{a.rounds} done", file=sys.stderr)

    def best(v):
        return min(v) * 1e6, float(np.median(v)) * 1e6

    def cfig(keys, direct=False):
        if not cres or any(k not in cres[0] for k in keys):
            return None
        vals = [sum(c[k + (" direct" if direct and k.startswith(K) else "")] for k in keys) / 1e3 for c in cres]
        return min(vals), float(np.median(vals))

    rows, report = [], {"model": MODEL, "batch": a.batch, "rounds": a.rounds, "rows": []}
    print(f"\nPython API, {MODEL} (nv {nv}): us per call (single) or per configuration (batched, N = {a.batch}); "
          f"best of {a.rounds} rounds (median in the JSON)")
    hdr = (f"{'call':30s} {'ours':>7s} {'Pinoc.':>7s} {'C':>7s} {'C dir.':>7s} {'over':>6s} | {'batch':>7s} "
           f"{'b. out=':>7s} {'C batch':>7s} {'ratio':>6s} | goals")
    print(hdr)
    print("-" * len(hdr))
    verdicts = []
    cbatch_alias = {"drm, M as mass_matrix returns it": "drm(M, J_knee, J_head)"}

    def f7(x, w=7):
        return f"{x:{w}.2f}" if x is not None else f"{'-':>{w}s}"

    for name in names:
        o = best(ours[name])
        p = best(theirs[name]) if name in theirs else None
        c = cfig(items[name][3])
        cd = cfig(items[name][3], direct=True)
        bt = best(batched[name]) if name in batched else None
        bo = best(batched_out[name]) if name in batched_out else None
        cbt = best(cbatch[name]) if name in cbatch else None
        # the measures' C time depends on the values (Jacobi sweeps): their reference is the C batch
        # on the same input distribution as ours; the kernels' (straight-line code) is bench_kernels'
        if not items[name][3][0].startswith(K) and cbt is not None:
            c = cbt
        elif not items[name][3][0].startswith(K) and name in cbatch_alias:
            c = best(cbatch[cbatch_alias[name]])
        goals = []
        over = None
        if c is not None:
            over = o[0] - c[0]
            ok = over <= 2.0
            goals.append(f"overhead {'met' if ok else 'MISSED'}")
            verdicts.append(ok)
        ratio = None
        if cbt is not None and (bt or bo):
            ours_b = min(x[0] for x in (bt, bo) if x is not None)
            ratio = ours_b / cbt[0]
            ok = ratio <= 1.10
            goals.append(f"batch {'met' if ok else 'MISSED'}")
            verdicts.append(ok)
        if p is not None and name[:2] in ("M ", "h ", "g ", "J "):
            ok = o[0] <= p[0]
            goals.append(f"vs Pinocchio {o[0] / p[0]:.2f}x {'met' if ok else 'MISSED'}")
            verdicts.append(ok)
        print(f"{name:30s} {f7(o[0])} {f7(p[0] if p else None)} {f7(c[0] if c else None)} {f7(cd[0] if cd else None)} "
              f"{f7(over, 6)} | {f7(bt[0] if bt else None)} {f7(bo[0] if bo else None)} {f7(cbt[0] if cbt else None, 7)} "
              f"{f7(ratio, 6)} | " + "; ".join(goals))
        report["rows"].append({"call": name, "ours_us": o, "pinocchio_us": p, "c_eval_us": c, "c_direct_us": cd,
                               "overhead_us": over, "batched_us": bt, "batched_out_us": bo, "c_batch_us": cbt,
                               "batch_ratio": ratio,
                               "pinocchio_call": pins[name][0] if name in pins else None, "goals": goals})
    print("ours: one call, one configuration; Pinoc.: Pinocchio's Python call; C: bench_kernels' loop of the checked C "
          "call for the kernels (C dir.: the CasADi function alone), the C batch per problem for the measures; over = ours - C; batch: one call on N configurations, fresh "
          "outputs; b. out=: the same into reused buffers; C batch: the C batch function in one cffi call, reused "
          "buffers; ratio = the better of batch and b. out= over C batch.")
    print(f"\ngoals: {sum(verdicts)} of {len(verdicts)} met" + ("" if all(verdicts) else " (see MISSED)"))
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(report, indent=1))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
