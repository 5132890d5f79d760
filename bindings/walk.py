"""``python -m bindings.walk``: one walk of the paper's humanoid (Sections IV-V) from the command line.

    python -m bindings.walk --gain 950 --steps 200 --out DIR

runs the time-stepping simulation (unilateral contacts with Coulomb friction, hard joint stops,
3 ms zero-order-hold control periods) until ``--steps`` support swaps, a fall, or ``--max-time``;
prints steps, stride, speed, step time, the contact states, the limit-cycle test, DRMSI and the
physical invariants of the run (docs/walker.md, "Invariants"); writes DIR/summary.json,
DIR/trajectory.npz and the figures. A run whose invariants fail exits with status 3.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from codegen.humanoid_model import PAPER_WALK

from .cli import options, output
from .cli.extras import require
from .core import DrmError
from .humanoid.gait import START, run
from .humanoid.walker import (DEFAULT_ROOT, FAULTS, INITIAL_RANGE, LEAN_RATE_RANGE, MAX_GAIN, MAX_STEPS, MAX_TIME,
                              PAPER_GAINS, PAPER_STATE, PARAM_SPEC, SWAP_RULES, TARGETS, WALKER_MODELS, default_params)

PROG = "python -m bindings.walk"


def _print_summary(s: dict) -> None:
    fmt = lambda v, u: "n/a" if v is None else f"{v:.3f} {u}"
    print(f"steps walked: {s['steps']}")
    print(f"stride (one step): {fmt(s['stride_m'], 'm')} (paper: {PAPER_WALK['stride_m']:g} m)   speed: "
          f"{fmt(s['speed_kmh'], 'km/h')} (paper: {PAPER_WALK['speed_kmh']:g} km/h)   step time: "
          f"{fmt(s['step_time_s'], 's')}")
    lc = ("none" if s["limit_cycle_step"] is None else
          f"{s['limit_cycle_step']} (period {s['limit_cycle_period']} step{'s' if s['limit_cycle_period'] == 2 else ''})")
    g2 = lambda v: "n/a" if v is None else f"{v:.2g}"
    print(f"limit cycle from step: {lc} (paper: {PAPER_WALK['limit_cycle_step']}); the last sections differ by {g2(s['limit_cycle_residual'])}"
          f" (1 step apart), {g2(s['limit_cycle_residual_period_2'])} (2 steps apart)")
    cs = s["contact_states"]
    top = sorted(cs["fractions"].items(), key=lambda kv: -kv[1])[:6]
    print("contact states: " + ", ".join(f"{k} ({PAPER_STATE.get(k, '?')}) {100 * v:.0f} %" for k, v in top))
    if cs["step_sequences"]:
        seq, n = next(iter(cs["step_sequences"].items()))
        print(f"most frequent step: {seq} ({n} of {max(s['steps'] - 1, 0)} steps)")
    dm = s["drmsi_mean"]
    print(f"DRMSI mean: {'n/a' if dm is None else format(dm, '.1f')} (unit weights); "
          f"{'n/a' if s['drmsi_hundredfold_mean'] is None else format(s['drmsi_hundredfold_mean'], '.4g')} "
          "(hundredfold: a_j = 100^rank_j)")
    inv = s["invariants"]
    bad = [k for k, v in inv.items() if isinstance(v, dict) and not v["ok"]]
    print("invariants: " + ("all met" if not bad else "FAILED: " + ", ".join(bad)) +
          f" (lowest foot point {1e3 * inv['floor_min_z_m']['value']:.3f} mm, largest swap jump "
          f"{inv['swap_position_jump_m']['value']:.1e} m, ledger residual {inv['ledger_residual_J']['value']:.3g} J "
          f"of {inv['ledger_flows_J']['value']:.3g} J of flows)")
    if s["fell"]:
        print(f"FELL at t = {s['fall']['t']:.4f} s in state {s['fall']['state']} ({s['fall']['reason']})")
    else:
        print("no fall")




def _param_type(name: str):
    """The CLI's type= for walker parameter ``name``: PARAM_SPEC's range, checked by argparse."""
    spec = PARAM_SPEC[name]
    if spec[0] == "int":
        return options.integer(int(spec[1]), int(spec[2]))
    return options.finite_float(*spec[1:])


def main(argv=None) -> int:
    prog = PROG
    missing = require("studies", PROG)
    if missing:
        return missing
    from .figures.walk import WALK_LEGACY, write_run
    ap = options.Parser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    d = default_params()
    F = options.finite_float
    ap.add_argument("--gain", type=F(0.0, MAX_GAIN), default=d["kp"][2],
                    help=f"K_p z (lifting) gain [N/m], in [0, {options.num(MAX_GAIN)}] (default {d['kp'][2]:g}; the "
                         f"paper's: {', '.join(f'{g:g}' for g in PAPER_GAINS)})")
    ap.add_argument("--root", choices=WALKER_MODELS, default=DEFAULT_ROOT,
                    help="the walker's model: 4dof, the paper's (the support root free in x, y, z and pitch, its roll "
                         "and yaw held by the ground; default), 6dof (free in all six, the soles' corners the "
                         "contacts), or 6dof_ankle_roll (6dof with an ankle roll joint on each leg, driven by eq. (25))")
    ap.add_argument("--kx", type=F(), default=d["kp"][0], help="K_p x [N/m] (paper 20)")
    ap.add_argument("--ky", type=F(), default=d["kp"][1], help="K_p y [N/m] (paper 290)")
    ap.add_argument("--steps", type=options.integer(1, MAX_STEPS), default=200,
                    help=f"stop after this many support swaps (1..{MAX_STEPS})")
    ap.add_argument("--out", type=Path, default=Path("walk_out"),
                    help="output folder, replaced as a whole when the run is complete (default walk_out)")
    ap.add_argument("--max-time", type=F(0.0, MAX_TIME, lo_open=True), default=None,
                    help=f"simulated seconds at most, in (0, {options.num(MAX_TIME)}] (default 3 s a step + 5 s)")
    real = ("amp_f5", "amp_w11", "period", "mu", "dt_control", "v_d", "head_min_z", "head_y", "target_lead", "erp",
            "amp_f6", "period_f6", "phase_f6", "amp_f7", "phase_f7", "k_ankle", "ankle_rest", "k_trunk",
            "k_roll", "d_roll", "k_level", "d_level", "solver_tol", "solver_reg")
    helps = {"amp_f5": "tau_f5 amplitude [N m] (paper 20)", "amp_w11": "tau_w11 amplitude [N m] (paper 50)",
             "period": "feed-forward period [s] (paper 1.85)", "mu": "friction coefficient (paper 0.7)",
             "dt_control": "control period [s] (paper 3e-3)", "v_d": "head target speed [m/s]",
             "head_min_z": "a head below this is a fall [m]", "head_y": "head target y [m]",
             "target_lead": "step target: its lead over the head at each swap [m]",
             "erp": "fraction of a penetration removed per time step, in [0, 1)",
             "amp_f6": "swing-knee torque amplitude [N m] (a clearance candidate; 0 = off)",
             "period_f6": "its period [s]", "phase_f6": "its phase [rad]",
             "amp_f7": "swing-ankle torque amplitude [N m] (0 = off)", "phase_f7": "its phase [rad]",
             "k_ankle": "return spring on both ankles [N m/rad] (0 = off)", "ankle_rest": "its rest angle [rad]",
             "k_trunk": "spring on the trunk pitch joint q9 [N m/rad] (0 = off)",
             "k_roll": "6dof only: balance torque on the waist roll q11 from the support root's roll [N m/rad] (0 = off)",
             "d_roll": "6dof only: ... and from its rate [N m s/rad] (0 = off)",
             "k_level": "6dof_ankle_roll only: torque on the floating ankle roll q7r levelling its sole [N m/rad] "
                        "(0 = off)",
             "d_level": "6dof_ankle_roll only: ... and against q7r's rate [N m s/rad] (0 = off)",
             "solver_tol": "contact solver: velocity tolerance [m/s]",
             "solver_reg": "contact solver: relative regularisation of W's diagonal"}
    for k in real:
        ap.add_argument("--" + k.replace("_", "-"), type=_param_type(k), default=d[k], dest=k,
                        help=helps[k] + f" (default {d[k]:g})")
    ap.add_argument("--substeps", type=_param_type("substeps"), default=d["substeps"],
                    help="time steps per control period")
    ap.add_argument("--head-z", type=_param_type("head_z"), default=None,
                    help=f"head target height [m] (default {d['head_z']})")
    ap.add_argument("--head-x0", type=_param_type("head_x0"), default=None,
                    help="clock target: x at t = 0 [m] (default: the start head x)")
    ap.add_argument("--target", choices=sorted(TARGETS), default="step",
                    help="head target x_d: step = restarted at each swap, target_lead ahead of the head, moving at "
                         "v_d (default); clock = head_x0 + v_d t")
    ap.add_argument("--swap-rule", choices=sorted(SWAP_RULES), default=[k for k, v in SWAP_RULES.items()
                                                                         if v == d["swap_rule"]][0],
                    help="when the support passes to the landing foot (docs/walker.md)")
    ap.add_argument("--resync", action=argparse.BooleanOptionalAction, default=bool(d["resync_at_swap"]),
                    help="end the control period at each support swap, so the 3 ms sampling restarts at t1")
    toe_max = min(d["upper"]["q1"], d["upper"]["q8"])
    ap.add_argument("--toe-min", type=F(-math.pi, toe_max, hi_open=True), default=d["lower"]["q1"],
                    help=f"the toe joints' lower stop (heel lifted) [rad], in [-pi, {toe_max:g})")
    ap.add_argument("--no-limits", action="store_true", help="no joint stops at all")
    ap.add_argument("--fault", choices=sorted(FAULTS), default="none",
                    help="tests only: a deliberately broken simulator (the invariants must catch it)")
    ap.add_argument("--crouch", type=F(*INITIAL_RANGE), default=START["crouch"],
                    help=f"initial crouch a: q2 = -a, q3 = 2a, q4 = a [rad] (default {START['crouch']})")
    ap.add_argument("--hip-f", type=F(*INITIAL_RANGE), default=START["hip_f"],
                    help=f"initial floating hip q5 [rad] (default {START['hip_f']})")
    ap.add_argument("--knee-f", type=F(*INITIAL_RANGE), default=START["knee_f"],
                    help=f"initial floating knee q6 [rad] (default {START['knee_f']})")
    ap.add_argument("--lean-rate", type=F(*LEAN_RATE_RANGE), default=START["lean_rate"],
                    help="initial forward lean rate about the supporting ankle [rad/s], in [-10, 10]")
    ap.add_argument("--from-search", type=Path, default=None,
                    help="start from a search's best.json (bindings.walk_search): its parameters, overridable")
    ap.add_argument("--settings", choices=("defaults", "paper_closest"), default="defaults",
                    help="defaults: the walker table's; paper_closest: the walking study's settings closest to the "
                         "paper's stride and speed (bindings.humanoid.search.PAPER_CLOSEST), each overridable")
    ap.add_argument("--record-every", type=options.integer(1, None), default=1,
                    help="keep every Nth control period in trajectory.npz (memory is bounded either way)")
    ap.add_argument("--drmsi-every", type=options.integer(0, None), default=10,
                    help="DRMSI sampled every N recorded periods (0: none)")
    ap.add_argument("--no-figures", action="store_true", help="summary and trajectory only")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    params = {k: getattr(a, k) for k in real}
    params["substeps"] = a.substeps
    params["target_mode"] = a.target
    params["swap_rule"] = a.swap_rule
    params["resync_at_swap"] = int(a.resync)
    params["limits"] = 0 if a.no_limits else 1
    params["lower"] = {"q1": a.toe_min, "q8": a.toe_min}
    params["fault"] = a.fault
    for k in ("head_z", "head_x0"):
        if getattr(a, k) is not None:
            params[k] = getattr(a, k)
    init = {"crouch": a.crouch, "hip_f": a.hip_f, "knee_f": a.knee_f, "lean_rate": a.lean_rate}
    if a.from_search is not None and a.settings != "defaults":
        ap.error("argument --settings: not with --from-search (each gives the settings)")
    found = None
    if a.settings == "paper_closest":
        from .humanoid.search import closest_kwargs
        found = closest_kwargs(a.gain)
    if a.from_search is not None:
        import json
        try:
            found = json.loads(a.from_search.read_text())["run_kwargs"]
        except (OSError, ValueError, KeyError) as exc:
            ap.error(f"argument --from-search: cannot read a search result from {a.from_search}: {exc}")
    if found is not None:
        given = {x.split("=")[0].lstrip("-").replace("-", "_") for x in (argv if argv is not None else sys.argv[1:])
                 if x.startswith("--")}
        for k, v in found.items():
            if k == "gain" or k in given:
                continue
            (init if k in init else params)[k] = v
    try:  # before the simulation: a run that cannot be written is not started
        output.check_out_folder(a.out, prog, WALK_LEGACY)
    except output.OutputError as exc:
        ap.error(f"argument --out: {exc}")
    started = output.mark()
    try:
        res = run(gain=a.gain, steps=a.steps, max_time=a.max_time, progress=not a.no_progress,
                  kp=[a.kx, a.ky, a.gain], drmsi_every=a.drmsi_every, record_every=a.record_every, root=a.root,
                  **init, **params)
        s = res["summary"]
        written = write_run(a.out, res, figures=not a.no_figures, progress=not a.no_progress)
    except (KeyboardInterrupt, ValueError, OSError, DrmError) as exc:
        return options.run_failure(prog, exc, a.out, started)
    _print_summary(s)
    print(f"wrote {len(written)} files under {a.out}")
    return 0 if s["invariants"]["all_ok"] else options.EXIT_INVARIANT


if __name__ == "__main__":
    sys.exit(main())

