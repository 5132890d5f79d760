#!/usr/bin/env bash
# The package as a user gets it: build the sdist, build the wheel from that sdist (so the sdist is
# known to be complete too), install only the wheel into a fresh venv (numpy and cffi come with
# it) and, from a folder outside the checkout where nothing of the source tree can be imported,
# load a URDF with the core alone and check it against Pinocchio (added to the venv for that check
# only); then add the studies and cluster extras and run the main job
# (python -m bindings.sweep, every study), a short walk, the chunked runner and an out-of-tree
# model. Fails if a file is missing from the wheel or the runs do not write what the README says.
# CI runs it (.ci/run).
#
#   scripts/wheel_smoke.sh                        # PY builds (default .venv/bin/python, else python3)
#   SMOKE_PYTHON=python3.12 scripts/wheel_smoke.sh  # the fresh venv's interpreter (default: PY's)
#   KEEP=1 scripts/wheel_smoke.sh                 # keep the temp folder (wheel, venv, outputs)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
PY=${PY:-.venv/bin/python}
[ -x "$PY" ] || PY=python3
SMOKE_PYTHON=${SMOKE_PYTHON:-$PY}

fail() { echo "wheel_smoke: FAIL: $*" >&2; exit 1; }
stamp() { echo "wheel_smoke: $* ($((SECONDS - T0)) s)"; }

WORK=$(mktemp -d "${TMPDIR:-/tmp}/drm_wheel_smoke.XXXXXX")
case "$WORK" in "$ROOT"/*) fail "the temp folder $WORK is inside the checkout";; esac
if [ "${KEEP:-0}" = 1 ]; then trap 'echo "wheel_smoke: kept $WORK"' EXIT; else trap 'rm -rf "$WORK"' EXIT; fi
DIST=$WORK/dist
mkdir -p "$DIST" "$WORK/run"
T0=$SECONDS

# 1. the sdist: with `build` if the building Python has it, else setuptools' PEP 517 hook
#    in that Python (it needs setuptools and cffi, as .venv has them)
if "$PY" -m build --version >/dev/null 2>&1; then
  "$PY" -m build --sdist --outdir "$DIST" . >"$WORK/sdist.log" 2>&1 || { cat "$WORK/sdist.log" >&2; fail "sdist build"; }
elif "$PY" -c 'import setuptools.build_meta, cffi' >/dev/null 2>&1; then
  "$PY" -c 'import sys; from setuptools import build_meta; build_meta.build_sdist(sys.argv[1])' "$DIST" \
    >"$WORK/sdist.log" 2>&1 || { cat "$WORK/sdist.log" >&2; fail "sdist build"; }
else
  fail "$PY has neither build nor setuptools + cffi to make the sdist (run ./scripts/setup.sh, or set PY)"
fi
SDISTS=("$DIST"/*.tar.gz)
[ ${#SDISTS[@]} -eq 1 ] && [ -f "${SDISTS[0]}" ] || fail "expected one sdist in $DIST, found: $(ls "$DIST")"
SDIST=${SDISTS[0]}
# what the extension's build reads must be in it: every runtime header, every model's C and manifest
listing=$(tar tzf "$SDIST" | sed 's|^[^/]*/||')
for f in $(git ls-files 'runtime/*.c' 'runtime/*.h' 'generated/*/*.c' 'generated/*/*.h' 'generated/*/manifest.json' \
             'bindings/*.py' 'codegen/*.py' | grep -v '^runtime/tests/'); do
  grep -qxF "$f" <<<"$listing" || fail "the sdist $(basename "$SDIST") lacks $f"
done
stamp "sdist $(basename "$SDIST"), $(du -k "$SDIST" | cut -f1) KiB"

# 2. the wheel, from the sdist (pip's isolated build: setuptools and cffi from PyPI)
"$PY" -m pip wheel -q --no-deps -w "$DIST" "$SDIST" >"$WORK/wheel.log" 2>&1 || { cat "$WORK/wheel.log" >&2; fail "wheel build"; }
WHEELS=("$DIST"/*.whl)
[ ${#WHEELS[@]} -eq 1 ] && [ -f "${WHEELS[0]}" ] || fail "expected one wheel in $DIST, found: $(ls "$DIST")"
WHL=${WHEELS[0]}
case "$(basename "$WHL")" in
  *-abi3-*) ;;
  *) fail "$(basename "$WHL") is not tagged abi3 (setup.py: bdist_wheel py_limited_api)";;
esac
# every module of the checkout's packages is in the wheel, and the extension is the abi3 build
"$PY" - "$WHL" $(git ls-files 'bindings/*.py' 'codegen/*.py') <<'EOF' || fail "the wheel's contents (above)"
import sys, zipfile
whl, want = sys.argv[1], sys.argv[2:]
with zipfile.ZipFile(whl) as z:
    names = set(z.namelist())
    wheel_meta = next(z.read(n).decode() for n in names if n.endswith(".dist-info/WHEEL"))
missing = [f for f in want if f not in names]
so = [n for n in names if n.startswith("bindings/core/_drm")]
fast = [n for n in names if n.startswith("bindings/core/_fastcall")]
tags = [l.split(":", 1)[1].strip() for l in wheel_meta.splitlines() if l.startswith("Tag:")]
bad = []
if missing:
    bad.append(f"modules missing: {missing}")
if not (len(so) == 1 and so[0].endswith(".abi3.so")):
    bad.append(f"the extension is not one bindings/core/_drm*.abi3.so: {so}")
if not (len(fast) == 1 and fast[0].endswith(".abi3.so")):
    bad.append(f"the compiled single calls are not one bindings/core/_fastcall*.abi3.so: {fast}")
if not tags or not all("-abi3-" in t for t in tags):
    bad.append(f"WHEEL tags {tags}: not abi3")
for b in bad:
    print("wheel_smoke:", b, file=sys.stderr)
sys.exit(1 if bad else 0)
EOF
stamp "wheel $(basename "$WHL"), $(du -k "$WHL" | cut -f1) KiB"

# 3. a fresh venv with only the wheel and what it depends on: numpy and cffi
"$SMOKE_PYTHON" -m venv "$WORK/venv"
VPY=$WORK/venv/bin/python
"$VPY" -m pip install -q "$WHL" >"$WORK/install.log" 2>&1 || { cat "$WORK/install.log" >&2; fail "pip install of the wheel"; }
stamp "installed into a fresh venv ($("$VPY" -c 'import sys; print(sys.version.split()[0])')): $("$VPY" -m pip list --format freeze 2>/dev/null | grep -v '^pip=' | tr '\n' ' ')"
ERD=$(cd "$ROOT" && PYTHONPATH=tests "$PY" -c 'from oracles.pinocchio import robots_dir; print(robots_dir() or "")' 2>/dev/null || true)
[ -n "$ERD" ] || fail "the wheel's checks need example-robot-data's URDFs in $PY (./scripts/setup.sh installs them)"

# 4. from a folder outside the checkout: the package and its extension come from the venv
cd "$WORK/run"
unset PYTHONPATH
"$VPY" - "$WORK/venv" <<'EOF' || fail "bindings is not imported from the fresh venv"
import sys
from pathlib import Path
import bindings, bindings.core._drm, bindings.core._fastcall
venv = Path(sys.argv[1]).resolve()
for mod in (bindings.core._drm, bindings.core._fastcall):
    so = Path(mod.__file__).resolve()
    print(f"wheel_smoke: {mod.__name__} from {so}")
    assert venv in so.parents, f"{mod.__name__} comes from {so}, not from {venv}"
    assert so.name.endswith(".abi3.so"), f"{so.name}: not the stable-ABI build"
EOF

# 4a. the core alone (numpy and cffi: no CasADi, no matplotlib, no Dask, no compiler called): any
# URDF in one call; and a command whose extra is missing says so in one line
t=$SECONDS
"$VPY" - "$ERD" <<'EOF' || fail "the core alone"
import importlib.util, sys, time
import numpy as np
for extra in ("casadi", "matplotlib", "tqdm", "dask", "pyarrow"):
    assert importlib.util.find_spec(extra) is None, f"{extra} is installed: not the core alone"
from bindings import Model, drm
t = time.perf_counter()
m = Model.from_urdf(f"{sys.argv[1]}/talos_data/robots/talos_full_v2.urdf", root="left_sole_link")
load = time.perf_counter() - t
q = np.zeros(m.nv)
M = m.mass_matrix(q)
print(f"wheel_smoke: Talos from its URDF: nv {m.nv}, M {M.shape}, {len(m.points)} points, {1e3 * load:.0f} ms")
assert M.shape == (m.nv, m.nv) and np.all(np.isfinite(M)) and np.all(np.linalg.eigvalsh(M) > 0)
e = drm(M, m.jacobian(q, "leg_right_4_link", "xyz"), m.jacobian(q, "torso_2_link", "xyz"))
assert e.rank >= 1 and e.measure > 0
EOF
for cmd in "-m bindings.sweep manipulator --out x" "-m bindings.walk --steps 2 --out x" "-m bindings.walk_search --out x" \
           "-m bindings.figures.walk x" "-m codegen --urdf $ERD/ur_description/urdf/ur5_robot.urdf --out x"; do
  rc=0; "$VPY" $cmd >"$WORK/extra.log" 2>&1 || rc=$?
  [ $rc -eq 2 ] && [ "$(wc -l <"$WORK/extra.log")" -eq 1 ] && grep -q "extra" "$WORK/extra.log" \
    || { cat "$WORK/extra.log" >&2; fail "python $cmd without its extra: exit $rc, not one line naming the extra"; }
  echo "wheel_smoke: python $cmd -> $(cat "$WORK/extra.log")"
done
[ ! -e x ] || fail "a command refused for a missing extra wrote x"
stamp "the core alone: Model.from_urdf(Talos) and the missing extras' lines in $((SECONDS - t)) s"

# 4a'. the wheel's from_urdf against Pinocchio on the original URDFs (the oracle added to the venv
# only now, after the core-alone check): UR5, Panda (mimic fingers coupled) and iCub, M, h, g and
# every point's J and J'q' to 1e-12 (tests/oracles/pinocchio.py, imported from the checkout's tests/)
t=$SECONDS
PIN=$(cd "$ROOT" && "$PY" -c 'import importlib.metadata as m; print(m.version("pin"))' 2>/dev/null) \
  || fail "the Pinocchio check needs pin in $PY (./scripts/setup.sh installs it)"
"$VPY" -m pip install -q "pin==$PIN" >"$WORK/install-pin.log" 2>&1 || { cat "$WORK/install-pin.log" >&2; fail "pip install pin==$PIN"; }
PYTHONPATH="$ROOT/tests" "$VPY" - "$ERD" "$WORK/venv" <<'EOF' || fail "the wheel's from_urdf against Pinocchio"
import sys, warnings
from pathlib import Path
import numpy as np
import bindings
from bindings import Model
from oracles.pinocchio import compare
assert Path(sys.argv[2]).resolve() in Path(bindings.__file__).resolve().parents, bindings.__file__
warnings.simplefilter("ignore")  # the corpus's doubtful inertias, said once by the reader
for rel, mimic in (("ur_description/urdf/ur5_robot.urdf", False), ("panda_description/urdf/panda.urdf", True),
                   ("icub_description/robots/icub.urdf", False)):
    urdf = Path(sys.argv[1]) / rel
    m = Model.from_urdf(urdf)
    err = compare(m, urdf, mimic, np.random.default_rng(3), trials=4)
    worst = max(err.values())
    print(f"wheel_smoke: {urdf.name} (nv {m.nv}) against Pinocchio: worst relative error {worst:.1e} over {sorted(err)}")
    assert worst <= 1e-12, err
EOF
"$VPY" -m pip uninstall -q -y pin >/dev/null 2>&1 || true
stamp "the wheel's Model.from_urdf on UR5, Panda and iCub against Pinocchio $PIN in $((SECONDS - t)) s"

# 4b. the studies and the cluster extras: the main job and the rest, as a user runs them
"$VPY" -m pip install -q "$WHL[studies,cluster]" >"$WORK/install2.log" 2>&1 \
  || { cat "$WORK/install2.log" >&2; fail "pip install of the wheel's studies and cluster extras"; }
stamp "the studies and cluster extras installed"

t=$SECONDS
rc=0; "$VPY" -m bindings.sweep --quiet --out out >"$WORK/sweep.log" 2>&1 || rc=$?
[ $rc -eq 0 ] || { tail -40 "$WORK/sweep.log" >&2; fail "python -m bindings.sweep exited $rc (3: a physical invariant failed)"; }
stamp "python -m bindings.sweep: every study in $((SECONDS - t)) s"
t=$SECONDS
rc=0; "$VPY" -m bindings.walk --steps 5 --no-progress --out walk5 >"$WORK/walk.log" 2>&1 || rc=$?
[ $rc -eq 0 ] || { tail -40 "$WORK/walk.log" >&2; fail "python -m bindings.walk --steps 5 exited $rc (3: a physical invariant failed)"; }
stamp "python -m bindings.walk --steps 5 in $((SECONDS - t)) s"
# the chunked runner from the wheel alone: a local Dask cluster of one worker, Parquet chunks
t=$SECONDS
rc=0; "$VPY" -m bindings.sweep walking --grid "gain=1000|1100" --walking-steps 2 --workers 1 --quiet \
    --out chunked >"$WORK/chunked.log" 2>&1 || rc=$?
[ $rc -eq 0 ] || { tail -40 "$WORK/chunked.log" >&2; fail "python -m bindings.sweep walking --grid ... --workers 1 exited $rc"; }
stamp "python -m bindings.sweep walking --grid (2 cells, a local Dask cluster) in $((SECONDS - t)) s"
# the default runner from the wheel alone: more than one chunk and no option, a local cluster of the cores
t=$SECONDS
rc=0; "$VPY" -m bindings.sweep humanoid --humanoid-crouch-steps 1100 --humanoid-postures crouched --quiet \
    --out default >"$WORK/default.log" 2>&1 || rc=$?
[ $rc -eq 0 ] || { tail -40 "$WORK/default.log" >&2; fail "python -m bindings.sweep humanoid --humanoid-crouch-steps 1100 exited $rc"; }
stamp "python -m bindings.sweep humanoid (3 chunks, the default local Dask cluster) in $((SECONDS - t)) s"

# out-of-tree models from the wheel alone: a looped UR5 folder written by the checkout's codegen
# (the fresh venv has no CasADi), compiled and loaded by the installed package against the runtime
# headers and tree.c the wheel ships (bindings/core/_runtime), and the robot study run on it; its M
# must be the checkout's to the last bit (same sources, same flags)
if (cd "$ROOT" && "$PY" -c 'import casadi') >/dev/null 2>&1; then
  t=$SECONDS
  (cd "$ROOT" && "$PY" -m codegen --urdf "$ERD/ur_description/urdf/ur5_robot.urdf" --kernels loops \
      --out "$WORK/run/ur5") >"$WORK/codegen.log" 2>&1 || { cat "$WORK/codegen.log" >&2; fail "python -m codegen --urdf ur5"; }
  M00='import sys, numpy as np; from bindings import Model; m = Model.load(sys.argv[1]); print(repr(float(m.mass_matrix(np.full(m.nv, 0.3))[0, 0])))'
  want=$(cd "$ROOT" && DRM_KERNELS_CACHE="$WORK/cache-checkout" "$PY" -c "$M00" "$WORK/run/ur5") || fail "Model.load in the checkout"
  got=$(DRM_KERNELS_CACHE="$WORK/cache-wheel" "$VPY" -c "$M00" ur5 2>"$WORK/load.log") || { cat "$WORK/load.log" >&2; fail "Model.load of an out-of-tree model from the wheel"; }
  [ "$got" = "$want" ] || fail "Model.load from the wheel: M[0, 0] = $got, the checkout's $want"
  rc=0; DRM_KERNELS_CACHE="$WORK/cache-wheel" "$VPY" -m bindings.sweep robot --model ur5 --hand tool0 --link wrist_2_link \
      --samples 500 --quiet --out robot >"$WORK/robot.log" 2>&1 || rc=$?
  [ $rc -eq 0 ] || { tail -40 "$WORK/robot.log" >&2; fail "python -m bindings.sweep robot --model ur5 exited $rc"; }
  stamp "an out-of-tree looped UR5 loaded from the wheel (M[0, 0] = $got, as the checkout's) and its robot study in $((SECONDS - t)) s"
else
  fail "the out-of-tree model check needs CasADi and example-robot-data in $PY (./scripts/setup.sh installs them)"
fi

# 5. what the README says they write; and every file each study's summary lists
expect=(
  out/manipulator/grid.csv out/manipulator/summary.json out/manipulator/maps.png out/manipulator/peaks.png
  out/humanoid/summary.json
  out/walking/comparison.md out/walking/comparison.json out/walking/drmsi_gains.png out/walking/neck_gains.png
  out/walking/fig14_gains.png
  walk5/summary.json walk5/trajectory.npz walk5/walk.html
  chunked/walking/grid.parquet chunked/walking/grid.csv chunked/walking/manifest.json chunked/walking/grid.png
  default/humanoid/manifest.json default/humanoid/summary.json default/humanoid/drmsi_crouch.png
  robot/robot/summary.json robot/robot/samples.npz
)
for g in 1100 950 900; do expect+=("out/walking/gain_$g/summary.json" "out/walking/gain_$g/trajectory.npz"); done
missing=()
for f in "${expect[@]}"; do [ -s "$f" ] || missing+=("$f"); done
[ ${#missing[@]} -eq 0 ] || fail "missing or empty after the runs: ${missing[*]} (in $WORK/run)"
"$VPY" - <<'EOF' || fail "a file a summary lists is missing (above)"
import json, sys
from pathlib import Path
bad = []
for s in (Path("out/manipulator/summary.json"), Path("out/humanoid/summary.json")):
    files = json.loads(s.read_text()).get("files")
    if not files:
        bad.append(f"{s} lists no files")
    bad += [f"{s.parent / f} (listed in {s})" for f in files or [] if not (s.parent / f).is_file()]
walk = json.loads(Path("walk5/summary.json").read_text())
if not walk["invariants"]["all_ok"]:
    bad.append("walk5/summary.json: a physical invariant failed")
for b in bad:
    print("wheel_smoke: missing:", b, file=sys.stderr)
sys.exit(1 if bad else 0)
EOF
stamp "ok: $(basename "$WHL") built, installed in a fresh venv, the main job and a walk run from $WORK/run"
