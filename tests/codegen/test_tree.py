"""codegen/tree.py: its tables, and runtime/tree.c's looped CRBA and RNEA on them (issue 14, part
2): M, h and g against the straight-line generated kernels and against Pinocchio on the model's exported URDF, at
random states, for the paper humanoid, the 4-link arm (gravity in its plane), UR5 and Panda (its
finger independent) from example-robot-data; the table's determinism, its refusal of mimic
joints, and the calls' status codes.

The harness compiles runtime/tree.c with the tables into one shared library per test module
(cc -O2, ABI-mode cffi: the extension does not export the tree functions) and reads the cdef from
runtime/tree.h's cffi block.

Looped kernels (issue 14): ``python -m codegen --kernels loops`` writes a model whose M, h, g,
point Jacobians, J' q' and their combined kernels are runtime/tree.c's loops over a written table
(codegen/tree.py), behind the same drm_model table as the straight-line kernels.

Oracles: every kernel of the looped model against the straight-line model of the same robot (a
different code path: CasADi's trace of codegen/dynamics.py) at random states, to 1e-12 relative,
for the 4-link arm, the paper humanoid, a made-up tree with general and prismatic axes (turned
link frames, so the point offsets are re-expressed), UR5, Panda with its finger independent and
Panda with its finger coupled and the made-up tree with a joint that mimics its grandparent's
(mimic joints: the loops on the tree, projected onto the coordinates); and the looped UR5 and both Pandas against Pinocchio on the original URDF files
(oracles.corpus.compare, the coupled one with Pinocchio's own mimic=True model). The corpus
oracle (tests/project/test_urdf_corpus.py, .ci/run) compares every robot that codegen's "auto" gives loops
(nv >= 24: iCub, G1, Romeo, Centauro, Talos, TIAGo, ...) with Pinocchio as well.

Also: the choice "auto" makes, the CLI's refusals, reproducible bytes, a folder regenerated
straight, the loader's refusal of an unknown kernel code, and the gradient's message on a looped
model."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cffi import FFI

from bindings.core._build import cdef_of
from codegen import tree as ctree
from codegen import emit
from codegen.models import MODELS
from codegen.robot import Point, Robot  # noqa: F401
from support.trees import URDFS, pointed, pointed_mimic, private_cache, twisted  # noqa: F401 (a fixture)

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-12
BUILTIN = ("humanoid_r_toe", "manipulator")
# a made-up tree that takes every path of tree.c: general axes (turned onto +z by codegen, and, in
# "twisted_raw", kept: the Rodrigues path), prismatic joints on general axes, rpy placements,
# branches, full inertias off the COM, armature
SYNTHETIC = ("twisted", "twisted_raw")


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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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

# == the looped kernels: python -m codegen --kernels loops =============================================
# robot -> (URDF under example-robot-data's robots/, codegen options, Pinocchio's mimic reading)
LOOP_URDFS = {n: (rel, opts, False) for n, (rel, opts) in URDFS.items()}
LOOP_URDFS["panda_coupled"] = (URDFS["panda"][0], [], True)


def _rel_shaped(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0)) if a.size else 0.0


def _urdf_robot(name):
    from oracles.pinocchio import robots_dir

    erd = robots_dir()
    if erd is None:
        pytest.skip("example-robot-data is not installed")
    rel, opts, _ = LOOP_URDFS[name]
    return erd / rel, opts


@pytest.fixture(scope="module")
def pairs(tmp_path_factory, private_cache):
    """name -> (looped Model, straight-line Model), built on first use"""
    from bindings import Model

    folder = tmp_path_factory.mktemp("loops")
    made = {}

    def get(name):
        if name in made:
            return made[name]
        d = folder / name
        if name in MODELS:
            emit.generate(MODELS[name](), d, flat=True, code="loops")
            made[name] = (Model.load(d, opt="-O1"), Model(name))
        elif name in LOOP_URDFS:
            urdf, opts = _urdf_robot(name)
            for code in ("loops", "straight"):
                subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), "--name", name, *opts,
                                "--kernels", code, "--out", str(d / code)], cwd=ROOT, check=True, capture_output=True)
            made[name] = (Model.load(d / "loops", opt="-O1"), Model.load(d / "straight", opt="-O1"))
        else:
            robot = {"pointed": pointed, "pointed_mimic": pointed_mimic}[name](name)
            for code in ("loops", "straight"):
                emit.generate(robot, d / code, flat=True, code=code)
            made[name] = (Model.load(d / "loops", opt="-O1"), Model.load(d / "straight", opt="-O1"))
        return made[name]

    return get


ROBOTS = ["manipulator", "humanoid_r_toe", "pointed", "pointed_mimic", "ur5", "panda", "panda_coupled"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_looped_kernels_equal_the_straight_line_ones(pairs, name):
    loop, straight = pairs(name)
    assert loop.manifest["kernel_code"] == "loops" and "kernel_code" not in getattr(straight, "manifest", {})
    assert loop.nv == straight.nv and loop.points == straight.points
    rng = np.random.default_rng(7)
    worst = {}

    def check(key, a, b):
        worst[key] = max(worst.get(key, 0.0), _rel_shaped(a, b))

    for _ in range(5):
        q, qd = rng.uniform(-np.pi, np.pi, loop.nv), rng.uniform(-2.0, 2.0, loop.nv)
        M = loop.mass_matrix(q)
        assert np.array_equal(M, M.T)
        check("M", M, straight.mass_matrix(q))
        check("h", loop.bias(q, qd), straight.bias(q, qd))
        check("g", loop.gravity(q), straight.gravity(q))
        check("J all", loop.jacobians(q), straight.jacobians(q))
        for i in range(len(loop.points)):
            check("J", loop.jacobian(q, i), straight.jacobian(q, i))
            check("Jdqd", loop.jacobian_dot_qdot(q, qd, i), straight.jacobian_dot_qdot(q, qd, i))
        for k, (a, b) in enumerate(zip(loop.dynamics(q, qd), straight.dynamics(q, qd))):
            check(f"dynamics[{k}]", a, b)
        check("P", loop.point_positions(q), straight.point_positions(q))
        check("poses", loop.link_poses(q), straight.link_poses(q))
        check("com", loop.com(q), straight.com(q))
        check("Jcom", loop.com_jacobian(q), straight.com_jacobian(q))
        check("Jcom' q'", loop.com_jacobian_dot_qdot(q, qd), straight.com_jacobian_dot_qdot(q, qd))
    bad = {k: v for k, v in worst.items() if v > TOL}
    assert not bad, f"{name}: {bad}"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["humanoid_r_toe", "ur5"])
def test_looped_measures_and_batches_equal_the_straight_line_ones(pairs, name):
    """the measures through the kernel table (MASS_JACOBIANS in the map, the batch entry point)"""
    loop, straight = pairs(name)
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1.0, 1.0, (6, loop.nv))
    pj, pn = loop.points[-1], loop.points[len(loop.points) // 2]
    a = loop.reconfiguration_map(Q, pj, pn, "xyz", "xyz")
    b = straight.reconfiguration_map(Q, pj, pn, "xyz", "xyz")
    for key in b:
        if isinstance(b[key], np.ndarray) and b[key].dtype.kind == "f":
            assert _rel_shaped(a[key], b[key]) <= 1e-9, key
    assert _rel_shaped(loop.mass_matrix(Q), straight.mass_matrix(Q)) <= TOL
    assert _rel_shaped(loop.jacobians(Q), straight.jacobians(Q)) <= TOL


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "panda_coupled"])
def test_looped_kernels_equal_pinocchio_on_the_original_urdf(pairs, name):
    pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    from oracles.pinocchio import compare

    loop, _ = pairs(name)
    urdf, _ = _urdf_robot(name)
    assert bool(loop.manifest.get("mimic")) == LOOP_URDFS[name][2]
    err = compare(loop, urdf, mimic=LOOP_URDFS[name][2], rng=np.random.default_rng(11), trials=5)
    assert max(err.values()) <= TOL, err


def _chain(nv: int, **kw) -> Robot:
    from codegen.robot import Joint, Link

    joints = tuple(Joint(f"j{i}", None if i == 0 else f"l{i - 1}", f"l{i}", axis=(0.0, 0.0, 1.0) if i % 2 else
                         (0.0, 1.0, 0.0), xyz=(0.0, 0.0, 0.1)) for i in range(nv))
    links = tuple(Link(f"l{i}", 1.0, com=(0.0, 0.0, 0.05), inertia=((0.01, 0, 0), (0, 0.01, 0), (0, 0, 0.01)))
                  for i in range(nv))
    return Robot(f"chain{nv}", joints, links, (Point("tip", f"l{nv - 1}", (0.0, 0.0, 0.1)),), **kw)


def test_auto_takes_the_folded_kernels_for_large_trees_only():
    n = emit.AUTO_FOLDED_NV
    assert emit.kernel_code(_chain(n - 1), "auto") == "straight"
    assert emit.kernel_code(_chain(n), "auto") == "folded"
    assert emit.kernel_code(_chain(n - 1), "folded") == "folded"
    assert emit.kernel_code(_chain(n - 1), "loops") == "loops"
    assert emit.kernel_code(_chain(n), "straight") == "straight"
    # a walker table's contact kernel is straight-line
    assert emit.kernel_code(MODELS["humanoid_r_ext"](), "auto") == "straight"
    with pytest.raises(ValueError, match="kernels: expected one of"):
        emit.kernel_code(_chain(3), "fast")
    with pytest.raises(ValueError, match="--kernels straight"):
        emit.generate(MODELS["humanoid_r_ext"](), "/nonexistent", code="loops")


@pytest.mark.slow
def test_cli_auto_loops_and_mimic_refusal(tmp_path):
    from oracles.pinocchio import robots_dir

    erd = robots_dir()
    if erd is None:
        pytest.skip("example-robot-data is not installed")
    run = lambda *a: subprocess.run([sys.executable, "-m", "codegen", *a], cwd=ROOT, capture_output=True, text=True)
    # iCub reduced (nv 29, no mimic joints): folded by default, g and the kinematics traced, the
    # gradient looped
    res = run("--urdf", str(erd / "icub_description/robots/icub_reduced.urdf"), "--out", str(tmp_path / "icub"))
    assert res.returncode == 0, res.stderr
    assert "folded kernels" in res.stderr
    man = json.loads((tmp_path / "icub" / "manifest.json").read_text())
    assert man["kernel_code"] == "folded"
    kinds = {k["kind"] for k in man["kernels"]}
    assert "mass_jacobians_dir" in kinds and "mass_jacobians_adj" not in kinds
    m = man["model"]
    assert (tmp_path / "icub" / f"{m}_tree.c").is_file() and (tmp_path / "icub" / f"{m}_loops.c").is_file()
    folded = (tmp_path / "icub" / f"{m}_folded.c").read_text()
    assert f"int {m}_mass_matrix(" in folded and f"int {m}_gravity(" not in folded
    assert f"int {m}_gravity(" in (tmp_path / "icub" / f"{m}.c").read_text()
    # Talos (nv 32, its 12 mimic joints coupled): folded too, on the tree, projected
    res = run("--urdf", str(erd / "talos_data/robots/talos_full_v2.urdf"), "--out", str(tmp_path / "talos"))
    assert res.returncode == 0, res.stderr
    man = json.loads((tmp_path / "talos" / "manifest.json").read_text())
    assert man["kernel_code"] == "folded" and man["nv"] == 32 and len(man["mimic"]) == 12
    assert "drm_tree_coupling_" in (tmp_path / "talos" / f"{man['model']}_tree.c").read_text()
    res = run("--urdf", str(erd / LOOP_URDFS["panda"][0]), "--kernels", "fast", "--out", str(tmp_path / "panda"))
    assert res.returncode == 2 and "--kernels" in res.stderr and "Traceback" not in res.stderr


def test_looped_generation_is_reproducible(tmp_path):
    files = []
    for d in ("a", "b"):
        emit.generate(pointed("pointed"), tmp_path / d, flat=True, code="loops")
        files.append({p.name: p.read_bytes() for p in sorted((tmp_path / d).iterdir())})
    assert files[0] == files[1]
    assert {"pointed_tree.c", "pointed_tree.h", "pointed_loops.c", "pointed_loops.h"} <= set(files[0])


@pytest.mark.slow
def test_regenerated_straight_leaves_no_loops(tmp_path, private_cache):
    from bindings import Model

    emit.generate(pointed("pointed"), tmp_path, flat=True, code="loops")
    emit.generate(pointed("pointed"), tmp_path, flat=True, code="straight")
    assert not list(tmp_path.glob("*_tree.*")) and not list(tmp_path.glob("*_loops.*"))
    assert "kernel_code" not in Model.load(tmp_path, opt="-O0").manifest


def test_loader_refuses_an_unknown_kernel_code(tmp_path, private_cache):
    from bindings import Model
    from bindings.core.folder import LoadError

    emit.generate(pointed("pointed"), tmp_path, flat=True, code="loops")
    man = json.loads((tmp_path / "manifest.json").read_text())
    (tmp_path / "pointed_tree.c").unlink()
    with pytest.raises(LoadError, match="pointed_tree.c: missing"):
        Model.load(tmp_path, opt="-O0")
    man["kernel_code"] = "jit"
    (tmp_path / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(LoadError, match="unknown kernel_code 'jit'"):
        Model.load(tmp_path, opt="-O0")


def _dir(model, q, v):
    """(dM, dJ) of the model's MASS_JACOBIANS_DIR kernel through drm_kernel_eval"""
    from bindings.core._drm import ffi, lib

    k = lib.drm_find_kernel(model._m, lib.DRM_KERNEL_MASS_JACOBIANS_DIR, -1)
    assert k >= 0, f"{model.name}: no MASS_JACOBIANS_DIR kernel"
    n = lib.drm_data_work_size(model._m)
    buf, wk = ffi.new("double[]", n), ffi.new("drm_data *")
    assert lib.drm_data_init(wk, model._m, buf, n) == 0
    n, rows = model.nv, 6 * len(model.points)
    q, v = (np.ascontiguousarray(x, dtype=np.float64) for x in (q, v))
    dM, dJ = np.full(n * n, np.nan), np.full(rows * n, np.nan)
    ptr = lambda a: ffi.cast("double *", a.ctypes.data)
    assert lib.drm_kernel_eval(model._m, wk, k, ffi.new("double *[2]", [ptr(q), ptr(v)]),
                               ffi.new("double *[2]", [ptr(dM), ptr(dJ)])) == 0
    return dM.reshape(n, n, order="F"), dJ.reshape(rows, n, order="F")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pointed", "pointed_mimic", "ur5", "panda_coupled", "humanoid_r_toe"])
def test_looped_directional_derivatives_equal_the_straight_line_ones(pairs, name):
    """MASS_JACOBIANS_DIR: the loops' dM[v], dJ[v] against CasADi's forward mode of the traced M, J"""
    loop, straight = pairs(name)
    if "gradient_kernels" in loop.manifest["notes"] and not loop.manifest["notes"]["gradient_kernels"]:
        pytest.skip("a model without gradient kernels")
    rng = np.random.default_rng(5)
    for _ in range(4):
        q, v = rng.uniform(-np.pi, np.pi, loop.nv), rng.uniform(-1.0, 1.0, loop.nv)
        (dMl, dJl), (dMs, dJs) = _dir(loop, q, v), _dir(straight, q, v)
        assert _rel_shaped(dMl, dMs) <= TOL and _rel_shaped(dJl, dJs) <= TOL, (name, _rel_shaped(dMl, dMs), _rel_shaped(dJl, dJs))
        assert np.array_equal(dMl, dMl.T)


@pytest.mark.slow
def test_gradient_of_a_looped_model(pairs):
    from bindings import DrmError, measure_gradient

    loop, straight = pairs("ur5")
    q = np.array([0.3, -0.8, 1.1, -0.4, 0.6, 0.2])
    pj, pn = loop.points[-1], loop.points[-3]
    # the forward mode (auto takes it: there is no adjoint kernel) against the straight-line
    # model's adjoint, and against central differences
    a = measure_gradient(loop, q, pj, pn)
    b = measure_gradient(straight, q, pj, pn, method="reverse")
    c = measure_gradient(loop, q, pj, pn, method="central")
    scale = max(1.0, float(np.max(np.abs(b.grad))))
    assert np.max(np.abs(a.grad - b.grad)) <= 1e-9 * scale
    assert np.max(np.abs(c.grad - b.grad)) <= 1e-5 * scale
    with pytest.raises(DrmError, match="no gradient kernel for method='reverse'.*method='central'"):
        measure_gradient(loop, q, pj, pn, method="reverse")
