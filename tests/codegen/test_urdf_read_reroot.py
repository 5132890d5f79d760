"""codegen/urdf_read.py's re-rooting (``read_urdf(..., root=LINK)``, ``python -m codegen --urdf FILE --root LINK``;
docs/urdf.md, "Re-rooting") against three oracles:

(a) the kernels against Pinocchio on the model's exported URDF (the re-rooted tree, fused);
(b) every pair of links has the same relative pose in the original URDF (Pinocchio on the original
    file) and in the re-rooted model at the q that ``notes.urdf.root.q_map`` maps to;
(c) the moving mass is the file's total mass minus what is welded to the new root (counted here
    from the XML alone).

Most cases evaluate the kernels as CasADi Functions (no C compiled: Talos reduced on its sole takes
~5 s that way, minutes to compile); one case goes through the CLI, the C and ``Model.load`` at -O1.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from codegen import emit
from codegen.urdf import write_urdf
from codegen.urdf_read import UrdfError, read_urdf

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the oracle")

from oracles.reroot import compare_exported, relative_pose_errors  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9  # the corpus' bound on the kernels
POSE_TOL = 1e-12


class KernelModel:
    """A model's kernels evaluated as CasADi Functions, with the methods of bindings.Model the
    oracles call, its manifest, and its exported URDF written into ``folder``."""

    def __init__(self, robot, folder: Path):
        ks = emit.build_kernels(robot)
        self.manifest = json.loads(json.dumps(emit.manifest(robot, ks)))  # as read back from the file
        self.f = {(k.kind, k.point): k.function for k in ks}
        self.nv = robot.nv
        self.points = [p.name for p in robot.points]
        self.joint_names = [j.name for j in robot.coordinates]
        self.total_mass = robot.total_mass
        (Path(folder) / "exported").mkdir(exist_ok=True)
        self.urdf = write_urdf(robot, Path(folder) / "exported" / f"{robot.name}.urdf")

    def _call(self, kind, *args, point=-1):
        return np.asarray(self.f[(kind, point)](*args))

    def mass_matrix(self, q):
        return self._call("mass_matrix", q)

    def bias(self, q, qd):
        return self._call("bias", q, qd).ravel()

    def gravity(self, q):
        return self._call("gravity", q).ravel()

    def point_positions(self, q):
        return self._call("point_positions", q).T

    def jacobians(self, q):
        return self._call("jacobians", q).reshape(len(self.points), 6, self.nv)

    def jacobian(self, q, i):
        return self._call("jacobian", q, point=i)

    def jacobian_dot_qdot(self, q, qd, i):
        return self._call("jacobian_dot_qdot", q, qd, point=i).ravel()

    def com(self, q):
        return self._call("com", q).ravel()


def welded_mass(urdf: Path, link: str) -> tuple[float, float]:
    """(total mass of the file, mass of the links joined to ``link`` by fixed joints), from the XML
    alone: the fixed joints taken as undirected edges."""
    root = ET.parse(urdf).getroot()
    mass = {}
    for lk in root.iter("link"):
        m = lk.find("inertial/mass")
        mass[lk.get("name")] = 0.0 if m is None else float(m.get("value"))
    nbr: dict[str, set] = {}
    for j in root.iter("joint"):
        if j.get("type") == "fixed":
            a, b = j.find("parent").get("link"), j.find("child").get("link")
            nbr.setdefault(a, set()).add(b)
            nbr.setdefault(b, set()).add(a)
    seen, todo = {link}, [link]
    while todo:
        for n in nbr.get(todo.pop(), ()):
            if n not in seen:
                seen.add(n)
                todo.append(n)
    return sum(mass.values()), sum(mass[n] for n in seen)


def check(urdf: Path, root: str, folder: Path, mimic: str = "coupled", seed: int = 3, armature: float = 0.0) -> dict:
    """The three oracles on ``urdf`` re-rooted at ``root``; returns the largest errors."""
    robot = read_urdf(urdf, root=root, mimic=mimic, armature=armature)
    model = KernelModel(robot, folder)
    rng = np.random.default_rng(seed)
    err = compare_exported(model, model.urdf, mimic == "coupled", rng)
    for key, e in err.items():
        assert e <= TOL, f"{urdf.name} at {root}: {key} differs from Pinocchio on the exported URDF by {e:.3g}"
    pose = relative_pose_errors(model.manifest, urdf, model.urdf, mimic == "coupled", rng)
    assert pose <= POSE_TOL, f"{urdf.name} at {root}: relative poses differ by {pose:.3g}"
    total, welded = welded_mass(urdf, root)
    assert model.total_mass == pytest.approx(total - welded, rel=1e-12, abs=1e-12)
    exported = pin.buildModelFromUrdf(str(model.urdf))
    assert pin.computeTotalMass(exported) == pytest.approx(total - welded, rel=1e-12, abs=1e-12)
    return {**err, "pose": pose}


# -- small hand-written trees: every joint kind on the path ---------------------------------------
INERTIAL = ('<inertial><origin xyz="{c}" rpy="{r}"/><mass value="{m}"/><inertia ixx="0.03" ixy="0.004" '
            'ixz="-0.002" iyy="0.05" iyz="0.001" izz="0.04"/></inertial>')


def link(name, m=1.0, c="0.1 -0.05 0.2", r="0.3 -0.2 0.1"):
    return f'<link name="{name}">{INERTIAL.format(m=m, c=c, r=r)}</link>'


def joint(name, parent, child, type="revolute", xyz="0.1 0.2 0.5", rpy="0.4 -0.3 0.7", axis="0.2 0.3 1",
          extra='<limit lower="-1.5" upper="0.5" effort="1" velocity="1"/><dynamics damping="0.25"/>'):
    return (f'<joint name="{name}" type="{type}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{extra}</joint>')


def write(tmp_path, *parts, name="tree") -> Path:
    f = tmp_path / f"{name}.urdf"
    f.write_text('<?xml version="1.0"?>\n<robot name="%s">\n%s\n</robot>\n' % (name, "\n".join(parts)))
    return f


def tree_parts():
    """base -j1-> a -weld(fixed)-> f -slide(prismatic)-> b -spin(continuous)-> tip, with branches
    off the path (c on a, d on f, e on b) and a mimic joint on the path (slide follows j1)."""
    return [
        link("base", m=2.0), link("a"), link("f", m=0.5), link("b", m=0.7), link("tip", m=0.3),
        link("c", m=0.4), link("d", m=0.2), link("e", m=0.6),
        joint("j1", "base", "a"),
        joint("weld", "a", "f", type="fixed", xyz="0.3 0 0.1", rpy="0 0.5 -0.2"),
        joint("slide", "f", "b", type="prismatic", axis="1 0 0.5",
              extra='<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/><dynamics damping="0.5"/>'
                    '<mimic joint="j1" multiplier="-1.5" offset="0.2"/>'),
        joint("spin", "b", "tip", type="continuous", axis="0 1 0", extra=""),
        joint("k_on_a", "a", "c"),
        joint("k_on_f", "f", "d", axis="1 0 0"),
        joint("k_on_b", "b", "e", type="prismatic", axis="0 0 1"),
    ]


@pytest.mark.parametrize("mimic", ["coupled", "independent"])
@pytest.mark.parametrize("root", ["tip", "b", "f", "a", "c", "e"])
def test_hand_written_tree(tmp_path, root, mimic):
    check(write(tmp_path, *tree_parts()), root, tmp_path, mimic)


def test_reversed_joints_keep_sign_limits_and_damping(tmp_path):
    f = write(tmp_path, *tree_parts())
    orig = read_urdf(f, mimic="independent")
    rr = read_urdf(f, root="tip", mimic="independent")
    note = rr.notes["urdf"]["root"]
    assert note["link"] == "tip" and note["urdf_root"] == "base"
    assert note["reversed_joints"] == ["spin", "slide", "weld", "j1"]
    assert rr.notes["urdf"]["root_link"] == "tip"
    by = {j.name: j for j in orig.joints}
    urdf_parent = {"spin": "b", "slide": "f", "j1": "base"}  # of the reversed movable joints
    for j in rr.joints:
        o = by[j.name]
        assert (j.lower, j.upper, j.damping) == (o.lower, o.upper, o.damping)
        if j.name in note["reversed_joints"]:
            assert j.axis == pytest.approx(tuple(-np.asarray(o.axis)), abs=1e-15)
            assert j.child == urdf_parent.pop(j.name)
    assert not urdf_parent
    assert by["slide"].lower == -0.5 and by["slide"].damping == 0.5
    # q = q_urdf permuted: every sign +1, every original coordinate once
    orig_names = [j.name for j in orig.coordinates]
    assert sorted(m["index"] for m in note["q_map"]) == list(range(orig.nv))
    assert all(m["sign"] == 1 and orig_names[m["index"]] == m["joint"] for m in note["q_map"])
    # the mimic coupling is kept as written (the coordinate keeps its value)
    cp = read_urdf(f, root="tip")
    assert [(m.joint, m.source, m.multiplier, m.offset) for m in cp.mimic] == [("slide", "j1", -1.5, 0.2)]


def test_joint_order_is_pinocchio_rule_on_the_rerooted_tree(tmp_path):
    f = write(tmp_path, *tree_parts())
    r = read_urdf(f, root="b", mimic="independent")
    # from b: its joints by name: k_on_b (to e), slide (reversed, to f), spin (to tip); below the
    # body f (f and a, fused by the reversed weld): j1 (reversed, from a), k_on_a, k_on_f (from f).
    # (The walk of the unfused tree would visit k_on_f before weld's subtree j1, k_on_a.)
    assert [j.name for j in r.joints] == ["k_on_b", "slide", "j1", "k_on_a", "k_on_f", "spin"]
    # and it is the order Pinocchio gives on the exported file
    write_urdf(r, tmp_path / "rerooted.urdf")
    pm = pin.buildModelFromUrdf(str(tmp_path / "rerooted.urdf"))
    assert list(pm.names)[1:] == [j.name for j in r.joints]


def test_old_root_mass_counts_new_root_mass_does_not(tmp_path):
    f = write(tmp_path, *tree_parts())
    orig = read_urdf(f, mimic="independent")
    assert orig.total_mass == pytest.approx(sum([1.0, 0.5, 0.7, 0.3, 0.4, 0.2, 0.6]))  # not base's 2.0
    r = read_urdf(f, root="f", mimic="independent")  # f is welded to a: both are the world now
    assert r.total_mass == pytest.approx(orig.total_mass + 2.0 - 1.0 - 0.5)
    assert set(r.notes["urdf"]["world_frames"]) == {"f", "a"}


def test_unknown_root_link(tmp_path):
    f = write(tmp_path, *tree_parts())
    with pytest.raises(UrdfError, match=r"root: link 'nowhere' is not a link of the file"):
        read_urdf(f, root="nowhere")
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(f), "--root", "nowhere",
                          "--out", str(tmp_path / "out")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert "'nowhere'" in res.stderr and "root" in res.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_root_at_the_urdf_root_is_a_no_op(tmp_path):
    f = write(tmp_path, *tree_parts())
    a, b = tmp_path / "a", tmp_path / "b"
    for out, extra in ((a, []), (b, ["--root", "base"])):
        res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(f), *extra, "--out", str(out)],
                             cwd=ROOT, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n


def test_point_on_a_link_welded_to_the_new_root(tmp_path):
    f = write(tmp_path, *tree_parts())
    with pytest.raises(UrdfError, match="fixed to the world"):
        read_urdf(f, root="f", points=[("p", "a", (0, 0, 0))])


def test_the_oracles_see_a_wrong_frame(tmp_path):
    """The relative-pose oracle fails when a link's stated frame is off by a small rotation."""
    f = write(tmp_path, *tree_parts())
    model = KernelModel(read_urdf(f, root="tip", mimic="independent"), tmp_path)
    rng = np.random.default_rng(0)
    assert relative_pose_errors(model.manifest, f, model.urdf, False, rng) <= POSE_TOL
    R = np.asarray(model.manifest["notes"]["urdf"]["root"]["link_frames"]["a"]["R"])
    c, s = np.cos(1e-6), np.sin(1e-6)
    model.manifest["notes"]["urdf"]["root"]["link_frames"]["a"]["R"] = (R @ [[c, -s, 0], [s, c, 0], [0, 0, 1]]).tolist()
    assert relative_pose_errors(model.manifest, f, model.urdf, False, rng) > 1e-7


# -- example-robot-data --------------------------------------------------------------------------
CASES = {
    # robot file, new root, mimic mode
    "ur5_at_tool0": ("ur_description/urdf/ur5_robot.urdf", "tool0", "coupled"),
    "double_pendulum_at_link2": ("double_pendulum_description/urdf/double_pendulum.urdf", "link2", "coupled"),
    "double_pendulum_continuous_at_link2": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf",
                                            "link2", "coupled"),
    "solo12_at_foot": ("solo_description/robots/solo12.urdf", "FL_FOOT", "coupled"),
    "talos_left_arm_at_fingertip": ("talos_data/robots/talos_left_arm.urdf", "gripper_left_fingertip_1_link",
                                    "coupled"),
    # the path crosses the mimic finger and then its source: Pinocchio's mimic=True refuses the
    # exported file (a mimic joint ahead of its source), the oracle projects the tree instead
    "panda_at_rightfinger_coupled": ("panda_description/urdf/panda.urdf", "panda_rightfinger", "coupled"),
    "panda_at_rightfinger_independent": ("panda_description/urdf/panda.urdf", "panda_rightfinger", "independent"),
    "panda_at_leftfinger_coupled": ("panda_description/urdf/panda.urdf", "panda_leftfinger", "coupled"),
    "talos_reduced_at_left_sole": ("talos_data/robots/talos_reduced.urdf", "left_sole_link", "coupled"),
    "icub_reduced_at_l_sole": ("icub_description/robots/icub_reduced.urdf", "l_sole", "coupled"),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_example_robot_data(case, robots, tmp_path):
    rel, root, mimic = CASES[case]
    check(robots / rel, root, tmp_path, mimic)


def test_talos_on_its_sole_needs_no_floating_base(robots):
    r = read_urdf(robots / CASES["talos_reduced_at_left_sole"][0], root="left_sole_link")
    orig = read_urdf(robots / CASES["talos_reduced_at_left_sole"][0])
    assert r.nv == orig.nv == 32
    assert r.joints[0].name == "leg_left_6_joint" and r.joints[0].parent is None
    # the pelvis (base_link, the URDF's root) now moves, below the reversed hip joint, and its
    # mass counts; the sole and the foot it is welded to are the world
    hip = r.joints[r.joint_of("base_link")]
    assert hip.name == "leg_left_1_joint" and hip.parent == "leg_left_1_link"
    assert "base_link" in [p.name for p in r.points]
    assert {"left_sole_link", "leg_left_6_link"} <= set(r.notes["urdf"]["world_frames"])


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DRM_KERNELS_CACHE", str(tmp_path / "drm-cache"))


@pytest.mark.slow
def test_cli_and_compiled_kernels(robots, tmp_path, private_cache):
    """``python -m codegen --urdf UR5 --root tool0``, the C compiled at -O1 and loaded: oracles (a)
    and (b) on the compiled kernels, and the manifest states the mapping of q."""
    from bindings import Model

    urdf = robots / CASES["ur5_at_tool0"][0]
    out = tmp_path / "ur5"
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", str(urdf), "--root", "tool0", "--out", str(out)],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    model = Model.load(out, opt="-O1")
    rr = model.manifest["notes"]["urdf"]["root"]
    assert rr["reversed_joints"][:2] == ["wrist_3_link-tool0_fixed_joint", "wrist_3_joint"]
    assert [m["index"] for m in rr["q_map"]] == [5, 4, 3, 2, 1, 0]
    rng = np.random.default_rng(11)
    exported = out / f"{model.name}.urdf"
    for key, e in compare_exported(model, exported, True, rng).items():
        assert e <= TOL, f"{key}: {e:.3g}"
    assert relative_pose_errors(model.manifest, urdf, exported, True, rng) <= POSE_TOL


@pytest.mark.slow
def test_corpus_rooted_row(robots, tmp_path):
    """``python -m oracles.corpus --rooted FILE=LINK``: a row of the re-rooted model, its
    pose error in the note; a bad spec is one line and exit status 2."""
    out = tmp_path / "rows.md"
    cmd = [sys.executable, "-m", "oracles.corpus", "--out", str(out), "--only", "no file matches this"]
    # run as CI runs it: from the checkout, tests/ on the path (tests/codegen/ is no package to shadow codegen)
    env = dict(os.environ, PYTHONPATH="tests")
    res = subprocess.run(cmd + ["--rooted", f"{CASES['double_pendulum_at_link2'][0]}=link2"], cwd=ROOT, env=env,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    (row,) = [ln for ln in out.read_text().splitlines() if "--root link2 |" in ln]
    cells = [c.strip() for c in row.split("|")]
    # | robot | nv | points | kernels | codegen s | C bytes | compile s | max error | note |
    assert cells[2] == "2" and cells[4] == "straight" and float(cells[8].split()[0]) <= TOL
    assert "relative link poses vs the original" in cells[9] and float(cells[9].split()[-1]) <= POSE_TOL
    assert float(cells[9].split()[-1]) > 0.0  # a pose error was computed, not left at a default
    for bad, needle in (("nope", "expected FILE=LINK"), ("nope.urdf=x", "no file 'nope.urdf'")):
        res = subprocess.run(cmd + ["--rooted", bad], cwd=ROOT, env=env, capture_output=True, text=True)
        assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert "argument --rooted" in res.stderr and needle in res.stderr


def test_armature_with_the_projected_oracle(robots, tmp_path):
    """Panda on its right finger puts the mimic finger ahead of its source, so the oracle projects
    Pinocchio's tree (mimic=False); an armature is the model's on its coordinates only, and the
    oracle must add it after the projection (found on Romeo rooted at l_sole with --armature,
    where adding it to the tree's mimic joints too made a 6.7e-7 difference)."""
    err = check(robots / "panda_description/urdf/panda.urdf", "panda_rightfinger", tmp_path, armature=1e-3)
    assert err["M"] <= TOL
