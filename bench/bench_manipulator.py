"""Time the C reconfiguration map of the paper's 4-link arm against a vectorised numpy peer.

``python -m bench.bench_manipulator [--step DEG] [--repeat N] [--model NAME]``
(or ``python bench/bench_manipulator.py ...``)

The maps (the paper's Figs. 6-7): over the grid 0 < q2, q4 < 180 deg (default 1-deg steps,
179 x 179 = 32041 configurations), with q = [-q2/2, q2, -(q2+q4)/2, q4], link 2's DRMM and RMM
under the hand task on link 4's tip (x, y rows), link 2's tip (x, y) measured:

    A = J2 M^-1 (I - B+ B),  B = J4 M^-1        DRMM = prod of A's nonzero singular values
    R = J2 (I - J4+ J4)                         RMM  = prod of R's nonzero singular values

with the rank tolerance rtol = 1e-9 relative to the largest singular value.

Three timings, each the median over ``--repeat`` runs on the same grid in the same process:

- C sweep: ``bindings.Model(name).reconfiguration_map(Q, "tip2", "tip4", "xy", "xy", 1e-9)``, one C
  loop over all configurations (generated kernels for M, J2, J4; Cholesky; Jacobi SVDs);
- numpy end-to-end: the same maps from Q alone, vectorised over the grid: closed-form planar
  M, J2, J4 as stacked arrays, then batched np.linalg.solve / svd and matmul;
- numpy measures only: the same numpy measure code given M, J2, J4 precomputed by the C kernels
  (outside the timed region).

Before timing, both implementations' maps are compared (max relative difference) and the
closed-form M, J against the generated kernels.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a file: make the repository importable
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

RTOL = 1e-9
POINT_J, POINT_N, ROWS = "tip2", "tip4", "xy"


# -- the grid -------------------------------------------------------------------------------------
def grid(step_deg: float):
    """(q2, q4) in degrees over the open range (0, 180) at ``step_deg``, q2 outer, and Q (count, 4)
    [rad] in the paper's posture family (codegen.manipulator_model.posture, vectorised)."""
    vals = np.arange(1, int(np.ceil(180.0 / step_deg))) * step_deg
    vals = vals[(vals > 0.0) & (vals < 180.0)]
    q2d, q4d = np.meshgrid(vals, vals, indexing="ij")
    q2, q4 = np.radians(q2d.ravel()), np.radians(q4d.ravel())
    Q = np.stack([-q2 / 2.0, q2, -(q2 + q4) / 2.0, q4], axis=1)
    return vals, Q


# -- the numpy peer -------------------------------------------------------------------------------
class PlanarArm:
    """Closed-form M(q) and tip Jacobians of a planar serial arm of identical links (relative joint
    angles about z), vectorised over a stack of configurations Q (N, n). Link k: length l, mass m,
    centre of mass at c l from its joint, inertia I about the centre of mass.

    With absolute angles th = Q @ triu(1) and u_p = (-sin th_p, cos th_p):
    - tip of link j: column i of its (x, y) Jacobian is sum_{p=i..j} l u_p, so J = [-s; c] @ T_j
      with the constant T_j[p, i] = l for i <= p <= j;
    - COM of link k: column i is sum_p W[k, p, i] u_p, W = l for i <= p < k, c l for p = k >= i;
      M = sum_k m Jc_k^T Jc_k + I Jw_k^T Jw_k, so M_ij = sum_{p,r} G[p, r, i, j] cos(th_p - th_r)
      + I #{k >= max(i, j)}, one (N, n^2) @ (n^2, n^2) product with constant G.
    """

    def __init__(self, n: int, length: float, mass: float, com_fraction: float, inertia: float):
        self.n, self.l, self.m, self.c, self.I = n, length, mass, com_fraction, inertia
        self.U = np.triu(np.ones((n, n)))
        idx = np.arange(n)
        self.T = [length * ((idx[None, :] <= idx[:, None]) & (idx[:, None] <= j)) for j in range(n)]
        W = np.zeros((n, n, n))  # W[k, p, i]
        for k in range(n):
            for i in range(k + 1):
                W[k, i:k, i] = length
                W[k, k, i] = com_fraction * length
        self.G = (mass * np.einsum("kpi,krj->prij", W, W)).reshape(n * n, n * n)
        self.M0 = inertia * (n - np.maximum(idx[:, None], idx[None, :]))

    def _trig(self, Q):
        th = Q @ self.U  # (N, n) absolute link angles
        return np.cos(th), np.sin(th)

    def tip_jacobian(self, Q, link: int, trig=None):
        """(N, 2, n) x, y rows of the Jacobian of link ``link``'s tip (0-based link index)."""
        c, s = self._trig(Q) if trig is None else trig
        J = np.empty((Q.shape[0], 2, self.n))
        np.matmul(s, self.T[link], out=J[:, 0])
        np.negative(J[:, 0], out=J[:, 0])
        np.matmul(c, self.T[link], out=J[:, 1])
        return J

    def mass_matrix(self, Q, trig=None):
        """(N, n, n) joint-space inertia."""
        c, s = self._trig(Q) if trig is None else trig
        N, n = Q.shape[0], self.n
        C = c[:, :, None] * c[:, None, :] + s[:, :, None] * s[:, None, :]  # cos(th_p - th_r)
        return (C.reshape(N, n * n) @ self.G).reshape(N, n, n) + self.M0

    def dynamics(self, Q, j: int, hand: int):
        trig = self._trig(Q)
        return self.mass_matrix(Q, trig), self.tip_jacobian(Q, j, trig), self.tip_jacobian(Q, hand, trig)


def _nullspace_projector(B, rtol):
    """(N, n, n) I - B+ B for a stack B (N, k, n), k <= n: I - V_r V_r^T with V_r B's right
    singular vectors whose singular values exceed rtol * s_max (as drm_nullspace_projector)."""
    _, s, Vh = np.linalg.svd(B, full_matrices=False)  # Vh (N, k, n)
    keep = s > rtol * s[:, :1]
    Vr = Vh * keep[:, :, None]
    return np.eye(B.shape[-1]) - np.matmul(Vr.transpose(0, 2, 1), Vr)


def _measure(X, rtol):
    """Product of the singular values above rtol * s_max of each matrix of a stack (0 if none)."""
    s = np.linalg.svd(X, compute_uv=False)
    return np.where(s > rtol * s[:, :1], s, 1.0).prod(axis=1) * (s[:, 0] > 0.0)


def numpy_measures(M, Jj, Jn, rtol=RTOL):
    """DRMM and RMM maps from stacked M (N, n, n), Jj (N, m, n), Jn (N, k, n)."""
    m = Jj.shape[1]
    # one batched solve for both: M^-1 [Jj^T Jn^T]  (N, n, m + k); M is symmetric
    X = np.linalg.solve(M, np.concatenate([Jj, Jn], axis=1).transpose(0, 2, 1))
    E = X[:, :, :m].transpose(0, 2, 1)  # J_j M^-1
    B = X[:, :, m:].transpose(0, 2, 1)  # J_n M^-1
    A = np.matmul(E, _nullspace_projector(B, rtol))
    R = np.matmul(Jj, _nullspace_projector(Jn, rtol))
    return _measure(A, rtol), _measure(R, rtol)


def numpy_end_to_end(arm: PlanarArm, Q, rtol=RTOL):
    M, Jj, Jn = arm.dynamics(Q, 1, 3)
    return numpy_measures(M, Jj, Jn, rtol)


# -- helpers --------------------------------------------------------------------------------------
def _load_model(name: str, attempts: int = 5):
    """bindings.Model(name), retrying a few times: another process may be rebuilding the
    extension (a transient ImportError or OSError)."""
    for i in range(attempts):
        try:
            import bindings

            return bindings.Model(name)
        except (ImportError, OSError) as exc:
            if i == attempts - 1:
                raise SystemExit(
                    f"cannot import bindings ({exc}); rebuild with "
                    "`.venv/bin/pip install -q --no-build-isolation -e .`"
                )
            for mod in [k for k in sys.modules if k == "bindings" or k.startswith("bindings.")]:
                del sys.modules[mod]
            time.sleep(2.0)


def _stale_extension(model, model_name: str) -> str:
    """A warning if the compiled extension looks stale: a runtime C file newer than it, or a model
    table whose description hash differs from generated/<model>/manifest.json."""
    why = []
    try:
        from bindings import _drm

        built = Path(_drm.__file__).stat().st_mtime
        newer = sorted(p.name for p in (ROOT / "runtime").glob("*.[ch]") if p.stat().st_mtime > built)
        if newer:
            why.append(f"runtime/{{{','.join(newer)}}} newer than the extension")
    except (ImportError, OSError, AttributeError):
        pass
    try:
        manifest = json.loads((ROOT / "generated" / model_name / "manifest.json").read_text())
        if manifest.get("description_sha256") != model.description_sha256:
            why.append(f"generated/{model_name} describes another model than the extension's")
    except (OSError, ValueError):
        pass
    if not why:
        return ""
    return ("WARNING: the bindings extension may be stale (" + "; ".join(why) + "): the C sweep may time "
            "old code; rebuild with `.venv/bin/pip install -q --no-build-isolation -e .`")


def _arm_for(model_name: str) -> PlanarArm:
    from codegen import manipulator_model as mm

    manifest = json.loads((ROOT / "generated" / model_name / "manifest.json").read_text())
    notes = manifest.get("notes", {})
    key = notes.get("mass_model")
    if key in mm.MASS_MODELS:
        mass = mm.MASS_MODELS[key]
        com, inertia = mass.com_fraction, mass.inertia
    else:
        com, inertia = float(notes["com_fraction"]), float(notes["inertia"])
    return PlanarArm(mm.N_LINKS, mm.LENGTH, mm.MASS, com, inertia)


def _median_time(fn, repeat: int):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), out


def _rel_diff(a, b):
    """max over the map of |a - b| / max(|a|, |b|) (0 where both are 0), and max |a - b| / max |b|."""
    a, b = np.asarray(a), np.asarray(b)
    den = np.maximum(np.abs(a), np.abs(b))
    pointwise = np.where(den > 0, np.abs(a - b) / np.where(den > 0, den, 1.0), 0.0)
    return float(pointwise.max()), float(np.abs(a - b).max() / np.abs(b).max())


def _blas_info() -> str:
    parts = [f"numpy {np.__version__}"]
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {})
        if blas:
            parts.append(f"BLAS {blas.get('name', '?')} {blas.get('version', '')}".strip())
    except Exception:  # older numpy: no dict mode
        pass
    try:
        import threadpoolctl

        pools = threadpoolctl.threadpool_info()
        parts.append("threadpools: " + ", ".join(
            f"{p.get('internal_api')} {p.get('num_threads')} threads ({p.get('threading_layer', '?')})" for p in pools
        ))
    except ImportError:
        parts.append("threadpoolctl not installed")
    env = {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
           if k in os.environ}
    if env:
        parts.append(" ".join(f"{k}={v}" for k, v in env.items()))
    return "; ".join(parts)


# -- main -----------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.bench_manipulator", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--step", type=float, default=1.0, help="grid step [deg] (default 1: 179 x 179)")
    ap.add_argument("--repeat", type=int, default=7, help="timed runs per implementation (default 7)")
    ap.add_argument("--model", default="manipulator",
                    help="generated 4-link model: manipulator (rod, default) or manipulator_paper")
    ap.add_argument("--goal", type=float, default=20.0,
                    help="speed-up of the C sweep over numpy end-to-end to report against (default 20)")
    args = ap.parse_args(argv)
    if not (0.0 < args.step < 90.0):
        ap.error("--step must lie in (0, 90) degrees")
    if args.repeat < 1:
        ap.error("--repeat must be >= 1")

    model = _load_model(args.model)
    arm = _arm_for(args.model)
    vals, Q = grid(args.step)
    count = Q.shape[0]

    def c_sweep():
        return model.reconfiguration_map(Q, POINT_J, POINT_N, ROWS, ROWS, RTOL)

    # M, J2, J4 from the generated kernels, once per configuration, outside any timed region
    t0 = time.perf_counter()
    Mc = np.empty((count, 4, 4))
    J2c = np.empty((count, 2, 4))
    J4c = np.empty((count, 2, 4))
    for i, q in enumerate(Q):
        Mc[i] = model.mass_matrix(q)
        J2c[i] = model.jacobian(q, POINT_J, ROWS)
        J4c[i] = model.jacobian(q, POINT_N, ROWS)
    t_pre = time.perf_counter() - t0

    # agreement, before timing
    ref = c_sweep()
    d_np, r_np = numpy_end_to_end(arm, Q)
    d_mo, r_mo = numpy_measures(Mc, J2c, J4c)
    Ma, J2a, J4a = arm.dynamics(Q, 1, 3)
    dM = float(np.abs(Ma - Mc).max() / np.abs(Mc).max())
    dJ = float(max(np.abs(J2a - J2c).max(), np.abs(J4a - J4c).max()) / np.abs(J4c).max())
    agree = {
        "drmm (end-to-end)": _rel_diff(d_np, ref["drmm"]),
        "rmm  (end-to-end)": _rel_diff(r_np, ref["rmm"]),
        "drmm (measures only)": _rel_diff(d_mo, ref["drmm"]),
        "rmm  (measures only)": _rel_diff(r_mo, ref["rmm"]),
    }
    worst = max(v[0] for v in agree.values())

    # timing: interleaved rounds, so drifting machine load hits the three alike
    tc, tn, tm = [], [], []
    for _ in range(args.repeat):
        for fn, acc in ((c_sweep, tc), (lambda: numpy_end_to_end(arm, Q), tn),
                        (lambda: numpy_measures(Mc, J2c, J4c), tm)):
            t0 = time.perf_counter()
            fn()
            acc.append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in (("c", tc), ("np", tn), ("mo", tm))}
    best = {k: min(v) for k, v in (("c", tc), ("np", tn), ("mo", tm))}

    print(f"bench_manipulator: model {args.model}, grid {len(vals)} x {len(vals)} = {count} configurations "
          f"(q2, q4 in {vals[0]:g}..{vals[-1]:g} deg, step {args.step:g}), rtol {RTOL:g}, "
          f"median of {args.repeat} runs")
    print(f"  {platform.python_implementation()} {platform.python_version()}, {platform.machine()}, "
          f"{os.cpu_count()} CPUs; {_blas_info()}")
    stale = _stale_extension(model, args.model)
    if stale:
        print(stale)
    print()
    print("agreement with the C sweep (max over the grid of |a-b|/max(|a|,|b|); max |a-b| / max |C|):")
    for name, (pw, nrm) in agree.items():
        print(f"  {name:<22} {pw:.2e}   {nrm:.2e}")
    print(f"  closed-form M, J vs the generated kernels: {dM:.2e}, {dJ:.2e} (relative to max |entry|)")
    print(f"  (M, J2, J4 from the C kernels for 'measures only': {t_pre:.2f} s, once, untimed)")
    print()
    rows = [
        ("C sweep (one C loop: kernels + Cholesky + Jacobi SVDs)", "c"),
        ("numpy end-to-end (closed-form M, J + measures)", "np"),
        ("numpy measures only (M, J precomputed by C)", "mo"),
    ]
    print(f"  {'implementation':<56} {'median':>10} {'min':>10} {'us/config':>10} {'configs/s':>12} {'vs C':>7}")
    for label, k in rows:
        print(f"  {label:<56} {med[k] * 1e3:>8.1f}ms {best[k] * 1e3:>8.1f}ms {med[k] / count * 1e6:>10.2f} "
              f"{count / med[k]:>12.3g} {med[k] / med['c']:>6.1f}x")
    print()
    ratio, ratio_mo = med["np"] / med["c"], med["mo"] / med["c"]
    verdict = "meets" if ratio >= args.goal else "MISSES"
    print(f"C sweep speed-up: {ratio:.1f}x over numpy end-to-end, {ratio_mo:.1f}x over numpy measures only "
          f"(goal {args.goal:g}x end-to-end: {verdict})")
    if worst > 1e-6:
        print(f"WARNING: the maps disagree (max relative difference {worst:.2e})")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
