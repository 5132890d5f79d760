"""The walker's speed (runtime/walker.c), and one time step against MuJoCo's mj_step.

``python -m bench.bench_walker_mujoco --bin bench/bin/bench_walker [--out FILE] [--rounds N]
[--reps N] [--nsteps N] [--block N] [--max-time S] [--gain-steps N]`` (``make bench-walker``)

Three measurements, printed as one table and written to ``--out`` (default bench/bin/walker.json):

1. The default walk: bench_walker (C) runs drm_walker_step from bindings.humanoid.gait.run's start (the
   default parameters, K_p = (20, 290, 1100)) for ``--max-time`` simulated seconds: simulated s per
   wall s and the cost of a 3 ms control period (best and median of ``--reps``).
2. One time step with contacts, the same model and integrator. Ours: drm_walker_integrate, one
   1 ms step a call, from the start posture (the supporting foot flat on the floor, the controller's
   torque at the start held): the kernels, the contact rows, the Gauss-Seidel solve and the
   update. MuJoCo: mj_step on generated/humanoid_r_ext/humanoid_r_ext.urdf (the same 22
   coordinates, joint damping and joint ranges), with a floor and a sphere of 0.1 mm radius at
   each of the walker's six foot contact points, friction 0.7, the elliptic cone, the Euler
   integrator (semi-implicit with implicit damping, like ours) at 1 ms; MuJoCo's three massless
   root bodies get 1e-6 kg (it refuses massless moving bodies). Same start state, same applied
   torque; reset every ``--block`` steps outside the timed region; a block is one
   ``mj_step(m, d, nstep=block)`` call. MuJoCo's contacts are soft, ours rigid: the trajectories
   differ (the JSON gives both models' drift over a block), the work per step is comparable:
   both solve a contact problem on the same tree every step. The C timings (one process a round)
   and MuJoCo's are interleaved over ``--rounds`` rounds.
3. The three-gain study: the wall time of the whole C loop (init, reset, stepping) over
   K_z = 1100, 950, 900, each until ``--gain-steps`` support swaps (default 200) or a fall.

Without mujoco, only our figures are printed.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
URDF_EXT = ROOT / "generated" / "humanoid_r_ext" / "humanoid_r_ext.urdf"
MANIFEST = ROOT / "generated" / "humanoid_r_ext" / "manifest.json"
SPHERE = 1e-4


def run_c(binary: Path, what: str, args: list) -> dict:
    cmd = [str(binary), what, *args]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"bench-walker: {' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    return json.loads(p.stdout)


def start_args() -> tuple[list, np.ndarray, np.ndarray]:
    """bench_walker's --q0/--qd0 for the default start of a walk (bindings.humanoid.gait.run's)"""
    sys.path.insert(0, str(ROOT))
    from bindings.humanoid import gait, walker
    import inspect
    sig = inspect.signature(gait.run).parameters
    q0 = walker.initial_posture(crouch=sig["crouch"].default, hip_f=sig["hip_f"].default,
                                knee_f=sig["knee_f"].default)
    qd0 = np.zeros(walker.NV)
    qd0[walker.IDX["q2"]] = -sig["lean_rate"].default
    fmt = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731
    return ["--q0", fmt(q0), "--qd0", fmt(qd0)], q0, qd0


class MjSide:
    """humanoid_r_ext.urdf in MuJoCo with the walker's foot contact points as small spheres."""

    def __init__(self, mujoco, h: float):
        self.mj = mujoco
        spec = mujoco.MjSpec.from_file(str(URDF_EXT))
        for b in spec.bodies:
            if b.name in ("root_x", "root_y", "root_z"):
                b.mass = 1e-6
                b.inertia = [1e-9, 1e-9, 1e-9]
                b.explicitinertial = True
        man = json.loads(MANIFEST.read_text())
        pts = {p["name"]: p for p in man["points"]}
        contacts = [c["point"] for c in man["notes"]["walker"]["contacts"]]
        bodies = {b.name: b for b in spec.bodies}
        for name in contacts:
            p = pts[name]
            g = bodies[p["link"]].add_geom()
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [SPHERE, 0, 0]
            g.pos = [p["offset"][0], p["offset"][1], p["offset"][2] + SPHERE]
            g.friction = [0.7, 0.0, 0.0]
            g.name = f"contact_{name}"
        floor = spec.worldbody.add_geom()
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [0, 0, 1]
        floor.friction = [0.7, 0.0, 0.0]
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
        spec.option.timestep = h
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        names = man["notes"]["coordinates"]
        ids = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
        if min(ids) < 0:
            raise SystemExit(f"bench-walker: {URDF_EXT} lacks joints {[n for n, i in zip(names, ids) if i < 0]}")
        self.qadr = np.array([self.m.jnt_qposadr[i] for i in ids])
        self.dof = np.array([self.m.jnt_dofadr[i] for i in ids])

    def reset(self, q0, qd0, tau):
        mj, m, d = self.mj, self.m, self.d
        mj.mj_resetData(m, d)
        d.qpos[self.qadr] = q0
        d.qvel[self.dof] = qd0
        d.qfrc_applied[self.dof] = tau

    def time(self, q0, qd0, tau, nsteps: int, block: int) -> float:
        done, el = 0, 0
        while done < nsteps:
            n = min(block, nsteps - done)
            self.reset(q0, qd0, tau)
            t0 = time.perf_counter_ns()
            self.mj.mj_step(self.m, self.d, nstep=n)
            el += time.perf_counter_ns() - t0
            done += n
        return el / nsteps

    def block(self, q0, qd0, tau, n: int):
        self.reset(q0, qd0, tau)
        self.mj.mj_step(self.m, self.d, nstep=n)
        return self.d.qpos[self.qadr].copy(), int(self.d.ncon)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.bench_walker_mujoco", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "bin" / "walker.json")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--nsteps", type=int, default=5000)
    ap.add_argument("--block", type=int, default=250)
    ap.add_argument("--max-time", type=float, default=30.0)
    ap.add_argument("--gain-steps", type=int, default=200, help="support swaps per gain of the study (default 200)")
    a = ap.parse_args(argv)
    start, q0, qd0 = start_args()
    common = start + ["--reps", str(a.reps)]
    scen = run_c(a.bin, "scenario", common + ["--max-time", str(a.max_time)])
    try:
        import mujoco
    except ImportError:
        mujoco = None
    ours, theirs = [], []
    step = None
    mjs = None
    for r in range(a.rounds):
        order = (0, 1) if r % 2 == 0 else (1, 0)
        for which in order:
            if which == 0:
                step = run_c(a.bin, "step", common + ["--nsteps", str(a.nsteps), "--block", str(a.block)])
                ours.append(step["ns_median"])
            elif mujoco is not None:
                if mjs is None:
                    mjs = MjSide(mujoco, step["h"] if step else 1e-3)
                tau = np.array(step["tau"]) if step else np.zeros(len(q0))
                theirs.append(mjs.time(q0, qd0, tau, a.nsteps, a.block))
    gains = run_c(a.bin, "gains", start + ["--reps", "1", "--gain-steps", str(a.gain_steps)])
    ours_ns = statistics.median(ours)
    out = {"machine": platform.processor() or platform.machine(), "scenario": scen, "step_ns": ours,
           "gains": gains, "gain_steps": a.gain_steps}
    step_row = ["one time step with contacts (1 ms, Euler)", f"{ours_ns / 1e3:.2f} us (min {min(ours) / 1e3:.2f})",
                "not installed", ""]
    if theirs:
        qm, ncon = mjs.block(q0, qd0, np.array(step["tau"]), a.block)
        th = statistics.median(theirs)
        out.update(mujoco_version=mujoco.__version__, mujoco_step_ns=theirs, ratio=ours_ns / th,
                   mujoco_ncon_after_block=ncon,
                   drift_after_block_m={"ours": float(np.max(np.abs(np.array(step["q"][:3]) - q0[:3]))),
                                        "mujoco": float(np.max(np.abs(qm[:3] - q0[:3])))})
        step_row[2:] = [f"{th / 1e3:.2f} us (min {min(theirs) / 1e3:.2f})",
                        f"{ours_ns / th:.2f} (min {min(ours) / min(theirs):.2f})"]
    mj = f"MuJoCo {mujoco.__version__} mj_step" if theirs else "MuJoCo mj_step"
    rows = [step_row,
            ["the default walk: a 3 ms control period", f"{scen['period_us_median']:.1f} us (best "
             f"{scen['period_us_best']:.1f}); {scen['realtime_median']:.0f}x real time over {scen['t_sim_s']:.1f} s "
             f"({scen['steps']} steps{', fell' if scen['fell'] else ''})", "", ""],
            [f"three gains x {a.gain_steps} steps (the C loop)", f"{gains['wall_s_best']:.2f} s for "
             f"{gains['t_sim_s']:.0f} s simulated (steps {gains['steps']})", "", ""]]
    print(f"| what | ours | {mj} | ours / MuJoCo |")
    print("|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\nthe step: medians (and minima) of {a.rounds} interleaved rounds of {a.nsteps} steps, reset every "
          f"{a.block}; the walk: median (and best) of {a.reps} runs of {a.max_time:g} s simulated")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
