# The project's commands. `make sweep` and `make test` set a fresh machine up first.
PY      ?= .venv/bin/python
CC      ?= cc
STRICT  := -std=c99 -Wall -Wextra -Werror -pedantic
# CasADi's emitted kernels leave iw, w and mem unused: the only warning relaxed, and only there
GENFLAGS := $(STRICT) -Wno-unused-parameter
# the compiled Python calls: CPython's type slots are void pointers to functions, which ISO C
# (-pedantic) forbids and every CPython extension does; everything else as strict
FASTFLAGS := -std=c99 -Wall -Wextra -Werror
SAN     := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all

MODEL_DIRS := $(patsubst %/manifest.json,%,$(wildcard generated/*/manifest.json))
RUNTIME_SRC := $(wildcard runtime/*.c)
GEN_SRC := $(foreach d,$(MODEL_DIRS),$(wildcard $(d)/*.c))
INCLUDES := -Iruntime $(addprefix -I,$(MODEL_DIRS))
TEST_BIN := runtime/tests/bin

.PHONY: all setup develop bench-setup bench-python codegen sweep test pytest ctest ctest-nosimd ctest-sanitize pytest-sanitize cwarnings bench clean lib install ctest-threads fuzz fuzz-ci

all: develop

# setup runs once per version of its inputs (a stamp in .venv); set-up by hand: ./scripts/setup.sh
SETUP_STAMP := .venv/.setup-$(shell cat pyproject.toml setup.py scripts/setup.sh 2>/dev/null | cksum | cut -d' ' -f1)
setup: $(SETUP_STAMP)
$(SETUP_STAMP):
	./scripts/setup.sh
	@rm -f .venv/.setup-*
	touch $@

# the cffi extension, rebuilt (no network) whenever a C source or header changes
EXT := bindings/_drm.abi3.so
develop: setup $(EXT)
$(EXT): $(RUNTIME_SRC) $(GEN_SRC) $(wildcard runtime/*.h) $(wildcard generated/*/*.h) bindings/_build.py bindings/_fastcall.c setup.py | setup
	$(PY) -m pip install -q --no-build-isolation --no-deps -e .
	@touch $@

# the benchmarks' extra dependencies (Pinocchio's C++ needs Eigen's and urdfdom's headers)
bench-setup: develop
	DRM_EXTRAS=bench ./scripts/setup.sh

codegen:
	$(PY) -m codegen --out generated

sweep: develop
	$(PY) -m bindings.sweep $(ARGS)

test: develop cwarnings ctest ctest-nosimd ctest-threads pytest

pytest:
	$(PY) -m pytest -q tests

# every C file, runtime and generated, compiled warning-free by gcc and by clang
cwarnings:
	@for cc in gcc clang; do \
	  command -v $$cc >/dev/null || { echo "cwarnings: $$cc not found" >&2; exit 1; }; \
	  for f in $(RUNTIME_SRC) runtime/tests/test_runtime.c; do $$cc $(STRICT) $(INCLUDES) -fsyntax-only $$f || exit 1; done; \
	  for f in $(GEN_SRC); do $$cc $(GENFLAGS) $(INCLUDES) -fsyntax-only $$f || exit 1; done; \
	  $$cc $(FASTFLAGS) -Iruntime -I"$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["include"])')" \
	    -fsyntax-only bindings/_fastcall.c || exit 1; \
	done; echo "cwarnings: gcc and clang clean at $(STRICT) (bindings/_fastcall.c at $(FASTFLAGS))"

$(TEST_BIN)/test_runtime: runtime/tests/test_runtime.c $(RUNTIME_SRC) $(GEN_SRC) $(wildcard runtime/*.h)
	@mkdir -p $(TEST_BIN)
	$(CC) $(STRICT) -O2 -g $(INCLUDES) -c runtime/tests/test_runtime.c -o $(TEST_BIN)/test_runtime.o
	$(CC) $(GENFLAGS) -O2 -g $(INCLUDES) $(RUNTIME_SRC) $(GEN_SRC) $(TEST_BIN)/test_runtime.o -lcmocka -lm -o $@

$(TEST_BIN)/test_runtime_san: runtime/tests/test_runtime.c $(RUNTIME_SRC) $(GEN_SRC) $(wildcard runtime/*.h)
	@mkdir -p $(TEST_BIN)
	$(CC) $(GENFLAGS) -O1 -g $(SAN) $(INCLUDES) $(RUNTIME_SRC) $(GEN_SRC) runtime/tests/test_runtime.c -lcmocka -lm -o $@

ctest: $(TEST_BIN)/test_runtime
	$(TEST_BIN)/test_runtime
# the runtime without its SSE2 path (DRM_NO_SIMD: what a processor without SSE2 or a compiler
# without GCC's vector types builds), so that the scalar path keeps its tests where SSE2 is there
$(TEST_BIN)/test_runtime_nosimd: runtime/tests/test_runtime.c $(RUNTIME_SRC) $(GEN_SRC) $(wildcard runtime/*.h)
	@mkdir -p $(TEST_BIN)
	$(CC) $(GENFLAGS) -O2 -g -DDRM_NO_SIMD $(INCLUDES) $(RUNTIME_SRC) $(GEN_SRC) runtime/tests/test_runtime.c -lcmocka -lm -o $@
ctest-nosimd: $(TEST_BIN)/test_runtime_nosimd
	$(TEST_BIN)/test_runtime_nosimd

ctest-sanitize: $(TEST_BIN)/test_runtime_san
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 $(TEST_BIN)/test_runtime_san

# the compiled calls (bindings/_fastcall.c) under ASan + UBSan: the extension rebuilt with the
# sanitizers into build/asan/bindings, beside copies of the package's Python and of the cffi
# extension; the tests that drive it run from there (so that copy is what imports), the sanitizers'
# runtimes preloaded into the interpreter (leaks off: CPython's own allocations are not ours); gcc
SAN_PKG := build/asan
SAN_TESTS := test_fastcall.py test_fast_path.py test_batch.py test_bad_inputs.py
pytest-sanitize: develop
	rm -rf $(SAN_PKG) && mkdir -p $(SAN_PKG)/bindings
	cp -r bindings/*.py bindings/sweep bindings/_drm.abi3.so $(SAN_PKG)/bindings/
	gcc $(FASTFLAGS) -O1 -g $(SAN) -shared -fPIC -Iruntime \
	  -I"$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["include"])')" \
	  bindings/_fastcall.c $(RUNTIME_SRC) -o $(SAN_PKG)/bindings/_fastcall.abi3.so -lm
	cd $(SAN_PKG) && export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  LD_PRELOAD="$$(gcc -print-file-name=libasan.so) $$(gcc -print-file-name=libubsan.so)" && \
	  $(abspath $(PY)) -c 'import bindings._fastcall as f, sys; sys.exit(0 if "/$(SAN_PKG)/" in f.__file__ else f"not the sanitized build: {f.__file__}")' && \
	  $(abspath $(PY)) -m pytest -q -p no:cacheprovider $(addprefix $(CURDIR)/tests/,$(SAN_TESTS))

ctest-valgrind: $(TEST_BIN)/test_runtime
	valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect -q $(TEST_BIN)/test_runtime

# the tree-backed drm_model and the loops' kinematic kinds (runtime/tests/test_tree_model.c): the
# arm's tree table (runtime/tests/tree/, python -m codegen.tree manipulator) against the arm's
# generated kernels, no other model compiled, so it runs under ASan + UBSan at little cost
.PHONY: ctest-tree-model
TREE_MODEL_C := runtime/tests/test_tree_model.c runtime/tests/tree/manipulator_tree.c
TREE_MODEL_INC := -Iruntime -Igenerated/manipulator -Iruntime/tests/tree
$(TEST_BIN)/test_tree_model: $(TREE_MODEL_C) $(RUNTIME_SRC) $(wildcard generated/manipulator/*.c) \
                             $(wildcard runtime/*.h runtime/tests/tree/*.h generated/manipulator/*.h)
	@mkdir -p $(TEST_BIN)
	$(CC) $(STRICT) -O1 -g $(SAN) $(TREE_MODEL_INC) -c runtime/tests/test_tree_model.c -o $@.o
	$(CC) $(GENFLAGS) -O1 -g $(SAN) $(TREE_MODEL_INC) runtime/tests/tree/manipulator_tree.c $(RUNTIME_SRC) \
	  $(wildcard generated/manipulator/*.c) $@.o -lcmocka -lm -o $@
ctest-tree-model: $(TEST_BIN)/test_tree_model
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 $<
ctest: ctest-tree-model

-include bench/bench.mk
bench-humanoid bench-scaling bench-kernels bench-profile bench-sweep bench-walker bench-python bench-gradient bench-tree: bench-setup
.PHONY: bench-cluster
-include mk/lib.mk
-include mk/fuzz.mk

clean:
	rm -rf $(TEST_BIN) build bindings/_drm.c bindings/*.so
