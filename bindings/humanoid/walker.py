"""The walking humanoid as the C walker sees it (runtime/walker.c on a generated walker table): names, parameters, the Walker, the invariants."""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from codegen import humanoid_model as H

from ..core import DrmError, Model
from ..core._drm import ffi, lib
from ..core.arrays import as_input
from ..core.errors import check

# the walker's models by their support root: "4dof" the paper's (the supporting toe link free in
# x, y, z and pitch, its roll and yaw held by the ground; the default), "6dof" free in all six
# coordinates, the soles' corners its contacts (codegen/humanoid_model.py, variant "free"); and
# "6dof_ankle_roll", the 6dof root on a robot with one joint more per leg than the paper's, an
# ankle roll (variant "free_roll"; docs/walker.md, "The 6dof model with ankle roll joints")
MODELS = {"4dof": "humanoid_r_ext", "6dof": "humanoid_r_free", "6dof_ankle_roll": "humanoid_r_froll"}
# the paper's robot on either root: the walking study's models (bindings/sweep/walking.py)
ROOTS = ("4dof", "6dof")
# every model a walker runs on (the ``root`` argument of Walker, table, gait.run; bindings.walk's --root)
WALKER_MODELS = tuple(MODELS)
DEFAULT_ROOT = "4dof"


class Table:
    """One generated walker table's names and indices, read from the C table (never restated)."""

    def __init__(self, root: str):
        if root not in MODELS:
            raise ValueError(f"root: expected one of {list(WALKER_MODELS)}, got {root!r}")
        self.root_kind = root
        self.model_name = MODELS[root]
        t = self.c = getattr(lib, f"drm_walker_model_{self.model_name}_get")()
        self.nv = int(t.model.nv)
        self.names = [ffi.string(t.model.joint_names[i]).decode() for i in range(self.nv)]
        self.idx = {n: i for i, n in enumerate(self.names)}
        self.points = [ffi.string(t.model.point_names[i]).decode() for i in range(t.model.npoints)]
        self.contacts = [self.points[t.contact_point[c]] for c in range(t.ncontacts)]
        self.contact_foot = [int(t.contact_foot[c]) for c in range(t.ncontacts)]
        self.contact_part = [int(t.contact_part[c]) for c in range(t.ncontacts)]
        self.contact_edge = [int(t.contact_edge[c]) for c in range(t.ncontacts)]
        self.root = [int(t.root[i]) for i in range(t.nroot)]
        self.pitch = self.idx["ry"]  # the root's pitch coordinate
        self.start_names = [ffi.string(t.start_name[j]).decode() for j in range(t.nstart)]
        self.start_values = {n: float(t.start_value[j]) for j, n in enumerate(self.start_names)}
        nv = self.nv
        self.start_sets = [[(i, float(t.start_factor[i + j * nv])) for i in range(nv) if t.start_factor[i + j * nv]]
                           for j in range(t.nstart)]


_TABLES: dict = {}


def table(root: str = DEFAULT_ROOT) -> Table:
    """The walker table of the model with support root ``root`` (one of WALKER_MODELS), read once."""
    if root not in _TABLES:
        _TABLES[root] = Table(root)
    return _TABLES[root]


def root_of(q) -> str:
    """The root (WALKER_MODELS) of the model whose states are q (..., nv): told apart by nv."""
    n = np.shape(q)[-1]
    for r in WALKER_MODELS:
        if table(r).nv == n:
            return r
    raise ValueError(f"q: no walker model has {n} coordinates")


_T0 = table(DEFAULT_ROOT)
MODEL = _T0.model_name
TABLE = _T0.c
NV = _T0.nv
NAMES = _T0.names
IDX = _T0.idx
POINTS = _T0.points
CONTACTS = _T0.contacts
CONTACT_FOOT = _T0.contact_foot
CONTACT_PART = _T0.contact_part
ROOT = _T0.root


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
INITIAL_RANGE = (-math.pi, math.pi)  # initial_posture's values [rad]
LEAN_RATE_RANGE = (-10.0, 10.0)
MAX_RECORDS = 200_000  # control periods kept in memory at most: beyond, every other one is dropped

def _param_spec() -> dict:
    """parameter -> its check, as drm_walker_init makes it (runtime/walker.c's one table of them,
    read through drm_walker_param_info): ("real" or "int", lower, upper, lower open, upper open),
    ("vec3", ...) for K_p's three values, ("bool",), ("choice", {name: value}) or ("limits",)."""
    choices = {"drm_walker_target": TARGETS, "drm_walker_swap_rule": SWAP_RULES, "drm_walker_fault": FAULTS}
    out = {}
    r = ffi.new("drm_walker_param_range *")
    for i in range(lib.drm_walker_param_count()):
        check(lib.drm_walker_param_info(i, r), "drm_walker_param_info")
        name = ffi.string(r.name).decode()
        ends = (r.lo, r.hi, bool(r.lo_open), bool(r.hi_open))
        if r.kind == lib.DRM_WALKER_PARAM_REAL:
            out[name] = (("vec3",) if r.count == 3 else ("real",)) + ends
        elif r.kind == lib.DRM_WALKER_PARAM_INT:
            out[name] = ("int",) + ends
        elif r.kind == lib.DRM_WALKER_PARAM_BOOL:
            out[name] = ("bool",)
        elif r.kind == lib.DRM_WALKER_PARAM_CHOICE:
            out[name] = ("choice", choices[ffi.string(r.choices).decode()])
        else:
            out[name] = ("limits",)
    return out


PARAM_SPEC = _param_spec()


def number(name: str, v) -> float:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: expected a number, got {v!r}")
    return float(v)


def in_range(name: str, x: float, lo, hi, lo_open, hi_open) -> None:
    ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name}: must be finite and in {lb}{lo:g}, {hi:g}{rb}, got {x!r}")


def check_param(name: str, value, root: str = DEFAULT_ROOT):
    """The value drm_walker_params takes for ``name`` (on the model of ``root``), or ValueError naming it."""
    if name not in PARAM_SPEC:
        raise ValueError(f"unknown walker parameter {name!r}; known: {sorted(PARAM_SPEC)}")
    spec = PARAM_SPEC[name]
    kind = spec[0]
    if kind == "vec3":
        try:
            vals = [number(f"{name}[{i}]", x) for i, x in enumerate(value)]
        except TypeError:
            raise ValueError(f"{name}: expected 3 numbers, got {value!r}") from None
        if len(vals) != 3:
            raise ValueError(f"{name}: expected 3 numbers, got {len(vals)}")
        for i, x in enumerate(vals):
            in_range(f"{name}[{i}]", x, *spec[1:])
        return vals
    if kind == "real":
        x = number(name, value)
        in_range(name, x, *spec[1:])
        return x
    if kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{name}: expected an integer, got {value!r}")
        in_range(name, float(value), *spec[1:])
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
        T = table(root)
        if isinstance(value, dict):
            out = {}
            for k, v in value.items():
                if k not in T.idx:
                    raise ValueError(f"{name}: unknown coordinate {k!r}; coordinates are {T.names}")
                x = number(f"{name}[{k}]", v)
                if math.isnan(x):
                    raise ValueError(f"{name}[{k}]: must not be NaN")
                out[T.idx[k]] = x
            return out
        arr = as_input(value, name, (T.nv,), finite=False)
        if np.any(np.isnan(arr)):
            raise ValueError(f"{name}: must not hold NaN (use +-inf for no limit)")
        return dict(enumerate(arr.tolist()))
    raise AssertionError(kind)


def default_params(root: str = DEFAULT_ROOT) -> dict:
    """The C defaults (drm_walker_default_params) on the model of ``root``, as a dict of Python values."""
    p = ffi.new("drm_walker_params *")
    lib.drm_walker_default_params(table(root).c, p)
    return params_dict(p, root)


def params_dict(p, root: str = DEFAULT_ROOT) -> dict:
    T = table(root)
    out = {}
    for k, spec in PARAM_SPEC.items():
        if spec[0] == "vec3":
            out[k] = list(getattr(p, k))
        elif spec[0] == "limits":
            out[k] = {T.names[i]: float(getattr(p, k)[i]) for i in range(T.nv)}
        else:
            out[k] = getattr(p, k)
    return out


DEFAULTS = default_params()  # the walker table's and the integrator's, as a dict
PAPER_GAINS = H.PAPER_GAINS  # the lifting gains K_z the paper walks with


# the start posture, the walker table's: named values (a crouch, the floating hip, the floating knee
# [rad]), each setting some coordinates by a factor; START_VALUES the table's values
START_NAMES = _T0.start_names
START_VALUES = _T0.start_values


def initial_posture(root: str = DEFAULT_ROOT, **values) -> np.ndarray:
    """The start (the walker table's): right foot flat, a crouch a with a level pelvis (q2 = -a,
    q3 = 2a, q4 = a), the floating (left) leg behind (hip_f on q5 < 0, knee_f on q6 > 0) with its
    foot off the ground, trunk, arms and head upright, at rest: the posture just after toe-off of
    the rear leg. ``values``: any of START_NAMES [rad] (default START_VALUES); ``root``: the
    model's (ROOTS)."""
    T = table(root)
    for name in values:
        if name not in T.start_values:
            raise ValueError(f"{name}: not a value of the start posture; they are {T.start_names}")
    q = np.zeros(T.nv)
    for name, sets in zip(T.start_names, T.start_sets):
        x = number(name, values.get(name, T.start_values[name]))
        in_range(name, x, *INITIAL_RANGE, False, False)
        for i, factor in sets:
            q[i] += factor * x
    return q


_STATE_SCALARS = ("t", "t1", "x_s", "side", "steps", "phase", "double_support", "contact_mask", "load_mask",
                  "slip_mask", "fall_reason", "fall_t", "fall_phase", "energy", "energy0", "work_tau",
                  "work_damp", "work_contact", "work_stab", "max_step_contact_work", "min_normal_impulse",
                  "max_friction_ratio", "min_foot_z", "period_min_foot_z", "max_stop_overrun", "solver_iter_max",
                  "solver_unconverged", "solver_relaxed", "solver_restarts", "solver_local_fail",
                  "solver_change_max", "flight_time")
_STATE_VECTORS = ("q", "qd", "stop_torque", "tau", "q_step", "qd_step", "q_swap", "qd_swap", "q_pre_swap",
                  "qd_pre_swap")


# the torque sources whose work the C books apart (runtime/walker.h, enum drm_walker_source), in its
# order; ADDED: the ones this project adds to the paper's controller (docs/walker.md, "Controller")
SOURCES = ("task", "hip", "waist", "swing_knee", "swing_ankle", "balance", "ankle_spring", "trunk_spring",
           "level_foot")
PAPER_SOURCES = ("task", "hip", "waist")
ADDED = tuple(k for k in SOURCES if k not in PAPER_SOURCES)
if len(SOURCES) != lib.DRM_WALKER_NSRC:  # the two lists are one list
    raise RuntimeError(f"SOURCES names {len(SOURCES)} torque sources, runtime/walker.h {lib.DRM_WALKER_NSRC}")


class Walker:
    """A C walker with its caller-owned buffer (kept alive by this object) on the model of ``root``
    (ROOTS); every argument is checked here, before any pointer crosses into C."""

    def __init__(self, root: str = DEFAULT_ROOT, **params):
        T = self.table = table(root)
        self.root = root
        self.nv = NV = T.nv
        self.params = ffi.new("drm_walker_params *")
        lib.drm_walker_default_params(T.c, self.params)
        for k, v in params.items():
            x = check_param(k, v, root)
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
                raise ValueError(f"lower, upper: the range of {T.names[i]} is empty "
                                 f"({self.params.lower[i]!r} >= {self.params.upper[i]!r})")
        n = lib.drm_walker_work_size(T.c)
        if n == 0:
            raise DrmError(lib.DRM_ERR_DIM, "drm_walker_work_size")
        self._buf = ffi.new("double[]", n)
        out = ffi.new("drm_walker **")
        check(lib.drm_walker_init(self._buf, n, T.c, self.params, out), "drm_walker_init")
        self.w = out[0]
        self._st = ffi.new("drm_walker_state *")
        self.npoints = int(T.c.model.npoints)
        self.points = list(T.points)
        self._P = np.zeros((self.npoints, 3))

    def reset(self, q, qd=None, side: int = 0):
        """Start at q (nv), qd (nv, default zero) on support side 0 (right) or 1 (left)."""
        NV = self.nv
        q = as_input(q, "q", (NV,))
        qd = np.zeros(NV) if qd is None else as_input(qd, "qd", (NV,))
        if isinstance(side, bool) or side not in (0, 1):
            raise ValueError(f"side: expected 0 (right) or 1 (left), got {side!r}")
        st = lib.drm_walker_reset(self.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", qd), int(side))
        if st == lib.DRM_ERR_DOMAIN:
            raise ValueError("q: a foot contact point is more than 1 mm below the floor")
        check(st, "drm_walker_reset")

    def step(self):
        check(lib.drm_walker_step(self.w), "drm_walker_step")

    def integrate(self, tau, duration: float, nsteps: int):
        """nsteps time steps over duration [s] with the fixed torque tau (nv), no controller, no swap."""
        tau = as_input(tau, "tau", (self.nv,))
        d = number("duration", duration)
        in_range("duration", d, 0.0, 1e3, True, False)
        if isinstance(nsteps, bool) or not isinstance(nsteps, (int, np.integer)) or not 1 <= nsteps <= 10**7:
            raise ValueError(f"nsteps: expected an integer in [1, 1e7], got {nsteps!r}")
        check(lib.drm_walker_integrate(self.w, ffi.from_buffer("double[]", tau), d, int(nsteps)),
               "drm_walker_integrate")

    def swap_map(self, q, qd):
        NV = self.nv
        q = as_input(q, "q", (NV,))
        qd = as_input(qd, "qd", (NV,))
        qn, qdn = np.zeros(NV), np.zeros(NV)
        check(lib.drm_walker_swap_map(self.w, ffi.from_buffer("double[]", q), ffi.from_buffer("double[]", qd),
                                       ffi.from_buffer("double[]", qn), ffi.from_buffer("double[]", qdn)),
               "drm_walker_swap_map")
        return qn, qdn

    def state(self) -> dict:
        """The state after the last call, copied into numpy arrays and Python numbers."""
        check(lib.drm_walker_get_state(self.w, self._st), "drm_walker_get_state")
        s = self._st
        nc = len(self.table.contacts)
        buf = lambda a, n: np.frombuffer(ffi.buffer(a), dtype=np.float64)[:n].copy()
        out = {k: getattr(s, k) for k in _STATE_SCALARS}
        for k in _STATE_VECTORS:
            out[k] = buf(getattr(s, k), self.nv)
        out["force"] = np.frombuffer(ffi.buffer(s.force), dtype=np.float64).reshape(-1, 3)[:nc].copy()
        out["slip_velocity"] = np.frombuffer(ffi.buffer(s.slip_velocity), dtype=np.float64).reshape(-1, 2)[:nc].copy()
        out["work_source"] = dict(zip(SOURCES, buf(s.work_source, len(SOURCES))))
        out["work_source_abs"] = dict(zip(SOURCES, buf(s.work_source_abs, len(SOURCES))))
        out["fell"] = bool(s.fell)
        out["events"] = [(EVENTS.get(s.ev_kind[i], str(s.ev_kind[i])), s.ev_t[i], s.ev_arg[i]) for i in range(s.n_ev)]
        out["events_lost"] = s.ev_lost
        return out

    def world_points(self) -> dict:
        check(lib.drm_walker_points(self.w, ffi.from_buffer("double[]", self._P)), "drm_walker_points")
        return dict(zip(self.points, self._P.copy()))


def state_label(phase: int, ds: int, slipping: bool) -> str:
    """The contact state of the support: FLAT, TOE, HEEL or AIR, '+DS' in double support, '+SLIP'
    while a loaded support contact slides."""
    return PHASES[int(phase)] + ("+DS" if ds else "") + ("+SLIP" if slipping else "")


# the paper's state numerals (Fig. 10/11) for the labels above: docs/walker.md says how they map
PAPER_STATE = {"FLAT": "II", "TOE": "III", "FLAT+SLIP": "IV", "TOE+SLIP": "IV'", "HEEL": "V", "HEEL+SLIP": "V'",
               "FLAT+DS": "VII", "TOE+DS": "VI", "HEEL+DS": "VI'", "FLAT+DS+SLIP": "VII'", "TOE+DS+SLIP": "VI+slip",
               "HEEL+DS+SLIP": "VI'+slip", "AIR": "air", "AIR+DS": "VI'", "AIR+DS+SLIP": "VI'+slip"}


def support_bits(mask: int, foot: int = 0, root: str = DEFAULT_ROOT) -> int:
    T = table(root)
    return sum(1 << c for c in range(len(T.contacts)) if mask & (1 << c) and T.contact_foot[c] == foot)


# The waist link (link 4) turns about the hip axis, which the stance hip q4, the floating hip q5 and
# the trunk pitch q9 share: q -> q + d * WAIST_MODE turns that link alone and changes none of M, h,
# g, the named points or their Jacobians (tests/humanoid/test_walker.py checks it). It is a
# symmetry of the walker only without the trunk pitch spring (-k_trunk q9 acts on q9, which
# WAIST_MODE moves): with the default spring on, the waist's angle is a real coordinate.
WAIST_MODE = np.zeros(NV)
WAIST_MODE[[IDX["q4"], IDX["q5"]]] = 1.0
WAIST_MODE[IDX["q9"]] = -1.0
_NOT_WAIST = [i for i in range(NV) if i not in (IDX["q4"], IDX["q5"], IDX["q9"])]


def waist_pitch(q, wrap: bool = True, root: str = DEFAULT_ROOT) -> np.ndarray:
    """The waist link's (the pelvis bar's) pitch about the supporting toe link's +y: the root pitch
    plus the supporting chain's pitch joints up to the hip, each with its axis' sign (q1..q3 turn
    about -y, q4 about +y), wrapped to (-pi, pi] unless ``wrap`` is False (on the 6dof model the
    world pitch only while the root neither rolls nor yaws). WAIST_MODE turns it and nothing else."""
    q = np.asarray(q, dtype=float)
    I = table(root).idx
    a = q[..., I["ry"]] - q[..., I["q1"]] - q[..., I["q2"]] - q[..., I["q3"]] + q[..., I["q4"]]
    return np.angle(np.exp(1j * a)) if wrap else a


def poincare_section(q, qd, cyclic_waist: bool = False, root: str = DEFAULT_ROOT) -> np.ndarray:
    """The Poincare section's coordinates of a post-swap state: q and q' without the forward
    position tx (a symmetry of the dynamics); with ``cyclic_waist`` (right only when the trunk
    spring is off, k_trunk = 0) also without the waist's angle (q4, q5, q9 replaced by q4 + q9 and
    q5 + q9, which WAIST_MODE leaves unchanged)."""
    if cyclic_waist and root != DEFAULT_ROOT:
        raise ValueError("cyclic_waist: only on the 4dof model")
    if not cyclic_waist:
        q, qd = np.asarray(q, dtype=np.float64), np.asarray(qd, dtype=np.float64)
        return np.concatenate([np.delete(q, table(root).root[0]), qd])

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


def section_residual(sections: list, period: int) -> Optional[float]:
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


def ext_model(root: str = DEFAULT_ROOT) -> Model:
    """The walker's model of ``root`` (humanoid_r_ext, humanoid_r_free) as a bindings.core.Model,
    loaded once per process."""
    if root not in _MODEL_CACHE:
        _MODEL_CACHE[root] = Model(table(root).model_name)
    return _MODEL_CACHE[root]


def spring_energy(q, params: Optional[dict] = None, root: str = DEFAULT_ROOT) -> float:
    """The passive springs' energy (the ankles' return springs and the trunk pitch spring,
    docs/walker.md) for walker parameters ``params`` (default_params() if None)."""
    p = default_params(root) if params is None else params
    q = np.asarray(q, dtype=float)
    t = table(root).c
    ankles = (int(t.ankle_f), int(t.swap_source[t.ankle_f]))
    e = sum(0.5 * p["k_ankle"] * (q[j] - p["ankle_rest"]) ** 2 for j in ankles)
    return float(e + 0.5 * p["k_trunk"] * q[int(t.trunk_pitch)] ** 2)


def mechanical_energy(q, qd, params: Optional[dict] = None, root: str = DEFAULT_ROOT) -> float:
    """Kinetic + gravitational + the springs' energy of a state, from the model's own kernels (M
    and the COM) and the spring constants: an oracle independent of the walker's code."""
    m = ext_model(root)
    return float(0.5 * qd @ m.mass_matrix(q) @ qd - m.total_mass * (m.gravity_vector @ m.com(q))
                 + spring_energy(q, params, root))


def true_world_kinematics(q, qd, side: int, root: str = DEFAULT_ROOT):
    """Every named point's true-world position and velocity (npoints, 3) from the model's kernels,
    the model world mirrored back when side == 1."""
    m = ext_model(root)
    P = m.point_positions(q)
    V = (m.jacobians(q) @ qd)[:, :3]
    if side:
        P, V = P * [1, -1, 1], V * [1, -1, 1]
    return P, V


def swap_continuity(q_pre, qd_pre, side_pre, q_post, qd_post, side_post, root: str = DEFAULT_ROOT) -> dict:
    """How far the support swap moved anything: every named point's world position and velocity
    and the mechanical energy, before against after (names trade roles, _s <-> _f), from the
    model's kernels, not from the walker's swap map."""
    Pa, Va = true_world_kinematics(q_pre, qd_pre, side_pre, root)
    Pb, Vb = true_world_kinematics(q_post, qd_post, side_post, root)
    pts = table(root).points
    perm = [pts.index(_role_swap(n)) for n in pts]
    return {"position_m": float(np.max(np.abs(Pa - Pb[perm]))),
            "velocity_mps": float(np.max(np.abs(Va - Vb[perm]))),
            "energy_J": abs(mechanical_energy(q_pre, qd_pre, root=root) - mechanical_energy(q_post, qd_post, root=root))}


def invariants(final: dict, swaps: list, min_foot_z: float, root: str = DEFAULT_ROOT) -> dict:
    """The physical invariants of a run (docs/walker.md, "Invariants"), each {value, limit, ok}:
    from the C's running extremes over every time step (floor, impulses, impacts, stops, friction)
    and from the model's kernels at every swap (continuity)."""
    def item(value, limit, ok):
        return {"value": value, "limit": limit, "ok": bool(ok)}
    cont = [swap_continuity(*s, root=root) for s in swaps]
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


