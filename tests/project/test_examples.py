"""The C library as a product: ``make lib`` and ``make install PREFIX=...`` give an installed tree
from which the examples in examples/ build with plain ``cc``, with pkg-config and with CMake's
``find_package(DrmKernels)`` (C and C++), and run with no Python and no LD_LIBRARY_PATH; their
printed numbers agree with the bindings. The tree is installed over fakes of libdrm's and Linux's
files (libdrm.so, libdrm.pc, include/libdrm/drm.h, include/drm/drm.h), which must come out
untouched and unused: the library's old names were theirs."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bindings import Model

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
WARN = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]
LIB_MK = (ROOT / "mk" / "lib.mk").read_text()
VERSION = re.search(r"^LIB_VERSION := (\S+)$", LIB_MK, re.M).group(1)
SOMAJOR = re.search(r"^LIB_SOMAJOR := (\S+)$", LIB_MK, re.M).group(1)

pytestmark = [
    pytest.mark.slow,  # make lib and make install, and every example compiled and run
    pytest.mark.skipif(
        shutil.which("cc") is None or shutil.which("make") is None, reason="needs cc and make"
    ),
]

# what libdrm-dev (the graphics stack's libdrm) and Linux's UAPI headers put under a prefix, as
# Debian lays them out; the headers fail any compilation that includes them
FAKE_FILES = {
    "lib/libdrm.so.2.4.0": b"\x7fELF not really: the graphics stack's libdrm\n",
    "lib/libdrm.a": b"!<arch>\nnot really: the graphics stack's libdrm\n",
    "lib/pkgconfig/libdrm.pc": b"prefix=/usr\nName: libdrm\nDescription: Userspace interface to kernel DRM services\n"
                               b"Version: 2.4.114\nLibs: -L${prefix}/lib -ldrm\nCflags: -I${prefix}/include/libdrm\n",
    "include/libdrm/drm.h": b"#error \"libdrm's drm.h was included\"\n",
    "include/drm/drm.h": b"#error \"Linux's drm/drm.h was included\"\n",
    "include/drm/drm_mode.h": b"#error \"Linux's drm/drm_mode.h was included\"\n",
}
FAKE_LINKS = {"lib/libdrm.so.2": "libdrm.so.2.4.0", "lib/libdrm.so": "libdrm.so.2"}


def _seed_fakes(prefix: Path) -> None:
    for rel, data in FAKE_FILES.items():
        (prefix / rel).parent.mkdir(parents=True, exist_ok=True)
        (prefix / rel).write_bytes(data)
    for rel, target in FAKE_LINKS.items():
        (prefix / rel).symlink_to(target)


def _assert_fakes_untouched(prefix: Path) -> None:
    for rel, data in FAKE_FILES.items():
        assert not (prefix / rel).is_symlink() and (prefix / rel).read_bytes() == data, rel
    for rel, target in FAKE_LINKS.items():
        assert os.readlink(prefix / rel) == target, rel


def _tree(prefix: Path) -> set[str]:
    return {str(p.relative_to(prefix)) for p in prefix.rglob("*") if p.is_file() or p.is_symlink()}


def _make(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-s", "--no-print-directory", *args], cwd=ROOT, check=True, capture_output=True,
                          text=True)


def _humanoid() -> str | None:
    """The generated model with a point named head, preferring the paper's 18 coordinates."""
    found = []
    for man in sorted((ROOT / "generated").glob("*/manifest.json")):
        d = json.loads(man.read_text())
        if any(p["name"] == "head" for p in d.get("points", [])):
            found.append((d["nv"] != 18, d["model"]))
    return min(found)[1] if found else None


@pytest.fixture(scope="module")
def prefix(tmp_path_factory) -> Path:
    """One install for the module, over the fakes."""
    p = tmp_path_factory.mktemp("prefix")
    _seed_fakes(p)
    subprocess.run(["make", "-s", f"-j{os.cpu_count() or 1}", "lib"], cwd=ROOT, check=True, capture_output=True)
    _make("install", f"PREFIX={p}")
    return p


def _cc_static(prefix: Path, src: Path, exe: Path, *flags: str) -> None:
    subprocess.run(["cc", *WARN, *flags, f"-I{prefix}/include", str(src), str(prefix / "lib" / "libdrmkernels.a"),
                    "-lm", "-o", str(exe)], check=True)


def _run(exe: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("LD_LIBRARY_PATH", "PYTHONPATH")}
    return subprocess.run([str(exe)], capture_output=True, text=True, env=env, timeout=60)


def test_installed_tree(prefix):
    inc = prefix / "include" / "drmkernels"
    for h in (ROOT / "runtime").glob("*.h"):
        assert (inc / h.name).is_file() == (h.name not in ("internal.h", "walker_internal.h")), h.name
    for man in (ROOT / "generated").glob("*/manifest.json"):
        m = man.parent.name
        assert (inc / f"{m}.h").is_file() and (inc / f"{m}_model.h").is_file()
        assert (inc / f"{m}_walker.h").is_file() == (man.parent / f"{m}_walker.h").is_file()
        assert (prefix / "share" / "drmkernels" / m / "manifest.json").read_text() == man.read_text()
    lib = prefix / "lib"
    assert (lib / "libdrmkernels.a").is_file()
    assert os.readlink(lib / "libdrmkernels.so") == f"libdrmkernels.so.{VERSION}"
    assert os.readlink(lib / f"libdrmkernels.so.{SOMAJOR}") == f"libdrmkernels.so.{VERSION}"
    assert (lib / f"libdrmkernels.so.{VERSION}").is_file()
    if shutil.which("readelf"):
        dyn = subprocess.run(["readelf", "-d", str(lib / f"libdrmkernels.so.{VERSION}")], check=True,
                             capture_output=True, text=True).stdout
        assert f"Library soname: [libdrmkernels.so.{SOMAJOR}]" in dyn
    pc = (lib / "pkgconfig" / "drmkernels.pc").read_text()
    assert f"prefix={prefix}" in pc and "Cflags: -I${includedir}\n" in pc and "-ldrmkernels -lm" in pc
    cm = lib / "cmake" / "DrmKernels"
    assert (cm / "DrmKernelsConfig.cmake").is_file() and (cm / "DrmKernelsConfigVersion.cmake").is_file()


def test_install_leaves_libdrm_and_linux_headers_alone(prefix):
    """Every file the install wrote is in a drmkernels-named place; libdrm's and Linux's are
    byte-identical, and cleaning up the old names finds nothing of theirs to remove."""
    _assert_fakes_untouched(prefix)
    ours = _tree(prefix) - set(FAKE_FILES) - set(FAKE_LINKS)
    assert ours and all("drmkernels" in rel.lower() for rel in ours), sorted(ours)
    clash = re.compile(r"(^|/)(libdrm\.(a|so(\..*)?)|libdrm\.pc|drm\.pc)$")
    assert not [rel for rel in ours if clash.search(rel)]
    _make("uninstall-old-names", f"PREFIX={prefix}")
    _assert_fakes_untouched(prefix)
    assert _tree(prefix) == ours | set(FAKE_FILES) | set(FAKE_LINKS)


def test_uninstall_removes_exactly_the_install(tmp_path):
    p = tmp_path / "usr-local"
    _seed_fakes(p)
    before = _tree(p)
    _make("install", f"PREFIX={p}")
    assert len(_tree(p)) > len(before)
    _make("uninstall", f"PREFIX={p}")
    assert _tree(p) == before
    _assert_fakes_untouched(p)
    assert not (p / "include" / "drmkernels").exists() and not (p / "share" / "drmkernels").exists()


def test_old_names_are_reported_and_removed_only_where_ours(tmp_path):
    """What an install before the rename left (libdrm.so.0.1.0, drm.pc, include/drm/drm.h, ...,
    all ours) shadows the graphics stack's libdrm: install says so, uninstall-old-names removes
    those files and none of libdrm's or Linux's beside them."""
    p = tmp_path / "usr-local"
    _seed_fakes(p)
    (p / "include" / "drm" / "drm.h").unlink()  # an old install refused to overwrite Linux's drm.h
    lib = p / "lib"
    built = ROOT / "build" / "lib"
    _make(f"-j{os.cpu_count() or 1}", "lib")
    old = {
        "include/drm/drm.h": (ROOT / "runtime" / "drm.h").read_bytes(),
        "include/drm/manipulator_model.h": (ROOT / "generated" / "manipulator" / "manipulator_model.h").read_bytes(),
        f"lib/libdrm.so.{VERSION}": (built / f"libdrmkernels.so.{VERSION}").read_bytes(),
        "lib/pkgconfig/drm.pc": b"Name: drm\nDescription: dynamic reconfiguration manipulability: generated model "
                                b"kernels and the C99 runtime\nVersion: 0.1.0\nLibs: -ldrm -lm\n",
        "share/drm/manipulator/manifest.json": (ROOT / "generated" / "manipulator" / "manifest.json").read_bytes(),
    }
    for rel, data in old.items():
        (p / rel).parent.mkdir(parents=True, exist_ok=True)
        (p / rel).write_bytes(data)
    (lib / f"libdrm.so.{SOMAJOR}").symlink_to(f"libdrm.so.{VERSION}")
    old_links = {f"lib/libdrm.so.{SOMAJOR}"}
    theirs = {rel: data for rel, data in FAKE_FILES.items() if rel != "include/drm/drm.h"}

    r = _make("install", f"PREFIX={p}")
    assert "old names" in r.stderr and f"libdrm.so.{VERSION}" in r.stderr and "drm.pc" in r.stderr
    installed = _tree(p)
    _make("uninstall-old-names", f"PREFIX={p}")
    after = _tree(p)
    assert after == installed - set(old) - old_links
    for rel, data in theirs.items():
        assert (p / rel).read_bytes() == data, rel
    for rel, target in FAKE_LINKS.items():
        assert os.readlink(p / rel) == target, rel
    assert not (p / "share" / "drm").exists()
    assert (p / "include" / "drm").is_dir()  # Linux's drm_mode.h is still in it
    assert "old names" not in _make("install", f"PREFIX={p}").stderr


def _rows(out: str) -> list[tuple[int, float, float]]:
    return [(int(a), float(b), float(c)) for a, b, c in re.findall(r"^\s*(\d+)\s+([\d.]+)\s+([\d.e+-]+)\s", out, re.M)]


def test_nullspace_drmm_climbs_with_the_hand_still(prefix, tmp_path):
    exe = tmp_path / "nullspace_drmm"
    _cc_static(prefix, EXAMPLES / "nullspace_drmm.c", exe)
    r = _run(exe)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _rows(r.stdout)
    assert len(rows) >= 5 and rows[0][0] == 0
    drmm = [d for _, d, _ in rows]
    assert all(b >= a for a, b in zip(drmm, drmm[1:])), drmm  # rising at every report
    assert drmm[-1] > 1.5 * drmm[0]
    assert max(drift for _, _, drift in rows) < 1e-6
    assert "ok: DRMM rose" in r.stdout
    # the starting DRMM is the one the bindings compute
    from bindings import drm

    arm = Model("manipulator")
    q = np.radians([-30.0, 60.0, -60.0, 60.0])
    e = drm(arm.mass_matrix(q), arm.jacobian(q, "tip2", "xy"), arm.jacobian(q, "tip4", "xy"))
    assert f"{e.measure:12.6f}".strip() == f"{drmm[0]:.6f}"


def test_nullspace_drmm_exact_climbs_with_the_hand_still(prefix, tmp_path):
    """The exact-gradient version: its gradient agrees with the differences, and it climbs."""
    exe = tmp_path / "nullspace_drmm_exact"
    _cc_static(prefix, EXAMPLES / "nullspace_drmm_exact.c", exe)
    r = _run(exe)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _rows(r.stdout)
    drmm = [d for _, d, _ in rows]
    assert len(rows) >= 5 and all(b >= a for a, b in zip(drmm, drmm[1:])) and drmm[-1] > 1.5 * drmm[0]
    assert max(drift for _, _, drift in rows) < 1e-6
    assert "ok: DRMM rose" in r.stdout


def test_nullspace_drmm_through_pkg_config(prefix, tmp_path):
    if shutil.which("pkg-config") is None:
        pytest.skip("no pkg-config")
    env = dict(os.environ, PKG_CONFIG_PATH=str(prefix / "lib" / "pkgconfig"))
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "drmkernels"], env=env, check=True,
                           capture_output=True, text=True).stdout.split()
    assert "-ldrmkernels" in flags and "-ldrm" not in flags
    exe = tmp_path / "nullspace_drmm_shared"
    subprocess.run(["cc", *WARN, str(EXAMPLES / "nullspace_drmm.c"), *flags, "-o", str(exe)], check=True)
    r = _run(exe)  # the shared library, found through the rpath pkg-config gives
    assert r.returncode == 0, r.stdout + r.stderr


def test_visual_lifting_on_the_humanoid(prefix, tmp_path):
    name = _humanoid()
    if name is None:
        pytest.skip("no generated model has a point named head")
    exe = tmp_path / "visual_lifting"
    _cc_static(prefix, EXAMPLES / "visual_lifting.c", exe, f"-DDRM_EXAMPLE_MODEL={name}")
    r = _run(exe)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"model {name}" in r.stdout
    cost = re.search(r"cost per cycle: median (\d+) ns, p99 (\d+) ns", r.stdout)
    assert cost, r.stdout
    assert 0 < int(cost.group(1)) < 1_000_000  # well inside the 1 ms of a 1 kHz cycle
    assert "cycles: 10000 at 1000 Hz" in r.stdout
    # tau_h at t = 0 (q = 0) against the bindings: J_h[:3]^T K_p (p_d - p_h), p_d 5 cm above the head
    h = Model(name)
    q = np.zeros(h.nv)
    up = -h.gravity_vector / np.linalg.norm(h.gravity_vector)
    dp = np.diag([20.0, 290.0, 1100.0]) @ (0.05 * up)
    want = h.jacobian(q, "head")[:3].T @ dp
    line = re.search(r"^t =\s+0\.000 s .* tau_h = (.*) N m$", r.stdout, re.M)
    got = np.array([float(v) for v in line.group(1).split()])
    assert got.shape == (h.nv,)
    np.testing.assert_allclose(got, want, atol=1.5e-3)


# ---- C++ and CMake ---------------------------------------------------------------------------

needs_cmake = pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake (scripts/setup.sh installs it)")


def _arm_reference() -> tuple[float, float]:
    """M[0][0] and link 2's DRMM under the hand task at the posture cxx_consumer.cpp uses."""
    from bindings import drm

    arm = Model("manipulator")
    q = np.radians([-30.0, 60.0, -60.0, 60.0])
    e = drm(arm.mass_matrix(q), arm.jacobian(q, "tip2", "xy"), arm.jacobian(q, "tip4", "xy"))
    return float(arm.mass_matrix(q)[0, 0]), float(e.measure)


def _check_cxx_consumer(r: subprocess.CompletedProcess) -> None:
    assert r.returncode == 0, r.stdout + r.stderr
    m00, drmm = _arm_reference()
    got_m = re.search(r"^M\[0\]\[0\] = ([\d.]+) kg m\^2$", r.stdout, re.M)
    got_d = re.search(r"^DRMM\(tip2 \| tip4\) = ([\d.]+) \(rank 2\)$", r.stdout, re.M)
    assert got_m and got_d, r.stdout
    assert float(got_m.group(1)) == pytest.approx(m00, rel=1e-8)
    assert float(got_d.group(1)) == pytest.approx(drmm, rel=1e-8)


CXX = next((c for c in ("c++", "g++", "clang++") if shutil.which(c)), None)


@pytest.mark.skipif(CXX is None, reason="no C++ compiler")
def test_every_installed_header_is_a_cxx_header(prefix, tmp_path):
    """Each public header compiles alone in a C++ translation unit, and the C++ consumer links
    the C symbols (extern "C") and prints what the bindings compute."""
    for h in sorted((prefix / "include" / "drmkernels").glob("*.h")):
        assert 'extern "C"' in h.read_text(), h.name
        src = tmp_path / f"{h.stem}.cpp"
        src.write_text(f"#include <drmkernels/{h.name}>\nint main() {{ return 0; }}\n")
        subprocess.run([CXX, "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only",
                        f"-I{prefix}/include", str(src)], check=True)
    exe = tmp_path / "cxx_consumer"
    subprocess.run([CXX, "-std=c++11", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{prefix}/include",
                    str(EXAMPLES / "cxx_consumer.cpp"), str(prefix / "lib" / "libdrmkernels.a"), "-lm", "-o",
                    str(exe)], check=True)
    _check_cxx_consumer(_run(exe))


@needs_cmake
@pytest.mark.parametrize("static", [False, True], ids=["shared", "static"])
def test_examples_through_cmake_find_package(prefix, tmp_path, static):
    """examples/CMakeLists.txt: find_package(DrmKernels) from a copy of the installed tree in
    another place (the package finds itself from its own folder), the three programs built and
    run, DrmKernels::drmkernels the shared library unless DrmKernels_USE_STATIC_LIBS."""
    moved = tmp_path / "moved"
    shutil.copytree(prefix, moved, symlinks=True)
    build = tmp_path / "build"
    cfg = subprocess.run(["cmake", "-S", str(EXAMPLES), "-B", str(build), f"-DCMAKE_PREFIX_PATH={moved}",
                          "-DCMAKE_C_FLAGS=-Werror", "-DCMAKE_CXX_FLAGS=-Werror", "-DCMAKE_BUILD_TYPE=Release",
                          f"-DDrmKernels_USE_STATIC_LIBS={'ON' if static else 'OFF'}"],
                         capture_output=True, text=True)
    assert cfg.returncode == 0, cfg.stdout + cfg.stderr
    cache = (build / "CMakeCache.txt").read_text()
    assert f"DrmKernels_DIR:PATH={moved}/lib/cmake/DrmKernels" in cache
    b = subprocess.run(["cmake", "--build", str(build), f"-j{os.cpu_count() or 1}"], capture_output=True, text=True)
    assert b.returncode == 0, b.stdout + b.stderr

    if shutil.which("readelf"):
        dyn = subprocess.run(["readelf", "-d", str(build / "cxx_consumer")], check=True, capture_output=True,
                             text=True).stdout
        needed = re.findall(r"\(NEEDED\)\s+Shared library: \[(.*?)\]", dyn)
        assert (f"libdrmkernels.so.{SOMAJOR}" in needed) != static, needed
        assert not [n for n in needed if n.startswith("libdrm.")]
    _check_cxx_consumer(_run(build / "cxx_consumer"))
    r = _run(build / "nullspace_drmm")
    assert r.returncode == 0 and "ok: DRMM rose" in r.stdout, r.stdout + r.stderr
    name = _humanoid()
    if name is not None:
        assert f"visual_lifting: model {name}" in cfg.stdout
        r = _run(build / "visual_lifting")
        assert r.returncode == 0 and f"model {name}" in r.stdout, r.stdout + r.stderr


@needs_cmake
def test_cmake_package_version_rule(prefix, tmp_path):
    """DrmKernelsConfigVersion.cmake: a request of the same major version no newer than this one,
    or a range holding it, finds the package; a newer or another major version does not."""
    major, minor, patch = (int(v) for v in VERSION.split("."))
    cases = {
        "": True,
        VERSION: True,
        f"{major}.{minor}": True,
        f"{major}": True,
        f"{major}.{minor}.{patch + 1}": False,
        f"{major}.{minor + 1}": False,
        f"{major + 1}": False,
        f"{major}.{minor}...{major}.{minor + 2}": True,
        f"{major}.{minor + 1}...{major}.{minor + 2}": False,
        f"{major}.0...<{VERSION}": False,
        f"{major}.0...{VERSION}": True,
    }
    if major > 0:
        cases[f"{major - 1}"] = False
    src = tmp_path / "src"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.19)\nproject(v LANGUAGES C)\n"
        "foreach(v IN LISTS VERSIONS)\n"
        "  find_package(DrmKernels ${v} CONFIG QUIET)\n"
        "  message(STATUS \"asked [${v}]: ${DrmKernels_FOUND}\")\n"
        "endforeach()\n")
    r = subprocess.run(["cmake", "-S", str(src), "-B", str(tmp_path / "b"), f"-DCMAKE_PREFIX_PATH={prefix}",
                        "-DVERSIONS=" + ";".join(cases)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    got = {v: f == "1" for v, f in re.findall(r"asked \[(.*?)\]: (\d?)", r.stdout)}
    assert got == cases


def test_one_program_with_libdrm_too(prefix, tmp_path):
    """Where the real libdrm-dev is installed: its headers (drm.h, drm_mode.h and the UAPI copies
    through xf86drm.h, xf86drmMode.h) and every one of ours in one translation unit, linked with
    -ldrm and the static libdrmkernels: no name is defined twice, each library answers."""
    libdrm = subprocess.run(["pkg-config", "--cflags", "--libs", "libdrm"], capture_output=True, text=True) \
        if shutil.which("pkg-config") else None
    if libdrm is None or libdrm.returncode != 0:
        pytest.skip("libdrm-dev is not installed (pkg-config libdrm): nothing to collide with here")
    ours = sorted(h.name for h in (prefix / "include" / "drmkernels").glob("*.h"))
    src = tmp_path / "both.c"
    src.write_text("#include <stdio.h>\n#include <xf86drm.h>\n#include <xf86drmMode.h>\n"
                   + "".join(f"#include <drmkernels/{h}>\n" for h in ours)
                   + "int main(void) {\n"
                     "  drmVersionPtr v = drmGetLibVersion(-1);\n"
                     "  printf(\"%s %d\\n\", drm_status_message(DRM_OK), v != NULL);\n"
                     "  drmFreeVersion(v);\n"
                     "  return 0;\n}\n")
    exe = tmp_path / "both"
    subprocess.run(["cc", "-std=gnu99", "-Wall", "-Wextra", "-Werror", f"-I{prefix}/include", str(src),
                    *libdrm.stdout.split(), str(prefix / "lib" / "libdrmkernels.a"), "-lm", "-o", str(exe)], check=True)
    r = _run(exe)
    assert r.returncode == 0 and r.stdout.startswith("ok "), r.stdout + r.stderr
