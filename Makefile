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
COMMA := ,

.PHONY: all setup develop bench-setup bench-python codegen sweep test test-fast pytest ctest ctest-nosimd ctest-sanitize ctest-valgrind pytest-sanitize cwarnings bench clean lib install ctest-threads fuzz fuzz-ci

all: develop

# setup runs once per version of its inputs (a stamp in .venv); set-up by hand: ./scripts/setup.sh
SETUP_STAMP := .venv/.setup-$(shell cat pyproject.toml setup.py scripts/setup.sh 2>/dev/null | cksum | cut -d' ' -f1)
setup: $(SETUP_STAMP)
$(SETUP_STAMP):
	./scripts/setup.sh
	@rm -f .venv/.setup-*
	touch $@

# the cffi extension, rebuilt (no network) whenever a C source or header changes
EXT := bindings/core/_drm.abi3.so
develop: setup $(EXT)
$(EXT): $(RUNTIME_SRC) $(GEN_SRC) $(wildcard runtime/*.h) $(wildcard generated/*/*.h) bindings/core/_build.py bindings/core/_fastcall.c setup.py | setup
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

# the test files spread over the cores (pytest-xdist; a file's tests stay in one process, so its
# module fixtures are built once); PYTEST_JOBS=0 runs them in this process
PYTEST_JOBS ?= auto
pytest:
	$(PY) -m pytest -q -n $(PYTEST_JOBS) --dist loadfile tests

# the Python tests without the slow end-to-end ones (@pytest.mark.slow: corpus runs, compiles of the
# examples, the Dask cluster, long walks, wheels), for the edit-test loop; make test runs them all
test-fast: develop
	$(PY) -m pytest -q -n $(PYTEST_JOBS) --dist loadfile -m "not slow" tests

# every C file, runtime, tests and generated, compiled warning-free by gcc and by clang, and every
# runtime header alone (each includes what it needs)
cwarnings:
	@for cc in gcc clang; do \
	  command -v $$cc >/dev/null || { echo "cwarnings: $$cc not found" >&2; exit 1; }; \
	  for f in $(RUNTIME_SRC) $(CTEST_SRC) $(CTEST_FIX_SRC) runtime/tests/test_threads.c; do \
	    $$cc $(STRICT) $(INCLUDES) $(CTEST_INC) -fsyntax-only $$f || exit 1; done; \
	  for h in $(wildcard runtime/*.h); do \
	    echo "#include \"$$h\"" | $$cc $(STRICT) -Iruntime -x c -fsyntax-only - || exit 1; done; \
	  for f in $(GEN_SRC); do $$cc $(GENFLAGS) $(INCLUDES) -fsyntax-only $$f || exit 1; done; \
	  $$cc $(FASTFLAGS) -Iruntime -I"$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["include"])')" \
	    -fsyntax-only bindings/core/_fastcall.c || exit 1; \
	done; echo "cwarnings: gcc and clang clean at $(STRICT) (bindings/core/_fastcall.c at $(FASTFLAGS))"

# ---- the C tests: one cmocka program per runtime source, runtime/tests/test_<source>.c -----------
# Each variant (optimised, scalar-only, sanitized) compiles the runtime once into an archive of its
# own, the generated models once per set of flags, and links every test program against them. The
# trees are per compiler (bin/<variant>-<cc>/), so `CC=clang make ctest-sanitize` after gcc's run
# builds and runs clang's, never gcc's left over.
CTEST_SRC := $(filter-out runtime/tests/test_threads.c,$(wildcard runtime/tests/test_*.c))
CTESTS    := $(notdir $(CTEST_SRC:.c=))
CTEST_CC  := $(notdir $(firstword $(CC)))
CTEST_HDR := $(wildcard runtime/*.h) $(wildcard runtime/tests/*.h) $(wildcard runtime/tests/tree/*.h) \
             $(wildcard generated/*/*.h)
# the tests' fixtures: the arm's tree table (runtime/tests/tree/, python -m codegen.tree manipulator),
# which test_tree_model.c evaluates as a tree-backed model against the arm's generated kernels
CTEST_FIX_SRC := $(wildcard runtime/tests/tree/*.c)
CTEST_INC := -Iruntime/tests/tree

# the generated models at one set of flags, in folder $(1)
define CTEST_GEN
$(1)/%.o: generated/%.c $(wildcard runtime/*.h) $(wildcard generated/*/*.h)
	@mkdir -p $$(@D)
	$$(CC) $(GENFLAGS) $(2) $(INCLUDES) -c $$< -o $$@
endef
CTEST_GEN_O2  := $(TEST_BIN)/gen-o2-$(CTEST_CC)
CTEST_GEN_SAN := $(TEST_BIN)/gen-san-$(CTEST_CC)
$(eval $(call CTEST_GEN,$(CTEST_GEN_O2),-O2 -g))
$(eval $(call CTEST_GEN,$(CTEST_GEN_SAN),-O1 -g $(SAN)))

# variant $(1): compile flags $(2), its generated models' folder $(3); defines CTEST_BINS_$(1)
define CTEST_VARIANT
CTEST_DIR_$(1)  := $(TEST_BIN)/$(1)-$(CTEST_CC)
CTEST_LIB_$(1)  := $$(CTEST_DIR_$(1))/libruntime.a
CTEST_BINS_$(1) := $$(addprefix $$(CTEST_DIR_$(1))/,$(CTESTS))
$$(CTEST_DIR_$(1))/obj/runtime/%.o: runtime/%.c $(wildcard runtime/*.h)
	@mkdir -p $$(@D)
	$$(CC) $(GENFLAGS) $(2) $(INCLUDES) -c $$< -o $$@
$$(CTEST_DIR_$(1))/obj/tests/%.o: runtime/tests/%.c $(CTEST_HDR)
	@mkdir -p $$(@D)
	$$(CC) $(STRICT) $(2) $(INCLUDES) $(CTEST_INC) -c $$< -o $$@
$$(CTEST_DIR_$(1))/obj/fixtures/%.o: runtime/tests/tree/%.c $(CTEST_HDR)
	@mkdir -p $$(@D)
	$$(CC) $(STRICT) $(2) $(INCLUDES) $(CTEST_INC) -c $$< -o $$@
$$(CTEST_LIB_$(1)): $$(patsubst runtime/%.c,$$(CTEST_DIR_$(1))/obj/runtime/%.o,$(RUNTIME_SRC)) \
                    $$(patsubst generated/%.c,$(3)/%.o,$(GEN_SRC)) \
                    $$(patsubst runtime/tests/tree/%.c,$$(CTEST_DIR_$(1))/obj/fixtures/%.o,$(CTEST_FIX_SRC))
	rm -f $$@
	ar rcs $$@ $$^
$$(CTEST_DIR_$(1))/test_%: $$(CTEST_DIR_$(1))/obj/tests/test_%.o $$(CTEST_LIB_$(1))
	$$(CC) $(2) $$^ -lcmocka -lm -o $$@
endef
$(eval $(call CTEST_VARIANT,o2,-O2 -g,$(CTEST_GEN_O2)))
# the runtime without its SSE2 path (DRM_NO_SIMD: what a processor without SSE2 or a compiler
# without GCC's vector types builds), so that the scalar path keeps its tests where SSE2 is there;
# the generated models do not read DRM_NO_SIMD, so they are the optimised variant's
$(eval $(call CTEST_VARIANT,nosimd,-O2 -g -DDRM_NO_SIMD,$(CTEST_GEN_O2)))
$(eval $(call CTEST_VARIANT,san,-O1 -g $(SAN),$(CTEST_GEN_SAN)))
# the test programs' objects are intermediate to make: kept, so that a relink recompiles nothing
.SECONDARY: $(foreach v,o2 nosimd san,$(patsubst %,$(CTEST_DIR_$(v))/obj/tests/%.o,$(CTESTS)))

# $(call ctest_run,programs,wrapper,name): run every program (under the wrapper, if any); fail
# after all of them have run if any failed, naming those
define ctest_run
	@failed=; for t in $(1); do echo "== $$t"; $(2) $$t || failed="$$failed $$(basename $$t)"; done; \
	if [ -n "$$failed" ]; then echo "$(3): FAILED:$$failed" >&2; exit 1; fi; \
	echo "$(3): all $(words $(1)) test programs passed"
endef

ctest: $(CTEST_BINS_o2)
	$(call ctest_run,$(CTEST_BINS_o2),,ctest)
ctest-nosimd: $(CTEST_BINS_nosimd)
	$(call ctest_run,$(CTEST_BINS_nosimd),,ctest-nosimd)

ctest-sanitize: $(CTEST_BINS_san)
	$(call ctest_run,$(CTEST_BINS_san),ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1,ctest-sanitize)

# the compiled calls (bindings/core/_fastcall.c) under ASan + UBSan: the extension rebuilt with the
# sanitizers into build/asan/bindings, beside copies of the package's Python and of the cffi
# extension; the tests that drive it run from there (so that copy is what imports), the sanitizers'
# runtimes preloaded into the interpreter (leaks off: CPython's own allocations are not ours); gcc
SAN_PKG := build/asan
# (paths under tests/): the compiled calls' own tests and the batches' (core/test_arrays.py, and the
# humanoid's batched measures), whole; of the others, the bad-input cases (@pytest.mark.bad_input,
# each beside its module's tests)
SAN_TESTS := core/test_fastcall.py core/test_arrays.py humanoid/test_measures.py \
             humanoid/test_gait.py::test_gait_drmsi_is_gait_measure_by_gait_measure
SAN_BAD_INPUTS := core/test_linalg.py core/test_measures.py core/test_gradient.py core/test_model.py \
                  humanoid/test_walker.py humanoid/test_gait.py project/test_bad_input_coverage.py
pytest-sanitize: develop
	rm -rf $(SAN_PKG) && mkdir -p $(SAN_PKG)
	cp -r bindings $(SAN_PKG)/ && rm -f $(SAN_PKG)/bindings/core/_fastcall*.so
	gcc $(FASTFLAGS) -O1 -g $(SAN) -shared -fPIC -Iruntime \
	  -I"$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["include"])')" \
	  bindings/core/_fastcall.c $(RUNTIME_SRC) -o $(SAN_PKG)/bindings/core/_fastcall.abi3.so -lm
	cd $(SAN_PKG) && export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  LD_PRELOAD="$$(gcc -print-file-name=libasan.so) $$(gcc -print-file-name=libubsan.so)" && \
	  $(abspath $(PY)) -c 'import bindings.core._fastcall as f, sys; sys.exit(0 if "/$(SAN_PKG)/" in f.__file__ else f"not the sanitized build: {f.__file__}")' && \
	  $(abspath $(PY)) -m pytest -q -p no:cacheprovider $(addprefix $(CURDIR)/tests/,$(SAN_TESTS)) && \
	  $(abspath $(PY)) -m pytest -q -p no:cacheprovider -m bad_input $(addprefix $(CURDIR)/tests/,$(SAN_BAD_INPUTS))

ctest-valgrind: $(CTEST_BINS_o2)
	$(call ctest_run,$(CTEST_BINS_o2),valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite$(COMMA)indirect -q,ctest-valgrind)


# the benchmarks' dependencies first (bench/bench.mk's `make bench` runs each benchmark as a sub-make
# that does not redo them)
-include bench/bench.mk
bench bench-humanoid bench-scaling bench-counts bench-tree bench-kernels bench-profile bench-sweep bench-map bench-walker \
  bench-python bench-gradient bench-load bench-cluster: bench-setup
-include mk/lib.mk
-include mk/fuzz.mk

clean:
	rm -rf $(TEST_BIN) build bindings/core/_drm.c bindings/core/*.so
