# mk/fuzz.mk: libFuzzer harnesses for every public C entry point (included by the Makefile).
#
#   make fuzz         every harness for FUZZ_SECONDS (default 60 s each: 6 min in all)
#   make fuzz-ci      every harness for 12 s (about a minute in all): what CI runs
#   make fuzz-corpus  replay the committed seed corpus only (seconds)
#
# Harnesses are built by clang with -fsanitize=fuzzer,address,undefined (libFuzzer's runtime is
# Debian's libclang-rt-14-dev; scripts/setup.sh installs it). Each reads the committed seeds in
# fuzz/corpus/<harness>/ and writes what it discovers to build/fuzz/corpus/<harness>/, so a run
# never touches the committed corpus; a crash leaves its input in build/fuzz/artifacts/.

FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 60
FUZZ_DIR     := build/fuzz
FUZZ_FLAGS   := -std=c99 -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined \
                -fno-sanitize-recover=all -Wall -Wextra -pedantic
FUZZ_HARNESSES := fuzz_linalg fuzz_measures fuzz_tree fuzz_model fuzz_map fuzz_walker
FUZZ_BINS    := $(addprefix $(FUZZ_DIR)/,$(FUZZ_HARNESSES))
FUZZ_OPTS    := -timeout=10 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1

.PHONY: fuzz fuzz-ci fuzz-corpus fuzz-build FORCE

fuzz-build: $(FUZZ_BINS)

# the list of generated models, rewritten only when it changes
$(FUZZ_DIR)/fuzz_models.h: FORCE
	@mkdir -p $(@D)
	@{ echo '/* written by mk/fuzz.mk: every generated model, and the walker tables */'; \
	  for m in $(notdir $(MODEL_DIRS)); do echo "#include \"$${m}_model.h\""; done; \
	  printf '#define FUZZ_MODELS'; for m in $(notdir $(MODEL_DIRS)); do printf ' &drm_model_%s,' $$m; done; \
	  echo; \
	  for m in $(notdir $(MODEL_DIRS)); do test -f generated/$$m/$${m}_walker.h && echo "#include \"$${m}_walker.h\""; done; \
	  printf '#define FUZZ_WALKER_MODELS'; for m in $(notdir $(MODEL_DIRS)); do test -f generated/$$m/$${m}_walker.h && printf ' &drm_walker_model_%s,' $$m; done; \
	  echo; } > $@.tmp
	@cmp -s $@.tmp $@ || mv $@.tmp $@; rm -f $@.tmp

FUZZ_DEPS := fuzz/fuzz_common.h $(RUNTIME_SRC) $(wildcard runtime/*.h)

$(FUZZ_DIR)/fuzz_linalg $(FUZZ_DIR)/fuzz_measures $(FUZZ_DIR)/fuzz_tree: $(FUZZ_DIR)/%: fuzz/%.c $(FUZZ_DEPS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -Iruntime $< $(RUNTIME_SRC) -lm -o $@

# the generated kernels: under ASan + UBSan but without coverage (straight-line code) and at -O0
# (the humanoids' megabyte files take a minute each to optimise), compiled once for all harnesses
FUZZ_GEN_OBJ := $(patsubst %.c,$(FUZZ_DIR)/obj/%.o,$(GEN_SRC))
$(FUZZ_DIR)/obj/generated/%.o: generated/%.c $(wildcard runtime/*.h) $(wildcard generated/*/*.h)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=c99 -O0 -g -fsanitize=address,undefined -fno-sanitize-recover=all -Wno-unused-parameter \
	  $(INCLUDES) -c $< -o $@

$(FUZZ_DIR)/fuzz_model $(FUZZ_DIR)/fuzz_map $(FUZZ_DIR)/fuzz_walker: $(FUZZ_DIR)/%: fuzz/%.c $(FUZZ_DEPS) $(FUZZ_GEN_OBJ) $(FUZZ_DIR)/fuzz_models.h
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(INCLUDES) -I$(FUZZ_DIR) $< $(RUNTIME_SRC) $(FUZZ_GEN_OBJ) -lm -o $@

# run every harness for $(1) seconds
define fuzz_run
	@mkdir -p $(FUZZ_DIR)/artifacts
	@for h in $(FUZZ_HARNESSES); do \
	  mkdir -p $(FUZZ_DIR)/corpus/$$h; \
	  echo "== $$h ($(1) s)"; \
	  $(FUZZ_DIR)/$$h $(FUZZ_OPTS) -max_total_time=$(1) -artifact_prefix=$(FUZZ_DIR)/artifacts/$$h- \
	    $(FUZZ_DIR)/corpus/$$h fuzz/corpus/$$h 2>$(FUZZ_DIR)/$$h.log || { tail -40 $(FUZZ_DIR)/$$h.log; exit 1; }; \
	  grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' $(FUZZ_DIR)/$$h.log | tr '\n' ' '; echo; \
	done; echo "fuzz: no crash, no hang, no leak"
endef

fuzz: $(FUZZ_BINS)
	$(call fuzz_run,$(FUZZ_SECONDS))

fuzz-ci: $(FUZZ_BINS)
	$(call fuzz_run,12)

fuzz-corpus: $(FUZZ_BINS)
	@for h in $(FUZZ_HARNESSES); do \
	  $(FUZZ_DIR)/$$h -runs=0 fuzz/corpus/$$h 2>$(FUZZ_DIR)/$$h.log || { tail -40 $(FUZZ_DIR)/$$h.log; exit 1; }; \
	done; echo "fuzz-corpus: the seed corpus replays clean"
