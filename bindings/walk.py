"""The paper's walking humanoid (Sections IV-V), simulated by runtime/walker.c.

    python -m bindings.walk --gain 1100 --steps 200 --out DIR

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
from typing import Optional

import numpy as np

from . import humanoid as HM
from ._drm import ffi, lib
from .api import DrmError, Model, _check, as_input

MODEL = "humanoid_r_ext"
_WM = getattr(lib, f"drm_walker_model_{MODEL}_get")()
NV = int(_WM.model.nv)
NAMES = [ffi.string(_WM.model.joint_names[i]).decode() for i in range(NV)]
IDX = {n: i for i, n in enumerate(NAMES)}
POINTS = [ffi.string(_WM.model.point_names[i]).decode() for i in range(_WM.model.npoints)]
CONTACTS = [POINTS[_WM.contact_point[c]] for c in range(_WM.ncontacts)]
CONTACT_FOOT = [int(_WM.contact_foot[c]) for c in range(_WM.ncontacts)]
CONTACT_PART = [int(_WM.contact_part[c]) for c in range(_WM.ncontacts)]
ROOT = [int(_WM.root[i]) for i in range(4)]


def _enum(name: str, prefix: str, lower: bool = True) -> dict:
    """The values of walker.h's ``enum name`` by value -> its members' names with the prefix
    dropped (lower case unless told): read from the C declarations cffi parsed, never restated."""
    return {int(v): (k[len(prefix):].lower() if lower else k[len(prefix):])
            for k, v in ffi.typeof(f"enum {name}").relements.items()}


PHASES = _enum("drm_walker_phase", "DRM_WALKER_", lower=False)  # {0: "FLAT", 1: "TOE", 2: "HEEL", 3: "AIR"}
EVENTS = _enum("drm_walker_event", "DRM_WALKER_EV_")
SWAP_RULES = {v: k for k, v in _enum("drm_walker_swap_rule", "DRM_WALKER_SWAP_").items()}
TARGETS = {v: k for k, v in _enum("drm_walker_target", "DRM_WALKER_TARGET_").items()}
FAULTS = {v: k for k, v in _enum("drm_walker_fault", "DRM_WALKER_FAULT_").items()}
MAX_STEPS = 100_000
# the ranges run() checks (the CLI refuses anything else before it starts)
MAX_GAIN = 1e6
MAX_TIME = 1e6
INITIAL_RANGE = (-math.pi, math.pi)  # initial_posture's crouch, hip_f, knee_f [rad]
LEAN_RATE_RANGE = (-10.0, 10.0)
MAX_RECORDS = 200_000  # control periods kept in memory at most: beyond, every other one is dropped

# parameter -> (kind, lower, upper, lower open, upper open): the checks drm_walker_init makes, said
# here with the parameter's name
_REAL = (-math.inf, math.inf, True, True)
PARAM_SPEC = {
    "kp": ("vec3",) + _REAL,
    "amp_f5": ("real",) + _REAL, "amp_w11": ("real",) + _REAL,
    "period": ("real", 0.0, math.inf, True, True),
    "mu": ("real", 0.0, math.inf, False, True),
    "dt_control": ("real", 1e-6, 1.0, False, False),
    "substeps": ("int", 1, 10000, False, False),
    "v_d": ("real",) + _REAL, "head_x0": ("real",) + _REAL, "head_z": ("real",) + _REAL,
    "head_y": ("real",) + _REAL, "head_min_z": ("real",) + _REAL,
    "target_mode": ("choice", TARGETS), "target_lead": ("real",) + _REAL,
    "resync_at_swap": ("bool",), "swap_rule": ("choice", SWAP_RULES), "limits": ("bool",),
    "lower": ("limits",), "upper": ("limits",),
    "erp": ("real", 0.0, 1.0, False, True),
    "solver_tol": ("real", 0.0, math.inf, True, True),
    "solver_iter": ("int", 1, 1_000_000, False, False),
    "solver_reg": ("real", 0.0, 1.0, False, True),
    "amp_f6": ("real",) + _REAL, "period_f6": ("real", 0.0, math.inf, True, True),
    "phase_f6": ("real",) + _REAL, "amp_f7": ("real",) + _REAL, "phase_f7": ("real",) + _REAL,
    "k_ankle": ("real", 0.0, math.inf, False, True), "ankle_rest": ("real",) + _REAL,
    "k_trunk": ("real", 0.0, math.inf, False, True), "fault": ("choice", FAULTS),
}


def _number(name: str, v) -> float:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: expected a number, got {v!r}")
    return float(v)


def _in_range(name: str, x: float, lo, hi, lo_open, hi_open) -> None:
    ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name}: must be finite and in {lb}{lo:g}, {hi:g}{rb}, got {x!r}")


def check_param(name: str, value):
    """The value drm_walker_params takes for ``name``, or ValueError naming it."""
    if name not in PARAM_SPEC:
        raise ValueError(f"unknown walker parameter {name!r}; known: {sorted(PARAM_SPEC)}")
    spec = PARAM_SPEC[name]
    kind = spec[0]
    if kind == "vec3":
        try:
            vals = [_number(f"{name}[{i}]", x) for i, x in enumerate(value)]
        except TypeError:
            raise ValueError(f"{name}: expected 3 numbers, got {value!r}") from None
        if len(vals) != 3:
            raise ValueError(f"{name}: expected 3 numbers, got {len(vals)}")
        for i, x in enumerate(vals):
            _in_range(f"{name}[{i}]", x, *spec[1:])
        return vals
    if kind == "real":
        x = _number(name, value)
        _in_range(name, x, *spec[1:])
        return x
    if kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{name}: expected an integer, got {value!r}")
        _in_range(name, float(value), *spec[1:])
        return int(value)
    if kind == "bool":
        if value in (0, 1, True, False) and not isinstance(value, float):
            return int(bool(value))
        raise ValueError(f"{name}: expected 0 or 1 (or a bool), got {value!r}")
    if kind == "choice":
        choices = spec[1]
        if isinstance(value, str) and value in choices:
            return choices[value]
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and int(value) in choices.values():
            return int(value)
        raise ValueError(f"{name}: expected one of {sorted(choices)}, got {value!r}")
    if kind == "limits":
        # a dict {joint name: value} (the rest as the model has them) or an (nv,) array
        if isinstance(value, dict):
            out = {}
            for k, v in value.items():
                if k not in IDX:
                    raise ValueError(f"{name}: unknown coordinate {k!r}; coordinates are {NAMES}")
                x = _number(f"{name}[{k}]", v)
                if math.isnan(x):
                    raise ValueError(f"{name}[{k}]: must not be NaN")
                out[IDX[k]] = x
            return out
        arr = as_input(value, name, (NV,), finite=False)
        if np.any(np.isnan(arr)):
            raise ValueError(f"{name}: must not hold NaN (use +-inf for no limit)")
        return dict(enumerate(arr.tolist()))
    raise AssertionError(kind)


def default_params() -> dict:
    """The C defaults (drm_walker_default_params), as a dict of Python values."""
    p = ffi.new("drm_walker_params *")
    lib.drm_walker_default_params(_WM, p)
    return _params_dict(p)


def _params_dict(p) -> dict:
    out = {}
    for k, spec in PARAM_SPEC.items():
        if spec[0] == "vec3":
            out[k] = list(getattr(p, k))
        elif spec[0] == "limits":
            out[k] = {NAMES[i]: float(getattr(p, k)[i]) for i in range(NV)}
        else:
            out[k] = getattr(p, k)
    return out


def initial_posture(crouch: float = 0.21, hip_f: float = -0.20, knee_f: float = 0.72) -> np.ndarray:
    """The start: right foot flat, a crouch with a level pelvis (q2 = -a, q3 = 2a, q4 = a), the
    floating (left) leg behind (hip q5 < 0, knee q6 > 0) with its foot off the ground, trunk, arms
    and head upright, at rest: the posture just after toe-off of the rear leg."""
    q = np.zeros(NV)
    for name, v in (("crouch", crouch), ("hip_f", hip_f), ("knee_f", knee_f)):
        x = _number(name, v)
        _in_range(name, x, *INITIAL_RANGE, False, False)
    q[IDX["q2"]], q[IDX["q3"]], q[IDX["q4"]] = -crouch, 2 * crouch, crouch
    q[IDX["q5"]], q[IDX["q6"]] = hip_f, knee_f
    return q


_STATE_SCALARS = ("t", "t1", "x_s", "side", "steps", "phase", "double_support", "contact_mask", "load_mask",
                  "slip_mask", "fall_reason", "fall_t", "fall_phase", "energy", "energy0", "work_tau",
                  "work_damp", "work_contact", "work_stab", "max_step_contact_work", "min_normal_impulse",
                  "max_friction_ratio", "min_foot_z", "period_min_foot_z", "max_stop_overrun", "solver_iter_max",
                  "solver_unconverged", "solver_relaxed", "solver_restarts", "solver_local_fail",
                  "solver_change_max", "flight_time")
_STATE_VECTORS = ("q", "qd", "stop_torque", "tau", "q_swap", "qd_swap", "q_pre_swap", "qd_pre_swap")


class Walker:
    """A C walker with its caller-owned buffer (kept alive by this object); every argument is
    checked here, before any pointer crosses into C."""

    def __init__(self, **params):
        self.params = ffi.new("drm_walker_params *")
        lib.drm_walker_default_params(_WM, self.params)
        for k, v in params.items():
            x = check_param(k, v)
            if k == "kp":
                for i in range(3):
                    self.params.kp[i] = x[i]
            elif k in ("lower", "upper"):
                for i, val in x.items():
                    getattr(self.params, k)[i] = val
            else:
                setattr(self.params, k, x)
        for i in range(NV):
            if not self.params.lower[i] < self.params.upper[i]:
                raise ValueError(f"lower, upper: the range of {NAMES[i]} is empty "
                                 f"({self.params.lower[i]!r} >= {self.params.upper[i]!r})")
        n = lib.drm_walker_work_size(_WM)
        if n == 0:
            raise DrmError(lib.DRM_ERR_DIM, "drm_walker_work_size")
        self._buf = ffi.new("double[]", n)
        out = ffi.new("drm_walker **")
        _check(lib.drm_walker_init(self._buf, n, _WM, self.params, out), "drm_walker_init")
        self.w = out[0]
        self._st = ffi.new("drm_walker_state *")
        self.npoints = int(_WM.model.npoints)
        self.points = list(POINTS)
        self._P = np.zeros((self.npoints, 3))

    def reset(self, q, qd=None, side: int = 0):
        """Start at q (nv), qd (nv, default zero) on support side 0 (right) or 1 (left)."""
        q = as_input(q, "q", (NV,))
        qd = np.zeros(NV) if qd is None else as_input(qd, "qd", (NV,))
        if isinstance(side, bool) or side not in (0, 1):
            raise ValueError(f"side: expected 0 (right) or 1 (left), got {side!r}")
        st = lib.drm_walker_reset(self.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", qd), int(side))
        if st == lib.DRM_ERR_DOMAIN:
            raise ValueError("q: a foot contact point is more than 1 mm below the floor")
        _check(st, "drm_walker_reset")

    def step(self):
        _check(lib.drm_walker_step(self.w), "drm_walker_step")

    def integrate(self, tau, duration: float, nsteps: int):
        """nsteps time steps over duration [s] with the fixed torque tau (nv), no controller, no swap."""
        tau = as_input(tau, "tau", (NV,))
        d = _number("duration", duration)
        _in_range("duration", d, 0.0, 1e3, True, False)
        if isinstance(nsteps, bool) or not isinstance(nsteps, (int, np.integer)) or not 1 <= nsteps <= 10**7:
            raise ValueError(f"nsteps: expected an integer in [1, 1e7], got {nsteps!r}")
        _check(lib.drm_walker_integrate(self.w, ffi.from_buffer("double[]", tau), d, int(nsteps)),
               "drm_walker_integrate")

    def swap_map(self, q, qd):
        q = as_input(q, "q", (NV,))
        qd = as_input(qd, "qd", (NV,))
        qn, qdn = np.zeros(NV), np.zeros(NV)
        _check(lib.drm_walker_swap_map(self.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", qd),
                                       ffi.from_buffer("double[]", qn), ffi.from_buffer("double[]", qdn)),
               "drm_walker_swap_map")
        return qn, qdn

    def state(self) -> dict:
        """The state after the last call, copied into numpy arrays and Python numbers."""
        _check(lib.drm_walker_get_state(self.w, self._st), "drm_walker_get_state")
        s = self._st
        nc = len(CONTACTS)
        buf = lambda a, n: np.frombuffer(ffi.buffer(a), dtype=np.float64)[:n].copy()
        out = {k: getattr(s, k) for k in _STATE_SCALARS}
        for k in _STATE_VECTORS:
            out[k] = buf(getattr(s, k), NV)
        out["force"] = np.frombuffer(ffi.buffer(s.force), dtype=np.float64).reshape(-1, 3)[:nc].copy()
        out["slip_velocity"] = np.frombuffer(ffi.buffer(s.slip_velocity), dtype=np.float64).reshape(-1, 2)[:nc].copy()
        out["fell"] = bool(s.fell)
        out["events"] = [(EVENTS.get(s.ev_kind[i], str(s.ev_kind[i])), s.ev_t[i], s.ev_arg[i]) for i in range(s.n_ev)]
        out["events_lost"] = s.ev_lost
        return out

    def world_points(self) -> dict:
        _check(lib.drm_walker_points(self.w, ffi.from_buffer("double[]", self._P)), "drm_walker_points")
        return dict(zip(self.points, self._P.copy()))


def state_label(phase: int, ds: int, slipping: bool) -> str:
    """The contact state of the support: FLAT, TOE, HEEL or AIR, '+DS' in double support, '+SLIP'
    while a loaded support contact slides."""
    return PHASES[int(phase)] + ("+DS" if ds else "") + ("+SLIP" if slipping else "")


# the paper's state numerals (Fig. 10/11) for the labels above: docs/walker.md says how they map
PAPER_STATE = {"FLAT": "II", "TOE": "III", "FLAT+SLIP": "IV", "TOE+SLIP": "IV'", "HEEL": "V", "HEEL+SLIP": "V'",
               "FLAT+DS": "VII", "TOE+DS": "VI", "HEEL+DS": "VI'", "FLAT+DS+SLIP": "VII'", "TOE+DS+SLIP": "VI+slip",
               "HEEL+DS+SLIP": "VI'+slip", "AIR": "air", "AIR+DS": "VI'", "AIR+DS+SLIP": "VI'+slip"}


def _support_bits(mask: int, foot: int = 0) -> int:
    return sum(1 << c for c in range(len(CONTACTS)) if mask & (1 << c) and CONTACT_FOOT[c] == foot)


# The waist link (link 4) turns about the hip axis, which the stance hip q4, the floating hip q5 and
# the trunk pitch q9 share: q -> q + d * WAIST_MODE turns that link alone and changes nothing else
# (M, h, g, every named point and Jacobian are invariant: tests/test_walker.py checks it), so the
# waist's angle is a cyclic coordinate and drifts freely along a gait.
WAIST_MODE = np.zeros(NV)
WAIST_MODE[[IDX["q4"], IDX["q5"]]] = 1.0
WAIST_MODE[IDX["q9"]] = -1.0
_NOT_WAIST = [i for i in range(NV) if i not in (IDX["q4"], IDX["q5"], IDX["q9"])]


def waist_pitch(q, wrap: bool = True) -> np.ndarray:
    """The waist link's (the pelvis bar's) world pitch about +y: the root pitch plus the supporting
    chain's pitch joints up to the hip, each with its axis' sign (q1..q3 turn about -y, q4 about
    +y), wrapped to (-pi, pi] unless ``wrap`` is False. WAIST_MODE turns it and nothing else."""
    q = np.asarray(q, dtype=float)
    a = q[..., ROOT[3]] - q[..., IDX["q1"]] - q[..., IDX["q2"]] - q[..., IDX["q3"]] + q[..., IDX["q4"]]
    return np.angle(np.exp(1j * a)) if wrap else a


def poincare_section(q, qd) -> np.ndarray:
    """The Poincare section's coordinates of a post-swap state: q and q' without the two
    symmetries of the dynamics, the forward position tx and the waist's angle (q4, q5, q9 replaced
    by q4 + q9 and q5 + q9, which WAIST_MODE leaves unchanged)."""
    def reduce(v):
        v = np.asarray(v, dtype=np.float64)
        return np.concatenate([v[_NOT_WAIST], [v[IDX["q4"]] + v[IDX["q9"]], v[IDX["q5"]] + v[IDX["q9"]]]])
    return np.concatenate([reduce(q)[1:], reduce(qd)])


def _section_gaps(sections: list, period: int) -> np.ndarray:
    """max-norm differences between post-swap sections `period` steps apart (one per pair)"""
    X = np.array(sections)
    return np.max(np.abs(X[period:] - X[:-period]), axis=1)


def poincare_limit_cycle(sections: list, tol: float, period: int = 1) -> Optional[int]:
    """The first step k from which every later Poincare section (poincare_section of the state
    just after each support swap) stays within tol (max-norm) of the one `period` steps later:
    period 1, a gait whose left and right steps are mirror images; period 2, a gait cycle of a left
    and a right step that differ (in the model world, which mirrors every other step). None if
    never (or fewer than 4 comparisons after it)."""
    if period < 1:
        raise ValueError("period: need >= 1")
    if len(sections) < 4 + period:
        return None
    d = _section_gaps(sections, period)
    for k in range(len(d) - 3):
        if np.all(d[k:] < tol):
            return k + 1
    return None


def _residual(sections: list, period: int) -> Optional[float]:
    """max-norm difference between post-swap sections `period` steps apart over the last 5 steps"""
    if len(sections) < 5 + period:
        return None
    return float(np.max(_section_gaps(sections[-(5 + period):], period)))


# -- invariants ---------------------------------------------------------------------------------------
# the limits a reported run must meet (docs/walker.md, "Invariants"); none is a tuning knob
FLOOR_TOL = 1e-3          # no foot point below z = -1 mm
SWAP_POS_TOL = 1e-9       # every point's position [m] and velocity [m/s] continuous across a swap
SWAP_ENERGY_TOL = 1e-9    # mechanical energy across a swap [J]
IMPACT_TOL = 1e-9         # a step's impulses add no kinetic energy against the free step [J]
PULL_TOL = 0.0            # normal impulses never negative [N s]
STOP_TOL = math.radians(1.0)  # a joint at most 1 degree past its stop
FRICTION_TOL = 1e-9       # |p_t| <= mu p_n (relative)

def _role_swap(n: str) -> str:
    if n.endswith("_s"):
        return n[:-2] + "_f"
    if n.endswith("_f"):
        return n[:-2] + "_s"
    return n


_MODEL_CACHE: dict = {}


def ext_model() -> Model:
    """The walker's model (humanoid_r_ext) as a bindings.api.Model, loaded once per process."""
    if "ext" not in _MODEL_CACHE:
        _MODEL_CACHE["ext"] = Model(MODEL)
    return _MODEL_CACHE["ext"]


def spring_energy(q, params: Optional[dict] = None) -> float:
    """The passive springs' energy (the ankles' return springs and the trunk pitch spring,
    docs/walker.md) for walker parameters ``params`` (default_params() if None)."""
    p = default_params() if params is None else params
    q = np.asarray(q, dtype=float)
    ankles = (int(_WM.ankle_f), int(_WM.swap_source[_WM.ankle_f]))
    e = sum(0.5 * p["k_ankle"] * (q[j] - p["ankle_rest"]) ** 2 for j in ankles)
    return float(e + 0.5 * p["k_trunk"] * q[int(_WM.trunk_pitch)] ** 2)


def mechanical_energy(q, qd, params: Optional[dict] = None) -> float:
    """Kinetic + gravitational + the springs' energy of a state, from the model's own kernels (M
    and the COM) and the spring constants: an oracle independent of the walker's code."""
    m = ext_model()
    return float(0.5 * qd @ m.mass_matrix(q) @ qd - m.total_mass * (m.gravity_vector @ m.com(q))
                 + spring_energy(q, params))


def true_world_kinematics(q, qd, side: int):
    """Every named point's true-world position and velocity (npoints, 3) from the model's kernels,
    the model world mirrored back when side == 1."""
    m = ext_model()
    P = m.point_positions(q)
    V = (m.jacobians(q) @ qd)[:, :3]
    if side:
        P, V = P * [1, -1, 1], V * [1, -1, 1]
    return P, V


def swap_continuity(q_pre, qd_pre, side_pre, q_post, qd_post, side_post) -> dict:
    """How far the support swap moved anything: every named point's world position and velocity
    and the mechanical energy, before against after (names trade roles, _s <-> _f), from the
    model's kernels, not from the walker's swap map."""
    Pa, Va = true_world_kinematics(q_pre, qd_pre, side_pre)
    Pb, Vb = true_world_kinematics(q_post, qd_post, side_post)
    perm = [POINTS.index(_role_swap(n)) for n in POINTS]
    return {"position_m": float(np.max(np.abs(Pa - Pb[perm]))),
            "velocity_mps": float(np.max(np.abs(Va - Vb[perm]))),
            "energy_J": abs(mechanical_energy(q_pre, qd_pre) - mechanical_energy(q_post, qd_post))}


def invariants(final: dict, swaps: list, min_foot_z: float) -> dict:
    """The physical invariants of a run (docs/walker.md, "Invariants"), each {value, limit, ok}:
    from the C's running extremes over every time step (floor, impulses, impacts, stops, friction)
    and from the model's kernels at every swap (continuity)."""
    def item(value, limit, ok):
        return {"value": value, "limit": limit, "ok": bool(ok)}
    cont = [swap_continuity(*s) for s in swaps]
    worst = {k: max([c[k] for c in cont], default=0.0) for k in ("position_m", "velocity_mps", "energy_J")}
    led = final["energy"] - final["energy0"] - (final["work_tau"] - final["work_damp"] + final["work_contact"])
    flows = abs(final["work_tau"]) + abs(final["work_damp"]) + abs(final["work_contact"])
    out = {
        "floor_min_z_m": item(min_foot_z, -FLOOR_TOL, min_foot_z >= -FLOOR_TOL),
        "swap_position_jump_m": item(worst["position_m"], SWAP_POS_TOL, worst["position_m"] <= SWAP_POS_TOL),
        "swap_velocity_jump_mps": item(worst["velocity_mps"], SWAP_POS_TOL, worst["velocity_mps"] <= SWAP_POS_TOL),
        "swap_energy_jump_J": item(worst["energy_J"], SWAP_ENERGY_TOL, worst["energy_J"] <= SWAP_ENERGY_TOL),
        "impact_max_energy_added_J": item(final["max_step_contact_work"], IMPACT_TOL,
                                          final["max_step_contact_work"] <= IMPACT_TOL),
        "min_normal_impulse_Ns": item(final["min_normal_impulse"], PULL_TOL,
                                      final["min_normal_impulse"] >= -PULL_TOL or
                                      final["min_normal_impulse"] == math.inf),
        "max_stop_overrun_rad": item(final["max_stop_overrun"], STOP_TOL, final["max_stop_overrun"] <= STOP_TOL),
        "max_friction_ratio": item(final["max_friction_ratio"], 1.0 + FRICTION_TOL,
                                   final["max_friction_ratio"] <= 1.0 + FRICTION_TOL),
        # first order in h: reported with the flows it closes against, tested for convergence
        "ledger_residual_J": item(led, None, True),
        "ledger_flows_J": item(flows, None, True),
        "penetration_correction_J": item(final["work_stab"], None, True),
        "solver_unconverged_steps": item(final["solver_unconverged"], 0, final["solver_unconverged"] == 0),
        "solver_relaxed_steps": item(final["solver_relaxed"], None, True),
    }
    out["all_ok"] = all(v["ok"] for v in out.values() if isinstance(v, dict))
    return out


# -- a run --------------------------------------------------------------------------------------------
def drm_model_for(phase: int) -> Optional[str]:
    """The fixed-base model the paper's DRM uses in a support phase: the foot-flat model (17 DOF,
    q2..q18) with the foot flat, the toe model (18 DOF, q1..q18) with the heel off; none on the
    heel alone or with the supporting foot off the ground (docs/walker.md, "DRMSI")."""
    return {"FLAT": "flat", "TOE": "toe"}.get(PHASES.get(int(phase)))


def gait_measure(q_ext, phase: int, scheme: str = "unit") -> Optional[dict]:
    """bindings.humanoid.measure_support() at one walker state (model-world right-support
    coordinates) with the model drm_model_for(phase) names; None where it names none. Left support
    is the mirror image of right support and has the same measures, so the right-support models
    serve both."""
    which = drm_model_for(phase)
    if which is None:
        return None
    q1 = IDX["q1"]
    return HM.measure_support(which, np.asarray(q_ext, dtype=float)[q1:q1 + 18], HM.DEFAULT_RTOL, scheme)


def gait_drmsi(Q: np.ndarray, phases: np.ndarray, progress: bool = False, weights: str = "unit") -> np.ndarray:
    """DRMSI (eq. 24, head position as the prior task) at walker states Q (N x nv) in phases
    (gait_measure: the foot-flat model in FLAT, the toe model in TOE, NaN elsewhere).
    ``weights``: the a_j of bindings.humanoid (``unit``, or ``hundredfold`` = 100^rank_j: the
    paper's singular values scaled by 100), or ``both``: an (N, 2) array, unit then hundredfold,
    from one evaluation."""
    schemes = ("unit", "hundredfold") if weights == "both" else (weights,)
    for sc in schemes:
        HM.weight(0, sc)  # an unknown scheme fails here, before any work
    Q = np.asarray(Q, dtype=float)
    out = np.full((len(Q), len(schemes)), np.nan)
    which = np.array([drm_model_for(p) or "" for p in phases]) if len(Q) else np.zeros(0, dtype=str)
    q1 = IDX["q1"]
    groups = [(w, np.flatnonzero(which == w)) for w in ("flat", "toe")]
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=sum(len(ix) for _, ix in groups), desc="DRMSI", unit="posture", file=sys.stderr)
        except Exception:
            pass
    # each support model's postures in batches (HM.drmsi_many: the numbers gait_measure gives one by one)
    for w, ix in groups:
        q18 = Q[ix, q1:q1 + 18]
        qv = q18[:, 1:] if w == "flat" else q18
        for c0 in range(0, len(ix), 256):
            out[ix[c0:c0 + 256]] = HM.drmsi_many(HM.support_model(w), qv[c0:c0 + 256], HM.DEFAULT_RTOL, schemes)
            if bar is not None:
                bar.update(len(ix[c0:c0 + 256]))
    if bar is not None:
        bar.close()
    return out if weights == "both" else out[:, 0]


class _Recorder:
    """Per control period records, at most max_records of them: when full, every other one is
    dropped and the interval doubles (memory stays bounded however long the run)."""

    def __init__(self, every: int, max_records: int):
        self.every, self.max = every, max_records
        self.rows: dict = {}
        self.k = 0

    def due(self) -> bool:
        return self.k % self.every == 0

    def add(self, row: dict):
        for key, v in row.items():
            self.rows.setdefault(key, []).append(v)
        if len(self.rows["t"]) >= self.max:
            for key in self.rows:
                self.rows[key] = self.rows[key][::2]
            self.every *= 2

    def arrays(self) -> dict:
        return {k: np.array(v) for k, v in self.rows.items()}


def _labels(phase, ds, slip_support) -> list:
    return [state_label(p, d, s) for p, d, s in zip(phase, ds, slip_support)]


def contact_state_stats(t: np.ndarray, labels: list, swaps: list) -> dict:
    """Time spent in each contact state (total and as a fraction), and the typical sequence of
    states within a step (between two swaps: the most frequent one)."""
    if len(t) < 2:
        return {"durations_s": {}, "fractions": {}, "step_sequences": {}}
    dt = np.diff(t, prepend=t[0])
    dur: dict = {}
    for lab, d in zip(labels, dt):
        dur[lab] = dur.get(lab, 0.0) + float(d)
    total = sum(dur.values()) or 1.0
    seqs: dict = {}
    bounds = [s for s in swaps]
    for a, b in zip(bounds, bounds[1:]):
        idx = [i for i in range(len(t)) if a < t[i] <= b]
        seq = []
        for i in idx:
            if not seq or seq[-1] != labels[i]:
                seq.append(labels[i])
        key = " -> ".join(seq)
        seqs[key] = seqs.get(key, 0) + 1
    top = dict(sorted(seqs.items(), key=lambda kv: -kv[1])[:5])
    return {"durations_s": dur, "fractions": {k: v / total for k, v in dur.items()}, "step_sequences": top}


# the start (docs/walker.md, "Start"): a setting from the search, like the parameters' defaults
START = {"crouch": 0.21, "hip_f": -0.20, "knee_f": 0.72, "lean_rate": 0.0}


def run(gain: float = 1100.0, steps: int = 200, max_time: Optional[float] = None, progress: bool = True,
        crouch: float = START["crouch"], hip_f: float = START["hip_f"], knee_f: float = START["knee_f"],
        lean_rate: float = START["lean_rate"],
        record_every: int = 1, drmsi_every: int = 10, max_records: int = MAX_RECORDS, **params) -> dict:
    """One walk: reset at initial_posture(crouch, hip_f, knee_f) with the supporting ankle turning
    at -lean_rate (the body leaning forward about it), step until ``steps`` swaps, a fall or
    ``max_time``; returns {"summary": ..., "trajectory": ...} (docs/walker.md, "Outputs")."""
    g = _number("gain", gain)
    _in_range("gain", g, 0.0, MAX_GAIN, False, False)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"steps: expected an integer in [1, {MAX_STEPS}], got {steps!r}")
    for name, v in (("record_every", record_every), ("max_records", max_records)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name}: expected an integer >= 1, got {v!r}")
    if isinstance(drmsi_every, bool) or not isinstance(drmsi_every, (int, np.integer)) or drmsi_every < 0:
        raise ValueError(f"drmsi_every: expected an integer >= 0, got {drmsi_every!r}")
    lr = _number("lean_rate", lean_rate)
    _in_range("lean_rate", lr, *LEAN_RATE_RANGE, False, False)
    kp = params.pop("kp", None) or [20.0, 290.0, g]
    w = Walker(kp=kp, **params)
    if max_time is None:
        max_time = 3.0 * steps + 5.0
    mt = _number("max_time", max_time)
    _in_range("max_time", mt, 0.0, MAX_TIME, True, False)
    q0 = initial_posture(crouch, hip_f, knee_f)
    qd0 = np.zeros(NV)
    qd0[IDX["q2"]] = -lr
    w.reset(q0, qd0)
    head0 = w.world_points()["head"]
    if "head_x0" not in params:  # the clock target starts at the head
        p2 = dict(params, kp=kp, head_x0=float(head0[0]))
        w = Walker(**p2)
        w.reset(q0, qd0)
    dt = w.params.dt_control
    nper = int(math.ceil(mt / dt)) + steps + 1
    rec = _Recorder(record_every, max_records)
    seq, swap_t, swap_states, sections, swap_x = [], [], [], [], []
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=steps, unit="step", file=sys.stderr)
        except Exception:  # tqdm missing: run quietly
            bar = None
    prev_side = 0
    min_z = math.inf
    try:
        for k in range(nper):
            w.step()
            s = w.state()
            for name, t, arg in s["events"]:
                if len(seq) < 4000:
                    seq.append({"t": t, "event": name, "arg": CONTACTS[arg] if name in ("touchdown", "release", "slip",
                                                                                        "stick") else
                                (NAMES[arg] if name in ("stop", "stop_off") else arg)})
            swapped = any(e[0] == "swap" for e in s["events"])
            if swapped:
                swap_t.append(s["t1"])
                swap_states.append((s["q_pre_swap"], s["qd_pre_swap"], prev_side, s["q_swap"], s["qd_swap"],
                                    s["side"]))
                sections.append(poincare_section(s["q_swap"], s["qd_swap"]))
                swap_x.append(float(s["q_swap"][ROOT[0]]))
                if bar is not None:
                    bar.update(1)
            prev_side = s["side"]
            min_z = min(min_z, s["period_min_foot_z"])
            rec.k = k
            if rec.due() or s["fell"] or swapped:
                P = w.world_points()
                sup_slip = bool(_support_bits(s["slip_mask"]))
                rec.add({"t": s["t"], "q": s["q"], "qd": s["qd"], "side": s["side"], "phase": s["phase"],
                         "ds": s["double_support"], "slip": int(sup_slip), "contact_mask": s["contact_mask"],
                         "load_mask": s["load_mask"], "slip_mask": s["slip_mask"], "force": s["force"],
                         "tau": s["tau"], "energy": s["energy"], "work_tau": s["work_tau"],
                         "work_damp": s["work_damp"], "work_contact": s["work_contact"],
                         "min_foot_z": s["period_min_foot_z"], "head": P["head"], "neck": P["neck"],
                         "points": np.array([P[n] for n in w.points])})
            if s["fell"] or s["steps"] >= steps or s["t"] >= mt - 1e-12:
                break
    finally:
        if bar is not None:
            bar.close()
    s = w.state()
    P = w.world_points()
    traj = rec.arrays()
    traj["point_names"] = np.array(w.points)
    traj["contact_names"] = np.array(CONTACTS)
    traj["waist_pitch"] = waist_pitch(traj["q"]) if len(traj.get("t", [])) else np.zeros(0)
    traj["swap_t"] = np.array(swap_t)
    traj["swap_q"] = np.array([x[3] for x in swap_states]).reshape(-1, NV)
    traj["swap_qd"] = np.array([x[4] for x in swap_states]).reshape(-1, NV)
    stride = speed = step_time = step_time_sd = None
    if len(swap_t) >= 2:
        d = np.diff(swap_x)
        stride = float(np.mean(d))
        speed = float((swap_x[-1] - swap_x[0]) / (swap_t[-1] - swap_t[0]) * 3.6)
        st_ = np.diff(swap_t)
        step_time, step_time_sd = float(np.mean(st_)), float(np.std(st_))
    lc_step, lc_period = poincare_limit_cycle(sections, 1e-3), 1
    if lc_step is None:
        lc_step, lc_period = poincare_limit_cycle(sections, 1e-3, period=2), 2
    if lc_step is None:
        lc_period = None
    t = traj.get("t", np.zeros(0))
    labels = _labels(traj.get("phase", []), traj.get("ds", []), traj.get("slip", []))
    inv = invariants(s, swap_states, min_z)
    ds_frac = float(np.mean(traj["ds"])) if len(t) else None
    summary = {
        "steps": int(s["steps"]),
        "fell": s["fell"],
        "fall": ({"t": s["fall_t"], "state": PHASES[s["fall_phase"]], "reason": EVENTS.get(s["fall_reason"])}
                 if s["fell"] else None),
        "stride_m": stride,
        "stride_note": "forward travel of the supporting toe link per support swap (one step)",
        "speed_kmh": speed,
        "step_time_s": step_time,
        "step_time_sd_s": step_time_sd,
        "limit_cycle_step": lc_step,
        "limit_cycle_period": lc_period,
        "limit_cycle_test": ("max-norm difference < 1e-3 between post-swap states (q, q' without tx and the waist's "
                             "free angle) 1 step apart (period 1), else 2 steps apart (period 2), from that step on"),
        "limit_cycle_residual": _residual(sections, 1),
        "limit_cycle_residual_period_2": _residual(sections, 2),
        "contact_states": contact_state_stats(t, labels, swap_t),
        "double_support_fraction": ds_frac,
        "flight_time_s": s["flight_time"],
        "state_sequence": seq,
        "invariants": inv,
        "solver": {k: s[k] for k in ("solver_iter_max", "solver_unconverged", "solver_relaxed", "solver_restarts",
                                     "solver_local_fail", "solver_change_max")},
        "energy_ledger_J": {k: s[k] for k in ("energy", "energy0", "work_tau", "work_damp", "work_contact",
                                               "work_stab")},
        "waist_pitch_range_rad": ([float(np.min(traj["waist_pitch"])), float(np.max(traj["waist_pitch"]))]
                                  if len(t) else None),
        "t_end": s["t"],
        "head_end": P["head"].tolist(),
        "head_z_mean_m": float(np.mean(traj["head"][:, 2])) if len(t) else None,
        "knee_s_mean_rad": float(np.mean(traj["q"][:, IDX["q3"]])) if len(t) else None,
        "drmsi_mean": None,
        "drmsi_hundredfold_mean": None,
        "record_every_final": rec.every,
        "kp": list(kp),
        "params": _params_dict(w.params),
        "initial": {"crouch": crouch, "hip_f": hip_f, "knee_f": knee_f, "lean_rate": lr},
    }
    if drmsi_every > 0 and len(t):
        idx = np.arange(0, len(t), drmsi_every)
        traj["drmsi_t"] = t[idx]
        both = gait_drmsi(traj["q"][idx], traj["phase"][idx], progress=progress, weights="both")
        traj["drmsi"], traj["drmsi_hundredfold"] = both[:, 0], both[:, 1]
        ok = np.isfinite(both[:, 0])
        if np.any(ok):
            summary["drmsi_mean"] = float(np.mean(both[ok, 0]))
            summary["drmsi_hundredfold_mean"] = float(np.mean(both[ok, 1]))
        summary["drmsi_evaluated_fraction"] = float(np.mean(ok))
        summary["drmsi_sample_period_s"] = float(drmsi_every * dt * rec.every)
    else:
        traj["drmsi_t"] = np.zeros(0)
        traj["drmsi"] = np.zeros(0)
        traj["drmsi_hundredfold"] = np.zeros(0)
    return {"summary": summary, "trajectory": traj}


WALK_LEGACY = ("summary.json", "trajectory.npz")  # what a run wrote before the folder marker


def write_run(out: Path, res: dict, figures: bool = True, progress: bool = False) -> list:
    """DIR/summary.json, DIR/trajectory.npz and (figures=True) the figures and animation of
    bindings.walk_figures, written into a temporary sibling of DIR that replaces DIR when complete
    (bindings._io.staged_folder: an interrupted write leaves the old DIR as it was). Returns the
    paths under DIR."""
    from . import _io
    out = Path(out)
    with _io.staged_folder(out, "python -m bindings.walk", WALK_LEGACY) as tmp:
        written = [_io.write_json(tmp / "summary.json", res["summary"])]
        written.append(_io._atomic(tmp / "trajectory.npz", lambda f: np.savez_compressed(f, **res["trajectory"])))
        if figures:
            from . import walk_figures
            written += walk_figures.write_figures(tmp, res["trajectory"], res["summary"], progress=progress)
    return [out / Path(p).relative_to(tmp) for p in written]


def _print_summary(s: dict) -> None:
    fmt = lambda v, u: "n/a" if v is None else f"{v:.3f} {u}"
    print(f"steps walked: {s['steps']}")
    print(f"stride (one step): {fmt(s['stride_m'], 'm')} (paper: 0.43 m)   speed: {fmt(s['speed_kmh'], 'km/h')} "
          f"(paper: 2.15 km/h)   step time: {fmt(s['step_time_s'], 's')}")
    lc = ("none" if s["limit_cycle_step"] is None else
          f"{s['limit_cycle_step']} (period {s['limit_cycle_period']} step{'s' if s['limit_cycle_period'] == 2 else ''})")
    g2 = lambda v: "n/a" if v is None else f"{v:.2g}"
    print(f"limit cycle from step: {lc} (paper: 21); the last sections differ by {g2(s['limit_cycle_residual'])}"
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
    from . import _cli
    spec = PARAM_SPEC[name]
    if spec[0] == "int":
        return _cli.integer(int(spec[1]), int(spec[2]))
    return _cli.finite_float(*spec[1:])


def main(argv=None) -> int:
    from . import _cli, _io
    prog = "python -m bindings.walk"
    ap = _cli.Parser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    d = default_params()
    F = _cli.finite_float
    ap.add_argument("--gain", type=F(0.0, MAX_GAIN), default=1100.0,
                    help=f"K_p z (lifting) gain [N/m], in [0, {_cli.num(MAX_GAIN)}] (paper: 1100, 950, 900)")
    ap.add_argument("--kx", type=F(), default=d["kp"][0], help="K_p x [N/m] (paper 20)")
    ap.add_argument("--ky", type=F(), default=d["kp"][1], help="K_p y [N/m] (paper 290)")
    ap.add_argument("--steps", type=_cli.integer(1, MAX_STEPS), default=200,
                    help=f"stop after this many support swaps (1..{MAX_STEPS})")
    ap.add_argument("--out", type=Path, default=Path("walk_out"),
                    help="output folder, replaced as a whole when the run is complete (default walk_out)")
    ap.add_argument("--max-time", type=F(0.0, MAX_TIME, lo_open=True), default=None,
                    help=f"simulated seconds at most, in (0, {_cli.num(MAX_TIME)}] (default 3 s a step + 5 s)")
    real = ("amp_f5", "amp_w11", "period", "mu", "dt_control", "v_d", "head_min_z", "head_y", "target_lead", "erp",
            "amp_f6", "period_f6", "phase_f6", "amp_f7", "phase_f7", "k_ankle", "ankle_rest", "k_trunk",
            "solver_tol", "solver_reg")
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
    ap.add_argument("--record-every", type=_cli.integer(1, None), default=1,
                    help="keep every Nth control period in trajectory.npz (memory is bounded either way)")
    ap.add_argument("--drmsi-every", type=_cli.integer(0, None), default=10,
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
    if a.from_search is not None:
        import json
        try:
            found = json.loads(a.from_search.read_text())["run_kwargs"]
        except (OSError, ValueError, KeyError) as exc:
            ap.error(f"argument --from-search: cannot read a search result from {a.from_search}: {exc}")
        given = {x.split("=")[0].lstrip("-").replace("-", "_") for x in (argv if argv is not None else sys.argv[1:])
                 if x.startswith("--")}
        for k, v in found.items():
            if k == "gain" or k in given:
                continue
            (init if k in init else params)[k] = v
    try:  # before the simulation: a run that cannot be written is not started
        _io.check_out_folder(a.out, prog, WALK_LEGACY)
    except _io.OutputError as exc:
        ap.error(f"argument --out: {exc}")
    started = _io.mark()
    try:
        res = run(gain=a.gain, steps=a.steps, max_time=a.max_time, progress=not a.no_progress,
                  kp=[a.kx, a.ky, a.gain], drmsi_every=a.drmsi_every, record_every=a.record_every, **init, **params)
        s = res["summary"]
        written = write_run(a.out, res, figures=not a.no_figures, progress=not a.no_progress)
    except (KeyboardInterrupt, ValueError, OSError, DrmError) as exc:
        return _cli.run_failure(prog, exc, a.out, started)
    _print_summary(s)
    print(f"wrote {len(written)} files under {a.out}")
    return 0 if s["invariants"]["all_ok"] else _cli.EXIT_INVARIANT


if __name__ == "__main__":
    sys.exit(main())
