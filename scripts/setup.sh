#!/usr/bin/env bash
# Set up a fresh machine for this project: the C toolchain pieces from Debian's packages (only
# those missing), then a virtualenv in .venv with the project installed from PyPI.
# Safe to rerun: it installs only what is absent.
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
command -v cc >/dev/null 2>&1 || need+=(gcc)
command -v make >/dev/null 2>&1 || need+=(make)
[ -f /usr/include/cmocka.h ] || need+=(libcmocka-dev)
command -v clang >/dev/null 2>&1 || need+=(clang)
# libFuzzer's runtime (make fuzz, make fuzz-ci), the package matching the installed clang
if ! command -v clang >/dev/null 2>&1; then
  need+=(libclang-rt-dev)
elif ! ls "$(clang -print-resource-dir)"/lib/*/libclang_rt.fuzzer*.a >/dev/null 2>&1; then
  need+=("libclang-rt-$(clang -dumpversion | cut -d. -f1)-dev")
fi
command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
# tests/project/test_examples.py builds the examples through the installed library's CMake package
command -v cmake >/dev/null 2>&1 || need+=(cmake)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need+=(python3-venv)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ] && ! command -v sudo >/dev/null 2>&1; then
    echo "setup: missing Debian packages ${need[*]}; install them and rerun" >&2
    exit 1
  fi
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  echo "setup: installing ${need[*]} from Debian's packages" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip setuptools wheel cffi
# the extension is built by this install (cffi_modules in setup.py)
.venv/bin/python -m pip install -q --no-build-isolation -e ".[${DRM_EXTRAS:-test}]"
