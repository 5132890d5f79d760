# bench/bench.mk: `make bench` and its benchmarks (included by the top-level Makefile, or run alone:
# `make -f bench/bench.mk bench`). bench/README.md says what each one times, against which peer,
# and its knobs.
#
# Every bench target runs its commands through bench/measurements.py, which passes their output
# through and records the run in build/bench/<target>.json (the commands, what they printed and
# the tables in it, the date, the load average, the commit, the machine, the versions). `make
# bench` clears those files, runs every benchmark one after the other (a failed one stops it, and
# make fails) and ends by writing docs/measurements.md from them; `make bench-page` rewrites the
# page from the files there are, e.g. after one benchmark was rerun. The page is replaced only when
# every benchmark has a result that did not fail.
#
# BENCH_QUICK=1 (any target, or `make bench`): every benchmark with a few short repeats and its
# smallest inputs, to check the plumbing in seconds; the page then says its figures are not
# measurements. A knob set on the command line wins over the quick default.

BENCH_DIR := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
BENCH_ROOT := $(patsubst %/,%,$(dir $(BENCH_DIR)))
# "" when included from the repository's root, else "<root>/" (make drops leading "./")
BENCH_PFX := $(if $(filter .,$(BENCH_ROOT)),,$(BENCH_ROOT)/)
# including this file must not make `bench` the default goal of the includer
BENCH_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

# the quick defaults (each ?=: a knob given on the command line or in the environment wins)
ifeq ($(BENCH_QUICK),1)
BENCH_HUMANOID_ARGS ?= --reps 3 --ms 1
BENCH_SCALING_ARGS ?= --robots double_pendulum,ur5 --reps 3 --ms 1
BENCH_TREE_ARGS ?= --robots double_pendulum,ur5 --reps 3 --ms 1
BENCH_KERNEL_ARGS ?= --reps 3 --ms 1
BENCH_PROFILE_MODELS ?= manipulator
BENCH_PROFILE_ARGS ?= --calls 2
BENCH_COUNTS_ARGS ?= --robots double_pendulum --calls 16
BENCH_PY_ARGS ?= --step 10 --repeat 2
BENCH_MAP_ARGS ?= 3
BENCH_WALKER_ARGS ?= --rounds 2 --reps 1 --nsteps 250 --block 50 --max-time 0.5 --gain-steps 4
BENCH_PYTHON_ARGS ?= --rounds 2 --ms 1 --batch 50
BENCH_GRADIENT_ARGS ?= 2 1
BENCH_LOAD_ARGS ?= --rounds 2
BENCH_CLUSTER_ARGS ?= --reps 1 --step 10 --chunks 64 --workers 0 1 --walk-cells 2 --walk-steps 1 \
	--humanoid-steps 2 --humanoid-chunks 8
endif

PY ?= .venv/bin/python
BENCH_KERNEL_MODELS ?= manipulator
BENCH_MODELS ?= $(BENCH_KERNEL_MODELS)
BENCH_KERNEL_ARGS ?=
BENCH_PY_ARGS ?=
BENCH_CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic
# CasADi's emitted kernels leave iw, w and mem unused
BENCH_GEN_CFLAGS ?= $(BENCH_CFLAGS) -Wno-unused-parameter
# the page, relative to the repository's root
BENCH_PAGE ?= docs/measurements.md

BENCH_BIN := $(BENCH_DIR)/bin/bench_kernels
BENCH_OBJDIR := $(BENCH_DIR)/bin/obj
BENCH_STAMP := $(BENCH_OBJDIR)/models.txt
BENCH_RT_SRCS := $(wildcard $(BENCH_PFX)runtime/*.c)
BENCH_GEN_SRCS := $(foreach m,$(BENCH_MODELS),$(wildcard $(BENCH_PFX)generated/$(m)/*.c))
BENCH_HDRS := $(wildcard $(BENCH_PFX)runtime/*.h) \
	$(foreach m,$(BENCH_MODELS),$(wildcard $(BENCH_PFX)generated/$(m)/*.h))
BENCH_INCS := -I$(BENCH_PFX)runtime $(foreach m,$(BENCH_MODELS),-I$(BENCH_PFX)generated/$(m))
BENCH_RT_OBJS := $(patsubst $(BENCH_PFX)%.c,$(BENCH_OBJDIR)/%.o,$(BENCH_RT_SRCS))
BENCH_GEN_OBJS := $(patsubst $(BENCH_PFX)%.c,$(BENCH_OBJDIR)/%.o,$(BENCH_GEN_SRCS))
BENCH_MAIN_OBJ := $(BENCH_OBJDIR)/bench_kernels.o

# ---- recording a run ----------------------------------------------------------------------------
# the result files, one per bench target (build/: `make clean` removes them)
BENCH_RESULTS := $(BENCH_PFX)build/bench
# the makefile that includes this one (the top-level Makefile, or this file run alone): `make
# bench` runs each benchmark through it, one sub-make after the other
BENCH_TOP := $(firstword $(MAKEFILE_LIST))
# $(1) single-quoted for the shell
bench_q = '$(subst ','\'',$(strip $(1)))'
# the knobs of $(1) (and BENCH_QUICK, PY, CC, CXX, BENCH_CFLAGS) set on the command line or in the
# environment, as --knob NAME=VALUE: with the target, the make command that reproduces the run
bench_knobs = $(foreach k,BENCH_QUICK $(1) PY CC CXX BENCH_CFLAGS,$(if $(filter command% environment%,$(origin $(k))),--knob $(call bench_q,$(k)=$($(k)))))
# $(call bench_record,TARGET,KNOBS) -- 'COMMAND' ...: run the commands from the root and record them
# in build/bench/TARGET.json (or, instead of the commands, --skip "REASON"; --data FILE keeps a
# JSON file the commands write in the result)
bench_record = cd $(BENCH_ROOT) && $(PY) -m bench.measurements record $(1) $(call bench_knobs,$(2)) \
	--cc $(call bench_q,$(CC)) --cxx $(call bench_q,$(CXX))

.PHONY: bench bench-page bench-force bench-kernels bench-sweep bench-map bench-cluster bench-profile
.PHONY: bench-humanoid bench-humanoid-run bench-scaling bench-scaling-run bench-tree bench-tree-run bench-walker
.PHONY: bench-python bench-gradient bench-load bench-counts bench-counts-run

# one identifier per make command, shared by its sub-makes (exported): the page made by `make
# bench` takes only results recorded under its own
ifndef BENCH_RUN_ID
BENCH_RUN_ID := $(shell date -u +%Y%m%dT%H%M%SZ)-$(shell echo $$PPID)
endif
export BENCH_RUN_ID

# every benchmark (python -m bench.measurements targets: the page's sections, in its order), one
# sub-make after the other, from no result files, so that the page holds only this run's; the
# first that fails stops the run and leaves the page as it was. The sub-makes do not redo
# bench-setup (-o), which the top-level Makefile makes a prerequisite of `bench`.
bench:
	@rm -rf $(BENCH_RESULTS)
	@targets=$$(cd $(BENCH_ROOT) && $(PY) -m bench.measurements targets) || exit 1; \
	for t in $$targets; do \
	  echo "==== make $$t"; \
	  $(MAKE) --no-print-directory -f $(BENCH_TOP) -o bench-setup $$t || { \
	    echo "bench: make $$t failed: $(BENCH_PAGE) left as it was" >&2; exit 1; }; \
	done
	@cd $(BENCH_ROOT) && $(PY) -m bench.measurements page --run-id $(BENCH_RUN_ID) --out $(BENCH_PAGE)

# the page from the result files there are, each section with its own run's date (refused, the
# page left as it was, while a benchmark has no result or a failed one)
bench-page:
	@cd $(BENCH_ROOT) && $(PY) -m bench.measurements page --out $(BENCH_PAGE)

# rewritten only when the list of models changes, so that bench_kernels.o is rebuilt then
$(BENCH_STAMP): bench-force
	@mkdir -p $(@D)
	@for m in $(BENCH_MODELS); do test -f $(BENCH_PFX)generated/$$m/manifest.json || \
	  { echo "bench: no generated model '$$m' under $(BENCH_PFX)generated/ (make codegen?)" >&2; exit 1; }; done
	@echo '$(BENCH_MODELS)' | cmp -s - $@ || echo '$(BENCH_MODELS)' > $@

bench-force:

$(BENCH_MAIN_OBJ): $(BENCH_DIR)/bench_kernels.c $(BENCH_HDRS) $(BENCH_STAMP)
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) $(BENCH_INCS) '-DDRM_BENCH_MODELS=$(foreach m,$(BENCH_MODELS),X($(m)))' -c $< -o $@

$(BENCH_RT_OBJS): $(BENCH_OBJDIR)/%.o: $(BENCH_PFX)%.c $(BENCH_HDRS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) $(BENCH_INCS) -c $< -o $@

$(BENCH_GEN_OBJS): $(BENCH_OBJDIR)/%.o: $(BENCH_PFX)%.c $(BENCH_HDRS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) $(BENCH_INCS) -c $< -o $@

$(BENCH_BIN): $(BENCH_MAIN_OBJ) $(BENCH_RT_OBJS) $(BENCH_GEN_OBJS)
	$(CC) -o $@ $^ -lm

# ---- bench-kernels: ns per call of every kernel of BENCH_KERNEL_MODELS, and the runtime's measures --
# bench/bin/bench_kernels, built from the C sources directly: runtime/*.c and the generated models
# of BENCH_MODELS (default: the timed ones), one object each under bench/bin/obj/.
# Knobs: BENCH_KERNEL_MODELS (default manipulator), BENCH_MODELS, BENCH_KERNEL_ARGS (e.g. --reps 9 --ms 20).
bench-kernels: $(BENCH_BIN)
	@$(call bench_record,bench-kernels,BENCH_KERNEL_MODELS BENCH_MODELS BENCH_KERNEL_ARGS) -- \
	  $(foreach m,$(BENCH_KERNEL_MODELS),$(call bench_q,$(abspath $(BENCH_BIN)) $(m) $(BENCH_KERNEL_ARGS)))

# ---- bench-sweep: the 4-link arm's C sweep against numpy (bench/bench_manipulator.py) -----------
# Knob: BENCH_PY_ARGS (e.g. --step 2 --repeat 3).
bench-sweep:
	@$(call bench_record,bench-sweep,BENCH_PY_ARGS) -- $(call bench_q,$(PY) -m bench.bench_manipulator $(BENCH_PY_ARGS))

# ---- bench-map: the 4-link map's C loop alone ----------------------------------------------------
# no Python, no numpy: the loop that bench-sweep times end to end; bench/bin/bench_map [runs]; for
# profiling, `valgrind --tool=callgrind bench/bin/bench_map 3`. Knob: BENCH_MAP_ARGS (runs).
BENCH_MAP_BIN := $(BENCH_DIR)/bin/bench_map
$(BENCH_MAP_BIN): $(BENCH_DIR)/bench_map.c $(BENCH_RT_SRCS) $(wildcard $(BENCH_PFX)runtime/*.h) \
		$(wildcard $(BENCH_PFX)generated/manipulator/*.c) $(wildcard $(BENCH_PFX)generated/manipulator/*.h)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -D_POSIX_C_SOURCE=199309L -I$(BENCH_PFX)runtime -I$(BENCH_PFX)generated/manipulator \
	  $(BENCH_RT_SRCS) $(wildcard $(BENCH_PFX)generated/manipulator/*.c) $< -lm -o $@
bench-map: $(BENCH_MAP_BIN)
	@$(call bench_record,bench-map,BENCH_MAP_ARGS) -- $(call bench_q,$(abspath $(BENCH_MAP_BIN)) $(BENCH_MAP_ARGS))

# ---- bench-cluster: the chunked runner on 0, 1 and 2 local Dask workers ---------------------------
# it starts local clusters (the top-level Makefile's bench-setup installs dask). Knob:
# BENCH_CLUSTER_ARGS (bench/bench_cluster.py's options).
bench-cluster:
	@$(call bench_record,bench-cluster,BENCH_CLUSTER_ARGS) -- $(call bench_q,$(PY) bench/bench_cluster.py $(BENCH_CLUSTER_ARGS))

# ---- bench-profile: instructions and simulated cache misses per kernel call (callgrind; no timing) --
# bench/profile_kernels.py for each of BENCH_PROFILE_MODELS; skipped, with the reason, without valgrind.
# Knob: BENCH_PROFILE_ARGS (e.g. --calls 5).
BENCH_PROFILE_MODELS ?= manipulator humanoid_r_toe
BENCH_PROFILE_ARGS ?=
bench-profile:
	@if ! command -v valgrind >/dev/null; then echo "bench-profile: skipped: valgrind is not installed"; \
	  $(call bench_record,bench-profile,BENCH_PROFILE_MODELS BENCH_PROFILE_ARGS) --skip "valgrind is not installed"; \
	  exit 0; fi; \
	$(call bench_record,bench-profile,BENCH_PROFILE_MODELS BENCH_PROFILE_ARGS) -- \
	  $(foreach m,$(BENCH_PROFILE_MODELS),$(call bench_q,$(PY) -m bench.profile_kernels --model $(m) $(BENCH_PROFILE_ARGS)))

# ---- bench-humanoid: the generated humanoid kernels against Pinocchio's C++ API ----------------
BENCH_HUMANOID_MODELS ?= humanoid_r_toe
BENCH_HUMANOID_ARGS ?=
BENCH_PIN_CXXFLAGS ?= -O3 -DNDEBUG -std=c++17 -Wall -Wextra
# 0: Pinocchio's algorithms compiled here from its headers at BENCH_PIN_CXXFLAGS (the faster
# Pinocchio, so that the ratios are against its best); 1: the wheel's explicit instantiations in
# libpinocchio_default.so
BENCH_PIN_INSTANTIATION ?= 0
# deferred: Python runs only when a recipe needs it
BENCH_PIN_PREFIX ?= $(shell cd $(BENCH_ROOT) && $(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"] + "/cmeel.prefix")' 2>/dev/null)

BENCH_PIN_BIN := $(BENCH_DIR)/bin/bench_pinocchio
BENCH_PIN_OBJ := $(BENCH_OBJDIR)/bench_pinocchio.o
BENCH_PIN_REG_OBJ := $(BENCH_OBJDIR)/bench_pinocchio_registry.o
BENCH_PIN_STAMP := $(BENCH_OBJDIR)/humanoid_models.txt
BENCH_PIN_FLAGSTAMP := $(BENCH_OBJDIR)/pinocchio_flags.txt
BENCH_PIN_PTSDIR := $(BENCH_DIR)/bin/points
BENCH_HUM_SRCS := $(foreach m,$(BENCH_HUMANOID_MODELS),$(wildcard $(BENCH_PFX)generated/$(m)/*.c))
BENCH_HUM_HDRS := $(foreach m,$(BENCH_HUMANOID_MODELS),$(wildcard $(BENCH_PFX)generated/$(m)/*.h))
BENCH_HUM_OBJS := $(patsubst $(BENCH_PFX)%.c,$(BENCH_OBJDIR)/%.o,$(BENCH_HUM_SRCS))
# objects that the bench_kernels rules above do not build already
BENCH_HUM_OWN_OBJS := $(filter-out $(BENCH_GEN_OBJS),$(BENCH_HUM_OBJS))
BENCH_HUM_PTS := $(foreach m,$(BENCH_HUMANOID_MODELS),$(BENCH_PIN_PTSDIR)/$(m).points)
# the pinocchio_headers, _default and _parsers targets' definitions in the wheel's
# lib/cmake/pinocchio/pinocchioTargets.cmake (PINOCCHIO_WITH_COLLISION is left out: nothing here
# uses collisions), and its urdfdom-headers version
BENCH_PIN_URDFDOM_V = $(shell grep -o 'PINOCCHIO_URDFDOM_HEADERS_[A-Z]*_VERSION=[0-9]*' \
	$(BENCH_PIN_PREFIX)/lib/cmake/pinocchio/pinocchioTargets.cmake 2>/dev/null | sort -u | sed 's/^/-D/')
BENCH_PIN_DEFS = -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
	-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM \
	$(if $(filter 1,$(BENCH_PIN_INSTANTIATION)),-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION) \
	$(or $(BENCH_PIN_URDFDOM_V),-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
	  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0)
BENCH_PIN_INCS = -I$(BENCH_PFX)runtime -isystem $(BENCH_PIN_PREFIX)/include -isystem $(BENCH_PIN_PREFIX)/include/eigen3 \
	-isystem $(BENCH_PIN_PREFIX)/include/urdfdom_headers
BENCH_PIN_LIBS = -L$(BENCH_PIN_PREFIX)/lib -Wl,-rpath,$(BENCH_PIN_PREFIX)/lib -lpinocchio_parsers \
	-lpinocchio_default $(if $(filter 1,$(BENCH_PIN_INSTANTIATION)),,-lurdfdom_model) -lm
# what must be in the prefix (the pip package that ships it is named when it is missing)
BENCH_PIN_NEEDS := include/pinocchio/algorithm/crba.hpp lib/libpinocchio_default.so lib/libpinocchio_parsers.so \
	include/eigen3/Eigen/Core include/urdfdom_headers/urdf_model/model.h include/boost/version.hpp
# the knobs that change bench_pinocchio's build or run (BENCH_PIN_PREFIX is the sub-make's own)
BENCH_PIN_KNOBS := BENCH_PIN_CXXFLAGS BENCH_PIN_INSTANTIATION
# sets $$reason (empty when all is there) and $$prefix: the first thing Pinocchio's C++ side lacks,
# and the pip package that ships it
BENCH_PIN_REASON = prefix='$(BENCH_PIN_PREFIX)'; reason=; \
	if [ -z "$$prefix" ] || [ ! -d "$$prefix" ]; then \
	  reason="no cmeel prefix (the pin wheel's) for $(PY)$${prefix:+ at $$prefix}"; \
	else for f in $(BENCH_PIN_NEEDS); do [ -f "$$prefix/$$f" ] && continue; \
	  case $$f in *eigen3*) pkg=cmeel-eigen;; *urdfdom*) pkg=cmeel-urdfdom-headers;; *boost*) pkg=cmeel-boost;; \
	    *) pkg="libpinocchio (with pin)";; esac; \
	  reason="Pinocchio's C++ API needs $$prefix/$$f, from the pip package $$pkg (e.g. $(PY) -m pip install cmeel-eigen cmeel-urdfdom-headers)"; \
	  break; done; fi

# bench/bin/bench_pinocchio: the generated humanoid C (compiled with $(CC)) and Pinocchio's C++
# library from the pin wheel's cmeel prefix; checks M, h, g and every point's J against Pinocchio
# on the exported URDF, then times both, interleaved. Skipped (exit 0, the reason recorded) when
# Pinocchio's, Eigen's, urdfdom's or boost's headers or libraries are not in the prefix.
# Knobs: BENCH_HUMANOID_MODELS (any of humanoid_r_toe humanoid_r_flat humanoid_r_ext),
# BENCH_HUMANOID_ARGS (e.g. --reps 21 --ms 20), CXX, BENCH_PIN_CXXFLAGS, BENCH_PIN_INSTANTIATION,
# BENCH_PIN_PREFIX (default <PY's site-packages>/cmeel.prefix).
bench-humanoid:
	@$(BENCH_PIN_REASON); \
	if [ -n "$$reason" ]; then echo "bench-humanoid: skipped: $$reason"; \
	  $(call bench_record,bench-humanoid,BENCH_HUMANOID_MODELS BENCH_HUMANOID_ARGS $(BENCH_PIN_KNOBS)) \
	    --skip "$$reason"; exit 0; fi; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-humanoid-run BENCH_PIN_PREFIX="$$prefix"

BENCH_HUMANOID_CMDS = $(foreach m,$(BENCH_HUMANOID_MODELS),$(call bench_q,$(abspath $(BENCH_PIN_BIN)) $(m) \
	--urdf generated/$(m)/$(m).urdf --points $(abspath $(BENCH_PIN_PTSDIR))/$(m).points $(BENCH_HUMANOID_ARGS)))
bench-humanoid-run: $(BENCH_PIN_BIN) $(BENCH_HUM_PTS)
	@$(call bench_record,bench-humanoid,BENCH_HUMANOID_MODELS BENCH_HUMANOID_ARGS $(BENCH_PIN_KNOBS)) -- \
	  $(BENCH_HUMANOID_CMDS)

# the named points of generated/<m>/manifest.json, one "name link x y z" a line
$(BENCH_PIN_PTSDIR)/%.points: $(BENCH_PFX)generated/%/manifest.json
	@mkdir -p $(@D)
	cd $(BENCH_ROOT) && $(PY) -c 'import json, sys; [print(p["name"], p["link"], *map(repr, p["offset"])) \
	  for p in json.load(open(sys.argv[1]))["points"]]' $(abspath $<) > $(abspath $@)

# rewritten only when the list of models (or the Pinocchio build flags) changes
$(BENCH_PIN_STAMP): bench-force
	@mkdir -p $(@D)
	@for m in $(BENCH_HUMANOID_MODELS); do test -f $(BENCH_PFX)generated/$$m/manifest.json || \
	  { echo "bench-humanoid: no generated model '$$m' under $(BENCH_PFX)generated/ (make codegen?)" >&2; exit 1; }; done
	@echo '$(BENCH_HUMANOID_MODELS)' | cmp -s - $@ || echo '$(BENCH_HUMANOID_MODELS)' > $@

$(BENCH_PIN_FLAGSTAMP): bench-force
	@mkdir -p $(@D)
	@echo '$(CXX) $(BENCH_PIN_CXXFLAGS) $(BENCH_PIN_DEFS) $(BENCH_PIN_INCS) $(BENCH_PIN_LIBS)' | cmp -s - $@ || \
	  echo '$(CXX) $(BENCH_PIN_CXXFLAGS) $(BENCH_PIN_DEFS) $(BENCH_PIN_INCS) $(BENCH_PIN_LIBS)' > $@

$(BENCH_PIN_OBJ): $(BENCH_DIR)/bench_pinocchio.cpp $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_PIN_FLAGSTAMP)
	@mkdir -p $(@D)
	$(CXX) $(BENCH_PIN_CXXFLAGS) $(BENCH_PIN_DEFS) $(BENCH_PIN_INCS) \
	  '-DBENCH_PIN_CXXFLAGS="$(CXX) $(BENCH_PIN_CXXFLAGS)"' '-DBENCH_GEN_CFLAGS_STR="$(CC) $(BENCH_GEN_CFLAGS)"' -c $< -o $@

$(BENCH_PIN_REG_OBJ): $(BENCH_DIR)/bench_pinocchio.cpp $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_PIN_STAMP)
	@mkdir -p $(@D)
	$(CXX) -O2 -std=c++17 -I$(BENCH_PFX)runtime -DBENCH_PIN_REGISTRY \
	  '-DDRM_BENCH_MODELS=$(foreach m,$(BENCH_HUMANOID_MODELS),X($(m)))' -c $< -o $@

ifneq ($(strip $(BENCH_HUM_OWN_OBJS)),)
$(BENCH_HUM_OWN_OBJS): $(BENCH_OBJDIR)/%.o: $(BENCH_PFX)%.c $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_HUM_HDRS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(dir $<) -c $< -o $@
endif

$(BENCH_PIN_BIN): $(BENCH_PIN_OBJ) $(BENCH_PIN_REG_OBJ) $(BENCH_RT_OBJS) $(BENCH_HUM_OBJS)
	$(CXX) -o $@ $^ $(BENCH_PIN_LIBS)


# ---- bench-scaling: ns against nv for robots across sizes, ours and Pinocchio's ------------------
# bench/bench_scaling.py generates the out-of-tree robots under bench/bin/scaling/ (codegen's
# defaults: iCub and Talos looped), compiles what changed, links them with bench_pinocchio's
# Pinocchio object, prints the table and writes bench/bin/scaling/scaling.json and
# bench/bin/scaling.png. Skipped as bench-humanoid is.
# Knob: BENCH_SCALING_ARGS (e.g. --robots double_pendulum,ur5,panda --reps 9 --ms 10).
BENCH_SCALING_ARGS ?=
BENCH_SCALING_KNOBS := BENCH_SCALING_ARGS $(BENCH_PIN_KNOBS)
bench-scaling:
	@$(BENCH_PIN_REASON); \
	if [ -n "$$reason" ]; then echo "bench-scaling: skipped: $$reason"; \
	  $(call bench_record,bench-scaling,$(BENCH_SCALING_KNOBS)) --skip "$$reason"; exit 0; fi; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-scaling-run BENCH_PIN_PREFIX="$$prefix"

BENCH_SCALING_CMD = $(call bench_q,$(PY) -m bench.bench_scaling --pin-obj $(abspath $(BENCH_PIN_OBJ)) \
	--rt-objs "$(abspath $(BENCH_RT_OBJS))" --pin-libs "$(BENCH_PIN_LIBS)" --cxx $(CXX) --cc $(CC) $(BENCH_SCALING_ARGS))
bench-scaling-run: $(BENCH_PIN_OBJ) $(BENCH_RT_OBJS)
	@$(call bench_record,bench-scaling,$(BENCH_SCALING_KNOBS)) --data bench/bin/scaling/scaling.json -- \
	  $(BENCH_SCALING_CMD)

# ---- bench-counts: instructions and simulated cache misses per call, ours against Pinocchio's -----
# bench/count_kernels.py reuses bench-scaling's generated and compiled robots (bench/bin/scaling/),
# links bench/bin/count_pinocchio (bench/count_pinocchio.cpp at bench-humanoid's Pinocchio flags)
# and runs it under valgrind's callgrind twice per robot and mode, N and 2N calls per loop: M, h, g,
# all J and the combined call, ours and each of Pinocchio's ways. Counts, not timings. Writes
# bench/bin/counts/counts.json. Skipped, with the reason, without valgrind or Pinocchio's C++ side.
# Knob: BENCH_COUNTS_ARGS (e.g. --robots ur5,talos --modes auto --calls 32 --phases).
BENCH_COUNTS_ARGS ?=
BENCH_COUNTS_KNOBS := BENCH_COUNTS_ARGS $(BENCH_PIN_KNOBS)
BENCH_COUNTS_OBJ := $(BENCH_OBJDIR)/count_pinocchio.o
$(BENCH_COUNTS_OBJ): $(BENCH_DIR)/count_pinocchio.cpp $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_PIN_FLAGSTAMP)
	@mkdir -p $(@D)
	$(CXX) $(BENCH_PIN_CXXFLAGS) $(BENCH_PIN_DEFS) $(BENCH_PIN_INCS) -c $< -o $@

bench-counts:
	@if ! command -v valgrind >/dev/null; then echo "bench-counts: skipped: valgrind is not installed"; \
	  $(call bench_record,bench-counts,$(BENCH_COUNTS_KNOBS)) --skip "valgrind is not installed"; exit 0; fi; \
	$(BENCH_PIN_REASON); \
	if [ -n "$$reason" ]; then echo "bench-counts: skipped: $$reason"; \
	  $(call bench_record,bench-counts,$(BENCH_COUNTS_KNOBS)) --skip "$$reason"; exit 0; fi; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-counts-run BENCH_PIN_PREFIX="$$prefix"

BENCH_COUNTS_CMD = $(call bench_q,$(PY) -m bench.count_kernels --count-obj $(abspath $(BENCH_COUNTS_OBJ)) \
	--rt-objs "$(abspath $(BENCH_RT_OBJS))" --pin-libs "$(BENCH_PIN_LIBS)" --cxx $(CXX) --cc $(CC) $(BENCH_COUNTS_ARGS))
bench-counts-run: $(BENCH_COUNTS_OBJ) $(BENCH_RT_OBJS)
	@$(call bench_record,bench-counts,$(BENCH_COUNTS_KNOBS)) --data bench/bin/counts/counts.json -- $(BENCH_COUNTS_CMD)

# ---- bench-tree: runtime/tree.c's looped CRBA and RNEA against the straight-line kernels and Pinocchio --
# bench/bench_tree.py writes each robot's tree table (codegen/tree.py) under bench/bin/tree/, links
# the straight-line models that bench-scaling's cache holds (bench/bin/scaling/obj/), times all
# three, interleaved, and writes bench/bin/tree/tree.json. Skipped as bench-humanoid is.
# Knob: BENCH_TREE_ARGS (e.g. --robots ur5,panda --reps 9).
BENCH_TREE_ARGS ?=
BENCH_TREE_KNOBS := BENCH_TREE_ARGS BENCH_PIN_CXXFLAGS
BENCH_TREE_OBJ := $(BENCH_OBJDIR)/bench_tree.o
$(BENCH_TREE_OBJ): $(BENCH_DIR)/bench_tree.cpp $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_PIN_FLAGSTAMP)
	@mkdir -p $(@D)
	$(CXX) $(BENCH_PIN_CXXFLAGS) $(BENCH_PIN_DEFS) $(BENCH_PIN_INCS) -c $< -o $@

bench-tree:
	@$(BENCH_PIN_REASON); \
	if [ -n "$$reason" ]; then echo "bench-tree: skipped: $$reason"; \
	  $(call bench_record,bench-tree,$(BENCH_TREE_KNOBS)) --skip "$$reason"; exit 0; fi; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-tree-run BENCH_PIN_PREFIX="$$prefix"

BENCH_TREE_CMD = $(call bench_q,$(PY) -m bench.bench_tree --pin-obj $(abspath $(BENCH_TREE_OBJ)) \
	--rt-objs "$(abspath $(BENCH_RT_OBJS))" --pin-libs "$(BENCH_PIN_LIBS)" --cxx $(CXX) --cc $(CC) $(BENCH_TREE_ARGS))
bench-tree-run: $(BENCH_TREE_OBJ) $(BENCH_RT_OBJS)
	@$(call bench_record,bench-tree,$(BENCH_TREE_KNOBS)) --data bench/bin/tree/tree.json -- $(BENCH_TREE_CMD)

# ---- bench-walker: runtime/walker.c's speed, and one step against MuJoCo's mj_step -------------
# bench/bin/bench_walker (C: runtime/*.c and generated/humanoid_r_ext at BENCH_CFLAGS) times the
# default walk's control period and real-time factor, one 1 ms time step with the contacts, and
# the three-gain study; bench/bench_walker_mujoco.py runs it, times MuJoCo's mj_step on
# generated/humanoid_r_ext/humanoid_r_ext.urdf with a floor and the six foot contact points as
# small spheres, interleaved with the C step timing, prints one table and writes
# bench/bin/walker.json. Without mujoco in PY it prints our figures alone.
# Knob: BENCH_WALKER_ARGS (e.g. --rounds 15 --max-time 60).
BENCH_WALKER_ARGS ?=
BENCH_WALKER_BIN := $(BENCH_DIR)/bin/bench_walker
BENCH_WALKER_OBJ := $(BENCH_OBJDIR)/bench_walker.o
BENCH_WALKER_GEN_SRCS := $(wildcard $(BENCH_PFX)generated/humanoid_r_ext/*.c)
BENCH_WALKER_GEN_HDRS := $(wildcard $(BENCH_PFX)generated/humanoid_r_ext/*.h)
BENCH_WALKER_GEN_OBJS := $(patsubst $(BENCH_PFX)%.c,$(BENCH_OBJDIR)/%.o,$(BENCH_WALKER_GEN_SRCS))
# objects that the bench_kernels and bench_pinocchio rules above do not build already
BENCH_WALKER_OWN_OBJS := $(filter-out $(BENCH_GEN_OBJS) $(BENCH_HUM_OBJS),$(BENCH_WALKER_GEN_OBJS))

$(BENCH_WALKER_OBJ): $(BENCH_DIR)/bench_walker.c $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_WALKER_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -I$(BENCH_PFX)runtime -I$(BENCH_PFX)generated/humanoid_r_ext -c $< -o $@

ifneq ($(strip $(BENCH_WALKER_OWN_OBJS)),)
$(BENCH_WALKER_OWN_OBJS): $(BENCH_OBJDIR)/%.o: $(BENCH_PFX)%.c $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_WALKER_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(dir $<) -c $< -o $@
endif

$(BENCH_WALKER_BIN): $(BENCH_WALKER_OBJ) $(BENCH_RT_OBJS) $(BENCH_WALKER_GEN_OBJS)
	$(CC) -o $@ $^ -lm

BENCH_WALKER_CMD = $(call bench_q,$(PY) -m bench.bench_walker_mujoco --bin $(abspath $(BENCH_WALKER_BIN)) \
	--out $(abspath $(BENCH_DIR)/bin/walker.json) $(BENCH_WALKER_ARGS))
bench-walker: $(BENCH_WALKER_BIN)
	@$(call bench_record,bench-walker,BENCH_WALKER_ARGS) --data bench/bin/walker.json -- $(BENCH_WALKER_CMD)

# ---- bench-python: the Python API per call against Pinocchio's Python bindings and the bare C -----
# bench/bin/bench_kernels_humanoid: bench_kernels.c with humanoid_r_toe compiled in (the C column);
# bench/bench_python.py times ours (single and batched) and Pinocchio's, interleaved with runs of
# it, and writes bench/bin/python.json. Knob: BENCH_PYTHON_ARGS (e.g. --rounds 15 --ms 40 --batch 2000).
BENCH_PYTHON_ARGS ?=
BENCH_PYC_BIN := $(BENCH_DIR)/bin/bench_kernels_humanoid
BENCH_PYC_OBJ := $(BENCH_OBJDIR)/bench_kernels_humanoid.o
BENCH_PYC_GEN_SRCS := $(wildcard $(BENCH_PFX)generated/humanoid_r_toe/*.c)
BENCH_PYC_GEN_HDRS := $(wildcard $(BENCH_PFX)generated/humanoid_r_toe/*.h)
BENCH_PYC_GEN_OBJS := $(patsubst $(BENCH_PFX)%.c,$(BENCH_OBJDIR)/%.o,$(BENCH_PYC_GEN_SRCS))
# objects that the rules above do not build already
BENCH_PYC_OWN_OBJS := $(filter-out $(BENCH_GEN_OBJS) $(BENCH_HUM_OBJS) $(BENCH_WALKER_GEN_OBJS),$(BENCH_PYC_GEN_OBJS))

$(BENCH_PYC_OBJ): $(BENCH_DIR)/bench_kernels.c $(wildcard $(BENCH_PFX)runtime/*.h)
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -I$(BENCH_PFX)runtime '-DDRM_BENCH_MODELS=X(humanoid_r_toe)' -c $< -o $@

ifneq ($(strip $(BENCH_PYC_OWN_OBJS)),)
$(BENCH_PYC_OWN_OBJS): $(BENCH_OBJDIR)/%.o: $(BENCH_PFX)%.c $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_PYC_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(dir $<) -c $< -o $@
endif

$(BENCH_PYC_BIN): $(BENCH_PYC_OBJ) $(BENCH_RT_OBJS) $(BENCH_PYC_GEN_OBJS)
	$(CC) -o $@ $^ -lm

BENCH_PYTHON_CMD = $(call bench_q,$(PY) -m bench.bench_python --c-bin $(abspath $(BENCH_PYC_BIN)) \
	--out $(abspath $(BENCH_DIR)/bin/python.json) $(BENCH_PYTHON_ARGS))
bench-python: $(BENCH_PYC_BIN)
	@$(call bench_record,bench-python,BENCH_PYTHON_ARGS) --data bench/bin/python.json -- $(BENCH_PYTHON_CMD)

# ---- bench-gradient: the exact DRMM gradient against central differences --------------------------
# bench/bin/gradient/bench_<m> (bench_gradient.c with runtime/*.c and one model) times
# drm_measure_gradient's exact methods against its central differences, interleaved: on
# humanoid_r_toe (knee_s's DRMM under the head's task) and on Panda (panda_link4's under
# panda_hand's), generated here by python -m codegen from example-robot-data's panda.urdf (no Panda
# row, and a note saying so, when that package is missing).
# Knob: BENCH_GRADIENT_ARGS, the programs' ROUNDS [MS] (default 9 rounds of 20 ms; e.g. "3 5").
BENCH_GRADIENT_ARGS ?=
BENCH_GRAD_DIR := $(BENCH_DIR)/bin/gradient
BENCH_GRAD_SRCS := $(BENCH_DIR)/bench_gradient.c $(BENCH_RT_SRCS) $(wildcard $(BENCH_PFX)runtime/*.h)
BENCH_GRAD_HUM = $(call bench_q,$(abspath $(BENCH_GRAD_DIR))/bench_humanoid_r_toe knee_s head xyz $(BENCH_GRADIENT_ARGS))
BENCH_GRAD_PANDA = $(call bench_q,$(abspath $(BENCH_GRAD_DIR))/bench_panda panda_link4 panda_hand xyz $(BENCH_GRADIENT_ARGS))
bench-gradient: $(BENCH_GRAD_DIR)/bench_humanoid_r_toe
	@rm -f $(BENCH_RESULTS)/bench-gradient.json; \
	R=$$(cd $(BENCH_ROOT) && PYTHONPATH=tests $(PY) -c "from oracles.pinocchio import robots_dir; print(robots_dir() or '')"); \
	if test -z "$$R"; then note="example-robot-data is not installed: no Panda row"; echo "bench-gradient: $$note"; \
	  $(call bench_record,bench-gradient,BENCH_GRADIENT_ARGS) --note "$$note" -- $(BENCH_GRAD_HUM); exit $$?; fi; \
	(cd $(BENCH_ROOT) && $(PY) -m codegen --urdf $$R/panda_description/urdf/panda.urdf \
	  --out $(abspath $(BENCH_GRAD_DIR))/panda >/dev/null) && \
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(BENCH_GRAD_DIR)/panda -DBENCH_HEADER='"panda_model.h"' \
	  -DBENCH_TABLE=drm_model_panda $(BENCH_DIR)/bench_gradient.c $(BENCH_RT_SRCS) $(BENCH_GRAD_DIR)/panda/*.c -lm \
	  -o $(BENCH_GRAD_DIR)/bench_panda && \
	$(call bench_record,bench-gradient,BENCH_GRADIENT_ARGS) -- $(BENCH_GRAD_HUM) $(BENCH_GRAD_PANDA)

$(BENCH_GRAD_DIR)/bench_humanoid_r_toe: $(BENCH_GRAD_SRCS) $(wildcard $(BENCH_PFX)generated/humanoid_r_toe/*)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(BENCH_PFX)generated/humanoid_r_toe \
	  -DBENCH_HEADER='"humanoid_r_toe_model.h"' -DBENCH_TABLE=drm_model_humanoid_r_toe $(BENCH_DIR)/bench_gradient.c \
	  $(BENCH_RT_SRCS) $(BENCH_PFX)generated/humanoid_r_toe/*.c -lm -o $@

# ---- bench-load: a URDF to a model, Model.from_urdf against pinocchio.buildModelFromUrdf ---------
# bench/bench_load.py on example-robot-data's URDFs, interleaved, in one process; writes
# bench/bin/load.json. Skipped, with the reason, without Pinocchio's Python bindings or
# example-robot-data. Knob: BENCH_LOAD_ARGS (e.g. --rounds 5).
BENCH_LOAD_ARGS ?=
BENCH_LOAD_CMD = $(call bench_q,$(PY) -m bench.bench_load --json $(abspath $(BENCH_DIR)/bin/load.json) $(BENCH_LOAD_ARGS))
bench-load:
	@$(call bench_record,bench-load,BENCH_LOAD_ARGS) --data bench/bin/load.json -- $(BENCH_LOAD_CMD)

.DEFAULT_GOAL := $(BENCH_SAVED_DEFAULT_GOAL)
