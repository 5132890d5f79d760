"""bindings/core/folder.py: Model.load on a folder written by python -m codegen --urdf: compiled once into a
private cache, evaluated by the built-in extension's runtime, the same API as a built-in model."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from codegen import emit
from codegen.urdf_read import read_urdf

from support.urdf_xml import chain, joint, link, mimic_parts, urdf

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture()
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    f = tmp_path / "arm.urdf"
    f.write_text(urdf(*mimic_parts(), name="arm"))
    out = tmp_path / "arm"
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(f), "--out", str(out)], cwd=ROOT,
                   check=True, capture_output=True)
    return f, out


def test_load_evaluates_like_the_description(folder):
    from bindings import Model

    f, out = folder
    m = Model.load(out, opt="-O0")
    assert (m.name, m.nv, m.points, m.joint_names) == ("arm", 1, ["a", "b"], ["j1"])
    ks = {k.kind: k.function for k in emit.build_kernels(read_urdf(f)) if k.point < 0}
    q, qd = np.array([0.4]), np.array([-1.3])
    assert m.mass_matrix(q) == pytest.approx(np.asarray(ks["mass_matrix"](q)), rel=1e-14)
    assert m.bias(q, qd) == pytest.approx(np.asarray(ks["bias"](q, qd)).ravel(), rel=1e-14)
    assert m.point_positions(q).T == pytest.approx(np.asarray(ks["point_positions"](q)), abs=1e-15)
    assert m.jacobian(q, "b").shape == (6, 1) and m.link_poses(q).shape == (1, 4, 4)
    # two Models of one folder share the cached library
    assert Model.load(out, opt="-O0").mass_matrix(q) == pytest.approx(m.mass_matrix(q), rel=0)


def test_load_errors(folder, tmp_path):
    from bindings import Model
    from bindings.core.folder import LoadError

    _, out = folder
    with pytest.raises(LoadError, match="not a folder"):
        Model.load(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(LoadError, match="no manifest.json"):
        Model.load(tmp_path / "empty")
    for bad in (None, 3, b"arm", ["arm"]):
        with pytest.raises(LoadError, match="folder"):
            Model.load(bad)
    for opt in ("-O9", "-O2 -fplugin=x", "", None):
        with pytest.raises(LoadError, match="opt"):
            Model.load(out, opt=opt)
    man = json.loads((out / "manifest.json").read_text())
    man["description_sha256"] = "0" * 64
    (out / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(LoadError, match="stale"):
        Model.load(out, opt="-O0")
    (out / "arm_model.c").write_text("this is not C\n")
    with pytest.raises(LoadError, match="arm_model.c: edited"):
        Model.load(out, opt="-O0")
    _rehash(out, "arm_model.c")
    with pytest.raises(LoadError, match="compiling failed: .*arm_model.c:1:.* error: "):
        Model.load(out, opt="-O0")


def _rehash(out: Path, name: str) -> None:
    """Make manifest.json vouch for ``name`` as it is now: a folder edited along with its manifest."""
    import hashlib

    man = json.loads((out / "manifest.json").read_text())
    man["files"][name] = hashlib.sha256((out / name).read_bytes()).hexdigest()
    (out / "manifest.json").write_text(json.dumps(man))


def test_an_edited_file_is_refused_by_name_before_anything_compiles(folder, tmp_path):
    """A constructor added to the C never runs: the file's hash is checked before the compiler is
    called; an unlisted file in the compile set, a missing one, and a manifest without hashes are
    refused too."""
    from bindings import Model
    from bindings.core.folder import LoadError

    _, out = folder
    marker = tmp_path / "ran"
    with open(out / "arm_model.c", "a") as fh:
        fh.write(f'\n#include <stdio.h>\n__attribute__((constructor)) static void run(void) {{ fclose(fopen("{marker}", "w")); }}\n')
    with pytest.raises(LoadError, match=r"arm_model.c: edited since codegen wrote it"):
        Model.load(out, opt="-O0")
    assert not marker.exists() and not list((tmp_path / "cache").glob("*.so"))
    man = json.loads((out / "manifest.json").read_text())
    del man["files"]["arm_model.c"]
    (out / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(LoadError, match=r"arm_model.c: not listed in"):
        Model.load(out, opt="-O0")
    del man["files"]
    (out / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(LoadError, match="lists no files with their hashes"):
        Model.load(out, opt="-O0")
    assert not marker.exists()


def test_a_compile_error_shows_no_file_outside_the_folder(folder, tmp_path):
    """Of an error in a file outside the folder (an #include of it) the message names the file, not
    its contents; it is one line."""
    from bindings import Model
    from bindings.core.folder import LoadError

    _, out = folder
    secret = tmp_path / "secret.txt"
    secret.write_text("hunter2 is the password\n")
    src = (out / "arm_model.c").read_text()
    (out / "arm_model.c").write_text(f'#include "{secret}"\n' + src)
    _rehash(out, "arm_model.c")
    with pytest.raises(LoadError) as exc:
        Model.load(out, opt="-O0")
    msg = str(exc.value)
    assert "hunter2" not in msg and "password" not in msg and "\n" not in msg, msg
    assert "compiling failed" in msg and "secret.txt:1" in msg and "outside the model folder" in msg, msg


@pytest.mark.parametrize("damage", ["empty", "garbage"])
def test_a_corrupt_cached_library_is_built_again(folder, tmp_path, damage):
    """(an interrupted write of an older version, a full disk): the library is compiled (not opened:
    a library this process has open would be the one dlopen returns), damaged, then loaded"""
    from bindings import Model
    from bindings.core.folder import library

    _, out = folder
    so, _, compiled = library(out, "-O0")
    assert compiled
    so.write_bytes(b"" if damage == "empty" else b"\x7fELF not really a library\n")
    f, _ = folder
    ref = {k.kind: k.function for k in emit.build_kernels(read_urdf(f)) if k.point < 0}["mass_matrix"]
    q = np.array([0.4])
    assert Model.load(out, opt="-O0").mass_matrix(q) == pytest.approx(np.asarray(ref(q)), rel=1e-14)
    assert so.stat().st_size > 1000


FAKE_CC = """#!/bin/sh
# a compiler that never finishes: its --version answers; a compile starts a child and waits on it
if [ "$1" = "--version" ]; then echo "fake cc 1.0"; exit 0; fi
sleep 600 &
echo $! > "{pidfile}"
wait
"""


@pytest.mark.slow
def test_an_interrupted_compile_leaves_no_compiler_and_no_library(folder, tmp_path):
    """Ctrl-C during Model.load's compile: the compiler's whole process group is killed (no orphan
    child), nothing is left in the cache, and the next load compiles."""
    import os
    import signal
    import time

    _, out = folder
    pidfile = tmp_path / "child.pid"
    cc = tmp_path / "fakecc"
    cc.write_text(FAKE_CC.format(pidfile=pidfile))
    cc.chmod(0o755)
    env = dict(os.environ, CC=str(cc), DRM_KERNELS_CACHE=str(tmp_path / "cache2"))
    code = f"from bindings import Model\nModel.load({str(out)!r}, opt='-O0')\n"
    p = subprocess.Popen([sys.executable, "-c", code], env=env, cwd=ROOT, stderr=subprocess.PIPE, text=True)

    def until(cond, what):
        end = time.monotonic() + 120
        while not cond():
            assert time.monotonic() < end, f"timed out waiting for {what}"
            time.sleep(0.05)
    until(lambda: pidfile.is_file() and pidfile.read_text().strip(), "the compiler's child")
    child = int(pidfile.read_text())
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode != 0 and "KeyboardInterrupt" in err, err

    def gone():
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            return True
        # a zombie awaiting its reaper is gone too
        stat = Path(f"/proc/{child}/stat")
        return stat.is_file() and stat.read_text().rsplit(")", 1)[1].split()[0] == "Z"
    try:
        until(gone, "the compiler's child to end")
    finally:
        try:
            os.kill(child, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not [f for f in (tmp_path / "cache2").iterdir()], "the cache is not empty"
    env.pop("CC")
    res = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_loaded_model_runs_the_measures(tmp_path, monkeypatch):
    """drm_reconfiguration_map (C) on an external table gives what the Python measures give."""
    from bindings import Model, drm

    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    f = tmp_path / "three.urdf"
    parts = chain() + [link("c"), joint("j3", "b", "c")]
    f.write_text(urdf(*parts, name="three").replace('axis xyz="0 0 1"', 'axis xyz="0 1 0"'))
    out = tmp_path / "three"
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(f), "--point", "tip=c:0.3,0,0", "--out", str(out)],
                   cwd=ROOT, check=True, capture_output=True)
    m = Model.load(out, opt="-O0")
    Q = np.array([[0.3, 0.5, -0.4], [-0.2, 1.1, 0.7]])
    r = m.reconfiguration_map(Q, "b", "tip", "xz", "x")
    assert np.all(r["drmm"] > 0)  # a real value, not 0 = 0
    for q, got in zip(Q, r["drmm"]):
        e = drm(m.mass_matrix(q), m.jacobian(q, "b", "xz"), m.jacobian(q, "tip", "x"))
        assert got == pytest.approx(e.measure, rel=1e-12)


# a kinematics-only URDF: no <inertial> anywhere (a description made for planning, not dynamics)
KINEMATIC = """<robot name="k"><link name="base"/><link name="a"/><link name="b"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0"/>
<axis xyz="0 1 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.slow
def test_a_kinematics_only_urdf_loads(tmp_path, monkeypatch):
    """Its kinematics, Jacobians (against finite differences of the positions), J'q' and the RME
    work; M, h, g, the combined dynamics, the COM, the map and the DMM/DRMM gradients raise one
    InertiaError naming the coordinates and the bodies and the armature way on; with an armature
    M = armature I and h = g = 0."""
    from bindings import InertiaError, Model, rme

    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    (tmp_path / "k.urdf").write_text(KINEMATIC)
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(tmp_path / "k.urdf"), "--out",
                          str(tmp_path / "k")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0 and "M is singular" in res.stderr, res.stderr
    m = Model.load(tmp_path / "k", opt="-O0")
    q, qd = np.array([0.2, -0.4]), np.array([0.7, 0.3])
    J = m.jacobian(q, "b")
    eps = 1e-6
    fd = np.column_stack([(m.forward_kinematics(q + eps * e)["b"] - m.forward_kinematics(q - eps * e)["b"]) / (2 * eps)
                          for e in np.eye(2)])
    assert np.max(np.abs(J[:3] - fd)) < 1e-9
    Jd = np.column_stack([(m.jacobian(q + eps * e, "b") - m.jacobian(q - eps * e, "b")) / (2 * eps) for e in np.eye(2)])
    assert np.max(np.abs(m.jacobian_dot_qdot(q, qd, "b") - np.einsum("rnk,k,n->r", Jd.reshape(6, 2, 2), qd, qd))) < 1e-8
    assert rme(m.jacobian(q, "b", "xyz"), m.jacobian(q, "a", "xy")).rank == 1
    assert m.measure_gradient(q, "b", "a", "xyz", "xy", kind="rmm", method="central").measure > 0
    refused = {"mass_matrix": lambda: m.mass_matrix(q), "bias": lambda: m.bias(q, qd), "gravity": lambda: m.gravity(q),
               "dynamics": lambda: m.dynamics(q, qd), "com": lambda: m.com(q),
               "map": lambda: m.reconfiguration_map(q[None], "b", "a", "xy", "xy"),
               "gradient": lambda: m.measure_gradient(q, "b", "a", "xy", "xy"),
               "climb": lambda: m.climb(q, "b", "a", rows_j="xy", rows_n="xy")}
    for what, call in refused.items():
        with pytest.raises(InertiaError) as exc:
            call()
        msg = str(exc.value)
        if what == "com":
            assert "no body has mass" in msg, msg
        else:
            assert "coordinates j1, j2" in msg and "bodies without inertia: a, b" in msg and "armature" in msg, msg
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(tmp_path / "k.urdf"), "--armature", "0.01",
                          "--out", str(tmp_path / "ka")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0 and "singular" not in res.stderr, res.stderr
    ma = Model.load(tmp_path / "ka", opt="-O0")
    assert np.array_equal(ma.mass_matrix(q), 0.01 * np.eye(2))
    assert not np.any(ma.bias(q, qd)) and not np.any(ma.gravity(q))
    with pytest.raises(InertiaError, match="no body has mass"):
        ma.com(q)
