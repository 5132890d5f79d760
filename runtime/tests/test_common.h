/* test_common.h: what the cmocka tests of the runtime (runtime/tests/test_<source>.c) share: the
 * C library's and cmocka's headers, a seeded random generator, column-major products and
 * comparisons, a model's workspace, the arm's map spec and a walker at its start. Each test file
 * includes this, then the headers of what it tests. Everything here is static inline: a file
 * that does not use a helper does not warn about it. */
#ifndef DRM_TEST_COMMON_H
#define DRM_TEST_COMMON_H

#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "drm_model.h"
#include "map.h"
#include "status.h"
#if defined(__has_include)
#if __has_include("walker.h") && __has_include("humanoid_r_ext_walker.h")
#include "humanoid_r_ext_walker.h"
#include "walker.h"
#define HAVE_WALKER 1
#if __has_include("humanoid_r_free_walker.h")
#include "humanoid_r_free_walker.h"
#define HAVE_WALKER_FREE 1
#endif
#if __has_include("humanoid_r_froll_walker.h")
#include "humanoid_r_froll_walker.h"
#define HAVE_WALKER_FROLL 1
#endif
#endif
#endif

#define TOL 1e-12
#define PI 3.14159265358979323846

static inline double lcg_state_next(uint64_t *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static inline void fill_random(uint64_t *s, size_t count, double *x) {
  size_t i;
  for (i = 0; i < count; ++i) x[i] = lcg_state_next(s);
}

/* C (r x c) = A (r x s) B (s x c), column-major */
static inline void mm(int r, int s, int c, const double *A, const double *B, double *C) {
  int i, j, p;
  for (j = 0; j < c; ++j)
    for (i = 0; i < r; ++i) {
      double v = 0.0;
      for (p = 0; p < s; ++p) v += A[i + p * r] * B[p + j * s];
      C[i + j * r] = v;
    }
}

static inline double max_abs_diff(size_t count, const double *a, const double *b) {
  size_t i;
  double d = 0.0;
  for (i = 0; i < count; ++i)
    if (fabs(a[i] - b[i]) > d) d = fabs(a[i] - b[i]);
  return d;
}

static inline void assert_orthonormal_columns(int r, int c, const double *Q) {
  int i, j, p;
  for (i = 0; i < c; ++i)
    for (j = 0; j < c; ++j) {
      double v = 0.0;
      for (p = 0; p < r; ++p) v += Q[p + i * r] * Q[p + j * r];
      assert_true(fabs(v - (i == j ? 1.0 : 0.0)) < 1e-12);
    }
}

/* one workspace for a model, freed by the caller */
static inline double *work_for(const drm_model *m, drm_data *wk) {
  size_t nb = drm_data_work_size(m);
  double *buf = malloc(nb * sizeof(double));
  assert_non_null(buf);
  assert_int_equal(drm_data_init(wk, m, buf, nb), DRM_OK);
  return buf;
}

/* the arm's map: link 2's tip (x y) under the hand task on link 4's tip (x y) */
static inline drm_map_spec arm_spec(const drm_model *m) {
  drm_map_spec sp;
  memset(&sp, 0, sizeof sp);
  sp.point_j = drm_find_point(m, "tip2");
  sp.point_n = drm_find_point(m, "tip4");
  sp.m = sp.k = 2;
  sp.rows_j[0] = sp.rows_n[0] = 0;
  sp.rows_j[1] = sp.rows_n[1] = 1;
  sp.rtol = 1e-9;
  return sp;
}

#ifdef HAVE_WALKER
/* a walker on the generated table wm (with p, or the default parameters if p is NULL), reset at
 * the table's start posture, at rest on right support */
static inline drm_walker *walker_at_start_on(const drm_walker_model *wm, double **buf, const drm_walker_params *p) {
  drm_walker_params d;
  drm_walker *w = NULL;
  double qd[DRM_WALKER_MAX_NV] = {0};
  size_t nb = drm_walker_work_size(wm);
  assert_true(nb > 0);
  *buf = malloc(nb * sizeof(double));
  assert_non_null(*buf);
  if (!p) {
    drm_walker_default_params(wm, &d);
    p = &d;
  }
  assert_int_equal(drm_walker_init(*buf, nb, wm, p, &w), DRM_OK);
  assert_int_equal(drm_walker_reset(w, wm->q0, qd, 0), DRM_OK);
  return w;
}

/* the same on the locked-roll table, humanoid_r_ext */
static inline drm_walker *walker_at_start(double **buf, const drm_walker_params *p) {
  return walker_at_start_on(&drm_walker_model_humanoid_r_ext, buf, p);
}
#endif

#endif
