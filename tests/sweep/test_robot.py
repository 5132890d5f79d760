"""python -m bindings.sweep robot: the study for any robot (docs/robot-study.md).

1. Every bad option is refused before any work (no compile): one line naming the option, exit 2.
   These use a hand-written manifest.json, so they need neither CasADi nor example-robot-data.
2. A real run on UR5 (example-robot-data), compiled once at -O1 into a private cache: the
   summary's DME, RME and DRM of every point against numpy (A_j rebuilt with numpy.linalg.pinv
   from the model's M and J); the hand's own DRM is 0; the sample mode's best is the largest
   sampled DRMM, equals the DRMM measured again at its posture, and a run with the same seed
   repeats it.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bindings import Model
from bindings.sweep import __main__ as sweep
from bindings.sweep import humanoid, manipulator, robot, walking
from support.cli import one_line  # the one-line check of every CLI refusal

ROOT = Path(__file__).resolve().parents[2]
PROG = "python -m bindings.sweep"


def call(argv: list, capsys) -> tuple:
    try:
        rc = sweep.main(argv)
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


# -- 1. bad options ---------------------------------------------------------------------------------
TOY = {
    "model": "toy", "nv": 2,
    "joints": [{"name": "j1", "parent": None, "child": "a", "type": "revolute"},
               {"name": "j2", "parent": "a", "child": "b", "type": "revolute"}],
    "points": [{"name": "a", "link": "a", "offset": [0, 0, 0]}, {"name": "b", "link": "b", "offset": [0, 0, 0]},
               {"name": "tip", "link": "b", "offset": [0.3, 0, 0]}],
    "limits": {"j1": [-1.0, 1.0]},  # j2 unlimited
}


@pytest.fixture
def toy(tmp_path):
    d = tmp_path / "toy"
    d.mkdir()
    (d / "manifest.json").write_text(json.dumps(TOY))
    (tmp_path / "empty").mkdir()
    np.save(tmp_path / "q3.npy", np.zeros(3))
    (tmp_path / "q.json").write_text(json.dumps({"q": [0.5, 7.0]}))
    (tmp_path / "bad.json").write_text("{not json")
    return d


@pytest.fixture
def tripwire(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("the work started before the options were refused")
    monkeypatch.setattr(robot, "_study", boom)
    monkeypatch.setattr(robot.Model, "load", boom)
    for mod, name in ((manipulator, "compute"), (humanoid, "_study"), (walking, "_study")):
        monkeypatch.setattr(mod, name, boom)


T = ["robot", "--model", "{toy}"]
TH = T + ["--hand", "tip", "--link", "a"]
BAD = [
    (["robot"], ["argument --model:", "needs --model DIR", "python -m codegen --urdf"]),
    (["robot", "--model", "{tmp}/empty", "--hand", "tip", "--link", "a"], ["argument --model:", "no manifest.json"]),
    (["robot", "--model", "{tmp}/nowhere", "--hand", "tip", "--link", "a"], ["argument --model:", "not a folder"]),
    (T + ["--link", "a"], ["argument --hand:", "needs --hand POINT", "a, b, tip"]),
    (T + ["--hand", "tip"], ["argument --link:", "needs --link POINT", "a, b, tip"]),
    (T + ["--hand", "nope", "--link", "a"], ["argument --hand:", "unknown point 'nope' of toy", "a, b, tip"]),
    (T + ["--hand", "tip", "--link", "elbow"], ["argument --link:", "unknown point 'elbow'", "a, b, tip"]),
    (T + ["--hand", "tip", "--link", "tip"], ["argument --link:", "tip is also --hand"]),
    (TH + ["--samples", "0"], ["argument --samples:", "[1, 1000000]"]),
    (TH + ["--samples", "-5"], ["argument --samples:", "[1, 1000000]"]),
    (TH + ["--samples", "2.5"], ["argument --samples:", "integer"]),
    (TH + ["--seed", "-1"], ["argument --seed:", ">= 0"]),
    (TH + ["--robot-opt", "O9"], ["argument --robot-opt:", "O1"]),
    (TH + ["--posture", "0.1"], ["argument --posture:", "expected 2 values", "j1, j2", "got 1"]),
    (TH + ["--posture", "0.1,0.2,0.3"], ["argument --posture:", "expected 2 values"]),
    (TH + ["--posture", "nan,0"], ["argument --posture:", "finite", "j1"]),
    (TH + ["--posture", "0,inf"], ["argument --posture:", "finite", "j2"]),
    (TH + ["--posture", "-1.5,0"], ["argument --posture:", "j1 = -1.5 is outside its limits [-1, 1]"]),
    (TH + ["--posture", "zero"], ["argument --posture:", "comma-separated numbers", "'zero'"]),
    (TH + ["--posture", "{tmp}/q3.npy"], ["argument --posture:", "expected 2 values", "got 3"]),
    (TH + ["--posture", "{tmp}/missing.json"], ["argument --posture:", "cannot read", "missing.json"]),
    (TH + ["--posture", "{tmp}/bad.json"], ["argument --posture:", "not a posture file"]),
    (TH + ["--posture", "0,0", "--samples", "3"], ["argument --posture:", "not both"]),
    (TH + ["--rtol", "nan"], ["argument --rtol:", "[0, 1)"]),
    (TH + ["--task-rows", "q"], ["argument --task-rows:", "x y z wx wy wz"]),
    # the robot's options without the robot study: refused, not ignored
    (["manipulator", "--model", "{toy}"], ["argument --model:", "robot study, which is not named"]),
    (["--samples", "10"], ["argument --samples:", "robot study, which is not named"]),
    (["--climb"], ["argument --climb:", "robot study, which is not named"]),
    (TH + ["--climb", "--climb-steps", "0"], ["argument --climb-steps:", "[1, 100000]"]),
    # the shared --hand and --link are checked against each named study's own points
    (["manipulator", "--hand", "tip"], ["argument --hand:", "unknown point 'tip' of the manipulator", "tip4"]),
    (["robot", "manipulator"] + TH[1:], ["argument --link:", "of the manipulator"]),
]


@pytest.mark.parametrize("argv,words", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_a_bad_option_is_one_line_naming_it(argv, words, toy, tmp_path, capsys, tripwire):
    fill = {"toy": str(toy), "tmp": str(tmp_path)}
    rc, _, err = call([a.format(**fill) for a in argv] + ["--out", str(tmp_path / "out")], capsys)
    line = one_line(err)
    assert rc == 2, (rc, err)
    assert line.startswith(f"{PROG}: error: "), line
    for w in words:
        assert w.format(**fill) in line, (w, line)
    assert not (tmp_path / "out").exists()


def test_postures_that_are_accepted(toy, tmp_path):
    """a negative first value is a number, not an option; an unlimited joint takes any value; a
    JSON object with "q"; the default: the middle of the limits, 0 where there are none"""
    man = TOY
    q = robot.parse_posture("-0.5,12", man)
    assert q.tolist() == [-0.5, 12.0]
    assert robot.parse_posture(str(tmp_path / "q.json"), man).tolist() == [0.5, 7.0]
    ap = sweep.options.Parser(prog="x")
    ap.add_argument("--posture")
    assert ap.parse_args(["--posture", "-0.5,12"]).posture == "-0.5,12"
    lo, hi = robot.sampling_box(man)
    assert lo.tolist() == [-1.0, -np.pi] and hi.tolist() == [1.0, np.pi]


def test_with_no_study_named_the_robot_study_does_not_run(monkeypatch, tmp_path, capsys):
    ran = []
    for name in sweep.STUDIES:
        mod = sweep.importlib.import_module(f"bindings.sweep.{name}")
        monkeypatch.setattr(mod, "run", lambda out, args, name=name: ran.append(name) or {})
    rc, _, err = call(["--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 0, err
    assert ran == ["manipulator", "humanoid", "walking"]


# -- 2. a real robot --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ur5(tmp_path_factory):
    """UR5's folder (codegen), and its Model compiled at -O1 into a private cache (the study's
    --robot-opt O1 then reuses the library)."""
    pytest.importorskip("casadi", reason="python -m codegen needs CasADi")
    from oracles.pinocchio import robots_dir

    d = robots_dir()
    if d is None:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    mp = pytest.MonkeyPatch()
    mp.setenv("DRM_KERNELS_CACHE", str(tmp_path_factory.mktemp("drm-cache")))
    out = tmp_path_factory.mktemp("robots") / "ur5"
    subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(d / "ur_description/urdf/ur5_robot.urdf"),
                    "--out", str(out)], cwd=ROOT, check=True, capture_output=True)
    yield out, Model.load(out, opt="-O1")
    mp.undo()


def _reference(M, Jj, Jh):
    """(DME, RME, DRM) matrices by numpy alone"""
    Minv = np.linalg.inv(M)
    B = Jh @ Minv
    n = M.shape[0]
    return Jj @ Minv, Jj @ (np.eye(n) - np.linalg.pinv(Jh) @ Jh), Jj @ Minv @ (np.eye(n) - np.linalg.pinv(B) @ B)


def _check_entry(e: dict, A: np.ndarray, rtol: float = 1e-9):
    s = np.linalg.svd(A, compute_uv=False)
    scale = max(s[0], 1e-300)
    rank = int(np.sum(s > 1e-9 * scale)) if s[0] > 1e-12 else 0
    assert e["rank"] == rank, (e, s)
    assert np.allclose(e["singular_values"][:rank], s[:rank], rtol=rtol, atol=1e-12 * scale)
    assert e["measure"] == pytest.approx(float(np.prod(s[:rank])) if rank else 0.0, rel=1e-8, abs=1e-14)
    unit = {0: 0.0, 1: 2.0, 2: np.pi, 3: 4.0 / 3.0 * np.pi}[rank]
    assert e["volume"] == pytest.approx(unit * float(np.prod(s[:rank])), rel=1e-8, abs=1e-14)
    # the semi-axes are the singular values along orthonormal axes that A's range holds
    U = np.array(e["axes"]).reshape(rank, A.shape[0])
    assert np.allclose(U @ U.T, np.eye(rank), atol=1e-9)
    for k in range(rank):
        assert np.allclose(e["semi_axes"][k], s[k] * U[k], atol=1e-9 * scale)
        assert np.linalg.norm(A.T @ U[k]) == pytest.approx(s[k], rel=1e-8)
    return rank


Q_UR5 = [-0.4, -1.1, 1.3, -0.9, 1.2, 0.3]


@pytest.mark.slow
def test_a_posture_matches_numpy(ur5, tmp_path, capsys):
    folder, m = ur5
    q = ",".join(str(x) for x in Q_UR5)
    rc, out, err = call(["robot", "--model", str(folder), "--hand", "tool0", "--link", "forearm_link",
                         "--posture", q, "--robot-opt", "O1", "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 0, err
    d = tmp_path / "robot"
    assert {p.name for p in d.iterdir()} >= {"summary.json", "posture.png"}
    assert (d / "posture.png").stat().st_size > 10_000
    s = json.loads((d / "summary.json").read_text())
    assert s["mode"] == "posture" and s["posture"]["q"] == Q_UR5 and s["hand"] == "tool0"
    qa = np.array(Q_UR5)
    M, Jh = m.mass_matrix(qa), m.jacobian(qa, "tool0")[:3]
    assert set(s["points"]) == set(m.points)
    ranks = {}
    for p, e in s["points"].items():
        Jj = m.jacobian(qa, p)[:3]
        E, R, A = _reference(M, Jj, Jh)
        _check_entry(e["dme"], E)
        _check_entry(e["rme"], R)
        ranks[p] = _check_entry(e["drm"], A)
        assert e["position"] == pytest.approx(m.forward_kinematics(qa)[p].tolist(), abs=1e-12)
    # the hand's own DRM (and that of ee_link, the same point) is 0; the measured link's is not
    for p in ("tool0", "ee_link"):
        assert s["points"][p]["drm"]["rank"] == 0 and s["points"][p]["drm"]["measure"] == 0.0
        assert s["points"][p]["rme"]["rank"] == 0
    assert ranks["forearm_link"] == 2 and s["link_drm"]["rank"] == 2 and s["task_rank"] == 3
    assert "forearm_link DRM: rank 2" in out


@pytest.mark.slow
def test_the_default_posture_is_the_middle_of_the_limits(ur5, tmp_path, capsys):
    folder, m = ur5
    rc, _, err = call(["robot", "--model", str(folder), "--hand", "tool0", "--link", "wrist_1_link",
                       "--task-rows", "xz", "--robot-opt", "O1", "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 0, err
    s = json.loads((tmp_path / "robot" / "summary.json").read_text())
    lims = m.manifest["limits"]
    mid = [0.5 * (lims[j][0] + lims[j][1]) for j in m.joint_names]
    assert s["posture"]["q"] == pytest.approx(mid, abs=1e-12) and s["task_rows"] == "xz"
    assert len(s["points"]["wrist_1_link"]["drm"]["singular_values"]) == 2


@pytest.mark.slow
def test_climb_raises_the_links_drmm_with_the_hand_still(ur5, tmp_path, capsys):
    folder, m = ur5
    rc, out, err = call(["robot", "--model", str(folder), "--hand", "tool0", "--link", "wrist_1_link", "--climb", "--posture", "0.3,-1.0,1.2,-0.5,0.4,0.2",
                         "--climb-steps", "60", "--robot-opt", "O1", "--quiet", "--out", str(tmp_path)], capsys)
    assert rc == 0, err
    d = tmp_path / "robot"
    s = json.loads((d / "summary.json").read_text())
    c = s["climb"]
    assert c["status"] == "ok" and 1 <= c["steps"] <= 60
    assert c["drmm_end"] > c["drmm_start"] and c["max_drift_m"] < 1e-9 and c["hand_moved_m"] < 1e-9
    for f in ("climb.png", "climb_before.png", "climb_after.png", "climb.npz"):
        assert (d / f).is_file() and f in s["files"]
    z = np.load(d / "climb.npz")
    assert z["Q"].shape == (c["steps"] + 1, m.nv) and np.all(np.diff(z["drmm"]) >= 0)
    assert "climb: wrist_1_link DRMM" in out


@pytest.mark.slow
def test_samples_best_is_the_largest_and_reproducible(ur5, tmp_path, capsys):
    folder, m = ur5
    base = ["robot", "--model", str(folder), "--hand", "tool0", "--link", "wrist_2_link", "--samples", "400",
            "--robot-opt", "O1", "--quiet"]
    runs = []
    for seed, name in ((5, "a"), (5, "b"), (6, "c")):
        rc, _, err = call(base + ["--seed", str(seed), "--out", str(tmp_path / name)], capsys)
        assert rc == 0, err
        d = tmp_path / name / "robot"
        assert {"summary.json", "samples.png", "best.png", "samples.npz"} <= {p.name for p in d.iterdir()}
        with np.load(d / "samples.npz") as z:
            runs.append((json.loads((d / "summary.json").read_text()), {k: z[k] for k in z.files}))
    (s, z), (s2, z2), (s3, z3) = runs
    lo, hi = robot.sampling_box(m.manifest)
    assert z["Q"].shape == (400, 6) and np.all((z["Q"] >= lo) & (z["Q"] <= hi))
    best = s["best"]
    assert best["drmm"] == float(z["drmm"].max()) and np.all(best["drmm"] >= z["drmm"]) and best["drmm"] > 0
    assert best["q"] == z["Q"][best["index"]].tolist() == s["posture"]["q"]
    # the best's DRMM measured again at its posture (the Python path, and numpy) is the C loop's
    qb = np.array(best["q"])
    assert s["points"]["wrist_2_link"]["drm"]["measure"] == pytest.approx(best["drmm"], rel=1e-10)
    _, _, A = _reference(m.mass_matrix(qb), m.jacobian(qb, "wrist_2_link")[:3], m.jacobian(qb, "tool0")[:3])
    sv = np.linalg.svd(A, compute_uv=False)
    assert float(np.prod(sv[:best["rank"]])) == pytest.approx(best["drmm"], rel=1e-8)
    st = s["samples"]
    assert st["count"] == 400 and st["drmm"]["max"] == best["drmm"] and st["seconds_per_posture"] > 0
    # the same seed repeats the run, another does not
    assert np.array_equal(z["Q"], z2["Q"]) and np.array_equal(z["drmm"], z2["drmm"]) and s2["best"] == best
    assert not np.array_equal(z["Q"], z3["Q"]) and s3["best"]["q"] != best["q"]


@pytest.mark.slow
def test_skeleton_follows_the_tree(ur5):
    _, m = ur5
    q = np.array(Q_UR5)
    nodes, segs = robot.figures.skeleton(m.manifest, m.points, m.point_positions(q), m.link_poses(q))
    # one segment per joint (root -> shoulder ... -> wrist_3) and one per point off its body's origin
    assert len(segs) == m.nv + 2
    assert segs[0] == ("(root)", "body:shoulder_link")
    assert ("body:wrist_3_link", "tool0") in segs
    P = m.forward_kinematics(q)
    assert np.allclose(nodes["body:forearm_link"], P["forearm_link"])


# -- the model shipped to a chunked run's workers ---------------------------------------------------
def chain_urdf(n: int) -> str:
    """An n-link chain, its joints alternating about z and y: nv = n."""
    links = ['<link name="base"/>'] + [
        f'<link name="l{i}"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>' for i in range(n)]
    joints = [
        f'<joint name="j{i}" type="revolute"><parent link="{"base" if i == 0 else f"l{i - 1}"}"/>'
        f'<child link="l{i}"/><origin xyz="{0.0 if i == 0 else 0.2} 0 0"/><axis xyz="0 {i % 2} {1 - i % 2}"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>' for i in range(n)]
    return f'<robot name="chain">{"".join(links + joints)}</robot>'


def _generate(tmp_path, n: int, *opts) -> Path:
    pytest.importorskip("casadi", reason="python -m codegen needs CasADi")
    (tmp_path / "chain.urdf").write_text(chain_urdf(n))
    out = tmp_path / f"chain{n}"
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(tmp_path / "chain.urdf"), *opts, "--out",
                          str(out)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return out


def test_the_shipped_sources_are_every_file_of_the_manifest(tmp_path, monkeypatch):
    """A looped folder's sources (its tree and loops C) arrive with the rest, and build on a worker;
    an edited file is refused by name before it is shipped."""
    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    out = _generate(tmp_path, 3, "--kernels", "loops")
    man = json.loads((out / "manifest.json").read_text())
    src = robot.model_sources(out)
    assert set(src["files"]) == {"manifest.json"} | set(man["files"])
    assert {"chain_tree.c", "chain_loops.c"} <= set(src["files"])
    assert src["files"]["chain_tree.c"] == (out / "chain_tree.c").read_bytes()
    robot._LOADED.clear()
    m = robot.shipped_model(src, "-O0")
    q = np.array([0.1, -0.2, 0.3])
    assert np.array_equal(m.mass_matrix(q), Model.load(out, opt="-O0").mass_matrix(q))
    (out / "chain_tree.c").write_text("/* edited */\n")
    from bindings.core.folder import LoadError
    with pytest.raises(LoadError, match="chain_tree.c: edited"):
        robot.model_sources(out)


@pytest.mark.slow
@pytest.mark.parametrize("kernels", ["loops", "auto"])
def test_a_looped_model_runs_chunked_on_two_workers(tmp_path, monkeypatch, capsys, kernels):
    """A 30-link chain (nv 30: looped kernels, or auto's folded ones) sampled in 3 chunks on two Dask
    worker processes on loopback gives the serial run's samples, bit for bit."""
    pytest.importorskip("distributed")
    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "cache"))
    out = _generate(tmp_path, 30, "--kernels", kernels)
    code = json.loads((out / "manifest.json").read_text())["kernel_code"]
    assert code == ("loops" if kernels == "loops" else "folded")
    base = ["robot", "--model", str(out), "--hand", "l29", "--link", "l10", "--samples", "60", "--chunk", "20",
            "--robot-opt", "O1", "--quiet"]
    for workers, name in (("0", "serial"), ("2", "cluster")):
        rc, _, err = call(base + ["--workers", workers, "--out", str(tmp_path / name)], capsys)
        assert rc == 0, err
    with np.load(tmp_path / "serial/robot/samples.npz") as a, np.load(tmp_path / "cluster/robot/samples.npz") as b:
        assert a.files == b.files and all(np.array_equal(a[k], b[k]) for k in a.files)
