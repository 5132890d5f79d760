# mk/lib.mk: the C library for controller engineers (included by the top-level Makefile).
#
#   make lib                      build/lib/libdrm.a and build/lib/libdrm.so (runtime + every
#                                 generated model with a manifest.json), position-independent
#   make install PREFIX=/opt/drm  public headers -> PREFIX/include/drm/, libraries -> PREFIX/lib,
#                                 pkg-config file -> PREFIX/lib/pkgconfig/drm.pc, manifests ->
#                                 PREFIX/share/drm/<model>/manifest.json
#   make ctest-threads            one model from several threads == a serial run (pthreads)
#   make ctest-tsan               the same under -fsanitize=thread
#
# Uses MODEL_DIRS, RUNTIME_SRC, INCLUDES, STRICT and GENFLAGS from the Makefile.

PREFIX     ?= /usr/local
DESTDIR    ?=
LIB_VERSION := 0.1.0
LIB_SOMAJOR := 0
LIB_DIR    := build/lib
LIB_OBJDIR := $(LIB_DIR)/obj
LIB_CFLAGS := -O2 -fPIC

LIB_RUNTIME_OBJ := $(patsubst %.c,$(LIB_OBJDIR)/%.o,$(RUNTIME_SRC))
LIB_GEN_OBJ     := $(patsubst %.c,$(LIB_OBJDIR)/%.o,$(GEN_SRC))
LIB_OBJ         := $(LIB_RUNTIME_OBJ) $(LIB_GEN_OBJ)
LIB_MODELS      := $(notdir $(MODEL_DIRS))
# every public runtime header (drm.h, drm_model.h, walker.h, ...; not the internal ones), each
# model's two and the walker tables'
LIB_HEADERS     := $(filter-out runtime/internal.h runtime/walker_internal.h,$(wildcard runtime/*.h)) \
                   $(foreach d,$(MODEL_DIRS),$(d)/$(notdir $(d)).h $(d)/$(notdir $(d))_model.h) \
                   $(wildcard $(addsuffix /*_walker.h,$(MODEL_DIRS)))
LIB_STATIC      := $(LIB_DIR)/libdrm.a
LIB_SHARED_REAL := $(LIB_DIR)/libdrm.so.$(LIB_VERSION)
LIB_SHARED      := $(LIB_DIR)/libdrm.so

.PHONY: lib install uninstall ctest-threads ctest-tsan

lib: $(LIB_STATIC) $(LIB_SHARED)

# the runtime at the project's strict flags; CasADi's files with the one relaxation
$(LIB_OBJDIR)/runtime/%.o: runtime/%.c $(wildcard runtime/*.h)
	@mkdir -p $(@D)
	$(CC) $(STRICT) $(LIB_CFLAGS) $(INCLUDES) -c $< -o $@

$(LIB_OBJDIR)/generated/%.o: generated/%.c $(wildcard runtime/*.h) $(wildcard generated/*/*.h)
	@mkdir -p $(@D)
	$(CC) $(GENFLAGS) $(LIB_CFLAGS) $(INCLUDES) -c $< -o $@

$(LIB_STATIC): $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

# soname libdrm.so.0: distinct from the graphics stack's libdrm.so.2 that many systems carry
$(LIB_SHARED_REAL): $(LIB_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,libdrm.so.$(LIB_SOMAJOR) -o $@ $^ -lm

$(LIB_SHARED): $(LIB_SHARED_REAL)
	ln -sf libdrm.so.$(LIB_VERSION) $(LIB_DIR)/libdrm.so.$(LIB_SOMAJOR)
	ln -sf libdrm.so.$(LIB_VERSION) $@

# PREFIX/include/drm/drm.h is also where Linux's UAPI header lives (/usr/include/drm/drm.h, from
# linux-libc-dev): never overwrite a drm.h that is not ours
LIB_INC := $(DESTDIR)$(PREFIX)/include/drm
LIB_LIB := $(DESTDIR)$(PREFIX)/lib
install: lib
	@if [ -f "$(LIB_INC)/drm.h" ] && ! grep -q 'manipulability measures' "$(LIB_INC)/drm.h"; then \
	  echo "install: $(LIB_INC)/drm.h exists and is not this library's (Linux's UAPI header?); choose another PREFIX" >&2; \
	  exit 1; fi
	install -d "$(LIB_INC)" "$(LIB_LIB)/pkgconfig"
	install -m 644 $(LIB_HEADERS) "$(LIB_INC)/"
	install -m 644 $(LIB_STATIC) "$(LIB_LIB)/"
	install -m 755 $(LIB_SHARED_REAL) "$(LIB_LIB)/"
	ln -sf libdrm.so.$(LIB_VERSION) "$(LIB_LIB)/libdrm.so.$(LIB_SOMAJOR)"
	ln -sf libdrm.so.$(LIB_VERSION) "$(LIB_LIB)/libdrm.so"
	@for m in $(LIB_MODELS); do \
	  install -d "$(DESTDIR)$(PREFIX)/share/drm/$$m" && \
	  install -m 644 generated/$$m/manifest.json "$(DESTDIR)$(PREFIX)/share/drm/$$m/" || exit 1; done
	@{ echo 'prefix=$(PREFIX)'; \
	  echo 'includedir=$${prefix}/include'; \
	  echo 'libdir=$${prefix}/lib'; \
	  echo 'models=$(LIB_MODELS)'; \
	  echo ''; \
	  echo 'Name: drm'; \
	  echo 'Description: dynamic reconfiguration manipulability: generated model kernels and the C99 runtime'; \
	  echo 'Version: $(LIB_VERSION)'; \
	  echo 'Cflags: -I$${includedir}/drm'; \
	  echo 'Libs: -L$${libdir} -Wl,-rpath,$${libdir} -ldrm -lm'; \
	} > "$(LIB_LIB)/pkgconfig/drm.pc"
	@echo "install: libdrm $(LIB_VERSION) (models: $(LIB_MODELS)) under $(DESTDIR)$(PREFIX)"

uninstall:
	rm -f $(foreach h,$(notdir $(LIB_HEADERS)),"$(LIB_INC)/$(h)")
	rm -f "$(LIB_LIB)/libdrm.a" "$(LIB_LIB)/libdrm.so" "$(LIB_LIB)/libdrm.so.$(LIB_SOMAJOR)" \
	      "$(LIB_LIB)/libdrm.so.$(LIB_VERSION)" "$(LIB_LIB)/pkgconfig/drm.pc"
	rm -rf $(foreach m,$(LIB_MODELS),"$(DESTDIR)$(PREFIX)/share/drm/$(m)")
	-rmdir "$(LIB_INC)" "$(DESTDIR)$(PREFIX)/share/drm" 2>/dev/null

# ---- threads ---------------------------------------------------------------------------------
# the arm's two tables are enough to show it, and compile in seconds
THREADS_GEN  := $(wildcard generated/manipulator/*.c generated/manipulator_paper/*.c)
THREADS_INC  := -Iruntime -Igenerated/manipulator -Igenerated/manipulator_paper
THREADS_DEPS := runtime/tests/test_threads.c $(RUNTIME_SRC) $(THREADS_GEN) $(wildcard runtime/*.h)
TSAN := -fsanitize=thread -fno-omit-frame-pointer

$(TEST_BIN)/test_threads: $(THREADS_DEPS)
	@mkdir -p $(TEST_BIN)
	$(CC) $(STRICT) -O2 -g -pthread $(THREADS_INC) -c runtime/tests/test_threads.c -o $(TEST_BIN)/test_threads.o
	$(CC) $(GENFLAGS) -O2 -g -pthread $(THREADS_INC) $(RUNTIME_SRC) $(THREADS_GEN) $(TEST_BIN)/test_threads.o -lm -o $@

$(TEST_BIN)/test_threads_tsan: $(THREADS_DEPS)
	@mkdir -p $(TEST_BIN)
	$(CC) $(GENFLAGS) -O1 -g -pthread $(TSAN) $(THREADS_INC) $(RUNTIME_SRC) $(THREADS_GEN) runtime/tests/test_threads.c -lm -o $@

ctest-threads: $(TEST_BIN)/test_threads
	$(TEST_BIN)/test_threads

ctest-tsan: $(TEST_BIN)/test_threads_tsan
	TSAN_OPTIONS=halt_on_error=1 $(TEST_BIN)/test_threads_tsan
