"""Tree-backed models (bindings/core/tree_model.py: a drm_model built in memory, every kernel an entry that
runtime/tree.c's loops evaluate; runtime/drm_model.h, "Tree-backed models"): no C compiled, no CasADi.

Oracles: every kernel of the tree-backed model against the same kernel of the generated
straight-line model (CasADi's trace of codegen/dynamics.py; another code path) through
drm_kernel_eval, at random states, to 1e-12 relative (max |a - b| / max(max |b|, 1)): the built-in
models, the made-up trees of tests/support/trees.py (general axes, so turned link frames; a joint
mimicking its grandparent's), UR5, Panda with its finger coupled and independent, and iCub
(Model.load'ed from ``python -m codegen --urdf``; iCub's is codegen's looped model, its kinematic
kernels traced); a combined kernel the reference lacks against the reference's parts, and
MASS_JACOBIANS_DIR there against central differences. And M, h, g, every frame's Jacobian, J' q', the
positions and the COM against Pinocchio on the original URDF (oracles.pinocchio.compare). The
table's names, damping, limits, total mass, gravity and description hash are the generated one's.

Kinematics-only robots (no mass): M = armature I, h = g = 0, dM = 0, no centre of mass (the table has
no COM kernel), the kinematic kernels the bits of the robot with mass. Also: importing and building
need neither CasADi nor a compiler; runtime/tests/tree/ (the C test's table) is what codegen/tree.py
writes today."""
from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import bindings as api
from bindings.core._drm import ffi, lib
from bindings.core.tree_model import build
from codegen import emit
from codegen import tree as ctree
from codegen.models import MODELS
from codegen.robot import Link, Robot

from conftest import configurations, examples, velocities
from support.trees import pointed, pointed_mimic
from support.trees import private_cache as cache  # noqa: F401 -- a fixture: the loaded models' own cache

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-12
COM_KINDS = (lib.DRM_KERNEL_COM, lib.DRM_KERNEL_COM_JACOBIAN, lib.DRM_KERNEL_COM_JACOBIAN_DOT_QDOT)
# what the loops do not compute
NOT_LOOPED = (lib.DRM_KERNEL_CONTACT_DYNAMICS, lib.DRM_KERNEL_MASS_JACOBIANS_ADJ)
# robot -> (URDF under example-robot-data's robots/, read_urdf's options, Pinocchio's mimic reading)
URDFS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", {}, False),
    "panda": ("panda_description/urdf/panda.urdf", {}, True),
    "panda_independent": ("panda_description/urdf/panda.urdf", {"mimic": "independent"}, False),
    "icub": ("icub_description/robots/icub_reduced.urdf", {}, False),
}


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0)) if a.size else 0.0


def tree_model(robot: Robot) -> api.Model:
    """robot's tree-backed table as a bindings Model (what Model(name) and Model.load do with a table)"""
    table, keep = build(robot, ffi, lib)
    m = api.Model.__new__(api.Model)
    m._library = keep
    m._setup(robot.name, table)
    return m


class Raw:
    """drm_kernel_eval of any kernel of a Model's table, by (kind, point)"""

    def __init__(self, model: api.Model):
        self.m = model._m
        n = lib.drm_data_work_size(self.m)
        assert n > 0, f"{model.name}: drm_data_work_size 0"
        self.buf, self.wk = ffi.new("double[]", n), ffi.new("drm_data *")
        assert lib.drm_data_init(self.wk, self.m, self.buf, n) == 0
        self.index = {(self.m.kernels[k].kind, self.m.kernels[k].point): k for k in range(self.m.nkernels)}

    def __call__(self, key, q, qd) -> list[np.ndarray]:
        k = self.index[key]
        kr = self.m.kernels[k]
        ins = [np.ascontiguousarray(x, dtype=np.float64) for x in (q, qd)[: kr.n_in]]
        outs = [np.full(lib.drm_kernel_out_count(self.m, k, i), np.nan) for i in range(kr.n_out)]
        ptr = lambda a: ffi.cast("double *", a.ctypes.data)
        st_ = lib.drm_kernel_eval(self.m, self.wk, k, ffi.new("double *[]", [ptr(x) for x in ins]),
                                  ffi.new("double *[]", [ptr(o) for o in outs]))
        assert st_ == 0, f"{ffi.string(kr.name).decode()}: status {st_}"
        return outs


def expected_kinds(robot: Robot) -> set:
    """(kind, point) of every kernel a tree-backed model of robot has"""
    K = lib
    kinds = {K.DRM_KERNEL_MASS_MATRIX, K.DRM_KERNEL_BIAS, K.DRM_KERNEL_GRAVITY, K.DRM_KERNEL_POINT_POSITIONS,
             K.DRM_KERNEL_LINK_POSES, K.DRM_KERNEL_DYNAMICS, K.DRM_KERNEL_JACOBIANS, K.DRM_KERNEL_MASS_BIAS_GRAVITY,
             K.DRM_KERNEL_MASS_JACOBIANS, K.DRM_KERNEL_MASS_JACOBIANS_DIR}
    if robot.total_mass > 0:
        kinds |= set(COM_KINDS)
    out = {(k, -1) for k in kinds}
    for i in range(len(robot.points)):
        out |= {(K.DRM_KERNEL_JACOBIAN, i), (K.DRM_KERNEL_JACOBIAN_DOT_QDOT, i)}
    return out


# a combined kernel the reference may leave out (notes["mass_jacobians_kernel"]), as its parts
PARTS = {lib.DRM_KERNEL_MASS_JACOBIANS: (lib.DRM_KERNEL_MASS_MATRIX, lib.DRM_KERNEL_JACOBIANS)}


def compare_tables(tm: api.Model, ref: api.Model, robot: Robot, states) -> dict:
    """the worst relative error of each of tm's kernels against ref's at states [(q, qd)]; the
    table's fields against ref's"""
    a, b = Raw(tm), Raw(ref)
    assert set(a.index) == expected_kinds(robot)
    assert {key for key in b.index if key[0] not in NOT_LOOPED} <= set(a.index)
    for field in ("nv", "npoints", "total_mass"):
        assert getattr(tm._m, field) == getattr(ref._m, field), field
    assert list(tm._m.gravity) == list(ref._m.gravity)
    assert tm.joint_names == ref.joint_names and tm.points == ref.points
    assert tm.description_sha256 == ref.description_sha256
    for arr in ("damping", "lower", "upper"):
        assert [getattr(tm._m, arr)[i] for i in range(tm.nv)] == [getattr(ref._m, arr)[i] for i in range(ref.nv)]
    names = {key: ffi.string(tm._m.kernels[k].name).decode() for key, k in a.index.items()}
    for key in set(a.index) & set(b.index):
        assert names[key] == ffi.string(ref._m.kernels[b.index[key]].name).decode()
    worst = {}
    for q, qd in states:
        for key in a.index:
            if key in b.index:
                ref_out = b(key, q, qd)
            elif key[0] in PARTS:
                ref_out = [b((p, -1), q, qd)[0] for p in PARTS[key[0]]]
            elif key[0] == lib.DRM_KERNEL_MASS_JACOBIANS_DIR:
                continue  # test_directional_derivatives_without_a_reference
            else:
                raise AssertionError(f"{names[key]}: no reference")
            for i, (x, y) in enumerate(zip(a(key, q, qd), ref_out)):
                worst[f"{names[key]}[{i}]"] = max(worst.get(f"{names[key]}[{i}]", 0.0), _rel(x, y))
    return worst


# -- the built-in models ------------------------------------------------------------------------------
BUILTIN = sorted(MODELS)


@pytest.fixture(scope="module")
def builtin():
    return {n: (tree_model(MODELS[n]()), api.Model(n), MODELS[n]()) for n in BUILTIN}


@pytest.mark.parametrize("name", BUILTIN)
@examples(8)
@given(data=st.data())
def test_builtin_models_equal_the_generated_kernels(builtin, name, data):
    tm, ref, robot = builtin[name]
    q = data.draw(configurations(robot.nv))
    qd = data.draw(velocities(robot.nv))
    worst = compare_tables(tm, ref, robot, [(q, qd)])
    bad = {k: v for k, v in worst.items() if v > TOL}
    assert not bad, f"{name}: {bad}"


@pytest.mark.parametrize("name", ["humanoid_r_flat", "humanoid_r_ext"])
def test_directional_derivatives_without_a_reference(builtin, name):
    """MASS_JACOBIANS_DIR where the generated model has none: central differences of its own M and J"""
    tm, _, robot = builtin[name]
    a = Raw(tm)
    rng = np.random.default_rng(2)
    key = (lib.DRM_KERNEL_MASS_JACOBIANS_DIR, -1)
    mj = (lib.DRM_KERNEL_MASS_JACOBIANS, -1)
    for _ in range(3):
        q, v = rng.uniform(-np.pi, np.pi, robot.nv), rng.uniform(-1.0, 1.0, robot.nv)
        dM, dJ = a(key, q, v)
        e = 1e-6
        (Mp, Jp), (Mm, Jm) = a(mj, q + e * v, None), a(mj, q - e * v, None)
        assert _rel(dM, (Mp - Mm) / (2 * e)) <= 1e-7 and _rel(dJ, (Jp - Jm) / (2 * e)) <= 1e-7


def test_the_model_api_on_a_tree_backed_model(builtin):
    """the bindings calls (single and batched), the map and the gradient on the loops' table"""
    tm, ref, _ = builtin["manipulator"]
    rng = np.random.default_rng(5)
    Q, QD = rng.uniform(-1.0, 1.0, (7, 4)), rng.uniform(-1.0, 1.0, (7, 4))
    assert _rel(tm.mass_matrix(Q), ref.mass_matrix(Q)) <= TOL
    assert _rel(tm.bias(Q, QD), ref.bias(Q, QD)) <= TOL
    assert _rel(tm.jacobians(Q), ref.jacobians(Q)) <= TOL
    assert _rel(tm.link_poses(Q[0]), ref.link_poses(Q[0])) <= TOL
    assert _rel(tm.com_jacobian_dot_qdot(Q[1], QD[1]), ref.com_jacobian_dot_qdot(Q[1], QD[1])) <= TOL
    for x, y in zip(tm.dynamics(Q[2], QD[2]), ref.dynamics(Q[2], QD[2])):
        assert _rel(x, y) <= TOL
    a = tm.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy")
    b = ref.reconfiguration_map(Q, "tip2", "tip4", "xy", "xy")
    for key in b:
        if isinstance(b[key], np.ndarray) and b[key].dtype.kind == "f":
            assert _rel(a[key], b[key]) <= 1e-9, key
    g = api.measure_gradient(tm, Q[3], "tip2", "tip4", method="forward")
    h = api.measure_gradient(ref, Q[3], "tip2", "tip4", method="forward")
    assert np.max(np.abs(g.grad - h.grad)) <= 1e-9 * max(1.0, float(np.max(np.abs(h.grad))))


# -- made-up trees and URDF robots, against Model.load'ed generated models ----------------------------
def _urdf(name):
    from oracles.pinocchio import robots_dir

    erd = robots_dir()
    if erd is None:
        pytest.skip("example-robot-data is not installed")
    return erd / URDFS[name][0]


@pytest.fixture(scope="module")
def loaded(tmp_path_factory, cache):
    """name -> (tree-backed Model, Model.load'ed generated Model, Robot), built on first use"""
    folder = tmp_path_factory.mktemp("tree_model")
    made = {}

    def get(name):
        if name in made:
            return made[name]
        d = folder / name
        if name in URDFS:
            from codegen.urdf_read import read_urdf

            urdf = _urdf(name)
            _, kw, _ = URDFS[name]
            opts = ["--mimic", kw["mimic"]] if "mimic" in kw else []
            subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), "--name", name, *opts, "--out",
                            str(d)], cwd=ROOT, check=True, capture_output=True)
            robot = read_urdf(urdf, name=name, **kw)
        else:
            robot = {"pointed": pointed, "pointed_mimic": pointed_mimic}[name](name)
            emit.generate(robot, d, flat=True)
        ref = api.Model.load(d, opt="-O1")
        tm = tree_model(robot)
        tm.manifest = ref.manifest  # the original names, for the Pinocchio oracle
        made[name] = (tm, ref, robot)
        return made[name]

    return get


LOADED = ["pointed", "pointed_mimic", *URDFS]


@pytest.mark.slow
@pytest.mark.parametrize("name", LOADED)
def test_loaded_models_equal_the_generated_kernels(loaded, name):
    tm, ref, robot = loaded(name)
    rng = np.random.default_rng(17)
    states = [(rng.uniform(-np.pi, np.pi, robot.nv), rng.uniform(-2.0, 2.0, robot.nv)) for _ in range(4)]
    worst = compare_tables(tm, ref, robot, states)
    bad = {k: v for k, v in worst.items() if v > TOL}
    assert not bad, f"{name}: {bad}"


@pytest.mark.slow
@pytest.mark.parametrize("name", list(URDFS))
def test_urdf_models_equal_pinocchio(loaded, name):
    pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    from oracles.pinocchio import compare

    tm, _, _ = loaded(name)
    err = compare(tm, _urdf(name), mimic=URDFS[name][2], rng=np.random.default_rng(23), trials=4)
    assert max(err.values()) <= TOL, err


# -- kinematics-only robots ---------------------------------------------------------------------------
def massless(robot: Robot, armature: float) -> Robot:
    """robot with every link's mass and inertia 0"""
    links = tuple(Link(link.name, 0.0) for link in robot.links)
    return dataclasses.replace(robot, name=f"{robot.name}_light", links=links, armature=armature)


@pytest.mark.slow
@pytest.mark.parametrize("armature", [0.0, 0.25])
@pytest.mark.parametrize("name", ["manipulator", "humanoid_r_toe", "pointed_mimic", "panda"])
def test_a_robot_without_mass(loaded, name, armature):
    if name in MODELS:
        robot = MODELS[name]()
    else:
        _, _, robot = loaded(name)
    heavy, light = tree_model(robot), tree_model(massless(robot, armature))
    assert light.total_mass == 0.0
    # no centre of mass: the table has no such kernel, and the Model says why
    for kind in COM_KINDS:
        assert lib.drm_find_kernel(light._m, kind, -1) == lib.DRM_ERR_NOT_FOUND
    with pytest.raises(api.InertiaError, match="no body has mass"):
        light.com(np.zeros(light.nv))
    a, b = Raw(light), Raw(heavy)
    rng = np.random.default_rng(3)
    nv = robot.nv
    eye = armature * np.eye(nv).reshape(-1, order="F")
    for _ in range(3):
        q, qd = rng.uniform(-np.pi, np.pi, nv), rng.uniform(-2.0, 2.0, nv)
        for key in a.index:
            out = a(key, q, qd)
            kind = key[0]
            if kind in (lib.DRM_KERNEL_MASS_MATRIX, lib.DRM_KERNEL_MASS_JACOBIANS, lib.DRM_KERNEL_MASS_BIAS_GRAVITY,
                        lib.DRM_KERNEL_DYNAMICS):
                assert np.array_equal(out[0], eye)
            if kind in (lib.DRM_KERNEL_BIAS, lib.DRM_KERNEL_GRAVITY):
                assert np.array_equal(out[0], np.zeros(nv))
            if kind in (lib.DRM_KERNEL_MASS_BIAS_GRAVITY, lib.DRM_KERNEL_DYNAMICS):
                assert np.array_equal(out[1], np.zeros(nv)) and np.array_equal(out[2], np.zeros(nv))
            if kind == lib.DRM_KERNEL_MASS_JACOBIANS_DIR:
                assert np.array_equal(out[0], np.zeros(nv * nv))
            # the kinematics know nothing of mass: the bits of the robot with mass
            if kind in (lib.DRM_KERNEL_POINT_POSITIONS, lib.DRM_KERNEL_LINK_POSES, lib.DRM_KERNEL_JACOBIAN,
                        lib.DRM_KERNEL_JACOBIAN_DOT_QDOT, lib.DRM_KERNEL_JACOBIANS):
                for x, y in zip(out, b(key, q, qd)):
                    assert np.array_equal(x, y)
            if kind in (lib.DRM_KERNEL_MASS_JACOBIANS, lib.DRM_KERNEL_DYNAMICS):
                assert np.array_equal(out[-1], b(key, q, qd)[-1])
    if armature > 0:
        M = light.mass_matrix(np.zeros(nv))
        assert np.array_equal(M, armature * np.eye(nv))


# -- what building needs ------------------------------------------------------------------------------
def test_building_needs_no_casadi_and_no_compiler(robots, tmp_path):
    """read a URDF and build its table in a fresh interpreter with no C compiler to be found"""
    script = (
        "import sys\n"
        "import numpy as np\n"
        "from bindings.core._drm import ffi, lib\n"
        "from bindings.core.tree_model import build\n"
        "from codegen.urdf_read import read_urdf\n"
        f"robot = read_urdf({str(robots / URDFS['panda'][0])!r})\n"
        "table, keep = build(robot, ffi, lib)\n"
        "n = lib.drm_data_work_size(table)\n"
        "assert n > 0 and table.nkernels > 0\n"
        "assert 'casadi' not in sys.modules, 'casadi imported'\n"
    )
    env = dict(os.environ, CC=str(tmp_path / "no-cc"), PATH=str(tmp_path))
    res = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_codegen_tree_needs_no_casadi():
    res = subprocess.run([sys.executable, "-c", "import codegen.tree, codegen.urdf_read, sys; "
                          "assert 'casadi' not in sys.modules"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_the_c_tests_table_is_current(tmp_path):
    """runtime/tests/tree/ holds what `python -m codegen.tree manipulator` writes"""
    ctree.write_tree(MODELS["manipulator"](), tmp_path)
    for f in ("manipulator_tree.c", "manipulator_tree.h"):
        assert (tmp_path / f).read_bytes() == (ROOT / "runtime" / "tests" / "tree" / f).read_bytes(), f


def test_tree_arrays_are_what_the_table_prints():
    """tree_arrays' frames and coupling: the turned frames turn back to the described ones, and each
    coordinate's joint follows it one to one"""
    robot = pointed_mimic("pm")
    t = ctree.tree_arrays(robot, coupled=True)
    assert t.frame is not None and t.coupling is not None
    c = t.coupling
    assert np.array_equal(c.source[c.joint], np.arange(c.nv))
    assert np.all(c.multiplier[c.joint] == 1.0) and np.all(c.offset[c.joint] == 0.0)
    for i, j in enumerate(robot.tree().joints):
        F = t.frame[i].reshape(3, 3, order="F")
        assert np.allclose(F @ F.T, np.eye(3), atol=1e-15)
        # about a general axis the turned frame's +z is the described axis; elsewhere no frame is turned
        if ctree.joint_kind(j) == ctree.KINDS["revolute"]:
            assert t.kind[i] == ctree.KINDS["z"]
            assert np.allclose(F.T @ [0.0, 0.0, 1.0], j.axis, atol=1e-15)
        else:
            assert np.array_equal(F, np.eye(3))
    with pytest.raises(ValueError, match="mimic"):
        ctree.tree_arrays(robot)
