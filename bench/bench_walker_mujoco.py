"""The walker's speed (runtime/walker.c), and one dynamics step against MuJoCo's mj_step.

``python -m bench.bench_walker_mujoco --bin bench/bin/bench_walker [--out FILE] [--rounds N]
[--reps N] [--nsteps N] [--block N] [--max-time S] [--c-args "..."]`` (``make bench-walker``)

Three measurements, printed as one table and written to ``--out`` (default bench/bin/walker.json):

1. The paper's scenario: bench_walker (C) runs drm_walker_step from bindings/walk.py's start posture
   with the default parameters and K_p = (20, 290, 1100) until a fall or ``--max-time`` simulated
   seconds. It reports simulated s per wall s (best and median of ``--reps`` runs), control periods
   per wall s, and the simulated time actually covered: the walker may fall early.
2. One dynamics step, contact-free, same integrator. Ours: drm_walker_integrate_fixed on the FLAT
   state (17 free coordinates, the supporting foot locked), with the start posture's controller
   torque held (C, timed in bench_walker). MuJoCo: mj_step on generated/humanoid_r_flat/
   humanoid_r_flat.urdf (the same 17 joints, the supporting foot as the fixed base), loaded with
   mujoco.MjModel.from_xml_path as tests/test_humanoid.py does. The joint damping comes from the
   URDF, there is no armature, contacts are disabled (mjDSBL_CONTACT), and the integrator is
   mjINT_EULER, semi-implicit with implicit damping, like ours. Both start from the same state
   with the same applied torque, and are reset every ``--block`` steps outside the timed region.
   MuJoCo runs a block as one ``mj_step(m, d, nstep=block)`` call, a C loop; the Python call
   costs at most a few ns a step. Before timing, the script checks that both integrators give the
   same trajectory over one block. The C timings (one bench_walker process a round) and MuJoCo's
   are interleaved over ``--rounds`` rounds, in an order reversed on odd rounds.
3. The three-gain study: the wall time of the whole C loop (init, reset, stepping) over
   K_p z = 1100, 950, 900, each until 200 support swaps, a fall, or 605 simulated s.

Without mujoco, only our figures are printed. ``--c-args`` goes to every bench_walker run, so the
final scenario can be plugged in: e.g. ``--c-args "--kp 20,290,950 --crouch 0.12 --set v_d=0.5"``
(``bench_walker --help`` lists the options).
"""
from __future__ import annotations

import argparse
import json
import platform
import shlex
import statistics
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "generated" / "humanoid_r_flat" / "humanoid_r_flat.urdf"
URDF_EXT = ROOT / "generated" / "humanoid_r_ext" / "humanoid_r_ext.urdf"
FREE = [f"q{i}" for i in range(2, 19)]  # FLAT's free coordinates, humanoid_r_ext's q[4:]
OFFSET = 4
CHECK_TOL = 1e-9
ISSUE_MUJOCO_NS = 3100.0  # the issue: mj_step on a comparable 18-DOF tree, Euler, 2 ms
GOAL_REALTIME = 1000.0


def run_c(binary: Path, what: str, args: list[str]) -> dict:
    cmd = [str(binary), what, "--json", *args]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"bench-walker: {' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    return json.loads(p.stdout)


def urdf_mass(path: Path) -> float:
    return sum(float(m.get("value")) for m in ET.parse(path).getroot().iter("mass"))


# -- MuJoCo --------------------------------------------------------------------------------------
class MjSide:
    """humanoid_r_flat.urdf in MuJoCo, one MjModel per integrator and step."""

    def __init__(self, mujoco, step: dict):
        import numpy as np

        self.mj, self.np = mujoco, np
        self.base = mujoco.MjModel.from_xml_path(str(URDF))
        ids = [mujoco.mj_name2id(self.base, mujoco.mjtObj.mjOBJ_JOINT, n) for n in FREE]
        if min(ids) < 0:
            raise SystemExit(f"bench-walker: {URDF} lacks joints {[n for n, i in zip(FREE, ids) if i < 0]}")
        self.qadr = np.array([self.base.jnt_qposadr[i] for i in ids])
        self.dof = np.array([self.base.jnt_dofadr[i] for i in ids])
        self.q0 = np.array(step["q0"])[OFFSET:]
        self.qd0 = np.array(step["qd0"])[OFFSET:]
        self.tau = np.array(step["tau"])[OFFSET:]
        self.models = {}
        self.datas = {}

    def model(self, integrator: str, h: float):
        key = (integrator, h)
        if key not in self.models:
            mj = self.mj
            m = mj.MjModel.from_xml_path(str(URDF))
            m.opt.integrator = mj.mjtIntegrator.mjINT_RK4 if integrator == "rk4" else mj.mjtIntegrator.mjINT_EULER
            m.opt.timestep = h
            m.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_CONTACT)
            self.models[key] = m
            self.datas[key] = mj.MjData(m)
        return self.models[key], self.datas[key]

    def reset(self, m, d):
        self.mj.mj_resetData(m, d)
        d.qpos[self.qadr] = self.q0
        d.qvel[self.dof] = self.qd0
        d.qfrc_applied[self.dof] = self.tau

    def run(self, integrator: str, h: float, nsteps: int):
        m, d = self.model(integrator, h)
        self.reset(m, d)
        self.mj.mj_step(m, d, nstep=nsteps)
        return d.qpos[self.qadr].copy(), d.qvel[self.dof].copy()

    def time(self, integrator: str, h: float, nsteps: int, block: int) -> float:
        """ns per mj_step: nsteps steps in blocks from the start state, reset between blocks"""
        m, d = self.model(integrator, h)
        done, el = 0, 0
        while done < nsteps:
            n = min(block, nsteps - done)
            self.reset(m, d)
            t0 = time.perf_counter_ns()
            self.mj.mj_step(m, d, nstep=n)
            el += time.perf_counter_ns() - t0
            done += n
        return el / nsteps

    def info(self) -> dict:
        m, d = self.model("euler", 3e-3)
        self.reset(m, d)
        self.mj.mj_forward(m, d)
        return {
            "version": self.mj.__version__, "urdf": str(URDF.relative_to(ROOT)), "nq": int(m.nq), "nv": int(m.nv),
            "nbody": int(m.nbody), "ngeom": int(m.ngeom), "njnt": int(m.njnt),
            "total_mass_kg": float(m.body_subtreemass[0]),
            "damping": m.dof_damping[self.dof].tolist(), "armature": m.dof_armature[self.dof].tolist(),
            "frictionloss": m.dof_frictionloss[self.dof].tolist(),
            "jnt_limited": int(m.jnt_limited.sum()), "jnt_range_max": float(abs(m.jnt_range).max()),
            "nefc_at_start": int(d.nefc), "ncon_at_start": int(d.ncon),
            "disableflags": int(m.opt.disableflags), "gravity": m.opt.gravity.tolist(),
        }


# -- the driver -----------------------------------------------------------------------------------
def med_min(xs):
    return statistics.median(xs), min(xs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.bench_walker_mujoco", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", type=Path, default=ROOT / "bench" / "bin" / "bench_walker")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "bin" / "walker.json")
    ap.add_argument("--rounds", type=int, default=15, help="interleaved rounds of the step timing")
    ap.add_argument("--reps", type=int, default=7, help="runs of the scenario and of the gain study")
    ap.add_argument("--nsteps", type=int, default=2000, help="steps a round and variant")
    ap.add_argument("--block", type=int, default=250, help="steps between resets to the start state")
    ap.add_argument("--max-time", type=float, default=30.0, help="scenario: simulated seconds at most")
    ap.add_argument("--c-args", default="", help="extra bench_walker options (start state, kp, params)")
    a = ap.parse_args(argv)
    cargs = shlex.split(a.c_args)
    step_args = ["--nsteps", str(a.nsteps), "--block", str(a.block), *cargs]

    try:
        import mujoco
    except ImportError as exc:
        mujoco = None
        print(f"bench-walker: MuJoCo not importable ({exc}): our figures only")

    # 1. the scenario and 3. the gain study (C)
    scen = run_c(a.bin, "scenario", ["--reps", str(a.reps), "--max-time", str(a.max_time), *cargs])
    gains = run_c(a.bin, "gains", ["--reps", str(max(3, a.reps // 2)), *cargs])

    # 2. the step: the check, then the interleaved rounds
    first = run_c(a.bin, "step", ["--reps", "1", *step_args])
    step = first["step"]
    variants = list(step["variants"])  # euler_3ms_call, euler_3ms, euler_2ms, rk4_75us
    ours = {k: [] for k in variants}
    theirs = {k: [] for k in variants if not k.endswith("_call")}
    check, mjinfo, mj = [], None, None
    ok = True
    if mujoco is not None:
        import numpy as np

        mj = MjSide(mujoco, step)
        mjinfo = mj.info()
        for c in step["check"]:
            integ = step["variants"][c["variant"]]["integrator"]
            q, qd = mj.run(integ, c["h"], c["nsteps"])
            dq = float(np.max(np.abs(q - np.array(c["q"])[OFFSET:])))
            dqd = float(np.max(np.abs(qd - np.array(c["qd"])[OFFSET:])))
            moved = float(np.max(np.abs(np.array(c["q"])[OFFSET:] - mj.q0)))
            good = dq <= CHECK_TOL * max(1.0, moved) and dqd <= CHECK_TOL * max(1.0, float(np.max(np.abs(qd))))
            ok &= good
            check.append({"variant": c["variant"], "h": c["h"], "nsteps": c["nsteps"], "max_dq": dq, "max_dqd": dqd,
                          "max_q_travel": moved, "ok": good})
        for k in theirs:  # warm-up
            v = step["variants"][k]
            mj.time(v["integrator"], v["h"], a.nsteps, a.block)
    for r in range(a.rounds):
        order = ["c", "mj"] if r % 2 == 0 else ["mj", "c"]
        for side in order:
            if side == "c":
                res = first if r == 0 else run_c(a.bin, "step", ["--reps", "1", *step_args])
                for k in variants:
                    ours[k].append(res["step"]["variants"][k]["ns"][0])
            elif mj is not None:
                ks = list(theirs) if r % 2 == 0 else list(reversed(list(theirs)))
                for k in ks:
                    v = step["variants"][k]
                    theirs[k].append(mj.time(v["integrator"], v["h"], a.nsteps, a.block))

    # the table
    sc = scen["scenario"]
    p = scen["params"]
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?") \
        if Path("/proc/cpuinfo").exists() else platform.processor()
    print(f"bench-walker: runtime/walker.c on humanoid_r_ext ({scen['cflags']}); "
          f"{'MuJoCo ' + mujoco.__version__ if mujoco else 'no MuJoCo'}; {cpu}")
    print()
    print(f"1. the paper's scenario: drm_walker_step from the start posture, kp = {p['kp']}, "
          f"{'semi-implicit Euler' if p['integrator'] == 1 else 'RK4'}, {p['substeps']} substep(s) a "
          f"{1e3 * p['dt_control']:g} ms period, until a fall or {sc['max_time_s']:g} s")
    print(f"   simulated time covered     {sc['sim_time_s']:.4f} s ({sc['periods']} periods, {sc['swaps']} swaps)")
    if sc["fell"]:
        print(f"   fall                       t = {sc['fall_t']:.4f} s in {sc['fall_mode']} ({sc['fall_reason']})")
    else:
        print("   fall                       none")
    ev = ", ".join(f"{k} {v}" for k, v in sc["event_counts"].items()) or "none"
    print(f"   events                     {sc['events']} ({ev})")
    best, medr = sc["sim_per_wall_best"], sc["sim_per_wall_median"]
    print(f"   simulated s / wall s       best {best:.0f}, median {medr:.0f} over {sc['reps']} runs "
          f"(goal >= {GOAL_REALTIME:.0f}: {'met' if medr >= GOAL_REALTIME else 'not met'})")
    print(f"   control periods / wall s   {sc['periods_per_wall_s_median']:.0f} "
          f"({sc['wall_per_period_us_median']:.2f} us a period)")
    print()
    print(f"2. one dynamics step, contact-free, FLAT (17 DOF): ns per step, median (min) over {a.rounds} "
          f"interleaved rounds of {a.nsteps} steps in blocks of {a.block}")
    if mjinfo:
        print(f"   MuJoCo: {mjinfo['urdf']} (nv {mjinfo['nv']}, {mjinfo['nbody']} bodies, {mjinfo['ngeom']} geoms, "
              f"{mjinfo['total_mass_kg']:.1f} kg), mjDSBL_CONTACT, nefc {mjinfo['nefc_at_start']}; "
              f"damping {'= ours' if np.allclose(mjinfo['damping'], step['damping'][OFFSET:], rtol=0, atol=0) else '!= ours'}, "
              f"armature {max(mjinfo['armature']):g}")
        for c in check:
            print(f"   trajectory check, {c['variant']}, {c['nsteps']} steps: max |dq| {c['max_dq']:.1e}, "
                  f"max |dq'| {c['max_dqd']:.1e} (q travels {c['max_q_travel']:.2f} rad): "
                  f"{'ok' if c['ok'] else 'MISMATCH'}")
    rows = [
        ("euler_3ms", "euler_3ms", "Euler 3 ms (ours: n steps a call)"),
        ("euler_3ms_call", "euler_3ms", "Euler 3 ms (ours: integrate_fixed(w, tau, 3e-3, 1))"),
        ("euler_2ms", "euler_2ms", "Euler 2 ms (ours: n steps a call)"),
        ("rk4_75us", "rk4_75us", "RK4 75 us (ours: n steps a call)"),
    ]
    print(f"   {'':52s} {'ours':>15s} {'MuJoCo mj_step':>15s} {'ours/MuJoCo, median (min)':>26s}")
    table = []
    for ko, km, label in rows:
        om, on = med_min(ours[ko])
        line = f"   {label:52s} {om:8.0f} ({on:5.0f})"
        row = {"row": label, "ours": ko, "ours_median_ns": om, "ours_min_ns": on, "ours_ns": ours[ko]}
        if theirs.get(km):
            mm, mn = med_min(theirs[km])
            line += f" {mm:8.0f} ({mn:5.0f}) {om / mm:19.2f} ({on / mn:.2f})"
            row.update(mujoco=km, mujoco_median_ns=mm, mujoco_min_ns=mn, mujoco_ns=theirs[km], ratio_median=om / mm,
                       ratio_min=on / mn)
        print(line)
        table.append(row)
    if theirs.get("euler_3ms"):
        r3 = statistics.median(ours["euler_3ms"]) / statistics.median(theirs["euler_3ms"])
        r2 = statistics.median(ours["euler_2ms"]) / statistics.median(theirs["euler_2ms"])
        print(f"   goal: a step no dearer than MuJoCo's: median ratio {r3:.2f} at 3 ms, {r2:.2f} at 2 ms "
              f"({'met' if max(r2, r3) <= 1.0 else 'not met'}); the issue quotes {ISSUE_MUJOCO_NS / 1e3:.1f} us "
              f"for MuJoCo (18-DOF tree, Euler, 2 ms)")
    print(f"   for scale: drm_walker_step takes {sc['wall_per_period_us_median']:.1f} us a 3 ms control period "
          f"(median; events, control, settle and refresh included)")
    print()
    g = gains["gains"]
    print(f"3. the three-gain study: each gain until {g['gain_steps']} swaps, a fall or {g['max_time_s']:g} s")
    for run in g["runs"]:
        fall = f"fell at {run['fall_t']:.4f} s ({run['fall_reason']})" if run["fell"] else "no fall"
        print(f"   kp_z {run['kp_z']:6g}: {run['sim_time_s']:8.3f} s simulated, {run['swaps']:3d} swaps, {fall}")
    print(f"   total wall time            min {g['total_wall_s_min']:.3f} s, median {g['total_wall_s_median']:.3f} s "
          f"over {g['reps']} runs")

    out = {
        "what": "bench-walker", "cpu": cpu, "python": platform.python_version(),
        "scenario_config": {k: scen[k] for k in ("model", "params", "mode", "side", "q0", "qd0")},
        "scenario": sc, "gains": g,
        "step": {"nsteps": a.nsteps, "block": a.block, "rounds": a.rounds, "tau": step["tau"], "rows": table,
                 "check": check, "mujoco": mjinfo, "ours_damping": step["damping"],
                 "mass_kg": {"humanoid_r_flat.urdf": urdf_mass(URDF), "humanoid_r_ext.urdf": urdf_mass(URDF_EXT)}},
        "check_ok": ok,
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1))
    print(f"\nwrote {a.out}")
    if not ok:
        print("bench-walker: MuJoCo's trajectory differs from ours: the step comparison is not like for like",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
