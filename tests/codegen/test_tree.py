"""runtime/tree.c's looped CRBA and RNEA on codegen/tree.py's tables (issue 14, part 2): M, h and g
against the straight-line generated kernels and against Pinocchio on the model's exported URDF, at
random states, for the paper humanoid, the 4-link arm (gravity in its plane), UR5 and Panda (its
finger independent) from example-robot-data; the table's determinism, its refusal of mimic
joints, and the calls' status codes.

The harness compiles runtime/tree.c with the tables into one shared library per test module
(cc -O2, ABI-mode cffi: the extension does not export the tree functions) and reads the cdef from
runtime/tree.h's cffi block."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cffi import FFI

from bindings.core._build import cdef_of
from codegen import tree as ctree
from codegen.models import MODELS

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-12
BUILTIN = ("humanoid_r_toe", "manipulator")
# a made-up tree that takes every path of tree.c: general axes (turned onto +z by codegen, and, in
# "twisted_raw", kept: the Rodrigues path), prismatic joints on general axes, rpy placements,
# branches, full inertias off the COM, armature
SYNTHETIC = ("twisted", "twisted_raw")
URDFS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", []),
    "panda": ("panda_description/urdf/panda.urdf", ["--mimic", "independent"]),
}


def _rel(a, b) -> float:
    """max |a - b| / max(max |b|, 1), the corpus oracle's error"""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0))


class TreeLib:
    """The compiled tree functions and tables, with numpy-facing M, h, g."""

    def __init__(self, folder: Path, names: list[str]):
        ffi = FFI()
        ffi.cdef(cdef_of(ROOT / "runtime" / "tree.h") + "".join(cdef_of(folder / f"{n}_tree.h") for n in names))
        srcs = [str(ROOT / "runtime" / "tree.c")] + [str(folder / f"{n}_tree.c") for n in names]
        lib = folder / "libtree.so"
        subprocess.run([os.environ.get("CC", "cc"), "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror",
                        "-fPIC", "-shared", f"-I{ROOT / 'runtime'}", f"-I{folder}", *srcs, "-o", str(lib), "-lm"],
                       check=True)
        self.ffi, self.lib = ffi, ffi.dlopen(str(lib))
        self.trees = {n: getattr(self.lib, f"drm_tree_{n}_get")() for n in names}

    def _args(self, name, *arrays):
        t = self.trees[name]
        nw = self.lib.drm_tree_work_size(t)
        work = np.zeros(nw)
        ptrs = [self.ffi.cast("double *", a.ctypes.data) for a in arrays]
        return t, ptrs, work, nw

    def _call(self, fn, name, ins, nouts):
        nv = self.trees[name].nv
        ins = [np.ascontiguousarray(x, dtype=np.float64) for x in ins]
        for x in ins:
            assert x.shape == (nv,)
        outs = [np.full(s, np.nan) for s in nouts(nv)]
        t, ptrs, work, nw = self._args(name, *ins, *outs)
        st = fn(t, *ptrs, self.ffi.cast("double *", work.ctypes.data), nw)
        assert st == 0, f"{name}: status {st}"
        return outs

    def M(self, name, q):
        (M,) = self._call(self.lib.drm_tree_mass_matrix, name, [q], lambda n: [(n * n,)])
        return M.reshape(len(q), len(q), order="F")

    def h(self, name, q, qd):
        return self._call(self.lib.drm_tree_bias, name, [q, qd], lambda n: [(n,)])[0]

    def g(self, name, q):
        return self._call(self.lib.drm_tree_gravity, name, [q], lambda n: [(n,)])[0]

    def bodies(self, name, S, B, qd):
        """M, h, g from the recursive halves, given S (6 x nv) and B (10 x nv)"""
        nv = self.trees[name].nv
        S, B = (np.asfortranarray(x, dtype=np.float64) for x in (S, B))
        assert S.shape == (6, nv) and B.shape == (10, nv)
        qd = np.ascontiguousarray(qd, dtype=np.float64)
        M, h, g = np.full(nv * nv, np.nan), np.full(nv, np.nan), np.full(nv, np.nan)
        t, (pS, pB, pqd, pM, ph, pg), work, nw = self._args(name, S, B, qd, M, h, g)
        pw = self.ffi.cast("double *", work.ctypes.data)
        assert self.lib.drm_tree_mass_matrix_bodies(t, pS, pB, pM, pw, nw) == 0
        assert self.lib.drm_tree_bias_bodies(t, pS, pB, pqd, ph, pw, nw) == 0
        assert self.lib.drm_tree_gravity_bodies(t, pS, pB, pg, pw, nw) == 0
        return M.reshape(nv, nv, order="F"), h, g

    def mbg(self, name, q, qd):
        M, h, g = self._call(self.lib.drm_tree_mass_bias_gravity, name, [q, qd], lambda n: [(n * n,), (n,), (n,)])
        return M.reshape(len(q), len(q), order="F"), h, g


@pytest.fixture(scope="module")
def private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("DRM_KERNELS_CACHE", str(tmp_path_factory.mktemp("drm-cache")))
    yield
    mp.undo()


def twisted(name: str):
    from codegen.robot import Joint, Link, Point, Robot

    def unit(v):
        v = np.asarray(v, dtype=float)
        return tuple(v / np.linalg.norm(v))

    def inertia(a, b, c, rpy):
        from codegen.dynamics import rpy_matrix

        R = rpy_matrix(rpy)
        return tuple(map(tuple, R @ np.diag([a, b, c]) @ R.T))

    joints = [
        Joint("j0", None, "l0", axis=unit([0.3, -0.5, 0.8]), xyz=(0.1, -0.2, 0.3), rpy=(0.2, -0.4, 0.7)),
        Joint("j1", "l0", "l1", type="prismatic", axis=unit([1, 2, -2]), xyz=(0.0, 0.25, 0.1), rpy=(0.0, 0.5, 0.0)),
        Joint("j2", "l1", "l2", axis=(0.0, -1.0, 0.0), xyz=(0.3, 0.0, 0.0)),
        Joint("j3", "l1", "l3", axis=unit([-0.2, 0.1, 0.9]), xyz=(-0.1, 0.2, 0.05), rpy=(1.1, 0.3, -0.6)),
        Joint("j4", "l3", "l4", axis=(1.0, 0.0, 0.0), xyz=(0.0, 0.0, 0.4), rpy=(0.0, 0.0, 1.5707963267948966)),
        Joint("j5", "l4", "l5", axis=unit([0.0, 0.6, -0.8]), xyz=(0.05, 0.05, 0.2)),
    ]
    links = [Link(f"l{k}", 1.0 + 0.3 * k, com=(0.05 * k, -0.02, 0.1), inertia=inertia(0.02 + 0.004 * k, 0.03, 0.025,
                                                                                       (0.3 * k, 0.1, -0.2)))
             for k in range(6)]
    return Robot(name, tuple(joints), tuple(links), (Point("tip", "l5", (0.0, 0.0, 0.1)),), armature=0.05,
                 notes={"mass_jacobians_kernel": False, "gradient_kernels": False})


@pytest.fixture(scope="module")
def models(tmp_path_factory, private_cache):
    """name -> (straight-line Model, exported URDF, Robot) for every robot, and the tree library."""
    from bindings import Model
    from oracles.pinocchio import robots_dir
    from codegen.urdf_read import read_urdf

    folder = tmp_path_factory.mktemp("tree")
    out = {}
    for n in BUILTIN:
        robot = MODELS[n]()
        ctree.write_tree(robot, folder)
        out[n] = (Model(n), ROOT / "generated" / n / f"{n}.urdf", robot)
    from codegen import emit

    for n in SYNTHETIC:
        robot = twisted(n)
        d = folder / n
        emit.generate(robot, d, flat=True)
        ctree.write_tree(robot, folder, turn_axes=(n == "twisted"))
        out[n] = (Model.load(d, opt="-O1"), d / f"{n}.urdf", robot)
    erd = robots_dir()
    if erd is not None:
        for n, (rel, opts) in URDFS.items():
            d = folder / n
            subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(erd / rel), "--name", n, *opts,
                            "--out", str(d)], cwd=ROOT, check=True, capture_output=True)
            robot = read_urdf(erd / rel, name=n, mimic="independent")
            ctree.write_tree(robot, folder)
            out[n] = (Model.load(d, opt="-O1"), d / f"{n}.urdf", robot)
    return out, TreeLib(folder, sorted(out))


ALL = [*BUILTIN, *SYNTHETIC, *URDFS]


def _states(nv, seed, k=5):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, nv), rng.uniform(-2.0, 2.0, nv)) for _ in range(k)]


@pytest.mark.parametrize("name", ALL)
def test_tree_equals_the_straight_line_kernels(models, name):
    table, lib = models
    if name not in table:
        pytest.skip("example-robot-data is not installed")
    model, _, robot = table[name]
    assert lib.trees[name].nv == model.nv == robot.nv
    for q, qd in _states(robot.nv, 1):
        M = lib.M(name, q)
        assert np.array_equal(M, M.T)
        assert _rel(M, model.mass_matrix(q)) <= TOL
        assert _rel(lib.h(name, q, qd), model.bias(q, qd)) <= TOL
        assert _rel(lib.g(name, q), model.gravity(q)) <= TOL


@pytest.mark.parametrize("name", ALL)
def test_tree_equals_pinocchio(models, name):
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    table, lib = models
    if name not in table:
        pytest.skip("example-robot-data is not installed")
    _, urdf, robot = table[name]
    pm = pin.buildModelFromUrdf(str(urdf))
    assert list(pm.names)[1:] == [j.name for j in robot.joints] and pm.nq == pm.nv == robot.nv
    pm.gravity.linear = np.array(robot.gravity)
    pm.armature = np.full(pm.nv, robot.armature)
    pm0 = pm.copy()
    pm0.gravity.linear = np.zeros(3)
    pd, pd0 = pm.createData(), pm0.createData()
    for q, qd in _states(robot.nv, 2):
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert _rel(lib.M(name, q), Mp) <= TOL
        assert _rel(lib.h(name, q, qd), pin.nonLinearEffects(pm0, pd0, q, qd)) <= TOL
        assert _rel(lib.g(name, q), pin.computeGeneralizedGravity(pm, pd, q)) <= TOL


@pytest.mark.parametrize("name", ALL)
def test_bodies_function_and_the_halves(models, name):
    """codegen/tree.py's bodies function (evaluated by CasADi) into the C's recursive halves gives the
    kernels' M, h and g."""
    table, lib = models
    if name not in table:
        pytest.skip("example-robot-data is not installed")
    model, _, robot = table[name]
    f = ctree.bodies_function(robot)
    for q, qd in _states(robot.nv, 4, 3):
        S, B = (np.asarray(x) for x in f(q))
        M, h, g = lib.bodies(name, S, B, qd)
        assert _rel(M, model.mass_matrix(q)) <= TOL
        assert _rel(h, model.bias(q, qd)) <= TOL
        assert _rel(g, model.gravity(q)) <= TOL


@pytest.mark.parametrize("name", [*BUILTIN, *SYNTHETIC])
def test_combined_call_is_its_parts(models, name):
    """drm_tree_mass_bias_gravity gives the doubles of the three calls."""
    _, lib = models
    nv = lib.trees[name].nv
    for q, qd in _states(nv, 3):
        M, h, g = lib.mbg(name, q, qd)
        assert np.array_equal(M, lib.M(name, q))
        assert np.array_equal(h, lib.h(name, q, qd))
        assert np.array_equal(g, lib.g(name, q))


def test_status_codes(models):
    _, lib = models
    ffi, L = lib.ffi, lib.lib
    t = lib.trees["manipulator"]
    nv = t.nv
    q = ffi.new("double[]", nv)
    M = ffi.new("double[]", nv * nv)
    nw = L.drm_tree_work_size(t)
    assert nw > 0 and L.drm_tree_work_size(ffi.NULL) == 0
    w = ffi.new("double[]", nw)
    assert L.drm_tree_check(t) == 0
    assert L.drm_tree_mass_matrix(t, q, M, w, nw) == 0
    assert L.drm_tree_mass_matrix(t, q, M, w, nw - 1) == -5  # DRM_ERR_WORKSPACE
    assert L.drm_tree_mass_matrix(t, ffi.NULL, M, w, nw) == -1  # DRM_ERR_NULL
    assert L.drm_tree_bias(t, q, ffi.NULL, M, w, nw) == -1
    assert L.drm_tree_check(ffi.NULL) == -1
    # a table out of topological order, or with an unknown joint kind
    bad = ffi.new("drm_tree *", t[0])
    parent = ffi.new("int[]", [t.parent[i] for i in range(nv)])
    kind = ffi.new("int[]", [t.kind[i] for i in range(nv)])
    bad.parent, bad.kind = parent, kind
    assert L.drm_tree_check(bad) == 0
    parent[1] = 1
    assert L.drm_tree_check(bad) == -2  # DRM_ERR_DIM
    # and every call refuses it (before fuzz_tree found it they did not check the order: CRBA
    # followed parent[1] = 1 for ever)
    h, g = ffi.new("double[]", nv), ffi.new("double[]", nv)
    assert L.drm_tree_mass_matrix(bad, q, M, w, nw) == -2
    assert L.drm_tree_bias(bad, q, q, h, w, nw) == -2
    assert L.drm_tree_gravity(bad, q, g, w, nw) == -2
    assert L.drm_tree_mass_bias_gravity(bad, q, q, M, h, g, w, nw) == -2
    parent[1] = t.parent[1]
    kind[0] = 8
    assert L.drm_tree_check(bad) == -2


def test_table_is_deterministic(tmp_path):
    robot = MODELS["humanoid_r_toe"]()
    a, b = tmp_path / "a", tmp_path / "b"
    ctree.write_tree(robot, a)
    ctree.write_tree(MODELS["humanoid_r_toe"](), b)
    for f in ("humanoid_r_toe_tree.c", "humanoid_r_toe_tree.h"):
        assert (a / f).read_bytes() == (b / f).read_bytes()
    assert str(tmp_path) not in (a / "humanoid_r_toe_tree.c").read_text()
    ctree.write_bodies(robot, a)
    ctree.write_bodies(robot, b)
    for f in ("humanoid_r_toe_tree_bodies.c", "humanoid_r_toe_tree_bodies.h"):
        assert (a / f).read_bytes() == (b / f).read_bytes()


def test_mimic_is_refused(robots):
    from codegen.urdf_read import read_urdf

    coupled = read_urdf(robots / URDFS["panda"][0])
    with pytest.raises(ValueError, match="mimic"):
        ctree.tree_source(coupled)


def test_turned_frames_leave_no_general_axis():
    src, _ = ctree.tree_source(twisted("t"))
    kinds = src.split("t_tree_kind[6] = {")[1].split("};")[0].split()
    assert [int(k.rstrip(",")) for k in kinds] == [2, 7, 4, 2, 0, 2]
    raw, _ = ctree.tree_source(twisted("t"), turn_axes=False)
    kinds = raw.split("t_tree_kind[6] = {")[1].split("};")[0].split()
    assert [int(k.rstrip(",")) for k in kinds] == [6, 7, 4, 6, 0, 6]


def test_joint_kinds():
    from codegen.robot import Joint

    assert ctree.joint_kind(Joint("a", None, "l", axis=(0, -1, 0))) == 4
    assert ctree.joint_kind(Joint("a", None, "l", axis=(0, 0, 1))) == 2
    assert ctree.joint_kind(Joint("a", None, "l", axis=(0, 0.6, 0.8))) == 6
    assert ctree.joint_kind(Joint("a", None, "l", type="prismatic", axis=(1, 0, 0))) == 7
