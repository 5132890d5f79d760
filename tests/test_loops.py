"""Looped kernels (issue 14): ``python -m codegen --kernels loops`` writes a model whose M, h, g,
point Jacobians, J' q' and their combined kernels are runtime/tree.c's loops over a written table
(codegen/tree.py), behind the same drm_model table as the straight-line kernels.

Oracles: every kernel of the looped model against the straight-line model of the same robot (a
different code path: CasADi's trace of codegen/dynamics.py) at random states, to 1e-12 relative,
for the 4-link arm, the paper humanoid, a made-up tree with general and prismatic axes (turned
link frames, so the point offsets are re-expressed), UR5, Panda with its finger independent and
Panda with its finger coupled and the made-up tree with a joint that mimics its grandparent's
(mimic joints: the loops on the tree, projected onto the coordinates); and the looped UR5 and both Pandas against Pinocchio on the original URDF files
(oracles.corpus.compare, the coupled one with Pinocchio's own mimic=True model). The corpus
oracle (tests/test_urdf_corpus.py, .ci/run) compares every robot that codegen's "auto" gives loops
(nv >= 24: iCub, G1, Romeo, Centauro, Talos, TIAGo, ...) with Pinocchio as well.

Also: the choice "auto" makes, the CLI's refusals, reproducible bytes, a folder regenerated
straight, the loader's refusal of an unknown kernel code, and the gradient's message on a looped
model."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from codegen import emit
from codegen.models import MODELS
from codegen.robot import Point, Robot

from test_tree import URDFS as TREE_URDFS
from test_tree import private_cache as cache  # noqa: F401 -- a fixture: the models' own cache
from test_tree import twisted

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-12
# robot -> (URDF under example-robot-data's robots/, codegen options, Pinocchio's mimic reading)
URDFS = {n: (rel, opts, False) for n, (rel, opts) in TREE_URDFS.items()}
URDFS["panda_coupled"] = (TREE_URDFS["panda"][0], [], True)


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0)) if a.size else 0.0


def pointed(name: str) -> Robot:
    """test_tree's made-up tree with a point on every kind of link: after a general axis (its
    frame turned), a prismatic joint, an axis-aligned one, with offsets off every axis"""
    r = twisted(name)
    pts = (Point("tip", "l5", (0.0, 0.0, 0.1)), Point("on_l0", "l0", (0.2, -0.1, 0.05)),
           Point("on_l1", "l1", (0.0, 0.3, -0.2)), Point("on_l2", "l2", (0.1, 0.1, 0.1)),
           Point("on_l3", "l3", (-0.3, 0.05, 0.2)))
    return Robot(r.name, r.joints, r.links, pts, r.gravity, {}, armature=r.armature)  # every kernel


def pointed_mimic(name: str) -> Robot:
    """``pointed`` with j5 following j3 (q5 = -0.7 q3 + 0.3, in j3's subtree: M's cross terms between
    the two are not zero) and an armature, which the coupled M takes on its coordinates"""
    from codegen.robot import Mimic

    r = pointed(name)
    return Robot(r.name, r.joints, r.links, r.points, r.gravity, r.notes, armature=0.02,
                 mimic=(Mimic("j5", "j3", -0.7, 0.3),))


def _urdf_robot(name):
    from oracles.pinocchio import robots_dir

    erd = robots_dir()
    if erd is None:
        pytest.skip("example-robot-data is not installed")
    rel, opts, _ = URDFS[name]
    return erd / rel, opts


@pytest.fixture(scope="module")
def pairs(tmp_path_factory, cache):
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
        elif name in URDFS:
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


@pytest.mark.parametrize("name", ROBOTS)
def test_looped_kernels_equal_the_straight_line_ones(pairs, name):
    loop, straight = pairs(name)
    assert loop.manifest["kernel_code"] == "loops" and "kernel_code" not in getattr(straight, "manifest", {})
    assert loop.nv == straight.nv and loop.points == straight.points
    rng = np.random.default_rng(7)
    worst = {}

    def check(key, a, b):
        worst[key] = max(worst.get(key, 0.0), _rel(a, b))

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
            assert _rel(a[key], b[key]) <= 1e-9, key
    assert _rel(loop.mass_matrix(Q), straight.mass_matrix(Q)) <= TOL
    assert _rel(loop.jacobians(Q), straight.jacobians(Q)) <= TOL


@pytest.mark.parametrize("name", ["ur5", "panda", "panda_coupled"])
def test_looped_kernels_equal_pinocchio_on_the_original_urdf(pairs, name):
    pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")
    from oracles.pinocchio import compare

    loop, _ = pairs(name)
    urdf, _ = _urdf_robot(name)
    assert bool(loop.manifest.get("mimic")) == URDFS[name][2]
    err = compare(loop, urdf, mimic=URDFS[name][2], rng=np.random.default_rng(11), trials=5)
    assert max(err.values()) <= TOL, err


def _chain(nv: int, **kw) -> Robot:
    from codegen.robot import Joint, Link

    joints = tuple(Joint(f"j{i}", None if i == 0 else f"l{i - 1}", f"l{i}", axis=(0.0, 0.0, 1.0) if i % 2 else
                         (0.0, 1.0, 0.0), xyz=(0.0, 0.0, 0.1)) for i in range(nv))
    links = tuple(Link(f"l{i}", 1.0, com=(0.0, 0.0, 0.05), inertia=((0.01, 0, 0), (0, 0.01, 0), (0, 0, 0.01)))
                  for i in range(nv))
    return Robot(f"chain{nv}", joints, links, (Point("tip", f"l{nv - 1}", (0.0, 0.0, 0.1)),), **kw)


def test_auto_takes_the_loops_for_large_trees_only():
    n = emit.AUTO_LOOPS_NV
    assert emit.kernel_code(_chain(n - 1), "auto") == "straight"
    assert emit.kernel_code(_chain(n), "auto") == "loops"
    assert emit.kernel_code(_chain(n - 1), "loops") == "loops"
    assert emit.kernel_code(_chain(n), "straight") == "straight"
    # a walker table's contact kernel is straight-line
    assert emit.kernel_code(MODELS["humanoid_r_ext"](), "auto") == "straight"
    with pytest.raises(ValueError, match="kernels: expected one of"):
        emit.kernel_code(_chain(3), "fast")
    with pytest.raises(ValueError, match="--kernels straight"):
        emit.generate(MODELS["humanoid_r_ext"](), "/nonexistent", code="loops")


def test_cli_auto_loops_and_mimic_refusal(tmp_path):
    from oracles.pinocchio import robots_dir

    erd = robots_dir()
    if erd is None:
        pytest.skip("example-robot-data is not installed")
    run = lambda *a: subprocess.run([sys.executable, "-m", "codegen", *a], cwd=ROOT, capture_output=True, text=True)
    # iCub reduced (nv 29, no mimic joints): loops by default
    res = run("--urdf", str(erd / "icub_description/robots/icub_reduced.urdf"), "--out", str(tmp_path / "icub"))
    assert res.returncode == 0, res.stderr
    assert "loops kernels" in res.stderr
    man = json.loads((tmp_path / "icub" / "manifest.json").read_text())
    assert man["kernel_code"] == "loops"
    kinds = {k["kind"] for k in man["kernels"]}
    assert "mass_jacobians_dir" in kinds and "mass_jacobians_adj" not in kinds
    m = man["model"]
    assert (tmp_path / "icub" / f"{m}_tree.c").is_file() and (tmp_path / "icub" / f"{m}_loops.c").is_file()
    # Talos (nv 32, its 12 mimic joints coupled): loops too, on the tree, projected
    res = run("--urdf", str(erd / "talos_data/robots/talos_full_v2.urdf"), "--out", str(tmp_path / "talos"))
    assert res.returncode == 0, res.stderr
    man = json.loads((tmp_path / "talos" / "manifest.json").read_text())
    assert man["kernel_code"] == "loops" and man["nv"] == 32 and len(man["mimic"]) == 12
    assert "drm_tree_coupling_" in (tmp_path / "talos" / f"{man['model']}_tree.c").read_text()
    res = run("--urdf", str(erd / URDFS["panda"][0]), "--kernels", "fast", "--out", str(tmp_path / "panda"))
    assert res.returncode == 2 and "--kernels" in res.stderr and "Traceback" not in res.stderr


def test_looped_generation_is_reproducible(tmp_path):
    files = []
    for d in ("a", "b"):
        emit.generate(pointed("pointed"), tmp_path / d, flat=True, code="loops")
        files.append({p.name: p.read_bytes() for p in sorted((tmp_path / d).iterdir())})
    assert files[0] == files[1]
    assert {"pointed_tree.c", "pointed_tree.h", "pointed_loops.c", "pointed_loops.h"} <= set(files[0])


def test_regenerated_straight_leaves_no_loops(tmp_path, cache):
    from bindings import Model

    emit.generate(pointed("pointed"), tmp_path, flat=True, code="loops")
    emit.generate(pointed("pointed"), tmp_path, flat=True, code="straight")
    assert not list(tmp_path.glob("*_tree.*")) and not list(tmp_path.glob("*_loops.*"))
    assert "kernel_code" not in Model.load(tmp_path, opt="-O0").manifest


def test_loader_refuses_an_unknown_kernel_code(tmp_path, cache):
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
        assert _rel(dMl, dMs) <= TOL and _rel(dJl, dJs) <= TOL, (name, _rel(dMl, dMs), _rel(dJl, dJs))
        assert np.array_equal(dMl, dMl.T)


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
