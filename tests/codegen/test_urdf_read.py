"""codegen/urdf_read.py on small hand-written URDFs: every refusal names its element and line,
the naming rule, Pinocchio's joint order, fusion of fixed joints, mimic modes and the armature.
And matrix_to_rpy against codegen.dynamics.rpy_matrix: the round trip holds to rounding for every
rotation, near gimbal lock (pitch -> +-pi/2) included, where the textbook atan2 of the third row
loses digits (Tiago's fused joint origins found that). No C is compiled here (the kernels are
evaluated as CasADi Functions; re-rooting: test_urdf_read_reroot.py)."""
from __future__ import annotations

import math
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen import emit
from codegen.dynamics import rpy_matrix
from codegen.urdf_read import UrdfError, UrdfWarning, c_identifier, matrix_to_rpy, read_urdf
from support.urdf_xml import chain, joint, link, mimic_parts, urdf

ROOT = Path(__file__).resolve().parents[2]


def kernels(robot):
    return {k.kind: k.function for k in emit.build_kernels(robot) if k.point < 0}


def test_a_chain_reads():
    r = read_urdf(text=urdf(*chain()))
    assert r.nv == 2 and [j.name for j in r.joints] == ["j1", "j2"]
    assert [p.name for p in r.points] == ["a", "b"]
    assert r.joints[0].parent is None and r.joints[1].parent == "a"
    assert r.total_mass == 2.0  # the root link is the world


# -- refusals: one test each, the message names the element and its line --------------------------
def refused(text, *needles):
    with pytest.raises(UrdfError) as ei:
        read_urdf(text=text)
    msg = str(ei.value)
    for n in needles:
        assert n in msg, msg
    return msg


def test_malformed_xml():
    refused('<robot name="r">\n<link name="a">\n</robot>\n', "<urdf>:3:", "malformed XML")


def test_missing_parent_link():
    refused(urdf(link("a"), link("b"), joint("j", "nowhere", "b")), "joint 'j'", "'nowhere'", "<urdf>:5:")


def test_cycle():
    refused(urdf(link("base"), link("a"), link("b"), joint("j0", "base", "a"), joint("j1", "a", "b"),
                 joint("j2", "b", "a")), "already the child")
    refused(urdf(link("a"), link("b"), joint("j1", "a", "b"), joint("j2", "b", "a")), "cycle", "joint 'j1'")


def test_unreachable_cycle():
    parts = [link("base"), link("a"), link("b"), link("c"), joint("j0", "base", "a"),
             joint("j1", "b", "c"), joint("j2", "c", "b")]
    refused(urdf(*parts), "cycle", "joint 'j1'", ":8:")


def test_duplicate_names():
    refused(urdf(link("a"), link("a")), "link 'a'", "duplicate", "<urdf>:4:", "line 3")
    refused(urdf(*chain(), joint("j1", "b", "a")), "joint 'j1'", "duplicate")


def test_negative_mass():
    refused(urdf(link("base"), link("a", m=-1.0), joint("j", "base", "a")), "link 'a'", "negative mass", ":4:")


def test_nan_in_origin():
    refused(urdf(link("base"), link("a"), joint("j", "base", "a", xyz="0 nan 0")), "joint 'j'", "not finite", ":5:")


def test_unknown_joint_type():
    refused(urdf(link("base"), link("a"), joint("ball", "base", "a", type="spherical")),
            "joint 'ball'", "unknown joint type 'spherical'", "<urdf>:5:")


@pytest.mark.parametrize("jtype", ["floating", "planar"])
def test_floating_and_planar_refused(jtype):
    refused(urdf(link("base"), link("a"), joint("free", "base", "a", type=jtype)), "joint 'free'", jtype, ":5:")


def test_no_links():
    refused(urdf(), "no <link>")


def test_not_a_robot():
    refused("<model/>", "not <robot>")


def test_no_movable_joint():
    refused(urdf(link("a"), link("b"), joint("j", "a", "b", type="fixed")), "no movable joint")


# -- names ---------------------------------------------------------------------------------------
def test_identifier_rule():
    assert c_identifier("shoulder-pan.joint") == "shoulder_pan_joint"
    assert c_identifier("2dof_planar") == "n_2dof_planar"
    assert c_identifier("") == "n" and c_identifier("--") == "n"
    # CasADi takes no doubled, leading or trailing underscore inside <model>_jac_<point>
    assert c_identifier("_flying_arm_2__link_") == "flying_arm_2_link"


def test_names_casadi_refused_are_generated(tmp_path):
    parts = [link("base"), link("arm__link_"), joint("j__1", "base", "arm__link_")]
    r = read_urdf(text=urdf(*parts, name="my__robot_"))
    assert (r.name, r.points[0].name, r.joints[0].name) == ("my_robot", "arm_link", "j_1")
    emit.generate(r, tmp_path, flat=True)  # CasADi would refuse a doubled underscore here
    assert (tmp_path / "my_robot_model.c").exists()


def test_names_collision_free_and_kept():
    parts = [link("base"), link("a-b"), link("a.b"), link("3rd"), joint("j-1", "base", "a-b"),
             joint("j.1", "a-b", "a.b"), joint("j 3", "a.b", "3rd")]
    r = read_urdf(text=urdf(*parts, name="2dof robot"))
    assert r.name == "n_2dof_robot"
    assert [p.name for p in r.points] == ["a_b", "a_b_2", "n_3rd"]
    assert [j.name for j in r.joints] == ["j_1", "j_1_2", "j_3"]
    names = r.notes["urdf"]["names"]
    assert names["links"]["a.b"] == "a_b_2" and names["joints"]["j.1"] == "j_1_2"
    assert r.notes["urdf"]["robot"] == "2dof robot"


def test_bad_model_name():
    for bad in ("my-robot", "my__robot", "robot_", "_robot", "2dof"):
        with pytest.raises(UrdfError, match="single underscores"):
            read_urdf(text=urdf(*chain()), name=bad)


# -- joint order: Pinocchio's, not the file's ----------------------------------------------------
def test_joint_order_is_depth_first_by_name():
    parts = [link("base"), link("x"), link("y"), link("x2"), link("y2"),
             joint("b_second", "base", "y"), joint("a_first", "base", "x"),
             joint("z_under_y", "y", "y2"), joint("c_under_x", "x", "x2")]
    r = read_urdf(text=urdf(*parts))
    assert [j.name for j in r.joints] == ["a_first", "c_under_x", "b_second", "z_under_y"]


def test_fixed_joint_subtree_ordered_by_its_name():
    # Pinocchio visits the fixed joint "a_fix" (and the movable joint below it) before "b_mov"
    parts = [link("base"), link("f"), link("g"), link("h"), joint("b_mov", "base", "g"),
             joint("a_fix", "base", "f", type="fixed"), joint("c_mov", "f", "h")]
    r = read_urdf(text=urdf(*parts))
    assert [j.name for j in r.joints] == ["c_mov", "b_mov"]


# -- fusion ----------------------------------------------------------------------------------------
def test_fixed_joint_fuses_by_parallel_axis():
    parts = [link("base"), link("a", m=1.0, i=0.0), link("tip", m=1.0, i=0.0),
             joint("j", "base", "a"), joint("weld", "a", "tip", type="fixed", xyz="1 0 0")]
    r = read_urdf(text=urdf(*parts))
    (body,) = r.links
    assert body.mass == 2.0
    assert body.com == pytest.approx((0.5, 0.0, 0.0), abs=1e-15)
    assert np.asarray(body.inertia) == pytest.approx(np.diag([0.0, 0.5, 0.5]), abs=1e-15)
    assert r.point("tip").link == "a" and r.point("tip").offset == pytest.approx((1.0, 0.0, 0.0))
    # a joint below a fused, rotated link: its frame goes through the fused transform
    parts = [link("base"), link("a"), link("f"), link("c"), joint("j", "base", "a"),
             joint("weld", "a", "f", type="fixed", xyz="0 0 1").replace('rpy="0 0 0"', 'rpy="0 0 1.5707963267948966"'),
             joint("k", "f", "c", xyz="1 0 0", axis="1 0 0")]
    r = read_urdf(text=urdf(*parts))
    k = r.joints[1]
    assert k.parent == "a" and k.xyz == pytest.approx((0.0, 1.0, 1.0), abs=1e-15)
    assert k.rpy == pytest.approx((0.0, 0.0, np.pi / 2), abs=1e-15)


def test_links_fused_to_the_root_are_world():
    parts = [link("base", m=5.0), link("plate", m=3.0), link("a"), joint("bolt", "base", "plate", type="fixed"),
             joint("j", "plate", "a")]
    r = read_urdf(text=urdf(*parts))
    assert r.total_mass == 1.0 and r.joints[0].parent is None
    assert "plate" in r.notes["urdf"]["world_frames"]


def test_axis_normalised_and_continuous_unlimited():
    parts = [link("base"), link("a"), joint("j", "base", "a", type="continuous", axis="0 0 2",
                                            extra='<limit lower="-1" upper="1" effort="1" velocity="1"/>')]
    r = read_urdf(text=urdf(*parts))
    assert r.joints[0].axis == (0.0, 0.0, 1.0) and r.joints[0].lower is None
    assert r.notes["urdf"]["joint_types"]["j"] == "continuous"


def test_user_point_in_a_fused_link():
    parts = [link("base"), link("a"), link("tip"), joint("j", "base", "a"),
             joint("weld", "a", "tip", type="fixed", xyz="1 0 0")]
    r = read_urdf(text=urdf(*parts), points=[("tcp", "tip", (0.0, 0.0, 0.25))])
    assert r.point("tcp").link == "a" and r.point("tcp").offset == pytest.approx((1.0, 0.0, 0.25))
    with pytest.raises(UrdfError, match="taken"):
        read_urdf(text=urdf(*parts), points=[("tip", "a", (0, 0, 0))])


def test_doubtful_inertia_warns_with_the_link():
    bad = '<link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
    with pytest.warns(UrdfWarning, match="body a .*triangle inequality"):
        r = read_urdf(text=urdf(link("base"), bad, joint("j", "base", "a")))
    assert r.links[0].inertia[0][0] == 1.0  # taken as written
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_urdf(text=urdf(*chain()))


# -- mimic -------------------------------------------------------------------------------------------

def test_mimic_modes():
    coupled = read_urdf(text=urdf(*mimic_parts()))
    assert coupled.nv == 1 and [j.name for j in coupled.coordinates] == ["j1"]
    free = read_urdf(text=urdf(*mimic_parts()), mimic="independent")
    assert free.nv == 2 and not free.mimic
    with pytest.raises(UrdfError, match=r"<urdf>:7: joint 'j2': a mimic joint"):
        read_urdf(text=urdf(*mimic_parts()), mimic="refuse")
    # coupled kinematics = the independent model at q2 = -2 q1 + 0.1
    kc, kf = kernels(coupled), kernels(free)
    q1 = 0.7
    Pc = np.asarray(kc["point_positions"](q1))
    Pf = np.asarray(kf["point_positions"]([q1, -2 * q1 + 0.1]))
    assert Pc == pytest.approx(Pf, abs=1e-14)
    # and M = T' M_tree T
    T = np.array([[1.0], [-2.0]])
    Mf = np.asarray(kf["mass_matrix"]([q1, -2 * q1 + 0.1]))
    assert np.asarray(kc["mass_matrix"](q1)) == pytest.approx(T.T @ Mf @ T, rel=1e-13)


def test_mimic_of_a_mimic_composes():
    parts = mimic_parts() + [link("c"), joint("j3", "b", "c", extra='<mimic joint="j2" multiplier="3" offset="0"/>')]
    r = read_urdf(text=urdf(*parts))
    (m2, m3) = sorted(r.mimic, key=lambda m: m.joint)
    assert (m3.source, m3.multiplier, m3.offset) == ("j1", -6.0, pytest.approx(0.3))


def test_mimic_of_a_missing_joint():
    refused(urdf(*mimic_parts('<mimic joint="nope"/>')), "joint 'j2'", "'nope'", "not a joint of the file")


# -- singular M and the armature ------------------------------------------------------------------------
def massless_parts():
    return [link("base"), link("a"), link("ghost", m=0.0, i=0.0), joint("j1", "base", "a"),
            joint("j2", "a", "ghost")]


def test_a_massless_coordinate_is_read_and_said():
    """A coordinate that moves no mass is read (its kinematics need none); the Robot says M is
    singular there, naming the coordinate and the body without inertia, and an armature makes it
    definite."""
    r = read_urdf(text=urdf(*massless_parts()))
    assert r.nv == 2 and r.singular_mass_matrix() == {"coordinates": ["j2"], "bodies": ["ghost"]}
    assert emit.manifest(r, emit.build_kernels(r))["singular_mass_matrix"] == r.singular_mass_matrix()
    assert read_urdf(text=urdf(*massless_parts()), armature=1e-6).singular_mass_matrix() is None


def test_armature_regularises():
    r = read_urdf(text=urdf(*massless_parts()), armature=1e-3)
    assert r.armature == 1e-3
    M = np.asarray(kernels(r)["mass_matrix"]([0.3, 0.4]))
    assert np.all(np.isfinite(M)) and M[1, 1] == pytest.approx(1e-3, rel=1e-12)
    assert np.linalg.eigvalsh(M)[0] > 0
    assert emit.manifest(r, emit.build_kernels(r))["armature"] == 1e-3


# -- the CLI -------------------------------------------------------------------------------------------
def cli(*args):
    return subprocess.run([sys.executable, "-m", "codegen", *args], cwd=ROOT, capture_output=True, text=True)


def test_cli_error_is_one_line(tmp_path):
    f = tmp_path / "bad.urdf"
    f.write_text(urdf(link("base"), link("a"), joint("ball", "base", "a", type="spherical")))
    res = cli("--urdf", str(f), "--out", str(tmp_path / "out"))
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert "joint 'ball'" in res.stderr and ":5:" in res.stderr
    assert not (tmp_path / "out").exists()


def test_cli_writes_the_folder(tmp_path):
    import json

    f = tmp_path / "arm.urdf"
    f.write_text(urdf(*mimic_parts(), name="arm-1"))
    res = cli("--urdf", str(f), "--point", "tool=b:0.1,0,0", "--out", str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr
    out = tmp_path / "out"
    names = sorted(p.name for p in out.iterdir())
    assert names == ["arm_1.c", "arm_1.h", "arm_1.urdf", "arm_1_model.c", "arm_1_model.h", "manifest.json"]
    man = json.loads((out / "manifest.json").read_text())
    assert [j["name"] for j in man["joints"]] == ["j1"]
    assert man["mimic"] == [{"joint": "j2", "source": "j1", "multiplier": -2.0, "offset": 0.1}]
    assert man["notes"]["urdf"]["robot"] == "arm-1"
    assert [p["name"] for p in man["points"]] == ["a", "b", "tool"]
    assert '<mimic joint="j1" multiplier="-2.0" offset="0.1"/>' in (out / "arm_1.urdf").read_text()
    bad = cli("--urdf", str(f), "--point", "tool=b:0.1,0", "--out", str(tmp_path / "o2"))
    assert bad.returncode == 2 and "three numbers" in bad.stderr


def test_mimic_of_a_fixed_joint():
    parts = [link("base"), link("a"), link("f"), link("b"), joint("j1", "base", "a"),
             joint("weld", "a", "f", type="fixed"), joint("j2", "f", "b", extra='<mimic joint="weld"/>')]
    refused(urdf(*parts), "joint 'j2'", "'weld', a fixed joint")


def test_a_coordinate_moving_mass_only_through_its_mimic_is_not_massless():
    # j1's own link is massless, but the mimic joint on a separate branch moves a mass with it
    parts = [link("base"), link("ghost", m=0.0, i=0.0), link("heavy"),
             joint("j1", "base", "ghost"), joint("j2", "base", "heavy", extra='<mimic joint="j1"/>')]
    assert read_urdf(text=urdf(*parts)).singular_mass_matrix() is None
    assert read_urdf(text=urdf(*parts[:-1], joint("j2", "base", "heavy"))).singular_mass_matrix()["coordinates"] == ["j1"]


# -- matrix_to_rpy: the round trip through rpy_matrix -------------------------------------------------
angle = st.floats(-math.pi, math.pi, allow_nan=False)
# pitches at and near the lock, down to a distance of 1e-15 rad
near_lock = st.builds(lambda s, e: s * (math.pi / 2 - 10.0 ** -e), st.sampled_from([-1.0, 1.0]),
                      st.floats(4.0, 15.0))


def _rotation(r, p, y):
    # built without rpy_matrix's snapping of tiny entries, so the oracle is not the code under test
    cr, sr, cp, sp, cy, sy = map(np.float64, (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                                              math.cos(y), math.sin(y)))
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return Rz @ Ry @ Rx


@settings(max_examples=400, deadline=None)
@given(angle, st.one_of(st.floats(-math.pi / 2, math.pi / 2), near_lock), angle)
def test_round_trip(r, p, y):
    R = _rotation(r, p, y)
    back = rpy_matrix(matrix_to_rpy(R))
    assert np.max(np.abs(back - R)) <= 4e-15


def test_exact_lock():
    for s in (-1.0, 1.0):
        R = _rotation(0.3, s * math.pi / 2, -1.1)
        r, p, y = matrix_to_rpy(R)
        assert abs(p - s * math.pi / 2) < 1e-15
        assert np.max(np.abs(rpy_matrix((r, p, y)) - R)) <= 4e-15
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # Ry(pi/2) exactly
    assert np.array_equal(rpy_matrix(matrix_to_rpy(R)), R)


def test_the_reserved_model_names_are_the_runtimes():
    """RUNTIME_HEADERS are runtime/'s headers, RUNTIME_TAILS every m for which a table named
    drm_tree_<m>, drm_tree_points_<m>, drm_tree_coupling_<m>, drm_model_<m>(_get) or
    drm_walker_model_<m>(_get) would be a runtime symbol; a robot of a reserved name gets robot_."""
    import codegen.urdf_read as ur

    rt = Path(__file__).resolve().parents[2] / "runtime"
    assert sorted(ur.RUNTIME_HEADERS) == sorted(p.stem for p in rt.glob("*.h"))
    ids = {i for p in rt.glob("*.h") for i in re.findall(r"\bdrm_\w+", p.read_text())}
    tails = set()
    for i in ids:
        for pre in ("drm_tree_points_", "drm_tree_coupling_", "drm_tree_", "drm_model_", "drm_walker_model_"):
            if i.startswith(pre):
                t = i[len(pre):]
                tails |= {t, t[:-4]} if t.endswith("_get") else {t}
    assert sorted(ur.RUNTIME_TAILS) == sorted(tails)
    for name in ("drm", "tree", "drm_tree", "kernel", "Walker"):
        assert read_urdf(text=urdf(link("base"), link("a"), joint("j", "base", "a"), name=name)).name == f"robot_{name}"
    with pytest.raises(UrdfError, match="reserved"):
        read_urdf(text=urdf(link("base"), link("a"), joint("j", "base", "a")), name="tree")


def test_the_reader_bounds_what_it_reads(tmp_path, monkeypatch):
    """A non-regular file (/dev/zero) is refused before any read; a file or a text larger than
    MAX_URDF_BYTES, and a name longer than MAX_NAME_CHARS, are refused naming the file (and the line)."""
    import codegen.urdf_read as ur

    with pytest.raises(UrdfError, match="/dev/zero: not a regular file"):
        read_urdf("/dev/zero")
    res = subprocess.run([sys.executable, "-m", "codegen", "--urdf", "/dev/zero", "--out", str(tmp_path / "o")],
                         cwd=Path(__file__).resolve().parents[2], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1 and "not a regular file" in res.stderr, res.stderr
    f = tmp_path / "r.urdf"
    f.write_text(urdf(*chain()))
    monkeypatch.setattr(ur, "MAX_URDF_BYTES", 100)
    with pytest.raises(UrdfError, match=r"r.urdf: \d+ bytes, more than the 100"):
        read_urdf(f)
    with pytest.raises(UrdfError, match="more than the 100"):
        read_urdf(text=urdf(*chain()))
    monkeypatch.undo()
    long = "l" * (ur.MAX_NAME_CHARS + 1)
    f.write_text(urdf(link("base"), link(long), joint("j", "base", long)))
    with pytest.raises(UrdfError, match=rf"r.urdf:\d+: a link name of {len(long)} characters, more than 256"):
        read_urdf(f)


def test_numbers_are_xml_schema_doubles(tmp_path):
    """1_0 (which Python's float() reads as 10) and '0x1p3' are refused naming the file, the line and
    the joint; the forms XML Schema writes are read (INF and NaN, then refused as not finite)."""
    from codegen.urdf_read import xsd_double

    for good, v in (("10", 10.0), ("-1.5e3", -1500.0), (".5", 0.5), ("5.", 5.0), ("+2E-1", 0.2), ("-INF", -math.inf)):
        assert xsd_double(good) == v
    assert math.isnan(xsd_double("NaN"))
    for bad in ("1_0", "1_000.5", "0x1p3", "1e", "", " 1", "１", "in_f"):
        with pytest.raises(ValueError):
            xsd_double(bad)
    f = tmp_path / "r.urdf"
    f.write_text(urdf(link("base"), link("a"), joint("j1", "base", "a", xyz="1_0 0 0")))
    with pytest.raises(UrdfError, match=r"r.urdf:\d+: joint 'j1': origin xyz='1_0 0 0' is not 3 numbers"):
        read_urdf(f)


def test_an_axis_of_huge_numbers_is_its_direction():
    r = read_urdf(text=urdf(link("base"), link("a"), joint("j1", "base", "a", axis="1e300 1e300 0")))
    assert r.joints[0].axis == pytest.approx((2 ** -0.5, 2 ** -0.5, 0.0), rel=1e-15)
