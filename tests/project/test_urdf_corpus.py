"""The URDF path end to end against Pinocchio on the ORIGINAL files of example-robot-data:
``python -m codegen --urdf FILE --out DIR``, ``Model.load(DIR)``, then M, h, g, every point's
position, J (LOCAL_WORLD_ALIGNED) and J'q', and the COM at random q, for a few small robots
(the double pendulum, its continuous variant, UR5 with fixed joints to fuse, Panda with its mimic
finger coupled and independent), each in codegen's default kernel mode and in the folded one.
Compiled at -O1 into a private cache to keep the run short."""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")

from oracles.pinocchio import compare  # noqa: E402

pytestmark = pytest.mark.slow  # the corpus robots generated, compiled and compared with Pinocchio

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9

CASES = {
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", "coupled"),
    "double_pendulum_continuous": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", "coupled"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "coupled"),
    "panda_coupled": ("panda_description/urdf/panda.urdf", "coupled"),
    "panda_independent": ("panda_description/urdf/panda.urdf", "independent"),
}


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("DRM_KERNELS_CACHE", str(tmp_path_factory.mktemp("drm-cache")))
    yield
    mp.undo()


@pytest.mark.parametrize("kernels", ["auto", "folded"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_against_pinocchio(case, kernels, robots, tmp_path):
    from bindings import Model

    rel, mimic = CASES[case]
    urdf = robots / rel
    out = tmp_path / case
    res = subprocess.run(
        [sys.executable, "-m", "codegen", "--urdf", str(urdf), "--mimic", mimic, "--kernels", kernels, "--out", str(out)],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert res.returncode == 0, res.stderr
    model = Model.load(out, opt="-O1")
    assert model.manifest.get("kernel_code", "straight") == ("straight" if kernels == "auto" else kernels)
    man = json.loads((out / "manifest.json").read_text())
    assert model.manifest == man
    errors = compare(model, urdf, mimic == "coupled", np.random.default_rng(7), trials=3)
    assert set(errors) >= {"M", "h", "g", "P", "J", "Jdqd", "com"}
    for key, err in errors.items():
        assert err <= TOL, f"{case}: {key} differs from Pinocchio by {err:.3g}"


def test_mimic_changes_the_model(robots, tmp_path):
    """Coupled and independent Panda differ by one coordinate: the second finger."""
    from codegen.urdf_read import read_urdf

    coupled = read_urdf(robots / CASES["panda_coupled"][0])
    free = read_urdf(robots / CASES["panda_coupled"][0], mimic="independent")
    assert free.nv == coupled.nv + 1
    assert [mm.joint for mm in coupled.mimic] == ["panda_finger_joint2"]


def test_load_uses_the_cache(robots, tmp_path):
    from bindings.core.folder import LoadError, library

    out = tmp_path / "dp"
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(robots / CASES["double_pendulum"][0]),
                    "--out", str(out)], cwd=ROOT, check=True, capture_output=True)
    p1, _, built1 = library(out, "-O1")
    p2, _, built2 = library(out, "-O1")
    assert p1 == p2 and not built2
    # a C file edited behind the manifest's back is refused before anything compiles
    c = out / "n_2dof_planar_model.c"
    c.write_text(c.read_text() + "\n/* changed */\n")
    with pytest.raises(LoadError, match="edited since codegen wrote it"):
        library(out, "-O1")
    # the same change with the manifest's hash of it is another library, built anew
    man = json.loads((out / "manifest.json").read_text())
    man["files"][c.name] = hashlib.sha256(c.read_bytes()).hexdigest()
    (out / "manifest.json").write_text(json.dumps(man))
    p3, _, built3 = library(out, "-O1")
    assert p3 != p1 and built3


def test_projected_oracle(robots, tmp_path):
    """The coupled Panda against Pinocchio's default reading (the mimic finger a coordinate of its
    own) through the manifest's couplings: the oracle the corpus uses where Pinocchio's mimic=True
    refuses a file. A wrong coupling in the manifest must show."""
    from bindings import Model

    out = tmp_path / "panda"
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(robots / CASES["panda_coupled"][0]),
                    "--out", str(out)], cwd=ROOT, check=True, capture_output=True)
    model = Model.load(out, opt="-O1")
    errors = compare(model, robots / CASES["panda_coupled"][0], False, np.random.default_rng(3))
    assert max(errors.values()) <= TOL, errors
    model.manifest["mimic"][0]["multiplier"] = -1.0
    errors = compare(model, robots / CASES["panda_coupled"][0], False, np.random.default_rng(3))
    assert errors["M"] > 1e-3 and errors["P"] > 1e-3


def test_corpus_check_passes_and_fails(robots, tmp_path, monkeypatch):
    """``python -m oracles.corpus --check`` (the CI's whole-corpus step) on the double
    pendulum files: status 0 while every row is within TOL; status 1 with the row named when a
    comparison is off (here a compare made to report 1.0) or when codegen crashes."""
    from oracles import corpus as C

    out = tmp_path / "t.md"
    assert C.main(["--out", str(out), "--opt=-O0", "--only", "double_pendulum", "--jobs", "2", "--check"]) == 0
    text = out.read_text()
    assert text.count("| double_pendulum_description/") == 3 and "FAILED" not in text
    # the same rows in the folded mode
    assert C.main(["--out", str(out), "--opt=-O0", "--only", "double_pendulum", "--kernels", "folded", "--check"]) == 0
    text = out.read_text()
    assert text.count("--kernels folded | ") == 3 and "| folded |" in text and "FAILED" not in text
    real = C.compare
    monkeypatch.setattr(C, "compare", lambda *a, **k: {**real(*a, **k), "J": 1.0})  # the pool forks
    assert C.main(["--out", str(out), "--opt=-O0", "--only", "double_pendulum_simple", "--check"]) == 1
    assert "| 1.0e+00 (" in out.read_text()
    # a reader crash (not a refusal) is a failure; a refusal (exit status 2) is not
    row = C._row(robots / "double_pendulum_description/urdf/double_pendulum.urdf", robots,
                 ["--mimic", "refuse", "--point", "bad name=x"], "-O0")
    assert "refused" in row and C._bad(row, C.TOL) == ""
    assert C._bad({"failed": "codegen exit status 1: Traceback"}, C.TOL)


def test_corpus_bad_options(tmp_path, capsys):
    from oracles import corpus as C

    with pytest.raises(SystemExit) as exc:
        C.main(["--out", str(tmp_path / "t.md"), "--jobs", "0"])
    assert exc.value.code == 2 and "argument --jobs" in capsys.readouterr().err


def test_fused_frames_keep_their_orientation(robots):
    """Every link fused into another body (UR5's fixed ee_link, tool0, base frames) is kept with
    its pose in the body's frame: Pinocchio's placement of that link relative to its body's link
    on the original file, at a random q, is the manifest's (xyz, R)."""
    from codegen.urdf_read import read_urdf

    urdf = robots / CASES["ur5"][0]
    robot = read_urdf(urdf)
    notes = robot.notes["urdf"]
    fused = notes["fused_frames"]
    assert len(fused) >= 2, fused
    orig = {v: k for k, v in notes["names"]["links"].items()}
    pm = pin.buildModelFromUrdf(str(urdf))
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, np.random.default_rng(5).uniform(-1, 1, pm.nq))
    for link, f in fused.items():
        body = notes["bodies"][link]
        X = pd.oMf[pm.getFrameId(orig[body], pin.BODY)].inverse() * pd.oMf[pm.getFrameId(orig[link], pin.BODY)]
        assert np.allclose(X.translation, f["xyz"], atol=1e-12), link
        assert np.allclose(X.rotation, np.asarray(f["R"]), atol=1e-12), link
