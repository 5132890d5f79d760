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
    with pytest.raises(LoadError, match="compiling failed"):
        Model.load(out, opt="-O0")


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
