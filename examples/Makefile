# examples/Makefile: the embedding examples, built with plain cc against an installed
# libdrmkernels (CMakeLists.txt here builds them with CMake's find_package).
#
#   make install PREFIX=/tmp/drm              (from the top of the repository)
#   make -C examples PREFIX=/tmp/drm          builds visual_lifting, nullspace_drmm and nullspace_drmm_exact
#   make -C examples PREFIX=/tmp/drm run      builds and runs both
#
# Linked statically ($(PREFIX)/lib/libdrmkernels.a), so they run without LD_LIBRARY_PATH and without
# Python. The humanoid for visual_lifting is the installed model with a point named "head" and
# 18 coordinates (the paper's), else any with a "head"; override with HUMANOID=<model>.

PREFIX  ?= /usr/local
CC      ?= cc
CFLAGS  ?= -std=c99 -O2 -Wall -Wextra -pedantic
# the headers are <drmkernels/drm.h>, <drmkernels/<model>_model.h>: -I the include root, not its
# drmkernels/ (whose drm.h would then be whichever drm.h came first: libdrm has one too)
DRM_CFLAGS := -I$(PREFIX)/include
DRM_LIBS   := $(PREFIX)/lib/libdrmkernels.a -lm
MANIFESTS  := $(wildcard $(PREFIX)/share/drmkernels/*/manifest.json)
HUMANOID ?= $(notdir $(patsubst %/,%,$(dir $(firstword \
              $(shell grep -l '"name": "head"' /dev/null $(MANIFESTS) | xargs -r grep -l '"nv": 18,') \
              $(shell grep -l '"name": "head"' /dev/null $(MANIFESTS))))))

BINS := nullspace_drmm nullspace_drmm_exact $(if $(HUMANOID),visual_lifting)

.PHONY: all run clean
all: $(BINS)
ifeq ($(HUMANOID),)
	@echo "examples: no installed model has a point named head: visual_lifting not built" >&2
endif

nullspace_drmm: nullspace_drmm.c
	$(CC) $(CFLAGS) $(DRM_CFLAGS) $< $(DRM_LIBS) -o $@

nullspace_drmm_exact: nullspace_drmm_exact.c
	$(CC) $(CFLAGS) $(DRM_CFLAGS) $< $(DRM_LIBS) -o $@

visual_lifting: visual_lifting.c
	$(CC) $(CFLAGS) -DDRM_EXAMPLE_MODEL=$(HUMANOID) $(DRM_CFLAGS) $< $(DRM_LIBS) -o $@

run: all
	./nullspace_drmm
	./nullspace_drmm_exact
	$(if $(HUMANOID),./visual_lifting)

clean:
	rm -f nullspace_drmm visual_lifting
