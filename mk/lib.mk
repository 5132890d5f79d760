# mk/lib.mk: the C library for controller engineers (included by the top-level Makefile).
#
#   make lib                      build/lib/libdrmkernels.a and build/lib/libdrmkernels.so (runtime
#                                 + every generated model with a manifest.json), position-independent
#   make install PREFIX=/opt/drm  under PREFIX (default /usr/local; DESTDIR is honoured):
#                                   include/drmkernels/         public headers: #include <drmkernels/drm.h>
#                                                               (all of them), or a part: linalg.h, ...
#                                   lib/libdrmkernels.a, lib/libdrmkernels.so -> .so.0 -> .so.0.1.0
#                                   lib/pkgconfig/drmkernels.pc pkg-config module drmkernels
#                                   lib/cmake/DrmKernels/       find_package(DrmKernels CONFIG)
#                                   share/drmkernels/<model>/manifest.json
#   make uninstall                removes exactly those
#   make uninstall-old-names      removes what an install before the rename left (libdrm.*, drm.pc,
#                                 include/drm/, share/drm/), file by file and only what is provably ours
#   make ctest-threads            one model from several threads == a serial run (pthreads)
#   make ctest-tsan               the same under -fsanitize=thread
#
# Why drmkernels and not drm: libdrm (the Direct Rendering Manager library that Mesa needs) owns
# libdrm.so, libdrm.pc, -ldrm and include/libdrm/drm.h, and Linux's UAPI headers own
# include/drm/drm.h. Every file installed here has drmkernels (DrmKernels) in its path, so an
# install can neither overwrite nor shadow theirs (tests/project/test_examples.py installs over fakes of
# them). The headers keep their names inside include/drmkernels/ and are included as
# <drmkernels/drm.h>, with -I PREFIX/include only: "drm.h" through -I .../drmkernels would be
# whichever drm.h came first on the include path of a program that also uses libdrm.
#
# Uses MODEL_DIRS, RUNTIME_SRC, INCLUDES, STRICT and GENFLAGS from the Makefile.

PREFIX     ?= /usr/local
DESTDIR    ?=
LIB_NAME   := drmkernels
LIB_CMAKE  := DrmKernels
LIB_VERSION := 0.1.0
LIB_SOMAJOR := 0
LIB_DIR    := build/lib
LIB_OBJDIR := $(LIB_DIR)/obj
LIB_CFLAGS := -O2 -fPIC

LIB_RUNTIME_OBJ := $(patsubst %.c,$(LIB_OBJDIR)/%.o,$(RUNTIME_SRC))
LIB_GEN_OBJ     := $(patsubst %.c,$(LIB_OBJDIR)/%.o,$(GEN_SRC))
LIB_OBJ         := $(LIB_RUNTIME_OBJ) $(LIB_GEN_OBJ)
LIB_MODELS      := $(notdir $(MODEL_DIRS))
# every public runtime header (the umbrella drm.h and the parts it includes: status.h, drm_model.h,
# linalg.h, measures.h, map.h, gradient.h, climb.h, tree.h, walker.h; not the internal ones), each
# model's two and the walker tables'
LIB_HEADERS     := $(filter-out runtime/internal.h runtime/walker_internal.h,$(wildcard runtime/*.h)) \
                   $(foreach d,$(MODEL_DIRS),$(d)/$(notdir $(d)).h $(d)/$(notdir $(d))_model.h) \
                   $(wildcard $(addsuffix /*_walker.h,$(MODEL_DIRS)))
LIB_A           := lib$(LIB_NAME).a
LIB_SO          := lib$(LIB_NAME).so
LIB_SONAME      := $(LIB_SO).$(LIB_SOMAJOR)
LIB_SO_REAL     := $(LIB_SO).$(LIB_VERSION)
LIB_STATIC      := $(LIB_DIR)/$(LIB_A)
LIB_SHARED_REAL := $(LIB_DIR)/$(LIB_SO_REAL)
LIB_SHARED      := $(LIB_DIR)/$(LIB_SO)
# the CMake package refuses a consumer of another pointer size, as CMake's own version files do
LIB_PTR_SIZE    = $(shell echo | $(CC) -dM -E - | sed -n 's/^\#define __SIZEOF_POINTER__ //p')

LIB_CMAKE_FILES := $(LIB_DIR)/cmake/$(LIB_CMAKE)Config.cmake $(LIB_DIR)/cmake/$(LIB_CMAKE)ConfigVersion.cmake

.PHONY: lib install uninstall uninstall-old-names ctest-threads ctest-tsan

lib: $(LIB_STATIC) $(LIB_SHARED) $(LIB_CMAKE_FILES)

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

$(LIB_SHARED_REAL): $(LIB_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,$(LIB_SONAME) -o $@ $^ -lm

$(LIB_SHARED): $(LIB_SHARED_REAL)
	ln -sf $(LIB_SO_REAL) $(LIB_DIR)/$(LIB_SONAME)
	ln -sf $(LIB_SO_REAL) $@

# the CMake package: every path in it from the file's own folder, so the same two files serve any
# PREFIX, a DESTDIR staging and a moved tree; $$ is CMake's $ in these texts
define LIB_CMAKE_CONFIG
# $(LIB_CMAKE)Config.cmake for lib$(LIB_NAME) $(LIB_VERSION), written by mk/lib.mk (make lib), installed as
# PREFIX/lib/cmake/$(LIB_CMAKE)/ by make install.
#
#   find_package($(LIB_CMAKE) CONFIG REQUIRED)   # CMAKE_PREFIX_PATH=PREFIX if not a system prefix
#   target_link_libraries(app PRIVATE $(LIB_CMAKE)::$(LIB_NAME))
#   #include <drmkernels/drm.h>                  # in C or C++: the headers have extern "C" guards
#
# Targets: $(LIB_CMAKE)::$(LIB_NAME)_shared ($(LIB_SO)), $(LIB_CMAKE)::$(LIB_NAME)_static
# ($(LIB_A)), and $(LIB_CMAKE)::$(LIB_NAME), which is the shared one unless
# $(LIB_CMAKE)_USE_STATIC_LIBS is true when find_package runs.
# Variables: $(LIB_CMAKE)_INCLUDE_DIR (PREFIX/include), $(LIB_CMAKE)_MODELS (the models in the
# library, each with drm_model_<model> in <drmkernels/<model>_model.h>), $(LIB_CMAKE)_MANIFEST_DIR
# (PREFIX/share/$(LIB_NAME): <model>/manifest.json).
get_filename_component(_$(LIB_NAME)_prefix "$${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
set($(LIB_CMAKE)_INCLUDE_DIR "$${_$(LIB_NAME)_prefix}/include")
set($(LIB_CMAKE)_MANIFEST_DIR "$${_$(LIB_NAME)_prefix}/share/$(LIB_NAME)")
set($(LIB_CMAKE)_MODELS $(LIB_MODELS))

if(NOT TARGET $(LIB_CMAKE)::$(LIB_NAME)_shared)
  add_library($(LIB_CMAKE)::$(LIB_NAME)_shared SHARED IMPORTED)
  set_target_properties($(LIB_CMAKE)::$(LIB_NAME)_shared PROPERTIES
    IMPORTED_LOCATION "$${_$(LIB_NAME)_prefix}/lib/$(LIB_SO_REAL)"
    IMPORTED_SONAME "$(LIB_SONAME)"
    INTERFACE_INCLUDE_DIRECTORIES "$${_$(LIB_NAME)_prefix}/include"
    INTERFACE_LINK_LIBRARIES m)
  add_library($(LIB_CMAKE)::$(LIB_NAME)_static STATIC IMPORTED)
  set_target_properties($(LIB_CMAKE)::$(LIB_NAME)_static PROPERTIES
    IMPORTED_LOCATION "$${_$(LIB_NAME)_prefix}/lib/$(LIB_A)"
    INTERFACE_INCLUDE_DIRECTORIES "$${_$(LIB_NAME)_prefix}/include"
    INTERFACE_LINK_LIBRARIES m)
  add_library($(LIB_CMAKE)::$(LIB_NAME) INTERFACE IMPORTED)
  if($(LIB_CMAKE)_USE_STATIC_LIBS)
    set_property(TARGET $(LIB_CMAKE)::$(LIB_NAME) PROPERTY INTERFACE_LINK_LIBRARIES $(LIB_CMAKE)::$(LIB_NAME)_static)
  else()
    set_property(TARGET $(LIB_CMAKE)::$(LIB_NAME) PROPERTY INTERFACE_LINK_LIBRARIES $(LIB_CMAKE)::$(LIB_NAME)_shared)
  endif()
endif()
unset(_$(LIB_NAME)_prefix)
endef

# compatible: no version asked, or one of the same major version (the soname's) not newer than
# this; a range [min, max] that holds this version, min of the same major
define LIB_CMAKE_VERSION
# $(LIB_CMAKE)ConfigVersion.cmake, written by mk/lib.mk (make lib), installed by make install.
set(PACKAGE_VERSION "$(LIB_VERSION)")
set(PACKAGE_VERSION_COMPATIBLE FALSE)
if(PACKAGE_FIND_VERSION_RANGE)
  if(PACKAGE_FIND_VERSION_MIN_MAJOR STREQUAL "$(LIB_SOMAJOR)"
     AND NOT PACKAGE_VERSION VERSION_LESS PACKAGE_FIND_VERSION_MIN
     AND ((PACKAGE_FIND_VERSION_RANGE_MAX STREQUAL "INCLUDE" AND NOT PACKAGE_VERSION VERSION_GREATER PACKAGE_FIND_VERSION_MAX)
          OR (PACKAGE_FIND_VERSION_RANGE_MAX STREQUAL "EXCLUDE" AND PACKAGE_VERSION VERSION_LESS PACKAGE_FIND_VERSION_MAX)))
    set(PACKAGE_VERSION_COMPATIBLE TRUE)
  endif()
elseif(NOT PACKAGE_FIND_VERSION)
  set(PACKAGE_VERSION_COMPATIBLE TRUE)
elseif(PACKAGE_FIND_VERSION_MAJOR STREQUAL "$(LIB_SOMAJOR)" AND NOT PACKAGE_FIND_VERSION VERSION_GREATER PACKAGE_VERSION)
  set(PACKAGE_VERSION_COMPATIBLE TRUE)
  if(PACKAGE_FIND_VERSION VERSION_EQUAL PACKAGE_VERSION)
    set(PACKAGE_VERSION_EXACT TRUE)
  endif()
endif()
if(DEFINED CMAKE_SIZEOF_VOID_P AND NOT CMAKE_SIZEOF_VOID_P STREQUAL "$(LIB_PTR_SIZE)")
  set(PACKAGE_VERSION "$${PACKAGE_VERSION} ($(LIB_PTR_SIZE)-byte pointers)")
  set(PACKAGE_VERSION_UNSUITABLE TRUE)
endif()
endef

# $(file) is expanded before the recipe runs: the folder comes from an order-only prerequisite
$(LIB_DIR)/cmake:
	mkdir -p $@
# generated/ itself for the model list: its time changes when a model's folder comes or goes
$(LIB_DIR)/cmake/$(LIB_CMAKE)Config.cmake: mk/lib.mk generated $(wildcard generated/*/manifest.json) | $(LIB_DIR)/cmake
	$(file >$@,$(LIB_CMAKE_CONFIG))
$(LIB_DIR)/cmake/$(LIB_CMAKE)ConfigVersion.cmake: mk/lib.mk | $(LIB_DIR)/cmake
	$(file >$@,$(LIB_CMAKE_VERSION))

LIB_INC   := $(DESTDIR)$(PREFIX)/include/$(LIB_NAME)
LIB_LIB   := $(DESTDIR)$(PREFIX)/lib
LIB_PC    := $(LIB_LIB)/pkgconfig/$(LIB_NAME).pc
LIB_CMDIR := $(LIB_LIB)/cmake/$(LIB_CMAKE)
LIB_SHARE := $(DESTDIR)$(PREFIX)/share/$(LIB_NAME)
install: lib
	install -d "$(LIB_INC)" "$(LIB_LIB)/pkgconfig" "$(LIB_CMDIR)"
	install -m 644 $(LIB_HEADERS) "$(LIB_INC)/"
	install -m 644 $(LIB_STATIC) "$(LIB_LIB)/"
	install -m 755 $(LIB_SHARED_REAL) "$(LIB_LIB)/"
	ln -sf $(LIB_SO_REAL) "$(LIB_LIB)/$(LIB_SONAME)"
	ln -sf $(LIB_SO_REAL) "$(LIB_LIB)/$(LIB_SO)"
	@for m in $(LIB_MODELS); do \
	  install -d "$(LIB_SHARE)/$$m" && \
	  install -m 644 generated/$$m/manifest.json "$(LIB_SHARE)/$$m/" || exit 1; done
	@{ echo 'prefix=$(PREFIX)'; \
	  echo 'includedir=$${prefix}/include'; \
	  echo 'libdir=$${prefix}/lib'; \
	  echo 'manifestdir=$${prefix}/share/$(LIB_NAME)'; \
	  echo 'models=$(LIB_MODELS)'; \
	  echo ''; \
	  echo 'Name: $(LIB_NAME)'; \
	  echo 'Description: dynamic reconfiguration manipulability: generated model kernels and the C99 runtime'; \
	  echo 'Version: $(LIB_VERSION)'; \
	  echo 'Cflags: -I$${includedir}'; \
	  echo 'Libs: -L$${libdir} -Wl,-rpath,$${libdir} -l$(LIB_NAME) -lm'; \
	} > "$(LIB_PC)"
	install -m 644 $(LIB_CMAKE_FILES) "$(LIB_CMDIR)/"
	@echo "install: lib$(LIB_NAME) $(LIB_VERSION) (models: $(LIB_MODELS)) under $(DESTDIR)$(PREFIX)"
	@old=$$($(call LIB_OLD_FILES,echo)); [ -z "$$old" ] || \
	  echo "install: $(DESTDIR)$(PREFIX) still holds this library under its old names, which shadow the" \
	       "graphics stack's libdrm ($$(echo $$old)): make uninstall-old-names removes them" >&2

uninstall:
	rm -f $(foreach h,$(notdir $(LIB_HEADERS)),"$(LIB_INC)/$(h)")
	rm -f "$(LIB_LIB)/$(LIB_A)" "$(LIB_LIB)/$(LIB_SO)" "$(LIB_LIB)/$(LIB_SONAME)" "$(LIB_LIB)/$(LIB_SO_REAL)" "$(LIB_PC)" \
	      "$(LIB_CMDIR)/$(LIB_CMAKE)Config.cmake" "$(LIB_CMDIR)/$(LIB_CMAKE)ConfigVersion.cmake"
	rm -rf $(foreach m,$(LIB_MODELS),"$(LIB_SHARE)/$(m)")
	-rmdir "$(LIB_INC)" "$(LIB_SHARE)" "$(LIB_CMDIR)" 2>/dev/null

# an install before the rename wrote libdrm.{a,so,so.0,so.0.1.0}, drm.pc, include/drm/ and
# share/drm/: names that are libdrm's and Linux's too, so a file goes only when it is provably
# this library's (the symbol drm_drme_matrix in a binary, a symlink to the old libdrm.so.0.1.0,
# drm.h's 'manipulability measures' or the .pc's description, a manifest of one of our models).
# $(call LIB_OLD_FILES,cmd): a shell list that runs cmd on each such file
OLD_INC := $(DESTDIR)$(PREFIX)/include/drm
OLD_SHARE := $(DESTDIR)$(PREFIX)/share/drm
OLD_SO  := libdrm.so.$(LIB_VERSION)
# the headers such an install wrote: the runtime's drm.h, drm_model.h and walker.h and the models';
# the parts split out of drm.h later (map.h, status.h, ...) never went to include/drm/, so a file
# of that name there is someone else's
OLD_HEADERS := drm.h drm_model.h walker.h $(notdir $(filter-out runtime/%,$(LIB_HEADERS)))
LIB_OLD_FILES = \
  if [ -f "$(OLD_INC)/drm.h" ] && grep -q 'manipulability measures' "$(OLD_INC)/drm.h"; then \
    for h in $(OLD_HEADERS); do [ ! -f "$(OLD_INC)/$$h" ] || $(1) "$(OLD_INC)/$$h"; done; fi; \
  for f in libdrm.a $(OLD_SO); do \
    [ ! -f "$(LIB_LIB)/$$f" ] || ! grep -q drm_drme_matrix "$(LIB_LIB)/$$f" || $(1) "$(LIB_LIB)/$$f"; done; \
  for f in libdrm.so libdrm.so.$(LIB_SOMAJOR); do \
    [ "$$(readlink "$(LIB_LIB)/$$f")" != $(OLD_SO) ] || $(1) "$(LIB_LIB)/$$f"; done; \
  [ ! -f "$(LIB_LIB)/pkgconfig/drm.pc" ] || \
    ! grep -q '^Description: dynamic reconfiguration manipulability' "$(LIB_LIB)/pkgconfig/drm.pc" || \
    $(1) "$(LIB_LIB)/pkgconfig/drm.pc"; \
  for m in $(LIB_MODELS); do \
    [ ! -f "$(OLD_SHARE)/$$m/manifest.json" ] || \
      ! grep -q "\"model\": \"$$m\"" "$(OLD_SHARE)/$$m/manifest.json" || $(1) "$(OLD_SHARE)/$$m/manifest.json"; done
uninstall-old-names:
	@$(call LIB_OLD_FILES,rm -fv)
	@for m in $(LIB_MODELS); do rmdir "$(OLD_SHARE)/$$m" 2>/dev/null; done; \
	  rmdir "$(OLD_SHARE)" "$(OLD_INC)" 2>/dev/null; true

# ---- threads ---------------------------------------------------------------------------------
# the arm's two tables are enough to show it, and compile in seconds
THREADS_GEN  := $(wildcard generated/manipulator/*.c generated/manipulator_paper/*.c)
THREADS_INC  := -Iruntime -Igenerated/manipulator -Igenerated/manipulator_paper
THREADS_DEPS := runtime/tests/test_threads.c $(RUNTIME_SRC) $(THREADS_GEN) $(wildcard runtime/*.h)
TSAN := -fsanitize=thread -fno-omit-frame-pointer

# per compiler, as the cmocka tests (the Makefile's CTEST_CC): clang's run never reuses gcc's build
THREADS_BIN  := $(TEST_BIN)/threads-$(CTEST_CC)/test_threads
THREADS_TSAN := $(TEST_BIN)/tsan-$(CTEST_CC)/test_threads

$(THREADS_BIN): $(THREADS_DEPS)
	@mkdir -p $(@D)
	$(CC) $(STRICT) -O2 -g -pthread $(THREADS_INC) -c runtime/tests/test_threads.c -o $@.o
	$(CC) $(GENFLAGS) -O2 -g -pthread $(THREADS_INC) $(RUNTIME_SRC) $(THREADS_GEN) $@.o -lm -o $@

$(THREADS_TSAN): $(THREADS_DEPS)
	@mkdir -p $(@D)
	$(CC) $(GENFLAGS) -O1 -g -pthread $(TSAN) $(THREADS_INC) $(RUNTIME_SRC) $(THREADS_GEN) runtime/tests/test_threads.c -lm -o $@

ctest-threads: $(THREADS_BIN)
	$(THREADS_BIN)

ctest-tsan: $(THREADS_TSAN)
	TSAN_OPTIONS=halt_on_error=1 $(THREADS_TSAN)
