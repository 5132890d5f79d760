"""codegen/emit.py, the code generator: byte-identical regeneration of generated/, manifest sanity,
the kernels' numbers against CasADi's own evaluation. (The description's validation: test_robot.py.)"""
from __future__ import annotations

import json
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from bindings import Model
from bindings.core._drm import ffi
from codegen import emit
from codegen.models import MODELS

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "generated"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("generated")
    return {name: emit.generate(build(), out) for name, build in MODELS.items()}


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


# -- regeneration -----------------------------------------------------------------------------------
def test_every_generated_model_is_in_the_table():
    on_disk = sorted(p.parent.name for p in GENERATED.glob("*/manifest.json"))
    assert on_disk == sorted(MODELS)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MODELS))
def test_regeneration_is_byte_identical(regenerated, name):
    fresh, committed = _files(regenerated[name]), _files(GENERATED / name)
    assert sorted(fresh) == sorted(committed)
    core = {f"{name}.c", f"{name}.h", f"{name}_model.c", f"{name}_model.h", "manifest.json"}
    assert core <= set(fresh)
    for fname in fresh:
        assert fresh[fname] == committed[fname], f"generated/{name}/{fname} differs from a fresh regeneration"


def test_regeneration_is_deterministic(tmp_path):
    """Two regenerations in different folders give the same bytes (no paths, no timestamps)."""
    name = "manipulator"
    a = _files(emit.generate(MODELS[name](), tmp_path / "a"))
    b = _files(emit.generate(MODELS[name](), tmp_path / "b"))
    assert a == b


@pytest.mark.parametrize("name", sorted(MODELS))
def test_generated_files_hold_no_paths_or_timestamps(name):
    for fname, data in _files(GENERATED / name).items():
        text = data.decode()
        assert str(ROOT) not in text and "/tmp" not in text, fname
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b", text), fname
        assert not re.search(r"\b\d\d:\d\d:\d\d\b", text), fname


# -- the manifest -----------------------------------------------------------------------------------
def _table_kernel_names(name: str) -> list[str]:
    text = (GENERATED / name / f"{name}_model.c").read_text()
    return re.findall(r'^\s*\{"(\w+)", DRM_KERNEL_\w+,', text, flags=re.M)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_manifest_sanity(name):
    robot = MODELS[name]()
    man = json.loads((GENERATED / name / "manifest.json").read_text())
    nv, npoints = robot.nv, len(robot.points)
    assert man["model"] == name == robot.name
    assert man["nv"] == nv
    assert man["layout"] == "column-major, dense"
    assert man["casadi_version"] == ca.__version__
    assert man["description_sha256"] == robot.digest()
    assert man["codegen_sha256"] == emit._source_digest(), "generated/ is stale against codegen/*.py"
    assert man["gravity"] == list(robot.gravity)
    assert man["total_mass"] == robot.total_mass
    assert [j["name"] for j in man["joints"]] == [j.name for j in robot.joints]
    assert [j["damping"] for j in man["joints"]] == [j.damping for j in robot.joints]
    assert [p["name"] for p in man["points"]] == [p.name for p in robot.points]
    assert [p["offset"] for p in man["points"]] == [list(p.offset) for p in robot.points]

    kernels = man["kernels"]
    names = [k["name"] for k in kernels]
    # the manifest, the C model table and the compiled table list the same kernels in order
    assert names == _table_kernel_names(name)
    model = Model(name)
    compiled = [ffi.string(model._m.kernels[i].name).decode() for i in range(model._m.nkernels)]
    assert names == compiled
    assert model.description_sha256 == man["description_sha256"]
    assert model.nv == nv and model.points == [p.name for p in robot.points]
    np.testing.assert_array_equal(model.damping, robot.damping)
    assert [int(model._m.kernels[i].kind) for i in range(model._m.nkernels)] == [
        emit.KINDS.index(k["kind"]) for k in kernels
    ]
    assert [int(model._m.kernels[i].point) for i in range(model._m.nkernels)] == [k["point"] for k in kernels]
    # every kernel is declared in CasADi's header
    header = (GENERATED / name / f"{name}.h").read_text()
    for n in names:
        assert re.search(rf"\bint {n}\(", header), n

    assert all(n.startswith(f"{name}_") for n in names)
    assert len(set(names)) == len(names)
    by_kind = {}
    for k in kernels:
        assert k["kind"] in emit.KINDS
        by_kind.setdefault(k["kind"], []).append(k)
    # every kind once, but for the optional sweeps' kernel a model may leave out
    optional = set() if robot.notes.get("mass_jacobians_kernel", True) else {"mass_jacobians"}
    if not robot.notes.get("gradient_kernels", True):
        optional |= {"mass_jacobians_dir", "mass_jacobians_adj"}
    if "walker" not in robot.notes:
        optional.add("contact_dynamics")  # a walker's kernel: models with a walker table only
    assert set(by_kind) == set(emit.KINDS) - optional
    per_point = {"jacobian", "jacobian_dot_qdot"}
    for kind, ks in by_kind.items():
        if kind in per_point:
            assert sorted(k["point"] for k in ks) == list(range(npoints))
        elif kind == "contact_dynamics":  # `point` holds the number of contact points
            assert [k["point"] for k in ks] == [len(robot.notes["walker"]["contacts"])]
        else:
            assert [k["point"] for k in ks] == [-1]

    def shape(kind, io, point=-1):
        k = next(k for k in by_kind[kind] if k["point"] == point)
        return [x["shape"] for x in k[io]]

    for kind in set(by_kind) - {"mass_jacobians_adj"}:
        for point in sorted({k["point"] for k in by_kind[kind]}):
            assert shape(kind, "inputs", point) in ([[nv, 1]], [[nv, 1], [nv, 1]])
    if "mass_jacobians_dir" in by_kind:
        assert shape("mass_jacobians_dir", "outputs") == [[nv, nv], [6 * npoints, nv]]
        assert shape("mass_jacobians_adj", "inputs") == [[nv, 1], [nv, nv], [6 * npoints, nv]]
        assert shape("mass_jacobians_adj", "outputs") == [[nv, 1]]
    assert shape("mass_matrix", "outputs") == [[nv, nv]]
    assert shape("bias", "outputs") == [[nv, 1]]
    assert shape("gravity", "outputs") == [[nv, 1]]
    assert shape("point_positions", "outputs") == [[3, npoints]]
    assert shape("link_poses", "outputs") == [[12, nv]]
    assert shape("com", "outputs") == [[3, 1]]
    assert shape("com_jacobian", "outputs") == [[3, nv]]
    assert shape("com_jacobian_dot_qdot", "outputs") == [[3, 1]]
    for point in range(npoints):
        assert shape("jacobian", "outputs", point) == [[6, nv]]
        assert shape("jacobian_dot_qdot", "outputs", point) == [[6, 1]]
    assert shape("dynamics", "outputs") == [[nv, nv], [nv, 1], [nv, 1], [6 * npoints, nv]]
    if "mass_jacobians" in by_kind:
        assert shape("mass_jacobians", "outputs") == [[nv, nv], [6 * npoints, nv]]
    assert shape("mass_bias_gravity", "outputs") == [[nv, nv], [nv, 1], [nv, 1]]
    if "contact_dynamics" in by_kind:
        nc = len(robot.notes["walker"]["contacts"])
        assert shape("contact_dynamics", "outputs", nc) == [[nv, nv], [nv, 1], [nv, 1], [3, nc], [3 * nc, nv]]


@pytest.mark.parametrize("name", ["manipulator", "manipulator_paper"])
def test_manipulator_manifests(name):
    man = json.loads((GENERATED / name / "manifest.json").read_text())
    assert man["nv"] == 4
    assert man["gravity"] == [0.0, -9.81, 0.0]
    assert man["total_mass"] == 4.0
    assert [j["name"] for j in man["joints"]] == ["q1", "q2", "q3", "q4"]
    assert [j["damping"] for j in man["joints"]] == [2.0] * 4
    assert [p["name"] for p in man["points"]] == ["tip1", "tip2", "tip3", "tip4"]
    assert all(p["offset"] == [0.3, 0.0, 0.0] for p in man["points"])
    assert man["notes"]["com_fraction"] == {"manipulator": 0.5, "manipulator_paper": 1.0}[name]
    # one kernel per kind (the sweeps' mass_jacobians included), the per-point kinds once per point
    assert "mass_jacobians" in {k["kind"] for k in man["kernels"]}
    assert len(man["kernels"]) == len(emit.KINDS) - 3 + 2 * 4  # no contact_dynamics: no walker table
    assert {"mass_jacobians_dir", "mass_jacobians_adj"} <= {k["kind"] for k in man["kernels"]}


# -- the compiled kernels against CasADi's own evaluation -------------------------------------------
def _public_api(model, kind, point, q, qd):
    """The same kernel through the public Model API, shaped like CasADi's outputs (None for a
    kind the public API does not wrap)."""
    if kind == "mass_matrix":
        return [model.mass_matrix(q)]
    if kind == "bias":
        return [model.bias(q, qd)]
    if kind == "gravity":
        return [model.gravity(q)]
    if kind == "point_positions":
        return [model.point_positions(q).T]
    if kind == "com":
        return [model.com(q)]
    if kind == "com_jacobian":
        return [model.com_jacobian(q)]
    if kind == "com_jacobian_dot_qdot":
        return [model.com_jacobian_dot_qdot(q, qd)]
    if kind == "jacobian":
        return [model.jacobian(q, point)]
    if kind == "jacobian_dot_qdot":
        return [model.jacobian_dot_qdot(q, qd, point)]
    if kind == "link_poses":
        T = model.link_poses(q)
        return [np.stack([np.concatenate([T[i, :3, 3], T[i, :3, :3].ravel(order="F")]) for i in range(model.nv)], 1)]
    if kind == "dynamics":
        M, h, g, J = model.dynamics(q, qd)
        return [M, h, g, J.reshape(-1, model.nv)]
    if kind == "jacobians":
        return [model.jacobians(q).reshape(-1, model.nv)]
    if kind == "mass_bias_gravity":
        return [model.mass_matrix(q), model.bias(q, qd), model.gravity(q)]
    if kind == "mass_jacobians":
        return [model.mass_matrix(q), np.vstack([model.jacobian(q, i) for i in range(len(model.points))])]
    if kind == "contact_dynamics":
        man = json.loads((GENERATED / model.name / "manifest.json").read_text())
        names = [c["point"] for c in man["notes"]["walker"]["contacts"]]
        P = model.point_positions(q)
        return [model.mass_matrix(q), model.bias(q, qd), model.gravity(q),
                np.stack([P[model.point_index(n)] for n in names], 1),
                np.vstack([model.jacobian(q, n)[:3] for n in names])]
    return None


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MODELS))
def test_compiled_kernels_match_casadi(name):
    """Every compiled kernel, called through the C table, equals CasADi's own evaluation of the
    Function it was generated from (so also the column-major plumbing of the bindings)."""
    kernels = emit.build_kernels(MODELS[name]())
    model = Model(name)
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, qd = rng.uniform(-np.pi, np.pi, model.nv), rng.uniform(-3, 3, model.nv)
        for k in kernels:
            f = k.function
            args = [q, qd][: f.n_in()]
            flat = args
            if k.kind == "mass_jacobians_adj":  # the weights: (nv x nv), (6 npoints x nv), column-major in C
                args = [q] + [rng.standard_normal(f.size_in(i)) for i in (1, 2)]
                flat = [a.ravel(order="F") for a in args]
            ref = [np.array(x) for x in f.call([ca.DM(a) for a in args])]
            got = model._eval(emit.KINDS.index(k.kind), k.point, flat, [r.shape for r in ref])
            api = _public_api(model, k.kind, k.point, q, qd)
            for i, r in enumerate(ref):
                tol = 1e-14 * max(1.0, np.abs(r).max())
                np.testing.assert_allclose(got[i].reshape(r.shape), r, rtol=0, atol=tol, err_msg=f.name())
                if api is not None:
                    np.testing.assert_allclose(api[i].reshape(r.shape), r, rtol=0, atol=tol, err_msg=f.name())




# -- the folder codegen writes into -----------------------------------------------------------------
ONE_LINK = """<robot name="arm"><link name="base"/><link name="a"><inertial><mass value="1"/>
<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


def _codegen(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "codegen", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True)


def test_codegen_writes_only_into_its_own_folders(tmp_path):
    """Another project's main.c and manifest.json are left as they were, exit 2, one line naming the
    folder; a file beside codegen's own is refused by name; --force overwrites; a new, an empty and
    codegen's own folder are written; a file or an unwritable path as --out is one line."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(ONE_LINK)
    other = tmp_path / "other"
    other.mkdir()
    theirs = {"main.c": "int main(void) { return 0; }\n", "manifest.json": '{"name": "theirs"}\n'}
    for name, text in theirs.items():
        (other / name).write_text(text)
    res = _codegen("--urdf", urdf, "--out", other)
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1 and str(other) in res.stderr, res.stderr
    assert {p.name: p.read_text() for p in other.iterdir()} == theirs
    res = _codegen("--urdf", urdf, "--out", other, "--force")
    assert res.returncode == 0, res.stderr
    assert (other / "main.c").read_text() == theirs["main.c"] and (other / "arm_model.c").is_file()
    (tmp_path / "empty").mkdir()
    for d in ("new", "empty", "new"):  # "new" twice: the second time it is codegen's own
        res = _codegen("--urdf", urdf, "--out", tmp_path / d)
        assert res.returncode == 0, res.stderr
    (tmp_path / "new" / "notes.txt").write_text("mine\n")
    res = _codegen("--urdf", urdf, "--out", tmp_path / "new")
    assert res.returncode == 2 and "notes.txt: not written by codegen" in res.stderr, res.stderr
    assert len(res.stderr.splitlines()) == 1
    for out, words in ((urdf, "not a folder"), ("/proc/nope", "/proc/nope")):
        res = _codegen("--urdf", urdf, "--out", out)
        assert res.returncode == 2 and words in res.stderr and len(res.stderr.splitlines()) == 1, res.stderr
        assert "Traceback" not in res.stderr
    assert urdf.read_text() == ONE_LINK


def test_the_manifest_lists_every_file_with_its_hash(tmp_path):
    """"files": every file codegen wrote but manifest.json, each with its SHA-256, in generated/ and
    in a looped folder; regenerating another way removes what codegen wrote before and does not now."""
    import hashlib

    from support.trees import twisted

    for d in [GENERATED / n for n in MODELS]:
        man = json.loads((d / "manifest.json").read_text())
        on_disk = {p.name for p in d.iterdir()} - {"manifest.json"}
        assert set(man["files"]) == on_disk, d
        assert all(hashlib.sha256((d / f).read_bytes()).hexdigest() == h for f, h in man["files"].items()), d
    robot = twisted("twisted")
    emit.generate(robot, tmp_path, flat=True, code="loops")
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert {"twisted_tree.c", "twisted_loops.c", "twisted_tree.h", "twisted_loops.h"} <= set(man["files"])
    assert set(man["files"]) == {p.name for p in tmp_path.iterdir()} - {"manifest.json"}
    emit.generate(robot, tmp_path, flat=True, code="straight")
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert set(man["files"]) == {p.name for p in tmp_path.iterdir()} - {"manifest.json"}
    assert not any("_tree" in f or "_loops" in f for f in man["files"])


# -- the C names ------------------------------------------------------------------------------------
def _compiles_and_loads(folder: Path, loops: bool):
    """The folder's C under -Wall -Werror, then Model.load."""
    import subprocess

    srcs = sorted(str(p) for p in folder.glob("*.c")) + ([str(ROOT / "runtime" / "tree.c")] if loops else [])
    res = subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", "-Wno-unused-parameter", "-fPIC", "-shared", "-I",
                          str(ROOT / "runtime"), "-I", str(folder), *srcs, "-o", str(folder.parent / "check.so")],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-3000:]
    return Model.load(folder, opt="-O0")


ADVERSARIAL = ["a", "a_work", "a_n_in", "int", "Foo", "foo", "brás", "ärm"]


@pytest.mark.parametrize("robot,kernels", [("drm", "straight"),
                                           pytest.param("tree", "loops", marks=pytest.mark.slow),
                                           pytest.param("drm_tree", "loops", marks=pytest.mark.slow),
                                           pytest.param("kernel", "loops", marks=pytest.mark.slow)])
def test_adversarial_names_give_c_that_compiles(robot, kernels, tmp_path, monkeypatch):
    """Links whose points' kernels would define one another's CasADi symbols (a and a_work), C
    keywords, names differing only in case, non-ASCII names, points p and p_work, and robot names
    that would shadow a runtime header or meet its symbols: the C compiles warning-free and loads,
    each point's Jacobian its own."""
    from support.urdf_xml import joint, link, urdf

    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    parts = [link("base")] + [link(n) for n in ADVERSARIAL]
    parts += [joint(f"j{i}", "base" if i == 0 else ADVERSARIAL[i - 1], n, xyz="0.1 0 0", axis="0 1 0" if i % 2 else "0 0 1")
              for i, n in enumerate(ADVERSARIAL)]
    (tmp_path / "r.urdf").write_text(urdf(*parts, name=robot), encoding="utf-8")
    res = _codegen("--urdf", tmp_path / "r.urdf", "--out", tmp_path / "out", "--kernels", kernels,
                   "--point", "p=a", "--point", "p_work=a:0.2,0,0")
    assert res.returncode == 0, res.stderr
    m = _compiles_and_loads(tmp_path / "out", kernels == "loops")
    assert m.name == f"robot_{robot}"
    q = np.linspace(-0.5, 0.5, m.nv)
    J = {p: m.jacobian(q, p) for p in m.points}
    assert len(J) == len(ADVERSARIAL) + 2
    assert not np.allclose(J["p"], J["p_work"]) and not np.allclose(J["a"], J["a_work"])
    assert np.allclose(m.jacobians(q), np.stack([J[p] for p in m.points]), rtol=0, atol=1e-14)


def test_reserved_and_clashing_names_are_refused():
    """The reserved model names; the points' name scheme is injective and keeps the built-in names."""
    from codegen.urdf_read import reserved_model_name

    for name in ("drm", "Tree", "drm_tree", "kernel", "casadi_x", "status"):
        assert reserved_model_name(name), name
    for name in ("manipulator", "humanoid_r_ext", "robot_drm", "int"):
        assert reserved_model_name(name) is None, name
    parts_names = [emit.name_part(n) for n in ADVERSARIAL + ["a_sparsity_out", "p", "p_work", "p_work_x" + "0" * 8]]
    assert len(set(parts_names)) == len(parts_names)
    assert emit.name_part("knee_r") == "knee_r" and emit.name_part("a_work").startswith("a_work_x")


def test_reserved_name_and_non_finite_constants_are_one_line(tmp_path):
    from support.urdf_xml import mimic_parts, urdf

    f = tmp_path / "d.urdf"
    f.write_text(urdf(*mimic_parts('<mimic joint="j1" multiplier="1e300"/>'), name="m").replace('<mimic joint="j1" multiplier="1e300"/>',
                          '<mimic joint="j1" multiplier="1e300"/><dynamics damping="0.5"/>'))
    res = _codegen("--urdf", f, "--out", tmp_path / "out")
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1, res.stderr
    assert "joint j1" in res.stderr and "damping" in res.stderr and "not finite" in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()
    res = _codegen("--urdf", f, "--name", "drm", "--out", tmp_path / "out")
    assert res.returncode == 2 and "reserved" in res.stderr and len(res.stderr.splitlines()) == 1, res.stderr
