# bench/bench.mk: `make bench` (include from the top-level Makefile: `include bench/bench.mk`,
# or run alone: `make -f bench/bench.mk bench`).
#
# Builds bench/bin/bench_kernels from the C sources directly (runtime/*.c and the generated models
# in BENCH_MODELS, one object each under bench/bin/obj/), runs it for each model in
# BENCH_KERNEL_MODELS, then runs the Python sweep bench (C sweep vs numpy) with $(PY).
#
# `make bench-profile`: bench/profile_kernels.py counts instructions and simulated cache misses of
# every kernel call under valgrind's callgrind, for BENCH_PROFILE_MODELS (default manipulator
# humanoid_r_toe).
#
# Knobs: PY (default .venv/bin/python), CC, BENCH_KERNEL_MODELS (models timed; default
# manipulator), BENCH_MODELS (models compiled in; default the timed ones, e.g. "manipulator
# humanoid_l_flat"), BENCH_KERNEL_ARGS (e.g. --reps 9 --ms 20), BENCH_PY_ARGS (e.g. --step 2).
#
# `make bench-humanoid` (part of `make bench`, run first): bench/bin/bench_pinocchio, one C++
# program linking the generated humanoid C (compiled with $(CC)) and Pinocchio's C++ library from
# the `pin` wheel's cmeel prefix, checks M, h, g and every point's J against Pinocchio on the
# exported URDF, then times both, interleaved. It is skipped (exit 0, with the reason) when
# Pinocchio's C++ headers or libraries, or Eigen's headers (`cmeel-eigen`) or urdfdom's
# (`cmeel-urdfdom-headers`), are not in the prefix. Knobs: BENCH_HUMANOID_MODELS (default
# humanoid_r_toe; any of humanoid_r_toe humanoid_r_flat humanoid_r_ext), BENCH_HUMANOID_ARGS
# (e.g. --reps 21 --ms 20), CXX, BENCH_PIN_CXXFLAGS (default -O3 -DNDEBUG), BENCH_PIN_INSTANTIATION
# (0, the default: Pinocchio's algorithms compiled from its headers into the program; 1: called
# in the wheel's libpinocchio_default.so), BENCH_PIN_PREFIX (default <PY's site-packages>/cmeel.prefix).
#
# `make bench-walker` (part of `make bench`, run last): bench/bin/bench_walker (C: runtime/*.c and
# generated/humanoid_r_ext, compiled at BENCH_CFLAGS) times runtime/walker.c: the default walk's
# control period and real-time factor, one 1 ms time step with the contacts, and the three-gain
# study; bench/bench_walker_mujoco.py runs it and times MuJoCo's mj_step on
# generated/humanoid_r_ext/humanoid_r_ext.urdf with a floor and the six foot contact points as
# small spheres (Euler, 1 ms), interleaved with the C step timing, prints one table and writes
# bench/bin/walker.json. Without mujoco in PY it prints our figures alone. Knob: BENCH_WALKER_ARGS
# (bench_walker_mujoco.py's, e.g. --rounds 15 --max-time 60).

BENCH_DIR := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
BENCH_ROOT := $(patsubst %/,%,$(dir $(BENCH_DIR)))
# "" when included from the repository's root, else "<root>/" (make drops leading "./")
BENCH_PFX := $(if $(filter .,$(BENCH_ROOT)),,$(BENCH_ROOT)/)
# including this file must not make `bench` the default goal of the includer
BENCH_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

PY ?= .venv/bin/python
BENCH_KERNEL_MODELS ?= manipulator
BENCH_MODELS ?= $(BENCH_KERNEL_MODELS)
BENCH_KERNEL_ARGS ?=
BENCH_PY_ARGS ?=
BENCH_CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic
# CasADi's emitted kernels leave iw, w and mem unused
BENCH_GEN_CFLAGS ?= $(BENCH_CFLAGS) -Wno-unused-parameter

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


.PHONY: bench-tree bench-tree-run
.PHONY: bench bench-kernels bench-sweep bench-force bench-humanoid bench-humanoid-run bench-scaling bench-scaling-run bench-walker bench-profile bench-python

bench: bench-humanoid bench-scaling bench-tree bench-kernels bench-profile bench-sweep bench-walker bench-python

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

bench-kernels: $(BENCH_BIN)
	@for m in $(BENCH_KERNEL_MODELS); do $(BENCH_BIN) $$m $(BENCH_KERNEL_ARGS) || exit 1; echo; done

bench-sweep:
	cd $(BENCH_ROOT) && $(PY) -m bench.bench_manipulator $(BENCH_PY_ARGS)

# the 4-link map's C loop alone (no Python, no numpy; not part of `make bench`, whose sweep row
# times the same loop end to end against numpy): bench/bin/bench_map [runs]; for profiling,
# `valgrind --tool=callgrind bench/bin/bench_map 3`
BENCH_MAP_BIN := $(BENCH_DIR)/bin/bench_map
$(BENCH_MAP_BIN): $(BENCH_DIR)/bench_map.c $(BENCH_RT_SRCS) $(wildcard $(BENCH_PFX)runtime/*.h) \
		$(wildcard $(BENCH_PFX)generated/manipulator/*.c) $(wildcard $(BENCH_PFX)generated/manipulator/*.h)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -D_POSIX_C_SOURCE=199309L -I$(BENCH_PFX)runtime -I$(BENCH_PFX)generated/manipulator \
	  $(BENCH_RT_SRCS) $(wildcard $(BENCH_PFX)generated/manipulator/*.c) $< -lm -o $@
bench-map: $(BENCH_MAP_BIN)
	$(BENCH_MAP_BIN) $(BENCH_MAP_ARGS)
.PHONY: bench-map

# the chunked runner (issue 16): throughput on 0, 1 and 2 local Dask workers, per-chunk overhead
# (bench/README.md, "bench_cluster.py"); not part of `make bench` (it starts clusters)
bench-cluster: develop
	cd $(BENCH_ROOT) && $(PY) bench/bench_cluster.py $(BENCH_CLUSTER_ARGS)

# instruction and simulated cache-miss counts per kernel call (valgrind's callgrind; no timing):
# bench/profile_kernels.py, for each of BENCH_PROFILE_MODELS
BENCH_PROFILE_MODELS ?= manipulator humanoid_r_toe
bench-profile:
	@command -v valgrind >/dev/null || { echo "bench-profile: skipped: valgrind is not installed"; exit 0; }; \
	for m in $(BENCH_PROFILE_MODELS); do (cd $(BENCH_ROOT) && $(PY) -m bench.profile_kernels --model $$m) || exit 1; echo; done

# ---- bench-humanoid: the generated humanoid kernels against Pinocchio's C++ API ----------------
BENCH_HUMANOID_MODELS ?= humanoid_r_toe
BENCH_HUMANOID_ARGS ?=
BENCH_PIN_CXXFLAGS ?= -O3 -DNDEBUG -std=c++17 -Wall -Wextra
# 0: Pinocchio's algorithms compiled here from its headers at BENCH_PIN_CXXFLAGS (the faster Pinocchio
# on this machine); 1: the wheel's explicit instantiations in libpinocchio_default.so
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

# skip (exit 0) with the reason when Pinocchio's C++ side is not installed; else build and run
bench-humanoid:
	@prefix='$(BENCH_PIN_PREFIX)'; \
	if [ -z "$$prefix" ] || [ ! -d "$$prefix" ]; then \
	  echo "bench-humanoid: skipped: no cmeel prefix (the pin wheel's) for $(PY)$${prefix:+ at $$prefix}"; exit 0; fi; \
	for f in $(BENCH_PIN_NEEDS); do [ -f "$$prefix/$$f" ] && continue; \
	  case $$f in *eigen3*) pkg=cmeel-eigen;; *urdfdom*) pkg=cmeel-urdfdom-headers;; *boost*) pkg=cmeel-boost;; \
	    *) pkg="libpinocchio (with pin)";; esac; \
	  echo "bench-humanoid: skipped: Pinocchio's C++ API needs $$prefix/$$f, from the pip package $$pkg" \
	    "(e.g. $(PY) -m pip install cmeel-eigen cmeel-urdfdom-headers)"; exit 0; done; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-humanoid-run BENCH_PIN_PREFIX="$$prefix"

bench-humanoid-run: $(BENCH_PIN_BIN) $(BENCH_HUM_PTS)
	@for m in $(BENCH_HUMANOID_MODELS); do \
	  $(BENCH_PIN_BIN) $$m --urdf $(BENCH_PFX)generated/$$m/$$m.urdf --points $(BENCH_PIN_PTSDIR)/$$m.points \
	    $(BENCH_HUMANOID_ARGS) || exit 1; echo; done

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

# ---- bench-scaling: ns against nv for robots across sizes, ours and Pinocchio's (issue 14) -------
# bench/bench_scaling.py generates the out-of-tree robots under bench/bin/scaling/ (codegen's
# defaults: iCub and Talos looped), compiles what changed, links them with bench_pinocchio's
# Pinocchio object, prints the table and writes bench/bin/scaling.png.
# Knob: BENCH_SCALING_ARGS (e.g. --robots double_pendulum,ur5,panda --reps 9 --ms 10).
BENCH_SCALING_ARGS ?=
bench-scaling:
	@prefix='$(BENCH_PIN_PREFIX)'; \
	if [ -z "$$prefix" ] || [ ! -d "$$prefix" ]; then \
	  echo "bench-scaling: skipped: no cmeel prefix (the pin wheel's) for $(PY)"; exit 0; fi; \
	for f in $(BENCH_PIN_NEEDS); do [ -f "$$prefix/$$f" ] && continue; \
	  echo "bench-scaling: skipped: Pinocchio's C++ API needs $$prefix/$$f (see bench-humanoid)"; exit 0; done; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-scaling-run BENCH_PIN_PREFIX="$$prefix"

bench-scaling-run: $(BENCH_PIN_OBJ) $(BENCH_RT_OBJS)
	cd $(BENCH_ROOT) && $(PY) -m bench.bench_scaling --pin-obj $(abspath $(BENCH_PIN_OBJ)) \
	  --rt-objs "$(abspath $(BENCH_RT_OBJS))" --pin-libs "$(BENCH_PIN_LIBS)" --cxx $(CXX) --cc $(CC) $(BENCH_SCALING_ARGS)

# ---- bench-tree: runtime/tree.c's looped CRBA and RNEA against the straight-line kernels and Pinocchio --
# bench/bench_tree.py writes each robot's tree table (codegen/tree.py) under bench/bin/tree/, links
# the straight-line models that bench-scaling's cache holds (bench/bin/scaling/obj/) and times all
# three, interleaved. Not part of `make bench`. Knob: BENCH_TREE_ARGS (e.g. --robots ur5,panda --reps 9).
BENCH_TREE_ARGS ?=
BENCH_TREE_OBJ := $(BENCH_OBJDIR)/bench_tree.o
$(BENCH_TREE_OBJ): $(BENCH_DIR)/bench_tree.cpp $(wildcard $(BENCH_PFX)runtime/*.h) $(BENCH_PIN_FLAGSTAMP)
	@mkdir -p $(@D)
	$(CXX) $(BENCH_PIN_CXXFLAGS) $(BENCH_PIN_DEFS) $(BENCH_PIN_INCS) -c $< -o $@

bench-tree:
	@prefix='$(BENCH_PIN_PREFIX)'; \
	if [ -z "$$prefix" ] || [ ! -d "$$prefix" ]; then \
	  echo "bench-tree: skipped: no cmeel prefix (the pin wheel's) for $(PY)"; exit 0; fi; \
	for f in $(BENCH_PIN_NEEDS); do [ -f "$$prefix/$$f" ] && continue; \
	  echo "bench-tree: skipped: Pinocchio's C++ API needs $$prefix/$$f (see bench-humanoid)"; exit 0; done; \
	$(MAKE) --no-print-directory -f $(BENCH_DIR)/bench.mk bench-tree-run BENCH_PIN_PREFIX="$$prefix"

bench-tree-run: $(BENCH_TREE_OBJ) $(BENCH_RT_OBJS)
	cd $(BENCH_ROOT) && $(PY) -m bench.bench_tree --pin-obj $(abspath $(BENCH_TREE_OBJ)) \
	  --rt-objs "$(abspath $(BENCH_RT_OBJS))" --pin-libs "$(BENCH_PIN_LIBS)" --cxx $(CXX) --cc $(CC) $(BENCH_TREE_ARGS)

# ---- bench-walker: runtime/walker.c's speed, and one step against MuJoCo's mj_step -------------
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

bench-walker: $(BENCH_WALKER_BIN)
	cd $(BENCH_ROOT) && $(PY) -m bench.bench_walker_mujoco --bin $(abspath $(BENCH_WALKER_BIN)) \
	  --out $(abspath $(BENCH_DIR)/bin/walker.json) $(BENCH_WALKER_ARGS)

# ---- bench-python: the Python API per call against Pinocchio's Python bindings and the bare C -----
# bench/bin/bench_kernels_humanoid: bench_kernels.c with humanoid_r_toe compiled in (the C column);
# bench/bench_python.py times ours (single and batched) and Pinocchio's, interleaved with runs of it.
# Knob: BENCH_PYTHON_ARGS (e.g. --rounds 15 --ms 40 --batch 2000).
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

bench-python: $(BENCH_PYC_BIN)
	cd $(BENCH_ROOT) && $(PY) -m bench.bench_python --c-bin $(abspath $(BENCH_PYC_BIN)) \
	  --out $(abspath $(BENCH_DIR)/bin/python.json) $(BENCH_PYTHON_ARGS)

# `make bench-gradient` (part of `make bench`): bench/bin/gradient/bench_<m> (bench_gradient.c with
# runtime/*.c and one model) times drm_measure_gradient's exact methods against its central
# differences, interleaved, best of 9 rounds: on humanoid_r_toe (knee_s's DRMM under the head's
# task) and on Panda (panda_link4's under panda_hand's), generated here by python -m codegen from
# example-robot-data's panda.urdf (skipped, with the reason, when that package is missing).
BENCH_GRAD_DIR := $(BENCH_DIR)/bin/gradient
BENCH_GRAD_SRCS := $(BENCH_DIR)/bench_gradient.c $(BENCH_RT_SRCS) $(wildcard $(BENCH_PFX)runtime/*.h)
.PHONY: bench-gradient
bench: bench-gradient
bench-gradient: $(BENCH_GRAD_DIR)/bench_humanoid_r_toe
	$(BENCH_GRAD_DIR)/bench_humanoid_r_toe knee_s head xyz
	@R=$$(PYTHONPATH=tests $(PY) -c "from oracles.pinocchio import robots_dir; print(robots_dir() or '')"); \
	if test -z "$$R"; then echo "bench-gradient: example-robot-data is not installed: no Panda row"; exit 0; fi; \
	$(PY) -m codegen --urdf $$R/panda_description/urdf/panda.urdf --out $(BENCH_GRAD_DIR)/panda >/dev/null && \
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(BENCH_GRAD_DIR)/panda -DBENCH_HEADER='"panda_model.h"' \
	  -DBENCH_TABLE=drm_model_panda $(BENCH_DIR)/bench_gradient.c $(BENCH_RT_SRCS) $(BENCH_GRAD_DIR)/panda/*.c -lm \
	  -o $(BENCH_GRAD_DIR)/bench_panda && \
	$(BENCH_GRAD_DIR)/bench_panda panda_link4 panda_hand xyz

$(BENCH_GRAD_DIR)/bench_humanoid_r_toe: $(BENCH_GRAD_SRCS) $(wildcard $(BENCH_PFX)generated/humanoid_r_toe/*)
	@mkdir -p $(@D)
	$(CC) $(BENCH_GEN_CFLAGS) -I$(BENCH_PFX)runtime -I$(BENCH_PFX)generated/humanoid_r_toe \
	  -DBENCH_HEADER='"humanoid_r_toe_model.h"' -DBENCH_TABLE=drm_model_humanoid_r_toe $(BENCH_DIR)/bench_gradient.c \
	  $(BENCH_RT_SRCS) $(BENCH_PFX)generated/humanoid_r_toe/*.c -lm -o $@

.DEFAULT_GOAL := $(BENCH_SAVED_DEFAULT_GOAL)

